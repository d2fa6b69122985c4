"""``footprint bake`` from Python, and the analytic light the bakes are checked against.

- :func:`bake` runs the renderer's bake of a scene into a folder and loads what it wrote.
- :func:`texel_world` and :func:`atlas_lookup` go between an atlas and the world through the
  chart frames ``bake.json`` gives (a chart is planar: origin + u·axis_u + v·axis_v).
- Two scenes with an exact answer: :func:`plane_under_point_light` (the direct light of a
  point light with the shadow of a box, :func:`direct_light`) and :func:`floor_and_wall`
  (ambient occlusion of a floor next to a wall, one minus the wall's form factor,
  :func:`wall_share`; the same scene as the renderer's own unit tests of the bake).

Used by the report's multitexturing and ambient-occlusion pages (:mod:`py_harness.report.pages`).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Mapping

import numpy as np

from ..core.scenes import absolutize_paths, dump_scene

KINDS = ("light_map", "ambient_occlusion")


def bake(binary: Path, scene: Mapping, base_dir: Path, folder: Path, timeout: float = 1200) -> tuple[dict, dict]:
    """``footprint bake`` of ``scene`` into ``folder``: (bake.json, {kind: float32 RGBA atlas})."""
    folder.mkdir(parents=True, exist_ok=True)
    path = dump_scene(absolutize_paths(dict(scene), base_dir), folder / "scene.json")
    cp = subprocess.run([str(binary), "bake", str(path), "-o", str(folder)], capture_output=True, text=True,
                        timeout=timeout)
    if cp.returncode != 0:
        raise RuntimeError(f"footprint bake exited {cp.returncode}: {cp.stderr.strip()[-2000:]}")
    info = json.loads((folder / "bake.json").read_text())
    return info, {k: np.load(folder / f"{k}.npy") for k in KINDS if (folder / f"{k}.npy").is_file()}


def texel_world(info: Mapping, chart: Mapping, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """World positions of the centres of texels (x, y) of a chart."""
    pad, scale = info["padding"], info["texels_per_unit"]
    u = (x + 0.5 - chart["rect"][0] - pad) / scale + chart["min"][0]
    v = (y + 0.5 - chart["rect"][1] - pad) / scale + chart["min"][1]
    o, a, b = (np.array(chart[k], float) for k in ("origin", "axis_u", "axis_v"))
    return o + np.asarray(u)[..., None] * a + np.asarray(v)[..., None] * b


def chart_texels(info: Mapping, chart: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the chart's texels inside its padding."""
    x0, y0, w, h = chart["rect"]
    pad = info["padding"]
    return np.mgrid[y0 + pad:y0 + h - pad, x0 + pad:x0 + w - pad]


def atlas_lookup(atlas: np.ndarray, info: Mapping, chart: Mapping, p: np.ndarray) -> np.ndarray:
    """The atlas read bilinearly at world points ``p`` of a chart (what a renderer drawing the
    light map with a linear sampler shows there): the inverse of :func:`texel_world`."""
    pad, scale = info["padding"], info["texels_per_unit"]
    o, a, b = (np.array(chart[k], float) for k in ("origin", "axis_u", "axis_v"))
    d = p - o
    u = d @ a / (a @ a)
    v = d @ b / (b @ b)
    x = (u - chart["min"][0]) * scale + chart["rect"][0] + pad - 0.5
    y = (v - chart["min"][1]) * scale + chart["rect"][1] + pad - 0.5
    h, w = atlas.shape[:2]
    x0 = np.clip(np.floor(x).astype(int), 0, w - 2)
    y0 = np.clip(np.floor(y).astype(int), 0, h - 2)
    fx = np.clip(x - x0, 0, 1)[..., None]
    fy = np.clip(y - y0, 0, 1)[..., None]
    t = atlas.astype(np.float64)
    top = t[y0, x0] * (1 - fx) + t[y0, x0 + 1] * fx
    bottom = t[y0 + 1, x0] * (1 - fx) + t[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bottom * fy


# --------------------------------------------------------------------------- direct light

LIGHT = np.array([0.3, 1.2, -0.2])
INTENSITY = 2.0
ATTENUATION = (0.5, 0.2, 1.0)
BOX = (np.array([0.55, 0.0, 0.55]), np.array([1.05, 0.5, 1.05]))  # the cube's corners


def plane_under_point_light(size: int = 96, padding: int = 2) -> dict:
    """A 4×4 floor and a 0.5 cube on it under an attenuated point light; a light map of the
    direct light only (no bounces: exact, no Monte Carlo noise)."""
    return {
        "camera": {"eye": [0, 3, 3], "target": [0, 0, 0]},
        "materials": {"m": {"diffuse": [0.5, 0.5, 0.5]}},
        "lights": [{"type": "point", "position": LIGHT.tolist(), "intensity": INTENSITY,
                    "attenuation": list(ATTENUATION)}],
        "objects": [{"mesh": {"plane": {"size": [4, 4], "subdivisions": 2}}, "material": "m"},
                    {"mesh": {"cube": {"size": [0.5, 0.5, 0.5]}}, "material": "m",
                     "transform": {"translation": [0.8, 0.25, 0.8]}}],
        "bake": {"size": size, "padding": padding, "light_map": {"bounces": 0}},
    }


def direct_light(p: np.ndarray) -> np.ndarray:
    """Irradiance of plane_under_point_light's floor at points ``p`` (y = 0): I cosθ / (c + l d
    + q d²), zero where the segment to the light passes through the cube."""
    v = LIGHT - p
    d = np.linalg.norm(v, axis=-1)
    c, l, q = ATTENUATION
    e = INTENSITY / (c + l * d + q * d * d) * v[..., 1] / d
    lo, hi = BOX[0] + 1e-3, BOX[1] - 1e-3
    with np.errstate(divide="ignore", invalid="ignore"):  # the slab test of the segment p → light
        t0, t1 = (lo - p) / v, (hi - p) / v
    tmin = np.nanmax(np.minimum(t0, t1), -1)
    tmax = np.nanmin(np.maximum(t0, t1), -1)
    shadow = (tmax >= np.maximum(tmin, 0.0)) & (tmin <= 1.0)
    return np.where(shadow, 0.0, e)


def floor_points(n: int, half: float = 1.95) -> np.ndarray:
    """An n×n grid of points on the floor, inside its edges."""
    xs = (np.arange(n) + 0.5) / n * 2 * half - half
    x, z = np.meshgrid(xs, xs)
    return np.stack([x, np.zeros_like(x), z], -1)


# --------------------------------------------------------------------------- ambient occlusion


def floor_and_wall(size: int = 128, samples: int = 64, seed: int = 7) -> dict:
    """A 4×4 floor and a wall 1 high and 4 long whose face is x = 1 (the one of renderer/cpu/src/bake/'s
    tests); ambient occlusion with every object an occluder."""
    return {
        "camera": {"eye": [0, 3, 3], "target": [0, 0, 0]},
        "materials": {"floor": {"diffuse": [0.5, 0.5, 0.5]}, "wall": {"diffuse": [0.8, 0.8, 0.8]}},
        "objects": [
            {"mesh": {"plane": {"size": [4, 4]}}, "material": "floor"},
            {"mesh": {"cube": {"size": [1, 1, 4]}}, "material": "wall", "transform": {"translation": [1.5, 0.5, 0]}},
        ],
        "bake": {"size": size, "padding": 1,
                 "ambient_occlusion": {"samples": samples, "occluders": "scene", "seed": seed}},
    }


def wall_share(p: np.ndarray) -> np.ndarray:
    """The cosine-weighted share of the hemisphere of floor points ``p`` that floor_and_wall's
    wall face (x = 1, 0 ≤ y ≤ 1, −2 ≤ z ≤ 2) covers: its form factor by Lambert's formula for a
    polygon, F = (1/2π) Σ γᵢ N·(Rᵢ × Rᵢ₊₁)/|Rᵢ × Rᵢ₊₁|. Ambient occlusion there is 1 − F."""
    corners = np.array([[1.0, 0.0, -2.0], [1.0, 1.0, -2.0], [1.0, 1.0, 2.0], [1.0, 0.0, 2.0]])
    r = corners[:, None] - p.reshape(-1, 3)[None]  # (4, n, 3)
    total = np.zeros(r.shape[1])
    for i in range(4):
        a, b = r[i], r[(i + 1) % 4]
        c = np.cross(a, b)
        cn = np.linalg.norm(c, axis=-1)
        cos = np.sum(a * b, -1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
        gamma = np.arccos(np.clip(cos, -1, 1))
        total += np.where(cn > 0, gamma * c[:, 1] / np.where(cn > 0, cn, 1), 0.0)
    return np.abs(total / (2 * np.pi)).reshape(p.shape[:-1])

"""Where a sphere's texture coordinates come from, measured: the mesh's own UVs (per vertex,
interpolated) and the planar, cylindrical, spherical and box projectors (planar per vertex,
the others per fragment from the interpolated object-space position or normal), each against
its exact formula at the exact ray–sphere hit point of every pixel centre.

The sphere carries the procedural ``uv_gradient`` (red = u, green = v at texel centres, linear)
read bilinearly with no mips, so the rendered red and green *are* the coordinates. The error is
the mean |Δ(s, t)| in texels of a 256² texture over the pixels both the tessellated and the
exact sphere cover. The natural UVs follow the spherical formula at the vertices, so the two
differ only in where they are evaluated; the sweep over the sphere's tessellation shows what
per-vertex interpolation costs (the triangle fans at the poles, where u is undefined).

Used by the report's texture-spaces page.
"""

from __future__ import annotations

import numpy as np

from ..oracles import analytic

TEX = 256
RADIUS = 0.5
SOURCES = ["natural", "planar", "cylindrical", "spherical", "box"]


def sphere_scene(source: str, segments: int = 32, size: int = 128) -> dict:
    """The sphere seen from above the equator (both a pole and the seam in view) with its
    coordinates from ``source``."""
    tu = {"texture": "uv", "sampler": "bilinear"}
    if source != "natural":
        tu["coordinates"] = {"type": source}
    return {
        "output": {"width": size, "height": size, "background": [0.0, 0.0, 1.0, 1.0]},
        "camera": {"eye": [0.9, 1.1, 1.6], "target": [0.0, 0.0, 0.0], "fov_y_deg": 32.0},
        "textures": {"uv": {"procedural": {"uv_gradient": {"size": [TEX, TEX]}}}},
        "samplers": {"bilinear": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "nearest",
                                  "lod_max_clamp": 0.0}},
        "materials": {"m": {"shading": "unlit", "base_color_texture": tu}},
        "objects": [{"mesh": {"sphere": {"radius": RADIUS, "segments": segments, "rings": max(4, segments // 2)}},
                     "material": "m"}],
    }


def exact(scene: dict) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """({source: (h, w, 2) exact (s, t)}, mask of pixel centres on the sphere)."""
    out = scene["output"]
    w, h = out["width"], out["height"]
    cam = analytic.Camera.from_scene(scene)
    o, d = cam.rays(w, h)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    b = np.sum(o * d, -1)
    disc = b * b - (np.sum(o * o, -1) - RADIUS * RADIUS)
    hit = disc > 0
    t = -b - np.sqrt(np.where(hit, disc, 0.0))
    p = o + t[..., None] * d
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    s_round = np.mod(np.arctan2(x, z) / (2 * np.pi), 1.0)
    sph = np.stack([s_round, np.arccos(np.clip(y / RADIUS, -1, 1)) / np.pi], -1)
    uv = {"natural": sph, "spherical": sph,
          "planar": np.stack([x + 0.5, 0.5 - y], -1),
          "cylindrical": np.stack([s_round, 0.5 - y], -1)}
    # box: planar along the normal's major axis, each face as the cube mesh's (right, up)
    a = np.abs(p)
    major = np.argmax(a, -1)
    sgn = np.sign(np.take_along_axis(p, major[..., None], -1)[..., 0])
    s_box = np.where(major == 0, -sgn * z, np.where(major == 1, x, sgn * x))
    t_box = np.where(major == 1, -sgn * z, y)
    uv["box"] = np.stack([s_box + 0.5, 0.5 - t_box], -1)
    return uv, hit


def error_texels(rendered: np.ndarray, want: np.ndarray, mask: np.ndarray) -> tuple[float, np.ndarray]:
    """(mean |Δ(s, t)| in texels over ``mask``, the per-pixel map). The gradient's texel centres
    hold (k + ½)/TEX, so bilinear reads clamp to [½, TEX − ½]/TEX: the exact values are
    clamped alike."""
    lo, hi = 0.5 / TEX, 1 - 0.5 / TEX
    diff = np.abs(rendered[..., :2] - np.clip(want, lo, hi)) * TEX
    m = np.where(mask, diff.max(-1), 0.0)
    return float(m[mask].mean()) if mask.any() else float("nan"), m

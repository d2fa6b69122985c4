"""The shading models' failure sweeps: where flat and Gouraud shading lose the specular highlight
that per-pixel (Phong) shading keeps, over the sphere's tessellation and the material's
shininess.

One sphere lit by one point light, with a specular-only material (no ambient, no diffuse), so
the image is the highlight alone. Each model is rendered on the same mesh as per-pixel shading
and its **highlight error** is the L1 distance of its image from the per-pixel one relative to
the per-pixel highlight's total: sum |I − I_phong| / sum I_phong (0: the same highlight; 1: as
much light misplaced as the highlight holds; 2: a highlight moved entirely elsewhere). A point
is in the failure region where the error exceeds :data:`THRESHOLD`.

Gouraud evaluates the light model at the vertices only, so a highlight narrower than a
triangle is smeared over it or missed; the error falls as the tessellation rises and rises
with the shininess (a narrower lobe). Flat shading evaluates it once per triangle and cannot
draw a highlight smaller than a facet.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.renderer import Renderer

# A quarter of the highlight's light misplaced: past it the highlight no longer reads as the same.
THRESHOLD = 0.25
MODES = ("flat", "gouraud", "phong")
REFERENCE = "phong"


@dataclass(frozen=True)
class Sweep:
    name: str
    param: str  # the scene parameter it drives: segments or shininess
    title: str
    xlabel: str
    values: tuple[int, ...]
    fixed: dict  # the other parameter's value


def sweeps(quick: bool) -> list[Sweep]:
    """The tessellation sweep (sphere segments; rings = segments / 2) at shininess 64, and the
    shininess sweep at 32 segments; --quick keeps every other point."""
    tess = (6, 8, 12, 16, 24, 32, 48, 64, 96, 128)
    shin = (4, 8, 16, 32, 64, 128, 256, 512, 1024)
    if quick:
        tess, shin = (8, 16, 32, 64, 128), (4, 16, 64, 256)
    return [
        Sweep("tessellation", "segments", "highlight error against the sphere's tessellation (shininess 64)",
              "sphere segments around (rings = segments / 2; log scale)", tess, {"shininess": 64}),
        Sweep("shininess", "shininess", "highlight error against the shininess (32 × 16 sphere)", "shininess (log scale)", shin,
              {"segments": 32}),
    ]


def scene(mode: str, segments: int, shininess: float, size: int) -> dict:
    """A specular-only sphere under one point light, shaded with ``mode``."""
    return {
        "output": {"width": size, "height": size, "background": [0.0, 0.0, 0.0, 1.0]},
        "camera": {"eye": [0.0, 0.0, 3.2], "target": [0.0, 0.0, 0.0], "fov_y_deg": 40},
        "ambient_light": [0.0, 0.0, 0.0],
        "lights": [{"type": "point", "position": [1.4, 1.9, 3.0], "color": [1.0, 1.0, 1.0], "intensity": 1.0}],
        "materials": {"m": {"shading": mode, "ambient": [0.0, 0.0, 0.0], "diffuse": [0.0, 0.0, 0.0],
                            "specular": [0.9, 0.9, 0.9], "shininess": float(shininess)}},
        "objects": [{"mesh": {"sphere": {"radius": 1.0, "segments": int(segments), "rings": max(2, int(segments) // 2)}},
                     "material": "m"}],
    }


def highlight_error(img: np.ndarray, ref: np.ndarray) -> float:
    """sum |img − ref| / sum ref over the RGB channels (linear light)."""
    a, b = img[..., :3].astype(np.float64), ref[..., :3].astype(np.float64)
    return float(np.abs(a - b).sum() / max(b.sum(), 1e-12))


def run(renderer: Renderer, out: Path, *, quick: bool) -> dict:
    """Every sweep, every model at every point: the rows (sweep, x, method, error, peak ratio,
    fails) and, per sweep, the curves and failures the charts draw; images under ``out``."""
    size = 96 if quick else 192
    rows, summary = [], []
    for sw in sweeps(quick):
        curves = {m: [] for m in MODES if m != REFERENCE}
        peaks = {m: [] for m in curves}
        for x in sw.values:
            params = {**sw.fixed, sw.param: x}
            imgs = {}
            for mode in MODES:
                res = renderer.render(scene(mode, params["segments"], params["shininess"], size),
                                      workdir=out / sw.name / str(x), name=mode, stats=False)
                imgs[mode] = np.nan_to_num(res.linear.astype(np.float64), nan=0.0)
            ref = imgs[REFERENCE]
            for m in curves:
                err = highlight_error(imgs[m], ref)
                peak = float(imgs[m][..., :3].max() / max(ref[..., :3].max(), 1e-12))
                curves[m].append(err)
                peaks[m].append(peak)
                rows.append({"sweep": sw.name, "x": x, "method": m, "segments": params["segments"],
                             "shininess": params["shininess"], "highlight_error": err, "peak_ratio": peak,
                             "fails": err > THRESHOLD})
        summary.append({"name": sw.name, "title": sw.title, "xlabel": sw.xlabel, "x": list(sw.values),
                        "curves": curves, "peaks": peaks,
                        "failures": {m: [x for x, e in zip(sw.values, ys) if e > THRESHOLD] for m, ys in curves.items()}})
    return {"threshold": THRESHOLD, "size": size, "rows": rows, "sweeps": summary}

"""Blending's failure sweep: transparent layers stacked over one pixel, against the exact
composite. Each blend rounds the Rgba16Float target to 11 significant bits, so a stack of N
layers of alpha α carries N roundings, and the faint layers (small α) make each rounding count
more than their own contribution: the error grows with N until it shows.

Scene: N copies of one quad, colour c and alpha α, drawn back to front with
``src_alpha, one_minus_src_alpha`` over the background b; exact: c + (b − c)·(1 − α)^N in
float64. A point fails where the largest |error| over the colour channels exceeds
:data:`THRESHOLD`, one level of an 8-bit linear target.
"""

from __future__ import annotations

import numpy as np

from ..core.renderer import Renderer

THRESHOLD = 2.0 ** -8
COLOR = (0.9, 0.5, 0.1)
BACKGROUND = (0.05, 0.1, 0.3)
ALPHAS = (0.1, 0.02)


def layers(quick: bool) -> tuple[int, ...]:
    return (1, 4, 16, 64, 256) if quick else (1, 2, 4, 8, 16, 32, 64, 128, 256, 512)


def stack_scene(n: int, alpha: float) -> dict:
    """``n`` layers of alpha ``alpha`` over the background, each a hair nearer the camera (so
    that back to front is one order)."""
    return {
        "output": {"width": 8, "height": 8, "background": [*BACKGROUND, 1.0]},
        "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 1.0,
                   "near": 1.0, "far": 10.0},
        "materials": {"layer": {"shading": "unlit", "base_color": [*COLOR, alpha],
                                "blend": {"color": {"operation": "add", "src_factor": "src_alpha",
                                                    "dst_factor": "one_minus_src_alpha"}}}},
        "objects": [{"mesh": {"quad": {"corners": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                                       "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}},
                     "material": "layer", "transform": {"translation": [0, 0, 0.001 * k]}} for k in range(n)],
    }


def exact(n: int, alpha: float) -> np.ndarray:
    c, b = np.asarray(COLOR), np.asarray(BACKGROUND)
    return c + (b - c) * (1.0 - alpha) ** n


def run(renderer: Renderer, *, quick: bool) -> dict:
    """The sweep: per alpha, the largest |error| at every layer count, and where it fails."""
    xs = layers(quick)
    curves, fails = {}, {}
    for a in ALPHAS:
        label = f"alpha {a:g}"
        errs = []
        for n in xs:
            img = renderer.render(stack_scene(n, a), stats=False).linear.astype(np.float64)
            errs.append(float(np.max(np.abs(img[4, 4, :3] - exact(n, a)))))
        curves[label] = errs
        fails[label] = [e > THRESHOLD for e in errs]
    return {"x": list(xs), "curves": curves, "fails": fails, "threshold": THRESHOLD}

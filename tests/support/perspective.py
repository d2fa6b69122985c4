"""The oblique textured quad of the perspective-correctness tests (tests/texgen/test_perspective.py,
also read by tests/texgen/test_texgen.py's affine-interpolation test) and its NumPy
expectations: the true (u, v) by ray casting, and what screen-space (affine) interpolation
would give."""

from __future__ import annotations

import numpy as np

from py_harness.oracles import analytic
from support.scenes_lib import LINEAR_NO_MIPS

W, H = 160, 120
TEX = 256
# corners of the quad in y = 0: far-left, near-left, near-right, far-right (counter-clockwise
# seen from above, so the normal is +y), with uv (0,0) at the far-left
CORNERS = np.array([[-1.0, 0.0, -4.0], [-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -4.0]])
UVS = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])

# Max |rendered - true uv| over interior pixels: measured 0.00382 on lavapipe (Mesa 22.3.6,
# LLVM 15; 2026-12), bound 2x. The uv_gradient's texels are 8-bit, so the floor is ~1/510;
# affine interpolation is off by up to 0.36 here.
MAX_UV_ERROR = 0.008
# Screen-space (affine) interpolation must be off by at least this many times the tolerance.
AFFINE_FACTOR = 4.0


def scene() -> dict:
    return {
        "output": {"width": W, "height": H, "background": [0.0, 0.0, 1.0, 1.0]},
        "camera": {
            "projection": "perspective",
            "eye": [0.0, 1.0, 2.0],
            "target": [0.0, 0.0, -0.6],
            "fov_y_deg": 55.0,
            "near": 0.1,
            "far": 20.0,
        },
        "textures": {"uv": {"procedural": {"uv_gradient": {"size": [TEX, TEX]}}}},
        "samplers": {"bilinear": dict(LINEAR_NO_MIPS)},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "uv", "sampler": "bilinear"}}},
        "objects": [{"mesh": {"quad": {"corners": CORNERS.tolist(), "uvs": UVS.tolist()}}, "material": "m"}],
    }


def true_uv(sc: dict):
    """(uv at each pixel centre by ray casting, mask of pixel centres inside the quad)."""
    cam = analytic.Camera.from_scene(sc)
    o, d = cam.rays(W, H)
    p, t = analytic.intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
    u = (p[..., 0] - CORNERS[0, 0]) / (CORNERS[3, 0] - CORNERS[0, 0])
    v = (p[..., 2] - CORNERS[0, 2]) / (CORNERS[1, 2] - CORNERS[0, 2])
    uv = np.stack([u, v], -1)
    inside = np.isfinite(t) & np.all((uv >= 0) & (uv <= 1), axis=-1)
    return uv, inside


def affine_uv(sc: dict) -> np.ndarray:
    """uv from interpolating linearly in screen space over the quad's two triangles."""
    cam = analytic.Camera.from_scene(sc)
    scr, _ = cam.project(CORNERS, W, H)
    ys, xs = np.mgrid[0:H, 0:W] + 0.5
    pts = np.stack([xs, ys], -1)
    idx, bc = analytic.locate_in_triangles(pts, scr, analytic.quad_triangles())
    out = np.full((H, W, 2), np.nan)
    for k, tri in enumerate(analytic.quad_triangles()):
        sel = idx == k
        out[sel] = np.einsum("nk,kc->nc", bc[sel], UVS[list(tri)])
    return out


def interior(uv: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Pixels whose uv is well inside the quad and inside the band where bilinear filtering of
    the clamped gradient equals the ramp (texel centres 0.5/TEX .. 1 - 0.5/TEX), with a margin."""
    m = 4.0 / TEX
    return inside & np.all((uv > m) & (uv < 1 - m), axis=-1)

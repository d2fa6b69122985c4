"""Texture coordinates are interpolated perspective-correctly.

A quad lying in y = 0, seen obliquely by a perspective camera, carries the procedural
uv_gradient (red = u, green = v at texel centres, linear values) read with bilinear filtering
and no mips, so the rendered red/green channels *are* the interpolated (u, v) (bilinear
filtering of a linear ramp is the ramp). NumPy casts each pixel-centre ray onto the plane and
computes the true (u, v); it also computes what screen-space (affine) interpolation would give,
and checks that the chosen tolerance rejects it, so the test discriminates.
"""

from __future__ import annotations

import numpy as np

from py_harness import analytic
from py_harness.compare import assert_images_close
from scenes_lib import LINEAR_NO_MIPS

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


def test_uv_is_perspective_correct(renderer):
    sc = scene()
    res = renderer.render(sc)
    uv, inside = true_uv(sc)
    sel = interior(uv, inside)
    assert sel.sum() > 0.25 * W * H, "the quad should cover a good part of the image"

    got = res.linear[..., :2].astype(np.float64)
    err = np.abs(got - uv)
    err[~sel] = 0
    worst = float(err.max())

    aff = affine_uv(sc)
    aff_err = np.abs(aff - uv)
    aff_worst = float(np.nanmax(np.where(sel[..., None], aff_err, 0)))
    # the scene is chosen so that affine interpolation is clearly wrong
    assert aff_worst > AFFINE_FACTOR * MAX_UV_ERROR, f"affine error {aff_worst} does not discriminate"

    expected = np.where(sel[..., None], uv, got)
    assert_images_close(
        got, expected, name="perspective_uv", max_abs=MAX_UV_ERROR, mask=sel,
    )
    # Outside the quad the background shows; blue is 0 on the quad (uv_gradient's blue).
    outside = ~inside
    assert np.allclose(res.linear[outside & (res.linear[..., 2] > 0.5), 2], 1.0)
    assert np.all(res.linear[sel, 2] < 1e-3)
    # and pixel by pixel the render is far nearer the perspective-correct uv than the affine one
    d_true = np.abs(got - uv)[sel].mean()
    d_aff = np.abs(got - aff)[sel].mean()
    assert d_true * AFFINE_FACTOR < d_aff, (d_true, d_aff)
    print(f"perspective uv: max err {worst:.5f}, affine would be {aff_worst:.5f}")


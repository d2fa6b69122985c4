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

from py_harness.oracles import analytic
from py_harness.core.compare import assert_images_close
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



def f16_ulp(x: np.ndarray) -> np.ndarray:
    """The spacing of f16 values at |x| (2^-11 in [0.5, 1), halving below)."""
    with np.errstate(invalid="ignore"):
        return np.spacing(np.abs(x).astype(np.float16)).astype(np.float64)


def test_interpolated_texcoords_are_exact_to_f16(renderer):
    """`output.view: texcoords` writes the interpolated (s, t) themselves to the f16 target, so
    the mapping is measured without an 8-bit texture in between: perspective-correct
    interpolation equals the ray-cast truth to f16 precision, through the plain pipeline and
    through texgen's per-fragment division by q; affine interpolation equals the screen-space
    prediction to the same precision and is off the truth by 0.36.

    Measured on lavapipe (Mesa 22.3.6): max error 0.000488 = 1.0002 f16 ulps of the value, and
    always downward — 99.99 % of pixels hold exactly the truth rounded toward zero to f16:
    llvmpipe converts to f16 by truncation, so the bound is one ulp (not half), with 1 %
    slack for f32 interpolation. The least-squares fit of a sub-pixel sampling offset is
    < 0.02 pixel (0 within the truncation's bias): lavapipe interpolates at pixel centres."""
    sc = scene()
    sc["output"]["view"] = "texcoords"
    uv, inside = true_uv(sc)
    # pixel centres inside the quad with a one-pixel margin (no edge pixels)
    sel = inside.copy()
    for a in (0, 1):
        for s in (1, -1):
            sel &= np.roll(inside, s, a)
    ulp = f16_ulp(uv)
    res = renderer.render(sc)
    assert res.stats["shader_variants"] == ["unlit+texture+texcoords"]
    # through texgen: an identity texture matrix makes (s, t, r, q) and the division per fragment
    sc_q = scene()
    sc_q["output"]["view"] = "texcoords"
    sc_q["materials"]["m"]["base_color_texture"]["matrix"] = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    for name, r in [("perspective", res), ("perspective via texgen", renderer.render(sc_q))]:
        got = r.linear[..., :2].astype(np.float64)
        err = np.abs(got - uv)
        worst, worst_ulps = float(err[sel].max()), float((err / ulp)[sel].max())
        print(f"{name}: max |st - true| {worst:.6f} = {worst_ulps:.4f} f16 ulps over {int(sel.sum())} pixels")
        assert worst_ulps <= 1.01 and worst < 2.0 ** -11 * 1.01, name
    # the sub-pixel position the rasteriser interpolates at (fit of the error against the gradient)
    got = res.linear[..., :2].astype(np.float64)
    gy, gx = np.gradient(uv[..., 1])
    offset = np.linalg.lstsq(np.stack([gx[sel], gy[sel]], 1), (got - uv)[..., 1][sel], rcond=None)[0]
    assert np.all(np.abs(offset) < 0.05), offset
    # affine: the screen-space prediction to f16 precision, and far off the truth
    sc["materials"]["m"]["base_color_texture"]["interpolation"] = "affine"
    got = renderer.render(sc).linear[..., :2].astype(np.float64)
    aff = affine_uv(sc)
    ok = sel & np.all(np.isfinite(aff), -1)
    off_truth = float(np.abs(got - uv)[ok].max())
    off_prediction = float((np.abs(got - aff) / np.maximum(f16_ulp(aff), 2.0 ** -24))[ok].max())
    print(f"affine: max |st - true| {off_truth:.4f}; vs screen-space prediction {off_prediction:.3f} f16 ulps")
    # measured 0.365 and 1.0 ulp; bounds 0.3 and 1.01 ulps + the f32 rounding of the prediction
    assert off_truth > 0.3
    assert off_prediction <= 1.05

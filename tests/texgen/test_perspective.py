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

from py_harness.core.compare import assert_images_close
from support.perspective import AFFINE_FACTOR, MAX_UV_ERROR, H, W, affine_uv, interior, scene, true_uv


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

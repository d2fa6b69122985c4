"""One texel per pixel, nearest filtering, unlit: the image is the texture, exactly."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from skimage import data as skdata

from py_harness.core import metrics
from support.scenes_lib import texel_exact_scene


def photo_crop(w: int, h: int) -> np.ndarray:
    """A deterministic crop of scikit-image's astronaut photo (RGB uint8)."""
    img = skdata.astronaut()
    return np.ascontiguousarray(img[60 : 60 + h * 4 : 4, 150 : 150 + w * 4 : 4])


@pytest.mark.parametrize("w,h", [(64, 48), (61, 37)])
def test_photo_srgb_round_trips_exactly(renderer, tmp_path, w, h):
    """An sRGB photo decoded to linear when sampled and encoded to sRGB on output comes back
    bit for bit (8-bit sRGB → linear → 8-bit sRGB is exact when each step is accurate)."""
    photo = photo_crop(w, h)
    path = tmp_path / "photo.png"
    Image.fromarray(photo).save(path)
    res = renderer.render(texel_exact_scene(w, h, {"file": str(path)}))
    assert res.srgb.shape == (h, w, 4)
    diff = res.srgb[..., :3].astype(int) - photo.astype(int)
    bad = np.argwhere(np.any(diff != 0, axis=-1))
    assert bad.size == 0, (
        f"{len(bad)} of {w * h} pixels differ from the texture, first at (row, col) {bad[0].tolist()}: "
        f"got {res.srgb[tuple(bad[0])].tolist()} expected {photo[tuple(bad[0])].tolist()}"
    )
    assert np.all(res.srgb[..., 3] == 255)
    # and the linear image is the decoded texture
    check_srgb_decode(res.linear[..., :3], photo)


# Tolerances of the linear (.npy) image, measured on all 256 levels of a 16×16 texture
# (lavapipe, Mesa 22.3.6 / LLVM 15, 2026-12; render target rgba16float):
# - srgb: false (texel/255 as is): max |err| 4.86e-4 (one f16 step below 1: the driver
#   truncates); bound 1e-3 (2x).
# - srgb: true (the sampler's sRGB decode): max |err| 1.64e-3, max relative 1.9% beyond 2e-5
#   (llvmpipe's decode is an approximation); bounds 3.3e-3 and 4% + 2e-5 (2x). A gamma-2.2
#   decode instead of IEC 61966-2-1 is off by up to 8.5e-3 and 91%, so it fails.
LINEAR_ATOL = 1.0e-3
SRGB_DECODE_ATOL = 3.3e-3
SRGB_DECODE_RTOL = 0.04


def check_srgb_decode(got: np.ndarray, texels: np.ndarray) -> None:
    exp = metrics.srgb8_to_linear(texels)
    d = np.abs(got.astype(np.float64) - exp)
    assert d.max() <= SRGB_DECODE_ATOL, f"sRGB decode off by {d.max():.3g}"
    rel = (d - 2e-5) / np.maximum(exp, 1e-12)
    assert rel.max() <= SRGB_DECODE_RTOL, f"sRGB decode off by {100 * rel.max():.2f}% (relative)"


def test_photo_as_linear_data(renderer, tmp_path):
    """srgb: false — the texel bytes are linear values: the linear image is bytes/255 and the
    PNG is their sRGB encoding."""
    w, h = 64, 48
    photo = photo_crop(w, h)
    path = tmp_path / "photo.png"
    Image.fromarray(photo).save(path)
    res = renderer.render(texel_exact_scene(w, h, {"file": str(path), "srgb": False}))
    lin = photo.astype(np.float64) / 255.0
    np.testing.assert_allclose(res.linear[..., :3], lin, atol=LINEAR_ATOL, rtol=0)
    expected = metrics.linear_to_srgb8(lin)
    worst = int(np.max(np.abs(res.srgb[..., :3].astype(int) - expected.astype(int))))
    # measured: 27 of 768 values one level off, none more (the f16 target truncates before
    # encoding); a wrong transfer function is off by many levels
    assert worst <= SRGB_ENCODE_LEVELS, f"PNG off the sRGB encoding by {worst} levels"
    # the photo really is treated differently from srgb: true (the test discriminates)
    assert np.mean(np.abs(res.srgb[..., :3].astype(int) - photo.astype(int))) > 10


SRGB_ENCODE_LEVELS = 1


def test_all_256_levels(renderer, tmp_path):
    """Every 8-bit level in every channel, sRGB and not: PNG exact (sRGB) or within one level
    (linear data), linear image within the measured tolerances."""
    lv = np.arange(256, dtype=np.uint8).reshape(16, 16)
    img = np.stack([lv, lv.T, 255 - lv], -1)
    path = tmp_path / "levels.png"
    Image.fromarray(img).save(path)
    res = renderer.render(texel_exact_scene(16, 16, {"file": str(path)}))
    np.testing.assert_array_equal(res.srgb[..., :3], img)
    check_srgb_decode(res.linear[..., :3], img)
    res = renderer.render(texel_exact_scene(16, 16, {"file": str(path), "srgb": False}))
    np.testing.assert_allclose(res.linear[..., :3], img / 255.0, atol=LINEAR_ATOL, rtol=0)
    enc = metrics.linear_to_srgb8(img / 255.0).astype(int)
    assert np.abs(res.srgb[..., :3].astype(int) - enc).max() <= SRGB_ENCODE_LEVELS


@pytest.mark.parametrize("w,h,cell", [(64, 48, 8), (45, 27, 5)])
def test_procedural_checker(renderer, w, h, cell):
    """The checker procedural, texel for texel: color_a at the top-left cell, colours linear."""
    a = [1.0, 128 / 255, 64 / 255, 1.0]
    b = [0.0, 32 / 255, 200 / 255, 1.0]
    tex = {"procedural": {"checker": {"size": [w, h], "cell": cell, "color_a": a, "color_b": b}}}
    res = renderer.render(texel_exact_scene(w, h, tex))
    ys, xs = np.mgrid[0:h, 0:w]
    is_a = ((xs // cell + ys // cell) % 2 == 0)[..., None]
    expected_lin = np.where(is_a, np.array(a), np.array(b))
    np.testing.assert_allclose(res.linear, expected_lin, atol=LINEAR_ATOL, rtol=0)
    expected = metrics.linear_to_srgb8(expected_lin)
    worst = int(np.max(np.abs(res.srgb.astype(int) - expected.astype(int))))
    assert worst <= SRGB_ENCODE_LEVELS, f"checker PNG off by {worst} levels"

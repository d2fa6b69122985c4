"""The summed-area table's lookup against a double-precision box sum, where its integer sums
matter: footprints across the seams of every address mode, over a table whose entries are
large (a bright texture) while the footprints sum small (a dark band where they fall),
footprints wider than a whole texture, and footprints whose sums pass 2^32 (read from the
table's coarse words).

The renderer's target is half float, so the comparison is in its units (ulps of the expected
value): the lookup is exact in integers up to the final blend, so its image is the true box
mean rounded once. Measured against broken lookups (each ulps at worst): differencing the
lattice rows as floats instead of in integers 2.7–8.4 (the dark band's sums lost to the bright
entries' rounding); mirror_repeat's backward half read forward 10^3 and more; the whole
periods dropped 1 380–1 890; clamp_to_edge's stretched edge texels dropped 2 028; the coarse
words never read 1 783; the coarse words' scale wrong 30 059.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from support.scenes_lib import texel_exact_scene

PIXELS = 32
# Texels per pixel along x and y (not whole, so every box edge falls inside a texel).
SPAN = (3.7, 2.9)
# Footprints of over 65 536 texels, which the lookup sums from the table's coarse words.
WIDE = (300.3, 250.7)
BORDER = "opaque_black"
# How far the renderer's box edges may lie from this test's, in texels (see the test).
EDGE = 3e-4


def band_texture(path, w: int, h: int, band: int, seed: int) -> np.ndarray:
    """White, but dark noise (0..3 of 255) within `band` texels of each edge: the table's
    entries away from the origin are large, the footprints at the seams sum small."""
    rng = np.random.default_rng(seed)
    img = np.full((h, w, 3), 255, np.uint8)
    dark = rng.integers(0, 4, (h, w, 3), dtype=np.uint8)
    near_x = (np.arange(w) < band) | (np.arange(w) >= w - band)
    near_y = (np.arange(h) < band) | (np.arange(h) >= h - band)
    mask = near_y[:, None] & near_x[None, :]
    img[mask] = dark[mask]
    Image.fromarray(img).save(path)
    return img.astype(np.float64) / 255.0


def wrapped(i: np.ndarray, n: int, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """Texel indices as the address mode maps them, and which are inside (else the border)."""
    if mode == "repeat":
        return i % n, np.ones(i.shape, bool)
    if mode == "mirror_repeat":
        p = i % (2 * n)
        return np.where(p < n, p, 2 * n - 1 - p), np.ones(i.shape, bool)
    inside = (i >= 0) & (i < n)
    return np.clip(i, 0, n - 1), inside if mode == "clamp_to_border" else np.ones(i.shape, bool)


def box_means(tex: np.ndarray, mode: str, boxes: list[tuple[np.ndarray, np.ndarray]]) -> list[np.ndarray]:
    """The mean of the nearest-reconstructed texture (texel i covers [i, i + 1)) over each box
    [lo, hi] (texel units, per pixel, x and y) of each (lo, hi) pair, in float64: one prefix sum
    over the texels the boxes touch, blended at their edges."""
    h, w = tex.shape[:2]
    x0 = int(np.floor(min(lo[..., 0].min() for lo, _ in boxes))) - 1
    y0 = int(np.floor(min(lo[..., 1].min() for lo, _ in boxes))) - 1
    x1 = int(np.ceil(max(hi[..., 0].max() for _, hi in boxes))) + 1
    y1 = int(np.ceil(max(hi[..., 1].max() for _, hi in boxes))) + 1
    ix, in_x = wrapped(np.arange(x0, x1), w, mode)
    iy, in_y = wrapped(np.arange(y0, y1), h, mode)
    region = tex[iy][:, ix] * (in_y[:, None] & in_x[None, :])[..., None]  # the border is black
    s = np.zeros((region.shape[0] + 1, region.shape[1] + 1, 3))
    s[1:, 1:] = region.cumsum(0).cumsum(1)

    def at(x, y):  # S at fractional (x, y), bilinear between lattice points
        gx, gy = x - x0, y - y0
        i, j = np.floor(gx).astype(int), np.floor(gy).astype(int)
        fx, fy = (gx - i)[..., None], (gy - j)[..., None]
        return ((1 - fy) * ((1 - fx) * s[j, i] + fx * s[j, i + 1]) + fy * ((1 - fx) * s[j + 1, i] + fx * s[j + 1, i + 1]))

    def mean(lo, hi):
        total = at(hi[..., 0], hi[..., 1]) - at(lo[..., 0], hi[..., 1]) - at(hi[..., 0], lo[..., 1]) + at(lo[..., 0], lo[..., 1])
        return total / ((hi[..., 0] - lo[..., 0]) * (hi[..., 1] - lo[..., 1]))[..., None]

    return [mean(lo, hi) for lo, hi in boxes]


# (address mode, texture size, dark band, texels per pixel, pixels): a 509 × 383 texture with
# its seam at the centre of the view; a 2 × 1 one, each of whose footprints spans whole periods
# (repeat: 1 × 2, mirror_repeat: 0 × 1) besides the rest; and footprints too large for the
# exact words (their sums past 2^32) on the first (four pixels a side keep the float64 sum small).
CASES = [
    ("repeat", (509, 383), 40, SPAN, PIXELS),
    ("mirror_repeat", (509, 383), 40, SPAN, PIXELS),
    ("clamp_to_edge", (509, 383), 40, SPAN, PIXELS),
    ("clamp_to_border", (509, 383), 40, SPAN, PIXELS),
    ("repeat", (2, 1), 1, SPAN, PIXELS),
    ("mirror_repeat", (2, 1), 1, SPAN, PIXELS),
    ("repeat", (509, 383), 40, WIDE, 4),
    ("mirror_repeat", (509, 383), 40, WIDE, 4),
]


@pytest.mark.parametrize("mode,size,band,span,pixels", CASES,
                         ids=[f"{m}-{s[0]}x{s[1]}-{'wide' if sp == WIDE else 'small'}" for m, s, _, sp, _ in CASES])
def test_summed_area_equals_the_double_precision_box_mean(renderer, tmp_path, mode, size, band, span, pixels):
    w, h = size
    tex = band_texture(tmp_path / "band.png", w, h, band, seed=w + h)
    sc = texel_exact_scene(pixels, pixels, {"file": str(tmp_path / "band.png"), "srgb": False})
    sc["samplers"]["nearest"] = {"address_mode_u": mode, "address_mode_v": mode, "border_color": BORDER,
                                 "mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear",
                                 "method": "summed_area"}
    # The view's centre on the texture's corner (its seams), each pixel `span` texels.
    half = np.array(span) * pixels / 2 / np.array([w, h])
    (u0, v0), (u1, v1) = 1 - half, 1 + half
    sc["objects"][0]["mesh"]["quad"]["uvs"] = [[u0, v0], [u0, v1], [u1, v1], [u1, v0]]
    got = renderer.render(sc).linear[..., :3].astype(np.float64)

    centre = np.stack(np.meshgrid((np.arange(pixels) + 0.5) / pixels, (np.arange(pixels) + 0.5) / pixels), -1)
    uv = np.array([u0, v0]) + centre * (np.array([u1, v1]) - np.array([u0, v0]))
    texel = uv * np.array([w, h])
    # The renderer's box is this one within float rounding of uv × size and of its derivatives
    # (≈ 1e-7 relative on coordinates near 1 × a 509-texel side): its mean may lie anywhere the
    # box's edges moved by up to EDGE texels take it (at a white-to-border edge, 1e-5).
    half_span = np.array(span) / 2
    means = box_means(tex, mode, [(texel - half_span + np.array(d) - g, texel + half_span + np.array(d) + g)
                                  for d in ((0, 0), (EDGE, 0), (-EDGE, 0), (0, EDGE), (0, -EDGE)) for g in (-EDGE, 0, EDGE)])
    lo, hi = np.min(means, 0), np.max(means, 0)
    # One ulp of half float at the expected value (2^-24 below its normals).
    ulp = np.spacing(np.abs(hi).astype(np.float16)).astype(np.float64)
    err = np.maximum(np.maximum(got - hi, lo - got), 0) / ulp
    # Measured (lavapipe): at most 0.81–0.97 ulps, 0.92–0.97 before this lookup:
    # the half-float target's conversion, not the lookup (the broken lookups: see the top).
    assert err.max() <= 1.25, f"{mode} {size}: {err.max():.3f} ulps at {np.unravel_index(err.argmax(), err.shape)}"

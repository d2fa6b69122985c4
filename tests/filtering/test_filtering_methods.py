"""The shader filtering methods (`sampler.method`): exact where the footprint is one texel,
every wrap mode as the specification defines it, magnification kernels with their known
properties, and on the foundation plane each method's error against the renderer's own
ground truth (`reference`), which has converged.

Thresholds are measurements on lavapipe (Mesa 22.3.6, LLVM 15; 2026-12) with the margin
stated beside each.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from PIL import Image
from skimage import data as skdata

from py_harness.core import metrics
from py_harness.core.paths import SCENES_DIR
from py_harness.core.scenes import load_scene
from support.scenes_lib import texel_exact_scene

SHADER_METHODS = ["footprint_assembly", "ewa", "summed_area", "ripmap"]
MODES = ["repeat", "mirror_repeat", "clamp_to_edge", "clamp_to_border"]


@pytest.fixture(scope="module")
def photo(tmp_path_factory):
    """A small real photo with odd sizes (so a wrong modulo or an off-by-one shows)."""
    p = tmp_path_factory.mktemp("photo") / "coffee.png"
    Image.fromarray(np.ascontiguousarray(skdata.coffee()[::16, ::16][:17, :23])).save(p)
    return p


def tiled_scene(photo, mode: str, method: str, tiles: int = 3) -> dict:
    """The photo at one texel per pixel on a quad spanning uv -1..2: the 3×3 neighbourhood of
    the texture as the address mode defines it, with texel centres on pixel centres."""
    img = np.asarray(Image.open(photo))
    h, w = img.shape[:2]
    sc = texel_exact_scene(w * tiles, h * tiles, {"file": str(photo), "srgb": False})
    quad = sc["objects"][0]["mesh"]["quad"]
    lo, hi = -(tiles - 1) / 2, (tiles + 1) / 2
    quad["uvs"] = [[lo, lo], [lo, hi], [hi, hi], [hi, lo]]
    sc["samplers"]["nearest"] = {"address_mode_u": mode, "address_mode_v": mode, "border_color": "opaque_white",
                                 "mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear",
                                 "method": method, "max_anisotropy": 1 if method == "hardware" else 8}
    return sc


def expected_tiles(photo, mode: str, tiles: int = 3) -> np.ndarray:
    img = np.asarray(Image.open(photo)).astype(np.float64) / 255
    h, w = img.shape[:2]
    ys = np.arange(h * tiles) - h * (tiles - 1) // 2
    xs = np.arange(w * tiles) - w * (tiles - 1) // 2

    def index(i, n):
        if mode == "repeat":
            return i % n, np.ones_like(i, bool)
        if mode == "mirror_repeat":
            p = i % (2 * n)
            return np.where(p < n, p, 2 * n - 1 - p), np.ones_like(i, bool)
        if mode == "clamp_to_edge":
            return np.clip(i, 0, n - 1), np.ones_like(i, bool)
        return np.clip(i, 0, n - 1), (i >= 0) & (i < n)

    iy, vy = index(ys, h)
    ix, vx = index(xs, w)
    out = img[iy][:, ix]
    inside = vy[:, None] & vx[None, :]
    out[~inside] = 1.0  # opaque white border
    return out


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("method", ["hardware", "footprint_assembly", "ewa", "summed_area", "ripmap"])
def test_one_texel_footprints_are_exact_in_every_wrap_mode(renderer, photo, mode, method):
    """At one texel per pixel a method that reconstructs bilinearly at texel centres must give
    the texels themselves, including every texel that the address mode brings in from
    outside [0, 1] — a wrong wrap puts the wrong texel there. (The hardware path runs with
    max_anisotropy 1: lavapipe's anisotropic filter blurs even a 1:1 mapping, by up to 0.75
    here — see test_lavapipe_anisotropy_blurs_a_one_to_one_mapping.)"""
    got = renderer.render(tiled_scene(photo, mode, method)).linear[..., :3]
    want = expected_tiles(photo, mode)
    # 8-bit texels through an rgba16float target: at most half a half-float step (< 2e-3).
    err = np.abs(got - want)
    assert err.max() < 2e-3, f"{method}/{mode}: max error {err.max():.4f} at {np.unravel_index(err.argmax(), err.shape)}"


def test_lavapipe_anisotropy_blurs_a_one_to_one_mapping(renderer, photo):
    """A measured fact of the platform, kept as a test so a driver change shows: Mesa 22.3's
    hardware anisotropic filter does not reduce to bilinear where the footprint is isotropic
    and one texel wide (measured max error 0.75), while footprint assembly does (< 2e-3)."""
    want = expected_tiles(photo, "repeat")
    hw = tiled_scene(photo, "repeat", "hardware")
    hw["samplers"]["nearest"]["max_anisotropy"] = 8
    hw_err = np.abs(renderer.render(hw).linear[..., :3] - want).max()
    fa_err = np.abs(renderer.render(tiled_scene(photo, "repeat", "footprint_assembly")).linear[..., :3] - want).max()
    assert fa_err < 2e-3
    if renderer.info()["adapter"]["name"].startswith("llvmpipe"):
        assert hw_err > 0.1, f"lavapipe's anisotropic filter is exact at 1:1 now (error {hw_err:.4f}): update the notes"


@pytest.mark.parametrize("mode", MODES)
def test_ewa_follows_the_wrap_mode_when_minified(renderer, photo, mode):
    """Minified 2× (so EWA's tap loop runs, its linear taps wrapped by the sampler), EWA must
    still read the right neighbours across the seams: against the renderer's reference (16²
    samples a pixel) it measured 52.1 (repeat) to 65.7 dB (clamp_to_border); a wrap that
    read the wrong tile, a tap half a texel off, or a loop that missed part of the ellipse falls
    far below. Bound 50 dB."""
    def render(method):
        sc = tiled_scene(photo, mode, method)
        sc["samplers"]["nearest"]["reference_samples"] = 16
        quad = sc["objects"][0]["mesh"]["quad"]
        quad["uvs"] = [[2 * u - 0.5, 2 * v - 0.5] for u, v in quad["uvs"]]  # uv -2.5..3.5: 2 texels a pixel
        return renderer.render(sc).linear[..., :3]
    psnr = metrics.psnr(render("reference"), render("ewa"), linear=True)
    assert psnr > 50, f"EWA {mode}: {psnr:.1f} dB"


def magnified(method: str, kernel: str, texture: dict, size: int = 56) -> dict:
    sc = texel_exact_scene(size, size, texture)
    sc["samplers"]["nearest"] = {"address_mode_u": "clamp_to_edge", "address_mode_v": "clamp_to_edge",
                                 "mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear",
                                 "method": method, "reconstruction": kernel}
    return sc


@pytest.mark.parametrize("method", SHADER_METHODS)
@pytest.mark.parametrize("kernel", ["bilinear", "catmull_rom", "b_spline", "gaussian"])
def test_magnification_kernels_keep_a_flat_texture_flat(renderer, method, kernel):
    """Every kernel's weights sum to one: a uniform texture magnified 7× stays uniform."""
    tex = {"procedural": {"checker": {"size": [8, 8], "cell": 4, "color_a": [0.25, 0.5, 0.75, 1], "color_b": [0.25, 0.5, 0.75, 1]}}}
    lin = renderer.render(magnified(method, kernel, tex)).linear[..., :3]
    assert np.allclose(lin, [0.25, 0.5, 0.75], atol=3e-3), (method, kernel, lin.min(), lin.max())


def test_catmull_rom_interpolates_and_b_spline_smooths(renderer):
    """8 texels over 56 pixels: pixel 7k+3's centre is texel k's centre. Catmull-Rom passes
    through the texels (error < 2e-3, the half-float step); the B-spline does not: at a
    centre of a 0/1 checker it weighs the texel 16/36, its 4 edge neighbours 4/36 each and its
    corners 1/36, reading 5/9 on white and 4/9 on black; between centres both differ from
    bilinear."""
    tex = {"procedural": {"checker": {"size": [8, 8], "cell": 1}}}
    renders = {k: renderer.render(magnified("footprint_assembly", k, tex)).linear[..., 0] for k in ["bilinear", "catmull_rom", "b_spline"]}
    texels = (np.add.outer(np.arange(8), np.arange(8)) % 2 == 0).astype(float)
    centres = np.ix_(np.arange(3, 56, 7), np.arange(3, 56, 7))
    assert np.abs(renders["catmull_rom"][centres] - texels).max() < 2e-3
    interior = np.ix_(np.arange(10, 46, 7), np.arange(10, 46, 7))  # centres of texels 1..6
    assert np.allclose(renders["b_spline"][interior], np.where(texels[1:7, 1:7] > 0.5, 5 / 9, 4 / 9), atol=3e-3)
    between = np.ix_(np.arange(12, 46, 7), np.arange(12, 46, 7))  # 2/7 texel past the centres
    assert np.abs(renders["catmull_rom"][between] - renders["bilinear"][between]).max() > 0.05


def gravel(method: str, **sampler) -> dict:
    sc = load_scene(SCENES_DIR / "gravel_plane.json")
    sc["textures"]["gravel"]["file"] = str(SCENES_DIR / "textures" / "gravel.png")
    sc["samplers"]["trilinear"].update({"method": method, **sampler})
    return sc


@pytest.fixture(scope="module")
def ground_truth(renderer):
    """The renderer's reference at 16² samples per pixel, with its convergence: against 32²
    it measured FLIP 0.0015 / PSNR 60 dB, far below the gaps between the methods below."""
    ref16 = renderer.render(gravel("reference", reference_samples=16)).linear[..., :3]
    ref32 = renderer.render(gravel("reference", reference_samples=32)).linear[..., :3]
    return ref16, ref32


def test_the_reference_has_converged(ground_truth):
    ref16, ref32 = ground_truth
    _, flip = metrics.flip(ref32, ref16, linear=True)
    assert flip < 0.003, flip  # measured 0.0015, margin 2x


# (method, sampler overrides, minimum PSNR, maximum FLIP): measured PSNR / FLIP on the
# foundation plane against the 32² reference, bound with ~1 dB and ~20% margin.
# hardware trilinear 30.04 / 0.0369 (first measured as 30.0 / 0.038); footprint assembly ×16
# 48.0 / 0.0051; EWA ×16 55.1 / 0.0027 with the pixel-box weight (the Gaussian it replaced:
# 46.9 / 0.0061, 47.1 / 0.0061 reading one level finer; 0.0074 with the box's own variance and
# two levels, 39.9 / 0.0086 before its weights were matched to the footprint's covariance); summed area
# 40.0 / 0.0097; RIP map 34.2 / 0.0177.
METHODS = [
    ("hardware", {}, 29.0, 0.045),
    ("footprint_assembly", {"max_anisotropy": 16}, 46.5, 0.0065),
    ("ewa", {"max_anisotropy": 16}, 54.0, 0.0033),
    ("summed_area", {}, 38.5, 0.012),
    ("ripmap", {}, 33.0, 0.022),
]


@pytest.mark.parametrize("method,extra,min_psnr,max_flip", METHODS, ids=[m[0] for m in METHODS])
def test_methods_against_the_ground_truth(renderer, ground_truth, method, extra, min_psnr, max_flip):
    got = renderer.render(gravel(method, **extra)).linear
    assert np.all(np.isfinite(got))
    psnr = metrics.psnr(ground_truth[1], got[..., :3], linear=True)
    _, flip = metrics.flip(ground_truth[1], got[..., :3], linear=True)
    assert psnr >= min_psnr and flip <= max_flip, f"{method}: {psnr:.2f} dB, FLIP {flip:.4f}"
    assert not metrics.disagreement(flip, psnr), metrics.disagreement(flip, psnr)


def test_footprint_assembly_probe_count_follows_max_anisotropy(renderer, ground_truth):
    """More probes along the major axis approach the ground truth on a grazing plane."""
    psnr = {n: metrics.psnr(ground_truth[1], renderer.render(gravel("footprint_assembly", max_anisotropy=n)).linear[..., :3], linear=True)
            for n in (1, 4, 16)}
    assert psnr[1] < psnr[4] - 3 < psnr[16] - 6, psnr


def test_only_the_resources_a_method_needs_are_made(renderer):
    """A mip chain for the methods that read levels; a RIP-map atlas or a summed-area table
    only for theirs; nothing extra for the reference (it reads level 0)."""
    def made(method):
        st = renderer.render(gravel(method)).stats
        return {r.get("role") for r in st["resources"]}, st["textures_with_mips"]

    roles, mips = made("reference")
    assert mips == [] and not roles & {"ripmap atlas", "summed-area table"}
    roles, mips = made("ripmap")
    assert mips == [] and "ripmap atlas" in roles
    roles, mips = made("summed_area")
    assert mips == [] and "summed-area table" in roles
    roles, mips = made("ewa")
    assert mips == ["gravel"] and not roles & {"ripmap atlas", "summed-area table"}


@pytest.mark.parametrize("method", ["hardware", *SHADER_METHODS, "reference"])
@pytest.mark.parametrize("uvs", ["offset_1e6", "offset_3e38", "scale_1e20"])
def test_edge_on_and_huge_coordinates_give_no_nan(renderer, method, uvs):
    """A quad seen exactly edge-on (zero-area footprints), and coordinates near 1e6, near the
    float limit (where uv × size overflows) and spanning 1e20 tiles: whatever a method shows
    there, it is a finite colour (the sweeps found NaN at 3e38 and black at 1e20 before the
    shader tamed such coordinates)."""
    sc = gravel(method, max_anisotropy=16, reference_samples=2)
    sc["output"].update({"width": 96, "height": 96})
    quad = sc["objects"][0]["mesh"]["quad"]
    move = {"offset_1e6": lambda u: u + 1e6, "offset_3e38": lambda u: u + 3e38, "scale_1e20": lambda u: u * 1e20}[uvs]
    quad["uvs"] = [[move(u), move(v)] for u, v in quad["uvs"]]
    edge_on = copy.deepcopy(sc["objects"][0])
    edge_on["mesh"]["quad"]["corners"] = [[-1, 0.6, 1], [1, 0.6, 1], [1, 0.6, -5], [-1, 0.6, -5]]  # in the eye's plane
    sc["objects"].append(edge_on)
    lin = renderer.render(sc).linear
    assert np.all(np.isfinite(lin)), f"{method}: non-finite pixels"


def test_summed_area_over_a_vast_footprint_is_the_texture_mean(renderer):
    """uv × 1e20 repeats the texture ~1e20 times across the quad: every pixel's footprint
    covers whole tiles, so the mean over it is the texture's mean (linear light)."""
    sc = gravel("summed_area")
    sc["output"].update({"width": 64, "height": 64})
    quad = sc["objects"][0]["mesh"]["quad"]
    quad["uvs"] = [[u * 1e20, v * 1e20] for u, v in quad["uvs"]]
    lin = renderer.render(sc).linear[..., 0]
    tex = metrics.srgb8_to_linear(np.asarray(Image.open(SCENES_DIR / "textures" / "gravel.png").convert("RGB")))[..., 0]
    ground = lin[40:, :]  # the plane fills the lower part of the view
    # The table quantises to 16 bits and tiles are counted in floats: measured within 0.002.
    assert np.abs(ground - tex.mean()).max() < 0.01, (ground.min(), ground.max(), tex.mean())

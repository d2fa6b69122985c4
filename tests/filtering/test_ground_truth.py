"""The NumPy ground truth (py_harness.ground_truth): checked against closed forms, against its
exact axis-aligned twin, against the renderer's texel-exact output, and — where the renderer
has it — against the renderer's own supersampled `reference` method."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from PIL import Image
from skimage import data as skdata

from py_harness.core import metrics
from py_harness.core.paths import SCENES_DIR
from py_harness.core.renderer import RenderError
from py_harness.core.scenes import load_scene
from py_harness.families.filtering import methods
from py_harness.oracles import ground_truth as gt
from support.scenes_lib import texel_exact_scene

W, H = 61, 37


@pytest.fixture(scope="module")
def photo(tmp_path_factory):
    img = np.ascontiguousarray(skdata.astronaut()[60 : 60 + H * 4 : 4, 150 : 150 + W * 4 : 4])
    path = tmp_path_factory.mktemp("gt") / "photo.png"
    Image.fromarray(img).save(path)
    return img, path


def tent_blur(t: np.ndarray) -> np.ndarray:
    """The mean of the bilinear reconstruction over each texel square, clamp to edge: in 1D
    (1/8, 3/4, 1/8), separable."""
    p = np.pad(t, ((1, 1), (1, 1), (0, 0)), mode="edge")
    a = 0.125 * p[:, :-2] + 0.75 * p[:, 1:-1] + 0.125 * p[:, 2:]
    return 0.125 * a[:-2] + 0.75 * a[1:-1] + 0.125 * a[2:]


def test_texel_exact_with_texel_reconstruction_is_the_texture(photo):
    """One texel per pixel and the texture as texel squares: every sample of a pixel reads its
    texel, so the image is the decoded texture (float32 texels: 3e-8 measured)."""
    img, path = photo
    out = gt.render(texel_exact_scene(W, H, {"file": str(path)}), k=4, reconstruction="nearest")
    np.testing.assert_allclose(out[..., :3], metrics.srgb8_to_linear(img), atol=1e-6, rtol=0)
    assert np.all(out[..., 3] == 1.0)


# Max |stratified k=16 − closed form| on the texel-exact photo: measured 1.17e-3 (k=8: 7.2e-3,
# k=32: 3.8e-4 — the error falls as the samples double); bound 2x.
TENT_K16_ATOL = 2.5e-3


def test_texel_exact_with_bilinear_reconstruction_is_the_tent_blur(photo):
    """With the bilinear reconstruction (the definition), a texel-exact pixel is the mean of
    the tent interpolant over the texel square: the exact box converges there, and the
    stratified estimate approaches it."""
    img, path = photo
    sc = texel_exact_scene(W, H, {"file": str(path)})
    expected = tent_blur(metrics.srgb8_to_linear(img))
    np.testing.assert_allclose(gt.exact_box(sc)[..., :3], expected, atol=1e-6, rtol=0)
    np.testing.assert_allclose(gt.render(sc, k=16)[..., :3], expected, atol=TENT_K16_ATOL, rtol=0)


def test_renderer_shows_the_texels_the_ground_truth_decodes(renderer, photo):
    """The renderer's nearest, texel-exact image is the ground truth's texel reconstruction
    (within the sRGB-decode tolerance of test_texel_exact: lavapipe decodes approximately)."""
    img, path = photo
    sc = texel_exact_scene(W, H, {"file": str(path)})
    res = renderer.render(sc)
    ours = gt.render(sc, k=2, reconstruction="nearest")
    assert np.abs(res.linear[..., :3] - ours[..., :3]).max() <= 3.3e-3


def tilted(sc: dict, mode: str, border: str = "opaque_white") -> dict:
    s = copy.deepcopy(sc)
    s["samplers"]["nearest"].update(address_mode_u=mode, address_mode_v=mode, border_color=border)
    s["objects"][0]["mesh"]["quad"]["uvs"] = [[-0.3, -0.2], [-0.3, 1.7], [1.4, 1.7], [1.4, -0.2]]
    s["objects"][0]["transform"] = {"rotation_euler_deg": [50, 0, 0]}
    s["camera"].update(eye=[0.0, 0.0, 30.0], far=60.0, ortho_height=H * 0.5)
    s["output"]["width"] = 50
    return s


# |stratified k=16 − exact| over a tilted view across seams and borders, every address mode:
# measured max 2.05e-3 (2.30e-3 with the border), mean 6e-5 … 8.5e-5; bounds 2x.
STRATIFIED_VS_EXACT_MAX = 5e-3
STRATIFIED_VS_EXACT_MEAN = 2e-4


@pytest.mark.parametrize("mode", ["repeat", "mirror_repeat", "clamp_to_edge", "clamp_to_border"])
def test_stratified_agrees_with_exact_box_in_every_address_mode(photo, mode):
    """Two independent computations of the same ground truth — stratified ray casting and the
    closed-form box integral — agree across tile seams and the border."""
    _, path = photo
    sc = tilted(texel_exact_scene(W, H, {"file": str(path)}), mode)
    e = gt.exact_box(sc)
    d = np.abs(gt.render(sc, k=16) - e)
    assert d.max() <= STRATIFIED_VS_EXACT_MAX and d.mean() <= STRATIFIED_VS_EXACT_MEAN, (d.max(), d.mean())
    if mode == "clamp_to_border":  # the border really shows (opaque white), so it is tested
        assert (e[..., :3] > 0.99).all(-1).mean() > 0.05


# The uv_gradient seen through a rotated, scaled, offset transform (2 texels per pixel):
# measured max 2.45e-3, mean 9.9e-4 (the ramp's 8-bit texels — box mean against centre value —
# and the rgba16float target); bound 2x. With the rotation's sign flipped: max 0.39, mean 0.20.
GRADIENT_ATOL = 5e-3


def test_uv_transform_and_procedurals_match_the_renderer(renderer):
    """The material's UV transform (offset · rotation · scale) and the procedural uv_gradient:
    in an orthographic view a ramp's box mean is its centre value, so the renderer's bilinear
    image equals the ground truth; the test fails for the wrong rotation sign."""
    sc = texel_exact_scene(64, 64, {"procedural": {"uv_gradient": {"size": [256, 256]}}})
    sc["samplers"]["nearest"].update(mag_filter="linear", min_filter="linear")
    tr = {"offset": [0.3, 0.2], "rotation": 0.4, "scale": [0.5, 0.5]}
    sc["materials"]["m"]["base_color_texture"]["transform"] = tr
    res = renderer.render(sc)
    ours = gt.render(sc, k=8)
    d = np.abs(res.linear[..., :2] - ours[..., :2]).max()
    assert d <= GRADIENT_ATOL, d
    wrong = copy.deepcopy(sc)
    wrong["materials"]["m"]["base_color_texture"]["transform"] = {**tr, "rotation": -0.4}
    assert np.abs(res.linear[..., :2] - gt.render(wrong, k=2)[..., :2]).max() > 0.05


def test_procedural_texels_match_the_renderer(renderer):
    """Checker, grid and value noise texels as the renderer generates them (one texel per
    pixel, nearest): identical 8-bit values."""
    for proc in ({"checker": {"size": [45, 27], "cell": 5, "color_a": [1, 0.5, 0.25, 1]}},
                 {"grid": {"size": [40, 24], "cell": 8, "line_width": 2}},
                 {"value_noise": {"size": [48, 32], "cell": 16, "octaves": 3, "seed": 7}}):
        w, h = next(iter(proc.values()))["size"]
        res = renderer.render(texel_exact_scene(w, h, {"procedural": proc}))
        ours = gt.procedural_texels(proc)
        assert np.abs(res.srgb[..., :3].astype(int) - metrics.linear_to_srgb8(ours[..., :3] / 255.0).astype(int)).max() <= 1, proc


def test_convergence_shrinks_as_k_doubles(photo):
    """Doubling k shrinks the change (FLIP between successive estimates). What resolves() makes
    of the last change is tested in test_ground_truth_units.py."""
    _, path = photo
    sc = tilted(texel_exact_scene(W, H, {"file": str(path)}), "repeat")
    conv = gt.convergence(sc, base_dir=".", ks=(2, 4, 8))
    f = [s["flip"] for s in conv["steps"]]
    assert f[1] < f[0], f


def test_unsupported_scenes_say_why():
    sc = load_scene(SCENES_DIR / "filtering" / "cylinder_brick.json")
    with pytest.raises(gt.Unsupported, match="cylinder"):
        gt.model_of(sc, SCENES_DIR / "filtering")


# Agreement of the renderer's `reference` (16×16 stratified samples per pixel) with the NumPy
# ground truth (16×16 jittered samples, another seed and pattern) on the foundation plane,
# over every 8th row (48 of 384: the NumPy side's cost): the requirement is PSNR > 40 dB.
# Measured: see README (filtering); the threshold is that requirement.
REFERENCE_PSNR_DB = 40.0
REFERENCE_ROWS = slice(0, 384, 8)


def test_reference_method_agrees_with_numpy_ground_truth(renderer):
    """Skips only when the renderer rejects the method as unknown (a renderer from before the
    shader methods)."""
    sc = load_scene(SCENES_DIR / "gravel_plane.json")
    ref = methods.reference(16)
    try:
        res = renderer.render(methods.apply(sc, ref), base_dir=SCENES_DIR)
    except RenderError as e:
        if methods.unknown_method_error("\n".join(e.stderr_lines)):
            pytest.skip("the renderer rejects the 'reference' method: " + "; ".join(e.stderr_lines))
        raise
    rows = list(range(384))[REFERENCE_ROWS]
    ours = gt.render(sc, base_dir=SCENES_DIR, k=16, rows=rows)
    theirs = res.linear[rows].astype(np.float64)
    assert np.all(np.isfinite(theirs))
    p = metrics.psnr(ours, theirs, linear=True)
    print(f"reference vs NumPy ground truth on {len(rows)} rows of gravel_plane: PSNR {p:.2f} dB")
    assert p > REFERENCE_PSNR_DB, f"PSNR {p:.2f} dB"

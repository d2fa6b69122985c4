"""The bare-driver baseline's pure parts (py_harness/oracles/bare_plane.py): its view-projection
matrix against the closed-form oracle's camera (py_harness/oracles/analytic.py, another route
to the same pixels) and WebGPU's 0..1 depth, its mip chain against the sRGB curve and a 2×2
mean written out texel by texel, and its command line. The frame loop itself needs wgpu-native
and a Vulkan adapter (the bench family runs it); milliseconds each, so that mutation testing
(docs/mutation-testing.md) can run them per mutant."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image

from py_harness.oracles import analytic
from py_harness.oracles import bare_plane as bp


def _clip(points) -> np.ndarray:
    p = np.concatenate([np.asarray(points, float), np.ones((len(points), 1))], -1)
    return p @ bp.view_proj().T


def test_view_proj_draws_the_pixels_of_the_scene_cameras():
    cam = analytic.Camera(eye=bp.EYE.astype(float), target=bp.TARGET.astype(float), up=bp.UP.astype(float),
                          fov_y_deg=bp.FOV_Y_DEG)
    rng = np.random.default_rng(4)
    pts = rng.uniform([-2, 0, -30], [2, 0.3, 2], size=(40, 3))
    pts = np.concatenate([pts, np.asarray(bp.CORNERS, float)])
    px, z = cam.project(pts, bp.SIZE, bp.SIZE)
    clip = _clip(pts)
    ndc = clip[:, :3] / clip[:, 3:]
    np.testing.assert_allclose(clip[:, 3], z, rtol=1e-12)  # w is the view depth
    ok = z > 0  # in front of the eye
    np.testing.assert_allclose((ndc[ok, 0] + 1) / 2 * bp.SIZE, px[ok, 0], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose((1 - ndc[ok, 1]) / 2 * bp.SIZE, px[ok, 1], rtol=1e-9, atol=1e-9)
    # WebGPU's depth: 0 at the near plane, 1 at the far one, far·(z − near) / (z·(far − near)) between
    want = bp.FAR * (z - bp.NEAR) / (z * (bp.FAR - bp.NEAR))
    np.testing.assert_allclose(ndc[:, 2], want, rtol=1e-9, atol=1e-12)


def test_view_proj_near_far_and_the_edges_of_the_view():
    fwd = (bp.TARGET - bp.EYE) / np.linalg.norm(bp.TARGET - bp.EYE)
    clip = _clip([bp.EYE + bp.NEAR * fwd, bp.EYE + bp.FAR * fwd, bp.TARGET])
    ndc = clip[:, :3] / clip[:, 3:]
    np.testing.assert_allclose(ndc[:, 2], [0.0, 1.0, ndc[2, 2]], atol=1e-12)
    np.testing.assert_allclose(ndc[:, :2], 0.0, atol=1e-12)  # the view's axis is the image's centre
    # a point at half the vertical field of view above the axis is on the top edge (y = 1)
    cam = analytic.Camera(eye=bp.EYE.astype(float), target=bp.TARGET.astype(float), up=bp.UP.astype(float))
    r, u, f = cam.basis()
    t = math.tan(math.radians(bp.FOV_Y_DEG) / 2)
    clip = _clip([bp.EYE + 5 * (f + t * u), bp.EYE + 5 * (f + t * r), bp.EYE + 5 * (f - t * u)])
    ndc = clip[:, :2] / clip[:, 3:]
    np.testing.assert_allclose(ndc, [[0, 1], [1, 0], [0, -1]], atol=1e-12)  # square image: the same to the right


def _srgb_to_linear(c: float) -> float:
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _linear_to_srgb(c: float) -> float:
    return c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def test_mip_levels_are_linear_light_box_means_encoded_in_srgb(tmp_path):
    rng = np.random.default_rng(6)
    img = rng.integers(0, 256, size=(4, 4, 4), dtype=np.uint8)
    img[0, 0] = [0, 10, 255, 7]  # both pieces of the sRGB curve, an alpha far from its colour
    path = tmp_path / "t.png"
    Image.fromarray(img, "RGBA").save(path)
    levels = bp.mip_levels(path)
    assert [lv.shape for lv in levels] == [(4, 4, 4), (2, 2, 4), (1, 1, 4)]
    assert all(lv.dtype == np.uint8 for lv in levels)
    np.testing.assert_array_equal(levels[0], img)
    lin = [[[_srgb_to_linear(c / 255) for c in px[:3]] + [px[3] / 255] for px in row] for row in img]
    for n, level in ((2, levels[1]), (1, levels[2])):
        s = 4 // n
        for y in range(n):
            for x in range(n):
                block = [lin[y * s + j][x * s + i] for j in range(s) for i in range(s)]
                mean = [sum(p[c] for p in block) / len(block) for c in range(4)]
                want = [round(_linear_to_srgb(m) * 255) for m in mean[:3]] + [round(mean[3] * 255)]
                np.testing.assert_allclose(level[y, x].astype(int), want, atol=0)


def test_mip_levels_of_a_grey_image_with_no_alpha_and_of_one_texel(tmp_path):
    Image.fromarray(np.full((2, 2), 200, np.uint8), "L").save(tmp_path / "g.png")
    levels = bp.mip_levels(tmp_path / "g.png")
    assert len(levels) == 2
    np.testing.assert_array_equal(levels[1], [[[200, 200, 200, 255]]])  # a constant survives the round trip
    Image.fromarray(np.array([[[1, 2, 3, 4]]], np.uint8), "RGBA").save(tmp_path / "one.png")
    levels = bp.mip_levels(tmp_path / "one.png")
    assert len(levels) == 1
    np.testing.assert_array_equal(levels[0], [[[1, 2, 3, 4]]])


def test_main_prints_the_runs_json_and_reads_the_frame_count(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(bp, "run", lambda frames: calls.append(frames) or {"frames": frames, "median_frame_ms": 1.5})
    assert bp.main(["--frames", "3"]) == 0
    assert bp.main([]) == 0
    assert calls == [3, 20]
    out = capsys.readouterr().out.splitlines()
    assert [json.loads(line) for line in out] == [{"frames": 3, "median_frame_ms": 1.5}, {"frames": 20, "median_frame_ms": 1.5}]
    with pytest.raises(SystemExit):
        bp.main(["--help"])
    assert "The bare-driver baseline" in capsys.readouterr().out  # the module's description

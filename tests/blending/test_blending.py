"""Blending end to end: every blend equation (operation and factors) against NumPy, back-to-front
transparency whatever the scene order, and a scene without blending as one main pass."""

from __future__ import annotations

import numpy as np

from py_harness.families.multipass import scenes as mp
from support.checks import pass_names


def test_every_blend_operation_and_factor_matches_numpy(renderer):
    vocab = renderer.info()["vocabulary"]
    cases = mp.blend_cases(vocab["blend_operation"], vocab["blend_factor"])
    assert {c["operation"] for c, _ in cases} == set(vocab["blend_operation"])
    assert {c.get("src_factor") for c, _ in cases} | {c.get("dst_factor") for c, _ in cases} >= set(vocab["blend_factor"])
    scene, centres = mp.blend_scene(cases)
    res = renderer.render(scene)
    assert pass_names(res.stats) == ["main", "blend"]
    worst, wrong = 0.0, []
    for (color, alpha), (y, x) in zip(cases, centres):
        expected = mp.expected_blend(color, alpha)
        err = float(np.max(np.abs(res.linear[y, x] - expected)))
        worst = max(worst, err)
        # Measured at most 0.98e-3, one f16 step below 1 (the GPU and NumPy round the f16
        # result apart); a wrong factor or operation is off by 0.05 or more.
        if err > 1.5e-3:
            wrong.append((color, alpha, expected.tolist(), res.linear[y, x].tolist()))
    assert not wrong, wrong


def test_transparency_is_drawn_back_to_front_whatever_the_scene_order(renderer):
    images = [renderer.render(mp.transparency_scene(order)).linear for order in ([0.3, 0.6, 0.9], [0.9, 0.3, 0.6], [0.6, 0.9, 0.3])]
    np.testing.assert_allclose(images[0][8, 8, :3], mp.expected_transparency(), atol=1e-3)
    for img in images[1:]:
        assert np.array_equal(img, images[0])


def test_a_scene_without_the_new_features_is_one_main_pass(renderer):
    scene, _ = mp.blend_scene([({"operation": "add"}, {"operation": "add"})])
    for m in scene["materials"].values():
        m.pop("blend", None)
    st = renderer.render(scene).stats
    assert pass_names(st) == ["main"]
    assert [r["label"] for r in st["resources"] if r["kind"] == "texture"] == ["colour target", "depth target"]
    assert "targets" not in st["passes"][0] or st["passes"][0]["targets"] == ["colour target", "depth target"]

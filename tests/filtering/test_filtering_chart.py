"""`python -m py_harness chart filtering`: its method list comes from the renderer, its Pareto
front is right, and a quick run writes the chart, the sheet, the CSV and the JSON."""

from __future__ import annotations

import csv
import json

from py_harness.core import charts
from py_harness.families.filtering import chart as filtering
from py_harness.families.filtering import methods


def test_every_method_the_renderer_knows_is_charted(renderer):
    vocab = methods.vocabulary(renderer)
    charted = {m.method for m in methods.METHODS}
    assert set(methods.known_methods(vocab)) <= charted, "a sampler method the charts do not show"
    recon = {m.reconstruction for m in methods.reconstruction_methods(vocab)}
    assert recon == set(vocab.get("reconstruction", [])) - {"bilinear"}


def test_a_method_keeps_the_scene_samplers_wrap_bias_and_border():
    sc = {"samplers": {"s": {"address_mode_u": "mirror_repeat", "border_color": "opaque_white", "lod_bias": 1.5,
                             "mag_filter": "nearest"}},
          "materials": {"m": {"base_color_texture": {"texture": "t", "sampler": "s"}}},
          "objects": [{"material": "m", "mesh": {"plane": {}}}]}
    hw = methods.apply(sc, methods.by_label("aniso-8"))["samplers"]["s"]
    assert hw["address_mode_u"] == "mirror_repeat" and hw["border_color"] == "opaque_white" and hw["lod_bias"] == 1.5
    assert hw["max_anisotropy"] == 8 and hw["mag_filter"] == "linear" and "method" not in hw
    fa = methods.apply(sc, methods.by_label("fa-4"))["samplers"]["s"]
    assert fa["method"] == "footprint_assembly" and fa["max_anisotropy"] == 4
    assert methods.apply(sc, methods.reference(32))["samplers"]["s"]["reference_samples"] == 32


def test_pareto_front():
    pts = [(1.0, 0.5), (2.0, 0.4), (2.0, 0.3), (3.0, 0.6), (4.0, 0.1), (0.5, 0.9)]
    assert charts.pareto_front(pts) == [5, 0, 2, 4]


def test_chart_points_carry_their_cost_and_the_frame_dominated_are_marked():
    """ns per output pixel from the frame time, what each method reads, and the mark on a time
    that is within FRAME_DOMINATED_RATIO of nearest's (the frame's cost, not the filter's)."""
    rows = [{"label": "nearest", "time_ms": 1.0}, {"label": "trilinear", "time_ms": 1.2},
            {"label": "ewa", "time_ms": 4.0}]
    filtering.mark_costs(rows, 1000, {m.label: m.taps for m in methods.METHODS})
    assert [r["ns_per_pixel"] for r in rows] == [1000.0, 1200.0, 4000.0]
    assert [bool(r["time_dominated_by"]) for r in rows] == [False, True, False]
    assert rows[2]["taps"] and all(m.taps for m in methods.METHODS)
    assert filtering.point_label(rows[1]).endswith(filtering.DOMINATED_MARK)
    assert filtering.DOMINATED_MARK not in filtering.point_label(rows[2])


def test_quick_chart_writes_its_outputs(tmp_path, baseline):
    opts = filtering.Options.make(tmp_path, True, scenes=["magnified_photo"], methods=["bilinear", "trilinear", "fa-4"])
    summary = filtering.run(opts)
    res = summary["scenes"][0]
    assert {m["label"] for m in res["methods"]} <= {"bilinear", "trilinear", "fa-4"}
    assert res["ground_truth"]["kind"] == "numpy" and len(res["ground_truth"]["convergence"]) == 1
    for m in res["methods"]:
        assert m["nan"] == 0 and m["inf"] == 0 and 0 <= m["flip"] < 0.1
        assert (tmp_path / m["png"]).is_file() and (tmp_path / m["error_map"]).is_file()
        assert m["taps"] and m["ns_per_pixel"] > 0 and m["pareto"] == (m["label"] in res["pareto_front"])
    assert (tmp_path / "magnified_photo.png").is_file() and (tmp_path / "magnified_photo_methods.png").is_file()
    rows = list(csv.DictReader(open(tmp_path / "filtering.csv")))
    assert len(rows) == len(res["methods"])
    assert json.loads((tmp_path / "filtering.json").read_text())["scenes"][0]["convergence_check"]["smallest_gap"] is not None
    # each charted method's point held to its own baseline (FLIP ≤ 1.5× + 0.002, PSNR at most 1 dB lower)
    baseline("filtering_chart.quick", {m["label"]: {res["scene"]: {"flip": m["flip"], "psnr": m["psnr"]}} for m in res["methods"]},
             command="python -m pytest tests/filtering/test_filtering_chart.py --bless")


def test_an_unknown_method_is_recognised_as_such(renderer):
    """The skip of the reference-agreement test relies on this: the renderer's answer to a
    sampler method it does not know is recognised (and other bad input is not)."""
    import pytest

    from py_harness.core.paths import SCENES_DIR
    from py_harness.core.renderer import RenderError
    from py_harness.core.scenes import load_scene

    sc = load_scene(SCENES_DIR / "gravel_plane.json")
    sc["samplers"]["trilinear"]["method"] = "no_such_method"
    with pytest.raises(RenderError) as e:
        renderer.render(sc, base_dir=SCENES_DIR)
    assert methods.unknown_method_error("\n".join(e.value.stderr_lines)), e.value.stderr_lines
    sc["samplers"]["trilinear"]["method"] = "hardware"
    sc["samplers"]["trilinear"]["mag_filter"] = "cubic"
    with pytest.raises(RenderError) as e:
        renderer.render(sc, base_dir=SCENES_DIR)
    assert not methods.unknown_method_error("\n".join(e.value.stderr_lines))

"""SMAA at each of SMAA.hlsl's presets (`{"method": "smaa", "preset": ...}`): each preset's
edge threshold, search reach and diagonal patterns, measured on the three scenes made to show
them, so that a preset built with another's settings fails.

The scenes (`scenes/antialiasing/`): `faint_edges` (grey squares 0.08, 0.12 and 0.2 above the
background's luma), `long_edges` (bars at 0.8° and 2°: staircases of 72- and 29-pixel steps) and
`diagonal_edges` (squares at 30°, 40° and 45°). Regions are their thirds (columns) or halves
(rows); FLIP is against 8×8 supersampling, as in the chart. Measured on lavapipe (llvmpipe,
LLVM 15); every band below sits halfway between the measured values of neighbouring presets."""

from __future__ import annotations

import json

import numpy as np
import pytest

from py_harness.core import metrics
from py_harness.core.scenes import load_scene, variant
from py_harness.families import antialiasing

PRESETS = ("low", "medium", "high", "ultra")
# SMAA.hlsl's SMAA_THRESHOLD per preset, and whether it has diagonal (and corner) detection.
THRESHOLD = {"low": 0.15, "medium": 0.1, "high": 0.1, "ultra": 0.05}
DIAGONALS = {"low": False, "medium": False, "high": True, "ultra": True}
# FLIP of the 0.8° bar relative to none's, per preset: measured low 0.935, medium 0.839, high
# 0.578, ultra 0.404 (each preset's search reaches twice as far as the one before: 4, 8, 16, 32
# steps of two pixels). Each band's ends are the midpoints to its neighbours.
REACH_BAND = {"low": (0.887, 1.0), "medium": (0.71, 0.887), "high": (0.49, 0.71), "ultra": (0.0, 0.49)}

cols = lambda k: (slice(None), slice(86 * k, 86 * k + 85))  # noqa: E731
REGIONS = {
    "faint_edges": {0.08: cols(0), 0.12: cols(1), 0.2: cols(2)},
    "long_edges": {"0.8°": (slice(0, 48), slice(None)), "2°": (slice(48, 96), slice(None))},
    "diagonal_edges": {"30°": cols(0), "40°": cols(1), "45°": cols(2)},
}


@pytest.fixture(scope="module")
def measured(renderer):
    """Per scene and region: none's mean FLIP, and per preset its mean FLIP and the pixels it
    changes by more than 1/255 from none's image."""
    out = {}
    for name, regions in REGIONS.items():
        sc = load_scene(antialiasing.AA_DIR / f"{name}.json")
        render = lambda s: renderer.render(antialiasing.with_aa(sc, s), base_dir=antialiasing.AA_DIR).linear  # noqa: E731
        ref, none = render(antialiasing.reference_setting()), render({"method": "none"})
        f_none = metrics.flip(ref, none, linear=True)[0]
        per = {p: render({"method": "smaa", "preset": p}) for p in PRESETS}
        f = {p: metrics.flip(ref, im, linear=True)[0] for p, im in per.items()}
        out[name] = {rk: {"none": float(f_none[rg].mean()),
                          **{p: (float(f[p][rg].mean()), int(np.count_nonzero(np.abs(per[p] - none)[rg].max(-1) > 1 / 255)))
                             for p in PRESETS}}
                     for rk, rg in regions.items()}
    return out


@pytest.mark.parametrize("preset", PRESETS)
def test_the_preset_finds_the_edges_its_threshold_allows(measured, preset):
    # Measured: a square above the threshold has 213–253 pixels changed and 0.23–0.26 of
    # none's FLIP; one below it no pixel changed (low misses +0.12, medium and high +0.08).
    # Asserted: above 150 pixels and below 0.4 of none; below, exactly none.
    for contrast, row in measured["faint_edges"].items():
        flip, changed = row[preset]
        if contrast > THRESHOLD[preset]:
            assert changed > 150 and flip < 0.4 * row["none"], (preset, contrast, row)
        else:
            assert changed == 0, (preset, contrast, row)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_preset_follows_a_long_staircase_as_far_as_its_search_reaches(measured, preset):
    row = measured["long_edges"]["0.8°"]
    lo, hi = REACH_BAND[preset]
    assert lo < row[preset][0] / row["none"] < hi, (preset, {p: row[p][0] / row["none"] for p in PRESETS})
    # The 2° bar's 29-pixel steps are within high's reach: ultra gains nothing more (measured
    # both 0.194 of none, the same image), and every preset removes error.
    short = measured["long_edges"]["2°"]
    assert short[preset][0] < 0.8 * short["none"], (preset, short)
    if preset == "ultra":
        assert short["ultra"][0] == pytest.approx(short["high"][0], rel=0.02), short


@pytest.mark.parametrize("preset", PRESETS)
def test_the_preset_has_diagonal_patterns_where_the_reference_does(measured, preset):
    # At 40°: measured 0.611 of none's FLIP with the diagonal patterns (high, ultra), 0.857
    # without (low, medium). Asserted on either side of 0.73.
    row = measured["diagonal_edges"]["40°"]
    ratio = row[preset][0] / row["none"]
    assert (ratio < 0.73) == DIAGONALS[preset], (preset, ratio)


def test_the_preset_is_echoed_in_the_stats_and_the_default_is_high(renderer):
    sc = variant(load_scene(antialiasing.AA_DIR / "faint_edges.json"), {"/output/width": 64, "/output/height": 32})
    for setting in ({"method": "smaa", "preset": "low"}, {"method": "smaa", "preset": "ultra"}):
        assert renderer.render(antialiasing.with_aa(sc, setting), base_dir=antialiasing.AA_DIR).stats["antialiasing"] == setting
    # high is the default: it renders what {"method": "smaa"} renders, and its stats say "smaa" alone as before presets
    plain = renderer.render(antialiasing.with_aa(sc, {"method": "smaa"}), base_dir=antialiasing.AA_DIR)
    high = renderer.render(antialiasing.with_aa(sc, {"method": "smaa", "preset": "high"}), base_dir=antialiasing.AA_DIR)
    assert np.array_equal(plain.linear, high.linear) and high.stats["antialiasing"] == {"method": "smaa"}


def test_a_bad_preset_exits_2_with_the_json_pointer(renderer, tmp_path):
    base = load_scene(antialiasing.AA_DIR / "faint_edges.json")
    for setting, says in (({"method": "smaa", "preset": "extreme"}, "unknown variant `extreme`"),
                          ({"method": "mlaa", "preset": "low"}, "unknown field `preset`")):
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(antialiasing.with_aa(base, setting)))
        cp = renderer.run_raw(["render", path, "-o", tmp_path / "o.png"])
        assert cp.returncode == 2 and f"{path}: /output/antialiasing: " in cp.stderr and says in cp.stderr, cp.stderr
        assert "panicked" not in cp.stderr and not (tmp_path / "o.png").exists()

"""The metrics and the baseline rule on closed-form inputs (no renderer): what each returns on
images whose error is known, the cross-check that catches a broken metric, and each way a
measurement departs from its baseline. The mutation run (scripts/mutants.sh) uses this file
as the oracle for py_harness/core/metrics.py and py_harness/core/baselines.py."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from py_harness.core import baselines, metrics


def test_srgb_formulas_known_values():
    # IEC 61966-2-1 reference points
    assert metrics.linear_to_srgb(0.5) == pytest.approx(0.7353569830524495, abs=1e-12)
    assert metrics.srgb_to_linear(0.5) == pytest.approx(0.21404114048223255, abs=1e-12)
    assert metrics.linear_to_srgb(0.002) == pytest.approx(12.92 * 0.002)
    assert metrics.srgb_to_linear(0.04) == pytest.approx(0.04 / 12.92)
    x = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(metrics.srgb_to_linear(metrics.linear_to_srgb(x)), x, atol=1e-12)


def test_srgb8_round_trip_every_level():
    levels = np.arange(256, dtype=np.uint8).reshape(16, 16, 1).repeat(4, axis=2)
    back = metrics.linear_to_srgb8(metrics.srgb8_to_linear(levels))
    np.testing.assert_array_equal(back, levels)


def test_metrics_identical_and_different(rng):
    a = rng.integers(0, 256, size=(32, 40, 3), dtype=np.uint8)
    assert metrics.psnr(a, a) == float("inf")
    assert metrics.ssim(a, a) == pytest.approx(1.0)
    _, f = metrics.flip(a, a)
    assert f == pytest.approx(0.0, abs=1e-7)
    b = np.clip(a.astype(int) + rng.integers(-20, 21, size=a.shape), 0, 255).astype(np.uint8)
    assert 15 < metrics.psnr(a, b) < 40
    assert metrics.ssim(a, b) < 0.99
    emap, f2 = metrics.flip(a, b)
    assert emap.shape == a.shape[:2] and f2 > 0.01


def test_mse_and_psnr_of_a_known_offset():
    a = np.zeros((4, 5, 3), np.uint8)
    b = np.full((4, 5, 3), 51, np.uint8)  # 0.2 everywhere: MSE 0.04, PSNR 10·log10(25)
    assert metrics.mse(a, b) == pytest.approx(0.04, rel=1e-6)
    assert metrics.psnr(a, b) == pytest.approx(10 * math.log10(25), rel=1e-6)
    assert metrics.psnr(a, a) == math.inf
    c = b.copy()
    c[0, 0, 0] = 0  # one channel of one pixel back: MSE falls by 0.04/60
    assert metrics.mse(a, c) == pytest.approx(0.04 * 59 / 60, rel=1e-5)


def test_psnr_of_linear_images_is_taken_in_srgb():
    lin = np.full((3, 3, 3), 0.5)
    assert metrics.psnr(lin, lin * 0 + metrics.srgb_to_linear(0.7353569830524495 - 0.1), linear=True) == \
        pytest.approx(20.0, abs=1e-4)


def test_as_srgb_float_takes_grey_uint8_float_and_linear():
    g = np.array([[0, 255]], np.uint8)
    np.testing.assert_allclose(metrics.as_srgb_float(g), [[[0, 0, 0], [1, 1, 1]]])
    rgba = np.array([[[0.5, 0.25, 2.0, 0.1]]])
    np.testing.assert_allclose(metrics.as_srgb_float(rgba), [[[0.5, 0.25, 1.0]]])
    np.testing.assert_allclose(metrics.as_srgb_float(rgba, linear=True)[0, 0, 0], 0.7353569830524495, rtol=1e-6)
    assert metrics.as_srgb_float(rgba).dtype == np.float32 and metrics.as_srgb_float(rgba).shape == (1, 1, 3)


def test_alpha_is_kept_linear_in_the_8_bit_conversions():
    px = np.array([[[0.5, 0.5, 0.5, 0.5]]])
    s8 = metrics.linear_to_srgb8(px)
    assert s8[0, 0, 3] == 128 and s8[0, 0, 0] == 188
    back = metrics.srgb8_to_linear(s8)
    assert back[0, 0, 3] == pytest.approx(128 / 255) and back[0, 0, 0] == pytest.approx(0.5, abs=3e-3)
    # a grey image (H×W) four texels wide has no alpha: every texel is decoded
    grey = metrics.srgb8_to_linear(np.full((2, 4), 128, np.uint8))
    np.testing.assert_allclose(grey, metrics.srgb_to_linear(128 / 255))


def test_flip_rises_with_the_error_and_ssim_falls(rng):
    a = rng.integers(0, 256, size=(24, 24, 3), dtype=np.uint8)
    errs = []
    for amp in (4, 16, 64):
        b = np.clip(a.astype(int) + rng.integers(-amp, amp + 1, size=a.shape), 0, 255).astype(np.uint8)
        emap, f = metrics.flip(a, b)
        assert emap.shape == (24, 24) and emap.dtype == np.float32
        assert f == pytest.approx(float(emap.mean()), rel=1e-4)
        errs.append((f, metrics.ssim(a, b), metrics.psnr(a, b)))
    assert errs[0][0] < errs[1][0] < errs[2][0]
    assert errs[0][1] > errs[1][1] > errs[2][1]
    assert not any(metrics.disagreement(f, p) for f, _, p in errs)
    with pytest.raises(ValueError):
        metrics.flip(a, a[:-1])


def test_all_metrics_has_each_metric():
    a = np.zeros((8, 8, 3), np.uint8)
    b = a.copy()
    b[2, 3] = 255
    m = metrics.all_metrics(a, b)
    assert m["max_abs"] == 1.0 and m["psnr"] == pytest.approx(metrics.psnr(a, b)) and m["flip"] > 0
    assert m["ssim"] == pytest.approx(metrics.ssim(a, b)) and m["ssim"] < 1


def test_every_metric_reads_linear_images_through_the_srgb_curve(rng):
    """``linear=True`` is passed through to each metric: a linear image is scored as its sRGB
    encoding (and differently from the same floats read as sRGB)."""
    ref, tst = rng.random((12, 10, 3)) ** 2, rng.random((12, 10, 3)) ** 2
    enc_ref, enc_tst = metrics.linear_to_srgb(ref), metrics.linear_to_srgb(tst)
    for name, f in (("flip", lambda a, b, **k: metrics.flip(a, b, **k)[1]), ("mse", metrics.mse),
                    ("psnr", metrics.psnr), ("ssim", metrics.ssim)):
        got = f(ref, tst, linear=True)
        assert got == pytest.approx(f(enc_ref, enc_tst), rel=1e-5), name
        assert got != pytest.approx(f(ref, tst), rel=1e-3), name
    every = metrics.all_metrics(ref, tst, linear=True)
    assert every == pytest.approx(metrics.all_metrics(enc_ref, enc_tst), rel=1e-5)
    assert every["max_abs"] == pytest.approx(np.abs(enc_ref - enc_tst).max(), rel=1e-5)


@pytest.mark.parametrize("shape,win", [((6, 9), 5), ((4, 10), 3), ((10, 5), 5), ((20, 30), 7)])
def test_ssim_takes_the_largest_odd_window_up_to_7_that_fits(rng, shape, win):
    from skimage.metrics import structural_similarity

    a, b = rng.random(shape + (3,)), rng.random(shape + (3,))
    want = structural_similarity(metrics.as_srgb_float(a).astype(np.float64), metrics.as_srgb_float(b).astype(np.float64),
                                 channel_axis=-1, data_range=1.0, win_size=win)
    assert metrics.ssim(a, b) == pytest.approx(want, rel=1e-9)


def test_as_srgb_float_is_float32_rgb_in_0_1_and_flip_names_a_shape_mismatch():
    assert metrics.as_srgb_float(np.zeros((2, 2, 4), np.uint8)).dtype == np.float32
    np.testing.assert_array_equal(metrics.as_srgb_float(np.array([[[-0.5, 0.5, 1.5]]])), [[[0.0, 0.5, 1.0]]])
    with pytest.raises(ValueError, match="shape mismatch"):
        metrics.flip(np.zeros((4, 4, 3)), np.zeros((4, 5, 3)))


@pytest.mark.parametrize("flip,psnr,bad", [
    (0.0, 30.0, True), (5e-5, 44.9, True), (2e-4, 30.0, False), (0.0, 45.0, False), (0.0, math.inf, False),
    (1e-3, math.inf, True), (math.nan, 20.0, False), (0.0, math.nan, False), (None, 10.0, False),
    (0.01, None, False), (metrics.AGREE_FLIP_MIN, 30.0, False)])
def test_disagreement_of_flip_and_psnr(flip, psnr, bad):
    assert bool(metrics.disagreement(flip, psnr)) == bad


def test_finite_report_counts_nan_and_inf():
    x = np.array([0.0, np.nan, np.inf, -np.inf, np.nan, 1.0])
    assert metrics.finite_report(x) == {"nan": 2, "inf": 2}


ADAPTER = {"adapter": {"name": "llvmpipe (LLVM 15.0.6, 256 bits)", "driver": "llvmpipe",
                       "driver_info": "Mesa 22.3.6 (LLVM 15.0.6)", "backend": "vulkan"}}


def test_adapter_key_and_match():
    assert baselines.adapter_key(ADAPTER) == "llvmpipe-mesa-22.3.6-llvm-15.0.6"
    assert baselines.adapter_key({"name": "RTX", "driver": "", "driver_info": None}) == "rtx"
    assert baselines.adapter_matches("any", ADAPTER) and baselines.adapter_matches("llvmpipe", ADAPTER)
    assert not baselines.adapter_matches("nvidia", ADAPTER)


def _base(values):
    return {"values": baselines.normalise(values)}


@pytest.mark.parametrize("got,problem", [
    (0.0100, None), (0.0169, None), (0.0171, "> 1.5 × baseline"),  # 1.5 × 0.01 + 0.002 = 0.017
    (0.0054, None), (0.0052, "better than measured before"),  # (0.01 − 0.002) / 1.5 = 0.00533
])
def test_a_flip_is_held_to_its_own_baseline(got, problem):
    b = _base({"m": {"1": {"flip": 0.01, "psnr": 40.0}}})
    out = baselines.compare(b, {"m": {1: {"flip": got, "psnr": 40.0}}})
    assert (problem is None and out == []) or (problem is not None and len(out) == 1 and problem in out[0]), out
    assert all(o.startswith("m [1]: FLIP ") for o in out), out


def test_a_suites_own_errors_are_each_held_and_named():
    """A Tolerance naming other errors (mip generation's RMSE, the shadows' acne) holds each of
    them by the same rule, names the one that moved, and leaves FLIP alone."""
    tol = baselines.Tolerance(ratio=1.3, floor=1e-4, error=("rmse", "acne"))
    b = _base({"k": {2: {"rmse": 0.1, "acne": 0.01, "flip": 0.01}}})
    assert baselines.compare(b, {"k": {2: {"rmse": 0.13, "acne": 0.013, "flip": 0.5}}}, tol) == []
    (p,) = baselines.compare(b, {"k": {2: {"rmse": 0.14, "acne": 0.01}}}, tol)
    assert p.startswith("k [2]: rmse 0.14000 > 1.3 × baseline 0.10000"), p
    (p,) = baselines.compare(b, {"k": {2: {"rmse": 0.1, "acne": 0.005}}}, tol)
    assert p.startswith("k [2]: acne 0.00500 < (baseline 0.01000") and "better than measured" in p, p
    (p,) = baselines.compare(b, {"k": {2: {"rmse": None, "acne": 0.01}}}, tol)
    assert p.startswith("k [2]: rmse None where the baseline has 0.1"), p
    assert baselines.Tolerance(error="rmse").errors() == ("rmse",) and baselines.DEFAULT.errors() == ("flip",)


def test_psnr_may_drop_at_most_the_margin():
    b = _base({"m": {"x": {"flip": 0.01, "psnr": 40.0}}})
    assert baselines.compare(b, {"m": {"x": {"flip": 0.01, "psnr": 39.0}}}) == []
    (p,) = baselines.compare(b, {"m": {"x": {"flip": 0.01, "psnr": 38.9}}})
    assert "PSNR" in p
    inf = _base({"m": {"x": {"flip": 0.0, "psnr": math.inf}}})
    assert inf["values"]["m"]["x"]["psnr"] == baselines.PSNR_CAP
    assert baselines.compare(inf, {"m": {"x": {"flip": 0.0, "psnr": math.inf}}}) == []
    assert len(baselines.compare(inf, {"m": {"x": {"flip": 0.0, "psnr": 60.0}}})) == 1


def test_missing_new_and_failed_points_are_departures():
    b = _base({"m": {"a": {"flip": 0.01, "psnr": 40.0}, "b": {"flip": math.nan, "psnr": math.nan}}})
    assert baselines.compare(b, {"m": {"a": {"flip": 0.01, "psnr": 40.0}, "b": {"flip": math.nan, "psnr": None}}}) == []
    assert "failed or recovered" in baselines.compare(b, {"m": {"a": {"flip": 0.01, "psnr": 40}, "b": {"flip": 0.2, "psnr": 9}}})[0]
    assert "not measured at ['b']" in baselines.compare(b, {"m": {"a": {"flip": 0.01, "psnr": 40.0}}})[0]
    assert any("no baseline for this point" in p for p in
               baselines.compare(b, {"m": {"a": {"flip": 0.01, "psnr": 40}, "b": {"flip": None}, "c": {"flip": 0.1}}}))
    out = baselines.compare(b, {"n": {"a": {"flip": 0.01}}})
    assert any("new method" in p for p in out) and any("baselined but not measured" in p for p in out)


def test_bless_writes_what_check_then_holds(tmp_path, monkeypatch):
    monkeypatch.setattr(baselines, "BASELINE_DIR", tmp_path)
    measured = {"m": {0.5: {"flip": 0.02, "psnr": 35.0}}}
    assert "no baseline" in baselines.check("s", ADAPTER, measured, bless_it=False, command="cmd")[0]
    assert baselines.check("s", ADAPTER, measured, bless_it=True, command="cmd") == []
    doc = json.loads((tmp_path / "llvmpipe-mesa-22.3.6-llvm-15.0.6" / "s.json").read_text())
    assert doc["command"] == "cmd" and doc["adapter"]["driver"] == "llvmpipe" and doc["values"]["m"]["0.5"]["flip"] == 0.02
    assert re.fullmatch(r"[0-9a-f]{40}(\+changes)?", doc["commit"]), doc["commit"]
    assert doc["suite"] == "s" and set(doc["adapter"]) == {"name", "driver", "driver_info", "backend"}
    assert baselines.check("s", ADAPTER, measured, bless_it=False, command="cmd") == []
    assert baselines.check("s", ADAPTER, {"m": {0.5: {"flip": 0.2, "psnr": 35.0}}}, bless_it=False, command="c")


def test_conversions_clip_out_of_range_light_and_alpha():
    assert metrics.linear_to_srgb(-0.5) == 0.0 and metrics.linear_to_srgb(2.0) == pytest.approx(1.0)
    px = metrics.linear_to_srgb8(np.array([[[-1.0, 2.0, 0.0, 1.7], [0.0, 0.0, 0.0, -0.3]]]))
    assert px.dtype == np.uint8 and px.tolist() == [[[0, 255, 0, 255], [0, 0, 0, 0]]]
    assert metrics.linear_to_srgb8(np.array([[0.5, 0.5, 0.5, 0.5]]))[0].tolist() == [188, 188, 188, 188]


def test_every_label_and_point_is_compared_past_a_new_one():
    b = _base({"b": {"x": {"flip": 0.01}, "y": {"flip": 0.01}}})
    out = baselines.compare(b, {"a": {"x": {"flip": 0.01}}, "b": {"w": {"flip": 0.01}, "x": {"flip": 0.01},
                                                                   "y": {"flip": 0.5}}})
    assert any(p.startswith("a:") for p in out) and any("b [w]" in p for p in out) and any("b [y]" in p for p in out)


def test_the_margins_are_inclusive():
    tol = baselines.Tolerance(ratio=2.0, floor=0.25, psnr_drop_db=1.0)
    b = _base({"m": {"x": {"flip": 0.5}}})
    assert baselines.compare(b, {"m": {"x": {"flip": 1.25}}}, tol) == []  # = 2 × 0.5 + 0.25
    assert baselines.compare(b, {"m": {"x": {"flip": 0.125}}}, tol) == []  # = (0.5 − 0.25) / 2
    assert len(baselines.compare(b, {"m": {"x": {"flip": 1.26}}}, tol)) == 1


def test_check_names_the_missing_file_and_uses_the_tolerance(tmp_path, monkeypatch):
    monkeypatch.setattr(baselines, "BASELINE_DIR", baselines.REPO_ROOT / "tests" / "baselines-missing")
    (msg,) = baselines.check("suite.name", ADAPTER, {}, bless_it=False, command="cmd")
    assert "tests/baselines-missing/llvmpipe-mesa-22.3.6-llvm-15.0.6/suite.name.json" in msg and "`cmd`" in msg
    monkeypatch.setattr(baselines, "BASELINE_DIR", tmp_path)
    baselines.check("s", ADAPTER, {"m": {"x": {"flip": 0.5}}}, bless_it=True, command="c")
    loose = baselines.Tolerance(ratio=10.0, floor=0.0)
    assert baselines.check("s", ADAPTER, {"m": {"x": {"flip": 4.0}}}, bless_it=False, command="c", tol=loose) == []
    assert baselines.adapter_key({}) == "unknown"

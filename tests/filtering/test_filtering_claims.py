"""The filtering claims of docs/claims.json, each side measured in one run against the ground
truth on every filtering scene (at the quick chart's scale, 1/3): the NumPy ground truth
(:mod:`py_harness.oracles.ground_truth`, 8² samples per pixel) where the scene is planar; on
``cylinder_brick`` (a cylinder, which the NumPy oracle does not model) the renderer's own
reference at 32² samples, the only ground truth there is. Every image's FLIP is cross-checked
with its PSNR (:func:`py_harness.core.metrics.disagreement`)."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.core import metrics
from py_harness.core.scenes import load_scene
from py_harness.families.filtering import chart, methods
from py_harness.oracles import ground_truth

SCALE = 1 / 3
GT_K = 8  # orders every pair asserted here as 16² does (measured), at a quarter of the time
LABELS = ["trilinear", "aniso-16", "fa-16", "ewa", "summed_area", "ripmap"]
MAGNIFIED = {"magnified_photo"}  # every other filtering scene minifies
EWA_FLIP_BOUND = 1.05  # EWA's FLIP as a multiple of footprint assembly ×16's, at most


@pytest.fixture(scope="module")
def measured(renderer):
    """{scene: {label: (FLIP, PSNR, finite)}} against each scene's ground truth."""
    out = {}
    for f in chart.scene_files():
        sc = chart.scaled(load_scene(f), SCALE)
        try:
            gt = ground_truth.render(sc, base_dir=f.parent, k=GT_K)
        except ground_truth.Unsupported:
            gt = renderer.render(methods.apply(sc, methods.reference(32)), base_dir=f.parent, linear=True).linear
        row = {}
        for lab in LABELS:
            img = renderer.render(methods.apply(sc, methods.by_label(lab)), base_dir=f.parent, linear=True).linear
            finite = bool(np.isfinite(img).all())
            img = np.nan_to_num(img.astype(np.float64), nan=0.0, posinf=1.0)
            fl, ps = metrics.flip(gt, img, linear=True)[1], metrics.psnr(gt, img, linear=True)
            assert not metrics.disagreement(fl, ps), (f.stem, lab, metrics.disagreement(fl, ps))
            row[lab] = (fl, ps, finite)
        out[f.stem] = row
        print(f.stem, {k: (round(v[0], 4), round(v[1], 2), v[2]) for k, v in row.items()})
    assert set(out) >= {"gravel_plane", "checker_grazing", "cylinder_brick", "magnified_photo", "tilted_photo"}
    return out


def _losses(measured, better: str, worse: str, scenes) -> list[str]:
    out = []
    for s in scenes:
        b, w = measured[s][better], measured[s][worse]
        if not b[2]:
            out.append(f"{s}: {better} has NaN/Inf pixels")
        if not (b[0] < w[0] and b[1] > w[1]):
            out.append(f"{s}: {better} FLIP {b[0]:.4f} / {b[1]:.2f} dB against {worse} {w[0]:.4f} / {w[1]:.2f} dB")
    return out


def test_footprint_assembly_beats_hardware_anisotropic_on_every_scene(measured):
    lost = _losses(measured, "fa-16", "aniso-16", measured)
    assert not lost, lost


def test_ewa_beats_hardware_anisotropic_on_every_minified_scene(measured):
    lost = _losses(measured, "ewa", "aniso-16", [s for s in measured if s not in MAGNIFIED])
    assert not lost, lost


def test_ewa_is_at_most_5_percent_worse_than_footprint_assembly_on_every_minified_scene(measured):
    """EWA's FLIP ≤ 1.05× footprint assembly ×16's where the scene minifies. Measured at this
    scale: 0.76–1.004× with the pixel-box weight (the grazing checker the closest), so the bound
    has a 4.6% margin; the Gaussian weight it replaced measured 1.09× on the checker here (and
    1.34× at full scale), and fails it."""
    over = [f"{s}: ewa FLIP {r['ewa'][0]:.4f} > {EWA_FLIP_BOUND} × fa-16's {r['fa-16'][0]:.4f}"
            for s, r in measured.items() if s not in MAGNIFIED and r["ewa"][0] > EWA_FLIP_BOUND * r["fa-16"][0]]
    assert not over, over


@pytest.mark.parametrize("label", ["summed_area", "ripmap"])
def test_table_methods_beat_trilinear_on_every_minified_scene(measured, label):
    lost = _losses(measured, label, "trilinear", [s for s in measured if s not in MAGNIFIED])
    assert not lost, lost


def test_lavapipe_anisotropic_is_worse_than_trilinear_when_magnified(measured):
    """A claim found weaker than it reads: the hardware anisotropic filter is not better than
    trilinear everywhere — on lavapipe it blurs a magnified texture (both measured here)."""
    a, t = measured["magnified_photo"]["aniso-16"], measured["magnified_photo"]["trilinear"]
    assert a[0] > t[0] and a[1] < t[1], (a, t)

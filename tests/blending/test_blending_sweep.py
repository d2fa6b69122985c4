"""Blending's failure sweep (py_harness/families/blending.py, --quick points): N transparent
layers over one pixel against the exact composite, per alpha and per layer count within bounds
from a measurement, and the failure region they imply.

Each alpha's error at each layer count is held to its baseline per adapter
(tests/baselines/<adapter>/blending_sweep.json, the --quick sweep on an Rgba16Float target;
``python -m pytest tests/blending/test_blending_sweep.py --bless`` regenerates it) within
±(10 % + 1e-4). A target
with more precision (f32) stays below 1e-4 at every point and fails the test, as does a blend
that drops a layer (an error of α·|c − b| ≥ 0.004 at every point)."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.core.baselines import Tolerance
from py_harness.families import blending

BLESS_COMMAND = "python -m pytest tests/blending/test_blending_sweep.py --bless"
TOLERANCE = Tolerance(ratio=1.1, floor=1e-4, error="error")  # ±(10 % + 1e-4) in the baseline rule's form


@pytest.fixture(scope="module")
def sweep(renderer):
    return blending.run(renderer, quick=True)


def test_error_per_alpha_and_layer_count(sweep, baseline):
    assert sweep["x"] == [1, 4, 16, 64, 256] and set(sweep["curves"]) == {"alpha 0.1", "alpha 0.02"}
    measured = {lab: {n: {"error": float(e)} for n, e in zip(sweep["x"], ys)} for lab, ys in sweep["curves"].items()}
    baseline("blending_sweep", measured, command=BLESS_COMMAND, tol=TOLERANCE)


def test_failure_region(sweep):
    fails = {k: [n for n, f in zip(sweep["x"], v) if f] for k, v in sweep["fails"].items()}
    assert fails == {"alpha 0.1": [256], "alpha 0.02": [64, 256]}


def test_exact_composite():
    assert np.allclose(blending.exact(0, 0.5), blending.BACKGROUND)
    assert np.allclose(blending.exact(1, 1.0), blending.COLOR)

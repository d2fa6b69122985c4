"""Blending's failure sweep (py_harness/families/blending.py, --quick points): N transparent
layers over one pixel against the exact composite, per alpha and per layer count within bounds
from a measurement, and the failure region they imply.

MEASURED is the --quick sweep on lavapipe (Rgba16Float target); bounds ± (10 % + 1e-4). A target
with more precision (f32) stays below 1e-4 at every point and fails the test, as does a blend
that drops a layer (an error of α·|c − b| ≥ 0.004 at every point)."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.families import blending

MEASURED = {"alpha 0.1": [0.00021, 0.00052, 0.00177, 0.00349, 0.00449],
            "alpha 0.02": [0.00035, 0.00078, 0.0016, 0.00656, 0.0192]}


@pytest.fixture(scope="module")
def sweep(renderer):
    return blending.run(renderer, quick=True)


@pytest.mark.parametrize("label", sorted(MEASURED))
def test_error_per_layer_count(sweep, label):
    got, want = np.asarray(sweep["curves"][label]), np.asarray(MEASURED[label])
    assert sweep["x"] == [1, 4, 16, 64, 256] and got.shape == want.shape
    bad = [(n, g, w) for n, g, w in zip(sweep["x"], got, want) if abs(g - w) > 0.1 * w + 1e-4]
    assert not bad, f"{label}: (layers, now, measured) outside ±(10 % + 1e-4): {bad}"


def test_failure_region(sweep):
    fails = {k: [n for n, f in zip(sweep["x"], v) if f] for k, v in sweep["fails"].items()}
    assert fails == {"alpha 0.1": [256], "alpha 0.02": [64, 256]}


def test_exact_composite():
    assert np.allclose(blending.exact(0, 0.5), blending.BACKGROUND)
    assert np.allclose(blending.exact(1, 1.0), blending.COLOR)

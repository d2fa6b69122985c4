"""The shading sweeps (py_harness/families/shading.py, --quick points): flat's and Gouraud's
highlight error against per-pixel shading at every point, within bounds taken from a
measurement, and the failure region they imply.

Each method's error at each point is held to its own baseline per adapter
(tests/baselines/<adapter>/shading_sweeps.<sweep>.json, measured on 96×96; regenerate with
``python -m pytest tests/shading/test_shading_sweeps.py --bless``) within ±(10 % + 0.03):
rasterisers that place a triangle's pixels or round a vertex colour differently move the error
by less, a model evaluated in the wrong place (per pixel instead of per vertex, per vertex
instead of per triangle, a highlight that misses the specular term) moves it by far more."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.core.baselines import Tolerance
from py_harness.families import shading

BLESS_COMMAND = "python -m pytest tests/shading/test_shading_sweeps.py --bless"
# ±(10 % + 0.03) of the highlight error (in the baseline rule's form: ≤ 1.1× + 0.03, ≥ (b − 0.03) / 1.1)
TOLERANCE = Tolerance(ratio=1.1, floor=0.03, error="highlight")
SWEEPS = ("tessellation", "shininess")


@pytest.fixture(scope="module")
def summary(renderer, tmp_path_factory):
    return shading.run(renderer, tmp_path_factory.mktemp("shading_sweeps"), quick=True)


@pytest.mark.parametrize("sweep", SWEEPS)
def test_highlight_error_per_method_and_point(summary, baseline, sweep):
    sw = next(s for s in summary["sweeps"] if s["name"] == sweep)
    assert set(sw["curves"]) == {"flat", "gouraud"}, sw["curves"]
    measured = {m: {x: {"highlight": float(e)} for x, e in zip(sw["x"], ys)} for m, ys in sw["curves"].items()}
    baseline(f"shading_sweeps.{sweep}", measured, command=BLESS_COMMAND, tol=TOLERANCE)


def test_failure_region(summary):
    """Gouraud keeps the highlight only on a fine sphere or a broad lobe; flat never at shininess 64."""
    f = {s["name"]: s["failures"] for s in summary["sweeps"]}
    assert f["tessellation"]["gouraud"] == [8, 16, 32, 64]
    assert f["shininess"]["gouraud"] == [16, 64, 256]
    assert f["tessellation"]["flat"] == [8, 16, 32, 64, 128]


def test_per_pixel_is_its_own_reference(renderer, tmp_path):
    """The metric is zero for the reference and grows when the highlight moves."""
    a = renderer.render(shading.scene("phong", 32, 64, 48), workdir=tmp_path, name="a", stats=False).linear
    assert shading.highlight_error(a, a) == 0.0
    moved = np.roll(a, 6, axis=1)
    assert shading.highlight_error(moved, a) > 1.0

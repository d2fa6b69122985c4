"""The shading sweeps (py_harness/families/shading.py, --quick points): flat's and Gouraud's
highlight error against per-pixel shading at every point, within bounds taken from a
measurement, and the failure region they imply.

MEASURED is the --quick sweep measured on lavapipe (Mesa, LLVM 15, 96×96); the bounds are that
value ± (10 % + 0.03): rasterisers that place a triangle's pixels or round a vertex colour
differently move the error by less, a model evaluated in the wrong place (per pixel instead of
per vertex, per vertex instead of per triangle, a highlight that misses the specular term)
moves it by far more."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.families import shading

MEASURED = {
    ("tessellation", "flat"): [1.004, 3.684, 0.919, 0.522, 0.282],
    ("tessellation", "gouraud"): [1.0, 1.0, 1.113, 0.454, 0.136],
    ("shininess", "flat"): [0.292, 0.561, 0.919, 0.999],
    ("shininess", "gouraud"): [0.145, 0.419, 1.113, 1.173],
}
REL, ABS = 0.10, 0.03


@pytest.fixture(scope="module")
def summary(renderer, tmp_path_factory):
    return shading.run(renderer, tmp_path_factory.mktemp("shading_sweeps"), quick=True)


@pytest.mark.parametrize("sweep,method", sorted(MEASURED), ids=[f"{s}-{m}" for s, m in sorted(MEASURED)])
def test_highlight_error_per_point(summary, sweep, method):
    sw = next(s for s in summary["sweeps"] if s["name"] == sweep)
    got = np.asarray(sw["curves"][method])
    want = np.asarray(MEASURED[(sweep, method)])
    assert got.shape == want.shape, (sw["x"], got)
    tol = REL * want + ABS
    bad = [(x, round(float(g), 3), float(w)) for x, g, w, t in zip(sw["x"], got, want, tol) if abs(g - w) > t]
    assert not bad, f"{sweep} {method}: (point, measured now, measured before) outside ±(10 % + 0.03): {bad}"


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

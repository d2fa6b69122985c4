"""Mip generation's failure sweep (py_harness.families.mipgen.sweep), quick version: each
kernel's GPU chain read by a trilinear sampler over the minification ratio, on a one-texel grid
every 3 texels of a 203² texture, against the exact box filter of each pixel's footprint."""

from __future__ import annotations

import pytest

from py_harness.core.baselines import Tolerance
from py_harness.families import mipgen

# Each kernel's linear RMSE at each ratio is held to its baseline per adapter
# (tests/baselines/<adapter>/mipgen_sweep.json), within 1.3× + 1e-4 either way (the sweep is
# deterministic; the margin covers another rasteriser's rounding, not noise).
BLESS_COMMAND = "python -m pytest tests/mipgen/test_mipgen_sweep.py --bless"
TOLERANCE = Tolerance(ratio=1.3, floor=1e-4, error="rmse")


@pytest.fixture(scope="module")
def rows():
    from py_harness.core.renderer import Renderer

    r = Renderer()
    try:
        return mipgen.sweep(r, quick=True)
    finally:
        r.close()


def test_the_sweep_covers_every_kernel_at_every_quick_ratio(rows):
    assert {(x["kernel"], x["ratio"]) for x in rows} == {(k, q) for k in mipgen.KERNELS for q in mipgen.QUICK_SWEEP_RATIOS}


def test_each_kernels_error_stays_within_its_baseline_at_each_ratio(rows, baseline):
    measured = {}
    for x in rows:
        measured.setdefault(x["kernel"], {})[x["ratio"]] = {"rmse": x["rmse"]}
    baseline("mipgen_sweep", measured, command=BLESS_COMMAND, tol=TOLERANCE)


def test_the_failure_region_is_found_where_the_levels_alias(rows):
    """Two texels per pixel reads level 1 of a period-3 grid halved to odd sides: every kernel
    fails there; at 16 texels per pixel every kernel passes."""
    fails = {(x["kernel"], x["ratio"]): x["fails"] for x in rows}
    for k in mipgen.KERNELS:
        assert fails[k, 2] and not fails[k, 16], k

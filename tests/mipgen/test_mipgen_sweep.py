"""Mip generation's failure sweep (py_harness.families.mipgen.sweep), quick version: each
kernel's GPU chain read by a trilinear sampler over the minification ratio, on a one-texel grid
every 3 texels of a 203² texture, against the exact box filter of each pixel's footprint."""

from __future__ import annotations

import pytest

from py_harness.families import mipgen

# Linear RMSE measured on lavapipe (Mesa 22.3.6), quick sweep; the bound is 1.3× each (the
# sweep is deterministic; the margin covers another rasteriser's rounding, not noise).
MEASURED = {
    "box": {1.5: 0.0759, 2: 0.1188, 3: 0.0500, 4: 0.0317, 8: 0.0354, 16: 0.0122},
    "lanczos3": {1.5: 0.0537, 2: 0.1204, 3: 0.0071, 4: 0.0622, 8: 0.0281, 16: 0.0123},
}
MARGIN = 1.3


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
    assert set(MEASURED) == set(mipgen.KERNELS)


@pytest.mark.parametrize("kernel", mipgen.KERNELS)
def test_each_kernels_error_stays_within_its_measured_bound_at_each_ratio(rows, kernel):
    got = {x["ratio"]: x["rmse"] for x in rows if x["kernel"] == kernel}
    over = {q: (round(got[q], 4), MARGIN * m) for q, m in MEASURED[kernel].items() if got[q] > MARGIN * m}
    assert not over, over


def test_the_failure_region_is_found_where_the_levels_alias(rows):
    """Two texels per pixel reads level 1 of a period-3 grid halved to odd sides: every kernel
    fails there; at 16 texels per pixel every kernel passes."""
    fails = {(x["kernel"], x["ratio"]): x["fails"] for x in rows}
    for k in mipgen.KERNELS:
        assert fails[k, 2] and not fails[k, 16], k

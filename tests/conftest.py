"""Shared fixtures: one Renderer for the session, fixed seeds, small helpers."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from py_harness.core.renderer import OneShotBackend, Renderer, ServeBackend  # noqa: E402

SEED = 20261213


# The files that take longest, run first: under pytest-xdist (scripts/dev.sh test runs the suite
# in one process per core, a file per process at a time) a long file that starts last is the
# tail of the whole run. The quick report alone is about a third of the suite.
RUN_FIRST = ("system/test_report.py", "system/test_cluster.py", "system/test_fuzz.py",
             "system/test_reliability.py", "gltf/test_threejs_peer.py")


def pytest_collection_modifyitems(config, items):
    def rank(item) -> int:
        path = item.path.as_posix()
        return next((i for i, f in enumerate(RUN_FIRST) if path.endswith(f)), len(RUN_FIRST))

    items.sort(key=rank)  # stable: within a rank, collection order


def pytest_addoption(parser):
    parser.addoption("--bless", action="store_true", default=False,
                     help="re-measure the per-method baselines (tests/baselines/<adapter>/) instead of checking them")


@pytest.fixture(scope="session")
def bless(request) -> bool:
    """Whether this run writes the baselines (``--bless``) rather than checks them."""
    return bool(request.config.getoption("--bless"))


@pytest.fixture(scope="session")
def baseline(renderer, bless):
    """``baseline(suite, measured, command=..., tol=...)``: hold a sweep's or chart's per-method,
    per-point values (``{method: {point: {metric: value}}}``) to this adapter's committed
    baseline (py_harness/core/baselines.py), or write it under ``--bless``."""
    from py_harness.core import baselines

    adapter = renderer.info().get("adapter", {})

    def hold(suite: str, measured, *, command: str, tol=baselines.DEFAULT):
        drift = baselines.check(suite, adapter, measured, bless_it=bless, command=command, tol=tol)
        assert not drift, f"{suite}: {len(drift)} departure(s) from the baseline:\n" + "\n".join(drift)

    return hold


@pytest.fixture(scope="session")
def renderer():
    """The harness's default renderer: in this process through the binding (FOOTPRINT_BACKEND
    chooses another). FOOTPRINT_VERBOSE=1 streams a process backend's output."""
    r = Renderer(verbose=bool(os.environ.get("FOOTPRINT_VERBOSE")))
    yield r
    r.close()


@pytest.fixture(scope="session")
def oneshot_renderer(renderer):
    """The same program, one process per render (the harness's fallback path)."""
    r = Renderer(renderer.binary, backend=OneShotBackend(renderer.binary))
    yield r
    r.close()


@pytest.fixture(scope="session")
def service_renderer(renderer):
    """The same program as one long-lived ``footprint serve`` process."""
    r = Renderer(renderer.binary, backend=ServeBackend(renderer.binary))
    yield r
    r.close()


@pytest.fixture
def rng():
    return np.random.default_rng(SEED)

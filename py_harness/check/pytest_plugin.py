"""The pytest plugin of the package (registered as the ``footprint`` plugin on install): the
fixture ``assert_matches_reference(name, image)`` compares an image (a render result or an
H×W×4 uint8 array) with ``<refs>/<name>.png`` as ``python -m py_harness check`` does, and
``--footprint-bless`` writes or replaces the references instead.

Options: ``--footprint-refs DIR`` (or the ini key ``footprint_refs``; default ``references``
beside the rootdir), ``--footprint-metric flip|psnr|max``, ``--footprint-tolerance FILE``,
``--footprint-adapter NAME`` (which adapter's tolerances apply; default: software).
A failure leaves expected.png, actual.png and flip.png in ``<refs>/../footprint-failures/<name>/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from .golden import judge, read_png, write_html, write_png
from .tolerance import METRICS, Tolerances


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("footprint", "golden images (footprint)")
    group.addoption("--footprint-bless", action="store_true", help="write or replace the reference images")
    group.addoption("--footprint-refs", help="folder of reference images (default: the ini key footprint_refs)")
    group.addoption("--footprint-metric", choices=METRICS, default="flip", help="what decides (default flip)")
    group.addoption("--footprint-tolerance", help="tolerances per scene and adapter (TOML or JSON)")
    group.addoption("--footprint-adapter", default="llvmpipe", help="the adapter whose tolerances apply")
    parser.addini("footprint_refs", "folder of reference images, relative to the rootdir", default="references")


@pytest.fixture
def assert_matches_reference(request: pytest.FixtureRequest):
    config = request.config
    refs = Path(config.getoption("--footprint-refs") or config.rootpath / config.getini("footprint_refs"))
    tolerances = Tolerances.load(config.getoption("--footprint-tolerance"))
    metric = config.getoption("--footprint-metric")
    adapter = config.getoption("--footprint-adapter")

    def check(name: str, image) -> None:
        actual = np.asarray(getattr(image, "srgb", image))
        if actual.dtype != np.uint8 or actual.ndim != 3 or actual.shape[2] != 4:
            raise TypeError(f"an image is H×W×4 uint8 (or a render result), not {actual.dtype} {actual.shape}")
        ref = refs / f"{name}.png"
        if config.getoption("--footprint-bless"):
            write_png(actual, ref)
            return
        verdict = judge(name, read_png(ref), actual, metric, tolerances.of(name, adapter))
        if not verdict.passed:
            page = write_html([verdict], refs.parent / "footprint-failures")
            pytest.fail(f"{name}: {verdict.message} (evidence: {page})", pytrace=False)

    return check

"""The stability sweeps of py_harness.families.filtering.sweeps, quick version (few points, images of 32–110
pixels), asserting what must hold for every method the renderer knows:

- every render succeeds, no image has a NaN or an Inf, FLIP and PSNR agree;
- where a method is meant to work (the sweep's domain: see py_harness/families/filtering/sweeps.py,
  ``meant_for_footprint``), its FLIP against the exact ground truth stays under the failure threshold;
- each method at each point stays within its own baseline (``tests/baselines/<adapter>/filtering_sweeps.<sweep>.json``,
  :mod:`py_harness.core.baselines`: FLIP ≤ 1.5× + 0.002, not suspiciously better, PSNR at most 1 dB lower);
  ``python -m pytest tests/filtering/test_filtering_sweeps.py --bless`` re-measures them;
- the sweep's own checks (lod_bias −16 gives level 0, +15.99 the 1×1 level).

Failures that are understood (``sweeps.KNOWN``) name method, points, adapter, kind and reason;
each is a strict expected failure here (``test_known_failure``): if a named point stops
failing, the entry is stale and the test fails. Methods the renderer does not know are skipped,
with the reason.
"""

from __future__ import annotations

import pytest

from py_harness.core import baselines
from py_harness.families.filtering import methods, sweeps

# One method per behaviour: lavapipe gives identical images for hardware anisotropy 2…16
# (the charts show it), and footprint assembly differs only in its probe cap.
CI_METHODS = ["nearest", "bilinear", "trilinear", "aniso-16", "fa-4", "fa-16", "ewa", "summed_area", "ripmap",
              "reference"]
BLESS_COMMAND = "python -m pytest tests/filtering/test_filtering_sweeps.py --bless"
_RESULTS: dict = {}


@pytest.fixture(scope="module")
def todo(renderer):
    vocab = methods.vocabulary(renderer)
    ok, skipped = methods.available(vocab, [methods.by_label(label) for label in CI_METHODS])
    for m, why in skipped:
        print(f"skipped {m.label}: {why}")
    return ok, skipped


def _result(renderer, todo, tmp_path_factory, name):
    if name not in _RESULTS:
        ok, _ = todo
        _RESULTS[name] = sweeps.run_sweep(renderer, sweeps.SWEEPS[name], ok, quick=True,
                                          workdir=tmp_path_factory.mktemp(name), keep_images=True)
    return _RESULTS[name]


@pytest.mark.parametrize("name", list(sweeps.SWEEPS))
def test_sweep(renderer, todo, tmp_path_factory, bless, name):
    ok, skipped = todo
    res = _result(renderer, todo, tmp_path_factory, name)
    for lab, c in res.curves.items():
        print(f"{name} {lab:<12} " + " ".join(f"{f:.4f}" for f in c["flip"]))
    new = [v for v in res.violations if not v.get("known")]
    assert not new, f"{len(new)} violation(s):\n" + "\n".join(sweeps.violation_text(v) for v in new)
    for v in res.violations:
        if v.get("known"):
            print("known (test_known_failure holds it): " + sweeps.violation_text(v))
    drift = baselines.check(f"filtering_sweeps.{name}", res.adapter, res.measured(), bless_it=bless,
                            command=BLESS_COMMAND)
    assert not drift, f"{len(drift)} departure(s) from the baseline:\n" + "\n".join(drift)
    if skipped:
        print("not in this renderer: " + ", ".join(f"{m.label} ({why})" for m, why in skipped))


@pytest.mark.parametrize("entry", sweeps.KNOWN, ids=lambda k: k.id)
def test_known_failure(renderer, todo, tmp_path_factory, entry):
    """A strict expected failure: the entry's points fail as it says (reported as xfail); if
    one of them stops failing, this test fails — the entry is stale."""
    res = _result(renderer, todo, tmp_path_factory, entry.sweep)
    if not baselines.adapter_matches(entry.adapter, res.adapter):
        pytest.skip(f"{entry.id} is for adapter {entry.adapter!r}, this is {baselines.adapter_key(res.adapter)!r}")
    checked = sweeps.checked_pairs(entry, res)
    assert checked, f"{entry.id}: none of its (method, point) pairs is measured by the quick sweep, so CI cannot hold it"
    stale = sweeps.stale_pairs(entry, res, res.adapter)
    assert not stale, f"{entry.id} excuses {stale}, which did not fail: stale"
    pytest.xfail(f"{entry.kind}: {entry.reason}")


def test_known_failures_are_exact():
    """Each known failure names known methods, an adapter and a kind, and a reason; none is a
    blanket (the guard against the list hiding new failures)."""
    labels = {m.label for m in methods.METHODS}
    ids = [k.id for k in sweeps.KNOWN]
    assert len(ids) == len(set(ids))
    for k in sweeps.KNOWN:
        assert k.sweep in sweeps.SWEEPS, k.id
        assert k.violation in ("failure", "nan", "render", "check", "metric"), k.id
        assert k.kind in ("driver", "method", "renderer"), k.id
        assert k.adapter, k.id
        assert set(k.methods) <= labels and k.methods, k.id
        assert k.points and k.reason, k.id
        if k.kind == "driver":
            assert k.adapter != baselines.ANY_ADAPTER, f"{k.id}: a driver's failure names its adapter"


@pytest.mark.parametrize("label", CI_METHODS)
def test_method_is_swept(renderer, label):
    """Which methods the sweeps above cover: one that the renderer does not know is skipped
    here with the reason (and left out of every sweep)."""
    m = methods.by_label(label)
    vocab = methods.vocabulary(renderer)
    if not methods.is_known(m, vocab):
        pytest.skip(f"{label}: the renderer has no sampler method {m.method!r} (footprint info --json lists "
                    f"{methods.known_methods(vocab)}), so the sweeps leave it out")

"""The stability sweeps of py_harness.families.filtering.sweeps, quick version (few points, images of 32–110
pixels), asserting what must hold for every method the renderer knows:

- every render succeeds and no image has a NaN or an Inf;
- where a method is meant to work (the sweep's domain: see py_harness/families/filtering/sweeps.py,
  ``meant_for_footprint``), its FLIP against the exact ground truth stays under the sweep's
  bound (``sweeps.BOUNDS``: 0.075 to 0.1, about 1.5× the worst measured where meant — the
  measurements are listed beside them);
- the sweep's own checks (lod_bias −16 gives level 0, +15.99 the 1×1 level).

Failures that are understood (``sweeps.KNOWN``) are drawn and reported but not counted:
lavapipe's anisotropic filter (driver), clamp_to_edge under mip levels (inherent); footprint
bugs that are reported (``kind == "renderer"``) make the test xfail, naming them, until fixed.
Methods the renderer does not know are skipped, with the reason.
"""

from __future__ import annotations

import pytest

from py_harness.families.filtering import methods, sweeps

# One method per behaviour: lavapipe gives identical images for hardware anisotropy 2…16
# (the charts show it), and footprint assembly differs only in its probe cap.
CI_METHODS = ["nearest", "bilinear", "trilinear", "aniso-16", "fa-4", "fa-16", "ewa", "summed_area", "ripmap",
              "reference"]


@pytest.fixture(scope="module")
def todo(renderer):
    vocab = methods.vocabulary(renderer)
    ok, skipped = methods.available(vocab, [methods.by_label(label) for label in CI_METHODS])
    for m, why in skipped:
        print(f"skipped {m.label}: {why}")
    return ok, skipped


@pytest.mark.parametrize("name", list(sweeps.SWEEPS))
def test_sweep(renderer, todo, tmp_path_factory, name):
    ok, skipped = todo
    sw = sweeps.SWEEPS[name]
    res = sweeps.run_sweep(renderer, sw, ok, quick=True, workdir=tmp_path_factory.mktemp(name), keep_images=True)
    for lab, c in res.curves.items():
        print(f"{name} {lab:<12} " + " ".join(f"{f:.4f}" for f in c["flip"]))
    new = [v for v in res.violations if not v.get("known")]
    known = [v for v in res.violations if v.get("known")]
    assert not new, f"{len(new)} violation(s):\n" + "\n".join(sweeps.violation_text(v) for v in new)
    bugs = sorted({v["known"]["reason"] for v in known if v["known"]["kind"] == "renderer"})
    for v in known:
        print("known: " + sweeps.violation_text(v))
    if bugs:
        pytest.xfail("known footprint bug(s), reported: " + " | ".join(bugs))
    if skipped:
        print("not in this renderer: " + ", ".join(f"{m.label} ({why})" for m, why in skipped))


def test_known_failures_are_narrow():
    """Each known failure names the sweep, violation kind and a method predicate; none may
    excuse everything (a guard against the list hiding new failures)."""
    for k in sweeps.KNOWN:
        assert k.kind in ("driver", "method", "renderer")
        assert not all(k.methods(m.label) for m in methods.METHODS), k.reason


@pytest.mark.parametrize("label", CI_METHODS)
def test_method_is_swept(renderer, label):
    """Which methods the sweeps above cover: one that the renderer does not know is skipped
    here with the reason (and left out of every sweep)."""
    m = methods.by_label(label)
    vocab = methods.vocabulary(renderer)
    if not methods.is_known(m, vocab):
        pytest.skip(f"{label}: the renderer has no sampler method {m.method!r} (footprint info --json lists "
                    f"{methods.known_methods(vocab)}), so the sweeps leave it out")

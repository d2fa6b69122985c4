"""The antialiasing page's claims about the post-processes (docs/claims.json), each measured on
the committed antialiasing scenes at their own size, every method against the 8×8 supersampled
reference in one run.

Measured on lavapipe (llvmpipe, LLVM 15), FLIP against the reference:

| scene | none | fxaa | mlaa | smaa low | medium | high | ultra |
|---|---|---|---|---|---|---|---|
| thin_lines | 0.1221 | 0.1582 | 0.1562 | 0.1288 | 0.1266 | 0.1208 | 0.1214 |
| fence | 0.0322 | 0.0342 | 0.0370 | 0.0372 | 0.0395 | 0.0303 | 0.0305 |
| rotated_checker | 0.0423 | 0.0339 | 0.0285 | 0.0332 | 0.0334 | 0.0307 | 0.0305 |
| star | 0.0346 | 0.0291 | 0.0258 | 0.0265 | 0.0266 | 0.0279 | 0.0285 |

Margins: SMAA high and ultra gain only 0.6–1% over none on thin lines, so that claim is held
without a margin (the images are deterministic on one adapter); the others keep the margin
written beside them."""

from __future__ import annotations

import pytest

from py_harness.core import metrics
from py_harness.core.paths import SCENES_DIR
from py_harness.core.scenes import load_scene
from py_harness.families import antialiasing

AA_DIR = SCENES_DIR / "antialiasing"
SCENES = sorted(p.stem for p in AA_DIR.glob("*.json"))
METHODS = {"none": {"method": "none"}, "fxaa": {"method": "fxaa"}, "mlaa": {"method": "mlaa"},
           **{f"smaa-{p}": {"method": "smaa", "preset": p} for p in ("low", "medium", "high", "ultra")}}


@pytest.fixture(scope="module")
def flips(renderer) -> dict[str, dict[str, float]]:
    """Per committed scene, each method's FLIP against the 8×8 reference."""
    out = {}
    for name in SCENES:
        sc = load_scene(AA_DIR / f"{name}.json")

        def render(setting):
            return renderer.render(antialiasing.with_aa(sc, setting), base_dir=AA_DIR).linear

        ref = render(antialiasing.reference_setting())
        out[name] = {k: metrics.flip(ref, render(s), linear=True)[1] for k, s in METHODS.items()}
    return out


def test_smaa_high_and_ultra_are_the_post_processes_that_improve_on_none_everywhere(flips):
    assert len(flips) >= 8, sorted(flips)
    for preset in ("smaa-high", "smaa-ultra"):
        worse = {s: f for s, f in flips.items() if not f[preset] < f["none"]}
        assert not worse, (preset, worse)
    for other in ("fxaa", "mlaa", "smaa-low", "smaa-medium"):
        assert any(f[other] >= f["none"] for f in flips.values()), (other, flips)


def test_fxaa_and_mlaa_make_thin_lines_worse_than_none(flips):
    f = flips["thin_lines"]
    # Measured 1.30× and 1.28× of none's FLIP; asserted above 1.1×.
    assert f["fxaa"] > 1.1 * f["none"] and f["mlaa"] > 1.1 * f["none"], f


def test_mlaa_beats_smaa_on_solid_edges(flips):
    # Measured 0.93× (rotated checker) and 0.92× (star) of SMAA high's FLIP; asserted below 0.97×.
    for scene in ("rotated_checker", "star"):
        f = flips[scene]
        assert f["mlaa"] < 0.97 * f["smaa-high"], (scene, f)

"""`python -m py_harness chart multipass --quick` draws its charts and writes its tables, and
its measurements show what the charts claim. Each method's errors at each point are held to
their baseline per adapter (tests/baselines/<adapter>/multipass_chart.json;
``python -m pytest tests/multipass/test_multipass_chart.py --bless`` regenerates it)."""

from __future__ import annotations

import csv
import json

from py_harness.core.baselines import Tolerance
from py_harness.families.multipass import chart as charts_multipass

BLESS_COMMAND = "python -m pytest tests/multipass/test_multipass_chart.py --bless"
ERRORS = ("flip_vs_other", "wrong_pixels", "max_error", "rmse")
# Renders are deterministic per adapter; 5e-4 is a few pixels' share or a fraction of an 8-bit
# level, under the blend bound (1.5e-3) and the mirrors' agreement (FLIP < 0.01).
TOLERANCE = Tolerance(ratio=1.5, floor=5e-4, error=ERRORS)


def per_method_points(rows) -> dict:
    """``{family/method: {"sweep value": {error: v}}}`` of the rows that measure an error."""
    out = {}
    for r in rows:
        errs = {m: float(r[m]) for m in ERRORS if r.get(m) is not None}
        if errs:
            out.setdefault(f"{r['family']}/{r['method']}", {})[f"{r['sweep']} {r['value']}"] = errs
    return out


def test_quick_chart_writes_its_files_and_finds_the_failure_region(tmp_path, baseline):
    summary = charts_multipass.run(tmp_path, quick=True)
    for f in ("multipass.png", "multipass_images.png", "multipass.csv", "multipass.json"):
        assert (tmp_path / f).stat().st_size > 0, f
    rows = summary["rows"]
    assert json.loads((tmp_path / "multipass.json").read_text())["rows"] == json.loads(json.dumps(rows))
    assert len(list(csv.DictReader(open(tmp_path / "multipass.csv")))) == len(rows)
    mirrors = [r for r in rows if r["family"] == "mirror"]
    assert mirrors and all(r["flip_vs_other"] < 0.01 for r in mirrors)
    assert all(r["gpu_ms"] is None or r["gpu_ms"] >= 0 for r in mirrors)
    light = [r for r in rows if r["family"] == "light map" and r["sweep"] == "size"]
    assert light and all(r["max_levels"] <= 1 for r in light)
    tess = {r["value"]: r for r in rows if r["sweep"] == "second pass subdivisions"}
    # Identical geometry: agreement; a differently tessellated second pass: z-fighting.
    assert tess[1]["wrong_pixels"] == 0 and tess[max(tess)]["wrong_pixels"] > 0.005
    imp = {r["value"]: r["flip_vs_other"] for r in rows if r["family"] == "impostor"}
    assert imp[0] < imp[40]
    blend = [r for r in rows if r["family"] == "blend"]
    assert {r["method"] for r in blend} == {"add", "subtract", "reverse_subtract", "min", "max"}
    assert all(r["max_error"] < 1.5e-3 for r in blend)
    baseline("multipass_chart", per_method_points(rows), command=BLESS_COMMAND, tol=TOLERANCE)

"""`python -m py_harness chart projection --quick`: every family is measured, the bias sweep
reaches both failure ends, and the reverse-projection sheet shows the artefact only without a
remedy. Each filter's shadow error per resolution, and the acne and leak of each bias and
elevation, are held to their baseline per adapter (tests/baselines/<adapter>/projection_chart.json;
``python -m pytest tests/projection/test_projection_chart.py --bless`` regenerates it)."""

from __future__ import annotations

import csv

from py_harness.core.baselines import Tolerance
from py_harness.families import projection

BLESS_COMMAND = "python -m pytest tests/projection/test_projection_chart.py --bless"
# Shares of the shadow's pixels: renders are deterministic per adapter; 1.5× + 0.002 (a few
# pixels of a 1024² map's edge) absorbs another rasteriser's rounding, a filter or bias that
# stops working moves them by more.
TOLERANCE = Tolerance(ratio=1.5, floor=0.002, error=("error", "acne", "leak"))
# The families held per point, and the column that is each one's point.
POINTS = {"resolution×filter": "resolution", "point light": "resolution", "bias": "constant_bias",
          "slope bias": "slope_bias", "grazing": "elevation_deg", "near/far": "far_over_near"}


def per_method_points(rows) -> dict:
    """``{family/filter: {point: {error, acne, leak}}}`` of the chart's rows."""
    out = {}
    for r in rows:
        key = POINTS[r["family"]]
        lab = f"{r['family']}/{r['filter']}" if "filter" in r else r["family"]
        out.setdefault(lab, {})[r[key]] = {m: float(r[m]) for m in ("error", "acne", "leak")}
    return out


def test_projection_chart_quick(tmp_path, baseline):
    summary = projection.run(tmp_path, quick=True)
    for f in ["projection.png", "projection.csv", "projection.json", "reverse_projection.png"]:
        assert (tmp_path / f).stat().st_size > 0, f
    rows = list(csv.DictReader(open(tmp_path / "projection.csv")))
    families = {r["family"] for r in rows}
    assert families == {"resolution×filter", "bias", "slope bias", "grazing", "near/far", "point light"}
    # the cube map converges like the spot/directional maps: measured nearest error 0.0038 at
    # 64², 0.0017 at 256², 0.0002 at 1024² (bounds: at least halved from 64² to 1024², and
    # below 0.001 there), with no acne or leak at any size or filter (measured 0)
    point = {(int(r["resolution"]), r["filter"]): float(r["error"]) for r in rows if r["family"] == "point light"}
    assert point[(1024, "nearest")] < 0.5 * point[(64, "nearest")] and point[(1024, "nearest")] < 0.001, point
    assert all(float(r["acne"]) < 0.01 and float(r["leak"]) < 0.01 for r in rows if r["family"] == "point light")
    bias = {float(r["constant_bias"]): r for r in rows if r["family"] == "bias"}
    # measured: acne 0.49 at bias 0; peter-panning 0.14 of the shadow at 0.1; neither at 1e-3
    assert float(bias[0.0]["acne"]) > 0.3
    assert float(bias[0.1]["leak"]) > 0.05
    assert float(bias[1e-3]["acne"]) < 0.01 and float(bias[1e-3]["leak"]) < 0.01
    graze = {float(r["elevation_deg"]): float(r["acne"]) for r in rows if r["family"] == "grazing"}
    assert graze[4.0] > 0.2 > graze[60.0]  # measured 0.42 and 0.0
    light = summary["reverse_projection"]
    assert light["none"] > 0.02 and all(light[k] < 1e-3 for k in projection.REMEDIES if k != "none"), light
    baseline("projection_chart", per_method_points(summary["rows"]), command=BLESS_COMMAND, tol=TOLERANCE)

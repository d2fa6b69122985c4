"""`python -m py_harness chart projection --quick`: every family is measured, the bias sweep
reaches both failure ends, and the reverse-projection sheet shows the artefact only without a
remedy."""

from __future__ import annotations

import csv

from py_harness.families import projection


def test_projection_chart_quick(tmp_path):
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

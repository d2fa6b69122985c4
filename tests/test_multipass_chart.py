"""`python -m py_harness chart multipass --quick` draws its charts and writes its tables, and
its measurements show what the charts claim."""

from __future__ import annotations

import csv
import json

from py_harness.families.multipass import chart as charts_multipass


def test_quick_chart_writes_its_files_and_finds_the_failure_region(tmp_path):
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


def test_quick_light_map_comparison_shows_the_lectures_trade(tmp_path):
    """The lecture's comparison: a tiled texture × a small light map beats one premultiplied
    texture of the same bytes, the small light map breaks at the lowest resolution (blocky
    shadows, light across the seam), and no padding bleeds at the seam."""
    from py_harness.families import light_maps as light_map_chart
    from py_harness.core.renderer import Renderer

    r = Renderer()
    try:
        rows, images, _ = light_map_chart.run(r, tmp_path, quick=True, frames=1)
    finally:
        r.close()
    light_map_chart.plot(tmp_path, rows, "test")
    assert (tmp_path / "light_maps.png").stat().st_size > 0
    tiled = {x["value"]: x for x in rows if x["method"] == "tiled × light map"}
    premultiplied = {x["value"]: x for x in rows if x["method"] == "premultiplied"}
    nopad = next(x for x in rows if x["method"] == "tiled × light map, no padding")
    # Bytes from the stats: the premultiplied atlas with its mips (4/3), the tile's 512² with
    # its mips plus the light map's one level.
    assert premultiplied[1024]["texture_bytes"] == 5592404
    assert tiled[64]["texture_bytes"] - tiled[16]["texture_bytes"] == 4 * (64 * 64 - 16 * 16)
    # Measured (quick, 160×120, reference 512² supersampled 4×4): tiled 64² 0.0100 FLIP at
    # 1.41 MB; premultiplied 256² 0.0174 at 0.35 MB, 1024² 0.0196 at 5.6 MB; tiled 16² 0.035
    # (seam 0.108); at the seam no padding 0.044 against 0.026 padded. Margins: 0.75 where
    # 0.57 was measured, 3× where 3.5×, 1.3× where 1.7×.
    assert tiled[64]["flip_vs_reference"] < 0.75 * min(p["flip_vs_reference"] for p in premultiplied.values())
    assert tiled[16]["flip_vs_reference"] > 3 * tiled[64]["flip_vs_reference"]
    assert nopad["flip_seam"] > 1.3 * tiled[64]["flip_seam"]

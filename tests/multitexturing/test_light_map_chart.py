"""The light map chart (`py_harness.light_map_chart`, shown on the multitexturing page) in its
quick form: a tiled texture × a small light map against one premultiplied texture of the same
bytes, its failure at the lowest resolution, and the seam without padding."""

from __future__ import annotations


def test_quick_light_map_comparison_shows_the_lectures_trade(tmp_path):
    """The lecture's comparison: a tiled texture × a small light map beats one premultiplied
    texture of the same bytes, the small light map breaks at the lowest resolution (blocky
    shadows, light across the seam), and no padding bleeds at the seam."""
    from py_harness.core.renderer import Renderer
    from py_harness.families import light_maps as light_map_chart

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

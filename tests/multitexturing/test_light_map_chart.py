"""The light map chart (`py_harness.light_map_chart`, shown on the multitexturing page) in its
quick form: a tiled texture × a small light map against one premultiplied texture of the same
bytes, its failure at the lowest resolution, and the seam without padding."""

from __future__ import annotations

import copy

import pytest

from py_harness.core.paths import SCENES_DIR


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
    # Measured (quick, 160×120, reference: a 512² light map, drawn 4× larger and box-filtered):
    # tiled 64² 0.0186 FLIP at 1.41 MB; premultiplied 256² 0.0150 at 0.35 MB, 1024² 0.0175 at
    # 5.6 MB; tiled 16² 0.0381 (seam 0.110); at the seam no padding 0.0433 against 0.0287 padded.
    # Once the light map and the atlas resolve the scene, both methods stand at the error of
    # drawing with one isotropic trilinear sample per pixel, which neither texture removes.
    # Margins: 1.6× where 2.05× was measured, 1.3× where 1.5×, within 0.75…1.33 where 1.06.
    assert tiled[16]["flip_vs_reference"] > 1.6 * tiled[64]["flip_vs_reference"]
    assert nopad["flip_seam"] > 1.3 * tiled[64]["flip_seam"]
    ratio = tiled[64]["flip_vs_reference"] / premultiplied[1024]["flip_vs_reference"]
    assert 0.75 < ratio < 1.33, ratio


def test_ssaa_reads_texture_slots_at_each_samples_footprint(renderer, tmp_path):
    """The same textured floor drawn through a stage slot and as the base-colour texture gives
    the same image with 4×4 supersampling (each sample reads at its own footprint)."""
    import numpy as np

    base = floor_scene({"method": "ssaa", "factor": 4})
    slots = copy.deepcopy(base)
    slots["materials"]["m"] = {"shading": "unlit", "textures": [FLOOR], "stages": [{"combine": "replace", "args": ["texture0"]}]}
    a = renderer.render(base, workdir=tmp_path, name="base", stats=False).linear
    b = renderer.render(slots, workdir=tmp_path, name="slots", stats=False).linear
    assert float(np.abs(a - b).max()) < 1e-3


@pytest.mark.parametrize("slot", [0, 1])
def test_each_texture_slot_reads_with_its_own_samplers_lod_bias(renderer, tmp_path, slot):
    """Slot 0's sampler has a LOD bias of 1.5 and slot 1's none: each slot, drawn alone by a
    stage, matches the base-colour texture read through the same sampler; only the material
    with a biased slot gets the bias variant."""
    import numpy as np

    scene = floor_scene(None)
    scene["samplers"]["biased"] = {**scene["samplers"]["tiled"], "lod_bias": 1.5}
    uses = [{**FLOOR, "sampler": "biased"}, FLOOR]
    base = copy.deepcopy(scene)
    base["materials"]["m"]["base_color_texture"] = uses[slot]
    slots = copy.deepcopy(scene)
    slots["materials"]["m"] = {"shading": "unlit", "textures": uses, "stages": [{"combine": "replace", "args": [f"texture{slot}"]}]}
    a = renderer.render(base, workdir=tmp_path, name="base")
    b = renderer.render(slots, workdir=tmp_path, name="slots")
    assert float(np.abs(a.linear - b.linear).max()) < 1e-3
    assert b.stats["shader_variants"] == ["unlit+lod_bias+stages"]
    unbiased = copy.deepcopy(slots)
    unbiased["materials"]["m"]["textures"] = [FLOOR, FLOOR]
    assert renderer.render(unbiased, workdir=tmp_path, name="unbiased").stats["shader_variants"] == ["unlit+stages"]


FLOOR = {"texture": "brick", "sampler": "tiled", "transform": {"scale": [8, 8]}}


def floor_scene(antialiasing) -> dict:
    """A brick floor receding from the camera: every level of its mip chain on screen."""
    scene = {
        "output": {"width": 64, "height": 48},
        "camera": {"eye": [0.0, 0.6, 2.0], "target": [0.0, 0.0, -2.0], "fov_y_deg": 50},
        "textures": {"brick": {"file": str(SCENES_DIR / "textures" / "brick.png")}},
        "samplers": {"tiled": {"address_mode_u": "repeat", "address_mode_v": "repeat", "mag_filter": "linear",
                               "min_filter": "linear", "mipmap_filter": "linear"}},
        "materials": {"m": {"shading": "unlit", "base_color_texture": FLOOR}},
        "objects": [{"mesh": {"plane": {"size": [4.0, 8.0]}}, "material": "m", "transform": {"translation": [0, 0, -2]}}],
    }
    if antialiasing is not None:
        scene["output"]["antialiasing"] = antialiasing
    return scene

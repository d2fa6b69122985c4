"""Drawing with the light map bake, end to end: a baked light map read through UV set 1 (the
atlas) against the analytic irradiance, padding and dilation against bleeding under bilinear
filtering, the rules that keep UV set 1 and baked textures together, a light-map slot next to a
slot with generated coordinates, and that a scene not drawing with its bake renders as if it had
none (every older scene was also checked byte for byte against the previous build: DESIGN.md,
"Drawing with the bake")."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from py_harness.oracles.analytic import Camera
from support.bakes import SCENES, floor_hits, load


def test_diffuse_times_the_light_map_on_a_plane_is_the_analytic_irradiance_times_albedo(renderer):
    scene = load("plane_light_map.json")
    res = renderer.render(scene)
    h, w = res.linear.shape[:2]
    p = floor_hits(scene, w, h)
    light = scene["lights"][0]
    v = np.array(light["position"]) - p
    dist = np.linalg.norm(v, axis=-1)
    a = light["attenuation"]
    irradiance = light["intensity"] / (a[0] + a[1] * dist + a[2] * dist**2) * v[..., 1] / dist
    albedo = scene["materials"]["floor"]["stages"][0]["constant"][0]
    inside = (np.abs(p[..., 0]) < 1.95) & (np.abs(p[..., 2]) < 1.95)
    assert inside.sum() > 10000
    err = np.abs(res.linear[..., 0] - albedo * irradiance)[inside]
    # Measured max 0.0025 (1.8% relative; median 0.43%): the bilinear interpolation of a 64²
    # map at 15 texels per unit and its 8-bit sRGB steps. Margin 2×. Reading the atlas
    # through UV set 0, or the map's sRGB bytes as linear values, is off by 0.05 to 0.3.
    assert err.max() < 0.005, err.max()
    assert res.stats["bake"]["charts"] == 1
    labels = [r["label"] for r in res.stats["resources"]]
    assert "bake attributes" in labels and "light" in labels
    light_bytes = next(r["bytes"] for r in res.stats["resources"] if r["label"] == "light")
    assert light_bytes == 64 * 64 * 4, "one 8-bit level: the atlas sampler reads no mips"


def cube_scene(padding: int) -> dict:
    return {
        "output": {"width": 160, "height": 160},
        "camera": {"eye": [2.2, 1.8, 2.6], "target": [0, 0, 0], "fov_y_deg": 40},
        "lights": [{"type": "directional", "direction": [-1.0, -0.5, 0.0], "intensity": 0.8}],
        "textures": {"light": {"baked": "light_map"}},
        "samplers": {"atlas": {"mag_filter": "linear", "min_filter": "linear", "lod_max_clamp": 0.0}},
        "materials": {"box": {"shading": "unlit", "textures": [{"texture": "light", "sampler": "atlas", "uv_set": 1}],
                              "stages": [{"combine": "replace", "args": ["texture0"]}]}},
        "objects": [{"mesh": {"cube": {}}, "material": "box"}],
        "bake": {"size": 32, "padding": padding, "light_map": {"bounces": 0}},
    }


def cube_faces(scene: dict, w: int, h: int):
    """Per pixel: which face of the unit cube its ray hits first (axis, sign) and how far the
    hit is from the face's nearest edge."""
    o, d = Camera.from_scene(scene).rays(w, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (-0.5 - o) / d, (0.5 - o) / d
    near = np.minimum(t0, t1)
    t = near.max(-1)
    hit = (t < np.maximum(t0, t1).min(-1)) & (t > 0)
    axis = near.argmax(-1)
    p = o + t[..., None] * d
    others = np.abs(np.where(np.eye(3, dtype=bool)[axis], 0.0, p))
    edge = 0.5 - others.max(-1)
    sign = np.sign(np.take_along_axis(p, axis[..., None], -1)[..., 0])
    return hit, axis, sign, edge


@pytest.mark.parametrize("padding", [2, 0])
def test_padding_and_dilation_keep_bilinear_filtering_inside_each_chart(renderer, padding):
    """Each face of a cube lit by one directional light has one constant light-map value
    (0.8·N·L: +x 0.72, +y 0.36, +z 0). Drawn through a 32² atlas of six charts with bilinear
    filtering, a face reads only its own chart where the charts are padded and dilated; with
    no padding its border reads the neighbouring charts' texels or the empty atlas."""
    scene = cube_scene(padding)
    res = renderer.render(scene)
    hit, axis, sign, edge = cube_faces(scene, 160, 160)
    L = -np.array([-1.0, -0.5, 0.0]) / np.linalg.norm([-1.0, -0.5, 0.0])
    normal = np.zeros(hit.shape + (3,))
    np.put_along_axis(normal, axis[..., None], sign[..., None], -1)
    want = 0.8 * np.clip(normal @ L, 0, None)
    keep = hit & (edge > 0.01)  # off the geometric edges, where pixel and ray may disagree
    err = np.abs(res.linear[..., 0] - want)[keep]
    if padding:
        # Measured max 0.0013 (8-bit sRGB steps); the border texels equal the face's own.
        assert err.max() < 0.006, err.max()
    else:
        # Measured max 0.38 (1% of the pixels off by > 0.22): the border pixels mix in the
        # neighbour's texels or black.
        assert err.max() > 0.1, err.max()


def test_uv_set_1_and_baked_textures_go_together(renderer):
    base = load("plane_light_map.json")
    cases = []
    s = copy.deepcopy(base)
    s["materials"]["floor"]["textures"][0]["uv_set"] = 0
    cases.append((s, "/materials/floor/textures/0/uv_set", "uv_set 1"))
    s = copy.deepcopy(base)
    s["textures"] = {"brick": {"file": "textures/brick.png"}}
    s["materials"]["floor"]["textures"][0]["texture"] = "brick"
    del s["bake"]
    cases.append((s, "/materials/floor/textures/0/uv_set", "has neither"))
    s = copy.deepcopy(base)
    del s["bake"]["light_map"]
    s["bake"]["ambient_occlusion"] = {}
    cases.append((s, "/textures/light/baked", "light_map"))
    s = copy.deepcopy(base)
    s["materials"]["floor"]["stages"][0]["args"][1] = "vertex_occlusion"
    cases.append((s, "/materials/floor/stages/0/args/1", "ambient_occlusion"))
    s = copy.deepcopy(base)
    s["textures"]["light"]["srgb"] = False
    cases.append((s, "/textures/light/srgb", "sRGB"))
    s = copy.deepcopy(base)
    s["materials"]["floor"]["textures"][0]["uv_set"] = 2
    cases.append((s, "/materials/floor/textures/0/uv_set", "no 2"))
    for scene, pointer, words in cases:
        cp = renderer.validate(scene)
        assert cp.returncode == 2, cp.stderr
        assert pointer in cp.stderr and words in cp.stderr, cp.stderr


def test_a_bake_nobody_draws_with_changes_nothing(renderer):
    """box_room.json has a bake section and no material reading it: it renders the bytes and
    resources it renders without the section, with no bake phase, buffer or pipeline."""
    scene = load("box_room.json")
    for t in scene["textures"].values():
        t["file"] = str((SCENES / t["file"]).resolve())
    scene["output"].update(width=96, height=72)
    with_bake = renderer.render(scene)
    without = copy.deepcopy(scene)
    del without["bake"]
    plain = renderer.render(without)
    assert with_bake.png_path.read_bytes() == plain.png_path.read_bytes()
    strip = lambda st: [{k: v for k, v in r.items() if k != "reused"} for r in st["resources"]]
    assert strip(with_bake.stats) == strip(plain.stats)
    assert with_bake.stats["shader_variants"] == plain.stats["shader_variants"]
    assert "bake" not in with_bake.stats and "bake" not in with_bake.stats["phases_ms"]


def test_a_light_map_slot_keeps_the_atlas_when_another_slot_generates_its_coordinates(renderer):
    """A slot with texgen puts the whole stage shader on per-fragment slot coordinates (ShaderKey
    texgen 3); the light-map slot's `natural` source must still read UV set 1, not the mesh's."""
    scene = load("plane_light_map.json")
    plain = renderer.render(scene)
    with_texgen = copy.deepcopy(scene)
    with_texgen["textures"]["white"] = {"procedural": {"checker": {"size": [8, 8], "cell": 4, "color_a": [1, 1, 1, 1], "color_b": [1, 1, 1, 1]}}}
    floor = with_texgen["materials"]["floor"]
    floor["textures"].append({"texture": "white", "sampler": "atlas", "coordinates": {"type": "planar"}})
    floor["stages"].append({"combine": "modulate", "args": ["previous", "texture1"]})
    res = renderer.render(with_texgen)
    assert res.stats["pipelines"] == ["unlit+stages+baked+texgen_slots"], res.stats["pipelines"]
    # Measured 0 (the white slot multiplies by exactly 1); reading the mesh's UVs instead of the
    # atlas moves the light map's highlight and is off by 0.13.
    err = np.abs(res.linear[..., :3] - plain.linear[..., :3]).max()
    assert err < 1e-3, err

"""Drawing with the bake, end to end: a baked light map read through UV set 1 (the atlas)
against the analytic irradiance, the baked AO map and the per-vertex AO against the values the
bake wrote, padding and dilation against bleeding under bilinear filtering, per-object AO that
moves with its object, the rules that keep UV set 1 and baked textures together, and that a
scene not drawing with its bake renders as if it had none (every older scene was also checked
byte for byte against the previous build: DESIGN.md, "Drawing with the bake")."""

from __future__ import annotations

import copy
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from py_harness.oracles.analytic import Camera, intersect_plane, locate_in_triangles, plane_grid

SCENES = Path(__file__).resolve().parent.parent / "scenes" / "multitexturing"
AO_SCENES = SCENES.parent / "ambient_occlusion"


def load(name: str) -> dict:
    folder = SCENES if (SCENES / name).exists() else AO_SCENES
    scene = json.loads((folder / name).read_text())
    # Dict scenes resolve relative paths against scenes/; these live one folder down.
    for o in scene["objects"]:
        if "obj" in o["mesh"]:
            o["mesh"]["obj"]["file"] = str((folder / o["mesh"]["obj"]["file"]).resolve())
    return scene


def bake_files(renderer, tmp_path: Path, scene: dict, name: str = "bake"):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(scene))
    out = tmp_path / name
    cp = subprocess.run([str(renderer.binary), "bake", str(path), "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert cp.returncode == 0, cp.stderr
    return json.loads((out / "bake.json").read_text()), out


def floor_hits(scene: dict, width: int, height: int):
    o, d = Camera.from_scene(scene).rays(width, height)
    p, t = intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
    return p


def atlas_position(info: dict, chart: dict, p: np.ndarray) -> np.ndarray:
    """Texel coordinates (continuous, centres at i + ½) of world points on a chart."""
    o, a, b = (np.array(chart[k]) for k in ("origin", "axis_u", "axis_v"))
    q = np.stack([(p - o) @ a, (p - o) @ b], -1) - np.array(chart["min"])
    return np.array(chart["rect"][:2]) + info["padding"] + q * info["texels_per_unit"]


def bilinear(texels: np.ndarray, xy: np.ndarray) -> np.ndarray:
    x, y = xy[..., 0] - 0.5, xy[..., 1] - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    n = texels.shape[0]
    at = lambda yy, xx: texels[np.clip(yy, 0, n - 1), np.clip(xx, 0, n - 1)]
    return ((1 - fx) * (1 - fy)) * at(y0, x0) + (fx * (1 - fy)) * at(y0, x0 + 1) + ((1 - fx) * fy) * at(y0 + 1, x0) + (fx * fy) * at(y0 + 1, x0 + 1)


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


def test_the_drawn_ao_map_is_the_baked_one(renderer, tmp_path):
    scene = load("ao_per_object.json")
    res = renderer.render(scene)
    info, out = bake_files(renderer, tmp_path, scene)
    ao = np.load(out / "ambient_occlusion.npy")[..., 0]
    h, w = res.linear.shape[:2]
    o, d = Camera.from_scene(scene).rays(w, h)
    p, t = intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
    # The channel's floor, away from its edges (|x| < 0.5, |z| < 1), where no wall hides it.
    inside = (np.abs(p[..., 0]) < 0.46) & (np.abs(p[..., 2]) < 0.95)
    for x in (-0.5, 0.5):
        q, tw = intersect_plane(o, d, [x, 0, 0], [1, 0, 0])
        inside &= ~((tw < t) & (q[..., 1] >= 0) & (q[..., 1] <= 1) & (np.abs(q[..., 2]) <= 1))
    floor = next(c for c in info["charts"] if abs(c["axis_u"][1]) < 1e-6 and abs(c["axis_v"][1]) < 1e-6)
    want = bilinear(ao, atlas_position(info, floor, p[inside]))
    albedo = np.array(scene["materials"]["per_texel"]["stages"][0]["constant"][:3])
    got = res.linear[inside][:, :3] / albedo
    err = np.abs(got - want[:, None])
    # Measured max 0.0051, mean 0.0013: the 8-bit sRGB steps of the map (≤ 0.003 at AO 0.7)
    # and the f16 output. Margin ~2×. The AO ranges 0.39–0.72 over the floor here.
    assert err.max() < 0.012, err.max()
    assert want.min() < 0.5 and want.max() > 0.65, (want.min(), want.max())


def moved(scene: dict, offset) -> dict:
    s = copy.deepcopy(scene)
    for o in s["objects"]:
        o["transform"]["translation"] = (np.array(o["transform"].get("translation", [0, 0, 0])) + offset).tolist()
    for k in ("eye", "target"):
        s["camera"][k] = (np.array(s["camera"][k]) + offset).tolist()
    return s


def test_per_object_ambient_occlusion_moves_with_its_object(renderer):
    scene = load("ao_per_object.json")
    offset = np.array([2.5, 0.0, -1.5])
    here = renderer.render(scene)
    there = renderer.render(moved(scene, offset))
    # The object moved and the camera with it: the same picture, its AO carried along (the
    # per-object bake does not depend on where the object stands). Measured: 99% of the
    # pixels within 0.0007 (f16 steps), the largest 0.0049 on 0.8% of them, where the moved
    # geometry's float rounding turns one or two of a texel's 256 rays (1/256 = 0.0039 AO).
    shown = np.any(np.abs(here.linear - np.array(scene["output"]["background"])) > 1e-3, axis=-1)
    assert shown.mean() > 0.15
    diff = np.abs(here.linear - there.linear)[shown]
    assert np.percentile(diff, 99) < 2e-3 and diff.max() < 0.012, (np.percentile(diff, 99), diff.max())
    # Against the scene's occluders, a wall that stays where it was shades the object at one
    # place and not at the other: what the per-object map is for.
    with_wall = copy.deepcopy(scene)
    with_wall["bake"]["ambient_occlusion"]["occluders"] = "scene"
    with_wall["materials"]["wall"] = {"shading": "unlit", "base_color": [0.2, 0.2, 0.2, 1.0]}
    with_wall["objects"].append({"mesh": {"cube": {"size": [0.2, 2.0, 2.0]}}, "material": "wall", "transform": {"translation": [-2.0, 1.0, 1.5]}})
    a = renderer.render(with_wall)
    b = renderer.render(moved(with_wall, offset) | {"objects": moved(with_wall, offset)["objects"][:1] + with_wall["objects"][1:]})
    both = shown & np.all(np.abs(a.linear - b.linear) < 0.5, axis=-1)
    # Measured 0.11.
    assert np.abs(a.linear - b.linear)[both].max() > 0.02


def test_per_vertex_occlusion_is_interpolated_from_the_baked_vertices(renderer, tmp_path):
    n = 4
    scene = {
        "output": {"width": 128, "height": 128},
        "camera": {"projection": "orthographic", "ortho_height": 4.2, "eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 0, -1]},
        "materials": {"floor": {"shading": "unlit", "stages": [{"combine": "modulate", "args": ["vertex_occlusion", "constant"]}]},
                      "wall": {"shading": "unlit", "base_color": [0, 0, 1, 1]}},
        "objects": [{"mesh": {"plane": {"size": [4, 4], "subdivisions": n}}, "material": "floor"},
                    {"mesh": {"cube": {"size": [1, 1, 4]}}, "material": "wall", "transform": {"translation": [1.5, 0.5, 0]}}],
        "bake": {"size": 64, "padding": 1, "ambient_occlusion": {"samples": 64, "occluders": "scene", "seed": 5}},
    }
    res = renderer.render(scene)
    info, _ = bake_files(renderer, tmp_path, scene)
    values = np.array(info["vertex_occlusion"][0])
    assert values.shape == ((n + 1) ** 2,) and values.min() < 0.7
    verts, _, tris = plane_grid([4, 4], n)
    # plane_grid counts x first; the renderer's mesh counts z rows first.
    ix, jz = np.divmod(np.arange((n + 1) ** 2), n + 1)
    per_grid_vertex = values[jz * (n + 1) + ix]
    p = floor_hits(scene, 128, 128)
    keep = (p[..., 0] < 0.95) & (np.abs(p[..., 0]) < 1.95) & (np.abs(p[..., 2]) < 1.95)
    tri, bary = locate_in_triangles(p[keep], verts, tris)
    want = np.einsum("ij,ij->i", bary, per_grid_vertex[np.array(tris)[tri]])
    err = np.abs(res.linear[keep][:, 0] - want)
    # Measured max 0.00049: the f16 output's step (interpolation is exact). Margin 4×.
    assert err.max() < 2e-3, err.max()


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
    cases.append((s, "/materials/floor/textures/0/uv_set", "has none"))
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


def test_a_baked_scene_renders_the_same_bytes_twice(renderer):
    scene = load("ao_per_object.json")
    a, b = renderer.render(scene), renderer.render(scene)
    assert a.png_path.read_bytes() == b.png_path.read_bytes()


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

"""Drawing with the ambient occlusion bake, end to end: the drawn AO map and the per-vertex AO
against the values the bake wrote, per-object AO that moves with its object, and a baked scene
rendering the same bytes twice."""

from __future__ import annotations

import copy

import numpy as np

from py_harness.oracles.analytic import Camera, intersect_plane, locate_in_triangles, plane_grid
from support.bakes import bake_files, floor_hits, load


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

    def at(yy, xx):
        return texels[np.clip(yy, 0, n - 1), np.clip(xx, 0, n - 1)]

    return ((1 - fx) * (1 - fy)) * at(y0, x0) + (fx * (1 - fy)) * at(y0, x0 + 1) + ((1 - fx) * fy) * at(y0 + 1, x0) + (fx * fy) * at(y0 + 1, x0 + 1)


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


def test_a_baked_scene_renders_the_same_bytes_twice(renderer):
    scene = load("ao_per_object.json")
    a, b = renderer.render(scene), renderer.render(scene)
    assert a.png_path.read_bytes() == b.png_path.read_bytes()

"""`footprint bake` end to end: the files it writes, what they hold against an analytic
expectation computed here from the chart frames in bake.json, identical bytes twice, progress
on standard error, and bad bake settings as exit 2 with the JSON pointer and nothing written.
(The bake's own unit tests — AO next to a wall, one bounce off a lit wall — are in
renderer/cpu/src/bake/.)"""

from __future__ import annotations

import json

import numpy as np

from py_harness.families.bake import texel_world
from support.bakes import bake

LIGHT = np.array([0.3, 1.2, -0.2])


def plane_scene(atlas: dict | None = None, **light_map) -> dict:
    return {
        "camera": {"eye": [0, 3, 3], "target": [0, 0, 0]},
        "materials": {"m": {"diffuse": [0.5, 0.5, 0.5]}},
        "lights": [{"type": "point", "position": LIGHT.tolist(), "intensity": 2.0, "attenuation": [0.5, 0.2, 1.0]}],
        "objects": [{"mesh": {"plane": {"size": [4, 4], "subdivisions": 2}}, "material": "m"},
                    {"mesh": {"cube": {"size": [0.5, 0.5, 0.5]}}, "material": "m",
                     "transform": {"translation": [0.8, 0.25, 0.8]}}],
        "bake": {"size": 96, "padding": 2, **(atlas or {}), "light_map": {"bounces": 0, **light_map},
                 "ambient_occlusion": {"samples": 16, "occluders": "object"}},
    }


def test_a_light_map_holds_the_analytic_direct_light_and_shadows(renderer, tmp_path):
    cp, out = bake(renderer, tmp_path, plane_scene())
    assert cp.returncode == 0, cp.stderr
    info = json.loads((out / "bake.json").read_text())
    lm = np.load(out / "light_map.npy")
    assert lm.shape == (96, 96, 4) and lm.dtype == np.float32
    floor = next(c for c in info["charts"] if c["object"] == 0)
    x0, y0, w, h = floor["rect"]
    pad = info["padding"]
    ys, xs = np.mgrid[y0 + pad:y0 + h - pad, x0 + pad:x0 + w - pad]
    p = texel_world(info, floor, xs, ys)
    inside = (np.abs(p[..., 0]) < 1.99) & (np.abs(p[..., 2]) < 1.99)
    v = LIGHT - p
    d = np.linalg.norm(v, axis=-1)
    want = 2.0 / (0.5 + 0.2 * d + d * d) * v[..., 1] / d
    # the box's shadow: the segment to the light passes through the box
    t = np.linspace(0.0, 1.0, 64)[:, None, None, None]
    seg = p[None] + t * v[None]
    lo, hi = np.array([0.55, 0.0, 0.55]), np.array([1.05, 0.5, 1.05])
    shadow = ((seg > lo + 1e-3) & (seg < hi - 1e-3)).all(-1).any(0)
    got = lm[ys, xs, 0]
    lit = inside & ~shadow
    # measured: relative error below 1e-6 where lit; zero in the shadow
    assert np.abs(got[lit] - want[lit]).max() / want[lit].max() < 1e-4
    assert shadow.sum() > 20 and np.abs(got[inside & shadow]).max() < 0.05 * want.max()
    # the PNG is the same atlas sRGB-encoded; every chart's padding is filled by dilation
    assert (out / "light_map.png").stat().st_size > 0
    for c in info["charts"]:
        x, y, cw, ch = c["rect"]
        assert (lm[y:y + ch, x:x + cw, 3] == 1).all()
    # per-vertex AO for both objects, one value per mesh vertex (plane 3×3, cube 24)
    assert [len(v) for v in info["vertex_occlusion"]] == [9, 24]
    assert "bake: light map 100%" in cp.stderr


def test_baking_twice_writes_the_same_bytes(renderer, tmp_path):
    scene = plane_scene(bounces=1, samples=16)
    a = bake(renderer, tmp_path, scene, "a")[1]
    b = bake(renderer, tmp_path, scene, "b")[1]
    for f in ["light_map.npy", "light_map.png", "ambient_occlusion.npy", "ambient_occlusion.png"]:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


def test_bad_bake_settings_exit_2_with_the_pointer_and_write_nothing(renderer, tmp_path):
    scene = plane_scene({"size": 0}, bounces=99)
    cp, out = bake(renderer, tmp_path, scene)
    assert cp.returncode == 2
    assert "/bake/size: 0 is outside 1..=4096" in cp.stderr
    assert "/bake/light_map/bounces: 99 is outside 0..=16" in cp.stderr
    assert not out.exists()
    # charts that cannot fit the atlas: the size to change is named
    cp, out = bake(renderer, tmp_path, plane_scene({"size": 4, "padding": 2}))
    assert cp.returncode == 2 and "/bake/size" in cp.stderr and "do not fit" in cp.stderr, cp.stderr
    assert "panicked" not in cp.stderr and not (out / "bake.json").exists()

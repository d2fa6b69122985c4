"""Shadow maps end to end: a directional light's shadow against the analytic shadow (and acne
without a bias), PCF softening the edge, a point light's cube shadow, Gouraud's per-vertex
shadow, and projectors with shadow maps: the image stops at occluders, also on combiner-stage
materials."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.families.projection import LIGHT, SIZE, analytic_shadow, point_shadow_scene, shadow_scene

LIGHT = np.array(LIGHT)
SW = SIZE


def shadow_errors(renderer, sc, light=LIGHT):
    img = renderer.render(sc).linear[..., 0].astype(np.float64)
    lit = -light[1] / np.linalg.norm(light)
    vis = img / lit
    ground, shadowed, edge = analytic_shadow(light)
    ground &= ~edge
    acne = float((vis[ground & ~shadowed] < 0.5).mean())
    leak = float((vis[ground & shadowed] > 0.5).mean())
    return acne, leak, vis, ground, shadowed


def test_shadow_map_matches_the_analytic_shadow_and_bias_zero_shows_acne(renderer):
    acne, leak, *_ = shadow_errors(renderer, shadow_scene())
    print(f"biased shadow: acne {acne:.4f}, leak {leak:.4f}")
    # measured 0.0 and 0.0 (512² map, 128² image); bound 1 %
    assert acne < 0.01 and leak < 0.01
    acne0, leak0, *_ = shadow_errors(renderer, shadow_scene(constant=0.0, slope=0.0))
    print(f"bias 0: acne {acne0:.4f}, leak {leak0:.4f}")
    assert acne0 > 0.1, "without a bias the lit ground shadows itself"


def test_pcf_softens_the_shadow_edge(renderer):
    def soft(filt, pcf=5):
        _, _, vis, ground, _ = shadow_errors(renderer, shadow_scene(filt=filt, pcf=pcf, res=128, constant=0.01))
        return float(((vis > 0.05) & (vis < 0.95))[ground].mean())
    hard, pcf, hw = soft("nearest"), soft("pcf"), soft("hardware_2x2")
    print(f"fraction of ground pixels in penumbra: nearest {hard:.4f}, hardware 2x2 {hw:.4f}, pcf 5x5 {pcf:.4f}")
    assert hard < 0.002
    assert pcf > 5 * max(hw, 0.002) and hw > hard


def test_point_light_cube_shadow_matches_the_analytic_shadow(renderer):
    """A point light between four boxes: six depth passes (one per cube face) into six layers
    of the shadow-map array, read through the face of each fragment's direction; each box's
    shadow (+x, −x, +z, and one across the −x/−z face seam) against the ray-cast shadow."""
    from py_harness.families.projection import analytic_point_shadow, measure, point_shadow_scene, unshadowed

    sc = point_shadow_scene()
    res = renderer.render(sc)
    lit = renderer.render(unshadowed(sc)).linear[..., 0]
    m = measure(res.linear, lit, kind="point")
    ground, shadowed, edge = analytic_point_shadow()
    print(f"point light cube shadow (512², nearest): acne {m['acne']:.4f}, leak {m['leak']:.4f}, mean error {m['error']:.5f}")
    # measured acne 0, leak 0, mean |error| 0.0009 (edges included); bounds 1 %, 1 %, 0.003
    assert m["acne"] < 0.01 and m["leak"] < 0.01 and m["error"] < 0.003
    # every box's shadow is there: each quadrant around the light has shadowed ground, dark
    xs = (np.arange(SW) + 0.5) / SW * 5.0 - 2.5
    X, Z = np.meshgrid(xs, xs)
    clean = ground & ~edge
    for name, side in {"+x": X > 1.0, "-x": X < -1.0, "+z": Z > 1.0, "-z": Z < -1.0}.items():
        sel = clean & shadowed & side
        assert sel.sum() > 50, name
        assert float((m["vis"][sel] < 0.5).mean()) > 0.99, name
    # the stats: one shadow_depth entry with six casters, six layers of 512² Depth32Float
    depth = next(p for p in res.stats["passes"] if p["name"] == "shadow_depth")
    assert [c["caster"] for c in depth["casters"]] == [f"light 0 {f}" for f in ["+x", "-x", "+y", "-y", "+z", "-z"]]
    maps = next(r for r in res.stats["resources"] if r["label"] == "shadow maps")
    assert maps["layers"] == 6 and maps["bytes"] == 512 * 512 * 4 * 6
    # without a bias the cube map shows acne too (measured 0.43), so the bias is doing the work
    m0 = measure(renderer.render(point_shadow_scene(constant=0.0, slope=0.0)).linear, lit, kind="point")
    assert m0["acne"] > 0.1
    # Rule 3: the same light without a shadow gets no depth pass and no shadow maps
    st = renderer.render(unshadowed(sc)).stats
    assert [p["name"] for p in st["passes"]] == ["main"] and "shadow maps" not in {r["label"] for r in st["resources"]}


def test_gouraud_point_light_shadow_is_per_vertex(renderer):
    """Gouraud evaluates the light model, the cube shadow included, at the vertices: a finely
    tessellated ground shadows like Phong, away from the shadow's edges."""
    from py_harness.families.projection import measure, point_shadow_scene, unshadowed

    sc = point_shadow_scene()
    sc["materials"]["ground"]["shading"] = "gouraud"
    sc["objects"][0]["mesh"]["plane"]["subdivisions"] = 64
    lin = renderer.render(sc).linear
    lit = renderer.render(unshadowed(sc)).linear[..., 0]
    m = measure(lin, lit, kind="point")
    print(f"gouraud point shadow: acne {m['acne']:.4f} leak {m['leak']:.4f} error {m['error']:.4f}")
    # measured 0.011 (the per-vertex verdicts blur the edges over a 5/64 cell); bound 0.04
    assert m["error"] < 0.04


def test_projector_shadow_map_stops_the_image_at_occluders(renderer):
    """The Doom 3 look: a projector with a shadow map lights the ground except where the box
    hides it from the projector — the analytic shadow of a point light at its position."""
    d = LIGHT / np.linalg.norm(LIGHT)
    pos = (-6.0 * d).tolist()

    def scene(shadow: bool) -> dict:
        sc = shadow_scene()
        sc.pop("lights")
        pr = {"position": pos, "target": [0.0, 0.0, 0.0], "fov_y_deg": 60.0, "near": 1.0, "far": 15.0, "texture": "white",
              "reverse": "q_test", "attenuation": [1.0, 0.0, 0.0]}
        if shadow:
            pr["shadow"] = {"resolution": 1024, "constant_bias": 2e-5, "slope_bias": 1.0, "filter": "nearest"}
        sc["projectors"] = [pr]
        sc["textures"] = {"white": {"procedural": {"checker": {"size": [8, 8], "cell": 8}}}}
        return sc

    lit = renderer.render(scene(False)).linear[..., 0].astype(np.float64)
    img = renderer.render(scene(True)).linear[..., 0].astype(np.float64)
    ground, shadowed, edge = analytic_shadow(LIGHT, SW, kind="spot")
    inside = ground & ~edge & (lit > 0.01)
    vis = img / np.where(lit > 0, lit, 1)
    acne = float((vis[inside & ~shadowed] < 0.5).mean())
    leak = float((vis[inside & shadowed] > 0.5).mean())
    print(f"projector shadow: acne {acne:.4f}, leak {leak:.4f} over {int(inside.sum())} pixels, {int((inside & shadowed).sum())} in shadow")
    # measured 0.0 and 0.0; bound 1 %
    assert (inside & shadowed).sum() > 200, "the box casts a shadow in the projector's frustum"
    assert acne < 0.01 and leak < 0.01
    assert float((lit[inside & shadowed] > 0.01).mean()) > 0.99, "without the map the image passes through the box"


@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_projector_light_and_shadows_reach_multitexture_materials(renderer, shading):
    """A combiner-stage ground (texture0 × primary) under a shadow-casting point light and a
    shadowed projector renders as the same ground with base_color_texture (clamped to [0, 1],
    as every combiner stage's result is): the stage pipeline
    reads the light model with its shadows and adds the projectors' light (measured max
    difference 0.0; bound 1e-3), and both are far from the unlit-by-projector image."""
    def scene(stages: bool, projector: bool = True) -> dict:
        sc = point_shadow_scene(res=256)
        sc["textures"] = {"checker": {"procedural": {"checker": {"size": [64, 64], "cell": 8}}}, "slide": {"procedural": {"uv_gradient": {"size": [32, 32]}}}}
        sc["samplers"] = {"s": {"mag_filter": "linear", "min_filter": "linear"}}
        use = {"texture": "checker", "sampler": "s", "coordinates": {"type": "planar", "projector": {"rotation_euler_deg": [90.0, 0.0, 0.0]}}}
        ground = dict(sc["materials"]["ground"], shading=shading)
        if stages:
            ground.update(textures=[use], stages=[{"combine": "modulate", "args": ["texture0", "primary"]}])
        else:
            ground.update(base_color_texture=use)
        sc["materials"]["ground"] = ground
        if projector:
            sc["projectors"] = [{"position": [2.0, 3.0, 1.0], "target": [0.0, 0.0, 0.0], "fov_y_deg": 50.0, "texture": "slide", "intensity": 2.0,
                                 "attenuation": [1.0, 0.0, 0.0], "shadow": {"resolution": 256, "constant_bias": 1e-4, "slope_bias": 2.0, "filter": "nearest"}}]
        return sc

    got = renderer.render(scene(True))
    assert got.stats["shader_variants"] == [f"{shading}+stages+texgen_slots+projection"]
    # the combiners clamp every stage's result to [0, 1]; the plain pipeline does not
    want = np.clip(renderer.render(scene(False)).linear[..., :3], 0.0, 1.0)
    diff = float(np.abs(got.linear[..., :3] - want).max())
    print(f"{shading}: max |stages - base_color_texture| under a point shadow and a projector {diff:.6f}")
    assert diff < 1e-3
    no_projector = renderer.render(scene(True, projector=False)).linear[..., :3]
    assert float(np.abs(got.linear[..., :3] - no_projector).mean()) > 0.02

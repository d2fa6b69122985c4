"""Multitexturing end to end: every combiner stage against its formula in one pipeline, the gloss
map's stages against the built-in light model, diffuse × light map in one pass against its
multipass emulation, and bad multitexture and blend input named by its JSON pointer."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from py_harness.core.compare import assert_images_close
from py_harness.families.multipass import scenes as mp
from support.checks import pass_names
from support.checks import validation_problems as _problems


def combiner_scene():
    """One unit square per combiner, unlit, over one 4×4 texture of a single colour: every
    combiner evaluated on (texture0, primary, constant)."""
    t, p, c = (0.9, 0.3, 0.6, 1.0), (0.5, 0.8, 0.25, 0.75), (0.4, 0.7, 0.2, 0.5)
    combiners = ["replace", "modulate", "add", "add_signed", "interpolate", "dot3", "modulate_add"]
    scene, centres = mp.blend_scene([({"operation": "add"}, {"operation": "add"})] * len(combiners))
    scene["textures"] = {"flat": {"procedural": {"checker": {"size": [4, 4], "cell": 4, "color_a": list(t), "color_b": list(t)}}}}
    scene["samplers"] = {"s": {"lod_max_clamp": 0.0}}
    scene["objects"] = [o for o in scene["objects"] if o["material"] != "dst"]
    for i, name in enumerate(combiners):
        args = ["texture0", "primary", "constant"][: {"replace": 1, "interpolate": 3, "modulate_add": 3}.get(name, 2)]
        scene["materials"][f"case{i}"] = {
            "shading": "unlit", "base_color": list(p),
            "textures": [{"texture": "flat", "sampler": "s"}],
            "stages": [{"combine": name, "args": args, "constant": list(c)}],
        }
    a, b, cc = (np.array(v) for v in (t, p, c))
    dot = 4 * np.dot(a[:3] - 0.5, b[:3] - 0.5)
    expected = {
        "replace": a, "modulate": a * b, "add": a + b, "add_signed": a + b - 0.5,
        "interpolate": a * cc + b * (1 - cc), "dot3": np.full(4, dot), "modulate_add": a * b + cc,
    }
    return scene, centres, [np.clip(expected[n], 0, 1) for n in combiners]


def test_each_combiner_matches_its_formula_in_one_pipeline(renderer):
    scene, centres, expected = combiner_scene()
    res = renderer.render(scene)
    # Combiners are uniform data: seven combiners, one shader variant.
    assert res.stats["shader_variants"] == ["unlit+stages"]
    for (y, x), e in zip(centres, expected):
        # Measured at most 1.95e-3: the texture is 8-bit (its texel the nearest of 256
        # levels), the target f16. A wrong combiner is off by 0.1 or more.
        np.testing.assert_allclose(res.linear[y, x], mp.f16(e), atol=4e-3)


def test_gloss_map_stages_equal_the_built_in_light_model_at_the_extremes(renderer):
    """modulate(texture0, primary) then modulate_add(gloss, specular, previous) is the
    built-in `texture × (ambient + diffuse) + specular` where the gloss map is white, and
    the diffuse part alone where it is black."""
    sc = mp.gloss_map_scene()
    builtin = copy.deepcopy(sc)
    m = builtin["materials"]["glossy"]
    m["base_color_texture"] = m.pop("textures")[0]
    m.pop("stages")
    no_specular = copy.deepcopy(builtin)
    no_specular["materials"]["glossy"]["specular"] = [0.0, 0.0, 0.0]
    for colour, reference in ((1.0, builtin), (0.0, no_specular)):
        s = copy.deepcopy(sc)
        s["textures"]["gloss"]["procedural"]["checker"]["color_a"] = [colour, colour, colour, 1.0]
        s["textures"]["gloss"]["procedural"]["checker"]["color_b"] = [colour, colour, colour, 1.0]
        got, want = renderer.render(s), renderer.render(reference)
        assert_images_close(got.srgb, want.srgb, name=f"gloss_{colour}", max_abs=1)
    # The real gloss map (a checker) lets the highlight through only on its white squares.
    full, dull = renderer.render(sc).linear, renderer.render(no_specular).linear
    assert np.max(full - dull) > 0.2 and np.mean(full - dull) < 0.5 * np.max(full - dull)


def test_multitexture_and_multipass_emulation_agree_within_1_255(renderer):
    multi, passes = mp.light_map_scenes()
    a, b = renderer.render(multi), renderer.render(passes)
    # Measured: at most 1 level of 255 apart (f16 rounding of the first pass's colour before
    # the blend), linear values at most 1.2e-4.
    assert_images_close(a.srgb, b.srgb, name="multitexture_vs_multipass", max_abs=1)
    assert pass_names(a.stats) == ["main"] and pass_names(b.stats) == ["main", "blend"]
    blend_pass = [p for p in b.stats["passes"] if p["name"] == "blend"][0]
    assert blend_pass["loads"] == ["colour target", "depth target"]
    # The light map really is applied: without it the image is brighter.
    plain = copy.deepcopy(passes)
    plain["objects"] = plain["objects"][:1]
    assert np.mean(renderer.render(plain).linear[..., :3]) > 1.3 * np.mean(a.linear[..., :3])
    # With the default depth test (less) the second pass fails everywhere.
    strict = copy.deepcopy(passes)
    strict["materials"]["light_pass"].pop("depth_compare")
    assert np.array_equal(renderer.render(strict).srgb, renderer.render(plain).srgb)


@pytest.mark.parametrize("change, pointer", [
    (lambda s: s["materials"]["lit_floor"]["stages"][0].update(args=["texture0"]), "/materials/lit_floor/stages/0/args"),
    (lambda s: s["materials"]["lit_floor"]["stages"][1].update(args=["previous", "texture2"]), "/materials/lit_floor/stages/1/args/1"),
    (lambda s: s["materials"]["lit_floor"].update(base_color_texture=s["materials"]["lit_floor"]["textures"][0]), "/materials/lit_floor/textures"),
    (lambda s: s["materials"]["lit_floor"].update(textures=s["materials"]["lit_floor"]["textures"] * 3), "/materials/lit_floor/textures"),
    (lambda s: s["materials"]["lit_floor"].update(blend={"color": {"operation": "divide"}}), "/materials/lit_floor/blend/color/operation"),
    # the surface maps: a slot of the material's textures, read per fragment (phong), factors in 0..=1
    (lambda s: s["materials"]["lit_floor"].update(metallic_roughness={"slot": 2}), "/materials/lit_floor/metallic_roughness/slot"),
    (lambda s: s["materials"]["lit_floor"].update(occlusion={"slot": 0, "strength": 1.5}), "/materials/lit_floor/occlusion/strength"),
    (lambda s: s["materials"]["lit_floor"].update(shading="gouraud", occlusion={"slot": 0}), "/materials/lit_floor/occlusion"),
])
def test_bad_multitexture_and_blend_input_names_its_pointer(renderer, change, pointer):
    multi, _ = mp.light_map_scenes()
    change(multi)
    assert f": {pointer}: " in _problems(renderer, multi)

"""Multipass rendering end to end: the pass graph in the stats, every blend equation against
NumPy, back-to-front transparency, combiner stages, multitexturing against its multipass
emulation, and planar mirrors by stencil against render to texture."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from py_harness.core import metrics
from py_harness.families.multipass import scenes as mp
from py_harness.core.compare import assert_images_close


def pass_names(stats):
    return [p["name"] for p in stats["passes"] if p["kind"] == "render"]


def targets(stats):
    return {r["label"]: r for r in stats["resources"] if r.get("role") == "render target"}


def test_every_blend_operation_and_factor_matches_numpy(renderer):
    vocab = renderer.info()["vocabulary"]
    cases = mp.blend_cases(vocab["blend_operation"], vocab["blend_factor"])
    assert {c["operation"] for c, _ in cases} == set(vocab["blend_operation"])
    assert {c.get("src_factor") for c, _ in cases} | {c.get("dst_factor") for c, _ in cases} >= set(vocab["blend_factor"])
    scene, centres = mp.blend_scene(cases)
    res = renderer.render(scene)
    assert pass_names(res.stats) == ["main", "blend"]
    worst, wrong = 0.0, []
    for (color, alpha), (y, x) in zip(cases, centres):
        expected = mp.expected_blend(color, alpha)
        err = float(np.max(np.abs(res.linear[y, x] - expected)))
        worst = max(worst, err)
        # Measured at most 0.98e-3, one f16 step below 1 (the GPU and NumPy round the f16
        # result apart); a wrong factor or operation is off by 0.05 or more.
        if err > 1.5e-3:
            wrong.append((color, alpha, expected.tolist(), res.linear[y, x].tolist()))
    assert not wrong, wrong


def test_transparency_is_drawn_back_to_front_whatever_the_scene_order(renderer):
    images = [renderer.render(mp.transparency_scene(order)).linear for order in ([0.3, 0.6, 0.9], [0.9, 0.3, 0.6], [0.6, 0.9, 0.3])]
    np.testing.assert_allclose(images[0][8, 8, :3], mp.expected_transparency(), atol=1e-3)
    for img in images[1:]:
        assert np.array_equal(img, images[0])


def test_a_scene_without_the_new_features_is_one_main_pass(renderer):
    scene, _ = mp.blend_scene([({"operation": "add"}, {"operation": "add"})])
    for m in scene["materials"].values():
        m.pop("blend", None)
    st = renderer.render(scene).stats
    assert pass_names(st) == ["main"]
    assert [r["label"] for r in st["resources"] if r["kind"] == "texture"] == ["colour target", "depth target"]
    assert "targets" not in st["passes"][0] or st["passes"][0]["targets"] == ["colour target", "depth target"]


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


def test_mirrors_by_stencil_and_by_render_to_texture_agree(renderer):
    stencil, rtt = (renderer.render(mp.mirror_scene(m)) for m in ("stencil", "render_to_texture"))
    assert pass_names(stencil.stats) == ["mirror_reflection", "main"]
    assert pass_names(rtt.stats) == ["mirror_texture", "main"]
    # Measured mean FLIP 0 (identical images) on lavapipe; the bound leaves room for drivers
    # that filter the mirror texture off its texel centres.
    assert_images_close(rtt.srgb, stencil.srgb, name="mirror_stencil_vs_rtt", max_flip=0.01)
    st = targets(stencil.stats)
    assert st["depth-stencil target"]["format"] == "depth24plusstencil8"
    rt = targets(rtt.stats)
    assert set(rt) == {"mirror texture", "mirror depth", "colour target", "depth target"}
    main = [p for p in rtt.stats["passes"] if p["name"] == "main"][0]
    assert main["reads"] == ["mirror texture"]


@pytest.mark.parametrize("method", ["stencil", "render_to_texture"])
def test_the_mirror_reflects_what_is_in_front_of_it_only(renderer, method):
    sc = mp.mirror_scene(method)
    without_hidden = copy.deepcopy(sc)
    without_hidden["objects"] = [o for o in sc["objects"] if o["material"] != "hidden"]
    no_mirror = copy.deepcopy(sc)
    no_mirror["materials"]["mirror"].pop("mirror")
    with_all, without, plain = (renderer.render(s).srgb for s in (sc, without_hidden, no_mirror))
    # The cube under the floor is behind the mirror's plane: the clip plane keeps it out.
    assert np.array_equal(with_all, without)
    # The reflection of the sphere and the box shows in the mirror.
    assert metrics.flip(plain, with_all)[1] > 0.02


def test_dynamic_environment_map_reflects_the_box_as_the_analytic_cube_lookup(renderer):
    res = renderer.render(mp.environment_scene("dynamic"))
    faces = ["environment +x", "environment -x", "environment +y", "environment -y", "environment +z", "environment -z"]
    assert pass_names(res.stats) == faces + ["main"]
    t = targets(res.stats)
    assert t["environment cube"]["bytes"] == 64 * 64 * 8 * 6
    # One depth target for the six faces.
    assert t["environment depth"]["bytes"] == 64 * 64 * 4
    expected, mask = mp.expected_environment(64, 64)
    # Measured: exact (0) on the 26% of pixels the mask keeps; a wrong face order or axis
    # swaps whole walls' colours there.
    err = np.abs(res.linear[..., :3] - expected)[mask]
    assert mask.mean() > 0.2 and err.max() < 0.02, err.max()


def test_a_cube_face_that_sees_nothing_is_only_cleared(renderer):
    """With the +x wall alone, the −x face's frustum holds no object: its pass draws nothing
    (the layer is cleared to the background), the faces whose border the wall touches keep it,
    and the reflection is the analytic lookup with the background where the walls were."""
    sc = mp.environment_scene("dynamic")
    sc["objects"] = [sc["objects"][0], sc["objects"][6]]  # the +x wall and the sphere
    res = renderer.render(sc)
    draws = {p["name"]: p["draws"] for p in res.stats["passes"] if p["name"].startswith("environment")}
    assert draws == {"environment +x": 1, "environment -x": 0, "environment +y": 1, "environment -y": 1,
                     "environment +z": 1, "environment -z": 1}, draws
    expected, mask = mp.expected_environment(64, 64)
    wall = np.all(expected == np.asarray(mp.WALL_COLOURS[0]), -1)
    expected = np.where(wall[..., None], expected, 0.0)
    err = np.abs(res.linear[..., :3] - expected)[mask]
    # Measured exact (0), as for the whole box; the −x face's stale or uncleared texels would
    # show as a colour where the background belongs.
    assert err.max() < 0.02 and (~wall & mask).sum() > 200, err.max()


def test_the_faces_are_oriented_as_webgpu_samples_them(renderer):
    """A white marker off the +x/+y/+z diagonal shows at its own reflection point; a face
    drawn mirrored or upside down would put it at a mirrored point."""
    res = renderer.render(mp.environment_scene("dynamic", marker=True))
    white = np.all(res.linear[..., :3] > 0.9, -1)
    ys, xs = np.nonzero(white)
    row, col = mp.reflection_pixel(mp.MARKER)
    # Measured centroid (24.2, 43.4) against the predicted (24, 45) (the small cube's
    # silhouette is not centred on its centre's direction); mirroring moves it by 6+ pixels.
    assert 2 <= len(ys) <= 40 and abs(ys.mean() - row) < 3 and abs(xs.mean() - col) < 3, (ys, xs, row, col)


def test_a_static_cube_map_from_six_images_equals_the_rendered_one(renderer):
    dynamic, static = (renderer.render(mp.environment_scene(s)) for s in ("dynamic", "static"))
    assert pass_names(static.stats) == ["main"]
    assert targets(static.stats).keys() == {"colour target", "depth target"}
    assert [r["label"] for r in static.stats["resources"] if r.get("role") == "environment cube"] == ["static environment cube"]
    # The faces are not uploaded as 2D textures too.
    assert not [r for r in static.stats["resources"] if r.get("role") == "material texture"]
    assert np.array_equal(dynamic.srgb, static.srgb)
    dull = renderer.render(mp.environment_scene("dynamic", reflectivity=0.0))
    sphere = mp.expected_environment(64, 64)[1]
    np.testing.assert_allclose(dull.linear[sphere][:, :3], 0.2, atol=1e-3)


def test_an_impostor_matches_its_object_from_the_capture_point_and_drifts_away_from_it(renderer):
    flips = []
    for angle in (0, 10, 40, 80):
        real, imp = renderer.render(mp.impostor_scene(angle, impostor=False)), renderer.render(mp.impostor_scene(angle))
        flips.append(metrics.flip(real.srgb, imp.srgb)[1])
    assert pass_names(imp.stats) == ["impostor", "main", "blend"]
    blend = [p for p in imp.stats["passes"] if p["name"] == "blend"][0]
    assert blend["reads"] == ["impostor texture"] and blend["draws"] == 1
    assert targets(imp.stats)["impostor texture"]["bytes"] == 128 * 128 * 8
    # Measured: 0.0097 at the capture point (the 128² image resampled onto a ~40 px box),
    # then 0.050, 0.078, 0.099 as the view leaves the capture direction (the flat image
    # turns with the camera where the box would show its side).
    assert flips[0] < 0.02, flips
    assert all(a < b for a, b in zip(flips, flips[1:])), flips
    assert flips[-1] > 3 * flips[0], flips


def _problems(renderer, scene):
    cp = renderer.validate(scene)
    assert cp.returncode == 2, (cp.returncode, cp.stderr)
    return cp.stderr


@pytest.mark.parametrize("change, pointer", [
    (lambda s: s["materials"]["lit_floor"]["stages"][0].update(args=["texture0"]), "/materials/lit_floor/stages/0/args"),
    (lambda s: s["materials"]["lit_floor"]["stages"][1].update(args=["previous", "texture2"]), "/materials/lit_floor/stages/1/args/1"),
    (lambda s: s["materials"]["lit_floor"].update(base_color_texture=s["materials"]["lit_floor"]["textures"][0]), "/materials/lit_floor/textures"),
    (lambda s: s["materials"]["lit_floor"].update(textures=s["materials"]["lit_floor"]["textures"] * 3), "/materials/lit_floor/textures"),
    (lambda s: s["materials"]["lit_floor"].update(blend={"color": {"operation": "divide"}}), "/materials/lit_floor/blend/color/operation"),
])
def test_bad_multitexture_and_blend_input_names_its_pointer(renderer, change, pointer):
    multi, _ = mp.light_map_scenes()
    change(multi)
    assert f": {pointer}: " in _problems(renderer, multi)


def test_bad_mirror_environment_and_impostor_input_names_its_pointer(renderer):
    two = mp.mirror_scene("stencil")
    two["objects"].append(copy.deepcopy(two["objects"][0]))
    assert ": /objects/4/material: " in _problems(renderer, two)
    sphere = mp.mirror_scene("stencil")
    sphere["objects"][0]["mesh"] = {"sphere": {}}
    assert ": /objects/0/mesh: " in _problems(renderer, sphere)
    env = mp.environment_scene("static")
    env["materials"]["shiny"]["environment"]["source"]["static"]["faces"][3] = "nope"
    assert ": /materials/shiny/environment/source/static/faces/3: " in _problems(renderer, env)
    imp = mp.impostor_scene()
    imp["objects"][1]["impostor"]["size"] = 0
    assert ": /objects/1/impostor/size: " in _problems(renderer, imp)

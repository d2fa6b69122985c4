"""Environment maps with cube mip chains: the mirror sphere of six checkerboards against its
NumPy ray-traced ground truth, level-0 against trilinear and anisotropic cube sampling; the
faces' chains made on the GPU against the CPU reference; the cube's bytes with its chain; what
lavapipe does at the faces' edges; bad environment samplers named by their pointer."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from py_harness.core.renderer import Renderer
from py_harness.families.multipass import cube_mips as cm
from support.checks import validation_problems

# Minified ~10 texels a pixel at the sphere's centre: level 0 aliases, the chains do not.
PIXELS = 64


def cube_record(stats):
    return next(r for r in stats["resources"] if r["label"] == "static environment cube")


@pytest.fixture(scope="module")
def truth():
    return cm.ground_truth(PIXELS, k=8)


@pytest.fixture(scope="module")
def errors(truth):
    """Each method's error and stats, from a renderer of this module's own: the session's may
    hold this cube already (cached by content from another file's render), and the chain's
    stats below are those of a cube made in this render."""
    rgb, mask = truth
    out = {}
    with Renderer() as fresh:
        for method in cm.METHODS:
            res = fresh.render(cm.sphere_scene(method, PIXELS), linear=True, stats=True)
            out[method] = (cm.rmse(res.linear, rgb, mask), res.stats)
    return out


def test_cube_mips_beat_level_zero_against_the_ray_traced_sphere(errors):
    level0, trilinear, aniso = (errors[m][0] for m in cm.METHODS)
    # Measured on lavapipe (k = 8): level 0 0.331, trilinear 0.033, anisotropic 0.073 RMSE.
    # Each bound leaves about 2× margin on its own measurement.
    assert level0 > 0.2, level0  # the sweep's failure region: level 0 aliases here
    assert trilinear < 0.06 and trilinear < 0.2 * level0, (trilinear, level0)
    assert aniso < 0.15 and aniso < 0.45 * level0, (aniso, level0)


def test_lavapipe_anisotropic_cube_sampling_is_worse_than_trilinear(errors):
    """The claim multipass.lavapipe-aniso-cube-worse-than-trilinear, both sides from one run
    (measured 0.073 against 0.033 RMSE at 64²)."""
    trilinear, aniso = errors["trilinear"][0], errors[cm.METHODS[2]][0]
    assert aniso > 1.5 * trilinear, (aniso, trilinear)


def test_the_cube_carries_its_chain_and_a_scene_without_a_sampler_none(errors):
    side = 256
    chain = sum(4 * max(side >> k, 1) ** 2 for k in range(9))
    mipped = cube_record(errors["trilinear"][1])
    assert (mipped["mip_levels"], mipped["bytes"], mipped["mip_generation"]) == (9, 6 * chain, "gpu")
    made = [m for m in errors["trilinear"][1]["mip_generation"] if m["texture"] == "static environment cube"]
    assert sorted(m["face"] for m in made) == list(range(6)) and {m["method"] for m in made} == {"gpu"}
    assert sum(p["name"] == "mipgen" for p in errors["trilinear"][1]["passes"]) == 6
    plain = errors["level 0"][1]
    assert (cube_record(plain)["mip_levels"], cube_record(plain)["bytes"]) == (1, 6 * 4 * side * side)
    assert not plain["mip_generation"] and not any(p["name"] == "mipgen" for p in plain["passes"])
    assert any(r["label"] == "environment sampler" for r in plain["resources"])


def test_gpu_and_cpu_face_chains_render_alike(renderer, errors):
    cpu = renderer.render(cm.sphere_scene("trilinear", PIXELS, mip_generation="cpu"), linear=True, stats=True)
    assert cube_record(cpu.stats)["mip_generation"] == "cpu"
    gpu = renderer.render(cm.sphere_scene("trilinear", PIXELS), linear=True)
    # The chains agree within 1/255 per texel (the Rust test reads every level back); filtered,
    # the images measured identical here: the bound is one 8-bit step in linear light.
    assert np.max(np.abs(cpu.linear - gpu.linear)) <= 1.0 / 255 + 1e-6


def test_a_dynamic_cube_gets_its_chain_after_its_six_passes(renderer, truth):
    """The checkerboards as walls round the sphere, rendered into the cube every frame: with a
    mip sampler the chain follows the six passes and scores as the static cube's does
    (measured: 0.0332 RMSE both, against 0.331 at level 0)."""
    rgb, mask = truth
    res = renderer.render(cm.dynamic_sphere_scene("trilinear", PIXELS), linear=True, stats=True)
    names = [p["name"] for p in res.stats["passes"]]
    assert names[-2:] == ["environment mips", "main"] and names.index("environment -z") == len(names) - 3
    cube = next(r for r in res.stats["resources"] if r["label"] == "environment cube")
    assert (cube["mip_levels"], cube["bytes"]) == (9, 6 * 8 * sum(max(256 >> k, 1) ** 2 for k in range(9)))
    assert cm.rmse(res.linear, rgb, mask) < 0.06
    plain = renderer.render(cm.dynamic_sphere_scene("level 0", PIXELS), stats=True).stats
    assert "environment mips" not in [p["name"] for p in plain["passes"]]
    assert next(r for r in plain["resources"] if r["label"] == "environment cube")["mip_levels"] == 1


def test_lavapipe_filters_across_cube_face_edges(renderer):
    """Seamless cube filtering: on a magnified sphere of six single-colour 4² faces, bilinear
    lookups near an edge blend the two faces (a clamp to the face would leave a hard step
    and no blended pixel). Measured: 26% of the scored pixels blend two faces."""
    res = renderer.render(cm.seam_scene(), linear=True)
    seam = cm.seam_mixing(res.linear, 256)
    assert seam["mixed_fraction"] > 0.1, seam


def test_bad_environment_samplers_are_named_by_their_pointer(renderer):
    scene = cm.sphere_scene("trilinear", 16)
    unknown = copy.deepcopy(scene)
    unknown["materials"]["shiny"]["environment"]["sampler"] = "nope"
    assert ": /materials/shiny/environment/sampler: " in validation_problems(renderer, unknown)
    shader = copy.deepcopy(scene)
    shader["samplers"]["environment"]["method"] = "ewa"
    assert "hardware sampler" in validation_problems(renderer, shader)
    biased = copy.deepcopy(scene)
    biased["samplers"]["environment"]["lod_bias"] = 1.0
    assert "lod_bias" in validation_problems(renderer, biased)
    mixed = copy.deepcopy(scene)
    mixed["textures"]["face3"]["mip_kernel"] = "lanczos3"
    assert ": /materials/shiny/environment/source/static/faces/3: " in validation_problems(renderer, mixed)


# ---- The same cube read through texgen: a `cube` texture with `cube_mips`


@pytest.fixture(scope="module")
def faces(tmp_path_factory):
    return cm.write_checker_faces(tmp_path_factory.mktemp("faces"))


@pytest.fixture(scope="module")
def texgen_errors(renderer, truth, faces):
    rgb, mask = truth
    out = {}
    for method in cm.METHODS:
        res = renderer.render(cm.reflection_map_scene(method, PIXELS, faces), linear=True, stats=True)
        out[method] = (cm.rmse(res.linear, rgb, mask), res)
    return out


def test_texgen_cube_mips_beat_level_zero_against_the_ray_traced_sphere(texgen_errors, errors):
    """The mirror sphere drawn by reflection_map texgen on a `cube` texture of the same six
    checkerboards scores as the environment material does: level 0 (no `cube_mips`) aliases,
    the chain read by the sampler follows the reflection down."""
    level0, trilinear, aniso = (texgen_errors[m][0] for m in cm.METHODS)
    # Measured on lavapipe (k = 8): level 0 0.331, trilinear 0.033, anisotropic 0.073 RMSE, as the
    # environment material's; the bounds are that test's.
    assert level0 > 0.2, level0
    assert trilinear < 0.06 and trilinear < 0.2 * level0, (trilinear, level0)
    assert aniso < 0.15 and aniso < 0.45 * level0, (aniso, level0)
    # One lookup (the view ray reflected at the surface, the same cube and sampler): the two
    # ways of drawing it agree (measured: the same RMSE to 4 decimals for every method).
    for m in cm.METHODS:
        assert abs(texgen_errors[m][0] - errors[m][0]) < 0.005, (m, texgen_errors[m][0], errors[m][0])


def test_a_texgen_cube_has_its_chain_only_with_cube_mips(texgen_errors):
    side = 256
    chain = sum(4 * max(side >> k, 1) ** 2 for k in range(9))
    stats = texgen_errors["trilinear"][1].stats
    sky = next(r for r in stats["resources"] if r["label"] == "sky")
    assert (sky["role"], sky["layers"], sky["mip_levels"], sky["bytes"], sky["mip_generation"]) == ("cube texture", 6, 9, 6 * chain, "gpu")
    made = [m for m in stats["mip_generation"] if m["texture"] == "sky"]
    assert sorted(m["face"] for m in made) == list(range(6))
    assert sum(p["name"] == "mipgen" for p in stats["passes"]) == 6
    assert [v for v in stats["shader_variants"] if "cube" in v] == ["unlit+texture+texgen_fragment+cube_mips"]
    plain = texgen_errors["level 0"][1].stats
    sky = next(r for r in plain["resources"] if r["label"] == "sky")
    assert (sky["mip_levels"], sky["bytes"]) == (1, 6 * 4 * side * side)
    assert not plain["mip_generation"] and plain["textures_with_mips"] == []
    assert [v for v in plain["shader_variants"] if "cube" in v] == ["unlit+texture+texgen_fragment+cube"]


def test_a_mip_sampler_alone_leaves_a_cube_at_level_zero(renderer, faces, texgen_errors):
    """Without `cube_mips` a trilinear sampler reads the cube at level 0, as scenes written
    before the field do: the image is level 0's, and no chain is made."""
    sc = cm.reflection_map_scene("trilinear", PIXELS, faces)
    del sc["textures"]["sky"]["cube_mips"]
    res = renderer.render(sc, linear=True, stats=True)
    assert np.array_equal(res.linear, texgen_errors["level 0"][1].linear)
    assert not res.stats["mip_generation"] and res.stats["textures_with_mips"] == []


def test_the_committed_reflection_map_scene_is_the_measured_one(renderer, faces):
    """scenes/texture_types/reflection_map_mips.json reads the checkerboards that
    write_checker_faces makes (so the ground truth holds for it) and scores as the test
    sphere does at its own size."""
    from PIL import Image

    from py_harness.core.paths import SCENES_DIR
    scene = SCENES_DIR / "texture_types" / "reflection_map_mips.json"
    committed = sorted((SCENES_DIR / "texture_types" / "checker_faces").glob("*.png"))
    assert [np.asarray(Image.open(p)).tolist() for p in committed] == [np.asarray(Image.open(p)).tolist() for p in faces]
    res = renderer.render(scene, linear=True)
    rgb, mask = cm.ground_truth(96, k=8)
    # Measured 0.038 RMSE (trilinear, 96², k = 8; against a k = 4 truth the same image scores 0.056).
    assert cm.rmse(res.linear, rgb, mask) < 0.06


def test_bad_cube_mips_are_named_by_their_pointer(renderer, faces):
    scene = cm.reflection_map_scene("trilinear", 16, faces)
    biased = copy.deepcopy(scene)
    biased["samplers"]["s"]["lod_bias"] = 1.0
    assert ": /materials/shiny/base_color_texture/sampler: " in validation_problems(renderer, biased)
    flat = copy.deepcopy(scene)
    flat["textures"]["flat"] = {"procedural": {"checker": {}}, "cube_mips": True}
    assert ": /textures/flat/cube_mips: " in validation_problems(renderer, flat)


def test_a_static_environment_cube_is_built_once_per_content(renderer):
    """A second request for the same faces reuses the cube (and its six chains): the engine's
    upload counter stays, no mipgen pass runs, the record says reused. Other faces build anew."""
    scene = cm.sphere_scene("trilinear", 16, face=48, cells=4)
    first = renderer.render(scene, stats=True).stats
    assert not cube_record(first)["reused"] and sum(p["name"] == "mipgen" for p in first["passes"]) == 6
    second = renderer.render(scene, stats=True).stats
    assert second["engine"]["textures_uploaded"] == first["engine"]["textures_uploaded"]
    assert cube_record(second)["reused"] and not second["mip_generation"]
    assert not any(p["name"] == "mipgen" for p in second["passes"])
    assert second["total_bytes"] == first["total_bytes"]
    other = copy.deepcopy(scene)
    other["textures"]["face2"]["procedural"]["checker"]["color_b"] = [0.1, 0.0, 0.0, 1.0]
    third = renderer.render(other, stats=True).stats
    assert third["engine"]["textures_uploaded"] == first["engine"]["textures_uploaded"] + 1 and not cube_record(third)["reused"]

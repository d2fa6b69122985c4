"""Multipass rendering end to end: planar mirrors by stencil against render to texture, the
mirror's clip plane, dynamic and static environment cube maps against the analytic lookup,
impostors against their object, and bad mirror, environment and impostor input named by its
JSON pointer."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from py_harness.core import metrics
from py_harness.core.compare import assert_images_close
from py_harness.families.multipass import scenes as mp
from support.checks import pass_names
from support.checks import validation_problems as _problems


def targets(stats):
    return {r["label"]: r for r in stats["resources"] if r.get("role") == "render target"}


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


@pytest.mark.parametrize("source", ["static", "dynamic"])
def test_an_orthographic_camera_reflects_parallel_view_rays(renderer, source):
    """The orthographic camera's view rays are parallel (−z here), so the sphere reflects the
    box as expected_environment's analytic lookup over nearly all of its disc, not only near
    its centre. Measured over the 2000 pixels within 0.95 of the radius: 2.2% off the lookup (all
    at the walls' edges, where the tessellated normals move an edge by a pixel); with rays from
    the eye point, as perspective cameras have them, 14.6%."""
    res = renderer.render(mp.environment_scene(source))
    expected, _ = mp.expected_environment(64, 64)
    ys, xs = np.mgrid[0:64, 0:64]
    rr = (((xs + 0.5) / 64 - 0.5) * 1.2 / 0.5) ** 2 + ((0.5 - (ys + 0.5) / 64) * 1.2 / 0.5) ** 2
    disc = rr < 0.9
    wrong = np.abs(res.linear[..., :3] - expected).max(-1) > 0.1
    assert disc.sum() == 2000 and wrong[disc].mean() < 0.05, wrong[disc].mean()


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

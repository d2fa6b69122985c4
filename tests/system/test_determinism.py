"""The same scene rendered twice gives the same bytes: PNG, linear .npy (and the stats'
shape). Nothing in the output may depend on time, thread scheduling or memory addresses."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from skimage import data as skdata

from py_harness.core.renderer import InProcessBackend, OneShotBackend, ServeBackend
from py_harness.core.scenes import list_scenes, scene_id


def busy_scene(photo_path) -> dict:
    """Textures (file with mips, procedurals), several lights, all shading models, a sphere and
    a cube, perspective: a scene that exercises most of one frame."""
    return {
        "output": {"width": 96, "height": 72, "background": [0.1, 0.2, 0.3, 1.0]},
        "camera": {"eye": [1.5, 1.4, 2.4], "target": [0.0, 0.2, 0.0], "fov_y_deg": 50.0},
        "textures": {
            "photo": {"file": str(photo_path)},
            "noise": {"procedural": {"value_noise": {"size": [64, 64], "cell": 16, "octaves": 3, "seed": 11}}},
            "grid": {"procedural": {"grid": {"size": [64, 64], "cell": 8, "line_width": 1}}},
        },
        "samplers": {
            "trilinear": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear",
                          "address_mode_u": "repeat", "address_mode_v": "repeat"},
            "nearest": {"lod_max_clamp": 0.0},
        },
        "materials": {
            "floor": {"shading": "phong", "specular": [0.3, 0.3, 0.3],
                      "base_color_texture": {"texture": "photo", "sampler": "trilinear",
                                             "transform": {"scale": [3.0, 3.0], "rotation": 0.3}}},
            "ball": {"shading": "gouraud", "specular": [0.5, 0.5, 0.5],
                     "base_color_texture": {"texture": "noise", "sampler": "trilinear"}},
            "box": {"shading": "flat", "base_color_texture": {"texture": "grid", "sampler": "nearest"}},
        },
        "lights": [
            {"type": "point", "position": [1.0, 1.5, 1.0], "attenuation": [1.0, 0.1, 0.05]},
            {"type": "directional", "direction": [-0.3, -1.0, -0.2], "color": [0.3, 0.3, 0.4]},
            {"type": "spot", "position": [-1.0, 2.0, 0.5], "direction": [0.5, -1.0, -0.2], "cutoff_deg": 35.0,
             "exponent": 4.0},
        ],
        "objects": [
            {"mesh": {"plane": {"size": [4.0, 4.0], "subdivisions": 8}}, "material": "floor"},
            {"mesh": {"sphere": {"radius": 0.4}}, "material": "ball",
             "transform": {"translation": [0.3, 0.4, 0.0]}},
            {"mesh": {"cube": {"size": [0.5, 0.5, 0.5]}}, "material": "box",
             "transform": {"translation": [-0.6, 0.25, -0.3], "rotation_euler_deg": [0.0, 30.0, 0.0]}},
        ],
    }


def render_twice(renderer, scene, tmp_path):
    a = renderer.render(scene, workdir=tmp_path / "a")
    b = renderer.render(scene, workdir=tmp_path / "b")
    return a, b


def assert_same(a, b):
    assert a.png_path.read_bytes() == b.png_path.read_bytes(), "PNG bytes differ between two renders"
    assert a.linear_path.read_bytes() == b.linear_path.read_bytes(), ".npy bytes differ between two renders"
    # The frame's own passes are the same; passes that build cached resources (a summed-area
    # table, say) run only for the first render in a service.
    def frame_passes(stats):
        return [p["name"] for p in stats["passes"] if p["kind"] == "render"]

    assert frame_passes(a.stats) == frame_passes(b.stats)
    # The same resources, whether made for the frame or (in the service) reused.
    def strip(stats):
        return [{k: v for k, v in r.items() if k != "reused"} for r in stats["resources"]]

    assert strip(a.stats) == strip(b.stats)


@pytest.mark.parametrize("backend", ["inprocess", "serve", "oneshot"])
def test_busy_scene_is_deterministic(renderer, service_renderer, oneshot_renderer, backend, tmp_path):
    """Twice in a row in this process and in one service (the second from their caches), and
    in two processes."""
    r = {"inprocess": renderer, "serve": service_renderer, "oneshot": oneshot_renderer}[backend]
    assert isinstance(r.backend, {"inprocess": InProcessBackend, "serve": ServeBackend, "oneshot": OneShotBackend}[backend])
    photo = tmp_path / "photo.png"
    Image.fromarray(np.ascontiguousarray(skdata.astronaut()[::4, ::4])).save(photo)
    a, b = render_twice(r, busy_scene(photo), tmp_path)
    assert_same(a, b)
    if backend != "oneshot":
        assert any(res["reused"] for res in b.stats["resources"]), "the second render reused nothing"
    # the scene is not trivially uniform (a blank image would be deterministic too)
    assert a.srgb[..., :3].std() > 10


SCENES = list_scenes()


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENES, ids=[scene_id(p) for p in SCENES])
def test_repo_scene_is_deterministic(renderer, service_renderer, oneshot_renderer, path, tmp_path):
    """Every showcase scene: twice in a row in this process (the binding; the second from its
    caches), once in the service and once in a process of its own, all four the same bytes:
    the binding's image is the program's, byte for byte."""
    assert isinstance(renderer.backend, InProcessBackend)
    a, b = render_twice(renderer, path, tmp_path)
    assert_same(a, b)
    served = service_renderer.render(path, workdir=tmp_path / "served")
    assert_same(a, served)
    own = oneshot_renderer.render(path, workdir=tmp_path / "own")
    assert_same(a, own)

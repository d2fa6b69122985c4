"""Projective texturing end to end: the two projector formulations (eye space and object space,
with a rotated, scaled, moved object in the beam) give the same image, and each reverse-projection
remedy (cull, clip plane, attenuation, q test) removes the image a projector casts behind
itself while keeping the one in front."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.oracles import analytic


def projector_scene(reverse="none", formulation="eye_space", intensity=6.0) -> dict:
    sc = {
        "output": {"width": 96, "height": 64},
        "camera": {"eye": [4.5, 2.5, 0.0], "target": [0.0, 0.8, 0.0], "fov_y_deg": 50.0},
        "textures": {"slide": {"procedural": {"checker": {"size": [64, 64], "cell": 8, "color_a": [1, 1, 1, 1], "color_b": [0.2, 0.6, 1.0, 1.0]}}}},
        "ambient_light": [1.0, 1.0, 1.0],
        "materials": {"wall": {"shading": "phong", "ambient": [0.05, 0.05, 0.05], "diffuse": [0.9, 0.9, 0.9]}},
        "projectors": [{"position": [0.0, 1.0, 0.0], "target": [0.0, 1.0, -1.0], "fov_y_deg": 40.0, "aspect": 1.5, "texture": "slide",
                        "intensity": intensity, "attenuation": [0.0, 0.0, 1.0], "reverse": reverse, "formulation": formulation}],
        "objects": [
            {"mesh": {"quad": {"corners": [[-1.5, 0.0, -2.0], [1.5, 0.0, -2.0], [1.5, 2.0, -2.0], [-1.5, 2.0, -2.0]], "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}}, "material": "wall"},
            {"mesh": {"quad": {"corners": [[1.5, 0.0, 2.0], [-1.5, 0.0, 2.0], [-1.5, 2.0, 2.0], [1.5, 2.0, 2.0]], "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}}, "material": "wall",
             "transform": {"translation": [0.0, 0.0, 0.0]}},
        ],
    }
    return sc


def test_object_space_projector_formulation_gives_the_eye_space_image(renderer):
    def scene(formulation):
        sc = projector_scene(formulation=formulation)
        # an object with a rotated, scaled, moved model matrix in the beam: version 1 applies
        # it in the shader, version 2 never sees it
        sc["objects"].append({"mesh": {"cube": {}}, "material": "wall",
                              "transform": {"translation": [0.3, 1.0, -1.2], "rotation_euler_deg": [20.0, 35.0, 10.0], "scale": [0.5, 0.4, 0.6]}})
        return sc
    a = renderer.render(scene("eye_space")).linear
    b = renderer.render(scene("object_space")).linear
    diff = float(np.abs(a - b).max())
    # measured 0.0 on lavapipe (both round to the same half floats); bound: 1/1000 of white
    print(f"projector version 1 vs version 2: max difference {diff}")
    assert diff < 1e-3
    assert float(a[..., :3].max()) > 0.5, "the projector lights the scene"


def wall_halves():
    """Masks of the front wall (z = -2, lit by the projector) and the back wall (z = +2, behind it)."""
    sc = projector_scene()
    cam = analytic.Camera.from_scene(sc)
    o, d = cam.rays(96, 64)
    masks = []
    for z, n in [(-2.0, [0, 0, 1]), (2.0, [0, 0, -1])]:
        p, t = analytic.intersect_plane(o, d, [0, 0, z], n)
        masks.append(np.isfinite(t) & (np.abs(p[..., 0]) < 1.4) & (p[..., 1] > 0.1) & (p[..., 1] < 1.9))
    return masks


@pytest.mark.parametrize("remedy", ["cull", "clip_plane", "attenuation", "q_test"])
def test_each_remedy_removes_the_reverse_projection(renderer, remedy):
    front, back = wall_halves()
    none = renderer.render(projector_scene("none")).linear[..., :3]
    dark = renderer.render(projector_scene("none", intensity=0.0)).linear[..., :3]
    fixed = renderer.render(projector_scene(remedy)).linear[..., :3]
    artefact = float((none - dark)[back].mean())
    left = float(np.abs(fixed - dark)[back].max())
    kept = float((fixed - dark)[front].mean())
    print(f"{remedy}: back-projected light {artefact:.4f} without a remedy, {left:.5f} left; front wall keeps {kept:.4f}")
    assert artefact > 0.05, "without a remedy the image lands on the wall behind"
    assert left < 1e-3
    assert kept > 0.5 * float((none - dark)[front].mean())

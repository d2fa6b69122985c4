"""`materials.cull` (WebGPU's cull mode) on the committed culling scene's sphere: drawn with both
sides, with its back faces culled and with its front faces culled."""

from __future__ import annotations

import copy

import numpy as np

from py_harness.core.paths import SCENES_DIR
from py_harness.core.scenes import load_scene

SCENE = SCENES_DIR / "texture_spaces" / "culling.json"


def test_culling_back_faces_of_a_closed_mesh_changes_nothing_and_front_faces_shows_its_inside(renderer):
    base = load_scene(SCENE)
    images = {}
    for material in ("both_sides", "back_culled", "front_culled"):
        sc = copy.deepcopy(base)
        sc["objects"] = [dict(base["objects"][1], material=material)]  # the centre sphere alone
        images[material] = renderer.render(sc).srgb.astype(int)
    both, back, front = images["both_sides"], images["back_culled"], images["front_culled"]
    covered = np.any(both[..., :3] != both[0, 0, :3], axis=-1)
    assert covered.mean() > 0.05, covered.mean()  # measured 0.070 of the frame
    # The far side of a closed sphere is behind its near side: culling it leaves every pixel.
    assert np.array_equal(both, back)
    # Culling the near side shows the far hemisphere from within: the outline is the same
    # sphere, the checker inside it is not.
    assert np.array_equal(covered, np.any(front[..., :3] != front[0, 0, :3], axis=-1))
    differs = np.any(front != both, axis=-1)[covered].mean()
    assert differs > 0.5, differs  # measured 0.91 of the sphere's pixels

"""Every word of the scene format has a scene that shows it, and every scene is shown: each value
that ``footprint info --json`` lists in its vocabulary is used by at least one scene of
``scenes/`` (found along the format's schema, defaults included), and each scene is rendered by a
report page (its ``scenes``) or by the chart a page runs over its folder (its ``requires``)."""

from __future__ import annotations

import copy

import pytest

from py_harness.core import vocabulary
from py_harness.core.paths import SCENES_DIR
from py_harness.core.scenes import list_scenes, load_scene, scene_id
from py_harness.report.page import scene_files
from py_harness.report.pages import PAGES


@pytest.fixture(scope="module")
def format_words(renderer):
    return renderer.schema(), renderer.info()["vocabulary"]


def test_every_vocabulary_value_has_a_scene(format_words):
    schema, vocab = format_words
    types = vocabulary.enum_of_key(schema, vocab)
    # every key that lists names is found in the schema: a key the walk cannot place would pass unseen
    assert {k for k, v in vocab.items() if v} <= set(types), sorted({k for k, v in vocab.items() if v} - set(types))
    missing = vocabulary.unused([load_scene(p) for p in list_scenes()], schema, vocab)
    assert not missing, f"vocabulary values no scene in scenes/ uses: {missing}"


def test_the_walk_finds_what_a_scene_spells(format_words):
    """The walk attributes a value to the enum its field holds: a scene without its one fxaa use
    leaves fxaa unused, and a name that only appears as a material's name is not a use."""
    schema, vocab = format_words
    scene = load_scene(SCENES_DIR / "antialiasing" / "textured_cube.json")
    assert ("Antialiasing", "fxaa") in vocabulary.uses(scene, schema)
    plain = copy.deepcopy(scene)
    plain["output"]["antialiasing"] = {"method": "msaa"}
    plain["materials"] = {"fxaa": plain["materials"]["photo"]}
    for o in plain["objects"]:
        o["material"] = "fxaa"
    got = vocabulary.uses(plain, schema)
    assert ("Antialiasing", "fxaa") not in got and ("Antialiasing", "msaa") in got
    # a field left out uses its default: a sampler that names no address mode clamps to its edge (WebGPU's)
    assert ("AddressMode", "clamp_to_edge") in got and ("AddressMode", "repeat") not in got
    assert vocabulary.unused([plain], schema, {"antialiasing": ["fxaa", "msaa"]}) == {"antialiasing": ["fxaa"]}


def test_every_family_scene_is_on_a_report_page():
    """Scenes of a family's folder (``scenes/<family>/``; the benchmark's ``scenes/gravel_plane.json``
    at the top belongs to no family)."""
    shown = {scene_id(p) for spec in PAGES for entry in spec.scenes for p in scene_files(entry)}
    charted = {scene_id(p) for spec in PAGES if spec.chart or spec.measure for entry in spec.requires
               for p in scene_files(entry)}
    orphans = sorted(scene_id(p) for p in list_scenes() if "/" in scene_id(p) and scene_id(p) not in shown | charted)
    assert not orphans, f"scenes no report page renders: {orphans}"

"""The harness's own pure-Python parts (no renderer needed)."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.core.compare import assert_images_close
from py_harness.core.renderer import parse_problems
from py_harness.core.scenes import (
    DELETE,
    absolutize_paths,
    get_pointer,
    list_scenes,
    set_pointer,
    variant,
)


def test_pointers_and_variants():
    s = {"output": {"width": 8}, "objects": [{"material": "a"}], "a/b": {"~x": 1}}
    assert get_pointer(s, "/objects/0/material") == "a"
    assert get_pointer(s, "/a~1b/~0x") == 1
    assert get_pointer(s, "/nope", None) is None
    v = variant(s, {"/objects/0/material": "b", "/camera/eye": [1, 2, 3]}, output__width=16)
    assert v["objects"][0]["material"] == "b" and v["output"]["width"] == 16
    assert v["camera"]["eye"] == [1, 2, 3]
    assert s["output"]["width"] == 8 and s["objects"][0]["material"] == "a"  # deep copy
    v2 = variant(s, {"/output/width": DELETE})
    assert "width" not in v2["output"]
    set_pointer(s, "/objects/-", {"material": "c"})
    assert s["objects"][1]["material"] == "c"


def test_a_variant_shares_nothing_mutable_with_its_scene():
    """variant's copy is as deep as copy.deepcopy's: dicts, lists, arrays and what tuples
    hold are the copy's own."""
    s = {"textures": {"t": {"array": np.zeros((2, 2))}}, "objects": [{"m": [1, 2]}], "pair": (1, [2])}
    v = variant(s)
    assert v["objects"] == s["objects"] and v["pair"] == s["pair"]
    v["objects"][0]["m"].append(3)
    v["textures"]["t"]["array"][0, 0] = 1
    v["pair"][1].append(3)
    assert s["objects"] == [{"m": [1, 2]}] and s["textures"]["t"]["array"][0, 0] == 0 and s["pair"] == (1, [2])


def test_list_scenes_and_absolutize(tmp_path):
    (tmp_path / "textures").mkdir()
    (tmp_path / "topic").mkdir()
    (tmp_path / "schema.json").write_text("{}")
    (tmp_path / "textures" / "x.json").write_text("{}")
    (tmp_path / "topic" / "b.json").write_text("{}")
    (tmp_path / "topic" / "a.json").write_text("{}")
    assert [p.name for p in list_scenes(tmp_path)] == ["a.json", "b.json"]
    (tmp_path / "loose.json").write_text("{}")
    assert [p.name for p in list_scenes(tmp_path)] == ["loose.json", "a.json", "b.json"]
    s = {
        "textures": {"t": {"file": "textures/x.png"}, "p": {"procedural": {"checker": {}}}},
        "objects": [{"mesh": {"obj": {"file": "m/x.obj"}}, "material": "m"}],
    }
    a = absolutize_paths(s, tmp_path)
    assert a["textures"]["t"]["file"] == str(tmp_path / "textures/x.png")
    assert a["objects"][0]["mesh"]["obj"]["file"] == str(tmp_path / "m/x.obj")
    assert s["textures"]["t"]["file"] == "textures/x.png"


def test_assert_images_close_writes_artifacts(tmp_path, monkeypatch, rng):
    monkeypatch.setenv("FOOTPRINT_ARTIFACTS", str(tmp_path))
    a = rng.integers(0, 256, size=(16, 16, 4), dtype=np.uint8)
    assert_images_close(a, a.copy(), name="same", max_abs=0, max_flip=0.0, min_psnr=99)
    b = a.copy()
    b[3, 4, 0] ^= 0x80
    with pytest.raises(AssertionError) as ei:
        assert_images_close(b, a, name="differs/once", max_abs=0)
    d = tmp_path / "differs_once"
    assert str(d) in str(ei.value)
    for f in ["actual.png", "expected.png", "diff.png", "flip.png"]:
        assert (d / f).is_file(), f


def test_problem_lines_parse():
    lines = [
        'scenes/x.json: /objects/2/material/texture: unknown texture "brik" (known: brick, checker)',
        "scenes/x.json: : expected value at line 1 column 2",
        "some log line",
    ]
    ps = parse_problems(lines)
    assert [p.pointer for p in ps] == ["/objects/2/material/texture", ""]
    assert ps[0].file == "scenes/x.json"


# --------------------------------------------------------------------------- with the renderer


def test_dict_scene_resolves_relative_paths_against_base_dir(renderer, tmp_path):
    """A dict scene's relative texture path is relative to base_dir (default scenes/)."""
    from PIL import Image

    from support.scenes_lib import texel_exact_scene

    img = np.zeros((4, 6, 3), np.uint8)
    img[..., 0] = 200
    (tmp_path / "tex").mkdir()
    Image.fromarray(img).save(tmp_path / "tex" / "red.png")
    sc = texel_exact_scene(6, 4, {"file": "tex/red.png"})
    res = renderer.render(sc, base_dir=tmp_path)
    np.testing.assert_array_equal(res.srgb[..., :3], img)
    # the default base_dir is scenes/
    from py_harness.core.paths import TEXTURES_DIR

    some = sorted(TEXTURES_DIR.glob("*.png"))[0]
    w, h = Image.open(some).size
    res = renderer.render(texel_exact_scene(w, h, {"file": f"textures/{some.name}"}))
    assert res.srgb.shape == (h, w, 4)


def test_render_error_carries_the_problems(renderer):
    from py_harness.core.renderer import RenderError

    sc = {"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "output": {"width": 0}}
    with pytest.raises(RenderError) as ei:
        renderer.render(sc)
    assert ei.value.returncode == 2
    assert [p.pointer for p in ei.value.problems] == ["/output/width"]


def test_figures_are_drawn_one_at_a_time_across_threads():
    # the report on a cluster builds pages in threads of the driver, and matplotlib is not
    # thread-safe (two figures drawn at once failed in its tick labels' parser)
    import threading
    import time

    from py_harness.core import charts

    inside, most = 0, 0
    lock = threading.Lock()

    @charts.draws
    def draw():
        nonlocal inside, most
        with lock:
            inside += 1
            most = max(most, inside)
        time.sleep(0.01)
        with lock:
            inside -= 1

    threads = [threading.Thread(target=lambda: [draw() for _ in range(5)]) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert most == 1

"""Every scene in scenes/ renders, validates, and reports its passes and resources; the
committed schema is the program's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from py_harness.core import metrics
from py_harness.core.paths import SCENES_DIR, SCHEMA_PATH
from py_harness.core.scenes import list_scenes, load_scene, scene_id

SCENES = list_scenes()
IDS = [scene_id(p) for p in SCENES]
PHASES = ["parse", "device", "setup", "upload", "pipelines", "render", "readback", "stats", "encode"]


def check_stats(stats: dict) -> None:
    """The stats JSON has the documented shape."""
    ad = stats["adapter"]
    for k in ["name", "backend", "driver", "driver_info", "device_type"]:
        assert isinstance(ad[k], str), (k, ad)
    assert ad["name"]

    passes = stats["passes"]
    assert isinstance(passes, list) and passes, "no passes listed"
    for p in passes:
        assert isinstance(p["name"], str) and p["name"]
        t = p["gpu_time_ms"]
        assert t is None or (isinstance(t, (int, float)) and np.isfinite(t) and t >= 0), p

    ph = stats["phases_ms"]
    for k in PHASES:
        v = ph[k]
        assert isinstance(v, (int, float)) and np.isfinite(v) and v >= 0, (k, v)

    res = stats["resources"]
    assert isinstance(res, list) and res, "no resources listed"
    for r in res:
        assert isinstance(r["kind"], str) and r["kind"]
        assert isinstance(r["label"], str)
        assert isinstance(r["bytes"], int) and r["bytes"] >= 0, r
    assert stats["total_bytes"] == sum(r["bytes"] for r in res)
    assert isinstance(stats["pipelines_compiled"], int) and stats["pipelines_compiled"] >= 0


def test_there_are_scenes():
    assert SCENES, f"no scene files under {SCENES_DIR}"


@pytest.mark.parametrize("path", SCENES, ids=IDS)
def test_scene_renders(renderer, path):
    scene = load_scene(path)
    out = scene.get("output", {})
    w, h = out.get("width", 256), out.get("height", 256)
    res = renderer.render(path)

    assert res.png_mode == "RGBA"
    assert res.srgb.shape == (h, w, 4) and res.srgb.dtype == np.uint8
    assert res.linear.shape == (h, w, 4) and res.linear.dtype == np.float32
    assert np.all(np.isfinite(res.linear)), "non-finite values in the linear image"
    # The PNG is the sRGB encoding of the linear image (rounding may differ by one level); the
    # lod view's is the false colour of λ (red), grey where alpha is 0.
    if out.get("view") == "lod":
        from py_harness.report.pages.texture_coordinates import lod_colour
        enc = np.concatenate([(lod_colour(res.linear[..., 0]) * 255).round(), np.full((h, w, 1), 255)], -1)
        enc[res.linear[..., 3] <= 0] = [64, 64, 64, 255]
    else:
        enc = metrics.linear_to_srgb8(res.linear)
    worst = int(np.max(np.abs(enc.astype(int) - res.srgb.astype(int))))
    assert worst <= 1, f"PNG differs from the encoded linear image by {worst} levels"
    check_stats(res.stats)
    if scene.get("objects"):
        # One pipeline per shader variant and fixed-function state in use (blending, depth
        # test, stencil), and one per post-process pass; in the service a warm one is not
        # compiled again.
        variants, pipelines = res.stats["shader_variants"], res.stats["pipelines"]
        posts = [p for p in res.stats["passes"] if "target" in p]
        assert variants and len(pipelines) >= len(variants) and 0 <= res.stats["pipelines_compiled"] <= len(pipelines) + len(posts)


def test_schema_is_committed(renderer):
    printed = renderer.schema()
    committed = json.loads(SCHEMA_PATH.read_text())
    assert printed == committed, "scenes/schema.json is stale: regenerate it with `footprint schema`"


@pytest.mark.parametrize("path", SCENES, ids=IDS)
def test_scene_validates(renderer, path):
    cp = renderer.run_raw(["validate", path])
    assert cp.returncode == 0, cp.stderr


def test_info_vocabulary_matches_schema(renderer):
    """`footprint info --json` lists the same enum names as the schema (one source of truth)."""
    info = renderer.info()
    schema = renderer.schema()
    text = json.dumps(schema)
    for key in ["shading", "address_mode", "filter_mode", "border_color", "projection", "mip_kernel", "mip_generation"]:
        names = info[key] if key in info else info["vocabulary"][key]
        assert names, key
        for n in names:
            assert f'"{n}"' in text, (key, n)


def test_adapter_by_name(renderer, tmp_path):
    """--adapter picks the adapter whose name contains the given text; stats say which."""
    info = renderer.info()
    name = info["adapter"]["name"]
    word = name.split()[0]
    sc = {"output": {"width": 8, "height": 8}, "camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}}
    res = renderer.render(sc, adapter=word)
    assert word in res.stats["adapter"]["name"]


def test_every_scene_validates_when_written_elsewhere_with_absolute_paths(tmp_path):
    """absolutize_paths knows every file a scene can name: each scene of scenes/, written to a
    folder of its own, validates (a relative path it missed would be read from that folder)."""
    import subprocess

    from py_harness.core.renderer import find_binary
    from py_harness.core.scenes import absolutize_paths

    binary = find_binary()
    for i, path in enumerate(SCENES):
        copy = tmp_path / f"{i}.json"
        copy.write_text(json.dumps(absolutize_paths(load_scene(path), path.parent)))
        r = subprocess.run([str(binary), "validate", str(copy)], capture_output=True, text=True)
        assert r.returncode == 0, (path, r.stderr)

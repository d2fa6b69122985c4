"""Bad input is data: exit code 2, one `FILE: /json/pointer: message` line per problem, no
panic or backtrace, and no output file (an existing one survives unchanged)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from PIL import Image

from py_harness.core.scenes import variant

PANIC_WORDS = re.compile(r"panicked|backtrace|RUST_BACKTRACE|thread '.*' ", re.IGNORECASE)


@pytest.fixture
def good_png(tmp_path):
    p = tmp_path / "photo.png"
    rng = np.random.default_rng(7)
    Image.fromarray(rng.integers(0, 256, size=(8, 8, 3), dtype=np.uint8)).save(p)
    return p


def good_scene(png) -> dict:
    return {
        "output": {"width": 32, "height": 24},
        "camera": {"eye": [0.0, 1.0, 2.0], "target": [0.0, 0.0, 0.0]},
        "textures": {
            "photo": {"file": str(png)},
            "checker": {"procedural": {"checker": {"size": [16, 16], "cell": 4}}},
        },
        "samplers": {"nearest": {}, "trilinear": {"mag_filter": "linear", "min_filter": "linear",
                                                  "mipmap_filter": "linear"}},
        "materials": {
            "m": {"shading": "unlit", "base_color_texture": {"texture": "photo", "sampler": "nearest"}},
            "lit": {"shading": "phong", "base_color_texture": {"texture": "checker", "sampler": "trilinear"}},
        },
        "lights": [{"type": "directional", "direction": [0.0, -1.0, 0.0]}],
        "objects": [
            {"mesh": {"plane": {}}, "material": "m"},
            {"mesh": {"cube": {}}, "material": "lit", "transform": {"translation": [0.0, 0.5, 0.0]}},
        ],
    }


def run_bad(renderer, tmp_path, text: str, *, command="render"):
    scene = tmp_path / "bad.json"
    scene.write_text(text)
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    outs = [out / "o.png", out / "o.npy", out / "o.json"]
    if command == "render":
        args = ["render", scene, "-o", outs[0], "--linear", outs[1], "--stats", outs[2]]
    else:
        args = ["validate", scene]
    cp = renderer.run_raw(args)
    return cp, scene, outs


def check_bad(cp, scene, outs, pointers, *, words=(), code=2):
    err = cp.stderr
    assert cp.returncode == code, f"exit {cp.returncode}, expected {code}; stderr:\n{err}"
    assert not PANIC_WORDS.search(err + cp.stdout), f"panic/backtrace text in output:\n{err}"
    for o in outs:
        assert not o.exists(), f"{o.name} was written by a failed run"
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines, "no error message"
    for l in lines:
        assert l.startswith(f"{scene}: "), f"error line does not start with the file name: {l!r}"
    for ptr in pointers:
        hit = [line for line in lines if line.startswith(f"{scene}: {ptr}:") or line.startswith(f"{scene}: {ptr}/")]
        assert hit, f"no line for {ptr!r} in:\n{err}"
    for w in words:
        assert w in err, f"{w!r} not in:\n{err}"
    return lines


# (id, pointer overrides, expected pointers, words that must appear in the message)
CASES = [
    ("wrong_type", {"/output/width": "big"}, ["/output/width"], []),
    ("unknown_field", {"/output/widht": 5}, ["/output/widht"], ["widht"]),
    ("unknown_top_field", {"/lightz": []}, ["/lightz"], ["lightz"]),
    ("unknown_enum", {"/samplers/nearest/mag_filter": "cubic"}, ["/samplers/nearest/mag_filter"], ["cubic"]),
    ("unknown_texture", {"/materials/m/base_color_texture/texture": "brik"},
     ["/materials/m/base_color_texture/texture"], ["brik", "photo", "checker"]),
    ("unknown_sampler", {"/materials/m/base_color_texture/sampler": "bilinear"},
     ["/materials/m/base_color_texture/sampler"], ["bilinear", "nearest", "trilinear"]),
    ("unknown_material", {"/objects/1/material": "stone"}, ["/objects/1/material"], ["stone", "lit"]),
    ("width_zero", {"/output/width": 0}, ["/output/width"], []),
    ("height_zero", {"/output/height": 0}, ["/output/height"], []),
    ("width_negative", {"/output/width": -5}, ["/output/width"], []),
    ("width_huge", {"/output/width": 100000}, ["/output/width"], []),
    ("texture_size_zero", {"/textures/checker/procedural/checker/size": [0, 16]},
     ["/textures/checker/procedural/checker/size"], []),
    ("nan", {"/ambient_light/0": math.nan}, ["/ambient_light"], []),
    ("infinity", {"/camera/fov_y_deg": math.inf}, ["/camera/fov_y_deg"], []),
    ("f32_overflow", {"/camera/fov_y_deg": 1e39}, ["/camera/fov_y_deg"], []),
    ("missing_texture_file", {"/textures/photo/file": "no/such/file.png"}, ["/textures/photo/file"], ["file.png"]),
]


@pytest.mark.parametrize("overrides,pointers,words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_scene(renderer, tmp_path, good_png, overrides, pointers, words):
    text = json.dumps(variant(good_scene(good_png), overrides))  # allow_nan: writes NaN/Infinity
    check_bad(*run_bad(renderer, tmp_path, text), pointers, words=words)


@pytest.mark.parametrize("overrides,pointers,words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_scene_validate(renderer, tmp_path, good_png, overrides, pointers, words):
    """`footprint validate` finds the same problems, with the same exit code."""
    text = json.dumps(variant(good_scene(good_png), overrides))
    cp, scene, _ = run_bad(renderer, tmp_path, text, command="validate")
    check_bad(cp, scene, [], pointers, words=words)


def test_syntax_error(renderer, tmp_path, good_png):
    text = json.dumps(good_scene(good_png), indent=1)
    text = text.replace('"height": 24', '"height": 24,,', 1)
    cp, scene, outs = run_bad(renderer, tmp_path, text)
    lines = check_bad(cp, scene, outs, [])
    assert any("line" in l for l in lines), "a syntax error should say where (line/column)"


def test_truncated_file(renderer, tmp_path, good_png):
    text = json.dumps(good_scene(good_png))[:-40]
    check_bad(*run_bad(renderer, tmp_path, text), [])


def test_corrupt_texture_file(renderer, tmp_path, good_png, rng):
    bad = tmp_path / "corrupt.png"
    bad.write_bytes(rng.integers(0, 256, size=2048, dtype=np.uint8).tobytes())
    text = json.dumps(variant(good_scene(good_png), {"/textures/photo/file": str(bad)}))
    check_bad(*run_bad(renderer, tmp_path, text), ["/textures/photo/file"])


def test_truncated_png_texture(renderer, tmp_path, good_png):
    """A real PNG header with the data cut off."""
    bad = tmp_path / "cut.png"
    bad.write_bytes(good_png.read_bytes()[:60])
    text = json.dumps(variant(good_scene(good_png), {"/textures/photo/file": str(bad)}))
    check_bad(*run_bad(renderer, tmp_path, text), ["/textures/photo/file"])


def test_every_problem_gets_its_line(renderer, tmp_path, good_png):
    """Two independent reference errors give two lines, each with its own pointer."""
    text = json.dumps(variant(good_scene(good_png), {
        "/materials/m/base_color_texture/texture": "brik",
        "/objects/1/material": "stone",
    }))
    lines = check_bad(*run_bad(renderer, tmp_path, text),
                      ["/materials/m/base_color_texture/texture", "/objects/1/material"])
    assert len(lines) == 2, lines


def test_existing_outputs_survive_a_failed_render(renderer, tmp_path, good_png):
    scene = tmp_path / "bad.json"
    scene.write_text(json.dumps(variant(good_scene(good_png), {"/objects/0/material": "nope"})))
    outs = {tmp_path / "keep.png": b"old png bytes", tmp_path / "keep.npy": b"old npy",
            tmp_path / "keep.json": b'{"old": true}'}
    for p, b in outs.items():
        p.write_bytes(b)
    cp = renderer.run_raw(["render", scene, "-o", tmp_path / "keep.png", "--linear", tmp_path / "keep.npy",
                           "--stats", tmp_path / "keep.json"])
    assert cp.returncode == 2, cp.stderr
    for p, b in outs.items():
        assert p.read_bytes() == b, f"{p.name} changed"
    assert sorted(x.name for x in tmp_path.iterdir()) == sorted(["bad.json", "keep.png", "keep.npy", "keep.json",
                                                                  "photo.png"]), "temporary files left behind"


def test_good_scene_renders_and_replaces_outputs(renderer, tmp_path, good_png):
    """The same base scene is fine (so each case above fails for its own reason), and a good
    render replaces an existing output file atomically, leaving no temporary files."""
    scene = tmp_path / "good.json"
    scene.write_text(json.dumps(good_scene(good_png)))
    (tmp_path / "o.png").write_bytes(b"old")
    cp = renderer.run_raw(["render", scene, "-o", tmp_path / "o.png", "--stats", tmp_path / "o.json"])
    assert cp.returncode == 0, cp.stderr
    with Image.open(tmp_path / "o.png") as im:
        assert im.size == (32, 24) and im.mode == "RGBA"
    json.loads((tmp_path / "o.json").read_text())
    assert sorted(x.name for x in tmp_path.iterdir()) == ["good.json", "o.json", "o.png", "photo.png"]
    cp = renderer.run_raw(["validate", scene])
    assert cp.returncode == 0, cp.stderr
    assert all(l.endswith(": ok") for l in cp.stderr.splitlines() if l.strip()), cp.stderr


def test_scene_from_stdin(renderer, tmp_path, good_png):
    out = tmp_path / "o.png"
    cp = renderer.run_raw(["render", "-", "-o", out], input=json.dumps(good_scene(good_png)))
    assert cp.returncode == 0, cp.stderr
    assert out.is_file()
    bad = json.dumps(variant(good_scene(good_png), {"/output/width": 0}))
    out2 = tmp_path / "o2.png"
    cp = renderer.run_raw(["render", "-", "-o", out2], input=bad)
    assert cp.returncode == 2 and "/output/width" in cp.stderr and not out2.exists(), cp.stderr
    assert not PANIC_WORDS.search(cp.stderr)


def test_missing_scene_file(renderer, tmp_path):
    missing = tmp_path / "nope.json"
    out = tmp_path / "o.png"
    cp = renderer.run_raw(["render", missing, "-o", out])
    assert cp.returncode == 2, cp.stderr
    assert str(missing) in cp.stderr and not out.exists()
    assert not PANIC_WORDS.search(cp.stderr)


def test_unknown_adapter_is_a_device_failure(renderer, tmp_path, good_png):
    scene = tmp_path / "good.json"
    scene.write_text(json.dumps(good_scene(good_png)))
    out = tmp_path / "o.png"
    cp = renderer.run_raw(["render", scene, "-o", out, "--adapter", "no-such-adapter-xyzzy"])
    assert cp.returncode == 3, f"exit {cp.returncode}: {cp.stderr}"
    assert "no-such-adapter-xyzzy" in cp.stderr
    assert not out.exists() and not PANIC_WORDS.search(cp.stderr)

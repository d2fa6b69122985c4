"""The Python binding, ``import footprint``: the in-process renderer with NumPy in and out.

Byte-for-byte equality with the program over every scene in scenes/ is checked by
tests/system/test_determinism.py (the harness renders through the binding by default)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import footprint
import numpy as np
import pytest
import tomllib
from PIL import Image

from support.scenes_lib import texel_exact_scene

ROOT = Path(__file__).resolve().parents[2]
GRAVEL = ROOT / "scenes" / "filtering" / "gravel_plane.json"
GRAVEL_PNG = ROOT / "scenes" / "textures" / "gravel.png"


@pytest.fixture(scope="module")
def fp():
    return footprint.Renderer()


def gravel_with(texture) -> dict:
    """The foundation scene with its gravel photo replaced by ``texture``."""
    scene = json.loads(GRAVEL.read_text())
    scene["textures"]["gravel"] = texture
    return scene


def test_version_is_the_workspaces():
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    assert footprint.__version__ == cargo["workspace"]["package"]["version"]


def test_png_is_the_programs(fp, renderer, tmp_path):
    res = fp.render(GRAVEL)
    assert res.srgb.shape == (384, 384, 4) and res.srgb.dtype == np.uint8
    assert res.linear is None and res.stats is None
    cp = renderer.run_raw(["render", GRAVEL, "-o", tmp_path / "cli.png", "--linear", tmp_path / "cli.npy"])
    assert cp.returncode == 0, cp.stderr
    assert res.png() == (tmp_path / "cli.png").read_bytes()
    assert res._repr_png_() == res.png()
    lin = fp.render(GRAVEL, linear=True, stats=True)
    assert lin.linear.dtype == np.float32 and lin.linear.shape == (384, 384, 4)
    assert footprint.npy_bytes(lin.linear) == (tmp_path / "cli.npy").read_bytes()
    assert lin.stats["scene"] == str(GRAVEL) and lin.stats["size"] == [384, 384]


def test_stats_are_the_programs_times_aside(renderer, tmp_path):
    """The stats dict is what ``json.loads`` makes of the program's stats file: the same keys in
    the same order, integers as ints (compared as JSON text, where 384 and 384.0 differ)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from scene_gate import strip_times
    finally:
        sys.path.pop(0)
    stats = footprint.Renderer().render(str(GRAVEL), stats=True).stats
    cp = renderer.run_raw(["render", str(GRAVEL), "-o", tmp_path / "cli.png", "--stats", tmp_path / "cli.json"])
    assert cp.returncode == 0, cp.stderr
    program = json.loads((tmp_path / "cli.json").read_text())
    assert json.dumps(strip_times(stats)) == json.dumps(strip_times(program))


def test_a_dict_and_json_text_render_like_the_file(fp):
    by_path = fp.render(GRAVEL).srgb
    scene = json.loads(GRAVEL.read_text())
    assert np.array_equal(fp.render(scene, base_dir=GRAVEL.parent).srgb, by_path)
    assert np.array_equal(fp.render(json.dumps(scene), base_dir=GRAVEL.parent).srgb, by_path)


def test_array_textures_render_like_the_file(fp):
    """The photo as uint8 arrays, in the call and registered: the same pixels as the PNG file.
    As uint16 and float32 arrays (the same values, kept at 16 bits and float32 in linear light:
    rgba16unorm, rgba32float) within one 8-bit level of it: measured 1 level in 7.6% of the
    bytes, where the 8-bit texture is decoded from sRGB by the sampler and these on the CPU."""
    expected = fp.render(GRAVEL).srgb
    rgba = np.asarray(Image.open(GRAVEL_PNG).convert("RGBA"))
    rgb = rgba[..., :3]
    for array in (rgba, rgb):
        got = fp.render(gravel_with(array), base_dir=GRAVEL.parent).srgb
        assert np.array_equal(got, expected), array.dtype
    for array, fmt in [(rgb.astype(np.uint16) * 257, "rgba16unorm"), (rgb.astype(np.float32) / 255, "rgba32float")]:
        res = fp.render(gravel_with(array), base_dir=GRAVEL.parent, stats=True)
        diff = np.abs(res.srgb.astype(int) - expected.astype(int))
        assert diff.max() <= 1 and (diff > 0).mean() < 0.15, (array.dtype, diff.max(), (diff > 0).mean())
        tex = [r for r in res.stats["resources"] if r.get("role") == "material texture"]
        assert [t["format"] for t in tex] == [fmt], tex
    fp.texture("photo", rgb)
    assert np.array_equal(fp.render(gravel_with({"array": "photo"}), base_dir=GRAVEL.parent).srgb, expected)
    # srgb=False reads the same values as linear light: the sRGB image comes out brighter
    bright = fp.render(gravel_with({"array": rgb, "srgb": False}), base_dir=GRAVEL.parent).srgb
    assert bright[..., :3].mean() > expected[..., :3].mean() + 5


def test_uint16_and_float32_arrays_keep_their_precision(fp):
    """A dark ramp whose neighbouring values 8 bits would merge comes back value by value
    (linear output), as uint16 and as float32; float32 keeps values above 1."""
    w, h = 64, 4
    codes = (np.arange(w * h).reshape(h, w) * 7 + 100).astype(np.uint16)
    for array, want in [(codes, codes / 65535.0), (codes.astype(np.float32) / 65535 * 1000, codes / 65535.0 * 1000)]:
        res = fp.render(texel_exact_scene(w, h, {"array": array, "srgb": False}), linear=True)
        rel = np.abs(res.linear[..., 0] - want) / want
        assert rel.max() < 2e-3, (array.dtype, rel.max())  # the rgba16float target's step
    eight = np.round(codes / 65535.0 * 255) / 255
    assert (np.abs(eight - codes / 65535.0) / (codes / 65535.0)).max() > 20 * 2e-3, "a ramp 8 bits would merge"
    assert res.linear[..., 0].max() > 20  # float32: light above white


def test_an_array_is_uploaded_again_only_when_it_changed(fp):
    photo = np.asarray(Image.open(GRAVEL_PNG).convert("RGB")).copy()
    scene = gravel_with({"array": "edited"})

    def uploads():
        return fp.render(scene, base_dir=GRAVEL.parent, stats=True).stats["engine"]["textures_uploaded"]

    fp.texture("edited", photo)
    first = uploads()
    fp.texture("edited", photo)  # the same contents again
    assert uploads() == first
    photo[:8] = 0
    fp.texture("edited", photo)
    assert uploads() == first + 1


def test_a_repeat_and_a_camera_variant_take_the_prepared_scene(fp, renderer, tmp_path):
    """A repeat of a scene, and a variant that moves only its camera, take the scene prepared
    by the first call (``scenes_prepared`` stays) and give the program's image of it; a camera
    the format refuses is the full read's error; a change beyond the camera, or the texture
    file changed on disk, is read again."""
    photo = tmp_path / "photo.png"
    shutil.copy(GRAVEL_PNG, photo)
    scene = gravel_with({"file": str(photo), "srgb": True})
    first = fp.render(scene).srgb
    made = fp.scenes_prepared
    assert np.array_equal(fp.render(scene).srgb, first) and fp.scenes_prepared == made
    moved = {**scene, "camera": {**scene["camera"], "eye": [0.3, 0.8, 2]}}
    got = fp.render(moved).srgb
    assert fp.scenes_prepared == made and not np.array_equal(got, first)
    (tmp_path / "moved.json").write_text(json.dumps(moved))
    cp = renderer.run_raw(["render", tmp_path / "moved.json", "-o", tmp_path / "moved.png"])
    assert cp.returncode == 0, cp.stderr
    assert footprint.png_bytes(got) == (tmp_path / "moved.png").read_bytes()
    for camera, pointer in [({"target": moved["camera"]["eye"]}, "/camera/target"), ({"fov": 40}, "/camera/fov")]:
        with pytest.raises(footprint.SceneError) as e:
            fp.render({**moved, "camera": {**moved["camera"], **camera}})
        assert [p for p, _ in e.value.problems] == [pointer], e.value.problems
    assert np.array_equal(fp.render(scene).srgb, first) and fp.scenes_prepared == made + 1
    red = fp.render({**scene, "output": {**scene["output"], "background": [1, 0, 0, 1]}}).srgb
    assert fp.scenes_prepared == made + 2 and not np.array_equal(red, first)
    Image.open(GRAVEL_PNG).convert("RGB").point(lambda v: v // 2).save(photo)
    assert fp.render(scene).srgb[..., :3].mean() < first[..., :3].mean() - 10
    assert fp.scenes_prepared == made + 3


def cubes(n: int, width: int, height: int) -> dict:
    """``n`` lit cubes in a row, seen from the front: other meshes, instances and size than the
    foundation scene's."""
    objects = [{"mesh": {"cube": {"size": [0.5, 0.5, 0.5]}}, "material": "m", "transform": {"translation": [k - (n - 1) / 2, 0, 0]}}
               for k in range(n)]
    return {"output": {"width": width, "height": height}, "camera": {"eye": [0.5, 1, 4], "target": [0, 0, 0]},
            "materials": {"m": {"shading": "gouraud"}}, "lights": [{"type": "directional", "direction": [-0.3, -0.4, -1]}],
            "objects": objects}


def test_the_buffers_a_render_fills_are_kept_and_carry_nothing_to_the_next():
    """A Renderer keeps the buffers a render fills (meshes, instances, uniforms, timestamps) for
    the next render of the same shapes, and the stats say so. Renders of other scenes, sizes,
    geometry and cameras in between leave nothing behind: each image is a fresh renderer's."""
    gravel = json.loads(GRAVEL.read_text())
    moved = {**gravel, "camera": {**gravel["camera"], "eye": [0.3, 0.8, 2]}}
    scenes = {"gravel": gravel, "three cubes": cubes(3, 96, 64), "moved": moved, "five cubes": cubes(5, 64, 48)}
    fresh = {name: footprint.Renderer().render(scene, base_dir=GRAVEL.parent).srgb for name, scene in scenes.items()}
    mine = footprint.Renderer()
    pooled = ["vertices", "indices", "instances", "frame uniforms", "material uniforms", "timestamps", "timestamp readback"]
    for k, name in enumerate(["gravel", "three cubes", "moved", "five cubes", "three cubes", "gravel"]):
        res = mine.render(scenes[name], base_dir=GRAVEL.parent, stats=True)
        assert np.array_equal(res.srgb, fresh[name]), f"render {k}: {name}"
        reused = {r["label"]: r["reused"] for r in res.stats["resources"]}
        # The first render makes them all; another mesh gets its own vertices; the foundation
        # scene again, after the others, finds every one of its buffers kept.
        if k in (0, 5):
            assert [reused[label] for label in pooled] == [k == 5] * len(pooled), (k, name, reused)
        if k == 1:
            assert not reused["vertices"] and reused["frame uniforms"], reused


def test_bad_input_is_a_scene_error_with_pointers(fp):
    with pytest.raises(footprint.SceneError) as e:
        fp.render({"camera": {"eye": [0, 0, 1], "target": [0, 0, 1]}, "output": {"width": 0}})
    assert isinstance(e.value, ValueError)
    pointers = [p for p, _ in e.value.problems]
    assert "/output/width" in pointers, e.value.problems
    with pytest.raises(footprint.SceneError) as e:
        fp.render(gravel_with({"array": "nobody registered this"}), base_dir=GRAVEL.parent)
    assert e.value.problems[0][0] == "/textures/gravel/array"
    for array in (np.zeros((4, 4, 5), np.uint8), np.zeros((4, 4), np.int64), np.full((2, 2), np.nan, np.float32)):
        with pytest.raises(footprint.SceneError):
            fp.render(gravel_with(array), base_dir=GRAVEL.parent)
    with pytest.raises(footprint.SceneError):
        fp.render(ROOT / "no such scene.json")
    assert fp.render(GRAVEL).srgb.shape == (384, 384, 4)  # still usable


def test_a_device_error_is_a_gpu_error():
    with pytest.raises(footprint.GpuError):
        footprint.Renderer(adapter="no adapter has this name").render(GRAVEL)


def test_the_gil_is_released_while_rendering(fp):
    """Another Python thread runs while the native render works. With a switch interval far
    longer than the test, the GIL changes hands only where a thread lets it go: the spinning
    thread at each sleep(0), this one only inside the render, if the render lets it go."""
    fp.render(GRAVEL)  # the device and the caches, made before the measured call
    count, stop = [0], threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1
            time.sleep(0)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    t = threading.Thread(target=spin)
    t.start()
    try:
        before = count[0]
        fp._engine.render(path=str(GRAVEL), name=str(GRAVEL), base_dir=None, arrays={}, frames=10, linear=False, stats=False)
        during = count[0] - before
    finally:
        stop.set()
        t.join()
        sys.setswitchinterval(interval)
    assert during > 0


def test_threads_take_turns_on_one_renderer(fp):
    expected = fp.render(GRAVEL).srgb
    results, errors = [], []

    def work():
        try:
            results.append(fp.render(GRAVEL).srgb)
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(results) == 3
    assert all(np.array_equal(r, expected) for r in results)


CTRL_C = """
import json, os, signal, sys, threading, time
import footprint
# A job started in the background inherits SIGINT ignored, and Python then installs no handler.
signal.signal(signal.SIGINT, signal.default_int_handler)
r = footprint.Renderer()
before = r.render(sys.argv[1]).png()  # warm: pipelines compiled
scene = json.loads(open(sys.argv[1]).read())
scene["output"]["width"] = scene["output"]["height"] = 256
start = r.frames_drawn

def ctrl_c():
    # Once the long call has drawn a frame: a real SIGINT, as a terminal's Ctrl-C sends.
    while r.frames_drawn == start:
        time.sleep(0.001)
    os.kill(os.getpid(), signal.SIGINT)

threading.Thread(target=ctrl_c, daemon=True).start()
try:
    r.render(scene, base_dir=os.path.dirname(sys.argv[1]), frames=1000)
    print("not interrupted")
except KeyboardInterrupt as e:
    print("interrupted", getattr(e, "frames_drawn", None), r.frames_drawn - start)
print(r.render(sys.argv[1]).png() == before)
"""


def test_ctrl_c_stops_a_long_render_after_the_current_frame():
    """Ctrl-C during a 1000-frame call raises KeyboardInterrupt once the frame in progress is
    done: the exception and the renderer's count say a few frames were drawn, not 1000 (Python's
    own check after the call would come only after all of them). The renderer renders on."""
    # In an interpreter of its own: the suite's process has run Ray, threads and signal handlers
    # of other tests by the time this runs, and the fresh-clone CI run never saw the interrupt there.
    cp = subprocess.run([sys.executable, "-c", CTRL_C, str(GRAVEL)], capture_output=True, text=True, timeout=300)
    assert cp.returncode == 0, cp.stderr
    lines = cp.stdout.split("\n")
    assert lines[0].startswith("interrupted ") and lines[1] == "True", cp.stdout + cp.stderr
    _, in_exception, counted = lines[0].split()
    # The signal came after the first frame; the frame in progress then finished.
    assert in_exception == counted and 1 <= int(counted) < 100, cp.stdout


def test_a_panic_is_an_internal_error_and_the_renderer_renders_on(fp):
    """A Rust panic inside the engine's frame loop (the test-only hook: the same guarded call as
    every render) raises InternalError; the interpreter lives on, the panicked engine is dropped
    and the next render, on a fresh device, gives the same bytes."""
    fp.render(GRAVEL)
    before = fp.render(GRAVEL, stats=True)
    with pytest.raises(footprint.InternalError, match="after frame 1"):
        fp._panic_for_tests(GRAVEL, after_frame=1, frames=3)
    after = fp.render(GRAVEL, stats=True)
    assert after.png() == before.png()
    # The engine counts its frames: a fresh one has drawn only this call's.
    assert before.stats["engine"]["frames"] > 1 and after.stats["engine"]["frames"] == 1
    with pytest.raises(footprint.InternalError):  # and again: the lock was not poisoned
        fp._panic_for_tests(GRAVEL)
    assert fp.render(GRAVEL).png() == before.png()


def test_compare_shows_two_images_and_their_flip_map(fp):
    a = fp.render(GRAVEL)
    scene = json.loads(GRAVEL.read_text())
    scene["camera"]["eye"] = [0.05, 0.6, 2]
    b = fp.render(scene, base_dir=GRAVEL.parent)
    same, other = footprint.compare(a, a), footprint.compare(a, b)
    assert same.mean_flip == 0.0 and other.mean_flip > 0.01
    assert other.image().shape == (384, 3 * 384, 4)
    assert other._repr_png_().startswith(b"\x89PNG")
    with pytest.raises(ValueError):
        footprint.compare(a, a.srgb[:10])


def test_the_footprint_command_is_the_program(tmp_path):
    exe = shutil.which("footprint", path=str(Path(sys.executable).parent))
    assert exe, "the package's footprint command is not beside the interpreter"
    cp = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert cp.returncode == 0 and cp.stdout.strip() == f"footprint {footprint.__version__}"
    bad = tmp_path / "bad.json"
    bad.write_text('{"camera": 1}')
    cp = subprocess.run([exe, "validate", bad], capture_output=True, text=True)
    assert cp.returncode == 2 and re.search(r"bad\.json: /camera: ", cp.stderr), cp.stderr
    cp = subprocess.run([exe, "serve"], input='{"command": "validate", "scene": {"camera": 1}}\n', capture_output=True,
                        text=True)
    assert cp.returncode == 0 and json.loads(cp.stdout)["exit_code"] == 2


def test_the_fuzz_corpus_through_the_binding(fp):
    """Every committed fuzz case in one interpreter: each renders (at most 16×16) or raises
    one of the package's exceptions, and the renderer renders afterwards."""
    corpus = sorted((ROOT / "fuzz" / "corpus" / "scene").iterdir())
    files = ROOT / "fuzz" / "files"
    outcomes = {"rendered": 0, "SceneError": 0}
    for case in corpus:
        text = case.read_bytes().decode("utf-8", errors="replace")
        try:
            scene = json.loads(text)
        except ValueError:
            scene = None
        if isinstance(scene, dict) and isinstance(scene.get("output"), dict):
            out = scene["output"]
            for k in ("width", "height"):
                if isinstance(out.get(k), int) and not isinstance(out.get(k), bool):
                    out[k] = min(out[k], 16)
            text = json.dumps(scene)
        try:
            fp.render(text if text.lstrip().startswith("{") else case, base_dir=files)
            outcomes["rendered"] += 1
        except (footprint.SceneError, footprint.GpuError, footprint.InternalError) as e:
            outcomes[type(e).__name__] = outcomes.get(type(e).__name__, 0) + 1
    assert sum(outcomes.values()) == len(corpus)
    assert outcomes.get("InternalError", 0) == 0, outcomes
    assert fp.render(GRAVEL).srgb.shape == (384, 384, 4)

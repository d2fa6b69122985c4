"""Reliability: the limits that protect the machine, the files a scene may name, interrupting
a render (SIGINT, SIGTERM), a missing Vulkan driver — and one regression test for each bug the
fuzzers found (see the README's "Reliability" section)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from py_harness.core.paths import REPO_ROOT

PANIC = ("panicked", "backtrace", "internal error")
GiB = 1 << 30
BUDGET = 2 * GiB


def base_scene(**extra) -> dict:
    s = {"output": {"width": 16, "height": 12}, "camera": {"eye": [0, 1, 2], "target": [0, 0, 0]},
         "materials": {"m": {}}, "objects": [{"mesh": {"cube": {}}, "material": "m"}]}
    s.update(extra)
    return s


def run(renderer, args, *, env=None, timeout=60):
    cmd = [str(renderer.binary), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=str(REPO_ROOT),
                          env={**os.environ, **(env or {})})


def write(tmp_path, scene, name="scene.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(scene))
    return p


def assert_refused(cp, scene_path, pointer, *words):
    assert cp.returncode == 2, f"exit {cp.returncode}:\n{cp.stderr}"
    assert not any(w in cp.stderr for w in PANIC), cp.stderr
    lines = [line for line in cp.stderr.splitlines() if line.strip() and not line.startswith("footprint: rendering")]
    hit = [line for line in lines if line.startswith(f"{scene_path}: {pointer}: ")]
    assert hit, f"no line for {pointer} in:\n{cp.stderr}"
    for w in words:
        assert any(w in l for l in hit), f"{w!r} not in {hit}"
    return hit


# --------------------------------------------------------------------------- the GPU memory budget

BUDGET_CASES = [
    # (id, scene overrides, pointer blamed)
    ("output_16384_square", {"output": {"width": 16384, "height": 16384}}, "/output"),
    ("two_big_textures_with_mips", {
        "textures": {"a": {"procedural": {"checker": {"size": [16384, 16384]}}},
                     "b": {"procedural": {"uv_gradient": {"size": [16384, 12000]}}}},
        "samplers": {"tri": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"}},
        "materials": {"ma": {"base_color_texture": {"texture": "a", "sampler": "tri"}},
                      "mb": {"base_color_texture": {"texture": "b", "sampler": "tri"}}},
        "objects": [{"mesh": {"cube": {}}, "material": "ma"}, {"mesh": {"cube": {}}, "material": "mb"}]},
     "/textures/a"),
    # Eight different 2048² spheres (the same sphere eight times would be one instanced mesh).
    ("eight_max_spheres", {"objects": [{"mesh": {"sphere": {"segments": 2048 - i, "rings": 2048}}, "material": "m"}
                                       for i in range(8)]},
     "/objects/0/mesh/sphere"),
]


@pytest.mark.parametrize("overrides,pointer", [c[1:] for c in BUDGET_CASES], ids=[c[0] for c in BUDGET_CASES])
@pytest.mark.parametrize("command", ["validate", "render"])
def test_over_budget_is_refused_before_anything_is_built(renderer, tmp_path, overrides, pointer, command):
    """Refused in well under a second: the estimate comes before procedurals, mips and meshes
    are made (without it, each case allocates gigabytes and takes many seconds, or more)."""
    scene = write(tmp_path, base_scene(**overrides))
    args = ["validate", scene] if command == "validate" else ["render", scene, "-o", tmp_path / "o.png"]
    t0 = time.perf_counter()
    cp = run(renderer, args)
    elapsed = time.perf_counter() - t0
    assert_refused(cp, scene, pointer, "GPU memory", "budget of 2.0 GiB")
    assert elapsed < 5, f"took {elapsed:.1f} s: the budget was checked too late"
    assert not (tmp_path / "o.png").exists()


def test_budget_counts_a_big_obj_once_loaded(renderer, tmp_path):
    """An OBJ file's size is known only once it is loaded: objects drawing a big OBJ with
    different materials (so different draws) are refused at the one that crosses the budget,
    not after loading all of them."""
    n = 400  # a 400×400 grid of quads, flat-shaded: 960 000 vertices, about 46 MiB a draw
    lines = [f"v {i} {j} 0" for i in range(n + 1) for j in range(n + 1)]
    idx = lambda i, j: i * (n + 1) + j + 1
    lines += [f"f {idx(i, j)} {idx(i + 1, j)} {idx(i + 1, j + 1)} {idx(i, j + 1)}" for i in range(n) for j in range(n)]
    (tmp_path / "grid.obj").write_text("\n".join(lines) + "\n")
    count = 60  # 60 × 46 MiB > 2 GiB
    scene = base_scene(materials={f"m{k}": {"shading": "flat"} for k in range(count)},
                       objects=[{"mesh": {"obj": {"file": "grid.obj"}}, "material": f"m{k}"} for k in range(count)])
    path = write(tmp_path, scene)
    cp = run(renderer, ["validate", path], timeout=300)
    lines_ = [l for l in cp.stderr.splitlines() if "GPU memory" in l]
    assert cp.returncode == 2 and len(lines_) == 1, cp.stderr
    ptr = lines_[0].split(": ")[1]
    k = int(ptr.split("/")[2])
    assert ptr == f"/objects/{k}/mesh/obj" and 30 < k < count - 1, ptr


def test_estimate_is_close_to_what_the_frame_allocates(oneshot_renderer):
    """The budget's estimate (in the stats) is an upper bound of the resources the frame really
    creates — its resources and the passes' transient buffers (GPU mip generation) — and a
    close one, for every scene in scenes/. (One process per scene: nothing comes from a cache.)"""
    from py_harness.core.scenes import list_scenes

    for path in list_scenes():
        res = oneshot_renderer.render(path, linear=False)
        est = res.stats["budget"]["estimated_gpu_bytes"]
        real = res.stats["total_bytes"] + sum(p.get("transient_bytes", 0) for p in res.stats["passes"])
        assert res.stats["budget"]["limit_gpu_bytes"] == BUDGET
        assert real <= est <= real * 1.05 + 64 * 1024, f"{path.name}: estimated {est}, allocated {real}"


# --------------------------------------------------------------------------- files a scene names


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("kind", ["fifo", "dev_zero", "folder", "dev_null"])
@pytest.mark.parametrize("where", ["texture", "obj"])
def test_files_that_are_not_regular_are_refused_without_blocking(renderer, tmp_path, kind, where):
    """Regression (found by the fuzz test): a texture or OBJ that was a FIFO blocked the
    program forever; /dev/zero would have filled the memory."""
    target = {"fifo": lambda: fifo(tmp_path / "pipe"), "dev_zero": lambda: Path("/dev/zero"),
              "folder": lambda: tmp_path, "dev_null": lambda: Path("/dev/null")}[kind]()
    if where == "texture":
        scene = base_scene(textures={"t": {"file": str(target)}})
        pointer = "/textures/t/file"
    else:
        scene = base_scene(objects=[{"mesh": {"obj": {"file": str(target)}}, "material": "m"}])
        pointer = "/objects/0/mesh/obj/file"
    path = write(tmp_path, scene)
    cp = run(renderer, ["validate", path], timeout=20)
    assert_refused(cp, path, pointer, "not a regular file" if kind in ("fifo", "dev_zero", "dev_null") else "folder")


def test_obj_material_library_is_never_opened(renderer, tmp_path):
    """Regression: tobj opened the `mtllib` an OBJ names; a FIFO there blocked forever.
    footprint does not use OBJ materials, so it does not open them."""
    fifo(tmp_path / "pipe.mtl")
    (tmp_path / "tri.obj").write_text("mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = write(tmp_path, base_scene(objects=[{"mesh": {"obj": {"file": "tri.obj"}}, "material": "m"}]))
    cp = run(renderer, ["validate", path], timeout=20)
    assert cp.returncode == 0, cp.stderr


@pytest.mark.parametrize("line,what", [("vt nan 0", "texture coordinate"), ("vn 0 nan 1", "normal")])
def test_obj_with_non_finite_attributes_is_refused(renderer, tmp_path, line, what):
    """Regression (fuzz): an OBJ with a NaN texture coordinate or normal was accepted and drew
    NaN texels; NaN positions were already refused."""
    vt = ["vt 0 0", "vt 1 0", "vt 0 1"]
    vn = ["vn 0 0 1"] * 3
    (vt if line.startswith("vt") else vn)[0] = line
    (tmp_path / "m.obj").write_text("\n".join(["v 0 0 0", "v 1 0 0", "v 0 1 0", *vt, *vn, "f 1/1/1 2/2/2 3/3/3"]) + "\n")
    path = write(tmp_path, base_scene(objects=[{"mesh": {"obj": {"file": "m.obj"}}, "material": "m"}]))
    assert_refused(run(renderer, ["validate", path]), path, "/objects/0/mesh/obj/file", what)


def test_texture_header_with_a_huge_size_is_refused_before_decoding(renderer, tmp_path):
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    (tmp_path / "huge.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 100000, 5, 8, 6, 0, 0, 0))
                                        + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))
    path = write(tmp_path, base_scene(textures={"t": {"file": "huge.png"}}))
    assert_refused(run(renderer, ["validate", path]), path, "/textures/t/file", "100000×5", "16384")


@pytest.mark.parametrize("camera,pointer", [
    ({"eye": [3e38, 0, 0], "target": [-3e38, 0, 0]}, "/camera/target"),
    ({"eye": [0, 0, 2], "target": [0, 0, 0], "up": [3e38, 3e38, 0]}, "/camera/up"),
], ids=["eye_target_overflow", "up_overflow"])
def test_camera_vectors_that_overflow_are_refused(renderer, tmp_path, camera, pointer):
    """Regression (fuzz): eye and target 6e38 apart, or an up vector whose length overflows,
    passed the checks as infinities and gave a NaN view matrix (a blank image, exit 0)."""
    path = write(tmp_path, base_scene(camera=camera))
    assert_refused(run(renderer, ["validate", path]), path, pointer, "32-bit floats")


def test_scene_file_that_is_not_regular_is_refused(renderer, tmp_path):
    cp = run(renderer, ["validate", fifo(tmp_path / "scene.json")], timeout=20)
    assert cp.returncode == 2 and "not a regular file" in cp.stderr, cp.stderr


def test_the_same_file_named_as_two_outputs_is_refused(renderer, tmp_path):
    path = write(tmp_path, base_scene())
    out = tmp_path / "o.png"
    cp = run(renderer, ["render", path, "-o", out, "--stats", out])
    assert cp.returncode == 2 and "two outputs" in cp.stderr, cp.stderr
    assert not out.exists()


# --------------------------------------------------------------------------- signals


def big_scene() -> dict:
    """A render of a few seconds on lavapipe (64 reference samples per pixel keep the frame
    itself over a second even on an idle machine), with a 64 MiB .npy to write."""
    return {
        "output": {"width": 2048, "height": 2048},
        "camera": {"eye": [0, 1.5, 3], "target": [0, 0, 0]},
        "textures": {"n": {"procedural": {"value_noise": {"size": [2048, 2048], "cell": 64, "octaves": 4}}}},
        "samplers": {"tri": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear",
                             "address_mode_u": "repeat", "address_mode_v": "repeat",
                             "method": "reference", "reference_samples": 8}},
        "materials": {"m": {"base_color_texture": {"texture": "n", "sampler": "tri", "transform": {"scale": [4, 4]}}}},
        "lights": [{"type": "directional", "direction": [0, -1, -0.5]}],
        "objects": [{"mesh": {"plane": {"size": [6, 6], "subdivisions": 64}}, "material": "m"},
                    {"mesh": {"sphere": {"radius": 0.8, "segments": 512, "rings": 256}}, "material": "m",
                     "transform": {"translation": [0, 0.8, 0]}}],
    }


OLD = {"o.png": b"old png", "o.npy": b"old npy", "o.json": b'{"old": true}'}


def start_big_render(renderer, tmp_path):
    scene = write(tmp_path, big_scene())
    out = tmp_path / "out"
    out.mkdir()
    for name, b in OLD.items():
        (out / name).write_bytes(b)
    cmd = [str(renderer.binary), "render", str(scene), "-o", str(out / "o.png"), "--linear", str(out / "o.npy"),
           "--stats", str(out / "o.json")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(REPO_ROOT))
    return proc, out


def assert_untouched(out: Path):
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(OLD), f"files left: {names}"
    for name, b in OLD.items():
        assert (out / name).read_bytes() == b, f"{name} changed"


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)], ids=["SIGTERM", "SIGINT"])
def test_a_signal_during_the_render_leaves_outputs_untouched(renderer, tmp_path, sig, code):
    proc, out = start_big_render(renderer, tmp_path)
    # Wait until the device is up and the frame is being drawn.
    line = proc.stderr.readline()
    assert "rendering" in line, line
    time.sleep(0.2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, f"exit {proc.returncode}: {line}{err}"
    assert "interrupted" in err and "no output was being written" in err, err
    assert_untouched(out)


def test_a_signal_while_outputs_are_written_removes_the_temporary_files(renderer, tmp_path):
    """The outputs are staged under temporary names; SIGTERM while one exists removes it, and
    the existing outputs stay as they were."""
    for attempt in range(8):
        work = tmp_path / f"try{attempt}"
        work.mkdir()
        proc, out = start_big_render(renderer, work)
        seen = None
        deadline = time.monotonic() + 120
        while proc.poll() is None and time.monotonic() < deadline:
            temps = [e.name for e in os.scandir(out) if ".tmp-" in e.name]
            if temps:
                seen = temps
                proc.send_signal(signal.SIGTERM)
                break
            time.sleep(0.0002)
        _, err = proc.communicate(timeout=60)
        if seen is None:
            continue  # the write was too quick to catch this time
        assert proc.returncode == 143, f"exit {proc.returncode}: {err}"
        assert not [p.name for p in out.iterdir() if ".tmp-" in p.name], "a temporary file was left"
        if "while writing outputs" not in err:
            # The signal landed just after the renames: every output is complete.
            assert (out / "o.json").read_bytes() != OLD["o.json"] and (out / "o.png").read_bytes()[:4] == b"\x89PNG"
            continue
        assert "the temporary files were removed and no output was changed" in err, err
        assert_untouched(out)
        return
    pytest.fail("never caught the program while it wrote its outputs, in 8 renders")


def test_a_finished_render_is_not_confused_by_the_handler(renderer, tmp_path):
    """With the handler installed a normal run still exits 0 with complete outputs."""
    path = write(tmp_path, base_scene())
    cp = run(renderer, ["render", path, "-o", tmp_path / "o.png", "--linear", tmp_path / "o.npy"])
    assert cp.returncode == 0, cp.stderr
    with Image.open(tmp_path / "o.png") as im:
        assert im.size == (16, 12)
    assert np.load(tmp_path / "o.npy").shape == (12, 16, 4)


# --------------------------------------------------------------------------- no driver

NO_DRIVER = {"VK_DRIVER_FILES": "/nonexistent", "VK_ICD_FILENAMES": "/nonexistent"}


@pytest.mark.parametrize("command", ["render", "info"])
def test_without_a_vulkan_driver_one_line_names_the_package(renderer, tmp_path, command):
    path = write(tmp_path, base_scene())
    out = tmp_path / "o.png"
    args = ["render", path, "-o", out] if command == "render" else ["info"]
    cp = run(renderer, args, env=NO_DRIVER)
    assert cp.returncode == 3, f"exit {cp.returncode}: {cp.stderr}"
    lines = [l for l in cp.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, lines
    assert "no Vulkan adapter" in lines[0] and "mesa-vulkan-drivers" in lines[0], lines[0]
    assert not any(w in cp.stderr for w in PANIC)
    assert not out.exists()


def test_validate_needs_no_driver(renderer, tmp_path):
    path = write(tmp_path, base_scene())
    cp = run(renderer, ["validate", path], env=NO_DRIVER)
    assert cp.returncode == 0 and cp.stderr.strip().endswith(": ok"), cp.stderr


# --------------------------------------------------------------------------- sampler methods


def method_scene(method: str, size, **sampler) -> dict:
    return base_scene(
        output={"width": 8, "height": 8},
        textures={"t": {"procedural": {"checker": {"size": size}}}},
        samplers={"s": {"method": method, **sampler}},
        materials={"m": {"base_color_texture": {"texture": "t", "sampler": "s"}}},
    )


@pytest.mark.parametrize("method,size,words", [
    ("ripmap", [16384, 4], ["RIP-map atlas", "32767×7"]),
    ("summed_area", [4096, 4096], ["summed-area table", "binds at most"]),
], ids=["ripmap_atlas_too_wide", "summed_area_table_too_big"])
def test_what_a_method_derives_must_fit_the_device(renderer, tmp_path, method, size, words):
    """Regression: a RIP map of a texture wider than 8192 made an atlas wider than the
    device allows, and a summed-area table over the device's storage-binding size; both were
    device errors (exit 3) for what is bad input. Now exit 2 at the texture, before drawing."""
    path = write(tmp_path, method_scene(method, size))
    cp = run(renderer, ["render", path, "-o", tmp_path / "o.png"], timeout=120)
    assert_refused(cp, path, "/textures/t", *words)
    assert not (tmp_path / "o.png").exists()


def test_reference_sample_work_is_limited(renderer, tmp_path):
    """The reference method takes reference_samples² samples a pixel: 4096² pixels at 64² is
    68 billion a frame, refused before anything runs; the same sampler at 16² on 8×8 is fine."""
    scene = method_scene("reference", [8, 8], reference_samples=64)
    scene["output"] = {"width": 4096, "height": 4096}
    path = write(tmp_path, scene)
    assert_refused(run(renderer, ["validate", path]), path, "/samplers/s/reference_samples", "samples a frame", str(1 << 31))
    ok = write(tmp_path, method_scene("reference", [8, 8], reference_samples=16), "ok.json")
    assert run(renderer, ["validate", ok]).returncode == 0


@pytest.mark.parametrize("frames", [0, 1001])
def test_service_frames_are_limited(renderer, tmp_path, frames):
    scene = write(tmp_path, base_scene())
    request = json.dumps({"id": 1, "scene": str(scene), "output": str(tmp_path / "o.png"), "frames": frames})
    cp = subprocess.run([str(renderer.binary), "serve"], input=request + "\n", capture_output=True, text=True, timeout=60)
    assert cp.returncode == 0, cp.stderr
    answer = json.loads(cp.stdout.splitlines()[0])
    assert answer["ok"] is False and answer["exit_code"] == 2, answer
    assert "/frames" in answer["message"] and "1..=1000" in answer["message"], answer
    assert not (tmp_path / "o.png").exists()


def test_the_service_ends_cleanly_on_sigterm(renderer, tmp_path):
    """A supervisor stopping the service: exit 143 with one line, nothing left behind."""
    proc = subprocess.Popen([str(renderer.binary), "serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=str(tmp_path))
    scene = write(tmp_path, base_scene())
    proc.stdin.write(json.dumps({"id": 1, "scene": str(scene), "output": str(tmp_path / "o.png")}) + "\n")
    proc.stdin.flush()
    answer = json.loads(proc.stdout.readline())
    assert answer["ok"], answer
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert "interrupted by SIGTERM" in err and not any(w in err for w in PANIC), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.png", "scene.json"]

"""Bad glTF input is data, as bad scene JSON is: exit 2, the file and the glTF JSON pointer (or
the GLB byte offset) of the problem, no panic, no output file."""

from __future__ import annotations

import json
import re
import struct
import subprocess

import numpy as np
import pytest

from py_harness.core import gltf_files as G

PANIC_WORDS = re.compile(r"panicked|backtrace|RUST_BACKTRACE|internal error", re.IGNORECASE)


def quad_gltf(tmp_path, name="q.gltf"):
    texels = G.palette_texture(4, 4)
    return G.textured_quad(tmp_path / name, texels, {"magFilter": G.NEAREST, "minFilter": G.NEAREST})


def edit_json(path, edit):
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    return path


def set_accessor_count(doc, count):
    doc["accessors"][0]["count"] = count


def index_out_of_range(doc):
    # The index accessor is the last; point it at a view holding a large index.
    import base64
    uri = doc["buffers"][0]["uri"]
    head, data = uri.split(",", 1)
    blob = bytearray(base64.b64decode(data))
    acc = doc["accessors"][-1]
    view = doc["bufferViews"][acc["bufferView"]]
    struct.pack_into("<I", blob, view["byteOffset"] + 4, 99)
    doc["buffers"][0]["uri"] = head + "," + base64.b64encode(bytes(blob)).decode()


def nan_position(doc):
    import base64
    uri = doc["buffers"][0]["uri"]
    head, data = uri.split(",", 1)
    blob = bytearray(base64.b64decode(data))
    acc = doc["accessors"][0]
    view = doc["bufferViews"][acc["bufferView"]]
    struct.pack_into("<f", blob, view["byteOffset"] + 4, float("nan"))
    doc["buffers"][0]["uri"] = head + "," + base64.b64encode(bytes(blob)).decode()


def missing_image(doc):
    doc["images"][0] = {"uri": "missing.png"}


def bad_data_uri(doc):
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@not base64@@"


def cycle(doc):
    doc["nodes"][0]["children"] = [1]
    doc["nodes"][1]["children"] = [0]


def required_extension(doc):
    doc["extensionsUsed"] = doc.get("extensionsUsed", []) + ["KHR_draco_mesh_compression"]
    doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]


def position_accessor_99(d: dict) -> None:
    d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99


def negative_index(d: dict) -> None:
    d["meshes"][0]["primitives"][0]["material"] = -1


def bad_occlusion_transform(doc):
    # the occlusion texture's KHR_texture_transform is read by footprint, not the gltf crate
    doc["materials"][0]["occlusionTexture"] = {"index": 0, "extensions": {"KHR_texture_transform": {"scale": "wide"}}}
    doc.setdefault("extensionsUsed", []).append("KHR_texture_transform")


JSON_CASES = {
    "accessor_out_of_range": (lambda d: set_accessor_count(d, 1000), r"/accessors/0\b"),
    "index_out_of_range": (index_out_of_range, r"/accessors/\d+: index 1 is 99"),
    "missing_image": (missing_image, r"/images/0/uri: .*missing\.png"),
    "bad_data_uri": (bad_data_uri, r"/buffers/0/uri: the data URI does not decode"),
    "nan_position": (nan_position, r"/accessors/0: POSITION 0 is not finite"),
    "node_cycle": (cycle, r"/nodes/\d/children/0: .*cycle"),
    "required_extension": (required_extension, r"/extensionsRequired/0: .*KHR_draco_mesh_compression"),
    # the `gltf` crate's validation indexed the accessors with it unchecked (a panic, found by
    # tests/system/test_fuzz.py's test_fuzz_gltf)
    "position_accessor_past_the_end": (position_accessor_99, r"/meshes/0/primitives/0/attributes/POSITION: accessor 99 does not exist"),
    # a value of the wrong type keeps its pointer (also found by test_fuzz_gltf)
    "negative_index": (negative_index, r"/meshes/0/primitives/0/material: not glTF JSON"),
    "bad_occlusion_transform": (bad_occlusion_transform, r"/materials/0/occlusionTexture/extensions/KHR_texture_transform: "),
}


def assert_bad(binary, path, pattern, tmp_path):
    out = tmp_path / "out.png"
    for command in (["render", str(path), "-o", str(out)], ["validate", str(path)]):
        r = subprocess.run([str(binary), *command], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (command, r.stderr)
        assert not PANIC_WORDS.search(r.stderr), r.stderr
        assert str(path) in r.stderr
        assert re.search(pattern, r.stderr), r.stderr
    assert not out.exists()


@pytest.mark.parametrize("case", JSON_CASES)
def test_bad_gltf_names_the_file_and_pointer(case, renderer, tmp_path):
    edit, pattern = JSON_CASES[case]
    path = edit_json(quad_gltf(tmp_path), edit)
    assert_bad(renderer.binary, path, pattern, tmp_path)


def glb_bytes(tmp_path) -> bytes:
    return quad_gltf(tmp_path, "q.glb").read_bytes()


def truncated(b: bytes) -> bytes:
    return b[: len(b) - 10]


def short_header(b: bytes) -> bytes:
    return b[:7]


def bad_chunk_type(b: bytes) -> bytes:
    return b[:16] + b"XXXX" + b[20:]


def chunk_past_the_end(b: bytes) -> bytes:
    out = bytearray(b)
    struct.pack_into("<I", out, 12, len(b))
    return bytes(out)


GLB_CASES = {
    "truncated": (truncated, r"byte offset 8: the header says the file is \d+ bytes"),
    "short_header": (short_header, r"byte offset 7: the GLB header needs 12 bytes"),
    "bad_chunk_type": (bad_chunk_type, r"byte offset 16: the first chunk's type"),
    "chunk_past_the_end": (chunk_past_the_end, r"byte offset 12: the chunk is \d+ bytes long"),
}


@pytest.mark.parametrize("case", GLB_CASES)
def test_bad_glb_names_the_byte_offset(case, renderer, tmp_path):
    damage, pattern = GLB_CASES[case]
    path = tmp_path / "bad.glb"
    path.write_bytes(damage(glb_bytes(tmp_path)))
    assert_bad(renderer.binary, path, pattern, tmp_path)


def test_bad_import_in_a_scene_names_the_import(renderer, tmp_path):
    edit_json(quad_gltf(tmp_path), cycle)
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps({"camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}, "imports": [{"file": "q.gltf"}]}))
    assert_bad(renderer.binary, scene, r"/imports/0/file: q\.gltf: /nodes/\d/children/0", tmp_path)


@pytest.mark.parametrize("seed", range(6))
def test_random_damage_never_panics(seed, renderer, tmp_path):
    """Random bytes flipped in a GLB: a render or a bad-input error, never a crash or a hang."""
    good = bytearray(glb_bytes(tmp_path))
    rng = np.random.default_rng(seed)
    for k in rng.integers(0, len(good), size=8):
        good[k] = int(rng.integers(0, 256))
    path = tmp_path / "fuzz.glb"
    path.write_bytes(bytes(good))
    r = subprocess.run([str(renderer.binary), "validate", str(path)], capture_output=True, text=True, timeout=60)
    assert r.returncode in (0, 2), r.stderr
    assert not PANIC_WORDS.search(r.stderr), r.stderr

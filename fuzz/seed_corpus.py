"""Write the scene fuzzer's seed corpus, its dictionary and the files its scenes name.

    .venv/bin/python fuzz/seed_corpus.py          # everything
    .venv/bin/python fuzz/seed_corpus.py gltf     # only the glTF importer's corpus (corpus/gltf)

Seeds: every scene in scenes/ (file names pointed at fuzz/files/), every bad input of
tests/system/test_bad_input.py, and a few broken texts. The dictionary (scene.dict) has every field
name and enum value of the format, from scenes/schema.json. The fuzzer adds its own finds to
corpus/scene; `bash scripts/fuzz.sh cmin` minimises the corpus before it is committed.
"""

from __future__ import annotations

import hashlib
import io
import json
import struct
import sys
import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "system"))

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from py_harness.core.scenes import list_scenes, load_scene, variant  # noqa: E402

FILES = HERE / "files"
CORPUS = HERE / "corpus" / "scene"


def png(w, h, seed=1) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.random.default_rng(seed).integers(0, 256, (h, w, 4), dtype=np.uint8)).save(buf, "PNG")
    return buf.getvalue()


def write_files() -> None:
    FILES.mkdir(parents=True, exist_ok=True)
    (FILES / "folder").mkdir(exist_ok=True)
    (FILES / "folder" / ".keep").write_text("a folder where a file is expected\n")
    buf = io.BytesIO()
    Image.fromarray(np.full((3, 5, 3), 128, np.uint8)).save(buf, "JPEG")

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    files = {
        "ok.png": png(4, 3),
        "ok.jpg": buf.getvalue(),
        "empty.png": b"",
        "truncated.png": png(8, 8)[:50],
        "text.png": b"not an image\n",
        "huge_header.png": b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 100000, 7, 8, 6, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""),
        "tri.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
        "quad.obj": b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n",
        "nan.obj": b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
        "bad_index.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        "degenerate.obj": b"v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n",
        "empty.obj": b"",
    }
    for name, data in files.items():
        (FILES / name).write_bytes(data)


def seed(text: str | bytes) -> None:
    data = text.encode() if isinstance(text, str) else text
    (CORPUS / hashlib.sha1(data).hexdigest()).write_bytes(data)


def repoint(scene: dict) -> dict:
    """The scene with its texture and OBJ files replaced by files in fuzz/files/."""
    for t in scene.get("textures", {}).values():
        if "file" in t:
            t["file"] = "ok.png"
    for o in scene.get("objects", []):
        if "obj" in o.get("mesh", {}):
            o["mesh"]["obj"]["file"] = "tri.obj"
    return scene


def write_corpus() -> None:
    CORPUS.mkdir(parents=True, exist_ok=True)
    for path in list_scenes():
        seed(json.dumps(repoint(load_scene(path)), indent=1))
    import test_bad_input as bad  # tests/system/test_bad_input.py

    good = bad.good_scene("ok.png")
    seed(json.dumps(good))
    for _, overrides, _, _ in bad.CASES:
        text = json.dumps(variant(good, overrides))
        seed(text.replace("no/such/file.png", "missing.png"))
    for name in ["empty.png", "truncated.png", "text.png", "huge_header.png", "folder", "ok.jpg"]:
        seed(json.dumps(variant(good, {"/textures/photo/file": name})))
    for name in ["nan.obj", "bad_index.obj", "degenerate.obj", "empty.obj", "quad.obj", "folder"]:
        seed(json.dumps(variant(good, {"/objects/0/mesh": {"obj": {"file": name}}})))
    text = json.dumps(good)
    seed(text[:-40])
    seed(text.replace('"height": 24', '"height": 24,,'))
    seed(b'{"output": [1, 2], "camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}}')
    seed(b'{"camera": {"eye": [3e38, 0, 0], "target": [-3e38, 0, 0]}}')
    seed(b'{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0], "up": [3e38, 3e38, 0]}}')
    seed(b"[]")
    seed(b"")


def write_dict() -> None:
    schema = json.loads((ROOT / "scenes" / "schema.json").read_text())
    words: set[str] = set()

    def walk(v):
        if isinstance(v, dict):
            for k, c in v.items():
                if k == "properties" and isinstance(c, dict):
                    words.update(c)
                if k in ("enum",) and isinstance(c, list):
                    words.update(x for x in c if isinstance(x, str))
                if k == "const" and isinstance(c, str):
                    words.add(c)
                if k == "required" and isinstance(c, list):
                    words.update(c)
                walk(c)
        elif isinstance(v, list):
            for c in v:
                walk(c)

    walk(schema)
    lines = [f'"\\"{w}\\""' for w in sorted(words)]
    lines += ['"{"', '"}"', '"["', '"]"', '":"', '","', '"null"', '"true"', '"false"', '"-0.0"', '"1e39"',
              '"3e38"', '"16384"', '"16385"', '"2048"', '"4294967295"', '"NaN"']
    lines += [f'"\\"{f}\\""' for f in sorted(p.name for p in FILES.iterdir())]
    (HERE / "scene.dict").write_text("# Field names and enum values of the scene format (from scenes/schema.json),\n"
                                     "# JSON punctuation, edge numbers and the names in fuzz/files/.\n" + "\n".join(lines) + "\n")


GLTF_CORPUS = HERE / "corpus" / "gltf"


def write_gltf_corpus() -> None:
    """The glTF importer's seeds: files pygltflib writes (each sampler, wrap mode, texture
    transform, both UV sets, a node hierarchy, both camera kinds, .gltf and .glb, the material
    maps), and every
    damaged file of tests/gltf/test_bad_gltf.py."""
    import tempfile

    from py_harness.core import gltf_files as G
    from tests.gltf import test_bad_gltf as bad

    GLTF_CORPUS.mkdir(parents=True, exist_ok=True)
    texels = G.palette_texture(4, 4)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        good = []
        for k, (sampler, transform, camera) in enumerate([
            ({"magFilter": G.NEAREST, "minFilter": G.NEAREST}, None, "orthographic"),
            ({"wrapS": G.MIRRORED_REPEAT, "wrapT": G.CLAMP_TO_EDGE, "minFilter": G.NEAREST_MIPMAP_LINEAR}, None, "perspective"),
            (None, {"offset": [0.5, 0.0], "rotation": 0.3, "scale": [2.0, 2.0], "texCoord": 1}, "orthographic"),
        ]):
            for suffix in (".glb", ".gltf"):
                good.append(G.textured_quad(tmp / f"q{k}{suffix}", texels, sampler, transform=transform,
                                            uv1=G.quad_uvs((2.0, 2.0)), camera=camera))
        good.append(G.grid_mesh(tmp / "grid.glb", 200))
        grey = np.repeat(G.palette_texture(2, 2, seed=3)[..., :1], 4, axis=2)
        good.append(G.material_quad(tmp / "m.glb", texels, grey, strength=0.5, emissive=texels, emissive_factor=(0.2, 0.1, 0.0),
                                    double_sided=False, mirror_x=True))
        good.append(G.material_quad(tmp / "m.gltf", None, grey, occlusion_tex_coord=0, emissive_factor=(0.1, 0.1, 0.1),
                                    facing=-1.0, light=False))
        # a metallic-roughness map with the occlusion packed into it, read on the other UV set
        good.append(G.material_quad(tmp / "orm.glb", texels, None, metallic_roughness=texels, metallic=0.5, roughness=0.7,
                                    packed_occlusion=True, occlusion_tex_coord=1, light=False))
        for path in good:
            seed_gltf(path.read_bytes())
        for edit, _ in bad.JSON_CASES.values():
            seed_gltf(bad.edit_json(G.textured_quad(tmp / "e.gltf", texels, None), edit).read_bytes())
        glb = G.textured_quad(tmp / "e.glb", texels, None).read_bytes()
        for damage, _ in bad.GLB_CASES.values():
            seed_gltf(damage(glb))


def seed_gltf(data: bytes) -> None:
    (GLTF_CORPUS / hashlib.sha1(data).hexdigest()).write_bytes(data)


if __name__ == "__main__":
    if sys.argv[1:] == ["gltf"]:
        write_gltf_corpus()
        print(f"{len(list(GLTF_CORPUS.iterdir()))} glTF corpus inputs")
        sys.exit(0)
    write_files()
    write_corpus()
    write_dict()
    write_gltf_corpus()
    print(f"{len(list(CORPUS.iterdir()))} corpus inputs, {len(list(FILES.iterdir()))} files")

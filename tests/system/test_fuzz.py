"""Property-based fuzzing of the whole program (hypothesis).

Each example is a scene — a valid one drawn at random, then broken in zero or more ways: wrong
types, unknown and missing fields, unknown references, non-finite and extreme numbers, zero
and huge sizes, degenerate cameras and meshes, texture and OBJ files that are missing, empty,
truncated, a folder, a FIFO or not an image, JSON text that is cut short or not an object —
and the property is what the README promises for every input:

* exit 0 and a complete result (``validate``: ``NAME: ok``; ``render``: a PNG that decodes at
  the scene's size, the ``.npy`` and the stats), or exit 2 with one ``FILE: /pointer: message``
  line per problem, a pointer that names the broken value (or its parent or a child);
* never a panic (exit 101, or exit 3 with "internal error"), never any other exit code, never a
  hang (a timeout), never a partial or temporary output file, and an existing output is left
  untouched by a failing render;
* an input that is certainly invalid (an unknown field, a wrong type, an unknown name, a size
  of 0, eye = target, a missing texture file, …) is refused, not rendered.

Most examples run ``footprint validate`` (parse, check and load everything, no GPU); about a
quarter run ``footprint render`` at a few pixels.

CI runs ``FOOTPRINT_FUZZ_EXAMPLES`` (default 600) derandomized examples: the same cases on every
run. On demand: ``FOOTPRINT_FUZZ_EXAMPLES=5000 FOOTPRINT_FUZZ_SEED=random .venv/bin/python -m
pytest tests/system/test_fuzz.py`` draws new ones; the seed is printed, and ``FOOTPRINT_FUZZ_SEED=N``
replays it. Every failing case is also written to ``test-artifacts/fuzz/CASE/`` (the scene,
its files, and the command that reproduces it), and its folder is named in the failure.
"""

from __future__ import annotations

import base64
import copy
import json
import math
import os
import random
import re
import shutil
import stat
import struct
import subprocess
import tempfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, seed, settings
from hypothesis import strategies as st
from PIL import Image

from py_harness.core.paths import artifacts_dir
from py_harness.core.scenes import delete_pointer, escape_token, get_pointer, set_pointer

EXAMPLES = int(os.environ.get("FOOTPRINT_FUZZ_EXAMPLES", "600"))
# FOOTPRINT_FUZZ_COLLECT=1: keep going after a failure and list every failing case at the end
# (test_fuzz_report fails then); the default stops at the first and shrinks it.
COLLECT = os.environ.get("FOOTPRINT_FUZZ_COLLECT") == "1"
_SEED_ENV = os.environ.get("FOOTPRINT_FUZZ_SEED", "")
FUZZ_SEED = random.randrange(2**32) if _SEED_ENV == "random" else (int(_SEED_ENV) if _SEED_ENV else None)
VALIDATE_TIMEOUT_S = 60
RENDER_TIMEOUT_S = 120
PANIC = re.compile(r"panicked|backtrace|RUST_BACKTRACE|internal error|thread '.*'", re.IGNORECASE)

# --------------------------------------------------------------------------- files a scene names

FILE_KINDS = [
    "png", "jpeg", "missing", "empty", "truncated_png", "truncated_jpeg", "folder", "text", "fifo",
    "huge_header_png", "zero_header_png", "random_bytes",
]
OBJ_KINDS = [
    "obj", "obj_nan", "obj_inf", "obj_nan_uv", "obj_degenerate", "obj_bad_index", "obj_empty", "obj_no_faces",
    "obj_garbage", "obj_huge_coords", "obj_mtllib_fifo", "missing", "folder", "fifo",
]
# Kinds that make any scene naming them invalid.
BAD_FILE_KINDS = {
    "missing", "empty", "truncated_png", "truncated_jpeg", "folder", "text", "fifo", "huge_header_png",
    "zero_header_png", "random_bytes",
    "obj_nan", "obj_inf", "obj_nan_uv", "obj_bad_index", "obj_empty", "obj_no_faces", "obj_garbage",
}


def png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def header_only_png(w: int, h: int) -> bytes:
    """A PNG declaring w×h RGBA8 in its header, with a few bytes of image data."""
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", zlib.compress(b"\0" * 64)) + png_chunk(b"IEND", b"")


def image_bytes(fmt: str, size: int, seed_: int) -> bytes:
    import io

    rng = np.random.default_rng(seed_)
    im = Image.fromarray(rng.integers(0, 256, size=(size, size + 1, 3), dtype=np.uint8))
    buf = io.BytesIO()
    im.save(buf, format=fmt)
    return buf.getvalue()


def make_file(path: Path, kind: str, seed_: int) -> None:
    tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    contents = {
        "png": lambda: image_bytes("PNG", 1 + seed_ % 9, seed_),
        "jpeg": lambda: image_bytes("JPEG", 1 + seed_ % 9, seed_),
        "empty": lambda: b"",
        "truncated_png": lambda: image_bytes("PNG", 8, seed_)[: 20 + seed_ % 40],
        "truncated_jpeg": lambda: image_bytes("JPEG", 8, seed_)[: 30 + seed_ % 60],
        "text": lambda: b"this is not an image\n",
        "huge_header_png": lambda: header_only_png(100_000, 3),
        "zero_header_png": lambda: header_only_png(0, 0),
        "random_bytes": lambda: np.random.default_rng(seed_).integers(0, 256, 300, dtype=np.uint8).tobytes(),
        "obj": lambda: tri.encode(),
        "obj_nan": lambda: tri.replace("v 1 0 0", "v nan 0 0").encode(),
        "obj_inf": lambda: tri.replace("v 0 1 0", "v 0 inf 0").encode(),
        "obj_nan_uv": lambda: tri.replace("vt 1 0", "vt nan 0").encode(),
        "obj_degenerate": lambda: b"v 0 0 0\nv 1 1 1\nv 2 2 2\nv 0 0 0\nf 1 2 3\nf 1 4 1\n",
        "obj_bad_index": lambda: b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99\n",
        "obj_empty": lambda: b"",
        "obj_no_faces": lambda: b"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        "obj_garbage": lambda: b"\x00\xff garbage \x01\nf x y z\n",
        "obj_huge_coords": lambda: b"v -3e38 0 0\nv 3e38 0 0\nv 0 3e38 0\nf 1 2 3\n",
        "obj_mtllib_fifo": lambda: b"mtllib pipe.mtl\n" + tri.encode(),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "missing":
        return
    if kind == "folder":
        path.mkdir(exist_ok=True)
        return
    if kind == "fifo":
        os.mkfifo(path)
        return
    if kind == "obj_mtllib_fifo":
        pipe = path.parent / "pipe.mtl"
        if not pipe.exists():
            os.mkfifo(pipe)
    path.write_bytes(contents[kind]())


# --------------------------------------------------------------------------- the case


@dataclass
class Case:
    scene: dict | None  # the document (None when the text is not a scene object)
    text: bytes  # what is written to the scene file
    files: dict[str, str]  # relative name -> kind
    mode: str  # "validate" or "render"
    must_fail: bool = False  # certainly invalid: exit 2 expected
    related: list[str] = field(default_factory=list)  # an error line must name one of these (or kin)
    what: list[str] = field(default_factory=list)  # the mutations, for the report
    # (pointer, JSON text of the value, or None for "absent"): what makes each certainly
    # invalid break; a later break that overwrites or removes it makes the scene possibly valid.
    anchors: list = field(default_factory=list)
    scene_file: str = "scene.json"  # the name the text is written under (.gltf and .glb: a glTF file)
    doc: dict | None = None  # a glTF file's JSON document, where error pointers must resolve
    size: tuple[int, int] | None = None  # a render's --width/--height (the PNG's expected size)


finite = st.floats(min_value=-4.0, max_value=4.0, allow_nan=False, allow_infinity=False)
unit = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
vec3 = st.lists(finite, min_size=3, max_size=3)
colour3 = st.lists(unit, min_size=3, max_size=3)
colour4 = st.lists(unit, min_size=4, max_size=4)
names = st.sampled_from(["a", "b", "c", "stone", "wood", "x/y", "t~1", "ü", ""])


@st.composite
def cameras(draw):
    target = draw(vec3)
    # Keep a horizontal component so that up = +y is never parallel to the view.
    d = [draw(st.floats(0.5, 4.0)) * draw(st.sampled_from([-1, 1])), draw(finite),
         draw(st.floats(0.5, 4.0)) * draw(st.sampled_from([-1, 1]))]
    c = {"eye": [t + x for t, x in zip(target, d)], "target": target}
    if draw(st.booleans()):
        c["projection"] = "orthographic"
        c["ortho_height"] = draw(st.floats(0.1, 10.0))
    else:
        c["fov_y_deg"] = draw(st.floats(5.0, 170.0))
    if draw(st.booleans()):
        near = draw(st.floats(0.01, 1.0))
        c["near"], c["far"] = near, near + draw(st.floats(1.0, 100.0))
    return c


@st.composite
def textures(draw, files):
    kind = draw(st.sampled_from(["checker", "grid", "uv_gradient", "value_noise", "file", "file"]))
    size = [draw(st.integers(1, 40)), draw(st.integers(1, 40))]
    if kind == "file":
        fmt = draw(st.sampled_from(["png", "jpeg"]))
        name = f"tex/{len(files)}.{'png' if fmt == 'png' else 'jpg'}"
        files[name] = fmt
        t = {"file": name}
        if draw(st.booleans()):
            t["srgb"] = draw(st.booleans())
        return t
    p = {"size": size}
    if kind in ("checker", "grid"):
        p["cell"] = draw(st.integers(1, 16))
    if kind == "grid":
        p["line_width"] = draw(st.integers(0, 4))
    if kind == "value_noise":
        p.update(cell=draw(st.integers(1, 32)), octaves=draw(st.integers(1, 16)), seed=draw(st.integers(0, 2**32 - 1)))
    return {"procedural": {kind: p}}


@st.composite
def samplers(draw):
    s = {}
    for k in ("address_mode_u", "address_mode_v"):
        if draw(st.booleans()):
            s[k] = draw(st.sampled_from(["repeat", "mirror_repeat", "clamp_to_edge", "clamp_to_border"]))
    if draw(st.booleans()):
        s["border_color"] = draw(st.sampled_from(["transparent_black", "opaque_black", "opaque_white"]))
    if draw(st.booleans()):
        s.update(mag_filter="linear", min_filter="linear", mipmap_filter="linear", max_anisotropy=draw(st.integers(1, 16)))
    else:
        for k in ("mag_filter", "min_filter", "mipmap_filter"):
            if draw(st.booleans()):
                s[k] = draw(st.sampled_from(["nearest", "linear"]))
    if draw(st.booleans()):
        lo = draw(st.floats(0.0, 4.0))
        s["lod_min_clamp"], s["lod_max_clamp"] = lo, lo + draw(st.floats(0.0, 32.0))
    if draw(st.booleans()):
        s["lod_bias"] = draw(st.floats(-16.0, 15.99))
    if draw(st.booleans()):
        s["method"] = draw(st.sampled_from(["hardware", "footprint_assembly", "ewa", "summed_area", "ripmap", "reference"]))
        if s["method"] != "hardware" and draw(st.booleans()):
            s["reconstruction"] = draw(st.sampled_from(["bilinear", "catmull_rom", "b_spline", "gaussian"]))
        if s["method"] == "reference":
            s["reference_samples"] = draw(st.integers(1, 4))
    return s


@st.composite
def meshes(draw, files):
    kind = draw(st.sampled_from(["plane", "quad", "cube", "sphere", "cylinder", "torus", "obj"]))
    small = st.integers(3, 12)
    if kind == "plane":
        return {"plane": {"size": [draw(st.floats(0.1, 5)), draw(st.floats(0.1, 5))],
                          "subdivisions": draw(st.integers(1, 8))}}
    if kind == "quad":
        return {"quad": {"corners": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                         "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}}
    if kind == "cube":
        return {"cube": {"size": [draw(st.floats(0.1, 3)) for _ in range(3)]}}
    if kind == "sphere":
        return {"sphere": {"radius": draw(st.floats(0.1, 2)), "segments": draw(small), "rings": draw(st.integers(2, 12))}}
    if kind == "cylinder":
        return {"cylinder": {"radius": draw(st.floats(0.1, 2)), "height": draw(st.floats(0.1, 2)),
                             "segments": draw(small)}}
    if kind == "torus":
        return {"torus": {"major_radius": draw(st.floats(0.3, 2)), "minor_radius": draw(st.floats(0.05, 0.3)),
                          "segments": draw(small), "rings": draw(small)}}
    name = f"mesh/{len(files)}.obj"
    files[name] = draw(st.sampled_from(["obj", "obj", "obj_degenerate", "obj_huge_coords"]))
    return {"obj": {"file": name}}


@st.composite
def lights(draw):
    kind = draw(st.sampled_from(["directional", "point", "spot"]))
    light = {"type": kind}
    if kind in ("point", "spot"):
        light["position"] = draw(vec3)
        if draw(st.booleans()):
            light["attenuation"] = [draw(st.floats(0.1, 2)), draw(st.floats(0, 1)), draw(st.floats(0, 1))]
    if kind in ("directional", "spot"):
        light["direction"] = [draw(st.floats(-1, 1)), draw(st.floats(-1, -0.1)), draw(st.floats(-1, 1))]
    if kind == "spot":
        light["cutoff_deg"] = draw(st.floats(1, 90))
        light["exponent"] = draw(st.floats(0, 64))
    if draw(st.booleans()):
        light["color"] = draw(colour3)
    if draw(st.booleans()):
        light["intensity"] = draw(st.floats(0, 4))
    return light


@st.composite
def valid_scenes(draw):
    files: dict[str, str] = {}
    scene: dict = {
        "output": {"width": draw(st.integers(1, 12)), "height": draw(st.integers(1, 12))},
        "camera": draw(cameras()),
    }
    if draw(st.booleans()):
        scene["output"]["background"] = draw(colour4)
    tex = {draw(names): draw(textures(files)) for _ in range(draw(st.integers(0, 3)))}
    smp = {draw(names): draw(samplers()) for _ in range(draw(st.integers(0, 2)))}
    if tex:
        scene["textures"] = tex
    if smp:
        scene["samplers"] = smp
    mats = {}
    for _ in range(draw(st.integers(1, 3))):
        m = {"shading": draw(st.sampled_from(["unlit", "flat", "gouraud", "phong"]))}
        if draw(st.booleans()):
            m["base_color"] = draw(colour4)
        if draw(st.booleans()):
            m.update(specular=draw(colour3), shininess=draw(st.floats(0, 128)))
        if tex and smp and draw(st.booleans()):
            tu = {"texture": draw(st.sampled_from(sorted(tex))), "sampler": draw(st.sampled_from(sorted(smp)))}
            if draw(st.booleans()):
                tu["transform"] = {"offset": [draw(finite), draw(finite)], "rotation": draw(finite),
                                   "scale": [draw(st.floats(0.1, 4)), draw(st.floats(0.1, 4))]}
            m["base_color_texture"] = tu
        mats[draw(names)] = m
    scene["materials"] = mats
    if draw(st.booleans()):
        scene["ambient_light"] = draw(colour3)
    ls = [draw(lights()) for _ in range(draw(st.integers(0, 3)))]
    if ls:
        scene["lights"] = ls
    objs = []
    for _ in range(draw(st.integers(0, 4))):
        o = {"mesh": draw(meshes(files)), "material": draw(st.sampled_from(sorted(mats)))}
        t = draw(st.sampled_from(["none", "trs", "quat", "matrix"]))
        if t == "trs":
            o["transform"] = {"translation": draw(vec3), "rotation_euler_deg": [draw(st.floats(-360, 360)) for _ in range(3)],
                              "scale": draw(st.one_of(st.floats(0.1, 3), st.lists(st.floats(0.1, 3), min_size=3, max_size=3)))}
        elif t == "quat":
            o["transform"] = {"rotation_quat": [0.0, draw(st.floats(-1, 1)), 0.0, 1.0]}
        elif t == "matrix":
            s = draw(st.floats(0.2, 2))
            o["transform"] = {"matrix": [[s, 0, 0, draw(finite)], [0, s, 0, 0], [0, 0, s, 0], [0, 0, 0, 1]]}
        objs.append(o)
    if objs:
        scene["objects"] = objs
    return scene, files


# --------------------------------------------------------------------------- breaking it


def pointers(doc, at=""):
    """Every pointer in ``doc`` (the root excluded), with its value."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            p = f"{at}/{escape_token(k)}"
            yield p, v
            yield from pointers(v, p)
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            p = f"{at}/{i}"
            yield p, v
            yield from pointers(v, p)


def parent(p: str) -> str:
    return p.rsplit("/", 1)[0]


def section(p: str) -> str:
    """The object a value belongs to: /camera, /output, /objects/3, /textures/NAME, …"""
    t = p.split("/")
    return "/".join(t[:3] if len(t) > 2 and t[1] in ("objects", "lights", "textures", "samplers", "materials") else t[:2])


REQUIRED = [re.compile(r) for r in (
    r"^/camera$", r"^/camera/(eye|target)$", r"^/lights/\d+/type$", r"^/objects/\d+/(mesh|material)$",
    r"^/materials/[^/]*/base_color_texture/(texture|sampler)$", r"^/objects/\d+/mesh/quad/(corners|uvs)$",
    r"^/objects/\d+/mesh/obj/file$", r"^/objects/\d+/mesh/[a-z]+$",
)]


def other_type(v, draw):
    """A JSON value of a type that serde will not accept where ``v`` stands (null aside)."""
    if isinstance(v, bool):
        return draw(st.sampled_from(["yes", 1.5, [True], {"b": True}]))
    if isinstance(v, (int, float)):
        return draw(st.sampled_from(["1", True, [v], {"v": v}]))
    if isinstance(v, str):
        return draw(st.sampled_from([7, False, [v], {"s": v}]))
    if isinstance(v, list):
        return draw(st.sampled_from(["list", 3, {"0": 1}]))
    return draw(st.sampled_from(["object", 5, [1, 2], True]))


def slot(doc: dict, key: str, default):
    """``doc[key]``, first set to ``default`` when it is absent or of another type (an earlier
    break may have replaced it)."""
    if not isinstance(doc.get(key), type(default)):
        doc[key] = default
    return doc[key]


def first_material(scene) -> str:
    mats = slot(scene, "materials", {})
    if not mats:
        mats["m"] = {}
    return sorted(mats)[0]


def file_texture_name(scene, files, draw):
    """The name of a file texture of the scene, added if it has none."""
    ts = slot(scene, "textures", {})
    for n, t in ts.items():
        if isinstance(t, dict) and "file" in t:
            return n
    n = draw(st.sampled_from(["photo", "img"]))
    ts[n] = {"file": f"tex/{n}.png"}
    files[f"tex/{n}.png"] = "png"
    return n


def mutate(draw, rnd: random.Random, scene: dict, files: dict, case: Case) -> None:
    """Break the scene one way (in place), recording what must happen."""
    # The kinds of break (and below, the variants of each) are chosen uniformly through the
    # case's Random: hypothesis's own choices favour the first options heavily.
    kind = rnd.choice([
        "wrong_type", "wrong_type", "unknown_field", "missing_field", "missing_field", "unknown_reference",
        "unknown_enum", "non_finite", "out_of_f32", "extreme", "extreme", "size", "size", "camera", "mesh",
        "texture_file", "texture_file", "obj_file", "lights", "budget", "null",
    ])
    all_ptrs = list(pointers(scene))
    leaves = [(p, v) for p, v in all_ptrs if isinstance(v, (int, float)) and not isinstance(v, bool)]
    dicts = [""] + [p for p, v in all_ptrs if isinstance(v, dict)]

    KINDS[kind] = KINDS.get(kind, 0) + 1

    def fail(what, *related, absent=None, anchor=None):
        """Record a certainly invalid break. Its anchor is the object it sits in (/camera,
        /objects/3, …): a later break there may make the scene valid again."""
        case.must_fail = True
        case.related += list(related) + ([section(related[0])] if related[0] else [])
        case.what.append(what)
        if absent is not None:
            case.anchors.append((absent, None))
        else:
            at = section(related[0]) if anchor is None else anchor
            case.anchors.append((at, json.dumps(get_pointer(scene, at, None))))

    if kind == "wrong_type":
        p, v = rnd.choice(all_ptrs)
        set_pointer(scene, p, other_type(v, draw))
        fail(f"wrong type at {p}", p)
    elif kind == "null":
        p, v = rnd.choice(all_ptrs)
        set_pointer(scene, p, None)  # fine for optional fields, an error elsewhere
        case.what.append(f"null at {p}")
        case.related += [p, section(p)]
    elif kind == "unknown_field":
        d = rnd.choice(dicts)
        key = draw(st.sampled_from(["zzz_unknown", "Width", "colour", "ѕize"]))
        set_pointer(scene, f"{d}/{key}", 1)
        fail(f"unknown field {d}/{key}", f"{d}/{key}", *([d] if d else []))
    elif kind == "missing_field":
        p, _ = rnd.choice(all_ptrs)
        delete_pointer(scene, p)
        if any(r.match(p) for r in REQUIRED):
            fail(f"required field {p} removed", parent(p) or "", absent=p)
        else:
            case.what.append(f"removed {p}")
            case.related += [p, parent(p)]
            if re.match(r"^/(textures|samplers|materials)/[^/]*$", p):
                case.related += ["/materials", "/objects"]  # where the removed name was used
    elif kind == "unknown_reference":
        refs = [f"/objects/{i}/material" for i, o in enumerate(slot(scene, "objects", [])) if isinstance(o, dict)]
        for n, m in slot(scene, "materials", {}).items():
            if isinstance(m, dict) and isinstance(m.get("base_color_texture"), dict):
                refs += [f"/materials/{escape_token(n)}/base_color_texture/{k}" for k in ("texture", "sampler")]
        if not refs:
            slot(scene, "objects", []).append({"mesh": {"cube": {}}, "material": "nosuch"})
            fail("object with an unknown material", f"/objects/{len(scene['objects']) - 1}/material")
        else:
            p = rnd.choice(refs)
            set_pointer(scene, p, "nosuch_" + draw(st.sampled_from(["x", "stone", ""])))
            fail(f"unknown reference at {p}", p)
    elif kind == "unknown_enum":
        opts = [("/camera/projection", "fisheye"), ("/lights/0/type", "area")]
        opts += [(f"/materials/{escape_token(n)}/shading", "glossy") for n, m in slot(scene, "materials", {}).items() if isinstance(m, dict)]
        opts += [(f"/samplers/{escape_token(n)}/address_mode_u", "wrap") for n, m in slot(scene, "samplers", {}).items() if isinstance(m, dict)]
        opts += [(f"/samplers/{escape_token(n)}/mag_filter", "cubic") for n, m in slot(scene, "samplers", {}).items() if isinstance(m, dict)]
        opts += [(f"/samplers/{escape_token(n)}/method", "bicubic") for n, m in slot(scene, "samplers", {}).items() if isinstance(m, dict)]
        p, v = rnd.choice(opts)
        if p.startswith("/camera"):
            slot(scene, "camera", {"eye": [0, 1, 2], "target": [0, 0, 0]})
        if p.startswith("/lights") and not (slot(scene, "lights", []) and isinstance(scene["lights"][0], dict)):
            scene["lights"] = [{"type": "directional", "direction": [0, -1, 0]}]
        set_pointer(scene, p, v)
        fail(f"unknown name {v!r} at {p}", p, parent(p))
    elif kind in ("non_finite", "out_of_f32", "extreme"):
        if not leaves:
            return
        p, _ = rnd.choice(leaves)
        if kind == "non_finite":
            v = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
            set_pointer(scene, p, v)
            fail(f"{v} at {p}", p)
        elif kind == "out_of_f32":
            v = draw(st.sampled_from([1e39, -1e39, 1e300]))
            set_pointer(scene, p, v)
            fail(f"{v} at {p}", p)
        else:
            v = draw(st.sampled_from([3e38, -3e38, 1e-38, -1e-45, 0, -0.0, 2**31, 2**32, 2**64, -1, 1e20]))
            set_pointer(scene, p, v)
            case.what.append(f"{v} at {p}")
            # A rule between fields reports at a sibling (eye and target: /camera/target).
            case.related += [p, section(p)]
    elif kind == "size":
        choice = rnd.choice(["output0", "output_huge", "output_max", "output_one", "tex0", "tex_huge", "tess0", "tess_huge", "tess_max"])
        out = slot(scene, "output", {})
        if choice == "output0":
            k = draw(st.sampled_from(["width", "height"]))
            out[k] = 0
            fail(f"/output/{k} = 0", f"/output/{k}")
        elif choice == "output_huge":
            k = draw(st.sampled_from(["width", "height"]))
            out[k] = draw(st.sampled_from([16385, 100000, 2**32 - 1]))
            fail(f"/output/{k} huge", f"/output/{k}")
        elif choice == "output_max":
            out["width"] = out["height"] = 16384  # 5 GiB of targets: over the GPU memory budget
            # (or, with a reference sampler, its sample work per frame)
            fail("16384×16384 output", "/output", "/samplers")
        elif choice == "output_one":
            out["width"] = out["height"] = 1
            case.what.append("1×1 output")
            case.related.append("/output")
        elif choice in ("tex0", "tex_huge"):
            ts = slot(scene, "textures", {})
            n = draw(st.sampled_from(sorted(ts) or ["new"]))
            pr = ts.get(n, {}).get("procedural") if isinstance(ts.get(n), dict) else None
            if not (isinstance(pr, dict) and len(pr) == 1 and isinstance(next(iter(pr.values())), dict)):
                ts[n] = {"procedural": {"checker": {}}}
            (kind_, p_), = ts[n]["procedural"].items()
            i = draw(st.integers(0, 1))
            sz = slot(p_, "size", [8, 8])
            if len(sz) != 2:
                sz[:] = [8, 8]
            sz[i] = 0 if choice == "tex0" else draw(st.sampled_from([16385, 2**31]))
            fail(f"texture {n} size {sz}", f"/textures/{escape_token(n)}/procedural/{kind_}/size/{i}")
        else:
            objs = slot(scene, "objects", [])
            mat = first_material(scene)
            field_ = draw(st.sampled_from(["segments", "rings"]))
            if choice == "tess_max":
                # Eight 2048×2048 spheres: 2.2 GiB of vertex and index buffers, over the budget;
                # refused before a single one is built.
                for k in range(8):  # eight different spheres: eight draws, not one instanced
                    objs.append({"mesh": {"sphere": {"segments": 2048 - k, "rings": 2048}}, "material": mat})
                fail("eight 2048² spheres", "/objects")
            else:
                objs.append({"mesh": {"sphere": {field_: 0 if choice == "tess0" else 2049}}, "material": mat})
                fail(f"sphere {field_} out of range", f"/objects/{len(objs) - 1}/mesh/sphere/{field_}")
    elif kind == "camera":
        c = slot(scene, "camera", {"eye": [0, 1, 2], "target": [0, 0, 0]})
        t = c.get("target")
        if not (isinstance(t, list) and len(t) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in t)):
            c["target"] = [0, 0, 0]
        choice = rnd.choice(["eye_is_target", "up_parallel", "up_zero", "fov0", "fov180", "near_far", "near_neg", "ortho0", "far_apart"])
        if choice == "eye_is_target":
            c["eye"] = list(c["target"])
            fail("eye = target", "/camera/target", "/camera/eye")
        elif choice == "up_parallel":
            c["eye"] = [c["target"][0], c["target"][1] + draw(st.sampled_from([2.0, -3.0])), c["target"][2]]
            c["up"] = [0.0, draw(st.sampled_from([1.0, -5.0])), 0.0]
            fail("up parallel to the view", "/camera/up")
        elif choice == "up_zero":
            c["up"] = [0, 0, 0]
            fail("up = 0", "/camera/up")
        elif choice in ("fov0", "fov180"):
            c.pop("projection", None)
            c["fov_y_deg"] = 0 if choice == "fov0" else 180
            fail("fov out of range", "/camera/fov_y_deg")
        elif choice == "near_far":
            c["near"] = c["far"] = 1.0
            fail("near = far", "/camera/far", "/camera/near")
        elif choice == "near_neg":
            c.pop("projection", None)
            c["near"] = -0.5
            fail("negative near", "/camera/near")
        elif choice == "ortho0":
            c["projection"], c["ortho_height"] = "orthographic", 0
            fail("ortho_height 0", "/camera/ortho_height")
        else:
            c["eye"], c["target"] = [3e38, 0, 0], [-3e38, 0, 0]
            fail("eye and target 6e38 apart", "/camera/target", "/camera/eye")
    elif kind == "mesh":
        objs = slot(scene, "objects", [])
        mat = first_material(scene)
        choice = rnd.choice(["quad_point", "quad_line", "scale0", "matrix0", "quat0", "both_rotations", "size_neg", "radius0"])
        i = len(objs)
        at = f"/objects/{i}"
        if choice == "quad_point":
            objs.append({"mesh": {"quad": {"corners": [[1, 1, 1]] * 4, "uvs": [[0, 0]] * 4}}, "material": mat})
            fail("zero-area quad", f"{at}/mesh/quad/corners")
        elif choice == "quad_line":
            objs.append({"mesh": {"quad": {"corners": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], "uvs": [[0, 0]] * 4}}, "material": mat})
            fail("collinear quad", f"{at}/mesh/quad/corners")
        elif choice == "scale0":
            objs.append({"mesh": {"cube": {}}, "material": mat, "transform": {"scale": [1, 0, 1]}})
            fail("zero scale", f"{at}/transform/scale")
        elif choice == "matrix0":
            objs.append({"mesh": {"cube": {}}, "material": mat, "transform": {"matrix": [[0] * 4] * 4}})
            fail("zero matrix", f"{at}/transform/matrix")
        elif choice == "quat0":
            objs.append({"mesh": {"cube": {}}, "material": mat, "transform": {"rotation_quat": [0, 0, 0, 0]}})
            fail("zero quaternion", f"{at}/transform/rotation_quat")
        elif choice == "both_rotations":
            objs.append({"mesh": {"cube": {}}, "material": mat, "transform": {"rotation_quat": [0, 0, 0, 1], "rotation_euler_deg": [0, 0, 0]}})
            fail("two rotations", f"{at}/transform/rotation_quat")
        elif choice == "size_neg":
            objs.append({"mesh": {"cube": {"size": [1, -1, 1]}}, "material": mat})
            fail("negative size", f"{at}/mesh/cube/size/1")
        else:
            objs.append({"mesh": {"sphere": {"radius": 0}}, "material": mat})
            fail("zero radius", f"{at}/mesh/sphere/radius")
    elif kind == "texture_file":
        n = file_texture_name(scene, files, draw)
        k = rnd.choice([k for k in FILE_KINDS if k not in ("png", "jpeg")])
        name = f"tex/broken_{len(files)}.png"
        scene["textures"][n] = {"file": name}
        files[name] = k
        fail(f"texture file {k}", f"/textures/{escape_token(n)}/file")
    elif kind == "obj_file":
        objs = slot(scene, "objects", [])
        mat = first_material(scene)
        k = rnd.choice(OBJ_KINDS)
        name = f"mesh/broken_{len(files)}.obj"
        files[name] = k
        objs.append({"mesh": {"obj": {"file": name}}, "material": mat})
        if k in BAD_FILE_KINDS:
            fail(f"OBJ file {k}", f"/objects/{len(objs) - 1}/mesh/obj/file")
        else:
            case.what.append(f"OBJ file {k}")
            case.related.append(f"/objects/{len(objs) - 1}/mesh/obj/file")
    elif kind == "lights":
        scene["lights"] = [{"type": "directional", "direction": [0, -1, 0]}] * 9
        fail("nine lights", "/lights")
    elif kind == "budget":
        # Two 16384² textures with mips, both used: 2.7 GiB, over the budget. Refused before
        # they are generated (which would take 2 GiB and many seconds).
        scene["textures"] = {"big1": {"procedural": {"checker": {"size": [16384, 16384]}}},
                             "big2": {"procedural": {"uv_gradient": {"size": [16384, 16384]}}}}
        scene["samplers"] = {"tri": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"}}
        scene["materials"] = {"m1": {"base_color_texture": {"texture": "big1", "sampler": "tri"}},
                              "m2": {"base_color_texture": {"texture": "big2", "sampler": "tri"}}}
        scene["objects"] = [{"mesh": {"cube": {}}, "material": "m1"}, {"mesh": {"cube": {}}, "material": "m2"}]
        fail("two 16384² textures", "/textures/big1", "/textures/big2", anchor="")


TEXT_BREAKS = ["truncate", "insert", "not_object", "empty", "not_utf8", "deep", "nan_token"]


@st.composite
def cases(draw):
    scene, files = draw(valid_scenes())
    scene = copy.deepcopy(scene)
    case = Case(scene, b"", files, "validate")
    # The structure of the case (how it breaks, where) comes from a Random seeded by one draw:
    # uniform over the choices, and reproducible from the example.
    # (hypothesis draws small integers often, so the scene itself is part of the seed.)
    rnd = random.Random(f"{draw(st.integers(0, 2**32 - 1))}:{json.dumps(scene, sort_keys=True)}:{sorted(files.items())}")
    how = rnd.choice(["valid", "valid", "broken", "broken", "broken", "broken2", "text"])
    if how in ("broken", "broken2"):
        for _ in range(1 if how == "broken" else 2):
            mutate(draw, rnd, scene, files, case)
    if how == "broken2":
        case.must_fail = any(anchor_holds(scene, a) for a in case.anchors)
    case.text = json.dumps(scene).encode()  # allow_nan: NaN/Infinity become (invalid) tokens
    if how == "text":
        t = rnd.choice(TEXT_BREAKS)
        case.must_fail, case.related, case.what = True, [""], [f"text: {t}"]
        KINDS["text_" + t] = KINDS.get("text_" + t, 0) + 1
        if t == "truncate":
            case.text = case.text[: draw(st.integers(0, len(case.text) - 1))]
        elif t == "insert":
            i = draw(st.integers(0, len(case.text)))
            case.text = case.text[:i] + draw(st.sampled_from([b"{", b"]", b",", b":", b"\"", b"x"])) + case.text[i:]
            case.must_fail, case.related = False, []  # may still be valid JSON in rare spots
        elif t == "not_object":
            case.text = draw(st.sampled_from([b"[]", b"\"scene\"", b"1", b"null", b"true"]))
        elif t == "empty":
            case.text = draw(st.sampled_from([b"", b"   \n"]))
        elif t == "not_utf8":
            case.text = b"\xff\xfe" + case.text
        elif t == "deep":
            n = draw(st.sampled_from([200, 5000, 100000]))
            case.text = b'{"camera": ' + b"[" * n + b"]" * n + b"}"
        else:
            case.text = case.text.replace(b"{", b'{"ambient_light": [NaN, 0, 0], ', 1)
            case.related = ["/ambient_light"]
        case.scene = None
    case.mode = rnd.choice(["validate", "validate", "validate", "render"])
    if case.mode == "render" and not cheap_to_render(scene):
        case.mode = "validate"
    return case


def anchor_holds(scene, anchor) -> bool:
    p, value = anchor
    if value is None:
        return not resolves(scene, p) and resolves(scene, parent(p))
    return resolves(scene, p) and json.dumps(get_pointer(scene, p)) == value


def cheap_to_render(scene: dict) -> bool:
    """Renders of a few pixels only: big outputs, textures and meshes are left to validate."""
    try:
        out = scene.get("output", {})
        if not isinstance(out, dict) or int(out.get("width", 256)) * int(out.get("height", 256)) > 64 * 64:
            return False
    except (TypeError, ValueError, OverflowError):
        return False
    for p, v in pointers(scene):
        if re.search(r"/(size/\d|segments|rings|subdivisions)$", p) and isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) > 256:
            return False
    return True


# --------------------------------------------------------------------------- running and judging


def resolves(doc, pointer: str) -> bool:
    try:
        get_pointer(doc, pointer)
        return True
    except (KeyError, IndexError, TypeError, ValueError):
        return False


def kin(a: str, b: str) -> bool:
    """Whether pointers a and b are the same, or one contains the other (the root excepted)."""
    if a == b:
        return True
    for x, y in ((a, b), (b, a)):
        if x and y.startswith(x + "/"):
            return True
    return False


def run_case(binary: Path, case: Case, work: Path) -> list[str]:
    """Run the case in ``work``; return what is wrong (empty: the property holds)."""
    for name, kind in sorted(case.files.items()):
        make_file(work / name, kind, zlib.crc32(name.encode()))
    scene_path = work / case.scene_file
    scene_path.write_bytes(case.text)
    outdir = work / "out"
    outdir.mkdir()
    png, npy, stats = outdir / "o.png", outdir / "o.npy", outdir / "o.json"
    old = b"an existing output that a failed render must not touch"
    png.write_bytes(old)
    if case.mode == "render":
        args = ["render", str(scene_path), "-o", str(png), "--linear", str(npy), "--stats", str(stats)]
        if case.size:
            args += ["--width", str(case.size[0]), "--height", str(case.size[1])]
        timeout = RENDER_TIMEOUT_S
    else:
        args = ["validate", str(scene_path)]
        timeout = VALIDATE_TIMEOUT_S
    cmd = [str(binary), *args]
    try:
        cp = subprocess.run(cmd, capture_output=True, timeout=timeout, cwd=str(work))
    except subprocess.TimeoutExpired:
        return [f"hang: no exit within {timeout} s"]
    err = cp.stderr.decode("utf-8", "replace")
    problems = []
    if PANIC.search(err):
        problems.append("panic or internal error text on stderr")
    if cp.returncode not in (0, 2):
        problems.append(f"exit {cp.returncode} (only 0 and 2 are allowed for any scene)")
    left = sorted(p.name for p in outdir.iterdir())
    temps = [n for n in left if ".tmp" in n]
    if temps:
        problems.append(f"temporary files left: {temps}")
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("footprint: rendering")]
    if cp.returncode == 0:
        if case.must_fail:
            problems.append("accepted a scene that is certainly invalid")
        if case.mode == "validate":
            if not any(line.endswith(": ok") for line in lines):
                problems.append("validate exited 0 without saying ok")
        elif case.scene is not None or case.size:
            w, h = case.size or (case.scene.get("output", {}).get("width", 256), case.scene.get("output", {}).get("height", 256))
            try:
                with Image.open(png) as im:
                    im.load()
                    if im.size != (w, h) or im.mode != "RGBA":
                        problems.append(f"PNG is {im.size} {im.mode}, expected ({w}, {h}) RGBA")
                a = np.load(npy)
                if a.shape != (h, w, 4) or a.dtype != np.float32:
                    problems.append(f".npy is {a.shape} {a.dtype}")
                json.loads(stats.read_text())
            except Exception as e:  # noqa: BLE001 - any failure to read an output is the finding
                problems.append(f"an output is incomplete: {e!r}")
    elif cp.returncode == 2:
        if png.read_bytes() != old:
            problems.append("a failed render changed the existing output")
        if set(left) != {"o.png"}:
            problems.append(f"a failed render left files: {left}")
        if not lines:
            problems.append("exit 2 with no message")
        found = []
        for line in lines:
            prefix = f"{scene_path}: "
            if not line.startswith(prefix):
                problems.append(f"error line does not start with the file name: {line!r}")
                continue
            rest = line[len(prefix):]
            m = re.match(r"(/[^:]*): ", rest)
            ptr = m.group(1) if m else ""
            found.append(ptr)
            doc = case.scene if case.scene is not None else case.doc
            if ptr and doc is not None and not (resolves(doc, ptr) or resolves(doc, parent(ptr))):
                problems.append(f"the pointer {ptr} is not in the scene (nor is its parent)")
        if case.must_fail and case.related and "" not in case.related:
            if not any(kin(f, r) for f in found for r in case.related):
                problems.append(f"no error line names {case.related}; pointers given: {found}")
    return problems


def copy_file_or_fifo(src, dst):
    if stat.S_ISFIFO(os.lstat(src).st_mode):
        os.mkfifo(dst)
    else:
        shutil.copy2(src, dst)


@pytest.fixture(scope="module")
def binary(renderer):
    return renderer.binary


def fuzz_settings(examples):
    return lambda f: _fuzz_settings(f, examples)


def _fuzz_settings(f, examples):
    s = settings(
        max_examples=examples,
        derandomize=FUZZ_SEED is None,
        deadline=None,
        database=None,
        print_blob=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
                               HealthCheck.function_scoped_fixture],
    )(f)
    return seed(FUZZ_SEED)(s) if FUZZ_SEED is not None else s


FINDINGS: list = []
KINDS: dict = {}  # mutation kind -> how often it was drawn (generation, shrinking included)
STATS = {"cases": 0, "render": 0, "ok": 0, "refused": 0}  # ok/refused: by what the case expects


@fuzz_settings(EXAMPLES)
@given(case=cases())
def test_fuzz_scene(binary, case):
    """Any scene: exit 0 with complete outputs, or exit 2 naming the JSON pointer; nothing else."""
    note(f"case: {case.mode}; {'; '.join(case.what) or 'valid scene'}; files {case.files}")
    with tempfile.TemporaryDirectory(prefix="footprint-fuzz-") as d:
        work = Path(d)
        problems = run_case(binary, case, work)
        STATS["cases"] += 1
        STATS["render"] += case.mode == "render"
        STATS["ok" if not case.must_fail else "refused"] += 1
        if problems:
            keep = artifacts_dir() / "fuzz" / f"case-{zlib.crc32(case.text):08x}"
            shutil.rmtree(keep, ignore_errors=True)
            shutil.copytree(work, keep, symlinks=True, ignore=lambda *_: ["out"], copy_function=copy_file_or_fifo)
            args = "render scene.json -o out/o.png --linear out/o.npy --stats out/o.json" if case.mode == "render" else "validate scene.json"
            (keep / "REPRODUCE").write_text(f"cd {keep} && mkdir -p out && {binary} {args}\n")
            seed_msg = f"FOOTPRINT_FUZZ_SEED={FUZZ_SEED}" if FUZZ_SEED is not None else "derandomized (rerun the test)"
            if COLLECT:
                FINDINGS.append((problems, f"{case.mode}: {'; '.join(case.what) or 'valid scene'}", keep))
                return
            raise AssertionError(
                f"{'; '.join(problems)}\n  case: {case.mode}: {'; '.join(case.what) or 'valid scene'}\n"
                f"  kept in {keep} (see REPRODUCE); seed: {seed_msg}"
            )


# --------------------------------------------------------------------------- glTF and GLB files

GLTF_EXAMPLES = int(os.environ.get("FOOTPRINT_FUZZ_GLTF_EXAMPLES", "50"))
FILTERS = [9728, 9729, 9984, 9985, 9986, 9987]
WRAPS = [33071, 33648, 10497]


def glb_bytes(doc: dict, blob: bytes) -> bytes:
    """The GLB container (glTF 2.0 §4.4): header, JSON chunk (space-padded), BIN chunk."""
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    blob += b"\0" * (-len(blob) % 4)
    chunks = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(blob), 0x004E4942) + blob
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


@st.composite
def gltf_documents(draw):
    """A valid glTF document drawn with pygltflib (py_harness.core.gltf_files.Builder): a quad
    with or without normals and a second UV set; an unlit or lit material with a base
    colour texture (a drawn sampler, or none), an occlusion map on either UV set, a
    metallic-roughness map (on either UV set, its own image or the occlusion's), emission,
    either side; a node hierarchy with TRS; an orthographic, a perspective or no camera; a
    light or none. Returns (document, binary buffer)."""
    import pygltflib as g

    from py_harness.core import gltf_files as G

    b = G.Builder()
    tex = lambda n, seed_: b.image(G.palette_texture(n, n, seed=seed_))  # noqa: E731
    smp = None
    if draw(st.booleans()):
        smp = b.sampler(**{k: draw(st.sampled_from(v)) for k, v in
                           (("magFilter", FILTERS[:2]), ("minFilter", FILTERS), ("wrapS", WRAPS), ("wrapT", WRAPS))})
    fields = {"doubleSided": draw(st.booleans())}
    lit = draw(st.booleans())
    if draw(st.booleans()):
        fields["occlusionTexture"] = g.OcclusionTextureInfo(index=b.texture(tex(draw(st.integers(1, 4)), 2), smp),
                                                            texCoord=draw(st.integers(0, 1)), strength=draw(unit))
    if draw(st.booleans()):
        fields["emissiveTexture"] = g.TextureInfo(index=b.texture(tex(2, 3), smp), texCoord=draw(st.integers(0, 1)))
    if draw(st.booleans()):
        fields["emissiveFactor"] = draw(colour3)
    base = b.texture(tex(draw(st.integers(1, 5)), 1), smp) if draw(st.booleans()) else None
    mat = b.material(base, tex_coord=draw(st.integers(0, 1)), unlit=not lit, metallic=draw(unit), roughness=draw(unit), **fields)
    if draw(st.booleans()):
        # a metallic-roughness map of its own, or the occlusion map's image (packed)
        packed = "occlusionTexture" in fields and draw(st.booleans())
        index = fields["occlusionTexture"].index if packed else b.texture(tex(draw(st.integers(1, 4)), 4), smp)
        b.gltf.materials[mat].pbrMetallicRoughness.metallicRoughnessTexture = g.TextureInfo(index=index, texCoord=draw(st.integers(0, 1)))
    mesh = b.mesh(G.QUAD_CORNERS, uv0=G.quad_uvs((draw(finite), draw(finite))),
                  uv1=G.SECOND_UVS if draw(st.booleans()) else None,
                  normals=G.QUAD_NORMALS if draw(st.booleans()) else None,
                  indices=G.QUAD_INDICES, material=mat)
    child = b.node(mesh=mesh, translation=draw(vec3), scale=[draw(st.sampled_from([-1.0, 0.5, 1.0, 2.0])), 1.0, 1.0])
    roots = [b.node(children=[child], rotation=[0.0, float(np.sin(0.3)), 0.0, float(np.cos(0.3))])]
    camera = draw(st.sampled_from(["orthographic", "perspective", None]))
    if camera == "orthographic":
        roots.append(b.node(camera=b.camera_orthographic(1.5, 1.5), translation=[0.0, 0.0, 4.0]))
    elif camera == "perspective":
        roots.append(b.node(camera=b.camera_perspective(0.9, aspect=draw(st.sampled_from([None, 1.0, 2.0]))), translation=[0.0, 0.0, 4.0]))
    if lit and draw(st.booleans()):
        b.extension("KHR_lights_punctual")
        kind = draw(st.sampled_from(["directional", "point", "spot"]))
        light = {"type": kind, "intensity": draw(unit) * 10}
        if kind == "spot":
            light["spot"] = {"outerConeAngle": 0.6}
        b.gltf.extensions = {"KHR_lights_punctual": {"lights": [light]}}
        roots.append(b.node(translation=[0.0, 0.0, 3.0], extensions={"KHR_lights_punctual": {"light": 0}}))
    b.scene(roots)
    with tempfile.TemporaryDirectory() as d:
        doc = json.loads(b.save(Path(d) / "x.gltf").read_text())
    return doc, bytes(b.blob)


# Breaks of a glTF document: (name, pointer or None, value, certainly invalid). An index past
# its array, a cycle in the node graph, an unknown required extension are errors; a deleted or
# retyped value may be valid (an optional field).
GLTF_INDEX_FIELDS = ["/meshes/0/primitives/0/attributes/POSITION", "/meshes/0/primitives/0/material", "/nodes/0/children/0",
                     "/nodes/1/mesh", "/accessors/0/bufferView", "/bufferViews/0/buffer", "/scene", "/textures/0/source",
                     "/materials/0/occlusionTexture/index", "/materials/0/emissiveTexture/index",
                     "/materials/0/pbrMetallicRoughness/metallicRoughnessTexture/index"]


@st.composite
def gltf_cases(draw):
    doc, blob = draw(gltf_documents())
    glb = draw(st.booleans())
    what, related, must_fail = [], [], False
    # Where the first position lies in the buffer, read before any break (an embedded image's
    # view may come before it)
    accessor = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    first_position = doc["bufferViews"][accessor["bufferView"]].get("byteOffset", 0) + accessor.get("byteOffset", 0)
    rnd = random.Random(draw(st.integers(0, 2**32 - 1)))
    for _ in range(draw(st.integers(0, 2))):
        kind = draw(st.sampled_from(["index", "delete", "retype", "cycle", "required", "nan_positions", "buffer_short"]))
        KINDS[f"gltf_{kind}"] = KINDS.get(f"gltf_{kind}", 0) + 1
        if kind == "index":
            p = draw(st.sampled_from([q for q in GLTF_INDEX_FIELDS if resolves(doc, q)]))
            set_pointer(doc, p, draw(st.sampled_from([99, 4096, -1])))
            must_fail, related = True, related + [p]
        elif kind in ("delete", "retype"):
            p = rnd.choice([q for q, _ in pointers(doc) if q])
            if kind == "delete":
                delete_pointer(doc, p)
            else:
                set_pointer(doc, p, other_type(get_pointer(doc, p), draw))
            must_fail, related = False, []  # a later optional break may mask an earlier certain one
        elif kind == "cycle":
            doc["nodes"][0]["children"] = [1]  # node 1 is node 0's parent
            must_fail, related = True, related + ["/nodes/0/children/0", "/nodes/1/children/0"]
        elif kind == "required":
            doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
            must_fail, related = True, related + ["/extensionsRequired/0"]
        elif kind == "nan_positions":
            blob = blob[:first_position] + struct.pack("<f", float("nan")) + blob[first_position + 4:]
            must_fail, related = True, related + [""]
        elif kind == "buffer_short":
            blob = blob[: len(blob) // 2]
            must_fail, related = True, related + [""]
        what.append(f"glTF {kind}")
        if kind in ("delete", "retype"):
            break
    if glb:
        buffers = doc.get("buffers")
        if isinstance(buffers, list) and buffers and isinstance(buffers[0], dict):
            buffers[0].pop("uri", None)  # the BIN chunk
        text = glb_bytes(doc, blob)
        if draw(st.integers(0, 5)) == 0:
            cut = draw(st.integers(0, len(text) - 1))
            text = text[:cut]
            what.append(f"GLB cut at byte {cut}")
            must_fail, related = True, related + [""]
    else:
        for buf in doc.get("buffers", []) if isinstance(doc.get("buffers"), list) else []:
            if isinstance(buf, dict) and isinstance(buf.get("uri"), str) and buf["uri"].startswith("data:"):
                buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        text = json.dumps(doc).encode()
    mode = "render" if draw(st.integers(0, 3)) == 3 else "validate"
    return Case(scene=None, text=text, files={}, mode=mode, must_fail=must_fail, related=related, what=what,
                scene_file="model.glb" if glb else "model.gltf", doc=doc, size=(8, 8) if mode == "render" else None)


@fuzz_settings(GLTF_EXAMPLES)
@given(case=gltf_cases())
def test_fuzz_gltf(binary, case):
    """Any .gltf or .glb file: exit 0 with complete outputs, or exit 2 naming the glTF JSON
    pointer (or the GLB's byte offset); nothing else."""
    note(f"case: {case.mode} {case.scene_file}; {'; '.join(case.what) or 'valid file'}")
    with tempfile.TemporaryDirectory(prefix="footprint-fuzz-gltf-") as d:
        problems = run_case(binary, case, Path(d))
        STATS["cases"] += 1
        STATS["render"] += case.mode == "render"
        STATS["ok" if not case.must_fail else "refused"] += 1
        assert not problems, f"{'; '.join(problems)}\n  case: {case.mode} {case.scene_file}: {'; '.join(case.what) or 'valid file'}"


def test_fuzz_report(capsys):
    """Says how many cases ran (after test_fuzz_scene), and the seed of a random run."""
    with capsys.disabled():
        print(f"\nfuzz: {STATS['cases']} cases ({STATS['render']} rendered; {STATS['refused']} certainly invalid), seed "
              f"{FUZZ_SEED if FUZZ_SEED is not None else 'derandomized'}")
        print("  mutations drawn: " + ", ".join(f"{k} {n}" for k, n in sorted(KINDS.items())))
        for problems, what, keep in FINDINGS:
            print(f"  FAIL {'; '.join(problems)}\n      {what}\n      {keep}")
    assert not FINDINGS, f"{len(FINDINGS)} failing fuzz cases (listed above)"

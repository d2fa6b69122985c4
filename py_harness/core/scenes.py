"""Scenes as plain JSON data: load them, list them, derive variants.

A scene is a ``dict`` in the format that the renderer's scene types define (the source of
truth; ``footprint schema`` prints it as JSON Schema). Variants are made by deep-copying and
setting values by JSON pointer (RFC 6901), so a test can say exactly what it changes::

    s = load_scene("scenes/filtering/plane.json")
    v = variant(s, {"/samplers/s/mag_filter": "linear"}, output__width=64)
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any, Iterable, Mapping

from .paths import SCENES_DIR

_MISSING = object()


# --------------------------------------------------------------------------- files


def list_scenes(root: Path | str = SCENES_DIR) -> list[Path]:
    """Every scene file under ``root`` (``<root>/<topic>/*.json`` by convention), sorted.

    ``<root>/schema.json`` and anything under ``<root>/textures`` are not scenes.
    """
    root = Path(root)
    out = []
    for p in root.rglob("*.json"):
        rel = p.relative_to(root)
        if rel.parts == ("schema.json",) or rel.parts[0] == "textures":
            continue
        out.append(p)
    return sorted(out)


def scene_id(path: Path | str, root: Path | str = SCENES_DIR) -> str:
    """``topic/name`` for a scene file (its path under ``root`` without ``.json``)."""
    path = Path(path).resolve()
    try:
        rel = path.relative_to(Path(root).resolve())
    except ValueError:
        return path.stem
    return rel.with_suffix("").as_posix()


def load_scene(path: Path | str) -> dict:
    """Parse a scene file into a dict."""
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def dump_scene(scene: Mapping, path: Path | str) -> Path:
    """Write a scene dict as JSON. NaN/Infinity are written as Python's json writes them
    (invalid JSON), which is what the error-handling tests want; normal scenes have none."""
    path = Path(path)
    path.write_text(json.dumps(scene, indent=2), encoding="utf-8")
    return path


def absolutize_paths(scene: Mapping, base_dir: Path | str) -> dict:
    """A copy of ``scene`` whose relative file paths (every file a texture reads: ``file``,
    cube ``faces``, a line's ``row``, a volume's ``npy`` or ``slices``, a ``gltf_image``; the
    ``obj`` and ``gltf`` meshes' ``file``; each of ``imports``) are made absolute against
    ``base_dir``, so the scene can be written anywhere."""
    base = Path(base_dir).resolve()
    out = copy.deepcopy(dict(scene))

    def fix(p: Any) -> Any:
        if isinstance(p, str) and p and not Path(p).is_absolute():
            return str(base / p)
        return p

    def fix_file(d: Any) -> None:
        if isinstance(d, dict) and "file" in d:
            d["file"] = fix(d["file"])

    textures = out.get("textures")
    if isinstance(textures, dict):
        for tex in textures.values():
            if not isinstance(tex, dict):
                continue
            fix_file(tex)
            fix_file(tex.get("gltf_image"))
            cube, line, volume = tex.get("cube"), tex.get("line"), tex.get("volume")
            if isinstance(cube, dict) and isinstance(cube.get("faces"), list):
                cube["faces"] = [fix(f) for f in cube["faces"]]
            if isinstance(line, dict):
                fix_file(line.get("row"))
            if isinstance(volume, dict):
                if "npy" in volume:
                    volume["npy"] = fix(volume["npy"])
                if isinstance(volume.get("slices"), list):
                    volume["slices"] = [fix(f) for f in volume["slices"]]
    objects = out.get("objects")
    if isinstance(objects, list):
        for obj in objects:
            mesh = obj.get("mesh") if isinstance(obj, dict) else None
            if isinstance(mesh, dict):
                fix_file(mesh.get("obj"))
                fix_file(mesh.get("gltf"))
    imports = out.get("imports")
    if isinstance(imports, list):
        for imp in imports:
            fix_file(imp)
    return out


# --------------------------------------------------------------------------- JSON pointers


def _unescape(token: str) -> str:
    return token.replace("~1", "/").replace("~0", "~")


def escape_token(token: str) -> str:
    """Escape one reference token for a JSON pointer."""
    return str(token).replace("~", "~0").replace("/", "~1")


def split_pointer(pointer: str) -> list[str]:
    if pointer == "":
        return []
    if not pointer.startswith("/"):
        raise ValueError(f"JSON pointer must start with '/': {pointer!r}")
    return [_unescape(t) for t in pointer[1:].split("/")]


def join_pointer(tokens: Iterable[Any]) -> str:
    return "".join("/" + escape_token(str(t)) for t in tokens)


def get_pointer(doc: Any, pointer: str, default: Any = _MISSING) -> Any:
    """The value at ``pointer`` in ``doc``; ``default`` (or KeyError) if absent."""
    cur = doc
    for tok in split_pointer(pointer):
        try:
            if isinstance(cur, list):
                cur = cur[int(tok)]
            else:
                cur = cur[tok]
        except (KeyError, IndexError, ValueError, TypeError):
            if default is _MISSING:
                raise KeyError(pointer) from None
            return default
    return cur


def set_pointer(doc: Any, pointer: str, value: Any) -> None:
    """Set ``pointer`` in ``doc`` (in place), creating missing objects on the way.

    In arrays, an index equal to the length (or ``-``) appends.
    """
    tokens = split_pointer(pointer)
    if not tokens:
        raise ValueError("cannot set the whole document")
    cur = doc
    for i, tok in enumerate(tokens[:-1]):
        nxt_is_index = tokens[i + 1].isdigit() or tokens[i + 1] == "-"
        if isinstance(cur, list):
            idx = len(cur) if tok == "-" else int(tok)
            if idx == len(cur):
                cur.append([] if nxt_is_index else {})
            cur = cur[idx]
        else:
            if tok not in cur or cur[tok] is None:
                cur[tok] = [] if nxt_is_index else {}
            cur = cur[tok]
    last = tokens[-1]
    if isinstance(cur, list):
        idx = len(cur) if last == "-" else int(last)
        if idx == len(cur):
            cur.append(value)
        else:
            cur[idx] = value
    else:
        cur[last] = value


def delete_pointer(doc: Any, pointer: str) -> None:
    """Remove the value at ``pointer`` (in place); absent is fine."""
    tokens = split_pointer(pointer)
    if not tokens:
        raise ValueError("cannot delete the whole document")
    parent = get_pointer(doc, join_pointer(tokens[:-1]), None)
    if parent is None:
        return
    if isinstance(parent, list):
        idx = int(tokens[-1])
        if idx < len(parent):
            del parent[idx]
    else:
        parent.pop(tokens[-1], None)


DELETE = object()
"""Use as a value in :func:`variant` to remove a field."""


_ATOMS = (str, int, float, bool, type(None))


def copy_scene(scene: Mapping) -> dict:
    """A deep copy of a scene: its dicts and lists copied level by level, strings and numbers
    shared (they are immutable), anything else (a NumPy array texture) through
    ``copy.deepcopy``. The same copy as ``copy.deepcopy``, without its memo of every object
    visited, which is most of its cost on a scene's JSON; a sweep makes one per variant."""

    def c(v: Any) -> Any:
        if isinstance(v, _ATOMS):
            return v
        if type(v) is dict:
            return {k: c(x) for k, x in v.items()}
        if type(v) is list:
            return [c(x) for x in v]
        return copy.deepcopy(v)

    return c(dict(scene))


def variant(scene: Mapping, pointers: Mapping[str, Any] | None = None, /, **overrides: Any) -> dict:
    """A deep copy of ``scene`` with values replaced.

    ``pointers`` maps JSON pointers to values (``{"/output/width": 64}``); keyword arguments
    are the same with ``__`` for ``/`` (``output__width=64``). A value of :data:`DELETE`
    removes the field.
    """
    out = copy_scene(scene)
    items = list((pointers or {}).items())
    items += [("/" + "/".join(k.split("__")), v) for k, v in overrides.items()]
    for ptr, value in items:
        if value is DELETE:
            delete_pointer(out, ptr)
        else:
            set_pointer(out, ptr, copy.deepcopy(value))
    return out


def scaled(scene: Mapping, factor: float) -> dict:
    """The scene with its output size scaled (camera unchanged)."""
    out = scene.get("output", {})
    w, h = int(out.get("width", 256)), int(out.get("height", 256))
    return variant(scene, {"/output/width": max(8, round(w * factor)), "/output/height": max(8, round(h * factor))})


def fit(scene: Mapping, max_side: int) -> dict:
    """The scene with its output scaled so that its longer side is at most ``max_side``."""
    out = scene.get("output", {})
    w, h = int(out.get("width", 256)), int(out.get("height", 256))
    f = min(1.0, max_side / max(w, h))
    return scaled(scene, f) if f < 1.0 else dict(scene)

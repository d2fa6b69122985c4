"""Baking and drawing with the bake: the scenes of scenes/multitexturing and
scenes/ambient_occlusion as dicts, `footprint bake` run into a folder, and the floor points the
camera's pixels see."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from py_harness.oracles.analytic import Camera, intersect_plane

SCENES = Path(__file__).resolve().parent.parent.parent / "scenes" / "multitexturing"
AO_SCENES = SCENES.parent / "ambient_occlusion"


def load(name: str) -> dict:
    folder = SCENES if (SCENES / name).exists() else AO_SCENES
    scene = json.loads((folder / name).read_text())
    # Dict scenes resolve relative paths against scenes/; these live one folder down.
    for o in scene["objects"]:
        if "obj" in o["mesh"]:
            o["mesh"]["obj"]["file"] = str((folder / o["mesh"]["obj"]["file"]).resolve())
    return scene


def bake(renderer, tmp_path, scene: dict, name="out"):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(scene))
    out = tmp_path / name
    cp = subprocess.run([str(renderer.binary), "bake", str(path), "-o", str(out)], capture_output=True, text=True,
                        timeout=120)
    return cp, out


def bake_files(renderer, tmp_path: Path, scene: dict, name: str = "bake"):
    """`bake`, which must succeed: (bake.json's contents, the output folder)."""
    cp, out = bake(renderer, tmp_path, scene, name)
    assert cp.returncode == 0, cp.stderr
    return json.loads((out / "bake.json").read_text()), out


def floor_hits(scene: dict, width: int, height: int):
    o, d = Camera.from_scene(scene).rays(width, height)
    p, t = intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
    return p

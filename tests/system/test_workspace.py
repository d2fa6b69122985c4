"""The workspace's crates by role: the import direction scene ← cpu ← gpu ← cli ← python is Cargo's,
and the scene format and the CPU side build without wgpu (tools that only read scenes, the
fuzz target and the baker need no GPU stack)."""

import json
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CARGO = shutil.which("cargo") or str(Path.home() / ".cargo" / "bin" / "cargo")
# Each crate and the workspace crates it may depend on: only those to its left.
DIRECTION = {
    "footprint-scene": set(),
    "footprint-cpu": {"footprint-scene"},
    "footprint-gpu": {"footprint-scene", "footprint-cpu"},
    "footprint": {"footprint-scene", "footprint-cpu", "footprint-gpu"},
    "footprint-python": {"footprint-scene", "footprint-cpu", "footprint-gpu", "footprint"},
    # Other encoders the charts measure footprint against: beside the renderer, never in it.
    "footprint-peers": set(),
}


def cargo(*args: str) -> str:
    return subprocess.run([CARGO, *args], cwd=ROOT, check=True, capture_output=True, text=True).stdout


def test_the_crates_depend_one_way():
    meta = json.loads(cargo("metadata", "--no-deps", "--format-version", "1", "--offline"))
    members = {p["name"]: {d["name"] for d in p["dependencies"] if d["name"].startswith("footprint")} for p in meta["packages"]}
    assert set(members) == set(DIRECTION), members
    for name, deps in members.items():
        assert deps <= DIRECTION[name], f"{name} depends on {deps - DIRECTION[name]}, which sit above it"


@pytest.mark.parametrize("crate", ["footprint-scene", "footprint-cpu"])
def test_the_scene_format_and_the_cpu_side_need_no_wgpu(crate):
    tree = cargo("tree", "--offline", "-p", crate, "-e", "normal,build", "--prefix", "none")
    names = {line.split()[0] for line in tree.splitlines() if line.strip()}
    assert crate in names, tree
    assert not {n for n in names if n.startswith(("wgpu", "naga", "ash"))}, f"{crate} pulls in the GPU stack"

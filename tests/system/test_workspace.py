"""The workspace's crates by role: the import direction scene ← cpu ← gpu ← cli ← python is Cargo's,
and the scene format and the CPU side build without wgpu (tools that only read scenes, the
fuzz target and the baker need no GPU stack)."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import tomllib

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


def resolved_features(*selection: str) -> dict[str, set[str]]:
    """Each package of a build of ``selection`` with the feature sets Cargo resolves for it (a
    package built for the host, under a proc-macro, may appear with a second set)."""
    tree = cargo("tree", "--offline", "--locked", *selection, "-e", "normal,build", "--prefix", "none",
                 "--no-dedupe", "-f", "{p}|{f}")
    out: dict[str, set[str]] = {}
    for line in tree.splitlines():
        if "|" in line:
            package, features = line.split("|", 1)
            out.setdefault(package.split(" (")[0].strip(), set()).add(features.strip())
    return out


def test_the_binding_alone_resolves_its_crates_as_the_setup_build_does():
    """scripts/dev.sh builds the program with Cargo, then maturin builds the binding alone: a
    crate they share, resolved with other features (a dependency of numpy or pyo3 turning one
    on), would be compiled twice, with everything above it — most of the program. Both
    selections are read from where they are set: the setup's `cargo build` line and
    pyproject.toml's maturin features."""
    setup = re.search(r"^\s*(?:\w+=\S+ )*cargo build --release --locked(.*)$", (ROOT / "scripts" / "dev.sh").read_text(), re.M)
    assert setup, "scripts/dev.sh has no `cargo build --release --locked` line"
    maturin = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["maturin"]
    features = ["--features", ",".join(maturin["features"])] if maturin.get("features") else []
    program = resolved_features(*setup.group(1).split())
    binding = resolved_features("-p", "footprint-python", *features)
    # the parse found the tree: the binding's crates and a dependency deep under them
    assert {"footprint-gpu", "num-traits"} <= {p.split()[0] for p in binding}, sorted(binding)
    differ = {p: (program.get(p), f) for p, f in binding.items() if program.get(p) != f}
    assert not differ, differ

"""scripts/check_cycles.py: the repository has no import cycle between sibling modules, and the
check finds a cycle planted in a small tree (Rust and Python) and only real ones."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "check_cycles.py"

CARGO_TOML = '[package]\nname = "planted"\nversion = "0.1.0"\nedition = "2021"\n'


def run(root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), str(root), *args], capture_output=True, text=True, timeout=60)


def tree(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return root


def crate(root: Path, files: dict[str, str]) -> Path:
    """A Rust crate in root/planted: Cargo.toml and the given files under src/."""
    return tree(root, {"planted/Cargo.toml": CARGO_TOML, **{f"planted/src/{k}": v for k, v in files.items()}})


def cycles(out: str) -> list[tuple[str, list[str]]]:
    """The (where, modules) of each `cycle in WHERE, N modules: a, b` line."""
    found = []
    for line in out.splitlines():
        if line.startswith("cycle in "):
            head, modules = line[len("cycle in ") :].rsplit(": ", 1)
            where, count = head.rsplit(", ", 1)
            assert count == f"{len(modules.split(', '))} modules", line
            found.append((where, modules.split(", ")))
    return found


def assert_cycles(result: subprocess.CompletedProcess, expected: list[list[str]], largest: int) -> None:
    assert result.returncode == 1, result.stdout + result.stderr
    assert sorted(m for _, m in cycles(result.stdout)) == sorted(expected), result.stdout
    assert result.stdout.splitlines()[-1] == f"{len(expected)} import cycles, largest {largest} modules", result.stdout


def assert_no_cycle(result: subprocess.CompletedProcess) -> None:
    assert result.returncode == 0, result.stdout + result.stderr
    assert cycles(result.stdout) == [], result.stdout
    assert result.stdout.splitlines()[-1] == "0 import cycles, largest 0 modules", result.stdout


# ---------------------------------------------------------------------------------------------
# The repository itself


def test_repository_has_no_import_cycle():
    result = run(REPO)
    assert result.returncode == 0, f"import cycles in the repository:\n{result.stdout}{result.stderr}"
    assert result.stdout.splitlines()[-1] == "0 import cycles, largest 0 modules"


# ---------------------------------------------------------------------------------------------
# Planted cycles are found


def test_rust_cycle_through_crate_paths(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\n",
            "a.rs": "use crate::b::X;\npub struct Y;\npub fn f(_: X) {}\n",
            "b.rs": "use crate::a::Y;\npub struct X;\npub fn g(_: Y) {}\n",
        },
    )
    result = run(tmp_path)
    assert_cycles(result, [["a", "b"]], 2)
    where, _ = cycles(result.stdout)[0]
    assert "crate planted" in where and "planted/src" in where
    assert "a -> b  (planted/src/a.rs:1)" in result.stdout
    assert "b -> a  (planted/src/b.rs:1)" in result.stdout


def test_rust_cycle_through_use_groups_and_inline_paths(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\npub mod c;\n",
            # a group: `use crate::{c, b::X}` names b and c
            "a.rs": "use crate::{\n    c,\n    b::{X, Z as _},\n};\npub struct Y;\n",
            "b.rs": "pub struct X;\npub struct Z;\n",
            # a path in an expression, not in a `use`
            "c.rs": "pub fn f() -> usize {\n    std::mem::size_of::<crate::a::Y>()\n}\n",
        },
    )
    assert_cycles(run(tmp_path), [["a", "c"]], 2)


def test_rust_cycle_through_super(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod m;\npub mod n;\n",
            "m/mod.rs": "pub mod a;\npub mod b;\n",
            "m/a.rs": "use super::b::X;\npub struct Y;\n",
            "m/b.rs": "pub struct X;\npub fn f() -> super::a::Y { super::a::Y }\n",
            # n.rs + n/ (no mod.rs): super::super from n/p/q.rs is the crate root
            "n.rs": "pub mod p;\npub mod r;\n",
            "n/p.rs": "pub mod q;\n",
            "n/p/q.rs": "pub use super::super::r::R;\n",
            "n/r.rs": "pub struct R;\npub use super::p::q::*;\n",
        },
    )
    result = run(tmp_path)
    assert_cycles(result, [["a", "b"], ["p", "r"]], 2)
    assert {w for w, _ in cycles(result.stdout)} == {
        "crate planted, module m (planted/src/m)",
        "crate planted, module n (planted/src/n)",
    }


def test_rust_super_in_an_inline_module_is_relative_to_it(tmp_path):
    # In `mod inner { use super::b; }` of a.rs, super is a itself: no edge a -> (a's parent's) b.
    # One more `super` is a's parent, so `super::super::b::X` is a -> b.
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod m;\n",
            "m/mod.rs": "pub mod a;\npub mod b;\n",
            "m/a.rs": "pub mod b {}\nmod inner {\n    use super::b;\n}\npub struct Y;\n",
            "m/b.rs": "use super::a::Y;\n",
        },
    )
    assert_no_cycle(run(tmp_path))
    (tmp_path / "planted/src/m/a.rs").write_text("mod inner {\n    use super::super::b::X;\n}\npub struct Y;\n")
    (tmp_path / "planted/src/m/b.rs").write_text("use super::a::Y;\npub struct X;\n")
    assert_cycles(run(tmp_path), [["a", "b"]], 2)


def test_python_cycle_absolute_imports(tmp_path):
    tree(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/a.py": "import pkg.b\n",
            "pkg/b.py": "from pkg import a\n",
            "pkg/c.py": "from pkg.a import something\n",
        },
    )
    result = run(tmp_path)
    assert_cycles(result, [["a", "b"]], 2)
    assert cycles(result.stdout)[0][0] == "package pkg (pkg)"


def test_python_cycle_relative_imports(tmp_path):
    tree(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/core/__init__.py": "",
            "pkg/core/paths.py": "def f():\n    from ..report import site  # a lazy import still counts\n",
            "pkg/report/__init__.py": "",
            "pkg/report/site.py": "from ..core import paths\n",
            "pkg/x/__init__.py": "",
            "pkg/x/one.py": "from . import two\n",
            "pkg/x/two.py": "from .one import thing\n",
        },
    )
    result = run(tmp_path)
    assert_cycles(result, [["core", "report"], ["one", "two"]], 2)
    assert {w for w, _ in cycles(result.stdout)} == {"package pkg (pkg)", "package pkg.x (pkg/x)"}


def test_three_module_cycles(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\npub mod c;\npub mod d;\n",
            "a.rs": "use crate::b::B;\npub struct A;\n",
            "b.rs": "use crate::c::C;\npub struct B;\n",
            "c.rs": "use crate::a::A;\nuse crate::d::D;\npub struct C;\n",
            "d.rs": "pub struct D;\n",  # reached from the cycle, not in it
        },
    )
    tree(
        tmp_path,
        {
            "py/__init__.py": "",
            "py/x.py": "from py import y\n",
            "py/y.py": "from .z import f\n",
            "py/z.py": "import py.x\n",
        },
    )
    assert_cycles(run(tmp_path), [["a", "b", "c"], ["x", "y", "z"]], 3)


def test_cycle_beside_modules_already_visited(tmp_path):
    # b <-> c is a cycle; c -> a and d -> b lead out of it and into it, one way.
    tree(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/a.py": "",
            "pkg/b.py": "from . import c\n",
            "pkg/c.py": "from . import a, b\n",
            "pkg/d.py": "from .b import f\n",
        },
    )
    assert_cycles(run(tmp_path), [["b", "c"]], 2)


def test_cycles_between_folders_and_files(tmp_path):
    # An import deep in one folder and one deep in the other: the two folders form the cycle.
    tree(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/core/__init__.py": "",
            "pkg/core/deep/__init__.py": "",
            "pkg/core/deep/m.py": "from pkg.families.filtering import x\n",
            "pkg/families/__init__.py": "",
            "pkg/families/filtering.py": "from pkg.core.deep.m import y\n",
            "pkg/report.py": "from pkg.families import filtering\n",
        },
    )
    assert_cycles(run(tmp_path), [["core", "families"]], 2)


# ---------------------------------------------------------------------------------------------
# What is not a cycle is not reported


def test_parent_reexporting_its_children_is_no_cycle(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod m;\npub use m::a::A;\n",
            "m/mod.rs": "pub mod a;\npub mod b;\npub use self::a::A;\npub use crate::m::b::B;\npub(crate) struct Shared;\n",
            "m/a.rs": "use super::Shared;\nuse crate::m::b::B;\npub struct A;\n",
            "m/b.rs": "use crate::m::Shared;\nuse crate::A;\npub struct B;\n",
        },
    )
    tree(
        tmp_path,
        {
            "pkg/__init__.py": "from .a import f\nfrom .b import g\nfrom pkg.sub import h\n",
            "pkg/a.py": "import pkg\nfrom . import b\n\ndef f(): ...\n",
            "pkg/b.py": "from pkg import VERSION\n\ndef g(): ...\n",
            "pkg/sub/__init__.py": "from .leaf import h\n",
            "pkg/sub/leaf.py": "from .. import sub\nfrom pkg.sub import other\n\ndef h(): ...\n",
        },
    )
    assert_no_cycle(run(tmp_path))


def test_one_way_imports_are_no_cycle(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\npub mod c;\n",
            # a diamond: a -> b, a -> c, c -> b
            "a.rs": "use crate::b::X;\nuse crate::c;\n",
            "b.rs": "pub struct X;\n",
            "c.rs": "use crate::b::X;\npub struct Z;\n",
        },
    )
    tree(tmp_path, {"pkg/__init__.py": "", "pkg/a.py": "from pkg import b\n", "pkg/b.py": "import os\n"})
    assert_no_cycle(run(tmp_path))


def test_imports_in_test_code_are_no_cycle(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\npub mod c;\n#[cfg(test)]\nmod wgsl_tests;\n",
            "a.rs": "use crate::b::X;\nuse crate::c::Z;\npub struct Y;\n",
            # an inline test module
            "b.rs": "pub struct X;\n\n#[cfg(test)]\nmod tests {\n    use crate::a::Y;\n}\n",
            # a test module in its own file, and a test-only function
            "c.rs": "pub struct Z;\n#[cfg(test)]\n#[allow(dead_code)]\nfn helper() -> crate::a::Y { crate::a::Y }\n#[cfg(test)]\nmod tests;\n",
            "c/tests.rs": "use crate::a::Y;\n",
            "wgsl_tests.rs": "use crate::a::Y;\n",
        },
    )
    assert_no_cycle(run(tmp_path))


def test_code_after_a_test_item_still_counts(tmp_path):
    # Only the item under #[cfg(test)] is skipped, not the rest of the file.
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\n",
            "a.rs": "use crate::b::X;\npub fn g() {}\n",
            "b.rs": "pub struct X;\n#[cfg(test)]\nmod tests {}\npub fn f() {\n    crate::a::g()\n}\n",
        },
    )
    assert_cycles(run(tmp_path), [["a", "b"]], 2)


def test_comments_strings_and_visibility_are_not_imports(tmp_path):
    crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\n",
            "a.rs": "use crate::b::X;\npub(crate) struct Y;\n",
            "b.rs": textwrap.dedent(
                """\
                //! See crate::a::Y.
                /* crate::a::Y /* nested */ crate::a::Y */
                pub struct X;
                pub(in crate::b) fn f() -> &'static str {
                    let _c = '"';
                    let _s = "crate::a::Y \\" crate::a::Y";
                    r#"crate::a::Y "quoted" "#
                }
                macro_rules! m { () => { $crate::a::Y } }
                """
            ),
        },
    )
    assert_no_cycle(run(tmp_path))
    # ... and the same file does count what follows them.
    path = tmp_path / "planted/src/b.rs"
    path.write_text(path.read_text() + "pub fn g() -> crate::a::Y { todo!() }\n")
    result = run(tmp_path)
    assert_cycles(result, [["a", "b"]], 2)
    assert "b -> a  (planted/src/b.rs:10)" in result.stdout


def test_skipped_folders(tmp_path):
    # A cycle under target/, fuzz/ or a virtual environment is not the project's.
    files = {
        "lib.rs": "pub mod a;\npub mod b;\n",
        "a.rs": "use crate::b::X;\npub struct Y;\n",
        "b.rs": "use crate::a::Y;\npub struct X;\n",
    }
    for folder in ("target", "fuzz", ".venv"):
        crate(tmp_path / folder, files)
    tree(tmp_path, {"env/pyvenv.cfg": "", "env/lib/pkg/__init__.py": "", "env/lib/pkg/a.py": "from pkg import b\n", "env/lib/pkg/b.py": "from pkg import a\n"})
    assert_no_cycle(run(tmp_path))


def test_usage_errors(tmp_path):
    assert run(tmp_path / "missing").returncode == 2
    assert run(tmp_path, "extra").returncode == 2
    assert_no_cycle(run(tmp_path))  # an empty tree


@pytest.mark.parametrize("args", [[], ["."]])
def test_root_defaults_to_the_current_folder(tmp_path, args):
    crate(tmp_path, {"lib.rs": "pub mod a;\npub mod b;\n", "a.rs": "use crate::b::X;\n", "b.rs": "use crate::a::Y;\n"})
    result = subprocess.run([sys.executable, str(SCRIPT), *args], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert_cycles(result, [["a", "b"]], 2)

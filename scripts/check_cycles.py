#!/usr/bin/env python3
"""No two sibling modules may import each other, directly or around a loop.

    python scripts/check_cycles.py [ROOT]      (ROOT defaults to the current folder)

Checks every Rust crate (a Cargo.toml with a src/ folder beside it; target/, fuzz/, .git and
virtual environments are skipped) and every Python package (a folder with __init__.py) under
ROOT. A module is a file or a folder (Rust: a.rs and/or a/, mod.rs; Python: a.py or a package).
An import from module M to module N is an edge between the two children of their nearest common
folder that contain M and N; an import between a module and one of its own ancestors (a parent
declaring or re-exporting its children, a child using its parent) is no edge. Within each folder
the edges form a graph, and every strongly connected component of two or more modules
(Tarjan's algorithm) is a cycle.

Rust: `crate::a::b` paths anywhere in the code (`use` or not), `use crate::{a, b::c}` groups and
`super::x` (relative to the module, inline `mod m { }` blocks included). An item marked
`#[cfg(test)]` (a test module, a test-only function or statement) is skipped, and so is a file
declared by `#[cfg(test)] mod name;` or starting with `#![cfg(test)]`. Comments and string
literals are skipped. src/lib.rs and src/main.rs are the crate root; src/bin/ is left out.

Python: `import p.a.b`, `from p.a import b` (b a module or a name), `from . import x`,
`from ..core import y`, at any depth of the file (imports inside functions count too).

Prints each cycle with one example import for each edge in it, then a last line
`N import cycles, largest K modules`. Exit status: 0 no cycle, 1 some cycle, 2 usage error.
Standard library only.
"""

from __future__ import annotations

import argparse
import ast
import bisect
import os
import re
import sys
from collections import defaultdict
from pathlib import Path

# Folders never searched: build output, virtual environments, version control, caches.
SKIP_DIRS = {"target", ".git", ".venv", "venv", "node_modules", "__pycache__"}

Module = tuple  # a module's path of names from its crate root / above its top package

# ---------------------------------------------------------------------------------------------
# The graph: edges between sibling modules, grouped by their common folder.


class Graph:
    """Edges between sibling modules, one graph per folder (unit, folder path)."""

    def __init__(self):
        # (unit, folder) -> {child: {child: (file, line)}}, the first example of each edge.
        self.folders: dict[tuple, dict[str, dict[str, tuple[str, int]]]] = defaultdict(lambda: defaultdict(dict))

    def add(self, unit, src: Module, dst: Module, where: tuple[str, int]) -> None:
        n = 0
        while n < len(src) and n < len(dst) and src[n] == dst[n]:
            n += 1
        if n == len(src) or n == len(dst):
            return  # the same module, or one is the other's ancestor: no edge
        edges = self.folders[(unit, src[:n])][src[n]]
        edges.setdefault(dst[n], where)


def strongly_connected(nodes: list[str], edges: dict[str, dict[str, object]]) -> list[list[str]]:
    """Tarjan's algorithm: the strongly connected components of the graph."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            components.append(sorted(component))

    for v in nodes:
        if v not in index:
            visit(v)
    return components


# ---------------------------------------------------------------------------------------------
# Rust


# One token of Rust, after a run of characters that matter nowhere here (blanks, operators,
# digits), which the regular expression passes over. Comments, string and character literals
# and lifetimes are matched so that they can be dropped; then names, line ends (counted), `::`
# and the punctuation that matters.
TOKENS = re.compile(
    r"""
    [ \t\r=+\-.&|>?%^~@0-9]*+
    ( (?![bc]?r\#{0,3}"|[bc]"|b')[A-Za-z_]\w*
    | [\n{}()\[\];\#!$,*<]
    | ::
    | //[^\n]*
    | /\*.*?\*/
    | [bc]?r(?:"[^"]*"|\#".*?"\#|\#\#".*?"\#\#|\#\#\#".*?"\#\#\#)
    | [bc]?"(?:[^"\\]|\\.)*"
    | b?'(?:\\(?:u\{[0-9a-fA-F_]*\}|x[0-9a-fA-F]{2}|.)|[^\\'\n])'
    | '[A-Za-z_]\w*
    )
    """,
    re.VERBOSE | re.DOTALL,
)
IDENT = re.compile(r"[A-Za-z_]\w*\Z")
OPEN = {"{": "}", "(": ")", "[": "]"}
CLOSE = {v: k for k, v in OPEN.items()}
KEYS = {"#", "mod", "{", "}", "crate", "super"}  # the tokens the scan stops at
PUNCT = {"\n", "::", "{", "}", "(", ")", "[", "]", ";", "#", "!", "$", ",", "*", "<"}


class Tokens:
    """A file's tokens, the pairs of brackets, and where the KEYS tokens are (with their lines)."""

    def __init__(self, text: str):
        self.toks: list[str] = []
        self.pairs: dict[int, int] = {}  # opening bracket <-> closing bracket
        self.keys: list[int] = []  # indices of KEYS tokens, in order
        self.lines: dict[int, int] = {}  # index of a KEYS token -> its line
        if not self.scan(TOKENS.findall(text)):
            self.scan_nested(text)

    def scan(self, found) -> bool:
        toks, pairs, keys, lines = self.toks, self.pairs, self.keys, self.lines
        stack: list[int] = []
        line = 1
        for t in found:
            if t in PUNCT:
                if t == "\n":
                    line += 1
                    continue
                i = len(toks)
                toks.append(t)
                if t in OPEN:
                    stack.append(i)
                    if t != "{":
                        continue
                elif t in CLOSE:
                    if stack and toks[stack[-1]] == CLOSE[t]:
                        j = stack.pop()
                        pairs[j] = i
                        pairs[i] = j
                    if t != "}":
                        continue
                elif t != "#":
                    continue
                keys.append(i)  # { } #
                lines[i] = line
            elif t[0] in "\"'/" or t[-1] in "\"'#":  # a comment, a literal or a lifetime
                if t[0] == "/" and t[1] == "*" and "/*" in t[2:]:
                    return False  # a nested block comment: the regular expression cut it short
                line += t.count("\n")
            else:  # a name
                if t in KEYS:
                    keys.append(len(toks))
                    lines[len(toks)] = line
                toks.append(t)
        return True

    def scan_nested(self, text: str) -> None:
        """Tokens of a file with nested block comments (/* /* */ */): the code between the
        comments by findall, each comment followed to its end by hand."""
        self.toks, self.pairs, self.keys, self.lines = [], {}, [], {}
        found: list[str] = []
        pos, end = 0, len(text)
        while pos < end:
            m = TOKENS.search(text, pos)
            if m is None:
                break
            t = m.group(1)
            if not t.startswith("/*"):
                found.append(t)
                pos = m.end()
                continue
            depth, i = 1, m.start(1) + 2
            while depth:
                a, b = text.find("/*", i), text.find("*/", i)
                if b < 0:
                    i = end
                    break
                if 0 <= a < b:
                    depth, i = depth + 1, a + 2
                else:
                    depth, i = depth - 1, b + 2
            found.extend("\n" * text.count("\n", m.start(1), i))
            pos = i
        self.scan(found)


class RustFile:
    """One file's references to other modules of its crate."""

    def __init__(self, text: str, module: Module):
        t = Tokens(text)
        self.toks, self.pairs, self.keys, self.lines = t.toks, t.pairs, t.keys, t.lines
        self.module = module
        self.refs: list[tuple[Module, int]] = []  # (path of names from the crate root, line)
        self.test_modules: list[Module] = []  # modules declared by `#[cfg(test)] mod name;`
        self.test_only = False  # the file starts with #![cfg(test)]
        self.scan()

    def tok(self, i: int) -> str:
        return self.toks[i] if 0 <= i < len(self.toks) else ""

    def attribute(self, i: int) -> tuple[int, bool, bool] | None:
        """At `#`: (index after the attribute, inner?, is it cfg(test)?), or None if no attribute."""
        j = i + 1
        inner = self.tok(j) == "!"
        if inner:
            j += 1
        if self.tok(j) != "[" or j not in self.pairs:
            return None
        close = self.pairs[j]
        return close + 1, inner, self.toks[j + 1 : close] == ["cfg", "(", "test", ")"]

    def skip_item(self, i: int, inline: list[str]) -> int:
        """Skip the item (or statement) starting at i; returns the index after it."""
        while self.tok(i) == "#" and (a := self.attribute(i)) and not a[1]:
            i = a[0]
        s = i
        if self.tok(s) == "pub":
            s += 1
            if self.tok(s) == "(" and s in self.pairs:
                s = self.pairs[s] + 1
        if self.tok(s) == "mod" and IDENT.match(self.tok(s + 1)) and self.tok(s + 2) == ";":
            self.test_modules.append(self.module + tuple(inline) + (self.tok(s + 1),))
            return s + 3
        depth = 0
        n = len(self.toks)
        while i < n:
            t = self.toks[i]
            if t == "{":
                close = self.pairs.get(i, n - 1)
                if depth == 0:
                    return close + 1
                i = close + 1
                continue
            if t in ("(", "["):
                depth += 1
            elif t in (")", "]"):
                depth -= 1
            elif t == ";" and depth <= 0:
                return i + 1
            elif t == "}" and depth <= 0:
                return i  # the end of the enclosing block: leave it to the caller
            i += 1
        return n

    def use_tree(self, i: int, prefix: list[str], out: list[list[str]]) -> int:
        """Parse a path or `{...}` group at i below prefix; appends each full path to out."""
        segs = list(prefix)
        while True:
            t = self.tok(i)
            if t == "{" and i in self.pairs:
                close = self.pairs[i]
                k = i + 1
                while k < close:
                    if self.toks[k] == ",":
                        k += 1
                        continue
                    k = self.use_tree(k, segs, out)
                    while k < close and self.toks[k] != ",":
                        k = self.pairs[k] + 1 if self.toks[k] in OPEN and k in self.pairs else k + 1
                return close + 1
            if t in ("self", "*"):
                out.append(segs)
                return i + 1
            if IDENT.match(t):
                segs.append(t)
                i += 1
                if self.tok(i) == "::":
                    i += 1
                    continue
            out.append(segs)
            return i

    def scan(self) -> None:
        """Walk the KEYS tokens: attributes, inline modules, braces, `crate::` and `super::`."""
        toks, keys, n = self.toks, self.keys, len(self.toks)
        inline: list[str] = []  # names of the inline `mod m {` blocks around the cursor
        open_braces: list[tuple[int, bool]] = []  # (index, opens an inline module?)
        k = 0
        while k < len(keys):
            i = keys[k]
            k += 1
            t = toks[i]
            if t == "#" and (a := self.attribute(i)):
                after, inner, cfg_test = a
                if cfg_test and inner:
                    if not open_braces:
                        self.test_only = True
                        return
                    after = self.pairs.get(open_braces[-1][0], n)  # to the enclosing block's `}`
                elif cfg_test:
                    after = self.skip_item(after, inline)
                k = bisect.bisect_left(keys, after)
            elif t == "mod" and IDENT.match(self.tok(i + 1)) and self.tok(i + 2) == "{":
                inline.append(toks[i + 1])
                open_braces.append((i + 2, True))
                k = bisect.bisect_left(keys, i + 3)
            elif t == "{":
                open_braces.append((i, False))
            elif t == "}":
                if open_braces and open_braces.pop()[1]:
                    inline.pop()
            elif t == "crate" and self.tok(i + 1) == "::" and self.tok(i - 1) not in ("$", "::"):
                self.reference([], i + 2, self.lines[i])
            elif t == "super" and self.tok(i + 1) == "::" and self.tok(i - 1) != "::":
                here = list(self.module) + inline
                j = i
                while self.tok(j) == "super" and self.tok(j + 1) == "::":
                    if not here:
                        break
                    here.pop()
                    j += 2
                else:
                    self.reference(here, j, self.lines[i])

    def reference(self, base: list[str], i: int, line: int) -> None:
        paths: list[list[str]] = []
        self.use_tree(i, base, paths)
        for p in paths:
            self.refs.append((tuple(p), line))


def rust_module_of(rel: Path) -> Module | None:
    """The module a file under src/ is (src/lib.rs and src/main.rs: the root), or None."""
    parts = rel.parts
    if parts[0] == "bin":
        return None  # other binaries: crates of their own
    if len(parts) == 1 and parts[0] in ("lib.rs", "main.rs"):
        return ()
    if parts[-1] == "mod.rs":
        return tuple(parts[:-1])
    return tuple(parts[:-1]) + (parts[-1][:-3],)


def crate_name(cargo_toml: Path) -> str:
    text = cargo_toml.read_text(encoding="utf-8", errors="replace")
    m = re.search(r'^\[package\][^\[]*?^\s*name\s*=\s*"([^"]+)"', text, re.MULTILINE | re.DOTALL)
    return m.group(1) if m else cargo_toml.parent.name


def check_crate(root: Path, src: Path, graph: Graph) -> None:
    name = crate_name(src.parent / "Cargo.toml")
    unit = ("crate", name, src.relative_to(root).as_posix())
    files: dict[Module, list[RustFile]] = defaultdict(list)
    where: dict[int, str] = {}
    for dirpath, dirnames, filenames in os.walk(src):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS)
        for f in sorted(filenames):
            if not f.endswith(".rs"):
                continue
            path = Path(dirpath, f)
            module = rust_module_of(path.relative_to(src))
            if module is None:
                continue
            rf = RustFile(path.read_text(encoding="utf-8", errors="replace"), module)
            files[module].append(rf)
            where[id(rf)] = path.relative_to(root).as_posix()
    modules = set(files) | {()}
    for m in list(modules):  # every folder is a module too, even without mod.rs / a.rs
        for k in range(len(m)):
            modules.add(m[:k])
    test_only = {m for fs in files.values() for f in fs for m in f.test_modules}
    test_only |= {m for m, fs in files.items() if any(f.test_only for f in fs)}

    def under_test(m: Module) -> bool:
        return any(m[:k] in test_only for k in range(1, len(m) + 1))

    for module, fs in files.items():
        if under_test(module):
            continue
        for f in fs:
            for path, line in f.refs:
                k = len(path)
                while path[:k] not in modules:
                    k -= 1
                graph.add(unit, module, path[:k], (where[id(f)], line))


# ---------------------------------------------------------------------------------------------
# Python


def import_statements(body: list[ast.stmt]):
    """Every import statement in body and in the statements nested in it (function and class
    bodies, if/try/with/for/while/match blocks), without walking into expressions."""
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
            continue
        for field in ("body", "orelse", "finalbody", "handlers", "cases"):
            inner = getattr(node, field, None)
            if inner:
                yield from import_statements(inner)


def check_package(root: Path, top: Path, graph: Graph) -> None:
    unit = ("package", top.name, top.relative_to(root).as_posix())
    files: dict[Module, Path] = {}
    for dirpath, dirnames, filenames in os.walk(top):
        here = Path(dirpath)
        # Only folders with __init__.py are packages (and only below packages).
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and (here / d / "__init__.py").is_file())
        pkg = (top.name,) + here.relative_to(top).parts
        for f in sorted(filenames):
            if f.endswith(".py"):
                files[pkg if f == "__init__.py" else pkg + (f[:-3],)] = here / f
    modules = set(files)

    def known(path: tuple) -> Module | None:
        for k in range(len(path), 0, -1):
            if path[:k] in modules:
                return path[:k]
        return None

    for module, path in files.items():
        rel = path.relative_to(root).as_posix()
        source = path.read_bytes()
        if b"import" not in source:
            continue
        try:
            tree = ast.parse(source, filename=rel)
        except (SyntaxError, ValueError) as e:
            print(f"warning: {rel}: cannot parse ({e}); its imports are not checked", file=sys.stderr)
            continue
        package = module if path.name == "__init__.py" else module[:-1]
        for node in import_statements(tree.body):
            targets: list[Module | None] = []
            if isinstance(node, ast.Import):
                targets = [known(tuple(a.name.split("."))) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    if node.level > len(package):
                        continue  # above the top package
                    base = package[: len(package) - node.level + 1]
                    if node.module:
                        base += tuple(node.module.split("."))
                else:
                    base = tuple(node.module.split("."))
                for a in node.names:
                    name = base + (a.name,)
                    targets.append(name if name in modules else known(base))
            for target in targets:
                if target is not None:
                    graph.add(unit, module, target, (rel, node.lineno))


# ---------------------------------------------------------------------------------------------


def find_units(root: Path) -> tuple[list[Path], list[Path]]:
    """The src/ folders of Rust crates and the top folders of Python packages under root."""
    crates: list[Path] = []
    packages: list[Path] = []
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        if "pyvenv.cfg" in filenames:  # a virtual environment, whatever its name
            dirnames[:] = []
            continue
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and not d.startswith("."))
        in_fuzz = "fuzz" in here.relative_to(root).parts
        if "Cargo.toml" in filenames and (here / "src").is_dir() and not in_fuzz:
            crates.append(here / "src")
        if "__init__.py" in filenames and not (here.parent / "__init__.py").is_file():
            packages.append(here)
    return crates, packages


def describe(unit: tuple, folder: Module) -> str:
    kind, name, path = unit
    if kind == "crate":
        where = f"crate {name}" + (f", module {'::'.join(folder)}" if folder else "")
        return f"{where} ({'/'.join((path,) + folder)})"
    dotted = ".".join(folder)
    return f"package {dotted} ({'/'.join((path,) + folder[1:])})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Report import cycles between sibling modules of every Rust crate and Python package.")
    parser.add_argument("root", nargs="?", default=".", help="the folder to search (default: the current one)")
    args = parser.parse_args(argv)
    root = Path(args.root)
    if not root.is_dir():
        parser.error(f"{root} is not a folder")
    root = root.resolve()

    graph = Graph()
    crates, packages = find_units(root)
    for src in crates:
        check_crate(root, src, graph)
    for top in packages:
        check_package(root, top, graph)

    cycles = []
    for (unit, folder), edges in graph.folders.items():
        nodes = sorted(set(edges) | {w for e in edges.values() for w in e})
        for component in strongly_connected(nodes, edges):
            if len(component) > 1:
                cycles.append((describe(unit, folder), component, edges))
    cycles.sort(key=lambda c: (c[0], c[1]))
    for where, component, edges in cycles:
        print(f"cycle in {where}, {len(component)} modules: {', '.join(component)}")
        members = set(component)
        for a in component:
            for b, (file, line) in sorted(edges.get(a, {}).items()):
                if b in members:
                    print(f"    {a} -> {b}  ({file}:{line})")
    largest = max((len(c[1]) for c in cycles), default=0)
    print(f"{len(cycles)} import cycles, largest {largest} modules")
    return 1 if cycles else 0


if __name__ == "__main__":
    sys.exit(main())

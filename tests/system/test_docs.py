"""The docs stay true to the repository: README.md is a short front door, and every path and
link that README.md and docs/*.md name exists; docs/architecture.md's module table lists every
Rust module of every crate. Needs no renderer."""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
README_MAX_BYTES = 10240
COMMANDS = ("bash scripts/dev.sh report", "bash scripts/dev.sh test")
# A backticked word is a repository path when it starts with one of these folders.
TOP_FOLDERS = ("renderer", "wgsl", "py_harness", "scenes", "tests", "docs", "scripts", "fuzz", ".ci")
PATH_WORD = re.compile("^(?:" + "|".join(re.escape(f) for f in TOP_FOLDERS) + ")/")
FENCE = re.compile(r"^(```|~~~).*?^\1[ \t]*$", re.S | re.M)
CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.S)
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
ISSUE_NUMBER = re.compile(r"\bissues?\s*#?\s*\d+", re.I)
MODULE_TABLE_HEADER = re.compile(r"^\|\s*crate\s*\|\s*module\s*\|\s*what it is\s*\|\s*$", re.I)


def doc_pages(root: Path = ROOT) -> list[Path]:
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def prose(text: str) -> str:
    """The text without fenced code blocks (their examples are not claims about the repo)."""
    return FENCE.sub("", text)


def code_spans(text: str) -> list[str]:
    """Inline code spans, paragraph by paragraph (a stray backtick cannot swallow a page)."""
    spans = []
    for para in re.split(r"\n\s*\n", prose(text)):
        spans += [m.group(2).strip() for m in CODE_SPAN.finditer(para)]
    return spans


def _expand_braces(word: str) -> list[str]:
    m = re.search(r"\{([^{}]*)\}", word)
    if not m:
        return [word]
    out = []
    for alt in m.group(1).split(","):
        out += _expand_braces(word[: m.start()] + alt + word[m.end() :])
    return out


def repo_paths(text: str) -> list[str]:
    """Every word of an inline code span that names a path inside the repository."""
    paths = []
    for span in code_spans(text):
        for word in span.split():
            word = word.strip("\"'(),;")
            word = word.split("::")[0]  # pytest node ids
            word = re.sub(r":\d+$", "", word)  # file:line
            if PATH_WORD.match(word):
                paths += _expand_braces(word)
    return paths


def exists(root: Path, path: str) -> bool:
    """A path, a folder (trailing slash) or a glob (`*`, `?`, `<placeholder>`) that matches."""
    pattern = re.sub(r"<[^<>/]*>", "*", path).rstrip("/") or "."
    if any(c in pattern for c in "*?["):
        return any(root.glob(pattern))
    p = root / pattern
    return p.is_dir() if path.endswith("/") else p.exists()


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"`", "", heading.strip().lower())
    text = "".join(c for c in text if c in " -_" or unicodedata.category(c)[0] in "LMN")
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for line in prose(page.read_text(encoding="utf-8")).splitlines():
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        s = slug(m.group(1))
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}-{n}")
    return out


def broken_links(page: Path, root: Path = ROOT) -> list[str]:
    """Relative Markdown links whose file (or heading anchor) does not exist."""
    bad = []
    for target in LINK.findall(prose(page.read_text(encoding="utf-8"))):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, mailto: …
            continue
        file, _, anchor = target.partition("#")
        dest = (page.parent / file).resolve() if file else page
        if not dest.exists() or root.resolve() not in (dest, *dest.parents):
            bad.append(f"{page.relative_to(root)}: ({target}): no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{page.relative_to(root)}: ({target}): no such heading")
    return bad


def missing_paths(page: Path, root: Path = ROOT) -> list[str]:
    return [
        f"{page.relative_to(root)}: `{p}`" for p in repo_paths(page.read_text(encoding="utf-8")) if not exists(root, p)
    ]


def module_table(text: str) -> list[tuple[str, str]]:
    """(crate, module path) of every row of the `| crate | module | what it is |` table."""
    rows, inside = [], False
    for line in text.splitlines():
        if MODULE_TABLE_HEADER.match(line.strip()):
            inside = True
            continue
        if inside:
            if not line.strip().startswith("|"):
                break
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if set(cells[0]) <= set("-: "):
                continue
            rows.append((cells[0], cells[1].strip("`")))
    return rows


# --------------------------------------------------------------------------- the front door


def test_readme_is_a_short_front_door():
    size = README.stat().st_size
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes; at most {README_MAX_BYTES} (move detail to docs/)"


def test_readme_gives_the_two_commands_first():
    head = "\n".join(README.read_text(encoding="utf-8").splitlines()[:40])
    for cmd in COMMANDS:
        assert cmd in head, f"`{cmd}` is not in README.md's first 40 lines"


# --------------------------------------------------------------------------- links and paths


def test_every_relative_link_exists():
    bad = [b for page in doc_pages() for b in broken_links(page)]
    assert not bad, "broken links:\n" + "\n".join(bad)


def test_every_backticked_repo_path_exists():
    bad = [b for page in doc_pages() for b in missing_paths(page)]
    assert not bad, f"{len(bad)} named paths do not exist:\n" + "\n".join(bad)


def test_no_page_introduces_itself_by_issue_number():
    bad = [
        f"{page.relative_to(ROOT)}:{i}: {line.strip()}"
        for page in doc_pages()
        for i, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1)
        if ISSUE_NUMBER.search(line)
    ]
    assert not bad, "pages that name an issue number:\n" + "\n".join(bad)


# --------------------------------------------------------------------------- the architecture's module table


def test_module_table_lists_every_rust_module():
    listed = {path for _, path in module_table(ARCHITECTURE.read_text(encoding="utf-8"))}
    assert listed, "docs/architecture.md has no `| crate | module | what it is |` table"
    sources = sorted(p.relative_to(ROOT).as_posix() for p in ROOT.glob("renderer/*/src/**/*.rs"))
    unlisted = [p for p in sources if p not in listed]
    assert not unlisted, "modules missing from docs/architecture.md's table:\n" + "\n".join(unlisted)


def test_module_table_names_only_existing_files():
    rows = module_table(ARCHITECTURE.read_text(encoding="utf-8"))
    gone = [f"{crate}: {path}" for crate, path in rows if not (ROOT / path).is_file()]
    assert not gone, "rows of docs/architecture.md's module table that name no file:\n" + "\n".join(gone)


# --------------------------------------------------------------------------- the checkers themselves


@pytest.fixture
def planted(tmp_path: Path) -> Path:
    """A tiny repository whose docs hold one good and one broken thing of each kind."""
    (tmp_path / "docs").mkdir()
    (tmp_path / "scenes" / "multipass").mkdir(parents=True)
    (tmp_path / "scenes" / "multipass" / "mirror_stencil.json").write_text("{}")
    (tmp_path / "renderer" / "cpu" / "src").mkdir(parents=True)
    (tmp_path / "renderer" / "cpu" / "src" / "lib.rs").write_text("")
    (tmp_path / "docs" / "a.md").write_text("# A page\n\n## Its part\n")
    (tmp_path / "README.md").write_text(
        "# Front\n\n[good](docs/a.md#its-part) [bad file](docs/nope.md) [bad anchor](docs/a.md#nope)\n"
        "[web](https://example.com)\n\n"
        "`scenes/multipass/mirror_*.json` `scenes/multipass/` `scenes/<family>/` `out/not/checked.png`\n"
        "`scenes/multipass/mirror_typo.json` `scenes/blending/*.json` `renderer/{cpu,gpu}/src/`\n\n"
        "```\nscenes/in/a/fence.json is an example\n```\n\n"
        "| crate | module | what it is |\n| --- | --- | --- |\n"
        "| cpu | `renderer/cpu/src/lib.rs` | root |\n| cpu | `renderer/cpu/src/gone.rs` | stale |\n"
    )
    return tmp_path


def test_the_link_checker_finds_planted_breaks(planted: Path):
    bad = broken_links(planted / "README.md", planted)
    assert bad == ["README.md: (docs/nope.md): no such file", "README.md: (docs/a.md#nope): no such heading"]


def test_the_path_checker_finds_planted_breaks(planted: Path):
    bad = missing_paths(planted / "README.md", planted)
    assert bad == [
        "README.md: `scenes/multipass/mirror_typo.json`",
        "README.md: `scenes/blending/*.json`",
        "README.md: `renderer/gpu/src/`",
        "README.md: `renderer/cpu/src/gone.rs`",
    ]


def test_the_module_table_reader_sees_every_row(planted: Path):
    rows = module_table((planted / "README.md").read_text())
    assert rows == [("cpu", "renderer/cpu/src/lib.rs"), ("cpu", "renderer/cpu/src/gone.rs")]


def test_the_issue_pattern():
    assert ISSUE_NUMBER.search("## Shadow maps (issue 4)")
    assert ISSUE_NUMBER.search("see issue #12")
    assert not ISSUE_NUMBER.search("the issue's families")


def test_slugs_follow_github():
    assert slug("The lecture's comparison") == "the-lectures-comparison"
    assert slug("Passes: a small graph per frame") == "passes-a-small-graph-per-frame"
    assert slug("Texture compression: BC1") == "texture-compression-bc1"
    assert slug("`footprint serve`") == "footprint-serve"

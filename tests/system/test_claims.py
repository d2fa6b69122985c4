"""The claims registry (docs/claims.json, py_harness/core/claims.py) holds every comparative
claim the docs and the report print: each claim names a test that exists, each quote in the
docs is the registry's statement word for word, and no comparative word is printed outside a
quote unless the registry lists it as unregistered, with why (and that list has no stale
entry). Needs no renderer."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from py_harness.core import claims

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "py_harness/report/pages").glob("*.py"))]
STATUSES = {"holds", "false on some content", "expected failure"}
CODE_SPAN = re.compile(r"`[^`\n]*`")


def _text(page: Path) -> str:
    return page.read_text()


def _functions(path: Path) -> dict[str, ast.FunctionDef]:
    tree = ast.parse(path.read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}


def _is_strict_xfail(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        src = ast.unparse(d)
        if "xfail" in src and "strict=True" in src:
            return True
    return False


@pytest.mark.parametrize("claim", claims.registry()["claims"], ids=lambda c: c["id"])
def test_each_claim_names_a_test_that_exists(claim):
    assert set(claim) == {"id", "statement", "test", "status"}, claim
    assert claim["status"] in STATUSES, claim
    file, _, name = claim["test"].partition("::")
    path = ROOT / file
    assert path.is_file() and path.relative_to(ROOT).parts[0] == "tests", claim["test"]
    fns = _functions(path)
    assert name in fns, f"{claim['id']}: {claim['test']} does not exist"
    # an expected failure is a strict xfail, and only an expected failure is one
    assert _is_strict_xfail(fns[name]) == (claim["status"] == "expected failure"), claim["id"]


def test_claim_ids_are_unique():
    ids = [c["id"] for c in claims.registry()["claims"]]
    assert len(ids) == len(set(ids))


def test_the_pages_quote_claims_word_for_word():
    reg = claims.by_id()
    quoted = set()
    for page in PAGES:
        for m in claims.QUOTE_RE.finditer(_text(page)):
            cid, text = m.group(1), m.group(2)
            assert cid in reg, f"{page.relative_to(ROOT)} quotes unregistered claim {cid!r}"
            assert claims.normalise(text) == claims.normalise(reg[cid]["statement"]), (
                f"{page.relative_to(ROOT)}: claim {cid} is printed as {claims.normalise(text)!r}, the registry says "
                f"{reg[cid]['statement']!r}")
            quoted.add(cid)
    assert quoted == set(reg), f"registered but quoted nowhere: {sorted(set(reg) - quoted)}"


def test_no_comparative_word_outside_a_claim():
    """'beats', 'better than', 'worse than', 'outperforms' only inside a quoted claim, or where
    the registry lists the sentence as unregistered (with why); each such entry still matches."""
    unregistered = claims.registry()["unregistered"]
    used = set()
    found = []
    for page in PAGES:
        text = CODE_SPAN.sub(" ", claims.QUOTE_RE.sub(" ", _text(page)))
        rel = str(page.relative_to(ROOT))
        flat = claims.normalise(text)
        for m in claims.COMPARATIVE_RE.finditer(flat):
            around = flat[max(0, m.start() - 80):m.end() + 80]
            hit = [k for k, u in enumerate(unregistered) if u["where"] == rel and claims.normalise(u["text"]) in around]
            if hit:
                used.update(hit)
            else:
                found.append(f"{rel}: …{around}…")
    assert not found, "comparative claims that are neither quoted from docs/claims.json nor listed there:\n" + "\n".join(found)
    stale = [u for k, u in enumerate(unregistered) if k not in used]
    assert not stale, f"unregistered entries that match nothing (stale): {stale}"
    for u in unregistered:
        assert set(u) == {"where", "text", "why"} and u["why"], u


def test_quote_returns_the_statement_and_refuses_an_unknown_id():
    c = claims.registry()["claims"][0]
    assert claims.quote(c["id"]) == c["statement"]
    with pytest.raises(KeyError):
        claims.quote("no.such-claim")


def test_the_comparative_pattern_finds_what_it_must():
    assert claims.COMPARATIVE_RE.search("EWA beats the hardware filter")
    assert claims.COMPARATIVE_RE.search("is better than none")
    assert not claims.COMPARATIVE_RE.search("aliasing into beats that the exact filter does not have")
    assert re.fullmatch(r"[\w.\-]+", "filtering.fa16-beats-aniso16")

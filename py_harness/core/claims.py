"""The claims registry: every comparative claim that README, ``docs/`` and the report print,
each with the test that measures both sides of it in one run (``docs/claims.json``).

A page quotes a claim by id, never in its own words: in Markdown as
``<!-- claim ID -->statement<!-- /claim -->`` (``tests/system/test_claims.py`` checks that the
text between the markers is the registry's statement, that the id exists and that its test
exists), in the report's pages with :func:`quote`. A comparative word (``beats``, ``better
than``, ``worse than``, ``outperforms``) outside a quoted claim fails the same test, unless the
registry lists the sentence under ``unregistered`` with why it is not (yet) a claim.

To add a claim: write the test (both sides measured in the same run against the independent
ground truth), add ``{"id", "statement", "test"}`` to ``docs/claims.json``, and quote it.
"""

from __future__ import annotations

import json
import re
from functools import lru_cache

from .paths import REPO_ROOT

REGISTRY = REPO_ROOT / "docs" / "claims.json"
# ids are family.name: the syntax written as an example (``claim ID``) is no quote
QUOTE_RE = re.compile(r"<!-- claim ([\w\-]+\.[\w.\-]+) -->(.*?)<!-- /claim -->", re.S)
COMPARATIVE_RE = re.compile(r"\b(beats?|better than|worse than|outperforms?)\b(?! that)", re.I)


@lru_cache(maxsize=1)
def registry() -> dict:
    return json.loads(REGISTRY.read_text())


def by_id() -> dict[str, dict]:
    return {c["id"]: c for c in registry()["claims"]}


def quote(claim_id: str) -> str:
    """The statement of a registered claim, for a page to print (KeyError if there is none)."""
    return by_id()[claim_id]["statement"]


def normalise(text: str) -> str:
    return " ".join(text.split())

"""scripts/compare_runs.py, the check that a `--workers N` run equals a plain one: what it masks
on a report page (what depends on the run's times) and what it must still see."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from compare_runs import differences  # noqa: E402

PAGE = ("<p class='note'>measured: flat {flat} ms, phong {phong} ms per frame at 480×200 pixels; "
        "{fastest} is the fastest here. Flat and Gouraud evaluate the model per vertex.</p>"
        "<figcaption>FLIP against time per frame; Pareto front: {front}</figcaption>"
        "<p class='note'>built in {seconds} s</p>")


def _pages(tmp_path: Path, a: str, b: str) -> list[str]:
    """The differences between two runs whose only file is a shading page of these texts."""
    for name, text in (("a", a), ("b", b)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "shading.html").write_text(text, encoding="utf-8")
    return differences(tmp_path / "a", tmp_path / "b")


RUN = {"flat": "4.994", "phong": "2.849", "fastest": "phong", "front": "phong", "seconds": "4"}


def test_what_the_run_times_choose_is_masked(tmp_path):
    # two runs of the full report measured the same page with other times: another method was the
    # fastest and on the Pareto front, and the page took another second
    other = {"flat": "5.991", "phong": "6.676", "fastest": "gouraud", "front": "gouraud, phong", "seconds": "5"}
    assert _pages(tmp_path, PAGE.format(**RUN), PAGE.format(**other)) == []


@pytest.mark.parametrize("edit", [
    lambda p: p.replace("per vertex", "per pixel"),          # the prose itself
    lambda p: p.replace("480×200", "480×240"),               # the image size beside the times
    lambda p: p.replace("is the fastest here", "is the slowest here"),
])
def test_a_page_that_says_something_else_differs(tmp_path, edit):
    page = PAGE.format(**RUN)
    assert _pages(tmp_path, page, edit(page)) == ["shading.html: the pages differ beyond their times"]

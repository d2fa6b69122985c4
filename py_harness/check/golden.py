"""``python -m py_harness check SCENES_DIR --refs REFS_DIR``: render every scene under
SCENES_DIR and compare each with ``REFS_DIR/<relative path>.png``.

Exit 0 when every scene passes, 1 when any fails (a difference beyond its tolerance, or no
reference), 2 for bad input (no such folder, a bad tolerance file, a scene the renderer
refuses). ``--bless`` writes or replaces the references instead. ``--junit`` writes a JUnit
XML file (one test case per scene) and ``--html`` a page with expected, actual and FLIP map
for each failure.
"""

from __future__ import annotations

import argparse
import html
import math
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from ..core import metrics
from ..core.renderer import Renderer, RenderError
from ..core.scenes import list_scenes
from .tolerance import METRICS, ToleranceError, Tolerances

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2


@dataclass
class Verdict:
    """One image against its reference."""

    name: str
    passed: bool
    message: str
    values: dict[str, float] = field(default_factory=dict)
    expected: np.ndarray | None = None
    actual: np.ndarray | None = None


def measure(expected: np.ndarray, actual: np.ndarray) -> dict[str, float]:
    """Every metric of ``actual`` against ``expected`` (both H×W×4 uint8 sRGB)."""
    if np.array_equal(expected, actual):
        return {"flip": 0.0, "psnr": math.inf, "max": 0}
    _map, mean = metrics.flip(expected, actual)
    diff = int(np.abs(expected.astype(np.int16) - actual.astype(np.int16)).max())
    return {"flip": mean, "psnr": metrics.psnr(expected, actual), "max": diff}


def judge(name: str, expected: np.ndarray | None, actual: np.ndarray, metric: str,
          thresholds: dict[str, float]) -> Verdict:
    """Whether ``actual`` matches ``expected`` by ``metric`` within its threshold."""
    if expected is None:
        return Verdict(name, False, "no reference (write it with --bless)", actual=actual)
    if expected.shape != actual.shape:
        return Verdict(name, False, f"the image is {actual.shape[1]}×{actual.shape[0]}, the reference "
                                    f"{expected.shape[1]}×{expected.shape[0]}", expected=expected, actual=actual)
    values = measure(expected, actual)
    limit, value = thresholds[metric], values[metric]
    passed = value >= limit if metric == "psnr" else value <= limit
    relation = "at least" if metric == "psnr" else "at most"
    message = f"{metric} {value:.6g} ({relation} {limit:.6g} allowed)"
    return Verdict(name, passed, message, values, expected, actual)


def read_png(path: Path) -> np.ndarray | None:
    if not path.is_file():
        return None
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA")).copy()


def write_png(image: np.ndarray, path: Path) -> None:
    import footprint

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(footprint.png_bytes(np.ascontiguousarray(image)))


def write_junit(verdicts: list[Verdict], path: Path) -> None:
    suite = ET.Element("testsuite", name="footprint check", tests=str(len(verdicts)),
                       failures=str(sum(not v.passed for v in verdicts)))
    for v in verdicts:
        case = ET.SubElement(suite, "testcase", classname="footprint.check", name=v.name)
        if not v.passed:
            ET.SubElement(case, "failure", message=v.message).text = v.message
        else:
            ET.SubElement(case, "system-out").text = v.message
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


def write_html(verdicts: list[Verdict], out: Path) -> Path:
    """``out/index.html``: a row per failure with expected, actual and the FLIP map (its PNGs
    beside it in ``out/<scene>/``), then the scenes that passed."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for v in verdicts:
        if v.passed:
            continue
        d = out / v.name
        cells = []
        for label, image in (("expected", v.expected), ("actual", v.actual)):
            if image is not None:
                write_png(image, d / f"{label}.png")
                cells.append(f'<figure><img src="{html.escape(v.name)}/{label}.png"><figcaption>{label}</figcaption></figure>')
            else:
                cells.append(f"<figure><figcaption>no {label} image</figcaption></figure>")
        if v.expected is not None and v.actual is not None and v.expected.shape == v.actual.shape:
            magma = metrics.flip_magma(v.expected, v.actual)
            Image.fromarray(magma).save(d / "flip.png")
            cells.append(f'<figure><img src="{html.escape(v.name)}/flip.png"><figcaption>FLIP map</figcaption></figure>')
        rows.append(f"<section><h2>{html.escape(v.name)}: {html.escape(v.message)}</h2>{''.join(cells)}</section>")
    passed = "".join(f"<li>{html.escape(v.name)}: {html.escape(v.message)}</li>" for v in verdicts if v.passed)
    failed = sum(not v.passed for v in verdicts)
    page = (
        "<!doctype html><meta charset=utf-8><title>footprint check</title>"
        "<style>body{font-family:sans-serif}figure{display:inline-block;margin:4px}"
        "img{image-rendering:pixelated;max-width:30vw}</style>"
        f"<h1>footprint check: {failed} of {len(verdicts)} failed</h1>{''.join(rows)}"
        f"<h2>passed</h2><ul>{passed}</ul>"
    )
    (out / "index.html").write_text(page, encoding="utf-8")
    return out / "index.html"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", type=Path, help="folder of scenes (every *.json under it)")
    p.add_argument("--refs", type=Path, required=True, help="folder of references: <relative path>.png")
    p.add_argument("--bless", action="store_true", help="write or replace the references")
    p.add_argument("--junit", type=Path, help="write a JUnit XML file here")
    p.add_argument("--html", type=Path, help="write a page of the failures into this folder")
    p.add_argument("--metric", choices=METRICS, default="flip", help="what decides (default flip)")
    p.add_argument("--tolerance", type=Path, help="tolerances per scene and adapter (TOML or JSON)")
    p.add_argument("--adapter", help="the adapter whose name contains this")


def run(args: argparse.Namespace) -> int:
    def bad(message: str) -> int:
        print(f"error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT

    if not args.scenes.is_dir():
        return bad(f"{args.scenes}: no such folder of scenes")
    if args.refs.exists() and not args.refs.is_dir():
        return bad(f"{args.refs}: is not a folder")
    try:
        tolerances = Tolerances.load(args.tolerance)
    except ToleranceError as e:
        return bad(str(e))
    scenes = list_scenes(args.scenes)
    if not scenes:
        return bad(f"{args.scenes}: no scene (*.json) under it")
    # Every scene is rendered before anything is written: bad input leaves no half-blessed folder.
    images: list[tuple[str, np.ndarray]] = []
    adapter = ""
    with Renderer() as r:
        for path in scenes:
            name = path.relative_to(args.scenes).with_suffix("").as_posix()
            try:
                res = r.render(path, adapter=args.adapter, linear=False, stats=True)
            except RenderError as e:
                return bad(f"{name}:\n{e.message}")
            adapter = adapter or res.stats.get("adapter", {}).get("name", "")
            images.append((name, res.srgb))
    verdicts: list[Verdict] = []
    for name, image in images:
        ref = args.refs / f"{name}.png"
        if args.bless:
            write_png(image, ref)
            print(f"blessed {ref}")
            continue
        v = judge(name, read_png(ref), image, args.metric, tolerances.of(name, adapter))
        verdicts.append(v)
        print(f"{'ok  ' if v.passed else 'FAIL'} {name}: {v.message}")
    if args.bless:
        return EXIT_PASS
    if args.junit:
        write_junit(verdicts, args.junit)
    if args.html:
        print(f"wrote {write_html(verdicts, args.html)}")
    failed = sum(not v.passed for v in verdicts)
    print(f"{len(verdicts) - failed} passed, {failed} failed")
    return EXIT_FAIL if failed else EXIT_PASS

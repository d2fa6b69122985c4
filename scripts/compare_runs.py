"""Two output folders of the harness (a report, a chart, a sweep) compared, timings aside:
``python scripts/compare_runs.py A B`` prints every difference and exits 1 if there is one.

What "the same" means (the check that a ``--workers N`` run equals a plain one):
- the same files and folders;
- rendered images (PNG without matplotlib's mark, .npy, .gif) and every other file byte for byte;
- CSV: the same header and rows, cell for cell, except timing columns (:data:`TIMING`);
- JSON: the same structure and values, except values under timing keys;
- HTML: the same text once numbers given in ms, s or × (times and time ratios), numbers in table
  cells (the tables show the CSV/JSON compared above), the date, Pareto fronts, the method named
  the fastest and the mip generation pass (see :data:`_HTML_RUN`) are masked;
- matplotlib figures (PNG with ``Software: Matplotlib``): present in both; a figure may plot
  times, so its pixels are not compared (the numbers behind it are, in its CSV/JSON).
"""

from __future__ import annotations

import csv
import io
import json
import re
import sys
from pathlib import Path

# keys and columns that hold a time, a rate, a time ratio, what is chosen by time (a Pareto
# front of error against time), where and when something ran (the machine's load), and the
# passes of a frame with their times (which passes ran depends on the warm renderer's caches:
# a texture's mips are generated the first time a renderer meets it)
TIMING = re.compile(r"(^|_)(ms|s|seconds|time|wall|gpu|cost|relative|worker|date|fps|speedup|vs_none|pareto"
                    r"|load_average|passes|ns)($|_)"
                    r"|^(time_ms|median_gpu_ms|median_wall_ms|upload_ms|gpu_ms|time_vs_none)$", re.I)
# in HTML: "3.2 ms", "18 s", "1.52×" (and the stats of a render shown in a <pre>)
_HTML_TIME = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?\s?(?:ms|GPU ms|s\b|×)")
# a table cell's number: the pages' tables show the CSV/JSON beside them, which are compared
# column by column (timing columns aside); here the cells are not told apart
_HTML_CELL = re.compile(r"(<td[^>]*>)(?:[-+]?(?:\d[\d.,]*(?:e[-+]?\d+)?|inf|nan)|yes|)(</td>)", re.I)
_HTML_STATS_TIME = re.compile(r'("[a-z_]*(?:_ms|_s|seconds)"\s*:\s*)-?[\d.e+-]+')


def is_timing(key: str) -> bool:
    return bool(TIMING.search(str(key)))


def _json_diff(a, b, where: str, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if is_timing(k):
                continue
            if k not in a or k not in b:
                out.append(f"{where}/{k}: only in {'B' if k not in a else 'A'}")
            else:
                _json_diff(a[k], b[k], f"{where}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: {len(a)} items against {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            _json_diff(x, y, f"{where}/{i}", out)
    elif a != b and not (a != a and b != b):  # NaN equals NaN here
        out.append(f"{where}: {a!r} against {b!r}")


def _csv_diff(a: str, b: str, out: list[str]) -> None:
    ra, rb = list(csv.reader(io.StringIO(a))), list(csv.reader(io.StringIO(b)))
    if not ra or not rb or ra[0] != rb[0]:
        out.append(f"header {ra[:1]} against {rb[:1]}")
        return
    keep = [i for i, c in enumerate(ra[0]) if not is_timing(c)]
    if len(ra) != len(rb):
        out.append(f"{len(ra) - 1} rows against {len(rb) - 1}")
    for n, (x, y) in enumerate(zip(ra[1:], rb[1:]), 1):
        dx, dy = [x[i] for i in keep if i < len(x)], [y[i] for i in keep if i < len(y)]
        if dx != dy:
            out.append(f"row {n}: {dx} against {dy}")


def _is_figure(data: bytes) -> bool:
    return data[:8] == b"\x89PNG\r\n\x1a\n" and b"Matplotlib" in data[:4096]


# what a page says that depends on times or on the warm renderer's history: the date and the
# run's seconds, what is chosen by time (a Pareto front of error against time, the fastest
# method), and the mip generation pass, which runs the first time a renderer meets a texture
# (the same between a full report and `--page X`)
_HTML_RUN = [(re.compile(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d UTC"), "#date"),
             (re.compile(r"(<td>report_seconds</td><td>)\d+"), r"\1#"),
             (re.compile(r"Pareto front:? [^'<]*"), "Pareto front: #"),
             (re.compile(r"[^;.<>]* is the fastest here"), "# is the fastest here"),
             (re.compile(r"mipgen \(compute\), "), "")]


def _html_mask(text: str) -> str:
    text = _HTML_STATS_TIME.sub(r"\1#", _HTML_TIME.sub("#", text))
    text = _HTML_CELL.sub(r"\1#\2", text)
    for pat, rep in _HTML_RUN:
        text = pat.sub(rep, text)
    return text


def differences(a: Path, b: Path) -> list[str]:
    """Every difference between the folders ``a`` and ``b`` (hidden files, the runs' scratch and
    task stores, are not compared)."""
    def listing(root: Path) -> dict[str, Path]:
        return {p.relative_to(root).as_posix() + ("/" if p.is_dir() else ""): p for p in root.rglob("*")
                if not any(q.startswith(".") for q in p.relative_to(root).parts)}

    la, lb = listing(Path(a)), listing(Path(b))
    out = [f"{k}: only in A" for k in sorted(set(la) - set(lb))] + [f"{k}: only in B" for k in sorted(set(lb) - set(la))]
    for k in sorted(set(la) & set(lb)):
        if k.endswith("/"):
            continue
        da, db = la[k].read_bytes(), lb[k].read_bytes()
        if da == db:
            continue
        found: list[str] = []
        if k.endswith(".csv"):
            _csv_diff(da.decode(), db.decode(), found)
        elif k.endswith(".json"):
            _json_diff(json.loads(da), json.loads(db), "", found)
        elif k.endswith(".html"):
            if _html_mask(da.decode()) != _html_mask(db.decode()):
                found.append("the pages differ beyond their times")
        elif _is_figure(da) and _is_figure(db):
            continue
        else:
            found.append("bytes differ")
        out += [f"{k}: {f}" for f in found]
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    diffs = differences(Path(argv[0]), Path(argv[1]))
    for d in diffs:
        print(d)
    print(f"{len(diffs)} difference(s)", file=sys.stderr)
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

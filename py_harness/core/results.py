"""What a chart leaves behind: its JSON summary and CSV rows."""

from __future__ import annotations

import csv
import json
import platform
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np


def json_default(o):
    """JSON for the NumPy scalars and arrays and the paths that results carry."""
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def summary_head(chart: str, opts, info: Mapping) -> dict:
    """What every chart's JSON starts with: the command that made it, its options, the adapter
    and the platform."""
    return {
        "command": f"python -m py_harness chart {chart}" + (" --quick" if opts.quick else ""),
        "options": {k: (str(v) if isinstance(v, Path) else v) for k, v in opts.__dict__.items()},
        "adapter": info.get("adapter"),
        "platform": platform.platform(),
    }


def write_results(out: Path, stem: str, summary: Mapping, rows: Sequence[Mapping], fields: Sequence[str] | None = None) -> None:
    """``<stem>.json`` (the whole summary) and ``<stem>.csv`` (one line per row; ``fields``
    default to every key the rows have, in first-seen order) in ``out``."""
    (out / f"{stem}.json").write_text(json.dumps(summary, indent=2, default=json_default))
    if fields is None:
        fields = list(dict.fromkeys(k for r in rows for k in r))
    write_csv(out / f"{stem}.csv", rows, fields)


def write_csv(path: Path, rows: Sequence[Mapping], fields: Sequence[str]) -> None:
    """One line per row, the ``fields`` columns (other keys left out)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fields), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)

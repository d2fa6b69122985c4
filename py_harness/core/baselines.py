"""Per-method, per-point baselines: each method's measured error at each point of a sweep or
chart, committed per adapter, so a test fails when *that* method regresses — not only when it
gets worse than the worst method.

A baseline is ``tests/baselines/<adapter>/<suite>.json``: the values (``{method: {point:
{metric: value}}}``), the commit and adapter they were measured on and the command that
regenerates them. ``python -m pytest <the suite's tests> --bless`` rewrites them from the run
(the tests then pass and the diff shows what moved); review the diff before committing it.

What a comparison asserts, per method and point (``Tolerance``; its ``error`` names the
lower-is-better metric held, FLIP unless a suite measures another error: the shading sweeps'
highlight error, mip generation's RMSE, blending's composite error):

- the error at most ``ratio`` × baseline + ``floor``;
- the error not below (baseline − ``floor``) / ``ratio``: an improvement that large is either a
  better method — bless it, so the baseline tightens — or a broken metric (a FLIP that returns
  0 fails here);
- PSNR (higher is better) at least baseline − ``psnr_drop_db`` (a cross-check: the two
  metrics must agree that nothing regressed);
- every baselined method and point measured, and nothing measured without a baseline.

To baseline a new sweep or chart: collect ``{label: {point: {"flip": f, "psnr": p}}}`` in its
test and call ``check(suite, renderer, measured, bless=bless)`` (the ``bless`` fixture of
``tests/conftest.py``); then run the test once with ``--bless`` and commit the file.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from .paths import REPO_ROOT

BASELINE_DIR = REPO_ROOT / "tests" / "baselines"
ANY_ADAPTER = "any"


@dataclass(frozen=True)
class Tolerance:
    ratio: float = 1.5
    floor: float = 0.002  # FLIP units: renders are deterministic per adapter, this absorbs driver patch noise
    psnr_drop_db: float = 1.0
    error: str | tuple[str, ...] = "flip"  # the lower-is-better metric(s) that ratio and floor bound

    def errors(self) -> tuple[str, ...]:
        return (self.error,) if isinstance(self.error, str) else tuple(self.error)


DEFAULT = Tolerance()
PSNR_CAP = 99.0  # identical images have PSNR +inf; compared as this


def adapter_key(info: Mapping) -> str:
    """A file-name key for an adapter: its driver and driver version (``llvmpipe-mesa-22.3.6-llvm-15.0.6``)."""
    a = info.get("adapter", info)
    raw = f"{a.get('driver') or a.get('name') or 'unknown'} {a.get('driver_info') or ''}"
    return re.sub(r"[^a-z0-9.]+", "-", raw.lower()).strip("-")


def adapter_matches(pattern: str, info: Mapping) -> bool:
    """Whether an exemption's adapter (``any`` or a substring of the adapter key) names this one."""
    return pattern == ANY_ADAPTER or pattern.lower() in adapter_key(info)


def path_for(suite: str, info: Mapping) -> Path:
    return BASELINE_DIR / adapter_key(info) / f"{suite}.json"


def _commit() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO_ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _num(v) -> float | None:
    if v is None:
        return None
    v = float(v)
    if math.isnan(v):
        return None
    return min(v, PSNR_CAP) if math.isinf(v) and v > 0 else v


def normalise(measured: Mapping) -> dict:
    return {str(lab): {str(x): {k: _num(v) for k, v in vals.items()} for x, vals in pts.items()}
            for lab, pts in measured.items()}


def bless(suite: str, info: Mapping, measured: Mapping, *, command: str) -> Path:
    p = path_for(suite, info)
    p.parent.mkdir(parents=True, exist_ok=True)
    a = info.get("adapter", info)
    doc = {"suite": suite, "command": command, "commit": _commit(),
           "adapter": {k: a.get(k) for k in ("name", "driver", "driver_info", "backend")},
           "values": normalise(measured)}
    p.write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n")
    return p


def load(suite: str, info: Mapping) -> dict | None:
    p = path_for(suite, info)
    return json.loads(p.read_text()) if p.is_file() else None


def compare(baseline: Mapping, measured: Mapping, tol: Tolerance = DEFAULT) -> list[str]:
    """Each way ``measured`` departs from ``baseline["values"]`` (empty: it holds)."""
    base = baseline["values"]
    got = normalise(measured)
    out = []
    for lab, pts in got.items():
        if lab not in base:
            out.append(f"{lab}: no baseline (a new method: bless it)")
            continue
        for x, vals in pts.items():
            b = base[lab].get(x)
            if b is None:
                out.append(f"{lab} [{x}]: no baseline for this point (bless it)")
                continue
            for e in tol.errors():
                name = "FLIP" if e == "flip" else e
                f, bf = vals.get(e), b.get(e)
                if (f is None) != (bf is None):
                    out.append(f"{lab} [{x}]: {name} {f} where the baseline has {bf} (a render that failed or recovered)")
                elif f is not None:
                    if f > tol.ratio * bf + tol.floor:
                        out.append(f"{lab} [{x}]: {name} {f:.5f} > {tol.ratio} × baseline {bf:.5f} + {tol.floor}")
                    elif f < (bf - tol.floor) / tol.ratio:
                        out.append(f"{lab} [{x}]: {name} {f:.5f} < (baseline {bf:.5f} − {tol.floor}) / {tol.ratio}: "
                                   f"better than measured before — a broken metric, or an improvement to bless")
            p, bp = vals.get("psnr"), b.get("psnr")
            if p is not None and bp is not None and p < bp - tol.psnr_drop_db:
                out.append(f"{lab} [{x}]: PSNR {p:.2f} dB < baseline {bp:.2f} − {tol.psnr_drop_db} dB")
    for lab, pts in base.items():
        missing = [x for x in pts if lab not in got or x not in got[lab]]
        if missing:
            out.append(f"{lab}: baselined but not measured at {missing}")
    return out


def check(suite: str, info: Mapping, measured: Mapping, *, bless_it: bool, command: str,
          tol: Tolerance = DEFAULT) -> list[str]:
    """Bless (write the baseline, return no problems) or compare with the committed baseline."""
    if bless_it:
        bless(suite, info, measured, command=command)
        return []
    b = load(suite, info)
    if b is None:
        shown = path_for(suite, info)
        shown = shown.relative_to(REPO_ROOT) if shown.is_relative_to(REPO_ROOT) else shown
        return [f"no baseline {shown} for adapter {adapter_key(info)!r}: "
                f"measure one with `{command}`"]
    return compare(b, measured, tol)

"""How close an image must be to its reference: a threshold per metric, by adapter and scene.

A tolerance file is JSON or TOML (by its suffix)::

    [default]                       # every scene, every adapter
    flip = 0.002
    [adapters.llvmpipe]             # adapters whose name contains "llvmpipe"
    max = 0
    [scenes."filtering/gravel_plane"]           # a scene, by its path under SCENES_DIR without .json
    flip = 0.01
    [scenes."filtering/gravel_plane".adapters.NVIDIA]
    flip = 0.03

Later tables override earlier ones, key by key: the built-in defaults (:data:`DEFAULTS`), then
``default``, ``adapters`` (each whose name is in the adapter's name), the scene's table, and the
scene's ``adapters``. Keys are the metrics: ``flip`` (mean LDR-FLIP at most), ``psnr`` (dB at
least), ``max`` (largest difference of one 8-bit channel at most).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import tomllib

METRICS = ("flip", "psnr", "max")

# lavapipe renders the same bytes on every run (the determinism test), so on it a reference
# is matched all but exactly; a GPU's driver may round differently from one version to the next.
SOFTWARE_ADAPTERS = ("llvmpipe", "lavapipe", "SwiftShader")
DEFAULTS = {
    "software": {"flip": 0.0005, "psnr": 60.0, "max": 1},
    "gpu": {"flip": 0.01, "psnr": 40.0, "max": 8},
}


class ToleranceError(ValueError):
    """A tolerance file that cannot be read or has a wrong key (bad input)."""


@dataclass(frozen=True)
class Tolerances:
    table: Mapping

    @classmethod
    def load(cls, path: Path | None) -> "Tolerances":
        if path is None:
            return cls({})
        try:
            text = Path(path).read_text(encoding="utf-8")
            table = tomllib.loads(text) if Path(path).suffix == ".toml" else json.loads(text)
        except (OSError, UnicodeError, ValueError) as e:
            raise ToleranceError(f"{path}: {e}") from None
        problems = list(_problems(table))
        if problems:
            raise ToleranceError("\n".join(f"{path}: {p}" for p in problems))
        return cls(table)

    def of(self, scene: str, adapter: str) -> dict[str, float]:
        """The thresholds for ``scene`` (its path under SCENES_DIR without .json) on ``adapter``."""
        kind = "software" if any(s.lower() in adapter.lower() for s in SOFTWARE_ADAPTERS) else "gpu"
        out = dict(DEFAULTS[kind])
        layers = [self.table.get("default", {})]
        layers += [t for name, t in self.table.get("adapters", {}).items() if name.lower() in adapter.lower()]
        own = self.table.get("scenes", {}).get(scene, {})
        layers.append({k: v for k, v in own.items() if k != "adapters"})
        layers += [t for name, t in own.get("adapters", {}).items() if name.lower() in adapter.lower()]
        for layer in layers:
            out.update(layer)
        return out


def _thresholds(table, at: str):
    if not isinstance(table, Mapping):
        yield f"{at}: must be a table"
        return
    for k, v in table.items():
        if k == "adapters" and at.startswith("/scenes/"):
            continue
        if k not in METRICS:
            yield f"{at}/{k}: unknown metric (one of {', '.join(METRICS)})"
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            yield f"{at}/{k}: {v!r} must be a finite number"


def _problems(table):
    if not isinstance(table, Mapping):
        yield "the file must hold a table"
        return
    for key in table:
        if key not in ("default", "adapters", "scenes"):
            yield f"/{key}: unknown key (default, adapters or scenes)"
    yield from _thresholds(table.get("default", {}), "/default")
    for group in ("adapters", "scenes"):
        entries = table.get(group, {})
        if not isinstance(entries, Mapping):
            yield f"/{group}: must be a table"
            continue
        for name, t in entries.items():
            yield from _thresholds(t, f"/{group}/{name}")
            if group == "scenes" and isinstance(t, Mapping):
                for a, ta in (t.get("adapters") or {}).items():
                    yield from _thresholds(ta, f"/scenes/{name}/adapters/{a}")

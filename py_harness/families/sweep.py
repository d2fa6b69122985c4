"""``python -m py_harness sweep SPEC.json [--out DIR] [--workers N | --ray ADDRESS]``: a method
swept over a grid of scene variants.

The spec (see docs/sweep.md)::

    {"base": "../scenes/filtering/gravel_plane.json",        # relative to the spec file
     "grid": {"/samplers/trilinear/lod_bias": [-1, 0, 1],     # JSON pointer -> values
              "/camera/eye/1": [0.2, 0.6, 1.0]},
     "combine": "cross",                                      # or "zip"
     "methods": {"trilinear": {}, "16x aniso": {"/samplers/trilinear/max_anisotropy": 16}},
     "reference": "ground_truth",                             # or a method's name
     "max_side": 128, "gt_samples": 8, "frames": 1}

One task per variant (:func:`variant_task`, run by :mod:`..core.cluster`): every method's
render and the reference, scored on the worker; the texture files travel as blobs. Rows
(one per variant and method: its index, the grid's values, the method, FLIP/PSNR/SSIM against
the reference, the renderer's times) are streamed to ``sweep.csv`` or ``sweep.parquet`` in the
variants' order while the tasks run, so a sweep of 10⁵ variants holds only a window of them.
At the end, ``sweep.png``: the mean error over the grid's first two parameters, per method."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np
from tqdm import tqdm

from ..core import metrics
from ..core.charts import draws, pyplot
from ..core.cluster import BLOB_PREFIX, Blobs, Executor, LocalExecutor, Outcome, Task, blob_ref
from ..core.renderer import RenderError
from ..core.scenes import fit, load_scene, split_pointer, variant
from ..core.timing import render_timed
from ..oracles import ground_truth

GROUND_TRUTH = "ground_truth"
TIMING_FIELDS = ("median_gpu_ms", "median_wall_ms", "task_s", "worker")


class SpecError(ValueError):
    """A sweep spec that cannot be run: each problem with its JSON pointer."""

    def __init__(self, path: Path, problems: list[tuple[str, str]]):
        self.path, self.problems = path, problems
        super().__init__("\n".join(f"{path}: {p or '/'}: {m}" for p, m in problems))


@dataclass
class Spec:
    path: Path
    base: dict
    base_dir: Path
    grid: dict[str, list]
    combine: str
    methods: dict[str, dict]
    reference: str
    max_side: int
    gt_samples: int
    frames: int

    @property
    def variants(self) -> int:
        sizes = [len(v) for v in self.grid.values()]
        if not sizes:
            return 1
        return math.prod(sizes) if self.combine == "cross" else sizes[0]

    def points(self) -> Iterator[dict[str, Any]]:
        """Each variant's values by pointer, in order (lazily: 10⁵ of them are never a list)."""
        keys = list(self.grid)
        combos = itertools.product(*self.grid.values()) if self.combine == "cross" else zip(*self.grid.values())
        for vals in combos:
            yield dict(zip(keys, vals))


def load_spec(path: Path) -> Spec:
    """Parse and check a spec; :class:`SpecError` with every problem."""
    path = Path(path).resolve()
    problems: list[tuple[str, str]] = []
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise SpecError(path, [("", str(e))]) from None
    if not isinstance(raw, dict):
        raise SpecError(path, [("", "a sweep spec is a JSON object")])
    known = {"base", "grid", "combine", "methods", "reference", "max_side", "gt_samples", "frames"}
    problems += [(f"/{k}", "unknown field") for k in raw if k not in known]
    base, base_dir = {}, path.parent
    if not isinstance(raw.get("base"), str):
        problems.append(("/base", "the base scene's file (relative to the spec) is required"))
    else:
        bp = (path.parent / raw["base"]).resolve()
        try:
            base, base_dir = load_scene(bp), bp.parent
        except (OSError, ValueError) as e:
            problems.append(("/base", f"{bp}: {e}"))
    grid = raw.get("grid", {})
    if not isinstance(grid, dict) or not grid:
        problems.append(("/grid", "an object of JSON pointers to lists of values is required"))
        grid = {}
    for ptr, vals in grid.items():
        where = "/grid/" + ptr.replace("~", "~0").replace("/", "~1")
        try:
            split_pointer(ptr)
        except ValueError as e:
            problems.append((where, str(e)))
        if not isinstance(vals, list) or not vals:
            problems.append((where, "a non-empty list of values"))
    combine = raw.get("combine", "cross")
    if combine not in ("cross", "zip"):
        problems.append(("/combine", "cross or zip"))
    elif combine == "zip" and len({len(v) for v in grid.values() if isinstance(v, list)}) > 1:
        problems.append(("/grid", "zip needs lists of one length"))
    methods = raw.get("methods", {"as is": {}})
    if not isinstance(methods, dict) or not methods or not all(isinstance(v, dict) for v in methods.values()):
        problems.append(("/methods", "an object of method names to {pointer: value} overrides"))
        methods = {}
    reference = raw.get("reference", GROUND_TRUTH)
    if reference != GROUND_TRUTH and reference not in methods:
        problems.append(("/reference", f"{GROUND_TRUTH!r} or one of the methods"))
    ints = {}
    for k, default, lo in (("max_side", 128, 8), ("gt_samples", 8, 1), ("frames", 1, 1)):
        v = raw.get(k, default)
        if not isinstance(v, int) or isinstance(v, bool) or v < lo:
            problems.append((f"/{k}", f"an integer ≥ {lo}"))
            v = default
        ints[k] = v
    if problems:
        raise SpecError(path, problems)
    return Spec(path, base, base_dir, {k: list(v) for k, v in grid.items()}, combine, methods, reference, **ints)


# --------------------------------------------------------------------------- the task (on a worker)


def _files(scene: Mapping) -> Iterator[tuple[dict, str]]:
    """The scene's file references: (the dict holding ``file``, its value)."""
    for tex in (scene.get("textures") or {}).values():
        if isinstance(tex, dict) and isinstance(tex.get("file"), str):
            yield tex, tex["file"]
    for obj in scene.get("objects") or []:
        mesh = obj.get("mesh") if isinstance(obj, dict) else None
        o = mesh.get("obj") if isinstance(mesh, dict) else None
        if isinstance(o, dict) and isinstance(o.get("file"), str):
            yield o, o["file"]


def ship_files(scene: dict, base_dir: Path, blobs: Blobs, seen: dict[str, str]) -> tuple[str, ...]:
    """Replace the scene's files by ``blob:<digest>`` (in place); their digests."""
    out = []
    for holder, f in _files(scene):
        if f.startswith(BLOB_PREFIX):
            out.append(f[len(BLOB_PREFIX):])
            continue
        p = str((base_dir / f).resolve())
        if p not in seen:
            seen[p] = blobs.add_file(p)
        holder["file"] = blob_ref(seen[p])
        out.append(seen[p])
    return tuple(dict.fromkeys(out))


def variant_task(ctx, *, index: int, params: Mapping[str, Any], scene: dict, methods: Mapping[str, Mapping],
                 reference: str, gt_samples: int, frames: int, gt_tiles: bool = False) -> list[dict]:
    """Render one variant with every method and score each against the reference: its rows.
    A method whose render fails is a row with its error; the others are still scored. With
    ``gt_tiles`` the ground truth is the driver's (tile tasks of their own): the rows carry
    their images (``_image``) instead of scores, for :func:`score_rows` there."""
    scene = ctx.local(scene)
    work = ctx.out / ".work"
    images, rows = {}, []
    for name, over in methods.items():
        row = {"index": index, **{k: _cell(v) for k, v in params.items()}, "method": name}
        try:
            t = render_timed(ctx.renderer, variant(scene, dict(over)), base_dir=work, workdir=work, name="m",
                             frames=frames, keep_png=False)
            images[name] = np.nan_to_num(t.linear.astype(np.float64), nan=0.0)
            row.update(median_gpu_ms=t.median_gpu_ms, median_wall_ms=t.median_wall_ms, error="")
        except RenderError as e:  # the row says what failed: each problem's pointer (not the scratch file's name)
            row["error"] = "; ".join(f"{p.pointer or '/'}: {p.message}" for p in e.problems) or e.message
        rows.append(row)
    if gt_tiles:
        for row in rows:
            row["_image"] = images.get(row["method"])
        return rows
    if reference == GROUND_TRUTH:
        ref = ground_truth.render(scene, base_dir=work, k=gt_samples)
    else:
        ref = images.get(reference)
    return score_rows(rows, images, ref, reference)


def score_rows(rows: list[dict], images: Mapping[str, np.ndarray], ref: np.ndarray | None, reference: str) -> list[dict]:
    """Each row's FLIP, PSNR and SSIM against the reference image (``rows``, changed in place)."""
    for row in rows:
        img = images.get(row["method"])
        if img is None or ref is None:
            if not row["error"]:
                row["error"] = f"no reference: {reference} failed"
            continue
        row.update(flip=metrics.flip(ref, img, linear=True)[1], psnr=metrics.psnr(ref, img, linear=True),
                   ssim=metrics.ssim(ref, img, linear=True))
    return rows


def _cell(v: Any) -> Any:
    return v if isinstance(v, (int, float, str, bool)) or v is None else json.dumps(v)


# --------------------------------------------------------------------------- the driver


def tasks(spec: Spec, blobs: Blobs, tile_samples: int = ground_truth.TILE_SAMPLES) -> Iterator[Task]:
    """Per variant, the task that renders it, then, where the ground truth is its reference and
    bigger than ``tile_samples`` samples, the tasks of its tiles (:func:`outcomes_by_variant`
    puts them together)."""
    base = fit(spec.base, spec.max_side)
    seen: dict[str, str] = {}
    for i, params in enumerate(spec.points()):
        sc = variant(base, params)
        digests = ship_files(sc, spec.base_dir, blobs, seen)
        out = sc.get("output", {})
        samples = int(out.get("width", 256)) * int(out.get("height", 256)) * spec.gt_samples ** 2
        tiled = spec.reference == GROUND_TRUTH and samples > tile_samples
        yield Task("py_harness.families.sweep:variant_task",
                   {"index": i, "params": params, "scene": sc, "methods": spec.methods, "reference": spec.reference,
                    "gt_samples": spec.gt_samples, "frames": spec.frames, "gt_tiles": tiled},
                   digests, label=f"variant {i}")
        if tiled:
            yield from ground_truth.tile_tasks(sc, base_dir=".", k=spec.gt_samples, tile_samples=tile_samples,
                                               blobs=digests, label=f"variant {i} ground truth")


def outcomes_by_variant(spec: Spec, outcomes: Iterator[Outcome], tile_samples: int = ground_truth.TILE_SAMPLES
                        ) -> Iterator[tuple[Outcome, list[dict] | None, float]]:
    """Per variant, from the outcomes of :func:`tasks` (in order): its render task's outcome, its
    scored rows (None if that task failed) and the seconds of its tasks. A ground truth in tiles
    is put together here and the rows are scored against it."""
    for got in outcomes:
        a = got.task.args
        if not a.get("gt_tiles"):
            yield got, got.value if got.ok else None, got.seconds
            continue
        out = a["scene"].get("output", {})
        n = len(ground_truth.tile_rows(int(out.get("width", 256)), int(out.get("height", 256)), spec.gt_samples,
                                       tile_samples))
        tiles = [next(outcomes) for _ in range(n)]
        secs = got.seconds + sum(t.seconds for t in tiles)
        if not got.ok:
            yield got, None, secs
            continue
        rows = got.value
        images = {r["method"]: img for r in rows if (img := r.pop("_image")) is not None}
        bad = next((t for t in tiles if not t.ok), None)
        if bad is not None:  # as when the ground truth fails inside the variant's task: every row has its error
            yield dataclasses.replace(got, error=bad.error, traceback=bad.traceback), None, secs
            continue
        yield got, score_rows(rows, images, ground_truth.assemble([t.value for t in tiles]), spec.reference), secs


def fields(spec: Spec) -> list[str]:
    return ["index", *spec.grid, "method", "flip", "psnr", "ssim", *TIMING_FIELDS, "error"]


class RowWriter:
    """Rows appended to ``sweep.csv`` (or ``sweep.parquet``, in row groups) as they arrive."""

    def __init__(self, path: Path, columns: list[str], batch: int = 1000):
        self.path, self.columns, self.batch = path, columns, batch
        self._tmp = path.with_name(f".{path.name}.partial")
        self._pending: list[dict] = []
        self.rows = 0
        if path.suffix == ".parquet":
            self._fh = None
            self._pq = None
        else:
            self._fh = open(self._tmp, "w", newline="")
            self._csv = csv.DictWriter(self._fh, fieldnames=columns, extrasaction="ignore")
            self._csv.writeheader()

    def write(self, row: Mapping) -> None:
        self.rows += 1
        if self._fh is not None:
            self._csv.writerow(row)
            return
        self._pending.append(row)
        if len(self._pending) >= self.batch:
            self._flush()

    def _flush(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        if not self._pending:
            return
        arrays = {}
        for c in self.columns:
            vals = [r.get(c) for r in self._pending]
            try:
                arrays[c] = pa.array(vals)
            except (pa.ArrowInvalid, pa.ArrowTypeError):  # a parameter of mixed types: as text
                arrays[c] = pa.array([None if v is None else str(v) for v in vals])
        table = pa.table(arrays)
        if self._pq is None:
            self._schema = table.schema
            self._pq = pq.ParquetWriter(self._tmp, self._schema)
        self._pq.write_table(table.cast(self._schema))
        self._pending = []

    def close(self, *, complete: bool) -> None:
        """Close; the file takes its name only when the sweep is complete (a partial run leaves
        only the hidden partial file and the store, from which it resumes)."""
        if self._fh is not None:
            self._fh.close()
        else:
            self._flush()
            if self._pq is not None:
                self._pq.close()
        if complete and self._tmp.exists():
            self._tmp.replace(self.path)


def run(spec: Spec, out: Path, *, executor: Executor | None = None, fmt: str = "csv",
        tile_samples: int = ground_truth.TILE_SAMPLES) -> dict:
    """Run the sweep into ``out``: ``sweep.<fmt>``, ``sweep.json`` (the spec, counts, errors)
    and ``sweep.png``. Resumes from ``out/.tasks`` if an earlier run stopped. A ground truth of
    more than ``tile_samples`` samples is computed in tiles, each a task."""
    out.mkdir(parents=True, exist_ok=True)
    own = executor is None
    ex = executor or LocalExecutor()
    blobs = Blobs()
    cols = fields(spec)
    writer = RowWriter(out / f"sweep.{fmt}", cols)
    errors: list[dict] = []
    # the chart's data, kept as sums: constant memory whatever the number of variants
    keys = list(spec.grid)[:2]
    sums: dict[tuple, list[float]] = {}
    complete = False
    failed = 0
    try:
        with tqdm(total=spec.variants, desc="sweep", unit="variant", smoothing=0.05) as bar:
            outcomes = ex.map(tasks(spec, blobs, tile_samples), blobs, store=out / ".tasks")
            for got, rows, secs in outcomes_by_variant(spec, outcomes, tile_samples):
                if rows is None:
                    a = got.task.args
                    rows = [{"index": a["index"], **{k: _cell(v) for k, v in a["params"].items()}, "method": m,
                             "error": got.error} for m in spec.methods]
                for r in rows:
                    r["task_s"] = round(secs, 4)
                    r["worker"] = got.worker
                    writer.write(r)
                    if r.get("error"):
                        failed += 1
                        errors.append({"index": r["index"], "method": r["method"], "error": r["error"]})
                        del errors[100:]  # the first hundred are enough to say what went wrong
                    elif r.get("flip") is not None:
                        s = sums.setdefault((r["method"], *(str(r.get(k)) for k in keys)), [0.0, 0])
                        s[0] += r["flip"]
                        s[1] += 1
                bar.update(1)
        complete = True
    finally:
        writer.close(complete=complete)
        if own:
            ex.close()
    summary = {"command": f"python -m py_harness sweep {spec.path}", "variants": spec.variants,
               "methods": list(spec.methods), "reference": spec.reference, "grid": spec.grid, "combine": spec.combine,
               "rows": writer.rows, "failed_rows": failed, "errors": errors, "table": writer.path.name}
    (out / "sweep.json").write_text(json.dumps(summary, indent=2, default=str), encoding="utf-8")
    plot(spec, sums, out / "sweep.png")
    return summary


def _ticks(ax, axis: str, labels: list[str], fontsize: int) -> None:
    """At most 20 tick labels, each at most 24 characters (a grid of 1000 values, a mesh as JSON)."""
    step = max(1, len(labels) // 20)
    at = list(range(0, len(labels), step))
    short = [labels[i] if len(labels[i]) <= 24 else labels[i][:23] + "…" for i in at]
    if axis == "x":
        ax.set_xticks(at, short, rotation=45, fontsize=fontsize)
    else:
        ax.set_yticks(at, short, fontsize=fontsize)


@draws
def plot(spec: Spec, sums: Mapping[tuple, list], path: Path) -> None:
    """Mean FLIP over the first two parameters (a heat map per method), or over the only one."""
    plt = pyplot()
    keys = list(spec.grid)[:2]
    methods = list(spec.methods)
    xs = [str(_cell(v)) for v in dict.fromkeys(map(_cell, spec.grid[keys[0]]))]
    fig, axes = plt.subplots(1, len(methods) if len(keys) == 2 else 1, figsize=(4.2 * len(methods), 3.6), squeeze=False)
    if len(keys) == 1:
        ax = axes[0][0]
        for m in methods:
            ys = [sums[(m, x)][0] / sums[(m, x)][1] if (m, x) in sums else np.nan for x in xs]
            ax.plot(range(len(xs)), ys, marker="o", label=m)
        _ticks(ax, "x", xs, 7)
        ax.set_xlabel(keys[0])
        ax.set_ylabel(f"mean FLIP vs {spec.reference}")
        ax.legend(fontsize=7)
    else:
        ys = [str(_cell(v)) for v in dict.fromkeys(map(_cell, spec.grid[keys[1]]))]
        for ax, m in zip(axes[0], methods):
            z = np.array([[sums[(m, x, y)][0] / sums[(m, x, y)][1] if (m, x, y) in sums else np.nan for x in xs]
                          for y in ys])
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="magma")
            _ticks(ax, "x", xs, 6)
            _ticks(ax, "y", ys, 6)
            ax.set_xlabel(keys[0], fontsize=7)
            ax.set_ylabel(keys[1], fontsize=7)
            ax.set_title(m, fontsize=8)
            fig.colorbar(im, ax=ax, label=f"mean FLIP vs {spec.reference}")
    fig.suptitle(f"sweep of {spec.base_dir.name}/{spec.path.stem}: {spec.variants} variants", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


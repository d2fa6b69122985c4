"""``python -m py_harness chart filtering``: every filtering method on every filtering scene,
scored against ground truth and timed in one warm process.

For each scene in ``scenes/filtering/``:

- the ground truth: the NumPy one (:mod:`py_harness.oracles.ground_truth`) for scenes of textured
  quads and planes, at the largest of ``gt_ks`` samples per pixel side, with its convergence
  (FLIP between successive doublings); for other scenes the renderer's ``reference`` method at
  the largest of ``ref_samples``, or — for a renderer without it — the scene rendered at
  ``ss``× the resolution with hardware bilinear filtering of level 0 and box-filtered down in
  linear light (the same estimator on a regular grid);
- every method the renderer knows (:mod:`py_harness.families.filtering.methods`), rendered through the service
  with ``frames`` frames (median wall and GPU time per frame), scored with FLIP, PSNR and SSIM
  against the ground truth, with an error map, its linear image checked for NaN and Inf;
- a chart of FLIP against time with the Pareto front, CSV and JSON, and a sheet of the
  methods side by side with magnified crops of the region where they differ most.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image

from ...core import charts, cluster, metrics, sheets
from ...core.paths import REPO_ROOT, SCENES_DIR, file_name
from ...core.renderer import Renderer, RenderError, renderer_name
from ...core.results import summary_head, write_results
from ...core.scenes import load_scene, scaled, variant
from ...core.timing import add_timing_runs, timed_task
from ...oracles import ground_truth
from . import methods

FILTERING_DIR = SCENES_DIR / "filtering"


# --------------------------------------------------------------------------- ground truth


@dataclass
class GroundTruth:
    image: np.ndarray  # linear RGBA float64
    kind: str  # numpy | renderer_reference | supersampled_bilinear
    detail: dict = field(default_factory=dict)  # samples, convergence steps
    previous: np.ndarray | None = None  # the estimate at half the samples per side


def _steps(images: Mapping[int, np.ndarray]) -> list[dict]:
    ks = sorted(images)
    out = []
    for a, b in zip(ks, ks[1:]):
        m = metrics.all_metrics(images[b], images[a], linear=True)
        out.append({"k": a, "k_next": b, "flip": m["flip"], "psnr": m["psnr"], "max_abs": m["max_abs"]})
    return out


def _bilinear_big(scene: Mapping, factor: int) -> dict:
    """The scene at ``factor``× resolution with level-0 bilinear filtering: box-filtered down in
    linear light (:func:`_box_down`), factor² regular samples per pixel."""
    out = scene.get("output", {})
    w, h = int(out.get("width", 256)), int(out.get("height", 256))
    return methods.apply(variant(scene, {"/output/width": w * factor, "/output/height": h * factor}),
                         methods.by_label("bilinear"))


def _box_down(linear: np.ndarray, factor: int) -> np.ndarray:
    h, w = linear.shape[0] // factor, linear.shape[1] // factor
    return linear.astype(np.float64).reshape(h, factor, w, factor, 4).mean((1, 3))


@dataclass
class GroundTruthPlan:
    """The ground truth of a scene as tasks (NumPy tiles or the renderer's renders) and how
    their values make it (:meth:`finish`)."""

    kind: str
    why_not_numpy: str = ""
    keys: list = field(default_factory=list)  # per task: k (numpy tiles), n (reference) or the factor
    tasks: list = field(default_factory=list)
    cached: dict = field(default_factory=dict)  # numpy: k -> image read from the cache
    cache_paths: dict = field(default_factory=dict)  # numpy: k -> where its image is kept
    seed: int = ground_truth.DEFAULT_SEED
    coverage: str = "pixel"

    def finish(self, values: Sequence) -> GroundTruth:
        if self.kind == "numpy":
            tiles: dict[int, list] = {}
            for k, v in zip(self.keys, values):
                tiles.setdefault(k, []).append(v)
            imgs = dict(self.cached)
            for k, vs in tiles.items():
                imgs[k] = ground_truth.assemble(vs)
                ground_truth.store_cached(self.cache_paths[k], imgs[k])
            conv = ground_truth.convergence_of({k: imgs[k] for k in sorted(imgs)}, seed=self.seed, coverage=self.coverage)
            k = conv["final_k"]
            ks = sorted(imgs)
            return GroundTruth(imgs[k], "numpy", {"samples_per_side": k, "coverage": self.coverage, "seed": conv["seed"],
                                                  "convergence": conv["steps"], "convergence_flip": conv["final_flip"]},
                               imgs[ks[-2]] if len(ks) > 1 else None)
        for v in values:
            if isinstance(v, RenderError):
                raise v
        if self.kind == "renderer_reference":
            imgs = {n: t.linear.astype(np.float64) for n, t in zip(self.keys, values)}
        else:
            imgs = {f: _box_down(t.linear, f) for f, t in zip(self.keys, values)}
        steps = _steps(imgs)
        ns = sorted(imgs)
        detail = {"samples_per_side": ns[-1], "why_not_numpy": self.why_not_numpy}
        if self.kind == "supersampled_bilinear":
            detail["why_not_reference"] = "the renderer has no sampler method 'reference'"
        detail.update(convergence=steps, convergence_flip=steps[-1]["flip"] if steps else None)
        return GroundTruth(imgs[ns[-1]], self.kind, detail, imgs[ns[-2]] if len(ns) > 1 else None)


def plan_ground_truth(scene: Mapping, *, base_dir: Path, workdir: str, vocab: Mapping, gt_ks: Sequence[int],
                      ref_samples: Sequence[int], ss: Sequence[int], coverage: str, cache_dir: Path | None,
                      tile_samples: int = ground_truth.TILE_SAMPLES) -> GroundTruthPlan:
    """The tasks of a scene's ground truth: the NumPy one (:mod:`~py_harness.oracles.ground_truth`,
    in tiles, each k read from ``cache_dir`` when it is there) where it models the scene, else
    the renderer's ``reference`` method, else supersampled bilinear renders."""
    try:
        ground_truth.model_of(scene, base_dir)
    except ground_truth.Unsupported as e:
        why = str(e)
    else:
        plan = GroundTruthPlan("numpy", coverage=coverage)
        for k in sorted(gt_ks):
            if cache_dir is not None:
                plan.cache_paths[k] = ground_truth.cache_path(scene, base_dir=base_dir, cache_dir=cache_dir, k=k,
                                                              seed=plan.seed, coverage=coverage)
                img = ground_truth.load_cached(plan.cache_paths[k])
                if img is not None:
                    plan.cached[k] = img
                    continue
            tiles = ground_truth.tile_tasks(scene, base_dir=base_dir, k=k, seed=plan.seed, coverage=coverage,
                                            tile_samples=tile_samples, label=f"{workdir} ground truth")
            plan.keys += [k] * len(tiles)
            plan.tasks += tiles
        return plan
    if "reference" in methods.known_methods(vocab):
        plan = GroundTruthPlan("renderer_reference", why)
        for n in ref_samples:
            plan.keys.append(n)
            plan.tasks.append(timed_task(methods.apply(scene, methods.reference(n)), base_dir=base_dir, workdir=workdir,
                                         name=f"gt-reference-{n}", keep_png=False))
        return plan
    plan = GroundTruthPlan("supersampled_bilinear", why)
    for f in ss:
        plan.keys.append(f)
        plan.tasks.append(timed_task(_bilinear_big(scene, f), base_dir=base_dir, workdir=workdir, name=f"ss{f}",
                                     keep_png=False))
    return plan


# --------------------------------------------------------------------------- the command


@dataclass
class Options:
    out: Path
    quick: bool = False
    frames: int = 10
    scale: float = 1.0
    gt_ks: tuple = (8, 16, 32, 64)
    ref_samples: tuple = (32, 64)
    ss: tuple = (4, 8)
    coverage: str = "pixel"
    scenes: list | None = None
    methods: list | None = None
    repeats: int = 3  # timing passes over all methods; a method's time is its fastest median
    tile_samples: int = ground_truth.TILE_SAMPLES  # samples per task of the NumPy ground truth

    @classmethod
    def make(cls, out: Path, quick: bool, **kw) -> "Options":
        o = cls(out=out, quick=quick)
        if quick:
            o.frames, o.scale, o.gt_ks, o.ref_samples, o.ss, o.repeats = 3, 1 / 3, (4, 8), (8, 16), (2, 4), 1
        for k, v in kw.items():
            if v is not None:
                setattr(o, k, v)
        return o


def scene_files(names: Sequence[str] | None = None) -> list[Path]:
    # The side-by-side scenes show several samplers at once (every method, every magnification
    # kernel); the chart applies one method at a time to each single-sampler scene.
    files = sorted(f for f in FILTERING_DIR.glob("*.json") if not f.stem.endswith("_side_by_side"))
    if names:
        files = [f for f in files if f.stem in names]
    return files


@dataclass
class ScenePlan:
    """A scene's tasks: its ground truth's, then each method's image, then the timing passes
    (interleaved over the methods, so that a burst of load elsewhere on the machine does not
    land on one method: each method's time is its fastest median)."""

    path: Path
    scene: dict
    todo: list
    gt: GroundTruthPlan
    tasks: list

    @property
    def sid(self) -> str:
        return self.path.stem


def plan_scene(path: Path, opts: Options, vocab: Mapping, todo: Sequence[methods.Method]) -> ScenePlan:
    sid = path.stem
    scene = load_scene(path)
    if opts.scale != 1.0:
        scene = scaled(scene, opts.scale)
    gt = plan_ground_truth(scene, base_dir=path.parent, workdir=sid, vocab=vocab, gt_ks=opts.gt_ks,
                           ref_samples=opts.ref_samples, ss=opts.ss, coverage=opts.coverage,
                           cache_dir=opts.out / "cache", tile_samples=opts.tile_samples)
    tasks = list(gt.tasks)
    for rep in range(max(1, opts.repeats)):
        tasks += [timed_task(methods.apply(scene, m), base_dir=path.parent, workdir=sid, name=file_name(m.label),
                             frames=opts.frames, image=rep == 0, label=f"{sid} {m.label}"
                             + (f" timing {rep + 1}" if rep else "")) for m in todo]
    return ScenePlan(path, scene, list(todo), gt, tasks)


def score_scene(plan: ScenePlan, done: Sequence[tuple], opts: Options, info_source) -> dict:
    """The scene's results from its tasks' (value, outcome) pairs (in :func:`plan_scene`'s
    order): scores against the ground truth, costs, the chart and the sheet."""
    path, scene, todo, sid = plan.path, plan.scene, plan.todo, plan.sid
    out = opts.out / sid
    out.mkdir(parents=True, exist_ok=True)
    n_gt = len(plan.gt.tasks)
    gt = plan.gt.finish([v for v, _ in done[:n_gt]])
    gt_s = sum(o.seconds for _, o in done[:n_gt])  # the ground truth's tasks, wherever they ran
    renders = [v for v, _ in done[n_gt:]]
    images, timings = renders[:len(todo)], renders[len(todo):]
    Image.fromarray(metrics.linear_to_srgb8(gt.image)).save(out / "ground_truth.png")
    rows, err_maps, shots = [], [], [("ground truth", metrics.linear_to_srgb8(gt.image))]
    failures = []
    for m, t in zip(todo, images):
        row = {"scene": sid, "label": m.label, "method": m.method, "family": m.family,
               "sampler": m.sampler(scene["samplers"][methods.textured_samplers(scene)[0]])}
        fname = file_name(m.label)
        if isinstance(t, RenderError):
            row.update(error=t.message, exit_code=t.returncode)
            failures.append(row)
            continue
        fin = metrics.finite_report(t.linear)
        lin = np.nan_to_num(t.linear.astype(np.float64), nan=0.0, posinf=1.0, neginf=0.0)
        emap, f = metrics.flip(gt.image, lin, linear=True)
        Image.fromarray(metrics.flip_magma(gt.image, lin, linear=True)).save(out / f"{fname}.flip.png")
        if gt.previous is not None:
            row["flip_vs_previous_gt"] = metrics.flip(gt.previous, lin, linear=True)[1]
        row.update(flip=f, psnr=metrics.psnr(gt.image, lin, linear=True), ssim=metrics.ssim(gt.image, lin, linear=True),
                   median_gpu_ms=t.median_gpu_ms, median_wall_ms=t.median_wall_ms, time_ms=t.time_ms,
                   frames=opts.frames, nan=fin["nan"], inf=fin["inf"],
                   passes=[{k: p.get(k) for k in ("name", "kind", "gpu_time_ms")} for p in t.stats.get("passes", [])],
                   upload_ms=t.stats.get("phases_ms", {}).get("upload"),
                   png=f"{sid}/{fname}.png", error_map=f"{sid}/{fname}.flip.png")
        rows.append(row)
        err_maps.append(emap)
        with Image.open(t.png) as im:
            shots.append((f"{m.label}  FLIP {f:.4f}", np.asarray(im.convert("RGB"))))
    # the timing passes (the methods whose image failed have none)
    for r in rows:
        r["median_gpu_ms_runs"] = [r["median_gpu_ms"]]
        r["median_wall_ms_runs"] = [r["median_wall_ms"]]
    add_timing_runs(rows, timings, [m.label for m in todo])
    for r in rows:
        g = [v for v in r["median_gpu_ms_runs"] if v is not None]
        w = [v for v in r["median_wall_ms_runs"] if v is not None]
        r["median_gpu_ms"] = min(g) if g else None
        r["median_wall_ms"] = min(w) if w else None
        r["time_ms"] = float(r["median_gpu_ms"] if r["median_gpu_ms"] is not None else r["median_wall_ms"])
    mark_costs(rows, int(gt.image.shape[0]) * int(gt.image.shape[1]), {m.label: m.taps for m in todo})
    # identical images (e.g. anisotropy levels a driver treats alike) have no gap to resolve
    digests = {r["label"]: _digest(REPO_ROOT / opts.out / r["png"]) for r in rows}
    same = _same_groups(digests)
    flips = {r["label"]: r["flip"] for r in rows}
    conv = ground_truth.resolves(gt.detail.get("convergence_flip"), flips, same)
    # the other reading of convergence: how much each method's score moves when the ground truth
    # is refined (previous estimate → final), against the same smallest gap
    shifts = {r["label"]: abs(r["flip"] - r["flip_vs_previous_gt"]) for r in rows if "flip_vs_previous_gt" in r}
    if shifts:
        worst = max(shifts, key=shifts.get)
        conv["score_shift"] = shifts[worst]
        conv["score_shift_method"] = worst
        conv["score_shift_below_smallest_gap"] = (bool(shifts[worst] < conv["smallest_gap"])
                                                  if conv.get("smallest_gap") is not None else None)
        for r in rows:
            if r["label"] in shifts:
                r["score_shift"] = shifts[r["label"]]
    time_label = "median GPU time per frame (ms, timestamp queries; log scale)" \
        if all(r["median_gpu_ms"] is not None for r in rows) else "median wall time per frame (ms, log scale)"
    note = (f"ground truth: {gt.kind}, {gt.detail.get('samples_per_side')}² samples/pixel"
            + (f", last doubling changes FLIP by {gt.detail['convergence_flip']:.5f}" if gt.detail.get("convergence_flip") is not None else "")
            + (f" (methods closer than that are tied: {', '.join(' ~ '.join(t) for t in conv['ties'])})" if conv.get("ties") else "")
            + f"; {opts.frames} frames per method; {renderer_name(info_source)}")
    if any(r.get("time_dominated_by") for r in rows):
        note += f"; {DOMINATED_MARK} time within {FRAME_DOMINATED_RATIO}× of nearest: the frame's fixed cost, not the filter"
    front_points = charts.error_vs_time([{**r, "label": point_label(r)} for r in rows], opts.out / f"{sid}.png", title=f"{sid}: texture filtering, error against time",
                                 time_label=time_label, note=note) if rows else []
    front = [r["label"] for r in rows if point_label(r) in front_points]
    for r in rows:
        r["pareto"] = r["label"] in front
    if shots and err_maps:
        size = max(16, min(48, min(gt.image.shape[:2]) // 4))
        r0, c0 = sheets.hardest_window(err_maps, size)
        sheets.side_by_side(shots, opts.out / f"{sid}_methods.png",
                            crop=(r0, c0, size), magnify=max(3, 192 // size))
    return {"scene": sid, "file": str(path.relative_to(REPO_ROOT)), "size": list(gt.image.shape[1::-1]),
            "ground_truth": {"kind": gt.kind, **gt.detail, "seconds": gt_s}, "methods": rows, "failed": failures,
            "pareto_front": front, "identical_images": same, "convergence_check": conv}


# A method whose frame time is within this factor of `nearest` (one texel a pixel) spends its
# time on what every method pays — rasterising, shading, writing the target — not on filtering.
FRAME_DOMINATED_RATIO = 1.25
DOMINATED_MARK = "†"


def mark_costs(rows: list[dict], pixels: int, taps: Mapping[str, str]) -> None:
    """Each row's per-pixel cost (ns of GPU time per output pixel), what it reads per pixel, and
    whether its time is the frame's rather than its filter's (`time_dominated_by`)."""
    base = next((r["time_ms"] for r in rows if r["label"] == "nearest"), None)
    for r in rows:
        r["ns_per_pixel"] = r["time_ms"] * 1e6 / max(1, pixels)
        r["taps"] = taps.get(r["label"], "")
        dominated = base is not None and r["label"] != "nearest" and r["time_ms"] <= FRAME_DOMINATED_RATIO * base
        r["time_dominated_by"] = "the frame (rasterising, shading, the target)" if dominated else None


def point_label(r: Mapping) -> str:
    """A chart point's label: the method, its per-pixel cost, the mark of a frame-dominated time."""
    mark = f" {DOMINATED_MARK}" if r.get("time_dominated_by") else ""
    return f"{r['label']} {r['ns_per_pixel']:.0f} ns/px{mark}"


def _digest(p: Path) -> str:
    import hashlib

    with Image.open(p) as im:
        return hashlib.sha256(np.asarray(im).tobytes()).hexdigest()


def _same_groups(digests: Mapping[str, str]) -> list[list[str]]:
    groups: dict[str, list[str]] = {}
    for lab, d in digests.items():
        groups.setdefault(d, []).append(lab)
    return [g for g in groups.values() if len(g) > 1]


CSV_FIELDS = ["scene", "label", "method", "family", "flip", "psnr", "ssim", "median_gpu_ms", "median_wall_ms",
              "ns_per_pixel", "taps", "time_dominated_by", "frames", "pareto", "nan", "inf", "upload_ms", "flip_vs_previous_gt", "score_shift", "png", "error_map"]


def run(opts: Options, renderer: Renderer | None = None, executor: cluster.Executor | None = None) -> dict:
    """The chart; its renders (and ground-truth tiles) as tasks: on ``executor``'s workers if
    given, else in this process through ``renderer`` (the report shares one) or a fresh one. A
    scene is scored in this process as soon as its tasks are done."""
    opts.out.mkdir(parents=True, exist_ok=True)
    files = scene_files(opts.scenes)
    with cluster.given_or_local(executor, renderer) as ex:
        vocab = methods.vocabulary(ex)
        todo, skipped = methods.available(vocab, list(methods.METHODS) + methods.reconstruction_methods(vocab))
        if opts.methods:
            todo = [m for m in todo if m.label in opts.methods]
        info = ex.info()
        plans = [plan_scene(f, opts, vocab, todo) for f in files]
        done = cluster.iter_placed(ex, [t for p in plans for t in p.tasks], opts.out, desc="chart filtering",
                                   store=executor is not None, depth=2)
        results = [score_scene(p, [next(done) for _ in p.tasks], opts, ex) for p in plans]
        done.close()
    # reference agreement: the renderer's reference method against the NumPy ground truth
    for res in results:
        ref = next((m for m in res["methods"] if m["family"] == "reference"), None)
        if ref is not None and res["ground_truth"]["kind"] == "numpy":
            res["reference_vs_numpy"] = {"psnr": ref["psnr"], "flip": ref["flip"], "ssim": ref["ssim"]}
    summary = {
        **summary_head("filtering", opts, info),
        "vocabulary": vocab,
        "skipped_methods": [{"label": m.label, "method": m.method, "reason": why} for m, why in skipped],
        "scenes": results,
    }
    write_results(opts.out, "filtering", summary, [row for res in results for row in res["methods"]], CSV_FIELDS)
    return summary


def summary_text(summary: Mapping) -> str:
    lines = []
    for res in summary["scenes"]:
        g = res["ground_truth"]
        cf = g.get("convergence_flip")
        lines.append(f"\n{res['scene']} ({res['size'][0]}×{res['size'][1]}), ground truth {g['kind']} "
                     f"{g.get('samples_per_side')}²" + (f", last doubling ΔFLIP {cf:.5f}" if cf is not None else ""))
        lines.append(f"  {'method':<22} {'FLIP':>8} {'PSNR':>7} {'SSIM':>7} {'GPU ms':>8} {'wall ms':>8}  pareto")
        for m in sorted(res["methods"], key=lambda m: m["flip"]):
            gpu = m["median_gpu_ms"]
            lines.append(f"  {m['label']:<22} {m['flip']:>8.4f} {m['psnr']:>7.2f} {m['ssim']:>7.4f} "
                         f"{gpu if gpu is not None else float('nan'):>8.3f} {m['median_wall_ms'] or float('nan'):>8.3f}  "
                         f"{'*' if m['pareto'] else ''}{'  NaN/Inf!' if m['nan'] or m['inf'] else ''}")
        for m in res["failed"]:
            lines.append(f"  {m['label']:<22} FAILED: {m['error'].splitlines()[0] if m['error'] else ''}")
        c = res["convergence_check"]
        if c.get("smallest_gap") is not None:
            lines.append(f"  smallest FLIP gap {c['smallest_gap']:.5f} ({' vs '.join(c['between'])}); "
                         f"last doubling's ΔFLIP below it: {c['converged']}; "
                         f"{len(c['gaps_not_resolved'])} gap(s) not resolved")
        if c.get("ties"):
            lines.append("  tied in FLIP (closer than the ground truth's ΔFLIP): "
                         + "; ".join(" ~ ".join(t) for t in c["ties"]))
        if c.get("smallest_reported_gap") is not None:
            lines.append(f"  smallest gap between reported ranks {c['smallest_reported_gap']:.5f}; "
                         f"last doubling's ΔFLIP below it: {c['reported_gaps_converged']}")
        if c.get("score_shift") is not None:
            lines.append(f"  largest change of a method's FLIP when the ground truth is refined: {c['score_shift']:.5f} "
                         f"({c['score_shift_method']}); below the smallest gap: {c['score_shift_below_smallest_gap']}")
        if res["identical_images"]:
            lines.append("  identical images: " + "; ".join(" = ".join(g) for g in res["identical_images"]))
        if "reference_vs_numpy" in res:
            rv = res["reference_vs_numpy"]
            lines.append(f"  renderer reference vs NumPy ground truth: PSNR {rv['psnr']:.2f} dB, FLIP {rv['flip']:.5f}")
    if summary["skipped_methods"]:
        lines.append("\nskipped: " + ", ".join(s["label"] for s in summary["skipped_methods"])
                     + f" ({summary['skipped_methods'][0]['reason']})")
    return "\n".join(lines)

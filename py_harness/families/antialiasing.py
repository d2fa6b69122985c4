"""``python -m py_harness chart antialiasing``: every full-scene antialiasing method on every
scene of ``scenes/antialiasing/``, scored against a supersampled reference and timed in one
warm process.

For each scene:

- the reference: the scene with 8×8 ordered-grid supersampling (64 jittered renders box-filtered
  in linear light, the renderer's own ``ssaa`` with factor 8);
- every method the renderer offers: ``none``; ``msaa-N`` for each sample count the adapter
  offers (``footprint info``: ``render_target.msaa_sample_counts``); ``ssaa-KxK`` and
  ``ssaa-KxK-rot`` (ordered and rotated grid) for K = 2, 3, 4; ``fxaa``; ``mlaa`` (the compact
  morphological filter); ``smaa-low``, ``smaa-medium``, ``smaa`` (high) and ``smaa-ultra`` (the
  reference SMAA 1× at each of SMAA.hlsl's presets, through the vendored ``smaa`` crate) — rendered
  through the service with ``frames`` frames, the median GPU time per frame (every pass of the
  frame, from timestamp queries) and each pass's GPU time from the stats, scored with FLIP,
  PSNR and SSIM against the reference;
- a chart of FLIP against time (log x) with the Pareto front, error maps, a side-by-side sheet
  with magnified crops where the methods differ most, and a CSV and JSON of every row with its
  time relative to ``none``;
- the morphological methods against ``none`` per scene (``morphological`` in the JSON): where
  SMAA and MLAA remove edge error and where they add it.

Then two sweeps drive the methods into their failure regions (``sweep_<name>.png``, in the
JSON): the angle of a straight edge, 0° to 45° (where a rotated grid's lattice lines up with
the edge, and what the post-processes do to edges already right), and the width of thin lines,
0.1 to 4 pixels (below a sample spacing, and below the pixel that the post-processes need).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image

from ..core import charts, cluster, metrics, sheets
from ..core.paths import REPO_ROOT, SCENES_DIR, file_name
from ..core.renderer import Renderer, RenderError, renderer_name
from ..core.results import summary_head, write_results
from ..core.scenes import load_scene, scaled, variant
from ..core.timing import add_timing_runs, timed_task

AA_DIR = SCENES_DIR / "antialiasing"
REFERENCE_FACTOR = 8
SSAA_FACTORS = (2, 3, 4)
# The post-process methods, in the chart's order: FXAA, the compact MLAA, the reference SMAA.
POST_PROCESSES = ("fxaa", "mlaa", "smaa")
# SMAA's presets in the chart's order; the default one (high) is plain ``smaa``.
SMAA_PRESETS = ("low", "medium", "high", "ultra")
SMAA_DEFAULT_PRESET = "high"


def smaa_label(preset: str) -> str:
    return "smaa" if preset == SMAA_DEFAULT_PRESET else f"smaa-{preset}"


# The morphological methods compared with none per scene (``morphological``).
MORPHOLOGICAL = ("mlaa", *(smaa_label(p) for p in SMAA_PRESETS))
FAMILY_COLOURS = {"none": "#000000", "msaa": "#1f77b4", "ssaa": "#2ca02c", "post-process": "#d62728"}


@dataclass(frozen=True)
class Method:
    label: str
    setting: Mapping  # output.antialiasing
    family: str


def methods(info: Mapping) -> list[Method]:
    """Every method the renderer and its adapter offer, from ``footprint info --json``."""
    names = info.get("vocabulary", {}).get("antialiasing", [])
    out = []
    if "none" in names:
        out.append(Method("none", {"method": "none"}, "none"))
    if "msaa" in names:
        for n in info.get("render_target", {}).get("msaa_sample_counts", []):
            out.append(Method(f"msaa-{n}", {"method": "msaa", "samples": n}, "msaa"))
    if "ssaa" in names:
        for k in SSAA_FACTORS:
            for grid in info["vocabulary"].get("ssaa_grid", ["ordered"]):
                suffix = "" if grid == "ordered" else f"-{grid[:3]}"
                out.append(Method(f"ssaa-{k}x{k}{suffix}", {"method": "ssaa", "factor": k, "grid": grid}, "ssaa"))
    for post in POST_PROCESSES:
        if post not in names:
            continue
        if post == "smaa":
            for preset in info["vocabulary"].get("smaa_preset", [SMAA_DEFAULT_PRESET]):
                setting = {"method": "smaa"} if preset == SMAA_DEFAULT_PRESET else {"method": "smaa", "preset": preset}
                out.append(Method(smaa_label(preset), setting, "post-process"))
        else:
            out.append(Method(post, {"method": post}, "post-process"))
    return out


def reference_setting() -> dict:
    return {"method": "ssaa", "factor": REFERENCE_FACTOR, "grid": "ordered"}


def with_aa(scene: Mapping, setting: Mapping) -> dict:
    return variant(scene, {"/output/antialiasing": dict(setting)})


@dataclass
class Options:
    out: Path
    quick: bool = False
    frames: int = 9
    scale: float = 1.0
    repeats: int = 3  # interleaved timing passes; a method's time is its fastest median
    scenes: list | None = None
    methods: list | None = None
    sweeps: bool = True  # the edge-angle and line-width sweeps (not with --quick)

    @classmethod
    def make(cls, out: Path, quick: bool, **kw) -> "Options":
        o = cls(out=out, quick=quick)
        if quick:
            o.frames, o.scale, o.repeats, o.sweeps = 3, 0.5, 1, False
        for k, v in kw.items():
            if v is not None:
                setattr(o, k, v)
        return o


def scene_files(names: Sequence[str] | None = None) -> list[Path]:
    files = sorted(AA_DIR.glob("*.json"))
    return [f for f in files if not names or f.stem in names]


def pass_times(stats: Mapping) -> dict:
    """GPU milliseconds of each pass by name: the median over the frames where the renderer
    reports it (frames with post-process passes), else the last frame's (one-pass frames,
    whose median is the frame's)."""
    fr = stats.get("frames") or {}
    if fr.get("median_pass_gpu_ms"):
        return dict(fr["median_pass_gpu_ms"])
    passes = {p["name"]: p.get("gpu_time_ms") for p in stats.get("passes", []) if p.get("kind") == "render"}
    if list(passes) == ["main"] and fr.get("median_gpu_ms") is not None:
        passes["main"] = fr["median_gpu_ms"]
    return passes


def aa_bytes(stats: Mapping) -> int:
    """Bytes of the targets antialiasing adds (their records' roles)."""
    roles = {"msaa target", "supersample target", "post-process input", "post-process target"}
    return int(sum(r.get("bytes", 0) for r in stats.get("resources", []) if r.get("role") in roles))


def plan_scene(path: Path, opts: Options, todo: Sequence[Method]) -> tuple[dict, list]:
    """A scene (scaled) and its tasks: the reference, each method's image, then the timing passes
    (interleaved over the methods: each method's time is the fastest of its medians)."""
    sid = path.stem
    scene = load_scene(path)
    if opts.scale != 1.0:
        scene = scaled(scene, opts.scale)
    tasks = [timed_task(with_aa(scene, reference_setting()), base_dir=path.parent, workdir=sid, name="reference",
                        label=f"{sid} reference")]
    for rep in range(max(1, opts.repeats)):
        tasks += [timed_task(with_aa(scene, m.setting), base_dir=path.parent, workdir=sid, name=file_name(m.label),
                             frames=opts.frames, image=rep == 0, label=f"{sid} {m.label}" + (f" timing {rep + 1}" if rep else ""))
                  for m in todo]
    return scene, tasks


def score_scene(path: Path, todo: Sequence[Method], values: Sequence, opts: Options, info_source) -> dict:
    """A scene's results from the values of :func:`plan_scene`'s tasks, in their order."""
    sid = path.stem
    out = opts.out / sid
    out.mkdir(parents=True, exist_ok=True)
    ref = values[0]
    if isinstance(ref, RenderError):
        raise ref
    images, timings = values[1:1 + len(todo)], values[1 + len(todo):]
    ref_img = ref.linear.astype(np.float64)
    rows, failures, err_maps = [], [], []
    shots = [(f"reference ssaa {REFERENCE_FACTOR}x{REFERENCE_FACTOR}", metrics.linear_to_srgb8(ref_img)[..., :3])]
    for m, t in zip(todo, images):
        row = {"scene": sid, "label": m.label, "family": m.family, "setting": dict(m.setting)}
        fname = file_name(m.label)
        if isinstance(t, RenderError):
            row.update(error=t.message, exit_code=t.returncode)
            failures.append(row)
            continue
        fin = metrics.finite_report(t.linear)
        lin = np.nan_to_num(t.linear.astype(np.float64), nan=0.0, posinf=1.0, neginf=0.0)
        emap, f = metrics.flip(ref_img, lin, linear=True)
        Image.fromarray(metrics.flip_magma(ref_img, lin, linear=True)).save(out / f"{fname}.flip.png")
        row.update(flip=f, psnr=metrics.psnr(ref_img, lin, linear=True), ssim=metrics.ssim(ref_img, lin, linear=True),
                   median_gpu_ms_runs=[t.median_gpu_ms], median_wall_ms_runs=[t.median_wall_ms], frames=opts.frames,
                   pass_gpu_ms=pass_times(t.stats), pass_gpu_ms_runs=[pass_times(t.stats)], aa_bytes=aa_bytes(t.stats), total_bytes=t.stats.get("total_bytes"),
                   nan=fin["nan"], inf=fin["inf"], png=f"{sid}/{fname}.png", error_map=f"{sid}/{fname}.flip.png")
        rows.append(row)
        err_maps.append(emap)
        shots.append((f"{m.label}  FLIP {f:.4f}", metrics.linear_to_srgb8(lin)[..., :3]))
    add_timing_runs(rows, timings, [m.label for m in todo], pass_times)
    for r in rows:
        # The pass times of the run with the fastest frame median.
        runs = [(g, p) for g, p in zip(r["median_gpu_ms_runs"], r["pass_gpu_ms_runs"]) if g is not None]
        if runs:
            r["pass_gpu_ms"] = min(runs, key=lambda gp: gp[0])[1]
        g = [v for v in r["median_gpu_ms_runs"] if v is not None]
        w = [v for v in r["median_wall_ms_runs"] if v is not None]
        r["median_gpu_ms"] = min(g) if g else None
        r["median_wall_ms"] = min(w) if w else None
        r["time_ms"] = float(r["median_gpu_ms"] if r["median_gpu_ms"] is not None else r["median_wall_ms"])
    none = next((r for r in rows if r["label"] == "none"), None)
    for r in rows:
        r["time_vs_none"] = r["time_ms"] / none["time_ms"] if none and none["time_ms"] > 0 else None
    gpu = all(r["median_gpu_ms"] is not None for r in rows)
    time_label = ("median GPU time per frame, all passes (ms, timestamp queries; log scale)" if gpu
                  else "median wall time per frame (ms, log scale)")
    size = ref_img.shape[1::-1]
    note = (f"reference: {REFERENCE_FACTOR}×{REFERENCE_FACTOR} ordered-grid supersampling; {size[0]}×{size[1]} pixels; "
            f"{opts.frames} frames per method, fastest of {max(1, opts.repeats)} medians; {renderer_name(info_source)}")
    front = charts.error_vs_time(rows, opts.out / f"{sid}.png", title=f"{sid}: antialiasing, error against time",
                                 time_label=time_label, note=note, families=FAMILY_COLOURS) if rows else []
    for r in rows:
        r["pareto"] = r["label"] in front
    if err_maps:
        crop = max(16, min(48, min(ref_img.shape[:2]) // 4))
        r0, c0 = sheets.hardest_window(err_maps, crop)
        sheets.side_by_side(shots, opts.out / f"{sid}_methods.png", crop=(r0, c0, crop), magnify=max(3, 192 // crop))
    return {"scene": sid, "file": str(path.relative_to(REPO_ROOT)), "size": list(size),
            "reference": {"method": reference_setting(), "median_gpu_ms": ref.median_gpu_ms}, "methods": rows,
            "failed": failures, "pareto_front": front}


CSV_FIELDS = ["scene", "label", "family", "flip", "psnr", "ssim", "median_gpu_ms", "median_wall_ms", "time_vs_none",
              "aa_bytes", "total_bytes", "frames", "pareto", "nan", "inf", "png", "error_map"]


def run(opts: Options, renderer: Renderer | None = None, executor: cluster.Executor | None = None) -> dict:
    """The chart; its renders as tasks: on ``executor``'s workers if given, else in this process
    through ``renderer`` (the report shares one) or a fresh one. A scene (a sweep) is scored in
    this process as soon as its renders are done."""
    opts.out.mkdir(parents=True, exist_ok=True)
    files = scene_files(opts.scenes)
    with cluster.given_or_local(executor, renderer) as ex:
        info = ex.info()
        todo = methods(info)
        if opts.methods:
            todo = [m for m in todo if m.label in opts.methods]
        plans = [plan_scene(f, opts, todo) for f in files]
        swept = sweep_methods(info, not opts.quick) if opts.sweeps else []
        sweep_plans = [plan_sweep(n, swept) for n in (SWEEPS if opts.sweeps else ())]
        tasks = [t for _, ts in plans for t in ts] + [t for ts in sweep_plans for t in ts]
        done = cluster.iter_placed(ex, tasks, opts.out, desc="chart antialiasing", store=executor is not None, depth=2)
        results = [score_scene(f, todo, [next(done)[0] for _ in ts], opts, ex) for f, (_, ts) in zip(files, plans)]
        sweeps = [finish_sweep(n, swept, [next(done)[0] for _ in ts], opts.out) for n, ts in zip(SWEEPS, sweep_plans)]
        done.close()
    summary = {
        **summary_head("antialiasing", opts, info),
        "msaa_sample_counts": info.get("render_target", {}).get("msaa_sample_counts"),
        "scenes": results,
        "morphological": morphological(results),
        "sweeps": sweeps,
    }
    write_results(opts.out, "antialiasing", summary, [row for res in results for row in res["methods"]], CSV_FIELDS)
    return summary


def morphological(results: Sequence[Mapping]) -> list[dict]:
    """Per scene, FLIP of none and of each morphological method against the reference, and
    whether each removes edge error (FLIP below none's): every pixel no edge touches is the
    same in all of them, so the difference is the edges'."""
    out = []
    for res in results:
        flips = {m["label"]: m["flip"] for m in res["methods"]}
        if "none" not in flips:
            continue
        row = {"scene": res["scene"], "none": flips["none"]}
        for k in MORPHOLOGICAL:
            if k in flips:
                row[k] = flips[k]
                row[f"{k}_improves"] = bool(flips[k] < flips["none"])
        out.append(row)
    return out


def summary_text(summary: Mapping) -> str:
    lines = ["morphological methods against none (FLIP against the reference):"] if summary.get("morphological") else []
    for row in summary.get("morphological", []):
        verdict = ", ".join(f"{k} {row[k]:.4f} ({'better' if row[f'{k}_improves'] else 'WORSE'})"
                            for k in MORPHOLOGICAL if k in row)
        lines.append(f"  {row['scene']}: none {row['none']:.4f}; {verdict}")
    for res in summary["scenes"]:
        lines.append(f"\n{res['scene']} ({res['size'][0]}×{res['size'][1]}), reference ssaa {REFERENCE_FACTOR}×{REFERENCE_FACTOR}")
        lines.append(f"  {'method':<16} {'FLIP':>8} {'PSNR':>7} {'GPU ms':>9} {'× none':>7} {'AA bytes':>10}  passes (GPU ms)  pareto")
        for m in sorted(res["methods"], key=lambda m: m["time_ms"]):
            passes = " ".join(f"{k} {v:.2f}" for k, v in m["pass_gpu_ms"].items() if v is not None)
            ratio = m["time_vs_none"]
            lines.append(f"  {m['label']:<16} {m['flip']:>8.4f} {m['psnr']:>7.2f} {m['time_ms']:>9.3f} "
                         f"{ratio if ratio is not None else float('nan'):>7.2f} {m['aa_bytes']:>10}  {passes}  "
                         f"{'*' if m['pareto'] else ''}{'  NaN/Inf!' if m['nan'] or m['inf'] else ''}")
        for m in res["failed"]:
            lines.append(f"  {m['label']:<16} FAILED: {m['error'].splitlines()[0] if m['error'] else ''}")
    for sw in summary.get("sweeps", []):
        lines.append(f"\nsweep {sw['sweep']} over {sw['x'][0]:g}..{sw['x'][-1]:g}: where a method removes less than "
                     f"{1 - FAIL_RATIO:.0%} of no antialiasing's error")
        for k, xs in sw["fails"].items():
            worst = max(range(len(sw["x"])), key=lambda i: sw["flip"][k][i] / max(sw["flip"]["none"][i], 1e-9))
            lines.append(f"  {k:<16} {len(xs):>2} of {len(sw['x'])} points; worst against none at {sw['x'][worst]:g} "
                         f"(FLIP {sw['flip'][k][worst]:.4f} vs {sw['flip']['none'][worst]:.4f})")
    return "\n".join(lines)


# --------------------------------------------------------------------------- sweeps


def edge_scene(angle_deg: float, size=(64, 48)) -> dict:
    """A white square on black, rotated by ``angle_deg``, filling most of an orthographic view;
    moved off the pixel grid by an odd fraction of a pixel so that no edge runs exactly
    through pixel corners or sample points."""
    return {"output": {"width": size[0], "height": size[1], "background": [0.0, 0.0, 0.0, 1.0]},
            "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 2.0},
            "materials": {"white": {"shading": "unlit", "base_color": [1.0, 1.0, 1.0, 1.0]}},
            "objects": [{"mesh": {"quad": {"corners": [[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]],
                                           "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "material": "white",
                         "transform": {"rotation_euler_deg": [0, 0, angle_deg], "scale": [1.5, 1.5, 1],
                                       "translation": [0.0137, 0.0071, 0]}}]}


def line_scene(width_px: float, size=(64, 48)) -> dict:
    """Five parallel lines ``width_px`` pixels wide at 5° (near horizontal, and away from the
    rotated grids' lattice angles atan(1/n): 14°, 18°, 27°), white on black."""
    h = size[1]
    w = width_px * 2.0 / h
    objs = []
    for k in range(5):
        off = (k - 2) * 0.3
        objs.append({"mesh": {"quad": {"corners": [[-2, off - w / 2, 0], [2, off - w / 2, 0], [2, off + w / 2, 0], [-2, off + w / 2, 0]],
                                       "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "material": "white",
                     "transform": {"rotation_euler_deg": [0, 0, 5]}})
    sc = edge_scene(0.0, size)
    sc["objects"] = objs
    return sc


SWEEPS = {
    # the angle of a straight edge: where the rotated grids' lattice (atan(1/n)) lines up with it
    "edge_angle": (edge_scene, [1.5 * i for i in range(31)], "edge angle (degrees from horizontal)", False),
    # the width of thin lines: below a sample spacing nothing resolves them; post-processes need a pixel
    "line_width": (line_scene, [0.1, 0.15, 0.25, 0.4, 0.6, 1.0, 1.5, 2.5, 4.0], "line width (pixels, log scale)", True),
}
# A method fails where it removes less than a quarter of the error of no antialiasing.
FAIL_RATIO = 0.75


def sweep_methods(info: Mapping, every_preset: bool = True) -> list[Method]:
    """The swept methods; without ``every_preset`` (quick runs) SMAA at its default preset only."""
    keep = {"none", "ssaa-2x2", "ssaa-2x2-rot", "ssaa-4x4", "ssaa-4x4-rot"}
    presets = {smaa_label(p) for p in SMAA_PRESETS if every_preset or p == SMAA_DEFAULT_PRESET}
    ms = methods(info)
    return [m for m in ms if m.label in keep or m.family == "msaa"
            or (m.family == "post-process" and (not m.label.startswith("smaa") or m.label in presets))]


def plan_sweep(name: str, todo: Sequence[Method]) -> list:
    """A sweep's renders, per point: the reference, then each method."""
    make, xs, _, _ = SWEEPS[name]
    tasks = []
    for x in xs:
        sc = make(x)
        tasks.append(timed_task(with_aa(sc, reference_setting()), base_dir=AA_DIR, workdir="sweeps", name=f"{name}-ref",
                                keep_png=False, label=f"sweep {name} {x} reference"))
        tasks += [timed_task(with_aa(sc, m.setting), base_dir=AA_DIR, workdir="sweeps",
                             name=f"{name}-{file_name(m.label)}", keep_png=False, label=f"sweep {name} {x} {m.label}")
                  for m in todo]
    return tasks


def finish_sweep(name: str, todo: Sequence[Method], values: Sequence, out: Path) -> dict:
    """A sweep's curves and chart from the values of :func:`plan_sweep`'s tasks."""
    make, xs, xlabel, xlog = SWEEPS[name]
    for v in values:
        if isinstance(v, RenderError):
            raise v
    curves = {m.label: [] for m in todo}
    per = 1 + len(todo)
    for i in range(len(xs)):
        ref = values[i * per].linear
        for m, t in zip(todo, values[i * per + 1:(i + 1) * per]):
            curves[m.label].append(metrics.flip(ref, t.linear, linear=True)[1])
    none = curves.get("none")
    fail = {k: [bool(none is not None and v >= FAIL_RATIO * n) for v, n in zip(vs, none)]
            for k, vs in curves.items() if k != "none"}
    charts.error_curves(xs, curves, out / f"sweep_{name}.png", title=f"antialiasing sweep: {name.replace('_', ' ')}",
                        xlabel=xlabel, ylabel="FLIP against 8×8 supersampling", xlog=xlog, fail=fail,
                        families={m.label: ("hardware" if m.family in ("none", "msaa") else "shader") for m in todo},
                        note=f"× marks a method that removes less than {1 - FAIL_RATIO:.0%} of no antialiasing's error; "
                             f"{make(xs[0])['output']['width']}×{make(xs[0])['output']['height']} pixels")
    return {"sweep": name, "x": list(xs), "flip": curves, "fails": {k: [x for x, f in zip(xs, v) if f] for k, v in fail.items()}}

"""What several pages share: the --quick filtering methods, timed renders, the sweeps' figures and
animations, method galleries, the bakes' noise and analytic sweeps, the shared ``chart multipass``
run, and small helpers."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image, ImageDraw

from ...core import charts
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.scenes import DELETE, load_scene, variant
from ...core.sheets import rgb
from ...core.timing import render_timed
from ...families import bake
from ...families.filtering.sweeps import sheet_box
from ...families.multipass import chart as mp_chart
from ..page import Page

# Filtering methods of the --quick report: one per behaviour (lavapipe gives identical images for
# hardware anisotropy 2…16, footprint assembly's levels differ only in their probe cap).
QUICK_FILTERING = ["nearest", "bilinear", "trilinear", "aniso-16", "fa-16", "ewa", "summed_area", "ripmap",
                   "reference"]


def geomean(xs) -> float | None:
    xs = [float(x) for x in xs if x is not None and x > 0 and math.isfinite(x)]
    return float(np.exp(np.mean(np.log(xs)))) if xs else None


def time_label(rows) -> str:
    return ("median GPU time per frame (ms, timestamp queries; log scale)"
            if all(r.get("median_gpu_ms") is not None for r in rows) else "median wall time per frame (ms, log scale)")


# The methods of the sweeps' animations: one per family of behaviour, so a frame stays readable.
GIF_METHODS = ["nearest", "trilinear", "aniso-16", "fa-16", "ewa", "reference"]


def _gif_frame(sheet: Path, cells: list[int], title: str, folder: Path) -> Path:
    """A frame of a sweep's animation: the chosen cells of the point's sheet, titled."""
    folder.mkdir(parents=True, exist_ok=True)
    with Image.open(sheet) as im:
        crops = [im.convert("RGB").crop(sheet_box(k)) for k in cells]
    w = sum(c.size[0] + 4 for c in crops) + 4
    frame = Image.new("RGB", (w, crops[0].size[1] + 18), (28, 28, 28))
    ImageDraw.Draw(frame).text((4, 2), title, fill=(255, 200, 0))
    x = 4
    for c in crops:
        frame.paste(c, (x, 16))
        x += c.size[0] + 4
    out = folder / f"{sheet.parent.name}_{sheet.stem}.png"
    frame.save(out)
    return out


def sweep_figures(page: Page, summary: dict, folder: Path, gifs: tuple[str, ...] = ()) -> None:
    """Each sweep's chart (failure region marked) with its failures listed, and the sweep's
    image sheets as a GIF for the sweeps named in ``gifs``."""
    for s in summary["sweeps"]:
        page.figure(folder / f"{s['name']}.png", f"{s['name']}: {s['title']}. Red × and shading: where a method "
                                                 f"fails (FLIP > {s['threshold']}, NaN/Inf or a failed render).")
        fails = {lab: xs for lab, xs in s["failures"].items() if xs}
        if fails:
            page.note("fails at: " + "; ".join(f"{lab}: {', '.join(map(str, xs))}" for lab, xs in fails.items()))
        if s["name"] in gifs:
            labels = list(s["curves"])
            shown = [lab for lab in GIF_METHODS if lab in labels]
            cells = [0] + [1 + labels.index(lab) for lab in shown]
            sheets = sorted((folder / s["name"]).glob("*.png"))
            frames = [_gif_frame(f, cells, f"{s['name']}: {x}", folder / "gif") for f, x in zip(sheets, s["x"])]
            page.gif(frames, folder / f"{s['name']}.gif",
                     f"{s['name']} as an animation, one frame per point ({', '.join(map(str, s['x']))}): the ground "
                     f"truth, then {', '.join(shown)}, magnified by nearest neighbour (every method: sweeps/"
                     f"{s['name']}/NN.png)")
    known = summary.get("known", [])
    new = summary.get("violations", [])
    if new:
        page.para(f"{len(new)} violation(s) where a method is meant to work: "
                  + "; ".join(f"{v['sweep']} [{v['x']}] {v['method']}: {v['message']}" for v in new))
    if known:
        page.note(f"{len(known)} known failure(s), drawn as failures: "
                  + "; ".join(f"{v['sweep']} [{v['x']}] {v['method']} ({v['known']['kind']}: {v['known']['reason']})"
                              for v in known[:12]) + (" …" if len(known) > 12 else ""))


def timed(page: Page, scene, *, base_dir: Path, workdir: Path, name: str):
    """A render with its image and, beside it, the fastest median frame time of a few timing-only
    passes after a warm-up (the first frames of a new pipeline compile it)."""
    t = render_timed(page.renderer, scene, base_dir=base_dir, workdir=workdir, name=name, frames=page.ctx.frames)
    for _ in range(2 if page.quick else 3):
        u = render_timed(page.renderer, scene, base_dir=base_dir, workdir=workdir, name=name,
                         frames=page.ctx.frames, image=False)
        if u.median_gpu_ms is not None and (t.median_gpu_ms is None or u.median_gpu_ms < t.median_gpu_ms):
            t.median_gpu_ms = u.median_gpu_ms
        if u.median_wall_ms is not None and (t.median_wall_ms is None or u.median_wall_ms < t.median_wall_ms):
            t.median_wall_ms = u.median_wall_ms
    return t


def method_gallery(page, out: Path, first: tuple, rows: Sequence[Mapping], per_method: dict) -> None:
    """``first`` (the reference image and its caption), then each method's image and FLIP error
    map, best first; each method's FLIP and time go into ``per_method`` for the headline."""
    methods = []
    for m in sorted(rows, key=lambda m: m["flip"]):
        methods.append((out / m["png"], f"{m['label']}: FLIP {m['flip']:.4f}, {m['time_ms']:.3f} ms",
                        out / m["error_map"], f"{m['label']}: FLIP error map"))
        d = per_method.setdefault(m["label"], {"flips": [], "times": []})
        d["flips"].append(m["flip"])
        d["times"].append(m["time_ms"])
    page.comparison(first, methods, pixelated=True)


BAKES = {"light_map": ("light map", "paths"), "ambient_occlusion": ("ambient occlusion", "rays")}


def run_bake(page: Page, scene: dict, base_dir: Path, folder: Path) -> tuple[dict, dict]:
    return bake.bake(page.renderer.binary, scene, base_dir, folder)


def _draws_with_bake(scene: dict) -> bool:
    return any(t.get("baked") for t in scene.get("textures", {}).values()) or any(
        tu.get("uv_set", 0) == 1 for m in scene.get("materials", {}).values() for tu in m.get("textures", []))


def bake_noise(page: Page, kind: str) -> None:
    """Each baked scene's (scenes/multitexturing, scenes/ambient_occlusion) bake of ``kind`` at rising sample counts (the other kind
    left out, so each is timed alone) against a bake with 8× the largest count: Monte Carlo
    noise against cost."""
    name, unit = BAKES[kind]
    for f in sorted([*(SCENES_DIR / "multitexturing").glob("*.json"), *(SCENES_DIR / "ambient_occlusion").glob("*.json")], key=lambda p: p.name):
        base = load_scene(f)
        # Scenes drawn with their bake are shown as renders (above); their bakes are direct
        # light or small, and one noise sweep per kind keeps the headline to one curve.
        if kind not in base.get("bake", {}) or _draws_with_bake(base):
            continue
        page.heading(f"baking {f.parent.name}/{f.stem}: {name} noise against samples")
        page.scene_json(f)
        counts = [4, 16] if page.quick else [16, 32, 64, 128]
        size = 64 if page.quick else None  # the scene's own atlas size in the full report
        other = {f"/bake/{k}": DELETE for k in BAKES if k != kind}
        ptr = f"/bake/{kind}"
        # the atlas size: one for both maps (bake.size) or, in older scenes, one per map
        size_ptr = "/bake/size" if "size" in base["bake"] or "size" not in base["bake"][kind] else f"{ptr}/size"
        sz = {size_ptr: size} if size else {}
        ref_n = 8 * counts[-1]
        _, ref = run_bake(page, variant(base, {**other, **sz, f"{ptr}/samples": ref_n, f"{ptr}/seed": 7}), f.parent,
                       page.dir / "bake" / f"{f.stem}_{kind}_ref")
        ref = ref[kind].astype(np.float64)
        covered = ref[..., 3] > 0 if ref.shape[-1] == 4 else np.ones(ref.shape[:2], bool)
        scale = float(np.mean(ref[covered][..., :3])) or 1.0
        rows, shots, items = [], [], []
        for n in counts:
            folder = page.dir / "bake" / f"{f.stem}_{kind}_{n}"
            sc = variant(base, {**other, **sz, f"{ptr}/samples": n})
            info, img = run_bake(page, sc, f.parent, folder)
            # the faster of two bakes (the same bytes: one seed), as the machine is shared
            secs = min(float(info["stats"]["seconds"]), float(run_bake(page, sc, f.parent, folder)[0]["stats"]["seconds"]))
            a = img[kind].astype(np.float64)
            err = np.sqrt(np.mean((a[covered][..., :3] - ref[covered][..., :3]) ** 2)) / scale
            label = f"{n} {unit}/texel"
            rows.append({"label": label, "family": "shader", "rel_rmse": err, "time_ms": secs * 1000, "kind": kind,
                         "samples": n, "seconds": secs})
            items.append((folder / f"{kind}.png", f"{name}, {label}: relative RMSE {err:.4f}, {secs:.2f} s"))
            shots.append((f"{n} {unit}", rgb(folder / f"{kind}.png")))
            page.add_headline(f"{name}, {label}", err, f"relative RMSE vs a {ref_n}-{unit} bake (covered texels)",
                              secs, "s to bake", group=f"bake noise, {f.stem}")
        ref_png = page.dir / "bake" / f"{f.stem}_{kind}_ref" / f"{kind}.png"
        items.append((ref_png, f"reference: {ref_n} {unit}/texel"))
        shots.append((f"{ref_n} {unit} (reference)", rgb(ref_png)))
        # the window where the PNGs (what a reader sees: clipped, sRGB) differ most from the reference's
        maps = [np.abs(im.astype(np.float64) - shots[-1][1]).mean(-1) for _, im in shots[:-1]]
        page.gallery(items)
        page.magnifier(shots, page.dir / "bake" / f"{f.stem}_{kind}_magnified.png", err_maps=maps,
                       caption=f"{name}: the same atlas region at every sample count, magnified by nearest "
                               f"neighbour where the noise is highest")
        curves = {name: [r["rel_rmse"] for r in rows],
                  "1/√N (Monte Carlo noise, from the first point)": [rows[0]["rel_rmse"] * math.sqrt(counts[0] / n)
                                                                      for n in counts]}
        chart = page.dir / "bake" / f"{f.stem}_{kind}_noise.png"
        charts.error_curves(counts, curves, chart, title=f"{f.stem}: {name} bake noise against samples per texel",
                            xlabel="samples per texel (log scale)", ylabel="relative RMSE vs the reference bake",
                            xlog=True, ylog=True, note="A bake whose error stops falling like 1/√N has a bias the "
                                                       "reference shares or a reference that is not converged.")
        page.figure(chart, "error against samples per texel, with the 1/√N line of unbiased Monte Carlo noise")
        cost = page.dir / "bake" / f"{f.stem}_{kind}_cost.png"
        front = charts.error_vs_time(rows, cost, err_key="rel_rmse", title=f"{f.stem}: {name} bake error against "
                                     "bake time", time_label="bake time (ms, CPU, all cores; log scale)")
        page.figure(cost, f"error against cost; Pareto front: {', '.join(front)}")
        write_csv(page.dir / "bake" / f"{f.stem}_{kind}.csv", rows, ["label", "kind", "samples", "rel_rmse", "seconds"])
        page.data([page.dir / "bake" / f"{f.stem}_{kind}.csv"])
    if page.quick:
        page.note("--quick bakes 64² atlases, which take a fraction of a second: their times are mostly the bake's "
                  "fixed cost, not the samples.")


def analytic_sweep(page: Page, *, key: str, values, scene_of, measure, threshold: float, xlabel: str,
                    ylabel: str, title: str, group: str, metric: str, label_of, cost_of, cost_unit: str,
                    image_kind: str) -> list[dict]:
    """A bake of ``scene_of(v)`` per value, its error against the exact answer (``measure(info,
    maps) -> error``), the sweep with the values past ``threshold`` marked as
    the failure region, the error-against-cost chart with its Pareto front and a headline row
    per value; the rows."""
    folder = page.dir / "analytic" / key
    rows, items = [], []
    for v in values:
        info, maps = run_bake(page, scene_of(v), SCENES_DIR, folder / str(v))
        err = float(measure(info, maps))
        # the faster of two bakes (the same bytes: one seed), as the machine is shared
        secs = min(float(info["stats"]["seconds"]),
                   float(run_bake(page, scene_of(v), SCENES_DIR, folder / str(v))[0]["stats"]["seconds"]))
        label = label_of(v)
        rows.append({"label": label, "family": "shader", "value": v, "error": err, "seconds": secs,
                     "cost": cost_of(v, secs), "fails": err > threshold})
        png = folder / str(v) / f"{image_kind}.png"
        items.append((png, f"{label}: error {err:.4f}{' (fails)' if err > threshold else ''}"))
        page.add_headline(label, err, metric, cost_of(v, secs), cost_unit, group=group)
    page.gallery(items)
    sweep = folder / "sweep.png"
    charts.error_curves([r["value"] for r in rows], {ylabel: [r["error"] for r in rows]}, sweep, title=title,
                        xlabel=xlabel, ylabel=ylabel, threshold=threshold, xlog=True, ylog=True,
                        fail={ylabel: [r["fails"] for r in rows]})
    fails = [r["label"] for r in rows if r["fails"]]
    page.figure(sweep, f"{title}: red × and shading where the error exceeds {threshold:g} (the failure region"
                       f"{': ' + ', '.join(fails) if fails else ', empty here'})")
    cost = folder / "cost.png"
    front = charts.error_vs_time([dict(r, time_ms=r["cost"]) for r in rows], cost, err_key="error",
                                 title=f"{title}: error against cost", time_label=f"{cost_unit} (log scale)")
    page.figure(cost, f"error against cost; Pareto front: {', '.join(front)}")
    write_csv(folder / f"{key}.csv", rows, ["label", "value", "error", "seconds", "cost", "fails"])
    page.data([folder / f"{key}.csv"])
    return rows


def multipass_chart(page: Page) -> tuple[list[dict], Path]:
    """``chart multipass`` through the report's service, run once for the three pages that show
    it (multitexturing, multipass, blending): (its rows, its folder)."""
    summary, out = page.shared_run("multipass", lambda d: mp_chart.run(d, quick=page.quick, renderer=page.renderer,
                                                                       executor=page.ctx.executor))
    return summary["rows"], out


def chart_data(page: Page, out: Path) -> None:
    page.figure(out / "multipass.png", "chart multipass, every panel (mirrors, multitexture against multipass, the "
                                       "emulation's failure, environment maps, impostors); each page shows its part")
    page.data([out / "multipass.csv", out / "multipass.json"], "data behind chart multipass")


def linear_of(t) -> np.ndarray:
    return np.nan_to_num(t.linear.astype(np.float64), nan=0.0)


def sweep_chart(page: Page, path: Path, xs, curves: dict, fails: dict, *, threshold: float, title: str, xlabel: str,
                 ylabel: str, caption: str, xlog: bool = False, ylog: bool = False) -> None:
    charts.error_curves(xs, curves, path, title=title, xlabel=xlabel, ylabel=ylabel, threshold=threshold,
                        xlog=xlog, ylog=ylog, fail=fails)
    bad = sorted({str(x) for f in fails.values() for x, b in zip(xs, f) if b})
    page.figure(path, f"{caption} Red × and shading: the failure region ({', '.join(bad) if bad else 'empty here'}).")

"""The report's pages: one :class:`~py_harness.report.PageSpec` per technique family.

A family's page is one entry of :data:`PAGES`. The measure functions below call the family's
own chart and sweep code (filtering.py, sweeps.py, charts_compression.py, bench_mipgen.py) and
add what they wrote to the page; they compute nothing those modules already do. A family
without a measure function gets ``python -m py_harness chart <chart>`` run and its outputs
shown (``show``), so adding a family that has a chart command and a scenes folder is one entry.
A page whose scenes folder or chart command does not exist yet is listed on the index as "not
built yet" with what is missing, and appears once they land.
"""

from __future__ import annotations

import csv
import math
import shutil
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image

from . import charts, ground_truth, methods, metrics
from .filtering import render_timed
from .paths import SCENES_DIR
from .report import Page, PageSpec, fit, gt_samples, srgb_png
from .scenes import DELETE, load_scene, variant

# Filtering methods of the --quick report: one per behaviour (lavapipe gives identical images for
# hardware anisotropy 2…16, footprint assembly's levels differ only in their probe cap).
QUICK_FILTERING = ["nearest", "bilinear", "trilinear", "aniso-16", "fa-16", "ewa", "summed_area", "ripmap",
                   "reference"]


def _geomean(xs) -> float | None:
    xs = [float(x) for x in xs if x is not None and x > 0 and math.isfinite(x)]
    return float(np.exp(np.mean(np.log(xs)))) if xs else None


def _rgb(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _time_label(rows) -> str:
    return ("median GPU time per frame (ms, timestamp queries; log scale)"
            if all(r.get("median_gpu_ms") is not None for r in rows) else "median wall time per frame (ms, log scale)")


# The methods of the sweeps' animations: one per family of behaviour, so a frame stays readable.
GIF_METHODS = ["nearest", "trilinear", "aniso-16", "fa-16", "ewa", "reference"]


def _gif_frame(sheet: Path, cells: list[int], title: str, folder: Path) -> Path:
    """A frame of a sweep's animation: the chosen cells of the point's sheet, titled."""
    from PIL import ImageDraw

    from .sweeps import sheet_box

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


def _sweep_figures(page: Page, summary: dict, folder: Path, gifs: tuple[str, ...] = ()) -> None:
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


# --------------------------------------------------------------------------- shading


def measure_shading(page: Page) -> None:
    """flat, Gouraud and Phong on the same spheres: every material switched to one model, timed,
    and compared with the per-pixel (Phong) evaluation of the same light model."""
    path = SCENES_DIR / "shading" / "flat_gouraud_phong.json"
    base = fit(load_scene(path), page.ctx.max_side)
    modes = [m for m in page.ctx.vocab.get("shading", []) if m != "unlit"]
    page.heading("one light model, three places to evaluate it")
    imgs, rows = {}, []
    for mode in modes:
        sc = variant(base, {f"/materials/{k}/shading": mode for k in base["materials"]})
        t = timed(page, sc, base_dir=path.parent, workdir=page.dir / "modes", name=mode)
        imgs[mode] = (t, np.nan_to_num(t.linear.astype(np.float64), nan=0.0))
        rows.append({"label": mode, "family": "shader", "time_ms": t.time_ms, "median_gpu_ms": t.median_gpu_ms,
                     "median_wall_ms": t.median_wall_ms})
    ref = "phong" if "phong" in imgs else modes[-1]
    maps, shots, items = [], [], []
    for r in rows:
        t, lin = imgs[r["label"]]
        emap, fl = metrics.flip(imgs[ref][1], lin, linear=True)
        r["flip"] = fl
        r["psnr"] = metrics.psnr(imgs[ref][1], lin, linear=True)
        items.append((t.png, f"every sphere {r['label']}: {r['time_ms']:.3f} ms per frame"))
        if r["label"] != ref:
            fmap = page.dir / "modes" / f"{r['label']}.flip.png"
            Image.fromarray(metrics.flip_magma(imgs[ref][1], lin, linear=True)).save(fmap)
            items.append((fmap, f"{r['label']}: FLIP error map vs per-pixel {ref}, mean {fl:.4f}"))
            maps.append(emap)
        shots.append((r["label"], _rgb(t.png)))
        page.add_headline(r["label"], fl, f"FLIP vs per-pixel {ref} (same light model)", r["time_ms"], "ms/frame")
    page.gallery(items, pixelated=False)
    page.magnifier(shots, page.dir / "modes" / "magnified.png", err_maps=maps)
    fastest = min(rows, key=lambda r: r["time_ms"])
    measured = ", ".join(f"{r['label']} {r['time_ms']:.3f} ms" for r in rows)
    page.note(f"measured: {measured} per frame "
              f"at {base['output']['width']}×{base['output']['height']} pixels; {fastest['label']} is the fastest here. "
              "Flat and Gouraud evaluate the model per vertex of the tessellated spheres, per-pixel shading per covered "
              "pixel, so which one costs more depends on how many vertices a pixel has.")
    front = charts.error_vs_time(rows, page.dir / "modes" / "chart.png", title="shading: error against time",
                                 time_label=_time_label(rows))
    page.figure(page.dir / "modes" / "chart.png", "FLIP against the per-pixel evaluation, against time per frame; "
                                                   f"Pareto front: {', '.join(front)}")
    _write_csv(page.dir / "modes" / "shading.csv", rows, ["label", "flip", "psnr", "time_ms", "median_gpu_ms",
                                                           "median_wall_ms"])
    page.data([page.dir / "modes" / "shading.csv"])
    page.note("No stability sweep on this page: the shading models have no parameter that drives them into a "
              "failure region the way a footprint does for a filter. The per-pixel model is the reference here; "
              "the NumPy ground truth covers unlit scenes only.")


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


def _write_csv(path: Path, rows, fields) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)


# --------------------------------------------------------------------------- wrap modes


def measure_wrap(page: Page) -> None:
    """The wrap_modes sweep (sweeps.py) and, per address mode, trilinear's error on the sweep's
    scenes (exact ground truth) and its time on them."""
    from . import sweeps

    out = page.dir / "sweep"
    labels = QUICK_FILTERING if page.quick else None
    summary = sweeps.run(out, quick=page.quick, names=["wrap_modes"], method_labels=labels, renderer=page.renderer)
    page.heading("every address mode across tile seams and at the border")
    _sweep_figures(page, summary, out)
    s = summary["sweeps"][0]
    frames = sorted((out / "wrap_modes").glob("*.png"))
    page.gallery([(f, str(x)) for f, x in zip(frames, s["x"])])
    page.data([out / "sweeps.csv", out / "sweeps.json"])
    # the headline: one row per address mode, trilinear filtering (the hardware default)
    host = "trilinear"
    curve = s["curves"].get(host)
    if curve is None:
        return
    pts = sweeps.SWEEPS["wrap_modes"].build(page.quick, out / "textures")
    m = methods.by_label(host)
    by_mode: dict[str, dict] = {}
    for p, fl in zip(pts, curve["flip"]):
        name = p.info["mode"] if p.info["border"] is None else f"{p.info['mode']} ({p.info['border']})"
        t = timed(page, methods.apply(p.scene, m), base_dir=SCENES_DIR, workdir=out / ".timing", name="t")
        d = by_mode.setdefault(name, {"label": name, "family": "hardware", "flips": [], "times": []})
        d["flips"].append(fl)
        d["times"].append(t.time_ms)
    rows = []
    for d in by_mode.values():
        d["flip"] = float(np.mean(d["flips"]))
        d["time_ms"] = float(sum(d["times"]))
        rows.append(d)
        page.add_headline(d["label"], d["flip"], f"FLIP vs exact box filter, {host}, mean of magnified + minified",
                          d["time_ms"], "ms (both views)")
    chart = out / "wrap_cost.png"
    front = charts.error_vs_time(rows, chart, title=f"address modes with {host}: error against time",
                                 time_label="GPU time of the magnified + minified view (ms, log scale)")
    page.figure(chart, f"per address mode: {host}'s FLIP against the exact ground truth, against time; Pareto front: "
                       f"{', '.join(front)}")
    _write_csv(out / "wrap_cost.csv", rows, ["label", "flip", "time_ms"])
    page.data([out / "wrap_cost.csv"])


# --------------------------------------------------------------------------- filtering


def method_gallery(page, out: Path, first: tuple, rows: Sequence[Mapping], per_method: dict) -> None:
    """``first`` (the reference image and its caption), then each method's image and FLIP error
    map, best first; each method's FLIP and time go into ``per_method`` for the headline."""
    items = [first]
    for m in sorted(rows, key=lambda m: m["flip"]):
        items += [(out / m["png"], f"{m['label']}: FLIP {m['flip']:.4f}, {m['time_ms']:.3f} ms"),
                  (out / m["error_map"], f"{m['label']}: FLIP error map")]
        d = per_method.setdefault(m["label"], {"flips": [], "times": []})
        d["flips"].append(m["flip"])
        d["times"].append(m["time_ms"])
    page.gallery(items)


def measure_filtering(page: Page) -> None:
    """``chart filtering`` (every method on every scenes/filtering scene) and the stability sweeps."""
    from . import filtering, sweeps

    out = page.dir / "chart"
    labels = QUICK_FILTERING if page.quick else None
    opts = filtering.Options.make(out, page.quick, methods=labels)
    summary = filtering.run(opts, renderer=page.renderer)
    shutil.rmtree(out / "cache", ignore_errors=True)  # its ground-truth cache: large, and no part of the site
    per_method: dict[str, dict] = {}
    for res in summary["scenes"]:
        sid = res["scene"]
        page.heading(f"filtering/{sid}")
        page.scene_json(SCENES_DIR / "filtering" / f"{sid}.json")
        g = res["ground_truth"]
        page.figure(out / f"{sid}.png", f"{sid}: FLIP against the ground truth ({g['kind']}, "
                                        f"{g.get('samples_per_side')}² samples/pixel) against time, Pareto front "
                                        f"{', '.join(res['pareto_front'])}")
        page.figure(out / f"{sid}_methods.png", "every method side by side; below each, the same crop magnified "
                                                "by nearest neighbour where the methods' errors are highest",
                    pixelated=True)
        method_gallery(page, out, (out / sid / "ground_truth.png", "ground truth"), res["methods"], per_method)
        page.table(["method", "FLIP", "PSNR dB", "SSIM", "GPU ms", "wall ms", "Pareto"],
                   [[m["label"], m["flip"], m["psnr"], m["ssim"], m["median_gpu_ms"], m["median_wall_ms"], m["pareto"]]
                    for m in sorted(res["methods"], key=lambda m: m["flip"])], caption=f"{sid}, {res['size'][0]}×"
                   f"{res['size'][1]} pixels, {opts.frames} frames per method (median)")
        ties = res["convergence_check"].get("ties")
        if ties:
            page.note("tied (closer in FLIP than the ground truth's last doubling changes it): "
                      + "; ".join(" ~ ".join(t) for t in ties))
        for f in res["failed"]:
            page.para(f"{f['label']} failed: {f['error']}")
    page.data([out / "filtering.csv", out / "filtering.json"])
    for lab, d in sorted(per_method.items(), key=lambda kv: np.mean(kv[1]["flips"])):
        page.add_headline(lab, float(np.mean(d["flips"])), f"FLIP vs ground truth, mean over {len(d['flips'])} scenes",
                          _geomean(d["times"]), "ms/frame (geometric mean)")
    page.heading("stability sweeps: each method driven into the region where it fails")
    sw_out = page.dir / "sweeps"
    sw = sweeps.run(sw_out, quick=page.quick, method_labels=labels, renderer=page.renderer)
    _sweep_figures(page, sw, sw_out, gifs=("view_angle", "scale"))
    page.data([sw_out / "sweeps.csv", sw_out / "sweeps.json"])


# --------------------------------------------------------------------------- antialiasing


def measure_antialiasing(page: Page) -> None:
    """``chart antialiasing`` (every method on every scenes/antialiasing scene against 8×8
    supersampling) with its edge-angle and line-width sweeps."""
    from . import antialiasing

    out = page.dir / "chart"
    opts = antialiasing.Options.make(out, page.quick, sweeps=True)
    summary = antialiasing.run(opts, renderer=page.renderer)
    per_method: dict[str, dict] = {}
    for res in summary["scenes"]:
        sid = res["scene"]
        page.heading(f"antialiasing/{sid}")
        page.scene_json(antialiasing.AA_DIR / f"{sid}.json")
        page.figure(out / f"{sid}.png", f"{sid}: FLIP against 8×8 supersampling against GPU time per frame (every "
                                        f"pass), Pareto front {', '.join(res['pareto_front'])}")
        page.figure(out / f"{sid}_methods.png", "every method side by side; below each, the same crop magnified by "
                                                "nearest neighbour where the methods' errors are highest",
                    pixelated=True)
        method_gallery(page, out, (out / sid / "reference.png", "reference: 8×8 supersampling"), res["methods"], per_method)
        page.table(["method", "FLIP", "PSNR dB", "GPU ms", "× none", "AA bytes", "Pareto"],
                   [[m["label"], m["flip"], m["psnr"], m["median_gpu_ms"], m["time_vs_none"], m["aa_bytes"], m["pareto"]]
                    for m in sorted(res["methods"], key=lambda m: m["flip"])],
                   caption=f"{sid}, {res['size'][0]}×{res['size'][1]} pixels")
        for f in res["failed"]:
            page.para(f"{f['label']} failed: {f['error']}")
    page.data([out / "antialiasing.csv", out / "antialiasing.json"])
    for lab, d in sorted(per_method.items(), key=lambda kv: np.mean(kv[1]["flips"])):
        page.add_headline(lab, float(np.mean(d["flips"])), f"FLIP vs 8×8 supersampling, mean over {len(d['flips'])} "
                                                           "scenes", _geomean(d["times"]), "ms/frame (geometric mean)")
    if summary["sweeps"]:
        page.heading("sweeps: edge angle and line width")
    for sw in summary["sweeps"]:
        page.figure(out / f"sweep_{sw['sweep']}.png", f"{sw['sweep'].replace('_', ' ')}: × marks where a method fails "
                                                      "(removes too little of no antialiasing's error)")
        fails = {k: v for k, v in sw["fails"].items() if v}
        if fails:
            page.note("fails at: " + "; ".join(f"{k}: {', '.join(map(str, v))}" for k, v in fails.items()))


# --------------------------------------------------------------------------- mip generation


def measure_mipgen(page: Page) -> None:
    """``bench mipgen`` (GPU against CPU generation) and, per kernel and generator, a tilted
    gravel plane read through the chain, against the NumPy ground truth."""
    from . import bench_mipgen

    out = page.dir / "bench"
    sizes = [256, 512] if page.quick else None
    res = bench_mipgen.run(out, quick=page.quick, renderer=page.renderer, sizes=sizes)
    rows = res["rows"]
    page.heading("GPU against CPU generation of the whole chain")
    page.table(["size", "kernel", "levels", "GPU wall ms", "GPU pass ms", "CPU ms", "CPU/GPU"],
               [[f"{r['side']}²", r["kernel"], r["levels"], r["gpu_wall_ms"], r["gpu_pass_ms"], r["cpu_wall_ms"],
                 r["cpu_over_gpu"]] for r in rows], caption=f"median of {res['repeats']} per case")
    sides = sorted({r["side"] for r in rows})
    curves = {}
    for k in bench_mipgen.KERNELS:
        for meth in bench_mipgen.METHODS:
            curves[f"{meth} {k}"] = [next(r[f"{meth}_wall_ms"] for r in rows if r["side"] == s and r["kernel"] == k)
                                     for s in sides]
    charts.error_curves(sides, curves, out / "mipgen_sizes.png", title="mip generation time against texture size",
                        xlabel="texture side (texels, log scale)", ylabel="median wall time (ms, log scale)",
                        xlog=True, ylog=True, families={c: ("shader" if c.startswith("gpu") else "hardware")
                                                        for c in curves})
    page.figure(out / "mipgen_sizes.png", "time to make the whole chain against texture size (GPU: compute "
                                          "passes on lavapipe, i.e. the same CPU; CPU: texture::mip_chain)")
    _write_csv(out / "mipgen.csv", [{k: v for k, v in r.items() if k != "runs"} for r in rows],
               ["side", "kernel", "levels", "gpu_wall_ms", "gpu_pass_ms", "cpu_wall_ms", "cpu_over_gpu"])
    page.data([out / "mipgen.csv", out / "mipgen.json"])

    page.heading("what the chain does to a minified texture")
    path = SCENES_DIR / "filtering" / "gravel_plane.json"
    scene = fit(load_scene(path), 96 if page.quick else 256)
    page.scene_json(path)
    gt = ground_truth.cached_render(scene, base_dir=path.parent, cache_dir=page.ctx.out / ".cache",
                                    k=gt_samples(page.ctx))
    gt8 = srgb_png(gt, out / "ground_truth.png")
    largest = max(sides)
    shots, maps, items, chart_rows = [("ground truth", gt8)], [], [(out / "ground_truth.png", "ground truth")], []
    tex = next(iter(scene["textures"]))
    for k in page.ctx.vocab.get("mip_kernel", bench_mipgen.KERNELS):
        for meth in page.ctx.vocab.get("mip_generation", bench_mipgen.METHODS):
            label = f"{meth} {k}"
            sc = variant(scene, {f"/textures/{tex}/mip_kernel": k, f"/textures/{tex}/mip_generation": meth})
            t = render_timed(page.renderer, sc, base_dir=path.parent, workdir=out, name=label.replace(" ", "_"),
                             frames=1)
            lin = np.nan_to_num(t.linear.astype(np.float64), nan=0.0)
            emap, fl = metrics.flip(gt, lin, linear=True)
            fmap = out / f"{label.replace(' ', '_')}.flip.png"
            Image.fromarray(metrics.flip_magma(gt, lin, linear=True)).save(fmap)
            items += [(t.png, f"{label}: FLIP {fl:.4f}"), (fmap, f"{label}: error map")]
            shots.append((label, _rgb(t.png)))
            maps.append(emap)
            bench = next((r for r in rows if r["side"] == largest and r["kernel"] == k), None)
            cost = bench[f"{meth}_wall_ms"] if bench else None
            chart_rows.append({"label": label, "family": "shader" if meth == "gpu" else "reference", "flip": fl,
                               "time_ms": cost})
            page.add_headline(label, fl, "FLIP vs NumPy ground truth, trilinear on a tilted plane",
                              cost, f"ms to make a {largest}² chain")
    page.gallery(items)
    page.magnifier(shots, out / "magnified.png", err_maps=maps)
    front = charts.error_vs_time([r for r in chart_rows if r["time_ms"]], out / "mipgen_chart.png",
                                 title="mip generation: the chain's error (trilinear view) against its cost",
                                 time_label=f"time to make a {largest}² chain (ms, log scale)")
    page.figure(out / "mipgen_chart.png", f"error against generation cost; Pareto front: {', '.join(front)}")
    page.note("No stability sweep of its own: the filtering page's scale and lod_bias sweeps read these chains "
              "(made on the GPU with the box kernel, the default).")


# --------------------------------------------------------------------------- light maps and AO


BAKES = {"light_map": ("light map", "paths"), "ambient_occlusion": ("ambient occlusion", "rays")}


def _bake(page: Page, scene: dict, base_dir: Path, folder: Path) -> tuple[dict, dict]:
    """``footprint bake`` of ``scene`` into ``folder``: (bake.json, {kind: linear array})."""
    import json
    import subprocess

    from .scenes import absolutize_paths, dump_scene

    folder.mkdir(parents=True, exist_ok=True)
    path = dump_scene(absolutize_paths(scene, base_dir), folder / "scene.json")
    cp = subprocess.run([str(page.renderer.binary), "bake", str(path), "-o", str(folder)], capture_output=True,
                        text=True, timeout=1200)
    if cp.returncode != 0:
        raise RuntimeError(f"footprint bake exited {cp.returncode}: {cp.stderr.strip()[-2000:]}")
    info = json.loads((folder / "bake.json").read_text())
    return info, {k: np.load(folder / f"{k}.npy") for k in BAKES if (folder / f"{k}.npy").is_file()}


def _draws_with_bake(scene: dict) -> bool:
    return any(t.get("baked") for t in scene.get("textures", {}).values()) or any(
        tu.get("uv_set", 0) == 1 for m in scene.get("materials", {}).values() for tu in m.get("textures", []))


def measure_light_maps(page: Page) -> None:
    """Each scene's bake (``footprint bake``) at rising sample counts, one kind at a time (so each
    is timed alone), against a bake with 8× the largest count: Monte Carlo noise against cost."""
    for f in sorted((SCENES_DIR / "light_maps").glob("*.json")):
        base = load_scene(f)
        # Scenes drawn with their bake are shown as renders (above); their bakes are direct
        # light or small, and one noise sweep per kind keeps the headline to one curve.
        if "bake" not in base or _draws_with_bake(base):
            continue
        page.heading(f"baking light_maps/{f.stem}: noise against samples")
        counts = [4, 16] if page.quick else [16, 32, 64, 128]
        size = 64 if page.quick else None  # the scene's own atlas size in the full report
        rows, curves = [], {}
        for kind, (name, unit) in BAKES.items():
            if kind not in base["bake"]:
                continue
            other = {f"/bake/{k}": DELETE for k in BAKES if k != kind}
            ptr = f"/bake/{kind}"
            # the atlas size: one for both maps (bake.size) or, in older scenes, one per map
            size_ptr = "/bake/size" if "size" in base["bake"] or "size" not in base["bake"][kind] else f"{ptr}/size"
            sz = {size_ptr: size} if size else {}
            ref_n = 8 * counts[-1]
            _, ref = _bake(page, variant(base, {**other, **sz, f"{ptr}/samples": ref_n, f"{ptr}/seed": 7}), f.parent,
                           page.dir / "bake" / f"{f.stem}_{kind}_ref")
            ref = ref[kind].astype(np.float64)
            covered = ref[..., 3] > 0 if ref.shape[-1] == 4 else np.ones(ref.shape[:2], bool)
            scale = float(np.mean(ref[covered][..., :3])) or 1.0
            shots, maps, items = [], [], []
            for n in counts:
                folder = page.dir / "bake" / f"{f.stem}_{kind}_{n}"
                sc = variant(base, {**other, **sz, f"{ptr}/samples": n})
                info, img = _bake(page, sc, f.parent, folder)
                # the faster of two bakes (the same bytes: one seed), as the machine is shared
                secs = min(float(info["stats"]["seconds"]), float(_bake(page, sc, f.parent, folder)[0]["stats"]["seconds"]))
                a = img[kind].astype(np.float64)
                err = np.sqrt(np.mean((a[covered][..., :3] - ref[covered][..., :3]) ** 2)) / scale
                label = f"{name}, {n} {unit}/texel"
                rows.append({"label": label, "family": "shader", "rel_rmse": err, "time_ms": secs * 1000, "kind": kind,
                             "samples": n, "seconds": secs})
                curves.setdefault(name, []).append(err)
                items.append((folder / f"{kind}.png", f"{label}: relative RMSE {err:.4f}, {secs:.2f} s"))
                shots.append((f"{n} {unit}", _rgb(folder / f"{kind}.png")))
                page.add_headline(label, err, f"relative RMSE vs a {ref_n}-{unit} bake (covered texels)",
                                  secs, "s to bake")
            ref_png = page.dir / "bake" / f"{f.stem}_{kind}_ref" / f"{kind}.png"
            items.append((ref_png, f"reference: {ref_n} {unit}/texel"))
            shots.append((f"{ref_n} {unit} (reference)", _rgb(ref_png)))
            # the window where the PNGs (what a reader sees: clipped, sRGB) differ most from the reference's
            maps = [np.abs(im.astype(np.float64) - shots[-1][1]).mean(-1) for _, im in shots[:-1]]
            page.gallery(items)
            page.magnifier(shots, page.dir / "bake" / f"{f.stem}_{kind}_magnified.png", err_maps=maps,
                           caption=f"{name}: the same atlas region at every sample count, magnified by nearest "
                                   f"neighbour where the noise is highest")
        curves["1/√N (Monte Carlo noise, from the first point)"] = [
            rows[0]["rel_rmse"] * math.sqrt(counts[0] / n) for n in counts] if rows else []
        chart = page.dir / "bake" / f"{f.stem}_noise.png"
        charts.error_curves(counts, curves, chart, title=f"{f.stem}: bake noise against samples per texel",
                            xlabel="samples per texel (log scale)", ylabel="relative RMSE vs the reference bake",
                            xlog=True, ylog=True, note="A bake whose error stops falling like 1/√N has a bias the "
                                                       "reference shares or a reference that is not converged.")
        page.figure(chart, "error against samples per texel, with the 1/√N line of unbiased Monte Carlo noise")
        front = charts.error_vs_time(rows, page.dir / "bake" / f"{f.stem}_cost.png", err_key="rel_rmse",
                                     title=f"{f.stem}: bake error against bake time",
                                     time_label="bake time (ms, CPU, all cores; log scale)")
        page.figure(page.dir / "bake" / f"{f.stem}_cost.png", f"error against cost; Pareto front: {', '.join(front)}")
        _write_csv(page.dir / "bake" / f"{f.stem}.csv", rows, ["label", "kind", "samples", "rel_rmse", "seconds"])
        page.data([page.dir / "bake" / f"{f.stem}.csv"])
    if page.quick:
        page.note("--quick bakes 64² atlases, which take a fraction of a second: their times are mostly the bake's "
                  "fixed cost, not the samples.")
    page.note("The renderer does not draw with the baked maps yet (that needs the second UV set of "
              "multitexturing), so the scenes above are rendered with their live lights; the atlases are what the "
              "bake made.")


# --------------------------------------------------------------------------- compression


def measure_compression(page: Page) -> None:
    """``chart compression``: footprint's BC1 encoders against etcpak and quicktex."""
    from . import charts_compression as cc

    out = page.dir / "chart"
    names = ["astronaut", "coffee"] if page.quick else cc.PHOTOS
    levels = [0, 10] if page.quick else cc.QUICKTEX_LEVELS
    summaries = cc.run(out, names, 0.05 if page.quick else 0.3, levels, gpu=True)
    page.heading("BC1 encoders: quality against speed")
    page.figure(out / "compression.png", "PSNR of the specification's decode against encode speed (one thread; "
                                         "hollow: all cores), Pareto front dashed")
    page.figure(out / "compression_error_maps.png", "|decoded − original| × 8 on a crop, per encoder")
    page.table(["encoder", "PSNR dB (spec decode)", "PSNR dB (GPU decode)", "MPix/s 1 thread", "MPix/s all cores",
                "Pareto"], [[s.encoder, s.mean_psnr_spec_db, s.mean_psnr_gpu_db, s.median_one_thread_cpu_mpix_s,
                             s.median_all_cores_wall_best_mpix_s, s.pareto] for s in summaries],
               caption=f"photos: {', '.join(names)}")
    page.data([out / "compression.csv", out / "compression.json"])
    for s in summaries:
        page.add_headline(s.encoder, s.mean_psnr_spec_db, f"PSNR dB vs the photo (higher is better), mean of {len(names)}",
                          1.0 / s.median_one_thread_cpu_mpix_s, "s/MPix, one thread")
    page.note("No stability sweep: an encoder has no parameter to drive into failure; its error maps show where "
              "4×4 blocks with more than two colour directions lose detail.")


# --------------------------------------------------------------------------- the pages


PAGES: list[PageSpec] = [
    PageSpec(
        "shading", "Shading: flat, Gouraud, Phong", "slides 4–5 (OpenGL lighting refresher)",
        """The Phong light model adds an ambient, a diffuse and a specular term. Where it is evaluated is a separate
        choice: once per triangle (flat: every triangle one colour, facets visible), once per vertex with the colours
        interpolated across the triangle (Gouraud: smooth, but a highlight that falls inside a triangle is smeared or
        lost, since it only exists where a vertex sees it), or per pixel with the normal interpolated (Phong shading).

        The images below switch every sphere to one of the three and compare each with the per-pixel evaluation of
        the same model. Look at the highlight: flat turns it into one bright facet, Gouraud into a blurred patch
        following the triangles, Phong keeps it round; the specular term is what per-vertex evaluation gets wrong,
        the diffuse term it gets nearly right.""",
        scenes=("shading",), measure=measure_shading, baseline="flat"),
    PageSpec(
        "texture-spaces", "Texture spaces and projectors", "slides 9–12 (texture spaces, texture projectors)",
        """A texture lives in its own (u, v) space. Getting it onto a surface takes a parametrisation from object
        space to parameter space, and rendering then maps object space to the image. The coordinates either come with
        the model (authored in a modelling program, as in the OBJ file below) or a projector makes them from the
        geometry: planar, cylindrical or spherical.

        The shapes show where each projector puts its seams and where it stretches the texture: a sphere's poles
        pinch the texture together, a cylinder's cap gets a smeared projection, a plane stretches the texture along
        whatever it does not face. These scenes are lit, which the NumPy ground-truth model does not cover, so they
        have no error map.""",
        scenes=("meshes",)),
    PageSpec(
        "wrap-modes", "Wrap modes and procedural textures", "slide 13 (texture functions: repeat, mirror, clamp, border)",
        """Texture coordinates outside [0, 1] are folded back by the sampler's address mode: repeat tiles the image,
        mirror_repeat flips every other tile (so the seams match), clamp_to_edge stretches the edge texels outwards
        and clamp_to_border paints a border colour. A procedural texture is made from a formula instead of an image
        (a checker, value noise) and is sampled the same way.

        The sweep below renders every mode magnified (the seams are visible texel by texel) and minified (several
        tiles fall into one pixel) and compares each filtering method with the exact box-filtered ground truth. The
        failures it marks at clamp_to_edge minified are inherent: a mip level's edge texel is already the average of
        texels inwards, so no method that reads mip levels gets the stretched level-0 edge.""",
        scenes=("textures_and_wrap",), measure=measure_wrap, baseline="repeat"),
    PageSpec(
        "filtering", "Texture filtering: aliasing, mipmaps, anisotropy", "slides 14–31 (aliasing, MIP mapping, "
                                                                          "anisotropic filtering, signal pipeline)",
        """A pixel's right colour is the weighted mean of the texture over the pixel's footprint, the pixel area
        projected into texture space. When the footprint covers many texels, taking one sample aliases: the texture is
        undersampled and its detail turns into noise and moiré. Magnification needs reconstruction only (bilinear
        interpolation between four texels); minification needs band-limiting first.

        MIP mapping band-limits ahead of time: each level halves the resolution, and the level is picked from the
        footprint's longer side (D = log2 of it); trilinear blends the two nearest levels so the level changes do not
        show as bands. A footprint seen at a grazing angle is long and thin, and an isotropic level blurs it along its
        short side: anisotropic methods (hardware anisotropy, footprint assembly, EWA, summed-area tables, RIP maps)
        cover the long side with several lookups or an area query. The reference supersamples the pixel at level 0.

        Each scene's chart plots error against time with the Pareto front (the methods nothing beats on both); the
        magnified crops show blur and aliasing texel by texel; the sweeps drive each method into the region where it
        breaks (grazing angles, huge coordinates, tiny textures, extreme scales and biases).""",
        scenes=("sampling",), requires=("filtering",), chart="filtering", measure=measure_filtering,
        baseline="trilinear"),
    PageSpec(
        "mip-generation", "Mip generation: box and Lanczos, GPU and CPU", "slides 17–19 (MIP mapping)",
        """Every mip level is the level above filtered and downsampled by two, down to one texel. The classic choice
        is the 2×2 box (the mean of four texels); a wider kernel such as Lanczos-3 keeps more contrast in the lower
        levels at the price of a little ringing. footprint makes the chain either on the CPU (the reference) or in a
        compute pass on the GPU.

        The table and chart give the time to make a whole chain; the images read the chain through a trilinear
        sampler on a tilted plane and compare it with the ground truth: look at the far gravel, where the lower
        levels are read, for how much contrast each kernel keeps. The GPU's and the CPU's chains of one kernel are
        meant to be the same texels, so their rows should agree.""",
        requires=("filtering",), measure=measure_mipgen, baseline="cpu box"),
    PageSpec(
        "antialiasing", "Antialiasing: supersampling, MSAA, post-process", "slide 32 (full-scene antialiasing)",
        """Texture filtering removes aliasing inside a surface; geometry edges alias too. Supersampling renders more
        samples per pixel and averages them; multisampling (MSAA) keeps several coverage and depth samples per pixel
        but runs the shader once; morphological methods (FXAA, SMAA) find edges in the finished image and blend
        across them.""",
        requires=("antialiasing",), chart="antialiasing", measure=measure_antialiasing, baseline="none"),
    PageSpec(
        "texture-coordinates", "Texture coordinate generation, animation, projective texturing and shadows",
        "slides 46–71 (texgen, texture matrix, projective texturing, shadows)",
        """Texture coordinates can be computed instead of stored: object-linear or eye-linear generation takes a
        plane per coordinate (s = p·x), and a texture matrix applied every frame animates them (flowing water, a
        conveyor belt). Projective texturing is the same idea with a projector: the light's view and projection map
        each point to homogeneous (s, t, r, q), divided by q per fragment, so a slide is projected onto the scene
        (and behind the projector too, unless q < 0 is rejected). Comparing r/q with a depth map seen from the light
        turns the projector into a shadow; a point light needs six such depth maps, one per cube face.""",
        scenes=("projection",), chart="projection"),
    PageSpec(
        "light-maps", "Light maps and ambient occlusion", "slides 35–45 (light maps, AO)",
        """A light map stores precomputed diffuse lighting (it does not depend on the view), so it can carry
        expensive global effects (soft shadows, colour bleeding) at no cost at run time; ambient occlusion is the
        special case of a diffuse sky: the cosine-weighted visibility of the environment darkens creases and
        contacts.

        The bake (footprint bake) is Monte Carlo: each texel averages random paths (light map) or rays (AO), so
        its error is noise that falls like 1/√N with N samples per texel. The atlases below are baked at rising N
        and compared with a bake of 8× the largest N; the magnified crops show the grain shrinking.""",
        scenes=("light_maps",), measure=measure_light_maps),
    PageSpec(
        "multipass", "Multitexturing, multipass rendering and blending", "slides 33–34, 73–81 (multitexturing, "
                                                                         "multipass, framebuffer blending)",
        """Multitexturing combines several textures in one pass, e.g. a tiling surface texture times a
        low-resolution light map (C = CT1 · CT0). A second pass over the scene can add what one pass cannot: the first establishes depth (and the diffuse
        light), the next ones test against it and blend into the framebuffer, C = Cs·S + Cd·D, with weights such as
        alpha and 1 − alpha for transparency or the destination colour for a multiplied light map. The same result
        as multitexturing, at the cost of drawing the scene again.""",
        scenes=("multipass",), chart="multipass"),
    PageSpec(
        "compression", "Texture compression: BC1 (S3TC/DXT1)", "slide 72 (texture compression)",
        """BC1 stores each 4×4 block of texels as two 16-bit colours (5 bits red, 6 green, 5 blue) and a 2-bit index
        per texel choosing one of four colours on the line between them: 8:1 against RGBA8 (6:1 against RGB8). The
        decoder is fixed; the encoder decides the quality by how well it picks the two end points.

        The chart sets footprint's two encoders against etcpak and quicktex (a port of rgbcx) on real photos;
        the error maps show blocks whose texels do not lie near one line in colour space. The rendered scene samples
        the same photo uncompressed and through both encoders, and the GPU decodes the blocks itself.""",
        scenes=("compression",), measure=measure_compression, baseline="etcpak"),
]

"""The report's pages: one :class:`~py_harness.report.PageSpec` per technique family.

A family's page is one entry of :data:`PAGES`. The measure functions below call the family's
own chart and sweep code (filtering.py, sweeps.py, antialiasing.py, charts_compression.py,
bench_mipgen.py, charts_multipass.py, projection.py, bakes.py) through the report's service
and add what they wrote to the page; they compute nothing those modules already do (what they
add are references the charts lack: the multitexture product, the blend scenes per operation,
perspective against affine, the remedies' times). A family
without a measure function gets ``python -m py_harness chart <chart>`` run and its outputs
shown (``show``), so adding a family that has a chart command and a scenes folder is one entry.
A page whose scenes folder or chart command does not exist yet is listed on the index as "not
built yet" with what is missing, and appears once they land.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image

from . import charts, ground_truth, methods, metrics
from .filtering import render_timed
from .paths import SCENES_DIR
from .report import Page, PageSpec, fit, gt_samples, shared_run, srgb_png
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


# --------------------------------------------------------------------------- texture spaces and projectors


# Mean |Δ(s, t)| above 2 texels of 256 is a visibly displaced texture. Measured at 32 segments:
# 0.8 (planar) to 1.5 (box) texels; at 8 segments 10–17 (2026-12-13, lavapipe).
TEXEL_FAIL = 2.0


def _scalar_map(m: np.ndarray, path: Path, vmax: float) -> None:
    import matplotlib

    rgb = matplotlib.colormaps["magma"](np.clip(m / vmax, 0, 1))[..., :3]
    Image.fromarray((rgb * 255 + 0.5).astype(np.uint8)).save(path)


def measure_texture_spaces(page: Page) -> None:
    """The sphere's coordinates from each source against their exact formulas
    (texture_spaces.py), timed, and swept over the tessellation."""
    from . import texture_spaces as ts

    folder = page.dir / "sources"
    side = 128 if page.quick else 256
    page.heading("one sphere, five sources of coordinates, against their exact formulas")
    page.scene_json(Path("sphere_spherical.json"), json.dumps(ts.sphere_scene("spherical", 32, side), indent=1),
                    title="the measured scene, spherical projector (py_harness/texture_spaces.py)")
    rows, items, shots, maps = [], [], [], []
    for src in ts.SOURCES:
        sc = ts.sphere_scene(src, 32, side)
        t = timed(page, sc, base_dir=SCENES_DIR, workdir=folder, name=src)
        lin = _lin(t)
        uv, hit = ts.exact(sc)
        err, m = ts.error_texels(lin, uv[src], hit & (lin[..., 2] < 0.5))  # blue: the background
        _scalar_map(m, folder / f"{src}.error.png", 4.0)
        items += [(t.png, f"{src}: (s, t) as (red, green), {t.time_ms:.3f} ms"),
                  (folder / f"{src}.error.png", f"{src}: |Δ(s, t)| vs exact, 0 (black) to 4 texels (yellow); "
                                                f"mean {err:.2f}")]
        shots.append((src, _rgb(t.png)))
        maps.append(m)
        rows.append({"label": src, "family": "hardware" if src in ("natural", "planar") else "shader",
                     "error": err, "time_ms": t.time_ms})
        page.add_headline(src, err, "mean |Δ(s, t)| vs the exact formula (texels of 256²), 32 segments", t.time_ms,
                          "ms/frame", baseline="natural")
    page.gallery(items)
    page.magnifier(shots, folder / "magnified.png", err_maps=maps)
    front = charts.error_vs_time(rows, folder / "chart.png", err_key="error", title="coordinate sources: error "
                                 "against time", time_label="median time per frame (ms, log scale)")
    page.figure(folder / "chart.png", "mean |Δ(s, t)| in texels (hardware colour: per vertex; shader: per fragment) "
                                      f"against time; Pareto front: {', '.join(front)}")
    page.note("The floor of about 0.3–0.5 texels is the gradient's 8-bit texels. Natural UVs follow the spherical "
              "formula at the vertices, so the two differ only in where the formula is evaluated; the rest of the "
              "error is the tessellation: a pixel of the flat triangle is not the point of the sphere behind it.")
    segs = [8, 16, 64] if page.quick else [6, 8, 12, 16, 32, 64, 128]
    small = 96 if page.quick else 192
    curves = {src: [] for src in ts.SOURCES}
    for n in segs:
        for src in ts.SOURCES:
            sc = ts.sphere_scene(src, n, small)
            lin = _lin(render_timed(page.renderer, sc, base_dir=SCENES_DIR, workdir=folder / "sweep",
                                    name=f"{src}_{n}", keep_png=False))
            uv, hit = ts.exact(sc)
            curves[src].append(ts.error_texels(lin, uv[src], hit & (lin[..., 2] < 0.5))[0])
    _sweep_chart(page, folder / "sweep.png", segs, curves, {k: [v > TEXEL_FAIL for v in vs] for k, vs in curves.items()},
                 threshold=TEXEL_FAIL, title="sphere tessellation (segments around; rings = segments / 2)",
                 xlabel="segments (log scale)", ylabel="mean |Δ(s, t)| (texels of 256²)", xlog=True, ylog=True,
                 caption=f"Coarse spheres displace every source's coordinates (mean above {TEXEL_FAIL:g} texels).")
    _write_csv(folder / "sweep.csv", [{"segments": n, **{k: v[i] for k, v in curves.items()}} for i, n in enumerate(segs)],
               ["segments", *curves])
    page.data([folder / "sweep.csv"])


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
    from . import bakes

    return bakes.bake(page.renderer.binary, scene, base_dir, folder)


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
        _, ref = _bake(page, variant(base, {**other, **sz, f"{ptr}/samples": ref_n, f"{ptr}/seed": 7}), f.parent,
                       page.dir / "bake" / f"{f.stem}_{kind}_ref")
        ref = ref[kind].astype(np.float64)
        covered = ref[..., 3] > 0 if ref.shape[-1] == 4 else np.ones(ref.shape[:2], bool)
        scale = float(np.mean(ref[covered][..., :3])) or 1.0
        rows, shots, items = [], [], []
        for n in counts:
            folder = page.dir / "bake" / f"{f.stem}_{kind}_{n}"
            sc = variant(base, {**other, **sz, f"{ptr}/samples": n})
            info, img = _bake(page, sc, f.parent, folder)
            # the faster of two bakes (the same bytes: one seed), as the machine is shared
            secs = min(float(info["stats"]["seconds"]), float(_bake(page, sc, f.parent, folder)[0]["stats"]["seconds"]))
            a = img[kind].astype(np.float64)
            err = np.sqrt(np.mean((a[covered][..., :3] - ref[covered][..., :3]) ** 2)) / scale
            label = f"{n} {unit}/texel"
            rows.append({"label": label, "family": "shader", "rel_rmse": err, "time_ms": secs * 1000, "kind": kind,
                         "samples": n, "seconds": secs})
            items.append((folder / f"{kind}.png", f"{name}, {label}: relative RMSE {err:.4f}, {secs:.2f} s"))
            shots.append((f"{n} {unit}", _rgb(folder / f"{kind}.png")))
            page.add_headline(f"{name}, {label}", err, f"relative RMSE vs a {ref_n}-{unit} bake (covered texels)",
                              secs, "s to bake", group=f"bake noise, {f.stem}")
        ref_png = page.dir / "bake" / f"{f.stem}_{kind}_ref" / f"{kind}.png"
        items.append((ref_png, f"reference: {ref_n} {unit}/texel"))
        shots.append((f"{ref_n} {unit} (reference)", _rgb(ref_png)))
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
        _write_csv(page.dir / "bake" / f"{f.stem}_{kind}.csv", rows, ["label", "kind", "samples", "rel_rmse", "seconds"])
        page.data([page.dir / "bake" / f"{f.stem}_{kind}.csv"])
    if page.quick:
        page.note("--quick bakes 64² atlases, which take a fraction of a second: their times are mostly the bake's "
                  "fixed cost, not the samples.")


def _analytic_sweep(page: Page, *, key: str, values, scene_of, measure, threshold: float, xlabel: str,
                    ylabel: str, title: str, group: str, metric: str, label_of, cost_of, cost_unit: str,
                    image_kind: str) -> list[dict]:
    """A bake of ``scene_of(v)`` per value, its error against the exact answer (``measure(info,
    maps) -> error``), the sweep with the values past ``threshold`` marked as
    the failure region, the error-against-cost chart with its Pareto front and a headline row
    per value; the rows."""
    folder = page.dir / "analytic" / key
    rows, items = [], []
    for v in values:
        info, maps = _bake(page, scene_of(v), SCENES_DIR, folder / str(v))
        err = float(measure(info, maps))
        # the faster of two bakes (the same bytes: one seed), as the machine is shared
        secs = min(float(info["stats"]["seconds"]),
                   float(_bake(page, scene_of(v), SCENES_DIR, folder / str(v))[0]["stats"]["seconds"]))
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
    _write_csv(folder / f"{key}.csv", rows, ["label", "value", "error", "seconds", "cost", "fails"])
    page.data([folder / f"{key}.csv"])
    return rows


# Failure thresholds of the analytic checks: the errors a reader would see as wrong light.
# Light map: relative RMSE of the bilinearly read atlas against the exact irradiance; measured
# 0.136 / 0.071 / 0.050 / 0.029 at 24² / 48² / 96² / 192² (4×4 floor, 2026-12-13).
LIGHT_MAP_RMSE = 0.05
# Ambient occlusion: mean |AO − exact| next to the wall; measured 0.105 / 0.052 / 0.026 at
# 4 / 16 / 64 rays a texel (64² atlas): Monte Carlo noise, ∝ 1/√N.
AO_ERROR = 0.03


def light_map_analytic(page: Page) -> None:
    """The floor under a point light (with a box's shadow), baked at rising atlas sizes and read
    bilinearly, as a renderer draws a light map, against the exact irradiance on a fine grid."""
    from . import bakes

    page.heading("measured against the exact light: a floor under a point light")
    page.para("The bake without bounces has no Monte Carlo noise: at each texel centre it is the exact direct "
              "light (measured |error| below 2e-7 where no shadow edge crosses the texel). What a light map gets "
              "wrong is between the texels: read bilinearly, a coarse atlas blurs the shadow's edge and the bright "
              "spot under the light. The sweep reads the atlas at 200×200 points of the floor and compares them "
              "with the irradiance I·cosθ/(c + l·d + q·d²), zero where the segment to the light meets the box.")
    page.scene_json(Path("plane_under_point_light.json"), json.dumps(bakes.plane_under_point_light(), indent=1),
                    title="the analytic scene (py_harness/bakes.py)")
    sizes = [16, 48, 128] if page.quick else [16, 32, 64, 128, 256]
    q = bakes.floor_points(100 if page.quick else 200)
    want = bakes.direct_light(q)

    def measure(info, maps):
        floor = next(c for c in info["charts"] if c["object"] == 0)
        got = bakes.atlas_lookup(maps["light_map"], info, floor, q)[..., 0]
        return np.sqrt(np.mean((got - want) ** 2)) / want.mean()

    _analytic_sweep(page, key="light_map_size", values=sizes, scene_of=bakes.plane_under_point_light,
                    measure=measure, threshold=LIGHT_MAP_RMSE, xlabel="atlas side (texels, log scale)",
                    ylabel="relative RMSE vs the exact irradiance", title="light map resolution",
                    group="exact direct light, by atlas size", metric="relative RMSE vs the exact irradiance "
                    "(atlas read bilinearly)", label_of=lambda s: f"atlas {s}²", cost_of=lambda s, secs: s * s,
                    cost_unit="texels", image_kind="light_map")


def ao_analytic(page: Page) -> None:
    """A floor next to a wall, its ambient occlusion baked with rising rays per texel, against
    one minus the wall's form factor at the texel centres."""
    from . import bakes

    page.heading("measured against the exact occlusion: a floor next to a wall")
    page.para("Next to a wall the exact ambient occlusion of a floor point is one minus the wall's form factor, "
              "the cosine-weighted share of the hemisphere the wall covers (Lambert's formula for a polygon). The "
              "bake estimates it with N cosine-weighted rays per texel; its error is noise that falls like 1/√N, and "
              "the sweep marks the ray counts whose mean error is still visible.")
    page.scene_json(Path("floor_and_wall.json"), json.dumps(bakes.floor_and_wall(), indent=1),
                    title="the analytic scene (py_harness/bakes.py)")
    counts = [4, 16, 64] if page.quick else [4, 16, 64, 256, 1024]
    size = 64 if page.quick else 128

    def measure(info, maps):
        floor = next(c for c in info["charts"] if c["object"] == 0)
        ys, xs = bakes.chart_texels(info, floor)
        p = bakes.texel_world(info, floor, xs, ys)
        near = (p[..., 0] < 0.95) & (np.abs(p[..., 2]) < 1.0)  # the floor in front of the wall, off its ends
        return np.abs(maps["ambient_occlusion"][ys, xs, 0] - (1 - bakes.wall_share(p)))[near].mean()

    _analytic_sweep(page, key="ao_rays", values=counts, scene_of=lambda n: bakes.floor_and_wall(size, n),
                    measure=measure, threshold=AO_ERROR, xlabel="rays per texel (log scale)",
                    ylabel="mean |AO − exact| on the floor", title="ambient occlusion rays per texel",
                    group="exact occlusion next to a wall, by rays", metric="mean |AO − exact| (1 − form factor)",
                    label_of=lambda n: f"{n} rays/texel", cost_of=lambda n, secs: secs, cost_unit="s to bake",
                    image_kind="ambient_occlusion")


def drawn_light_maps(page: Page, rows: Sequence[Mapping], out: Path) -> None:
    """The lecture's comparison drawn (``chart multipass``'s ``light_map_chart``, from the
    shared run in ``out``): a tiled texture × a low-resolution light map against one
    premultiplied texture, FLIP against the reference render and GPU texture bytes, with the
    chart's resolution sweep; headline rows. A checkout whose chart has no such rows gets a note."""
    drawn = [r for r in rows if r.get("family") == "light map vs premultiplied"]
    page.heading("drawn with the light map: tiled texture × light map against one premultiplied texture")
    if not drawn:
        page.note("Not measured in this checkout: `chart multipass` wrote no rows comparing a tiled texture × "
                  "light map with a premultiplied texture.")
        return
    page.figure(out / "light_maps.png", "chart multipass, light maps: FLIP against the reference (the tiled texture × "
                                        "a large light map, supersampled) and texture bytes, by atlas size")
    page.figure(out / "light_maps_images.png", "the images side by side; below each, the same crop magnified by "
                                               "nearest neighbour", pixelated=True)
    page.table(["method", "atlas", "padding", "FLIP vs reference", "FLIP at the floor/wall seam", "texture bytes",
                "GPU ms", "bake s"],
               [[r["method"], f"{r['value']}²", r.get("padding"), r.get("flip_vs_reference"), r.get("flip_seam"),
                 r.get("texture_bytes"), r.get("gpu_ms"), r.get("bake_s")] for r in drawn],
               caption="chart multipass (light_maps.csv)")
    pts = [{"label": f"{r['method']}, {r['value']}²", "family": "shader" if "premultiplied" in r["method"] else "hardware",
            "flip": float(r["flip_vs_reference"]), "time_ms": float(r["texture_bytes"])} for r in drawn]
    chart = page.dir / "drawn_light_maps.png"
    front = charts.error_vs_time(pts, chart, title="light map drawn: error against texture memory",
                                 time_label="GPU texture bytes (log scale)")
    page.figure(chart, f"FLIP against the reference, against the textures' GPU bytes; Pareto front: {', '.join(front)}")
    base = next((p["label"] for p in pts if p["label"].startswith("premultiplied")), pts[0]["label"])
    for p in pts:
        page.add_headline(p["label"], p["flip"], "FLIP vs tiled × a large light map, supersampled 4×4",
                          p["time_ms"], "texture bytes on the GPU", group="drawn: tiled × light map vs premultiplied",
                          baseline=base)
    page.data([out / "light_maps.csv", out / "light_maps.json"], "data behind the light-map chart")


# --------------------------------------------------------------------------- multitexturing, multipass, blending


def multipass_chart(page: Page) -> tuple[list[dict], Path]:
    """``chart multipass`` through the report's service, run once for the three pages that show
    it (multitexturing, multipass, blending): (its rows, its folder)."""
    from . import charts_multipass as cm

    summary, out = shared_run(page, "multipass", lambda d: cm.run(d, quick=page.quick, renderer=page.renderer))
    return summary["rows"], out


def _chart_data(page: Page, out: Path) -> None:
    page.figure(out / "multipass.png", "chart multipass, every panel (mirrors, multitexture against multipass, the "
                                       "emulation's failure, environment maps, impostors); each page shows its part")
    page.data([out / "multipass.csv", out / "multipass.json"], "data behind chart multipass")


def _lin(t) -> np.ndarray:
    return np.nan_to_num(t.linear.astype(np.float64), nan=0.0)


def measure_multitexturing(page: Page) -> None:
    """diffuse × light map in one pass (combiner stages) and by its multipass emulation, against
    the product of the two textures rendered alone; the emulation's failure region from
    ``chart multipass``; then the light map bakes and their exact check."""
    import copy

    from . import multipass as mp

    rows, out = multipass_chart(page)
    page.heading("diffuse × light map: one pass with two textures, or two passes and blending")
    w, h = (128, 96) if page.quick else (384, 288)
    multi, passes = mp.light_map_scenes(w, h)
    folder = page.dir / "light_map"
    # the reference: each factor drawn alone (unlit, one texture), multiplied in float64 — C = CT1·CT0 exactly,
    # with the renderer's own sampling of each texture
    factors = []
    for k, tex in enumerate(multi["materials"]["lit_floor"]["textures"]):
        sc = copy.deepcopy(multi)
        sc["materials"] = {"lit_floor": {"shading": "unlit", "base_color_texture": tex}}
        if k:  # a white background: the product keeps the first factor's background where no floor is
            sc["output"]["background"] = [1.0, 1.0, 1.0, 1.0]
        factors.append(_lin(render_timed(page.renderer, sc, base_dir=SCENES_DIR, workdir=folder, name=f"factor{k}")))
    ref = factors[0] * factors[1]
    ref[..., 3] = 1.0
    ref8 = srgb_png(ref, folder / "reference.png")
    items, shots, maps, crow = [(folder / "reference.png", "reference: texture0 × texture1, each drawn alone")], \
        [("reference", ref8)], [], []
    for label, sc in (("multitexture (1 pass)", multi), ("multipass emulation (2 passes)", passes)):
        t = timed(page, sc, base_dir=SCENES_DIR, workdir=folder, name=label.split()[0])
        lin = _lin(t)
        emap, fl = metrics.flip(ref, lin, linear=True)
        levels = int(np.abs(_rgb(t.png).astype(int) - ref8.astype(int)).max())
        fmap = folder / f"{label.split()[0]}.flip.png"
        Image.fromarray(metrics.flip_magma(ref, lin, linear=True)).save(fmap)
        items += [(t.png, f"{label}: FLIP {fl:.4f}, largest difference {levels}/255, {t.time_ms:.3f} ms"),
                  (fmap, f"{label}: FLIP error map")]
        shots.append((label, _rgb(t.png)))
        maps.append(emap)
        passes_n = len([p for p in t.stats.get("passes", []) if p.get("kind") == "render"])
        crow.append({"label": label, "family": "shader" if "multipass" in label else "hardware", "flip": fl,
                     "max_levels": levels, "time_ms": t.time_ms, "passes": passes_n})
        page.add_headline(label, fl, "FLIP vs texture0 × texture1 drawn alone", t.time_ms, "ms/frame")
    page.gallery(items, pixelated=False)
    page.magnifier(shots, folder / "magnified.png", err_maps=maps)
    front = charts.error_vs_time(crow, folder / "chart.png", title="diffuse × light map: error against time",
                                 time_label="median time per frame, all passes (ms, log scale)")
    page.figure(folder / "chart.png", f"FLIP against the reference, against time; Pareto front: {', '.join(front)}")
    _write_csv(folder / "light_map.csv", crow, ["label", "flip", "max_levels", "time_ms", "passes"])
    page.data([folder / "light_map.csv"])
    page.note(f"{w}×{h} pixels. Both agree with the reference within the f16 target's rounding; what differs is "
              "the cost: the emulation draws the floor twice, the single pass samples two textures.")
    size = [r for r in rows if r["family"] == "light map" and r["sweep"] == "size"]
    if size:
        page.table(["size", "method", "GPU ms (all passes)", "largest difference /255 (vs the other)", "FLIP vs the other"],
                   [[r["value"], r["method"], r.get("gpu_ms"), r.get("max_levels"), r.get("flip_vs_other")] for r in size],
                   caption="chart multipass: multitexture against multipass by output size")
    sub = [r for r in rows if r["sweep"] == "second pass subdivisions"]
    if sub:
        page.heading("stability: the emulation needs the same geometry in both passes")
        xs = [r["value"] for r in sub]
        fails = [r["wrong_pixels"] > 0.001 for r in sub]
        sweep = folder / "subdivisions.png"
        charts.error_curves(xs, {"multipass: share of pixels off by > 1/255": [r["wrong_pixels"] for r in sub]}, sweep,
                            title="multipass emulation: second pass tessellated differently from the first",
                            xlabel="second pass's plane subdivisions (first pass: 1; log scale)",
                            ylabel="share of pixels off by > 1/255", threshold=0.001, xlog=True,
                            fail={"multipass: share of pixels off by > 1/255": fails})
        page.figure(sweep, "the depth test less_equal holds only where both passes interpolate the same depth: with "
                           "another tessellation the second pass's depths differ in the last bits and it is rejected "
                           "in places (red: more than 0.1% of the pixels wrong)")
    _chart_data(page, out)
    bake_noise(page, "light_map")
    light_map_analytic(page)
    drawn_light_maps(page, rows, out)


def measure_ambient_occlusion(page: Page) -> None:
    """The ambient occlusion bakes: noise against rays, and the exact check next to a wall."""
    bake_noise(page, "ambient_occlusion")
    ao_analytic(page)
    page.note("The scene at the top draws with its bake (per-object occlusion as a texture on UV set 1, and per "
              "vertex as a stage source); the measurements above are of the atlases the bake made.")


def _sweep_chart(page: Page, path: Path, xs, curves: dict, fails: dict, *, threshold: float, title: str, xlabel: str,
                 ylabel: str, caption: str, xlog: bool = False, ylog: bool = False) -> None:
    charts.error_curves(xs, curves, path, title=title, xlabel=xlabel, ylabel=ylabel, threshold=threshold,
                        xlog=xlog, ylog=ylog, fail=fails)
    bad = sorted({str(x) for f in fails.values() for x, b in zip(xs, f) if b})
    page.figure(path, f"{caption} Red × and shading: the failure region ({', '.join(bad) if bad else 'empty here'}).")


def measure_multipass(page: Page) -> None:
    """``chart multipass``'s mirrors, environment maps and impostors: images, headline rows and
    their sweeps with the failure regions marked."""
    rows, out = multipass_chart(page)
    page.figure(out / "multipass_images.png", "the chart's images side by side; below each, the same crop magnified "
                                              "by nearest neighbour", pixelated=True)
    folder = page.dir / "multipass"
    folder.mkdir(parents=True, exist_ok=True)
    # planar mirrors: two methods, no ground truth — each measured against the other
    mir = [r for r in rows if r["family"] == "mirror"]
    if mir:
        page.heading("planar mirrors: stencil against render to texture")
        page.table(["sweep", "value", "method", "FLIP vs the other", "GPU ms", "target bytes", "total bytes"],
                   [[r["sweep"], r["value"], r["method"], r["flip_vs_other"], r["gpu_ms"], r["target_bytes"],
                     r["total_bytes"]] for r in mir])
        big = [r for r in mir if r["sweep"] == "size" and r["value"] == [x for x in mir if x["sweep"] == "size"][-1]["value"]]
        pts = []
        for r in big:
            page.add_headline(r["method"], r["flip_vs_other"], f"FLIP vs the other method ({r['value']}; no ground "
                              "truth)", r["gpu_ms"], "GPU ms/frame", group="planar mirror", baseline="stencil")
            pts.append({"label": r["method"], "family": "hardware", "flip": r["flip_vs_other"], "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "mirror.png", title="planar mirror: agreement against time",
                                     time_label="GPU time per frame, all passes (ms, log scale)")
        page.figure(folder / "mirror.png", f"FLIP between the two methods against GPU time; Pareto front: {', '.join(front)}")
        el = [r for r in mir if r["sweep"] == "elevation" and r["method"] == "stencil"]
        if el:
            xs = [r["value"] for r in el]
            c = {"FLIP, stencil vs render to texture": [r["flip_vs_other"] for r in el]}
            _sweep_chart(page, folder / "mirror_elevation.png", xs, c, {k: [v > 0.05 for v in vs] for k, vs in c.items()},
                         threshold=0.05, title="mirrors against camera elevation (grazing at the left)",
                         xlabel="camera height over the mirror", ylabel="mean FLIP between the two",
                         caption="The two methods agree down to grazing views (FLIP above 0.05 would be a visible "
                                 "difference).")
    env = [r for r in rows if r["family"] == "environment"]
    if env:
        page.heading("environment maps: rendered every frame against six images")
        page.table(["cube size", "source", "share of wrong pixels vs analytic", "largest error", "GPU ms", "total bytes"],
                   [[r["value"], r["method"], r["wrong_pixels"], r["max_error"], r["gpu_ms"], r["total_bytes"]]
                    for r in env])
        n = max(r["value"] for r in env)
        pts = []
        for r in env:
            if r["value"] == n:
                lab = "static (six images)" if r["method"] == "static" else "dynamic (six passes a frame)"
                page.add_headline(lab, r["wrong_pixels"], f"share of pixels off the analytic cube lookup by > 0.1 "
                                  f"({n}² faces)", r["gpu_ms"], "GPU ms/frame", group="environment map",
                                  baseline="static (six images)")
                pts.append({"label": lab, "family": "hardware" if r["method"] == "static" else "shader",
                            "flip": r["wrong_pixels"], "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "environment.png", err_key="flip",
                                     title="environment map: error against time",
                                     time_label="GPU time per frame, all passes (ms, log scale)")
        page.figure(folder / "environment.png", f"share of wrong pixels (y) against time; Pareto front: {', '.join(front)}")
        xs = sorted({r["value"] for r in env})
        c = {m: [next(r["wrong_pixels"] for r in env if r["method"] == m and r["value"] == x) for x in xs]
             for m in ("dynamic", "static")}
        _sweep_chart(page, folder / "environment_sizes.png", xs, c, {k: [v > 0.01 for v in vs] for k, vs in c.items()},
                     threshold=0.01, title="environment map: cube face size", xlabel="cube face size (texels, log scale)",
                     ylabel="share of pixels off the analytic lookup", xlog=True,
                     caption="Too small a cube moves the walls' edges in the reflection (more than 1% of the "
                             "sphere's pixels wrong).")
    imp = [r for r in rows if r["family"] == "impostor"]
    if imp:
        page.heading("dynamic impostors: a captured image as the view moves away")
        page.add_headline("real object", 0.0, "FLIP vs the real object (itself)", imp[0]["real_gpu_ms"], "GPU ms/frame",
                          group="dynamic impostor", baseline="real object")
        pts = [{"label": "real object", "family": "reference", "flip": 0.0, "time_ms": imp[0]["real_gpu_ms"]}]
        for r in imp:
            page.add_headline(f"impostor at {r['value']}°", r["flip_vs_other"], "FLIP vs the real object",
                              r["gpu_ms"], "GPU ms/frame", group="dynamic impostor")
            pts.append({"label": f"impostor {r['value']}°", "family": "shader", "flip": r["flip_vs_other"],
                        "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "impostor.png", title="impostor: error against time",
                                     time_label="GPU time per frame, all passes (ms, log scale)")
        page.figure(folder / "impostor.png", f"FLIP against the real object, against time; Pareto front: {', '.join(front)}. "
                                             "The impostor's frame includes its capture (the chart re-captures each frame).")
        xs = [r["value"] for r in imp]
        c = {"impostor vs the real object": [r["flip_vs_other"] for r in imp]}
        _sweep_chart(page, folder / "impostor_angle.png", xs, c, {k: [v > 0.05 for v in vs] for k, vs in c.items()},
                     threshold=0.05, title="impostor: camera angle from the capture direction",
                     xlabel="degrees from the capture direction", ylabel="mean FLIP vs the real object",
                     caption="A flat image holds while the view stays near the capture direction (FLIP above 0.05).")
    _chart_data(page, out)


def measure_blending(page: Page) -> None:
    """Every blend operation against NumPy (``chart multipass``'s equations), each timed on a
    scene of its own equations, and the transparency scene in every input order."""
    import itertools

    from . import multipass as mp

    rows, out = multipass_chart(page)
    folder = page.dir / "blend"
    ops = [r for r in rows if r["family"] == "blend"]
    page.heading("C = Cs·S ⊕ Cd·D: every operation and factor against NumPy")
    page.table(["operation", "equations", "largest |error| vs NumPy"], [[r["method"], r["value"], r["max_error"]]
                                                                       for r in ops],
               caption="chart multipass: one cell per equation, the f16 target's rounding is the floor (2⁻¹⁰ near 1)")
    vocab = page.ctx.vocab
    cases = mp.blend_cases(vocab["blend_operation"], vocab["blend_factor"])
    cell = 16 if page.quick else 48
    pts = []
    opaque_cases = [({"operation": "add", "src_factor": "one", "dst_factor": "zero"},
                     {"operation": "add", "src_factor": "one", "dst_factor": "zero"})]
    for label, sel in [("opaque (no blending)", opaque_cases)] + [
            (op, [c for c in cases if c[0]["operation"] == op]) for op in vocab["blend_operation"]]:
        n_eq = len(sel)
        sel = (sel * 25)[:25]  # the same 25 cells for every operation, so their times compare
        sc, centres = mp.blend_scene(sel, cell)
        if label.startswith("opaque"):
            for m in sc["materials"].values():
                m.pop("blend", None)
        t = timed(page, sc, base_dir=SCENES_DIR, workdir=folder, name=label.split()[0])
        lin = _lin(t)
        err = max(float(np.max(np.abs(lin[y, x] - (mp.f16(mp.SRC) if label.startswith("opaque")
                                                      else mp.expected_blend(c, a)))))
                  for (c, a), (y, x) in zip(sel, centres))
        page.add_headline(label, err, "largest |error| vs NumPy's C = Cs·S ⊕ Cd·D", t.time_ms, "ms/frame",
                          baseline="opaque (no blending)")
        pts.append({"label": label, "family": "reference" if label.startswith("opaque") else "hardware", "flip": err,
                    "time_ms": t.time_ms, "equations": n_eq})
    page.gallery([(folder / f"{p['label'].split()[0]}.png", f"{p['label']}: {p['equations']} equations, largest error "
                   f"{p['flip']:.2g}, {p['time_ms']:.3f} ms") for p in pts])
    front = charts.error_vs_time(pts, folder / "chart.png", title="blending: error against time",
                                 time_label="median time per frame (ms, log scale)")
    page.figure(folder / "chart.png", f"largest error against NumPy (y) against time per frame, each scene {cell}-pixel "
                                      f"cells of one operation's equations; Pareto front: {', '.join(front)}")
    _write_csv(folder / "blend.csv", pts, ["label", "equations", "flip", "time_ms"])
    page.data([folder / "blend.csv"])
    page.heading("transparency: sorted back to front whatever the order in the scene")
    want = mp.expected_transparency()
    trows = []
    for order in itertools.permutations([0.3, 0.6, 0.9]):
        lin = _lin(render_timed(page.renderer, mp.transparency_scene(list(order)), base_dir=SCENES_DIR, workdir=folder,
                                name="transparency", keep_png=False))
        trows.append([", ".join(map(str, order)), float(np.max(np.abs(lin[8, 8, :3] - want)))])
    page.table(["objects' z in the scene's order", "largest |error| vs ½·Cs + ½·Cd far to near"], trows)
    page.note("No stability sweep: a blend equation has no parameter to drive into failure; its error is the f16 "
              "target's rounding at every input. The multitexturing page shows where multipass blending fails "
              "(geometry that differs between passes).")
    _chart_data(page, out)


# --------------------------------------------------------------------------- texgen and animation


def measure_texgen(page: Page) -> None:
    """The animated scenes as GIFs (frames at time k/fps through the service), and
    perspective-correct against affine interpolation against the ground truth, swept to grazing
    views."""
    folder = page.dir / "texgen"
    fps, n = 6.0, (6 if page.quick else 12)
    for stem in ("conveyor_belt", "flowing_water"):
        path = SCENES_DIR / "texgen" / f"{stem}.json"
        if not path.is_file():
            continue
        base = fit(load_scene(path), page.ctx.max_side)
        frames = [render_timed(page.renderer, variant(base, {"/time": k / fps}), base_dir=path.parent,
                               workdir=folder / stem, name=f"{k:03d}").png for k in range(n)]
        page.heading(f"texgen/{stem}: {n} frames at {fps:g} fps")
        page.scene_json(path)
        page.gif(frames, folder / f"{stem}.gif", f"{stem}: the texture matrix keyed over time, frames at t = k/{fps:g} s "
                                                 f"(`footprint render --frames {n} --fps {fps:g}` writes the same frames)",
                 ms=int(1000 / fps))
    path = SCENES_DIR / "texgen" / "affine_vs_perspective.json"
    if not path.is_file():
        return
    page.heading("perspective-correct against affine interpolation")
    base = load_scene(path)
    modes = {"perspective-correct": "perspective", "affine (screen space)": "affine"}
    side = 128 if page.quick else 320

    def both(sc, mode):
        return variant(sc, {f"/materials/{m}/base_color_texture/interpolation": mode for m in sc["materials"]})

    rows, items, shots, maps = [], [], [], []
    sc0 = fit(base, side)
    gt = ground_truth.cached_render(sc0, base_dir=path.parent, cache_dir=page.ctx.out / ".cache", k=gt_samples(page.ctx))
    gt8 = srgb_png(gt, folder / "ground_truth.png")
    items.append((folder / "ground_truth.png", "ground truth (NumPy: rays cast per sample, so perspective-correct)"))
    shots.append(("ground truth", gt8))
    for label, mode in modes.items():
        t = timed(page, both(sc0, mode), base_dir=path.parent, workdir=folder, name=mode)
        lin = _lin(t)
        emap, fl = metrics.flip(gt, lin, linear=True)
        fmap = folder / f"{mode}.flip.png"
        Image.fromarray(metrics.flip_magma(gt, lin, linear=True)).save(fmap)
        items += [(t.png, f"{label}: FLIP {fl:.4f}, {t.time_ms:.3f} ms"), (fmap, f"{label}: FLIP error map")]
        shots.append((label, _rgb(t.png)))
        maps.append(emap)
        rows.append({"label": label, "family": "hardware" if mode == "perspective" else "shader", "flip": fl,
                     "time_ms": t.time_ms})
        page.add_headline(label, fl, "FLIP vs NumPy ground truth (both quads in the mode)", t.time_ms, "ms/frame",
                          baseline="perspective-correct")
    page.gallery(items, pixelated=False)
    page.magnifier(shots, folder / "magnified.png", err_maps=maps)
    front = charts.error_vs_time(rows, folder / "chart.png", title="interpolation: error against time",
                                 time_label="median time per frame (ms, log scale)")
    page.figure(folder / "chart.png", f"FLIP against the ground truth, against time; Pareto front: {', '.join(front)}")
    # the sweep: the camera lowered towards the quads, affine's error grows with the depth range
    heights = [2.0, 1.0, 0.5, 0.25] if page.quick else [4.0, 2.0, 1.0, 0.5, 0.25, 0.12]
    curves = {label: [] for label in modes}
    small = fit(base, 96 if page.quick else 192)
    for hgt in heights:
        sc = variant(small, {"/camera/eye/1": hgt})
        g = ground_truth.cached_render(sc, base_dir=path.parent, cache_dir=page.ctx.out / ".cache", k=8)
        for label, mode in modes.items():
            t = render_timed(page.renderer, both(sc, mode), base_dir=path.parent, workdir=folder / "sweep",
                             name=f"{mode}_{hgt}", keep_png=False)
            curves[label].append(metrics.flip(g, _lin(t), linear=True)[1])
    _sweep_chart(page, folder / "sweep.png", heights, curves, {k: [v > 0.1 for v in vs] for k, vs in curves.items()},
                 threshold=0.1, title="camera height over the quads (grazing at the left)",
                 xlabel="camera height (log scale)", ylabel="FLIP vs NumPy ground truth", xlog=True,
                 caption="Affine interpolation is exact only where depth is constant across a triangle; lowering the "
                         "camera stretches the depth range, and its error rises above FLIP 0.1.")
    _write_csv(folder / "sweep.csv", [{"height": h_, **{k: v[i] for k, v in curves.items()}} for i, h_ in enumerate(heights)],
               ["height", *curves])
    page.data([folder / "sweep.csv"])


# --------------------------------------------------------------------------- projective texturing and shadows


SHADOW_FAIL = 0.01  # acne or leak on more than 1% of the ground: visible


def shadow_failures(page: Page, projection) -> None:
    """The chart's scene at a setting from each failure region and one that works, beside the
    exact shadow, with the same crop magnified where they are most wrong."""
    page.heading("the failures, magnified: acne, peter-panning, a coarse map")
    folder = page.dir / "shadow_images"
    # (labels without "²": the magnifier's bitmap font has no such glyph)
    cases = [("bias 5e-4 + slope 1, 1024x1024 (works)", dict(constant=5e-4, slope=1.0, res=1024)),
             ("no bias: acne", dict(constant=0.0, slope=0.0, res=1024)),
             ("constant bias 0.1: peter-panning", dict(constant=0.1, slope=0.0, res=1024)),
             ("64x64 map: blocky edge", dict(constant=5e-4, slope=1.0, res=64))]
    ground, shadowed, _ = projection.analytic_shadow()
    exact = None
    items, shots, maps = [], [], []
    for k, (label, kw) in enumerate(cases):
        sc = projection.shadow_scene(**kw)
        t = render_timed(page.renderer, sc, base_dir=SCENES_DIR, workdir=folder, name=f"case{k}")
        lit = _lin(render_timed(page.renderer, projection.unshadowed(sc), base_dir=SCENES_DIR, workdir=folder,
                                name="lit", keep_png=False))
        if exact is None:  # the exact image: the unshadowed light where the slab test sees the light
            ex = lit.copy()
            ex[..., :3] *= np.where(ground & shadowed, 0.0, 1.0)[..., None]
            exact = srgb_png(ex, folder / "exact.png")
            items.append((folder / "exact.png", "exact hard shadow (slab test per pixel)"))
            shots.append(("exact", exact))
        m = projection.measure(_lin(t), lit[..., 0])
        items.append((t.png, f"{label}: acne {m['acne']:.4f}, leak {m['leak']:.4f}, mean |error| {m['error']:.4f}"))
        shots.append((label, _rgb(t.png)))
        maps.append(np.where(ground, np.abs(np.nan_to_num(m["vis"]) - (~shadowed)), 0.0))
    page.gallery(items)
    # the crop where the edge cases are wrong (acne is wrong everywhere, so it does not choose)
    page.magnifier(shots, folder / "magnified.png", err_maps=[maps[0]] + maps[2:])


def measure_projection(page: Page) -> None:
    """``chart projection`` through the service: shadow maps against the exact shadow (resolution
    × filter, and the sweeps with their failure regions marked), and the reverse-projection
    remedies, timed."""
    from . import projection

    out = page.dir / "chart"
    summary = projection.run(out, quick=page.quick, renderer=page.renderer)
    rows = summary["rows"]
    page.heading("shadow maps against the exact hard shadow")
    page.figure(out / "projection.png", "chart projection: error against time by resolution × filter, and the sweeps")
    rf = [r for r in rows if r["family"] == "resolution×filter"]
    pts = [{"label": f"{r['filter']} {r['resolution']}²", "family": "hardware" if r["filter"] != "pcf 5×5" else "shader",
            "flip": r["error"], "time_ms": (r["main_gpu_ms"] or 0) + (r["shadow_gpu_ms"] or 0)} for r in rf]
    front = charts.error_vs_time(pts, page.dir / "shadow_cost.png", title="shadow maps: error against time",
                                 time_label="GPU ms, shadow depth pass + main pass (log scale)")
    page.figure(page.dir / "shadow_cost.png", "mean |visibility − exact| over the ground against GPU time; Pareto "
                                              f"front: {', '.join(front)}")
    res = 1024 if any(r["resolution"] == 1024 for r in rf) else max(r["resolution"] for r in rf)
    metric = "mean |visibility − exact shadow| over the ground"
    for p, r in zip(pts, rf):
        if r["resolution"] == res:
            page.add_headline(r["filter"], r["error"], metric, p["time_ms"], "GPU ms (depth + main pass)",
                              group=f"shadow map filter, {res}²", baseline="nearest")
    pl = [r for r in rows if r["family"] == "point light" and r["resolution"] == res]
    for r in pl:  # a point light's cube: six depth passes
        page.add_headline(r["filter"], r["error"], metric + " (four boxes around a point light)",
                          (r["main_gpu_ms"] or 0) + (r["shadow_gpu_ms"] or 0), "GPU ms (six depth passes + main pass)",
                          group=f"point light cube shadow map, {res}²", baseline="nearest")
    for p, r in zip(pts, rf):
        if r["filter"] == "nearest":
            page.add_headline(f"{r['resolution']}²", r["error"], metric, p["time_ms"], "GPU ms (depth + main pass)",
                              group="shadow map resolution, nearest", baseline=f"{res}²")
    sweeps = [("bias", "constant_bias", "constant depth bias", True), ("slope bias", "slope_bias", "slope-scaled bias", True),
              ("grazing", "elevation_deg", "light elevation (degrees)", False),
              ("near/far", "far_over_near", "spot light far / near", True)]
    for fam, key, xlabel, xlog in sweeps:
        sel = [r for r in rows if r["family"] == fam]
        if not sel:
            continue
        xs = [r[key] for r in sel]
        c = {"acne (lit → shadowed)": [r["acne"] for r in sel], "leak (shadowed → lit)": [r["leak"] for r in sel],
             "mean |error|": [r["error"] for r in sel]}
        fails = {k: [v > SHADOW_FAIL for v in c[k]] for k in ("acne (lit → shadowed)", "leak (shadowed → lit)")}
        _sweep_chart(page, page.dir / f"sweep_{key}.png", xs, c, fails, threshold=SHADOW_FAIL, title=f"shadow map: {fam}",
                     xlabel=xlabel + (" (log scale)" if xlog else ""), ylabel="share of ground pixels", xlog=xlog,
                     caption=f"{fam}: acne or leaking on more than {SHADOW_FAIL:.0%} of the ground is a failure.")
    page.data([out / "projection.csv", out / "projection.json"])
    shadow_failures(page, projection)
    page.heading("reverse projection: the light a projector throws behind itself, and its remedies")
    page.figure(out / "reverse_projection.png", "every remedy side by side, with the light left on the wall behind")
    path = SCENES_DIR / "projection" / "reverse_projection.json"
    base = fit(load_scene(path), page.ctx.max_side)
    for remedy, light in summary["reverse_projection"].items():
        t = timed(page, variant(base, {"/projectors/0/reverse": remedy}), base_dir=path.parent,
                  workdir=page.dir / "reverse", name=remedy)
        page.add_headline(remedy, light, "light on the wall behind the projector (exact: 0)", t.time_ms, "ms/frame",
                          group="reverse projection remedy", baseline="none")
    page.note("No ground-truth renders of the projected slides: the NumPy model covers unlit scenes only. The "
              "shadow errors are against the exact shadow of a point-sized light (slab test per pixel).")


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
        have no error map; the measurement below renders an unlit sphere whose colours are its coordinates and
        compares each source with its exact formula.""",
        scenes=("texture_spaces",), measure=measure_texture_spaces, baseline="natural"),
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
        scenes=("wrap_modes",), measure=measure_wrap, baseline="repeat"),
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
        scenes=("filtering/methods_side_by_side.json",), requires=("filtering",), chart="filtering", measure=measure_filtering,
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
        "multitexturing", "Multitexturing and light maps", "slides 33–40, 43–45 (multitexturing, light mapping, its issues)",
        """Multitexturing combines several textures in one pass, each with its own coordinates, sampler and
        transform, through combiner stages: a tiling surface texture times a low-resolution light map
        (C = CT1 · CT0), or a gloss map that lets the specular highlight through only where it is bright. Before
        hardware had several texture units the same product took two passes: the first lays the surface and its
        depth, the second draws the light map over it with the depth test less-or-equal and the blend
        C = Cd · Cs; the same image at the cost of drawing the scene twice, and only while both passes produce the
        very same depths.

        A light map stores precomputed diffuse lighting (it does not depend on the view), so it can carry expensive
        global effects (soft shadows, colour bleeding) at no cost at run time. footprint bakes it itself (footprint
        bake): direct light with shadows plus Monte Carlo bounces, so its error is noise that falls like 1/√N with
        N paths per texel, and, read between texels, blur where the atlas is too coarse. Both are measured below,
        the second against the exact light of a point light.""",
        scenes=("multitexturing",), chart="multipass",
        measure=measure_multitexturing, baseline="multitexture (1 pass)"),
    PageSpec(
        "ambient-occlusion", "Ambient occlusion", "slides 41–42, 45 (ambient occlusion)",
        """Ambient occlusion is the light of a uniform, diffuse sky: the cosine-weighted share of the hemisphere
        from which a point sees the environment. Creases and contacts get less of it, which gives a scene its
        sense of contact without any light source. Baked per object (only the object occludes itself) it stays
        valid wherever the object moves; baked with the whole scene it holds contact shadows too.

        The bake casts N cosine-weighted rays per texel; the error is noise that falls like 1/√N. The atlases
        below are baked at rising N against a bake with 8× more rays, and next to a wall against the exact answer,
        one minus the wall's form factor.""",
        scenes=("ambient_occlusion",), requires=("multitexturing",), measure=measure_ambient_occlusion),
    PageSpec(
        "texture-coordinates", "Texture coordinate generation and animation",
        "slides 46–51, 60–61 (texgen, texture animation, perspective-correct interpolation)",
        """Texture coordinates can be computed instead of stored: object-linear or eye-linear generation takes a
        plane per coordinate (s = p·x), sphere and reflection maps take the view's reflection, and a texture matrix
        applied every frame animates them (flowing water, a conveyor belt: the GIFs below, one frame per 1/6 s).

        Coordinates are interpolated across a triangle perspective-correctly: (s/w, t/w, 1/w) are linear in screen
        space, (s, t) are not. Interpolating (s, t) themselves (affine, as early hardware did) bends the texture
        along the triangle's diagonal wherever depth varies across it; the sweep lowers the camera until it
        does.""",
        scenes=("texgen/texgen_gallery.json", "texgen/multitexture_texgen.json",
                "texgen/affine_vs_perspective.json", "texgen/texcoords_view.json"),
        measure=measure_texgen, baseline="perspective-correct"),
    PageSpec(
        "projective-texturing", "Projective texturing and shadows", "slides 52–59, 62–71 (projective texturing, shadows, Doom 3)",
        """Projective texturing maps each point through a projector's view and projection to homogeneous
        (s, t, r, q), divided by q per fragment, so a slide is projected onto the scene, and behind the projector
        too (where q < 0) unless a remedy rejects it: back-face culling, a clip plane, attenuation or a test of q.

        Comparing r/q with a depth map seen from the light turns the projector into a shadow. The depth map is
        sampled, so a surface shadows itself where its own depth rounds below the map's (acne) unless a bias
        pushes the comparison away, and too much bias lets light leak under the occluder (peter-panning). The
        sweeps drive bias, grazing light and the depth range into those failures; the chart weighs resolution and
        filtering (nearest, the 2×2 hardware comparison, PCF) against their time. A point light needs six such
        depth maps, one per cube face.""",
        scenes=("projection/doom3_projector.json", "projection/reverse_projection.json",
                "projection/shadow_box.json", "projection/point_light_room.json"), chart="projection",
        measure=measure_projection),
    PageSpec(
        "compression", "Texture compression: BC1 (S3TC/DXT1)", "slide 72 (texture compression)",
        """BC1 stores each 4×4 block of texels as two 16-bit colours (5 bits red, 6 green, 5 blue) and a 2-bit index
        per texel choosing one of four colours on the line between them: 8:1 against RGBA8 (6:1 against RGB8). The
        decoder is fixed; the encoder decides the quality by how well it picks the two end points.

        The chart sets footprint's two encoders against etcpak and quicktex (a port of rgbcx) on real photos;
        the error maps show blocks whose texels do not lie near one line in colour space. The rendered scene samples
        the same photo uncompressed and through both encoders, and the GPU decodes the blocks itself.""",
        scenes=("compression",), measure=measure_compression, baseline="etcpak"),
    PageSpec(
        "multipass", "Multipass rendering: mirrors, environment maps, impostors",
        "slides 73–79 (multipass rendering, render to texture, stencil)",
        """A second pass can add what one pass cannot. A planar mirror is the scene reflected in the mirror's
        plane: either drawn directly where the stencil buffer marks the mirror (stencil method), or rendered into a
        texture with a clip plane and looked up projectively on the mirror (render to texture). An environment map
        is the scene seen from a point into the six faces of a cube, rendered every frame or given as six images;
        a shiny object looks its reflection up there. A dynamic impostor is an object rendered into a texture once
        and drawn as a flat billboard, right only while the view stays near the capture direction.

        The mirrors have no ground truth here: the two methods are measured against each other. The environment
        map has one (the analytic cube lookup of a sphere in a coloured box), the impostor is measured against the
        real object.""",
        scenes=("multipass/mirror_*.json", "multipass/environment_*.json", "multipass/impostor.json"),
        chart="multipass", measure=measure_multipass),
    PageSpec(
        "blending", "Framebuffer blending", "slides 80–81 (framebuffer blending, transparency)",
        """Blending combines the fragment's colour (source) with the colour already in the framebuffer
        (destination): C = Cs·S ⊕ Cd·D, with ⊕ one of add, subtract, reverse subtract, min or max and the factors
        S and D chosen from the colours and alphas of both, or a constant. Transparency is C = αs·Cs + (1 − αs)·Cd,
        which is only right when the surfaces arrive back to front: footprint sorts them.

        Every equation is rendered on known colours and compared with a NumPy evaluation; the error is the f16
        target's rounding.""",
        scenes=("blending",), chart="multipass",
        measure=measure_blending, baseline="opaque (no blending)"),
]

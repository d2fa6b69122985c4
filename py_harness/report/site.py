"""``python -m py_harness report [--out DIR] [--quick]``: the lecture as a static HTML site.

One page per technique family, each described by one :class:`~.page.PageSpec` in
:mod:`.pages` (title, explanation, the scenes folder it renders, the chart
command it needs and the function that calls the family's chart and sweep code). This module
turns the specs into HTML: it renders every page's scenes through one :class:`Renderer` (one
``footprint serve``), runs each page's measurement, and writes

- ``index.html``: the headline table (per method: its error against ground truth and its cost
  relative to its family's baseline, measured in this run), the machine, adapter, driver and
  date, and every page — or, for a family whose scenes folder or chart command does not exist
  yet, a "not built yet" note saying what is missing (found by looking, so a page appears as
  soon as its family lands);
- ``<slug>.html`` with its files under ``<slug>/``: scene JSON, images side by side, error
  maps, charts, magnified crops, GIFs, and the CSV/JSON behind every chart.

Everything is relative links and local files: no server or network is needed to view it.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import csv
import importlib.metadata
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import tomllib
from PIL import Image
from tqdm import tqdm

from ..core import metrics, sheets
from ..core.paths import REPO_ROOT
from ..core.renderer import Renderer, RenderError, find_binary
from ..core.scenes import fit, load_scene, scene_id
from ..core.timing import render_timed, timed_task
from ..families.registry import chart_commands, run_chart
from ..oracles import ground_truth
from ..oracles.analytic import Camera
from .page import Context, HeadlineRow, Page, PageSpec, esc, fmt, missing, scene_files
from .pages import PAGES

# --------------------------------------------------------------------------- what every page shows


def render_scene(page: Page, path: Path, scene: Mapping | None = None, *, name: str | None = None):
    """One scene through the service, fitted to the run's size: (timed render, RGB array,
    ground truth or None, why none). On a page built in the driver of a cluster the render and
    the ground truth's tiles are tasks there."""
    scene = fit(load_scene(path) if scene is None else scene, page.ctx.max_side)
    name = name or path.stem
    try:
        ground_truth.model_of(scene, path.parent)
    except ground_truth.Unsupported as e:
        why = str(e)
    else:
        why = ""
    ex = page.ctx.executor
    if ex is None:
        t = render_timed(page.renderer, scene, base_dir=path.parent, workdir=page.dir / "img", name=name,
                         frames=page.ctx.frames)
        if why:
            return t, scene, None, why
        return t, scene, ground_truth.cached_render(scene, base_dir=path.parent, cache_dir=page.ctx.out / ".cache",
                                                    k=page.ctx.gt_samples), ""
    from ..core import cluster

    k = page.ctx.gt_samples
    cache = ground_truth.cache_path(scene, base_dir=path.parent, cache_dir=page.ctx.out / ".cache", k=k)
    gt = None if why else ground_truth.load_cached(cache)
    tiles = [] if why or gt is not None else ground_truth.tile_tasks(scene, base_dir=path.parent, k=k,
                                                                    label=f"{page.spec.slug} {name} ground truth")
    workdir = (page.dir / "img").relative_to(page.ctx.out).as_posix()
    tasks = [timed_task(scene, base_dir=path.parent, workdir=workdir, name=name, frames=page.ctx.frames), *tiles]
    values = cluster.run_placed(ex, tasks, page.ctx.out, desc=f"{page.spec.slug} {name}")
    t = values[0]
    if isinstance(t, RenderError):
        raise t
    if tiles:
        gt = ground_truth.assemble(values[1:])
        ground_truth.store_cached(cache, gt)
    return t, scene, gt, why


def ground_truth_caveats(scene: Mapping) -> list[str]:
    """Where the NumPy ground truth (the box filter of the bilinear reconstruction of the
    uncompressed texels) differs from what the scene asks for by design."""
    out = []
    used = {o.get("material") for o in scene.get("objects", [])}
    for name, m in (scene.get("materials") or {}).items():
        tu = m.get("base_color_texture") if name in used else None
        if not tu:
            continue
        smp = (scene.get("samplers") or {}).get(tu["sampler"], {})
        nearest = [k for k in ("mag_filter", "min_filter") if smp.get(k, "nearest") == "nearest"]
        if nearest:
            out.append(f"sampler {tu['sampler']!r} has {' and '.join(nearest)} nearest (point sampling)")
        tex = (scene.get("textures") or {}).get(tu["texture"], {})
        if tex.get("compression", "none") != "none":
            out.append(f"texture {tu['texture']!r} is {tex['compression']}-compressed (the ground truth reads the "
                       f"uncompressed texels)")
    return sorted(set(out))


def panel_labels(scene: Mapping) -> list[tuple[str, float, float]]:
    """Labels for a scene of panels side by side: each object whose material no other object
    uses, named by its material, at the top of its projected corners (quads and planes) or its
    centre (other meshes), as fractions of the image; none unless two or more such objects."""
    objs = scene.get("objects") or []
    uses: dict[str, int] = {}
    for o in objs:
        uses[o.get("material")] = uses.get(o.get("material"), 0) + 1
    w, h = scene.get("output", {}).get("width", 256), scene.get("output", {}).get("height", 256)
    cam = Camera.from_scene(scene)
    out = []
    for o in objs:
        if uses.get(o.get("material")) != 1:
            continue
        mesh = o.get("mesh", {})
        if "quad" in mesh:
            pts = np.asarray(mesh["quad"]["corners"], float)
        elif "plane" in mesh:
            sx, sz = mesh["plane"].get("size", [2.0, 2.0])
            pts = np.array([[-sx / 2, 0, -sz / 2], [sx / 2, 0, -sz / 2], [sx / 2, 0, sz / 2], [-sx / 2, 0, sz / 2]])
        else:
            pts = np.zeros((1, 3))
        m = ground_truth.object_matrix(o.get("transform"))
        world = np.c_[pts, np.ones(len(pts))] @ m.T
        px, depth = cam.project(world[:, :3], w, h)
        if not np.all(np.isfinite(px)) or np.any(depth <= 0):
            continue
        x, y = float(np.mean(px[:, 0])), float(np.min(px[:, 1])) if len(pts) > 1 else float(px[0, 1])
        out.append((o["material"], min(max(x / w, 0.0), 1.0), min(max(y / h, 0.0), 0.95)))
    return out if len(out) >= 2 else []


def render_folder(page: Page, entry: str) -> None:
    """Every scene an entry of the spec's ``scenes`` names (:func:`scene_files`): its JSON, its
    image, and where the NumPy model covers it the ground truth, the FLIP error map and a
    magnified crop of both."""
    for f in scene_files(entry):
        sid = scene_id(f)
        page.heading(sid, 3)
        page.scene_json(f)
        try:
            t, scene, gt, why = render_scene(page, f, name=f.stem)
        except RenderError as e:
            page.error(f"rendering {sid}", e)
            continue
        w, h = scene["output"]["width"], scene["output"]["height"]
        cost = (f"median GPU time {t.median_gpu_ms:.3f} ms per frame" if t.median_gpu_ms is not None
                else f"median wall time {t.median_wall_ms:.2f} ms per frame")
        items = [(t.png, f"footprint, {w}×{h}: {cost}")]
        passes = ", ".join(f"{p.get('name')} ({p.get('kind')})" for p in t.stats.get("passes", []))
        labels = panel_labels(scene)
        if gt is None:
            page.gallery(items, pixelated=False, labels=labels)
            page.note(f"passes: {passes}. No ground truth for this scene: the NumPy model says {why}.")
            continue
        lin = np.nan_to_num(t.linear.astype(np.float64), nan=0.0)
        gt_png = page.dir / "img" / f"{f.stem}.ground_truth.png"
        gt8 = sheets.srgb_png(gt, gt_png)
        emap, fl = metrics.flip(gt, lin, linear=True)
        fmap = page.dir / "img" / f"{f.stem}.flip.png"
        Image.fromarray(metrics.flip_magma(gt, lin, linear=True)).save(fmap)
        page.comparison((gt_png, f"ground truth: NumPy, {page.ctx.gt_samples}² samples/pixel"),
                        [(t.png, items[0][1], fmap,
                          f"FLIP error map: mean {fl:.4f}, PSNR {metrics.psnr(gt, lin, linear=True):.2f} dB")],
                        labels=labels)
        page.magnifier([("footprint", sheets.rgb(t.png)), ("ground truth", gt8)], page.dir / "img" / f"{f.stem}.magnified.png",
                       err_maps=[emap])
        caveats = ground_truth_caveats(scene)
        page.note(f"passes: {passes}." + (" The ground truth is the ideal filter of the uncompressed texture, so these "
                                          "parts differ from it by design: " + "; ".join(caveats) + "." if caveats else ""))


def chart_outputs(page: Page) -> Path:
    """For a page without a measure function: run ``python -m py_harness chart <chart>`` once
    (its own renderer: the command makes one) into the page's folder; that folder."""
    name = page.spec.chart
    if name in page.ctx.chart_runs:
        return page.ctx.chart_runs[name]
    out = page.dir / "chart"
    rc = run_chart(name, out, quick=page.quick)
    if rc != 0:
        page.note(f"`python -m py_harness chart {name}` exited {rc}: see its output above the progress bar")
    page.ctx.chart_runs[name] = out
    return out


_METHOD_COLS = ("label", "method", "encoder", "technique")
_ERROR_COLS = ("flip", "error", "rmse", "psnr_spec_db", "psnr")
_COST_COLS = ("time_ms", "median_gpu_ms", "median_wall_ms", "gpu_ms", "ms")


MAX_FIGURES = 40


def generic_chart_page(page: Page) -> None:
    """Show what ``chart <chart>`` wrote (the spec's ``show`` patterns), link its CSV/JSON,
    and take headline rows from a CSV with a method, an error and a time column."""
    out = chart_outputs(page)

    def files(pattern: str) -> list[Path]:  # hidden ones are the chart's scratch, removed from the site
        return [p for p in sorted(out.rglob(pattern)) if not any(q.startswith(".") for q in p.relative_to(out).parts)]

    shown = []
    for pat in page.spec.show:
        shown += [p for p in files(pat) if p not in shown]
    if not shown:
        page.note(f"the chart wrote no files matching {', '.join(page.spec.show)}")
    for p in shown[:MAX_FIGURES]:
        page.figure(p, p.relative_to(out).as_posix(), pixelated=p.suffix == ".gif")
    if len(shown) > MAX_FIGURES:  # a page stays readable; the rest are a click away
        page.data(shown[MAX_FIGURES:], f"{len(shown) - MAX_FIGURES} more images")
    page.data(files("*.csv") + files("*.json"))
    for c in files("*.csv"):
        rows = list(csv.DictReader(open(c, newline="")))
        if not rows:
            continue
        cols = rows[0].keys()
        mc = next((k for k in _METHOD_COLS if k in cols), None)
        ec = next((k for k in _ERROR_COLS if k in cols), None)
        tc = next((k for k in _COST_COLS if k in cols), None)
        if not (mc and ec and tc):
            continue
        by: dict[str, list[tuple[float, float]]] = {}
        for r in rows:
            try:
                by.setdefault(r[mc], []).append((float(r[ec]), float(r[tc])))
            except (TypeError, ValueError):
                continue
        for m, v in by.items():
            errs = [e for e, _ in v if math.isfinite(e)]
            costs = [t for _, t in v if t > 0 and math.isfinite(t)]
            page.add_headline(m, float(np.mean(errs)) if errs else None, f"{ec} (mean over {len(v)} rows of {c.name})",
                              float(np.exp(np.mean(np.log(costs)))) if costs else None, f"{tc} (geometric mean)")
        break


# --------------------------------------------------------------------------- HTML

SCRIPT = Path(__file__).with_name("report.js")  # the comparisons' flip and wipe, shipped in the folder


CSS = """
body{font-family:system-ui,sans-serif;background:#1e1e1e;color:#ddd;margin:0 auto;max-width:1400px;padding:0 16px 40px}
a{color:#8cf}h1{margin-top:16px}h2{border-bottom:1px solid #444;padding-bottom:4px;margin-top:32px}
.lecture{color:#aaa;font-style:italic}.explain p{max-width:60em;line-height:1.45}
.note{color:#bbb;font-size:90%}.data{font-size:90%}
figure{display:inline-block;margin:6px;vertical-align:top}figure.wide{display:block}
figure img{max-width:100%;background:#555}.gallery figure img{width:320px;max-width:100%;height:auto}
img.pixelated{image-rendering:pixelated}figcaption{font-size:85%;color:#bbb;max-width:320px}
figure.wide figcaption{max-width:none}
table{border-collapse:collapse;margin:8px 0}td,th{padding:2px 8px;border:1px solid #555;text-align:right}td.t,th.t{text-align:left}
td:first-child,th:first-child{text-align:left}caption{text-align:left;color:#bbb;padding:4px 0}
pre{background:#111;padding:8px;overflow:auto;max-height:420px;user-select:all;font-size:12px}
details.json summary{cursor:pointer;color:#ccc}.error{border:1px solid #c44;padding:6px}
.todo{color:#e9b}nav a{margin-right:12px}
a.shot{position:relative;display:inline-block;line-height:0;max-width:100%}
.panel-label{position:absolute;transform:translate(-50%,0);background:rgba(0,0,0,.6);color:#ffd;font-size:11px;
line-height:1.25;padding:0 3px;white-space:nowrap;pointer-events:none}
.viewer{margin:10px 0 4px;outline:none}.viewer:focus{outline:1px dashed #8cf;outline-offset:3px}
.stage{position:relative;display:inline-block;line-height:0;cursor:pointer;max-width:100%}
.stage img{display:block;width:640px;max-width:100%;height:auto;background:#555}
.stage img.over{position:absolute;left:0;top:0}
.wipe-line{position:absolute;top:0;bottom:0;width:2px;margin-left:-1px;background:#fd0;pointer-events:none}
.tag{position:absolute;left:4px;bottom:4px;background:rgba(0,0,0,.7);color:#fff;font-size:12px;line-height:1.3;
padding:1px 5px;pointer-events:none}
.bar{margin:4px 0}.bar button{background:#333;color:#ddd;border:1px solid #666;margin:2px 4px 2px 0;padding:2px 8px;
cursor:pointer}.bar button[aria-pressed=true]{background:#357;border-color:#8cf}.bar button:disabled{opacity:.4}
"""


def _shell(title: str, body: str, nav: str) -> str:
    return ("<!doctype html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{esc(title)}</title><link rel='stylesheet' href='style.css'>"
            "<script src='report.js' defer></script><link rel='icon' href='data:,'></head>"
            f"<body><nav>{nav}</nav>{body}</body></html>")


def _nav(pages: Sequence[PageSpec], built: set[str]) -> str:
    links = ["<a href='index.html'>index</a>"] + [f"<a href='{p.slug}.html'>{esc(p.title)}</a>"
                                                 for p in pages if p.slug in built]
    return " ".join(links)


def page_html(page: Page, nav: str, seconds: float) -> str:
    s = page.spec
    explain = "".join(f"<p>{esc(p.strip())}</p>" for p in s.text.strip().split("\n\n"))
    body = (f"<h1>{esc(s.title)}</h1><p class='lecture'>lecture: {esc(s.lecture)}</p>"
            f"<div class='explain'>{explain}</div>" + "\n".join(page.blocks)
            + f"<p class='note'>built in {seconds:.0f} s{' (--quick)' if page.quick else ''}</p>")
    return _shell(f"footprint report: {s.title}", body, nav)


def machine(info: Mapping) -> dict:
    cpu = platform.processor() or ""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    commit = ""
    with contextlib.suppress(Exception):
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO_ROOT, capture_output=True,
                                text=True, timeout=10).stdout.strip()
    a = info.get("adapter", {})
    return {"host": platform.node(), "platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(),
            "python": platform.python_version(), "adapter": a.get("name"), "backend": a.get("backend"),
            "driver": a.get("driver"), "driver_info": a.get("driver_info"), "device_type": a.get("device_type"),
            "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), "commit": commit}


def versions(binary: Path, info: Mapping) -> dict:
    """What built and ran this report, each read from its own source: footprint's
    ``--version``, the wgpu crate it was built with (``Cargo.lock``), the driver's Mesa and LLVM
    (the adapter's driver info), Python, and every package of ``requirements.txt`` as installed."""
    out: dict = {}
    with contextlib.suppress(Exception):
        cp = subprocess.run([str(binary), "--version"], capture_output=True, text=True, timeout=30)
        out["footprint"] = cp.stdout.strip().rpartition(" ")[2] or None
    with contextlib.suppress(Exception):
        lock = tomllib.loads((REPO_ROOT / "Cargo.lock").read_text(encoding="utf-8"))
        crates = {p["name"]: p["version"] for p in lock.get("package", [])}
        out["wgpu"] = crates.get("wgpu")
    driver = str(info.get("adapter", {}).get("driver_info") or "")
    for name in ("Mesa", "LLVM"):
        m = re.search(rf"{name} (\S+?)\)?(?:\s|$)", driver)
        out[name.lower()] = m.group(1) if m else None
    out["python"] = platform.python_version()
    pkgs = {}
    for line in (REPO_ROOT / "requirements.txt").read_text(encoding="utf-8").splitlines():
        req = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", line.split("#", 1)[0])
        if req:
            try:
                pkgs[req.group(1)] = importlib.metadata.version(req.group(1))
            except importlib.metadata.PackageNotFoundError:
                pkgs[req.group(1)] = None
    out["packages"] = pkgs
    return out


def index_html(specs: Sequence[PageSpec], results: Mapping[str, dict], headline: Sequence[HeadlineRow],
               mach: Mapping, quick: bool, nav: str, vers: Mapping | None = None) -> str:
    rows = []
    for i, r in enumerate(headline):
        rel = "—" if r.relative is None else ("1.00× (baseline)" if r.method == r.baseline else f"{r.relative:.2f}×")
        fam = ""
        if i == 0 or headline[i - 1].family != r.family:  # one family cell for its rows
            n = sum(1 for h in headline if h.family == r.family)
            sub = f"<br>{esc(r.group)}" if r.group else ""
            fam = (f"<td class='t' rowspan='{n}'><a href='{esc(r.slug)}.html'>{esc(r.page)}</a>{sub}"
                   f"<br><span class='note'>baseline: {esc(r.baseline)}</span></td>")
        rows.append(f"<tr>{fam}<td class='t'>{esc(r.method)}</td><td>{esc(fmt(r.error))}</td>"
                    f"<td class='t'>{esc(r.metric)}</td><td>{esc(rel)}</td>"
                    f"<td>{esc(fmt(r.cost))} {esc(r.cost_unit)}</td></tr>")
    pages = []
    for s in specs:
        res = results[s.slug]
        if res["status"] == "missing":
            pages.append(f"<li class='todo'>{esc(s.title)} — not built yet: {esc(', '.join(res['missing']))} "
                         f"does not exist in this checkout</li>")
        else:
            bad = f" — <span class='todo'>{len(res['errors'])} error(s)</span>" if res["errors"] else ""
            rows_note = "" if res["headline"] else " — renders its scenes, compares no methods"
            pages.append(f"<li><a href='{s.slug}.html'>{esc(s.title)}</a> ({res['seconds']:.0f} s){rows_note}{bad}</li>")
    m = "".join(f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>" for k, v in mach.items())
    vers = dict(vers or {})
    pkgs = vers.pop("packages", {})
    v = "".join(f"<tr><td>{esc(k)}</td><td>{esc(fmt(x))}</td></tr>"
                for k, x in [*((f"{k} (crate)" if k == "wgpu" else k, x) for k, x in vers.items()),
                             *((f"Python package {k}", x) for k, x in pkgs.items())])
    body = ("<h1>footprint: the texturing lecture, rendered and measured</h1>"
            "<p>Every page renders its scenes through footprint's service, compares them with ground truth where one "
            "exists and charts accuracy against cost. Every chart, table and headline number was measured in this run"
            + (" in --quick mode (small images, few frames, short sweeps)" if quick else "") + "; thresholds are "
            "set by hand, and a figure in the prose that was not measured here says so (written, with its source)."
            " Comparative claims are quoted from the claims registry (docs/claims.json), each held by a test.</p>"
            "<h2>pages</h2><ul>" + "".join(pages) + "</ul>"
            "<h2>headline</h2><p class='note'>Per method: its error against the ground truth of its page (the metric "
            "says which; PSNR is better when higher, the others when lower) and its cost relative to its family's "
            "baseline, both measured in this run. <a href='headline.csv'>headline.csv</a> · "
            "<a href='report.json'>report.json</a></p>"
            "<table id='headline'><tr><th>family</th><th class='t'>method</th><th>error</th><th class='t'>metric</th>"
            "<th>cost vs baseline</th><th>cost</th></tr>" + "".join(rows) + "</table>"
            "<h2>machine</h2><table id='machine'>" + m + "</table>"
            "<h2>versions</h2><table id='versions'>" + v + "</table>")
    return _shell("footprint report", body, nav)


HEADLINE_FIELDS = ["page", "group", "method", "error", "metric", "relative", "cost", "cost_unit", "baseline", "note"]


def headline_text(headline: Sequence[HeadlineRow]) -> str:
    """The headline table as Markdown (printed at the end of a run)."""
    lines = ["| family | method | error | metric | cost vs baseline | cost |", "|---|---|---|---|---|---|"]

    def cell(v) -> str:  # a metric such as "mean |Δ(s, t)|" must not end the cell
        return str(v).replace("|", "\\|")

    for r in headline:
        rel = "—" if r.relative is None else ("1.00× (baseline)" if r.method == r.baseline else f"{r.relative:.2f}×")
        lines.append(f"| {cell(r.family)} | {cell(r.method)} | {fmt(r.error)} | {cell(r.metric)} | {rel} | "
                     f"{fmt(r.cost)} {cell(r.cost_unit)} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- the command


def build_page(s: PageSpec, ctx: Context, nav: str) -> dict:
    """One page: its scenes rendered, its measurement run; its HTML, headline rows, errors and
    seconds (its files are under ``<ctx.out>/<slug>/``)."""
    t0 = time.perf_counter()
    page = Page(s, ctx)
    for k, folder in enumerate(s.scenes):
        top = folder.split("/")[0]
        if k == 0 or s.scenes[k - 1].split("/")[0] != top:
            page.heading(f"scenes/{top}")
        try:
            render_folder(page, folder)
        except Exception as e:  # the rest of the report still gets built
            page.error(f"scenes/{folder}", e)
    try:
        if s.measure is not None:
            s.measure(page)
        elif s.chart is not None:
            generic_chart_page(page)
    except Exception as e:
        page.error(f"measuring {s.slug}", e)
    page.finish()
    secs = time.perf_counter() - t0
    return {"html": page_html(page, nav, secs), "headline": [dict(r.__dict__) for r in page.headline],
            "errors": page.errors, "seconds": secs}


def pages_task(ctx, *, slugs: Sequence[str], quick: bool, nav: str) -> dict:
    """Pages built in one task of the cluster, on its worker's renderer: the pages that show one
    chart share its run (:meth:`Page.shared_run`), so they go together."""
    by = {s.slug: s for s in PAGES}
    info = ctx.renderer.info()
    c = Context(ctx.out, quick, ctx.renderer, info, info.get("vocabulary", {}))
    return {"info": info, "pages": {slug: build_page(by[slug], c, nav) for slug in slugs}}


def page_groups(specs: Sequence[PageSpec]) -> list[list[str]]:
    """The pages that are one task on a cluster: those that show one chart (they share its run,
    :meth:`Page.shared_run`) go together; a page without a chart is a task of its own."""
    groups: dict[str, list[str]] = {}
    for s in specs:
        groups.setdefault(s.chart or f"page:{s.slug}", []).append(s.slug)
    return list(groups.values())


def build_on_cluster(executor, out: Path, todo: Sequence[PageSpec], quick: bool, nav: str) -> tuple[dict, dict]:
    """The pages on a cluster; (the adapter's info, each page's result by slug). A group of pages
    (:func:`page_groups`) is one task, longest first, unless it splits its charts
    (:attr:`PageSpec.splits`): such a page is built here, in a thread of its own, its renders and
    ground-truth tiles tasks of the same workers, so that no page bounds the run."""
    from ..core import cluster

    by = {s.slug: s for s in todo}
    groups = page_groups(todo)
    split = [g for g in groups if any(by[x].splits for x in g)]
    # the slowest first, so that the last task to finish is a short one: by the seconds of the last
    # report in this folder where there is one, else the pages that measure something (a chart,
    # a sweep) before those that only render their scenes, then by their number of scenes
    last: dict = {}
    with contextlib.suppress(OSError, ValueError):
        last = json.loads((out / "report.json").read_text(encoding="utf-8")).get("pages", {})

    def expected(g: list[str]) -> tuple:
        return (sum(last.get(x, {}).get("seconds", 0) for x in g),
                sum(by[x].measure is not None or by[x].chart is not None for x in g),
                sum(len(scene_files(e)) for x in g for e in by[x].scenes))

    order = sorted((g for g in groups if g not in split), key=expected, reverse=True)
    tasks = [cluster.Task("py_harness.report.site:pages_task", {"slugs": g, "quick": quick, "nav": nav},
                          label=f"report pages {', '.join(g)}") for g in order]
    info = executor.info()
    done: dict = {}

    def split_group(g: list[str]) -> None:
        # the page's own renders (beside its charts' tasks) are tasks too, one at a time
        ctx = Context(out, quick, cluster.TaskRenderer(executor, out), info, info.get("vocabulary", {}), executor=executor)
        for slug in g:
            done[slug] = build_page(by[slug], ctx, nav)

    def task_groups() -> None:
        # first: each of these long tasks takes a worker as soon as it has a free place
        for got in cluster.run_placed(executor, tasks, out, desc="report", priority=-1):
            done.update(got["pages"])

    with concurrent.futures.ThreadPoolExecutor(max_workers=1 + len(split)) as pool:
        futures = [pool.submit(task_groups)] + [pool.submit(split_group, g) for g in split]
        for f in futures:
            f.result()
    for slug in (s.slug for s in todo):
        for e in done[slug]["errors"]:
            tqdm.write(f"{slug}: {e}")
    return info, done


def build(out: Path, *, quick: bool = False, pages: Sequence[str] | None = None,
          specs: Sequence[PageSpec] | None = None, renderer: Renderer | None = None, executor=None) -> dict:
    """Write the site into ``out``; the run's summary (also ``report.json``). With ``executor``
    (``--workers``/``--ray``) the pages are built as tasks there (:func:`build_on_cluster`)."""
    specs = list(PAGES if specs is None else specs)
    if pages:
        unknown = set(pages) - {s.slug for s in specs}
        if unknown:
            raise SystemExit(f"no such page: {', '.join(sorted(unknown))} (pages: {', '.join(s.slug for s in specs)})")
        specs = [s for s in specs if s.slug in pages]
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    (out / "style.css").write_text(CSS, encoding="utf-8")
    shutil.copyfile(SCRIPT, out / "report.js")
    commands = chart_commands()
    results: dict[str, dict] = {}
    todo = []
    for s in specs:
        miss = missing(s, commands)
        results[s.slug] = {"status": "missing", "missing": miss} if miss else {"status": "built"}
        if not miss:
            todo.append(s)
    built = {s.slug for s in todo}
    nav = _nav(specs, built)
    headline: list[HeadlineRow] = []
    if executor is not None:
        info, done = build_on_cluster(executor, out, todo, quick, nav)
        binary = find_binary(build=False)  # the workers' on a local cluster (FOOTPRINT_BIN or target/)
    else:
        done = {}
        own = renderer is None
        r = renderer or Renderer()
        try:
            info = r.info()
            binary = r.binary
            ctx = Context(out, quick, r, info, info.get("vocabulary", {}))
            with tqdm(total=len(todo), desc="report", unit="page", position=0) as bar:
                for s in todo:
                    bar.set_postfix_str(s.slug)
                    done[s.slug] = build_page(s, ctx, nav)
                    for e in done[s.slug]["errors"]:
                        tqdm.write(f"{s.slug}: {e}")
                    bar.update(1)
        finally:
            if own:
                r.close()
    for s in todo:
        d = done[s.slug]
        (out / f"{s.slug}.html").write_text(d["html"], encoding="utf-8")
        headline += [HeadlineRow(**h) for h in d["headline"]]
        results[s.slug].update(seconds=d["seconds"], errors=d["errors"], headline=d["headline"])
    mach = machine(info)
    mach["report_seconds"] = round(time.perf_counter() - started)
    vers = versions(binary, info)
    (out / "index.html").write_text(index_html(specs, results, headline, mach, quick, nav, vers), encoding="utf-8")
    with open(out / "headline.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=HEADLINE_FIELDS, extrasaction="ignore")
        w.writeheader()
        for h in headline:
            w.writerow(h.__dict__)
    summary = {"quick": quick, "machine": mach, "versions": vers, "pages": results,
               "headline": [h.__dict__ for h in headline]}
    (out / "report.json").write_text(json.dumps(summary, indent=2, default=str), encoding="utf-8")
    # the charts' scratch files (ground-truth caches, timing renders, stats of hidden renders) are no part of the site
    for q in sorted(out.rglob(".*"), key=lambda q: len(q.parts), reverse=True):
        if q.is_dir():
            shutil.rmtree(q, ignore_errors=True)
        else:
            q.unlink(missing_ok=True)
    return summary


def main(out: Path, *, quick: bool = False, pages: Sequence[str] | None = None, executor=None) -> int:
    t0 = time.perf_counter()
    summary = build(out, quick=quick, pages=pages, executor=executor)
    heads = [HeadlineRow(**h) for h in summary["headline"]]
    print("\n" + headline_text(heads))
    missing_pages = [(k, v["missing"]) for k, v in summary["pages"].items() if v["status"] == "missing"]
    for k, miss in missing_pages:
        print(f"not built yet: {k} ({', '.join(miss)} missing)")
    failed = {k: v["errors"] for k, v in summary["pages"].items() if v.get("errors")}
    print(f"\nwrote {out / 'index.html'} in {time.perf_counter() - t0:.0f} s")
    if failed:
        for k, errs in failed.items():
            print(f"{k}: " + "; ".join(errs), file=sys.stderr)
        return 1
    return 0

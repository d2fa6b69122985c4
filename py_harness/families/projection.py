"""Shadow maps measured against an analytic shadow: the simple scene (a unit box on
a plane under a directional light, seen from straight above by an orthographic camera), its
exact shadow, and ``python -m py_harness chart projection``: error against time for
shadow-map resolution × filter, and the stability sweeps (depth bias 0 → large, resolution,
grazing light, near/far ratio), each into its failure region.

Error measures, over the ground's pixels: *acne*, the fraction of analytically lit pixels the
renderer shadows (visibility < ½); *leak* (peter-panning and light bleeding), the fraction of
analytically shadowed pixels it lights; *error*, the mean |visibility − exact visibility| over
all ground pixels (edges included, so resolution and filtering show).
"""

from __future__ import annotations

import json
import weakref
from pathlib import Path

import numpy as np

from ..core.charts import draws, pyplot
from ..core.paths import REPO_ROOT
from ..core.renderer import Renderer, shared_or_own
from ..core.results import write_results
from ..core.timing import render_timed

BOX = np.array([[-0.5, 0.0, -0.5], [0.5, 1.0, 0.5]])
LIGHT = (-0.6, -1.0, -0.3)
SIZE = 128
HALF = 2.5  # the camera sees the ground square [-HALF, HALF]²


def shadow_scene(constant=0.002, slope=1.0, filt="nearest", pcf=3, res=512, light=LIGHT, near=0.5, far=12.0,
                 size=SIZE, kind="directional") -> dict:
    """The box on the plane; ``kind`` spot puts a spot light up the light direction instead."""
    shadow = {"resolution": res, "constant_bias": constant, "slope_bias": slope, "filter": filt, "pcf_size": pcf,
              "near": near, "far": far, "half_extent": 3.0}
    if kind == "spot":
        d = np.asarray(light, float) / np.linalg.norm(light)
        lt = {"type": "spot", "position": list(map(float, -6.0 * d)), "direction": list(map(float, d)), "cutoff_deg": 35.0,
              "attenuation": [1.0, 0.0, 0.0], "shadow": shadow}
    else:
        lt = {"type": "directional", "direction": list(map(float, light)), "shadow": shadow}
    return {
        "output": {"width": size, "height": size},
        "camera": {"projection": "orthographic", "eye": [0.0, 6.0, 0.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 0.0, -1.0],
                   "ortho_height": 2 * HALF, "near": 1.0, "far": 10.0},
        "materials": {"ground": {"shading": "phong", "ambient": [0.0, 0.0, 0.0], "diffuse": [1.0, 1.0, 1.0]}},
        "ambient_light": [0.0, 0.0, 0.0],
        "lights": [dict(lt, intensity=1.0)],
        "objects": [
            {"mesh": {"plane": {"size": [2 * HALF, 2 * HALF]}}, "material": "ground"},
            {"mesh": {"cube": {"size": [1.0, 1.0, 1.0]}}, "material": "ground", "transform": {"translation": [0.0, 0.5, 0.0]}},
        ],
    }


def analytic_shadow(light=LIGHT, n=SIZE, kind="directional"):
    """(ground mask, shadowed mask, edge band) at the pixel centres: a ground point is in
    shadow where the ray towards the light meets the box (slab test)."""
    dl = np.asarray(light, float) / np.linalg.norm(light)
    towards = (lambda g: np.broadcast_to(-dl, g.shape)) if kind == "directional" else (lambda g: (-6.0 * dl) - g)
    return _shadow_masks(n, [BOX], towards, segment=False)


# The point-light scene: a light just above the tops of four boxes around it, so each box
# throws a long shadow outward in its own direction (through the ±x and ±z cube faces, one across the
# −x/−z seam), the ground under the light seen through the −y face.
POINT_LIGHT = (0.0, 0.9, 0.0)
POINT_BOXES = [((1.3, 0.2), (0.6, 0.8, 0.6)), ((-1.2, -0.3), (0.5, 0.8, 0.7)), ((0.3, 1.4), (0.7, 0.8, 0.5)), ((-1.0, -1.0), (0.5, 0.8, 0.5))]


def point_shadow_scene(constant=0.0005, slope=2.0, filt="nearest", pcf=3, res=512, near=0.05, far=10.0, size=SIZE) -> dict:
    """The ground seen from straight above with POINT_BOXES around a shadow-casting point light."""
    shadow = {"resolution": res, "constant_bias": constant, "slope_bias": slope, "filter": filt, "pcf_size": pcf, "near": near, "far": far}
    sc = shadow_scene(size=size)
    sc["lights"] = [{"type": "point", "position": list(POINT_LIGHT), "intensity": 1.0, "attenuation": [1.0, 0.0, 0.0], "shadow": shadow}]
    sc["objects"] = sc["objects"][:1] + [
        {"mesh": {"cube": {"size": list(ext)}}, "material": "ground", "transform": {"translation": [x, ext[1] / 2, z]}} for (x, z), ext in POINT_BOXES
    ]
    return sc


def analytic_point_shadow(n=SIZE):
    """(ground mask, shadowed mask, edge band) of point_shadow_scene at the pixel centres."""
    boxes = [np.array([[x - e[0] / 2, 0.0, z - e[2] / 2], [x + e[0] / 2, e[1], z + e[2] / 2]]) for (x, z), e in POINT_BOXES]
    return _shadow_masks(n, boxes, lambda g: np.asarray(POINT_LIGHT) - g, segment=True)


def _shadow_masks(n, boxes, towards_light, segment):
    xs = (np.arange(n) + 0.5) / n * 2 * HALF - HALF
    X, Z = np.meshgrid(xs, xs)  # image x → world x, image y → world z (up = -z)
    g = np.stack([X, np.zeros_like(X), Z], -1)
    d = towards_light(g)
    shadowed = np.zeros(X.shape, bool)
    ground = np.ones(X.shape, bool)
    for box in boxes:
        with np.errstate(divide="ignore", invalid="ignore"):
            t0 = (box[0] - g) / d
            t1 = (box[1] - g) / d
        tmin = np.nanmax(np.minimum(t0, t1), -1)
        tmax = np.nanmin(np.maximum(t0, t1), -1)
        # a point light's ray ends at the light (t = 1): occluders beyond it cast nothing
        shadowed |= (tmax >= np.maximum(tmin, 0)) & (tmin <= 1 if segment else True)
        ground &= ~((X > box[0, 0]) & (X < box[1, 0]) & (Z > box[0, 2]) & (Z < box[1, 2]))
    edge = np.zeros_like(ground)
    for a in (0, 1):
        for s in (1, -1):
            edge |= np.roll(shadowed, s, a) != shadowed
            edge |= np.roll(ground, s, a) != ground
    return ground, shadowed, edge


def unshadowed(sc: dict) -> dict:
    """The same scene with its light's shadow map removed: the exact lit intensity per pixel."""
    out = json.loads(json.dumps(sc))
    out["lights"][0].pop("shadow")
    return out


def measure(lin: np.ndarray, lit: np.ndarray, light=LIGHT, kind="directional") -> dict:
    """``kind`` point measures point_shadow_scene (``light`` unused)."""
    ground, shadowed, edge = analytic_point_shadow(lin.shape[0]) if kind == "point" else analytic_shadow(light, lin.shape[0], kind)
    with np.errstate(divide="ignore", invalid="ignore"):
        vis = np.where(lit > 1e-6, lin[..., 0] / lit, 1.0)
    clean = ground & ~edge
    return {
        "acne": float((vis[clean & ~shadowed] < 0.5).mean()),
        "leak": float((vis[clean & shadowed] > 0.5).mean()) if (clean & shadowed).any() else 0.0,
        "error": float(np.abs(vis - (~shadowed).astype(float))[ground].mean()),
        "vis": vis,
    }


def _timed(renderer: Renderer, sc: dict, frames: int, workdir: Path):
    t = render_timed(renderer, sc, base_dir=REPO_ROOT, workdir=workdir, name="shadow", frames=frames, keep_png=False)
    passes = {p["name"]: p.get("median_gpu_ms", p.get("gpu_time_ms")) for p in t.stats["passes"]}
    return t.linear, t.median_gpu_ms, passes.get("shadow_depth"), t.stats


FILTERS = [("nearest", "nearest", 1), ("hardware_2x2", "hardware_2x2", 1), ("pcf 3×3", "pcf", 3), ("pcf 5×5", "pcf", 5)]
RESOLUTIONS = [64, 128, 256, 512, 1024, 2048, 4096]
FAMILIES = ("resolution×filter", "bias", "slope bias", "grazing", "point light", "near/far")  # the chart's, in its order


def jobs(quick: bool) -> list[tuple[str, dict, dict]]:
    """The chart's measurements in its order: (family, the scene's settings, the row's labels)."""
    res_list = [64, 256, 1024] if quick else RESOLUTIONS
    out = [("resolution×filter", dict(res=r, filt=f, pcf=k, constant=0.004), {"resolution": r, "filter": label}) for r in res_list for label, f, k in FILTERS]
    biases = [0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1] if not quick else [0.0, 1e-3, 0.03, 0.1]
    out += [("bias", dict(constant=b, slope=0.0, res=1024), {"constant_bias": b}) for b in biases]
    slopes = [0.0, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0] if not quick else [0.0, 1.0, 100.0]
    out += [("slope bias", dict(constant=0.0, slope=b, res=1024), {"slope_bias": b}) for b in slopes]
    angles = [60, 40, 25, 15, 8, 4] if not quick else [60, 15, 4]
    for a in angles:
        el = np.radians(a)
        light = [float(-np.cos(el) * 0.9), float(-np.sin(el)), float(-np.cos(el) * 0.44)]
        out.append(("grazing", dict(light=light, res=1024, constant=5e-4, slope=0.0), {"elevation_deg": a}))
    # A point light's cube: six depth passes per frame (their time together in shadow_gpu_ms).
    point_res = [64, 256, 1024] if quick else [64, 128, 256, 512, 1024, 2048]
    out += [("point light", dict(kind="point", res=r, filt=f, pcf=k), {"resolution": r, "filter": label}) for r in point_res for label, f, k in FILTERS[:3]]
    nears = [3.0, 1.0, 0.1, 0.01, 1e-3, 1e-4] if not quick else [1.0, 1e-3]
    out += [("near/far", dict(kind="spot", near=n, far=20.0, res=1024, constant=2e-4, slope=1.0), {"far_over_near": 20.0 / n}) for n in nears]
    return out


# the renderers whose first frames, the driver's lazy work, were not timed (weakly held: a renderer
# made later at a freed one's address is cold)
_WARM: weakref.WeakSet = weakref.WeakSet()


def job_task(ctx, *, family: str, kw: dict, label: dict, frames: int) -> dict:
    """One measurement of the chart as a task: the shadowed render (timed), the unshadowed one (the
    exact lit intensity) and the errors; its row."""
    r = ctx.renderer
    work = ctx.out / ".work"
    if r not in _WARM:  # a cold renderer's first frames include the driver's lazy work: not timed
        _timed(r, shadow_scene(), 2, work)
        _WARM.add(r)
    light = tuple(kw.get("light", LIGHT))
    kind = kw.get("kind", "directional")
    args = {k: (tuple(v) if k == "light" else v) for k, v in kw.items()}
    sc = point_shadow_scene(**{k: v for k, v in args.items() if k != "kind"}) if kind == "point" else shadow_scene(**args)
    lin, main_ms, shadow_ms, stats = _timed(r, sc, frames, work)
    lit, *_ = _timed(r, unshadowed(sc), 1, work)
    m = measure(lin, lit[..., 0], light, kind)
    shadow_bytes = sum(x["bytes"] for x in stats["resources"] if x["label"] == "shadow maps")
    return {"family": family, **label, "acne": m["acne"], "leak": m["leak"], "error": m["error"],
            "main_gpu_ms": main_ms, "shadow_gpu_ms": shadow_ms, "shadow_map_bytes": shadow_bytes}


def run(out: Path, quick: bool = False, renderer: Renderer | None = None, executor=None, families=None) -> dict:
    """The chart; each measurement (and the reverse-projection sheet) one task: on ``executor``'s
    workers if given, else in this process through ``renderer`` (the report's) or a fresh one.
    ``families``: only these families of measurements (their tables, without the figure)."""
    from ..core import cluster

    out.mkdir(parents=True, exist_ok=True)
    frames = 2 if quick else 5
    todo = jobs(quick)
    unknown = set(families or ()) - set(FAMILIES)
    if unknown:
        raise ValueError(f"no such family of the projection chart: {', '.join(sorted(unknown))} (families: {', '.join(FAMILIES)})")
    tasks = [cluster.Task("py_harness.families.projection:job_task", {"family": f, "kw": kw, "label": label, "frames": frames},
                          label=f"projection {f} {label}") for f, kw, label in todo if not families or f in families]
    tasks.append(cluster.Task("py_harness.families.projection:reverse_projection_task", {}, label="projection reverse projection"))
    with cluster.given_or_local(executor, renderer) as ex:
        *rows, remedies = cluster.run_placed(ex, tasks, out, desc="chart projection", store=executor is not None)
    write_results(out, "projection", {"rows": rows, "reverse_projection": remedies}, rows)
    if not families:  # the figure has a panel for every family
        plot(rows, out)
    return {"rows": rows, "reverse_projection": remedies}


REMEDIES = ["none", "cull", "clip_plane", "attenuation", "q_test"]


def reverse_projection_task(ctx) -> dict:
    """:func:`reverse_projection_sheet` as a task, into its folder."""
    return reverse_projection_sheet(ctx.out, ctx.renderer)


def reverse_projection_sheet(out: Path, renderer: Renderer | None = None) -> dict:
    """scenes/projection/reverse_projection.json with each remedy side by side
    (reverse_projection.png), and the light each leaves on the wall behind the projector."""
    from PIL import Image, ImageDraw

    scene_path = REPO_ROOT / "scenes" / "projection" / "reverse_projection.json"
    base = json.loads(scene_path.read_text())
    images, light = [], {}
    with shared_or_own(renderer) as r:
        dark = json.loads(json.dumps(base))
        dark["projectors"][0]["intensity"] = 0.0
        off = r.render(dark, base_dir=scene_path.parent).linear[..., :3]
        w = off.shape[1]
        for remedy in REMEDIES:
            sc = json.loads(json.dumps(base))
            sc["projectors"][0]["reverse"] = remedy
            res = r.render(sc, base_dir=scene_path.parent)
            # the wall behind the projector (z = +2) is the image's left half (the camera looks down −x)
            light[remedy] = float((res.linear[:, : w // 2, :3] - off[:, : w // 2]).mean())
            images.append((remedy, Image.fromarray(res.srgb).convert("RGB")))
    iw, ih = images[0][1].size
    sheet = Image.new("RGB", (iw * len(images), ih + 16), (20, 20, 20))
    draw = ImageDraw.Draw(sheet)
    for k, (remedy, im) in enumerate(images):
        sheet.paste(im, (k * iw, 0))
        draw.text((k * iw + 4, ih + 2), f"{remedy}: back wall +{light[remedy]:.4f}", fill=(230, 230, 230))
    sheet.save(out / "reverse_projection.png")
    return light


@draws
def plot(rows: list[dict], out: Path) -> None:
    plt = pyplot()

    fig, axes = plt.subplots(2, 5, figsize=(25, 8.5))
    ax = axes[0, 0]
    rf = [r for r in rows if r["family"] == "resolution×filter"]
    for label, *_ in FILTERS:
        pts = [r for r in rf if r["filter"] == label]
        t = [(r["main_gpu_ms"] or 0) + (r["shadow_gpu_ms"] or 0) for r in pts]
        ax.plot(t, [r["error"] for r in pts], "o-", label=label)
        for r, x in zip(pts, t):
            ax.annotate(str(r["resolution"]), (x, r["error"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log"), ax.set_yscale("log")
    ax.set_xlabel("GPU time, shadow depth pass + main pass (ms)"), ax.set_ylabel("mean |visibility error| on the ground")
    ax.set_title("shadow-map resolution × filter"), ax.legend(fontsize=8)

    def sweep(ax, family, key, title, xlabel, log=True):
        pts = [r for r in rows if r["family"] == family]
        xs = [max(r[key], 1e-5) for r in pts]
        ax.plot(xs, [r["acne"] for r in pts], "o-", label="acne (lit → shadowed)")
        ax.plot(xs, [r["leak"] for r in pts], "s-", label="leak / peter-panning (shadowed → lit)")
        ax.plot(xs, [r["error"] for r in pts], "^-", label="mean |error|")
        if log:
            ax.set_xscale("log")
        ax.set_title(title, fontsize=10), ax.set_xlabel(xlabel), ax.legend(fontsize=7)

    sweep(axes[0, 1], "bias", "constant_bias", "constant depth bias 0 → large\n(1024², nearest, no slope bias; 0 drawn at 1e-5)", "constant bias (depth units)")
    sweep(axes[0, 2], "slope bias", "slope_bias", "slope-scaled bias 0 → large\n(1024², nearest, no constant; 0 drawn at 1e-5)", "slope_bias (hardware slope_scale)")
    sweep(axes[0, 3], "grazing", "elevation_deg", "light at grazing angles\n(1024², nearest, constant bias 5e-4, no slope)", "light elevation (degrees)", log=False)
    sweep(axes[1, 0], "near/far", "far_over_near", "spot light far/near ratio\n(1024², nearest, constant 2e-4 + slope 1)", "far / near")
    ax = axes[1, 1]
    for label, *_ in FILTERS:
        pts = [r for r in rf if r["filter"] == label]
        ax.plot([r["resolution"] for r in pts], [r["error"] for r in pts], "o-", label=label)
    ax.set_xscale("log", base=2), ax.set_yscale("log"), ax.set_title("resolution 64 → 4096"), ax.set_xlabel("shadow map side"), ax.legend(fontsize=8)
    ax = axes[1, 2]
    pts = [r for r in rf if r["filter"] == "nearest"]
    ax.plot([r["resolution"] for r in pts], [r["shadow_gpu_ms"] or 0 for r in pts], "o-", label="shadow depth pass")
    ax.plot([r["resolution"] for r in pts], [r["main_gpu_ms"] or 0 for r in pts], "s-", label="main pass")
    ax.set_xscale("log", base=2), ax.set_title("cost per pass (GPU ms)"), ax.set_xlabel("shadow map side"), ax.legend(fontsize=8)
    ax = axes[1, 3]
    pl = [r for r in rows if r["family"] == "point light"]
    for label, *_ in FILTERS[:3]:
        pts = [r for r in pl if r["filter"] == label]
        t = [(r["main_gpu_ms"] or 0) + (r["shadow_gpu_ms"] or 0) for r in pts]
        ax.plot(t, [r["error"] for r in pts], "o-", label=label)
        for r, x in zip(pts, t):
            ax.annotate(f"{r['resolution']}: depth {r['shadow_gpu_ms'] or 0:.1f} ms", (x, r["error"]), fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log"), ax.set_yscale("log"), ax.legend(fontsize=8)
    ax.set_title("point light: cube shadow map (6 depth passes)\nresolution × filter, four boxes around the light", fontsize=10)
    ax.set_xlabel("GPU time, six depth passes + main pass (ms)"), ax.set_ylabel("mean |visibility error| on the ground")
    axes[1, 4].axis("off")
    axes[1, 4].text(0, 1, "Errors against the exact hard shadow of a point-sized light:\n"
                    "acne = lit ground shadowed, leak = shadowed ground lit\n(peter-panning, light bleeding at the map's edge),\n"
                    "mean |error| over all ground pixels (PCF's penumbra counts).\n"
                    "Time: median GPU ms of the main pass + of the depth pass.", va="top", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "projection.png", dpi=110)
    plt.close(fig)


def summary_text(summary: dict) -> str:
    lines = [f"reverse projection, light left on the wall behind: {summary.get('reverse_projection')}"]
    for r in summary["rows"]:
        key = {k: v for k, v in r.items() if k not in ("family", "acne", "leak", "error", "main_gpu_ms", "shadow_gpu_ms", "shadow_map_bytes")}
        lines.append(f"{r['family']:>18} {key}: acne {r['acne']:.4f} leak {r['leak']:.4f} error {r['error']:.4f} "
                     f"main {r['main_gpu_ms']} ms shadow {r['shadow_gpu_ms']} ms, map {r['shadow_map_bytes']} B")
    return "\n".join(lines)

"""``python -m py_harness chart multipass``: the multipass comparisons, measured.

- Planar mirrors, stencil against render to texture, on the same scene at several output
  sizes and camera elevations: the FLIP between the two images, GPU time per pass (the last
  of ``frames`` frames, median over ``repeats`` requests) and render-target bytes.
- diffuse × light map by multitexturing (one pass, combiner stages) against its multipass
  emulation (base pass, then the light map with depth test less_equal and dst × src
  blending): the largest difference in 8-bit levels, FLIP, GPU time and passes; swept into
  its failure region, a second pass whose geometry is tessellated differently from the first
  (depths no longer equal: the less_equal test fails in places).
- Environment maps rendered every frame (six passes) against six images, by cube size: GPU
  time, and the error against the analytic cube lookup.
- Environment maps with cube mip chains (:mod:`.cube_mips`): a mirror sphere reflecting six
  checkerboards, smaller and smaller, by level-0, trilinear and anisotropic cube sampling of
  six images, level-0 and trilinear sampling of the same cube rendered every frame, and the
  same six images as a `cube` texture read through texgen's `reflection_map` (level 0, and
  with `cube_mips` by each sampler): RMSE against the NumPy ray-traced ground truth and GPU time; and whether the driver filters
  across the faces' edges (``cube seams``).
- A dynamic impostor captured at angle 0 against the real object as the camera orbits away:
  FLIP, and the cost of the capture and billboard passes.
- Blending: the largest error of each operation's equations against NumPy.
- The lecture's light-map comparison (:mod:`..light_maps`): a tiled texture × a low-resolution
  light map against one premultiplied full-size texture, GPU bytes and FLIP against a
  reference, swept over the light map's resolution (``light_maps.png``, ``light_maps.csv``).

Writes ``multipass.png`` (the charts), ``multipass_images.png`` (the images side by side),
``multipass.csv`` (one row per measurement) and ``multipass.json`` (the rows and a summary).
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import numpy as np

from ...core import metrics
from ...core.charts import draws, figure_note, pyplot
from ...core.renderer import Renderer, renderer_name
from ...core.results import write_results
from ...core.sheets import side_by_side
from ...core.timing import render_timed
from .. import light_maps
from . import cube_mips as cm
from . import scenes as mp


def _pass_ms(stats_list: list[dict]) -> dict[str, float]:
    """Median over requests of each render pass's GPU time."""
    names = [p["name"] for p in stats_list[0]["passes"] if p.get("kind") == "render"]
    out = {}
    for n in names:
        ts = [p["gpu_time_ms"] for st in stats_list for p in st["passes"] if p["name"] == n and p.get("gpu_time_ms") is not None]
        out[n] = statistics.median(ts) if ts else float("nan")
    return out


def _target_bytes(stats: dict) -> int:
    return sum(r["bytes"] for r in stats["resources"] if r.get("role") == "render target")


def _measure(renderer: Renderer, scene: dict, work: Path, name: str, frames: int, repeats: int):
    runs = [render_timed(renderer, scene, base_dir=work, workdir=work, name=name, frames=frames, keep_png=False) for _ in range(repeats)]
    return runs[0].linear, _pass_ms([r.stats for r in runs]), runs[0].stats


def settings(quick: bool, frames: int | None = None) -> dict:
    """The chart's sweeps and repeats (``--quick``: fewer points, smaller images)."""
    return {"frames": frames or (2 if quick else 5), "repeats": 1 if quick else 3,
            "sizes": [(64, 48), (128, 96)] if quick else [(96, 72), (192, 144), (384, 288)],
            "elevations": [1.2, 0.3] if quick else [2.5, 1.2, 0.6, 0.3, 0.12],
            "subdivisions": [1, 4] if quick else [1, 2, 4, 16],
            "cube_sizes": [16, 64] if quick else [16, 32, 64, 128, 256],
            "angles": [0, 40] if quick else [0, 5, 10, 20, 40, 60, 90],
            "sphere_pixels": [64, 32] if quick else [256, 128, 64, 32, 16]}


# The chart's parts, in its order: each is one task (``part_task``) per point of its sweep, which
# renders on the worker's renderer and returns its rows and its images for the sheet.
PARTS = ("mirror", "light map", "tessellation", "environment", "environment mips", "cube seams", "impostor", "blend",
         "light maps")


def plan(quick: bool, frames: int | None = None, parts=None) -> list[tuple[str, object]]:
    """The chart's tasks as (part, point), in the chart's order; ``parts``: only these (:data:`PARTS`)."""
    s = settings(quick, frames)
    points = {"mirror": [("size", v) for v in s["sizes"]] + [("elevation", v) for v in s["elevations"]],
              "light map": list(s["sizes"]), "tessellation": [None], "environment": list(s["cube_sizes"]),
              "environment mips": list(s["sphere_pixels"]), "cube seams": [None], "impostor": list(s["angles"]),
              "blend": [None], "light maps": [None]}
    unknown = set(parts or ()) - set(PARTS)
    if unknown:
        raise ValueError(f"no such part of the multipass chart: {', '.join(sorted(unknown))} (parts: {', '.join(PARTS)})")
    return [(part, p) for part in PARTS if not parts or part in parts for p in points[part]]


def part_task(ctx, *, part: str, point, quick: bool, frames: int | None = None) -> tuple[list[dict], list]:
    """One point of one part of the chart, on the worker's renderer: (its rows, its images)."""
    s = settings(quick, frames)
    frames, repeats, sizes = s["frames"], s["repeats"], s["sizes"]
    renderer = ctx.renderer
    work = ctx.out / ".work"
    rows: list[dict] = []
    images: list[tuple[str, np.ndarray]] = []
    if part == "mirror":
        kind, v = point
        v = tuple(v) if kind == "size" else v
        imgs = {}
        for method in ("stencil", "render_to_texture"):
            w, h = v if kind == "size" else sizes[0]
            sc = mp.mirror_scene(method, w, h)
            if kind == "elevation":
                sc["camera"]["eye"][1] = v
            lin, ms, st = _measure(renderer, sc, work, f"mirror_{method}", frames, repeats)
            imgs[method] = lin
            rows.append({"family": "mirror", "method": method, "sweep": kind, "value": v if kind == "elevation" else f"{v[0]}x{v[1]}",
                         "pixels": sc["output"]["width"] * sc["output"]["height"], "gpu_ms": sum(ms.values()), "passes": json.dumps(ms),
                         "target_bytes": _target_bytes(st), "total_bytes": st["total_bytes"], "shader_variants": len(st["shader_variants"])})
        flip = metrics.flip(metrics.linear_to_srgb8(imgs["stencil"]), metrics.linear_to_srgb8(imgs["render_to_texture"]))[1]
        rows[-1]["flip_vs_other"] = rows[-2]["flip_vs_other"] = flip
        if kind == "size" and v == tuple(sizes[0]):
            images += [("mirror: stencil", metrics.linear_to_srgb8(imgs["stencil"])), ("mirror: render to texture", metrics.linear_to_srgb8(imgs["render_to_texture"]))]
    elif part == "light map":  # multitexture against multipass
        w, h = point
        multi, passes = mp.light_map_scenes(w, h)
        got = {}
        for method, sc in (("multitexture", multi), ("multipass", passes)):
            lin, ms, st = _measure(renderer, sc, work, method, frames, repeats)
            got[method] = lin
            rows.append({"family": "light map", "method": method, "sweep": "size", "value": f"{w}x{h}", "pixels": w * h,
                         "gpu_ms": sum(ms.values()), "passes": json.dumps(ms), "target_bytes": _target_bytes(st), "total_bytes": st["total_bytes"]})
        a, b = metrics.linear_to_srgb8(got["multitexture"]), metrics.linear_to_srgb8(got["multipass"])
        rows[-1]["max_levels"] = rows[-2]["max_levels"] = int(np.max(np.abs(a.astype(int) - b.astype(int))))
        rows[-1]["flip_vs_other"] = rows[-2]["flip_vs_other"] = metrics.flip(a, b)[1]
        if (w, h) == tuple(sizes[0]):
            images += [("light map: multitexture", a), ("light map: multipass", b)]
    elif part == "tessellation":  # the emulation's failure region: the second pass's surface tessellated otherwise
        multi, _ = mp.light_map_scenes(*sizes[0])
        ref = metrics.linear_to_srgb8(render_timed(renderer, multi, base_dir=work, workdir=work, name="ref", frames=1, keep_png=False).linear)
        for n in s["subdivisions"]:
            _, passes = mp.light_map_scenes(*sizes[0])
            passes["objects"][1]["mesh"] = {"plane": {"size": [2.0, 2.0], "subdivisions": n}}
            lin = render_timed(renderer, passes, base_dir=work, workdir=work, name="tess", frames=1, keep_png=False).linear
            img = metrics.linear_to_srgb8(lin)
            rows.append({"family": "light map", "method": "multipass", "sweep": "second pass subdivisions", "value": n,
                         "max_levels": int(np.max(np.abs(img.astype(int) - ref.astype(int)))), "flip_vs_other": metrics.flip(ref, img)[1],
                         "wrong_pixels": float(np.mean(np.any(np.abs(img.astype(int) - ref.astype(int)) > 1, axis=-1)))})
            if n == s["subdivisions"][-1]:
                images.append((f"multipass, 2nd pass {n}x{n} quads", img))
    elif part == "environment":  # six passes a frame against six images, by cube size
        n = point
        expected, mask = mp.expected_environment(64, 64)
        for source in ("dynamic", "static"):
            lin, ms, st = _measure(renderer, mp.environment_scene(source, size=n), work, f"env_{source}", frames, repeats)
            err = np.abs(lin[..., :3] - expected)[mask]
            rows.append({"family": "environment", "method": source, "sweep": "cube size", "value": n, "gpu_ms": sum(ms.values()),
                         "passes": json.dumps(ms), "total_bytes": st["total_bytes"], "wrong_pixels": float(np.mean(err.max(-1) > 0.1)),
                         "max_error": float(err.max())})
            if n == s["cube_sizes"][-1] and source == "dynamic":
                images.append(("environment map (dynamic)", metrics.linear_to_srgb8(lin)))
    elif part == "environment mips":  # the mirror sphere minified until level 0 aliases
        px = point
        work.mkdir(parents=True, exist_ok=True)
        faces = cm.write_checker_faces(work)
        truth, mask = cm.ground_truth(px, k=8 if quick else 16)
        for method, sc in [*((m, cm.sphere_scene(m, px)) for m in cm.METHODS),
                           *((f"dynamic {m}", cm.dynamic_sphere_scene(m, px)) for m in ("level 0", "trilinear")),
                           *((f"reflection map {m}", cm.reflection_map_scene(m, px, faces)) for m in cm.METHODS)]:
            lin, ms, st = _measure(renderer, sc, work, "env_mips", frames, repeats)
            rows.append({"family": "environment mips", "method": method, "sweep": "sphere pixels", "value": px,
                         "texels_per_pixel": cm.texels_per_pixel(px), "rmse": cm.rmse(lin, truth, mask), "gpu_ms": sum(ms.values()),
                         "mipgen_wall_ms": sum(m.get("wall_ms", 0.0) for m in st.get("mip_generation", [])), "total_bytes": st["total_bytes"]})
            if px == s["sphere_pixels"][-2]:
                images.append((f"cube {method}, {px}² px", metrics.linear_to_srgb8(lin)))
    elif part == "cube seams":
        seam = render_timed(renderer, cm.seam_scene(), base_dir=work, workdir=work, name="seam", frames=1, keep_png=False).linear
        rows.append({"family": "cube seams", "method": "level 0", "sweep": "face edges", "value": 4, **cm.seam_mixing(seam, 256)})
        images.append(("cube seams: 4² single-colour faces", metrics.linear_to_srgb8(seam)))
    elif part == "impostor":  # captured at angle 0, seen from further and further round
        a = point
        real, ms_real, _ = _measure(renderer, mp.impostor_scene(a, impostor=False), work, "real", frames, repeats)
        imp, ms_imp, st = _measure(renderer, mp.impostor_scene(a), work, "impostor", frames, repeats)
        rows.append({"family": "impostor", "method": "impostor", "sweep": "angle", "value": a, "flip_vs_other": metrics.flip(metrics.linear_to_srgb8(real), metrics.linear_to_srgb8(imp))[1],
                     "gpu_ms": sum(ms_imp.values()), "passes": json.dumps(ms_imp), "real_gpu_ms": sum(ms_real.values()), "total_bytes": st["total_bytes"]})
        if a == s["angles"][-1]:
            images += [(f"real object at {a}°", metrics.linear_to_srgb8(real)), (f"impostor at {a}°", metrics.linear_to_srgb8(imp))]
    elif part == "blend":
        vocab = renderer.info()["vocabulary"]
        cases = mp.blend_cases(vocab["blend_operation"], vocab["blend_factor"])
        sc, centres = mp.blend_scene(cases)
        lin = render_timed(renderer, sc, base_dir=work, workdir=work, name="blend", frames=1, keep_png=False).linear
        for op in vocab["blend_operation"]:
            errs = [float(np.max(np.abs(lin[y, x] - mp.expected_blend(c, a)))) for (c, a), (y, x) in zip(cases, centres) if c["operation"] == op]
            rows.append({"family": "blend", "method": op, "sweep": "equations", "value": len(errs), "max_error": max(errs)})
    elif part == "light maps":  # tiled × light map against one premultiplied texture
        lm_rows, lm_images, lm_settings = light_maps.run(renderer, work, quick=quick, frames=frames)
        return lm_rows, [lm_images, lm_settings]
    else:
        raise ValueError(f"no such part of the multipass chart: {part}")
    return rows, images


def run(out: Path, *, quick: bool = False, frames: int | None = None, renderer: Renderer | None = None, executor=None,
        parts=None) -> dict:
    """The chart; each point of each part one task (:func:`part_task`): on ``executor``'s workers if
    given, else in this process through ``renderer`` (the report's) or a fresh one. ``parts``: only
    these (:data:`PARTS`): their tables and sheets, without the figure of every part (the light-map
    comparison's files only with ``light maps``)."""
    from ...core import cluster

    out.mkdir(parents=True, exist_ok=True)
    frames = settings(quick, frames)["frames"]
    repeats = settings(quick)["repeats"]
    todo = plan(quick, frames, parts)
    tasks = [cluster.Task("py_harness.families.multipass.chart:part_task",
                          {"part": part, "point": point, "quick": quick, "frames": frames},
                          label=f"multipass {part}" + ("" if point is None else f" {point}")) for part, point in todo]
    rows: list[dict] = []
    images: list = []
    lm = None
    with cluster.given_or_local(executor, renderer) as ex:
        name = renderer_name(ex)
        for (part, _), (got_rows, got_images) in zip(todo, cluster.run_placed(ex, tasks, out, desc="chart multipass",
                                                                            store=executor is not None)):
            rows += got_rows
            if part == "light maps":
                lm = (got_rows, *got_images)
            else:
                images += got_images
    summary = {"renderer": name, "frames": frames, "repeats": repeats, "rows": rows}
    _write(out, rows, summary, images, figure=not parts)
    if lm is not None:
        lm_rows, lm_images, lm_settings = lm
        lm_summary = {"renderer": summary["renderer"], "frames": frames, **lm_settings, "rows": lm_rows}
        write_results(out, "light_maps", lm_summary, lm_rows)
        light_maps.plot(out, lm_rows, f"reference: the tiled texture × a {lm_settings['reference_light_map']}² light map, drawn 4× larger and box-filtered; "
                                      f"{summary['renderer']}; {frames} frames per point; texture bytes from the stats.")
        h = min(i.shape[0] for _, i in lm_images)
        side_by_side(lm_images, out / "light_maps_images.png", crop=(h // 3, lm_images[0][1].shape[1] // 2, min(64, h // 2)), magnify=3, cols=3)
    return summary


def _write(out: Path, rows: list[dict], summary: dict, images, *, figure: bool = True) -> None:
    """The tables, the sheet of images and (``figure``: a run of every part) the figure."""
    first = ["family", "method", "sweep", "value"]
    write_results(out, "multipass", summary, rows, first + sorted({k for r in rows for k in r} - set(first)))
    if images:
        h = min(i.shape[0] for _, i in images)
        side_by_side(images, out / "multipass_images.png", crop=(h // 4, 0, min(48, h // 2)), magnify=3, cols=4)
    if figure:
        _plot(out, rows, summary)


@draws
def _plot(out: Path, rows: list[dict], summary: dict) -> None:
    """multipass.png: the six panels, one matplotlib figure at a time (``draws``)."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(17, 9), dpi=100)
    colours = {"stencil": "#1f77b4", "render_to_texture": "#ff7f0e", "multitexture": "#2ca02c", "multipass": "#d62728"}
    # (a) mirrors: GPU time per pass against pixels.
    ax = axes[0, 0]
    for method in ("stencil", "render_to_texture"):
        sel = [r for r in rows if r["family"] == "mirror" and r["method"] == method and r["sweep"] == "size"]
        px = [r["pixels"] for r in sel]
        passes = [json.loads(r["passes"]) for r in sel]
        for k, name in enumerate(passes[0]):
            ax.plot(px, [p[name] for p in passes], "o-" if k else "s--", color=colours[method], label=f"{method}: {name} pass")
        for r in sel:
            ax.annotate(f"FLIP {r['flip_vs_other']:.3g}\n{r['target_bytes'] / 1024:.0f} KiB targets", (r["pixels"], sum(json.loads(r["passes"]).values())), fontsize=6)
    ax.set_xscale("log")
    ax.set_xlabel("output pixels")
    ax.set_ylabel("GPU ms (last frame, median of requests)")
    ax.set_title("planar mirror: stencil vs render to texture", fontsize=9)
    ax.legend(fontsize=6)
    ax.grid(True, alpha=0.3)
    # (b) mirrors: FLIP between the two against camera elevation.
    ax = axes[0, 1]
    sel = [r for r in rows if r["family"] == "mirror" and r["method"] == "stencil" and r["sweep"] == "elevation"]
    ax.plot([r["value"] for r in sel], [r["flip_vs_other"] for r in sel], "o-", color="#9467bd")
    ax.set_xlabel("camera height over the mirror (grazing at the left)")
    ax.set_ylabel("mean FLIP, stencil vs render to texture")
    ax.set_title("mirrors agree at every elevation", fontsize=9)
    ax.grid(True, alpha=0.3)
    # (c) multitexture vs multipass: GPU time, with the error annotated.
    ax = axes[1, 0]
    for method in ("multitexture", "multipass"):
        sel = [r for r in rows if r["family"] == "light map" and r["method"] == method and r["sweep"] == "size"]
        ax.plot([r["pixels"] for r in sel], [r["gpu_ms"] for r in sel], "o-", color=colours[method], label=method)
        for r in sel:
            ax.annotate(f"max {r['max_levels']}/255", (r["pixels"], r["gpu_ms"]), fontsize=6)
    ax.set_xscale("log")
    ax.set_xlabel("output pixels")
    ax.set_ylabel("GPU ms per frame (all passes)")
    ax.set_title("diffuse × light map: multitexture vs multipass emulation", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    # (d) failure region of the emulation, and blending errors.
    ax = axes[1, 1]
    sel = [r for r in rows if r["sweep"] == "second pass subdivisions"]
    ax.plot([r["value"] for r in sel], [r["wrong_pixels"] for r in sel], "o-", color=colours["multipass"], label="multipass: pixels off by > 1/255")
    ax.set_xscale("log", base=2)
    ax.set_xlabel("second pass's plane subdivisions (first pass: 1)")
    ax.set_ylabel("share of pixels")
    ax.set_title("the emulation needs identical geometry in both passes", fontsize=9)
    blend = [r for r in rows if r["family"] == "blend"]
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(True, alpha=0.3)
    # (e) environment maps: GPU time per frame against cube size, error annotated.
    ax = axes[0, 2]
    for source, colour in (("dynamic", "#8c564b"), ("static", "#17becf")):
        sel = [r for r in rows if r["family"] == "environment" and r["method"] == source]
        ax.plot([r["value"] for r in sel], [r["gpu_ms"] for r in sel], "o-", color=colour, label=f"{source} ({'six passes + main' if source == 'dynamic' else 'main only'})")
        for r in sel:
            ax.annotate(f"{100 * r['wrong_pixels']:.0f}% wrong", (r["value"], r["gpu_ms"]), fontsize=6)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("cube face size (texels)")
    ax.set_ylabel("GPU ms per frame (all passes)")
    ax.set_title("environment map: rendered each frame vs six images", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    # (f) environment maps: error against the analytic cube lookup.
    ax = axes[1, 2]
    sel = [r for r in rows if r["family"] == "impostor"]
    ax.plot([r["value"] for r in sel], [r["flip_vs_other"] for r in sel], "o-", color="#e377c2", label="impostor vs the real object")
    ax.set_xlabel("camera angle from the capture direction (degrees)")
    ax.set_ylabel("mean FLIP")
    ax.set_title("dynamic impostor: error as the view moves away", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(True, alpha=0.3)
    note = ("blend equations vs NumPy, largest error per operation: " + ", ".join(f"{r['method']} {r['max_error']:.2g} ({r['value']} eq.)" for r in blend)
            + f". {summary['renderer']}; {summary['frames']} frames × {summary['repeats']} requests per point.")
    fig.tight_layout(rect=(0, figure_note(fig, note), 1, 1))
    fig.savefig(out / "multipass.png")
    plt.close(fig)


def summary_text(summary: dict) -> str:
    lines = []
    for r in summary["rows"]:
        bits = [f"{k}={r[k]:.4g}" if isinstance(r[k], float) else f"{k}={r[k]}" for k in r if k not in ("family", "method", "sweep", "value")]
        lines.append(f"{r['family']:<10} {r['method']:<18} {r['sweep']}={r['value']}: " + ", ".join(bits))
    return "\n".join(lines)

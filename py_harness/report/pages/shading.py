"""The shading page: flat, Gouraud and Phong evaluation of one light model, timed and compared
with the per-pixel evaluation."""

from __future__ import annotations

import numpy as np
from PIL import Image

from ...core import charts, metrics, sheets
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.scenes import fit, load_scene, variant
from ...core.sheets import rgb
from ...families import shading
from ..page import Page, PageSpec
from .common import sweep_chart, time_label, timed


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
    maps, shots, methods = [], [], []
    for r in rows:
        t, lin = imgs[r["label"]]
        emap, fl = metrics.flip(imgs[ref][1], lin, linear=True)
        r["flip"] = fl
        r["psnr"] = metrics.psnr(imgs[ref][1], lin, linear=True)
        caption = f"every sphere {r['label']}: {r['time_ms']:.3f} ms per frame"
        if r["label"] != ref:
            fmap = page.dir / "modes" / f"{r['label']}.flip.png"
            Image.fromarray(metrics.flip_magma(imgs[ref][1], lin, linear=True)).save(fmap)
            methods.append((t.png, caption, fmap, f"{r['label']}: FLIP error map vs per-pixel {ref}, mean {fl:.4f}"))
            maps.append(emap)
        else:
            ref_shot = (t.png, caption)
        shots.append((r["label"], rgb(t.png)))
        page.add_headline(r["label"], fl, f"FLIP vs per-pixel {ref} (same light model)", r["time_ms"], "ms/frame")
    page.comparison(ref_shot, methods)
    page.magnifier(shots, page.dir / "modes" / "magnified.png", err_maps=maps)
    fastest = min(rows, key=lambda r: r["time_ms"])
    measured = ", ".join(f"{r['label']} {r['time_ms']:.3f} ms" for r in rows)
    page.note(f"measured: {measured} per frame "
              f"at {base['output']['width']}×{base['output']['height']} pixels; {fastest['label']} is the fastest here. "
              "Flat and Gouraud evaluate the model per vertex of the tessellated spheres, per-pixel shading per covered "
              "pixel, so which one costs more depends on how many vertices a pixel has.")
    front = charts.error_vs_time(rows, page.dir / "modes" / "chart.png", title="shading: error against time",
                                 time_label=time_label(rows))
    page.figure(page.dir / "modes" / "chart.png", "FLIP against the per-pixel evaluation, against time per frame; "
                                                   f"Pareto front: {', '.join(front)}")
    write_csv(page.dir / "modes" / "shading.csv", rows, ["label", "flip", "psnr", "time_ms", "median_gpu_ms",
                                                           "median_wall_ms"])
    page.data([page.dir / "modes" / "shading.csv"])
    page.note("The per-pixel model is the reference here; the NumPy ground truth covers unlit scenes only.")
    shading_sweeps(page)


def shading_sweeps(page: Page) -> None:
    """Flat and Gouraud against per-pixel shading over the tessellation and the shininess, on a
    specular-only sphere: the highlight error with its failure region, and every image."""
    page.heading("sweeps: where per-vertex and per-triangle shading lose the highlight")
    folder = page.dir / "sweeps"
    summary = shading.run(page.renderer, folder, quick=page.quick)
    thr = summary["threshold"]
    for sw in summary["sweeps"]:
        fails = {m: [x in sw["failures"][m] for x in sw["x"]] for m in sw["curves"]}
        sweep_chart(page, folder / f"{sw['name']}.png", sw["x"], sw["curves"], fails, threshold=thr,
                    title=f"shading: {sw['title']}", xlabel=sw["xlabel"],
                    ylabel="highlight error: Σ|I − I_per-pixel| / Σ I_per-pixel", xlog=True,
                    caption=f"{sw['title']}: flat and Gouraud against per-pixel shading on the same mesh; failing "
                            f"where more than {thr:g} of the highlight's light is misplaced (dashed line).")
        page.note("fails at: " + "; ".join(f"{m}: {', '.join(map(str, xs)) or 'nowhere'}"
                                           for m, xs in sw["failures"].items()) + ". Peak of the highlight relative "
                  "to per-pixel's: " + "; ".join(f"{m}: " + ", ".join(f"{v:.2f}" for v in ps)
                                                  for m, ps in sw["peaks"].items()) + f" (at {', '.join(map(str, sw['x']))}).")
        cells = [[rgb(folder / sw["name"] / str(x) / f"{m}.png") for x in sw["x"]] for m in shading.MODES]
        grid = folder / f"{sw['name']}_images.png"
        sheets.labelled_grid(cells, [f"{m} ({'reference' if m == shading.REFERENCE else 'per ' + ('triangle' if m == 'flat' else 'vertex')})" for m in shading.MODES],
                             [str(x) for x in sw["x"]], grid, title=f"{sw['name']}: {sw['xlabel']}")
        page.figure(grid, f"{sw['name']}: every point's image, the models down, the points across", pixelated=True)
    write_csv(folder / "shading_sweeps.csv", summary["rows"],
              ["sweep", "x", "method", "segments", "shininess", "highlight_error", "peak_ratio", "fails"])
    page.data([folder / "shading_sweeps.csv"])


SPEC = PageSpec(
    "shading", "Shading: flat, Gouraud, Phong", "slides 4–5 (OpenGL lighting refresher)",
    """The Phong light model adds an ambient, a diffuse and a specular term. Where it is evaluated is a separate
        choice: once per triangle (flat: every triangle one colour, facets visible), once per vertex with the colours
        interpolated across the triangle (Gouraud: smooth, but a highlight that falls inside a triangle is smeared or
        lost, since it only exists where a vertex sees it), or per pixel with the normal interpolated (Phong shading).

        The images below switch every sphere to one of the three and compare each with the per-pixel evaluation of
        the same model. Look at the highlight: flat turns it into one bright facet, Gouraud into a blurred patch
        following the triangles, Phong keeps it round; the specular term is what per-vertex evaluation gets wrong,
        the diffuse term it gets nearly right.

        The sweeps drive both into their failure: a coarser sphere (fewer vertices under the highlight) and a higher
        shininess (a narrower highlight) until Gouraud misses the highlight between its vertices and flat shading
        spreads it over whole facets or loses it.""",
    scenes=("shading",), measure=measure_shading, baseline="flat")

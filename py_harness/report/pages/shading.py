"""The shading page: flat, Gouraud and Phong evaluation of one light model, timed and compared
with the per-pixel evaluation."""

from __future__ import annotations

import numpy as np
from PIL import Image

from ...core import charts, metrics
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.scenes import fit, load_scene, variant
from ...core.sheets import rgb
from ..page import Page, PageSpec
from .common import time_label, timed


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
        shots.append((r["label"], rgb(t.png)))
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
                                 time_label=time_label(rows))
    page.figure(page.dir / "modes" / "chart.png", "FLIP against the per-pixel evaluation, against time per frame; "
                                                   f"Pareto front: {', '.join(front)}")
    write_csv(page.dir / "modes" / "shading.csv", rows, ["label", "flip", "psnr", "time_ms", "median_gpu_ms",
                                                           "median_wall_ms"])
    page.data([page.dir / "modes" / "shading.csv"])
    page.note("No stability sweep on this page: the shading models have no parameter that drives them into a "
              "failure region the way a footprint does for a filter. The per-pixel model is the reference here; "
              "the NumPy ground truth covers unlit scenes only.")


SPEC = PageSpec(
    "shading", "Shading: flat, Gouraud, Phong", "slides 4–5 (OpenGL lighting refresher)",
    """The Phong light model adds an ambient, a diffuse and a specular term. Where it is evaluated is a separate
        choice: once per triangle (flat: every triangle one colour, facets visible), once per vertex with the colours
        interpolated across the triangle (Gouraud: smooth, but a highlight that falls inside a triangle is smeared or
        lost, since it only exists where a vertex sees it), or per pixel with the normal interpolated (Phong shading).

        The images below switch every sphere to one of the three and compare each with the per-pixel evaluation of
        the same model. Look at the highlight: flat turns it into one bright facet, Gouraud into a blurred patch
        following the triangles, Phong keeps it round; the specular term is what per-vertex evaluation gets wrong,
        the diffuse term it gets nearly right.""",
    scenes=("shading",), measure=measure_shading, baseline="flat")

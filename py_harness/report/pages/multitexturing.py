"""The multitexturing page: diffuse × light map in one pass and by its multipass emulation,
the emulation's failure region, the light-map bakes' noise, their exact check under a point
light, and the light map drawn against one premultiplied texture."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image

from ...core import charts, metrics
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.sheets import rgb, srgb_png
from ...core.timing import render_timed
from ...families import bake
from ...families.multipass import scenes as mp
from ..page import Page, PageSpec
from .common import analytic_sweep, bake_noise, chart_data, linear_of, multipass_chart, timed

# Failure threshold of the analytic check: the error a reader would see as wrong light.
# Relative RMSE of the bilinearly read atlas against the exact irradiance; measured
# 0.136 / 0.071 / 0.050 / 0.029 at 24² / 48² / 96² / 192² (4×4 floor, 2026-12-13).
LIGHT_MAP_RMSE = 0.05


def light_map_analytic(page: Page) -> None:
    """The floor under a point light (with a box's shadow), baked at rising atlas sizes and read
    bilinearly, as a renderer draws a light map, against the exact irradiance on a fine grid."""
    page.heading("measured against the exact light: a floor under a point light")
    page.para("The bake without bounces has no Monte Carlo noise: at each texel centre it is the exact direct "
              "light (written, not measured in this run: an earlier measurement found |error| below 2e-7 where no shadow edge crosses the texel). What a light map gets "
              "wrong is between the texels: read bilinearly, a coarse atlas blurs the shadow's edge and the bright "
              "spot under the light. The sweep reads the atlas at 200×200 points of the floor and compares them "
              "with the irradiance I·cosθ/(c + l·d + q·d²), zero where the segment to the light meets the box.")
    page.scene_json(Path("plane_under_point_light.json"), json.dumps(bake.plane_under_point_light(), indent=1),
                    title="the analytic scene (py_harness/families/bake.py)")
    sizes = [16, 48, 128] if page.quick else [16, 32, 64, 128, 256]
    q = bake.floor_points(100 if page.quick else 200)
    want = bake.direct_light(q)

    def measure(info, maps):
        floor = next(c for c in info["charts"] if c["object"] == 0)
        got = bake.atlas_lookup(maps["light_map"], info, floor, q)[..., 0]
        return np.sqrt(np.mean((got - want) ** 2)) / want.mean()

    analytic_sweep(page, key="light_map_size", values=sizes, scene_of=bake.plane_under_point_light,
                    measure=measure, threshold=LIGHT_MAP_RMSE, xlabel="atlas side (texels, log scale)",
                    ylabel="relative RMSE vs the exact irradiance", title="light map resolution",
                    group="exact direct light, by atlas size", metric="relative RMSE vs the exact irradiance "
                    "(atlas read bilinearly)", label_of=lambda s: f"atlas {s}²", cost_of=lambda s, secs: s * s,
                    cost_unit="texels", image_kind="light_map")


def drawn_light_maps(page: Page, rows: Sequence[Mapping], out: Path) -> None:
    """The lecture's comparison drawn (``chart multipass``'s :mod:`py_harness.families.light_maps`, from the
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


def measure_multitexturing(page: Page) -> None:
    """diffuse × light map in one pass (combiner stages) and by its multipass emulation, against
    the product of the two textures rendered alone; the emulation's failure region from
    ``chart multipass``; then the light map bakes and their exact check."""
    import copy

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
        factors.append(linear_of(render_timed(page.renderer, sc, base_dir=SCENES_DIR, workdir=folder, name=f"factor{k}")))
    ref = factors[0] * factors[1]
    ref[..., 3] = 1.0
    ref8 = srgb_png(ref, folder / "reference.png")
    items, shots, maps, crow = [(folder / "reference.png", "reference: texture0 × texture1, each drawn alone")], \
        [("reference", ref8)], [], []
    for label, sc in (("multitexture (1 pass)", multi), ("multipass emulation (2 passes)", passes)):
        t = timed(page, sc, base_dir=SCENES_DIR, workdir=folder, name=label.split()[0])
        lin = linear_of(t)
        emap, fl = metrics.flip(ref, lin, linear=True)
        levels = int(np.abs(rgb(t.png).astype(int) - ref8.astype(int)).max())
        fmap = folder / f"{label.split()[0]}.flip.png"
        Image.fromarray(metrics.flip_magma(ref, lin, linear=True)).save(fmap)
        items += [(t.png, f"{label}: FLIP {fl:.4f}, largest difference {levels}/255, {t.time_ms:.3f} ms"),
                  (fmap, f"{label}: FLIP error map")]
        shots.append((label, rgb(t.png)))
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
    write_csv(folder / "light_map.csv", crow, ["label", "flip", "max_levels", "time_ms", "passes"])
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
    chart_data(page, out)
    bake_noise(page, "light_map")
    light_map_analytic(page)
    drawn_light_maps(page, rows, out)


SPEC = PageSpec(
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
    measure=measure_multitexturing, baseline="multitexture (1 pass)", splits=True)

"""The filtering page: ``chart filtering`` on every filtering scene and the stability sweeps."""

from __future__ import annotations

import shutil

import numpy as np

from ...core.paths import SCENES_DIR
from ...families.filtering import chart as filtering_chart
from ...families.filtering import sweeps
from ..page import Page, PageSpec
from .common import QUICK_FILTERING, geomean, method_gallery, sweep_figures


def measure_filtering(page: Page) -> None:
    """``chart filtering`` (every method on every scenes/filtering scene) and the stability sweeps."""
    out = page.dir / "chart"
    labels = QUICK_FILTERING if page.quick else None
    opts = filtering_chart.Options.make(out, page.quick, methods=labels)
    summary = filtering_chart.run(opts, renderer=page.renderer, executor=page.ctx.executor)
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
                          geomean(d["times"]), "ms/frame (geometric mean)")
    page.heading("stability sweeps: each method driven into the region where it fails")
    sw_out = page.dir / "sweeps"
    sw = sweeps.run(sw_out, quick=page.quick, method_labels=labels, renderer=page.renderer,
                    executor=page.ctx.executor)
    sweep_figures(page, sw, sw_out, gifs=("view_angle", "scale"))
    page.data([sw_out / "sweeps.csv", sw_out / "sweeps.json"])


SPEC = PageSpec(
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
    scenes=("filtering/*_side_by_side.json",), requires=("filtering",), chart="filtering", measure=measure_filtering,
    baseline="trilinear", splits=True)

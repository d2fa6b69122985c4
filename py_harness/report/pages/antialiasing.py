"""The antialiasing page: ``chart antialiasing`` with its edge-angle and line-width sweeps."""

from __future__ import annotations

import numpy as np

from ...families import antialiasing
from ..page import Page, PageSpec
from .common import geomean, method_gallery


def measure_antialiasing(page: Page) -> None:
    """``chart antialiasing`` (every method on every scenes/antialiasing scene against 8×8
    supersampling) with its edge-angle and line-width sweeps."""
    out = page.dir / "chart"
    opts = antialiasing.Options.make(out, page.quick, sweeps=True)
    summary = antialiasing.run(opts, renderer=page.renderer, executor=page.ctx.executor)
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
    morph = summary["morphological"]
    if morph:
        page.heading("SMAA at its presets and MLAA: the reference against the compact filter")
        page.para("""Both are morphological: they find luma edges in the finished image and blend each pixel with
            the neighbour across an edge by the share of the pixel the revectorised silhouette gives it. smaa is the
            reference SMAA 1× (SMAA.hlsl through the vendored smaa crate) at each of SMAA.hlsl's presets: the share
            is read from the precomputed area texture and edge ends are found with the search texture; smaa-low
            (luma threshold 0.15, 4 search steps) and smaa-medium (0.1, 8 steps) have no diagonal or corner
            patterns, smaa (high: 0.1, 16 steps, 8 diagonal) and smaa-ultra (0.05, 32 steps, 16 diagonal) have both
            (corner rounding 25%). faint_edges, long_edges and diagonal_edges show each setting: the threshold
            (squares 0.08, 0.12 and 0.2 above the background's luma), the search's reach (staircases of 72- and
            29-pixel steps) and the diagonal patterns (30°, 40°, 45°). mlaa is footprint's compact filter: the same
            three passes, but the share is integrated in closed form for orthogonal L, Z and U shapes only (no
            diagonal or corner patterns) and kept in 16-bit weights. The table says, per scene, whether each removes
            edge error (FLIP below none's; pixels no edge touches are the same in all of them).""")
        page.table(["scene", "none", *antialiasing.MORPHOLOGICAL, *(f"{k} better than none" for k in antialiasing.MORPHOLOGICAL)],
                   [[r["scene"], r["none"], *(r.get(k) for k in antialiasing.MORPHOLOGICAL),
                     *(r.get(f"{k}_improves") for k in antialiasing.MORPHOLOGICAL)] for r in morph],
                   caption="FLIP against 8×8 supersampling")
        worse = {k: [r["scene"] for r in morph if r.get(f"{k}_improves") is False] for k in antialiasing.MORPHOLOGICAL}
        for k, scenes in worse.items():
            if scenes:
                page.note(f"{k} does not improve on no antialiasing on: {', '.join(scenes)}")
    page.data([out / "antialiasing.csv", out / "antialiasing.json"])
    for lab, d in sorted(per_method.items(), key=lambda kv: np.mean(kv[1]["flips"])):
        page.add_headline(lab, float(np.mean(d["flips"])), f"FLIP vs 8×8 supersampling, mean over {len(d['flips'])} "
                                                           "scenes", geomean(d["times"]), "ms/frame (geometric mean)")
    if summary["sweeps"]:
        page.heading("sweeps: edge angle and line width")
    for sw in summary["sweeps"]:
        page.figure(out / f"sweep_{sw['sweep']}.png", f"{sw['sweep'].replace('_', ' ')}: × marks where a method fails "
                                                      "(removes too little of no antialiasing's error)")
        fails = {k: v for k, v in sw["fails"].items() if v}
        if fails:
            page.note("fails at: " + "; ".join(f"{k}: {', '.join(map(str, v))}" for k, v in fails.items()))


SPEC = PageSpec(
    "antialiasing", "Antialiasing: supersampling, MSAA, post-process", "slide 32 (full-scene antialiasing)",
    """Texture filtering removes aliasing inside a surface; geometry edges alias too. Supersampling renders more
        samples per pixel and averages them; multisampling (MSAA) keeps several coverage and depth samples per pixel
        but runs the shader once; morphological methods (FXAA, the compact MLAA, the reference SMAA) find edges in the finished image and blend
        across them.""",
    requires=("antialiasing",), chart="antialiasing", measure=measure_antialiasing, baseline="none",
    splits=True)

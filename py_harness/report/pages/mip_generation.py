"""The mip-generation page: ``bench mipgen`` (GPU against CPU generation), each kernel and
generator's chain read on a tilted plane against the NumPy ground truth, and the kernels'
failure sweep over the minification ratio (``mipgen.sweep``)."""

from __future__ import annotations

import numpy as np
from PIL import Image

from ...core import charts, metrics
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.scenes import fit, load_scene, variant
from ...core.sheets import rgb, srgb_png
from ...core.timing import render_timed
from ...families import mipgen
from ...oracles import ground_truth
from ..page import Page, PageSpec
from .common import sweep_chart


def measure_mipgen(page: Page) -> None:
    """``bench mipgen`` (GPU against CPU generation) and, per kernel and generator, a tilted
    gravel plane read through the chain, against the NumPy ground truth."""
    out = page.dir / "bench"
    sizes = [256, 512] if page.quick else None
    res = mipgen.run(out, quick=page.quick, renderer=page.renderer, sizes=sizes)
    rows = res["rows"]
    page.heading("GPU against CPU generation of the whole chain")
    page.table(["size", "kernel", "levels", "GPU wall ms", "GPU pass ms", "CPU ms", "CPU/GPU"],
               [[f"{r['side']}²", r["kernel"], r["levels"], r["gpu_wall_ms"], r["gpu_pass_ms"], r["cpu_wall_ms"],
                 r["cpu_over_gpu"]] for r in rows], caption=f"median of {res['repeats']} per case")
    sides = sorted({r["side"] for r in rows})
    curves = {}
    for k in mipgen.KERNELS:
        for meth in mipgen.METHODS:
            curves[f"{meth} {k}"] = [next(r[f"{meth}_wall_ms"] for r in rows if r["side"] == s and r["kernel"] == k)
                                     for s in sides]
    charts.error_curves(sides, curves, out / "mipgen_sizes.png", title="mip generation time against texture size",
                        xlabel="texture side (texels, log scale)", ylabel="median wall time (ms, log scale)",
                        xlog=True, ylog=True, families={c: ("shader" if c.startswith("gpu") else "hardware")
                                                        for c in curves})
    page.figure(out / "mipgen_sizes.png", "time to make the whole chain against texture size (GPU: compute "
                                          "passes on lavapipe, i.e. the same CPU; CPU: image::mips::mip_chain)")
    write_csv(out / "mipgen.csv", [{k: v for k, v in r.items() if k != "runs"} for r in rows],
               ["side", "kernel", "levels", "gpu_wall_ms", "gpu_pass_ms", "cpu_wall_ms", "cpu_over_gpu"])
    page.data([out / "mipgen.csv", out / "mipgen.json"])

    page.heading("what the chain does to a minified texture")
    path = SCENES_DIR / "filtering" / "gravel_plane.json"
    scene = fit(load_scene(path), 96 if page.quick else 256)
    page.scene_json(path)
    gt = ground_truth.cached_render(scene, base_dir=path.parent, cache_dir=page.ctx.out / ".cache",
                                    k=page.ctx.gt_samples)
    gt8 = srgb_png(gt, out / "ground_truth.png")
    largest = max(sides)
    shots, maps, items, chart_rows = [("ground truth", gt8)], [], [(out / "ground_truth.png", "ground truth")], []
    tex = next(iter(scene["textures"]))
    for k in page.ctx.vocab.get("mip_kernel", mipgen.KERNELS):
        for meth in page.ctx.vocab.get("mip_generation", mipgen.METHODS):
            label = f"{meth} {k}"
            sc = variant(scene, {f"/textures/{tex}/mip_kernel": k, f"/textures/{tex}/mip_generation": meth})
            t = render_timed(page.renderer, sc, base_dir=path.parent, workdir=out, name=label.replace(" ", "_"),
                             frames=1)
            lin = np.nan_to_num(t.linear.astype(np.float64), nan=0.0)
            emap, fl = metrics.flip(gt, lin, linear=True)
            fmap = out / f"{label.replace(' ', '_')}.flip.png"
            Image.fromarray(metrics.flip_magma(gt, lin, linear=True)).save(fmap)
            items += [(t.png, f"{label}: FLIP {fl:.4f}"), (fmap, f"{label}: error map")]
            shots.append((label, rgb(t.png)))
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
    mipgen_sweep(page)


def mipgen_sweep(page: Page) -> None:
    """Each kernel's chain over the minification ratio on a high-frequency, non-power-of-two
    texture, against the exact box filter of each pixel's footprint, failure region marked."""
    page.heading("sweep: the minification ratio on a high-frequency, non-power-of-two texture")
    out = page.dir / "sweep"
    out.mkdir(parents=True, exist_ok=True)
    kernels = page.ctx.vocab.get("mip_kernel", mipgen.KERNELS)
    rows = mipgen.sweep(page.renderer, quick=page.quick, kernels=kernels)
    ratios = sorted({r["ratio"] for r in rows})
    at = {(r["kernel"], r["ratio"]): r for r in rows}
    curves = {k: [at[k, x]["rmse"] for x in ratios] for k in kernels}
    fails = {k: [at[k, x]["fails"] for x in ratios] for k in kernels}
    sweep_chart(page, out / "mipgen_sweep.png", ratios, curves, fails, threshold=mipgen.SWEEP_FAIL_RMSE,
                title="mip generation: error against the minification ratio",
                xlabel="texels per pixel along each axis (log scale)", ylabel="linear RMSE against the exact box filter",
                xlog=True,
                caption=f"a one-texel grid every 3 texels on a {mipgen.SWEEP_SIDE}² texture (odd sides at every level), "
                        "read by a trilinear sampler from each kernel's GPU chain, against the exact box filter of each "
                        f"pixel's footprint (NumPy); failing above RMSE {mipgen.SWEEP_FAIL_RMSE:g} (dashed line). The "
                        "error is the chain's as trilinear reads it: the kernel, the blend of two levels and the "
                        "isotropic footprint together.")
    page.note("fails at: " + "; ".join(f"{k}: {', '.join(f'{x:g}' for x, f in zip(ratios, fails[k]) if f) or 'nowhere'}"
                                       for k in kernels) + ".")
    write_csv(out / "mipgen_sweep.csv", rows, ["method", "kernel", "ratio", "rmse", "fails"])
    page.data([out / "mipgen_sweep.csv"])

SPEC = PageSpec(
    "mip-generation", "Mip generation: box and Lanczos, GPU and CPU", "slides 17–19 (MIP mapping)",
    """Every mip level is the level above filtered and downsampled by two, down to one texel. The classic choice
        is the 2×2 box (the mean of four texels); a wider kernel such as Lanczos-3 keeps more contrast in the lower
        levels at the price of a little ringing. footprint makes the chain either on the CPU (the reference) or in a
        compute pass on the GPU.

        The table and chart give the time to make a whole chain; the images read the chain through a trilinear
        sampler on a tilted plane and compare it with the ground truth: look at the far gravel, where the lower
        levels are read, for how much contrast each kernel keeps. The GPU's and the CPU's chains of one kernel are
        meant to be the same texels, so their rows should agree.""",
    scenes=("mip_generation",), requires=("filtering",), measure=measure_mipgen, baseline="cpu box")

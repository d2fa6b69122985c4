"""The compression page: ``chart compression``, footprint's BC1 encoders against etcpak and
quicktex."""

from __future__ import annotations

from ...core.cluster import Task
from ...core.results import write_csv
from ...families.compression import chart as cc
from ...families.compression import sweep as cs
from ..page import Page, PageSpec
from .common import sweep_chart


def measure_compression(page: Page) -> None:
    """``chart compression``: footprint's BC1 encoders against etcpak and quicktex."""
    out = page.dir / "chart"
    names = ["astronaut", "coffee"] if page.quick else cc.PHOTOS
    levels = [0, 10] if page.quick else cc.QUICKTEX_LEVELS
    pairs = [p for p in cc.CROP_PAIRS if p[0] == "fast"] if page.quick else cc.CROP_PAIRS
    summaries, crops = cc.run(out, names, 0.05 if page.quick else 0.3, levels, gpu=True, crop_pairs=pairs,
                              executor=page.ctx.executor, renderer=page.renderer)
    page.heading("BC1 encoders: quality against speed")
    page.figure(out / "compression.png", "PSNR of the specification's decode against encode speed (one thread; "
                                         "hollow: all cores), Pareto front dashed")
    page.figure(out / "compression_error_maps.png", "|decoded − original| × 8 on a crop, per encoder")
    page.table(["encoder", "PSNR dB (spec decode)", "PSNR dB (GPU decode)", "MPix/s 1 thread", "MPix/s all cores",
                "Pareto"], [[s.encoder, s.mean_psnr_spec_db, s.mean_psnr_gpu_db, s.median_one_thread_cpu_mpix_s,
                             s.median_all_cores_wall_best_mpix_s, s.pareto] for s in summaries],
               caption=f"photos: {', '.join(names)}")
    page.table(["footprint", "rgbcx level", "crops", "mean dB footprint", "mean dB rgbcx", "share of crops won",
                "worst margin dB", "worst crop"],
               [[c.mode, c.level, c.crops, c.mean_footprint_db, c.mean_rgbcx_db, c.share_won, c.worst_margin_db, c.worst_crop]
                for c in crops],
               caption=f"every {cc.CROP}² tile of scikit-image's colour photos ({', '.join(cc.COLOUR_PHOTOS)}): "
                       "each mode against the rgbcx level it is set against")
    page.data([out / "compression.csv", out / "compression.json"])
    for s in summaries:
        page.add_headline(s.encoder, s.mean_psnr_spec_db, f"PSNR dB vs the photo (higher is better), mean of {len(names)}",
                          1.0 / s.median_one_thread_cpu_mpix_s, "s/MPix, one thread")
    page.heading("failure sweep: blocks that leave the one line of colours BC1 can store")
    sweep, = page.run_tasks([Task("py_harness.families.compression.sweep:sweep_task", {}, label="compression sweep")])
    folder = page.dir / "sweep"
    folder.mkdir(parents=True, exist_ok=True)
    for name, (xs, _, label) in cs.SWEEPS.items():
        got = sweep[name]
        sweep_chart(page, folder / f"{name}.png", got["x"], got["curves"], got["fails"],
                    threshold=sweep["threshold"], title=f"BC1: RGB RMSE against {label}", xlabel=label,
                    ylabel="RGB RMSE (8-bit levels, the specification's decode)",
                    caption=f"{cs.SIDE}² synthetic texels (seed {cs.SEED}), every encoder; failing above "
                            f"{sweep['threshold']:g} levels (PSNR 30 dB).")
        write_csv(folder / f"{name}.csv", [{"x": x, **{e: c[i] for e, c in got["curves"].items()}}
                                                   for i, x in enumerate(got["x"])], ["x", *got["curves"]])
        page.data([folder / f"{name}.csv"])


SPEC = PageSpec(
    "compression", "Texture compression: BC1 (S3TC/DXT1)", "slide 72 (texture compression)",
    """BC1 stores each 4×4 block of texels as two 16-bit colours (5 bits red, 6 green, 5 blue) and a 2-bit index
        per texel choosing one of four colours on the line between them: 8:1 against RGBA8 (6:1 against RGB8). The
        decoder is fixed; the encoder decides the quality by how well it picks the two end points.

        The chart sets footprint's two encoders against etcpak and quicktex (a port of rgbcx) on real photos;
        the error maps show blocks whose texels do not lie near one line in colour space. The rendered scene samples
        the same photo uncompressed and through both encoders, and the GPU decodes the blocks itself.""",
    scenes=("compression",), measure=measure_compression, baseline="etcpak", splits=True)

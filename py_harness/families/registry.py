"""The families with a ``python -m py_harness chart <what>`` command: their names, the
command's flags, and running one (for the command line and for the report's pages that show a
chart's outputs)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.paths import REPO_ROOT

CHARTS = ("filtering", "filtering-sweeps", "compression", "antialiasing", "multipass", "projection")


def broken_images(summary: dict) -> bool:
    """Whether a chart's summary has images with NaN/Inf or failed renders (said on stderr)."""
    bad = [m for s in summary["scenes"] for m in s["methods"] if m["nan"] or m["inf"]]
    failed = [m for s in summary["scenes"] for m in s["failed"]]
    if bad or failed:
        print(f"{len(bad)} image(s) with NaN/Inf, {len(failed)} failed render(s)", file=sys.stderr)
    return bool(bad or failed)

def chart_commands() -> list[str]:
    """The families ``python -m py_harness chart`` knows (the report's pages look here)."""
    return list(CHARTS)


def add_arguments(cp: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``chart`` command's arguments, added to ``cp``."""
    cp.add_argument("what", choices=list(CHARTS),
                    help="filtering: error-vs-time charts per scene; filtering-sweeps: the stability sweeps; "
                         "compression: BC1 encoders against etcpak and quicktex; "
                         "antialiasing: every antialiasing method against an 8x8 supersampled reference; "
                         "multipass: mirrors, multitexture vs multipass, environment maps, impostors, blending; "
                         "projection: shadow maps, resolution × filter against time and the "
                         "bias/resolution/grazing/near-far sweeps")
    cp.add_argument("--out", type=Path, default=None, help="output folder (default out/charts/<what>)")
    cp.add_argument("--quick", action="store_true", help="filtering, antialiasing, multipass: small images, few samples and frames")
    cp.add_argument("--sweeps", action="store_true",
                    help="with `filtering`: run the stability sweeps too; with `antialiasing --quick`: run its sweeps")
    cp.add_argument("--frames", type=int, default=None, help="filtering, antialiasing, multipass: frames per method (median time)")
    cp.add_argument("--scene", action="append", dest="scenes",
                    help="filtering, antialiasing: only this scene of scenes/<what> (repeatable)")
    cp.add_argument("--method", action="append", dest="methods", help="filtering, antialiasing: only this method label (repeatable)")
    cp.add_argument("--gt-k", type=int, action="append", dest="gt_ks",
                    help="filtering: NumPy ground-truth samples per pixel side (repeatable; the largest is the ground truth)")
    cp.add_argument("--coverage", choices=["pixel", "center"], default=None,
                    help="filtering: box-filter geometry edges in the NumPy ground truth too (pixel, default) or not (center)")
    cp.add_argument("--sweep", action="append", dest="sweep_names", help="filtering-sweeps: only this sweep (repeatable)")
    cp.add_argument("--part", action="append", dest="parts",
                    help="multipass: only this part of the chart (repeatable; a wrong name lists them): its tables, no figure")
    cp.add_argument("--family", action="append", dest="families",
                    help="projection: only this family of measurements (repeatable; a wrong name lists them): its tables, no figure")
    cp.add_argument("--photos", default=None, help="compression: comma-separated scikit-image photos (default: the six)")
    cp.add_argument("--min-time", type=float, default=0.3, help="compression: seconds to time each encoder on each photo")
    cp.add_argument("--levels", default=None, help="compression: comma-separated quicktex levels (default 0,5,10,18)")
    cp.add_argument("--no-gpu", action="store_true", help="compression: skip the GPU's decode")
    return cp


def run_chart(what: str, out: Path, *, quick: bool = False) -> int:
    """``python -m py_harness chart WHAT --out OUT [--quick]`` in this process; its exit code."""
    args = add_arguments(argparse.ArgumentParser()).parse_args(
        [what, "--out", str(out)] + (["--quick"] if quick else []))
    return run(args)


def run(args, executor=None) -> int:
    """The ``chart`` command: the family ``args.what``'s chart with ``args``'s flags. With
    ``executor`` (``--workers``/``--ray``) each chart's renders and measurements are tasks there
    (the filtering sweeps: one task per sweep)."""
    if args.what == "compression":
        from .compression import chart as cc

        names = args.photos.split(",") if args.photos else cc.PHOTOS
        levels = [int(l) for l in args.levels.split(",")] if args.levels else cc.QUICKTEX_LEVELS
        out = (args.out or REPO_ROOT / "out" / "charts").resolve()
        # The quick chart checks fast on the crop set; hq against rgbcx 18 takes half a minute.
        pairs = [p for p in cc.CROP_PAIRS if p[0] == "fast"] if args.quick else cc.CROP_PAIRS
        summaries, crops = cc.run(out, names, args.min_time, levels, gpu=not args.no_gpu, crop_pairs=pairs, executor=executor)
        cc.print_summary(summaries, crops, out)
        return 0
    if args.what == "antialiasing":
        from . import antialiasing

        out = (args.out or REPO_ROOT / "out" / "charts" / "antialiasing").resolve()
        opts = antialiasing.Options.make(out, args.quick, frames=args.frames, scenes=args.scenes, methods=args.methods,
                                         sweeps=True if args.sweeps else None)
        summary = antialiasing.run(opts, executor=executor)
        print(antialiasing.summary_text(summary))
        print(f"\nwrote {out}/<scene>.png, <scene>_methods.png, sweep_<name>.png, antialiasing.csv, antialiasing.json")
        return 1 if broken_images(summary) else 0
    if args.what == "multipass":
        from .multipass import chart as cm

        if set(args.parts or ()) - set(cm.PARTS):
            print(f"--part: no such part of the multipass chart: {', '.join(sorted(set(args.parts) - set(cm.PARTS)))} "
                  f"(parts: {', '.join(cm.PARTS)})", file=sys.stderr)
            return 2

        out = (args.out or REPO_ROOT / "out" / "charts" / "multipass").resolve()
        summary = cm.run(out, quick=args.quick, frames=args.frames, executor=executor, parts=args.parts)
        print(cm.summary_text(summary))
        print(f"\nwrote {out}: {', '.join(sorted(p.name for p in out.iterdir() if not p.name.startswith('.')))}")
        return 0
    if args.what == "projection":
        from . import projection

        if set(args.families or ()) - set(projection.FAMILIES):
            print(f"--family: no such family of the projection chart: "
                  f"{', '.join(sorted(set(args.families) - set(projection.FAMILIES)))} (families: {', '.join(projection.FAMILIES)})",
                  file=sys.stderr)
            return 2

        out = (args.out or REPO_ROOT / "out" / "charts" / "projection").resolve()
        summary = projection.run(out, quick=args.quick, executor=executor, families=args.families)
        print(projection.summary_text(summary))
        print(f"\nwrote {out}: {', '.join(sorted(p.name for p in out.iterdir() if not p.name.startswith('.')))}")
        return 0
    rc = 0
    if args.what == "filtering":
        from .filtering import chart as filtering

        out = (args.out or REPO_ROOT / "out" / "charts" / "filtering").resolve()
        opts = filtering.Options.make(out, args.quick, frames=args.frames, scenes=args.scenes, methods=args.methods,
                                      gt_ks=tuple(args.gt_ks) if args.gt_ks else None, coverage=args.coverage)
        summary = filtering.run(opts, executor=executor)
        print(filtering.summary_text(summary))
        print(f"\nwrote {out}/<scene>.png, <scene>_methods.png, filtering.csv, filtering.json")
        if broken_images(summary):
            rc = 1
    if args.what == "filtering-sweeps" or (args.what == "filtering" and args.sweeps):
        from .filtering import sweeps

        out = (args.out if args.what == "filtering-sweeps" and args.out else REPO_ROOT / "out" / "charts" / "filtering-sweeps").resolve()
        summary = sweeps.run(out, quick=args.quick, names=args.sweep_names, method_labels=args.methods, executor=executor)
        print(sweeps.summary_text(summary))
        print(f"\nwrote {out}/<sweep>.png, sweeps.csv, sweeps.json")
        if summary["violations"]:
            rc = 1
    return rc

"""Command line of the harness: ``python -m py_harness showcase [--out out/showcase]``,
``python -m py_harness chart compression|filtering|multipass [--out out/charts]``,
``python -m py_harness chart antialiasing [--quick]``,
``python -m py_harness report [--out out/report] [--quick]`` and
``python -m py_harness check SCENES_DIR --refs REFS_DIR [--bless] [--junit OUT.xml] [--html OUT_DIR]
[--metric flip|psnr|max] [--tolerance FILE]``."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from .check import golden
from .core import cluster
from .core.paths import REPO_ROOT, SCENES_DIR
from .families import registry


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m py_harness", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sc = sub.add_parser("showcase", help="render every scene into PNGs, a contact sheet and index.html")
    sc.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "showcase")
    sc.add_argument("--scenes", type=Path, default=SCENES_DIR, help="folder of scenes (default scenes/)")
    sc.add_argument("-v", "--verbose", action="store_true", help="stream the renderer's output")
    bp = sub.add_parser("bench", help="cold start, warm frames and scaling against the bare driver; "
                                          "`bench mipgen`: GPU against CPU mip generation")
    bp.add_argument("what", nargs="?", choices=["frames", "mipgen", "scale", "texture_types", "gltf"], default="frames",
                    help="frames (default): the renderer against the bare driver; mipgen: mip generation; "
                         "scale: throughput of a batch of render tasks on 1 and 2 Ray workers and a simulated "
                         "multi-node cluster; texture_types: 1D and 3D textures, their sweeps and 3D against 2D; "
                         "gltf: import time and memory of a 10⁶-triangle glTF against its render")
    bp.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "bench")
    bp.add_argument("--frames", type=int, default=30, help="frames per warm measurement (median)")
    bp.add_argument("--quick", action="store_true", help="fewer scenes, sizes and repeats")
    bp.add_argument("--tasks", type=int, default=200, help="scale: render tasks in the batch")
    bp.add_argument("--side", type=int, default=64, help="scale: the batch's image side in pixels (64: a sweep's variant)")
    bp.add_argument("--report-json", type=Path, default=REPO_ROOT / "out" / "report" / "report.json",
                    help="scale: the report run whose page times the model of the report uses")
    an = sub.add_parser("animate", help="render a texture animation (render --frames) into a GIF and a contact sheet")
    an.add_argument("scene", type=Path, help="scene file, e.g. scenes/texgen/conveyor_belt.json")
    an.add_argument("--frames", type=int, default=12)
    an.add_argument("--fps", type=float, default=6.0)
    an.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "animation")
    cluster.add_arguments(registry.add_arguments(sub.add_parser(
        "chart", help="measure a family of methods: quality against cost, and stability sweeps")))
    sw = sub.add_parser("sweep", help="methods over a grid of scene variants (JSON pointers into a base scene), "
                                      "scored against ground truth or a reference method (docs/sweep.md)")
    sw.add_argument("spec", type=Path, help="the sweep's spec, e.g. docs/examples/lod_bias_sweep.json")
    sw.add_argument("--out", type=Path, default=None, help="output folder (default out/sweeps/<spec's stem>)")
    sw.add_argument("--format", choices=["csv", "parquet"], default="csv", help="the table's format")
    cluster.add_arguments(sw)
    rp = sub.add_parser("report", help="the lecture as a static HTML site: every scene family rendered, measured "
                                       "and charted (py_harness/report/)")
    rp.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "report")
    rp.add_argument("--quick", action="store_true", help="small images, few frames, short sweeps (the browser test's)")
    rp.add_argument("--page", action="append", dest="pages", help="only this page (its slug; repeatable)")
    cluster.add_arguments(rp)
    golden.add_arguments(sub.add_parser("check", help="golden images: render every scene under SCENES_DIR and "
                                                      "compare each with REFS_DIR/<relative path>.png (exit 0 pass, "
                                                      "1 fail, 2 bad input)"))
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.cmd == "report":
        from .report import site

        with contextlib.ExitStack() as stack:
            ex = cluster.open_executor(args)
            if ex is not None:
                stack.enter_context(ex)
            return site.main(args.out.resolve(), quick=args.quick, pages=args.pages, executor=ex)
    if args.cmd == "check":
        return golden.run(args)
    if args.cmd == "chart":
        with contextlib.ExitStack() as stack:
            ex = cluster.open_executor(args)
            if ex is not None:
                stack.enter_context(ex)
            return registry.run(args, executor=ex)
    if args.cmd == "sweep":
        from .families import sweep

        try:
            spec = sweep.load_spec(args.spec)
        except sweep.SpecError as e:
            print(e, file=sys.stderr)
            return 2
        out = (args.out or REPO_ROOT / "out" / "sweeps" / args.spec.stem).resolve()
        with contextlib.ExitStack() as stack:
            ex = cluster.open_executor(args)
            if ex is not None:
                stack.enter_context(ex)
            summary = sweep.run(spec, out, executor=ex, fmt=args.format)
        print(f"{summary['rows']} rows, {summary['failed_rows']} failed (the first {len(summary['errors'])} in sweep.json)")
        for e in summary["errors"][:10]:
            print(f"  variant {e['index']} {e['method']}: {e['error']}", file=sys.stderr)
        print(f"wrote {out / summary['table']}, {out / 'sweep.json'}, {out / 'sweep.png'}")
        return 1 if summary["failed_rows"] else 0
    if args.cmd == "bench" and args.what == "scale":
        from .families import bench_scale
        from .report import pages, site

        result = bench_scale.run(args.out.resolve(), tasks=args.tasks, side=args.side, quick=args.quick, report_json=args.report_json,
                                 report_groups=site.page_groups(pages.PAGES),
                                 split_pages=[s.slug for s in pages.PAGES if s.splits])
        print(bench_scale.summary(result))
        print(f"\nwrote {args.out / 'scale.json'}")
        return 0
    if args.cmd == "animate":
        from .families import texgen

        gif, sheet = texgen.run(args.scene.resolve(), args.out.resolve(), args.frames, args.fps)
        print(f"wrote {gif} and {sheet}")
        return 0
    if args.cmd == "showcase":
        from .report import showcase

        return showcase.run(args.out.resolve(), args.scenes.resolve(), args.verbose)
    if args.cmd == "bench" and args.what == "texture_types":
        from .families import texture_types

        result = texture_types.run(args.out.resolve(), quick=args.quick)
        print(texture_types.summary(result))
        print(f"\nwrote {args.out / 'texture_types.json'}, {args.out / 'texture_types_1d.png'}, "
              f"{args.out / 'texture_types_3d.png'}")
        return 0
    if args.cmd == "bench" and args.what == "gltf":
        from .families import bench_gltf

        result = bench_gltf.run(args.out.resolve(), quick=args.quick)
        print(bench_gltf.summary(result))
        print(f"\nwrote {args.out / 'gltf_import.json'}")
        return 0
    if args.cmd == "bench" and args.what == "mipgen":
        from .families import mipgen

        result = mipgen.run(args.out.resolve(), quick=args.quick)
        print(mipgen.summary(result))
        print(f"\nwrote {args.out / 'mipgen.json'}")
        return 0
    if args.cmd == "bench":
        from .families import bench

        result = bench.run(args.out.resolve(), frames=args.frames, quick=args.quick)
        print(bench.summary(result))
        print(f"\nwrote {args.out / 'bench.json'}, {args.out / 'scaling.csv'}, {args.out / 'bench.png'}")
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())

"""Command line of the harness: ``python -m py_harness showcase [--out out/showcase]``,
``python -m py_harness chart compression|filtering|multipass [--out out/charts]``,
``python -m py_harness chart antialiasing [--quick]`` and
``python -m py_harness report [--out out/report] [--quick]``."""

from __future__ import annotations

import argparse
import html
import json
import statistics
import sys
import time
import traceback
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from tqdm import tqdm

from .paths import REPO_ROOT, SCENES_DIR
from .renderer import RenderError, Renderer
from .scenes import list_scenes, scene_id

def _contact_sheet(entries: list[dict], path: Path, thumb: int = 160, cols: int = 5) -> None:
    """Thumbnails in a grid, each labelled with its scene id (failures drawn as a red box)."""
    font = ImageFont.load_default()
    label_h = 28
    pad = 8
    n = max(len(entries), 1)
    cols = max(1, min(cols, n))
    rows = (n + cols - 1) // cols
    cell_w, cell_h = thumb + pad, thumb + label_h + pad
    sheet = Image.new("RGB", (cols * cell_w + pad, rows * cell_h + pad), (32, 32, 32))
    draw = ImageDraw.Draw(sheet)
    for k, e in enumerate(entries):
        x0 = pad + (k % cols) * cell_w
        y0 = pad + (k // cols) * cell_h
        if e.get("png"):
            with Image.open(e["png_abs"]) as im:
                im = im.convert("RGBA")
                im.thumbnail((thumb, thumb), Image.Resampling.LANCZOS)
                # transparent pixels over a checkerboard, so alpha is visible
                bg = Image.new("RGBA", im.size, (90, 90, 90, 255))
                cd = ImageDraw.Draw(bg)
                for yy in range(0, im.size[1], 8):
                    for xx in range(0, im.size[0], 8):
                        if (xx // 8 + yy // 8) % 2:
                            cd.rectangle([xx, yy, xx + 7, yy + 7], fill=(140, 140, 140, 255))
                bg.alpha_composite(im)
                ox = x0 + (thumb - im.size[0]) // 2
                oy = y0 + (thumb - im.size[1]) // 2
                sheet.paste(bg.convert("RGB"), (ox, oy))
        else:
            draw.rectangle([x0, y0, x0 + thumb - 1, y0 + thumb - 1], outline=(220, 40, 40), width=3)
            draw.text((x0 + 8, y0 + thumb // 2 - 6), "FAILED", fill=(220, 40, 40), font=font)
        label = e["id"]
        if draw.textlength(label, font=font) > thumb:
            while label and draw.textlength("…" + label, font=font) > thumb:
                label = label[1:]
            label = "…" + label
        draw.text((x0, y0 + thumb + 4), label, fill=(230, 230, 230), font=font)
        if e.get("ms") is not None:
            draw.text((x0, y0 + thumb + 15), f"{e['ms']:.0f} ms", fill=(160, 160, 160), font=font)
    sheet.save(path)


def _index_html(entries: list[dict], out: Path, summary_rows: list[tuple[str, float]]) -> None:
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>footprint showcase</title>",
        "<style>body{font-family:sans-serif;background:#222;color:#ddd}"
        "figure{display:inline-block;margin:8px;vertical-align:top;width:270px}"
        "img{max-width:256px;image-rendering:pixelated;background:#555}"
        "a{color:#9cf}.err{color:#f66;white-space:pre-wrap;font-size:12px}"
        "table{border-collapse:collapse}td,th{padding:2px 8px;border:1px solid #555}</style>",
        "</head><body><h1>footprint showcase</h1>",
        "<p><a href='contact_sheet.png'>contact sheet</a></p>",
        "<h2>median phase cost (ms)</h2><table><tr><th>phase</th><th>median ms</th></tr>",
    ]
    for ph, v in summary_rows:
        parts.append(f"<tr><td>{html.escape(ph)}</td><td>{v:.2f}</td></tr>")
    parts.append("</table><h2>scenes</h2>")
    for e in entries:
        sid = html.escape(e["id"])
        if e.get("png"):
            parts.append(
                f"<figure><a href='{html.escape(e['png'])}'><img src='{html.escape(e['png'])}' alt='{sid}'></a>"
                f"<figcaption>{sid}<br><a href='{html.escape(e['stats'])}'>stats</a>"
                f" · {e['ms']:.0f} ms</figcaption></figure>"
            )
        else:
            parts.append(f"<figure><figcaption>{sid}</figcaption><div class='err'>{html.escape(e['error'])}</div></figure>")
    parts.append("</body></html>")
    (out / "index.html").write_text("\n".join(parts), encoding="utf-8")


def showcase(out: Path, scenes_root: Path, verbose: bool) -> int:
    out.mkdir(parents=True, exist_ok=True)
    files = list_scenes(scenes_root)
    if not files:
        print(f"no scenes under {scenes_root}", file=sys.stderr)
        return 1
    entries: list[dict] = []
    failures: list[tuple[str, str]] = []
    started = time.perf_counter()
    with Renderer(verbose=verbose) as r:
        how = type(r.backend).__name__
        for f in tqdm(files, desc="showcase", unit="scene"):
            sid = scene_id(f, scenes_root)
            wd = out / Path(sid).parent
            e: dict = {"id": sid, "scene": str(f)}
            try:
                res = r.render(f, workdir=wd, name=Path(sid).name)
                e["png_abs"] = res.png_path
                e["png"] = res.png_path.relative_to(out).as_posix()
                e["stats"] = res.stats_path.relative_to(out).as_posix()
                e["ms"] = res.wall_s * 1000.0
                e["phases_ms"] = res.stats.get("phases_ms", {})
                if res.linear_path is not None:
                    res.linear_path.unlink(missing_ok=True)  # large; the PNG and stats are the showcase
                if res.linear is not None and not np.all(np.isfinite(res.linear)):
                    raise ValueError("linear image has non-finite values")
            except RenderError as exc:
                e["error"] = "\n".join(exc.stderr_lines) or str(exc)
                failures.append((sid, e["error"]))
                tqdm.write(f"FAILED {sid} (exit {exc.returncode}):\n  " + "\n  ".join(exc.stderr_lines))
            except Exception as exc:  # keep rendering the rest
                e["error"] = "".join(traceback.format_exception_only(type(exc), exc)).strip()
                failures.append((sid, e["error"]))
                tqdm.write(f"FAILED {sid}: {e['error']}")
            entries.append(e)

    rows = []
    # Phases in the order the renderer ran them (its stats keep that order).
    phases = list(dict.fromkeys(k for e in entries for k in e.get("phases_ms", {})))
    for ph in phases:
        vals = [float(e["phases_ms"][ph]) for e in entries if isinstance(e.get("phases_ms", {}).get(ph), (int, float))]
        if vals:
            rows.append((ph, statistics.median(vals)))
    _contact_sheet(entries, out / "contact_sheet.png")
    _index_html(entries, out, rows)
    (out / "summary.json").write_text(
        json.dumps(
            {
                "scenes": [{k: v for k, v in e.items() if k != "png_abs"} for e in entries],
                "median_phases_ms": dict(rows),
                "failed": [s for s, _ in failures],
            },
            indent=2,
            default=str,
        )
    )

    ok = len(entries) - len(failures)
    wall = time.perf_counter() - started
    print(f"\nrendered {ok}/{len(entries)} scenes into {out} in {wall:.1f} s ({how}, device start included)")
    for e in entries:
        if "ms" in e:
            print(f"  {e['id']:<40} {e['ms']:8.1f} ms")
    print(f"  {out / 'index.html'}\n  {out / 'contact_sheet.png'}")
    if rows:
        print(f"\nmedian phase cost over {ok} scenes:")
        print(f"  {'phase':<10} {'ms':>9}")
        for ph, v in rows:
            print(f"  {ph:<10} {v:>9.2f}")
        print(f"  {'total':<10} {sum(v for _, v in rows):>9.2f}")
    if failures:
        print(f"\n{len(failures)} scene(s) failed:", file=sys.stderr)
        for sid, err in failures:
            print(f"  {sid}: {err.splitlines()[0] if err else ''}", file=sys.stderr)
        return 1
    return 0


def chart(args) -> int:
    if args.what == "compression":
        from . import charts_compression as cc

        names = args.photos.split(",") if args.photos else cc.PHOTOS
        levels = [int(l) for l in args.levels.split(",")] if args.levels else cc.QUICKTEX_LEVELS
        out = (args.out or REPO_ROOT / "out" / "charts").resolve()
        summaries = cc.run(out, names, args.min_time, levels, gpu=not args.no_gpu)
        cc.print_summary(summaries, out)
        return 0
    if args.what == "antialiasing":
        from . import antialiasing

        out = (args.out or REPO_ROOT / "out" / "charts" / "antialiasing").resolve()
        opts = antialiasing.Options.make(out, args.quick, frames=args.frames, scenes=args.scenes, methods=args.methods,
                                         sweeps=True if args.sweeps else None)
        summary = antialiasing.run(opts)
        print(antialiasing.summary_text(summary))
        print(f"\nwrote {out}/<scene>.png, <scene>_methods.png, sweep_<name>.png, antialiasing.csv, antialiasing.json")
        bad = [m for s in summary["scenes"] for m in s["methods"] if m["nan"] or m["inf"]]
        failed = [m for s in summary["scenes"] for m in s["failed"]]
        if bad or failed:
            print(f"{len(bad)} image(s) with NaN/Inf, {len(failed)} failed render(s)", file=sys.stderr)
            return 1
    if args.what == "multipass":
        from . import charts_multipass as cm

        out = (args.out or REPO_ROOT / "out" / "charts" / "multipass").resolve()
        summary = cm.run(out, quick=args.quick, frames=args.frames)
        print(cm.summary_text(summary))
        print(f"\nwrote {out}/multipass.png, multipass_images.png, multipass.csv, multipass.json, light_maps.png, light_maps_images.png, light_maps.csv, light_maps.json")
        return 0
    if args.what == "projection":
        from . import projection

        out = (args.out or REPO_ROOT / "out" / "charts" / "projection").resolve()
        summary = projection.run(out, quick=args.quick)
        print(projection.summary_text(summary))
        print(f"\nwrote {out}/projection.png, projection.csv, projection.json")
        return 0
    rc = 0
    if args.what == "filtering":
        from . import filtering

        out = (args.out or REPO_ROOT / "out" / "charts" / "filtering").resolve()
        opts = filtering.Options.make(out, args.quick, frames=args.frames, scenes=args.scenes, methods=args.methods,
                                      gt_ks=tuple(args.gt_ks) if args.gt_ks else None, coverage=args.coverage)
        summary = filtering.run(opts)
        print(filtering.summary_text(summary))
        print(f"\nwrote {out}/<scene>.png, <scene>_methods.png, filtering.csv, filtering.json")
        bad = [m for s in summary["scenes"] for m in s["methods"] if m["nan"] or m["inf"]]
        failed = [m for s in summary["scenes"] for m in s["failed"]]
        if bad or failed:
            print(f"{len(bad)} image(s) with NaN/Inf, {len(failed)} failed render(s)", file=sys.stderr)
            rc = 1
    if args.what == "filtering-sweeps" or args.sweeps:
        from . import sweeps

        out = (args.out if args.what == "filtering-sweeps" and args.out else REPO_ROOT / "out" / "charts" / "filtering-sweeps").resolve()
        summary = sweeps.run(out, quick=args.quick, names=args.sweep_names, method_labels=args.methods)
        print(sweeps.summary_text(summary))
        print(f"\nwrote {out}/<sweep>.png, sweeps.csv, sweeps.json")
        if summary["violations"]:
            rc = 1
    return rc


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m py_harness", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sc = sub.add_parser("showcase", help="render every scene into PNGs, a contact sheet and index.html")
    sc.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "showcase")
    sc.add_argument("--scenes", type=Path, default=SCENES_DIR, help="folder of scenes (default scenes/)")
    sc.add_argument("-v", "--verbose", action="store_true", help="stream the renderer's output")
    bp = sub.add_parser("bench", help="cold start, warm frames and scaling against the bare driver; "
                                          "`bench mipgen`: GPU against CPU mip generation")
    bp.add_argument("what", nargs="?", choices=["frames", "mipgen"], default="frames",
                    help="frames (default): the renderer against the bare driver; mipgen: mip generation")
    bp.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "bench")
    bp.add_argument("--frames", type=int, default=30, help="frames per warm measurement (median)")
    bp.add_argument("--quick", action="store_true", help="fewer scenes, sizes and repeats")
    an = sub.add_parser("animate", help="render a texture animation (render --frames) into a GIF and a contact sheet")
    an.add_argument("scene", type=Path, help="scene file, e.g. scenes/texgen/conveyor_belt.json")
    an.add_argument("--frames", type=int, default=12)
    an.add_argument("--fps", type=float, default=6.0)
    an.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "animation")
    cp = sub.add_parser("chart", help="measure a family of methods: quality against cost, and stability sweeps")
    cp.add_argument("what", choices=["filtering", "filtering-sweeps", "compression", "antialiasing", "multipass", "projection"],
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
    cp.add_argument("--photos", default=None, help="compression: comma-separated scikit-image photos (default: the six)")
    cp.add_argument("--min-time", type=float, default=0.3, help="compression: seconds to time each encoder on each photo")
    cp.add_argument("--levels", default=None, help="compression: comma-separated quicktex levels (default 0,5,10,18)")
    cp.add_argument("--no-gpu", action="store_true", help="compression: skip the GPU's decode")
    rp = sub.add_parser("report", help="the lecture as a static HTML site: every scene family rendered, measured "
                                       "and charted (py_harness/report.py)")
    rp.add_argument("--out", type=Path, default=REPO_ROOT / "out" / "report")
    rp.add_argument("--quick", action="store_true", help="small images, few frames, short sweeps (the browser test's)")
    rp.add_argument("--page", action="append", dest="pages", help="only this page (its slug; repeatable)")
    return ap


def chart_commands() -> list[str]:
    """The families ``python -m py_harness chart`` knows (the report's pages look here)."""
    ap = build_parser()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    what = next(a for a in sub.choices["chart"]._actions if a.dest == "what")
    return list(what.choices)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.cmd == "report":
        from . import report

        return report.main(args.out.resolve(), quick=args.quick, pages=args.pages)
    if args.cmd == "chart":
        return chart(args)
    if args.cmd == "animate":
        from . import animation

        gif, sheet = animation.run(args.scene.resolve(), args.out.resolve(), args.frames, args.fps)
        print(f"wrote {gif} and {sheet}")
        return 0
    if args.cmd == "showcase":
        return showcase(args.out.resolve(), args.scenes.resolve(), args.verbose)
    if args.cmd == "bench" and args.what == "mipgen":
        from . import bench_mipgen

        result = bench_mipgen.run(args.out.resolve(), quick=args.quick)
        print(bench_mipgen.summary(result))
        print(f"\nwrote {args.out / 'mipgen.json'}")
        return 0
    if args.cmd == "bench":
        from . import bench

        result = bench.run(args.out.resolve(), frames=args.frames, quick=args.quick)
        print(bench.summary(result))
        print(f"\nwrote {args.out / 'bench.json'}, {args.out / 'scaling.csv'}, {args.out / 'bench.png'}")
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())

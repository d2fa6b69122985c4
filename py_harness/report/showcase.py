"""``python -m py_harness showcase``: every scene rendered through the service into PNGs, a
contact sheet, ``index.html`` and ``summary.json``, with the median cost of each phase."""

from __future__ import annotations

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

from ..core.renderer import Renderer, RenderError
from ..core.scenes import list_scenes, scene_id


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


def run(out: Path, scenes_root: Path, verbose: bool) -> int:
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

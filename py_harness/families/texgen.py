"""Texture animation sequences: ``footprint render --frames N --fps F`` writes
numbered PNGs; this assembles them into an animated GIF and a contact sheet
(``python -m py_harness animate SCENE``)."""

from __future__ import annotations

import subprocess
from pathlib import Path

from PIL import Image, ImageDraw

from ..core.renderer import find_binary


def render_sequence(scene: Path, out_dir: Path, frames: int, fps: float, binary: Path | None = None) -> list[Path]:
    """The scene's frames 0..N-1 at time + k / fps, as numbered PNGs in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    binary = binary or find_binary()
    stem = scene.stem
    cp = subprocess.run([str(binary), "render", str(scene), "-o", str(out_dir / f"{stem}.png"), "--frames", str(frames), "--fps", str(fps)],
                        capture_output=True, text=True)
    if cp.returncode != 0:
        raise RuntimeError(cp.stderr.strip())
    files = sorted(out_dir.glob(f"{stem}_[0-9][0-9][0-9][0-9].png"))
    if len(files) != frames:
        raise RuntimeError(f"expected {frames} frames, found {len(files)}")
    return files


def assemble(files: list[Path], fps: float, gif: Path, sheet: Path, columns: int = 6) -> None:
    """An animated GIF (looping, 1/fps a frame) and a contact sheet of the frames, labelled."""
    images = [Image.open(f).convert("RGB") for f in files]
    images[0].save(gif, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0, optimize=False)
    w, h = images[0].size
    rows = (len(images) + columns - 1) // columns
    cols = min(columns, len(images))
    board = Image.new("RGB", (cols * w, rows * (h + 14)), (24, 24, 24))
    draw = ImageDraw.Draw(board)
    for k, im in enumerate(images):
        x, y = (k % cols) * w, (k // cols) * (h + 14)
        board.paste(im, (x, y))
        draw.text((x + 3, y + h + 1), f"frame {k}  t = {k / fps:.3f} s", fill=(220, 220, 220))
    board.save(sheet)


def run(scene: Path, out: Path, frames: int, fps: float) -> tuple[Path, Path]:
    files = render_sequence(scene, out / "frames", frames, fps)
    gif, sheet = out / f"{scene.stem}.gif", out / f"{scene.stem}_sheet.png"
    assemble(files, fps, gif, sheet)
    return gif, sheet

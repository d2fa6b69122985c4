"""Image sheets for people to look at: images side by side with the same crop magnified, the
window where error maps are highest, and linear images written as sRGB PNGs."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from . import metrics


def hardest_window(err_maps: Sequence[np.ndarray], size: int) -> tuple[int, int]:
    """(row, col) of the size×size window with the highest mean error over all maps."""
    m = np.mean(np.stack(err_maps), 0)
    h, w = m.shape
    size = min(size, h, w)
    c = np.pad(np.cumsum(np.cumsum(m, 0), 1), ((1, 0), (1, 0)))
    s = c[size:, size:] - c[:-size, size:] - c[size:, :-size] + c[:-size, :-size]
    r, q = np.unravel_index(int(np.argmax(s)), s.shape)
    return int(r), int(q)


def side_by_side(images: Sequence[tuple[str, np.ndarray]], path: Path, *, crop: tuple[int, int, int],
                 magnify: int = 4, thumb: int = 192, cols: int = 6) -> None:
    """A sheet of (label, uint8 RGB image) cells: each the whole image (thumbnail, with the
    crop outlined) above the crop magnified ``magnify``× by nearest neighbour."""
    font = ImageFont.load_default()
    r0, c0, size = crop
    label_h, pad = 14, 6
    h0, w0 = images[0][1].shape[:2] if images else (thumb, thumb)
    thumb_h = max(1, round(thumb * h0 / max(h0, w0)))
    cell_w = max(thumb, size * magnify)
    cell_h = thumb_h + size * magnify + label_h + 2 * pad
    n = len(images)
    cols = max(1, min(cols, n))
    rows = (n + cols - 1) // cols
    sheet = Image.new("RGB", (cols * (cell_w + pad) + pad, rows * cell_h + pad), (28, 28, 28))
    draw = ImageDraw.Draw(sheet)
    for k, (label, img) in enumerate(images):
        x0 = pad + (k % cols) * (cell_w + pad)
        y0 = pad + (k // cols) * cell_h
        im = Image.fromarray(np.ascontiguousarray(img[..., :3]))
        scale = thumb / max(im.size)
        tw, th = max(1, round(im.size[0] * scale)), max(1, round(im.size[1] * scale))
        sheet.paste(im.resize((tw, th), Image.Resampling.LANCZOS), (x0, y0))
        draw.rectangle([x0 + c0 * scale, y0 + r0 * scale, x0 + (c0 + size) * scale, y0 + (r0 + size) * scale],
                       outline=(255, 200, 0))
        cr = im.crop((c0, r0, c0 + size, r0 + size)).resize((size * magnify, size * magnify), Image.Resampling.NEAREST)
        sheet.paste(cr, (x0, y0 + thumb_h + pad))
        draw.text((x0, y0 + thumb_h + pad + size * magnify + 2), label, fill=(235, 235, 235), font=font)
    sheet.save(path)


def srgb_png(lin: np.ndarray, path: Path) -> np.ndarray:
    """Write a linear image as an sRGB PNG; the 8-bit RGB array."""
    img = metrics.linear_to_srgb8(np.nan_to_num(np.asarray(lin, np.float64), nan=0.0))[..., :3]
    img = np.ascontiguousarray(img)
    Image.fromarray(img).save(path)
    return img


def rgb(path: Path) -> np.ndarray:
    """A PNG as an 8-bit RGB array."""
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def labelled_grid(cells: Sequence[Sequence[np.ndarray]], row_labels: Sequence[str], col_labels: Sequence[str],
                  path: Path, *, title: str = "") -> None:
    """A table of uint8 RGB images of one size: a row per ``row_labels`` entry, a column per
    ``col_labels`` entry, each labelled (a sweep's images: methods down, points across)."""
    font = ImageFont.load_default()
    h, w = cells[0][0].shape[:2]
    pad, left, top = 4, 8 + max((int(font.getlength(s)) for s in row_labels), default=0), 30 if title else 16
    sheet = Image.new("RGB", (left + len(col_labels) * (w + pad) + pad, top + len(row_labels) * (h + pad) + pad),
                      (28, 28, 28))
    draw = ImageDraw.Draw(sheet)
    if title:
        draw.text((pad, 2), title, fill=(255, 200, 0), font=font)
    for j, c in enumerate(col_labels):
        draw.text((left + j * (w + pad), top - 14), c, fill=(235, 235, 235), font=font)
    for i, (r, row) in enumerate(zip(row_labels, cells)):
        y = top + i * (h + pad)
        draw.text((pad, y + h // 2 - 6), r, fill=(235, 235, 235), font=font)
        for j, img in enumerate(row):
            sheet.paste(Image.fromarray(np.ascontiguousarray(img[..., :3])), (left + j * (w + pad), y))
    sheet.save(path)

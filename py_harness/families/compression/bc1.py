"""BC1 (DXT1) on the Python side: the specification's decoder in NumPy (independent of the
renderer's Rust one, which the tests compare it with), DDS files, and the
``footprint bc1`` commands.

A block is 8 bytes: colours c0 and c1 (little-endian RGB 5:6:5) and 16 two-bit indices
(texel i = 4·row + column at bits 2i of the following little-endian u32). With c0 > c1 the
palette is a, b, (2a+b)/3, (a+2b)/3; otherwise a, b, (a+b)/2 and transparent black. The
interpolations are exact values rounded to the nearest 8-bit value (halves up).
"""

from __future__ import annotations

import json
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np


def expand565(c: np.ndarray) -> np.ndarray:
    """uint16 colours (any shape) to uint8 RGB (shape + (3,)) by bit replication."""
    c = np.asarray(c, dtype=np.uint16)
    r, g, b = (c >> 11) & 31, (c >> 5) & 63, c & 31
    return np.stack([(r << 3) | (r >> 2), (g << 2) | (g >> 4), (b << 3) | (b >> 2)], axis=-1).astype(np.uint8)


def palettes(c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    """The RGBA palettes (shape + (4, 4), uint8) of endpoint pairs, as the specification
    decodes them."""
    a = expand565(c0).astype(np.int32)
    b = expand565(c1).astype(np.int32)
    four = (np.asarray(c0) > np.asarray(c1))[..., None]
    p = np.zeros(a.shape[:-1] + (4, 4), dtype=np.int32)
    p[..., 0, :3], p[..., 1, :3] = a, b
    p[..., 2, :3] = np.where(four, (2 * a + b + 1) // 3, (a + b + 1) // 2)
    p[..., 3, :3] = np.where(four, (a + 2 * b + 1) // 3, 0)
    p[..., 0:3, 3] = 255
    p[..., 3, 3] = np.where(four[..., 0], 255, 0)
    return p.astype(np.uint8)


def split_blocks(blocks: bytes | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(c0, c1, indices) arrays of a run of 8-byte blocks."""
    raw = np.frombuffer(bytes(blocks), dtype=np.uint8).reshape(-1, 8)
    c0 = raw[:, 0].astype(np.uint16) | (raw[:, 1].astype(np.uint16) << 8)
    c1 = raw[:, 2].astype(np.uint16) | (raw[:, 3].astype(np.uint16) << 8)
    idx = raw[:, 4:8].copy().view("<u4")[:, 0]
    return c0, c1, idx


def decode(blocks: bytes | np.ndarray, width: int, height: int) -> np.ndarray:
    """Decode a width×height level of BC1 blocks (row-major) to uint8 RGBA (H×W×4)."""
    bw, bh = -(-width // 4), -(-height // 4)
    c0, c1, idx = split_blocks(blocks)
    if len(c0) < bw * bh:
        raise ValueError(f"{len(c0)} blocks; a {width}×{height} level needs {bw * bh}")
    c0, c1, idx = c0[: bw * bh], c1[: bw * bh], idx[: bw * bh]
    pal = palettes(c0, c1)  # (n, 4, 4)
    sel = (idx[:, None] >> (2 * np.arange(16, dtype=np.uint32))) & 3  # (n, 16)
    texels = np.take_along_axis(pal, sel[..., None].astype(np.int64), axis=1)  # (n, 16, 4)
    img = texels.reshape(bh, bw, 4, 4, 4).transpose(0, 2, 1, 3, 4).reshape(bh * 4, bw * 4, 4)
    return np.ascontiguousarray(img[:height, :width])


def pad_to_blocks(rgba: np.ndarray) -> np.ndarray:
    """Pad an H×W×4 image to multiples of 4 by repeating its last row and column."""
    h, w = rgba.shape[:2]
    return np.pad(rgba, ((0, -h % 4), (0, -w % 4), (0, 0)), mode="edge")


# --------------------------------------------------------------------------- DDS


@dataclass
class Dds:
    """A BC1 texture: level-0 size and each level's blocks."""

    width: int
    height: int
    levels: list[bytes]


def level_size(width: int, height: int, level: int) -> tuple[int, int]:
    return max(1, width >> level), max(1, height >> level)


def level_bytes(width: int, height: int) -> int:
    return -(-width // 4) * -(-height // 4) * 8


def write_dds(path: Path, width: int, height: int, levels: Sequence[bytes], dxgi_format: int | None = None) -> Path:
    """Write a BC1 DDS file, its bytes built here from Microsoft's DDS specification: the
    classic ``DXT1`` header, or with ``dxgi_format`` (71 ``BC1_UNORM``, 72 ``BC1_UNORM_SRGB``)
    the ``DX10`` FourCC and its 20-byte header; a mip count when there are several levels."""
    mips = len(levels)
    flags = 0x1 | 0x2 | 0x4 | 0x1000 | 0x80000 | (0x20000 if mips > 1 else 0)
    caps = 0x1000 | ((0x8 | 0x400000) if mips > 1 else 0)
    header = struct.pack(
        "<4s7I44x2I4s5I5I", b"DDS ", 124, flags, height, width, level_bytes(width, height), 0, mips,
        32, 0x4, b"DXT1" if dxgi_format is None else b"DX10", 0, 0, 0, 0, 0, caps, 0, 0, 0, 0,
    )
    assert len(header) == 128
    if dxgi_format is not None:
        # DXGI format, resource dimension (3: 2D texture), misc flags, array size, misc flags 2.
        header += struct.pack("<5I", dxgi_format, 3, 0, 1, 0)
    Path(path).write_bytes(header + b"".join(levels))
    return Path(path)


def read_dds(path: Path) -> Dds:
    """Read a BC1 DDS file: the classic ``DXT1`` header or ``DX10`` with ``BC1_UNORM[_SRGB]``."""
    data = Path(path).read_bytes()
    magic, size, flags, height, width, _linear, _depth, mips = struct.unpack_from("<4s7I", data, 0)
    four_cc = data[84:88]
    at = 128
    if four_cc == b"DX10" and struct.unpack_from("<I", data, 128)[0] in (71, 72):
        four_cc, at = b"DXT1", 148
    if magic != b"DDS " or size != 124 or four_cc != b"DXT1":
        raise ValueError(f"{path}: not a BC1 DDS file")
    count = max(1, mips) if flags & 0x20000 or mips > 1 else 1
    levels = []
    for l in range(count):
        n = level_bytes(*level_size(width, height, l))
        levels.append(data[at : at + n])
        at += n
    return Dds(width, height, levels)


# --------------------------------------------------------------------------- the program


def run(binary: Path, args: Sequence[str | Path], **kw) -> subprocess.CompletedProcess:
    """``footprint ARGS...``, output captured as text; raises on a non-zero exit."""
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, check=True, **kw)


def bench(binary: Path, images: Sequence[Path], mode: str, *, threads: int | None = None,
          min_time: float = 0.5, dds_dir: Path | None = None) -> dict:
    """``footprint bc1 bench``: per image MPix/s on one and all threads, PSNR, DDS files."""
    args: list = ["bc1", "bench", "--mode", mode, "--min-time", str(min_time), *images]
    if threads:
        args += ["--threads", str(threads)]
    if dds_dir is not None:
        args += ["--dds-dir", dds_dir]
    return json.loads(run(binary, args).stdout)


def psnr_rgb(original: np.ndarray, decoded: np.ndarray) -> float:
    """PSNR (dB, peak 255) of the RGB channels, alpha ignored."""
    d = original[..., :3].astype(np.float64) - decoded[..., :3].astype(np.float64)
    mse = float(np.mean(d * d))
    return float("inf") if mse == 0 else 10.0 * np.log10(255.0**2 / mse)


# --------------------------------------------------------------------------- block errors


def _decodable(bits: int) -> tuple[np.ndarray, np.ndarray]:
    """The 8-bit values one channel of a single-colour block can decode to (by brute force
    over every endpoint pair): at (2a+b)/3 (4-colour mode) and at (a+b)/2 (3-colour mode)."""
    q = np.arange(1 << bits)
    e = (q << (8 - bits)) | (q >> (2 * bits - 8))
    a, b = np.meshgrid(e, e)
    return np.unique((2 * a + b + 1) // 3), np.unique((a + b + 1) // 2)


def _blocks(rgba: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An H×W×4 image as (blocks, 16, 4) int arrays and a (blocks, 16) mask of the texels
    inside the image."""
    h, w = rgba.shape[:2]
    padded = pad_to_blocks(rgba).astype(np.int64)
    inside = pad_to_blocks(np.ones((h, w, 1), dtype=np.uint8))[..., 0] > 0
    inside[h:, :] = False
    inside[:, w:] = False
    bh, bw = padded.shape[0] // 4, padded.shape[1] // 4
    to_blocks = lambda x: x.reshape(bh, 4, bw, 4, *x.shape[2:]).swapaxes(1, 2).reshape(bh * bw, 16, *x.shape[2:])
    return to_blocks(padded), to_blocks(inside)


def block_errors(original: np.ndarray, decoded: np.ndarray) -> np.ndarray:
    """Per 4×4 block, the squared RGB error of the counted texels (inside, alpha ≥ 128)."""
    o, inside = _blocks(original)
    d, _ = _blocks(decoded)
    counted = inside & (o[..., 3] >= 128)
    return (((o[..., :3] - d[..., :3]) ** 2).sum(-1) * counted).sum(-1)


def best_single_colour_errors(original: np.ndarray) -> np.ndarray:
    """Per 4×4 block, the least squared RGB error of its counted texels when the block decodes
    to one colour: per channel the best decodable value, per mode, then the better mode (only
    the 3-colour mode for blocks with transparent texels)."""
    o, inside = _blocks(original)
    counted = inside & (o[..., 3] >= 128)
    transparent = (inside & (o[..., 3] < 128)).any(-1)
    (t5, h5), (t6, h6) = _decodable(5), _decodable(6)

    def channel(values: np.ndarray, c: int) -> np.ndarray:
        diff = o[:, :, c][..., None] - values[None, None, :]  # (blocks, 16, values)
        return ((diff**2) * counted[..., None]).sum(1).min(-1)

    four = channel(t5, 0) + channel(t6, 1) + channel(t5, 2)
    three = channel(h5, 0) + channel(h6, 1) + channel(h5, 2)
    return np.where(transparent, three, np.minimum(four, three))

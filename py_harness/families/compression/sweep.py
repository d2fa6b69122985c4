"""BC1's failure sweep: synthetic images whose 4×4 blocks leave the one thing BC1 can store, a
line of four colours in RGB, and every encoder's error as they leave it further.

BC1 keeps two end points per block and two bits per texel, so a block decodes to at most four
colours on one line. Three sweeps drive each block away from that:

- ``colours``: each block's 16 texels take k distinct colours drawn uniformly from the RGB cube
  (k = 1 … 16); beyond two, the colours are almost never on one line.
- ``noise``: a gradient along one line in colour space (which BC1 holds up to the 5:6:5
  quantisation) plus Gaussian noise of σ levels per channel, which leaves the line in every
  direction.
- ``third_colour``: a sharp edge of two colours A | B in every block (column 0 A, columns 2–3
  B) and a third colour C in column 1, at a distance d from the line AB, perpendicular to it:
  d = 0 is the midpoint (the 3-colour mode's third entry), and the farther C is, the more the
  encoder must give up either C or the edge.

Every image is SIDE² texels from a fixed seed, so a sweep is the same bytes on every run.
The error is the RGB RMSE in 8-bit levels of the specification's decode
(:func:`.bc1.decode`, independent of every encoder); a point fails above :data:`FAIL_RMSE`
(8 levels, PSNR 30.0 dB: an error that shows on a photo).

The encoders: footprint's ``fast`` and ``hq`` (``footprint bc1 bench``), rgbcx levels 0 and
18 (quicktex), ISPC's BC1 (``bc1-ispc``) and etcpak, as in ``chart compression``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Callable

import numpy as np
from PIL import Image

from ...core.renderer import find_binary
from . import bc1
from .chart import _etcpak, _quicktex, measure_ispc

SIDE = 64
SEED = 18
FAIL_RMSE = 8.0
ENCODERS = ["footprint fast", "footprint hq", "rgbcx 0", "rgbcx 18", "intel_tex_2 (ISPC)", "etcpak"]


def _blocks_to_image(blocks: np.ndarray) -> np.ndarray:
    """(n, 16, 3) block texels (row-major within the block) to a SIDE×SIDE RGBA image."""
    b = SIDE // 4
    img = blocks.reshape(b, b, 4, 4, 3).transpose(0, 2, 1, 3, 4).reshape(SIDE, SIDE, 3)
    return np.concatenate([img, np.full((SIDE, SIDE, 1), 255)], -1).astype(np.uint8)


def colours_image(k: int) -> np.ndarray:
    """Every block: k distinct random colours over its 16 texels (each used ⌊16/k⌋ or more times)."""
    rng = np.random.default_rng([SEED, 1, k])
    n = (SIDE // 4) ** 2
    palette = rng.integers(0, 256, size=(n, k, 3))
    which = np.stack([rng.permutation(np.arange(16) % k) for _ in range(n)])
    return _blocks_to_image(np.take_along_axis(palette, which[..., None], axis=1))


def noise_image(sigma: float) -> np.ndarray:
    """A gradient from (40, 70, 200) to (230, 180, 30) along the diagonal, plus N(0, σ²) per
    channel, rounded and clipped."""
    rng = np.random.default_rng([SEED, 2])
    y, x = np.mgrid[0:SIDE, 0:SIDE]
    t = ((x + y) / (2 * (SIDE - 1)))[..., None]
    a, b = np.array([40.0, 70.0, 200.0]), np.array([230.0, 180.0, 30.0])
    rgb = a + t * (b - a) + sigma * rng.standard_normal((SIDE, SIDE, 3))
    return np.concatenate([np.clip(np.rint(rgb), 0, 255), np.full((SIDE, SIDE, 1), 255)], -1).astype(np.uint8)


def third_colour_image(d: float) -> np.ndarray:
    """Every block: column 0 colour A, columns 2–3 colour B (A, B random in [96, 160]³, at least
    24 levels apart), column 1 the midpoint of AB moved d levels along a random direction
    perpendicular to AB (inside the cube for d ≤ 96)."""
    rng = np.random.default_rng([SEED, 3])
    n = (SIDE // 4) ** 2
    a = rng.uniform(96, 160, size=(n, 3))
    b = rng.uniform(96, 160, size=(n, 3))
    near = np.linalg.norm(b - a, axis=1) < 24
    while near.any():
        b[near] = rng.uniform(96, 160, size=(int(near.sum()), 3))
        near = np.linalg.norm(b - a, axis=1) < 24
    axis = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
    r = rng.standard_normal((n, 3))
    perp = r - (r * axis).sum(1, keepdims=True) * axis
    perp /= np.linalg.norm(perp, axis=1, keepdims=True)
    c = (a + b) / 2 + d * perp
    col = np.array([0, 1, 2, 2] * 4)  # 0: A, 1: C, 2: B, by column
    texels = np.stack([a, c, b], 1)[:, col]  # (n, 16, 3)
    return _blocks_to_image(np.clip(np.rint(texels), 0, 255))


SWEEPS: dict[str, tuple[tuple[float, ...], Callable[[float], np.ndarray], str]] = {
    "colours": ((1, 2, 3, 4, 6, 8, 16), colours_image, "distinct random colours per 4×4 block"),
    "noise": ((0, 1, 2, 4, 8, 16, 32, 64), noise_image, "Gaussian noise σ on a colour gradient (8-bit levels)"),
    "third_colour": ((0, 4, 8, 16, 32, 48, 64, 96), third_colour_image,
                     "distance of a third colour from the edge's line AB (8-bit levels)"),
}


def rmse_levels(original: np.ndarray, decoded: np.ndarray) -> float:
    d = original[..., :3].astype(np.float64) - decoded[..., :3].astype(np.float64)
    return float(np.sqrt(np.mean(d * d)))


def _peer(name: str, img: np.ndarray, binary: Path, tmp: Path) -> np.ndarray:
    """The peer's decode (the specification's) of the image (whole blocks: SIDE is a multiple of 4)."""
    if name == "intel_tex_2 (ISPC)":
        blocks = measure_ispc(binary, img, 0.0, tmp)[0]
    elif name == "etcpak":
        blocks = _etcpak(img)
    else:
        blocks = _quicktex(img, int(name.split()[1]))
    return bc1.decode(blocks, SIDE, SIDE)


def run(encoders: list[str] = ENCODERS) -> dict:
    """Every sweep for every encoder: ``{sweep: {"x": [...], "curves": {encoder: [RMSE...]},
    "fails": {encoder: [bool...]}, "label": str}}`` plus ``threshold``. The images are small
    enough that ``--quick`` runs the whole sweep too."""
    binary = find_binary()
    out: dict = {"threshold": FAIL_RMSE, "side": SIDE, "seed": SEED}
    with tempfile.TemporaryDirectory(prefix="footprint-bc1-sweep-") as tmp_name:
        tmp = Path(tmp_name)
        for sweep, (xs, make, label) in SWEEPS.items():
            images = [make(x) for x in xs]
            pngs = []
            for i, img in enumerate(images):
                pngs.append(tmp / f"{sweep}{i}.png")
                Image.fromarray(img, "RGBA").save(pngs[-1])
            curves = {}
            for enc in encoders:
                if enc.startswith("footprint"):
                    report = bc1.bench(binary, pngs, enc.split()[1], threads=1, min_time=0.0, dds_dir=tmp)
                    decodes = []
                    for r in report["images"]:
                        t = bc1.read_dds(Path(r["dds"]))
                        decodes.append(bc1.decode(t.levels[0], t.width, t.height))
                else:
                    decodes = [_peer(enc, img, binary, tmp) for img in images]
                curves[enc] = [rmse_levels(img, dec) for img, dec in zip(images, decodes)]
            out[sweep] = {"x": list(xs), "curves": curves, "label": label,
                          "fails": {e: [v > FAIL_RMSE for v in c] for e, c in curves.items()}}
    return out


def sweep_task(ctx) -> dict:
    """:func:`run` as a task of the cluster."""
    return run()

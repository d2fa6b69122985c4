"""Writes scenes/textures/brick_normal.png, the normal map the dot3 combiner scene
(scenes/multitexturing/combiners.json) bump-lights: brick.png's luminance, box-filtered to 256²,
taken as a height field h (0…1) and differentiated centrally (wrapping, so the map tiles):
n = normalize(−12·∂h/∂x, 12·∂h/∂y, 1), encoded as 0.5 + 0.5·n in 8 bits."""

from pathlib import Path

import numpy as np
from PIL import Image

TEXTURES = Path(__file__).resolve().parent.parent / "scenes" / "textures"
SLOPE = 12.0  # height units per texel: how deep the mortar reads


def main() -> None:
    h = np.asarray(Image.open(TEXTURES / "brick.png").convert("L").resize((256, 256), Image.Resampling.BOX),
                   np.float64) / 255
    dx = (np.roll(h, -1, 1) - np.roll(h, 1, 1)) / 2 * SLOPE
    dy = (np.roll(h, -1, 0) - np.roll(h, 1, 0)) / 2 * SLOPE
    n = np.stack([-dx, dy, np.ones_like(h)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    Image.fromarray(np.round((n * 0.5 + 0.5) * 255).astype(np.uint8)).save(TEXTURES / "brick_normal.png")


if __name__ == "__main__":
    main()

"""Small scene builders the tests share (plain dicts in the scene format (renderer/scene/))."""

from __future__ import annotations

NEAREST_NO_MIPS = {
    "mag_filter": "nearest",
    "min_filter": "nearest",
    "mipmap_filter": "nearest",
    "lod_max_clamp": 0.0,
}
LINEAR_NO_MIPS = {
    "mag_filter": "linear",
    "min_filter": "linear",
    "mipmap_filter": "nearest",
    "lod_max_clamp": 0.0,
}


def texel_exact_scene(w: int, h: int, texture: dict, *, background=(1.0, 0.0, 1.0, 1.0)) -> dict:
    """A w×h texture on a quad that an orthographic camera sees straight on, exactly filling a
    w×h image: one texel per pixel, texel centres on pixel centres. Unlit, nearest, no mips."""
    x, y = w / 2.0, h / 2.0
    return {
        "output": {"width": w, "height": h, "background": list(background)},
        "camera": {
            "projection": "orthographic",
            "eye": [0.0, 0.0, 10.0],
            "target": [0.0, 0.0, 0.0],
            "ortho_height": float(h),
            "near": 1.0,
            "far": 20.0,
        },
        "textures": {"tex": texture},
        "samplers": {"nearest": dict(NEAREST_NO_MIPS)},
        "materials": {
            "m": {"shading": "unlit", "base_color_texture": {"texture": "tex", "sampler": "nearest"}}
        },
        "objects": [
            {
                "mesh": {
                    "quad": {
                        # top-left, bottom-left, bottom-right, top-right: counter-clockwise
                        # seen from the camera (+z), uv (0,0) at the top-left
                        "corners": [[-x, y, 0.0], [-x, -y, 0.0], [x, -y, 0.0], [x, y, 0.0]],
                        "uvs": [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]],
                    }
                },
                "material": "m",
            }
        ],
    }

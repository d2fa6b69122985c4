"""The lecture's light-map comparison, measured (part of ``python -m py_harness chart multipass``).

A tiled surface texture (brick, repeated 4×) times a low-resolution light map read through the
bake atlas (UV set 1), against one premultiplied texture: the same bake's light map multiplied
into the surface texture at full atlas resolution by this module (from ``footprint bake``'s
files: each atlas texel's world point from the chart frames in ``bake.json``, the brick
prefiltered to the texel's footprint, times the texel's linear light-map value, sRGB-encoded).
Both are compared by FLIP against a reference render (the tiled texture × a 1024² light map,
supersampled 4×4 by the renderer's ordered-grid ``ssaa``),
with the GPU bytes of their textures from the stats. The light-map resolution is swept from 16²
up, and once without padding, to show where it breaks: blocky and blurred shadows, and light
bleeding across the floor/wall seam.

Scene: ``scenes/multitexturing/tiled_light_map.json`` (a floor and a wall light-mapped, a box
casting a shadow, one point light; direct light only so that every bake is exact).
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
from PIL import Image

from ..core import metrics
from ..core.charts import draws, figure_note, pyplot
from ..core.paths import SCENES_DIR
from ..core.timing import render_timed
from ..oracles.analytic import Camera, intersect_plane
from .bake import texel_world

SCENE = SCENES_DIR / "multitexturing" / "tiled_light_map.json"
SURFACE_MATERIALS = ("floor", "wall")
REFERENCE_FACTOR = 4  # the reference's samples per pixel side


def base_scene() -> dict:
    scene = json.loads(SCENE.read_text())
    for t in scene["textures"].values():
        if "file" in t:
            t["file"] = str((SCENE.parent / t["file"]).resolve())
    return scene


def with_bake(scene: dict, size: int, padding: int) -> dict:
    s = copy.deepcopy(scene)
    s["bake"]["size"], s["bake"]["padding"] = size, padding
    return s


def uv0_of(mesh: dict):
    """The mesh's own UVs as a function of world points on it (plane and quad meshes)."""
    if "plane" in mesh:
        sx, sz = mesh["plane"].get("size", [2.0, 2.0])
        return lambda p: np.stack([(p[..., 0] + sx / 2) / sx, (p[..., 2] + sz / 2) / sz], -1)
    c, uv = np.array(mesh["quad"]["corners"], float), np.array(mesh["quad"]["uvs"], float)
    e = np.stack([c[1] - c[0], c[3] - c[0]], -1)  # 3×2: a parallelogram's two edges
    pinv = np.linalg.pinv(e)
    return lambda p: uv[0] + ((p - c[0]) @ pinv.T) @ np.stack([uv[1] - uv[0], uv[3] - uv[0]])


def _bilinear_wrap(tex: np.ndarray, uv: np.ndarray) -> np.ndarray:
    h, w = tex.shape[:2]
    x, y = uv[..., 0] * w - 0.5, uv[..., 1] * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    at = lambda yy, xx: tex[yy % h, xx % w]
    return (1 - fx) * (1 - fy) * at(y0, x0) + fx * (1 - fy) * at(y0, x0 + 1) + (1 - fx) * fy * at(y0 + 1, x0) + fx * fy * at(y0 + 1, x0 + 1)


def premultiplied_texture(scene: dict, info: dict, light_map: np.ndarray) -> np.ndarray:
    """The surface texture × the light map over the atlas, sRGB-encoded RGBA8: what one
    full-size texture must hold to replace tiling and the light map."""
    from skimage.transform import resize

    size = info["size"]
    out = np.zeros((size, size, 3))
    for chart in info["charts"]:
        obj = scene["objects"][chart["object"]]
        material = scene["materials"][obj["material"]]
        slot = material["textures"][0]
        assert set(slot.get("transform", {})) <= {"scale"}, "only a scaled transform is modelled here"
        scale = np.array(slot.get("transform", {}).get("scale", [1.0, 1.0]))
        file = scene["textures"][slot["texture"]]["file"]
        brick = metrics.srgb8_to_linear(np.asarray(Image.open(file).convert("RGB")))
        x0, y0, w, h = chart["rect"]
        ys, xs = np.mgrid[y0:y0 + h, x0:x0 + w]
        p = texel_world(info, chart, xs, ys)
        uv = uv0_of(obj["mesh"])(p) * scale
        # Prefilter the tile to the atlas texel's footprint (tile texels per atlas texel).
        o, a = np.array(chart["origin"]), np.array(chart["axis_u"])
        f = uv0_of(obj["mesh"])
        per_texel = np.linalg.norm((f(o + a / info["texels_per_unit"]) - f(o)) * scale) * brick.shape[1]
        if per_texel > 1:
            side = max(1, int(round(brick.shape[1] / per_texel)))
            brick = resize(brick, (side, side), anti_aliasing=True, order=1, mode="wrap")
        out[y0:y0 + h, x0:x0 + w] = _bilinear_wrap(brick, uv) * light_map[y0:y0 + h, x0:x0 + w, :3]
    rgba = np.concatenate([out, np.ones((size, size, 1))], -1).astype(np.float32)
    return metrics.linear_to_srgb8(rgba)


def premultiplied_scene(scene: dict, texture_path: Path) -> dict:
    s = copy.deepcopy(scene)
    s["textures"] = {"premultiplied": {"file": str(texture_path)}}
    # Trilinear: the full-size texture is minified in the distance; the atlas is padded
    # enough (`padding` ≥ size / 128) that its lower mips do not mix the charts much.
    s["samplers"]["atlas_mips"] = {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"}
    for m in SURFACE_MATERIALS:
        s["materials"][m]["textures"] = [{"texture": "premultiplied", "sampler": "atlas_mips", "uv_set": 1}]
        s["materials"][m]["stages"] = [{"combine": "replace", "args": ["texture0"]}]
    return s


def texture_bytes(stats: dict) -> int:
    return sum(r["bytes"] for r in stats["resources"] if r.get("role") == "material texture")


def seam_mask(scene: dict, width: int, height: int) -> np.ndarray:
    """Pixels within 0.15 of the floor/wall seam (z = −2 on the floor, y = 0 on the wall)."""
    o, d = Camera.from_scene(scene).rays(width, height)
    pf, tf = intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
    pw, tw = intersect_plane(o, d, [0, 0, -2], [0, 0, 1])
    on_floor = (tf < np.nan_to_num(tw, nan=np.inf)) & (np.abs(pf[..., 0]) < 2) & (pf[..., 2] > -2) & (pf[..., 2] < 2)
    on_wall = ~on_floor & (np.abs(pw[..., 0]) < 2) & (pw[..., 1] > 0) & (pw[..., 1] < 2)
    return (on_floor & (pf[..., 2] < -1.85)) | (on_wall & (pw[..., 1] < 0.15))


def run(renderer, work: Path, *, quick: bool, frames: int) -> tuple[list[dict], list, dict]:
    """Rows (one per render), images for the sheet and the reference's settings."""
    work.mkdir(parents=True, exist_ok=True)
    scene = base_scene()
    if quick:
        scene["output"].update(width=160, height=120)
    w, h = scene["output"]["width"], scene["output"]["height"]
    resolutions = [16, 64] if quick else [16, 32, 64, 128, 256]
    full_sizes = [256, 1024] if quick else [256, 512, 1024, 2048]
    reference_size = 512 if quick else 1024

    def render(sc, name):
        return render_timed(renderer, sc, base_dir=work, workdir=work, name=name, frames=frames, keep_png=False)

    # The reference: the tiled texture × a large light map, supersampled 4×4 by the renderer
    # (ordered grid, resolved in linear light), so that both methods' texture filtering (mip
    # level choice, anisotropy) counts against them alike: `ssaa` lowers every sampler's LOD
    # bias by log2(4), the stage slots' too, so that each sample reads its textures at its own
    # footprint.
    ref_scene = with_bake(scene, reference_size, 4)
    ref_scene["output"]["antialiasing"] = {"method": "ssaa", "factor": REFERENCE_FACTOR, "grid": "ordered"}
    ref = render(ref_scene, "lm_reference")
    ref8 = metrics.linear_to_srgb8(ref.linear)
    seam = seam_mask(scene, w, h)
    rows, images = [], [(f"reference: tiled × {reference_size}² light map", ref8)]

    def row(method, value, padding, t):
        img = metrics.linear_to_srgb8(t.linear)
        fmap, mean = metrics.flip(ref8, img)
        rows.append({"family": "light map vs premultiplied", "method": method, "sweep": "atlas size", "value": value, "padding": padding,
                     "texture_bytes": texture_bytes(t.stats), "total_bytes": t.stats["total_bytes"], "flip_vs_reference": mean,
                     "flip_seam": float(np.mean(fmap[seam])) if seam.any() else float("nan"), "gpu_ms": t.median_gpu_ms,
                     "bake_s": t.stats.get("bake", {}).get("seconds")})
        return img

    for n in resolutions:
        img = row("tiled × light map", n, 2, render(with_bake(scene, n, 2), f"lm_tiled_{n}"))
        if n in (resolutions[0], 64):
            images.append((f"tiled x {n}^2 light map", img))
    # No padding: bilinear filtering at the seam reads the other chart (or the empty atlas).
    row("tiled × light map, no padding", 64, 0, render(with_bake(scene, 64, 0), "lm_tiled_64_nopad"))
    for r in full_sizes:
        padding = max(2, r // 128)
        baked = with_bake(scene, r, padding)
        path = work / f"lm_bake_{r}.json"
        path.write_text(json.dumps(baked))
        cp = renderer.run_raw(["bake", path, "-o", work / f"lm_bake_{r}"])
        if cp.returncode != 0:
            raise RuntimeError(cp.stderr)
        info = json.loads((work / f"lm_bake_{r}" / "bake.json").read_text())
        texture = premultiplied_texture(baked, info, np.load(work / f"lm_bake_{r}" / "light_map.npy"))
        tex_path = work / f"lm_premultiplied_{r}.png"
        Image.fromarray(texture).save(tex_path)
        img = row("premultiplied", r, padding, render(premultiplied_scene(baked, tex_path), f"lm_premultiplied_{r}"))
        if r in (full_sizes[0], full_sizes[-1]):
            images.append((f"premultiplied {r}^2", img))
    return rows, images, {"reference_light_map": reference_size, "size": [w, h]}


@draws
def plot(out: Path, rows: list[dict], note: str) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), dpi=100)
    ax = axes[0]
    for method, colour, marker in (("tiled × light map", "#2ca02c", "o-"), ("premultiplied", "#d62728", "s-")):
        sel = [r for r in rows if r["method"] == method]
        ax.plot([r["texture_bytes"] for r in sel], [r["flip_vs_reference"] for r in sel], marker, color=colour, label=method)
        for r in sel:
            ax.annotate(f"{r['value']}²", (r["texture_bytes"], r["flip_vs_reference"]), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("texture bytes on the GPU (from the stats; mips included)")
    ax.set_ylabel("mean FLIP vs the reference")
    ax.set_title("tiled texture × low-res light map vs one premultiplied texture", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    ax = axes[1]
    sel = [r for r in rows if r["method"] == "tiled × light map"]
    ax.plot([r["value"] for r in sel], [r["flip_vs_reference"] for r in sel], "o-", color="#2ca02c", label="whole image")
    ax.plot([r["value"] for r in sel], [r["flip_seam"] for r in sel], "o--", color="#9467bd", label="at the floor/wall seam")
    for r in rows:
        if r["method"] == "tiled × light map, no padding":
            ax.plot([r["value"]], [r["flip_seam"]], "x", color="#9467bd", markersize=9, label="seam, no padding (bleeding)")
            ax.plot([r["value"]], [r["flip_vs_reference"]], "x", color="#2ca02c", markersize=9, label="whole, no padding")
    ax.set_xscale("log", base=2)
    ax.set_xlabel("light-map atlas side (texels)")
    ax.set_ylabel("mean FLIP vs the reference")
    ax.set_title("where the low-resolution light map breaks", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    fig.tight_layout(rect=(0, figure_note(fig, note), 1, 1))
    fig.savefig(out / "light_maps.png")
    plt.close(fig)

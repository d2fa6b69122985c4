"""Stability sweeps: each filtering method driven through one parameter into the region where
it fails, its error recorded as a curve against ground truth.

``python -m py_harness chart filtering-sweeps [--quick]`` runs every sweep (``--sweep NAME``
one), draws each as error curves with the failure region marked, and writes
``sweeps.json`` / ``sweeps.csv``; the filtering tests run the quick version
of each and asserts what must hold.

Every scene is an orthographic view of one textured quad that covers the whole image, with u
along the image's x and v along its y, so the ground truth is exact
(:func:`py_harness.oracles.ground_truth.exact_box`: the box filter of the bilinear reconstruction,
integrated in closed form, in float64) — it stays exact for footprints of thousands of texels
and for texture coordinates near 1e6, where sampling would need too many samples. Where a
footprint covers ≫1 texture tile (the huge-scale cases) the ground truth is the texture's mean.

What must hold, everywhere: no NaN or Inf in any image, every render succeeds, and FLIP and
PSNR agree (a FLIP of 0 on an image PSNR finds different is a broken metric). Where a method
is meant to work (each sweep says where), its FLIP must stay under the failure threshold. A
point whose FLIP exceeds the threshold is drawn as a failure. The tests also hold each method
to its own measured error at each point (``tests/baselines/``, :mod:`py_harness.core.baselines`).
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from PIL import Image

from ...core import charts, cluster, metrics
from ...core.paths import REPO_ROOT, TEXTURES_DIR
from ...core.renderer import Renderer, RenderError
from ...core.timing import render_timed
from ...oracles import ground_truth
from . import methods

GRAVEL = TEXTURES_DIR / "gravel.png"  # 512×512 grey photo
CHELSEA = TEXTURES_DIR / "chelsea.png"  # 451×300 RGB photo

# --------------------------------------------------------------------------- scenes


def plane_scene(*, width: int, height: int, texture: Mapping, tex_size: tuple[int, int],
                texels_per_pixel: tuple[float, float] = (1.0, 1.0), tilt_deg: float = 0.0,
                uv_centre: tuple[float, float] = (0.5, 0.5), sampler: Mapping | None = None,
                transform: Mapping | None = None, uvs: Sequence | None = None, background=(1.0, 0.0, 1.0, 1.0)) -> dict:
    """An orthographic view (world units = pixels) of a quad tilted by ``tilt_deg`` about the
    image's x axis, covering the whole image with a margin. ``texels_per_pixel`` (x, y) is the
    density seen straight on; the tilt multiplies y's by 1/cos(tilt). u runs along x and v
    along y (downward), (u, v) = ``uv_centre`` at the image centre. ``uvs`` overrides the
    corner UVs (top-left, bottom-left, bottom-right, top-right)."""
    tw, th = tex_size
    c = math.cos(math.radians(tilt_deg))
    hx = width / 2 * 1.25 + 2
    hy = (height / 2 * 1.25 + 2) / c
    du = hx * texels_per_pixel[0] / tw  # uv half-extent along x
    dv = hy * texels_per_pixel[1] / th
    u0, v0 = uv_centre
    corner_uvs = uvs if uvs is not None else [[u0 - du, v0 - dv], [u0 - du, v0 + dv], [u0 + du, v0 + dv], [u0 + du, v0 - dv]]
    depth = hy * math.sin(math.radians(tilt_deg)) + 10.0
    s = {"address_mode_u": "repeat", "address_mode_v": "repeat", "mag_filter": "linear", "min_filter": "linear",
         "mipmap_filter": "linear"}
    s.update(sampler or {})
    tu = {"texture": "tex", "sampler": "s"}
    if transform:
        tu["transform"] = dict(transform)
    return {
        "output": {"width": int(width), "height": int(height), "background": list(background)},
        "camera": {"projection": "orthographic", "eye": [0.0, 0.0, depth], "target": [0.0, 0.0, 0.0],
                   "ortho_height": float(height), "near": 1.0, "far": 2 * depth},
        "textures": {"tex": dict(texture)},
        "samplers": {"s": s},
        "materials": {"m": {"shading": "unlit", "base_color_texture": tu}},
        "objects": [{"mesh": {"quad": {"corners": [[-hx, hy, 0.0], [-hx, -hy, 0.0], [hx, -hy, 0.0], [hx, hy, 0.0]],
                                       "uvs": [list(map(float, uv)) for uv in corner_uvs]}},
                     "material": "m", "transform": {"rotation_euler_deg": [-float(tilt_deg), 0.0, 0.0]}}],
    }


def crop_texture(folder: Path, w: int, h: int, *, source: Path = CHELSEA, at=(150, 80)) -> dict:
    """A w×h crop of a photo written to ``folder`` (cached), as a scene texture."""
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{source.stem}_{w}x{h}.png"
    if not p.is_file():
        with Image.open(source) as im:
            img = np.asarray(im.convert("RGB"))
        x0, y0 = min(at[0], img.shape[1] - w), min(at[1], img.shape[0] - h)  # moved in to fit
        crop = np.ascontiguousarray(img[y0:y0 + h, x0:x0 + w])
        assert crop.shape[:2] == (h, w), (crop.shape, w, h)
        Image.fromarray(crop).save(p)
    return {"file": str(p)}


# --------------------------------------------------------------------------- sweeps


@dataclass
class Point:
    x: float | str
    scene: dict
    gt: str = "exact"  # exact | mean (the texture's mean everywhere) | sampled (stratified, not axis-aligned)
    info: dict = field(default_factory=dict)
    gt_scene: dict | None = None  # the scene the ground truth is computed from, if not `scene`


@dataclass
class Sweep:
    name: str
    title: str
    xlabel: str
    build: Callable[[bool, Path], list[Point]]
    threshold: float  # FLIP above this is drawn as a failure
    meant: Callable[[str, Point], bool]  # where a method is meant to work (FLIP ≤ threshold asserted)
    xlog: bool = False
    categorical: bool = False
    why: str = ""  # the reasons for `meant`, for the report
    checks: Callable[["SweepResult", Mapping], list[str]] | None = None


@dataclass
class SweepResult:
    sweep: Sweep
    points: list[Point]
    curves: dict  # label -> {"flip": [...], "psnr": [...], "max_abs": [...], "nan": [...], "inf": [...], "error": [...]}
    images: dict = field(default_factory=dict)  # (label, i) -> linear image, kept for checks
    gts: list = field(default_factory=list)
    violations: list = field(default_factory=list)
    adapter: dict = field(default_factory=dict)  # the renderer's `info` adapter the run was measured on

    def measured(self) -> dict:
        """``{method: {point: {"flip": f, "psnr": p}}}``, as :mod:`py_harness.core.baselines` keeps it."""
        return {lab: {str(p.x): {"flip": c["flip"][i], "psnr": c["psnr"][i]} for i, p in enumerate(self.points)}
                for lab, c in self.curves.items()}


def _flip(gt: np.ndarray, img: np.ndarray) -> float:
    return metrics.flip(gt, img, linear=True)[1]


def _mean_image(scene: Mapping, base_dir: Path) -> np.ndarray:
    model = ground_truth.model_of(scene, base_dir)
    smp = model.materials[0].sampler
    mean = smp._expand(smp.texels).astype(np.float64).mean(0) * model.materials[0].base_color
    return np.broadcast_to(mean, (model.height, model.width, 4)).copy()


def _sizes(quick: bool, full: int, small: int) -> int:
    return small if quick else full


def _fp(tpp: tuple[float, float], tilt_deg: float = 0.0) -> dict:
    """The footprint of a plane_scene: texels per pixel along its major axis and anisotropy."""
    c = math.cos(math.radians(tilt_deg))
    ax, ay = tpp[0], tpp[1] / c if c > 0 else math.inf
    major, minor = max(ax, ay), min(ax, ay)
    return {"tpp": major, "aniso": major / minor if minor > 0 else math.inf}


def build_view_angle(quick: bool, tex_dir: Path) -> list[Point]:
    n = _sizes(quick, 96, 40)
    angles = [0, 80, 89.9] if quick else [0, 30, 45, 60, 70, 75, 80, 83, 85, 87, 88, 89, 89.5, 89.8, 89.9]
    return [Point(a, plane_scene(width=n, height=n, texture={"file": str(GRAVEL)}, tex_size=(512, 512),
                                 texels_per_pixel=(1.0, 1.0), tilt_deg=a, uv_centre=(0.3, 0.6)),
                  info=_fp((1.0, 1.0), a)) for a in angles]


def build_uv_offset(quick: bool, tex_dir: Path) -> list[Point]:
    n = _sizes(quick, 64, 32)
    offs = [0, 1e3, 1e6] if quick else [0, 1, 10, 100, 1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6]
    return [Point(o, plane_scene(width=n, height=n, texture={"file": str(GRAVEL)}, tex_size=(512, 512),
                                 texels_per_pixel=(1.5, 1.5), tilt_deg=60.0, uv_centre=(0.3 + o, 0.6 + o)),
                  info={**_fp((1.5, 1.5), 60.0), "offset": o}) for o in offs]


def build_footprint_angle(quick: bool, tex_dir: Path) -> list[Point]:
    """An anisotropic footprint (4:1, tilted 75.5°) turned in texture space by θ (the uv
    transform's rotation): filters that work per texture axis (the RIP map, the summed-area
    table's rectangle) are exact only at 0° and 90°."""
    n = _sizes(quick, 64, 32)
    angles = [0, 45] if quick else [0, 10, 20, 30, 45, 60, 70, 80, 90]
    tilt = math.degrees(math.acos(0.25))
    return [Point(a, plane_scene(width=n, height=n, texture={"file": str(GRAVEL)}, tex_size=(512, 512),
                                 texels_per_pixel=(1.0, 1.0), tilt_deg=tilt, uv_centre=(0.3, 0.6),
                                 transform={"rotation": math.radians(a)}),
                  "sampled", info={**_fp((1.0, 1.0), tilt), "angle": a}) for a in angles]


TEXTURE_SIZES_QUICK = [(1, 1), (1, 17), (61, 37)]
TEXTURE_SIZES = [(1, 1), (1, 17), (1, 64), (64, 1), (3, 3), (5, 7), (17, 1), (61, 37), (255, 77), (256, 256)]


def build_texture_size(quick: bool, tex_dir: Path) -> list[Point]:
    n = _sizes(quick, 64, 32)
    pts = []
    for w, h in (TEXTURE_SIZES_QUICK if quick else TEXTURE_SIZES):
        tex = crop_texture(tex_dir, w, h)
        for view, tpp in (("min", 2.5), ("mag", 1 / 8)):
            pts.append(Point(f"{w}×{h} {view}", plane_scene(width=n, height=n, texture=tex, tex_size=(w, h),
                                                            texels_per_pixel=(tpp, tpp), tilt_deg=45.0,
                                                            uv_centre=(0.37, 0.61)),
                             info={**_fp((tpp, tpp), 45.0), "size": [w, h], "view": view}))
    return pts


def build_scale(quick: bool, tex_dir: Path) -> list[Point]:
    n = _sizes(quick, 64, 32)
    exps = [-6, 0, 6, 11] if quick else list(range(-6, 12))
    pts = []
    for e in exps:
        s = 2.0 ** e
        sc = plane_scene(width=n, height=n, texture={"file": str(GRAVEL)}, tex_size=(512, 512),
                         texels_per_pixel=(s, s), uv_centre=(0.3 + 0.123 / 512, 0.6 + 0.377 / 512))
        pts.append(Point(s, sc, "exact", {**_fp((s, s)), "lod": e}))
    return pts


def build_lod_bias(quick: bool, tex_dir: Path) -> list[Point]:
    n = _sizes(quick, 64, 32)
    biases = [-16, 0, 15.99] if quick else [-16, -8, -4, -2, -1, -0.5, 0, 0.5, 1, 2, 4, 8, 15.99]
    return [Point(b, plane_scene(width=n, height=n, texture={"file": str(GRAVEL)}, tex_size=(512, 512),
                                 texels_per_pixel=(4.0, 4.0), uv_centre=(0.3, 0.6), sampler={"lod_bias": float(b)}),
                  info={**_fp((4.0, 4.0)), "lod_bias": b, "lod": 2})
            for b in biases]


WRAP_MODES = [("repeat", None), ("mirror_repeat", None), ("clamp_to_edge", None),
              ("clamp_to_border", "transparent_black"), ("clamp_to_border", "opaque_black"),
              ("clamp_to_border", "opaque_white")]


def build_wrap_modes(quick: bool, tex_dir: Path) -> list[Point]:
    """Each address mode magnified (a 16×16 crop at 3 pixels per texel — 2 in the quick
    version — uv −1.2 … 2.2, straight on) and minified (a 64×64 crop at 2 texels per pixel,
    uv −0.5 … 1.5, tilted 30°): seams between tiles and the border are in view."""
    pts = []
    modes = WRAP_MODES if not quick else [WRAP_MODES[0], WRAP_MODES[1], WRAP_MODES[2], WRAP_MODES[5]]
    small = crop_texture(tex_dir, 16, 16, at=(160, 100))
    big = crop_texture(tex_dir, 64, 64, at=(140, 80))
    for mode, border in modes:
        smp = {"address_mode_u": mode, "address_mode_v": mode}
        if border:
            smp["border_color"] = border
        name = mode if border is None else f"border {border.replace('_', ' ')}"
        ppt = 2 if quick else 3
        n = int(round(3.4 * 16 * ppt))
        pts.append(Point(f"{name} mag", plane_scene(width=n, height=n, texture=small, tex_size=(16, 16),
                                                    texels_per_pixel=(1 / ppt, 1 / ppt), uv_centre=(0.5, 0.5), sampler=smp),
                         info={**_fp((1 / ppt, 1 / ppt)), "mode": mode, "border": border, "view": "mag"}))
        nm = 48 if quick else 64
        pts.append(Point(f"{name} min", plane_scene(width=nm, height=nm, texture=big, tex_size=(64, 64),
                                                    texels_per_pixel=(2.0, 2.0 * math.cos(math.radians(30))),
                                                    tilt_deg=30.0, uv_centre=(0.5, 0.5), sampler=smp),
                         info={**_fp((2.0, 2.0 * math.cos(math.radians(30))), 30.0), "mode": mode, "border": border,
                               "view": "min"}))
    return pts


def build_degenerate(quick: bool, tex_dir: Path) -> list[Point]:
    n = _sizes(quick, 48, 32)
    g = {"file": str(GRAVEL)}
    mk = lambda **kw: plane_scene(width=n, height=n, texture=g, tex_size=(512, 512), **kw)
    c = (0.37, 0.61)
    return [
        Point("zero derivatives (constant uv)", mk(uvs=[c, c, c, c]), info={"case": "constant", "tpp": 0.0, "aniso": 1.0}),
        # v spans 0.7 of 512 texels over the quad: a line footprint of several texels
        Point("du = 0 (u constant)", mk(uvs=[[0.37, 0.2], [0.37, 0.9], [0.37, 0.9], [0.37, 0.2]]),
              info={"case": "u_constant", "tpp": 0.7 * 512 / (n * 1.25 + 4), "aniso": math.inf}),
        Point("uv × 1e20", mk(transform={"scale": [1e20, 1e20]}), "mean", info={"case": "huge", "tpp": 1e20, "aniso": 1.0}),
        Point("uv × 3e38 (overflows f32)", mk(transform={"scale": [3e38, 3e38]}), "mean",
              info={"case": "overflow", "tpp": math.inf, "aniso": 1.0}),
        # 3e38 is a whole number of tiles, so with repeat the true image is the unshifted one
        Point("uv + 3e38 (f32 drops the fraction)", mk(transform={"offset": [3e38, 3e38]}),
              info={"case": "offset_overflow", "tpp": 1.0, "aniso": 1.0}, gt_scene=mk()),
    ]


# --- where each method is meant to work


@dataclass(frozen=True)
class Capability:
    """What a method is designed for: minification (reads a filtered level or integrates the
    footprint), magnification (reconstructs between texels), and up to which anisotropy."""

    minify: bool
    magnify: bool
    max_aniso: float


def capability(label: str) -> Capability:
    base = label.split("/")[0]
    if base == "nearest":  # point sampling: never the mean of a bilinear reconstruction
        return Capability(False, False, 1.0)
    if base == "bilinear":  # level 0 only
        return Capability(False, True, 1.0)
    if base in ("nearest-mip", "trilinear"):  # isotropic: over-blurs beyond a small anisotropy
        return Capability(True, True, 2.0)
    if base.startswith(("aniso-", "fa-")):
        return Capability(True, True, float(base.split("-")[1]))
    if base == "ewa":  # eccentricity clamped at max_anisotropy (16 in methods.METHODS)
        return Capability(True, True, 16.0)
    return Capability(True, True, math.inf)  # summed_area, ripmap, reference


def meant_for_footprint(label: str, p: Point) -> bool:
    """Whether the point's footprint (info tpp, aniso) is one the method is designed for: no
    minification (tpp ≤ 1) unless it minifies, magnification (tpp < 1) only if it
    reconstructs, anisotropy up to its maximum."""
    cap = capability(label)
    tpp, an = p.info.get("tpp", 1.0), p.info.get("aniso", 1.0)
    if not cap.magnify:
        return False
    if tpp > 1.0 + 1e-9 and not cap.minify:
        return False
    return an <= cap.max_aniso * (1 + 1e-9)


def is_minifying_method(label: str) -> bool:
    return capability(label).minify


def _meant_uv_offset(label: str, p: Point) -> bool:
    return meant_for_footprint(label, p) and p.info["offset"] <= UV_OFFSET_MEANT_MAX


def _meant_lod_bias(label: str, p: Point) -> bool:
    return p.info["lod_bias"] == 0 and meant_for_footprint(label, p)


def _meant_degenerate(label: str, p: Point) -> bool:
    if p.info["case"] == "huge" and label.startswith("reference"):
        return False  # level-0 supersampling in f32: uv ≫ 2^24 keeps no fraction, every sample reads one texel
    return p.info["case"] in ("constant", "u_constant", "huge") and meant_for_footprint(label, p)


def _check_lod_bias(res: "SweepResult", ctx: Mapping) -> list[str]:
    """For every method that reads mip levels: bias −16 reads level 0 (for the hardware
    mip methods the image equals the level-0 `bilinear` method's: the LOD is clamped at
    lod_min_clamp = 0), and +15.99 reads the 1×1 level (a constant image, the texture's mean)."""
    out = []
    xs = [p.x for p in res.points]
    if -16 not in xs or 15.99 not in xs:
        return out
    i_lo, i_hi = xs.index(-16), xs.index(15.99)
    mean = _mean_image(res.points[i_hi].scene, ctx["base_dir"])[0, 0, :3]
    bil = res.images.get(("bilinear", i_lo))
    for label, curve in res.curves.items():
        if not is_minifying_method(label) or label.startswith("reference"):
            continue
        lo, hi = res.images.get((label, i_lo)), res.images.get((label, i_hi))
        if hi is not None:
            d = float(np.abs(hi[..., :3] - mean).max())
            curve.setdefault("checks", {})["bias_max_vs_mean"] = d
            if not d <= BIAS_MAX_MEAN_TOL:
                out.append((label, f"lod_bias +15.99 should read the 1×1 level (the mean {mean.round(4).tolist()}); "
                                   f"max |difference| {d:.4g} > {BIAS_MAX_MEAN_TOL}"))
        if lo is not None and bil is not None and label in HARDWARE_LEVEL0_EQUAL:
            d = float(np.abs(lo[..., :3] - bil[..., :3]).max())
            curve.setdefault("checks", {})["bias_min_vs_bilinear"] = d
            if not d <= BIAS_MIN_BILINEAR_TOL:
                out.append((label, f"lod_bias −16 should read level 0 like `bilinear`; max |difference| {d:.4g} > "
                                   f"{BIAS_MIN_BILINEAR_TOL}"))
    return out


# Tolerances of the lod_bias checks (linear values). Measured on lavapipe (Mesa 22.3.6): the
# 1×1 level differs from the texture's exact mean by 2.27e-3 (the level is stored as 8-bit
# sRGB) for every mip-reading method, summed_area's full-texture mean by 3.2e-4; bias −16 gives
# level 0 bit for bit. Bounds: 2x, and 1e-6 for the bit-identical one.
BIAS_MAX_MEAN_TOL = 5e-3
BIAS_MIN_BILINEAR_TOL = 1e-6
HARDWARE_LEVEL0_EQUAL = {"nearest-mip", "trilinear"}


# Samples per pixel side of the stratified ground truth where the footprint is not axis-aligned
# (the footprint-angle sweep): at 32² it differs from 64² by FLIP < 0.002 on its scenes.
SAMPLED_GT_K = 32

# f32 texture coordinates keep 2^-24 of their magnitude: at 1e3 that is 6e-5 of a tile
# (0.03 texels of a 512 texture), at 1e5 half a texel.
UV_OFFSET_MEANT_MAX = 1e3
# FLIP above this is drawn as a failure, in every sweep.
FAIL_FLIP = 0.1

SWEEPS: dict[str, Sweep] = {}


def _register(s: Sweep) -> Sweep:
    SWEEPS[s.name] = s
    return s


FOOTPRINT_WHY = ("where its footprint is one it is designed for: level-0 methods up to 1 texel/pixel, "
                 "isotropic mip methods up to anisotropy 2, aniso-N/fa-N up to N, ewa 16, others any; never nearest")

_register(Sweep("view_angle", "view angle 0° → 89.9° (orthographic, gravel photo, anisotropy 1/cos θ)",
                "angle between the view direction and the plane's normal (degrees)", build_view_angle,
                threshold=FAIL_FLIP, meant=meant_for_footprint, why=FOOTPRINT_WHY))
_register(Sweep("footprint_angle", "a 4:1 footprint turned in texture space 0° → 90° (tilted 75.5°, uv rotated)",
                "angle of the footprint's major axis to the texture's v axis (degrees)", build_footprint_angle,
                threshold=FAIL_FLIP, meant=meant_for_footprint, why=FOOTPRINT_WHY))
_register(Sweep("uv_offset", "texture coordinates offset by up to 1e6 with repeat (tilted 60°, 1.5 texels/pixel)",
                "uv offset (tiles)", build_uv_offset, threshold=FAIL_FLIP, meant=_meant_uv_offset, xlog=True,
                why=FOOTPRINT_WHY + "; offsets up to 1e3 (f32 keeps 6e-5 of a tile there)"))
_register(Sweep("texture_size", "1×1, 1×N and odd-sized textures, minified (2.5 texels/pixel) and magnified (8×), tilted 45°",
                "texture size and view", build_texture_size, threshold=FAIL_FLIP, meant=meant_for_footprint,
                categorical=True, why=FOOTPRINT_WHY))
_register(Sweep("scale", "magnification 64× to minification past the 1×1 level (straight on)",
                "texels per pixel", build_scale, threshold=FAIL_FLIP, meant=meant_for_footprint, xlog=True,
                why=FOOTPRINT_WHY))
_register(Sweep("lod_bias", "LOD bias −16 → +15.99 at 4 texels per pixel (LOD 2)", "lod_bias", build_lod_bias,
                threshold=FAIL_FLIP, meant=_meant_lod_bias,
                why="the threshold only at bias 0 (a bias changes the image by design); bias −16 must give level 0 and "
                    "+15.99 the 1×1 level",
                checks=_check_lod_bias))
_register(Sweep("wrap_modes", "every address mode across tile seams and at the border", "address mode and view",
                build_wrap_modes, threshold=FAIL_FLIP, meant=meant_for_footprint, categorical=True,
                why=FOOTPRINT_WHY))
_register(Sweep("degenerate", "zero and non-finite derivatives", "case", build_degenerate, threshold=FAIL_FLIP,
                meant=_meant_degenerate, categorical=True,
                why=FOOTPRINT_WHY + "; for zero derivatives and huge finite ones (overflowing coordinates: only "
                    "no NaN/Inf)"))


# --------------------------------------------------------------------------- running


def ground_truth_of(p: Point, base_dir: Path) -> np.ndarray:
    sc = p.gt_scene or p.scene
    if p.gt == "mean":
        return _mean_image(sc, base_dir)
    if p.gt == "sampled":
        return ground_truth.render(sc, base_dir=base_dir, k=SAMPLED_GT_K)
    return ground_truth.exact_box(sc, base_dir=base_dir)


def run_sweep(renderer: Renderer, sweep: Sweep, todo: Sequence[methods.Method], *, quick: bool, workdir: Path,
              bar=None, keep_images: bool = True) -> SweepResult:
    tex_dir = workdir / "textures"
    pts = sweep.build(quick, tex_dir)
    base_dir = REPO_ROOT
    res = SweepResult(sweep, pts, {m.label: {k: [] for k in ("flip", "psnr", "max_abs", "nan", "inf", "error")}
                                   for m in todo})
    for i, p in enumerate(pts):
        gt = ground_truth_of(p, base_dir)
        res.gts.append(gt)
        for m in todo:
            c = res.curves[m.label]
            if i > 0 and all(e is not None for e in c["error"]):
                # it failed at every point so far: a broken method, not a failure at this point; do not
                # pay for another device reset
                for k in ("flip", "psnr", "max_abs"):
                    c[k].append(float("nan"))
                c["nan"].append(0)
                c["inf"].append(0)
                c["error"].append(c["error"][-1] + " (not retried)")
                if bar is not None:
                    bar.update(1)
                continue
            try:
                t = render_timed(renderer, methods.apply(p.scene, m), base_dir=base_dir, workdir=workdir / ".renders",
                                 name=f"{m.label}", keep_png=False)
            except RenderError as e:
                for k in ("flip", "psnr", "max_abs"):
                    c[k].append(float("nan"))
                c["nan"].append(0)
                c["inf"].append(0)
                c["error"].append(_first_error_line(e.message) or f"exit {e.returncode}")
                res.violations.append(_violation(sweep, p, m.label, "render",
                                                 f"the render failed (exit {e.returncode}): {_first_error_line(e.message)}",
                                                 detail=e.message))
                if bar is not None:
                    bar.update(1)
                continue
            fin = metrics.finite_report(t.linear)
            lin = np.nan_to_num(t.linear.astype(np.float64), nan=0.0, posinf=1.0, neginf=0.0)
            c["nan"].append(fin["nan"])
            c["inf"].append(fin["inf"])
            c["error"].append(None)
            c["flip"].append(_flip(gt, lin))
            c["psnr"].append(metrics.psnr(gt, lin, linear=True))
            c["max_abs"].append(float(np.abs(metrics.as_srgb_float(gt, linear=True).astype(np.float64)
                                             - metrics.as_srgb_float(lin, linear=True)).max()))
            if fin["nan"] or fin["inf"]:
                res.violations.append(_violation(sweep, p, m.label, "nan",
                                                 f"{fin['nan']} NaN and {fin['inf']} Inf values in the image"))
            if sweep.meant(m.label, p) and not c["flip"][-1] <= sweep.threshold:
                res.violations.append(_violation(sweep, p, m.label, "failure",
                                                 f"FLIP {c['flip'][-1]:.4f} > failure threshold {sweep.threshold} "
                                                 f"where the method is meant to work", value=c["flip"][-1]))
            disagree = metrics.disagreement(c["flip"][-1], c["psnr"][-1])
            if disagree:
                res.violations.append(_violation(sweep, p, m.label, "metric", disagree))
            if keep_images:
                res.images[(m.label, i)] = t.linear
            if bar is not None:
                bar.update(1)
    if sweep.checks is not None:
        res.violations += [_violation(sweep, None, lab, "check", msg) for lab, msg in sweep.checks(res, {"base_dir": base_dir})]
    res.adapter = renderer.info().get("adapter", {})
    for v in res.violations:
        k = known_deviation(v, res.adapter)
        if k is not None:
            v["known"] = {"id": k.id, "kind": k.kind, "reason": k.reason}
    return res


def _first_error_line(message: str) -> str:
    lines = [l.strip() for l in (message or "").splitlines() if l.strip()]
    # wgpu's validation errors put the cause a few lines down: keep the most specific line
    for l in lines:
        if "Unable to find" in l or "error matching" in l.lower():
            return (lines[0] + " … " + l) if l != lines[0] else l
    return lines[0] if lines else ""


def _violation(sweep: Sweep, p: Point | None, label: str, kind: str, message: str, *, value=None, detail=None) -> dict:
    v = {"sweep": sweep.name, "x": None if p is None else p.x, "method": label, "kind": kind, "message": message}
    if value is not None:
        v["value"] = value
    if detail is not None:
        v["detail"] = detail
    return v


def violation_text(v: Mapping) -> str:
    where = f" [{v['x']}]" if v.get("x") is not None else ""
    known = f"  (known {v['known']['kind']} issue: {v['known']['reason']})" if v.get("known") else ""
    return f"{v['sweep']}{where} {v['method']}: {v['message']}{known}"


# --------------------------------------------------------------------------- known deviations


@dataclass(frozen=True)
class Known:
    """A failure that is understood, named exactly: which sweep, which violation, which methods
    (labels, no predicates) at which points, on which adapter (``any``, or a substring of
    :func:`py_harness.core.baselines.adapter_key`). The sweep still draws it and the report
    lists it; the tests hold it as a strict expected failure — every named (method, point) that
    the run measures must still fail, else the entry is stale and the test fails. ``kind``:
    ``driver`` (not footprint's to fix), ``method`` (inherent in how the method works) or
    ``renderer`` (a footprint bug, reported, until it is fixed)."""

    sweep: str
    violation: str  # failure | nan | render | check | metric
    methods: tuple[str, ...]
    points: tuple  # the points' x values
    adapter: str
    kind: str
    reason: str

    @property
    def id(self) -> str:
        return f"{self.sweep}:{self.violation}:{'+'.join(self.methods)}@{'+'.join(map(str, self.points))}"

    def pairs(self) -> list[tuple[str, object]]:
        return [(m, x) for m in self.methods for x in self.points]

    def excuses(self, v: Mapping, adapter: Mapping) -> bool:
        from ...core.baselines import adapter_matches

        return (v["sweep"] == self.sweep and v["kind"] == self.violation and v["method"] in self.methods
                and v.get("x") in self.points and adapter_matches(self.adapter, adapter))


_LAVAPIPE_ANISO = ("aniso-2", "aniso-4", "aniso-8", "aniso-16")  # identical images on lavapipe

KNOWN: list[Known] = [
    Known("wrap_modes", "failure", _LAVAPIPE_ANISO, ("mirror_repeat mag", "mirror_repeat min"), "llvmpipe", "driver",
          "llvmpipe's anisotropic path is a texel off in the mirrored tiles of mirror_repeat (tile 0 is exact; "
          "trilinear is not affected), magnified and minified"),
    Known("texture_size", "failure", _LAVAPIPE_ANISO, ("1×17 min", "61×37 min"), "llvmpipe", "driver",
          "llvmpipe's anisotropic path over-blurs minified non-power-of-two textures (1×17, 61×37) far beyond "
          "trilinear's error at the same point; power-of-two sizes are fine"),
    Known("wrap_modes", "failure", _LAVAPIPE_ANISO, ("clamp_to_edge min",), "llvmpipe", "method",
          "beyond a clamp_to_edge border the texture is the edge texels stretched; a mip level's edge texel "
          "averages 2^L texels inwards, so methods that read mip levels miss the level-0 streaks (trilinear "
          "is close to the threshold too; llvmpipe's anisotropic path crosses it)"),
    # footprint bugs found by these sweeps and fixed on main (9c8b8ef): NaN from texel positions
    # overflowing f32 (uv × 3e38, uv + 3e38), and summed_area drawing black at uv × 1e20. A new
    # one goes here as Known(..., "renderer", reason) until it is fixed.
]


def known_deviation(v: Mapping, adapter: Mapping) -> Known | None:
    return next((k for k in KNOWN if k.excuses(v, adapter)), None)


def stale_pairs(k: Known, res: "SweepResult", adapter: Mapping) -> list[tuple[str, object]]:
    """The (method, point) pairs of ``k`` that this run measured and that did not fail as ``k``
    says (an entry excusing nothing there is stale)."""
    xs = {p.x for p in res.points}
    failed = {(v["method"], v.get("x")) for v in res.violations if k.excuses(v, adapter)}
    return [(m, x) for m, x in k.pairs() if m in res.curves and x in xs and (m, x) not in failed]


def checked_pairs(k: Known, res: "SweepResult") -> list[tuple[str, object]]:
    xs = {p.x for p in res.points}
    return [(m, x) for m, x in k.pairs() if m in res.curves and x in xs]


def sheet_box(k: int, cell: int = 128) -> tuple[int, int, int, int]:
    """The box (left, top, right, bottom) of cell ``k`` (0: the ground truth, then the methods in
    the curves' order) in a sheet of :func:`sheets`, its label included."""
    x = 4 + k * (cell + 4)
    return x, 0, x + cell, cell + 20


def sheets(res: SweepResult, folder: Path, cell: int = 128) -> None:
    """Per point, the ground truth and every method's image side by side (sRGB, magnified by
    nearest neighbour to ``cell`` pixels), as ``<folder>/<index>.png``."""
    from PIL import ImageDraw, ImageFont

    folder.mkdir(parents=True, exist_ok=True)
    font = ImageFont.load_default()
    labels = list(res.curves)
    for i, p in enumerate(res.points):
        cells = [("ground truth", res.gts[i])] + [(lab, res.images.get((lab, i))) for lab in labels]
        sheet = Image.new("RGB", (len(cells) * (cell + 4) + 4, cell + 20), (30, 30, 30))
        d = ImageDraw.Draw(sheet)
        for k, (lab, img) in enumerate(cells):
            if img is None:
                continue
            srgb = metrics.linear_to_srgb8(np.nan_to_num(np.asarray(img, np.float64), nan=0.0))[..., :3]
            im = Image.fromarray(np.ascontiguousarray(srgb))
            f = cell / max(im.size)
            im = im.resize((max(1, round(im.size[0] * f)), max(1, round(im.size[1] * f))), Image.Resampling.NEAREST)
            x = sheet_box(k, cell)[0]
            sheet.paste(im, (x, 2))
            d.text((x, cell + 5), lab[:22], fill=(230, 230, 230), font=font)
        sheet.save(folder / f"{i:02d}.png")


def draw(res: SweepResult, path: Path) -> None:
    sw = res.sweep
    xs = list(range(len(res.points))) if sw.categorical else [float(p.x) for p in res.points]
    fail = {lab: [(not (f <= sw.threshold)) or n > 0 or inf > 0 or e is not None
                  for f, n, inf, e in zip(c["flip"], c["nan"], c["inf"], c["error"])] for lab, c in res.curves.items()}
    fam = {m: _family(m) for m in res.curves}
    note = (f"failure (red ×, shaded): FLIP > {sw.threshold}, NaN/Inf or a failed render; "
            f"asserted where meant: {sw.why}. Ground truth: exact box filter of the bilinear reconstruction.")
    xs_plot = xs
    if sw.xlog and any(x <= 0 for x in xs):
        # offsets start at 0: plot 0 one decade below the first non-zero value
        nz = [x for x in xs if x > 0]
        floor = min(nz) / 10 if nz else 1
        xs_plot = [x if x > 0 else floor for x in xs]
    if sw.categorical:
        _categorical_ticks(path, res, fail)
        return
    charts.error_curves(xs_plot, {k: v["flip"] for k, v in res.curves.items()}, path, title=f"{sw.name}: {sw.title}",
                        xlabel=sw.xlabel, ylabel="FLIP against the ground truth", threshold=sw.threshold, fail=fail,
                        xlog=sw.xlog, note=note, families=fam)


def _family(label: str) -> str:
    try:
        return methods.by_label(label).family
    except KeyError:
        return "shader"


@charts.draws
def _categorical_ticks(path: Path, res: SweepResult, fail) -> None:
    sw = res.sweep
    plt = charts.pyplot()
    fig, ax = plt.subplots(figsize=(max(9, 0.6 * len(res.points)), 5.8), dpi=110)
    xs = np.arange(len(res.points))
    cmap = plt.get_cmap("tab20")
    for k, (lab, c) in enumerate(res.curves.items()):
        ys = np.asarray(c["flip"], float)
        ax.plot(xs, ys, "-" if _family(lab) == "hardware" else "--", marker="o", ms=3,
                lw=1.0, color=cmap(k % 20), label=lab)
        f = np.asarray(fail[lab], bool)
        if np.any(f):
            ax.scatter(xs[f], np.nan_to_num(ys[f], nan=sw.threshold), marker="x", s=50, c="red", zorder=5)
            for i in np.nonzero(f)[0]:
                ax.axvspan(i - 0.5, i + 0.5, color="red", alpha=0.05, lw=0)
    ax.axhline(sw.threshold, color="red", ls=":", lw=1, label=f"failure threshold {sw.threshold:g}")
    ax.set_xticks(xs)
    ax.set_xticklabels([str(p.x) for p in res.points], rotation=35, ha="right", fontsize=8)
    ax.set_xlabel(sw.xlabel)
    ax.set_ylabel("FLIP against the ground truth")
    ax.set_title(f"{sw.name}: {sw.title}", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout(rect=(0, charts.figure_note(fig, f"failure (red ×, shaded): FLIP > {sw.threshold}, NaN/Inf or a failed "
                                               f"render; asserted where meant: {sw.why}."), 1, 1))
    fig.savefig(path)
    plt.close(fig)


def sweep_task(ctx, *, name: str, quick: bool, labels: Sequence[str]) -> dict:
    """One sweep (its renders, chart and sheets, into the task's folder) as a task of the cluster:
    its JSON and its CSV rows."""
    t0 = time.perf_counter()
    by = {m.label: m for m in methods.available(methods.vocabulary(ctx.renderer))[0]}
    res = run_sweep(ctx.renderer, SWEEPS[name], [by[l] for l in labels], quick=quick, workdir=ctx.out, keep_images=True)
    draw(res, ctx.out / f"{name}.png")
    sheets(res, ctx.out / name)
    rows = [[name, p.x, lab, c["flip"][i], c["psnr"][i], c["max_abs"][i], c["nan"][i], c["inf"][i], c["error"][i] or "",
             res.sweep.meant(lab, p), not (c["flip"][i] <= res.sweep.threshold)]
            for lab, c in res.curves.items() for i, p in enumerate(res.points)]
    return {"json": to_json(res, time.perf_counter() - t0), "rows": rows}


def run(out: Path, *, quick: bool = False, names: Sequence[str] | None = None,
        method_labels: Sequence[str] | None = None, renderer: Renderer | None = None,
        executor=None) -> dict:
    """The sweeps, one task each: on ``executor``'s workers if given, else in this process
    through ``renderer`` or a fresh one."""
    M = methods
    out.mkdir(parents=True, exist_ok=True)
    wanted = list(method_labels or [])
    with cluster.given_or_local(executor, renderer) as ex:
        vocab = M.vocabulary(ex)
        todo, skipped = M.available(vocab)
        if wanted:
            todo = [m for m in todo if m.label in wanted]
        tasks = [cluster.Task("py_harness.families.filtering.sweeps:sweep_task",
                              {"name": n, "quick": quick, "labels": [m.label for m in todo]}, label=f"filtering sweep {n}")
                 for n in (names or SWEEPS)]
        results = cluster.run_placed(ex, tasks, out, desc="filtering sweeps", store=executor is not None)
    sweeps = [r["json"] for r in results]
    summary = {
        "command": "python -m py_harness chart filtering-sweeps" + (" --quick" if quick else ""),
        "vocabulary": vocab,
        "skipped_methods": [{"label": m.label, "reason": why} for m, why in skipped],
        "sweeps": sweeps,
        "violations": [v for s in sweeps for v in s["violations"] if not v.get("known")],
        "known": [v for s in sweeps for v in s["violations"] if v.get("known")],
    }
    (out / "sweeps.json").write_text(json.dumps(summary, indent=2, default=str))
    with open(out / "sweeps.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sweep", "x", "method", "flip", "psnr", "max_abs", "nan", "inf", "error", "meant", "failed"])
        for r in results:
            w.writerows(r["rows"])
    return summary


def to_json(res: SweepResult, seconds: float) -> dict:
    sw = res.sweep
    return {"name": sw.name, "title": sw.title, "x": [p.x for p in res.points], "threshold": sw.threshold,
            "meant": sw.why, "seconds": seconds,
            "curves": {lab: {k: v for k, v in c.items()} for lab, c in res.curves.items()},
            "failures": {lab: [p.x for p, f in zip(res.points, c["flip"]) if not f <= sw.threshold]
                         for lab, c in res.curves.items()},
            "worst_where_meant": {lab: max([f for p, f in zip(res.points, c["flip"]) if sw.meant(lab, p)], default=None)
                                  for lab, c in res.curves.items()},
            "violations": res.violations}


def summary_text(summary: Mapping) -> str:
    lines = []
    for s in summary["sweeps"]:
        lines.append(f"\n{s['name']}: {s['title']}  ({s['seconds']:.0f} s)")
        lines.append(f"  failure threshold FLIP {s['threshold']}, asserted where meant ({s['meant']})")
        for lab, c in s["curves"].items():
            fl = " ".join("  nan " if v is None or not np.isfinite(v) else f"{v:6.4f}" for v in c["flip"])
            w = s["worst_where_meant"][lab]
            lines.append(f"  {lab:<14} {fl}   worst where meant {w if w is None else round(w, 4)}")
        lines.append("  x: " + ", ".join(str(x) for x in s["x"]))
    lines.append(f"\n{len(summary['violations'])} violation(s)")
    lines += ["  " + violation_text(v) for v in summary["violations"]]
    if summary.get("known"):
        lines.append(f"{len(summary['known'])} known failure(s), drawn as failures:")
        lines += ["  " + violation_text(v) for v in summary["known"]]
    return "\n".join(lines)

"""The texture-coordinates page: the animated scenes as GIFs, and perspective-correct against
affine interpolation against the ground truth, swept to grazing views."""

from __future__ import annotations

import colorsys

import numpy as np
from PIL import Image, ImageDraw

from ...core import charts, metrics
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.scenes import fit, load_scene, variant
from ...core.sheets import rgb, srgb_png
from ...core.timing import render_timed
from ...oracles import ground_truth
from ..page import Page, PageSpec
from .common import linear_of, sweep_chart, timed

# The λ range of the lod view's false colour (footprint's output::LOD_COLOUR_RANGE).
LOD_COLOUR_RANGE = (-2.0, 10.0)


def lod_colour(lam: np.ndarray) -> np.ndarray:
    """The lod view's PNG colour of λ: hue 240° (blue) at the low end of the range to 0° (red)
    at the high end, linear in λ, full saturation and value (output::lod_false_colour)."""
    lo, hi = LOD_COLOUR_RANGE
    t = np.clip((np.asarray(lam, float) - lo) / (hi - lo), 0, 1)
    return np.array([colorsys.hsv_to_rgb(240.0 * (1 - x) / 360.0, 1, 1) for x in t.ravel()]).reshape(*t.shape, 3)


def lod_legend(path) -> None:
    """A colour bar of the lod view's λ with a tick at every whole level."""
    lo, hi = LOD_COLOUR_RANGE
    w, bar, pad = 480, 22, 12
    im = Image.new("RGB", (w + 2 * pad, bar + 30), (255, 255, 255))
    cols = (lod_colour(np.linspace(lo, hi, w)) * 255).round().astype(np.uint8)
    im.paste(Image.fromarray(np.repeat(cols[None], bar, 0)), (pad, 4))
    d = ImageDraw.Draw(im)
    for lam in range(int(lo), int(hi) + 1):
        x = pad + round((lam - lo) / (hi - lo) * (w - 1))
        d.line([(x, 4 + bar), (x, 8 + bar)], fill=(0, 0, 0))
        d.text((x - 6, 10 + bar), f"{lam}", fill=(0, 0, 0))
    im.save(path)


def lod_views(page: Page, folder) -> None:
    """The lod view of a receding plane with its legend, and the same kind of floor with its
    texture's mip levels tinted."""
    lod, tint = SCENES_DIR / "texgen" / "lod_view.json", SCENES_DIR / "texgen" / "mip_tint.json"
    if not (lod.is_file() and tint.is_file()):
        return
    page.heading("level of detail: the lod view and tinted mip levels")
    folder.mkdir(parents=True, exist_ok=True)
    t = render_timed(page.renderer, load_scene(lod), base_dir=lod.parent, workdir=folder, name="lod_view")
    lod_legend(folder / "lod_legend.png")
    m = t.linear[..., 3] > 0
    page.figure(t.png, "output.view lod: λ = log2 ρ (ρ the longer screen derivative of the texture coordinates, in "
                       f"level-0 texels) in false colour, over λ {t.linear[..., 0][m].min():.2f} to "
                       f"{t.linear[..., 0][m].max():.2f} here; grey where no texture is read. The .npy holds λ in red, "
                       "Pmax/Pmin in green and the level the hardware sampler reads in blue.", wide=False)
    page.figure(folder / "lod_legend.png", "the lod view's legend: λ from −2 (blue, magnified) to 10 (red)", wide=False)
    s = render_timed(page.renderer, load_scene(tint), base_dir=tint.parent, workdir=folder, name="mip_tint")
    page.figure(s.png, "mip_tint: each mip level mixed half and half with its own colour (level 0 red, 1 yellow, 2 "
                       "green, 3 cyan, 4 blue, 5 magenta, 6 white, 7 black): left a nearest mipmap filter (bands with "
                       "sharp level changes), right trilinear (the levels blended)", wide=False)


def measure_texgen(page: Page) -> None:
    """The lod view and tinted mips, the animated scenes as GIFs (frames at time k/fps through
    the service), and perspective-correct against affine interpolation against the ground
    truth, swept to grazing views."""
    folder = page.dir / "texgen"
    lod_views(page, folder / "lod")
    fps, n = 6.0, (6 if page.quick else 12)
    for stem in ("conveyor_belt", "flowing_water"):
        path = SCENES_DIR / "texgen" / f"{stem}.json"
        if not path.is_file():
            continue
        base = fit(load_scene(path), page.ctx.max_side)
        frames = [render_timed(page.renderer, variant(base, {"/time": k / fps}), base_dir=path.parent,
                               workdir=folder / stem, name=f"{k:03d}").png for k in range(n)]
        page.heading(f"texgen/{stem}: {n} frames at {fps:g} fps")
        page.scene_json(path)
        page.gif(frames, folder / f"{stem}.gif", f"{stem}: the texture matrix keyed over time, frames at t = k/{fps:g} s "
                                                 f"(`footprint render --frames {n} --fps {fps:g}` writes the same frames)",
                 ms=int(1000 / fps))
    path = SCENES_DIR / "texgen" / "affine_vs_perspective.json"
    if not path.is_file():
        return
    page.heading("perspective-correct against affine interpolation")
    base = load_scene(path)
    modes = {"perspective-correct": "perspective", "affine (screen space)": "affine"}
    side = 128 if page.quick else 320

    def both(sc, mode):
        return variant(sc, {f"/materials/{m}/base_color_texture/interpolation": mode for m in sc["materials"]})

    rows, items, shots, maps = [], [], [], []
    sc0 = fit(base, side)
    gt = ground_truth.cached_render(sc0, base_dir=path.parent, cache_dir=page.ctx.out / ".cache", k=page.ctx.gt_samples)
    gt8 = srgb_png(gt, folder / "ground_truth.png")
    items.append((folder / "ground_truth.png", "ground truth (NumPy: rays cast per sample, so perspective-correct)"))
    shots.append(("ground truth", gt8))
    for label, mode in modes.items():
        t = timed(page, both(sc0, mode), base_dir=path.parent, workdir=folder, name=mode)
        lin = linear_of(t)
        emap, fl = metrics.flip(gt, lin, linear=True)
        fmap = folder / f"{mode}.flip.png"
        Image.fromarray(metrics.flip_magma(gt, lin, linear=True)).save(fmap)
        items += [(t.png, f"{label}: FLIP {fl:.4f}, {t.time_ms:.3f} ms"), (fmap, f"{label}: FLIP error map")]
        shots.append((label, rgb(t.png)))
        maps.append(emap)
        rows.append({"label": label, "family": "hardware" if mode == "perspective" else "shader", "flip": fl,
                     "time_ms": t.time_ms})
        page.add_headline(label, fl, "FLIP vs NumPy ground truth (both quads in the mode)", t.time_ms, "ms/frame",
                          baseline="perspective-correct")
    page.gallery(items, pixelated=False)
    page.magnifier(shots, folder / "magnified.png", err_maps=maps)
    front = charts.error_vs_time(rows, folder / "chart.png", title="interpolation: error against time",
                                 time_label="median time per frame (ms, log scale)")
    page.figure(folder / "chart.png", f"FLIP against the ground truth, against time; Pareto front: {', '.join(front)}")
    # the sweep: the camera lowered towards the quads, affine's error grows with the depth range
    heights = [2.0, 1.0, 0.5, 0.25] if page.quick else [4.0, 2.0, 1.0, 0.5, 0.25, 0.12]
    curves = {label: [] for label in modes}
    small = fit(base, 96 if page.quick else 192)
    for hgt in heights:
        sc = variant(small, {"/camera/eye/1": hgt})
        g = ground_truth.cached_render(sc, base_dir=path.parent, cache_dir=page.ctx.out / ".cache", k=8)
        for label, mode in modes.items():
            t = render_timed(page.renderer, both(sc, mode), base_dir=path.parent, workdir=folder / "sweep",
                             name=f"{mode}_{hgt}", keep_png=False)
            curves[label].append(metrics.flip(g, linear_of(t), linear=True)[1])
    sweep_chart(page, folder / "sweep.png", heights, curves, {k: [v > 0.1 for v in vs] for k, vs in curves.items()},
                 threshold=0.1, title="camera height over the quads (grazing at the left)",
                 xlabel="camera height (log scale)", ylabel="FLIP vs NumPy ground truth", xlog=True,
                 caption="Affine interpolation is exact only where depth is constant across a triangle; lowering the "
                         "camera stretches the depth range, and its error rises above FLIP 0.1.")
    write_csv(folder / "sweep.csv", [{"height": h_, **{k: v[i] for k, v in curves.items()}} for i, h_ in enumerate(heights)],
               ["height", *curves])
    page.data([folder / "sweep.csv"])


SPEC = PageSpec(
    "texture-coordinates", "Texture coordinate generation and animation",
    "slides 46–51, 60–61 (texgen, texture animation, perspective-correct interpolation)",
    """Texture coordinates can be computed instead of stored: object-linear or eye-linear generation takes a
        plane per coordinate (s = p·x), sphere and reflection maps take the view's reflection, and a texture matrix
        applied every frame animates them (flowing water, a conveyor belt: the GIFs below, one frame per 1/6 s).

        Coordinates are interpolated across a triangle perspective-correctly: (s/w, t/w, 1/w) are linear in screen
        space, (s, t) are not. Interpolating (s, t) themselves (affine, as early hardware did) bends the texture
        along the triangle's diagonal wherever depth varies across it; the sweep lowers the camera until it
        does.""",
    scenes=("texgen/texgen_gallery.json", "texgen/normal_map_texgen.json", "texgen/multitexture_texgen.json",
            "texgen/affine_vs_perspective.json", "texgen/texcoords_view.json", "texgen/lod_view.json",
            "texgen/mip_tint.json"),
    requires=("texgen/conveyor_belt.json", "texgen/flowing_water.json"),  # animated by the measurement
    measure=measure_texgen, baseline="perspective-correct")

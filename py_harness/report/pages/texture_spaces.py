"""The texture-spaces page: a sphere's coordinates from each source against their exact
formulas, timed, and swept over the tessellation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

from ...core import charts
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.sheets import rgb
from ...core.timing import render_timed
from ...families import texture_spaces as ts
from ..page import Page, PageSpec
from .common import linear_of, sweep_chart, timed

# Mean |Δ(s, t)| above 2 texels of 256 is a visibly displaced texture. Measured at 32 segments:
# 0.8 (planar) to 1.5 (box) texels; at 8 segments 10–17 (2026-12-13, lavapipe).
TEXEL_FAIL = 2.0


def _scalar_map(m: np.ndarray, path: Path, vmax: float) -> None:
    import matplotlib

    colours = matplotlib.colormaps["magma"](np.clip(m / vmax, 0, 1))[..., :3]
    Image.fromarray((colours * 255 + 0.5).astype(np.uint8)).save(path)


def measure_texture_spaces(page: Page) -> None:
    """The sphere's coordinates from each source against their exact formulas
    (:mod:`py_harness.families.texture_spaces`), timed, and swept over the tessellation."""
    folder = page.dir / "sources"
    side = 128 if page.quick else 256
    page.heading("one sphere, five sources of coordinates, against their exact formulas")
    page.scene_json(Path("sphere_spherical.json"), json.dumps(ts.sphere_scene("spherical", 32, side), indent=1),
                    title="the measured scene, spherical projector (py_harness/families/texture_spaces.py)")
    rows, items, shots, maps = [], [], [], []
    for src in ts.SOURCES:
        sc = ts.sphere_scene(src, 32, side)
        t = timed(page, sc, base_dir=SCENES_DIR, workdir=folder, name=src)
        lin = linear_of(t)
        uv, hit = ts.exact(sc)
        err, m = ts.error_texels(lin, uv[src], hit & (lin[..., 2] < 0.5))  # blue: the background
        _scalar_map(m, folder / f"{src}.error.png", 4.0)
        items += [(t.png, f"{src}: (s, t) as (red, green), {t.time_ms:.3f} ms"),
                  (folder / f"{src}.error.png", f"{src}: |Δ(s, t)| vs exact, 0 (black) to 4 texels (yellow); "
                                                f"mean {err:.2f}")]
        shots.append((src, rgb(t.png)))
        maps.append(m)
        rows.append({"label": src, "family": "hardware" if src in ("natural", "planar") else "shader",
                     "error": err, "time_ms": t.time_ms})
        page.add_headline(src, err, "mean |Δ(s, t)| vs the exact formula (texels of 256²), 32 segments", t.time_ms,
                          "ms/frame", baseline="natural")
    page.gallery(items)
    page.magnifier(shots, folder / "magnified.png", err_maps=maps)
    front = charts.error_vs_time(rows, folder / "chart.png", err_key="error", title="coordinate sources: error "
                                 "against time", time_label="median time per frame (ms, log scale)")
    page.figure(folder / "chart.png", "mean |Δ(s, t)| in texels (hardware colour: per vertex; shader: per fragment) "
                                      f"against time; Pareto front: {', '.join(front)}")
    page.note("The floor of about 0.3–0.5 texels is the gradient's 8-bit texels. Natural UVs follow the spherical "
              "formula at the vertices, so the two differ only in where the formula is evaluated; the rest of the "
              "error is the tessellation: a pixel of the flat triangle is not the point of the sphere behind it.")
    segs = [8, 16, 64] if page.quick else [6, 8, 12, 16, 32, 64, 128]
    small = 96 if page.quick else 192
    curves = {src: [] for src in ts.SOURCES}
    for n in segs:
        for src in ts.SOURCES:
            sc = ts.sphere_scene(src, n, small)
            lin = linear_of(render_timed(page.renderer, sc, base_dir=SCENES_DIR, workdir=folder / "sweep",
                                    name=f"{src}_{n}", keep_png=False))
            uv, hit = ts.exact(sc)
            curves[src].append(ts.error_texels(lin, uv[src], hit & (lin[..., 2] < 0.5))[0])
    sweep_chart(page, folder / "sweep.png", segs, curves, {k: [v > TEXEL_FAIL for v in vs] for k, vs in curves.items()},
                 threshold=TEXEL_FAIL, title="sphere tessellation (segments around; rings = segments / 2)",
                 xlabel="segments (log scale)", ylabel="mean |Δ(s, t)| (texels of 256²)", xlog=True, ylog=True,
                 caption=f"Coarse spheres displace every source's coordinates (mean above {TEXEL_FAIL:g} texels).")
    write_csv(folder / "sweep.csv", [{"segments": n, **{k: v[i] for k, v in curves.items()}} for i, n in enumerate(segs)],
               ["segments", *curves])
    page.data([folder / "sweep.csv"])


SPEC = PageSpec(
    "texture-spaces", "Texture spaces and projectors", "slides 9–12 (texture spaces, texture projectors)",
    """A texture lives in its own (u, v) space. Getting it onto a surface takes a parametrisation from object
        space to parameter space, and rendering then maps object space to the image. The coordinates either come with
        the model (authored in a modelling program, as in the OBJ file below) or a projector makes them from the
        geometry: planar, cylindrical or spherical.

        The shapes show where each projector puts its seams and where it stretches the texture: a sphere's poles
        pinch the texture together, a cylinder's cap gets a smeared projection, a plane stretches the texture along
        whatever it does not face. These scenes are lit, which the NumPy ground-truth model does not cover, so they
        have no error map; the measurement below renders an unlit sphere whose colours are its coordinates and
        compares each source with its exact formula.""",
    scenes=("texture_spaces",), measure=measure_texture_spaces, baseline="natural")

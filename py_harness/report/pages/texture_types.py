"""The texture-types page: 1D and 3D textures — the scenes, 3D against 2D at the same texel
count, and the two sweeps (``py_harness.families.texture_types``)."""

from __future__ import annotations

from ...core import charts
from ...families import texture_types
from ..page import Page, PageSpec


def measure_texture_types(page: Page) -> None:
    out = page.dir / "bench"
    res = texture_types.run(out, quick=page.quick, renderer=page.renderer)
    b = res["benchmark"]
    page.heading("3D against 2D at the same texel count")
    page.table(["texture", "mip generation ms", "main pass ms"],
               [[kind, b["medians"][kind]["mip_ms"], b["medians"][kind]["main_ms"]] for kind in ("2d", "3d")],
               caption=f"{b['texels']} texels each (64³, 512²); medians of one service's renders; 3D / 2D: "
                       f"mip generation {b['ratio_3d_over_2d']['mip_ms']:.2f}×, main pass {b['ratio_3d_over_2d']['main_ms']:.2f}×")
    page.heading("the sweeps")
    fails = res["fails"]
    page.figure(out / "texture_types_1d.png", "1D stripes at falling elevation, each method's mean |error| over the plane "
                                              "against the reference; × marks a method whose error is above "
                                              f"{texture_types.ISOTROPIC}'s at that elevation")
    page.table(["elevation °", "method", "mean |error|", "main pass ms", "fails"],
               [[r["elevation_deg"], r["method"], r["error"], r["main_ms"],
                 "yes" if r["elevation_deg"] in fails["grazing_1d"].get(r["method"], ()) else ""] for r in res["grazing_1d"]],
               caption="failure region per method (error above trilinear's): " + "; ".join(
                   f"{m} at {', '.join(f'{x:g}°' for x in xs) or 'no elevation'}" for m, xs in fails["grazing_1d"].items()))
    page.figure(out / "texture_types_3d.png", "the trilinear 3D chain against the reference as one pixel's footprint spans "
                                              "more slices along r; × marks a point where its mean |error| is above "
                                              f"{texture_types.FAIL_ERROR}")
    page.table(["slices per pixel", "method", "mean |error|", "main pass ms", "fails"],
               [[r["slices_per_pixel"], r["method"], r["error"], r["main_ms"],
                 "yes" if r["slices_per_pixel"] in fails["slice_spacing_3d"].get(r["method"], ()) else ""]
                for r in res["slice_spacing_3d"]],
               caption="failure region of the 3D chain, in slices per pixel: " + (", ".join(
                   f"{x:g}" for x in fails["slice_spacing_3d"].get("trilinear_3d", ())) or "no point"))
    points = texture_types.error_time_points(res)
    for kind, title in (("1d", "1D stripes at the lowest elevation"), ("3d", "3D slices: one slice per pixel")):
        path = out / f"texture_types_error_time_{kind}.png"
        front = charts.error_vs_time(points[kind], path, err_key="error", title=f"{title}: error against time",
                                     time_label="main pass GPU time (ms, log scale)")
        page.figure(path, f"mean |error| against the reference (y) and main pass time (x); Pareto front: {', '.join(front)}")
    page.data([out / "texture_types.json"])


SPEC = PageSpec(
    "texture-types", "Texture types: 1D and 3D textures",
    "slides 8, 11–12, 46–48 (the spatial layouts of textures, solid texturing, texgen's s, t, r, q)",
    """A 1D texture is read with s alone: contour lines come from a stripe texture addressed by object-linear
        texgen. A 3D texture is read with (s, t, r): solid texturing carves wood or marble out of a volume, with no
        surface parametrisation at all. Both have their own mip chains; the sweeps drive each into its failure
        region: 1D stripes seen at grazing angles, and 3D slices as thick as a pixel's footprint is deep.""",
    scenes=("texture_types",),
    measure=measure_texture_types, baseline="reference")

"""The multipass page: ``chart multipass``'s mirrors, environment maps and impostors, with their
sweeps."""

from __future__ import annotations

from ...core import charts
from ..page import Page, PageSpec
from .common import chart_data, multipass_chart, sweep_chart


def measure_multipass(page: Page) -> None:
    """``chart multipass``'s mirrors, environment maps and impostors: images, headline rows and
    their sweeps with the failure regions marked."""
    rows, out = multipass_chart(page)
    page.figure(out / "multipass_images.png", "the chart's images side by side; below each, the same crop magnified "
                                              "by nearest neighbour", pixelated=True)
    folder = page.dir / "multipass"
    folder.mkdir(parents=True, exist_ok=True)
    # planar mirrors: two methods, no ground truth — each measured against the other
    mir = [r for r in rows if r["family"] == "mirror"]
    if mir:
        page.heading("planar mirrors: stencil against render to texture")
        page.table(["sweep", "value", "method", "FLIP vs the other", "GPU ms", "target bytes", "total bytes"],
                   [[r["sweep"], r["value"], r["method"], r["flip_vs_other"], r["gpu_ms"], r["target_bytes"],
                     r["total_bytes"]] for r in mir])
        big = [r for r in mir if r["sweep"] == "size" and r["value"] == [x for x in mir if x["sweep"] == "size"][-1]["value"]]
        pts = []
        for r in big:
            page.add_headline(r["method"], r["flip_vs_other"], f"FLIP vs the other method ({r['value']}; no ground "
                              "truth)", r["gpu_ms"], "GPU ms/frame", group="planar mirror", baseline="stencil")
            pts.append({"label": r["method"], "family": "hardware", "flip": r["flip_vs_other"], "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "mirror.png", title="planar mirror: agreement against time",
                                     time_label="GPU time per frame, all passes (ms, log scale)")
        page.figure(folder / "mirror.png", f"FLIP between the two methods against GPU time; Pareto front: {', '.join(front)}")
        el = [r for r in mir if r["sweep"] == "elevation" and r["method"] == "stencil"]
        if el:
            xs = [r["value"] for r in el]
            c = {"FLIP, stencil vs render to texture": [r["flip_vs_other"] for r in el]}
            sweep_chart(page, folder / "mirror_elevation.png", xs, c, {k: [v > 0.05 for v in vs] for k, vs in c.items()},
                         threshold=0.05, title="mirrors against camera elevation (grazing at the left)",
                         xlabel="camera height over the mirror", ylabel="mean FLIP between the two",
                         caption="The two methods agree down to grazing views (FLIP above 0.05 would be a visible "
                                 "difference).")
    env = [r for r in rows if r["family"] == "environment"]
    if env:
        page.heading("environment maps: rendered every frame against six images")
        page.table(["cube size", "source", "share of wrong pixels vs analytic", "largest error", "GPU ms", "total bytes"],
                   [[r["value"], r["method"], r["wrong_pixels"], r["max_error"], r["gpu_ms"], r["total_bytes"]]
                    for r in env])
        n = max(r["value"] for r in env)
        pts = []
        for r in env:
            if r["value"] == n:
                lab = "static (six images)" if r["method"] == "static" else "dynamic (six passes a frame)"
                page.add_headline(lab, r["wrong_pixels"], f"share of pixels off the analytic cube lookup by > 0.1 "
                                  f"({n}² faces)", r["gpu_ms"], "GPU ms/frame", group="environment map",
                                  baseline="static (six images)")
                pts.append({"label": lab, "family": "hardware" if r["method"] == "static" else "shader",
                            "flip": r["wrong_pixels"], "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "environment.png", err_key="flip",
                                     title="environment map: error against time",
                                     time_label="GPU time per frame, all passes (ms, log scale)")
        page.figure(folder / "environment.png", f"share of wrong pixels (y) against time; Pareto front: {', '.join(front)}")
        xs = sorted({r["value"] for r in env})
        c = {m: [next(r["wrong_pixels"] for r in env if r["method"] == m and r["value"] == x) for x in xs]
             for m in ("dynamic", "static")}
        sweep_chart(page, folder / "environment_sizes.png", xs, c, {k: [v > 0.01 for v in vs] for k, vs in c.items()},
                     threshold=0.01, title="environment map: cube face size", xlabel="cube face size (texels, log scale)",
                     ylabel="share of pixels off the analytic lookup", xlog=True,
                     caption="Too small a cube moves the walls' edges in the reflection (more than 1% of the "
                             "sphere's pixels wrong).")
    mips = [r for r in rows if r["family"] == "environment mips"]
    if mips:
        page.heading("environment maps with cube mip chains: the mirror sphere minified")
        page.table(["sphere image (px)", "texels per pixel", "cube filter", "RMSE vs ray-traced truth", "GPU ms", "mipgen wall ms", "total bytes"],
                   [[r["value"], r["texels_per_pixel"], r["method"], r["rmse"], r["gpu_ms"], r["mipgen_wall_ms"], r["total_bytes"]] for r in mips])
        smallest = min(r["value"] for r in mips)
        pts = []
        for r in mips:
            if r["value"] == smallest:
                page.add_headline(f"cube {r['method']}", r["rmse"], f"RMSE against the ray-traced mirror sphere ({smallest}² px)",
                                  r["gpu_ms"], "GPU ms/frame", group="cube mips", baseline="cube level 0")
                pts.append({"label": f"cube {r['method']}", "family": "hardware", "flip": r["rmse"], "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "cube_mips.png", err_key="flip", title="cube sampling: error against time",
                                     time_label="GPU time per frame (ms, log scale)")
        page.figure(folder / "cube_mips.png", f"RMSE (y) against time at {smallest}² px; Pareto front: {', '.join(front)}")
        xs = sorted({r["value"] for r in mips}, reverse=True)
        c = {m: [next(r["rmse"] for r in mips if r["method"] == m and r["value"] == x) for x in xs] for m in sorted({r["method"] for r in mips})}
        sweep_chart(page, folder / "cube_mips_sweep.png", xs, c, {k: [v > 0.1 for v in vs] for k, vs in c.items()},
                     threshold=0.1, title="cube sampling: the reflection minified", xlabel="sphere image side (px, log scale; smaller = more minified)",
                     ylabel="RMSE against the ray-traced truth", xlog=True,
                     caption="Level-0 sampling aliases as the reflection shrinks (RMSE above 0.1); the mip chains follow it down.")
    for r in (r for r in rows if r["family"] == "cube seams"):
        page.table(["cube seams (4² single-colour faces, magnified)", "sphere pixels scored", "pixels blending two faces", "share"],
                   [["level 0, bilinear", r["pixels"], r["mixed_pixels"], r["mixed_fraction"]]])
    imp = [r for r in rows if r["family"] == "impostor"]
    if imp:
        page.heading("dynamic impostors: a captured image as the view moves away")
        page.add_headline("real object", 0.0, "FLIP vs the real object (itself)", imp[0]["real_gpu_ms"], "GPU ms/frame",
                          group="dynamic impostor", baseline="real object")
        pts = [{"label": "real object", "family": "reference", "flip": 0.0, "time_ms": imp[0]["real_gpu_ms"]}]
        for r in imp:
            page.add_headline(f"impostor at {r['value']}°", r["flip_vs_other"], "FLIP vs the real object",
                              r["gpu_ms"], "GPU ms/frame", group="dynamic impostor")
            pts.append({"label": f"impostor {r['value']}°", "family": "shader", "flip": r["flip_vs_other"],
                        "time_ms": r["gpu_ms"]})
        front = charts.error_vs_time(pts, folder / "impostor.png", title="impostor: error against time",
                                     time_label="GPU time per frame, all passes (ms, log scale)")
        page.figure(folder / "impostor.png", f"FLIP against the real object, against time; Pareto front: {', '.join(front)}. "
                                             "The impostor's frame includes its capture (the chart re-captures each frame).")
        xs = [r["value"] for r in imp]
        c = {"impostor vs the real object": [r["flip_vs_other"] for r in imp]}
        sweep_chart(page, folder / "impostor_angle.png", xs, c, {k: [v > 0.05 for v in vs] for k, vs in c.items()},
                     threshold=0.05, title="impostor: camera angle from the capture direction",
                     xlabel="degrees from the capture direction", ylabel="mean FLIP vs the real object",
                     caption="A flat image holds while the view stays near the capture direction (FLIP above 0.05).")
    chart_data(page, out)


SPEC = PageSpec(
    "multipass", "Multipass rendering: mirrors, environment maps, impostors",
    "slides 73–79 (multipass rendering, render to texture, stencil)",
    """A second pass can add what one pass cannot. A planar mirror is the scene reflected in the mirror's
        plane: either drawn directly where the stencil buffer marks the mirror (stencil method), or rendered into a
        texture with a clip plane and looked up projectively on the mirror (render to texture). An environment map
        is the scene seen from a point into the six faces of a cube, rendered every frame or given as six images;
        a shiny object looks its reflection up there. A dynamic impostor is an object rendered into a texture once
        and drawn as a flat billboard, right only while the view stays near the capture direction.

        The mirrors have no ground truth here: the two methods are measured against each other. The environment
        map has one (the analytic cube lookup of a sphere in a coloured box), the impostor is measured against the
        real object.""",
    scenes=("multipass/mirror_*.json", "multipass/environment_*.json", "multipass/impostor.json"),
    chart="multipass", measure=measure_multipass, splits=True)

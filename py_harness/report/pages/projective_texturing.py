"""The projective-texturing page: ``chart projection`` (shadow maps against the exact shadow),
the failures magnified, and the reverse-projection remedies, timed."""

from __future__ import annotations

import numpy as np

from ...core import charts
from ...core.paths import SCENES_DIR
from ...core.scenes import fit, load_scene, variant
from ...core.sheets import rgb, srgb_png
from ...core.timing import render_timed
from ...families import projection
from ..page import Page, PageSpec
from .common import linear_of, sweep_chart, timed

SHADOW_FAIL = 0.01  # acne or leak on more than 1% of the ground: visible


def shadow_failures(page: Page, projection) -> None:
    """The chart's scene at a setting from each failure region and one that works, beside the
    exact shadow, with the same crop magnified where they are most wrong."""
    page.heading("the failures, magnified: acne, peter-panning, a coarse map")
    folder = page.dir / "shadow_images"
    # (labels without "²": the magnifier's bitmap font has no such glyph)
    cases = [("bias 5e-4 + slope 1, 1024x1024 (works)", dict(constant=5e-4, slope=1.0, res=1024)),
             ("no bias: acne", dict(constant=0.0, slope=0.0, res=1024)),
             ("constant bias 0.1: peter-panning", dict(constant=0.1, slope=0.0, res=1024)),
             ("64x64 map: blocky edge", dict(constant=5e-4, slope=1.0, res=64))]
    ground, shadowed, _ = projection.analytic_shadow()
    exact = None
    items, shots, maps = [], [], []
    for k, (label, kw) in enumerate(cases):
        sc = projection.shadow_scene(**kw)
        t = render_timed(page.renderer, sc, base_dir=SCENES_DIR, workdir=folder, name=f"case{k}")
        lit = linear_of(render_timed(page.renderer, projection.unshadowed(sc), base_dir=SCENES_DIR, workdir=folder,
                                name="lit", keep_png=False))
        if exact is None:  # the exact image: the unshadowed light where the slab test sees the light
            ex = lit.copy()
            ex[..., :3] *= np.where(ground & shadowed, 0.0, 1.0)[..., None]
            exact = srgb_png(ex, folder / "exact.png")
            items.append((folder / "exact.png", "exact hard shadow (slab test per pixel)"))
            shots.append(("exact", exact))
        m = projection.measure(linear_of(t), lit[..., 0])
        items.append((t.png, f"{label}: acne {m['acne']:.4f}, leak {m['leak']:.4f}, mean |error| {m['error']:.4f}"))
        shots.append((label, rgb(t.png)))
        maps.append(np.where(ground, np.abs(np.nan_to_num(m["vis"]) - (~shadowed)), 0.0))
    page.gallery(items)
    # the crop where the edge cases are wrong (acne is wrong everywhere, so it does not choose)
    page.magnifier(shots, folder / "magnified.png", err_maps=[maps[0]] + maps[2:])


def measure_projection(page: Page) -> None:
    """``chart projection`` through the service: shadow maps against the exact shadow (resolution
    × filter, and the sweeps with their failure regions marked), and the reverse-projection
    remedies, timed."""
    out = page.dir / "chart"
    summary = projection.run(out, quick=page.quick, renderer=page.renderer, executor=page.ctx.executor)
    rows = summary["rows"]
    page.heading("shadow maps against the exact hard shadow")
    page.figure(out / "projection.png", "chart projection: error against time by resolution × filter, and the sweeps")
    rf = [r for r in rows if r["family"] == "resolution×filter"]
    pts = [{"label": f"{r['filter']} {r['resolution']}²", "family": "hardware" if r["filter"] != "pcf 5×5" else "shader",
            "flip": r["error"], "time_ms": (r["main_gpu_ms"] or 0) + (r["shadow_gpu_ms"] or 0)} for r in rf]
    front = charts.error_vs_time(pts, page.dir / "shadow_cost.png", title="shadow maps: error against time",
                                 time_label="GPU ms, shadow depth pass + main pass (log scale)")
    page.figure(page.dir / "shadow_cost.png", "mean |visibility − exact| over the ground against GPU time; Pareto "
                                              f"front: {', '.join(front)}")
    res = 1024 if any(r["resolution"] == 1024 for r in rf) else max(r["resolution"] for r in rf)
    metric = "mean |visibility − exact shadow| over the ground"
    for p, r in zip(pts, rf):
        if r["resolution"] == res:
            page.add_headline(r["filter"], r["error"], metric, p["time_ms"], "GPU ms (depth + main pass)",
                              group=f"shadow map filter, {res}²", baseline="nearest")
    pl = [r for r in rows if r["family"] == "point light" and r["resolution"] == res]
    for r in pl:  # a point light's cube: six depth passes
        page.add_headline(r["filter"], r["error"], metric + " (four boxes around a point light)",
                          (r["main_gpu_ms"] or 0) + (r["shadow_gpu_ms"] or 0), "GPU ms (six depth passes + main pass)",
                          group=f"point light cube shadow map, {res}²", baseline="nearest")
    for p, r in zip(pts, rf):
        if r["filter"] == "nearest":
            page.add_headline(f"{r['resolution']}²", r["error"], metric, p["time_ms"], "GPU ms (depth + main pass)",
                              group="shadow map resolution, nearest", baseline=f"{res}²")
    sweeps = [("bias", "constant_bias", "constant depth bias", True), ("slope bias", "slope_bias", "slope-scaled bias", True),
              ("grazing", "elevation_deg", "light elevation (degrees)", False),
              ("near/far", "far_over_near", "spot light far / near", True)]
    for fam, key, xlabel, xlog in sweeps:
        sel = [r for r in rows if r["family"] == fam]
        if not sel:
            continue
        xs = [r[key] for r in sel]
        c = {"acne (lit → shadowed)": [r["acne"] for r in sel], "leak (shadowed → lit)": [r["leak"] for r in sel],
             "mean |error|": [r["error"] for r in sel]}
        fails = {k: [v > SHADOW_FAIL for v in c[k]] for k in ("acne (lit → shadowed)", "leak (shadowed → lit)")}
        sweep_chart(page, page.dir / f"sweep_{key}.png", xs, c, fails, threshold=SHADOW_FAIL, title=f"shadow map: {fam}",
                     xlabel=xlabel + (" (log scale)" if xlog else ""), ylabel="share of ground pixels", xlog=xlog,
                     caption=f"{fam}: acne or leaking on more than {SHADOW_FAIL:.0%} of the ground is a failure.")
    page.data([out / "projection.csv", out / "projection.json"])
    shadow_failures(page, projection)
    page.heading("reverse projection: the light a projector throws behind itself, and its remedies")
    page.figure(out / "reverse_projection.png", "every remedy side by side, with the light left on the wall behind")
    path = SCENES_DIR / "projection" / "reverse_projection.json"
    base = fit(load_scene(path), page.ctx.max_side)
    for remedy, light in summary["reverse_projection"].items():
        t = timed(page, variant(base, {"/projectors/0/reverse": remedy}), base_dir=path.parent,
                  workdir=page.dir / "reverse", name=remedy)
        page.add_headline(remedy, light, "light on the wall behind the projector (exact: 0)", t.time_ms, "ms/frame",
                          group="reverse projection remedy", baseline="none")
    page.note("No ground-truth renders of the projected slides: the NumPy model covers unlit scenes only. The "
              "shadow errors are against the exact shadow of a point-sized light (slab test per pixel).")


SPEC = PageSpec(
    "projective-texturing", "Projective texturing and shadows", "slides 52–59, 62–71 (projective texturing, shadows, Doom 3)",
    """Projective texturing maps each point through a projector's view and projection to homogeneous
        (s, t, r, q), divided by q per fragment, so a slide is projected onto the scene, and behind the projector
        too (where q < 0) unless a remedy rejects it: back-face culling, a clip plane, attenuation or a test of q.

        Comparing r/q with a depth map seen from the light turns the projector into a shadow. The depth map is
        sampled, so a surface shadows itself where its own depth rounds below the map's (acne) unless a bias
        pushes the comparison away, and too much bias lets light leak under the occluder (peter-panning). The
        sweeps drive bias, grazing light and the depth range into those failures; the chart weighs resolution and
        filtering (nearest, the 2×2 hardware comparison, PCF) against their time. A point light needs six such
        depth maps, one per cube face.""",
    scenes=("projection/doom3_projector.json", "projection/reverse_projection*.json",
            "projection/shadow_*.json", "projection/point_light_room.json"), chart="projection",
    measure=measure_projection, splits=True)

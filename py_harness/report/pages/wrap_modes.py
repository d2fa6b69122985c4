"""The wrap-modes page: the filtering sweeps' wrap_modes sweep, and each address mode's error and
time with trilinear filtering."""

from __future__ import annotations

import numpy as np

from ...core import charts
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...families.filtering import methods, sweeps
from ..page import Page, PageSpec
from .common import QUICK_FILTERING, sweep_figures, timed


def measure_wrap(page: Page) -> None:
    """The wrap_modes sweep (:mod:`py_harness.families.filtering.sweeps`) and, per address mode, trilinear's error on the sweep's
    scenes (exact ground truth) and its time on them."""
    out = page.dir / "sweep"
    labels = QUICK_FILTERING if page.quick else None
    summary = sweeps.run(out, quick=page.quick, names=["wrap_modes"], method_labels=labels, renderer=page.renderer)
    page.heading("every address mode across tile seams and at the border")
    sweep_figures(page, summary, out)
    s = summary["sweeps"][0]
    frames = sorted((out / "wrap_modes").glob("*.png"))
    page.gallery([(f, str(x)) for f, x in zip(frames, s["x"])])
    page.data([out / "sweeps.csv", out / "sweeps.json"])
    # the headline: one row per address mode, trilinear filtering (the hardware default)
    host = "trilinear"
    curve = s["curves"].get(host)
    if curve is None:
        return
    pts = sweeps.SWEEPS["wrap_modes"].build(page.quick, out / "textures")
    m = methods.by_label(host)
    by_mode: dict[str, dict] = {}
    for p, fl in zip(pts, curve["flip"]):
        name = p.info["mode"] if p.info["border"] is None else f"{p.info['mode']} ({p.info['border']})"
        t = timed(page, methods.apply(p.scene, m), base_dir=SCENES_DIR, workdir=out / ".timing", name="t")
        d = by_mode.setdefault(name, {"label": name, "family": "hardware", "flips": [], "times": []})
        d["flips"].append(fl)
        d["times"].append(t.time_ms)
    rows = []
    for d in by_mode.values():
        d["flip"] = float(np.mean(d["flips"]))
        d["time_ms"] = float(sum(d["times"]))
        rows.append(d)
        page.add_headline(d["label"], d["flip"], f"FLIP vs exact box filter, {host}, mean of magnified + minified",
                          d["time_ms"], "ms (both views)")
    chart = out / "wrap_cost.png"
    front = charts.error_vs_time(rows, chart, title=f"address modes with {host}: error against time",
                                 time_label="GPU time of the magnified + minified view (ms, log scale)")
    page.figure(chart, f"per address mode: {host}'s FLIP against the exact ground truth, against time; Pareto front: "
                       f"{', '.join(front)}")
    write_csv(out / "wrap_cost.csv", rows, ["label", "flip", "time_ms"])
    page.data([out / "wrap_cost.csv"])


SPEC = PageSpec(
    "wrap-modes", "Wrap modes and procedural textures", "slide 13 (texture functions: repeat, mirror, clamp, border)",
    """Texture coordinates outside [0, 1] are folded back by the sampler's address mode: repeat tiles the image,
        mirror_repeat flips every other tile (so the seams match), clamp_to_edge stretches the edge texels outwards
        and clamp_to_border paints a border colour. A procedural texture is made from a formula instead of an image
        (a checker, value noise) and is sampled the same way.

        The sweep below renders every mode magnified (the seams are visible texel by texel) and minified (several
        tiles fall into one pixel) and compares each filtering method with the exact box-filtered ground truth. The
        failures it marks at clamp_to_edge minified are inherent: a mip level's edge texel is already the average of
        texels inwards, so no method that reads mip levels gets the stretched level-0 edge.""",
    scenes=("wrap_modes",), measure=measure_wrap, baseline="repeat")

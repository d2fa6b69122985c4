"""The blending page: every blend operation against NumPy, each timed, and the transparency scene
in every input order."""

from __future__ import annotations

import numpy as np

from ...core import charts
from ...core.paths import SCENES_DIR
from ...core.results import write_csv
from ...core.timing import render_timed
from ...families import blending
from ...families.multipass import scenes as mp
from ..page import Page, PageSpec
from .common import chart_data, linear_of, multipass_chart, sweep_chart, timed


def measure_blending(page: Page) -> None:
    """Every blend operation against NumPy (``chart multipass``'s equations), each timed on a
    scene of its own equations, and the transparency scene in every input order."""
    import itertools

    rows, out = multipass_chart(page)
    folder = page.dir / "blend"
    ops = [r for r in rows if r["family"] == "blend"]
    page.heading("C = Cs·S ⊕ Cd·D: every operation and factor against NumPy")
    page.table(["operation", "equations", "largest |error| vs NumPy"], [[r["method"], r["value"], r["max_error"]]
                                                                       for r in ops],
               caption="chart multipass: one cell per equation, the f16 target's rounding is the floor (2⁻¹⁰ near 1)")
    vocab = page.ctx.vocab
    cases = mp.blend_cases(vocab["blend_operation"], vocab["blend_factor"])
    cell = 16 if page.quick else 48
    pts = []
    opaque_cases = [({"operation": "add", "src_factor": "one", "dst_factor": "zero"},
                     {"operation": "add", "src_factor": "one", "dst_factor": "zero"})]
    for label, sel in [("opaque (no blending)", opaque_cases)] + [
            (op, [c for c in cases if c[0]["operation"] == op]) for op in vocab["blend_operation"]]:
        n_eq = len(sel)
        sel = (sel * 25)[:25]  # the same 25 cells for every operation, so their times compare
        sc, centres = mp.blend_scene(sel, cell)
        if label.startswith("opaque"):
            for m in sc["materials"].values():
                m.pop("blend", None)
        t = timed(page, sc, base_dir=SCENES_DIR, workdir=folder, name=label.split()[0])
        lin = linear_of(t)
        err = max(float(np.max(np.abs(lin[y, x] - (mp.f16(mp.SRC) if label.startswith("opaque")
                                                      else mp.expected_blend(c, a)))))
                  for (c, a), (y, x) in zip(sel, centres))
        page.add_headline(label, err, "largest |error| vs NumPy's C = Cs·S ⊕ Cd·D", t.time_ms, "ms/frame",
                          baseline="opaque (no blending)")
        pts.append({"label": label, "family": "reference" if label.startswith("opaque") else "hardware", "flip": err,
                    "time_ms": t.time_ms, "equations": n_eq})
    page.gallery([(folder / f"{p['label'].split()[0]}.png", f"{p['label']}: {p['equations']} equations, largest error "
                   f"{p['flip']:.2g}, {p['time_ms']:.3f} ms") for p in pts])
    front = charts.error_vs_time(pts, folder / "chart.png", title="blending: error against time",
                                 time_label="median time per frame (ms, log scale)")
    page.figure(folder / "chart.png", f"largest error against NumPy (y) against time per frame, each scene {cell}-pixel "
                                      f"cells of one operation's equations; Pareto front: {', '.join(front)}")
    write_csv(folder / "blend.csv", pts, ["label", "equations", "flip", "time_ms"])
    page.data([folder / "blend.csv"])
    page.heading("transparency: sorted back to front whatever the order in the scene")
    want = mp.expected_transparency()
    trows = []
    for order in itertools.permutations([0.3, 0.6, 0.9]):
        lin = linear_of(render_timed(page.renderer, mp.transparency_scene(list(order)), base_dir=SCENES_DIR, workdir=folder,
                                name="transparency", keep_png=False))
        trows.append([", ".join(map(str, order)), float(np.max(np.abs(lin[8, 8, :3] - want)))])
    page.table(["objects' z in the scene's order", "largest |error| vs ½·Cs + ½·Cd far to near"], trows)
    page.heading("sweep: transparent layers stacked over one pixel")
    sweep = blending.run(page.renderer, quick=page.quick)
    sweep_chart(page, folder / "layers.png", sweep["x"], sweep["curves"], sweep["fails"], threshold=sweep["threshold"],
                title="blending: error of N stacked layers against the exact composite",
                xlabel="layers over the pixel (log scale)", ylabel="largest |error| (linear light)", xlog=True, ylog=True,
                caption="Every blend rounds the f16 target; faint layers (small alpha) make each rounding count more. "
                        f"Failing above {sweep['threshold']:g} (one level of an 8-bit linear target).")
    write_csv(folder / "layers.csv", [{"layers": n, **{k: v[i] for k, v in sweep["curves"].items()}}
                                      for i, n in enumerate(sweep["x"])], ["layers", *sweep["curves"]])
    page.data([folder / "layers.csv"])
    page.note("The multitexturing page shows where multipass blending fails (geometry that differs between passes).")
    chart_data(page, out)


SPEC = PageSpec(
    "blending", "Framebuffer blending", "slides 80–81 (framebuffer blending, transparency)",
    """Blending combines the fragment's colour (source) with the colour already in the framebuffer
        (destination): C = Cs·S ⊕ Cd·D, with ⊕ one of add, subtract, reverse subtract, min or max and the factors
        S and D chosen from the colours and alphas of both, or a constant. Transparency is C = αs·Cs + (1 − αs)·Cd,
        which is only right when the surfaces arrive back to front: footprint sorts them.

        Every equation is rendered on known colours and compared with a NumPy evaluation; the error is the f16
        target's rounding.""",
    scenes=("blending",), chart="multipass",
    measure=measure_blending, baseline="opaque (no blending)", splits=True)

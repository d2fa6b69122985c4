"""The ambient-occlusion page: the bakes' noise against rays, and the exact occlusion next to a
wall."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...families import bake
from ..page import Page, PageSpec
from .common import analytic_sweep, bake_noise

# Failure threshold of the analytic check: the error a reader would see as wrong light.
# Mean |AO − exact| next to the wall; measured 0.105 / 0.052 / 0.026 at
# 4 / 16 / 64 rays a texel (64² atlas): Monte Carlo noise, ∝ 1/√N.
AO_ERROR = 0.03


def ao_analytic(page: Page) -> None:
    """A floor next to a wall, its ambient occlusion baked with rising rays per texel, against
    one minus the wall's form factor at the texel centres."""
    page.heading("measured against the exact occlusion: a floor next to a wall")
    page.para("Next to a wall the exact ambient occlusion of a floor point is one minus the wall's form factor, "
              "the cosine-weighted share of the hemisphere the wall covers (Lambert's formula for a polygon). The "
              "bake estimates it with N cosine-weighted rays per texel; its error is noise that falls like 1/√N, and "
              "the sweep marks the ray counts whose mean error is still visible.")
    page.scene_json(Path("floor_and_wall.json"), json.dumps(bake.floor_and_wall(), indent=1),
                    title="the analytic scene (py_harness/families/bake.py)")
    counts = [4, 16, 64] if page.quick else [4, 16, 64, 256, 1024]
    size = 64 if page.quick else 128

    def measure(info, maps):
        floor = next(c for c in info["charts"] if c["object"] == 0)
        ys, xs = bake.chart_texels(info, floor)
        p = bake.texel_world(info, floor, xs, ys)
        near = (p[..., 0] < 0.95) & (np.abs(p[..., 2]) < 1.0)  # the floor in front of the wall, off its ends
        return np.abs(maps["ambient_occlusion"][ys, xs, 0] - (1 - bake.wall_share(p)))[near].mean()

    analytic_sweep(page, key="ao_rays", values=counts, scene_of=lambda n: bake.floor_and_wall(size, n),
                    measure=measure, threshold=AO_ERROR, xlabel="rays per texel (log scale)",
                    ylabel="mean |AO − exact| on the floor", title="ambient occlusion rays per texel",
                    group="exact occlusion next to a wall, by rays", metric="mean |AO − exact| (1 − form factor)",
                    label_of=lambda n: f"{n} rays/texel", cost_of=lambda n, secs: secs, cost_unit="s to bake",
                    image_kind="ambient_occlusion")


def measure_ambient_occlusion(page: Page) -> None:
    """The ambient occlusion bakes: noise against rays, and the exact check next to a wall."""
    bake_noise(page, "ambient_occlusion")
    ao_analytic(page)
    page.note("The scene at the top draws with its bake (per-object occlusion as a texture on UV set 1, and per "
              "vertex as a stage source); the measurements above are of the atlases the bake made.")


SPEC = PageSpec(
    "ambient-occlusion", "Ambient occlusion", "slides 41–42, 45 (ambient occlusion)",
    """Ambient occlusion is the light of a uniform, diffuse sky: the cosine-weighted share of the hemisphere
        from which a point sees the environment. Creases and contacts get less of it, which gives a scene its
        sense of contact without any light source. Baked per object (only the object occludes itself) it stays
        valid wherever the object moves; baked with the whole scene it holds contact shadows too.

        The bake casts N cosine-weighted rays per texel; the error is noise that falls like 1/√N. The atlases
        below are baked at rising N against a bake with 8× more rays, and next to a wall against the exact answer,
        one minus the wall's form factor.""",
    scenes=("ambient_occlusion",), requires=("multitexturing",), measure=measure_ambient_occlusion)

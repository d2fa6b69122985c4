"""`output.view: lod` for the shader filter methods: blue is the level each method reads, by
that method's own formula, checked against the same formula on the exact derivatives of the
plane of scenes/texgen/lod_view.json (see test_lod_view.py for how they are made). RIP maps
and summed-area tables choose a level per axis: blue holds the one along u, alpha 1 + the one
along v."""

from __future__ import annotations

import numpy as np
import pytest
from test_lod_view import SCENE, exact_derivatives

from py_harness.core.scenes import load_scene, variant

# Within this of the formula on at least SHARE of the pixels away from the edges (the
# requirement on λ).
MAX_ERROR, SHARE = 0.05, 0.99
BIAS, ANISO = 0.5, 8
LEVELS = 10  # the 1024² grid: levels 0 … 10


def ewa_level_of_detail(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """EWA's continuous level of detail for the footprint (a, b), and where it is magnified."""
    mxx, mxy, myy = (a[..., 0] ** 2 + b[..., 0] ** 2, a[..., 0] * a[..., 1] + b[..., 0] * b[..., 1],
                     a[..., 1] ** 2 + b[..., 1] ** 2)
    mean, spread = (mxx + myy) / 2, np.sqrt((mxx - myy) ** 2 / 4 + mxy**2)
    major2, minor2 = mean + spread, np.maximum(mean - spread, (mean + spread) / ANISO**2)
    lod = np.clip(0.5 * np.log2(minor2 / 3 + 1) + BIAS, 0, LEVELS)
    return lod, major2 <= 1.001


def method_levels(method: str, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """The level(s) `method` reads for the footprint (a, b) (level-0 texels, … × 2): blue, and
    the second axis's level where it has one (alpha − 1)."""
    la, lb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
    pmax, pmin = np.maximum(la, lb), np.maximum(np.minimum(la, lb), 1e-20)
    if method == "footprint_assembly":
        n = np.clip(np.ceil(pmax / pmin * (1 - 1e-4)), 1, ANISO)
        return np.clip(np.log2(pmax / n) + BIAS, 0, LEVELS), None
    if method == "ewa":
        lod, magnified = ewa_level_of_detail(a, b)
        return np.where(magnified, 0.0, np.floor(lod)), None  # one level: the floor
    if method == "ripmap":
        extent = np.maximum(np.abs(a), np.abs(b))
        lod = np.clip(np.log2(extent) + BIAS, 0, LEVELS)
        return lod[..., 0], lod[..., 1]
    if method == "summed_area":
        extent = (np.abs(a) + np.abs(b)) * 2**BIAS
        magnified = extent.max(-1) <= 1
        lod = np.where(magnified[..., None], 0.0, np.log2(np.maximum(extent, 1)))
        return lod[..., 0], lod[..., 1]
    if method == "reference":
        return np.zeros_like(la), None
    raise ValueError(method)


METHODS = ["footprint_assembly", "ewa", "ripmap", "summed_area", "reference"]


@pytest.mark.parametrize("method", METHODS)
def test_each_methods_level_follows_its_formula_on_the_exact_derivatives(renderer, method):
    over = {"method": method, "max_anisotropy": ANISO, "lod_bias": BIAS}
    if method == "reference":
        over["reference_samples"] = 2
    sc = variant(load_scene(SCENE), {f"/samplers/trilinear/{k}": v for k, v in over.items()})
    got = renderer.render(sc, base_dir=SCENE.parent).linear.astype(np.float64)
    a, b, _, away = exact_derivatives(sc)
    covered = got[..., 3] > 0
    sel = away & covered
    assert sel.sum() > 0.4 * sel.size
    blue, second = method_levels(method, a, b)
    if method == "footprint_assembly":
        # Leave out the pixels whose probe count differs between the exact ratio and the
        # GPU's (green, tested against the exact one in test_lod_view.py): the two sides of a
        # step of ⌈Pmax/Pmin⌉. Measured: 2.7% of the pixels.
        la, lb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
        n_exact = np.clip(np.ceil(np.maximum(la, lb) / np.minimum(la, lb) * (1 - 1e-4)), 1, ANISO)
        n_gpu = np.clip(np.ceil(got[..., 1] * (1 - 1e-4)), 1, ANISO)
        step = n_exact != n_gpu
        assert np.mean(step[sel]) < 0.05
        sel &= ~step
    if method == "ewa":
        # Leave out the two sides of each step of EWA's level: the pixels whose exact level is
        # within MAX_ERROR of an integer inside the chain (not held at its ends by the clamp),
        # where the GPU's rounding may take the other level.
        continuous, _ = ewa_level_of_detail(a, b)
        inside = (continuous > MAX_ERROR) & (continuous < LEVELS - MAX_ERROR)
        near = inside & (np.abs(continuous - np.round(continuous)) < MAX_ERROR)
        assert np.mean(near[sel]) < 0.25  # measured 0.19 (this scene's footprints crowd near level 1)
        sel &= ~near
    err = np.abs(got[..., 2] - blue)[sel]
    assert np.mean(err <= MAX_ERROR) >= SHARE, (np.quantile(err, [0.5, 0.99, 1.0]), np.mean(err <= MAX_ERROR))
    if second is None:
        assert np.all(got[..., 3][covered] == 1.0)
    else:
        err2 = np.abs(got[..., 3] - 1.0 - second)[sel]
        assert np.mean(err2 <= MAX_ERROR) >= SHARE, (np.quantile(err2, [0.5, 0.99, 1.0]), np.mean(err2 <= MAX_ERROR))
    # The scene spans two or more of the method's levels, so a constant would fail (except the
    # reference's, which is level 0 by definition; EWA's whole levels span 0 and 1 here).
    if method != "reference":
        assert np.ptp(blue[sel]) >= 1.0

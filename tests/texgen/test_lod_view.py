"""`output.view: lod` against the exact derivatives of a plane, and `mip_tint` against the level
the view says the sampler reads.

scenes/texgen/lod_view.json is a textured quad in y = 0 seen obliquely: NumPy casts rays
through each pixel centre and through points h = 1e-3 pixel to either side in x and in y, and
the central differences of the plane's (u, v) × texture size are the exact derivatives (to
about 1e-6 relative). λ = log2 of the longer derivative vector, the anisotropy ratio their
lengths' ratio. The GPU's dpdx/dpdy are differences between neighbouring pixels of a 2×2 quad,
so they are off by the footprint's change across one pixel: small away from the horizon and
the quad's edges (helper pixels outside the triangle extrapolate there), which are left out."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.core.paths import SCENES_DIR
from py_harness.core.scenes import load_scene, variant
from py_harness.oracles import analytic

SCENE = SCENES_DIR / "texgen" / "lod_view.json"
# λ within this of the exact value on at least SHARE of the covered pixels (the requirement).
MAX_LOD_ERROR, SHARE = 0.05, 0.99


def exact_derivatives(sc: dict):
    """(∂(s,t)/∂x, ∂(s,t)/∂y in level-0 texels, covered, away from the edges) of the scene's
    one quad from the exact screen derivatives."""
    w, h = sc["output"]["width"], sc["output"]["height"]
    quad = sc["objects"][0]["mesh"]["quad"]["corners"]
    x0, x1 = quad[0][0], quad[3][0]
    z0, z1 = quad[0][2], quad[1][2]
    size = sc["textures"]["grid"]["procedural"]["grid"]["size"]
    cam = analytic.Camera.from_scene(sc)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64) + 0.5

    def uv(dx, dy):
        o, d = cam.rays(w, h, xs + dx, ys + dy)
        p, t = analytic.intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
        return np.stack([(p[..., 0] - x0) / (x1 - x0) * size[0], (p[..., 2] - z0) / (z1 - z0) * size[1]], -1), t

    step = 1e-3
    ddx = (uv(step, 0)[0] - uv(-step, 0)[0]) / (2 * step)
    ddy = (uv(0, step)[0] - uv(0, -step)[0]) / (2 * step)
    centre, t = uv(0, 0)
    la, lb = np.linalg.norm(ddx, axis=-1), np.linalg.norm(ddy, axis=-1)
    inside = np.isfinite(t) & (t > 0) & np.all((centre >= 0) & (centre <= np.array(size)), axis=-1)
    # two pixels in from the quad's silhouette
    margin = 2.0 * np.maximum(la, lb)
    away = inside & np.all((centre > margin[..., None]) & (centre < np.array(size) - margin[..., None]), axis=-1)
    return ddx, ddy, inside, away


def exact_footprint(sc: dict):
    """(λ, Pmax/Pmin, covered, away from the edges) of the scene's one quad."""
    ddx, ddy, inside, away = exact_derivatives(sc)
    la, lb = np.linalg.norm(ddx, axis=-1), np.linalg.norm(ddy, axis=-1)
    return np.log2(np.maximum(la, lb)), np.maximum(la, lb) / np.minimum(la, lb), inside, away


def test_lod_view_matches_the_exact_derivatives_of_a_plane(renderer):
    sc = load_scene(SCENE)
    res = renderer.render(sc, base_dir=SCENE.parent)
    lam, ratio, inside, away = exact_footprint(sc)
    got = res.linear.astype(np.float64)
    covered = got[..., 3] > 0
    # The view marks exactly the pixels the quad covers (alpha 1), the rest alpha 0.
    assert np.count_nonzero(covered ^ inside) <= 0.01 * np.count_nonzero(inside)
    assert away.sum() > 0.4 * away.size, "the quad should cover a good part of the image"
    err = np.abs(got[..., 0] - lam)[away & covered]
    assert np.mean(err <= MAX_LOD_ERROR) >= SHARE, (np.quantile(err, [0.5, 0.99, 1.0]), np.mean(err <= MAX_LOD_ERROR))
    # ...and on every covered pixel, the edges' too, as the requirement reads (measured: all
    # 29,626 within 0.05, median 0.013, 99th percentile 0.030).
    every = np.abs(got[..., 0] - lam)[inside & covered]
    assert np.mean(every <= MAX_LOD_ERROR) >= SHARE, (np.quantile(every, [0.5, 0.99, 1.0]), np.mean(every <= MAX_LOD_ERROR))
    # The scene spans several levels, so a constant or a wrong scale would fail.
    assert np.ptp(lam[away]) > 2.0
    # The ratio: within 5% of the exact one on the same share.
    rel = np.abs(got[..., 1] / ratio - 1)[away & covered]
    assert np.mean(rel <= 0.05) >= SHARE, np.quantile(rel, [0.5, 0.99])
    # Blue, trilinear without anisotropy, bias or clamps: λ clamped to the texture's levels.
    levels = int(np.log2(max(sc["textures"]["grid"]["procedural"]["grid"]["size"]))) + 1
    assert np.allclose(got[..., 2][covered], np.clip(got[..., 0], 0, levels - 1)[covered], atol=2e-3)


@pytest.mark.parametrize("sampler, want", [
    ({"mipmap_filter": "nearest", "lod_bias": 1.0}, lambda lam, q: np.clip(np.ceil(np.clip(lam + 1.0, 0, 32) + 0.5) - 1, 0, q)),
    ({"max_anisotropy": 4}, None),
    ({"lod_min_clamp": 2.0, "lod_max_clamp": 3.0}, lambda lam, q: np.clip(lam, 2.0, 3.0)),
])
def test_the_hardware_level_follows_bias_clamps_anisotropy_and_the_mipmap_filter(renderer, sampler, want):
    sc = variant(load_scene(SCENE), {f"/samplers/trilinear/{k}": v for k, v in sampler.items()})
    got = renderer.render(sc, base_dir=SCENE.parent).linear.astype(np.float64)
    covered = got[..., 3] > 0
    lam, ratio, level = got[..., 0][covered], got[..., 1][covered], got[..., 2][covered]
    q = int(np.log2(1024))
    if want is None:  # anisotropy: log2(Pmax / N), N = min(ceil(ratio), 4)
        expect = np.clip(lam - np.log2(np.minimum(np.ceil(ratio), 4)), 0, q)
    else:
        expect = want(lam, q)
    # λ is stored as f16 and the shader rounds its f32 value: at a rounding boundary a pixel
    # may land one level off (measured: 0 to 0.1% of them); elsewhere equal to f16 precision.
    diff = np.abs(level - expect)
    assert np.mean(diff <= 2e-3) >= 0.995 and diff.max() <= 1.0 + 2e-3, (np.mean(diff <= 2e-3), diff.max())
    # λ itself is before bias and clamps: the same as the plain view's.
    plain = renderer.render(load_scene(SCENE), base_dir=SCENE.parent).linear[..., 0][covered]
    assert np.array_equal(lam, plain)


def test_mip_tint_shows_the_level_the_lod_view_says_is_read(renderer):
    # The lod scene's grid, tinted, read with nearest mip filtering and nearest texels: the tint
    # of each pixel names the level the sampler read; the lod view's blue says which it should.
    base = load_scene(SCENE)
    nearest = {"mag_filter": "nearest", "min_filter": "nearest", "mipmap_filter": "nearest"}
    sc = variant(base, {"/samplers/trilinear": nearest, "/textures/grid/mip_tint": True,
                        "/textures/grid/procedural": {"checker": {"size": [1024, 1024], "cell": 1024, "color_a": [0, 0, 0, 1]}}})
    shaded = renderer.render({**sc, "output": {**sc["output"], "view": "shaded"}}, base_dir=SCENE.parent).linear
    lod = renderer.render(sc, base_dir=SCENE.parent).linear
    covered = lod[..., 3] > 0
    # Black level 0 tinted: half the tint (0.5 × MIP_TINTS[k]) in linear light.
    tints = 0.5 * np.array([[1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 0, 0]], float)
    dist = np.linalg.norm(shaded[..., None, :3] - tints[None, None], axis=-1)
    read = np.argmin(dist, axis=-1)
    said = lod[..., 2].round().astype(int) % 8
    agree = np.mean((read == said)[covered])
    # Measured: 99.96% agree (the rest within rounding of a level boundary); asserted 99%.
    assert agree >= 0.99, agree
    assert len(np.unique(read[covered])) >= 3, "the scene should read several levels"


def test_mip_tint_is_refused_on_a_cube_texture(renderer, tmp_path):
    import json
    sc = variant(load_scene(SCENE), {"/textures/sky": {"cube": {"direction_gradient": {"size": 4}}, "mip_tint": True}})
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(sc))
    cp = renderer.run_raw(["render", path, "-o", tmp_path / "o.png"])
    assert cp.returncode == 2 and f"{path}: /textures/sky/mip_tint" in cp.stderr, cp.stderr


def test_the_png_is_the_legends_false_colour_of_lambda(renderer):
    from PIL import Image

    from py_harness.report.pages.texture_coordinates import lod_colour
    res = renderer.render(load_scene(SCENE), base_dir=SCENE.parent)
    png = np.asarray(Image.open(res.png_path).convert("RGB")).astype(int)
    covered = res.linear[..., 3] > 0
    want = (lod_colour(res.linear[..., 0][covered]) * 255).round().astype(int)
    # Rounding of the hue's components: at most one step apart.
    assert np.abs(png[covered] - want).max() <= 1
    assert np.all(png[~covered] == 64)

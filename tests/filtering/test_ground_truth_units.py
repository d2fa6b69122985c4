"""The NumPy ground truth's parts on tiny inputs, each against an independent computation (the
definition, brute force or a closed form): the box weights, the texture sampler, the samples'
strata and jitter, the UV transform, the image loop (rows, chunks, coverage) and ``resolves``.
Milliseconds each, so that mutation testing (docs/mutation-testing.md) can run them per mutant;
tests/filtering/test_ground_truth.py checks the whole against the renderer and the closed forms
at full size."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from py_harness.oracles import ground_truth as gt
from support.scenes_lib import texel_exact_scene

MODES = ["repeat", "mirror_repeat", "clamp_to_edge", "clamp_to_border"]


def address(i: np.ndarray, n: int, mode: str, border_index: int) -> np.ndarray:
    """Texel index under an address mode, written out from the Vulkan wrap rules;
    ``border_index`` where clamp_to_border reads the border."""
    i = np.asarray(i, np.int64)
    if mode == "repeat":
        return i % n
    if mode == "mirror_repeat":
        m = i % (2 * n)
        return np.where(m < n, m, 2 * n - 1 - m)
    if mode == "clamp_to_edge":
        return np.minimum(np.maximum(i, 0), n - 1)
    return np.where((i < 0) | (i >= n), border_index, i)


def lerp_weights(x: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Weights (len(x) × (n + 1)) of the linear interpolation of n texels (centres at i + 0.5)
    at the points x; column n is the border."""
    t = np.asarray(x, float) - 0.5
    j0 = np.floor(t).astype(np.int64)
    f = t - j0
    W = np.zeros((t.size, n + 1))
    rows = np.arange(t.size)
    np.add.at(W, (rows, address(j0, n, mode, n)), 1 - f)
    np.add.at(W, (rows, address(j0 + 1, n, mode, n)), f)
    return W


def test_hat_integral_closed_form():
    u = np.array([-3.0, -1.0, -0.5, 0.0, 0.25, 0.5, 1.0, 2.0])
    want = [0.0, 0.0, 0.125, 0.5, 1 - 0.5 * 0.75**2, 0.875, 1.0, 1.0]
    np.testing.assert_allclose(gt._hat_integral(u), want, atol=1e-15)


@pytest.mark.parametrize("mode", MODES)
def test_box_weights_are_the_mean_of_the_interpolant(mode):
    """Each row is the mean over [a, b] of the interpolation weights (midpoint rule on 4000
    points: the integrand is piecewise linear, so it is exact to ~1e-7), in either order of the
    ends, across the seams and the border; a zero-width footprint is the point value."""
    n = 5
    ends = [(0.5, 1.5), (-2.25, 0.75), (3.1, 7.9), (9.0, -1.3), (2.0, 2.6), (-6.4, -4.1), (4.6, 5.4)]
    a = np.array([e[0] for e in ends])
    b = np.array([e[1] for e in ends])
    W = gt.box_weights(a, b, n, mode)
    s = (np.arange(4000) + 0.5) / 4000
    for p, (lo, hi) in enumerate(ends):
        lo, hi = min(lo, hi), max(lo, hi)
        want = lerp_weights(lo + (hi - lo) * s, n, mode).mean(0)
        np.testing.assert_allclose(W[p], want, atol=2e-6, err_msg=f"{mode} [{lo}, {hi}]")
    points = np.array([0.5, 1.2, -0.7, 5.3, 7.75])
    np.testing.assert_allclose(gt.box_weights(points, points, n, mode), lerp_weights(points, n, mode), atol=1e-12)


def test_one_texel_footprint_is_the_tent():
    """A pixel exactly one texel wide sees (1/8, 3/4, 1/8) of its texel and the neighbours."""
    W = gt.box_weights(np.array([2.0]), np.array([3.0]), 6, "clamp_to_edge")
    np.testing.assert_allclose(W[0], [0, 0.125, 0.75, 0.125, 0, 0, 0], atol=1e-15)


def reference_sample(tex: np.ndarray, u, v, mode_u: str, mode_v: str, border, nearest: bool) -> np.ndarray:
    """The definition of a level-0 lookup, texel by texel in float64."""
    h, w = tex.shape[:2]
    ext = np.concatenate([tex.reshape(h * w, 4), np.asarray(border, float)[None]], 0)
    out = []
    for uu, vv in zip(u, v):
        if nearest:
            x = address(math.floor(uu * w), w, mode_u, w)
            y = address(math.floor(vv * h), h, mode_v, h)
            out.append(ext[h * w] if x == w or y == h else ext[int(y) * w + int(x)])
            continue
        acc = np.zeros(4)
        tx, ty = uu * w - 0.5, vv * h - 0.5
        x0, y0 = math.floor(tx), math.floor(ty)
        for dy, wy in ((0, 1 - (ty - y0)), (1, ty - y0)):
            for dx, wx in ((0, 1 - (tx - x0)), (1, tx - x0)):
                x = int(address(x0 + dx, w, mode_u, w))
                y = int(address(y0 + dy, h, mode_v, h))
                acc += wx * wy * (ext[h * w] if x == w or y == h else ext[y * w + x])
        out.append(acc)
    return np.array(out)


def plan_texture(h: int, w: int) -> np.ndarray:
    """Random red, green a copy of red, constant blue, random alpha: every kind of channel the
    sampler's plan tells apart (stored, a copy of a stored one, a constant)."""
    rng = np.random.default_rng(7)
    t = np.empty((h, w, 4), np.float32)
    t[..., 0] = rng.random((h, w))
    t[..., 1] = t[..., 0]
    t[..., 2] = 0.25
    t[..., 3] = rng.random((h, w))
    return t


@pytest.mark.parametrize("mode_u,mode_v", [(m, m) for m in MODES] + [("repeat", "clamp_to_border"),
                                                                   ("clamp_to_border", "mirror_repeat")])
@pytest.mark.parametrize("border", ["opaque_white", (0.1, 0.7, 0.3, 0.5)])
def test_sampler_is_the_definition(mode_u, mode_v, border):
    """Bilinear and nearest lookups of a texture 3 texels high and 4 or 5 wide (a power of two
    and not) far outside and across its seams, in every address mode, each channel kind and
    border colour."""
    tex = plan_texture(3, 4 if mode_u == "repeat" else 5)
    smp = gt.TextureSampler(tex, mode_u, mode_v, border)
    rng = np.random.default_rng(3)
    uv = np.concatenate([rng.uniform(-2.3, 3.1, (40, 2)), [[0.0, 0.0], [1.0, 1.0], [0.5, -0.01]]])
    bc = np.asarray(gt.analytic.BORDER_COLORS[border] if isinstance(border, str) else border, float)
    for nearest in (False, True):
        got = smp.nearest(uv) if nearest else smp.bilinear(uv)
        want = reference_sample(tex, uv[:, 0], uv[:, 1], mode_u, mode_v, bc, nearest)
        np.testing.assert_allclose(got, want, atol=2e-6, err_msg=f"nearest={nearest}")
        assert got.dtype == np.float32
    # integer coordinates (the texture's corners and beyond) are positions like any other
    corners = np.array([[0, 0], [1, 1], [-1, 2]])
    np.testing.assert_allclose(smp.bilinear(corners), smp.bilinear(corners.astype(float)), atol=0)


def test_sampler_stores_each_distinct_channel_once_and_expands_sums():
    """Each distinct channel is stored once (a channel that copies another is not stored again, a
    constant one is a constant); the sums of stored channels over n samples expand to the RGBA
    sums (a constant channel is its value × n)."""
    tex = plan_texture(3, 5)
    smp = gt.TextureSampler(tex, "repeat", "repeat")
    assert smp.texels.shape == (15, 2)  # red (green copies it), alpha; blue is constant
    assert smp.plan == [("chan", 0), ("chan", 0), ("const", 0.25), ("chan", 1)]
    uv = np.random.default_rng(5).random((9, 2))
    vals = smp.bilinear_uv(uv[:, 0], uv[:, 1])
    sums = smp.expand_sums(vals.sum(0, dtype=np.float64)[None], np.array([9.0]))
    np.testing.assert_allclose(sums[0], smp.bilinear(uv).sum(0), rtol=1e-6)
    # the border colour matters only under clamp_to_border: there a constant channel whose
    # border differs is sampled, and a copy whose border differs is stored apart
    assert gt.TextureSampler(tex, "repeat", "repeat", (0.1, 0.7, 0.3, 0.5)).plan == smp.plan
    assert gt.TextureSampler(tex, "clamp_to_border", "repeat", "opaque_white").plan[2] == ("chan", 1)
    assert gt.TextureSampler(tex, "clamp_to_border", "repeat", (0.1, 0.7, 0.3, 0.5)).plan[:2] == [("chan", 0),
                                                                                              ("chan", 1)]
    one_texel = gt.TextureSampler(np.array([[[0.1, 0.2, 0.3, 1.0]]], np.float32))
    np.testing.assert_allclose(one_texel.bilinear(uv), np.broadcast_to([0.1, 0.2, 0.3, 1.0], (9, 4)), rtol=1e-6)
    const = gt.TextureSampler(np.full((2, 2, 4), 0.5, np.float32))
    assert const.texels.shape == (4, 0)
    for stored in (const.bilinear_uv(uv[:, 0], uv[:, 1]), const.nearest_uv(uv[:, 0], uv[:, 1])):
        assert stored.shape == (9, 0) and stored.dtype == np.float32
    np.testing.assert_array_equal(const.bilinear(uv), np.full((9, 4), 0.5, np.float32))


def test_uv_transform_is_offset_rotation_scale():
    """uv' = offset + R(rotation)·(scale ⊙ uv): (1, 1) scaled by (2, 3), turned by 90° and
    moved by (0.1, 0.2) is (−2.9, 2.2); no transform is the identity."""
    m = gt.uv_transform({"offset": [0.1, 0.2], "rotation": math.pi / 2, "scale": [2.0, 3.0]})
    np.testing.assert_allclose(m @ [1.0, 1.0, 1.0], [-2.9, 2.2], atol=1e-12)
    np.testing.assert_allclose(gt.uv_transform(None), [[1, 0, 0], [0, 1, 0]], atol=0)
    np.testing.assert_allclose(gt.uv_transform({"rotation": 0.3}) @ [1.0, 0.0, 1.0], [math.cos(0.3), math.sin(0.3)])


def test_strata_and_jitter_cover_each_stratum_once():
    k = 3
    s = gt._strata(k)
    assert s.shape == (k, k, 2)
    assert s[1, 2].tolist() == [2 / 3, 1 / 3]  # [y stratum, x stratum] → (x, y) offsets
    j = gt._jitter(11, k, 4, 6, s)
    assert j.shape == (6, k, k, 2)
    assert np.all(j >= s) and np.all(j < s + 1 / k)
    assert len(np.unique(j[..., 0])) == j[..., 0].size  # jittered, not the strata's corners
    np.testing.assert_array_equal(j, gt._jitter(11, k, 4, 6, s))  # seeded: the same samples again
    assert not np.array_equal(j, gt._jitter(11, k, 5, 6, s))  # one generator per row
    assert not np.array_equal(j, gt._jitter(12, k, 4, 6, s))


NOISE = {"procedural": {"value_noise": {"size": [7, 5], "cell": 2, "octaves": 2, "seed": 3}}}


def test_texel_exact_view_shows_the_texels(tmp_path, monkeypatch):
    """One texel per pixel with the texels as squares: every sample reads its pixel's texel, in
    either coverage and with one sample a pixel too. The texture is a coloured file named
    relative to the scene's folder (``base_dir``, by default the working directory)."""
    rng = np.random.default_rng(2)
    texels = rng.integers(0, 256, (5, 7, 4), dtype=np.uint8)
    texels[..., 3] = 255
    Image.fromarray(texels).save(tmp_path / "t.png")
    sc = texel_exact_scene(7, 5, {"file": "t.png"})
    want = gt.decode_texels(texels, True)
    np.testing.assert_allclose(gt.render(sc, base_dir=tmp_path, k=2, reconstruction="nearest"), want, atol=1e-6)
    monkeypatch.chdir(tmp_path)
    for k, coverage in ((1, "pixel"), (1, "center"), (3, "center")):
        got = gt.render(sc, k=k, reconstruction="nearest", coverage=coverage)
        np.testing.assert_allclose(got, want, atol=1e-6, err_msg=f"k={k} {coverage}")


def tilted(mode: str) -> dict:
    """The texel-exact quad tilted by 50° about x with uvs beyond [0, 1], filling a 9×6 image:
    a view across the seams and the border for exact_box to agree with."""
    sc = texel_exact_scene(7, 5, NOISE, background=(0.2, 0.4, 0.6, 1.0))
    sc["samplers"]["nearest"].update(address_mode_u=mode, address_mode_v=mode, border_color="opaque_white")
    sc["objects"][0]["mesh"]["quad"]["uvs"] = [[-0.3, -0.2], [-0.3, 1.7], [1.4, 1.7], [1.4, -0.2]]
    sc["objects"][0]["transform"] = {"rotation_euler_deg": [50, 0, 0]}
    sc["camera"].update(eye=[0.0, 0.0, 30.0], far=60.0, ortho_height=2.5)
    sc["output"].update(width=9, height=6)
    return sc


# |stratified k=16 − exact| on the tilted 9×6 view: measured max 1.08e-3, mean 2.2e-4 (the worst
# of the four modes, clamp_to_border); bounds 2x.
TILTED_MAX, TILTED_MEAN = 2.2e-3, 4.4e-4


@pytest.mark.parametrize("mode", MODES)
def test_stratified_render_is_the_exact_box(mode):
    sc = tilted(mode)
    exact = gt.exact_box(sc)
    d = np.abs(gt.render(sc, k=16) - exact)
    assert d.max() <= TILTED_MAX and d.mean() <= TILTED_MEAN, (d.max(), d.mean())
    if mode == "clamp_to_border":  # the border (opaque white) shows, so it is tested
        assert (exact[..., :3] > 0.99).all(-1).mean() > 0.1


def test_rows_and_chunks_do_not_change_a_pixel():
    """A pixel's samples do not depend on which rows are computed with it, nor on the chunking;
    progress counts every row once."""
    sc = tilted("repeat")
    full = gt.render(sc, k=4)
    done = []
    chunked = gt.render(sc, k=4, chunk_samples=9 * 16 * 2 + 5, progress=done.append)
    np.testing.assert_array_equal(chunked, full)
    assert done == [2, 2, 2]
    np.testing.assert_array_equal(gt.render(sc, k=4, rows=[4, 1]), full[[4, 1]])


def test_coverage_of_partly_covered_pixels():
    """The quad [-1.75, 2.25] in a 5-unit-wide image (pixels [0.75, 4.75] of 5): column 0 is a
    quarter covered, column 4 three quarters (exact shares: the k = 4 strata split there).
    ``pixel`` coverage mixes the texel with the background by that share; ``center`` coverage
    lets the ray through the pixel's centre decide (column 0's misses, column 4's hits) and
    reads that triangle's texture mapping extended over the whole pixel: beyond the quad's
    edge u passes 1 and repeats to texel 0."""
    tex = {"procedural": {"checker": {"size": [4, 2], "cell": 1, "color_a": [0.8, 0.6, 0.4, 1.0],
                                      "color_b": [0.1, 0.3, 0.5, 1.0]}}}
    sc = texel_exact_scene(4, 2, tex, background=(0.0, 0.0, 1.0, 1.0))
    sc["samplers"]["nearest"].update(address_mode_u="repeat")
    sc["output"]["width"] = 5
    sc["objects"][0]["mesh"]["quad"]["corners"] = [[-1.75, 1.0, 0.0], [-1.75, -1.0, 0.0], [2.25, -1.0, 0.0],
                                                  [2.25, 1.0, 0.0]]
    texels = gt.decode_texels(gt.procedural_texels(tex["procedural"]), False).astype(float)
    bg = np.array([0.0, 0.0, 1.0, 1.0])
    pixel = gt.render(sc, k=4, reconstruction="nearest")
    np.testing.assert_allclose(pixel[:, 0], 0.75 * bg + 0.25 * texels[:, 0], atol=1e-6)
    np.testing.assert_allclose(pixel[:, 4], 0.25 * bg + 0.75 * texels[:, 3], atol=1e-6)
    np.testing.assert_allclose(pixel[:, 1], 0.75 * texels[:, 0] + 0.25 * texels[:, 1], atol=1e-6)
    center = gt.render(sc, k=4, reconstruction="nearest", coverage="center")
    np.testing.assert_allclose(center[:, 0], np.broadcast_to(bg, (2, 4)), atol=1e-12)
    np.testing.assert_allclose(center[:, 4], 0.75 * texels[:, 3] + 0.25 * texels[:, 0], atol=1e-6)
    np.testing.assert_allclose(center[:, 1:4], pixel[:, 1:4], atol=1e-12)  # wholly covered
    with pytest.raises(ValueError, match="coverage"):
        gt.render(sc, k=2, coverage="edges")
    with pytest.raises(ValueError, match="reconstruction"):
        gt.render(sc, k=2, reconstruction="cubic")


def quad(x0: float, x1: float, y0: float, y1: float, z: float, material: str) -> dict:
    """An axis-aligned quad facing the camera, uv (0, 0) at its top left."""
    return {"mesh": {"quad": {"corners": [[x0, y1, z], [x0, y0, z], [x1, y0, z], [x1, y1, z]],
                              "uvs": [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]}},
            "material": material}


@pytest.mark.parametrize("coverage", ["pixel", "center"])
@pytest.mark.parametrize("k", [1, 2])
def test_several_materials_textured_or_not(coverage, k):
    """A 5×2 image (one unit a pixel): a textured back quad over pixels 0–3 (texel-exact), an
    untextured quad in front of it on pixel (0, 0) and a constant-textured one on (3, 1), two
    more off the view, and the background in column 4. Every pixel shows its nearest
    surface's colour exactly: each material's samples are counted apart and added up, a
    material without samples is passed over, and a miss is the background."""
    sc = texel_exact_scene(4, 2, NOISE, background=(0.0, 0.0, 1.0, 1.0))
    sc["textures"]["tex"]["procedural"]["value_noise"]["size"] = [4, 2]
    sc["textures"]["flat"] = {"procedural": {"checker": {"size": [2, 2], "color_a": [0.2, 0.4, 0.6, 1.0],
                                                         "color_b": [0.2, 0.4, 0.6, 1.0]}}}
    sc["output"]["width"] = 5
    sc["materials"].update({
        "off": {"shading": "unlit"},
        "red": {"shading": "unlit", "base_color": [1.0, 0.0, 0.0, 1.0]},
        "flat": {"shading": "unlit", "base_color_texture": {"texture": "flat", "sampler": "nearest"}},
    })
    # the back quad comes last (the nearest hit wins, not the last), and its material first
    # (through a quad off the view): each material then adds to what the one before it made
    sc["objects"] = [quad(10.0, 11.0, 0.0, 1.0, 1.0, "off"), quad(12.0, 13.0, 0.0, 1.0, 1.0, "m"),
                     quad(-2.5, -1.5, 0.0, 1.0, 1.0, "red"), quad(0.5, 1.5, -1.0, 0.0, 1.0, "flat"),
                     quad(-2.5, 1.5, -1.0, 1.0, 0.0, "m")]
    got = gt.render(sc, k=k, coverage=coverage, reconstruction="nearest")
    want = np.empty((2, 5, 4))
    want[:, :4] = gt.decode_texels(gt.procedural_texels(sc["textures"]["tex"]["procedural"]), False)
    want[:, 4] = [0.0, 0.0, 1.0, 1.0]
    want[0, 0] = [1.0, 0.0, 0.0, 1.0]
    want[1, 3] = [0.2, 0.4, 0.6, 1.0]
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_the_far_plane_cuts_samples_in_either_coverage():
    """A quad tilted by 60° about x whose row 4 crosses the far plane (depth 11.1; the row's
    centres are at 10.87, its samples 10 to 11.73): in ``pixel`` coverage the row mixes the
    texture with the (transparent) background by the share of samples before the plane (its
    alpha); in ``center`` coverage the centres hit, and a pixel is the mean of its samples
    before the plane only — the same sum, so pixel = share · center + (1 − share) ·
    background — or the background where none is (one sample a pixel)."""
    bg = np.array([0.2, 0.9, 0.1, 0.0])
    sc = texel_exact_scene(16, 8, {"procedural": {"uv_gradient": {"size": [16, 64]}}}, background=tuple(bg))
    sc["objects"][0]["transform"] = {"rotation_euler_deg": [60, 0, 0]}
    sc["camera"]["far"] = 11.1
    pixel = gt.render(sc, k=4, reconstruction="nearest")
    share = pixel[..., 3]
    assert np.all((share[4] > 0) & (share[4] < 1)), share[4]
    assert np.all(share[[2, 3]] == 1) and np.all(share[[0, 1, 5, 6, 7]] == 0)
    center = gt.render(sc, k=4, reconstruction="nearest", coverage="center")
    np.testing.assert_allclose(pixel[..., :3], share[..., None] * center[..., :3] + (1 - share[..., None]) * bg[:3],
                               atol=1e-6)
    assert np.abs(center[4, :, :3] - pixel[4, :, :3]).max() > 0.05  # the mean of the samples, not the mix
    one = gt.render(sc, k=1, reconstruction="nearest", coverage="center")
    none_before = gt.render(sc, k=1, reconstruction="nearest")[4, :, 3] == 0
    assert none_before.sum() >= 4, none_before
    np.testing.assert_allclose(one[4][none_before], np.broadcast_to(bg, (none_before.sum(), 4)), atol=1e-12)


def test_resolves_ties_and_gaps():
    """resolves() compares the ground truth's last change with the smallest gap between the
    reported FLIP values, counting identical images once."""
    r = gt.resolves(0.001, {"a": 0.010, "b": 0.012, "c": 0.0125, "d": 0.012}, identical=[["b", "d"]])
    assert r["smallest_gap"] == pytest.approx(0.0005) and r["converged"] is False
    assert r["between"] == ["b/d", "c"]
    assert r["gaps_not_resolved"] == [["b/d", "c", pytest.approx(0.0005)]]
    assert gt.resolves(0.0001, {"a": 0.01, "b": 0.02})["converged"] is True
    # b/d and c are closer than the resolution: reported as tied, and the gap the report
    # then makes (a to the tie, 0.002) is resolved
    assert r["ties"] == [["b", "d", "c"]]
    assert r["smallest_reported_gap"] == pytest.approx(0.002) and r["reported_gaps_converged"] is True
    # ties chain: each member within the resolution of the next
    chain = gt.resolves(0.001, {"a": 0.0100, "b": 0.0108, "c": 0.0116, "e": 0.0200})
    assert chain["ties"] == [["a", "b", "c"]] and chain["smallest_reported_gap"] == pytest.approx(0.0084)
    # a resolution coarser than every gap ties everything: no gap is reported at all
    assert gt.resolves(0.1, {"a": 0.01, "b": 0.02})["reported_gaps_converged"] is None


def test_resolves_without_a_gap_or_a_resolution():
    one = gt.resolves(0.001, {"a": 0.01})
    assert one["smallest_gap"] is None and one["converged"] is None and one["ties"] == []
    unknown = gt.resolves(None, {"a": 0.01, "b": 0.03})
    assert unknown["smallest_gap"] == pytest.approx(0.02) and unknown["between"] == ["a", "b"]
    assert unknown["converged"] is None and unknown["gaps_not_resolved"] == []
    assert one["convergence_flip"] == 0.001 and one["between"] is None
    # a gap exactly at the resolution is not resolved (the change could close it)
    edge = gt.resolves(0.25, {"a": 0.5, "b": 0.75})
    assert edge["converged"] is False and edge["ties"] == [["a", "b"]]
    assert edge["gaps_not_resolved"] == [["a", "b", 0.25]]
    assert edge["smallest_reported_gap"] is None and edge["reported_gaps_converged"] is None


def test_resolves_orders_by_flip_not_by_name():
    """Methods are ordered by their FLIP (the names run the other way here), and a group of
    identical images is named by all its labels wherever it stands."""
    r = gt.resolves(0.001, {"z": 0.01, "y": 0.015, "b": 0.03, "a": 0.03}, identical=[["b", "a"]])
    assert r["between"] == ["z", "y"] and r["smallest_gap"] == pytest.approx(0.005)
    r = gt.resolves(0.02, {"z": 0.01, "b": 0.015, "a": 0.015}, identical=[["b", "a"]])
    assert r["between"] == ["z", "b/a"] and r["gaps_not_resolved"] == [["z", "b/a", pytest.approx(0.005)]]


def test_unorm8_rounds_as_the_renderer_does():
    """Rust's (v.clamp(0, 1) · 255).round(): halves away from zero, clamped."""
    got = gt._unorm8(np.array([-1.0, 0.0, 0.5, 1.5 / 255, 254.49 / 255, 1.0, 2.0]))
    assert got.tolist() == [0, 0, 128, 2, 254, 255, 255]
    assert got.dtype == np.uint8
    # the value is taken to f32 first, as the renderer's colours are: the double just below
    # 0.5/255 is 0.5/255 in f32, which rounds up
    assert gt._unorm8(np.array([np.nextafter(0.5 / 255, 0.0)])).tolist() == [1]


def test_decode_texels_decodes_rgb_only_when_srgb():
    t = np.array([[[0, 128, 255, 128]]], np.uint8)
    lin = gt.decode_texels(t, True)
    np.testing.assert_allclose(lin[0, 0], [0.0, ((128 / 255 + 0.055) / 1.055) ** 2.4, 1.0, 128 / 255], rtol=1e-6)
    np.testing.assert_allclose(gt.decode_texels(t, False)[0, 0], [0, 128 / 255, 1.0, 128 / 255], rtol=1e-6)
    assert lin.dtype == np.float32

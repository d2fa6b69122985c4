"""1D (`line`) and 3D (`volume`) textures: texel-exact orthographic cases with nearest
filtering, solid texturing of a sphere against a NumPy ground truth, and bad input.

The texel-exact cases put one texel per pixel: a 1D texture of w texels across a w-pixel quad
(every row of the image must read the same texel, the one floor(s·w) names), and a 3D texture
on a quad at depth r = (k + ½)/D through object-linear planes (pixel (i, j) must read texel
(i, j, k), for every k)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from PIL import Image

from support.checks import validation_problems
from support.scenes_lib import LINEAR_NO_MIPS, texel_exact_scene


def texels(result) -> np.ndarray:
    """The 8-bit texel values a frame shows (linear textures, unlit: the half-float frame
    holds texel / 255 to within 2^-11)."""
    return np.rint(result.linear[..., :3] * 255).astype(np.uint8)


def save_npy(path, array):
    np.save(path, array)
    return str(path)


def test_line_texture_puts_each_texel_where_s_says(renderer):
    w = 32
    sc = texel_exact_scene(w, 8, {"line": {"ramp": {"size": w}}})
    img = renderer.render(sc).linear[..., 0]
    # The ramp: texel i = (i + ½)/w (8-bit, linear values), every row the same; the frame is
    # half-float, so within 1e-3.
    expect = np.floor((np.arange(w) + 0.5) / w * 255 + 0.5) / 255
    assert np.abs(img - expect[None, :]).max() < 1e-3, img[0]


def test_the_mesh_v_does_not_reach_a_line_textures_level_of_detail(renderer, rng):
    """With mips and trilinear filtering, v running 4096 periods down an 8-pixel quad would put
    the footprint 512 texels long if t were read: the texture is read at t = ½, so the
    texel-exact ramp stays exact."""
    w = 32
    sc = texel_exact_scene(w, 8, {"line": {"ramp": {"size": w}}})
    sc["samplers"]["nearest"] = {"mag_filter": "nearest", "min_filter": "nearest", "mipmap_filter": "linear"}
    sc["objects"][0]["mesh"]["quad"]["uvs"] = [[0.0, 0.0], [0.0, 4096.0], [1.0, 4096.0], [1.0, 0.0]]
    img = renderer.render(sc).linear[..., 0]
    expect = np.floor((np.arange(w) + 0.5) / w * 255 + 0.5) / 255
    assert np.abs(img - expect[None, :]).max() < 1e-3, img[0]


def test_line_texture_row_reads_that_row_only(renderer, rng, tmp_path):
    w = 24
    image = rng.integers(0, 256, size=(5, w, 4), dtype=np.uint8)
    image[..., 3] = 255
    Image.fromarray(image).save(tmp_path / "rows.png")
    sc = texel_exact_scene(w, 6, {"line": {"row": {"file": str(tmp_path / "rows.png"), "row": 3}}, "srgb": False})
    img = texels(renderer.render(sc))
    assert (img == image[3][None, :, :3]).all()


@pytest.mark.parametrize("k", [0, 3, 5])
def test_volume_puts_each_texel_where_the_planes_say(renderer, rng, tmp_path, k):
    w, h, d = 16, 12, 6
    vol = rng.integers(0, 256, size=(d, h, w, 4), dtype=np.uint8)
    vol[..., 3] = 255
    sc = texel_exact_scene(w, h, {"volume": {"npy": save_npy(tmp_path / "v.npy", vol)}, "srgb": False})
    # The quad spans x in [-w/2, w/2], y in [-h/2, h/2] at z = 0; s = x/w + ½, t = ½ − y/h
    # (texel row 0 at the top), r the chosen slice's centre.
    sc["materials"]["m"]["base_color_texture"]["coordinates"] = {
        "type": "object_linear",
        "planes": [[1 / w, 0, 0, 0.5], [0, -1 / h, 0, 0.5], [0, 0, 0, (k + 0.5) / d], [0, 0, 0, 1]],
    }
    img = texels(renderer.render(sc))
    assert (img == vol[k, :, :, :3]).all(), np.argwhere(img != vol[k, :, :, :3])[:5]


def sphere_scene(npy: str, method: str, n: int) -> dict:
    sc = {
        "output": {"width": n, "height": n, "background": [0, 0, 0, 1]},
        "camera": {"projection": "orthographic", "eye": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 2.2, "near": 1, "far": 10},
        "textures": {"v": {"volume": {"npy": npy}, "srgb": False}},
        "samplers": {"s": dict(LINEAR_NO_MIPS, method=method, reference_samples=4)},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {
            "texture": "v", "sampler": "s",
            "coordinates": {"type": "object_linear", "planes": [[0.5, 0, 0, 0.5], [0, -0.5, 0, 0.5], [0, 0, 0.5, 0.5], [0, 0, 0, 1]]}}}},
        "objects": [{"mesh": {"sphere": {"radius": 1.0, "segments": 256, "rings": 128}}, "material": "m"}],
    }
    return sc


def trilinear(vol: np.ndarray, stq: np.ndarray) -> np.ndarray:
    """Clamp-to-edge trilinear reconstruction of vol (D×H×W×C floats) at (s, t, r) in [0, 1]."""
    d, h, w = vol.shape[:3]
    x = np.clip(stq[..., 0] * w - 0.5, 0, w - 1)
    y = np.clip(stq[..., 1] * h - 0.5, 0, h - 1)
    z = np.clip(stq[..., 2] * d - 0.5, 0, d - 1)
    x0, y0, z0 = (np.minimum(np.floor(a).astype(int), m - 2) for a, m in ((x, w), (y, h), (z, d)))
    fx, fy, fz = x - x0, y - y0, z - z0
    out = 0
    for dz in (0, 1):
        for dy in (0, 1):
            for dx in (0, 1):
                wgt = (fx if dx else 1 - fx) * (fy if dy else 1 - fy) * (fz if dz else 1 - fz)
                out = out + wgt[..., None] * vol[z0 + dz, y0 + dy, x0 + dx]
    return out


def sphere_ground_truth(vol: np.ndarray, n: int, k: int = 4):
    """The mean over k² stratified rays per pixel of the volume at the unit sphere's front
    point (s, t, r = ½ + ½(x, −y, z)), and the pixels wholly on the sphere."""
    half = 1.1
    sub = (np.arange(n * k) + 0.5) / (n * k)
    xs = -half + 2 * half * sub
    ys = half - 2 * half * sub
    X, Y = np.meshgrid(xs, ys)
    r2 = X**2 + Y**2
    hit = r2 < 1
    Z = np.sqrt(np.clip(1 - r2, 0, None))
    stq = np.stack([0.5 + 0.5 * X, 0.5 - 0.5 * Y, 0.5 + 0.5 * Z], -1)
    c = trilinear(vol, stq) * hit[..., None]
    mean = c.reshape(n, k, n, k, -1).mean((1, 3))
    inside = hit.reshape(n, k, n, k).all((1, 3))
    return mean, inside


@pytest.fixture(scope="module")
def smooth_volume():
    """A smooth 16³ grey volume (low-frequency sines), linear values."""
    z, y, x = np.meshgrid(*(np.linspace(0, 1, 16),) * 3, indexing="ij")
    v = 0.5 + 0.25 * np.sin(7 * x + 2 * y) * np.cos(5 * z - 3 * y)
    return np.repeat(v[..., None], 3, -1).astype(np.float32)


# Measured (lavapipe, 96², 16 rays a pixel): hardware mean 0.0014, p99 0.0042; reference mean
# 0.00075, p99 0.0025 (linear units); thresholds about twice that.
@pytest.mark.parametrize("method, max_err", [("hardware", 0.008), ("reference", 0.005)])
def test_solid_texture_on_a_sphere_matches_numpy(renderer, tmp_path, smooth_volume, method, max_err):
    n = 96
    npy = save_npy(tmp_path / "smooth.npy", smooth_volume)
    img = renderer.render(sphere_scene(npy, method, n)).linear[..., :3]
    truth, inside = sphere_ground_truth(smooth_volume.astype(np.float64), n)
    # Away from the silhouette (where the tessellation's chords differ from the sphere).
    yy, xx = np.mgrid[0:n, 0:n]
    core = inside & ((xx + 0.5 - n / 2) ** 2 + (yy + 0.5 - n / 2) ** 2 < (0.85 * n / 2.2) ** 2)
    err = np.abs(img - truth)[core]
    assert err.mean() < max_err / 2 and np.percentile(err, 99) < max_err, (method, err.mean(), np.percentile(err, 99))


def bad(renderer, sc):
    return validation_problems(renderer, sc)


def test_slices_of_different_sizes_are_refused(renderer, tmp_path):
    for i, size in enumerate([(8, 8), (8, 8), (8, 6)]):
        Image.new("RGBA", size).save(tmp_path / f"s{i}.png")
    sc = texel_exact_scene(8, 8, {"volume": {"slices": [str(tmp_path / f"s{i}.png") for i in range(3)]}})
    sc["materials"]["m"]["base_color_texture"]["coordinates"] = {"type": "object_linear"}
    err = bad(renderer, sc)
    assert "/textures/tex/volume/slices/2" in err and "8×6" in err, err


def test_a_volume_over_the_3d_limit_is_refused(renderer, tmp_path):
    sc = texel_exact_scene(8, 8, {"volume": {"noise": {"size": [4096, 2, 2]}}})
    sc["materials"]["m"]["base_color_texture"]["coordinates"] = {"type": "object_linear"}
    assert "/textures/tex/volume/noise/size/0" in bad(renderer, sc)
    # A file's header is read before its data: a .npy claiming 4096 texels a side.
    header = "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 2, 4096, 1), }"
    header += " " * (-(len(header) + 11) % 64) + "\n"
    (tmp_path / "big.npy").write_bytes(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + bytes(2 * 2 * 4096))
    sc["textures"]["tex"] = {"volume": {"npy": str(tmp_path / "big.npy")}}
    err = bad(renderer, sc)
    assert "/textures/tex/volume/npy" in err and "3D texture limit" in err, err


def test_the_budget_counts_volumes(renderer):
    sc = texel_exact_scene(8, 8, {"volume": {"noise": {"size": [2048, 2048, 160]}}})
    sc["materials"]["m"]["base_color_texture"]["coordinates"] = {"type": "object_linear"}
    assert "GPU memory" in bad(renderer, sc) or "budget" in bad(renderer, sc).lower()


def test_a_line_texture_used_with_t_is_refused(renderer):
    sc = texel_exact_scene(8, 8, {"line": {"stripes": {"size": 8, "period": 4, "width": 1}}})
    use = sc["materials"]["m"]["base_color_texture"]
    use["coordinates"] = {"type": "object_linear"}  # identity planes: t = y
    assert "/materials/m/base_color_texture/coordinates/planes/1" in bad(renderer, sc)
    use["coordinates"] = {"type": "spherical"}
    assert "/materials/m/base_color_texture/coordinates" in bad(renderer, sc)
    del use["coordinates"]
    use["transform"] = {"scale": [1, 2]}
    assert "/materials/m/base_color_texture/transform" in bad(renderer, sc)


def test_a_scene_without_them_lists_no_1d_or_3d_bytes(renderer):
    sc = texel_exact_scene(8, 8, {"procedural": {"checker": {"size": [8, 8]}}})
    stats = renderer.render(sc, stats=True).stats
    roles = {r.get("role") for r in stats["resources"]}
    assert not roles & {"1d texture", "3d texture"}
    line = copy.deepcopy(sc)
    line["textures"]["tex"] = {"line": {"ramp": {"size": 8}}}
    roles = [(r.get("role"), r["bytes"]) for r in renderer.render(line, stats=True).stats["resources"]]
    assert ("1d texture", 32) in roles, roles


# ---- Solid texturing of a real model: the Utah teapot (scenes/texture_types/teapot.obj)

TEAPOT_PLANES = [[0.45, 0, 0, 0.5], [0, -0.45, 0, 0.5], [0, 0, 0.45, 0.5], [0, 0, 0, 1]]
TEAPOT_CAMERA = {"projection": "orthographic", "eye": [1.5, 2.0, 3.0], "target": [0.05, 0.0, 0.0], "ortho_height": 1.8,
                 "near": 0.5, "far": 10}
TEAPOT_POSE = {"translation": [0.1, -0.05, 0.0], "rotation_euler_deg": [0.0, 35.0, 0.0]}


def teapot_scene(npy: str, n: int) -> dict:
    from py_harness.core.paths import SCENES_DIR
    return {
        "output": {"width": n, "height": n, "background": [0, 0, 0, 1]},
        "camera": TEAPOT_CAMERA,
        "textures": {"v": {"volume": {"npy": npy}, "srgb": False}},
        "samplers": {"s": dict(LINEAR_NO_MIPS)},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {
            "texture": "v", "sampler": "s", "coordinates": {"type": "object_linear", "planes": TEAPOT_PLANES}}}},
        "objects": [{"mesh": {"obj": {"file": str(SCENES_DIR / "texture_types" / "teapot.obj")}}, "material": "m",
                     "transform": TEAPOT_POSE}],
    }


def teapot_ground_truth(vol: np.ndarray, n: int):
    """The volume at the object-space point each pixel centre sees (the committed OBJ read and
    rasterised by NumPy, posed as TEAPOT_POSE says), and the pixels scored: on the teapot and
    away from its silhouettes and depth steps (each 4-neighbour sees a point within two
    pixels' width)."""
    from py_harness.core.paths import SCENES_DIR
    from py_harness.oracles import analytic
    verts, tris = analytic.read_obj(SCENES_DIR / "texture_types" / "teapot.obj")
    rot = analytic.euler_matrix(TEAPOT_POSE["rotation_euler_deg"])[:3, :3]
    world = verts @ rot.T + np.asarray(TEAPOT_POSE["translation"])
    cam = TEAPOT_CAMERA
    points, hit = analytic.orthographic_surface_points(world, tris, cam["eye"], cam["target"], [0, 1, 0], cam["ortho_height"], n, n)
    obj = (points - np.asarray(TEAPOT_POSE["translation"])) @ rot
    stq = np.einsum("ij,hwj->hwi", np.asarray(TEAPOT_PLANES, float)[:3, :3], obj) + np.asarray(TEAPOT_PLANES, float)[:3, 3]
    core = hit.copy()
    step = 2 * cam["ortho_height"] / n
    for axis in (0, 1):
        for shift in (1, -1):
            near = np.linalg.norm(points - np.roll(points, shift, axis), axis=-1) < step
            core &= np.roll(hit, shift, axis) & near
    return trilinear(vol, stq), hit, core


# Measured (lavapipe, 128²): mean |error| 0.0014, p99 0.0043 over 4437 pixels (as on the sphere:
# the hardware's 8-bit interpolation weights); the teapot's silhouette the same pixels exactly.
# Bounds about twice that; a point read in world instead of object space is off by ~0.1.
def test_solid_texture_on_the_teapot_matches_numpy(renderer, tmp_path, smooth_volume):
    n = 128
    npy = save_npy(tmp_path / "smooth.npy", smooth_volume)
    img = renderer.render(teapot_scene(npy, n)).linear[..., :3]
    truth, hit, core = teapot_ground_truth(smooth_volume.astype(np.float64), n)
    err = np.abs(img - truth)[core]
    print(f"teapot: {int(core.sum())} pixels, mean {err.mean():.5f}, p99 {np.percentile(err, 99):.5f}, "
          f"silhouette agreement {np.mean((img.max(-1) > 0) == hit):.4f}")
    assert core.sum() > 0.2 * n * n and np.mean((img.max(-1) > 0) == hit) > 0.998
    assert err.mean() < 0.003 and np.percentile(err, 99) < 0.009, (err.mean(), np.percentile(err, 99))


def test_the_3d_chain_fails_where_a_pixel_spans_about_one_slice(renderer):
    """The slice-spacing sweep's failure region: a footprint about one slice deep falls between
    the chain's levels (level 0 aliases, level 1 averages a light and a dark slice), while a
    magnified view or a footprint of several slices agrees with the reference."""
    from py_harness.families import texture_types

    rows = texture_types.slice_sweep(renderer, (0.5, 1, 4))
    err = {r["slices_per_pixel"]: r["error"] for r in rows if r["method"] == "trilinear_3d"}
    # Measured (lavapipe): 0.5 → 0.0000, 1 → 0.2512, 4 → 0.0020 (mean |error| against the
    # reference); the failure line is 0.01, so each side has a margin of 5× or more.
    assert texture_types.failure_points(rows, "slices_per_pixel") == {"trilinear_3d": [1]}, err
    assert err[1] > 0.1 and err[4] < 0.005, err


def test_the_hardware_anisotropic_filter_fails_on_1d_stripes_where_the_shader_methods_hold(renderer):
    """The grazing sweep's failure region: every 1D footprint is a segment along s, which the
    hardware's anisotropic filter (built for an ellipse) reads from too sharp a level, so it
    ends worse than isotropic trilinear; footprint assembly and EWA stay below trilinear."""
    from py_harness.families import texture_types

    rows = texture_types.grazing_sweep(renderer, (30, 8))
    err = {(r["elevation_deg"], r["method"]): round(r["error"], 4) for r in rows}
    # Measured (lavapipe), mean |error| over the plane: 30°: trilinear 0.0560, anisotropic
    # 0.0629, footprint assembly 0.0254, EWA 0.0088; 8°: 0.0356, 0.0539, 0.0219, 0.0078.
    assert texture_types.failure_points(rows, "elevation_deg", texture_types.line_failures(rows)) == {
        "anisotropic_16": [8, 30], "footprint_assembly": [], "ewa": []}, err

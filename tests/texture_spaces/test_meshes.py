"""The built-in meshes' UV parametrisations, as the scene format documents them, checked with the
uv_gradient (red = u, green = v) seen unlit: NumPy casts rays onto the analytic surface and
computes the documented (u, v)."""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.oracles import analytic
from support.scenes_lib import LINEAR_NO_MIPS

TEX = 256
LO, HI = 0.5 / TEX, 1 - 0.5 / TEX  # bilinear of the clamped ramp is exact between these

# Max |rendered uv - analytic uv|. Measured on lavapipe (Mesa 22.3.6, LLVM 15; 2026-12):
# cube faces 0.0034 on every face (the gradient's 8-bit texels plus the f16 target), sphere
# 128×64 0.0038 and cylinder 128 0.0037 (tessellation adds little at this size); bounds 2x. A
# flipped or swapped axis, or u starting from another meridian, is off by 0.1 or more.
MAX_ERR_CUBE = 0.007
MAX_ERR_ROUND = 0.008


def unlit_scene(mesh: dict, camera: dict, w: int, h: int) -> dict:
    return {
        "output": {"width": w, "height": h, "background": [0.0, 0.0, 1.0, 1.0]},
        "camera": camera,
        "textures": {"uv": {"procedural": {"uv_gradient": {"size": [TEX, TEX]}}}},
        "samplers": {"bilinear": dict(LINEAR_NO_MIPS)},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "uv", "sampler": "bilinear"}}},
        "objects": [{"mesh": mesh, "material": "m"}],
    }


def clamp_uv(uv):
    return np.clip(uv, LO, HI)


SIDE_FACES = {  # outward normal: camera up (the face is upright with +y up)
    "+z": ([0, 0, 1], [0, 1, 0]),
    "-z": ([0, 0, -1], [0, 1, 0]),
    "+x": ([1, 0, 0], [0, 1, 0]),
    "-x": ([-1, 0, 0], [0, 1, 0]),
}
CAPS = {  # top and bottom: only "u along +x" is documented
    "+y": ([0, 1, 0], [0, 0, -1]),
    "-y": ([0, -1, 0], [0, 0, 1]),
}


@pytest.mark.parametrize("face", list(SIDE_FACES) + list(CAPS))
def test_cube_face_carries_whole_texture(renderer, face):
    """Seen straight on from outside, each face shows the whole texture: u grows to the
    right, and on the side faces v grows downward (upright with +y up)."""
    n, up = (SIDE_FACES | CAPS)[face]
    w = h = 32
    cam = {"projection": "orthographic", "eye": (np.array(n) * 3.0).tolist(), "target": [0, 0, 0], "up": up,
           "ortho_height": 1.0, "near": 0.5, "far": 10.0}
    res = renderer.render(unlit_scene({"cube": {"size": [1.0, 1.0, 1.0]}}, cam, w, h))
    got = res.linear[..., :2].astype(np.float64)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    sel = np.ones((h, w), bool)
    sel[[0, -1], :] = sel[:, [0, -1]] = False
    u = clamp_uv(xs / w)
    err_u = np.abs(got[..., 0] - u)[sel].max()
    assert err_u <= MAX_ERR_CUBE, f"face {face}: u off by {err_u:.4f} (u must grow to the right seen from outside)"
    if face in SIDE_FACES:
        v = clamp_uv(ys / h)
        err_v = np.abs(got[..., 1] - v)[sel].max()
        assert err_v <= MAX_ERR_CUBE, f"face {face}: v off by {err_v:.4f} (v must grow downward, +y up)"


def round_uv(p, kind):
    """Documented uv of a point on the sphere (radius 0.5) or cylinder (height 1)."""
    u = np.mod(np.arctan2(p[..., 0], p[..., 2]) / (2 * np.pi), 1.0)  # from +z towards +x
    if kind == "sphere":
        v = np.arccos(np.clip(p[..., 1] / 0.5, -1, 1)) / np.pi  # 0 at the north pole
    else:
        v = 0.5 - p[..., 1]  # 0 at the top (y = 0.5) to 1 at the bottom
    return np.stack([u, v], -1)


CAM_X = {"eye": [3.0, 0.4, 0.6], "target": [0.0, 0.0, 0.0], "fov_y_deg": 25.0, "near": 0.5, "far": 10.0}


@pytest.mark.parametrize("kind", ["sphere", "cylinder"])
def test_round_mesh_uv(renderer, kind):
    w = h = 96
    mesh = {"sphere": {"radius": 0.5, "segments": 128, "rings": 64}} if kind == "sphere" else \
        {"cylinder": {"radius": 0.5, "height": 1.0, "segments": 128}}
    sc = unlit_scene(mesh, CAM_X, w, h)
    res = renderer.render(sc)
    cam = analytic.Camera.from_scene(sc)
    o, d = cam.rays(w, h)
    if kind == "sphere":
        p, t = analytic.intersect_sphere(o, d, [0, 0, 0], 0.5)
        n = analytic.normalize(np.nan_to_num(p))
        band = np.abs(np.nan_to_num(p[..., 1])) < 0.4  # away from the poles
    else:
        # infinite cylinder x² + z² = r², then the height limit
        a = d[..., 0] ** 2 + d[..., 2] ** 2
        b = o[..., 0] * d[..., 0] + o[..., 2] * d[..., 2]
        c = o[..., 0] ** 2 + o[..., 2] ** 2 - 0.25
        disc = b * b - a * c
        with np.errstate(invalid="ignore"):
            t = (-b - np.sqrt(disc)) / a
        p = o + t[..., None] * d
        t = np.where((disc >= 0) & (np.abs(p[..., 1]) < 0.5), t, np.nan)
        n = analytic.normalize(np.nan_to_num(p) * [1, 0, 1])
        band = np.abs(np.nan_to_num(p[..., 1])) < 0.45
    hit = np.isfinite(t)
    ndv = np.sum(n * -d, axis=-1)
    uv = round_uv(np.nan_to_num(p), kind)
    sel = hit & band & (ndv > 0.3) & np.all((uv > 4 / TEX) & (uv < 1 - 4 / TEX), axis=-1)
    assert sel.sum() > 0.1 * w * h
    got = res.linear[..., :2].astype(np.float64)
    err = np.abs(got - clamp_uv(uv))[sel].max(axis=0)
    print(f"{kind}: max uv err {err}")
    assert err.max() <= MAX_ERR_ROUND, f"{kind}: uv off by {err} (u from +z towards +x, v from the top)"

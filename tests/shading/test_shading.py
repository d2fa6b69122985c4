"""Flat, Gouraud and Phong shading against the light model of the scene format evaluated in NumPy.

Planar meshes (a subdivided plane, a single quad) have vertices that are easy to replicate, so
all three models are compared exactly there; the sphere checks per-fragment Phong against the
analytic sphere. The texture is the uv_gradient (red = u, green = v, blue = 0), so the blue
channel is the specular term alone: a renderer that lets the texture modulate specular fails.
Colours are kept below 1 so that nothing clips.
"""

from __future__ import annotations

import numpy as np
import pytest

from py_harness.core.compare import assert_images_close
from py_harness.oracles import analytic
from support.scenes_lib import LINEAR_NO_MIPS
from support.shading_model import edge_distance_px, planar_mesh_expectation

W, H = 128, 96
TEX = 64
LIGHTS = [
    {"type": "point", "position": [0.3, 0.45, 0.2], "color": [1.0, 0.9, 0.8], "intensity": 0.9,
     "attenuation": [1.0, 0.3, 0.5]},
    {"type": "directional", "direction": [-0.4, -1.0, -0.6], "color": [0.25, 0.3, 0.35]},
]
MATERIAL = {"ambient": [0.15, 0.12, 0.1], "diffuse": [0.6, 0.55, 0.5], "specular": [0.45, 0.45, 0.5],
            "shininess": 24.0}
AMBIENT_LIGHT = [0.4, 0.45, 0.5]

# The diagonal the renderer's plane uses to split each cell (see analytic.plane_grid): the
# renderer's mesh.rs splits cell (row z, column x) as (a,b,c),(a,c,d) with a=(x,z),
# b=(x,z+1), c=(x+1,z+1), d=(x+1,z). the scene format does not document it; the other diagonal changes
# the expected image by 0.048 (Gouraud) and 0.17 (flat), so the test would notice a change.
PLANE_DIAGONAL = "02"

# Max |render - model| in linear values over the compared pixels. Measured on lavapipe (Mesa
# 22.3.6, LLVM 15; 2026-12), bound = 2x the measurement unless said otherwise:
# - textured subdivided plane: phong 0.00224, gouraud 0.00206, flat 0.00235 (the floor is the
#   uv_gradient's 8-bit texels, 1/510) -> 0.005;
# - white coarse quad: phong 4.3e-4 -> 1e-3; gouraud 6e-5 and flat 9e-5 -> 5e-4 (one f16 step
#   of the rgba16float target at 0.5..1, more than 2x);
# - sphere (128×64 tessellation against the analytic sphere): 9.6e-4 -> 2e-3.
# What the bounds reject, measured on the plane scene in NumPy: another shading model 0.21+,
# the texture also modulating specular 0.27, Blinn-Phong instead of Phong 0.15, no light
# attenuation 0.17, ambient_light ignored 0.06, the other plane diagonal 0.048 (Gouraud).
MAX_ERR_TEXTURED = 0.005
MAX_ERR_WHITE = {"phong": 1e-3, "gouraud": 5e-4, "flat": 5e-4}
MAX_ERR_SPHERE = 2e-3
# each other model must be off by at least this many times the bound (discrimination)
OTHER_MODEL_FACTOR = 4.0


def base_scene(shading: str, mesh: dict, *, textured: bool = True, lights=LIGHTS, material=None,
               camera=None) -> dict:
    mat = dict(material or MATERIAL, shading=shading)
    if textured:
        mat["base_color_texture"] = {"texture": "uv", "sampler": "bilinear"}
    return {
        "output": {"width": W, "height": H, "background": [0.0, 0.0, 0.0, 1.0]},
        "camera": camera or {"eye": [0.0, 1.6, 1.9], "target": [0.0, 0.0, 0.1], "fov_y_deg": 55.0,
                             "near": 0.1, "far": 20.0},
        "textures": {"uv": {"procedural": {"uv_gradient": {"size": [TEX, TEX]}}}},
        "samplers": {"bilinear": dict(LINEAR_NO_MIPS)},
        "materials": {"m": mat},
        "ambient_light": AMBIENT_LIGHT,
        "lights": lights,
        "objects": [{"mesh": mesh, "material": "m"}],
    }


def uv_gradient(uv: np.ndarray) -> np.ndarray:
    """Bilinear lookup of the uv_gradient: the ramp clamped to the outermost texel centres."""
    lo, hi = 0.5 / TEX, 1 - 0.5 / TEX
    return np.stack([np.clip(uv[..., 0], lo, hi), np.clip(uv[..., 1], lo, hi), np.zeros(uv.shape[:-1])], -1)


PLANE = {"plane": {"size": [2.0, 2.0], "subdivisions": 4}}


def compare_planar(renderer, scene, verts, uvs, tris, shading, name, max_err, textured=True):
    res = renderer.render(scene)
    exp, on, uv, ndl = planar_mesh_expectation(scene, verts, uvs, tris, [0, 1, 0], shading,
                                               uv_gradient if textured else None)
    cam = analytic.Camera.from_scene(scene)
    # away from the mesh outline (background mixes in) and, for flat shading, from every
    # triangle edge (which triangle owns a pixel centre right on an edge is the rasteriser's
    # tie-break); and where every light faces the surface (N·L > 0: the specular term of a
    # light behind the surface is not specified by the scene format)
    outline = np.array([verts[np.argmin(verts[:, 0] + verts[:, 2])], verts[np.argmin(verts[:, 0] - verts[:, 2])],
                        verts[np.argmax(verts[:, 0] + verts[:, 2])], verts[np.argmax(verts[:, 0] - verts[:, 2])]])
    sel = on & (edge_distance_px(cam, outline, None, W, H, polygon=True) > 1.0) & (ndl > 0.02)
    if shading == "flat":
        sel &= edge_distance_px(cam, verts, tris, W, H) > 1.0
    got = res.linear[..., :3].astype(np.float64)
    expected = np.where(sel[..., None], exp, got)
    assert sel.sum() > 0.2 * W * H
    assert np.nanmax(exp[sel]) < 0.98, "test scene clips; lower the light"
    m = assert_images_close(got, expected, name=name, max_abs=max_err, mask=sel, linear=True)
    print(f"{name}: max err {m['max_abs']:.5f} over {sel.sum()} px")
    return res, exp, sel


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_subdivided_plane(renderer, shading):
    verts, uvs, tris = analytic.plane_grid([2.0, 2.0], 4, PLANE_DIAGONAL)
    sc = base_scene(shading, PLANE)
    res, exp, sel = compare_planar(renderer, sc, verts, uvs, tris, shading, f"shading_plane_{shading}",
                                   MAX_ERR_TEXTURED)
    got = res.linear[..., :3].astype(np.float64)
    for other in {"phong", "gouraud", "flat"} - {shading}:
        o_exp = planar_mesh_expectation(sc, verts, uvs, tris, [0, 1, 0], other, uv_gradient)[0]
        off = np.abs(got - o_exp)[sel].max()
        assert off > OTHER_MODEL_FACTOR * MAX_ERR_TEXTURED, f"{shading} render also matches {other} ({off})"
    # blue is the specular term alone (the uv_gradient has blue 0): the texture must not
    # modulate it, so a Phong plane shows its highlight in blue
    if shading == "phong":  # measured 0.266
        assert got[sel, 2].max() > 0.2


QUAD_CORNERS = np.array([[-1.0, 0.0, -1.0], [-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0]])
QUAD_UVS = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
QUAD = {"quad": {"corners": QUAD_CORNERS.tolist(), "uvs": QUAD_UVS.tolist()}}
# a point light just above the centre of a coarse quad, the camera straight above: the
# highlight is at the centre, far from every vertex
HIGHLIGHT_LIGHTS = [{"type": "point", "position": [0.0, 0.5, 0.0], "color": [0.7, 0.7, 0.7]}]
HIGHLIGHT_MATERIAL = {"ambient": [0.1, 0.1, 0.1], "diffuse": [0.25, 0.25, 0.25], "specular": [0.6, 0.6, 0.6],
                      "shininess": 40.0}
TOP_CAMERA = {"eye": [0.0, 2.5, 0.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 0.0, -1.0], "fov_y_deg": 50.0,
              "near": 0.1, "far": 20.0}


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_coarse_quad_highlight(renderer, shading):
    """One quad, highlight at its centre: each model matches NumPy, and they differ as they
    should — Phong shows the highlight, Gouraud (lit only at the four corners) misses it, flat
    is constant over each triangle."""
    sc = base_scene(shading, QUAD, textured=False, lights=HIGHLIGHT_LIGHTS, material=HIGHLIGHT_MATERIAL,
                    camera=TOP_CAMERA)
    res, exp, sel = compare_planar(renderer, sc, QUAD_CORNERS, QUAD_UVS, analytic.quad_triangles(), shading,
                                   f"shading_quad_{shading}", MAX_ERR_WHITE[shading], textured=False)
    img = res.linear[..., :3].astype(np.float64)
    centre = img[H // 2 - 1 : H // 2 + 1, W // 2 - 1 : W // 2 + 1].mean(axis=(0, 1))
    # NumPy model at the centre: phong 0.62, gouraud 0.098, flat 0.17
    if shading == "phong":
        assert centre[0] > 0.45, f"Phong should show the highlight at the centre, got {centre}"
    elif shading == "gouraud":
        # no vertex sees the highlight: the centre is as dim as ambient + diffuse allows
        assert centre[0] < 0.15, f"Gouraud cannot show a highlight between vertices, got {centre}"
    else:
        cam = analytic.Camera.from_scene(sc)
        far = edge_distance_px(cam, QUAD_CORNERS, analytic.quad_triangles(), W, H) > 1.0
        # pixel values are constant inside each triangle (flat shading, white material)
        _, on, _, _ = planar_mesh_expectation(sc, QUAD_CORNERS, QUAD_UVS, analytic.quad_triangles(), [0, 1, 0], "flat")
        o, d = cam.rays(W, H)
        p, _ = analytic.intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
        idx, _ = analytic.locate_in_triangles(p, QUAD_CORNERS, analytic.quad_triangles())
        for k in range(2):
            vals = img[on & far & (idx == k)]
            # measured ptp 0.0 in both triangles
            assert vals.size and np.ptp(vals, axis=0).max() < 1e-3, f"triangle {k} not flat: ptp {np.ptp(vals, axis=0)}"


def test_models_differ_where_they_should(renderer):
    """On the coarse quad with a central highlight, Phong − Gouraud is large at the centre."""
    imgs = {}
    for s in ["phong", "gouraud", "flat"]:
        sc = base_scene(s, QUAD, textured=False, lights=HIGHLIGHT_LIGHTS, material=HIGHLIGHT_MATERIAL,
                        camera=TOP_CAMERA)
        imgs[s] = renderer.render(sc).linear[..., :3].astype(np.float64)
    c = (slice(H // 2 - 2, H // 2 + 2), slice(W // 2 - 2, W // 2 + 2))
    # measured on lavapipe 2026-12: 0.472, 0.069, 0.454; bounds about half of those
    assert (imgs["phong"][c] - imgs["gouraud"][c]).mean() > 0.2
    assert np.abs(imgs["flat"] - imgs["gouraud"]).max() > 0.03
    assert np.abs(imgs["flat"] - imgs["phong"]).max() > 0.2


SPHERE = {"sphere": {"radius": 0.5, "segments": 128, "rings": 64}}
SPHERE_LIGHTS = [
    {"type": "point", "position": [1.2, 1.0, 1.5], "color": [0.9, 0.85, 0.8], "attenuation": [1.0, 0.0, 0.1]},
    {"type": "directional", "direction": [0.6, -0.2, -1.0], "color": [0.2, 0.25, 0.3]},
]
SPHERE_MATERIAL = {"ambient": [0.1, 0.1, 0.12], "diffuse": [0.55, 0.5, 0.45], "specular": [0.35, 0.35, 0.35],
                   "shininess": 30.0}
SPHERE_CAMERA = {"eye": [0.0, 0.3, 2.5], "target": [0.0, 0.0, 0.0], "fov_y_deg": 30.0, "near": 0.1, "far": 20.0}


def test_sphere_phong(renderer):
    """Per-fragment Phong on a finely tessellated sphere against the analytic sphere."""
    sc = base_scene("phong", SPHERE, textured=False, lights=SPHERE_LIGHTS, material=SPHERE_MATERIAL,
                    camera=SPHERE_CAMERA)
    sc["output"]["width"] = sc["output"]["height"] = 96
    w = h = 96
    res = renderer.render(sc)
    cam = analytic.Camera.from_scene(sc)
    o, d = cam.rays(w, h)
    p, t = analytic.intersect_sphere(o, d, [0, 0, 0], 0.5)
    hit = np.isfinite(t)
    n = analytic.normalize(np.nan_to_num(p))
    ad, sp, ndl = analytic.light_terms(np.nan_to_num(p), n, cam.eye, sc["lights"], sc["materials"]["m"],
                                       sc["ambient_light"])
    exp = ad + sp
    ndv = np.sum(n * analytic.normalize(cam.eye - np.nan_to_num(p)), axis=-1)
    sel = hit & (ndv > 0.3) & (ndl > 0.05)
    assert sel.sum() > 0.15 * w * h
    assert exp[sel].max() < 0.98
    got = res.linear[..., :3].astype(np.float64)
    m = assert_images_close(got, np.where(sel[..., None], exp, got), name="shading_sphere_phong",
                            max_abs=MAX_ERR_SPHERE, mask=sel, linear=True)
    print(f"sphere phong: max err {m['max_abs']:.5f} over {sel.sum()} px")
    # off the sphere (with a pixel of margin for the tessellated outline) the background shows
    far_off = ~hit
    far_off[1:-1, 1:-1] &= ~hit[:-2, 1:-1] & ~hit[2:, 1:-1] & ~hit[1:-1, :-2] & ~hit[1:-1, 2:]
    assert np.all(res.linear[far_off, :3] == 0.0)

"""NumPy expectations for lit scenes: the Phong model of the scene format evaluated per fragment,
per vertex (Gouraud) and per triangle (flat) on planar triangle meshes seen by a camera."""

from __future__ import annotations

import numpy as np

from py_harness.oracles import analytic


def segment_distance(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of 2-D points to segment ab."""
    ab = b - a
    t = np.clip(((pts - a) @ ab) / max(ab @ ab, 1e-30), 0.0, 1.0)
    return np.linalg.norm(pts - (a + t[..., None] * ab), axis=-1)


def edge_distance_px(cam: analytic.Camera, verts: np.ndarray, tris, w: int, h: int, *,
                     polygon: bool = False) -> np.ndarray:
    """Screen distance in pixels from each pixel centre to the nearest triangle edge (or, with
    ``polygon=True``, to the closed outline through ``verts`` in order; ``tris`` unused)."""
    scr, _ = cam.project(verts, w, h)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    pts = np.stack([xs, ys], -1)
    best = np.full((h, w), np.inf)
    edges = set()
    if polygon:
        edges = {(k, (k + 1) % len(verts)) for k in range(len(verts))}
    for t in [] if polygon else tris:
        for i, j in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            edges.add((min(i, j), max(i, j)))
    for i, j in edges:
        best = np.minimum(best, segment_distance(pts, scr[i], scr[j]))
    return best


def planar_mesh_expectation(scene: dict, verts: np.ndarray, uvs: np.ndarray, tris, normal, shading: str,
                            texture_fn=None):
    """Expected linear RGB per pixel of a planar mesh (all vertices share ``normal``, which is
    also the geometric normal), the mask of pixel centres on the mesh, and the uv there.

    ``texture_fn(uv) -> RGB`` is the texture lookup (None: white).
    """
    out = scene["output"]
    w, h = out["width"], out["height"]
    cam = analytic.Camera.from_scene(scene)
    mat = scene["materials"]["m"]
    lights = scene.get("lights", [])
    amb_light = scene.get("ambient_light", [1.0, 1.0, 1.0])
    n = analytic.normalize(np.asarray(normal, float))

    o, d = cam.rays(w, h)
    p, t = analytic.intersect_plane(o, d, verts[0], n)
    idx, bc = analytic.locate_in_triangles(p, verts, tris)
    on = np.isfinite(t) & (idx >= 0)
    tri_arr = np.asarray(tris)
    corner_ids = tri_arr[np.where(on, idx, 0)]  # H×W×3
    uv = np.einsum("hwk,hwkc->hwc", np.nan_to_num(bc), uvs[corner_ids])
    tex = np.ones((h, w, 3)) if texture_fn is None else texture_fn(uv)

    N = np.broadcast_to(n, p.shape)
    if shading == "phong":
        ad, sp, ndl = analytic.light_terms(p, N, cam.eye, lights, mat, amb_light)
    elif shading == "gouraud":
        vad, vsp, vndl = analytic.light_terms(verts, np.broadcast_to(n, verts.shape), cam.eye, lights, mat, amb_light)
        wts = np.nan_to_num(bc)
        ad = np.einsum("hwk,hwkc->hwc", wts, vad[corner_ids])
        sp = np.einsum("hwk,hwkc->hwc", wts, vsp[corner_ids])
        ndl = np.min(vndl[corner_ids], axis=-1)
    elif shading == "flat":
        cent = verts[tri_arr].mean(axis=1)  # T×3
        tad, tsp, tndl = analytic.light_terms(cent, np.broadcast_to(n, cent.shape), cam.eye, lights, mat, amb_light)
        k = np.where(on, idx, 0)
        ad, sp, ndl = tad[k], tsp[k], tndl[k]
    else:
        raise ValueError(shading)
    rgb = tex * ad + sp
    rgb[~on] = np.nan
    return rgb, on, uv, ndl

"""Ground truth for environment mapping, in NumPy and independent of the renderer: a mirror
sphere seen by an orthographic camera looking down −z, reflecting a cube map whose six faces
are checkerboards (known in closed form), each pixel the mean of k×k stratified rays in
linear light.

The cube lookup follows WebGPU's (Vulkan's) face selection: the major axis of the direction
picks the face, in the order +x, −x, +y, −y, +z, −z, and (sc, tc) / |ma| maps to the face's
(u, v) with v down the image."""

from __future__ import annotations

import numpy as np

# (sc, tc) of each face, as the signed axis index it reads: Vulkan's table.
_SC_TC = {
    0: ((2, -1), (1, -1)),  # +x: sc = −z, tc = −y
    1: ((2, 1), (1, -1)),  # −x: sc = +z, tc = −y
    2: ((0, 1), (2, 1)),  # +y: sc = +x, tc = +z
    3: ((0, 1), (2, -1)),  # −y: sc = +x, tc = −z
    4: ((0, 1), (1, -1)),  # +z: sc = +x, tc = −y
    5: ((0, -1), (1, -1)),  # −z: sc = −x, tc = −y
}


def cube_lookup(r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Face index, u and v in [0, 1] (v down) of each direction in `r` (…×3)."""
    a = np.abs(r)
    axis = np.argmax(a, -1)
    ma = np.take_along_axis(r, axis[..., None], -1)[..., 0]
    face = 2 * axis + (ma < 0)
    u = np.empty(r.shape[:-1])
    v = np.empty(r.shape[:-1])
    for f, ((si, ss), (ti, ts)) in _SC_TC.items():
        m = face == f
        am = np.abs(ma[m])
        u[m] = 0.5 * (ss * r[m][:, si] / am + 1.0)
        v[m] = 0.5 * (ts * r[m][:, ti] / am + 1.0)
    return face, u, v


def checker_faces(face_colours, cells: int):
    """The cube's content as a function: each face a checkerboard of `cells`² squares, its
    top-left square colour_a of that face, the others colour_b (both linear RGB)."""
    a = np.asarray([c[0] for c in face_colours], float)
    b = np.asarray([c[1] for c in face_colours], float)

    def colour(face, u, v):
        i = np.clip((u * cells).astype(int), 0, cells - 1)
        j = np.clip((v * cells).astype(int), 0, cells - 1)
        even = (i + j) % 2 == 0
        return np.where(even[..., None], a[face], b[face])

    return colour


def mirror_sphere(colour, width: int, height: int, eye_z: float, fov_y_deg: float, radius: float = 0.5, k: int = 16):
    """The mean over each pixel of k×k stratified rays from a pinhole camera at (0, 0, eye_z)
    looking at the origin (+y up), reflected at the exact sphere centred there. Returns (RGB,
    the mask of pixels whose every ray hits the sphere, the cosine between each pixel's central
    ray and the sphere's normal where it hits: 1 at the centre, 0 at the silhouette)."""
    off = (np.arange(k) + 0.5) / k
    ys, xs = np.mgrid[0:height, 0:width]
    acc = np.zeros((height, width, 3))
    inside = np.ones((height, width), bool)
    t = np.tan(np.radians(fov_y_deg) / 2)
    eye = np.array([0.0, 0.0, eye_z])

    def trace(ox, oy):
        d = np.stack([((xs + ox) / width * 2 - 1) * t * width / height, (1 - (ys + oy) / height * 2) * t, -np.ones_like(xs, float)], -1)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        b = d @ eye
        disc = b * b - (eye @ eye - radius**2)
        hit = disc > 0
        dist = -b - np.sqrt(np.clip(disc, 0, None))
        n = (eye + dist[..., None] * d) / radius
        r = d - 2 * np.sum(d * n, -1, keepdims=True) * n
        return r, hit, -np.sum(d * n, -1)

    for oy in off:
        for ox in off:
            r, hit, _ = trace(ox, oy)
            inside &= hit
            face, u, v = cube_lookup(r)
            acc += colour(face, u, v)
    _, _, cos = trace(0.5, 0.5)
    return acc / (k * k), inside, cos

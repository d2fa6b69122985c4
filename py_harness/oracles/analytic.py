"""Independent NumPy models of what the renderer should draw, for analytic scenes.

Everything here follows the conventions of the scene format (``footprint schema``): right-handed
world, y up, the camera looking from ``eye`` to ``target``; pixel (i, j) has its centre at
(i + 0.5, j + 0.5) with j growing downward; texture coordinate (0,0) is the top-left of the
image and v grows downward; the Phong model with separate specular colour.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np


def normalize(v: np.ndarray, axis: int = -1) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    return v / np.where(n == 0, 1.0, n)


# --------------------------------------------------------------------------- camera


@dataclass
class Camera:
    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    projection: str = "perspective"
    fov_y_deg: float = 60.0
    ortho_height: float = 2.0
    near: float = 0.1
    far: float = 100.0

    @classmethod
    def from_scene(cls, scene: Mapping) -> "Camera":
        c = scene["camera"]
        return cls(
            eye=np.asarray(c["eye"], float),
            target=np.asarray(c["target"], float),
            up=np.asarray(c.get("up", [0, 1, 0]), float),
            projection=c.get("projection", "perspective"),
            fov_y_deg=float(c.get("fov_y_deg", 60.0)),
            ortho_height=float(c.get("ortho_height", 2.0)),
            near=float(c.get("near", 0.1)),
            far=float(c.get("far", 100.0)),
        )

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, forward) unit vectors of the view."""
        f = normalize(self.target - self.eye)
        r = normalize(np.cross(f, self.up))
        u = np.cross(r, f)
        return r, u, f

    def ndc_of_pixels(self, width: int, height: int, xs=None, ys=None):
        """NDC (x right, y up) of pixel centres; full grid unless xs/ys (pixel coords) given."""
        if xs is None:
            ys, xs = np.mgrid[0:height, 0:width].astype(np.float64) + 0.5
        nx = 2.0 * np.asarray(xs, float) / width - 1.0
        ny = 1.0 - 2.0 * np.asarray(ys, float) / height
        return nx, ny

    def rays(self, width: int, height: int, xs=None, ys=None) -> tuple[np.ndarray, np.ndarray]:
        """Ray origins and unit directions through pixel centres (H×W×3 each, or the shape of
        xs/ys)."""
        r, u, f = self.basis()
        nx, ny = self.ndc_of_pixels(width, height, xs, ys)
        aspect = width / height
        if self.projection == "orthographic":
            hh = self.ortho_height / 2.0
            o = self.eye + (nx[..., None] * hh * aspect) * r + (ny[..., None] * hh) * u
            d = np.broadcast_to(f, o.shape).copy()
            return o, d
        t = np.tan(np.radians(self.fov_y_deg) / 2.0)
        d = f + (nx[..., None] * t * aspect) * r + (ny[..., None] * t) * u
        o = np.broadcast_to(self.eye, d.shape).copy()
        return o, normalize(d)

    def project(self, points: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (continuous; centres at i + 0.5) and view depth of world points."""
        r, u, f = self.basis()
        p = np.asarray(points, float) - self.eye
        x, y, z = p @ r, p @ u, p @ f
        aspect = width / height
        if self.projection == "orthographic":
            hh = self.ortho_height / 2.0
            nx, ny = x / (hh * aspect), y / hh
        else:
            t = np.tan(np.radians(self.fov_y_deg) / 2.0)
            nx, ny = x / (z * t * aspect), y / (z * t)
        px = (nx + 1.0) * 0.5 * width
        py = (1.0 - ny) * 0.5 * height
        return np.stack([px, py], axis=-1), z


# --------------------------------------------------------------------------- geometry


def intersect_plane(o: np.ndarray, d: np.ndarray, p0, n) -> tuple[np.ndarray, np.ndarray]:
    """Ray–plane hits: (points, t); t is NaN where the ray is parallel or the hit is behind."""
    n = np.asarray(n, float)
    denom = d @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((np.asarray(p0, float) - o) @ n) / denom
    t = np.where((np.abs(denom) > 1e-12) & (t > 0), t, np.nan)
    return o + t[..., None] * d, t


def intersect_sphere(o: np.ndarray, d: np.ndarray, centre, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Nearest ray–sphere hits (d unit): (points, t); t NaN on a miss."""
    oc = o - np.asarray(centre, float)
    b = np.sum(oc * d, axis=-1)
    c = np.sum(oc * oc, axis=-1) - radius * radius
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    t = np.where((disc >= 0) & (t > 0), t, np.nan)
    return o + t[..., None] * d, t


def barycentric(p: np.ndarray, a, b, c) -> np.ndarray:
    """Barycentric coordinates (…×3) of points p in triangle abc (any dimension ≥ 2)."""
    a, b, c = (np.asarray(x, float) for x in (a, b, c))
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
    d20, d21 = v2 @ v0, v2 @ v1
    den = d00 * d11 - d01 * d01
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    return np.stack([1.0 - v - w, v, w], axis=-1)


def quad_triangles() -> list[tuple[int, int, int]]:
    """The quad mesh's triangles, as the scene format documents: (0,1,2) and (0,2,3)."""
    return [(0, 1, 2), (0, 2, 3)]


def locate_in_triangles(p: np.ndarray, verts: np.ndarray, tris: Sequence[tuple[int, int, int]],
                        eps: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """For points on a planar mesh: (triangle index or -1, barycentrics) of each point."""
    idx = np.full(p.shape[:-1], -1, dtype=np.int64)
    bary = np.full(p.shape[:-1] + (3,), np.nan)
    for k, (i, j, l) in enumerate(tris):
        bc = barycentric(p, verts[i], verts[j], verts[l])
        inside = np.all(bc >= -eps, axis=-1) & (idx < 0)
        idx[inside] = k
        bary[inside] = bc[inside]
    return idx, bary


def plane_grid(size: Sequence[float], subdivisions: int, diagonal: str = "02"):
    """Vertices, UVs and triangles of the built-in plane (xz at y = 0, u along +x, v along +z).

    Each cell (i, j) with corners a=(i,j), b=(i,j+1), c=(i+1,j+1), d=(i+1,j) (i along x, j
    along z) is split along ``diagonal``: "02" gives (a,b,c),(a,c,d) — the diagonal a–c,
    "13" gives (a,b,d),(b,c,d) — the diagonal b–d. the scene format does not fix the choice; the
    tests pass the renderer's.
    """
    n = int(subdivisions)
    sx, sz = float(size[0]), float(size[1])
    ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    verts = np.stack([-sx / 2 + sx * ii / n, np.zeros_like(ii, float), -sz / 2 + sz * jj / n], -1).reshape(-1, 3)
    uvs = np.stack([ii / n, jj / n], -1).reshape(-1, 2).astype(float)

    def vid(i, j):
        return i * (n + 1) + j

    tris = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = vid(i, j), vid(i, j + 1), vid(i + 1, j + 1), vid(i + 1, j)
            if diagonal == "02":
                tris += [(a, b, c), (a, c, d)]
            else:
                tris += [(a, b, d), (b, c, d)]
    return verts, uvs, tris


def euler_matrix(deg: Sequence[float]) -> np.ndarray:
    """R = Rz · Ry · Rx for rotation_euler_deg [x, y, z] (x applied first)."""
    x, y, z = np.radians(np.asarray(deg, float))
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


# --------------------------------------------------------------------------- light model


def light_terms(P: np.ndarray, N: np.ndarray, eye, lights: Sequence[Mapping], material: Mapping,
                ambient_light=(1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Phong model of the scene format at points P (…×3) with unit normals N.

    Returns (ambient+diffuse, specular, min N·L over the lights): the colour is
    ``texture × ambient_diffuse + specular``. L points from P to the light; V from P to
    ``eye``; R = reflect(−L, N) = 2(N·L)N − L.
    """
    P = np.asarray(P, float)
    N = normalize(N)
    amb = np.asarray(material.get("ambient", [0.1, 0.1, 0.1]), float)
    dif = np.asarray(material.get("diffuse", [0.8, 0.8, 0.8]), float)
    spc = np.asarray(material.get("specular", [0.0, 0.0, 0.0]), float)
    shin = float(material.get("shininess", 32.0))
    V = normalize(np.asarray(eye, float) - P)
    ad = np.broadcast_to(amb * np.asarray(ambient_light, float), P.shape).copy()
    sp = np.zeros_like(P)
    min_ndl = np.full(P.shape[:-1], np.inf)
    for light in lights:
        kind = light["type"]
        color = np.asarray(light.get("color", [1, 1, 1]), float) * float(light.get("intensity", 1.0))
        if kind == "directional":
            L = np.broadcast_to(-normalize(np.asarray(light["direction"], float)), P.shape)
            factor = np.ones(P.shape[:-1])
        else:
            to = np.asarray(light["position"], float) - P
            dist = np.linalg.norm(to, axis=-1)
            L = to / dist[..., None]
            c, l, q = light.get("attenuation", [1.0, 0.0, 0.0])
            factor = 1.0 / (c + l * dist + q * dist * dist)
            if kind == "spot":
                sd = normalize(np.asarray(light["direction"], float))
                cos_a = np.sum(-L * sd, axis=-1)
                cutoff = np.cos(np.radians(float(light.get("cutoff_deg", 30.0))))
                spot = np.where(cos_a >= cutoff, np.maximum(cos_a, 0.0) ** float(light.get("exponent", 0.0)), 0.0)
                factor = factor * spot
        ndl = np.sum(N * L, axis=-1)
        min_ndl = np.minimum(min_ndl, ndl)
        R = 2.0 * ndl[..., None] * N - L
        rdv = np.maximum(np.sum(R * V, axis=-1), 0.0)
        lc = color * factor[..., None]
        ad = ad + dif * lc * np.maximum(ndl, 0.0)[..., None]
        sp = sp + spc * lc * (rdv**shin)[..., None]
    return ad, sp, min_ndl


# --------------------------------------------------------------------------- texture sampling

BORDER_COLORS = {
    "transparent_black": (0.0, 0.0, 0.0, 0.0),
    "opaque_black": (0.0, 0.0, 0.0, 1.0),
    "opaque_white": (1.0, 1.0, 1.0, 1.0),
}


def _address(i: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Texel index after the address mode (Vulkan's wrap functions); clamp_to_border
    clamps here and :func:`_outside` says which indices read the border instead."""
    if mode == "repeat":
        return np.mod(i, n)
    if mode == "mirror_repeat":
        m = np.mod(i, 2 * n)
        return np.where(m < n, m, 2 * n - 1 - m)
    return np.clip(i, 0, n - 1)


def _outside(i: np.ndarray, n: int, mode: str) -> np.ndarray | None:
    """Where clamp_to_border reads the border colour (None for every other mode)."""
    if mode != "clamp_to_border":
        return None
    return (i < 0) | (i >= n)


def _fetch(tex: np.ndarray, y: np.ndarray, x: np.ndarray, mode_u: str, mode_v: str, border) -> np.ndarray:
    h, w = tex.shape[:2]
    flat = tex.reshape(h * w, -1)
    v = flat[_address(y, h, mode_v) * w + _address(x, w, mode_u)]
    ou, ov = _outside(x, w, mode_u), _outside(y, h, mode_v)
    if ou is None and ov is None:
        return v
    out = ou if ov is None else ov if ou is None else (ou | ov)
    if np.any(out):
        b = np.asarray(BORDER_COLORS[border] if isinstance(border, str) else border, float)[: v.shape[-1]]
        v = np.where(out[..., None], b.astype(v.dtype), v)
    return v


def sample_nearest(tex: np.ndarray, uv: np.ndarray, mode_u="clamp_to_edge", mode_v="clamp_to_edge",
                   border="transparent_black") -> np.ndarray:
    """Nearest-texel lookup of an H×W×C texture at uv (…×2), level 0."""
    h, w = tex.shape[:2]
    x = np.floor(uv[..., 0] * w).astype(np.int64)
    y = np.floor(uv[..., 1] * h).astype(np.int64)
    return _fetch(np.asarray(tex), y, x, mode_u, mode_v, border)


def sample_bilinear(tex: np.ndarray, uv: np.ndarray, mode_u="clamp_to_edge", mode_v="clamp_to_edge",
                    border="transparent_black") -> np.ndarray:
    """Bilinear lookup of an H×W×C texture at uv (…×2), level 0 (texel centres at +0.5).

    ``border`` (a name of :data:`BORDER_COLORS` or an RGBA tuple) is what ``clamp_to_border``
    reads outside the texture. The arithmetic is float64 whatever the texture's dtype, so
    coordinates far from the origin (uv ~ 1e6) keep their sub-texel position.
    """
    h, w = tex.shape[:2]
    tex = np.asarray(tex)
    uv = np.asarray(uv, dtype=np.float64)
    x = uv[..., 0] * w - 0.5
    y = uv[..., 1] * h - 0.5
    xf, yf = np.floor(x), np.floor(y)
    fx, fy = (x - xf)[..., None], (y - yf)[..., None]
    x0, y0 = xf.astype(np.int64), yf.astype(np.int64)
    f = lambda yy, xx: _fetch(tex, yy, xx, mode_u, mode_v, border)
    top = f(y0, x0) * (1 - fx) + f(y0, x0 + 1) * fx
    bot = f(y0 + 1, x0) * (1 - fx) + f(y0 + 1, x0 + 1) * fx
    return top * (1 - fy) + bot * fy


# --------------------------------------------------------------------------- ray–triangle


def intersect_triangle(o: np.ndarray, d: np.ndarray, a, b, c, *, bounded: bool = True
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Möller–Trumbore, two-sided: (t, b1, b2) for rays o + t·d against triangle abc, with
    the hit at (1 − b1 − b2)·a + b1·b + b2·c. t is NaN where the ray misses (parallel, behind
    the origin, or — when ``bounded`` — outside the triangle); with ``bounded=False`` the
    barycentrics extend the triangle's plane (what a rasterizer's attribute interpolation does
    for a sample outside the triangle)."""
    a, b, c = (np.asarray(x, float) for x in (a, b, c))
    e1, e2 = b - a, c - a
    pv = np.cross(d, e2)
    det = pv @ e1
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        tv = o - a
        b1 = np.sum(tv * pv, axis=-1) * inv
        qv = np.cross(tv, e1)
        b2 = np.sum(qv * d, axis=-1) * inv
        t = (qv @ e2) * inv
    ok = np.isfinite(t) & (np.abs(det) > 1e-300) & (t > 0)
    if bounded:
        ok &= (b1 >= 0) & (b2 >= 0) & (b1 + b2 <= 1)
    return np.where(ok, t, np.nan), b1, b2


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    """The positions (N×3) and triangles (M×3 indices from 0) of a Wavefront OBJ file: its ``v``
    lines and ``f`` lines (``i``, ``i/j``, ``i//k`` or ``i/j/k`` corners, negative indices from
    the end, polygons fanned from their first corner); everything else is ignored."""
    verts: list[list[float]] = []
    tris: list[tuple[int, int, int]] = []
    for line in open(path, encoding="utf-8"):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(c.split("/")[0]) for c in parts[1:]]
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
            tris += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    return np.asarray(verts, float), np.asarray(tris, int)


def orthographic_surface_points(verts: np.ndarray, tris: np.ndarray, eye, target, up, ortho_height: float,
                                width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The nearest surface point of a triangle mesh (world coordinates) under each pixel centre
    of an orthographic camera, by a z-buffer over the triangles: a ray from each pixel centre
    along the view direction, barycentrics of the triangles whose screen bounding box holds it.
    Returns (H×W×3 points, H×W mask of pixels that see the mesh)."""
    eye, target, up = (np.asarray(x, float) for x in (eye, target, up))
    fwd = normalize(target - eye)
    right = normalize(np.cross(fwd, up))
    upv = np.cross(right, fwd)
    rel = verts - eye
    sx, sy, depth = rel @ right, rel @ upv, rel @ fwd
    half_w = ortho_height * width / height / 2
    # Screen position in pixels (column, row) of each vertex; pixel centres at k + 0.5.
    col = (sx + half_w) / (2 * half_w) * width
    row = (ortho_height / 2 - sy) / ortho_height * height
    zbuf = np.full((height, width), np.inf)
    point = np.zeros((height, width, 3))
    for a, b, c in tris:
        cs, rs = col[[a, b, c]], row[[a, b, c]]
        j0, j1 = max(int(np.ceil(cs.min() - 0.5)), 0), min(int(np.floor(cs.max() - 0.5)), width - 1)
        i0, i1 = max(int(np.ceil(rs.min() - 0.5)), 0), min(int(np.floor(rs.max() - 0.5)), height - 1)
        if j0 > j1 or i0 > i1:
            continue
        ii, jj = np.mgrid[i0:i1 + 1, j0:j1 + 1]
        px, py = jj + 0.5, ii + 0.5
        det = (cs[1] - cs[0]) * (rs[2] - rs[0]) - (cs[2] - cs[0]) * (rs[1] - rs[0])
        if abs(det) < 1e-12:
            continue
        w1 = ((px - cs[0]) * (rs[2] - rs[0]) - (cs[2] - cs[0]) * (py - rs[0])) / det
        w2 = ((cs[1] - cs[0]) * (py - rs[0]) - (px - cs[0]) * (rs[1] - rs[0])) / det
        w0 = 1 - w1 - w2
        inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
        z = w0 * depth[a] + w1 * depth[b] + w2 * depth[c]
        near = inside & (z < zbuf[ii, jj])
        if near.any():
            zbuf[ii[near], jj[near]] = z[near]
            point[ii[near], jj[near]] = (w0[near, None] * verts[a] + w1[near, None] * verts[b] + w2[near, None] * verts[c])
    return point, np.isfinite(zbuf)

"""An independent NumPy ground truth for textured planes and quads: the mean of each pixel's
footprint, in linear light.

For each pixel, k×k stratified jittered samples of the pixel square (fixed seed) cast rays
that are intersected analytically with the scene's quads and planes (two-sided, nearest hit,
clipped by the camera's near and far planes). A hit's texture coordinate is the
perspective-correct interpolation of its triangle's corner UVs (the ray's barycentrics on the
triangle — a quad is the triangles (0,1,2) and (0,2,3)), transformed by the material's
``transform`` (offset · rotation · scale, as the scene format's ``UvTransform``), and the texture —
level 0, decoded to linear light by the exact IEC 61966-2-1 formula — is reconstructed
bilinearly with the sampler's address modes and border colour. The pixel is the box-filtered
mean of its samples, the background where a sample misses.

Nothing here calls the renderer or reuses its code: the mesh conventions, texture decoding,
procedural patterns and transforms are re-derived from the documented scene format.

``coverage``:

- ``"pixel"`` (the definition above): geometry edges are antialiased too (the true box-filtered
  image);
- ``"center"``: which surface a pixel shows is decided by the ray through its centre, as a
  rasterizer without multisampling does, and every sample of the pixel reads that triangle's
  texture mapping extended over its plane — the mean of the pixel footprint *in texture
  space*, which is what a texture filter approximates. Scoring filtering methods against it
  leaves out the geometry aliasing that no texture filter can remove.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from PIL import Image, UnidentifiedImageError

from ..core import metrics
from . import analytic

GT_VERSION = 2  # bump when the computation changes (invalidates caches)
DEFAULT_SEED = 20261213
DEFAULT_K = 16
# Samples per chunk (each costs ~150 bytes at peak): bounds memory to a few hundred MB.
CHUNK_SAMPLES = 1 << 20


class Unsupported(ValueError):
    """The scene has something this ground truth does not model (lit materials, meshes other
    than quads and planes, 16-bit images)."""


# --------------------------------------------------------------------------- textures


def _unorm8(v: np.ndarray) -> np.ndarray:
    """Rust's ``(v.clamp(0,1) * 255).round() as u8`` in f32 (round half away from zero)."""
    v = np.clip(np.asarray(v, np.float32), 0, 1) * np.float32(255.0)
    return np.floor(v + np.float32(0.5)).astype(np.uint8)


def _value_noise(w: int, h: int, cell: int, octaves: int, seed: int) -> np.ndarray:
    """Grey value noise as the scene format documents it (lowbias32 lattice hash, bilinear, f32)."""
    M = np.uint64(0xFFFFFFFF)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.uint64)

    def lattice(ix, iy, o):
        v = ((ix * np.uint64(0x9E3779B9)) & M) ^ ((iy * np.uint64(0x85EBCA6B)) & M) \
            ^ np.uint64((o * 0xC2B2AE35) & 0xFFFFFFFF) ^ np.uint64(seed & 0xFFFFFFFF)
        v ^= v >> np.uint64(16)
        v = (v * np.uint64(0x7FEB352D)) & M
        v ^= v >> np.uint64(15)
        v = (v * np.uint64(0x846CA68B)) & M
        v ^= v >> np.uint64(16)
        return (v >> np.uint64(8)).astype(np.float32) / np.float32(1 << 24)

    total = np.zeros((h, w), np.float32)
    weight, amp = np.float32(0), np.float32(1)
    for o in range(octaves):
        c = max(cell >> o, 1)
        nx, ny = -(-w // c), -(-h // c)
        fx = xs.astype(np.float32) / np.float32(c)
        fy = ys.astype(np.float32) / np.float32(c)
        x0, y0 = np.floor(fx), np.floor(fy)
        tx, ty = fx - x0, fy - y0
        x0, y0 = x0.astype(np.uint64), y0.astype(np.uint64)
        l = lambda ix, iy: lattice(ix % np.uint64(nx), iy % np.uint64(ny), o)
        top = l(x0, y0) * (1 - tx) + l(x0 + np.uint64(1), y0) * tx
        bot = l(x0, y0 + np.uint64(1)) * (1 - tx) + l(x0 + np.uint64(1), y0 + np.uint64(1)) * tx
        total += amp * (top * (1 - ty) + bot * ty)
        weight += amp
        amp *= np.float32(0.5)
    return total / weight


def procedural_texels(p: Mapping, srgb: bool = False) -> np.ndarray:
    """The 8-bit RGBA texels (H×W×4 uint8) of a procedural texture (the scene format's ``Procedural``)."""
    (kind, a), = p.items()
    w, h = (int(x) for x in a.get("size", [256, 256]))
    ys, xs = np.mgrid[0:h, 0:w]
    white, black = [1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 1.0]
    if kind == "checker":
        cell = int(a.get("cell", 32))
        is_a = ((xs // cell + ys // cell) % 2 == 0)[..., None]
        lin = np.where(is_a, np.array(a.get("color_a", white), np.float32), np.array(a.get("color_b", black), np.float32))
    elif kind == "grid":
        cell, lw = int(a.get("cell", 32)), int(a.get("line_width", 2))
        on = ((xs % cell < lw) | (ys % cell < lw))[..., None]
        lin = np.where(on, np.array(a.get("line_color", white), np.float32), np.array(a.get("background", black), np.float32))
    elif kind == "uv_gradient":
        lin = np.stack([(xs.astype(np.float32) + 0.5) / np.float32(w), (ys.astype(np.float32) + 0.5) / np.float32(h),
                        np.zeros((h, w), np.float32), np.ones((h, w), np.float32)], -1)
    elif kind == "value_noise":
        v = _value_noise(w, h, int(a.get("cell", 64)), int(a.get("octaves", 4)), int(a.get("seed", 0)))
        lin = np.stack([v, v, v, np.ones_like(v)], -1)
    else:
        raise Unsupported(f"procedural {kind!r}")
    lin = np.asarray(lin, np.float32)
    if srgb:
        enc = metrics.linear_to_srgb(lin[..., :3].astype(np.float64)).astype(np.float32)
        lin = np.concatenate([enc, lin[..., 3:]], -1)
    return _unorm8(lin)


def texture_texels(desc: Mapping, base_dir: Path | str) -> tuple[np.ndarray, bool]:
    """(8-bit RGBA texels H×W×4, srgb flag) of a scene texture."""
    if desc.get("file") is not None:
        path = Path(desc["file"])
        if not path.is_absolute():
            path = Path(base_dir) / path
        # 8-bit PNG and JPEG only: Pillow would cut a 16-bit colour PNG to 8 bits without a word,
        # and cannot read HDR, EXR or BC1 DDS files (footprint's float and compressed textures).
        head = path.read_bytes()[:25]
        if head[:8] == b"\x89PNG\r\n\x1a\n" and head[24:25] == b"\x10":
            raise Unsupported(f"{path}: a 16-bit PNG (only 8-bit images)")
        try:
            im = Image.open(path)
        except UnidentifiedImageError as e:
            raise Unsupported(f"{path}: not an 8-bit PNG or JPEG (HDR, EXR and DDS textures)") from e
        with im:
            if im.mode.startswith("I;16") or im.mode in ("I", "F"):
                raise Unsupported(f"{path}: {im.mode} images (16-bit or float)")
            texels = np.asarray(im.convert("RGBA")).copy()
        return texels, bool(desc.get("srgb", True))
    srgb = bool(desc.get("srgb", False))
    return procedural_texels(desc["procedural"], srgb), srgb


def decode_texels(texels: np.ndarray, srgb: bool) -> np.ndarray:
    """Linear-light RGBA (float32) of 8-bit texels: sRGB → linear per IEC 61966-2-1 on RGB
    when ``srgb``, alpha (and everything when not) as value / 255."""
    f = texels.astype(np.float64) / 255.0
    if srgb:
        f[..., :3] = metrics.srgb_to_linear(f[..., :3])
    return f.astype(np.float32)


def load_texture(desc: Mapping, base_dir: Path | str) -> np.ndarray:
    """Level 0 of a scene texture in linear light, H×W×4 float32."""
    return decode_texels(*texture_texels(desc, base_dir))


# --------------------------------------------------------------------------- transforms


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def object_matrix(t: Mapping | None) -> np.ndarray:
    """4×4 object-to-world matrix of a scene ``transform`` (T · R · S, or ``matrix`` rows)."""
    t = t or {}
    if t.get("matrix") is not None:
        return np.asarray(t["matrix"], float)
    m = np.eye(4)
    r = np.eye(3)
    if t.get("rotation_quat") is not None:
        r = _quat_matrix(t["rotation_quat"])
    elif t.get("rotation_euler_deg") is not None:
        r = analytic.euler_matrix(t["rotation_euler_deg"])
    s = t.get("scale", 1.0)
    s = np.full(3, float(s)) if np.isscalar(s) else np.asarray(s, float)
    m[:3, :3] = r * s[None, :]
    m[:3, 3] = np.asarray(t.get("translation", [0, 0, 0]), float)
    return m


def uv_transform(tr: Mapping | None) -> np.ndarray:
    """2×3 affine matrix of a material's UV transform: uv' = offset + R(rotation)·(scale ⊙ uv)."""
    tr = tr or {}
    off = np.asarray(tr.get("offset", [0.0, 0.0]), float)
    rot = float(tr.get("rotation", 0.0))
    sc = np.asarray(tr.get("scale", [1.0, 1.0]), float)
    c, s = math.cos(rot), math.sin(rot)
    r = np.array([[c, -s], [s, c]])
    return np.concatenate([r * sc[None, :], off[:, None]], axis=1)


# --------------------------------------------------------------------------- the scene


class TextureSampler:
    """A texture with its sampler's address modes and border colour, sampled at level 0.

    Channels that are constant, or copies of another channel (a grey photo's G and B, an
    opaque texture's alpha) — border colour included — are sampled once, so a grey texture
    costs one gather per texel instead of four.
    """

    def __init__(self, linear: np.ndarray, mode_u="clamp_to_edge", mode_v="clamp_to_edge",
                 border="transparent_black"):
        self.h, self.w = linear.shape[:2]
        self.mode_u, self.mode_v = mode_u, mode_v
        bc = np.asarray(analytic.BORDER_COLORS[border] if isinstance(border, str) else border, np.float32)
        self.border_rgba = bc
        self.uses_border = "clamp_to_border" in (mode_u, mode_v)
        tex = np.asarray(linear, np.float32).reshape(self.h * self.w, 4)
        stored, self.plan = [], []  # plan[c] = ("const", value) or ("chan", index into stored)
        for c in range(4):
            col = tex[:, c]
            v0 = col[0]
            if np.all(col == v0) and (not self.uses_border or bc[c] == v0):
                self.plan.append(("const", float(v0)))
                continue
            for si, (sc, sb) in enumerate(stored):
                if np.array_equal(sc, col) and (not self.uses_border or sb == bc[c]):
                    self.plan.append(("chan", si))
                    break
            else:
                self.plan.append(("chan", len(stored)))
                stored.append((col, bc[c]))
        self.texels = np.ascontiguousarray(np.stack([c for c, _ in stored], -1)) if stored else np.zeros((self.h * self.w, 0), np.float32)
        self.border = np.array([b for _, b in stored], np.float32)

    def _index(self, i: np.ndarray, n: int, mode: str):
        if mode == "repeat":
            j = (i & (n - 1)) if n & (n - 1) == 0 else np.mod(i, n)
        else:
            j = analytic._address(i, n, mode)
        return j, (analytic._outside(i, n, mode) if self.uses_border else None)

    def _expand(self, vals: np.ndarray) -> np.ndarray:
        out = np.empty(vals.shape[:-1] + (4,), np.float32)
        for c, (kind, v) in enumerate(self.plan):
            out[..., c] = v if kind == "const" else vals[..., v]
        return out

    def _gather(self, yi, xi):
        (ya, oy), (xa, ox) = yi, xi
        v = np.take(self.texels, ya * self.w + xa, axis=0)
        if self.uses_border:
            out = oy if ox is None else ox if oy is None else (ox | oy)
            if out is not None and np.any(out):
                v[out] = self.border
        return v

    def expand_sums(self, sums: np.ndarray, n: np.ndarray) -> np.ndarray:
        """RGBA sums (P×4) from per-pixel sums of the stored channels (P×S) over n samples."""
        out = np.empty((sums.shape[0], 4))
        for c, (kind, v) in enumerate(self.plan):
            out[:, c] = v * n if kind == "const" else sums[:, v]
        return out

    def bilinear_uv(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The stored channels (N×S float32) at (u, v) (float64), bilinear, texel centres at
        +0.5; :meth:`expand_sums` or :meth:`_expand` turn them into RGBA."""
        if self.texels.shape[1] == 0:
            return np.zeros((u.shape[0], 0), np.float32)
        x = u * self.w
        x -= 0.5
        y = v * self.h
        y -= 0.5
        xf, yf = np.floor(x), np.floor(y)
        x -= xf
        y -= yf
        fx = x.astype(np.float32)[:, None]
        fy = y.astype(np.float32)[:, None]
        del x, y
        x0, y0 = xf.astype(np.int64), yf.astype(np.int64)
        del xf, yf
        xa, xb = self._index(x0, self.w, self.mode_u), self._index(x0 + 1, self.w, self.mode_u)
        ya, yb = self._index(y0, self.h, self.mode_v), self._index(y0 + 1, self.h, self.mode_v)
        top = self._gather(ya, xa)
        top += (self._gather(ya, xb) - top) * fx
        bot = self._gather(yb, xa)
        bot += (self._gather(yb, xb) - bot) * fx
        bot -= top
        bot *= fy
        top += bot
        return top

    def nearest_uv(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The stored channels (N×S float32) of the texel containing (u, v)."""
        if self.texels.shape[1] == 0:
            return np.zeros((u.shape[0], 0), np.float32)
        x = np.floor(u * self.w).astype(np.int64)
        y = np.floor(v * self.h).astype(np.int64)
        return self._gather(self._index(y, self.h, self.mode_v), self._index(x, self.w, self.mode_u))

    def bilinear(self, uv: np.ndarray) -> np.ndarray:
        """RGBA (N×4 float32) at uv (N×2 float64), bilinear."""
        return self._expand(self.bilinear_uv(np.asarray(uv[:, 0], float), np.asarray(uv[:, 1], float)))

    def nearest(self, uv: np.ndarray) -> np.ndarray:
        """RGBA (N×4 float32) of the texel containing uv."""
        return self._expand(self.nearest_uv(np.asarray(uv[:, 0], float), np.asarray(uv[:, 1], float)))


@dataclass
class Triangle:
    verts: np.ndarray  # 3×3 world positions
    uvs: np.ndarray  # 3×2 transformed texture coordinates
    material: int  # index into Model.materials
    # b1·den, b2·den, t·den and den (Möller–Trumbore) as affine functions of the pixel
    # position (x, y, 1): 4×3, filled by Model.
    rows: np.ndarray | None = None


@dataclass
class Material:
    base_color: np.ndarray  # RGBA
    sampler: TextureSampler | None


@dataclass
class Model:
    width: int
    height: int
    background: np.ndarray
    camera: analytic.Camera
    triangles: list[Triangle]
    materials: list[Material] = field(default_factory=list)

    def rays(self, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ray origins and *unnormalised* directions through pixel positions, the direction's
        component along the view axis being 1 (so a ray's t is its point's view depth)."""
        cam = self.camera
        r, u, f = cam.basis()
        nx, ny = cam.ndc_of_pixels(self.width, self.height, xs, ys)
        aspect = self.width / self.height
        if cam.projection == "orthographic":
            hh = cam.ortho_height / 2.0
            o = cam.eye + (nx[..., None] * hh * aspect) * r + (ny[..., None] * hh) * u
            return o, np.broadcast_to(f, o.shape)
        t = math.tan(math.radians(cam.fov_y_deg) / 2.0)
        d = f + (nx[..., None] * t * aspect) * r + (ny[..., None] * t) * u
        return np.broadcast_to(cam.eye, d.shape), d

    def prepare(self) -> None:
        """Each triangle's Möller–Trumbore numerators and denominator are affine in the pixel
        position for both projections (perspective: the origin is fixed and the direction
        affine; orthographic: the reverse), so they are fitted exactly from three pixels and
        a sample then costs a few multiply-adds instead of cross products."""
        px = np.array([0.0, float(self.width), 0.0])
        py = np.array([0.0, 0.0, float(self.height)])
        o, d = self.rays(px, py)
        o, d = np.array(o), np.array(d)
        for tri in self.triangles:
            a, b, c = tri.verts
            e1, e2 = b - a, c - a
            pv = np.cross(d, e2)
            den = pv @ e1
            tv = o - a
            qv = np.cross(tv, e1)
            vals = np.stack([np.sum(tv * pv, -1), np.sum(d * qv, -1), qv @ e2, den])  # 4 × 3 points
            tri.rows = np.stack([(vals[:, 1] - vals[:, 0]) / self.width, (vals[:, 2] - vals[:, 0]) / self.height,
                                 vals[:, 0]], -1)


def planar_geometry(mesh: Mapping) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int, int]]]:
    """(corners 4×3, uvs 4×2, triangles) of a quad or plane mesh in object space.

    A plane (xz at y = 0, u along +x and v along +z, 0..1 across) has texture coordinates
    affine in position, so its subdivisions and diagonals do not change the mapping: it is one
    quad here."""
    if "quad" in mesh:
        q = mesh["quad"]
        return np.asarray(q["corners"], float), np.asarray(q["uvs"], float), analytic.quad_triangles()
    if "plane" in mesh:
        sx, sz = (float(v) for v in mesh["plane"].get("size", [2.0, 2.0]))
        c = np.array([[-sx / 2, 0, -sz / 2], [-sx / 2, 0, sz / 2], [sx / 2, 0, sz / 2], [sx / 2, 0, -sz / 2]])
        uv = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
        return c, uv, analytic.quad_triangles()
    raise Unsupported(f"mesh {next(iter(mesh))!r} (only quad and plane)")


def model_of(scene: Mapping, base_dir: Path | str) -> Model:
    """The scene as triangles and decoded textures; raises :class:`Unsupported`."""
    out = scene.get("output", {})
    w, h = int(out.get("width", 256)), int(out.get("height", 256))
    bg = np.asarray(out.get("background", [0, 0, 0, 1]), float)
    cam = analytic.Camera.from_scene(scene)
    textures: dict[str, np.ndarray] = {}
    mat_index: dict[str, tuple[int, np.ndarray]] = {}
    model = Model(w, h, bg, cam, [])
    for obj in scene.get("objects", []):
        name = obj["material"]
        if name not in mat_index:
            m = scene["materials"][name]
            if m.get("shading", "phong") != "unlit":
                raise Unsupported(f"material {name!r}: shading {m.get('shading', 'phong')!r} (only unlit)")
            # what the model does not draw: the nearest opaque hit, its base colour and texture only
            for what, present in (("combiner stages", bool(m.get("stages"))), ("blending", m.get("blend") is not None),
                                  ("a depth test other than less", m.get("depth_compare") not in (None, "less", "less_equal"))):
                if present:
                    raise Unsupported(f"material {name!r}: {what} (only opaque base colour × texture)")
            tu = m.get("base_color_texture")
            sampler = None
            uvm = np.array([[1.0, 0, 0], [0, 1.0, 0]])
            if tu:
                if int(tu.get("uv_set", 0)) != 0:
                    raise Unsupported("uv_set other than 0")
                coords = (tu.get("coordinates") or {}).get("type", "natural")
                matrix = tu.get("matrix")
                if (coords != "natural" or tu.get("animation") is not None
                        or (matrix is not None and not np.array_equal(np.asarray(matrix, float), np.eye(4)))):
                    raise Unsupported(f"material {name!r}: texture coordinates {coords!r}, a texture matrix or an "
                                      "animation (only the mesh's own UVs)")
                tn = tu["texture"]
                desc = scene["textures"][tn]
                if desc.get("file") is None and desc.get("procedural") is None:
                    raise Unsupported(f"texture {tn!r}: {', '.join(sorted(desc))} (only image files and procedural "
                                      "patterns)")
                if tn not in textures:
                    textures[tn] = load_texture(scene["textures"][tn], base_dir)
                s = scene.get("samplers", {})[tu["sampler"]]
                sampler = TextureSampler(textures[tn], s.get("address_mode_u", "clamp_to_edge"),
                                         s.get("address_mode_v", "clamp_to_edge"),
                                         s.get("border_color", "transparent_black"))
                uvm = uv_transform(tu.get("transform"))
            mat_index[name] = (len(model.materials), uvm)
            model.materials.append(Material(np.asarray(m.get("base_color", [1, 1, 1, 1]), float), sampler))
        mi, uvm = mat_index[name]
        corners, uvs, tris = planar_geometry(obj["mesh"])
        mm = object_matrix(obj.get("transform"))
        world = corners @ mm[:3, :3].T + mm[:3, 3]
        tuv = uvs @ uvm[:, :2].T + uvm[:, 2]
        for tri in tris:
            model.triangles.append(Triangle(world[list(tri)], tuv[list(tri)], mi))
    model.prepare()
    return model


# --------------------------------------------------------------------------- sampling


def _jitter(seed: int, k: int, row: int, width: int, strata: np.ndarray) -> np.ndarray:
    """Stratified jittered offsets in [0,1)² for every pixel of one row: W×k×k×2 (one seeded
    generator per row, so the samples do not depend on how rows are chunked)."""
    rng = np.random.default_rng([seed, k, row])
    return strata + rng.random((width, k, k, 2)) / k


def _strata(k: int) -> np.ndarray:
    ii, jj = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")  # ii: y stratum, jj: x stratum
    return np.stack([jj / k, ii / k], -1)


def _hits(model: Model, xs: np.ndarray, ys: np.ndarray, only: np.ndarray | None = None):
    """Nearest hit of the rays through pixel positions (xs, ys): (triangle index or −1, u, v).
    With ``only`` (a triangle index per ray, −1 for none), each ray is intersected with that
    triangle's unbounded plane instead (no inside test, no depth test)."""
    n = xs.shape[0]
    best_t = np.full(n, np.inf)
    best = np.full(n, -1, np.int64)
    U = np.zeros(n)
    V = np.zeros(n)
    near, far = model.camera.near, model.camera.far
    xy1 = np.empty((3, n))
    xy1[0], xy1[1], xy1[2] = xs, ys, 1.0
    for ti, tri in enumerate(model.triangles):
        r = tri.rows  # b1·den, b2·den, t·den, den
        d1, d2 = tri.uvs[1] - tri.uvs[0], tri.uvs[2] - tri.uvs[0]
        # u·den and v·den are affine too: uv0·den + d1·(b1·den) + d2·(b2·den)
        m = np.concatenate([r, (tri.uvs[0][:, None] * r[3] + d1[:, None] * r[0] + d2[:, None] * r[1])])
        q = m @ xy1  # 6 × n
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            np.divide(1.0, q[3], out=q[3])
            q[[0, 1, 2, 4, 5]] *= q[3]
            b1, b2, t, u, v = q[0], q[1], q[2], q[4], q[5]
            ok = (t >= near) & (t <= far)  # t is the view depth (see Model.rays)
            if only is None:
                ok &= (b1 >= 0) & (b2 >= 0) & (b1 + b2 <= 1) & (t < best_t)
            else:
                ok &= only == ti
        np.copyto(U, u, where=ok)
        np.copyto(V, v, where=ok)
        np.copyto(best_t, t, where=ok)
        best[ok] = ti
    return best, U, V


def render(scene: Mapping, *, base_dir: Path | str = ".", k: int = DEFAULT_K, seed: int = DEFAULT_SEED,
           coverage: str = "pixel", reconstruction: str = "bilinear", chunk_samples: int = CHUNK_SAMPLES,
           progress=None, rows: Sequence[int] | None = None) -> np.ndarray:
    """The ground-truth linear RGBA image (H×W×4 float64) of a quad/plane scene.

    ``rows``: compute only these image rows (the result is then len(rows)×W×4); each pixel's
    samples are the same as in the whole image.

    ``k``: samples per pixel side (k² per pixel, one per stratum, jittered with ``seed``).
    ``coverage``: ``"pixel"`` or ``"center"`` (see the module docstring). ``progress``: an
    optional callable given the number of rows done after each chunk. ``reconstruction``:
    ``"bilinear"`` (the definition) or ``"nearest"`` (the texture as texel squares — on a
    texel-exact view the image is then the texture itself, a check of the geometry).
    """
    if reconstruction not in ("bilinear", "nearest"):
        raise ValueError(f"reconstruction {reconstruction!r}")
    if coverage not in ("pixel", "center"):
        raise ValueError(f"coverage {coverage!r}")
    model = model_of(scene, base_dir)
    w, h, kk = model.width, model.height, k * k
    row_list = np.arange(h) if rows is None else np.asarray(rows, np.int64)
    img = np.empty((row_list.size, w, 4))
    strata = _strata(k)
    tri_material = np.array([t.material for t in model.triangles] + [-1], np.int64)  # [-1]: a miss
    rows_per_chunk = max(1, chunk_samples // (w * kk))
    for y0 in range(0, row_list.size, rows_per_chunk):
        y1 = min(row_list.size, y0 + rows_per_chunk)
        rows = row_list[y0:y1]
        npx = (y1 - y0) * w
        jit = np.stack([_jitter(seed, k, int(r), w, strata) for r in rows])  # R×W×k×k×2
        xs = (np.arange(w)[None, :, None, None] + jit[..., 0]).reshape(-1)
        ys = (rows[:, None, None, None] + jit[..., 1]).reshape(-1)
        del jit
        only = centre = None
        if coverage == "center":
            cy, cx = np.meshgrid(rows + 0.5, np.arange(w) + 0.5, indexing="ij")
            centre, _, _ = _hits(model, cx.reshape(-1), cy.reshape(-1))
            only = np.repeat(centre, kk)
        tri, U, V = _hits(model, xs, ys, only)
        del xs, ys, only
        acc = np.zeros((npx, 4))
        n_hit = np.zeros(npx)
        mat = tri_material[tri]
        for mi, m in enumerate(model.materials):
            sel = mat == mi
            every = bool(np.all(sel))
            if every:
                n_m = np.full(npx, float(kk))
            else:
                idx = np.nonzero(sel)[0]
                if idx.size == 0:
                    continue
                pix = idx // kk
                n_m = np.bincount(pix, minlength=npx).astype(float)
            if m.sampler is None:
                acc += n_m[:, None] * m.base_color
            else:
                smp = m.sampler
                uu, vv = (U, V) if every else (U[idx], V[idx])
                vals = smp.bilinear_uv(uu, vv) if reconstruction == "bilinear" else smp.nearest_uv(uu, vv)
                if every:
                    sums = vals.reshape(npx, kk, -1).sum(1, dtype=np.float64)
                else:
                    sums = np.stack([np.bincount(pix, weights=vals[:, c], minlength=npx)
                                     for c in range(vals.shape[1])], -1) if vals.shape[1] else np.zeros((npx, 0))
                acc += m.base_color * smp.expand_sums(sums, n_m)
            n_hit += n_m
        if coverage == "center":
            # samples whose ray misses the extended plane (beyond its horizon) do not count;
            # a pixel whose centre misses shows the background
            mean = acc / np.maximum(n_hit, 1)[:, None]
            mean = np.where(((centre >= 0) & (n_hit > 0))[:, None], mean, model.background)
        else:
            mean = (acc + (kk - n_hit)[:, None] * model.background) / kk
        img[y0:y1] = mean.reshape(y1 - y0, w, 4)
        if progress is not None:
            progress(y1 - y0)
    return img


# --------------------------------------------------------------------------- caching


def cache_key(scene: Mapping, base_dir: Path | str, k: int, seed: int, coverage: str) -> str:
    """A hash of everything the ground truth depends on: the scene without the sampler fields
    it ignores (filters, method, LOD), the texture files' size and modification time, k, the
    seed, the coverage mode and :data:`GT_VERSION`."""
    sc = json.loads(json.dumps(scene))
    for name, s in (sc.get("samplers") or {}).items():
        sc["samplers"][name] = {f: s[f] for f in ("address_mode_u", "address_mode_v", "border_color") if f in s}
    files = {}
    for name, t in (sc.get("textures") or {}).items():
        if t.get("file"):
            p = Path(t["file"]) if Path(t["file"]).is_absolute() else Path(base_dir) / t["file"]
            st = p.stat()
            files[name] = [str(p.resolve()), st.st_size, st.st_mtime_ns]
    blob = json.dumps({"v": GT_VERSION, "scene": sc, "files": files, "k": k, "seed": seed, "coverage": coverage},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def cache_path(scene: Mapping, *, base_dir: Path | str, cache_dir: Path | str, k: int, seed: int = DEFAULT_SEED,
               coverage: str = "pixel") -> Path:
    """Where :func:`cached_render` keeps this ground truth."""
    return Path(cache_dir) / f"gt-{cache_key(scene, base_dir, k, seed, coverage)}.npy"


def load_cached(path: Path) -> np.ndarray | None:
    return np.load(path).astype(np.float64) if path.is_file() else None


def store_cached(path: Path, img: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}.npy")
    np.save(tmp, img.astype(np.float32))
    os.replace(tmp, path)


def cached_render(scene: Mapping, *, base_dir: Path | str, cache_dir: Path | str | None, k: int = DEFAULT_K,
                  seed: int = DEFAULT_SEED, coverage: str = "pixel", progress=None) -> np.ndarray:
    """:func:`render`, kept as ``<cache_dir>/gt-<key>.npy`` (float32) when ``cache_dir``."""
    if cache_dir is None:
        return render(scene, base_dir=base_dir, k=k, seed=seed, coverage=coverage, progress=progress)
    path = cache_path(scene, base_dir=base_dir, cache_dir=cache_dir, k=k, seed=seed, coverage=coverage)
    img = load_cached(path)
    if img is not None:
        return img
    img = render(scene, base_dir=base_dir, k=k, seed=seed, coverage=coverage, progress=progress)
    store_cached(path, img)
    return img


# --------------------------------------------------------------------------- tiles (tasks of a cluster)

# samples per tile task: a few seconds of NumPy, so that the tasks' overhead (ms) and each tile's
# model (tens of ms: the texture decoded) stay small, while a 64²-sample ground truth of a
# 384² scene is about a hundred and fifty tiles for the workers to share
TILE_SAMPLES = 1 << 22


def tile_rows(width: int, height: int, k: int, tile_samples: int | None = None) -> list[tuple[int, int]]:
    """The image's rows cut into tiles of whole rows, about ``tile_samples`` samples each
    (default :data:`TILE_SAMPLES`)."""
    per = max(1, (tile_samples or TILE_SAMPLES) // max(1, width * k * k))
    return [(y, min(height, y + per)) for y in range(0, height, per)]


def tile_task(ctx, *, scene: Mapping, base_dir: str, k: int, seed: int, coverage: str, rows: Sequence[int]) -> np.ndarray:
    """Rows ``rows[0]`` to ``rows[1]`` (not included) of :func:`render` as a task of the cluster
    (``base_dir`` relative to the repository, or absolute; files named by digest are fetched)."""
    from ..core.paths import REPO_ROOT

    return render(ctx.local(scene), base_dir=REPO_ROOT / base_dir, k=k, seed=seed, coverage=coverage,
                  rows=range(rows[0], rows[1]))


def tile_tasks(scene: Mapping, *, base_dir: Path | str, k: int, seed: int = DEFAULT_SEED, coverage: str = "pixel",
               tile_samples: int | None = None, blobs: Sequence[str] = (), label: str = "ground truth") -> list:
    """The tasks of :func:`render`'s tiles (their values, concatenated by :func:`assemble`, are
    the image :func:`render` makes in one piece, byte for byte: a pixel's samples do not depend
    on the rows computed with it)."""
    from ..core.cluster import Task, repo_path

    out = scene.get("output", {})
    w, h = int(out.get("width", 256)), int(out.get("height", 256))
    return [Task("py_harness.oracles.ground_truth:tile_task",
                 {"scene": scene, "base_dir": repo_path(Path(base_dir)), "k": int(k), "seed": int(seed),
                  "coverage": coverage, "rows": [y0, y1]}, tuple(blobs), label=f"{label} k={k} rows {y0}-{y1}")
            for y0, y1 in tile_rows(w, h, k, tile_samples)]


def assemble(tiles: Sequence[np.ndarray]) -> np.ndarray:
    """The image of :func:`tile_tasks`' values, in their order."""
    return np.concatenate(list(tiles), axis=0)


# --------------------------------------------------------------------------- convergence


def convergence(scene: Mapping, *, base_dir: Path | str, ks: Sequence[int] = (4, 8, 16, 32),
                seed: int = DEFAULT_SEED, coverage: str = "pixel", cache_dir: Path | str | None = None,
                progress=None) -> dict:
    """How the estimate changes as the samples per pixel side double.

    Returns ``{"ks": [...], "steps": [{"k", "k_next", "flip", "psnr", "max_abs"}, ...],
    "final_k", "final_flip", "final_psnr"}``: each step compares the image at k with the one
    at the next k (FLIP and PSNR on the sRGB images, linear → sRGB exactly). The estimate has
    converged for a comparison when ``final_flip`` (the last doubling's change) is below the
    smallest FLIP gap that comparison reports; :func:`resolves` says so.
    """
    ks = sorted(int(x) for x in ks)
    imgs = {k: cached_render(scene, base_dir=base_dir, cache_dir=cache_dir, k=k, seed=seed, coverage=coverage,
                             progress=progress) for k in ks}
    return convergence_of(imgs, seed=seed, coverage=coverage)


def convergence_of(imgs: Mapping[int, np.ndarray], *, seed: int, coverage: str) -> dict:
    """:func:`convergence` of images already made (by k)."""
    ks = sorted(imgs)
    steps = []
    for a, b in zip(ks, ks[1:]):
        m = metrics.all_metrics(imgs[b], imgs[a], linear=True)
        steps.append({"k": a, "k_next": b, "flip": m["flip"], "psnr": m["psnr"], "max_abs": m["max_abs"]})
    return {
        "ks": ks,
        "seed": seed,
        "coverage": coverage,
        "steps": steps,
        "final_k": ks[-1],
        "final_flip": steps[-1]["flip"] if steps else None,
        "final_psnr": steps[-1]["psnr"] if steps else None,
        "images": dict(imgs),
    }


def resolves(convergence_flip: float | None, flips: Mapping[str, float],
             identical: Sequence[Sequence[str]] = ()) -> dict:
    """Whether the ground truth's last doubling changed FLIP (``convergence_flip``) by less
    than the gaps between the FLIP values reported for the methods.

    Methods whose images are identical (``identical``: groups of labels — e.g. anisotropy
    levels a driver treats alike) count once: they have no gap to resolve. A gap no larger
    than ``convergence_flip`` is below the ground truth's resolution: such methods are
    reported as tied (``ties``: chains of methods, best first, each closer than the resolution
    to the next), and the gaps the report then makes — between one tie group and the next —
    are compared with the resolution (``reported_gaps_converged``). ``converged`` and
    ``gaps_not_resolved`` keep the raw reading over every pair of neighbours."""
    rep: dict[tuple, float] = {}
    for lab, f in flips.items():
        g = next((tuple(s) for s in identical if lab in s), (lab,))
        rep.setdefault(g, f)
    names = sorted(rep, key=lambda g: rep[g])
    gaps = [(rep[b] - rep[a], "/".join(a), "/".join(b)) for a, b in zip(names, names[1:])]
    out = {"convergence_flip": convergence_flip, "smallest_gap": None, "between": None, "converged": None,
           "gaps_not_resolved": [], "ties": [], "smallest_reported_gap": None, "reported_gaps_converged": None}
    if not gaps:
        return out
    g = min(gaps)
    out.update(smallest_gap=g[0], between=[g[1], g[2]])
    if convergence_flip is None:
        return out
    out["converged"] = bool(convergence_flip < g[0])
    out["gaps_not_resolved"] = [[a, b, d] for d, a, b in gaps if d <= convergence_flip]
    groups = [[names[0]]]
    for (d, _, _), nxt in zip(gaps, names[1:]):
        if d <= convergence_flip:
            groups[-1].append(nxt)
        else:
            groups.append([nxt])
    out["ties"] = [[lab for m in grp for lab in m] for grp in groups if len(grp) > 1]
    between = [rep[b[0]] - rep[a[-1]] for a, b in zip(groups, groups[1:])]
    if between:
        out["smallest_reported_gap"] = min(between)
        out["reported_gaps_converged"] = bool(convergence_flip < min(between))
    return out


# --------------------------------------------------------------------------- exact, axis-aligned


def _hat_integral(u: np.ndarray) -> np.ndarray:
    """∫_{-∞}^{u} max(0, 1 − |x|) dx."""
    u = np.clip(u, -1.0, 1.0)
    return np.where(u < 0, 0.5 * (u + 1) ** 2, 1.0 - 0.5 * (1 - u) ** 2)


def box_weights(a: np.ndarray, b: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Weights (P × (n + 1)) such that ``W @ texels`` is the mean over [a_p, b_p] (texel
    units, texel i centred at i + 0.5) of the linear interpolation of ``n`` texels under
    address mode ``mode``; column n is the border colour (clamp_to_border)."""
    W = np.zeros((a.shape[0], n + 1))
    for p, (lo, hi) in enumerate(zip(a, b)):
        lo, hi = min(lo, hi), max(lo, hi)
        j = np.arange(math.floor(lo - 1.5), math.ceil(hi + 0.5) + 1, dtype=np.int64)
        c = j + 0.5
        w = _hat_integral(hi - c) - _hat_integral(lo - c)
        if mode == "clamp_to_border":
            col = np.where((j < 0) | (j >= n), n, j)
        else:
            col = analytic._address(j, n, mode)
        if hi > lo:
            np.add.at(W[p], col, w / (hi - lo))
        else:  # a zero-width footprint: the point value
            x = lo - 0.5
            j0 = math.floor(x)
            f = x - j0
            for jj, ww in ((j0, 1 - f), (j0 + 1, f)):
                cc = (n if (jj < 0 or jj >= n) else jj) if mode == "clamp_to_border" else int(analytic._address(np.int64(jj), n, mode))
                W[p, cc] += ww
    return W


def exact_box(scene: Mapping, *, base_dir: Path | str = ".") -> np.ndarray:
    """The exact ground truth (no sampling) of a scene whose pixels all show one textured
    quad/plane through an affine, axis-aligned pixel → uv map (an orthographic camera looking
    at a quad whose u runs along the image's x and v along its y, the quad possibly tilted
    about either axis): the box filter of the bilinear reconstruction over each pixel is then
    separable, and each 1D mean is a closed-form integral of the hat functions. Raises
    :class:`Unsupported` for other scenes.

    The stratified :func:`render` converges to it; it serves sweeps with extreme footprints
    (thousands of texels per pixel, 1e6 texture repeats) where sampling would need too many
    samples.
    """
    model = model_of(scene, base_dir)
    if model.camera.projection != "orthographic":
        raise Unsupported("exact_box needs an orthographic camera")
    if len(model.materials) != 1 or model.materials[0].sampler is None:
        raise Unsupported("exact_box needs exactly one textured material")
    w, h = model.width, model.height
    ys, xs = np.mgrid[0:h + 1, 0:w + 1].astype(float)
    tri, _, _ = _hits(model, xs.reshape(-1), ys.reshape(-1))
    if np.any(tri < 0):
        raise Unsupported("exact_box needs the quad to cover every pixel")
    smp = model.materials[0].sampler
    # Each triangle's uv is (uv·den row)/(den row) of the pixel position; orthographic makes
    # den constant, so uv is affine with these coefficients (computed without fitting, so
    # they stay exact for coordinates near 1e6).
    coefs = []
    for ti in np.unique(tri):
        t = model.triangles[int(ti)]
        r = t.rows
        d1, d2 = t.uvs[1] - t.uvs[0], t.uvs[2] - t.uvs[0]
        num = t.uvs[0][:, None] * r[3] + d1[:, None] * r[0] + d2[:, None] * r[1]  # 2 × 3
        if abs(r[3, 0]) + abs(r[3, 1]) > 1e-12 * abs(r[3, 2]):
            raise Unsupported("exact_box needs a constant Möller–Trumbore denominator (orthographic)")
        coefs.append(num / r[3, 2])
    coef_u, coef_v = coefs[0]
    texels = np.array([smp.w, smp.h], float)[:, None]
    span = np.array([w, h, 1.0])
    for c in coefs[1:]:  # one planar mapping: every triangle's agrees (to 1e-6 texels over the image)
        if np.max(np.abs((c - coefs[0]) * texels * span)) > 1e-6:
            raise Unsupported("exact_box needs one affine uv mapping over the quad")
    # axis-aligned: u must not change along y nor v along x (by 1e-6 texels over the image)
    if abs(coef_u[1]) * h * smp.w > 1e-6 or abs(coef_v[0]) * w * smp.h > 1e-6:
        raise Unsupported("exact_box needs u along the image's x and v along its y")
    mat = model.materials[0]
    smp = mat.sampler
    tw, th = smp.w, smp.h
    px = np.arange(w, dtype=float)
    py = np.arange(h, dtype=float)
    # texel coordinates of each pixel's edges (computed from the pixel indices, in float64)
    ax = (coef_u[0] * px + coef_u[2]) * tw
    bx = (coef_u[0] * (px + 1) + coef_u[2]) * tw
    ay = (coef_v[1] * py + coef_v[2]) * th
    by = (coef_v[1] * (py + 1) + coef_v[2]) * th
    Wx = box_weights(ax, bx, tw, smp.mode_u)
    Wy = box_weights(ay, by, th, smp.mode_v)
    tex = smp._expand(smp.texels).reshape(th, tw, 4).astype(np.float64)
    border = np.asarray(smp.border_rgba, np.float64)
    ext = np.empty((th + 1, tw + 1, 4))
    ext[:th, :tw] = tex
    ext[th, :] = border
    ext[:, tw] = border
    img = np.einsum("yi,ijc,xj->yxc", Wy, ext, Wx, optimize=True)
    return img * mat.base_color

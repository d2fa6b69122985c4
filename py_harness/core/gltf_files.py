"""glTF 2.0 files written by an independent tool (pygltflib), for the import's tests, its
benchmark and the committed scenes in scenes/gltf/: footprint never writes glTF, so what it
reads here is what another tool made of the specification."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import numpy as np
import pygltflib as g
from PIL import Image

# glTF's sampler constants (glTF 2.0 §5.26).
NEAREST, LINEAR = 9728, 9729
NEAREST_MIPMAP_NEAREST, LINEAR_MIPMAP_NEAREST = 9984, 9985
NEAREST_MIPMAP_LINEAR, LINEAR_MIPMAP_LINEAR = 9986, 9987
CLAMP_TO_EDGE, MIRRORED_REPEAT, REPEAT = 33071, 33648, 10497


def png_bytes(texels: np.ndarray) -> bytes:
    """An (h, w, 4) uint8 array as PNG."""
    out = io.BytesIO()
    Image.fromarray(texels, "RGBA").save(out, format="PNG")
    return out.getvalue()


def palette_texture(w: int, h: int, seed: int = 1) -> np.ndarray:
    """A w×h texture whose texels all differ (so a pixel's colour names the texel it read)."""
    rng = np.random.default_rng(seed)
    n = w * h
    # Distinct colours on a coarse lattice, far apart in every channel step.
    codes = rng.permutation(6**3)[:n]
    rgb = np.stack([codes // 36, (codes // 6) % 6, codes % 6], axis=1) * 51
    tex = np.concatenate([rgb, np.full((n, 1), 255)], axis=1).astype(np.uint8)
    return tex.reshape(h, w, 4)


class Builder:
    """A glTF document made with pygltflib, its binary data in one buffer."""

    def __init__(self) -> None:
        self.gltf = g.GLTF2(asset=g.Asset(version="2.0", generator="pygltflib (footprint tests)"))
        self.blob = bytearray()

    def view(self, data: bytes, target: int | None = None, stride: int | None = None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        self.gltf.bufferViews.append(
            g.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target, byteStride=stride)
        )
        self.blob.extend(data)
        return len(self.gltf.bufferViews) - 1

    def accessor(self, array: np.ndarray, kind: str, target: int | None = None, bounds: bool = False) -> int:
        a = np.ascontiguousarray(array)
        comp = {np.dtype(np.float32): g.FLOAT, np.dtype(np.uint32): g.UNSIGNED_INT, np.dtype(np.uint16): g.UNSIGNED_SHORT}[a.dtype]
        view = self.view(a.tobytes(), target)
        acc = g.Accessor(bufferView=view, componentType=comp, count=len(a), type=kind)
        if bounds:
            acc.min = a.min(axis=0).tolist()
            acc.max = a.max(axis=0).tolist()
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def image(self, texels: np.ndarray) -> int:
        self.gltf.images.append(g.Image(bufferView=self.view(png_bytes(texels)), mimeType="image/png"))
        return len(self.gltf.images) - 1

    def sampler(self, **fields) -> int:
        self.gltf.samplers.append(g.Sampler(**fields))
        return len(self.gltf.samplers) - 1

    def texture(self, image: int, sampler: int | None = None) -> int:
        self.gltf.textures.append(g.Texture(source=image, sampler=sampler))
        return len(self.gltf.textures) - 1

    def extension(self, name: str) -> None:
        if name not in self.gltf.extensionsUsed:
            self.gltf.extensionsUsed.append(name)

    def material(self, texture: int | None = None, tex_coord: int = 0, transform: dict | None = None, unlit: bool = True, **fields) -> int:
        pbr = g.PbrMetallicRoughness(baseColorFactor=fields.pop("base_color", [1.0, 1.0, 1.0, 1.0]),
                                     metallicFactor=fields.pop("metallic", 0.0), roughnessFactor=fields.pop("roughness", 1.0))
        if texture is not None:
            info = g.TextureInfo(index=texture, texCoord=tex_coord)
            if transform is not None:
                self.extension("KHR_texture_transform")
                info.extensions = {"KHR_texture_transform": transform}
            pbr.baseColorTexture = info
        fields.setdefault("doubleSided", True)
        m = g.Material(pbrMetallicRoughness=pbr, **fields)
        if unlit:
            self.extension("KHR_materials_unlit")
            m.extensions = {"KHR_materials_unlit": {}}
        self.gltf.materials.append(m)
        return len(self.gltf.materials) - 1

    def mesh(self, positions, uv0=None, uv1=None, normals=None, indices=None, material: int | None = None) -> int:
        attrs = g.Attributes(POSITION=self.accessor(np.asarray(positions, np.float32), g.VEC3, g.ARRAY_BUFFER, bounds=True))
        if normals is not None:
            attrs.NORMAL = self.accessor(np.asarray(normals, np.float32), g.VEC3, g.ARRAY_BUFFER)
        if uv0 is not None:
            attrs.TEXCOORD_0 = self.accessor(np.asarray(uv0, np.float32), g.VEC2, g.ARRAY_BUFFER)
        if uv1 is not None:
            attrs.TEXCOORD_1 = self.accessor(np.asarray(uv1, np.float32), g.VEC2, g.ARRAY_BUFFER)
        prim = g.Primitive(attributes=attrs, material=material)
        if indices is not None:
            prim.indices = self.accessor(np.asarray(indices, np.uint32).reshape(-1), g.SCALAR, g.ELEMENT_ARRAY_BUFFER)
        self.gltf.meshes.append(g.Mesh(primitives=[prim]))
        return len(self.gltf.meshes) - 1

    def node(self, **fields) -> int:
        self.gltf.nodes.append(g.Node(**fields))
        return len(self.gltf.nodes) - 1

    def camera_orthographic(self, xmag: float, ymag: float, znear: float = 0.1, zfar: float = 100.0) -> int:
        self.gltf.cameras.append(g.Camera(type="orthographic", orthographic=g.Orthographic(xmag=xmag, ymag=ymag, znear=znear, zfar=zfar)))
        return len(self.gltf.cameras) - 1

    def camera_perspective(self, yfov: float, znear: float = 0.1, zfar: float | None = 100.0, aspect: float | None = None) -> int:
        p = g.Perspective(yfov=yfov, znear=znear, zfar=zfar, aspectRatio=aspect)
        self.gltf.cameras.append(g.Camera(type="perspective", perspective=p))
        return len(self.gltf.cameras) - 1

    def scene(self, roots: list[int]) -> None:
        self.gltf.scenes = [g.Scene(nodes=roots)]
        self.gltf.scene = 0

    def save(self, path: Path) -> Path:
        """`.glb`: the binary container; `.gltf`: JSON with the buffer as a data URI."""
        path = Path(path)
        data = bytes(self.blob)
        if path.suffix == ".glb":
            self.gltf.buffers = [g.Buffer(byteLength=len(data))]
            self.gltf.set_binary_blob(data)
            self.gltf.save_binary(str(path))
        else:
            uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
            self.gltf.buffers = [g.Buffer(byteLength=len(data), uri=uri)]
            self.gltf.save_json(str(path))
        return path


# The quad every exactness case draws: the square [-1, 1]² at z = 0 facing +z, corners in
# footprint's quad order (top-left, bottom-left, bottom-right, top-right), triangles (0,1,2),
# (0,2,3) as footprint's quad mesh splits it.
QUAD_CORNERS = np.array([[-1, 1, 0], [-1, -1, 0], [1, -1, 0], [1, 1, 0]], np.float32)
QUAD_INDICES = np.array([0, 1, 2, 0, 2, 3], np.uint32)
QUAD_NORMALS = np.array([[0, 0, 1]] * 4, np.float32)


def quad_uvs(span: tuple[float, float] = (1.0, 1.0)) -> np.ndarray:
    """UVs running (0, 0) at the top-left corner to `span` at the bottom-right."""
    s, t = span
    return np.array([[0, 0], [0, t], [s, t], [s, 0]], np.float32)


def textured_quad(
    path: Path,
    texels: np.ndarray,
    sampler: dict | None,
    span=(1.0, 1.0),
    transform: dict | None = None,
    tex_coord: int = 0,
    uv1=None,
    camera: str = "orthographic",
) -> Path:
    """The quad, unlit, with `texels` through `sampler` (None: no sampler), seen square by an
    orthographic camera (or a perspective one) at z = 4 looking down −z."""
    b = Builder()
    img = b.image(texels)
    smp = b.sampler(**sampler) if sampler is not None else None
    mat = b.material(b.texture(img, smp), tex_coord=tex_coord, transform=transform)
    mesh = b.mesh(QUAD_CORNERS, uv0=quad_uvs(span), uv1=uv1, normals=QUAD_NORMALS, indices=QUAD_INDICES, material=mat)
    cam = b.camera_orthographic(1.0, 1.0) if camera == "orthographic" else b.camera_perspective(2 * np.arctan(1 / 4), aspect=1.0)
    b.scene([b.node(mesh=mesh), b.node(camera=cam, translation=[0.0, 0.0, 4.0])])
    return b.save(path)


def material_quad(
    path: Path,
    base: np.ndarray | None,
    occlusion: np.ndarray | None = None,
    *,
    occlusion_tex_coord: int = 1,
    strength: float = 1.0,
    emissive: np.ndarray | None = None,
    emissive_factor=(0.0, 0.0, 0.0),
    double_sided: bool = True,
    facing: float = 1.0,
    mirror_x: bool = False,
    light: bool = True,
    base_factor=(0.9, 0.8, 0.7),
    metallic_roughness: np.ndarray | None = None,
    metallic: float = 0.0,
    roughness: float = 1.0,
    packed_occlusion: bool = False,
    occlusion_transform: dict | None = None,
) -> Path:
    """The quad, lit (metallic `metallic`, roughness `roughness`), with a base colour texture
    on TEXCOORD_0 (or none), a metallic-roughness map on TEXCOORD_0, an occlusion map on
    TEXCOORD_`occlusion_tex_coord` (TEXCOORD_1 runs over the quad at half the span of
    TEXCOORD_0, offset, so the two sets differ; `packed_occlusion`: the metallic-roughness
    image's red channel; `occlusion_transform`: its KHR_texture_transform), emission, every
    texture through one NEAREST/REPEAT sampler; seen
    square by an orthographic camera at z = 4
    (`facing` −1: the quad turned to show its back; `mirror_x`: its node scaled by −1 in x,
    a negative determinant), lit by a KHR_lights_punctual directional light along −z (or, with
    `light` False, by footprint's default light)."""
    b = Builder()
    smp = b.sampler(magFilter=NEAREST, minFilter=NEAREST, wrapS=REPEAT, wrapT=REPEAT)
    fields = {"doubleSided": double_sided, "emissiveFactor": [float(c) for c in emissive_factor]}
    mr = b.texture(b.image(metallic_roughness), smp) if metallic_roughness is not None else None
    if occlusion is not None or packed_occlusion:
        index = mr if packed_occlusion else b.texture(b.image(occlusion), smp)
        fields["occlusionTexture"] = g.OcclusionTextureInfo(index=index, texCoord=occlusion_tex_coord, strength=strength)
        if occlusion_transform is not None:
            b.extension("KHR_texture_transform")
            fields["occlusionTexture"].extensions = {"KHR_texture_transform": occlusion_transform}
    if emissive is not None:
        fields["emissiveTexture"] = g.TextureInfo(index=b.texture(b.image(emissive), smp))
    mat = b.material(b.texture(b.image(base), smp) if base is not None else None, unlit=False,
                     base_color=[*map(float, base_factor), 1.0], metallic=metallic, roughness=roughness, **fields)
    if mr is not None:
        b.gltf.materials[mat].pbrMetallicRoughness.metallicRoughnessTexture = g.TextureInfo(index=mr)
    mesh = b.mesh(QUAD_CORNERS, uv0=quad_uvs(), uv1=SECOND_UVS, normals=QUAD_NORMALS, indices=QUAD_INDICES, material=mat)
    node = {"mesh": mesh}
    if facing < 0:
        node["rotation"] = [0.0, 1.0, 0.0, 0.0]  # half a turn about y
    if mirror_x:
        node["scale"] = [-1.0, 1.0, 1.0]
    roots = [b.node(**node), b.node(camera=b.camera_orthographic(1.0, 1.0), translation=[0.0, 0.0, 4.0])]
    if light:
        b.extension("KHR_lights_punctual")
        b.gltf.extensions = {"KHR_lights_punctual": {"lights": [{"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 0.8}]}}
        roots.append(b.node(extensions={"KHR_lights_punctual": {"light": 0}}))
    b.scene(roots)
    return b.save(path)


# material_quad's TEXCOORD_1: the quad's corners at UVs 0.25..0.75, in the corner order of
# quad_uvs.
SECOND_UVS = np.array([[0.25, 0.25], [0.25, 0.75], [0.75, 0.75], [0.75, 0.25]], np.float32)


def grid_side(triangles: int) -> int:
    return max(1, int(np.sqrt(triangles / 2)))


def grid_triangles(triangles: int) -> int:
    """The triangles `grid_mesh` writes when asked for `triangles`."""
    return 2 * grid_side(triangles) ** 2


def grid_mesh(path: Path, triangles: int) -> Path:
    """A flat grid of about `triangles` triangles with UVs and normals, no texture: the
    import benchmark's large file."""
    n = grid_side(triangles)
    xs = np.linspace(-1, 1, n + 1, dtype=np.float32)
    gx, gy = np.meshgrid(xs, xs)
    pos = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size, np.float32)], axis=1)
    uv = np.stack([(gx.ravel() + 1) / 2, (1 - gy.ravel()) / 2], axis=1).astype(np.float32)
    nrm = np.tile(np.array([[0, 0, 1]], np.float32), (gx.size, 1))
    i = np.arange(n)
    a = (i[:, None] * (n + 1) + i[None, :]).ravel()
    quads = np.stack([a, a + n + 1, a + n + 2, a, a + n + 2, a + 1], axis=1).astype(np.uint32)
    b = Builder()
    mat = b.material(unlit=False, base_color=[0.8, 0.8, 0.8, 1.0])
    b.scene([b.node(mesh=b.mesh(pos, uv0=uv, normals=nrm, indices=quads, material=mat))])
    return b.save(path)


def checker(w: int, h: int, cell: int, a=(230, 230, 230), b=(40, 60, 120)) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    on = ((x // cell + y // cell) % 2 == 0)[..., None]
    rgb = np.where(on, np.array(a, np.uint8), np.array(b, np.uint8))
    return np.concatenate([rgb, np.full((h, w, 1), 255, np.uint8)], axis=2).astype(np.uint8)


def sampler_gallery(path: Path) -> Path:
    """Four quads in a row, one texture, four samplers: NEAREST with REPEAT, LINEAR with
    MIRRORED_REPEAT, NEAREST_MIPMAP_NEAREST with CLAMP_TO_EDGE, LINEAR_MIPMAP_LINEAR with REPEAT
    (UVs 0..2.5, so the wrap modes show); an orthographic camera."""
    b = Builder()
    img = b.image(palette_texture(8, 8, seed=21))
    samplers = [
        dict(magFilter=NEAREST, minFilter=NEAREST, wrapS=REPEAT, wrapT=REPEAT),
        dict(magFilter=LINEAR, minFilter=LINEAR, wrapS=MIRRORED_REPEAT, wrapT=MIRRORED_REPEAT),
        dict(magFilter=NEAREST, minFilter=NEAREST_MIPMAP_NEAREST, wrapS=CLAMP_TO_EDGE, wrapT=CLAMP_TO_EDGE),
        dict(magFilter=LINEAR, minFilter=LINEAR_MIPMAP_LINEAR),
    ]
    roots = []
    for k, s in enumerate(samplers):
        mat = b.material(b.texture(img, b.sampler(**s)))
        mesh = b.mesh(QUAD_CORNERS * 0.9, uv0=quad_uvs((2.5, 2.5)), normals=QUAD_NORMALS, indices=QUAD_INDICES, material=mat)
        roots.append(b.node(mesh=mesh, translation=[2.0 * k - 3.0, 0.0, 0.0]))
    roots.append(b.node(camera=b.camera_orthographic(4.0, 1.0), translation=[0.0, 0.0, 4.0]))
    b.scene(roots)
    return b.save(path)


def texture_transform_quad(path: Path) -> Path:
    """KHR_texture_transform with a texCoord override onto TEXCOORD_1, as a `.gltf` with its
    buffer in a data URI; a perspective camera with an aspect ratio."""
    b = Builder()
    img = b.image(checker(64, 64, 8))
    mat = b.material(b.texture(img, b.sampler(magFilter=LINEAR, minFilter=LINEAR_MIPMAP_LINEAR)),
                     transform={"offset": [0.25, 0.0], "rotation": 0.5, "scale": [3.0, 2.0], "texCoord": 1})
    mesh = b.mesh(QUAD_CORNERS, uv0=quad_uvs(), uv1=quad_uvs((0.5, 0.5)), normals=QUAD_NORMALS, indices=QUAD_INDICES,
                  material=mat)
    cam = b.camera_perspective(0.9, aspect=1.5)
    b.scene([b.node(mesh=mesh), b.node(camera=cam, translation=[0.0, 0.0, 3.0])])
    return b.save(path)


def lit_hierarchy(path: Path) -> Path:
    """A long textured ground (trilinear, REPEAT, minified towards the horizon) and three
    metallic-roughness boxes on a rotating parent, lit by a KHR_lights_punctual point light, seen
    by a perspective camera: the node hierarchy, the material mapping and the lights."""
    b = Builder()
    ground_mat = b.material(b.texture(b.image(checker(128, 128, 16)), b.sampler(magFilter=LINEAR, minFilter=LINEAR_MIPMAP_LINEAR)),
                            unlit=False, roughness=0.9)
    ground = b.mesh(np.array([[-4, 0, -8], [-4, 0, 2], [4, 0, 2], [4, 0, -8]], np.float32), uv0=quad_uvs((8.0, 10.0)),
                    normals=np.array([[0, 1, 0]] * 4, np.float32), indices=QUAD_INDICES, material=ground_mat)
    # A unit box, 24 vertices, its faces' normals.
    faces = [((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0)), ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
             ((-1, 0, 0), (0, 0, 1), (0, 1, 0)), ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1))]
    pos, nrm, idx = [], [], []
    for n, r, u in faces:
        n, r, u = (np.array(v, np.float32) for v in (n, r, u))
        base = len(pos)
        for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append((n + r * s + u * t) * 0.5)
            nrm.append(n)
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    roots = [b.node(mesh=ground)]
    children = []
    for k, (color, metal, rough) in enumerate([((0.8, 0.2, 0.2, 1), 0.0, 0.3), ((0.9, 0.8, 0.3, 1), 1.0, 0.4),
                                                ((0.2, 0.5, 0.9, 1), 0.0, 0.9)]):
        mat = b.material(unlit=False, base_color=list(color), metallic=metal, roughness=rough)
        mesh = b.mesh(np.array(pos, np.float32), normals=np.array(nrm, np.float32), indices=np.array(idx, np.uint32), material=mat)
        children.append(b.node(mesh=mesh, translation=[1.6 * k - 1.6, 0.0, 0.0], scale=[0.8, 0.8, 0.8]))
    # The parent turns its children 30° about y (a quaternion) and lifts them.
    half = np.radians(30) / 2
    roots.append(b.node(children=children, translation=[0.0, 0.5, -1.0], rotation=[0.0, float(np.sin(half)), 0.0, float(np.cos(half))]))
    b.gltf.extensionsUsed.append("KHR_lights_punctual")
    b.gltf.extensions = {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1.0, 0.95, 0.9], "intensity": 12.0}]}}
    roots.append(b.node(translation=[1.0, 3.0, 2.0], extensions={"KHR_lights_punctual": {"light": 0}}))
    # Looking down at the scene from above the ground: a camera node turned 20° about x.
    half = np.radians(-20) / 2
    roots.append(b.node(camera=b.camera_perspective(0.8, aspect=4 / 3), translation=[0.0, 2.2, 4.5],
                        rotation=[float(np.sin(half)), 0.0, 0.0, float(np.cos(half))]))
    b.scene(roots)
    return b.save(path)


def surface_maps(path: Path) -> Path:
    """Three lit quads under footprint's default light (no KHR_lights_punctual: the headlight and
    ambient 0.2, which the occlusion maps darken), each turned towards a perspective camera: a
    checker base colour on TEXCOORD_0 (REPEAT, twice over) with a vignette occlusion map on
    TEXCOORD_1 (once over); a dull base with an emissive stripe texture × emissiveFactor; an
    ORM image (occlusion in red, roughness in green, metalness in blue) as the
    metallic-roughness map and, packed, the occlusion map, under a base colour texture."""
    b = Builder()
    n = 32
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n
    vignette = np.clip(1.2 - 1.6 * np.hypot(x - 0.5, y - 0.5), 0.0, 1.0)
    grey = lambda v: np.dstack([*(np.round(255 * v).astype(np.uint8),) * 3, np.full((n, n), 255, np.uint8)])  # noqa: E731
    stripes = np.where(((x * 6).astype(int) % 2 == 0)[..., None], np.array([255, 230, 120, 255], np.uint8),
                       np.array([20, 10, 0, 255], np.uint8)).astype(np.uint8)
    blobs = np.clip(0.35 + 0.65 * np.abs(np.sin(3 * np.pi * x) * np.sin(3 * np.pi * y)) ** 0.5, 0.0, 1.0)
    metal = ((x * 4).astype(int) + (y * 4).astype(int)) % 2
    orm = np.dstack([np.round(255 * blobs), np.round(255 * (0.15 + 0.8 * x)), 255 * metal, np.full((n, n), 255)]).astype(np.uint8)
    smp = b.sampler(magFilter=LINEAR, minFilter=LINEAR_MIPMAP_LINEAR)
    checker_tex = b.texture(b.image(checker(64, 64, 8, a=(220, 200, 170), b=(70, 90, 140))), smp)
    materials = [
        b.material(checker_tex, unlit=False, roughness=0.6,
                   occlusionTexture=g.OcclusionTextureInfo(index=b.texture(b.image(grey(vignette)), smp), texCoord=1)),
        b.material(unlit=False, base_color=[0.25, 0.25, 0.3, 1.0], roughness=0.8, emissiveFactor=[1.0, 0.7, 0.4],
                   emissiveTexture=g.TextureInfo(index=b.texture(b.image(stripes), smp))),
    ]
    orm_tex = b.texture(b.image(orm), smp)
    mr = b.material(b.texture(b.image(palette_texture(4, 4, seed=8)), b.sampler(magFilter=NEAREST, minFilter=LINEAR_MIPMAP_LINEAR)),
                    unlit=False, base_color=[0.95, 0.85, 0.7, 1.0], metallic=1.0, roughness=1.0,
                    occlusionTexture=g.OcclusionTextureInfo(index=orm_tex, strength=0.8))
    b.gltf.materials[mr].pbrMetallicRoughness.metallicRoughnessTexture = g.TextureInfo(index=orm_tex)
    materials.append(mr)
    roots = []
    for k, mat in enumerate(materials):
        mesh = b.mesh(QUAD_CORNERS * 0.9, uv0=quad_uvs((2.0, 2.0) if k == 0 else (1.0, 1.0)), uv1=quad_uvs(), normals=QUAD_NORMALS,
                      indices=QUAD_INDICES, material=mat)
        half = np.radians(25.0 * (1 - k)) / 2  # the outer quads turned 25° towards the middle
        roots.append(b.node(mesh=mesh, translation=[2.0 * k - 2.0, 0.0, 0.0], rotation=[0.0, float(np.sin(half)), 0.0, float(np.cos(half))]))
    roots.append(b.node(camera=b.camera_perspective(0.6, aspect=2.0), translation=[0.0, 0.0, 5.5]))
    b.scene(roots)
    return b.save(path)


COMMITTED_SCENES = {"sampler_gallery.glb": sampler_gallery, "texture_transform.gltf": texture_transform_quad,
                    "lit_hierarchy.glb": lit_hierarchy, "surface_maps.glb": surface_maps}


if __name__ == "__main__":
    import sys

    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "scenes/gltf")
    folder.mkdir(parents=True, exist_ok=True)
    for name, make in COMMITTED_SCENES.items():
        print(make(folder / name), (folder / name).stat().st_size, "bytes")

"""footprint against three.js on glTF content: FLIP per file, and the study of where they differ.

Two kinds of input:

- the committed glTF scenes of ``scenes/gltf/`` (rendered by ``footprint render FILE`` and by
  the peer, :mod:`..oracles.threejs`);
- content made here with ``pygltflib`` (an independent writer), :func:`write_case`: a textured
  quad under an orthographic camera, each case also written as the footprint JSON scene that
  means the same (same texture file, sampler, quad and camera), so a case can be compared
  before and without the glTF importer, and the importer against the hand-written scene.

The cases (:data:`CASES`) are the points the two renderers should agree on (magnification,
nearest and bilinear, each wrap mode: one texel per pixel footprint, the texel the formulas
give) and the points where they may not: minification at each glTF ``minFilter`` at LOD 1, 2
and 3 exactly (so each pixel reads one texel of one mip level and the render shows the mip chain
itself) and a receding floor (anisotropic footprints, where the GPU's anisotropy and LOD choice
decide).
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from ..core import metrics
from ..core.paths import DEFAULT_BINARY, SCENES_DIR
from ..core.renderer import ServeBackend

GLTF_DIR = SCENES_DIR / "gltf"

# glTF sampler codes (the specification's WebGL enums)
NEAREST, LINEAR = 9728, 9729
NEAREST_MIPMAP_NEAREST, LINEAR_MIPMAP_NEAREST, NEAREST_MIPMAP_LINEAR, LINEAR_MIPMAP_LINEAR = 9984, 9985, 9986, 9987
REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT = 10497, 33071, 33648

MIN_FILTERS = {"nearest": NEAREST, "linear": LINEAR, "nearest_mipmap_nearest": NEAREST_MIPMAP_NEAREST,
               "linear_mipmap_nearest": LINEAR_MIPMAP_NEAREST, "nearest_mipmap_linear": NEAREST_MIPMAP_LINEAR,
               "linear_mipmap_linear": LINEAR_MIPMAP_LINEAR}
WRAPS = {REPEAT: "repeat", CLAMP_TO_EDGE: "clamp_to_edge", MIRRORED_REPEAT: "mirror_repeat"}
BACKGROUND = (0.0, 0.0, 0.0)  # footprint's default, which its glTF import keeps


@dataclass(frozen=True)
class Case:
    """A textured quad seen square-on by an orthographic camera (or, with ``floor``, a
    perspective camera looking along a floor). ``uv_span``: the UVs run over [uv0, uv0 + span]
    on both axes; the texture is ``texels``² texels and the image ``size``² pixels, so the
    magnification is size / (texels · span)."""

    name: str
    mag: int = LINEAR
    min: int = LINEAR
    wrap: int = REPEAT
    texels: int = 16
    size: int = 128
    uv0: float = 0.0
    span: float = 1.0
    floor: bool = False
    agree: bool = True  # a point where the two should agree closely (asserted per file)

    @property
    def footprint_sampler(self) -> dict:
        f = {NEAREST: "nearest", LINEAR: "linear"}
        mip = self.min >= NEAREST_MIPMAP_NEAREST
        minf = {NEAREST: "nearest", LINEAR: "linear", NEAREST_MIPMAP_NEAREST: "nearest", LINEAR_MIPMAP_NEAREST: "linear",
                NEAREST_MIPMAP_LINEAR: "nearest", LINEAR_MIPMAP_LINEAR: "linear"}[self.min]
        s = {"address_mode_u": WRAPS[self.wrap], "address_mode_v": WRAPS[self.wrap], "mag_filter": f[self.mag],
             "min_filter": minf,
             "mipmap_filter": "linear" if self.min in (NEAREST_MIPMAP_LINEAR, LINEAR_MIPMAP_LINEAR) else "nearest"}
        if not mip:
            # glTF's NEAREST/LINEAR minFilter reads level 0 only, with the min filter. Not
            # lod_max_clamp 0: Vulkan chooses between mag and min filter by the clamped LOD, so
            # a clamp at 0 makes every minified pixel magnified (the mag filter's). Clamped at
            # 0.25 the LOD stays above 0 where the footprint is minified, and the nearest mip
            # of any LOD up to 0.25 is level 0.
            s["lod_max_clamp"] = 0.25
            s["mipmap_filter"] = "nearest"
        return s


def _cases() -> list[Case]:
    out = [Case("magnify_nearest", NEAREST, NEAREST, texels=8),
           Case("magnify_linear", LINEAR, LINEAR, texels=8),
           Case("magnify_nearest_offset", NEAREST, NEAREST, texels=12, uv0=0.13, span=0.7)]
    for code, wrap in WRAPS.items():
        out.append(Case(f"wrap_{wrap}_nearest", NEAREST, NEAREST, code, texels=8, uv0=-1.0, span=3.0, size=96))
    # minified by exactly 2^lod: each pixel's footprint is one texel of level `lod`, whose centre
    # the pixel's centre meets; shifted by a quarter texel of level 0, so that nearest filtering
    # of level 0 does not land on a texel boundary (where either texel is right)
    for lod in (1, 2, 3):
        texels = 64 << lod
        for name, code in MIN_FILTERS.items():
            out.append(Case(f"minify_lod{lod}_{name}", LINEAR, code, texels=texels, size=64, uv0=0.25 / texels,
                            agree=code in (NEAREST, LINEAR)))
    for name in ("linear_mipmap_nearest", "linear_mipmap_linear"):
        out.append(Case(f"floor_{name}", LINEAR, MIN_FILTERS[name], texels=256, size=128, span=8.0, floor=True,
                        agree=False))
    return out


CASES: list[Case] = _cases()


def texture(case: Case) -> np.ndarray:
    """The case's texture: seeded random colours, one per texel (every texel differs from its
    neighbours, so the wrong texel or the wrong mip level shows), RGBA8."""
    rng = np.random.default_rng(sum(map(ord, case.name)))
    rgb = rng.integers(0, 256, size=(case.texels, case.texels, 3), dtype=np.uint8)
    return np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)])


def _geometry(case: Case):
    """Quad corners (bottom-left, bottom-right, top-right, top-left) and their UVs (v down the
    image, as glTF and footprint both have it), and the camera."""
    u0, u1 = case.uv0, case.uv0 + case.span
    uvs = [[u0, u1], [u1, u1], [u1, u0], [u0, u0]]
    if case.floor:
        corners = [[-4.0, 0.0, 4.0], [4.0, 0.0, 4.0], [4.0, 0.0, -28.0], [-4.0, 0.0, -28.0]]
        camera = {"projection": "perspective", "eye": [0.0, 1.0, 5.0], "target": [0.0, 0.0, -6.0],
                  "fov_y_deg": 60.0, "near": 0.1, "far": 100.0}
    else:
        corners = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]]
        camera = {"projection": "orthographic", "eye": [0.0, 0.0, 5.0], "target": [0.0, 0.0, 0.0],
                  "ortho_height": 2.0, "near": 1.0, "far": 10.0}
    return corners, uvs, camera


def _look_at_quaternion(eye, target) -> list[float]:
    """The rotation (x, y, z, w) that turns a glTF camera (looking down −Z, +Y up) to look from
    eye to target with world +Y up."""
    f = np.subtract(target, eye).astype(np.float64)
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.stack([r, u, -f], axis=1)  # columns: the camera's x, y, z axes in the world
    w = np.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    return [float(x), float(y), float(z), float(w)]


def write_case(case: Case, folder: Path) -> tuple[Path, Path]:
    """``<name>.glb`` (written by pygltflib: one unlit textured quad, its sampler, its camera)
    and ``<name>.json``, the footprint scene that means the same, beside ``<name>.png`` (the
    texture). Returns (glb, json)."""
    import pygltflib as g

    folder.mkdir(parents=True, exist_ok=True)
    tex = texture(case)
    png = folder / f"{case.name}.png"
    Image.fromarray(tex).save(png)
    corners, uvs, camera = _geometry(case)
    pos = np.asarray(corners, np.float32)
    uv = np.asarray(uvs, np.float32)
    idx = np.asarray([0, 1, 2, 0, 2, 3], np.uint16)
    image_bytes = png.read_bytes()
    blob = bytearray()

    def chunk(b: bytes) -> tuple[int, int]:
        while len(blob) % 4:
            blob.append(0)
        off = len(blob)
        blob.extend(b)
        return off, len(b)

    views = [chunk(pos.tobytes()), chunk(uv.tobytes()), chunk(idx.tobytes()), chunk(image_bytes)]
    eye, target = camera["eye"], camera["target"]
    if camera["projection"] == "orthographic":
        half = camera["ortho_height"] / 2
        cam = g.Camera(type="orthographic", orthographic=g.Orthographic(xmag=half, ymag=half, znear=camera["near"],
                                                                       zfar=camera["far"]))
    else:
        cam = g.Camera(type="perspective", perspective=g.Perspective(yfov=float(np.radians(camera["fov_y_deg"])),
                                                                    aspectRatio=1.0, znear=camera["near"],
                                                                    zfar=camera["far"]))
    gltf = g.GLTF2(
        asset=g.Asset(generator="pygltflib (footprint's three.js peer cases)", version="2.0"),
        extensionsUsed=["KHR_materials_unlit"],
        scene=0,
        scenes=[g.Scene(nodes=[0, 1])],
        nodes=[g.Node(mesh=0), g.Node(camera=0, translation=list(map(float, eye)),
                                      rotation=_look_at_quaternion(eye, target))],
        cameras=[cam],
        meshes=[g.Mesh(primitives=[g.Primitive(attributes=g.Attributes(POSITION=0, TEXCOORD_0=1), indices=2, material=0)])],
        materials=[g.Material(pbrMetallicRoughness=g.PbrMetallicRoughness(baseColorTexture=g.TextureInfo(index=0),
                                                                          metallicFactor=0.0),
                              extensions={"KHR_materials_unlit": {}}, doubleSided=True)],
        textures=[g.Texture(sampler=0, source=0)],
        samplers=[g.Sampler(magFilter=case.mag, minFilter=case.min, wrapS=case.wrap, wrapT=case.wrap)],
        images=[g.Image(mimeType="image/png", bufferView=3)],
        accessors=[g.Accessor(bufferView=0, componentType=g.FLOAT, count=4, type=g.VEC3,
                              min=pos.min(0).tolist(), max=pos.max(0).tolist()),
                   g.Accessor(bufferView=1, componentType=g.FLOAT, count=4, type=g.VEC2),
                   g.Accessor(bufferView=2, componentType=g.UNSIGNED_SHORT, count=6, type=g.SCALAR)],
        bufferViews=[g.BufferView(buffer=0, byteOffset=o, byteLength=n) for o, n in views],
        buffers=[g.Buffer(byteLength=len(blob))],
    )
    gltf.set_binary_blob(bytes(blob))
    glb = folder / f"{case.name}.glb"
    gltf.save_binary(str(glb))
    scene = {
        "output": {"width": case.size, "height": case.size, "background": [*BACKGROUND, 1.0]},
        "camera": camera,
        "textures": {"t": {"file": png.name}},
        "samplers": {"s": case.footprint_sampler},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "t", "sampler": "s"}}},
        "objects": [{"mesh": {"quad": {"corners": corners, "uvs": uvs}}, "material": "m"}],
    }
    js = folder / f"{case.name}.json"
    js.write_text(json.dumps(scene, indent=1), encoding="utf-8")
    return glb, js


# --------------------------------------------------------------------------- footprint's side


def footprint_render(path: Path, *, renderer=None, binary: Path | None = None,
                     size: tuple[int, int] | None = None, service: ServeBackend | None = None) -> np.ndarray:
    """footprint's render of a scene (JSON, through ``renderer``) or a glTF file (``footprint
    render FILE -o OUT.png [--width W --height H]``, or the same request to ``service``, one
    ``footprint serve`` process for many files; without a size, footprint's: 256 high, the
    width following the camera's aspect): H×W×4 uint8 sRGB."""
    path = Path(path)
    if path.suffix == ".json":
        return np.asarray(renderer.render(path).srgb)
    with tempfile.TemporaryDirectory(prefix="footprint-gltf-") as tmp:
        out = Path(tmp) / "out.png"
        if service is not None:
            answer = service.request({"scene": str(path), "output": str(out),
                                      **({"width": size[0], "height": size[1]} if size else {})})
            if not answer.get("ok"):
                raise RuntimeError(f"footprint serve {path} failed: {answer.get('message')}")
        else:
            wh = ["--width", str(size[0]), "--height", str(size[1])] if size else []
            cp = subprocess.run([str(binary or DEFAULT_BINARY), "render", str(path), "-o", str(out), *wh],
                                capture_output=True, text=True)
            if cp.returncode != 0:
                raise RuntimeError(f"footprint render {path} failed ({cp.returncode}): {cp.stderr.strip()}")
        with Image.open(out) as im:
            return np.asarray(im.convert("RGBA"))


# --------------------------------------------------------------------------- comparison


@dataclass
class Comparison:
    name: str
    footprint: np.ndarray
    threejs: np.ndarray
    flip_map: np.ndarray = field(repr=False)
    mean_flip: float
    max_abs: int  # the largest difference of one channel, in 8-bit steps
    share_differing: float  # the share of pixels with any channel differing

    def row(self) -> dict:
        return {"file": self.name, "mean_flip": self.mean_flip, "max_abs_8bit": self.max_abs,
                "share_pixels_differing": self.share_differing}


def compare(name: str, ours: np.ndarray, theirs: np.ndarray) -> Comparison:
    """FLIP (footprint's render as the reference), the largest channel difference and the share
    of pixels that differ at all."""
    if np.array_equal(ours[..., :3], theirs[..., :3]):  # FLIP of identical images is 0: skip its cost
        fmap, mean = np.zeros(ours.shape[:2], np.float32), 0.0
    else:
        fmap, mean = metrics.flip(ours, theirs)
    d = np.abs(ours[..., :3].astype(np.int16) - theirs[..., :3].astype(np.int16))
    return Comparison(name, ours, theirs, fmap, float(mean), int(d.max()), float(np.mean(d.max(axis=-1) > 0)))


def _box(a: np.ndarray) -> np.ndarray:
    return 0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2])


MIP_MODELS = ("linear box from level 0", "linear box from the 8-bit level above", "sRGB-value box")


def mip_models(case: Case) -> dict[str, np.ndarray]:
    """Level ``lod`` of the case's texture made three ways, as 8-bit sRGB: a box filter in linear
    light from level 0 in float (footprint's chain: every level from exact sums), the same box
    from the 8-bit sRGB level above, level by level (a chain made by generating each level from
    the stored previous one), and a box over the sRGB-encoded values (a chain that ignores the
    sRGB transfer)."""
    lod = case_lod(case)
    tex = texture(case)[..., :3]
    lin = metrics.srgb8_to_linear(tex)
    chained = tex
    enc = tex.astype(np.float64) / 255.0
    for _ in range(lod):
        lin = _box(lin)
        chained = metrics.linear_to_srgb8(_box(metrics.srgb8_to_linear(chained)))
        enc = _box(enc)
    return dict(zip(MIP_MODELS, (metrics.linear_to_srgb8(lin), chained, np.floor(enc * 255 + 0.5).astype(np.uint8))))


def case_lod(case: Case) -> int:
    """The mip level a ``minify_lod<N>_*`` case reads (N)."""
    return int(case.name.split("_")[1][3:])


def mip_match(img: np.ndarray, case: Case) -> dict[str, float]:
    """For a ``minify_lod*_nearest_mipmap_nearest`` render, where each pixel is one texel of level
    ``lod``: the mean absolute difference (8-bit steps) from each model of :func:`mip_models`."""
    got = img[..., :3].astype(np.float64)
    return {k: float(np.mean(np.abs(got - m.astype(np.float64)))) for k, m in mip_models(case).items()}


# --------------------------------------------------------------------------- agreement, measured

MARGIN = 1.5
"""The agreement thresholds are the measured value × MARGIN (FLIP) and the measured largest
channel difference (8-bit steps, no margin: it is a count of rounding steps)."""


def _measured() -> dict[str, tuple[float, int]]:
    """(mean FLIP, largest channel difference) of footprint against three.js 0.187 on SwiftShader,
    per case, measured here (Debian bookworm, lavapipe 22.3.6, Chromium 156; regenerate with
    ``python -m py_harness chart gltf-peer``): nearest filtering of level 0 is exact at every
    magnification and wrap mode; bilinear differs by one rounding step in a quarter of the
    pixels (the two GPUs' bilinear weights are 8-bit fixed point in SwiftShader); mip levels
    beyond 1 differ by three.js's chain (see :func:`mip_models`); on the floor the two GPUs'
    LOD approximations pick neighbouring levels at some pixels."""
    m: dict[str, tuple[float, int]] = {}
    for c in CASES:
        if c.mag == NEAREST and c.min == NEAREST or c.name.startswith("minify") and c.min == NEAREST:
            m[c.name] = (0.0, 0)
    m["magnify_linear"] = (0.01046, 1)
    for lod, flips in ((1, (0.00730, 0.00008, 0.00744, 0.00004, 0.00741)),
                       (2, (0.00713, 0.00788, 0.00948, 0.00802, 0.00983)),
                       (3, (0.00733, 0.00837, 0.00921, 0.00801, 0.00917))):
        names = ("linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear",
                 "linear_mipmap_linear")
        for name, f in zip(names, flips):
            m[f"minify_lod{lod}_{name}"] = (f, 1 if lod == 1 or name.startswith("nearest") or name == "linear" else 2)
    m["floor_linear_mipmap_nearest"] = (0.00665, 24)
    m["floor_linear_mipmap_linear"] = (0.00593, 3)
    # the committed scenes, as footprint imports them: the two unlit ones differ by filtering's
    # rounding; the lit one by the light models (three.js's physically based metallic-roughness
    # against footprint's mapping of it), the geometry and camera being the same
    m["sampler_gallery.glb"] = (0.00436, 3)
    m["texture_transform.gltf"] = (0.00249, 6)
    m["lit_hierarchy.glb"] = (0.38318, 187)
    # lit by the default light, so by three.js's AmbientLight 0.2 and DirectionalLight 1: its
    # Lambert term is albedo/π where footprint's Phong diffuse is the albedo (three.js is
    # darker), and its metals reflect no environment either; occlusion (on TEXCOORD_1, and
    # packed in the metallic-roughness image) and emission are drawn by both
    m["surface_maps.glb"] = (0.33990, 235)
    return m


MEASURED = _measured()


def threshold(name: str) -> tuple[float, int]:
    """(largest mean FLIP, largest channel difference) a case may show."""
    f, d = MEASURED[name]
    return f * MARGIN, d


# --------------------------------------------------------------------------- the run


@dataclass
class Row:
    file: str
    kind: str  # "case" (made here, footprint's side its JSON twin) or "scene" (scenes/gltf/, imported)
    agree: bool
    mean_flip: float
    max_abs_8bit: int
    share_pixels_differing: float
    flip_limit: float | None
    max_abs_limit: int | None
    images: tuple[Path, Path, Path]  # footprint, three.js, the FLIP map (magma)
    # a case's .glb through footprint's glTF import: its largest difference from the JSON twin's
    # render and the share of pixels that differ, and its own FLIP and largest difference
    # against three.js
    import_vs_twin_max_abs: int | None = None
    import_vs_twin_share: float | None = None
    import_flip: float | None = None
    import_max_abs_8bit: int | None = None

    @property
    def within(self) -> bool | None:
        if self.flip_limit is None:
            return None
        return self.mean_flip <= self.flip_limit and self.max_abs_8bit <= self.max_abs_limit


def scene_files() -> list[Path]:
    """The committed glTF scenes (``scenes/gltf/*.glb``, ``*.gltf``)."""
    return sorted(p for p in GLTF_DIR.glob("*") if p.suffix in (".glb", ".gltf")) if GLTF_DIR.is_dir() else []


def run(out: Path, peer, renderer, *, binary: Path | None = None, cases: list[Case] | None = None,
        images: bool = True, imports: set[str] | None = None) -> tuple[list[Row], list[dict]]:
    """Every case (and every committed glTF scene, at footprint's size) rendered by footprint and by
    ``peer`` (a :class:`~..oracles.threejs.ThreeJS`), compared; with ``images`` their images
    and FLIP maps under ``out`` (the tests go without: the coloured map is a second FLIP). Each
    case's .glb is also rendered through footprint's glTF import (``binary``), or only the cases
    named in ``imports`` (one ``footprint render`` process each).
    Returns the rows and the mip-chain study (one dict per ``minify_lod*_*_mipmap_nearest``
    case: each renderer's distance from each model of :func:`mip_models`)."""
    out.mkdir(parents=True, exist_ok=True)
    rows, study = [], []

    def record(name: str, kind: str, agree: bool, ours: np.ndarray, theirs: np.ndarray, limits) -> Comparison:
        c = compare(name, ours, theirs)
        paths = (out / f"{name}.footprint.png", out / f"{name}.threejs.png", out / f"{name}.flip.png")
        if images:
            Image.fromarray(ours[..., :3]).save(paths[0])
            Image.fromarray(theirs[..., :3]).save(paths[1])
            Image.fromarray(metrics.flip_magma(ours, theirs)).save(paths[2])
        rows.append(Row(name, kind, agree, c.mean_flip, c.max_abs, c.share_differing,
                        limits[0] if limits else None, limits[1] if limits else None, paths))
        return c

    cases = CASES if cases is None else cases
    written = {case.name: write_case(case, out / "cases") for case in cases}
    # The glTF files go through one `footprint serve` process (one device for all), which renders
    # them beside the browser's renders and the comparisons.
    service = ServeBackend(Path(binary or DEFAULT_BINARY))
    try:
        with ThreadPoolExecutor(max_workers=1) as pool:
            imported_of = {case.name: pool.submit(footprint_render, written[case.name][0], size=(case.size, case.size), service=service)
                           for case in cases if imports is None or case.name in imports}
            scenes = {path: pool.submit(footprint_render, path, service=service) for path in scene_files()}
            for case in cases:
                glb, js = written[case.name]
                ours = footprint_render(js, renderer=renderer)
                theirs = peer.render(glb, case.size, case.size, BACKGROUND)
                record(case.name, "case", case.agree, ours, theirs, threshold(case.name) if case.name in MEASURED else None)
                if case.name in imported_of:
                    imported = imported_of[case.name].result()
                    row = rows[-1]
                    twin = compare(case.name, ours, imported)
                    row.import_vs_twin_max_abs, row.import_vs_twin_share = twin.max_abs, twin.share_differing
                    if twin.max_abs:
                        vs_three = compare(case.name, imported, theirs)
                        row.import_flip, row.import_max_abs_8bit = vs_three.mean_flip, vs_three.max_abs
                    else:
                        row.import_flip, row.import_max_abs_8bit = row.mean_flip, row.max_abs_8bit
                if case.name.startswith("minify") and case.min == NEAREST_MIPMAP_NEAREST:
                    study.append({"lod": case_lod(case), "file": case.name,
                                  **{f"footprint: {k}": v for k, v in mip_match(ours, case).items()},
                                  **{f"three.js: {k}": v for k, v in mip_match(theirs, case).items()}})
            for path, rendered in scenes.items():
                # footprint's size (the camera's aspect sets the width) and background (its default, black)
                ours = rendered.result()
                theirs = peer.render(path, ours.shape[1], ours.shape[0], (0.0, 0.0, 0.0))
                record(path.name, "scene", False, ours, theirs, threshold(path.name) if path.name in MEASURED else None)
    finally:
        service.close()
    table = [{k: (str(v) if isinstance(v, Path) else v) for k, v in r.__dict__.items() if k != "images"} | {"within": r.within}
             for r in rows]
    (out / "threejs_peer.json").write_text(json.dumps({"peer": peer.info, "rows": table, "mip_chain": study}, indent=1))
    return rows, study

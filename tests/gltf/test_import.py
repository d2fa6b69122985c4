"""glTF 2.0 import: files written by pygltflib (never by footprint) render as the glTF
specification says. With nearest filtering and an orthographic camera every pixel shows the
texel that the specification's formulas give (a NumPy model of wrapS/wrapT, KHR_texture_transform
and the UV sets); an imported scene renders the same bytes as the scene written by hand."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from py_harness.core import gltf_files as G

SIZE = 64


def render(binary, scene, out, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), "render", str(scene), "-o", str(out), *extra], capture_output=True, text=True, timeout=120)


def render_image(binary, scene, tmp_path, name="out.png", *extra) -> np.ndarray:
    out = tmp_path / name
    r = render(binary, scene, out, "--width", str(SIZE), "--height", str(SIZE), *extra)
    assert r.returncode == 0, r.stderr
    return np.asarray(Image.open(out).convert("RGBA"))


# --- the specification's formulas, in NumPy ----------------------------------------------

def wrap(coord: np.ndarray, n: int, mode: int) -> np.ndarray:
    """Texel index along one axis for nearest filtering: floor(coord · n) wrapped (glTF §3.8.4.2
    names OpenGL's wrap modes)."""
    i = np.floor(coord * n).astype(np.int64)
    if mode == G.REPEAT:
        return np.mod(i, n)
    if mode == G.CLAMP_TO_EDGE:
        return np.clip(i, 0, n - 1)
    period = np.mod(i, 2 * n)  # MIRRORED_REPEAT
    return np.where(period < n, period, 2 * n - 1 - period)


def texture_transform(uv: np.ndarray, t: dict | None) -> np.ndarray:
    """KHR_texture_transform: uv' = T · R · S · uv, R = [[cos, sin], [−sin, cos]] (as the
    Khronos sample viewer and three.js apply the ratified extension)."""
    if t is None:
        return uv
    sx, sy = t.get("scale", [1.0, 1.0])
    r = t.get("rotation", 0.0)
    ox, oy = t.get("offset", [0.0, 0.0])
    u, v = uv[..., 0] * sx, uv[..., 1] * sy
    c, s = math.cos(r), math.sin(r)
    return np.stack([c * u + s * v + ox, -s * u + c * v + oy], axis=-1)


def pixel_uvs(corner_uvs: np.ndarray) -> np.ndarray:
    """The UV at each pixel centre of the quad filling the orthographic view: bilinear in the
    corners (top-left, bottom-left, bottom-right, top-right); the quad's UVs are affine in x, y."""
    c = (np.arange(SIZE) + 0.5) / SIZE
    fx, fy = np.meshgrid(c, c)  # fx right, fy down
    tl, bl, br, tr = (corner_uvs[k].astype(np.float64) for k in range(4))
    top = tl + (tr - tl) * fx[..., None]
    bottom = bl + (br - bl) * fx[..., None]
    return top + (bottom - top) * fy[..., None]


def expected_texels(texels, uvs, wrap_s, wrap_t):
    h, w = texels.shape[:2]
    i = wrap(uvs[..., 0], w, wrap_s)
    j = wrap(uvs[..., 1], h, wrap_t)
    # Pixels whose coordinate lies within 1e-3 texel of a texel edge may go either way in
    # float arithmetic; every other pixel must read exactly the model's texel.
    near_edge = (np.abs(uvs[..., 0] * w - np.round(uvs[..., 0] * w)) < 1e-3) | (
        np.abs(uvs[..., 1] * h - np.round(uvs[..., 1] * h)) < 1e-3)
    return texels[j, i], ~near_edge


EXACT_CASES = {
    "repeat": dict(sampler=dict(wrapS=G.REPEAT, wrapT=G.REPEAT), span=(2.5, 1.75)),
    "default_wrap_is_repeat": dict(sampler=dict(), span=(2.5, 1.75)),
    "mirrored_repeat": dict(sampler=dict(wrapS=G.MIRRORED_REPEAT, wrapT=G.MIRRORED_REPEAT), span=(2.5, 3.25)),
    "clamp_to_edge": dict(sampler=dict(wrapS=G.CLAMP_TO_EDGE, wrapT=G.CLAMP_TO_EDGE), span=(1.6, 1.3)),
    "mixed_wrap": dict(sampler=dict(wrapS=G.CLAMP_TO_EDGE, wrapT=G.MIRRORED_REPEAT), span=(1.4, 2.6)),
    "transform": dict(sampler=dict(), span=(1.0, 1.0),
                      transform={"offset": [0.13, -0.21], "rotation": 0.4, "scale": [1.7, 0.8]}),
    "transform_rotation_only": dict(sampler=dict(wrapS=G.CLAMP_TO_EDGE), span=(1.0, 1.0), transform={"rotation": 1.1}),
    "second_uv_set": dict(sampler=dict(), span=(1.0, 1.0), tex_coord=1),
    "transform_texcoord_override": dict(sampler=dict(), span=(1.0, 1.0),
                                        transform={"offset": [0.3, 0.1], "scale": [1.2, 1.2], "texCoord": 1}),
}


@pytest.mark.parametrize("case", EXACT_CASES)
def test_nearest_orthographic_pixels_read_the_specifications_texel(case, renderer, tmp_path):
    c = EXACT_CASES[case]
    texels = G.palette_texture(8, 4)
    sampler = {"magFilter": G.NEAREST, "minFilter": G.NEAREST, **c["sampler"]}
    uv0 = G.quad_uvs(c["span"])
    # A second UV set unlike the first, turned and sheared (affine, so that the model's
    # bilinear interpolation is the two triangles' linear one).
    uv1 = np.array([[0.9, 0.1], [0.1, 0.3], [0.7, 1.1], [1.5, 0.9]], np.float32)
    tex_coord = c.get("tex_coord", 0)
    path = G.textured_quad(tmp_path / "q.glb", texels, sampler, span=c["span"], transform=c.get("transform"),
                           tex_coord=tex_coord, uv1=uv1)
    got = render_image(renderer.binary, path, tmp_path)
    t = c.get("transform")
    uv_set = (t or {}).get("texCoord", tex_coord)
    uvs = texture_transform(pixel_uvs(uv1 if uv_set == 1 else uv0), t)
    want, decided = expected_texels(texels, uvs, sampler.get("wrapS", G.REPEAT), sampler.get("wrapT", G.REPEAT))
    assert decided.mean() > 0.9
    wrong = np.any(got != want, axis=-1) & decided
    assert not wrong.any(), f"{wrong.sum()} pixels read another texel than glTF's formulas give"


def test_texture_transform_rotation_direction_is_the_specifications(renderer, tmp_path):
    """The model above with the rotation's sign flipped disagrees with the render: the test
    tells the two directions apart."""
    texels = G.palette_texture(8, 4)
    t = {"rotation": 0.4}
    path = G.textured_quad(tmp_path / "q.glb", texels, {"magFilter": G.NEAREST, "minFilter": G.NEAREST}, transform=t)
    got = render_image(renderer.binary, path, tmp_path)
    flipped, decided = expected_texels(texels, texture_transform(pixel_uvs(G.quad_uvs()), {"rotation": -0.4}), G.REPEAT, G.REPEAT)
    assert (np.any(got != flipped, axis=-1) & decided).mean() > 0.3


def write_png(path, texels):
    Image.fromarray(texels, "RGBA").save(path)
    return path


def hand_written_quad(tmp_path, png, sampler: dict, camera: dict, transform: dict | None = None) -> dict:
    """The textured quad as a footprint scene, written by hand."""
    obj = {"mesh": {"quad": {"corners": G.QUAD_CORNERS.tolist(), "uvs": G.quad_uvs().tolist()}}, "material": "m"}
    if transform:
        obj["transform"] = transform
    return {
        "output": {"width": SIZE, "height": SIZE},
        "camera": camera,
        "textures": {"t": {"file": str(png), "srgb": True}},
        "samplers": {"s": sampler},
        "materials": {"m": {"shading": "unlit", "base_color_texture": {"texture": "t", "sampler": "s"}}},
        "ambient_light": [0.2, 0.2, 0.2],
        "lights": [{"type": "directional", "direction": [0.0, 0.0, -1.0]}],
        "objects": [obj],
    }


ORTHO = {"projection": "orthographic", "eye": [0.0, 0.0, 4.0], "target": [0.0, 0.0, 3.0], "ortho_height": 2.0,
         "near": 0.1, "far": 100.0}

# glTF's minFilter (with magFilter LINEAR) and footprint's sampler it is.
MIN_FILTERS = {
    # Level 0 only, the level of detail still above 0 (a clamp of 0 would make WebGPU call
    # every sample magnified and use magFilter).
    G.NEAREST: {"min_filter": "nearest", "lod_max_clamp": 0.25},
    G.LINEAR: {"min_filter": "linear", "lod_max_clamp": 0.25},
    G.NEAREST_MIPMAP_NEAREST: {"min_filter": "nearest", "mipmap_filter": "nearest"},
    G.LINEAR_MIPMAP_NEAREST: {"min_filter": "linear", "mipmap_filter": "nearest"},
    G.NEAREST_MIPMAP_LINEAR: {"min_filter": "nearest", "mipmap_filter": "linear"},
    G.LINEAR_MIPMAP_LINEAR: {"min_filter": "linear", "mipmap_filter": "linear"},
}


def minified_texels() -> np.ndarray:
    """64×48 opaque noise: neighbouring texels and mip levels all differ."""
    rgb = np.random.default_rng(3).integers(0, 256, size=(48, 64, 3), dtype=np.uint8)
    return np.concatenate([rgb, np.full((48, 64, 1), 255, np.uint8)], axis=2)


def test_the_six_min_filters_render_six_images(renderer, tmp_path):
    """At this level of detail no two of the mappings coincide, so a filter mapped to another's
    sampler changes the bytes the test above compares."""
    images = set()
    for f in MIN_FILTERS:
        glb = G.textured_quad(tmp_path / f"{f}.glb", minified_texels(), {"magFilter": G.LINEAR, "minFilter": f,
                                                                         "wrapS": G.CLAMP_TO_EDGE, "wrapT": G.CLAMP_TO_EDGE})
        out = tmp_path / f"{f}.png"
        assert render(renderer.binary, glb, out, "--width", "24", "--height", "24").returncode == 0
        images.add(out.read_bytes())
    assert len(images) == len(MIN_FILTERS)


@pytest.mark.parametrize("min_filter", MIN_FILTERS)
def test_min_filters_carry_the_mip_filter_and_match_the_hand_written_scene(min_filter, renderer, tmp_path):
    """64×48 texels minified into 24 pixels a side (level of detail 1.4, between two levels):
    each glTF minFilter renders the bytes of the footprint sampler it stands for."""
    texels = minified_texels()
    png = write_png(tmp_path / "t.png", texels)
    glb = G.textured_quad(tmp_path / "q.glb", texels, {"magFilter": G.LINEAR, "minFilter": min_filter,
                                                       "wrapS": G.CLAMP_TO_EDGE, "wrapT": G.CLAMP_TO_EDGE})
    sampler = {"mag_filter": "linear", "address_mode_u": "clamp_to_edge", "address_mode_v": "clamp_to_edge",
               **MIN_FILTERS[min_filter]}
    scene = tmp_path / "hand.json"
    scene.write_text(json.dumps(hand_written_quad(tmp_path, png, sampler, ORTHO) | {"output": {"width": 24, "height": 24}}))
    a = tmp_path / "a.png"
    b = tmp_path / "b.png"
    assert render(renderer.binary, glb, a, "--width", "24", "--height", "24").returncode == 0
    r = render(renderer.binary, scene, b)
    assert r.returncode == 0, r.stderr
    assert a.read_bytes() == b.read_bytes()


def test_no_sampler_is_linear_mipmapped_repeat(renderer, tmp_path):
    """A texture without a sampler renders as glTF's defaults (REPEAT, and the LINEAR /
    LINEAR_MIPMAP_LINEAR filters footprint chooses where the file gives none), written out."""
    texels = G.palette_texture(8, 8, seed=5)
    none = G.textured_quad(tmp_path / "none.glb", texels, None, span=(2.5, 2.5))
    explicit = G.textured_quad(tmp_path / "explicit.glb", texels, {"magFilter": G.LINEAR, "minFilter": G.LINEAR_MIPMAP_LINEAR,
                                                                    "wrapS": G.REPEAT, "wrapT": G.REPEAT}, span=(2.5, 2.5))
    clamped = G.textured_quad(tmp_path / "clamped.glb", texels, {"magFilter": G.LINEAR, "minFilter": G.LINEAR_MIPMAP_LINEAR,
                                                                  "wrapS": G.CLAMP_TO_EDGE, "wrapT": G.CLAMP_TO_EDGE}, span=(2.5, 2.5))
    a, b, c = (render_image(renderer.binary, p, tmp_path, p.stem + ".png") for p in (none, explicit, clamped))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_imported_quad_is_byte_identical_to_the_hand_written_scene(renderer, tmp_path):
    """Orthographic camera, a node hierarchy (a translated, scaled parent; a child given as a
    matrix turning a quarter about z): the same bytes as the footprint scene that says it by hand."""
    texels = G.palette_texture(8, 8, seed=9)
    png = write_png(tmp_path / "t.png", texels)
    b = G.Builder()
    smp = b.sampler(magFilter=G.NEAREST, minFilter=G.NEAREST, wrapS=G.CLAMP_TO_EDGE, wrapT=G.CLAMP_TO_EDGE)
    mat = b.material(b.texture(b.image(texels), smp))
    mesh = b.mesh(G.QUAD_CORNERS, uv0=G.quad_uvs(), normals=G.QUAD_NORMALS, indices=G.QUAD_INDICES, material=mat)
    # Column-major (glTF): x → y, y → −x.
    child = b.node(mesh=mesh, matrix=[0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])
    parent = b.node(children=[child], translation=[0.25, -0.125, 0.0], scale=[0.5, 0.75, 1.0])
    cam = b.camera_orthographic(1.0, 1.0)
    b.scene([parent, b.node(camera=cam, translation=[0.0, 0.0, 4.0])])
    glb = b.save(tmp_path / "h.glb")
    rows = [[0.0, -0.5, 0.0, 0.25], [0.75, 0.0, 0.0, -0.125], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    sampler = {"address_mode_u": "clamp_to_edge", "address_mode_v": "clamp_to_edge", "lod_max_clamp": 0.25}
    hand = hand_written_quad(tmp_path, png, sampler, ORTHO, transform={"matrix": rows})
    scene = tmp_path / "hand.json"
    scene.write_text(json.dumps(hand))
    a, h = tmp_path / "a.png", tmp_path / "h.png"
    assert render(renderer.binary, glb, a, "--width", str(SIZE), "--height", str(SIZE)).returncode == 0
    r = render(renderer.binary, scene, h)
    assert r.returncode == 0, r.stderr
    assert a.read_bytes() == h.read_bytes()
    assert len(np.unique(np.asarray(Image.open(a)).reshape(-1, 4), axis=0)) > 10


def test_perspective_camera_is_the_hand_written_one(renderer, tmp_path):
    """yfov (radians) and znear/zfar as footprint's perspective camera; aspectRatio sets the
    output's width from its height."""
    texels = G.palette_texture(8, 8, seed=11)
    png = write_png(tmp_path / "t.png", texels)
    glb = G.textured_quad(tmp_path / "p.glb", texels, {"magFilter": G.NEAREST, "minFilter": G.NEAREST}, camera="perspective")
    yfov = np.float32(2 * np.arctan(1 / 4))
    fov_deg = float(yfov * (np.float32(180.0) / np.float32(np.pi)))
    camera = {"eye": [0.0, 0.0, 4.0], "target": [0.0, 0.0, 3.0], "fov_y_deg": fov_deg, "near": 0.1, "far": 100.0}
    sampler = {"address_mode_u": "repeat", "address_mode_v": "repeat", "lod_max_clamp": 0.25}
    scene = tmp_path / "hand.json"
    scene.write_text(json.dumps(hand_written_quad(tmp_path, png, sampler, camera)))
    a, h = tmp_path / "a.png", tmp_path / "h.png"
    assert render(renderer.binary, glb, a, "--width", str(SIZE), "--height", str(SIZE)).returncode == 0
    assert render(renderer.binary, scene, h).returncode == 0
    assert a.read_bytes() == h.read_bytes()


def test_a_scene_places_a_gltf_file_and_overrides_its_sampler(renderer, tmp_path):
    """`imports`: the file's quad in a footprint scene, moved by the import's transform, its
    samplers' method replaced (the reference method differs from the hardware filter's bytes)."""
    texels = G.palette_texture(8, 8, seed=13)
    G.textured_quad(tmp_path / "q.glb", texels, {"magFilter": G.LINEAR, "minFilter": G.LINEAR_MIPMAP_LINEAR}, span=(4, 4))
    base = {"output": {"width": 32, "height": 32},
            "camera": {"eye": [0.0, -1.0, 3.0], "target": [0.0, 0.0, 0.0]},
            "imports": [{"file": "q.glb", "transform": {"translation": [0.0, 0.0, -0.5]}}]}
    plain = tmp_path / "plain.json"
    plain.write_text(json.dumps(base))
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps(base | {"imports": [base["imports"][0] | {"method": "reference"}]}))
    outs = []
    for scene in (plain, ref):
        out = tmp_path / (scene.stem + ".png")
        r = render(renderer.binary, scene, out)
        assert r.returncode == 0, r.stderr
        outs.append(np.asarray(Image.open(out)))
    assert outs[0].std() > 10
    assert not np.array_equal(outs[0], outs[1])


def test_unsupported_extension_used_is_listed_in_the_stats(renderer, tmp_path):
    b = G.Builder()
    b.extension("KHR_materials_clearcoat")
    mat = b.material(unlit=False)
    b.scene([b.node(mesh=b.mesh(G.QUAD_CORNERS, normals=G.QUAD_NORMALS, indices=G.QUAD_INDICES, material=mat))])
    glb = b.save(tmp_path / "x.glb")
    stats = tmp_path / "s.json"
    r = render(renderer.binary, glb, tmp_path / "x.png", "--stats", str(stats))
    assert r.returncode == 0, r.stderr
    ignored = json.loads(stats.read_text())["gltf_ignored"]
    assert any("KHR_materials_clearcoat" in line for line in ignored)


def test_gltf_with_data_uri_buffer_and_glb_render_alike(renderer, tmp_path):
    texels = G.palette_texture(8, 8, seed=17)
    s = {"magFilter": G.NEAREST, "minFilter": G.NEAREST}
    a = render_image(renderer.binary, G.textured_quad(tmp_path / "q.glb", texels, s), tmp_path, "a.png")
    b = render_image(renderer.binary, G.textured_quad(tmp_path / "q.gltf", texels, s), tmp_path, "b.png")
    assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ["sampler_gallery.glb", "texture_transform.gltf", "lit_hierarchy.glb"])
def test_committed_scenes_render_whole(name, renderer, tmp_path):
    """scenes/gltf/ (written by `python -m py_harness.core.gltf_files scenes/gltf`): small, and
    every feature they have is drawn (nothing in the stats' ignored list)."""
    path = Path(__file__).resolve().parents[2] / "scenes" / "gltf" / name
    assert path.stat().st_size < 200_000
    stats = tmp_path / "s.json"
    r = render(renderer.binary, path, tmp_path / "out.png", "--stats", str(stats))
    assert r.returncode == 0, r.stderr
    assert "gltf_ignored" not in json.loads(stats.read_text())
    assert np.asarray(Image.open(tmp_path / "out.png")).std() > 10


def test_info_lists_the_extensions_and_serve_takes_a_gltf_file(renderer, tmp_path):
    info = json.loads(subprocess.run([str(renderer.binary), "info", "--json"], capture_output=True, text=True,
                                     check=True).stdout)
    assert info["gltf_extensions"] == ["KHR_lights_punctual", "KHR_materials_unlit", "KHR_texture_transform"]
    glb = G.textured_quad(tmp_path / "q.glb", G.palette_texture(4, 4), None)
    out = tmp_path / "served.png"
    request = json.dumps({"id": 1, "scene": str(glb), "output": str(out)})
    r = subprocess.run([str(renderer.binary), "serve"], input=request + "\n", capture_output=True, text=True, timeout=120)
    answer = json.loads(r.stdout.strip().splitlines()[-1])
    assert answer["ok"], answer
    direct = tmp_path / "direct.png"
    assert render(renderer.binary, glb, direct).returncode == 0
    assert out.read_bytes() == direct.read_bytes()


def test_the_memory_budget_counts_imported_meshes_and_their_second_uv_set(renderer, tmp_path):
    """The GPU memory estimate grows by each imported mesh's bytes (44-byte vertices, 4-byte
    indices, as the built-in meshes count) and by a second UV set's 12 bytes a vertex (an
    occlusion map on TEXCOORD_1 against the same map on TEXCOORD_0)."""
    def estimate(path) -> int:
        stats = tmp_path / f"{path.stem}.json"
        r = render(renderer.binary, path, tmp_path / f"{path.stem}.png", "--width", "8", "--height", "8", "--stats", str(stats))
        assert r.returncode == 0, r.stderr
        return json.loads(stats.read_text())["budget"]["estimated_gpu_bytes"]

    small, large = (G.grid_mesh(tmp_path / f"grid{n}.glb", n) for n in (200, 800))
    n_small, n_large = G.grid_side(200), G.grid_side(800)
    vertices, indices = (n_large + 1) ** 2 - (n_small + 1) ** 2, 6 * (n_large**2 - n_small**2)
    assert estimate(large) - estimate(small) == vertices * 44 + indices * 4
    occlusion = G.palette_texture(2, 2)
    on_set_1 = G.material_quad(tmp_path / "ao1.glb", G.palette_texture(4, 4), occlusion, occlusion_tex_coord=1)
    on_set_0 = G.material_quad(tmp_path / "ao0.glb", G.palette_texture(4, 4), occlusion, occlusion_tex_coord=0)
    assert estimate(on_set_1) - estimate(on_set_0) == 4 * 12

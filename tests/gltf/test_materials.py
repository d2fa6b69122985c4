"""glTF materials beyond the base colour, drawn in footprint's light model (docs/gltf.md,
"Metallic-roughness, occlusion, emission and sides"): the metallic-roughness map moves the
Phong colours and exponent per texel, the occlusion map (on UV set 1 where its texCoord says
so, with its strength; or packed into the metallic-roughness image's red channel) scales the
ambient term, the emission is added, a single-sided material culls its back faces. Files written by pygltflib (py_harness.core.gltf_files.material_quad): a
lit quad filling an orthographic view, every texture read NEAREST, so a NumPy model of the
specification's formulas gives each pixel; the renders' linear output is compared (the f16
target's rounding is the tolerance)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from py_harness.core import gltf_files as G
from py_harness.core.metrics import srgb8_to_linear
from tests.gltf.test_import import SIZE, expected_texels, pixel_uvs

# footprint's light for a file without lights (gltf_file::DEFAULT_AMBIENT): ambient 0.2
AMBIENT = 0.2
# the base colour factor, metallic 0: diffuse = ambient colour = the factor; low enough that
# no stage's value reaches 1 (where the combiners clamp, and the one-texture path does not)
BASE_FACTOR = (0.6, 0.5, 0.4)
# an f16 target holds values near 1 to 2⁻¹¹; the model's value and the render's each round once
TOLERANCE = 2.0e-3


@pytest.fixture(scope="module")
def service(service_renderer):
    """The session's `footprint serve` for the module's renders (one device start instead of one
    a file), answering as `footprint render FILE --width --height` does."""
    return service_renderer.backend


def render(service, glb, tmp_path, name: str) -> tuple[np.ndarray, dict]:
    """The file's linear output (H×W×4 float32) and its stats."""
    out, linear, stats = (tmp_path / f"{name}{ext}" for ext in (".png", ".npy", ".json"))
    answer = service.request({"scene": str(glb), "output": str(out), "linear": str(linear), "stats": str(stats),
                              "width": SIZE, "height": SIZE})
    assert answer.get("ok"), answer
    return np.load(linear), json.loads(stats.read_text())


def grey(n: int, seed: int) -> np.ndarray:
    """An n×n occlusion map of distinct grey levels (R = G = B, opaque)."""
    levels = np.random.default_rng(seed).permutation(np.linspace(40, 250, n * n).round().astype(np.uint8)).reshape(n, n)
    return np.dstack([levels, levels, levels, np.full((n, n), 255, np.uint8)])


def texel_model(texels: np.ndarray, corner_uvs: np.ndarray, srgb: bool) -> tuple[np.ndarray, np.ndarray]:
    """Each pixel's NEAREST/REPEAT texel in linear light, and where the model decides it."""
    want, decided = expected_texels(texels, pixel_uvs(corner_uvs), G.REPEAT, G.REPEAT)
    rgb = srgb8_to_linear(want[..., :3]) if srgb else want[..., :3] / 255.0
    return rgb, decided


BASE = G.palette_texture(8, 4)


# KHR_texture_transform on the occlusion texture: scaled and offset, its texCoord overriding
# the texture info's 0 with 1
SHIFTED = {"offset": [0.25, 0.5], "scale": [2.0, 2.0], "texCoord": 1}


@pytest.mark.parametrize("tex_coord,strength,transform", [(1, 0.5, None), (0, 1.0, None), (0, 0.5, SHIFTED)])
def test_the_occlusion_map_scales_the_ambient_term(service, tmp_path, tex_coord, strength, transform):
    """glTF: occlusion applies to indirect light, lerp(1, o, strength). footprint: the ambient
    term A = ambient × ambient light, so the render without the map minus the render with it is
    T · strength · A · (1 − o), o read on TEXCOORD_`tex_coord` (TEXCOORD_1 differs from
    TEXCOORD_0: a map read on the wrong set, or over the whole light, fails), through its
    KHR_texture_transform where it has one (uv' = offset + scale · uv, no rotation)."""
    occlusion = grey(4, seed=7)
    with_map = G.material_quad(tmp_path / "ao.glb", BASE, occlusion, occlusion_tex_coord=tex_coord, strength=strength, light=False,
                               base_factor=BASE_FACTOR, occlusion_transform=transform)
    without = G.material_quad(tmp_path / "plain.glb", BASE, None, light=False, base_factor=BASE_FACTOR)
    got_with, stats = render(service, with_map, tmp_path, "ao")
    got_without, _ = render(service, without, tmp_path, "plain")
    assert not any("occlusion" in line for line in stats.get("gltf_ignored", []))
    t, t_ok = texel_model(BASE, G.quad_uvs(), srgb=True)
    if transform is None:
        o, o_ok = texel_model(occlusion, G.SECOND_UVS if tex_coord == 1 else G.quad_uvs(), srgb=False)
    else:
        corners = np.asarray(transform["offset"]) + np.asarray(transform["scale"]) * np.asarray(G.SECOND_UVS)
        o, o_ok = texel_model(occlusion, corners, srgb=False)
    want = t * strength * AMBIENT * np.array(BASE_FACTOR) * (1.0 - o)
    decided = t_ok & o_ok
    assert decided.mean() > 0.9 and want[decided].max() > 0.02
    err = np.abs((got_without - got_with)[..., :3] - want)[decided]
    assert err.max() < TOLERANCE, f"largest difference from the model {err.max():.5f}"


def test_emission_is_added(service, tmp_path):
    """The render with emissiveTexture × emissiveFactor minus the render without is E · Te (the
    texture sRGB-decoded); with the factor alone, E everywhere."""
    emissive = G.palette_texture(2, 2, seed=5)
    factor = np.array([0.3, 0.2, 0.1])
    textured = G.material_quad(tmp_path / "e.glb", BASE, None, emissive=emissive, emissive_factor=factor, base_factor=BASE_FACTOR)
    constant = G.material_quad(tmp_path / "f.glb", BASE, None, emissive_factor=factor, base_factor=BASE_FACTOR)
    plain = G.material_quad(tmp_path / "p.glb", BASE, None, base_factor=BASE_FACTOR)
    got = {name: render(service, path, tmp_path, name)[0][..., :3]
           for name, path in (("e", textured), ("f", constant), ("p", plain))}
    te, decided = texel_model(emissive, G.quad_uvs(), srgb=True)
    err = np.abs(got["e"] - got["p"] - factor * te)[decided]
    assert err.max() < TOLERANCE, f"textured emission: largest difference from the model {err.max():.5f}"
    err = np.abs(got["f"] - got["p"] - factor)
    assert err.max() < TOLERANCE, f"emissive factor: largest difference from the model {err.max():.5f}"


def shininess_of_roughness(r: np.ndarray) -> np.ndarray:
    """docs/gltf.md: GGX α = r², Blinn exponent 2/α² − 2, a Phong lobe a quarter of it."""
    return np.clip((2.0 / np.maximum(r**4, 1e-6) - 2.0) / 4.0, 1.0, 2048.0)


def orm_texture(n: int, seed: int) -> np.ndarray:
    """An n×n packed occlusion (red), roughness (green) and metalness (blue) image: each
    channel an independent permutation of levels over the whole range."""
    rng = np.random.default_rng(seed)
    levels = [rng.permutation(np.linspace(lo, 255, n * n).round().astype(np.uint8)).reshape(n, n) for lo in (40, 0, 0)]
    return np.dstack([*levels, np.full((n, n), 255, np.uint8)])


# the metallic-roughness case: a darker base (the metal's specular colour), factors below 1
MR_BASE_FACTOR = (0.5, 0.4, 0.3)
METALLIC, ROUGHNESS = 0.8, 0.9


@pytest.mark.parametrize("occlusion", [None, 0, 1])
def test_the_metallic_roughness_map_moves_the_light_model_per_texel(service, tmp_path, occlusion):
    """docs/gltf.md's mapping of the factors, per texel: m = metallicFactor × blue, r =
    roughnessFactor × green; ambient and diffuse = base × (1 − m), specular = mix(0.04, base, m),
    shininess (2/r⁴ − 2)/4; under footprint's default light (a headlight along −z, N·L = 1,
    ambient 0.2) and the orthographic camera at z = 4 (R·V = 4/|(x, y, 4)|). With
    `occlusion` 0 or 1, the same image's red channel is the occlusion map on that TEXCOORD,
    scaling the ambient term by 1 + s·(o − 1) (s = 0.7). A map read with its channels swapped,
    a metalness left off the ambient term or the roughness left on the factor's exponent fails."""
    orm = orm_texture(4, seed=11)
    glb = G.material_quad(tmp_path / "mr.glb", BASE, None, light=False, base_factor=MR_BASE_FACTOR, metallic_roughness=orm,
                          metallic=METALLIC, roughness=ROUGHNESS, packed_occlusion=occlusion is not None,
                          occlusion_tex_coord=occlusion or 0, strength=0.7)
    got, stats = render(service, glb, tmp_path, "mr")
    assert not stats.get("gltf_ignored"), stats.get("gltf_ignored")
    t, t_ok = texel_model(BASE, G.quad_uvs(), srgb=True)
    mr, mr_ok = texel_model(orm, G.quad_uvs(), srgb=False)
    m, r = METALLIC * mr[..., 2:3], ROUGHNESS * mr[..., 1:2]
    base = np.array(MR_BASE_FACTOR)
    ambient = AMBIENT * base * (1.0 - m)
    decided = t_ok & mr_ok
    if occlusion is not None:
        o, o_ok = texel_model(orm, G.SECOND_UVS if occlusion == 1 else G.quad_uvs(), srgb=False)
        ambient = ambient * (1.0 + 0.7 * (o[..., 0:1] - 1.0))
        decided &= o_ok
    c = (np.arange(SIZE) + 0.5) / SIZE
    x, y = np.meshgrid(2 * c - 1, 1 - 2 * c)
    r_dot_v = (4.0 / np.sqrt(x**2 + y**2 + 16.0))[..., None]
    specular = (0.04 + (base - 0.04) * m) * r_dot_v ** shininess_of_roughness(r)
    want = np.clip(t * (ambient + base * (1.0 - m)) + specular, 0.0, 1.0)
    assert decided.mean() > 0.9 and np.ptp(specular[decided]) > 0.1
    err = np.abs(got[..., :3] - want)[decided]
    assert err.max() < TOLERANCE, f"largest difference from the model {err.max():.5f}"


def test_single_sided_materials_cull_their_back_faces(service, tmp_path):
    """glTF's default is single-sided: the quad turned away from the camera is not drawn, unless
    doubleSided; a node mirrored by a negative scale turns its front faces clockwise, and is
    still drawn from the front."""
    def image(name, **kw):
        # footprint's default light: the back face, lit from behind, still shows its ambient term
        glb = G.material_quad(tmp_path / f"{name}.glb", BASE, None, light=False, **kw)
        return render(service, glb, tmp_path, name)[0][..., :3]

    front = image("front", double_sided=False)
    assert front.min() > 0.01  # the quad fills the view
    assert np.array_equal(front, image("front2", double_sided=True))  # facing the camera: culling changes nothing
    assert not image("back", double_sided=False, facing=-1.0).any()  # all background (black)
    assert image("back2", double_sided=True, facing=-1.0).any(axis=-1).mean() > 0.9  # drawn (but for black texels)
    mirrored = image("mirrored", double_sided=False, mirror_x=True)
    assert np.array_equal(mirrored, image("mirrored2", double_sided=True, mirror_x=True))


def test_a_hand_written_scene_with_the_same_maps_and_stages_renders_the_same_bytes(service, tmp_path):
    """The import's material, written by hand in footprint JSON: the glTF mesh placed with its
    TEXCOORD_1 as `second_uv_set`; the base colour, metallic-roughness map, occlusion map
    (strength 0.5, on UV set 1) and emission as texture slots, the maps read by the light model
    (`metallic_roughness`, `occlusion`), the base colour and emission by combiner stages."""
    occlusion, emissive = grey(4, seed=7), G.palette_texture(2, 2, seed=5)
    glb = G.material_quad(tmp_path / "m.glb", BASE, occlusion, strength=0.5, emissive=emissive, emissive_factor=(0.3, 0.2, 0.1),
                          light=False, double_sided=False, base_factor=BASE_FACTOR, metallic_roughness=orm_texture(4, seed=3),
                          metallic=0.6, roughness=0.5)
    phong = {"shading": "phong", "base_color": [*BASE_FACTOR, 1.0], "ambient": list(BASE_FACTOR), "diffuse": list(BASE_FACTOR),
             "specular": [0.04] * 3, "shininess": 7.5, "cull": "back"}
    slot = {"sampler": "nearest"}
    scene = {
        "output": {"width": SIZE, "height": SIZE},
        "camera": {"projection": "orthographic", "ortho_height": 2.0, "eye": [0, 0, 4], "target": [0, 0, 3], "near": 0.1,
                   "far": 100.0},
        "ambient_light": [AMBIENT] * 3,
        "lights": [{"type": "directional", "direction": [0, 0, -1]}],
        # (pygltflib's order: the metallic-roughness map, the occlusion map, the emission, the base colour)
        "textures": {"orm": {"gltf_image": {"file": "m.glb", "image": 0}, "srgb": False},
                     "occlusion": {"gltf_image": {"file": "m.glb", "image": 1}, "srgb": False},
                     "emission": {"gltf_image": {"file": "m.glb", "image": 2}},
                     "base": {"gltf_image": {"file": "m.glb", "image": 3}}},
        "samplers": {"nearest": {"mag_filter": "nearest", "min_filter": "nearest", "mipmap_filter": "nearest",
                                 "address_mode_u": "repeat", "address_mode_v": "repeat", "lod_max_clamp": 0.25}},
        "materials": {"m": phong | {
            "textures": [slot | {"texture": "base"}, slot | {"texture": "orm"}, slot | {"texture": "occlusion", "uv_set": 1},
                         slot | {"texture": "emission"}],
            "metallic_roughness": {"slot": 1, "metallic": 0.6, "roughness": 0.5},
            "occlusion": {"slot": 2, "strength": 0.5},
            "stages": [{"combine": "modulate_add", "args": ["primary", "texture0", "specular"]},
                       {"combine": "modulate_add", "args": ["texture3", "constant", "previous"], "constant": [0.3, 0.2, 0.1, 0.0]}]}},
        "objects": [{"mesh": {"gltf": {"file": "m.glb", "mesh": 0, "primitive": 0, "uv_set": 0, "second_uv_set": 1}},
                     "material": "m"}],
    }
    twin = tmp_path / "twin.json"
    twin.write_text(json.dumps(scene))
    imported, _ = render(service, glb, tmp_path, "imported")
    by_hand, _ = render(service, twin, tmp_path, "by_hand")
    assert imported.tobytes() == by_hand.tobytes()
    png = [np.asarray(Image.open(tmp_path / f"{n}.png")) for n in ("imported", "by_hand")]
    assert png[0].tobytes() == png[1].tobytes() and png[0].std() > 5


def test_unlit_materials_list_occlusion_and_emission_as_not_drawn(service, tmp_path):
    """KHR_materials_unlit draws the base colour only: the maps are listed, not drawn."""
    b = G.Builder()
    smp = b.sampler(magFilter=G.NEAREST, minFilter=G.NEAREST)
    import pygltflib as g

    occ = g.OcclusionTextureInfo(index=b.texture(b.image(grey(2, 1)), smp), texCoord=1)
    mat = b.material(b.texture(b.image(BASE), smp), unlit=True, occlusionTexture=occ, emissiveFactor=[0.5, 0.5, 0.5])
    b.scene([b.node(mesh=b.mesh(G.QUAD_CORNERS, uv0=G.quad_uvs(), uv1=G.SECOND_UVS, normals=G.QUAD_NORMALS,
                                indices=G.QUAD_INDICES, material=mat))])
    _, stats = render(service, b.save(tmp_path / "u.glb"), tmp_path, "u")
    ignored = stats["gltf_ignored"]
    assert any("/materials/0/occlusionTexture" in line for line in ignored), ignored
    assert any("/materials/0/emissiveFactor" in line for line in ignored), ignored

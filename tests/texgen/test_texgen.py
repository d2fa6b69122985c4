"""Texture-coordinate generation and animation end to end: every coordinate source against
NumPy (planar, cylindrical, spherical and box projectors, object- and eye-linear planes, sphere
map, reflection and normal cube maps), the same sources on a combiner-stage slot, eye-linear
plane semantics, the texture matrix's q division, affine against perspective-correct
interpolation, `render --frames` and the animation's GIF and contact sheet, and the bad input
and plain-scene rules of these features.

Coordinate tests read the uv_gradient texture (red = s, green = t at texel centres, linear
values) bilinearly without mips, so the rendered red/green *are* the coordinates the shader
computed (as tests/texgen/test_perspective.py does).
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from py_harness.families.projection import shadow_scene
from py_harness.oracles import analytic
from support import perspective as persp
from support.scenes_lib import LINEAR_NO_MIPS

W, H = 128, 96
TEX = 256
# Max |rendered - NumPy coordinate| over interior pixels. Measured on lavapipe (Mesa 22.3.6,
# LLVM 15; 2026-12): planar 0.0029, cylindrical 0.0033, spherical 0.0033, box 0.0031,
# object_linear+q 0.0028, eye_linear 0.0036 (the uv_gradient's 8-bit texels: floor ~1/510).
# Bound 0.008 as in test_perspective; a swapped axis or a missing division is off by > 0.05.
MAX_COORD_ERROR = 0.008

# A quad facing mostly +x (normal (0.8, 0, 0.6)), seen obliquely.
QUAD = np.array([[0.5, 0.3, 0.3], [0.5, -0.3, 0.3], [0.8, -0.3, -0.1], [0.8, 0.3, -0.1]])
CAMERA = {"eye": [2.6, 0.4, 1.6], "target": [0.6, 0.0, 0.1], "fov_y_deg": 30.0, "near": 0.1, "far": 20.0}


def coord_scene(tex_use: dict, camera=CAMERA) -> dict:
    use = {"texture": "uv", "sampler": "bilinear", **tex_use}
    return {
        "output": {"width": W, "height": H, "background": [0.0, 0.0, 1.0, 1.0]},
        "camera": dict(camera),
        "textures": {"uv": {"procedural": {"uv_gradient": {"size": [TEX, TEX]}}}},
        "samplers": {"bilinear": dict(LINEAR_NO_MIPS)},
        "materials": {"m": {"shading": "unlit", "base_color_texture": use}},
        "objects": [{"mesh": {"quad": {"corners": QUAD.tolist(), "uvs": [[0, 0], [0, 1], [1, 1], [1, 0]]}}, "material": "m"}],
    }


def hit_points(sc: dict):
    """World (= object) positions at pixel centres on the quad, and the mask of hits."""
    cam = analytic.Camera.from_scene(sc)
    o, d = cam.rays(W, H)
    n = np.cross(QUAD[1] - QUAD[0], QUAD[2] - QUAD[0])
    p, t = analytic.intersect_plane(o, d, QUAD[0], n / np.linalg.norm(n))
    ys, xs = np.mgrid[0:H, 0:W] + 0.5
    idx, _ = analytic.locate_in_triangles(np.stack([xs, ys], -1), cam.project(QUAD, W, H)[0], analytic.quad_triangles())
    return p, np.isfinite(t) & (idx >= 0)


def check_coords(renderer, sc: dict, expected_st: np.ndarray, mask: np.ndarray, name: str) -> float:
    res = renderer.render(sc)
    got = res.linear[..., :2].astype(np.float64)
    m = 4.0 / TEX
    sel = mask & np.all((expected_st > m) & (expected_st < 1 - m), axis=-1)
    # pixels at the quad's silhouette mix with the background: one pixel in from the edge
    sel &= np.roll(mask, 1, 0) & np.roll(mask, -1, 0) & np.roll(mask, 1, 1) & np.roll(mask, -1, 1)
    assert sel.sum() > 0.1 * W * H, f"{name}: the quad covers too little"
    err = float(np.abs(got - expected_st)[sel].max())
    print(f"{name}: max coordinate error {err:.5f} over {int(sel.sum())} pixels")
    assert err < MAX_COORD_ERROR, f"{name}: {err}"
    return err


SHIFT = {"translation": [0.5, 0.0, 0.0]}


@pytest.mark.parametrize("source", ["planar", "cylindrical", "spherical", "box"])
def test_projector_parametrisations_match_numpy(renderer, source):
    projector = SHIFT if source in ("planar", "box") else {}
    sc = coord_scene({"coordinates": {"type": source, "projector": projector}})
    p, mask = hit_points(sc)
    q = p - (np.array(SHIFT["translation"]) if projector else 0.0)
    x, y, z = q[..., 0], q[..., 1], q[..., 2]
    if source == "planar":
        st = np.stack([x + 0.5, 0.5 - y], -1)
    elif source == "cylindrical":
        st = np.stack([np.mod(np.arctan2(x, z) / (2 * np.pi), 1.0), 0.5 - y], -1)
    elif source == "spherical":
        r = np.linalg.norm(q, axis=-1)
        st = np.stack([np.mod(np.arctan2(x, z) / (2 * np.pi), 1.0), np.arccos(np.clip(y / r, -1, 1)) / np.pi], -1)
    else:  # box: the normal's major axis is +x, whose face has right = -z, up = +y
        st = np.stack([-z + 0.5, 0.5 - y], -1)
    check_coords(renderer, sc, st, mask, source)


PLANES = [[0.6, 0.1, 0.0, 0.2], [0.0, 0.7, 0.1, 0.5], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]

SLOT_SOURCES = {
    "planar": {"coordinates": {"type": "planar", "projector": SHIFT}},
    "cylindrical": {"coordinates": {"type": "cylindrical"}},
    "box": {"coordinates": {"type": "box", "projector": SHIFT}},
    "object_linear+matrix": {"coordinates": {"type": "object_linear", "planes": PLANES}, "matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0.3, 0.2, 0.0, 1.0]]},
    "eye_linear world": {"coordinates": {"type": "eye_linear", "planes": PLANES, "space": "world"}},
}


def stage_scene(slot1: dict) -> dict:
    """coord_scene's quad with a multitexture material: slot 0 the mesh's UVs scaled, slot 1
    ``slot1``'s coordinates; one stage shows slot 1 (replace)."""
    sc = coord_scene({})
    use = sc["materials"]["m"].pop("base_color_texture")
    sc["materials"]["m"]["textures"] = [dict(use, transform={"scale": [0.5, 0.5]}), dict(use, **slot1)]
    sc["materials"]["m"]["stages"] = [{"combine": "replace", "args": ["texture1"]}]
    return sc


@pytest.mark.parametrize("source", list(SLOT_SOURCES))
def test_texgen_on_a_multitexture_slot_equals_it_on_base_color_texture(renderer, source):
    """Each texture slot of a combiner-stage material has its own coordinates and texture
    matrix, generated per fragment (fs_stages + texgen_fragment.wgsl's slot_coord): the image
    equals base_color_texture's with the same texture use (measured max difference 0.0 for
    every source: per-fragment evaluation of the linear sources rounds like interpolation
    here; bound 2e-3, while the slot's natural UVs differ by > 0.1), and slot 0 keeps its own
    transform."""
    sc = stage_scene(SLOT_SOURCES[source])
    res = renderer.render(sc)
    assert res.stats["shader_variants"] == ["unlit+stages+texgen_slots"]
    base = coord_scene(SLOT_SOURCES[source])
    want = renderer.render(base).linear[..., :3].astype(np.float64)
    got = res.linear[..., :3].astype(np.float64)
    _, mask = hit_points(sc)
    mask &= np.roll(mask, 1, 0) & np.roll(mask, -1, 0) & np.roll(mask, 1, 1) & np.roll(mask, -1, 1)
    diff = float(np.abs(got - want)[mask].max())
    natural = renderer.render(coord_scene({})).linear[..., :3].astype(np.float64)
    print(f"{source} on slot 1: max |stage - base_color_texture| {diff:.6f}")
    assert diff < 2e-3
    assert float(np.abs(natural - want)[mask].max()) > 0.1, "the generated coordinates differ from the UVs"
    sc["materials"]["m"]["stages"][0]["args"] = ["texture0"]
    slot0 = renderer.render(sc).linear[..., :3].astype(np.float64)
    half = renderer.render(coord_scene({"transform": {"scale": [0.5, 0.5]}})).linear[..., :3].astype(np.float64)
    assert float(np.abs(slot0 - half)[mask].max()) < 2e-3


def view_matrix(camera: dict) -> np.ndarray:
    cam = analytic.Camera.from_scene({"camera": camera, "output": {"width": W, "height": H}})
    right, up, forward = cam.basis()
    back = -forward
    eye = np.asarray(camera["eye"], float)
    v = np.eye(4)
    v[0, :3], v[1, :3], v[2, :3] = right, up, back
    v[:3, 3] = -v[:3, :3] @ eye
    return v


@pytest.mark.parametrize("space", ["eye", "world"])
def test_eye_linear_planes_follow_the_modelview_at_specification(renderer, space):
    """space eye: s = plane · p_eye (texture fixed to the camera); space world: the plane was
    given under the view matrix, so OpenGL multiplies it by V⁻¹ and s = plane · p_world."""
    sc = coord_scene({"coordinates": {"type": "eye_linear", "planes": PLANES, "space": space}})
    p, mask = hit_points(sc)
    ph = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], -1)
    x = ph @ view_matrix(CAMERA).T if space == "eye" else ph
    st = np.einsum("rc,hwc->hwr", np.array(PLANES)[:2], x)
    check_coords(renderer, sc, st, mask, f"eye_linear/{space}")
    # and the two spaces differ here, so the test tells them apart
    other = ph if space == "eye" else ph @ view_matrix(CAMERA).T
    other_st = np.einsum("rc,hwc->hwr", np.array(PLANES)[:2], other)
    assert np.abs(other_st - st)[mask].max() > 0.1


def test_texture_matrix_divides_by_q_per_fragment(renderer):
    planes = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    # s, t from x, y; q = 1 + 0.8 z: a projective map, so the division per fragment matters
    matrix = [[0.5, 0.0, 0.0, 0.2], [0.0, -0.5, 0.0, 0.5], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.8, 1.0]]
    sc = coord_scene({"coordinates": {"type": "object_linear", "planes": planes}, "matrix": matrix})
    p, mask = hit_points(sc)
    ph = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], -1)
    stqr = ph @ np.array(matrix).T
    st = stqr[..., :2] / stqr[..., 3:4]
    check_coords(renderer, sc, st, mask, "object_linear+matrix")
    assert np.abs(stqr[..., :2] - st)[mask].max() > 0.05, "q must differ from 1 for the test to bite"


def test_affine_interpolation_matches_screen_space_and_perspective_the_truth(renderer):
    """test_perspective's tilted quad with `interpolation: affine` gives the screen-space
    interpolation (measured max error against NumPy's affine prediction: 0.0038; bound 0.01);
    the default gives the true mapping; the affine error against the truth is the artefact."""
    sc = persp.scene()
    sc["materials"]["m"]["base_color_texture"]["interpolation"] = "affine"
    res = renderer.render(sc)
    uv, inside = persp.true_uv(sc)
    sel = persp.interior(uv, inside)
    aff = persp.affine_uv(sc)
    sel &= np.all(np.isfinite(aff), -1) & np.all((aff > 4 / persp.TEX) & (aff < 1 - 4 / persp.TEX), -1)
    got = res.linear[..., :2].astype(np.float64)
    err_aff = float(np.abs(got - aff)[sel].max())
    err_true = float(np.abs(got - uv)[sel].max())
    print(f"affine render: vs screen-space prediction {err_aff:.5f}, vs true mapping {err_true:.4f}")
    assert err_aff < 0.01
    assert err_true > 0.1, "the affine artefact is large on this quad"
    # perspective-correct through the texgen pipeline (a texture matrix forces it) is exact
    sc2 = persp.scene()
    sc2["materials"]["m"]["base_color_texture"]["matrix"] = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    got2 = renderer.render(sc2).linear[..., :2].astype(np.float64)
    err_persp = float(np.abs(got2 - uv)[sel].max())
    print(f"perspective render through texgen: vs true mapping {err_persp:.5f}")
    assert err_persp < persp.MAX_UV_ERROR
    # Through texgen (q = 1, the division per fragment) the image is the plain pipeline's, bit
    # for bit (measured difference 0): the remaining 0.0038 is the 8-bit gradient and the
    # texture filter (against the texture's exact bilinear value at the true uv the plain
    # pipeline is off by 0.0024), not the interpolation: test_perspective's texcoords view
    # measures the interpolated (s, t) themselves exact to one f16 ulp (0.00049).
    plain = renderer.render(persp.scene()).linear[..., :2].astype(np.float64)
    assert float(np.abs(got2 - plain)[sel].max()) == 0.0


# ---- animation

def test_frames_writes_numbered_files_equal_to_single_renders(renderer, tmp_path):
    import json
    from pathlib import Path
    scene = Path(__file__).resolve().parent.parent.parent / "scenes" / "texgen" / "conveyor_belt.json"
    sc = json.loads(scene.read_text())
    sc["output"] = {"width": 64, "height": 40}
    f = tmp_path / "belt.json"
    f.write_text(json.dumps(sc))
    # the textures are relative to the scene's folder
    sc_abs = json.loads(json.dumps(sc).replace("../textures/", str(scene.parent.parent / "textures") + "/"))
    f.write_text(json.dumps(sc_abs))
    cp = subprocess.run([str(renderer.binary), "render", str(f), "-o", str(tmp_path / "belt.png"), "--frames", "3", "--fps", "4"], capture_output=True, text=True)
    assert cp.returncode == 0, cp.stderr
    files = sorted(p.name for p in tmp_path.glob("belt_*.png"))
    assert files == ["belt_0000.png", "belt_0001.png", "belt_0002.png"]
    single = dict(sc_abs, time=2 / 4)
    g = tmp_path / "single.json"
    g.write_text(json.dumps(single))
    cp = subprocess.run([str(renderer.binary), "render", str(g), "-o", str(tmp_path / "single.png")], capture_output=True, text=True)
    assert cp.returncode == 0, cp.stderr
    assert (tmp_path / "belt_0002.png").read_bytes() == (tmp_path / "single.png").read_bytes()
    assert (tmp_path / "belt_0000.png").read_bytes() != (tmp_path / "belt_0002.png").read_bytes(), "the belt moves"


QUAD_NORMAL = np.cross(QUAD[1] - QUAD[0], QUAD[2] - QUAD[0])
QUAD_NORMAL = QUAD_NORMAL / np.linalg.norm(QUAD_NORMAL)


def test_sphere_map_matches_opengls_formula(renderer):
    sc = coord_scene({"coordinates": {"type": "sphere_map"}})
    p, mask = hit_points(sc)
    v = view_matrix(CAMERA)
    pe = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], -1) @ v.T
    u = pe[..., :3] / np.linalg.norm(pe[..., :3], axis=-1, keepdims=True)
    n = v[:3, :3] @ QUAD_NORMAL
    r = u - 2 * (u @ n)[..., None] * n
    m = 2 * np.sqrt(r[..., 0] ** 2 + r[..., 1] ** 2 + (r[..., 2] + 1) ** 2)
    st = np.stack([r[..., 0] / m + 0.5, 0.5 - r[..., 1] / m], -1)
    check_coords(renderer, sc, st, mask, "sphere_map")


# Max |rendered − (d + 1)/2| for the direction read from the direction-gradient cube (128² a
# face, bilinear): measured 0.0022 (reflection) and 0.0002 (normal); bound 0.01. A wrong face
# or axis is off by > 0.3.
MAX_DIRECTION_ERROR = 0.01


@pytest.mark.parametrize("source", ["reflection_map", "normal_map"])
def test_cube_sources_read_the_right_direction(renderer, source):
    sc = coord_scene({"coordinates": {"type": source}})
    sc["textures"] = {"uv": {"cube": {"direction_gradient": {"size": 128}}}}
    p, mask = hit_points(sc)
    if source == "normal_map":
        d = np.broadcast_to(QUAD_NORMAL, p.shape)
    else:
        i = p - np.asarray(CAMERA["eye"])
        i = i / np.linalg.norm(i, axis=-1, keepdims=True)
        d = i - 2 * (i @ QUAD_NORMAL)[..., None] * QUAD_NORMAL
    want = (d / np.linalg.norm(d, axis=-1, keepdims=True) + 1) / 2
    got = renderer.render(sc).linear[..., :3].astype(np.float64)
    sel = mask & np.roll(mask, 1, 0) & np.roll(mask, -1, 0) & np.roll(mask, 1, 1) & np.roll(mask, -1, 1)
    err = float(np.abs(got - want)[sel].max())
    print(f"{source}: max direction error {err:.4f}")
    assert err < MAX_DIRECTION_ERROR


def test_cube_faces_from_six_files(renderer):
    """A cube of six photo files: each face is the file at its WebGPU position (+x, −x, +y,
    −y, +z, −z); the normal map of a quad facing +z reads the centre of the +z face."""
    from pathlib import Path
    textures = Path(__file__).resolve().parent.parent.parent / "scenes" / "textures"
    faces = [str(textures / f) for f in ["brick.png", "gravel.png", "brick.png", "gravel.png", "astronaut.png", "gravel.png"]]
    sc = coord_scene({"coordinates": {"type": "normal_map"}})
    sc["textures"] = {"uv": {"cube": {"faces": faces}}}
    sc["objects"][0]["mesh"] = {"quad": {"corners": [[-0.3, -0.3, 0.5], [0.3, -0.3, 0.5], [0.3, 0.3, 0.5], [-0.3, 0.3, 0.5]], "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]]}}
    sc["camera"] = {"eye": [0.0, 0.0, 3.0], "target": [0.0, 0.0, 0.0], "fov_y_deg": 20.0}
    got = renderer.render(sc).linear[H // 2, W // 2, :3]
    from PIL import Image
    astro = np.asarray(Image.open(textures / "astronaut.png").convert("RGB"), dtype=np.float64) / 255.0
    centre = astro[255:257, 255:257].reshape(-1, 3).mean(0)
    want = np.where(centre <= 0.04045, centre / 12.92, ((centre + 0.055) / 1.055) ** 2.4)
    assert np.abs(got - want).max() < 0.03, (got, want)


@pytest.mark.parametrize("change, pointer", [
    (lambda s: s["materials"]["m"]["base_color_texture"].update(coordinates={"type": "reflection_map"}), "/materials/m/base_color_texture/coordinates"),
    (lambda s: s["materials"]["m"]["base_color_texture"].update(coordinates={"type": "cylindrical"}, interpolation="affine"), "/materials/m/base_color_texture/interpolation"),
    (lambda s: s["materials"]["m"]["base_color_texture"].update(animation={"keys": [{"time": 1.0, "transform": {}}, {"time": 0.5, "transform": {}}]}), "/materials/m/base_color_texture/animation/keys/1/time"),
    (lambda s: s.update(projectors=[{"position": [0, 1, 0], "target": [0, 0, 0], "texture": "nope"}]), "/projectors/0/texture"),
    (lambda s: s.update(projectors=[{"position": [0, 1, 0], "target": [0, 0, 0], "texture": "uv"}] * 5), "/projectors"),
    (lambda s: s.update(lights=[{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "shadow": {"pcf_size": 4}}]), "/lights/0/shadow/pcf_size"),
])
def test_bad_texgen_or_projection_input_names_the_field(renderer, change, pointer):
    from py_harness.core.renderer import RenderError
    sc = coord_scene({})
    change(sc)
    with pytest.raises(RenderError) as e:
        renderer.render(sc)
    assert e.value.returncode == 2
    assert any(p.pointer == pointer for p in e.value.problems), [str(p) for p in e.value.problems]


def test_a_scene_without_texgen_or_projection_has_no_group_2_resources(renderer):
    """Rule 3: plain scenes get no texgen uniforms, projection resources or depth pass, and
    the shader variants keep their names."""
    st = renderer.render(coord_scene({})).stats
    labels = {r["label"] for r in st["resources"]}
    assert not labels & {"texgen uniforms", "projection uniforms", "shadow maps", "projector textures"}
    assert [p["name"] for p in st["passes"]] == ["main"]
    assert st["shader_variants"] == ["unlit+texture"]
    st = renderer.render(shadow_scene()).stats
    assert [p["name"] for p in st["passes"]] == ["shadow_depth", "main"]
    assert {"shadow maps", "projection uniforms"} <= {r["label"] for r in st["resources"]}


def test_animation_assembles_a_gif_and_a_contact_sheet(renderer, tmp_path):
    import json
    from pathlib import Path

    from PIL import Image

    from py_harness.families import texgen as animation
    scene = Path(__file__).resolve().parent.parent.parent / "scenes" / "texgen" / "flowing_water.json"
    sc = json.loads(scene.read_text())
    sc["output"] = {"width": 48, "height": 32}
    f = tmp_path / "water.json"
    f.write_text(json.dumps(sc))
    files = animation.render_sequence(f, tmp_path / "frames", 4, 2.0, renderer.binary)
    animation.assemble(files, 2.0, tmp_path / "w.gif", tmp_path / "w_sheet.png", columns=2)
    gif = Image.open(tmp_path / "w.gif")
    assert gif.n_frames == 4
    assert Image.open(tmp_path / "w_sheet.png").size == (96, 2 * (32 + 14))


@pytest.mark.parametrize("slot1, pointer", [
    ({"coordinates": {"type": "planar"}, "interpolation": "affine"}, "/materials/m/textures/1/interpolation"),
    ({"coordinates": {"type": "sphere_map"}, "animation": {"keys": []}}, "/materials/m/textures/1/animation/keys"),
])
def test_bad_texgen_on_a_slot_names_the_field(renderer, slot1, pointer):
    from py_harness.core.renderer import RenderError
    with pytest.raises(RenderError) as e:
        renderer.render(stage_scene(slot1))
    assert e.value.returncode == 2 and any(p.pointer == pointer for p in e.value.problems), [str(p) for p in e.value.problems]


def test_a_unit_box_projector_gives_the_cube_its_natural_uvs(renderer):
    """The box parametrisation uses the cube mesh's face frames: on a unit cube it reproduces
    the mesh's own UVs (measured max difference 0.0: the same half floats; bound 0.01), and a
    wrong face frame would mirror or rotate a face (error > 0.5)."""
    def scene(coords):
        sc = coord_scene({"coordinates": coords}, camera={"eye": [1.6, 1.3, 2.0], "target": [0, 0, 0], "fov_y_deg": 40.0})
        sc["objects"] = [{"mesh": {"cube": {}}, "material": "m"}]
        return sc
    natural = renderer.render(scene({"type": "natural"})).linear
    boxed = renderer.render(scene({"type": "box"})).linear
    on = natural[..., 2] < 0.5  # the background is blue
    on &= np.roll(on, 1, 0) & np.roll(on, -1, 0) & np.roll(on, 1, 1) & np.roll(on, -1, 1)
    diff = float(np.abs(natural[..., :2] - boxed[..., :2])[on].max())
    print(f"box projector vs the cube's natural UVs: {diff:.5f} over {int(on.sum())} pixels")
    assert on.sum() > 0.2 * W * H and diff < 0.01

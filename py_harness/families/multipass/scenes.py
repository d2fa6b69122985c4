"""Scenes and reference evaluations of multipass rendering: framebuffer blending against a NumPy
evaluation of C = Cs·S ⊕ Cd·D, multitexturing against its multipass emulation, and planar
mirrors by stencil against render to texture. Shared by the multipass tests and
``python -m py_harness chart multipass``."""

from __future__ import annotations

import copy

import numpy as np

from ...core.paths import TEXTURES_DIR as TEXTURES

# Known colours (linear RGBA) for the blend equations: the destination, drawn first, opaque
# (its alpha is stored as given), and the source, drawn over it.
DST = (0.20, 0.45, 0.70, 0.60)
SRC = (0.80, 0.35, 0.10, 0.30)
CONSTANT = (0.25, 0.50, 0.75, 0.40)


def factor(name: str, s: np.ndarray, d: np.ndarray, c: np.ndarray, alpha: bool) -> np.ndarray:
    """WebGPU's blend factor `name` for the colour (alpha=False) or alpha channel."""
    one = np.ones(4 if not alpha else 1, dtype=np.float64)
    pick = (lambda v: v[3:4]) if alpha else (lambda v: v)
    table = {
        "zero": 0 * one,
        "one": one,
        "src": pick(s),
        "one_minus_src": 1 - pick(s),
        "src_alpha": s[3] * one,
        "one_minus_src_alpha": (1 - s[3]) * one,
        "dst": pick(d),
        "one_minus_dst": 1 - pick(d),
        "dst_alpha": d[3] * one,
        "one_minus_dst_alpha": (1 - d[3]) * one,
        "src_alpha_saturated": one if alpha else min(s[3], 1 - d[3]) * one,
        "constant": pick(c),
        "one_minus_constant": 1 - pick(c),
    }
    return table[name]


def blend(component: dict, s, d, c, alpha: bool) -> np.ndarray:
    """C = Cs·S ⊕ Cd·D for one component (colour: RGB, alpha: A)."""
    s, d, c = (np.asarray(v, dtype=np.float64) for v in (s, d, c))
    cs, cd = (s[3:4], d[3:4]) if alpha else (s[:3], d[:3])
    op = component["operation"]
    if op == "min":
        return np.minimum(cs, cd)
    if op == "max":
        return np.maximum(cs, cd)
    fs = factor(component["src_factor"], s, d, c, alpha)[: len(cs)]
    fd = factor(component["dst_factor"], s, d, c, alpha)[: len(cs)]
    a, b = cs * fs, cd * fd
    return {"add": a + b, "subtract": a - b, "reverse_subtract": b - a}[op]


def f16(v) -> np.ndarray:
    return np.asarray(v, dtype=np.float16).astype(np.float64)


def expected_blend(color: dict, alpha: dict, s=SRC, d=DST, c=CONSTANT) -> np.ndarray:
    """The blended RGBA as the f16 target holds it: Cs and Cd are stored (or output) at f16
    precision before the equation, and the result is rounded to f16 again."""
    s, d = f16(s), f16(d)
    return f16(np.concatenate([blend(color, s, d, c, False), blend(alpha, s, d, c, True)]))


def blend_cases(operations: list[str], factors: list[str]) -> list[tuple[dict, dict]]:
    """(colour, alpha) components covering every operation and every factor: for the three
    operations that use factors, each factor as the source factor (destination one_minus_src)
    and as the destination factor (source src_alpha); min and max once. The alpha component
    always differs from the colour one, so the two are seen to be set separately."""
    cases = []
    for op in operations:
        if op in ("min", "max"):
            other = "max" if op == "min" else "min"
            cases.append(({"operation": op}, {"operation": other}))
            continue
        pairs = [(f, "one_minus_src") for f in factors] + [("src_alpha", f) for f in factors if f != "one_minus_src"]
        for sf, df in pairs:
            color = {"operation": op, "src_factor": sf, "dst_factor": df}
            alpha = {"operation": "add", "src_factor": df, "dst_factor": sf}
            cases.append((color, alpha))
    return cases


def blend_scene(cases: list[tuple[dict, dict]], cell: int = 4) -> tuple[dict, list[tuple[int, int]]]:
    """One cell per case: an opaque unit square of DST, and over it one of SRC with the case's
    blend. Returns the scene and each cell's centre pixel (row, column)."""
    cols = int(np.ceil(np.sqrt(len(cases))))
    rows = int(np.ceil(len(cases) / cols))
    face_camera = {"rotation_euler_deg": [90.0, 0.0, 0.0]}  # the plane's +y normal to +z
    materials = {"dst": {"shading": "unlit", "base_color": list(DST)}}
    objects, centres = [], []
    for i, (color, alpha) in enumerate(cases):
        r, c = divmod(i, cols)
        x, y = c - cols / 2 + 0.5, rows / 2 - r - 0.5
        materials[f"case{i}"] = {"shading": "unlit", "base_color": list(SRC), "blend": {"color": color, "alpha": alpha, "constant": list(CONSTANT)}}
        plane = {"plane": {"size": [1.0, 1.0]}}
        objects.append({"mesh": plane, "material": "dst", "transform": {"translation": [x, y, 0.0], **face_camera}})
        objects.append({"mesh": plane, "material": f"case{i}", "transform": {"translation": [x, y, 0.5], **face_camera}})
        centres.append((r * cell + cell // 2, c * cell + cell // 2))
    scene = {
        "output": {"width": cols * cell, "height": rows * cell, "background": [0.0, 0.0, 0.0, 1.0]},
        "camera": {"projection": "orthographic", "eye": [0.0, 0.0, 5.0], "target": [0.0, 0.0, 0.0], "ortho_height": float(rows), "near": 1.0, "far": 10.0},
        "materials": materials,
        "objects": objects,
    }
    return scene, centres


def transparency_scene(order: list[float]) -> dict:
    """Three half-transparent unit squares one behind the other (z in `order`, listed in the
    scene in that order) over an opaque white one: back-to-front sorting makes the image the
    same whatever the order."""
    colours = {0.3: (1.0, 0.0, 0.0, 0.5), 0.6: (0.0, 1.0, 0.0, 0.5), 0.9: (0.0, 0.0, 1.0, 0.5)}
    face_camera = {"rotation_euler_deg": [90.0, 0.0, 0.0]}
    materials = {"white": {"shading": "unlit"}}
    objects = [{"mesh": {"plane": {"size": [2.0, 2.0]}}, "material": "white", "transform": face_camera}]
    for z in order:
        name = f"glass{z}"
        materials[name] = {"shading": "unlit", "base_color": list(colours[z]), "blend": {}}
        objects.append({"mesh": {"plane": {"size": [1.0, 1.0]}}, "material": name, "transform": {"translation": [0.0, 0.0, z], **face_camera}})
    return {
        "output": {"width": 16, "height": 16},
        "camera": {"projection": "orthographic", "eye": [0.0, 0.0, 5.0], "target": [0.0, 0.0, 0.0], "ortho_height": 2.0, "near": 1.0, "far": 10.0},
        "materials": materials,
        "objects": objects,
    }


def expected_transparency() -> np.ndarray:
    """The squares over white, farthest (lowest z: the camera is at +z) first, each with
    C = ½·Cs + ½·Cd."""
    c = np.array([1.0, 1.0, 1.0])
    for rgb in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):  # z 0.3, 0.6, 0.9
        c = 0.5 * np.array(rgb) + 0.5 * c
    return c


# ---- Multitexturing and its multipass emulation


def light_map_texture(size: int = 32) -> dict:
    """A hand-made light map: a soft spot of light with a dark corner (a smooth procedural, as
    a baked light map would be; baking itself is another module's)."""
    return {"procedural": {"value_noise": {"size": [size, size], "cell": size // 2, "octaves": 2, "seed": 7}}, "srgb": False}


def _base_scene(width: int, height: int) -> dict:
    return {
        "output": {"width": width, "height": height, "background": [0.05, 0.05, 0.08, 1.0]},
        "camera": {"eye": [0.0, 1.6, 2.2], "target": [0.0, 0.0, 0.0], "fov_y_deg": 50.0},
        "samplers": {
            "tiled": {"address_mode_u": "repeat", "address_mode_v": "repeat", "mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"},
            "smooth": {"mag_filter": "linear", "min_filter": "linear", "lod_max_clamp": 0.0},
        },
    }


def light_map_scenes(width: int = 64, height: int = 48, tiles: float = 3.0) -> tuple[dict, dict]:
    """diffuse × light map on a floor, twice: (multitexture) one material whose stages
    modulate a tiled brick texture by a light map in one pass; (multipass) the brick texture
    drawn first (laying depth), then the same floor again with the light map, depth test
    less_equal and blending dst colour × src (src factor zero, dst factor src)."""
    base = _base_scene(width, height)
    base["textures"] = {"brick": {"file": str(TEXTURES / "brick.png")}, "light": light_map_texture()}
    floor = {"plane": {"size": [2.0, 2.0]}}
    tiled = {"texture": "brick", "sampler": "tiled", "transform": {"scale": [tiles, tiles]}}
    light = {"texture": "light", "sampler": "smooth"}
    multi = copy.deepcopy(base)
    multi["materials"] = {
        "lit_floor": {
            "shading": "unlit",
            "textures": [tiled, light],
            "stages": [{"combine": "modulate", "args": ["texture0", "primary"]}, {"combine": "modulate", "args": ["previous", "texture1"]}],
        }
    }
    multi["objects"] = [{"mesh": floor, "material": "lit_floor"}]
    passes = copy.deepcopy(base)
    passes["materials"] = {
        "floor": {"shading": "unlit", "base_color_texture": tiled},
        "light_pass": {
            "shading": "unlit",
            "base_color_texture": light,
            "depth_compare": "less_equal",
            "blend": {"color": {"operation": "add", "src_factor": "zero", "dst_factor": "src"}, "alpha": {"operation": "add", "src_factor": "zero", "dst_factor": "one"}},
        },
    }
    passes["objects"] = [{"mesh": floor, "material": "floor"}, {"mesh": floor, "material": "light_pass"}]
    return multi, passes


def gloss_map_scene(width: int = 64, height: int = 48) -> dict:
    """diffuse × lighting + gloss map × specular: the specular highlight only where the gloss
    map (a checker) is bright."""
    sc = _base_scene(width, height)
    sc["textures"] = {
        "brick": {"file": str(TEXTURES / "brick.png")},
        "gloss": {"procedural": {"checker": {"size": [64, 64], "cell": 16, "color_a": [1.0, 1.0, 1.0, 1.0], "color_b": [0.0, 0.0, 0.0, 1.0]}}},
    }
    sc["lights"] = [{"type": "point", "position": [0.0, 0.8, 0.2], "intensity": 1.5}]
    sc["materials"] = {
        "glossy": {
            "shading": "phong",
            "specular": [1.0, 1.0, 1.0],
            "shininess": 24.0,
            "textures": [{"texture": "brick", "sampler": "tiled"}, {"texture": "gloss", "sampler": "smooth"}],
            "stages": [
                {"combine": "modulate", "args": ["texture0", "primary"]},
                {"combine": "modulate_add", "args": ["texture1", "specular", "previous"]},
            ],
        }
    }
    sc["objects"] = [{"mesh": {"plane": {"size": [2.0, 2.0]}}, "material": "glossy"}]
    return sc


# ---- Planar mirrors


def mirror_scene(method: str, width: int = 96, height: int = 72, alpha: float = 0.25) -> dict:
    """A floor mirror (a square of the floor, `alpha` of its own grey over its reflection)
    with a lit sphere, a cube standing on it, and a cube under the floor (behind the mirror:
    the clip plane keeps it out of the reflection)."""
    sc = _base_scene(width, height)
    sc["camera"] = {"eye": [0.0, 1.2, 3.0], "target": [0.0, 0.3, 0.0], "fov_y_deg": 50.0}
    sc["textures"] = {"photo": {"file": str(TEXTURES / "chelsea.png")}}
    sc["lights"] = [{"type": "directional", "direction": [-0.4, -1.0, -0.6]}, {"type": "point", "position": [1.0, 1.5, 1.5], "intensity": 0.6}]
    sc["materials"] = {
        "mirror": {"shading": "unlit", "base_color": [0.6, 0.6, 0.65, alpha], "mirror": {"method": method}},
        "red": {"shading": "phong", "diffuse": [0.8, 0.15, 0.1], "specular": [0.5, 0.5, 0.5]},
        "photo_box": {"shading": "gouraud", "base_color_texture": {"texture": "photo", "sampler": "smooth"}},
        "hidden": {"shading": "unlit", "base_color": [0.0, 1.0, 0.0, 1.0]},
    }
    sc["objects"] = [
        {"mesh": {"plane": {"size": [2.4, 2.4]}}, "material": "mirror"},
        {"mesh": {"sphere": {"radius": 0.35, "segments": 24, "rings": 12}}, "material": "red", "transform": {"translation": [-0.45, 0.35, 0.1]}},
        {"mesh": {"cube": {"size": [0.5, 0.5, 0.5]}}, "material": "photo_box", "transform": {"translation": [0.5, 0.25, -0.3], "rotation_euler_deg": [0.0, 30.0, 0.0]}},
        {"mesh": {"cube": {"size": [0.6, 0.3, 0.6]}}, "material": "hidden", "transform": {"translation": [0.0, -0.4, 0.0]}},
    ]
    return sc


# ---- Environment maps

# The walls of a colour box around the origin, by the cube face they face from inside:
# +x, −x, +y, −y, +z, −z.
WALL_COLOURS = [(1.0, 0.0, 0.0), (0.0, 1.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0)]


def _wall(axis: int, sign: float, half: float) -> list[list[float]]:
    """The four corners of the box's wall at `sign`·`half` on `axis`."""
    u, v = [a for a in range(3) if a != axis]
    corners = []
    for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        p = [0.0, 0.0, 0.0]
        p[axis], p[u], p[v] = sign * half, a * half, b * half
        corners.append(p)
    return corners


MARKER = (2.0, 1.2, 0.8)


def environment_scene(source: str, width: int = 64, height: int = 64, size: int = 64, reflectivity: float = 1.0, marker: bool = False) -> dict:
    """A mirror-finish sphere (radius 0.5) at the centre of a box of six differently coloured
    walls (half-size 3), seen by an orthographic camera from +z: its environment map, rendered
    (`dynamic`) or given as six single-colour images (`static`), is the box from the centre.
    `marker` adds a small white cube at MARKER, out of the camera's sight: only its reflection
    shows, where the face orientation puts it."""
    materials = {f"wall{i}": {"shading": "unlit", "base_color": [*c, 1.0]} for i, c in enumerate(WALL_COLOURS)}
    env_source = {"dynamic": {"size": size}}
    textures = {}
    if source == "static":
        for i, c in enumerate(WALL_COLOURS):
            textures[f"face{i}"] = {"procedural": {"checker": {"size": [size, size], "cell": size, "color_a": [*c, 1.0], "color_b": [*c, 1.0]}}}
        env_source = {"static": {"faces": [f"face{i}" for i in range(6)]}}
    materials["shiny"] = {"shading": "unlit", "base_color": [0.2, 0.2, 0.2, 1.0], "environment": {"reflectivity": reflectivity, "source": env_source}}
    objects = [{"mesh": {"quad": {"corners": _wall(i // 2, 1.0 if i % 2 == 0 else -1.0, 3.0), "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "material": f"wall{i}"} for i in range(6)]
    objects.append({"mesh": {"sphere": {"radius": 0.5, "segments": 64, "rings": 32}}, "material": "shiny"})
    if marker:
        materials["marker"] = {"shading": "unlit"}
        objects.append({"mesh": {"cube": {"size": [0.4, 0.4, 0.4]}}, "material": "marker", "transform": {"translation": list(MARKER)}})
    return {
        "output": {"width": width, "height": height},
        "camera": {"projection": "orthographic", "eye": [0.0, 0.0, 2.5], "target": [0.0, 0.0, 0.0], "ortho_height": 1.2, "near": 0.1, "far": 10.0},
        "textures": textures,
        "materials": materials,
        "objects": objects,
    }


def expected_environment(width: int, height: int, ortho_height: float = 1.2, radius: float = 0.5):
    """The analytic image of environment_scene's sphere: each pixel's view ray (−z) reflected
    at the exact sphere normal picks the wall of its dominant axis. Returns (RGB, mask of the
    pixels safely inside the sphere and away from the walls' edges in reflection)."""
    ys, xs = np.mgrid[0:height, 0:width]
    x = ((xs + 0.5) / width - 0.5) * ortho_height * width / height / radius
    y = (0.5 - (ys + 0.5) / height) * ortho_height / radius
    rr = x * x + y * y
    nz = np.sqrt(np.clip(1 - rr, 0, 1))
    n = np.stack([x, y, nz], -1)
    d = np.array([0.0, 0.0, -1.0])
    r = d - 2 * (n @ d)[..., None] * n
    a = np.abs(r)
    axis = np.argmax(a, -1)
    sign = np.take_along_axis(r, axis[..., None], -1)[..., 0] < 0
    face = 2 * axis + sign
    rgb = np.asarray(WALL_COLOURS)[face]
    srt = np.sort(a, -1)
    # Nearer the silhouette the reflected direction turns fast, and the tessellated sphere's
    # normals move the walls' edges by a pixel.
    mask = (rr < 0.6) & (srt[..., 1] < 0.8 * srt[..., 2])
    return rgb, mask


def reflection_pixel(point, width: int = 64, height: int = 64, ortho_height: float = 1.2, radius: float = 0.5) -> tuple[int, int]:
    """(row, column) where environment_scene's sphere reflects the direction of `point` seen
    from its centre: the normal halfway between that direction and the way to the camera."""
    r = np.asarray(point, float) / np.linalg.norm(point)
    n = r + np.array([0.0, 0.0, 1.0])
    n /= np.linalg.norm(n)
    col = (n[0] * radius / (ortho_height * width / height) + 0.5) * width
    row = (0.5 - n[1] * radius / ortho_height) * height
    return int(row), int(col)


# ---- Dynamic impostors


def impostor_scene(angle_deg: float = 0.0, impostor: bool = True, width: int = 96, height: int = 96, size: int = 128) -> dict:
    """A photo-textured, lit box (the object) over a floor. With `impostor` it is drawn as a
    billboard of its own image captured from the camera's position at angle 0; the camera
    then orbits by `angle_deg` about the vertical axis through the box."""
    a = np.radians(angle_deg)
    eye0 = np.array([0.0, 0.9, 2.6])
    eye = [float(eye0[0] * np.cos(a) + eye0[2] * np.sin(a)), float(eye0[1]), float(-eye0[0] * np.sin(a) + eye0[2] * np.cos(a))]
    obj = {"mesh": {"cube": {"size": [0.8, 0.6, 0.5]}}, "material": "box", "transform": {"translation": [0.0, 0.5, 0.0], "rotation_euler_deg": [0.0, 25.0, 0.0]}}
    if impostor:
        obj["impostor"] = {"size": size, "capture_eye": eye0.tolist()}
    return {
        "output": {"width": width, "height": height, "background": [0.15, 0.18, 0.25, 1.0]},
        "camera": {"eye": eye, "target": [0.0, 0.5, 0.0], "fov_y_deg": 40.0},
        "textures": {"photo": {"file": str(TEXTURES / "chelsea.png")}},
        "samplers": {"smooth": {"mag_filter": "linear", "min_filter": "linear", "lod_max_clamp": 0.0}},
        "lights": [{"type": "directional", "direction": [-0.5, -1.0, -0.7]}],
        "materials": {
            "box": {"shading": "gouraud", "base_color_texture": {"texture": "photo", "sampler": "smooth"}},
            "floor": {"shading": "phong", "diffuse": [0.5, 0.5, 0.45]},
        },
        "objects": [{"mesh": {"plane": {"size": [3.0, 3.0]}}, "material": "floor"}, obj],
    }

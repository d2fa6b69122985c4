"""Environment mapping with cube mip chains, measured: a mirror sphere reflecting six
checkerboard faces (:mod:`...oracles.environment` is its NumPy ground truth), drawn smaller and
smaller until level-0 sampling aliases, by each cube filter:

- ``level 0``: the environment without a sampler, bilinear at level 0 (no mips), as before;
- ``trilinear``: a sampler with linear filters and mips, each face's chain made on the GPU;
- ``anisotropic``: the same with ``max_anisotropy`` 16;
- the same cube as walls round the sphere, rendered every frame (``dynamic_sphere_scene``),
  at level 0 and with its chain made after the six passes;
- the same six checkerboards as a ``cube`` texture read through texgen's ``reflection_map``
  (``reflection_map_scene``): at level 0, and with ``cube_mips`` by each sampler.

Also the faces' seams: whether the driver filters across a cube's face edges (seamless cube
filtering), measured on a magnified sphere whose faces are single colours."""

from __future__ import annotations

import numpy as np

from ...oracles import environment as oracle

# Per face (+x, −x, +y, −y, +z, −z): the checker's two colours, linear and exact in 8 bits.
FACE_COLOURS = [
    ((1.0, 0.2, 0.2), (0.0, 0.0, 0.0)),
    ((0.2, 1.0, 0.2), (0.0, 0.0, 0.0)),
    ((0.2, 0.2, 1.0), (0.0, 0.0, 0.0)),
    ((1.0, 1.0, 0.2), (0.0, 0.0, 0.0)),
    ((0.2, 1.0, 1.0), (0.0, 0.0, 0.0)),
    ((1.0, 0.2, 1.0), (0.0, 0.0, 0.0)),
]

SAMPLERS = {
    "trilinear": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear"},
    "anisotropic": {"mag_filter": "linear", "min_filter": "linear", "mipmap_filter": "linear", "max_anisotropy": 16},
}
METHODS = ["level 0", *SAMPLERS]
EYE_Z = 2.5
FOV_Y = 30.0


def sphere_scene(method: str, pixels: int, face: int = 256, cells: int = 32, colours=FACE_COLOURS, mip_generation: str = "gpu") -> dict:
    """The mirror sphere (radius 0.5, about 0.78 of the height) in a `pixels`² image, reflecting
    six `face`² checkerboards of `cells`² squares, filtered by `method`."""
    cell = face // cells
    textures = {
        f"face{i}": {"procedural": {"checker": {"size": [face, face], "cell": cell, "color_a": [*a, 1.0], "color_b": [*b, 1.0]}}, "mip_generation": mip_generation}
        for i, (a, b) in enumerate(colours)
    }
    env = {"reflectivity": 1.0, "source": {"static": {"faces": [f"face{i}" for i in range(6)]}}}
    samplers = {}
    if method != "level 0":
        samplers["environment"] = SAMPLERS[method]
        env["sampler"] = "environment"
    return {
        "output": {"width": pixels, "height": pixels, "background": [0.5, 0.5, 0.5, 1.0]},
        "camera": {"eye": [0.0, 0.0, EYE_Z], "target": [0.0, 0.0, 0.0], "fov_y_deg": FOV_Y, "near": 0.1, "far": 10.0},
        "textures": textures,
        "samplers": samplers,
        "materials": {"shiny": {"shading": "unlit", "base_color": [0.2, 0.2, 0.2, 1.0], "environment": env}},
        "objects": [{"mesh": {"sphere": {"radius": 0.5, "segments": 128, "rings": 64}}, "material": "shiny"}],
    }


def write_checker_faces(folder, face: int = 256, cells: int = 32, colours=FACE_COLOURS) -> list[str]:
    """sphere_scene's six checkerboards as 8-bit PNG files in `folder` (linear values, exact in
    8 bits: read them with `srgb: false`), the `faces` of a `cube` texture."""
    from pathlib import Path

    from PIL import Image

    j, i = np.mgrid[0:face, 0:face] // (face // cells)
    even = ((i + j) % 2 == 0)[..., None]
    paths = []
    for k, (a, b) in enumerate(colours):
        path = Path(folder) / f"checker_face{k}.png"
        rgb = np.where(even, np.asarray(a), np.asarray(b))
        Image.fromarray(np.rint(rgb * 255).astype(np.uint8)).save(path)
        paths.append(str(path))
    return paths


# Texgen's cube read at level 0 (the texture without `cube_mips`): bilinear, as the environment's.
LEVEL_0 = {"mag_filter": "linear", "min_filter": "linear"}


def reflection_map_scene(method: str, pixels: int, faces: list[str]) -> dict:
    """sphere_scene's mirror sphere drawn by texgen instead of the environment material: an
    unlit sphere whose base texture is a `cube` texture of the six checkerboard files `faces`
    (write_checker_faces) read through `reflection_map` coordinates, so the same ground truth
    holds. `level 0`: the cube without `cube_mips`; the others with it and `method`'s sampler."""
    sc = sphere_scene("level 0", pixels)
    sky = {"cube": {"faces": list(faces)}, "srgb": False}
    if method != "level 0":
        sky["cube_mips"] = True
    sc["textures"] = {"sky": sky}
    sc["samplers"] = {"s": SAMPLERS.get(method, LEVEL_0)}
    sc["materials"] = {"shiny": {"shading": "unlit", "base_color_texture": {
        "texture": "sky", "sampler": "s", "coordinates": {"type": "reflection_map"}}}}
    return sc


# Each face's signed (major, sc, tc) axes: WebGPU's face selection (oracle._SC_TC).
def _face_axes(face: int):
    major = np.zeros(3)
    major[face // 2] = 1.0 if face % 2 == 0 else -1.0
    (si, ss), (ti, ts) = oracle._SC_TC[face]
    sc, tc = np.zeros(3), np.zeros(3)
    sc[si], tc[ti] = ss, ts
    return major, sc, tc


def dynamic_sphere_scene(method: str, pixels: int, face: int = 256, cells: int = 32) -> dict:
    """sphere_scene's checkerboards as the walls of a box (half-size 3) round the sphere, its
    cube rendered every frame (`dynamic`, `face`² faces): each wall is laid out as its cube face
    sees it from the centre, read nearest at level 0, so the six passes draw the static scene's
    faces texel for texel and the same ground truth holds."""
    sc = sphere_scene(method, pixels, face=face, cells=cells)
    env = sc["materials"]["shiny"]["environment"]
    env["source"] = {"dynamic": {"size": face}}
    sc["samplers"]["walls"] = {"lod_max_clamp": 0.0}
    for i in range(6):
        major, s_axis, t_axis = _face_axes(i)
        corners = [(3 * (major + (2 * u - 1) * s_axis + (2 * v - 1) * t_axis)).tolist() for u, v in ((0, 0), (1, 0), (1, 1), (0, 1))]
        sc["materials"][f"wall{i}"] = {"shading": "unlit", "base_color_texture": {"texture": f"face{i}", "sampler": "walls"}}
        sc["objects"].append({"mesh": {"quad": {"corners": corners, "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "material": f"wall{i}"})
    return sc


def ground_truth(pixels: int, cells: int = 32, k: int = 16, colours=FACE_COLOURS):
    """The sphere_scene image's ground truth and the mask of the pixels scored: wholly on the
    sphere, where the view ray meets it at a cosine above 0.45 (nearer the silhouette the
    tessellated sphere's normals stray from the exact ones faster than any filter's error)."""
    rgb, inside, cos = oracle.mirror_sphere(oracle.checker_faces(colours, cells), pixels, pixels, EYE_Z, FOV_Y, k=k)
    return rgb, inside & (cos > 0.45)


def rmse(linear: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    """Root mean square error in linear light over the masked pixels."""
    return float(np.sqrt(np.mean((linear[..., :3][mask] - truth[mask]) ** 2)))


def texels_per_pixel(pixels: int, face: int = 256) -> float:
    """The minification at the sphere's centre: a pixel there spans tan(fov/2)·2/pixels radians
    of view direction and, the reflection turning twice as fast as the normal on a sphere seen
    from 5 radii, about 2·(1 + eye distance / radius)/… — measured here by finite differences of
    the exact reflection, in texels of a `face`² face at its centre (a face spans 2 units at
    distance 1)."""
    t = np.tan(np.radians(FOV_Y) / 2)
    step = 2 * t / pixels
    eye = np.array([0.0, 0.0, EYE_Z])

    def reflect(x):
        d = np.array([x, 0.0, -1.0])
        d /= np.linalg.norm(d)
        b = d @ eye
        dist = -b - np.sqrt(b * b - (eye @ eye - 0.25))
        n = (eye + dist * d) / 0.5
        r = d - 2 * (d @ n) * n
        return r[0] / abs(r[2])

    return float((reflect(step / 2) - reflect(-step / 2)) * face / 2)


# Single-colour faces for the seam measurement (no two alike, so a mixed pixel shows).
SEAM_COLOURS = [(c, c) for c, _ in FACE_COLOURS]


def seam_scene(pixels: int = 256, face: int = 4) -> dict:
    """A sphere filling the image reflecting six single-colour `face`² faces, bilinear at level 0:
    magnified ~pixels/face times, so that a face edge crossed by the reflection is many pixels long."""
    return sphere_scene("level 0", pixels, face=face, cells=1, colours=SEAM_COLOURS)


def seam_mixing(linear: np.ndarray, pixels: int) -> dict:
    """Pixels on the sphere whose colour is a blend of two faces' (none of the six within 2/255)
    against those that are one face's: a driver that filters across face edges blends a band
    about a texel wide along every edge, one that clamps to the face leaves a hard step."""
    rgb, mask = ground_truth(pixels, cells=1, k=1, colours=SEAM_COLOURS)
    colours = np.asarray([c for c, _ in SEAM_COLOURS])
    px = linear[..., :3][mask]
    nearest = np.min(np.max(np.abs(px[:, None, :] - colours[None]), -1), -1)
    mixed = nearest > 2.0 / 255
    return {"pixels": int(mask.sum()), "mixed_pixels": int(mixed.sum()), "mixed_fraction": float(mixed.mean()), "max_from_a_face": float(nearest.max())}

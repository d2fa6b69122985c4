"""The environment-mapping oracle (py_harness/oracles/environment.py) on tiny inputs against
independent computations: the cube face selection written out one direction at a time from
Vulkan's table, the checkerboard's squares by hand, and the mirror sphere traced ray by ray in
plain Python. Milliseconds each, so that mutation testing (docs/mutation-testing.md) can run
them per mutant; no test here renders."""

from __future__ import annotations

import math

import numpy as np
import pytest

from py_harness.oracles import environment as env

# Vulkan's "cube map face selection" table: major axis → (face, sc, tc) as functions of (x, y, z).
VULKAN_FACES = [
    (lambda x, y, z: x, 0, lambda x, y, z: -z, lambda x, y, z: -y),
    (lambda x, y, z: -x, 1, lambda x, y, z: z, lambda x, y, z: -y),
    (lambda x, y, z: y, 2, lambda x, y, z: x, lambda x, y, z: z),
    (lambda x, y, z: -y, 3, lambda x, y, z: x, lambda x, y, z: -z),
    (lambda x, y, z: z, 4, lambda x, y, z: x, lambda x, y, z: -y),
    (lambda x, y, z: -z, 5, lambda x, y, z: -x, lambda x, y, z: -y),
]


def face_uv(x: float, y: float, z: float) -> tuple[int, float, float]:
    """The face whose axis has the largest component (in the table's order on ties) and
    (sc / |ma| + 1) / 2, (tc / |ma| + 1) / 2."""
    m = max(abs(x), abs(y), abs(z))
    for ma, face, sc, tc in VULKAN_FACES:
        if ma(x, y, z) == m:
            return face, (sc(x, y, z) / m + 1) / 2, (tc(x, y, z) / m + 1) / 2
    raise AssertionError("no face")


def test_cube_lookup_matches_the_vulkan_table_on_every_face():
    rng = np.random.default_rng(5)
    r = rng.normal(size=(400, 3))
    face, u, v = env.cube_lookup(r)
    want = np.array([face_uv(*map(float, d)) for d in r])
    np.testing.assert_array_equal(face, want[:, 0].astype(int))
    np.testing.assert_allclose(u, want[:, 1], atol=1e-12)
    np.testing.assert_allclose(v, want[:, 2], atol=1e-12)
    assert set(face.tolist()) == set(range(6))
    assert u.shape == v.shape == face.shape == (400,)


def test_cube_lookup_of_the_axes_and_a_hand_computed_direction():
    axes = np.array([[2.0, 0, 0], [-1, 0, 0], [0, 3, 0], [0, -1, 0], [0, 0, 1], [0, 0, -5]])
    face, u, v = env.cube_lookup(axes)
    np.testing.assert_array_equal(face, range(6))
    np.testing.assert_allclose(u, 0.5)
    np.testing.assert_allclose(v, 0.5)
    # +x face: sc = −z = 0.25, tc = −y = −0.5 over |ma| = 1
    face, u, v = env.cube_lookup(np.array([[1.0, 0.5, -0.25], [0.5, -2.0, 1.0]]))
    np.testing.assert_array_equal(face, [0, 3])
    np.testing.assert_allclose(u, [0.625, 0.625])  # −y: sc = +x = 0.5 over 2
    np.testing.assert_allclose(v, [0.25, 0.25])  # −y: tc = −z = −1 over 2
    # an image of directions keeps its shape
    face, u, v = env.cube_lookup(np.ones((2, 3, 3)) * [0.1, 0.2, -0.9])
    assert face.shape == u.shape == v.shape == (2, 3)
    np.testing.assert_array_equal(face, 5)


def test_checker_faces_colour_each_face_by_square():
    colours = [((f, 0.0, 0.0), (0.0, f, 1.0)) for f in range(6)]
    look = env.checker_faces(colours, 4)
    # the top-left square is colour a, its right and lower neighbours colour b, the diagonal a
    face = np.array([2, 2, 2, 2, 5, 5, 3])
    u = np.array([0.1, 0.3, 0.1, 0.3, 0.99, 1.0, 0.0])
    v = np.array([0.1, 0.1, 0.3, 0.3, 0.99, 1.0, 0.76])
    got = look(face, u, v)
    np.testing.assert_array_equal(got, [[2, 0, 0], [0, 2, 1], [0, 2, 1], [2, 0, 0], [5, 0, 0], [5, 0, 0], [0, 3, 1]])
    assert got.dtype == np.float64
    ints = env.checker_faces([((1, 0, 0), (0, 1, 0))] * 6, 2)(np.array([0]), np.array([0.1]), np.array([0.1]))
    assert ints.dtype == np.float64  # integer colours are linear RGB floats too
    np.testing.assert_array_equal(env.checker_faces(colours, 1)(np.array([4]), np.array([0.9]), np.array([0.9])),
                                  [[4, 0, 0]])  # one square: colour a everywhere


def _trace(px: float, py: float, width: int, height: int, eye_z: float, fov_y_deg: float, radius: float):
    """One ray through (px, py) in pixels: (hit, reflected direction, cos of the ray to the normal)."""
    t = math.tan(math.radians(fov_y_deg) / 2)
    d = np.array([(px / width * 2 - 1) * t * width / height, (1 - py / height * 2) * t, -1.0])
    d /= np.linalg.norm(d)
    e = np.array([0.0, 0.0, eye_z])
    # |e + s d|² = R²: s² + 2 (e·d) s + |e|² − R² = 0, the nearer root
    b, c = e @ d, e @ e - radius**2
    disc = b * b - c
    if disc <= 0:
        return False, None, None
    s = -b - math.sqrt(disc)
    n = (e + s * d) / radius
    return True, d - 2 * (d @ n) * n, -(d @ n)


@pytest.mark.filterwarnings("error")  # the rays that miss the sphere raise no warning
def test_mirror_sphere_means_the_reflected_lookups_of_each_pixels_rays():
    w, h, eye_z, fov, radius = 6, 4, 2.0, 40.0, 0.6

    def as_colour(face, u, v):  # the lookup itself as the colour: the mean of (face, u, v)
        return np.stack([face.astype(float), u, v], -1)

    for k in (1, 2):
        rgb, inside, cos = env.mirror_sphere(as_colour, w, h, eye_z, fov, radius=radius, k=k)
        assert rgb.shape == (h, w, 3) and inside.shape == (h, w) and cos.shape == (h, w)
        for y in range(h):
            for x in range(w):
                offs = [(x + (a + 0.5) / k, y + (b + 0.5) / k) for b in range(k) for a in range(k)]
                rays = [_trace(px, py, w, h, eye_z, fov, radius) for px, py in offs]
                assert inside[y, x] == all(hit for hit, _, _ in rays)
                hit, _, c = _trace(x + 0.5, y + 0.5, w, h, eye_z, fov, radius)
                if hit:
                    assert abs(cos[y, x] - c) < 1e-12
                if inside[y, x]:
                    want = np.mean([face_uv(*r) for _, r, _ in rays], axis=0)
                    np.testing.assert_allclose(rgb[y, x], want, atol=1e-12)
        assert 0 < inside.sum() < w * h


def test_mirror_sphere_centre_reflects_straight_back_and_the_defaults():
    # an odd image: the centre pixel's central ray meets the sphere head on (cos 1) and comes
    # straight back along +z, the +z face's centre
    rgb, inside, cos = env.mirror_sphere(lambda f, u, v: np.stack([f.astype(float), u, v], -1), 3, 3, 3.0, 30.0, k=1)
    assert abs(cos[1, 1] - 1.0) < 1e-12
    np.testing.assert_allclose(rgb[1, 1], [4, 0.5, 0.5], atol=1e-12)
    assert inside[1, 1] and not inside[0, 0]
    # the default radius: a pixel whose rays all hit a sphere of 0.5 but not one of 0.3
    _, inside_small, _ = env.mirror_sphere(lambda f, u, v: np.zeros(f.shape + (3,)), 9, 9, 3.0, 30.0, radius=0.3, k=2)
    _, inside_default, _ = env.mirror_sphere(lambda f, u, v: np.zeros(f.shape + (3,)), 9, 9, 3.0, 30.0, k=2)
    assert inside_default.sum() > inside_small.sum() > 0
    # the silhouette on 16 × 16 strata: a pixel is in the mask when every one of its rays hits
    _, inside16, _ = env.mirror_sphere(lambda f, u, v: np.zeros(f.shape + (3,)), 5, 5, 3.0, 30.0, k=16)
    assert 0 < inside16.sum() < 25
    for y in range(5):
        for x in range(5):
            want = all(_trace(x + (a + 0.5) / 16, y + (b + 0.5) / 16, 5, 5, 3.0, 30.0, 0.5)[0]
                       for a in range(16) for b in range(16))
            assert inside16[y, x] == want
    # and 16 × 16 is the default
    checker = env.checker_faces([((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))] * 6, 8)
    default = env.mirror_sphere(checker, 5, 5, 3.0, 30.0)[0]
    np.testing.assert_array_equal(default, env.mirror_sphere(checker, 5, 5, 3.0, 30.0, k=16)[0])
    assert not np.array_equal(default, env.mirror_sphere(checker, 5, 5, 3.0, 30.0, k=15)[0])

"""The closed-form oracle (py_harness/oracles/analytic.py) on tiny inputs, each part against an
independent computation: the definition written out point by point, a hand-computed value, or
another route to the same quantity (a ray's hit projected back, a rotation built from
Rodrigues' formula). Milliseconds each, so that mutation testing (docs/mutation-testing.md) can
run them per mutant; no test here renders."""

from __future__ import annotations

import math

import numpy as np
import pytest

from py_harness.oracles import analytic as an

MODES = ["repeat", "mirror_repeat", "clamp_to_edge", "clamp_to_border"]


# --------------------------------------------------------------------------- vectors, camera


def test_normalize_gives_unit_vectors_along_the_axis_and_leaves_zero_alone():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0], [1.0, -2.0, 2.0]])
    n = an.normalize(v)
    np.testing.assert_allclose(n, [[0.6, 0.8, 0.0], [0, 0, 0], [1 / 3, -2 / 3, 2 / 3]], atol=1e-15)
    cols = an.normalize(v.T, axis=0)  # the vectors as columns
    np.testing.assert_allclose(cols, n.T, atol=1e-15)
    assert an.normalize([1, 1]).dtype == np.float64  # integer input is not truncated
    np.testing.assert_allclose(an.normalize([1, 1]), [2**-0.5, 2**-0.5])


def test_camera_from_scene_reads_every_field_and_the_documented_defaults():
    c = an.Camera.from_scene({"camera": {"eye": [1, 2, 3], "target": [0, 0, -1]}})
    np.testing.assert_array_equal(c.eye, [1, 2, 3])
    np.testing.assert_array_equal(c.target, [0, 0, -1])
    np.testing.assert_array_equal(c.up, [0, 1, 0])
    assert (c.projection, c.fov_y_deg, c.ortho_height, c.near, c.far) == ("perspective", 60.0, 2.0, 0.1, 100.0)
    assert c.eye.dtype == c.target.dtype == c.up.dtype == np.float64  # integer lists become floats
    c = an.Camera.from_scene({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [1, 0, 0],
                                         "projection": "orthographic", "fov_y_deg": 35, "ortho_height": 3,
                                         "near": 0.5, "far": 7}})
    np.testing.assert_array_equal(c.up, [1, 0, 0])
    assert (c.projection, c.fov_y_deg, c.ortho_height, c.near, c.far) == ("orthographic", 35.0, 3.0, 0.5, 7.0)
    assert all(isinstance(x, float) for x in (c.fov_y_deg, c.ortho_height, c.near, c.far))


def test_basis_is_right_handed_and_orthonormal_with_up_in_the_view_plane():
    c = an.Camera(eye=np.array([0.0, 0.0, 5.0]), target=np.zeros(3), up=np.array([0.0, 2.0, 0.0]))
    r, u, f = c.basis()
    np.testing.assert_allclose(np.stack([r, u, f]), [[1, 0, 0], [0, 1, 0], [0, 0, -1]], atol=1e-15)
    c = an.Camera(eye=np.array([1.0, 2.0, 3.0]), target=np.array([-1.0, 0.5, -2.0]), up=np.array([0.2, 1.0, 0.1]))
    r, u, f = c.basis()
    np.testing.assert_allclose(f, (c.target - c.eye) / np.linalg.norm(c.target - c.eye), atol=1e-15)
    np.testing.assert_allclose(np.stack([r, u, f]) @ np.stack([r, u, f]).T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(r, u), -f, atol=1e-12)  # x right, y up, looking down −z
    assert abs(r @ c.up) < 1e-12 and u @ c.up > 0  # up projected into the view plane, not flipped


def test_ndc_of_pixel_centres_goes_right_and_up():
    c = an.Camera(eye=np.zeros(3), target=np.array([0.0, 0, -1]), up=np.array([0.0, 1, 0]))
    nx, ny = c.ndc_of_pixels(4, 2)
    np.testing.assert_allclose(nx, [[-0.75, -0.25, 0.25, 0.75]] * 2)
    np.testing.assert_allclose(ny, [[0.5] * 4, [-0.5] * 4])
    nx, ny = c.ndc_of_pixels(4, 2, xs=np.array([0, 4]), ys=np.array([2, 0]))  # the corners themselves
    np.testing.assert_allclose(nx, [-1, 1])
    np.testing.assert_allclose(ny, [-1, 1])


def _camera(projection="perspective", **kw):
    return an.Camera(eye=np.array([0.3, 1.5, 2.0]), target=np.array([0, 0, -0.5]), up=np.array([0, 1, 0]),
                     projection=projection, fov_y_deg=50, **kw)


def test_camera_rays_hit_what_project_maps_back():
    cam = _camera()
    o, d = cam.rays(40, 30)
    p, t = an.intersect_plane(o, d, [0, 0, 0], [0, 1, 0])
    px, _ = cam.project(p[np.isfinite(t)], 40, 30)
    ys, xs = np.mgrid[0:30, 0:40] + 0.5
    np.testing.assert_allclose(px, np.stack([xs, ys], -1)[np.isfinite(t)], atol=1e-9)
    cam.projection = "orthographic"
    o, d = cam.rays(40, 30)
    px, _ = cam.project(o + 3 * d, 40, 30)
    np.testing.assert_allclose(px.reshape(30, 40, 2), np.stack([xs, ys], -1), atol=1e-9)


def test_perspective_rays_span_the_field_of_view_and_aspect():
    cam = an.Camera(eye=np.array([1.0, 2.0, 3.0]), target=np.array([1.0, 2.0, 0.0]), up=np.array([0.0, 1, 0]),
                    fov_y_deg=90.0)
    # the edges' midpoints and a corner of a 4×2 image: tan(45°) = 1, aspect 2
    o, d = cam.rays(4, 2, xs=np.array([2.0, 2.0, 4.0, 0.0]), ys=np.array([0.0, 2.0, 1.0, 0.0]))
    expected = np.array([[0, 1, -1], [0, -1, -1], [2, 0, -1], [-2, 1, -1]], float)
    np.testing.assert_allclose(d, expected / np.linalg.norm(expected, axis=-1, keepdims=True), atol=1e-12)
    np.testing.assert_allclose(o, np.broadcast_to([1.0, 2.0, 3.0], (4, 3)))
    o, d = cam.rays(4, 2)
    assert o.shape == d.shape == (2, 4, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0)


def test_orthographic_rays_are_parallel_and_cover_the_ortho_height():
    cam = an.Camera(eye=np.array([1.0, 2.0, 3.0]), target=np.array([1.0, 2.0, 0.0]), up=np.array([0.0, 1, 0]),
                    projection="orthographic", ortho_height=4.0)
    o, d = cam.rays(4, 2, xs=np.array([2.0, 4.0, 0.0]), ys=np.array([0.0, 1.0, 2.0]))
    np.testing.assert_allclose(o, [[1, 4, 3], [5, 2, 3], [-3, 0, 3]], atol=1e-12)  # half height 2, half width 4
    np.testing.assert_allclose(d, np.broadcast_to([0.0, 0, -1], (3, 3)))


def test_project_gives_pixels_and_view_depth_of_known_points():
    cam = an.Camera(eye=np.array([0.0, 0, 2]), target=np.zeros(3), up=np.array([0.0, 1, 0]), fov_y_deg=90.0)
    # at depth 2 the view is 4 high and 8 wide (4×2 pixels): (2, 1) is a quarter up, three quarters right
    px, z = cam.project(np.array([[0.0, 0, 0], [2.0, 1.0, 0.0], [0, 0, -2]]), 4, 2)
    np.testing.assert_allclose(px, [[2, 1], [3, 0.5], [2, 1]], atol=1e-12)
    np.testing.assert_allclose(z, [2, 2, 4])
    cam.projection, cam.ortho_height = "orthographic", 4.0
    px, z = cam.project(np.array([[2.0, 1.0, 0.0], [2.0, 1.0, -5.0]]), 4, 2)
    np.testing.assert_allclose(px, [[3, 0.5], [3, 0.5]], atol=1e-12)  # half width 4, half height 2
    np.testing.assert_allclose(z, [2, 7])


# --------------------------------------------------------------------------- geometry


@pytest.mark.filterwarnings("error")  # parallel rays are NaN silently
def test_intersect_plane_hits_in_front_only():
    o = np.array([[0.0, 2, 0], [0, 2, 0], [0, 2, 0], [0, 0, 0]])
    d = np.array([[0.0, -1, 0], [0, 1, 0], [1, 0, 0], [0.6, -0.8, 0]])
    p, t = an.intersect_plane(o, d, [0, 0.5, 0], [0, 2, 0])
    np.testing.assert_allclose(t[:1], [1.5])
    np.testing.assert_allclose(p[0], [0, 0.5, 0])
    assert np.isnan(t[1:]).all()  # behind, parallel, behind (from below the plane, going down)
    p, t = an.intersect_plane(np.array([[1.0, 3, 0]]), np.array([[0.6, -0.8, 0]]), [5, 1, 7], [0, 1, 0])
    np.testing.assert_allclose(t, [2.5])
    np.testing.assert_allclose(p, [[2.5, 1, 0]])
    _, t = an.intersect_plane(np.array([[0.0, 1, 0]]), np.array([[0.0, -1, 0]]), [0, 1, 0], [0, 1, 0])
    assert np.isnan(t).all()  # t = 0: the origin on the plane is no hit
    _, t = an.intersect_plane(np.array([[0.0, 1, 0]]), np.array([[1.0, -1e-11, 0]]), [0, 0, 0], [0, 1, 0])
    np.testing.assert_allclose(t, [1e11])  # nearly parallel but not within 1e-12
    p, t = an.intersect_plane(np.array([[0.0, 0.25, 0]]), np.array([[0.0, -1, 0]]), [0, 0, 0], [0, 1, 0])
    np.testing.assert_allclose(t, [0.25])  # a hit nearer than one unit
    _, t = an.intersect_plane(np.zeros((1, 3)), np.array([[1.0, 0, 0]]), [0, 0, 0], [0, 1, 0])
    assert np.isnan(t).all()  # parallel in the plane itself: 0 / 0


@pytest.mark.filterwarnings("error")  # misses are NaN silently
def test_intersect_sphere_nearest_hit_in_front():
    o = np.array([[0.0, 0, 5], [0, 0, 5], [0, 1, 5], [0, 2, 5], [0, 0, 0], [0, 0, -5]])
    d = np.array([[0.0, 0, -1], [0, 0, 1], [0, 0, -1], [0, 0, -1], [0, 0, -1], [0, 0, -1]])
    p, t = an.intersect_sphere(o, d, [0, 0, 0], 1.0)
    np.testing.assert_allclose(t[:3], [4, np.nan, 5], atol=1e-12)  # front, away, tangent
    np.testing.assert_allclose(p[0], [0, 0, 1])
    np.testing.assert_allclose(p[2], [0, 1, 0])
    assert np.isnan(t[3:]).all()  # miss, inside, behind
    p, t = an.intersect_sphere(np.array([[3.0, 4, 0]]), np.array([[0.0, 0, -1]]), [3, 4, -10], 2.0)
    np.testing.assert_allclose(t, [8.0])
    np.testing.assert_allclose(p, [[3, 4, -8]])
    d = np.array([[0.6, 0.0, -0.8]])
    _, t = an.intersect_sphere(np.array([[0.0, 0, 5]]), d, [0, 0, 0], 2.0)
    # |o + t d|² = r²: t² − 8t + 25 − r² = 0; r = 2: no root (16 − 21 < 0); r = 4: t = 4 − √7
    assert np.isnan(t).all()
    _, t = an.intersect_sphere(np.array([[0.0, 0, 5]]), d, [0, 0, 0], 4.0)
    np.testing.assert_allclose(t, [4 - math.sqrt(7)])
    # a hit nearer than one unit; an origin on the sphere going in is no hit (t = 0)
    _, t = an.intersect_sphere(np.array([[0.0, 0, 1.5], [0, 0, 1]]), np.array([[0.0, 0, -1], [0, 0, -1]]), [0, 0, 0], 1.0)
    np.testing.assert_allclose(t, [0.5, np.nan])
    # an image of rays (H×W×3) gives an image of hits
    o = np.broadcast_to([0.0, 0, 5], (2, 3, 3))
    d = an.normalize(np.stack([*np.meshgrid(np.linspace(-0.3, 0.3, 3), np.linspace(-0.1, 0.1, 2)), -np.ones((2, 3))], -1))
    p, t = an.intersect_sphere(o, d, [0, 0, 0], 1.0)
    p1, t1 = an.intersect_sphere(o.reshape(-1, 3), d.reshape(-1, 3), [0, 0, 0], 1.0)
    assert t.shape == (2, 3) and np.isfinite(t).sum() == 2  # the middle column hits, the sides miss
    np.testing.assert_array_equal(t.ravel(), t1)
    np.testing.assert_allclose(np.linalg.norm(p[np.isfinite(t)], axis=-1), 1.0)


def test_barycentric_recovers_the_weights_of_a_combination():
    rng = np.random.default_rng(1)
    a, b, c = rng.normal(size=(3, 3))
    w = rng.dirichlet([1, 1, 1], size=7) * 1.6 - 0.2  # inside and outside
    w[:, 0] = 1 - w[:, 1] - w[:, 2]
    p = w @ np.stack([a, b, c])
    np.testing.assert_allclose(an.barycentric(p, a, b, c), w, atol=1e-12)
    np.testing.assert_allclose(an.barycentric(np.array([0.25, 0.5]), [0, 0], [1, 0], [0, 1]), [0.25, 0.25, 0.5])


def test_quad_triangles_are_the_documented_pair():
    assert an.quad_triangles() == [(0, 1, 2), (0, 2, 3)]


def test_locate_in_triangles_first_triangle_wins_and_misses_are_marked():
    verts = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    p = np.array([[0.8, 0.2, 0], [0.2, 0.8, 0], [0.5, 0.5, 0], [1.5, 0.5, 0], [-1e-10, 0.5, 0], [-1e-8, 0.5, 0]])
    idx, bary = an.locate_in_triangles(p, verts, an.quad_triangles())
    np.testing.assert_array_equal(idx, [0, 1, 0, -1, 1, -1])  # the diagonal to the first; within eps
    np.testing.assert_allclose(bary[0], [0.2, 0.6, 0.2], atol=1e-12)
    np.testing.assert_allclose(bary[1], [0.2, 0.2, 0.6], atol=1e-12)  # (0, 2, 3): 0.2·v0 + 0.2·v2 + 0.6·v3
    np.testing.assert_allclose(bary[2], [0.5, 0.0, 0.5], atol=1e-12)
    assert np.isnan(bary[3]).all() and np.isnan(bary[5]).all()
    assert idx.dtype == np.int64
    idx, _ = an.locate_in_triangles(p[:1], verts, an.quad_triangles(), eps=0.0)
    np.testing.assert_array_equal(idx, [0])
    idx, _ = an.locate_in_triangles(np.array([[-1e-8, 0.5, 0]]), verts, an.quad_triangles(), eps=1e-7)
    np.testing.assert_array_equal(idx, [1])
    idx, bary = an.locate_in_triangles(np.array([[0.5, 0.0, 0]]), verts, an.quad_triangles(), eps=0.0)
    np.testing.assert_array_equal(idx, [0])  # exactly on an outer edge is inside
    np.testing.assert_array_equal(bary, [[0.5, 0.5, 0.0]])
    # an image of points (H×W×3): an image of indices and barycentrics
    idx, bary = an.locate_in_triangles(p[:4].reshape(2, 2, 3), verts, an.quad_triangles())
    assert idx.shape == (2, 2) and bary.shape == (2, 2, 3)
    np.testing.assert_array_equal(idx, [[0, 1], [0, -1]])


def test_plane_grid_vertices_uvs_and_both_diagonals():
    verts, uvs, tris = an.plane_grid([2.0, 4.0], 2)
    assert verts.shape == (9, 3) and uvs.shape == (9, 2) and uvs.dtype == np.float64
    # vertex i·3 + j at x = −1 + i, z = −2 + 2j, uv (i/2, j/2)
    for i in range(3):
        for j in range(3):
            np.testing.assert_allclose(verts[i * 3 + j], [-1 + i, 0, -2 + 2 * j])
            np.testing.assert_allclose(uvs[i * 3 + j], [i / 2, j / 2])
    assert tris[:2] == [(0, 1, 4), (0, 4, 3)] and len(tris) == 8
    assert tris[2:4] == [(1, 2, 5), (1, 5, 4)]  # cell (0, 1)
    assert tris[4:6] == [(3, 4, 7), (3, 7, 6)]  # cell (1, 0)
    _, _, tris13 = an.plane_grid([2.0, 4.0], 2, diagonal="13")
    assert tris13[:2] == [(0, 1, 3), (1, 4, 3)] and len(tris13) == 8
    # either split tiles the plane: the triangles' areas add up to 2 × 4
    for t in (tris, tris13):
        area = sum(np.linalg.norm(np.cross(verts[b] - verts[a], verts[c] - verts[a])) / 2 for a, b, c in t)
        assert area == pytest.approx(8.0)
    verts, _, _ = an.plane_grid([3, 1], 1)
    np.testing.assert_allclose(verts, [[-1.5, 0, -0.5], [-1.5, 0, 0.5], [1.5, 0, -0.5], [1.5, 0, 0.5]])


def _rodrigues(axis, deg) -> np.ndarray:
    k = np.asarray(axis, float)
    k = k / np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = math.radians(deg)
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K


def test_euler_matrix_is_z_after_y_after_x():
    for deg in ([30, 0, 0], [0, 40, 0], [0, 0, 50], [30, -40, 75]):
        expected = _rodrigues([0, 0, 1], deg[2]) @ _rodrigues([0, 1, 0], deg[1]) @ _rodrigues([1, 0, 0], deg[0])
        np.testing.assert_allclose(an.euler_matrix(deg), expected, atol=1e-12)
    np.testing.assert_allclose(an.euler_matrix([90, 0, 0]) @ [0, 1, 0], [0, 0, 1], atol=1e-12)  # y → z


# --------------------------------------------------------------------------- light model


def test_light_terms_directional_phong_by_hand():
    P = np.array([[0.0, 0, 0]])
    N = np.array([[0.0, 2, 0]])  # normalised inside
    mat = {"ambient": [0.1, 0.2, 0.3], "diffuse": [0.5, 0.6, 0.7], "specular": [0.4, 0.4, 0.4], "shininess": 4}
    # light from (1, 1, 0)/√2: N·L = 1/√2; R = 2(N·L)N − L = (−1, 1, 0)/√2; eye at (−1, 1, 0): R·V = 1
    light = {"type": "directional", "direction": [-1, -1, 0], "color": [1.0, 0.5, 0.25], "intensity": 2.0}
    ad, sp, ndl = an.light_terms(P, N, [-3, 3, 0], [light], mat, ambient_light=(0.5, 1.0, 2.0))
    lc = np.array([2.0, 1.0, 0.5])
    np.testing.assert_allclose(ad[0], np.array([0.05, 0.2, 0.6]) + np.array([0.5, 0.6, 0.7]) * lc / math.sqrt(2))
    np.testing.assert_allclose(sp[0], 0.4 * lc)
    np.testing.assert_allclose(ndl, [1 / math.sqrt(2)])
    # the eye 45° off the reflection: R·V = cos 45°, to the 4th power a quarter
    _, sp, _ = an.light_terms(P, N, [0, 5, 0], [light], mat)
    np.testing.assert_allclose(sp[0], 0.4 * lc * 0.25)
    # the eye below the reflection's plane: R·V < 0 gives no highlight, whatever the power
    _, sp, _ = an.light_terms(P, N, [3, -1, 0], [light], {**mat, "shininess": 2})
    np.testing.assert_allclose(sp[0], 0.0)


def test_light_terms_defaults_and_a_light_from_behind():
    P, N = np.array([[0.0, 0, 0]]), np.array([[0.0, 1, 0]])
    ad, sp, ndl = an.light_terms(P, N, [0, 1, 0], [{"type": "directional", "direction": [0, -1, 0]}], {})
    np.testing.assert_allclose(ad[0], [0.9, 0.9, 0.9])  # ambient 0.1 × white + diffuse 0.8 × N·L 1 × white
    np.testing.assert_allclose(sp[0], 0.0)  # specular black by default
    np.testing.assert_allclose(ndl, [1.0])
    mat = {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [1, 1, 1]}
    ad, sp, ndl = an.light_terms(P, N, [0, 1, 0], [{"type": "directional", "direction": [0, 1, 0]}], mat)
    np.testing.assert_allclose(ad[0], 0.0)  # from below: no diffuse
    np.testing.assert_allclose(ndl, [-1.0])
    # R = −(0, 1, 0) − (0, −1, 0)·… : reflect(−L, N) with L = −N is −N, away from the eye
    np.testing.assert_allclose(sp[0], 0.0)
    # default shininess 32: the eye 60° off the reflection gives 0.5³²
    mat = {"ambient": [0, 0, 0], "diffuse": [0, 0, 0], "specular": [1, 1, 1]}
    _, sp, _ = an.light_terms(P, N, [math.sin(math.radians(60)), 0.5, 0], [{"type": "directional", "direction": [0, -1, 0]}], mat)
    np.testing.assert_allclose(sp[0], 0.5**32, rtol=1e-9)
    _, _, ndl = an.light_terms(P, N, [0, 1, 0], [], mat)
    assert np.isinf(ndl).all() and (ndl > 0).all()  # no light: the minimum over none


def test_light_terms_point_light_attenuation_and_the_minimum_over_lights():
    P = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    N = np.array([[0.0, 1, 0], [0.0, 1, 0]])
    mat = {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]}
    point = {"type": "point", "position": [0, 2, 0], "attenuation": [1.0, 0.5, 0.25]}
    ad, _, ndl = an.light_terms(P, N, [0, 5, 0], [point], mat)
    # P0: distance 2, N·L 1, factor 1 / (1 + 1 + 1); P1: distance √5, N·L 2/√5
    d1 = math.sqrt(5)
    np.testing.assert_allclose(ad[:, 0], [1 / 3, (2 / d1) / (1 + 0.5 * d1 + 0.25 * 5)])
    np.testing.assert_allclose(ndl, [1, 2 / d1])
    ad, _, _ = an.light_terms(P, N, [0, 5, 0], [{"type": "point", "position": [0, 2, 0]}], mat)
    np.testing.assert_allclose(ad[:, 0], [1, 2 / d1])  # no attenuation by default
    both = [point, {"type": "directional", "direction": [1, -1, 0]}]
    ad, _, ndl = an.light_terms(P, N, [0, 5, 0], both, mat)
    np.testing.assert_allclose(ndl, [1 / math.sqrt(2), 1 / math.sqrt(2)])
    np.testing.assert_allclose(ad[:, 0], [1 / 3 + 1 / math.sqrt(2), (2 / d1) / (1 + 0.5 * d1 + 0.25 * 5) + 1 / math.sqrt(2)])


def test_light_terms_spot_cone_and_exponent():
    P = np.array([[0.0, 0, 0], [1.0, 0, 0], [3.0, 0, 0]])
    N = np.tile([0.0, 1, 0], (3, 1))
    mat = {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]}
    spot = {"type": "spot", "position": [0, 1, 0], "direction": [0, -2, 0], "cutoff_deg": 50.0, "exponent": 2.0}
    ad, _, _ = an.light_terms(P, N, [0, 5, 0], [spot], mat)
    # P0 on the axis: cos 0 = 1; P1 at 45° (inside 50°): N·L = cos 45 = 1/√2, spot cos² = 1/2; P2 at 71.6°: outside
    np.testing.assert_allclose(ad[:, 0], [1.0, (1 / math.sqrt(2)) * 0.5 / 1.0, 0.0], atol=1e-12)
    ad, _, _ = an.light_terms(P, N, [0, 5, 0], [{**spot, "cutoff_deg": 45.0 + 1e-9}], mat)
    np.testing.assert_allclose(ad[1, 0], (1 / math.sqrt(2)) * 0.5)  # just inside the cone's edge
    ad, _, _ = an.light_terms(P, N, [0, 5, 0], [{**spot, "cutoff_deg": 45.0 - 1e-9}], mat)
    np.testing.assert_allclose(ad[1, 0], 0.0)
    ad, _, _ = an.light_terms(P, N, [0, 5, 0], [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0]}], mat)
    # defaults: a 30° cone, exponent 0 (no falloff inside); P1 at 45° is outside
    np.testing.assert_allclose(ad[:, 0], [1.0, 0.0, 0.0], atol=1e-12)
    # a cone over 90°: behind the spot (cos < 0) is inside the cone, max(cos, 0)^e is 0 there
    P = np.array([[0.0, 2.0, 0.0]])
    ad, _, _ = an.light_terms(P, np.array([[0.0, -1, 0]]), [0, 5, 0], [{**spot, "cutoff_deg": 120.0}], mat)
    np.testing.assert_allclose(ad[0], 0.0)


def _phong(p, n, eye, lights, mat, ambient_light):
    """The scene format's Phong model at one point, in plain Python (defaults as documented)."""
    def unit(v):
        length = math.sqrt(sum(x * x for x in v))
        return [x / length for x in v]

    def dot(a, b):
        return sum(x * y for x, y in zip(a, b))

    n, v = unit(n), unit([e - q for e, q in zip(eye, p)])
    amb, dif = mat.get("ambient", [0.1] * 3), mat.get("diffuse", [0.8] * 3)
    spc, shin = mat.get("specular", [0.0] * 3), mat.get("shininess", 32.0)
    ad = [a * al for a, al in zip(amb, ambient_light)]
    sp = [0.0, 0.0, 0.0]
    for light in lights:
        colour = [c * light.get("intensity", 1.0) for c in light.get("color", [1, 1, 1])]
        if light["type"] == "directional":
            to_light, factor = [-x for x in unit(light["direction"])], 1.0
        else:
            to = [a - b for a, b in zip(light["position"], p)]
            dist = math.sqrt(dot(to, to))
            to_light = [x / dist for x in to]
            c, lin, q = light.get("attenuation", [1.0, 0.0, 0.0])
            factor = 1.0 / (c + lin * dist + q * dist * dist)
            if light["type"] == "spot":
                cos_a = -dot(to_light, unit(light["direction"]))
                inside = cos_a >= math.cos(math.radians(light.get("cutoff_deg", 30.0)))
                factor *= max(cos_a, 0.0) ** light.get("exponent", 0.0) if inside else 0.0
        ndl = dot(n, to_light)
        r = [2 * ndl * a - b for a, b in zip(n, to_light)]
        rdv = max(dot(r, v), 0.0)
        ad = [a + d * c * factor * max(ndl, 0.0) for a, d, c in zip(ad, dif, colour)]
        sp = [s + k * c * factor * rdv**shin for s, k, c in zip(sp, spc, colour)]
    return ad, sp


def test_light_terms_on_an_image_of_points_match_the_model_point_by_point():
    rng = np.random.default_rng(7)
    P = rng.uniform(-1, 1, size=(3, 4, 3)) * [1, 0.2, 1]
    N = an.normalize(rng.normal(size=(3, 4, 3)) * 0.3 + [0, 1, 0])
    eye = [0.4, 2.0, 1.5]
    lights = [{"type": "directional", "direction": [0.3, -1, 0.2], "color": [1.0, 0.9, 0.8]},
              {"type": "point", "position": [-0.5, 1.2, 0.3], "attenuation": [1.0, 0.3, 0.2], "intensity": 1.5},
              {"type": "spot", "position": [0.2, 1.5, -0.4], "direction": [0.1, -1, 0.3], "cutoff_deg": 35.0,
               "exponent": 3.0, "color": [0.5, 1.0, 0.7]}]
    mat = {"ambient": [0.05, 0.1, 0.15], "diffuse": [0.7, 0.6, 0.5], "specular": [0.3, 0.4, 0.5], "shininess": 8}
    ad, sp, ndl = an.light_terms(P, N, eye, lights, mat, ambient_light=(0.9, 1.0, 1.1))
    assert ad.shape == sp.shape == (3, 4, 3) and ndl.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            a, s = _phong(P[i, j].tolist(), N[i, j].tolist(), eye, lights, mat, (0.9, 1.0, 1.1))
            np.testing.assert_allclose(ad[i, j], a, rtol=1e-12)
            np.testing.assert_allclose(sp[i, j], s, rtol=1e-12, atol=1e-300)
    assert (sp > 0).any() and (ad > 0.2).any()  # the lights reach some points
    # each light alone: the minimum of N·L is the smaller of the two
    one = [an.light_terms(P, N, eye, [lt], mat)[2] for lt in lights[:2]]
    np.testing.assert_array_equal(an.light_terms(P, N, eye, lights[:2], mat)[2], np.minimum(*one))


def test_light_terms_spot_defaults_inside_the_cone():
    # the default cone is 30° and the default exponent 0: inside it the spot does not fall off
    P = np.array([[math.tan(math.radians(20)), 0.0, 0.0], [math.tan(math.radians(30.5)), 0.0, 0.0]])
    N = np.tile([0.0, 1, 0], (2, 1))
    mat = {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]}
    ad, _, _ = an.light_terms(P, N, [0, 5, 0], [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0]}], mat)
    np.testing.assert_allclose(ad[:, 0], [math.cos(math.radians(20)), 0.0], rtol=1e-12)  # N·L only, no cos^e


# --------------------------------------------------------------------------- texture sampling


def _address(i: int, n: int, mode: str) -> int | None:
    """One texel index under an address mode, from the Vulkan wrap rules; None: the border."""
    if mode == "repeat":
        return i % n
    if mode == "mirror_repeat":
        m = i % (2 * n)
        return m if m < n else 2 * n - 1 - m
    if mode == "clamp_to_edge":
        return min(max(i, 0), n - 1)
    return i if 0 <= i < n else None


def _texel(tex, y, x, mu, mv, border):
    h, w = tex.shape[:2]
    ax, ay = _address(x, w, mu), _address(y, h, mv)
    if ax is None or ay is None:
        b = an.BORDER_COLORS[border] if isinstance(border, str) else border
        return np.asarray(b, float)[: tex.shape[2]]
    return tex[ay, ax].astype(float)


def test_address_and_outside_follow_the_wrap_rules():
    i = np.arange(-9, 12)
    for mode in MODES:
        for n in (1, 3, 4):
            got = an._address(i, n, mode)
            want = [_address(int(k), n, mode) for k in i]
            out = an._outside(i, n, mode)
            if mode == "clamp_to_border":
                np.testing.assert_array_equal(out, [w is None for w in want])
                np.testing.assert_array_equal(got, np.clip(i, 0, n - 1))
            else:
                assert out is None
                np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("mu,mv", [("repeat", "clamp_to_border"), ("mirror_repeat", "repeat"),
                                   ("clamp_to_border", "clamp_to_edge"), ("clamp_to_border", "clamp_to_border"),
                                   ("clamp_to_edge", "mirror_repeat")])
def test_nearest_and_bilinear_match_the_texel_by_texel_definition(mu, mv):
    rng = np.random.default_rng(2)
    tex = rng.random((3, 5, 4)).astype(np.float32)
    uv = rng.uniform(-1.3, 2.2, size=(37, 2))
    for border in ("opaque_white", "opaque_black", (0.25, 0.5, 0.75, 0.125)):
        near = an.sample_nearest(tex, uv, mu, mv, border)
        bil = an.sample_bilinear(tex, uv, mu, mv, border)
        for k, (u, v) in enumerate(uv):
            x, y = math.floor(u * 5), math.floor(v * 3)
            np.testing.assert_allclose(near[k], _texel(tex, y, x, mu, mv, border), rtol=1e-6)
            sx, sy = u * 5 - 0.5, v * 3 - 0.5
            x0, y0 = math.floor(sx), math.floor(sy)
            fx, fy = sx - x0, sy - y0
            want = sum(wx * wy * _texel(tex, y0 + dy, x0 + dx, mu, mv, border)
                       for dx, wx in ((0, 1 - fx), (1, fx)) for dy, wy in ((0, 1 - fy), (1, fy)))
            np.testing.assert_allclose(bil[k], want, rtol=1e-6, atol=1e-7)


def test_samplers_default_to_clamp_to_edge_and_a_transparent_black_border():
    tex = np.arange(2 * 2 * 4, dtype=np.float64).reshape(2, 2, 4) + 1
    uv = np.array([[-0.7, 1.6], [0.25, 0.25], [1.2, 0.75]])
    np.testing.assert_array_equal(an.sample_nearest(tex, uv), tex[[1, 0, 1], [0, 0, 1]])
    np.testing.assert_array_equal(an.sample_bilinear(tex, uv), tex[[1, 0, 1], [0, 0, 1]])
    np.testing.assert_array_equal(an.sample_nearest(tex, uv, "clamp_to_border", "clamp_to_border"),
                                  [[0, 0, 0, 0], tex[0, 0], [0, 0, 0, 0]])
    # a three-channel texture reads the border's first three channels
    rgb = tex[..., :3]
    np.testing.assert_array_equal(an.sample_nearest(rgb, uv[:1], "clamp_to_border", "repeat", "opaque_white"), [[1, 1, 1]])
    # inside the texture the border never shows, and the texels keep their dtype
    got = an.sample_nearest(tex.astype(np.float32), uv[1:2], "clamp_to_border", "clamp_to_border")
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, tex[:1, 0])
    got = an.sample_nearest(tex.astype(np.float32), uv, "clamp_to_border", "clamp_to_border", "opaque_white")
    assert got.dtype == np.float32  # where the border shows too
    np.testing.assert_array_equal(got, [[1, 1, 1, 1], tex[0, 0], [1, 1, 1, 1]])
    # bilinear's default border is transparent black as well: half a texel off the edge, half of it
    np.testing.assert_allclose(an.sample_bilinear(tex, np.array([[0.0, 0.25]]), "clamp_to_border", "repeat"),
                               [tex[0, 0] / 2])
    # an image of coordinates (H×W×2) into a three-channel texture: an H×W×3 image, border included
    uvs = np.stack(np.meshgrid(np.linspace(-0.4, 1.4, 5), np.linspace(-0.4, 1.4, 6)), -1)
    for sample in (an.sample_nearest, an.sample_bilinear):
        img = sample(rgb, uvs, "clamp_to_border", "clamp_to_border", "opaque_white")
        assert img.shape == (6, 5, 3)
        np.testing.assert_array_equal(img.reshape(-1, 3), sample(rgb, uvs.reshape(-1, 2), "clamp_to_border",
                                                                 "clamp_to_border", "opaque_white"))
        np.testing.assert_array_equal(img[0, 0], [1, 1, 1])


def test_bilinear_keeps_the_sub_texel_position_far_from_the_origin():
    tex = np.array([[[0.0], [1.0]]], dtype=np.float32)  # 1×2, repeat: a ramp 0 → 1 → 0
    u = 1e6 + 0.5  # texel space 2e6 + 1 − 0.5: a quarter of the way... exactly half between the two
    uv = np.array([[u, 0.5], [u + 0.125, 0.5]])
    got = an.sample_bilinear(tex, uv, "repeat", "repeat")
    # at u = n + 0.5 the texel coordinate is 2n + 0.5: halfway between texel 0 and 1; +0.125 in u is +0.25
    np.testing.assert_allclose(got[:, 0], [0.5, 0.75], atol=1e-6)
    # float32 coordinates are widened before the arithmetic, not after
    uv32 = np.random.default_rng(8).uniform(0, 1, size=(50, 2)).astype(np.float32)
    tex = np.random.default_rng(9).random((7, 5, 2))
    np.testing.assert_array_equal(an.sample_bilinear(tex, uv32), an.sample_bilinear(tex, uv32.astype(np.float64)))


# --------------------------------------------------------------------------- ray–triangle


@pytest.mark.filterwarnings("error")  # parallel rays are NaN silently
def test_intersect_triangle_against_the_plane_hit_and_barycentrics():
    rng = np.random.default_rng(3)
    a, b, c = np.array([0.0, 0, -3]), np.array([2.0, 0.5, -4]), np.array([-0.5, 2, -3.5])
    o = np.zeros((50, 3)) + [0.2, 0.3, 1.0]
    target = rng.uniform(-1, 2, size=(50, 3)) * [1, 1, 0] + [0, 0, -3.5]
    d = an.normalize(target - o)
    t, b1, b2 = an.intersect_triangle(o, d, a, b, c)
    n = np.cross(b - a, c - a)
    p, tp = an.intersect_plane(o, d, a, n)
    w = an.barycentric(p, a, b, c)
    np.testing.assert_allclose(b1, w[:, 1], atol=1e-9)
    np.testing.assert_allclose(b2, w[:, 2], atol=1e-9)
    inside = (w >= 0).all(-1)
    assert 5 < inside.sum() < 45
    np.testing.assert_allclose(t[inside], tp[inside], atol=1e-9)
    assert np.isnan(t[~inside]).all()
    tu, _, _ = an.intersect_triangle(o, d, a, b, c, bounded=False)
    np.testing.assert_allclose(tu, tp, atol=1e-9)  # the plane, everywhere
    # two-sided: from behind the triangle the same hit
    tb, _, _ = an.intersect_triangle(o, d, a, c, b)
    np.testing.assert_allclose(tb[inside], tp[inside], atol=1e-9)


@pytest.mark.filterwarnings("error")
def test_intersect_triangle_misses_behind_and_parallel_and_the_edges():
    a, b, c = [0, 0, 0], [1, 0, 0], [0, 1, 0]
    o = np.array([[0.25, 0.25, 1], [0.25, 0.25, -1], [0.25, 0.25, 1], [0.5, 0.5, 1], [0.0, 0.0, 1], [0.6, 0.6, 1]])
    d = np.array([[0.0, 0, -1], [0, 0, -1], [1, 0, 0], [0, 0, -1], [0, 0, -1], [0, 0, -1]])
    t, b1, b2 = an.intersect_triangle(o, d, a, b, c)
    np.testing.assert_allclose(t, [1, np.nan, np.nan, 1, 1, np.nan])  # front, behind, parallel, edge, corner, out
    np.testing.assert_allclose([b1[0], b2[0]], [0.25, 0.25])
    tu, b1, b2 = an.intersect_triangle(o, d, a, b, c, bounded=False)
    np.testing.assert_allclose(tu, [1, np.nan, np.nan, 1, 1, 1])
    np.testing.assert_allclose([b1[5], b2[5]], [0.6, 0.6])
    t, _, _ = an.intersect_triangle(np.array([[0.1, 0.1, 0.0]]), np.array([[0.0, 0, -1]]), a, b, c)
    assert np.isnan(t).all()  # t = 0: the origin on the triangle is no hit


def test_read_obj_corner_forms_negative_indices_and_fans(tmp_path):
    path = tmp_path / "m.obj"
    path.write_text("# a comment\n\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nvt 0.5 0.5\nvn 0 0 1\n"
                    "v 0 1 0\no name\nf 1 2 3\nf 1/1 3/1 4/1\nf -4//1 -3//1 -2//1 -1//1\nf 1/1/1 2/1/1 3/1/1\n",
                    encoding="utf-8")
    verts, tris = an.read_obj(path)
    np.testing.assert_array_equal(verts, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    np.testing.assert_array_equal(tris, [[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3], [0, 1, 2]])
    assert verts.dtype == np.float64 and tris.dtype.kind == "i"
    (tmp_path / "points.obj").write_text("v 0 0 0\n", encoding="utf-8")
    verts, tris = an.read_obj(tmp_path / "points.obj")
    assert tris.shape == (0,) and tris.dtype.kind == "i"  # no faces: still integer indices


# --------------------------------------------------------------------------- orthographic z-buffer


def test_orthographic_surface_points_match_the_cameras_rays():
    # a tilted quad seen from above the scene by an orthographic camera, 12×8 pixels
    verts = np.array([[-1.0, -0.3, -1.2], [1.3, 0.2, -0.9], [1.1, 0.4, 1.0], [-0.8, 0.0, 1.1]])
    tris = np.array(an.quad_triangles())
    eye, target, up = [0.2, 3.0, 0.5], [0.3, 0.0, -0.2], [0.0, 0.0, -1.0]  # the origin off the view's axis
    point, mask = an.orthographic_surface_points(verts, tris, eye, target, up, 3.0, 12, 8)
    cam = an.Camera(eye=np.array(eye), target=np.array(target), up=np.array(up), projection="orthographic",
                    ortho_height=3.0)
    o, d = cam.rays(12, 8)
    want = np.full((8, 12), False)
    for k, (a, b, c) in enumerate(tris):
        t, _, _ = an.intersect_triangle(o, d, verts[a], verts[b], verts[c])
        hit = np.isfinite(t)
        want |= hit
        np.testing.assert_allclose(point[hit], (o + t[..., None] * d)[hit], atol=1e-9)
    np.testing.assert_array_equal(mask, want)
    assert 10 < mask.sum() < 96
    np.testing.assert_array_equal(point[~mask], 0.0)


def test_orthographic_surface_points_keep_the_nearest_and_skip_what_is_off_screen():
    # two squares at different heights over the same pixels, the far one listed last and first
    sq = np.array([[-1.0, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]])
    # + a square off screen and a degenerate triangle (a diagonal of the view, zero area)
    verts = np.concatenate([sq, sq + [0, 1, 0], sq + [10, 0, 0], [[-1, 0, -1], [0, 0, 0], [1, 0, 1]]])
    quad = np.array(an.quad_triangles())
    eye, target, up = [0, 5, 0], [0, 0, 0], [0, 0, -1]
    for order in ([quad, quad + 4], [quad + 4, quad]):
        # the square off screen and the degenerate triangle before the squares and after them
        tris = np.concatenate([quad + 8, [[12, 13, 14]]] + order + [quad + 8, [[12, 13, 14]]])
        point, mask = an.orthographic_surface_points(verts, tris, eye, target, up, 2.0, 4, 4)
        assert mask.all()
        np.testing.assert_allclose(point[..., 1], 1.0)  # the upper square, nearer the eye
        np.testing.assert_allclose(point[0, :, 0], [-0.75, -0.25, 0.25, 0.75])
        np.testing.assert_allclose(point[:, 0, 2], [-0.75, -0.25, 0.25, 0.75])
    # a square that covers only pixel centres' half of the view (x ≥ 0): the other half unseen
    point, mask = an.orthographic_surface_points(sq * [0.5, 1, 1] + [0.5, 0, 0], quad, eye, target, up, 2.0, 4, 4)
    np.testing.assert_array_equal(mask, np.tile([False, False, True, True], (4, 1)))
    # a triangle inside one pixel that covers no pixel centre
    tiny = np.array([[0.05, 0, 0.05], [0.2, 0, 0.05], [0.05, 0, 0.2]])
    _, mask = an.orthographic_surface_points(tiny, np.array([[0, 1, 2]]), eye, target, up, 2.0, 4, 4)
    assert not mask.any()
    # a triangle of under a pixel's area (det 0.6 px²) around one pixel centre covers it
    small = np.array([[0.15, 0, 0.15], [0.45, 0, 0.2], [0.2, 0, 0.45]])  # pixel (2, 2)'s centre is (0.25, 0.25)
    _, mask = an.orthographic_surface_points(small, np.array([[0, 1, 2]]), eye, target, up, 2.0, 4, 4)
    np.testing.assert_array_equal(np.argwhere(mask), [[2, 2]])
    # pixel centres on each edge of a triangle are inside it (one column wide at its tip);
    # in pixels its corners are (0.5, 0.5), (2.5, 0.5), (0.5, 2.5): the weights are halves, exact
    corner = np.array([[-0.75, 0, -0.75], [0.25, 0, -0.75], [-0.75, 0, 0.25]])
    for tri in ([0, 1, 2], [1, 2, 0], [2, 0, 1]):
        _, mask = an.orthographic_surface_points(corner, np.array([tri]), eye, target, up, 2.0, 4, 4)
        want = np.array([[1, 1, 1, 0], [1, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]], bool)
        np.testing.assert_array_equal(mask, want)
    # a square larger than the view on every side covers all of it
    _, mask = an.orthographic_surface_points(sq * 3, quad, eye, target, up, 2.0, 4, 4)
    assert mask.all()


def test_orthographic_surface_points_are_the_nearest_of_crossing_triangles():
    # random triangles through each other: the point under each pixel is the nearest ray hit
    rng = np.random.default_rng(10)
    verts = rng.uniform(-1, 1, size=(15, 3))
    tris = np.arange(15).reshape(5, 3)
    eye, target, up = [0.3, 0.4, 4.0], [0.1, -0.2, 0.0], [0.0, 1.0, 0.0]
    point, mask = an.orthographic_surface_points(verts, tris, eye, target, up, 2.5, 10, 9)
    cam = an.Camera(eye=np.array(eye), target=np.array(target), up=np.array(up), projection="orthographic",
                    ortho_height=2.5)
    o, d = cam.rays(10, 9)
    o = o - 10 * d  # behind every triangle: the z-buffer keeps points behind the eye too
    t = np.stack([an.intersect_triangle(o, d, *verts[tri])[0] for tri in tris])
    near = np.nanmin(np.where(np.isfinite(t), t, np.inf), axis=0)
    want = np.isfinite(near)
    np.testing.assert_array_equal(mask, want)
    assert 10 < want.sum() < 80 and (np.isfinite(t).sum(0) > 1).sum() > 5  # overlaps to resolve
    np.testing.assert_allclose(point[want], (o + near[..., None] * d)[want], atol=1e-9)

"""Tests of the brute-force reference (tests/reference.py) on cases known by hand.

The expected pixels below were worked out on paper from the formulas of
/work/shared/scene-format.md; they are literals on purpose, not recomputed with
the reference's own code.  The generator of random scenes is sanity-checked at
the end.
"""
import json

import numpy as np
import pytest

from random_scenes import random_scene
from reference import Camera, clip_near, newell_normal, plane_normal, reference_ids, winding_numbers


def make_scene(polygons, width=8, height=8, **camera):
    return {"width": width, "height": height, "camera": camera,
            "polygons": [{"vertices": [list(map(float, p)) for p in poly]} for poly in polygons]}


def rect_z(x0, x1, y0, y1, z):
    """Axis-aligned rectangle in the plane z = const, facing a camera on the z axis."""
    return [(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]


def expected(height, width, *blocks):
    """Map that is -1 except for (rows slice, cols slice, id) blocks, painted in order."""
    e = np.full((height, width), -1, dtype=np.int32)
    for rows, cols, value in blocks:
        e[rows, cols] = value
    return e


# ---------------------------------------------------------------- defaults


def test_empty_scene_uses_defaults():
    ids, amb = reference_ids({})
    assert ids.shape == (512, 512) and ids.dtype == np.int32
    assert (ids == -1).all()
    assert amb.shape == (512, 512) and amb.dtype == bool and not amb.any()


def test_non_square_shape_is_height_by_width():
    ids, amb = reference_ids({"width": 8, "height": 4})
    assert ids.shape == (4, 8) and amb.shape == (4, 8)


def test_default_camera_frame():
    cam = Camera({}, 8, 8)
    np.testing.assert_array_equal(cam.eye, [0, 0, 5])
    np.testing.assert_allclose(cam.f, [0, 0, -1])
    np.testing.assert_allclose(cam.r, [1, 0, 0])
    np.testing.assert_allclose(cam.u, [0, 1, 0])


# ---------------------------------------------------------------- single square


def test_square_facing_orthographic_camera():
    # scale 1, 8x8: sx = 4x + 4, sy = 4 - 4y -> x, y in [-0.5, 0.5] covers [2, 6].
    scene = make_scene([rect_z(-0.5, 0.5, -0.5, 0.5, 0.0)], projection="orthographic")
    ids, amb = reference_ids(scene)
    np.testing.assert_array_equal(ids, expected(8, 8, (slice(2, 6), slice(2, 6), 0)))
    assert not amb.any()


def test_square_facing_perspective_camera_is_oriented():
    # fov 90 -> g = 1; depth 5: sx = (x/5 + 1)*4, sy = (1 - y/5)*4.
    # x in [-2.5, 1.25] -> sx in [2, 5]: columns 2..4;
    # y in [-1.25, 3.75] -> sy in [1, 5]: rows 1..4 (row 0 is the top, +y is up).
    scene = make_scene([rect_z(-2.5, 1.25, -1.25, 3.75, 0.0)], fov=90)
    ids, amb = reference_ids(scene)
    np.testing.assert_array_equal(ids, expected(8, 8, (slice(1, 5), slice(2, 5), 0)))
    assert not amb.any()


# ---------------------------------------------------------------- depth order


FAR_SQUARE = rect_z(-2.5, 2.5, -2.5, 2.5, 0.0)      # depth 5: rows 2..5, cols 2..5
NEAR_SQUARE = rect_z(0.0, 1.875, -0.625, 1.25, 2.5)  # depth 2.5: rows 2..4, cols 4..6


@pytest.mark.parametrize("near_first", [False, True])
def test_two_overlapping_squares_nearer_wins(near_first):
    # The nearer square: xn = x/2.5 in [0, 0.75] -> sx in [4, 7];
    # yn = y/2.5 in [-0.25, 0.5] -> sy in [2, 5].  Depth decides, not the index.
    polys = [NEAR_SQUARE, FAR_SQUARE] if near_first else [FAR_SQUARE, NEAR_SQUARE]
    near_id, far_id = (0, 1) if near_first else (1, 0)
    ids, amb = reference_ids(make_scene(polys, fov=90))
    want = expected(8, 8, (slice(2, 6), slice(2, 6), far_id), (slice(2, 5), slice(4, 7), near_id))
    np.testing.assert_array_equal(ids, want)
    assert not amb.any()


def test_equal_depth_goes_to_lowest_index_and_is_ambiguous():
    square = rect_z(-0.5, 0.5, -0.5, 0.5, 0.0)
    ids, amb = reference_ids(make_scene([square, square], projection="orthographic"))
    np.testing.assert_array_equal(ids, expected(8, 8, (slice(2, 6), slice(2, 6), 0)))
    np.testing.assert_array_equal(amb, ids == 0)


def test_interpenetrating_squares_split_along_their_intersection():
    # Orthographic, depth zv = 5 - z.  Square A lies in z = 0; square B in the
    # plane z = x (tilted), so B is nearer where x > 0 and farther where x < 0.
    a = rect_z(-0.75, 0.75, -0.75, 0.75, 0.0)
    b = [(-0.75, -0.75, -0.75), (0.75, -0.75, 0.75), (0.75, 0.75, 0.75), (-0.75, 0.75, -0.75)]
    ids, amb = reference_ids(make_scene([a, b], projection="orthographic"))
    # Both cover columns/rows 1..6 (sx, sy in [1, 7]); the split is at x = 0,
    # sx = 4, between columns 3 and 4.
    want = expected(8, 8, (slice(1, 7), slice(1, 4), 0), (slice(1, 7), slice(4, 7), 1))
    np.testing.assert_array_equal(ids, want)
    assert not amb.any()


# ---------------------------------------------------------------- concave / winding

# U shape: outer x, y in [-0.75, 0.75]; notch x in [-0.25, 0.25], y from -0.25
# up to the top.  Orthographic scale 1, 8x8: outer -> rows/cols 1..6, notch ->
# columns 3..4 (sx in [3, 5]) and rows 1..4 (sy in [1, 5]).
U_SHAPE = [(-0.75, -0.75, 0), (0.75, -0.75, 0), (0.75, 0.75, 0), (0.25, 0.75, 0),
           (0.25, -0.25, 0), (-0.25, -0.25, 0), (-0.25, 0.75, 0), (-0.75, 0.75, 0)]


def test_concave_notch_shows_background():
    ids, amb = reference_ids(make_scene([U_SHAPE], projection="orthographic"))
    want = expected(8, 8, (slice(1, 7), slice(1, 7), 0), (slice(1, 5), slice(3, 5), -1))
    np.testing.assert_array_equal(ids, want)
    assert not amb.any()


def test_concave_notch_shows_polygon_behind():
    behind = rect_z(-1, 1, -1, 1, -1.0)
    ids, _ = reference_ids(make_scene([U_SHAPE, behind], projection="orthographic"))
    want = expected(8, 8, (slice(None), slice(None), 1), (slice(1, 7), slice(1, 7), 0),
                    (slice(1, 5), slice(3, 5), 1))
    np.testing.assert_array_equal(ids, want)


def test_pentagram_centre_is_inside_by_nonzero_rule():
    ang = np.radians(90 + 144 * np.arange(5))  # {5/2}: every second vertex of a pentagon
    star = [(0.9 * np.cos(t), 0.9 * np.sin(t), 0.0) for t in ang]
    # The centre has winding number 2 (even-odd would call it outside).
    w = winding_numbers(np.array(star)[:, :2], np.array([0.0]), np.array([0.0]))
    assert abs(int(w[0])) == 2
    # 9x9 orthographic: the centre pixel (4, 4) has its centre at the origin;
    # the inner pentagon has radius 0.9*cos72/cos36 ~ 0.34, about 1.5 px.
    ids, _ = reference_ids(make_scene([star], 9, 9, projection="orthographic"))
    assert ids[4, 4] == 0
    assert ids[0, 0] == -1 and ids[8, 8] == -1
    # Pixel (1, 4) has its centre at (0, 2/3): inside the top spike (winding 1).
    assert ids[1, 4] == 0


def test_bowtie_with_zero_net_area_shows_both_lobes():
    # Lobes cancel in the signed area (Newell's normal is zero) but by the
    # nonzero rule both are inside.  8x8 orthographic: pixel (3, 1) has its
    # centre at (-0.625, 0.125), inside the left lobe (|y| <= 0.5*0.625/0.75);
    # pixel (3, 6) mirrors it; (3, 3) at (-0.125, 0.125) is in the waist, outside.
    bowtie = [(-0.75, -0.5, 0), (0.75, 0.5, 0), (0.75, -0.5, 0), (-0.75, 0.5, 0)]
    assert np.linalg.norm(newell_normal(np.array(bowtie, dtype=float))) == 0
    ids, amb = reference_ids(make_scene([bowtie], projection="orthographic"))
    assert ids[3, 1] == 0 and ids[3, 6] == 0 and ids[4, 1] == 0 and ids[4, 6] == 0
    assert ids[3, 3] == -1 and ids[3, 4] == -1 and ids[0, 0] == -1
    assert not amb.any()


def test_winding_numbers_orientation_and_outside():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    px = np.array([0.5, 1.5, 0.5])
    py = np.array([0.5, 0.5, -0.2])
    np.testing.assert_array_equal(winding_numbers(square, px, py), [1, 0, 0])
    np.testing.assert_array_equal(winding_numbers(square[::-1], px, py), [-1, 0, 0])


# ---------------------------------------------------------------- near plane / behind eye


def test_floor_partly_behind_the_eye():
    # Eye at the origin looking down -z, fov 90 (g = 1), 16x16.  The floor y = -1
    # runs from z = +10 (behind the eye) to z = -10 (depth 10).  Row i has
    # yn = 1 - (2i + 1)/16; the ray meets the floor at depth -1/yn, which is
    # <= 10 only for rows 9..15 (row 8: yn = -1/16, depth 16).  |xv| stays < 10.
    floor = [(-10, -1, 10), (10, -1, 10), (10, -1, -10), (-10, -1, -10)]
    scene = make_scene([floor], 16, 16, eye=[0, 0, 0], target=[0, 0, -1], fov=90)
    ids, amb = reference_ids(scene)
    np.testing.assert_array_equal(ids, expected(16, 16, (slice(9, 16), slice(None), 0)))
    assert not amb.any()


TILTED = [(-0.9, -0.9, 0.4), (0.9, -0.9, -1.4), (0.9, 0.9, -1.4), (-0.9, 0.9, 0.4)]


def test_orthographic_polygon_crossing_the_view_plane():
    # Eye at the origin looking down -z: depth zv = -z = x + 0.5 on this polygon,
    # so it is seen where x > near - 0.5 = -0.499.  Column centres are at
    # x = (j + 0.5)/4 - 1: columns 2..7 (x = -0.375 .. 0.875); all rows.
    scene = make_scene([TILTED], eye=[0, 0, 0], target=[0, 0, -1], projection="orthographic")
    ids, amb = reference_ids(scene)
    np.testing.assert_array_equal(ids, expected(8, 8, (slice(None), slice(2, 8), 0)))
    assert not amb.any()


def test_near_plane_hides_what_is_nearer():
    square = rect_z(-2.5, 2.5, -2.5, 2.5, 4.0)   # depth 1 < near 2: unseen
    farther = rect_z(-2.5, 2.5, -2.5, 2.5, 2.0)  # depth 3 > near: seen
    ids, _ = reference_ids(make_scene([square], fov=90, near=2.0))
    assert (ids == -1).all()
    ids, _ = reference_ids(make_scene([square, farther], fov=90, near=2.0))
    # depth 3: sx = (x/3 + 1)*4 -> [0.67, 7.33]: centres 1.5..6.5, columns/rows 1..6.
    np.testing.assert_array_equal(ids, expected(8, 8, (slice(1, 7), slice(1, 7), 1)))


def test_clip_near_keeps_the_front_part():
    v = np.array([[0, 0, -1], [1, 0, 1], [0, 1, 1]], dtype=float)
    c = clip_near(v, 0.0)
    assert len(c) == 4 and (c[:, 2] >= 0).all()
    np.testing.assert_allclose(c[0], [0.5, 0, 0])
    np.testing.assert_allclose(c[-1], [0, 0.5, 0])


# ---------------------------------------------------------------- point mapping


def tiny_square_x(p, h):
    """Square of half-size h around p in the plane x = p[0] (faces the +x axis)."""
    x, y, z = p
    return [(x, y - h, z - h), (x, y + h, z - h), (x, y + h, z + h), (x, y - h, z + h)]


def tiny_square_z(p, h):
    x, y, z = p
    return rect_z(x - h, x + h, y - h, y + h, z)


@pytest.mark.parametrize("camera, square, pixel", [
    # perspective fov 90, 8x4 (a = 2), eye (0,0,5): P = (0.75, 0.75, 2) has
    # zv = 3, xn = 0.75/(2*3) = 0.125 -> sx = 4.5; yn = 0.75/3 = 0.25 -> sy = 1.5.
    (dict(fov=90), tiny_square_z((0.75, 0.75, 2.0), 0.3), (1, 4)),
    # Camera on the x axis, z up: f = -x, r = f x up = +y, u = +z, so the point
    # (2, 0.75, 0.75) has xv = 0.75, yv = 0.75, zv = 3: the same pixel.
    (dict(eye=[5, 0, 0], up=[0, 0, 1], fov=90), tiny_square_x((2.0, 0.75, 0.75), 0.3), (1, 4)),
    # Orthographic scale 2, 8x4: xn = x/4, yn = y/2.  P = (-2.5, -1.5, -5):
    # xn = -0.625 -> sx = 1.5; yn = -0.75 -> sy = 3.5.
    (dict(projection="orthographic", scale=2), tiny_square_z((-2.5, -1.5, -5.0), 0.2), (3, 1)),
    # The same point in perspective (fov 90): zv = 10, xn = -2.5/20 = -0.125 ->
    # sx = 3.5; yn = -1.5/10 = -0.15 -> sy = 2.3.  Half-size 2 spans +-0.4 px.
    (dict(fov=90), tiny_square_z((-2.5, -1.5, -5.0), 2.0), (2, 3)),
    # Orthographic from the x axis: (0, -2.5, -1.5) has xv = -2.5, yv = -1.5.
    (dict(eye=[5, 0, 0], up=[0, 0, 1], projection="orthographic", scale=2),
     tiny_square_x((0.0, -2.5, -1.5), 0.2), (3, 1)),
])
def test_known_point_lands_on_expected_pixel(camera, square, pixel):
    ids, amb = reference_ids(make_scene([square], 8, 4, **camera))
    want = np.full((4, 8), -1, dtype=np.int32)
    want[pixel] = 0
    np.testing.assert_array_equal(ids, want)
    assert not amb.any()


def test_camera_to_screen_matches_formulas():
    cam = Camera({"fov": 90}, 8, 4)
    np.testing.assert_allclose(cam.to_screen(cam.to_view([[0.75, 0.75, 2.0]])), [[4.5, 1.5]])
    cam = Camera({"projection": "orthographic", "scale": 2}, 8, 4)
    np.testing.assert_allclose(cam.to_screen(cam.to_view([[-2.5, -1.5, -5.0]])), [[1.5, 3.5]])


# ---------------------------------------------------------------- never hit


def test_edge_on_and_zero_area_polygons_are_never_hit():
    edge_on = [(0.1, -0.5, -0.5), (0.1, 0.5, -0.5), (0.1, 0.5, 0.5), (0.1, -0.5, 0.5)]
    collinear = [(0, 0, 0), (1, 1, 0), (2, 2, 0)]
    for proj in ("orthographic", "perspective"):
        ids, _ = reference_ids(make_scene([edge_on, collinear], projection=proj,
                                          eye=[0.1, 0, 5], target=[0.1, 0, 0]))
        assert (ids == -1).all()


# ---------------------------------------------------------------- ambiguous mask


def test_centre_exactly_on_an_edge_is_ambiguous():
    # x in [-0.375, 0.5] -> sx in [2.5, 6]: the left edge runs through the
    # centres of column 2 (rows 2..5); nothing else is on an edge.
    scene = make_scene([rect_z(-0.375, 0.5, -0.5, 0.5, 0.0)], projection="orthographic")
    ids, amb = reference_ids(scene)
    np.testing.assert_array_equal(ids[2:6, 3:6], 0)
    np.testing.assert_array_equal(amb, expected(8, 8, (slice(2, 6), slice(2, 3), 0)) == 0)


def test_vertex_on_a_centre_is_ambiguous():
    # Vertex (0.125, 0.125) -> (sx, sy) = (4.5, 3.5): the centre of pixel (3, 4).
    tri = [(0.125, 0.125, 0), (0.9, 0.3, 0), (0.7, 0.9, 0)]
    _, amb = reference_ids(make_scene([tri], projection="orthographic"))
    assert amb[3, 4]


def test_edge_of_hidden_polygon_is_not_ambiguous():
    behind = rect_z(-0.375, 0.5, -0.5, 0.5, -1.0)
    front = rect_z(-1, 1, -1, 1, 0.0)
    _, amb = reference_ids(make_scene([behind, front], projection="orthographic"))
    assert not amb.any()


def test_near_clip_edge_on_a_centre_is_ambiguous():
    # With near = 0.125 the tilted polygon (zv = x + 0.5) is clipped at
    # x = -0.375, i.e. sx = 2.5: the centres of column 2.
    scene = make_scene([TILTED], eye=[0, 0, 0], target=[0, 0, -1],
                       projection="orthographic", near=0.125)
    ids, amb = reference_ids(scene)
    np.testing.assert_array_equal(ids[:, 3:], 0)
    np.testing.assert_array_equal(ids[:, :2], -1)
    assert amb[:, 2].all() and not amb[:, 3:].any() and not amb[:, :2].any()


def test_probe_disagreements_are_all_in_the_ambiguous_mask():
    # Random triangles whose vertices sit on the half-pixel lattice (pixel
    # centres and corners) at random depths: many edges run exactly through
    # pixel centres.  Shifting an orthographic eye by d along r or u shifts all
    # rays by d on the screen; wherever a shift of 3e-8 px changes the answer,
    # the centre is within 1e-7 px of an edge that matters, so it must be marked.
    rng = np.random.default_rng(7)
    size, scale = 16, 1.0
    px_world = 2 * scale / size
    tris = []
    while len(tris) < 40:
        xy = rng.integers(0, 2 * size + 1, (3, 2)) * (px_world / 2) - scale
        e1, e2 = xy[1] - xy[0], xy[2] - xy[0]
        if abs(e1[0] * e2[1] - e1[1] * e2[0]) < 1e-9:
            continue
        z = rng.uniform(-1, 1, (3, 1))
        tris.append(np.hstack([xy, z]).tolist())
    base = dict(projection="orthographic", scale=scale, eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0])
    ids, amb = reference_ids(make_scene(tris, size, size, **base))
    assert amb.any()
    d = 3e-8 * px_world
    changed = np.zeros_like(amb)
    for dx, dy in [(d, 0), (-d, 0), (0, d), (0, -d)]:
        shifted = dict(base, eye=[dx, dy, 5.0], target=[dx, dy, 0.0])
        probe, _ = reference_ids(make_scene(tris, size, size, **shifted))
        changed |= probe != ids
    assert changed.sum() >= 10  # the lattice really puts visible edges on centres
    assert not (changed & ~amb).any(), np.argwhere(changed & ~amb)[:5].tolist()


# ---------------------------------------------------------------- independent cross-check


def screen_space_ids(scene):
    """A second method: clip each polygon at the near plane, project it, and test
    the pixel centres against the projected outline in screen space."""
    width, height = scene["width"], scene["height"]
    cam = Camera(scene["camera"], width, height)
    jj, ii = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    sx, sy = jj.ravel(), ii.ravel()
    xn, yn = 2 * sx / width - 1, 1 - 2 * sy / height
    best = np.full(sx.size, np.inf)
    ids = np.full(sx.size, -1, dtype=np.int32)
    for index, poly in enumerate(scene["polygons"]):
        v = cam.to_view(poly["vertices"])
        n = plane_normal(v)
        if n is None:
            continue
        clipped = clip_near(v, cam.near)
        if len(clipped) < 3:
            continue
        inside = winding_numbers(cam.to_screen(clipped), sx, sy) != 0
        # Depth at the centre from the plane through the first vertex.
        if cam.perspective:
            with np.errstate(divide="ignore", invalid="ignore"):
                z = (n @ v[0]) / (n[0] * xn * cam.aspect / cam.g + n[1] * yn / cam.g + n[2])
        else:
            z = (n @ v[0] - n[0] * xn * cam.aspect * cam.scale - n[1] * yn * cam.scale) / n[2]
        win = inside & (z < best)
        best[win] = z[win]
        ids[win] = index
    return ids.reshape(height, width)


@pytest.mark.parametrize("seed, projection, placement", [
    (1, "perspective", "outside"), (2, "perspective", "inside"),
    (3, "orthographic", "outside"), (4, "orthographic", "inside"),
    (5, "perspective", "inside"), (6, "orthographic", "outside"),
])
def test_reference_agrees_with_screen_space_method(seed, projection, placement):
    scene = random_scene(seed, n_polygons=80, projection=projection, width=48, height=40,
                         placement=placement)
    ids, amb = reference_ids(scene)
    other = screen_space_ids(scene)
    bad = (ids != other) & ~amb
    assert not bad.any(), f"seed {seed}: {bad.sum()} pixels differ, e.g. {np.argwhere(bad)[:5].tolist()}"
    assert len(np.unique(ids[ids >= 0])) >= 5  # the scene does show something


# ---------------------------------------------------------------- random scene generator

CORE_TOP = {"width", "height", "background", "camera", "lights", "polygons"}
CORE_CAMERA = {"eye", "target", "up", "projection", "fov", "scale", "near"}


@pytest.mark.parametrize("seed, projection, placement", [
    (0, "perspective", None), (1, "orthographic", None),
    (2, "perspective", "inside"), (3, "orthographic", "inside"), (4, "perspective", "outside"),
])
def test_random_scene_is_valid(seed, projection, placement):
    scene = random_scene(seed, n_polygons=150, projection=projection, width=80, height=120,
                         placement=placement)
    assert scene == random_scene(seed, n_polygons=150, projection=projection, width=80,
                                 height=120, placement=placement)
    assert json.loads(json.dumps(scene)) == scene
    assert set(scene) <= CORE_TOP and set(scene["camera"]) <= CORE_CAMERA
    assert (scene["width"], scene["height"]) == (80, 120)
    assert scene["camera"]["projection"] == projection
    assert len(scene["polygons"]) == 150
    counts = set()
    for poly in scene["polygons"]:
        assert set(poly) <= {"vertices", "color"}
        v = np.array(poly["vertices"])
        counts.add(len(v))
        assert v.shape[1] == 3 and 3 <= len(v) <= 12
        assert np.linalg.norm(v[0] - v[-1]) > 0  # first vertex not repeated
        edges = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
        extent = np.ptp(v, axis=0).max()
        assert edges.min() > 1e-3 * extent
        n = plane_normal(v)
        assert n is not None and np.linalg.norm(n) > 1e-3 * extent ** 2  # not near-collinear
        dist = np.abs((v - v.mean(axis=0)) @ (n / np.linalg.norm(n)))
        assert dist.max() < 1e-12 * max(extent, np.abs(v).max())  # planar
    assert {3, 4}.issubset(counts) and max(counts) > 6  # a mix of shapes


def test_inside_placement_puts_polygons_across_the_near_plane():
    for seed in range(3):
        scene = random_scene(seed, n_polygons=200, placement="inside")
        cam = Camera(scene["camera"], scene["width"], scene["height"])
        crossing = 0
        for poly in scene["polygons"]:
            z = cam.to_view(poly["vertices"])[:, 2]
            crossing += bool((z < cam.near).any() and (z > cam.near).any())
        assert crossing >= 5


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_random_scenes_have_few_ambiguous_pixels(projection):
    for seed in range(3):
        _, amb = reference_ids(random_scene(seed, 200, projection, 64, 48))
        assert amb.mean() < 0.01

"""The projection in C (csrc/project.c, through camera.project_polygons)
gives the bits of its numpy reading (tests/projection_reference.py), on every
kind of polygon the projection treats specially, and the rules its
docstring states."""
from __future__ import annotations

import glob

import numpy as np
import pytest

from halftone import bench_scenes, kernel
from halftone.camera import make_view, project_polygons
from halftone.closed_surfaces import hidden_back_faces
from halftone.errors import KernelError
from halftone.scene import Camera, load_scene, parse_scene

import projection_reference
from projection_scenes import random_projection_scene

WIDTH, HEIGHT = 64, 48


def _bits(a) -> np.ndarray:
    """An array's bytes, so that -0.0 differs from 0.0 and NaN equals NaN."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint8).reshape(-1)


def _assert_same(c, numpy_path):
    for name in ("xy", "offsets", "planes"):
        a, b = getattr(c.kernel, name), getattr(numpy_path.kernel, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        assert np.array_equal(_bits(a), _bits(b)), name
    for name in ("source_index", "normals", "plane_h"):
        a, b = getattr(c, name), getattr(numpy_path, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        assert np.array_equal(_bits(a), _bits(b)), name
    for name in ("dropped", "culled_behind", "culled_outside", "culled_hidden"):
        assert getattr(c, name) == getattr(numpy_path, name), name


def _both(vertices, offsets, view, hidden=None):
    """The projection in C, checked against the numpy reading, and the same
    bits with the polygons shared among threads."""
    screen = project_polygons(vertices, offsets, view, hidden)
    with np.errstate(all="ignore"):
        _assert_same(screen, projection_reference.project_polygons(vertices, offsets, view, hidden))
    for threads in (2, 3, 7):
        _assert_same(project_polygons(vertices, offsets, view, hidden, threads=threads), screen)
    return screen


def _camera(projection: str) -> Camera:
    return Camera(eye=np.array([0.3, -0.2, 6.0]), target=np.array([0.0, 0.1, 0.0]),
                  up=np.array([0.1, 1.0, 0.0]), projection=projection, fov=50.0, scale=2.5, near=0.5)


def _convex(rng, k: int, centre, u, v, radius) -> np.ndarray:
    """A convex k-gon (k, 3) round centre in the plane of u, v."""
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    angles += np.linspace(0, 0.5, k)  # no two corners at one angle
    return centre + radius * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)


def _plane_axes(rng):
    u = rng.normal(size=3)
    u /= np.linalg.norm(u)
    v = np.cross(u, rng.normal(size=3))
    return u, v / np.linalg.norm(v)


def _awkward_polygons(rng, view, n: int, k: int) -> np.ndarray:
    """n polygons (n, k, 3) of every kind: ordinary ones in front of the
    eye, wholly behind it, off the image, collinear, with repeated points,
    edge-on, pairs in one plane, self-crossing ones whose Newell normal
    cancels, far away, at the largest coordinates a scene may have, and
    across the near plane."""
    eye, (r, u, f) = view.eye, view.basis
    if k == 3:  # any three points are a plane
        polys = eye + f * 6 + rng.normal(size=(n, 3, 3)) * 1.5
    else:
        polys = np.stack([_convex(rng, k, eye + f * 6 + rng.normal(size=3) * 1.5, *_plane_axes(rng),
                                  rng.uniform(0.3, 1.5)) for _ in range(n)])
    kind = rng.integers(0, 11, n)
    for i in np.flatnonzero(kind == 6):  # the next one shares its plane
        if i + 1 < n:
            a, b, c = polys[i, :3]
            e1, e2 = b - a, c - a
            w = rng.uniform(-0.7, 0.7, (k, 2))
            w[:, 0] += np.linspace(0.1, 1.2, k)
            polys[i + 1] = a + w[:, :1] * e1 + w[:, 1:] * e2
    for i in np.flatnonzero(kind == 3):  # collinear
        a, b = polys[i, 0], polys[i, 1]
        polys[i] = a + np.sort(rng.uniform(-2, 2, k))[:, None] * (b - a)
    for i in np.flatnonzero(kind == 4):  # a repeated point
        polys[i, 2] = polys[i, int(rng.integers(0, 2))]
    for i in np.flatnonzero(kind == 8):  # self-crossing, Newell's normal cancels: the fan's is used
        if k >= 4:
            a, c = polys[i, 0], polys[i, 2]
            square = np.stack([a, polys[i, 1], c, a + c - polys[i, 1]])
            tie = square[[0, 2, 1, 3]]
            extra = tie[3] + np.linspace(0.2, 0.8, k - 4)[:, None] * (tie[0] - tie[3])
            polys[i] = np.concatenate([tie, extra]) + f * 1e3
    depth = np.min((polys - eye) @ f, axis=1)
    polys += np.maximum(view.near + 0.1 - depth, 0)[:, None, None] * f
    for i in np.flatnonzero(kind == 10):  # across the near plane: cut there
        along = (polys[i] - eye) @ f
        polys[i] += (view.near - np.median(along) + rng.uniform(-0.05, 0.05)) * f
    for i in np.flatnonzero(kind == 1):  # wholly behind the near plane
        polys[i] = eye + f * rng.uniform(-3, view.near * 0.9) + rng.normal(size=(k, 1)) * (r + u) * 0.2
    for i in np.flatnonzero(kind == 2):  # off the image
        polys[i] += r * 60
    for i in np.flatnonzero(kind == 5):  # edge-on: in a plane through the eye (perspective) or along f
        a, b = polys[i, 0], polys[i, 1]
        side = (a - eye) if view.perspective else f
        t = np.sort(rng.uniform(0, 1, k))
        polys[i] = a + t[:, None] * (b - a) + np.sin(np.pi * t)[:, None] * rng.uniform(0.5, 2) * side
    for i in np.flatnonzero(kind == 7):  # far away
        polys[i] = eye + f * 1e6 + (polys[i] - polys[i].mean(axis=0)) * 2e5
    for i in np.flatnonzero(kind == 9)[::2]:  # at the largest coordinates a scene may have
        polys[i] = eye + f * 1e99 + (polys[i] - polys[i].mean(axis=0)) * 3e98
    return polys


def _polygon_soup(rng, view, n: int, sizes) -> tuple:
    """n awkward polygons of each size in ``sizes``, in a random order: (vertices, offsets)."""
    polys = [p for k in sizes for p in _awkward_polygons(rng, view, n, k)]
    order = rng.permutation(len(polys))
    vertices = np.concatenate([polys[i] for i in order])
    offsets = np.zeros(len(polys) + 1, dtype=np.int64)
    np.cumsum([len(polys[i]) for i in order], out=offsets[1:])
    return vertices, offsets


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("sizes", [(3,), (4,), (5,), (8,), (13,), (3, 4, 5, 7, 9, 12)],
                         ids=["k3", "k4", "k5", "k8", "k13", "mixed"])
def test_the_c_projection_gives_the_numpy_readings_bits(projection, seed, sizes):
    rng = np.random.default_rng(seed)
    view = make_view(_camera(projection), WIDTH, HEIGHT)
    vertices, offsets = _polygon_soup(rng, view, 97 if len(sizes) == 1 else 25, sizes)
    screen = _both(vertices, offsets, view)
    # Every kind above, so the comparison is not of ordinary polygons only.
    assert screen.dropped > 0 and screen.culled_behind > 0 and screen.culled_outside > 0
    z = view.to_view(vertices)[:, 2]
    starts = offsets[:-1]
    assert (np.minimum.reduceat(z, starts) < view.near).any() and screen.kernel.n_polygons > 0
    assert ((np.minimum.reduceat(z, starts) < view.near) & (np.maximum.reduceat(z, starts) > view.near)).any()
    n = len(offsets) - 1
    hidden = rng.random(n) < 0.3
    assert _both(vertices, offsets, view, hidden).culled_hidden == np.count_nonzero(hidden)
    everything = np.ones(n, dtype=bool)  # nothing left to project
    assert _both(vertices, offsets, view, everything).kernel.n_polygons == 0


def test_self_crossing_quads_take_the_fans_normal():
    # A bow tie far from the origin: Newell's normal is rounding, the fan's is not.
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    centre = eye + f * 5
    tie = np.stack([centre - r - u, centre + r + u, centre + r - u, centre - r + u]) + 1e3 * f
    vertices = np.concatenate([tie, tie[[1, 2, 3, 0]] + r * 0.1])
    offsets = np.array([0, 4, 8], dtype=np.int64)
    screen = _both(vertices, offsets, view)
    assert screen.dropped == 0  # taken for planes, not lines


def test_polygons_exactly_on_the_near_plane_are_behind_it():
    # An axis-aligned camera keeps view depths exact: the plane zv = near
    # holds these corners exactly.  A point is seen only where zv > near.
    camera = Camera(eye=np.array([0.0, 0.0, 6.0]), target=np.zeros(3), up=np.array([0.0, 1.0, 0.0]),
                    near=0.5)
    view = make_view(camera, WIDTH, HEIGHT)
    on = np.array([[-1, -1, 5.5], [1, -1, 5.5], [1, 1, 5.5], [-1, 1, 5.5]], dtype=float)
    touching = on + np.array([[0, 0, 0], [0, 0, -1], [0, 0, -1], [0, 0, 0]], dtype=float)
    for k in (3, 4):
        vertices = np.concatenate([on[:k], touching[:k]])
        offsets = np.arange(0, 2 * k + 1, k, dtype=np.int64)
        screen = _both(vertices, offsets, view)
        assert screen.culled_behind == 1 and list(screen.source_index) == [1]


def test_coplanar_triangles_share_their_plane():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    a, b, c, d = (np.array(p, dtype=float) for p in ([-1, -1, 0.3], [1, -1.1, 0.1], [1.2, 1, -0.2], [-1, 1, 0.0]))
    n = np.cross(b - a, c - a)
    d = d - n * (np.dot(d - a, n) / np.dot(n, n))  # d in the plane of a, b, c
    vertices = np.stack([a, b, c, a, c, d])
    screen = _both(vertices, np.array([0, 3, 6], dtype=np.int64), view)
    assert screen.kernel.n_polygons == 2
    assert np.array_equal(screen.kernel.planes[0], screen.kernel.planes[1])


def test_a_polygon_across_the_near_plane_is_cut_there():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    vertices = np.stack([eye + f * 3 - r, eye + f * 3 + r + u, eye - f * 2 + u])
    screen = _both(vertices, np.array([0, 3], dtype=np.int64), view)
    assert screen.kernel.n_polygons == 1
    assert np.diff(screen.kernel.offsets)[0] == 4  # cut into a quadrilateral
    assert screen.culled_behind == 0


def test_an_edge_two_polygons_share_is_cut_at_one_point_for_both():
    # The shared edge runs a -> b in one triangle and b -> a in the other.
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    a, b = eye + f * 4.0 + r * 0.3, eye - f * 1.7 - u * 0.9
    vertices = np.stack([a, b, eye + f * 3 + r * 2, b, a, eye + f * 3 - r * 2])
    screen = _both(vertices, np.array([0, 3, 6], dtype=np.int64), view)
    xy, offsets = screen.kernel.xy, screen.kernel.offsets
    first, second = (set(map(tuple, xy[offsets[i]:offsets[i + 1]])) for i in range(2))
    assert len(first & second) == 2  # a, and the one cut point, bit for bit


def test_a_polygon_the_cut_gives_half_as_many_points_again_is_room_enough():
    # A zigzag whose corners alternate in front of and behind the near plane:
    # cut, it has 3/2 of its points, more than the first try's room.
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    m = 400
    t = np.linspace(-1, 1, m)
    depth = np.where(np.arange(m) % 2 == 0, view.near + 0.4, view.near - 0.4)
    vertices = eye + depth[:, None] * f + t[:, None] * r * 0.3 + (np.abs(t) * 0.2)[:, None] * u
    screen = _both(vertices, np.array([0, m], dtype=np.int64), view)
    assert len(screen.kernel.xy) > m + 64


def test_corners_equally_far_from_the_eye_give_the_first_of_them():
    # An axis-aligned camera keeps view coordinates exact, so corners mirrored
    # about the axis are exactly equally far: the plane's offset h is taken
    # from the first of them.
    camera = Camera(eye=np.array([0.0, 0.0, 6.0]), target=np.zeros(3), up=np.array([0.0, 1.0, 0.0]))
    view = make_view(camera, WIDTH, HEIGHT)
    rng = np.random.default_rng(7)
    tris = []
    for _ in range(50):
        x, y, z = rng.uniform(0.1, 1.5, 3)
        other = rng.uniform(-1.5, 1.5, 3)
        pair = [np.array([x, y, z]), np.array([-x, -y, z])]
        rng.shuffle(pair)
        tris.append(np.insert(np.stack(pair), int(rng.integers(0, 3)), other, axis=0))
    vertices = np.concatenate(tris)
    _both(vertices, np.arange(0, len(vertices) + 1, 3, dtype=np.int64), view)


@pytest.mark.parametrize("name", bench_scenes.SCENES)
def test_the_benchmark_scenes_give_the_numpy_readings_bits(name):
    scene = parse_scene(bench_scenes.scene(name, WIDTH, HEIGHT), name)
    view = make_view(scene.camera, WIDTH, HEIGHT)
    _both(scene.vertices, scene.offsets, view)
    _both(scene.vertices, scene.offsets, view, hidden_back_faces(scene.vertices, scene.offsets, view))


@pytest.mark.parametrize("path", sorted(glob.glob("scenes/*.json")))
def test_the_example_scenes_give_the_numpy_readings_bits(path):
    scene = load_scene(path)
    view = make_view(scene.camera, scene.width, scene.height)
    _both(scene.vertices, scene.offsets, view, hidden_back_faces(scene.vertices, scene.offsets, view))


def test_the_projection_refuses_what_it_cannot_read():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    with pytest.raises(ValueError, match="3 points or more"):
        kernel.project(tri[:2], np.array([0, 2], dtype=np.int64), view)
    with pytest.raises(ValueError, match="offsets end at 3, but there are 2 points"):
        kernel.project(tri[:2], np.array([0, 3], dtype=np.int64), view)
    with pytest.raises(ValueError, match="hidden"):
        kernel.project(tri, np.array([0, 3], dtype=np.int64), view, np.zeros(2, dtype=bool))
    bad = tri.copy()
    bad[1, 2] = np.nan
    with pytest.raises(KernelError):
        kernel.project(bad, np.array([0, 3], dtype=np.int64), view)
    with pytest.raises(ValueError, match="offsets: expected integers, got float64"):
        kernel.project(tri, np.array([0, 3.0]), view)
    empty = kernel.project(np.zeros((0, 3)), np.zeros(1, dtype=np.int64), view)
    assert len(empty.offsets) == 1 and len(empty.xy) == 0


@pytest.mark.parametrize("seed", range(8))
def test_random_scenes_of_every_kind_give_the_numpy_readings_bits(seed):
    # Exact ties of distance to the near plane, corners on it, -0.0, polygons
    # of one repeated point, zigzags across the plane, 1e-130 to 1e99.
    rng = np.random.default_rng(seed)
    done = 0
    while done < 60:
        drawn = random_projection_scene(rng)
        if drawn is None:
            continue
        _both(*drawn)
        done += 1


@pytest.mark.parametrize("seed", range(4))
def test_the_screen_polygons_keep_the_scenes_order(seed):
    # render() takes kernel numbers for scene indices when no polygon was
    # left out: sound only if the kept ones stay in the scene's order.
    rng = np.random.default_rng(100 + seed)
    done = 0
    while done < 40:
        drawn = random_projection_scene(rng)
        if drawn is None:
            continue
        vertices, offsets, view = drawn[:3]
        hidden = rng.random(len(offsets) - 1) < 0.2 if done % 2 else None
        with np.errstate(all="ignore"):
            source = project_polygons(vertices, offsets, view, hidden).source_index
        assert np.all(np.diff(source) > 0)
        assert len(source) == 0 or (source[0] >= 0 and source[-1] < len(offsets) - 1)
        if hidden is not None:
            assert not hidden[source].any()
        done += 1


def _upright_orthographic(size: int = 64) -> Camera:
    # One view unit one pixel, exactly: sx = x + 32, sy = 32 - y.
    return Camera(eye=np.array([0.0, 0.0, 10.0]), target=np.zeros(3), up=np.array([0.0, 1.0, 0.0]),
                  projection="orthographic", scale=size / 2)


def test_a_polygon_touching_the_image_from_outside_is_kept_and_one_beyond_is_not():
    view = make_view(_upright_orthographic(), 64, 64)
    assert (view.ax, view.bx, view.ay, view.by) == (1.0, -32.0, -1.0, 32.0)

    def tri(x0, x1, y0, y1):
        return np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0]])

    touching = [tri(-40, -32, 0, 5), tri(32, 40, 0, 5), tri(0, 5, 32, 40), tri(0, 5, -40, -32)]
    beyond = [tri(-40, -32.5, 0, 5), tri(32.5, 40, 0, 5), tri(0, 5, 32.5, 40), tri(0, 5, -40, -32.5)]
    for polys, kept in ((touching, 4), (beyond, 0)):
        vertices = np.concatenate(polys)
        screen = _both(vertices, np.arange(0, 13, 3, dtype=np.int64), view)
        assert screen.kernel.n_polygons == kept and screen.culled_outside == 4 - kept


def test_a_polygon_of_one_repeated_point_is_dropped():
    view = make_view(_upright_orthographic(), 64, 64)
    point = np.repeat([[1.0, 2.0, 0.0]], 4, axis=0)
    line = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [3.0, 3.0, 0.0]])
    screen = _both(np.concatenate([point, line]), np.array([0, 4, 7], dtype=np.int64), view)
    assert screen.dropped == 2 and screen.kernel.n_polygons == 0


def test_a_corner_exactly_on_the_near_plane_stays_a_corner_of_the_cut_polygon():
    # Upright perspective camera: view depth is 6 - z exactly.  One corner on
    # the plane zv = near, one in front, one behind: the cut keeps the corner
    # on the plane and adds one crossing.
    camera = Camera(eye=np.array([0.0, 0.0, 6.0]), target=np.zeros(3), up=np.array([0.0, 1.0, 0.0]),
                    near=0.5)
    view = make_view(camera, WIDTH, HEIGHT)
    on, front, behind = [0.3, 0.1, 5.5], [-0.7, 0.4, 2.0], [0.9, -0.6, 5.9]
    screen = _both(np.array([on, front, behind]), np.array([0, 3], dtype=np.int64), view)
    assert np.diff(screen.kernel.offsets).tolist() == [4]


def test_an_edge_equally_far_either_side_of_the_near_plane_is_cut_from_its_lower_end():
    # zv = near + d and near - d: a tie, broken by comparing the ends'
    # coordinates, so that the shared edge of two polygons, run either way,
    # is cut at one point.
    camera = Camera(eye=np.array([0.0, 0.0, 6.0]), target=np.zeros(3), up=np.array([0.0, 1.0, 0.0]),
                    near=0.5)
    view = make_view(camera, WIDTH, HEIGHT)
    a, b = [0.1234567, -0.3141592, 5.25], [-0.2718281, 0.1414213, 5.75]  # zv 0.75 and 0.25
    c, d = [0.6, 0.5, 2.0], [-0.6, -0.5, 2.0]
    screen = _both(np.array([a, b, c, b, a, d]), np.array([0, 3, 6], dtype=np.int64), view)
    xy, offsets = screen.kernel.xy, screen.kernel.offsets
    first, second = (set(map(tuple, xy[offsets[i]:offsets[i + 1]])) for i in range(2))
    assert len(first & second) == 2

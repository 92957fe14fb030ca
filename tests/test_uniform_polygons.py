"""The geometry's path for meshes of polygons of one size
(halftone/uniform_polygons.py) gives the general path's bits, on every kind
of polygon the general path treats specially."""
from __future__ import annotations

import numpy as np
import pytest

from halftone import bench_scenes, camera, uniform_polygons
from halftone.camera import make_view, project_any_polygons, project_polygons
from halftone.closed_surfaces import hidden_back_faces
from halftone.scene import Camera, parse_scene
from halftone.uniform_polygons import project_uniform_polygons

WIDTH, HEIGHT = 64, 48


def _bits(a) -> np.ndarray:
    """An array's bytes, so that -0.0 differs from 0.0 and NaN equals NaN."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint8).reshape(-1)


def _assert_same(fast, general):
    assert fast is not None
    for name in ("xy", "offsets", "planes"):
        a, b = getattr(fast.kernel, name), getattr(general.kernel, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        assert np.array_equal(_bits(a), _bits(b)), name
    for name in ("source_index", "normals", "plane_h"):
        a, b = getattr(fast, name), getattr(general, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        assert np.array_equal(_bits(a), _bits(b)), name
    for name in ("dropped", "culled_behind", "culled_outside", "culled_hidden"):
        assert getattr(fast, name) == getattr(general, name), name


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
    cancels, far away and at the largest coordinates a scene may have."""
    eye, (r, u, f) = view.eye, view.basis
    if k == 3:  # any three points are a plane
        polys = eye + f * 6 + rng.normal(size=(n, 3, 3)) * 1.5
    else:
        polys = np.stack([_convex(rng, k, eye + f * 6 + rng.normal(size=3) * 1.5, *_plane_axes(rng),
                                  rng.uniform(0.3, 1.5)) for _ in range(n)])
    kind = rng.integers(0, 10, n)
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
    # None across the near plane (those take the general path: tested below).
    depth = np.min((polys - eye) @ f, axis=1)
    polys += np.maximum(view.near + 0.1 - depth, 0)[:, None, None] * f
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


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("k", [3, 4, 5, 8])
@pytest.mark.parametrize("block", [5, uniform_polygons.BLOCK])
def test_the_uniform_path_gives_the_general_paths_bits(projection, seed, k, block, monkeypatch):
    monkeypatch.setattr(uniform_polygons, "BLOCK", block)
    rng = np.random.default_rng(seed)
    view = make_view(_camera(projection), WIDTH, HEIGHT)
    polys = _awkward_polygons(rng, view, 97, k)
    vertices = polys.reshape(-1, 3)
    offsets = np.arange(0, len(vertices) + 1, k, dtype=np.int64)
    with np.errstate(all="ignore"):
        general = project_any_polygons(vertices, offsets, view)
    # Every kind above, so the comparison is not of ordinary polygons only.
    assert general.dropped > 0 and general.culled_behind > 0 and general.culled_outside > 0
    _assert_same(project_uniform_polygons(vertices, k, view), general)
    hidden = rng.random(len(polys)) < 0.3
    _assert_same(project_uniform_polygons(vertices, k, view, hidden),
                 project_any_polygons(vertices, offsets, view, hidden))
    everything = np.ones(len(polys), dtype=bool)  # nothing left to project
    _assert_same(project_uniform_polygons(vertices, k, view, everything),
                 project_any_polygons(vertices, offsets, view, everything))


def test_self_crossing_quads_take_the_fans_normal_on_both_paths():
    # A bow tie far from the origin: Newell's normal is rounding, the fan's is not.
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    centre = eye + f * 5
    tie = np.stack([centre - r - u, centre + r + u, centre + r - u, centre - r + u]) + 1e3 * f
    vertices = np.concatenate([tie, tie[[1, 2, 3, 0]] + r * 0.1])
    offsets = np.array([0, 4, 8], dtype=np.int64)
    screen = project_uniform_polygons(vertices, 4, view)
    _assert_same(screen, project_any_polygons(vertices, offsets, view))
    assert screen.dropped == 0  # taken for planes, not lines


def test_polygons_exactly_on_the_near_plane_are_behind_it_on_both_paths():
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
        screen = project_uniform_polygons(vertices, k, view)
        _assert_same(screen, project_any_polygons(vertices, offsets, view))
        assert screen.culled_behind == 1 and list(screen.source_index) == [1]


def test_coplanar_triangles_share_their_plane_on_the_uniform_path():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    a, b, c, d = (np.array(p, dtype=float) for p in ([-1, -1, 0.3], [1, -1.1, 0.1], [1.2, 1, -0.2], [-1, 1, 0.0]))
    n = np.cross(b - a, c - a)
    d = d - n * (np.dot(d - a, n) / np.dot(n, n))  # d in the plane of a, b, c
    vertices = np.stack([a, b, c, a, c, d])
    screen = project_uniform_polygons(vertices, 3, view)
    assert screen.kernel.n_polygons == 2
    assert np.array_equal(screen.kernel.planes[0], screen.kernel.planes[1])


def test_a_polygon_across_the_near_plane_takes_the_general_path():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    vertices = np.stack([eye + f * 3 - r, eye + f * 3 + r + u, eye - f * 2 + u])
    offsets = np.array([0, 3], dtype=np.int64)
    assert project_uniform_polygons(vertices, 3, view) is None
    screen = project_polygons(vertices, offsets, view)
    assert screen.kernel.n_polygons == 1
    assert np.diff(screen.kernel.offsets)[0] == 4  # cut into a quadrilateral
    _assert_same(screen, project_any_polygons(vertices, offsets, view))


def test_meshes_take_the_uniform_path_and_other_scenes_do_not(monkeypatch):
    calls = []
    real = uniform_polygons.project_uniform_polygons
    monkeypatch.setattr(uniform_polygons, "project_uniform_polygons",
                        lambda vertices, k, *a: calls.append(k) or real(vertices, k, *a))
    scene = parse_scene(bench_scenes.mesh_1k(WIDTH, HEIGHT), "mesh_1k")
    view = make_view(scene.camera, WIDTH, HEIGHT)
    hidden = hidden_back_faces(scene.vertices, scene.offsets, view)
    assert 0 < np.count_nonzero(hidden) < scene.n_polygons
    screen = project_polygons(scene.vertices, scene.offsets, view, hidden)
    assert calls == [3]
    _assert_same(screen, project_any_polygons(scene.vertices, scene.offsets, view, hidden))
    rng = np.random.default_rng(1)
    many = camera.UNIFORM_MIN_POLYGONS + 1

    def mesh_of(k: int, n: int) -> np.ndarray:
        return np.concatenate([_convex(rng, k, view.eye + view.basis[2] * 5 + rng.normal(size=3),
                                       view.basis[0], view.basis[1], 0.5) for _ in range(n)])

    quads = mesh_of(4, many)
    quad_offsets = np.arange(0, 4 * many + 1, 4, dtype=np.int64)
    _assert_same(project_polygons(quads, quad_offsets, view), project_any_polygons(quads, quad_offsets, view))
    assert calls == [3, 4]
    few = parse_scene(bench_scenes.few_large(WIDTH, HEIGHT), "few_large")  # 6 quads: too few
    project_polygons(few.vertices, few.offsets, make_view(few.camera, WIDTH, HEIGHT))
    mixed = np.concatenate([quads, scene.vertices[:3]])
    project_polygons(mixed, np.append(quad_offsets, quad_offsets[-1] + 3), view)
    project_polygons(mesh_of(9, many), np.arange(0, 9 * many + 1, 9, dtype=np.int64), view)
    assert calls == [3, 4]  # nor mixed sizes, nor more than camera.UNIFORM_MAX corners


def test_corners_equally_far_from_the_eye_are_chosen_as_the_general_path_chooses():
    # An axis-aligned camera keeps view coordinates exact, so corners mirrored
    # about the axis are exactly equally far: the plane's offset h is taken
    # from the first of them on both paths.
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
    offsets = np.arange(0, len(vertices) + 1, 3, dtype=np.int64)
    _assert_same(project_uniform_polygons(vertices, 3, view), project_any_polygons(vertices, offsets, view))

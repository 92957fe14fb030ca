"""The triangle path of the geometry (halftone/triangles.py) gives the general
path's bits, on every kind of triangle the general path treats specially."""
from __future__ import annotations

import numpy as np
import pytest

from halftone import bench_scenes, triangles
from halftone.camera import make_view, project_any_polygons, project_polygons
from halftone.closed_surfaces import hidden_back_faces
from halftone.scene import Camera, parse_scene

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


def _awkward_triangles(rng, view, n: int) -> np.ndarray:
    """n triangles (n, 3, 3) of every kind: ordinary ones in front of the
    eye, wholly behind it, off the image, collinear, with repeated points,
    edge-on, pairs in one plane, and far away."""
    eye, (r, u, f) = view.eye, view.basis
    tris = eye + f * 6 + rng.normal(size=(n, 3, 3)) * 1.5
    kind = rng.integers(0, 9, n)
    for k in np.flatnonzero(kind == 6):  # the next one shares its plane (a split quad)
        if k + 1 < n:
            a, b, c = tris[k]
            tris[k + 1] = np.stack([a, c, a + (c - a) * 0.7 + (b - a) * -0.6])
    for k in np.flatnonzero(kind == 3):  # collinear
        a, b = tris[k, 0], tris[k, 1]
        tris[k, 2] = a + rng.uniform(-2, 2) * (b - a)
    for k in np.flatnonzero(kind == 4):  # a repeated point
        tris[k, 2] = tris[k, int(rng.integers(0, 2))]
    # None across the near plane (those take the general path: tested below).
    depth = np.min((tris - eye) @ f, axis=1)
    tris += np.maximum(view.near + 0.1 - depth, 0)[:, None, None] * f
    for k in np.flatnonzero(kind == 1):  # wholly behind the near plane
        tris[k] = eye + f * rng.uniform(-3, view.near * 0.9) + rng.normal(size=(3, 1)) * (r + u) * 0.2
    for k in np.flatnonzero(kind == 2):  # off the image
        tris[k] += r * 60
    for k in np.flatnonzero(kind == 5):  # edge-on: in a plane through the eye (perspective) or along f
        a, b = tris[k, 0], tris[k, 1]
        side = (a - eye) if view.perspective else f
        tris[k, 2] = a + rng.uniform(0.2, 1) * (b - a) + rng.uniform(0.5, 2) * side
    for k in np.flatnonzero(kind == 7):  # far away
        tris[k] = eye + f * 1e6 + rng.normal(size=(3, 3)) * 2e5
    for k in np.flatnonzero(kind == 8)[::2]:  # at the largest coordinates a scene may have
        tris[k] = eye + f * 1e99 + rng.normal(size=(3, 3)) * 3e98
    return tris


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("block", [5, triangles.BLOCK])
def test_the_triangle_path_gives_the_general_paths_bits(projection, seed, block, monkeypatch):
    monkeypatch.setattr(triangles, "BLOCK", block)
    rng = np.random.default_rng(seed)
    view = make_view(_camera(projection), WIDTH, HEIGHT)
    tris = _awkward_triangles(rng, view, 97)
    vertices = tris.reshape(-1, 3)
    offsets = np.arange(0, len(vertices) + 1, 3, dtype=np.int64)
    general = project_any_polygons(vertices, offsets, view)
    # Every kind above, so the comparison is not of ordinary triangles only.
    assert general.dropped > 0 and general.culled_behind > 0 and general.culled_outside > 0
    _assert_same(triangles.project_triangles(vertices, view), general)
    hidden = rng.random(len(tris)) < 0.3
    _assert_same(triangles.project_triangles(vertices, view, hidden),
                 project_any_polygons(vertices, offsets, view, hidden))
    everything = np.ones(len(tris), dtype=bool)  # nothing left to project
    _assert_same(triangles.project_triangles(vertices, view, everything),
                 project_any_polygons(vertices, offsets, view, everything))


def test_coplanar_triangles_share_their_plane_on_the_triangle_path():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    a, b, c, d = (np.array(p, dtype=float) for p in ([-1, -1, 0.3], [1, -1.1, 0.1], [1.2, 1, -0.2], [-1, 1, 0.0]))
    n = np.cross(b - a, c - a)
    d = d - n * (np.dot(d - a, n) / np.dot(n, n))  # d in the plane of a, b, c
    vertices = np.stack([a, b, c, a, c, d])
    screen = triangles.project_triangles(vertices, view)
    assert screen.kernel.n_polygons == 2
    assert np.array_equal(screen.kernel.planes[0], screen.kernel.planes[1])


def test_a_triangle_across_the_near_plane_takes_the_general_path():
    view = make_view(_camera("perspective"), WIDTH, HEIGHT)
    eye, (r, u, f) = view.eye, view.basis
    vertices = np.stack([eye + f * 3 - r, eye + f * 3 + r + u, eye - f * 2 + u])
    offsets = np.array([0, 3], dtype=np.int64)
    assert triangles.project_triangles(vertices, view) is None
    screen = project_polygons(vertices, offsets, view)
    assert screen.kernel.n_polygons == 1
    assert np.diff(screen.kernel.offsets)[0] == 4  # cut into a quadrilateral
    _assert_same(screen, project_any_polygons(vertices, offsets, view))


def test_a_mesh_takes_the_triangle_path_and_other_scenes_do_not(monkeypatch):
    calls = []
    real = triangles.project_triangles
    monkeypatch.setattr(triangles, "project_triangles", lambda *a: calls.append(1) or real(*a))
    scene = parse_scene(bench_scenes.mesh_1k(WIDTH, HEIGHT), "mesh_1k")
    view = make_view(scene.camera, WIDTH, HEIGHT)
    hidden = hidden_back_faces(scene.vertices, scene.offsets, view)
    assert 0 < np.count_nonzero(hidden) < scene.n_polygons
    screen = project_polygons(scene.vertices, scene.offsets, view, hidden)
    assert calls == [1]
    _assert_same(screen, project_any_polygons(scene.vertices, scene.offsets, view, hidden))
    quads = parse_scene(bench_scenes.few_large(WIDTH, HEIGHT), "few_large")
    project_polygons(quads.vertices, quads.offsets, make_view(quads.camera, WIDTH, HEIGHT))
    mixed = np.concatenate([scene.vertices[:3], quads.vertices[:4]])
    project_polygons(mixed, np.array([0, 3, 7], dtype=np.int64), view)
    assert calls == [1]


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
    _assert_same(triangles.project_triangles(vertices, view), project_any_polygons(vertices, offsets, view))

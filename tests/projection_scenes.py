"""Seeded random scenes for the projection's tests: every kind of polygon
csrc/project.c treats apart, at scales from 1e-130 to 1e99, from cameras
random or upright (whose view coordinates are exact, so that corners lie
exactly on the near plane and distances tie exactly).

``random_projection_scene(rng)`` gives (vertices, offsets, view, hidden), or
None when a draw leaves the coordinate limit of 1e100.  (Written by a
review of the C projection, which found with it every wrong edit of the C
the other tests missed.)
"""
from __future__ import annotations

import numpy as np

from halftone.camera import make_view
from halftone.scene import Camera


def _camera(rng, scale):
    axis = rng.random() < 0.4
    if axis:
        eye = np.array([0.0, 0.0, 6.0]) * scale
        target = np.zeros(3)
        up = np.array([0.0, 1.0, 0.0])
    else:
        eye = rng.normal(size=3) * 5 * scale
        target = rng.normal(size=3) * scale
        up = rng.normal(size=3)
    proj = "perspective" if rng.random() < 0.5 else "orthographic"
    near = float(rng.choice([0.001, 0.5, 1.0, 3.0])) * scale
    return Camera(eye=eye, target=target, up=up, projection=proj, fov=float(rng.uniform(10, 120)),
                  scale=float(rng.uniform(0.5, 5)) * scale, near=near), axis


def _polygon(rng, view, scale, axis):
    eye, (r, u, f) = view.eye, view.basis
    k = int(rng.choice([3, 3, 4, 4, 5, 6, 8, 13, 40, 200]))
    kind = rng.integers(0, 12)
    c = eye + f * rng.uniform(-2, 12) * scale + (r * rng.normal() + u * rng.normal()) * scale
    if kind == 0:  # random planar convex
        a = rng.normal(size=3); a /= np.linalg.norm(a)
        b = np.cross(a, rng.normal(size=3)); b /= np.linalg.norm(b)
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        p = c + scale * rng.uniform(0.1, 3) * (np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b)
    elif kind == 1:  # random points (non-planar)
        p = c + rng.normal(size=(k, 3)) * scale
    elif kind == 2:  # straddling near plane with exact values (axis cam)
        if axis:
            zs = rng.choice([-1.0, 0.0, 1.0, 0.5, -0.5], size=k)
            # view zv = 6*scale - z (eye at z=6s looking -z); near plane at z = 6s - near
            zn = view.eye[2] - view.near
            p = np.stack([rng.choice([-1.0, 1.0, 0.0, -0.0, 0.5], k) * scale,
                          rng.choice([-1.0, 1.0, -0.0, 0.25], k) * scale,
                          zn - zs * scale], axis=1)
        else:
            along = view.near + rng.choice([-1, 0, 1], size=k) * rng.uniform(0, 1, k) * scale
            p = eye + along[:, None] * f + (rng.normal(size=(k, 1)) * r + rng.normal(size=(k, 1)) * u) * scale
    elif kind == 3:  # zigzag across near
        t = np.linspace(-1, 1, k)
        depth = np.where(np.arange(k) % 2 == 0, view.near + 0.4 * scale, view.near - 0.4 * scale)
        p = eye + depth[:, None] * f + t[:, None] * r * 0.3 * scale + (np.abs(t) * 0.2 * scale)[:, None] * u
    elif kind == 4:  # collinear / repeated
        a, b = c, c + rng.normal(size=3) * scale
        p = a + np.sort(rng.uniform(-2, 2, k))[:, None] * (b - a)
        if rng.random() < 0.5:
            p[rng.integers(0, k)] = p[0]
    elif kind == 5:  # all the same point
        p = np.repeat(c[None], k, axis=0)
    elif kind == 6:  # edge-on through the eye
        a, b = c, c + rng.normal(size=3) * scale
        side = (a - eye) if view.perspective else f
        t = np.sort(rng.uniform(0, 1, k))
        p = a + t[:, None] * (b - a) + np.sin(np.pi * t)[:, None] * rng.uniform(0.5, 2) * side
    elif kind == 7:  # self-crossing
        ang = rng.uniform(0, 2 * np.pi, k)
        a = rng.normal(size=3); a /= np.linalg.norm(a)
        b = np.cross(a, rng.normal(size=3)); b /= np.linalg.norm(b)
        p = c + scale * (np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b)
        p += f * rng.choice([0, 1e3, 1e6]) * scale
    elif kind == 8:  # exactly-on-near plane (axis) or small
        if axis:
            zn = view.eye[2] - view.near
            p = np.stack([rng.normal(size=k) * scale, rng.normal(size=k) * scale, np.full(k, zn)], axis=1)
            if rng.random() < 0.5:
                p[rng.integers(0, k), 2] -= scale * rng.choice([1, -1])
        else:
            p = c + rng.normal(size=(k, 3)) * scale * 1e-9
    elif kind == 9:  # signed zeros, integer-ish coordinates
        p = rng.integers(-2, 3, size=(k, 3)).astype(float) * scale
        p[rng.random((k, 3)) < 0.3] = -0.0
    elif kind == 10:  # symmetric crossing: tie in distance to near
        if axis:
            zn = view.eye[2] - view.near
            d = rng.choice([0.5, 1.0, 0.25]) * scale
            p = np.array([[rng.normal() * scale, rng.normal() * scale, zn - d],
                          [rng.normal() * scale, rng.normal() * scale, zn + d],
                          [rng.normal() * scale, rng.normal() * scale, zn - d * 2]])
            if k > 3:
                p = np.concatenate([p, p[:1] + rng.normal(size=(k - 3, 3)) * scale * np.array([1, 1, 0])])
        else:
            p = c + rng.normal(size=(k, 3)) * scale
    else:  # huge/far
        p = eye + f * 1e6 * scale + rng.normal(size=(k, 3)) * 2e5 * scale
    return np.asarray(p, dtype=float)


def random_projection_scene(rng):
    scale = float(rng.choice([1.0, 1.0, 1e-130, 1e-100, 1e90, 1e99, 2.0 ** -400, 3.7e50]))
    cam, axis = _camera(rng, scale)
    w, h = int(rng.integers(1, 100)), int(rng.integers(1, 100))
    view = make_view(cam, w, h)
    n = int(rng.integers(1, 40))
    polys = [_polygon(rng, view, scale, axis) for _ in range(n)]
    # coplanar duplicates and shared edges
    for _ in range(int(rng.integers(0, 4))):
        i = int(rng.integers(0, n))
        q = polys[i].copy()
        if rng.random() < 0.5:
            q = q[::-1].copy()
        else:
            q = np.roll(q, int(rng.integers(0, len(q))), axis=0)
        polys.append(q)
    if np.abs(np.concatenate(polys)).max() > 1e100:
        return None
    order = rng.permutation(len(polys))
    polys = [polys[i] for i in order]
    vertices = np.concatenate(polys)
    offsets = np.zeros(len(polys) + 1, dtype=np.int64)
    np.cumsum([len(p) for p in polys], out=offsets[1:])
    hidden = None
    r = rng.random()
    if r < 0.3:
        hidden = rng.random(len(polys)) < 0.3
    elif r < 0.35:
        hidden = np.zeros(len(polys), dtype=bool)
    return vertices, offsets, view, hidden

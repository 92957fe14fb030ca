"""Deterministic generators of the benchmark suite.

Every generator returns a plain scene dict that uses only the fixed core keys
of ``scene-format.md`` (``width``, ``height``, ``camera``, ``polygons`` with
``vertices`` and ``color``), so the same dict can be fed to
``halftone.scene.parse_scene``, written to JSON, or given to the numpy
z-buffer yardstick in :mod:`halftone.zbuffer`.

All geometry is built with numpy and turned into lists with ``.tolist()``
in one go; coordinates are rounded to 6 decimals so the scenes are the same
on every platform (libm differences stay below the rounding) and the JSON
stays compact.  Every scene sits fully in front of its eye (no near
clipping is ever needed).

Scenes:

``few_large``   6 large rectangles, tilted so that they cross each other,
                covering most of the frame (area-heavy, polygon-light).
``cubes``       4 interpenetrating rotated cubes, 6 quads each (24 quads).
``mesh_1k``     closed bumpy torus, 1 000 triangles.
``mesh_10k``    closed bumpy torus, 10 000 triangles.
``mesh_100k``   closed bumpy torus, 100 000 triangles.

The torus is tilted towards the camera so the near part of the tube hides
part of the far part and the hole, and the bumps hide each other near the
silhouette: real self-occlusion, not a flat grid.
"""

from __future__ import annotations

import math
from typing import Callable, Dict

import numpy as np

__all__ = [
    "few_large",
    "cubes",
    "mesh_1k",
    "mesh_10k",
    "mesh_100k",
    "torus_mesh",
    "suite",
    "SCENES",
]

_DECIMALS = 6


def _rot(ax: float, ay: float, az: float) -> np.ndarray:
    """Rotation matrix R = Rz @ Ry @ Rx for angles in degrees."""
    ax, ay, az = (math.radians(a) for a in (ax, ay, az))
    cx, sx = math.cos(ax), math.sin(ax)
    cy, sy = math.cos(ay), math.sin(ay)
    cz, sz = math.cos(az), math.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]], dtype=float)
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]], dtype=float)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]], dtype=float)
    return rz @ ry @ rx


def _scene(width: int, height: int, camera: dict, polys: np.ndarray,
           colors=None) -> dict:
    """Build a scene dict from a (N, k, 3) vertex array (one k for all)."""
    verts = np.round(np.asarray(polys, dtype=float), _DECIMALS).tolist()
    if colors is None:
        polygons = [{"vertices": v} for v in verts]
    else:
        cols = np.round(np.asarray(colors, dtype=float), 3).tolist()
        polygons = [{"vertices": v, "color": c} for v, c in zip(verts, cols)]
    return {
        "width": int(width),
        "height": int(height),
        "camera": camera,
        "polygons": polygons,
    }


def few_large(width: int = 512, height: int = 512) -> dict:
    """About 6 large tilted rectangles that overlap and cut through each other.

    They are all centred near the origin with different tilts, so every pair
    interpenetrates along a line that crosses much of the frame; together
    they cover most of the image.
    """
    # (half-width, half-height, centre, rotation angles in degrees)
    specs = [
        (2.6, 1.6, (0.0, 0.0, 0.0), (0.0, 25.0, 0.0)),
        (2.4, 1.8, (0.2, 0.3, 0.1), (35.0, -20.0, 10.0)),
        (2.2, 1.5, (-0.3, -0.2, -0.2), (-30.0, 10.0, 60.0)),
        (2.5, 1.4, (0.1, -0.4, 0.3), (20.0, 40.0, -35.0)),
        (2.0, 2.0, (-0.2, 0.4, -0.3), (-45.0, -35.0, 20.0)),
        (2.8, 1.2, (0.0, 0.1, 0.0), (60.0, 5.0, 100.0)),
    ]
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                       dtype=float)
    polys = []
    for hw, hh, c, ang in specs:
        local = corners * np.array([hw, hh, 0.0])
        polys.append(local @ _rot(*ang).T + np.asarray(c))
    colors = [(0.9, 0.3, 0.3), (0.3, 0.8, 0.3), (0.3, 0.4, 0.9),
              (0.9, 0.8, 0.2), (0.8, 0.3, 0.8), (0.2, 0.8, 0.8)]
    camera = {"eye": [0.0, 0.0, 6.5], "target": [0.0, 0.0, 0.0],
              "up": [0.0, 1.0, 0.0], "fov": 45}
    return _scene(width, height, camera, np.array(polys), colors)


def cubes(width: int = 512, height: int = 512) -> dict:
    """Four rotated cubes (6 quads each) that cut into each other."""
    # unit cube faces as corner indices into the 8 corners (+-1)^3
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1)
                  for z in (-1, 1)], dtype=float)
    faces = np.array([
        [0, 1, 3, 2],  # x = -1
        [4, 6, 7, 5],  # x = +1
        [0, 4, 5, 1],  # y = -1
        [2, 3, 7, 6],  # y = +1
        [0, 2, 6, 4],  # z = -1
        [1, 5, 7, 3],  # z = +1
    ])
    # (half-size, centre, rotation angles)
    specs = [
        (0.9, (-0.6, -0.3, 0.0), (20.0, 30.0, 0.0)),
        (0.8, (0.5, -0.4, 0.3), (-15.0, 50.0, 25.0)),
        (0.7, (0.0, 0.6, -0.2), (40.0, -20.0, 35.0)),
        (0.6, (0.1, 0.0, 0.7), (10.0, 70.0, -40.0)),
    ]
    polys, colors = [], []
    palette = np.array([(0.9, 0.4, 0.3), (0.4, 0.8, 0.4), (0.4, 0.5, 0.9),
                        (0.9, 0.85, 0.3)])
    for k, (h, ctr, ang) in enumerate(specs):
        v = (c * h) @ _rot(*ang).T + np.asarray(ctr)
        polys.append(v[faces])
        # a slightly different shade per face so faces are told apart
        shade = 0.7 + 0.05 * np.arange(6)[:, None]
        colors.append(np.clip(palette[k] * shade, 0, 1))
    camera = {"eye": [1.5, 1.9, 4.3], "target": [0.0, 0.0, 0.0],
              "up": [0.0, 1.0, 0.0], "fov": 45}
    return _scene(width, height, camera, np.concatenate(polys),
                  np.concatenate(colors))


def torus_mesh(nu: int, nv: int, major: float = 1.0, minor: float = 0.42,
               bump: float = 0.22, ku: int = 7, kv: int = 4,
               tilt: float = 55.0) -> np.ndarray:
    """Closed bumpy torus as a (2*nu*nv, 3, 3) array of triangles.

    ``nu`` samples go around the big circle, ``nv`` around the tube; the
    grid wraps in both directions, so the mesh is closed.  The tube radius
    is modulated by ``1 + bump*sin(ku*u)*cos(kv*v)`` and the whole torus is
    tilted by ``tilt`` degrees about x, towards the viewer on +z.
    """
    u = np.arange(nu) * (2 * np.pi / nu)
    v = np.arange(nv) * (2 * np.pi / nv)
    uu, vv = np.meshgrid(u, v, indexing="ij")          # (nu, nv)
    rr = minor * (1.0 + bump * np.sin(ku * uu) * np.cos(kv * vv))
    ring = major + rr * np.cos(vv)
    pts = np.stack([ring * np.cos(uu), ring * np.sin(uu), rr * np.sin(vv)],
                   axis=-1)                              # (nu, nv, 3)
    pts = pts @ _rot(-tilt, 0.0, 0.0).T
    i = np.arange(nu)
    j = np.arange(nv)
    i1 = (i + 1) % nu
    j1 = (j + 1) % nv
    a = pts[i[:, None], j[None, :]]
    b = pts[i1[:, None], j[None, :]]
    c = pts[i1[:, None], j1[None, :]]
    d = pts[i[:, None], j1[None, :]]
    t1 = np.stack([a, b, c], axis=2).reshape(-1, 3, 3)
    t2 = np.stack([a, c, d], axis=2).reshape(-1, 3, 3)
    tris = np.empty((2 * nu * nv, 3, 3))
    tris[0::2] = t1
    tris[1::2] = t2
    return tris


_MESH_CAMERA = {"eye": [0.0, 0.0, 3.7], "target": [0.0, 0.0, 0.0],
                "up": [0.0, 1.0, 0.0], "fov": 45}


def _mesh(width: int, height: int, nu: int, nv: int) -> dict:
    return _scene(width, height, dict(_MESH_CAMERA), torus_mesh(nu, nv))


def mesh_1k(width: int = 512, height: int = 512) -> dict:
    """Bumpy torus, 25 x 20 grid: 1 000 triangles."""
    return _mesh(width, height, 25, 20)


def mesh_10k(width: int = 512, height: int = 512) -> dict:
    """Bumpy torus, 100 x 50 grid: 10 000 triangles."""
    return _mesh(width, height, 100, 50)


def mesh_100k(width: int = 512, height: int = 512) -> dict:
    """Bumpy torus, 250 x 200 grid: 100 000 triangles."""
    return _mesh(width, height, 250, 200)


SCENES: Dict[str, Callable[[int, int], dict]] = {
    "few_large": few_large,
    "cubes": cubes,
    "mesh_1k": mesh_1k,
    "mesh_10k": mesh_10k,
    "mesh_100k": mesh_100k,
}


def suite(width: int = 512, height: int = 512) -> Dict[str, dict]:
    """All benchmark scenes at one image size, by name."""
    return {name: gen(width, height) for name, gen in SCENES.items()}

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
``interpenetrating``  16 large triangles through a common centre, each
                tilted differently, so every pair cuts through the other:
                many lines of intersection, few polygons.
``slivers``     48 long thin wedges (from about 1/20 of a pixel to a few
                pixels wide at 160x120) crossing each other in depth over
                a back plate: the aliasing worst case.

``mesh_<N>`` (e.g. ``mesh_3k``, ``mesh_30000``) is the same torus with about
N triangles (:func:`mesh_n`); :func:`scene` resolves such names as well as the
ones in ``SCENES``.  :func:`flat_colors` gives every polygon of a scene its own
8-bit colour (the anti-aliasing benchmark's flat-colour scenes).

The torus is tilted towards the camera so the near part of the tube hides
part of the far part and the hole, and the bumps hide each other near the
silhouette: real self-occlusion, not a flat grid.
"""

from __future__ import annotations

import math
import re
from typing import Callable, Dict, Sequence

import numpy as np

__all__ = [
    "few_large",
    "cubes",
    "mesh_1k",
    "mesh_10k",
    "mesh_100k",
    "interpenetrating",
    "slivers",
    "mesh_n",
    "torus_mesh",
    "scene",
    "known",
    "flat_colors",
    "distinct_colors",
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


def interpenetrating(width: int = 512, height: int = 512) -> dict:
    """16 large triangles through (about) one centre, each turned its own way.

    The orientations follow fixed irrational-looking steps, so no two are
    parallel and every pair crosses along a segment: the picture is mostly
    lines of intersection, the case where pixel-centre sampling and
    painter-style renderers go wrong.
    """
    n = 16
    k = np.arange(n, dtype=float)
    ax = (k * 47.0) % 160.0 - 80.0
    ay = (k * 73.0) % 160.0 - 80.0
    az = (k * 137.508) % 360.0
    size = 2.5 + 0.4 * np.cos(k * 1.7)
    # an equilateral triangle of circumradius 1 in the z = 0 plane
    base = np.array([[math.cos(a), math.sin(a), 0.0]
                     for a in (math.pi / 2, math.pi / 2 + 2 * math.pi / 3,
                               math.pi / 2 + 4 * math.pi / 3)])
    polys = []
    for i in range(n):
        ctr = 0.25 * np.array([math.cos(i * 2.4), math.sin(i * 2.4),
                               math.cos(i * 1.3)])
        polys.append((base * size[i]) @ _rot(ax[i], ay[i], az[i]).T + ctr)
    hue = k / n
    colors = np.stack([0.5 + 0.45 * np.cos(2 * np.pi * (hue + s))
                       for s in (0.0, 1 / 3, 2 / 3)], axis=1)
    camera = {"eye": [0.0, 0.0, 6.5], "target": [0.0, 0.0, 0.0],
              "up": [0.0, 1.0, 0.0], "fov": 45}
    return _scene(width, height, camera, np.array(polys), colors)


def slivers(width: int = 512, height: int = 512) -> dict:
    """48 long thin wedges over a back plate.

    Each wedge runs most of the way across the frame, from a base of width
    ``w`` to a point; the widths go from about 0.002 to 0.15 world units
    (the frame is about 5.4 units high, so at 160x120 about 1/20 of a pixel
    to a few pixels).  The wedges lean in depth, alternately, so they cross
    each other in front and behind; the plate (polygon 0) sits behind all.
    """
    n = 48
    # turned a little, so that no edge is parallel to the pixel rows
    plate = (np.array([[-3.4, -2.6, 0.0], [3.4, -2.6, 0.0],
                       [3.4, 2.6, 0.0], [-3.4, 2.6, 0.0]])
             @ _rot(8.0, -6.0, 7.0).T + np.array([0.0, 0.0, -1.2]))[None]
    k = np.arange(n, dtype=float)
    theta = k * (math.pi * (3.0 - math.sqrt(5.0)))      # golden angle
    d = np.stack([np.cos(theta), np.sin(theta), np.zeros(n)], axis=1)
    nrm = np.stack([-np.sin(theta), np.cos(theta), np.zeros(n)], axis=1)
    off = (((k * 0.618034) % 1.0) - 0.5)[:, None] * 2.0 * nrm
    half = (1.6 + 0.8 * ((k * 0.381966) % 1.0))[:, None]
    w = (0.002 * (75.0 ** ((k % 12) / 11.0)))[:, None]    # 0.002 .. 0.15
    lean = np.where(k % 2 == 0, 0.45, -0.45)[:, None]
    ez = np.array([0.0, 0.0, 1.0])
    p0 = off + half * d + 0.5 * w * nrm + lean * ez
    p1 = off + half * d - 0.5 * w * nrm + lean * ez
    p2 = off - half * d - lean * ez
    tris = np.stack([p0, p1, p2], axis=1)
    camera = {"eye": [0.0, 0.0, 6.5], "target": [0.0, 0.0, 0.0],
              "up": [0.0, 1.0, 0.0], "fov": 45}
    # two lists of different vertex counts: build the polygons by hand
    plate_scene = _scene(width, height, camera, plate, [(0.35, 0.35, 0.4)])
    wedge_cols = np.stack([0.55 + 0.4 * np.cos(k * 0.9),
                           0.55 + 0.4 * np.cos(k * 0.9 + 2.1),
                           0.55 + 0.4 * np.cos(k * 0.9 + 4.2)], axis=1)
    wedges = _scene(width, height, camera, tris, wedge_cols)
    plate_scene["polygons"].extend(wedges["polygons"])
    return plate_scene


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


def mesh_n(n: int, width: int = 512, height: int = 512) -> dict:
    """The bumpy torus with about ``n`` triangles (exactly ``2*nu*nv``,
    ``nu/nv`` about 1.25 as for ``mesh_1k`` and ``mesh_100k``)."""
    n = max(18, int(n))
    nv = max(3, int(round(math.sqrt(n / 2.5))))
    nu = max(3, int(round(n / (2.0 * nv))))
    return _mesh(width, height, nu, nv)


SCENES: Dict[str, Callable[[int, int], dict]] = {
    "few_large": few_large,
    "cubes": cubes,
    "mesh_1k": mesh_1k,
    "mesh_10k": mesh_10k,
    "mesh_100k": mesh_100k,
}

#: Generators that are not part of the core suite (``suite()``, the core
#: benchmark) but are used by the anti-aliasing benchmark.
EXTRA_SCENES: Dict[str, Callable[[int, int], dict]] = {
    "interpenetrating": interpenetrating,
    "slivers": slivers,
}

_MESH_NAME = re.compile(r"^mesh_(\d+)(k?)$")


def scene(name: str, width: int = 512, height: int = 512) -> dict:
    """The scene called ``name``: one of ``SCENES`` or ``EXTRA_SCENES``, or
    ``mesh_<N>`` / ``mesh_<N>k``, the torus with about N (thousand)
    triangles.  Raises KeyError for an unknown name."""
    gen = SCENES.get(name) or EXTRA_SCENES.get(name)
    if gen is not None:
        return gen(width, height)
    m = _MESH_NAME.match(name)
    if m:
        return mesh_n(int(m.group(1)) * (1000 if m.group(2) else 1),
                      width, height)
    raise KeyError(name)


def known(name: str) -> bool:
    """Whether :func:`scene` knows ``name``."""
    return (name in SCENES or name in EXTRA_SCENES
            or _MESH_NAME.match(name) is not None)


def distinct_colors(n: int, avoid: Sequence[float] = (0.0, 0.0, 0.0)
                    ) -> np.ndarray:
    """``n`` different 8-bit colours (multiples of 1/255), as (n, 3) floats.

    Colour i is the 24-bit code ``(i * 0x9E3779B1 + 0x5BD1E9) mod 2**24``
    (an odd multiplier: one-to-one for i < 2**24), split into bytes, so
    neighbouring indices get unrelated colours.  The colour ``avoid`` (the
    background) is never given: a polygon that would get it gets another
    unused code.  Being on the 8-bit grid, the colours survive an 8-bit
    renderer's output exactly.
    """
    if n > (1 << 24) - 1:
        raise ValueError("at most 2**24 - 1 distinct 8-bit colours")
    i = np.arange(n, dtype=np.int64)
    code = (i * 0x9E3779B1 + 0x5BD1E9) & 0xFFFFFF
    a = np.round(np.asarray(avoid, dtype=float) * 255).astype(np.int64)
    bad = (a[0] << 16) | (a[1] << 8) | a[2]
    hit = np.flatnonzero(code == bad)
    if hit.size:
        used = set(code.tolist())
        spare = next(c for c in range(1 << 24) if c not in used)
        code[hit] = spare
    rgb = np.stack([(code >> 16) & 255, (code >> 8) & 255, code & 255],
                   axis=1)
    return rgb / 255.0


def flat_colors(scene_dict: dict, background=(0.0, 0.0, 0.0)) -> dict:
    """A copy of a scene in which every polygon has its own colour
    (:func:`distinct_colors`) and the background is ``background``."""
    out = dict(scene_dict)
    polys = scene_dict.get("polygons", [])
    cols = distinct_colors(len(polys), background).tolist()
    out["polygons"] = [dict(p, color=c) for p, c in zip(polys, cols)]
    out["background"] = [float(v) for v in background]
    return out


def suite(width: int = 512, height: int = 512) -> Dict[str, dict]:
    """All benchmark scenes at one image size, by name."""
    return {name: gen(width, height) for name, gen in SCENES.items()}

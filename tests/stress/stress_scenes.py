"""Scenes built to break hidden-surface code, as plain scene dicts (shared/scene-format.md).

Each builder takes no argument (its randomness is seeded inside) and returns a
scene dict; ``SCENES`` maps a name to its builder.  The stress tests check every
one against the brute-force reference (tests/reference.py) on the
visible-polygon map.

Many scenes use ``pixel_camera``: an orthographic camera looking along +z
whose world x, y are exactly the screen's pixel coordinates (y down), so that
vertices and edges can be put exactly on square boundaries and pixel centres.
"""
from __future__ import annotations

import math

import numpy as np

from random_scenes import planar_polygon, random_scene


def pixel_camera(width: int, height: int, depth: float = 100.0) -> dict:
    """Orthographic camera with screen (sx, sy) == world (x, y) exactly; zv = z + depth.

    Exact only when width / height is a power of two (the aspect is then exact).
    """
    return {"eye": [width / 2, height / 2, -depth], "target": [width / 2, height / 2, 0.0],
            "up": [0.0, -1.0, 0.0], "projection": "orthographic", "scale": height / 2}


def _scene(width, height, camera, polys, colors=None):
    rng = np.random.default_rng(len(polys) * 7919 + width)
    out = []
    for i, v in enumerate(polys):
        c = colors[i] if colors is not None else float(rng.uniform(0.2, 1.0))
        out.append({"vertices": np.asarray(v, dtype=np.float64).tolist(), "color": c})
    return {"width": width, "height": height, "background": 0, "camera": camera, "polygons": out}


def _rect(x0, y0, x1, y1, z):
    return [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]


def _sliver(p, q, width, z0, z1):
    """A triangle from p to q (2D pixel points), `width` pixels wide at q, depths z0, z1."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    d = q - p
    n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    a, b = q + n * width / 2, q - n * width / 2
    return [[p[0], p[1], z0], [a[0], a[1], z1], [b[0], b[1], z1]]


# --- Slivers -------------------------------------------------------------------

def slivers_long():
    """Triangles a thousandth of a pixel wide and about 3000 pixels long, nearly
    horizontal, across a 1024 x 32 image and far beyond it, over a backdrop."""
    rng = np.random.default_rng(11)
    W, H = 1024, 32
    polys = [_rect(-10, -10, W + 10, H + 10, 50.0)]
    for _ in range(60):
        y0, y1 = rng.uniform(-4, H + 4, 2)
        x0 = rng.uniform(-1500, -500)
        p, q = (x0, y0), (x0 + rng.uniform(2500, 3500), y1)
        polys.append(_sliver(p, q, 1e-3, *rng.uniform(0, 40, 2)))
    return _scene(W, H, pixel_camera(W, H), polys)


def slivers_any_angle():
    """Thousand-pixel slivers (1e-3 px wide) at every angle, in perspective, crossing each other."""
    rng = np.random.default_rng(12)
    polys = []
    for _ in range(150):
        c = rng.uniform(-1, 1, 3) * [1.0, 1.0, 0.5]
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        length = rng.uniform(20, 40)            # world units: thousands of pixels
        p, q = c - d * length / 2, c + d * length / 2
        side = np.cross(d, rng.normal(size=3))
        side *= 1e-3 * 0.02 / np.linalg.norm(side)  # ~1e-3 px at the image's scale
        polys.append(np.stack([p, q + side, q - side]))
    polys.append(np.array([[-30, -30, -3], [30, -30, -3], [30, 30, -3], [-30, 30, -3]], float))
    camera = {"eye": [0.3, 0.2, 6.0], "target": [0, 0, 0], "up": [0.1, 1, 0], "fov": 25}
    return _scene(128, 128, camera, polys)


def slivers_on_centres():
    """Slivers 1e-3 px wide and 4000 px long centred exactly on rows, columns and
    diagonals of pixel centres (so each covers every centre along it), stacked in
    depth and crossing each other, over a backdrop."""
    W = H = 64
    polys = [_rect(-1, -1, W + 1, H + 1, 60.0)]
    for k in range(0, 64, 3):
        c = k + 0.5
        polys.append(_sliver((-2000, c), (2000, c), 1e-3, 10.0 + k * 0.3, 10.0 + k * 0.3))   # a row
        polys.append(_sliver((c, -2000), (c, 2000), 1e-3, 30.0 - k * 0.3, 5.0 + k * 0.2))     # a column
    for k in range(-60, 61, 8):   # diagonals through centres (j + 0.5, i + 0.5), i - j = k
        polys.append(_sliver((-2000 + 0.5, -2000 + 0.5 + k), (2000 + 0.5, 2000 + 0.5 + k), 1e-3,
                             20.0 + k * 0.1, 20.0))
    return _scene(W, H, pixel_camera(W, H), polys)


# --- Near-coplanar and coplanar ---------------------------------------------------

def _tilted_frame(rng):
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    e1 = np.cross(n, rng.normal(size=3))
    e1 /= np.linalg.norm(e1)
    return n, e1, np.cross(n, e1)


def decals():
    """Decals 1e-6 in front of (and behind) tilted walls, several layers deep, in perspective."""
    rng = np.random.default_rng(21)
    polys = []
    for wall in range(3):
        n, e1, e2 = _tilted_frame(rng)
        if n[2] < 0:
            n = -n
        centre = rng.uniform(-0.4, 0.4, 3)
        wall_poly = [centre + 1.5 * (a * e1 + b * e2) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        polys.append(np.array(wall_poly))
        for layer in range(1, 6):
            for _ in range(3):
                c2 = rng.uniform(-1, 1, 2)
                p = planar_polygon(rng, str(rng.choice(["quad", "star", "radial"])), np.zeros(3), 0.5)
                # The outline in the wall's plane, then lifted by a multiple of 1e-6.
                local = np.stack([(p - p.mean(0)) @ e1, (p - p.mean(0)) @ e2], axis=1)
                offset = (layer if rng.uniform() < 0.7 else -layer) * 1e-6
                polys.append(centre + (c2[0] + local[:, :1]) * e1 + (c2[1] + local[:, 1:]) * e2 + offset * n)
    camera = {"eye": [0.2, -0.3, 5.0], "target": [0, 0, 0], "fov": 40}
    return _scene(96, 96, camera, polys)


def decals_orthographic():
    """Decals 1e-6 apart on planes at grazing angles, orthographic."""
    rng = np.random.default_rng(22)
    polys = []
    for wall in range(4):
        n, e1, e2 = _tilted_frame(rng)
        centre = rng.uniform(-0.3, 0.3, 3)
        polys.append(np.array([centre + 2 * (a * e1 + b * e2) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]))
        for layer in range(1, 4):
            c2 = rng.uniform(-1, 1, 2)
            s = rng.uniform(0.3, 0.8)
            polys.append(np.array([centre + (c2[0] + s * a) * e1 + (c2[1] + s * b) * e2 + layer * 1e-6 * n
                                   for a, b in ((-1, -1), (1, -1), (0.3, 1))]))
    camera = {"eye": [0.5, 0.4, 6.0], "target": [0, 0, 0], "projection": "orthographic", "scale": 1.6}
    return _scene(96, 96, camera, polys)


# --- Square boundaries and pixel centres ------------------------------------------

def on_square_boundaries():
    """Edges and vertices exactly on the boundaries of the squares of every level
    (multiples of 32, 16, ..., 1) and on pixel centres (k + 1/2), in a 64 x 64 image."""
    W = H = 64
    polys = [_rect(-8, -8, 72, 72, 90.0)]
    z = 10.0
    for level, step in enumerate((32, 16, 8, 4, 2, 1)):
        for k in range(0, 64, step * 2):
            polys.append(_rect(k, k, k + step, 64 - k, z + level + k * 0.01))
    for k in range(0, 64, 4):   # vertices on pixel centres, edges through them
        polys.append([[k + 0.5, 0.5, 5.0 + k * 0.01], [63.5, k + 0.5, 5.0], [k + 0.5, 63.5, 6.0]])
    polys.append([[0.5, 0.5, 1.0], [63.5, 63.5, 1.0], [0.5, 63.5, 2.0]])  # the diagonal through centres
    polys.append([[32, 0, 3.0], [64, 32, 3.0], [32, 64, 3.0], [0, 32, 3.0]])  # a diamond on square corners
    return _scene(W, H, pixel_camera(W, H), polys)


def on_square_boundaries_interpenetrating():
    """Planes that cross each other exactly along square boundaries and pixel-centre lines."""
    W = H = 32
    polys = []
    # z = x - 16 and z = 16 - x cross at x = 16, a level-1 boundary; z = y - 8.5 and z = 8.5 - y at y = 8.5.
    polys.append([[-1, -1, -17], [33, -1, 17], [33, 33, 17], [-1, 33, -17]])
    polys.append([[-1, -1, 17], [33, -1, -17], [33, 33, -17], [-1, 33, 17]])
    polys.append([[-1, -1, -9.5 - 5], [33, -1, -9.5 - 5], [33, 33, 24.5 - 5], [-1, 33, 24.5 - 5]])
    polys.append([[-1, -1, 9.5 - 5], [33, -1, 9.5 - 5], [33, 33, -24.5 - 5], [-1, 33, -24.5 - 5]])
    return _scene(W, H, pixel_camera(W, H, depth=200.0), polys)


def root_sized():
    """Polygons exactly the root square (64, for a 64 x 32 image), exactly the image,
    and half the root, in front of each other."""
    W, H = 64, 32
    polys = [_rect(0, 0, 64, 64, 30.0), _rect(0, 0, W, H, 40.0), _rect(0, 0, 32, 32, 20.0),
             _rect(32, 0, 64, 32, 25.0), _rect(0, 0, 64, 64, 35.0),
             [[0, 0, 10.0], [64, 0, 10.0], [0, 64, 10.0]]]
    return _scene(W, H, pixel_camera(W, H), polys)


def root_sized_odd():
    """A 33 x 17 image (root 64): polygons as large as the root square and as the image."""
    W, H = 33, 17
    camera = {"eye": [16.5, 8.5, -100.0], "target": [16.5, 8.5, 0.0], "up": [0.0, -1.0, 0.0],
              "projection": "orthographic", "scale": 8.5}
    polys = [_rect(0, 0, 64, 64, 30.0), _rect(0, 0, W, H, 40.0), _rect(16, 0, 64, 64, 20.0),
             _rect(0, 8, 33, 17, 10.0)]
    return _scene(W, H, camera, polys)


# --- Edge-on, near plane, behind the eye ---------------------------------------------

def edge_on():
    """Polygons whose planes pass through the eye (perspective) or along the view, and
    polygons a hair away from edge-on, among ordinary ones."""
    rng = np.random.default_rng(41)
    eye = np.array([0.3, -0.2, 5.0])
    polys = []
    for _ in range(40):   # planes through the eye: they project to a line
        a, b = rng.normal(size=3), rng.normal(size=3)
        pts = [eye + s * a + t * b for s, t in rng.uniform(-3, 3, (4, 2))]
        n = np.cross(a, b)
        tri = np.array(pts[:3])  # in a plane through the eye; the near plane cuts what is behind
        polys.append(tri)
        # nearly edge-on: tilted by 1e-7 out of the plane through the eye
        polys.append(tri + np.outer([0, 1e-7, -1e-7], n / np.linalg.norm(n)))
    for _ in range(30):
        polys.append(planar_polygon(rng, "quad", rng.uniform(-1, 1, 3), 0.6))
    camera = {"eye": eye.tolist(), "target": [0, 0, 0], "fov": 50}
    return _scene(80, 80, camera, polys)


def edge_on_orthographic():
    """Polygons parallel to the view direction (orthographic: edge-on everywhere)."""
    rng = np.random.default_rng(42)
    polys = []
    for _ in range(40):
        x, y = rng.uniform(-1, 1, 2)
        dx, dy = rng.normal(size=2) * 0.5
        z0, z1 = sorted(rng.uniform(-2, 2, 2))
        polys.append([[x, y, z0], [x + dx, y + dy, z0], [x + dx, y + dy, z1], [x, y, z1]])
    for _ in range(30):
        polys.append(planar_polygon(rng, "radial", rng.uniform(-1, 1, 3), 0.6))
    camera = {"eye": [0, 0, 6.0], "target": [0, 0, 0], "projection": "orthographic", "scale": 1.5}
    return _scene(80, 80, camera, polys)


def crossing_near_plane():
    """A floor, walls and posts that reach from far in front to behind the eye; some
    vertices exactly on the near plane."""
    rng = np.random.default_rng(43)
    near = 0.0625
    polys = [np.array([[-50, -1, -50], [50, -1, -50], [50, -1, 50], [-50, -1, 50]], float),
             np.array([[-3, -1, -60], [-3, -1, 40], [-3, 4, 40], [-3, 4, -60]], float),
             np.array([[2.5, -1, 40], [2.5, -1, -60], [2.5, 4, -60], [2.5, 4, 40]], float)]
    for _ in range(60):
        c = rng.uniform([-3, -1, -20], [3, 3, 8])
        polys.append(planar_polygon(rng, str(rng.choice(["quad", "star", "L", "bowtie"])), c, 1.5))
    # vertices exactly on the near plane (zv = 5 - z = near, exactly in binary)
    polys.append(np.array([[-1, -0.5, 5 - near], [1, -0.5, 5 - near], [0.5, 0.5, -3]], float))
    polys.append(np.array([[-0.5, 0.2, 5 - near], [0.7, -0.7, 5 - near], [0.0, 0.0, 8.0]], float))
    polys.append(np.array([[-0.5, 0.2, 5 - near], [0.2, 0.9, 5 - near], [0.7, -0.7, 5 - near]], float))
    camera = {"eye": [0, 0.5, 5], "target": [0, 0.5, 0], "fov": 90, "near": near}
    return _scene(96, 72, camera, polys)


def reaching_far_from_the_eye():
    """Wedges from behind the eye to a million units away, cut by a near plane of
    1e-6: their planes pass within 1e-6 of the eye, their centroids are 1e6
    off, and where they are seen their depth is barely past the near plane.
    (These found three faults: an edge-on test against the centroid dropped
    such a wedge, a plane offset from the centroid and a near-plane cut
    interpolated from the far end lost the digits that matter near the eye.)"""
    rng = np.random.default_rng(5)
    for _ in range(4):  # the fourth draw of this sequence is the one that found them
        polys = []
        for k in range(30):
            a = rng.normal(size=3)
            a[2] = -abs(a[2]) - 0.2
            start = np.array([0, 0, 5.0]) + rng.normal(size=3) * 0.01
            far = start + a * 1e6
            side = np.cross(a, rng.normal(size=3))
            side /= np.linalg.norm(side)
            behind = start - a * 0.5
            polys.append(np.array([behind + side * 0.3, far + side * 1e5 * rng.uniform(0.1, 1),
                                   far - side * 1e5 * rng.uniform(0.1, 1), behind - side * 0.3]))
    polys.append(np.array([[-1e3, -1e3, -10], [1e3, -1e3, -10], [1e3, 1e3, -10], [-1e3, 1e3, -10.0]]))
    camera = {"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 60, "near": 1e-6}
    return _scene(96, 96, camera, polys)


def behind_the_eye():
    """Large polygons wholly behind the eye (which a projection without clipping would
    mirror onto the screen), and some straddling it, around a few in front."""
    rng = np.random.default_rng(44)
    polys = []
    for _ in range(30):   # behind: zv < 0 everywhere (eye at z = 5 looking at -z)
        c = rng.uniform([-3, -3, 6], [3, 3, 20])
        quad = planar_polygon(rng, "quad", c, rng.uniform(1, 20))
        quad[:, 2] += max(0.0, 5.01 - quad[:, 2].min())  # wholly behind the eye's plane z = 5
        polys.append(quad)
    for _ in range(20):
        c = rng.uniform([-2, -2, -3], [2, 2, 2])
        polys.append(planar_polygon(rng, "radial", c, 0.8))
    for _ in range(10):   # straddling the eye's plane
        c = rng.uniform([-2, -2, 4], [2, 2, 6])
        polys.append(planar_polygon(rng, "triangle", c, 3.0))
    camera = {"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 60}
    return _scene(80, 80, camera, polys)


def _icosphere(subdivisions: int) -> list:
    t = (1 + math.sqrt(5)) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
             (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [np.array(v, float) / np.linalg.norm(v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        cache, new_faces = {}, []

        def mid(i, j):
            key = (min(i, j), max(i, j))
            if key not in cache:
                m = verts[i] + verts[j]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    return [np.stack([verts[a], verts[b], verts[c]]) for a, b, c in faces]


def eye_inside_mesh():
    """The eye inside a closed triangle mesh (a sphere of 320 triangles sharing their
    edges exactly), with a few polygons inside it too: every pixel sees something."""
    rng = np.random.default_rng(45)
    centre = np.array([0.1, -0.2, 0.3])
    polys = [centre + 3.0 * tri for tri in _icosphere(2)]
    for _ in range(15):
        polys.append(planar_polygon(rng, "star", centre + rng.uniform(-1.5, 1.5, 3), 0.5))
    camera = {"eye": (centre + [0.2, 0.1, 0.4]).tolist(), "target": (centre + [1, 0.5, -2]).tolist(),
              "fov": 100}
    return _scene(96, 96, camera, polys)


def eye_inside_box_orthographic():
    """Orthographic view from inside a box: faces behind the view plane are cut at near."""
    s = 2.0
    c = [[-s, -s, -s], [s, -s, -s], [s, s, -s], [-s, s, -s], [-s, -s, s], [s, -s, s], [s, s, s], [-s, s, s]]
    faces = [(0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 3, 7, 4)]
    polys = [[c[i] for i in f] for f in faces]
    rng = np.random.default_rng(46)
    for _ in range(10):
        polys.append(planar_polygon(rng, "quad", rng.uniform(-1, 1, 3), 0.5))
    camera = {"eye": [0.1, 0.2, 0.3], "target": [0.5, 0.3, -1], "projection": "orthographic",
              "scale": 2.5, "near": 0.01}
    return _scene(80, 80, camera, polys)


# --- Depth complexity ------------------------------------------------------------------

def deep_stack():
    """400 large polygons stacked over every pixel, slightly tilted so that they
    interpenetrate their neighbours."""
    rng = np.random.default_rng(51)
    polys = []
    for k in range(400):
        z = -k * 0.01
        tilt = rng.normal(size=2) * 0.02
        quad = np.array([[x, y, z + tilt[0] * x + tilt[1] * y] for x, y in ((-4, -4), (4, -4), (4, 4), (-4, 4))])
        polys.append(quad)
    rng.shuffle(polys)
    camera = {"eye": [0.0, 0.0, 6.0], "target": [0, 0, 0], "fov": 40}
    return _scene(64, 64, camera, polys)


def deep_stack_one_pixel():
    """500 polygons whose only common point is one pixel, nearest last, in a tiny image."""
    rng = np.random.default_rng(52)
    polys = []
    for k in range(500):
        a = rng.uniform(0, 2 * math.pi)
        r = rng.uniform(5, 30)
        # triangles all covering pixel (7, 7) of a 16 x 16 pixel-camera image
        pts = [(7.5 + r * math.cos(a + t), 7.5 + r * math.sin(a + t)) for t in (0, 2.1, 4.2)]
        polys.append([[x, y, 80.0 - k * 0.1 + 0.001 * (x - 7.5)] for x, y in pts])
    return _scene(16, 16, pixel_camera(16, 16), polys)


# --- Concave, many vertices, degenerate runs ------------------------------------------

def _spiral(n, turns, r0, r1, width):
    t = np.linspace(0, 1, n)
    ang = 2 * math.pi * turns * t
    r = r0 + (r1 - r0) * t
    outer = np.stack([(r + width) * np.cos(ang), (r + width) * np.sin(ang)], axis=1)
    inner = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    return np.concatenate([outer, inner[::-1]])


def _place(outline2d, centre, e1, e2):
    return centre + outline2d[:, :1] * e1 + outline2d[:, 1:2] * e2


def many_vertices():
    """Concave polygons of up to 4000 vertices: a spiral, a comb and a wavy star."""
    e1, e2 = np.array([1.0, 0.2, 0.1]), np.array([-0.1, 1.0, 0.3])
    e1 /= np.linalg.norm(e1)
    e2 -= (e2 @ e1) * e1
    e2 /= np.linalg.norm(e2)
    polys = [_place(_spiral(2000, 4.5, 0.1, 1.6, 0.12), np.array([0, 0, 0.0]), e1, e2)]
    teeth = 250
    comb = [(-1.8, -1.8)]
    for k in range(teeth):
        x0 = -1.8 + 3.6 * k / teeth
        x1 = x0 + 3.6 / teeth / 2
        comb += [(x0, 1.5), (x1, 1.5), (x1, -1.5)]
    comb += [(1.8, -1.5), (1.8, -1.8)]
    polys.append(_place(np.array(comb), np.array([0, 0, -0.5]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0.2])))
    ang = np.linspace(0, 2 * math.pi, 3000, endpoint=False)
    r = 1.2 + 0.4 * np.sin(37 * ang)
    polys.append(_place(np.stack([r * np.cos(ang), r * np.sin(ang)], 1), np.array([0.3, 0.2, 0.4]),
                        np.array([1.0, 0, 0.3]) / math.hypot(1, 0.3), np.array([0, 1.0, 0])))
    camera = {"eye": [0.4, 0.3, 6.0], "target": [0, 0, 0], "fov": 45}
    return _scene(64, 64, camera, polys)


def degenerate_runs():
    """Collinear runs (edges cut into many collinear points), repeated vertices (many
    times in a row, and the first again at the end), and self-touching outlines:
    a figure eight meeting at a vertex, a keyhole whose slit edges coincide, a
    polygon whose boundary doubles back over itself."""
    rng = np.random.default_rng(61)
    polys = []
    # a square whose every edge is a run of 200 collinear points, a few repeated
    side = np.linspace(-1, 1, 200, endpoint=False)
    ring = np.concatenate([np.stack([side, -np.ones_like(side)], 1), np.stack([np.ones_like(side), side], 1),
                           np.stack([-side, np.ones_like(side)], 1), np.stack([-np.ones_like(side), -side], 1)])
    ring = np.repeat(ring, rng.integers(1, 4, len(ring)), axis=0)
    polys.append(_place(np.vstack([ring, ring[:1]]), np.array([-0.8, 0.6, 0.0]), np.array([0.6, 0, 0.1]),
                        np.array([0, 0.6, 0.2])))
    # figure eight: two triangles meeting at one vertex
    fig8 = np.array([[0, 0], [1, 0.6], [1, -0.6], [0, 0], [-1, 0.5], [-1, -0.7]])
    polys.append(_place(fig8, np.array([0.8, 0.7, 0.2]), np.array([0.7, 0.1, 0]), np.array([0, 0.7, 0.1])))
    # keyhole: an annulus as one outline, its cut edges coinciding
    ang = np.linspace(0, 2 * math.pi, 120)
    outer = np.stack([np.cos(ang), np.sin(ang)], 1)
    keyhole = np.vstack([outer, 0.5 * outer[::-1]])
    polys.append(_place(keyhole, np.array([-0.7, -0.8, 0.3]), np.array([0.8, 0, 0]), np.array([0, 0.8, 0.3])))
    # doubling back: out along a line and back over the same points, then round
    back = np.array([[0, 0], [1, 0], [1.5, 0], [1, 0], [1, 1], [0, 1], [0, 0.5], [0.5, 0.5], [0, 0.5]])
    polys.append(_place(back - 0.5, np.array([0.9, -0.7, -0.1]), np.array([1.0, 0, 0.2]), np.array([0, 1.0, 0])))
    # a triangle with every vertex repeated three times
    tri = np.repeat(np.array([[0, 0], [1.2, 0.1], [0.3, 1.0]]), 3, axis=0)
    polys.append(_place(tri - 0.5, np.array([0, 0, 0.5]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0.4])))
    polys.append(np.array([[-3, -3, -1], [3, -3, -1], [3, 3, -1], [-3, 3, -1]], float))
    camera = {"eye": [0.2, 0.1, 6.0], "target": [0, 0, 0], "fov": 40}
    return _scene(96, 96, camera, polys)


def self_touching_on_centres():
    """Self-touching outlines whose touching points and doubled edges lie on pixel centres."""
    W = H = 32
    polys = [_rect(-1, -1, 33, 33, 50.0)]
    # bow tie crossing at a pixel centre; figure eight touching at a pixel centre
    polys.append([[2.5, 2.5, 10], [14.5, 14.5, 10], [14.5, 2.5, 10], [2.5, 14.5, 10]])
    polys.append([[16.5, 8.5, 12], [22.5, 2.5, 12], [28.5, 8.5, 12], [22.5, 14.5, 12], [16.5, 8.5, 12],
                  [16.5, 8.5, 12], [10.5, 20.5, 12], [22.5, 20.5, 12]])
    # a comb with slits exactly one pixel-centre wide, along square boundaries
    comb = [[0, 16, 20.0]]
    for k in range(8):
        comb += [[2 * k * 2, 31, 20.0], [2 * k * 2 + 2, 31, 20.0], [2 * k * 2 + 2, 20, 20.0], [2 * k * 2 + 4, 20, 20.0]]
    comb += [[32, 16, 20.0]]
    polys.append(comb)
    return _scene(W, H, pixel_camera(W, H), polys)


# --- Random scenes, for the scale and translation checks ------------------------------

def random_perspective():
    return random_scene(701, n_polygons=150, projection="perspective", width=64, height=64,
                        placement="outside")


def random_orthographic():
    return random_scene(702, n_polygons=150, projection="orthographic", width=64, height=64,
                        placement="outside")


def random_inside():
    return random_scene(703, n_polygons=200, projection="perspective", width=64, height=64,
                        placement="inside")


SCENES = {f.__name__: f for f in (
    slivers_long, slivers_any_angle, slivers_on_centres, decals, decals_orthographic,
    on_square_boundaries, on_square_boundaries_interpenetrating, root_sized, root_sized_odd,
    edge_on, edge_on_orthographic, crossing_near_plane, reaching_far_from_the_eye, behind_the_eye, eye_inside_mesh,
    eye_inside_box_orthographic, deep_stack, deep_stack_one_pixel, many_vertices,
    degenerate_runs, self_touching_on_centres, random_perspective, random_orthographic,
    random_inside)}


# --- Transformations that must not change the map --------------------------------------

def scaled(scene: dict, factor: float) -> dict:
    """The same scene with every length (vertices, camera, light positions) times ``factor``."""
    out = dict(scene)
    out["polygons"] = [{**p, "vertices": (np.asarray(p["vertices"]) * factor).tolist()} for p in scene["polygons"]]
    cam = dict(scene.get("camera", {}))
    cam.setdefault("eye", [0.0, 0.0, 5.0])
    cam.setdefault("target", [0.0, 0.0, 0.0])
    cam["eye"] = (np.asarray(cam["eye"], float) * factor).tolist()
    cam["target"] = (np.asarray(cam["target"], float) * factor).tolist()
    cam["near"] = cam.get("near", 0.001) * factor
    if cam.get("projection") == "orthographic":
        cam["scale"] = cam.get("scale", 1.0) * factor
    out["camera"] = cam
    return out


def translated(scene: dict, offset) -> dict:
    """The same scene moved by ``offset``, camera and all."""
    offset = np.asarray(offset, dtype=np.float64)
    out = dict(scene)
    out["polygons"] = [{**p, "vertices": (np.asarray(p["vertices"]) + offset).tolist()} for p in scene["polygons"]]
    cam = dict(scene.get("camera", {}))
    cam["eye"] = (np.asarray(cam.get("eye", [0.0, 0.0, 5.0]), float) + offset).tolist()
    cam["target"] = (np.asarray(cam.get("target", [0.0, 0.0, 0.0]), float) + offset).tolist()
    out["camera"] = cam
    return out

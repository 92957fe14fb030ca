"""Seeded generators of random scene dicts for the correctness tests.

Every scene uses only the keys of /work/shared/scene-format.md.  Polygons are
built as 2D outlines (triangles, convex quads, stars, L- and U-shapes, random
concave star-shaped outlines, and self-crossing pentagrams / heptagrams /
bow-ties) that are mapped into a random 3D plane, so they are planar up to
rounding and never degenerate.  Triangle fans that share vertices exactly (not
coplanar) are mixed in, to catch cracks along shared edges.  The polygons are
packed into one cube so they cross each other in depth; the camera either
looks at the cube from outside (sometimes with a near plane that cuts through
it) or sits among the polygons so that many cross the near plane and extend
behind the eye.

Coordinates are kept as full float64 values (no rounding): rounding would make
polygons slightly non-planar, and then two correct renderers could disagree.
"""
from __future__ import annotations

import math

import numpy as np

SHAPES = ("triangle", "quad", "star", "L", "U", "radial", "pentagram", "heptagram", "bowtie")
# Relative frequencies of the shapes above; self-crossing ones are rarer.
_SHAPE_WEIGHTS = np.array([4, 4, 3, 2, 2, 3, 1, 0.5, 0.5], dtype=np.float64)


def _unit(rng) -> np.ndarray:
    while True:
        v = rng.normal(size=3)
        n = np.linalg.norm(v)
        if n > 1e-3:
            return v / n


def _area2d(p: np.ndarray) -> float:
    q = np.roll(p, -1, axis=0)
    return 0.5 * float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))


def outline(rng, shape: str) -> np.ndarray:
    """A 2D outline (k, 2), 3 <= k <= 12, of radius about 1, centred near 0."""
    if shape == "triangle":
        while True:
            ang = np.sort(rng.uniform(0, 2 * math.pi, 3))
            p = np.stack([np.cos(ang), np.sin(ang)], axis=1) * rng.uniform(0.5, 1.0, (3, 1))
            if abs(_area2d(p)) > 0.15:
                return p
    if shape == "quad":
        while True:
            ang = np.sort(rng.uniform(0, 2 * math.pi, 4))
            if np.min(np.diff(np.r_[ang, ang[0] + 2 * math.pi])) < 0.5:
                continue
            return np.stack([np.cos(ang), np.sin(ang)], axis=1) * rng.uniform(0.6, 1.0)
    if shape == "star":  # k points -> 2k vertices (6..12)
        k = int(rng.integers(3, 7))
        ang = rng.uniform(0, 2 * math.pi) + np.arange(2 * k) * math.pi / k
        rad = np.where(np.arange(2 * k) % 2 == 0, 1.0, rng.uniform(0.25, 0.6))
        return np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
    if shape == "L":
        w, h = rng.uniform(1.0, 2.0, 2)
        t = rng.uniform(0.25, 0.6) * min(w, h)
        p = np.array([[0, 0], [w, 0], [w, t], [t, t], [t, h], [0, h]], dtype=np.float64)
        return (p - [w / 2, h / 2]) / max(w, h) * 1.6
    if shape == "U":
        w, h = rng.uniform(1.0, 2.0, 2)
        t = rng.uniform(0.2, 0.35) * w
        b = rng.uniform(0.2, 0.5) * h
        p = np.array([[0, 0], [w, 0], [w, h], [w - t, h], [w - t, b], [t, b], [t, h], [0, h]],
                     dtype=np.float64)
        return (p - [w / 2, h / 2]) / max(w, h) * 1.6
    if shape == "radial":  # random star-shaped outline, usually concave
        k = int(rng.integers(5, 13))
        while True:
            ang = np.sort(rng.uniform(0, 2 * math.pi, k))
            if np.min(np.diff(np.r_[ang, ang[0] + 2 * math.pi])) > 0.12:
                break
        rad = rng.uniform(0.3, 1.0, k)
        return np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
    if shape in ("pentagram", "heptagram"):  # {5/2}, {7/3}: centre has winding 2 / 3
        k, step = (5, 2) if shape == "pentagram" else (7, 3)
        ang = rng.uniform(0, 2 * math.pi) + (np.arange(k) * step % k) * 2 * math.pi / k
        p = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        return p * rng.uniform(0.8, 1.2, (1, 2))  # a little stretch keeps it generic
    if shape == "bowtie":
        if rng.uniform() < 0.5:
            # This one has zero net signed area (its lobes cancel): a plane
            # normal taken from the signed area (Newell) vanishes here.
            a, b = rng.uniform(0.5, 1.0, 2)
            s = rng.uniform(0.3, 0.8)
            return np.array([[-a, -s], [a, s], [a, -s * b], [-a, s * b]], dtype=np.float64)
        x = rng.uniform(0.5, 1.0, 2)
        y = rng.uniform(0.3, 0.8, 4)
        return np.array([[-x[0], -y[0]], [x[1], y[1]], [x[1], -y[2]], [-x[0], y[3]]])
    raise ValueError(f"unknown shape {shape!r}")


def planar_polygon(rng, shape: str, centre: np.ndarray, size: float) -> np.ndarray:
    """Vertices (k, 3) of a 2D outline of the given shape placed in a random plane."""
    p = outline(rng, shape)
    e1 = _unit(rng)
    e2 = np.cross(e1, _unit(rng))
    while np.linalg.norm(e2) < 1e-2:
        e2 = np.cross(e1, _unit(rng))
    e2 /= np.linalg.norm(e2)
    return centre + size * (p[:, :1] * e1 + p[:, 1:2] * e2)


def triangle_fan(rng, centre: np.ndarray, size: float) -> list:
    """Triangles (apex, ring[i], ring[i+1]) sharing their vertices exactly.

    The ring is bent out of its plane, so neighbouring triangles are not
    coplanar but meet along exactly shared edges.
    """
    m = int(rng.integers(3, 8))
    e1 = _unit(rng)
    e2 = np.cross(e1, _unit(rng))
    e2 /= np.linalg.norm(e2)
    e3 = np.cross(e1, e2)
    ang = rng.uniform(0, 2 * math.pi) + np.arange(m) * 2 * math.pi / m + rng.uniform(-0.3, 0.3, m) / m
    rad = rng.uniform(0.6, 1.0, m)
    lift = rng.uniform(-0.4, 0.4, m)
    ring = centre + size * ((rad * np.cos(ang))[:, None] * e1 + (rad * np.sin(ang))[:, None] * e2
                            + lift[:, None] * e3)
    apex = centre + size * rng.uniform(-0.5, 0.5) * e3
    # Close the fan only sometimes: an open fan has a free boundary too.
    closed = bool(rng.integers(0, 2))
    count = m if closed else m - 1
    return [np.stack([apex, ring[i], ring[(i + 1) % m]]) for i in range(count)]


def _camera(rng, projection: str, placement: str, centre, scale) -> dict:
    up = _unit(rng)
    if placement == "inside":
        # Eye among the polygons: many of them cross the near plane.
        eye = centre + scale * rng.uniform(-0.4, 0.4, 3)
        target = eye + _unit(rng) * scale
        near = None if rng.uniform() < 0.7 else scale * rng.uniform(0.01, 0.1)
    else:
        dist = scale * rng.uniform(2.5, 5.0)
        eye = centre + _unit(rng) * dist
        target = centre + scale * rng.uniform(-0.3, 0.3, 3)
        # Sometimes a near plane that slices through the cube of polygons.
        near = None if rng.uniform() < 0.6 else dist * rng.uniform(0.7, 1.0)
    while np.linalg.norm(np.cross(target - eye, up)) < 0.1 * np.linalg.norm(target - eye):
        up = _unit(rng)
    cam = {"eye": eye.tolist(), "target": target.tolist(), "up": up.tolist(),
           "projection": projection}
    if projection == "perspective":
        if placement == "inside":
            cam["fov"] = float(rng.uniform(40.0, 100.0))
        else:  # roughly frame the cube of polygons
            half = math.degrees(math.atan(1.3 * scale / np.linalg.norm(target - eye)))
            cam["fov"] = float(min(2.0 * half * rng.uniform(0.7, 1.3), 120.0))
    else:
        cam["scale"] = float(scale * rng.uniform(0.6, 1.4))
    if near is not None:
        cam["near"] = float(near)
    return cam


def random_scene(seed: int, n_polygons: int = 200, projection: str = "perspective",
                 width: int = 96, height: int = 96, placement: str | None = None,
                 fans: bool = True) -> dict:
    """A seeded random scene dict with exactly ``n_polygons`` polygons.

    ``placement`` is "outside" (camera looks at the cube of polygons) or
    "inside" (eye among the polygons); None picks one from the seed.
    """
    if projection not in ("perspective", "orthographic"):
        raise ValueError(f"unknown projection {projection!r}")
    rng = np.random.default_rng(seed)
    if placement is None:
        placement = "inside" if rng.uniform() < 0.4 else "outside"
    if placement not in ("inside", "outside"):
        raise ValueError(f"unknown placement {placement!r}")

    # Random overall placement and scale, so nothing depends on unit-sized scenes.
    centre = rng.uniform(-5.0, 5.0, 3)
    scale = float(10.0 ** rng.uniform(-0.5, 0.7))

    polys = []
    weights = _SHAPE_WEIGHTS / _SHAPE_WEIGHTS.sum()
    while len(polys) < n_polygons:
        c = centre + scale * rng.uniform(-1.0, 1.0, 3)
        size = scale * rng.uniform(0.08, 0.45)
        if fans and rng.uniform() < 0.06:
            polys.extend(triangle_fan(rng, c, size)[: n_polygons - len(polys)])
        else:
            polys.append(planar_polygon(rng, str(rng.choice(SHAPES, p=weights)), c, size))

    polygons = []
    for v in polys:
        if rng.uniform() < 0.8:
            color = float(rng.uniform(0.1, 1.0))
        else:
            color = rng.uniform(0.0, 1.0, 3).tolist()
        polygons.append({"vertices": v.tolist(), "color": color})

    return {
        "width": int(width),
        "height": int(height),
        "background": 0,
        "camera": _camera(rng, projection, placement, centre, scale),
        "polygons": polygons,
    }

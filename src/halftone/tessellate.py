"""Curved surfaces as planar polygons (the paper's CONCLUSION: "curved surfaces").

An item of the scene's ``objects`` list with ``primitive`` instead of ``mesh``
is a surface tessellated here, in its own (local) frame; the object's
``translate``, ``rotate``, ``scale`` or ``matrix``, ``color`` and ``material``
apply as to a mesh.  Every polygon made is planar (the renderer needs it):
quads where the four corners lie in one plane, triangles otherwise.

| primitive  | keys (defaults)                                              | the surface |
|------------|--------------------------------------------------------------|-------------|
| `sphere`   | `radius` (1), `segments` ([24, 12]: around, pole to pole)    | centre at the origin, poles on the y axis |
| `cylinder` | `radius` (1), `radius_top` (= radius; 0 makes a cone), `height` (1), `segments` (24), `caps` (true) | axis along y, from y = 0 to y = height |
| `torus`    | `radius` (1), `tube` (0.25), `segments` ([32, 12]: around, around the tube) | around the y axis, in the x-z plane |
| `grid`     | `z` (rows of samples) with `x`, `y` ([x0, x1], [y0, y1]: the ranges the columns and rows span, default 0..n-1), or `points` (rows of [x, y, z]); `values`, `value_range`, `colormap` | a surface z = f(x, y), or any grid of points |

``segments`` (a whole number, or a pair) is the fineness: a sphere of
``[24, 12]`` is 24 x 12 facets.  A ``grid`` cell whose four samples are not
coplanar is split into two triangles along its shorter diagonal.

``values`` (rows of numbers, as many as the samples) gives the surface a
fourth variable, shown by hue as in the paper's Figure 6: each polygon is
coloured by the mean of its corners' values through ``colormap`` "paper",
red for the high end of ``value_range`` (default: the values' least and
greatest), through orange, yellow and yellow-green, to green for the low
end.  The object's ``color`` is then not used.
"""
from __future__ import annotations

import math

import numpy as np

PRIMITIVES = ("sphere", "cylinder", "torus", "grid")
PRIMITIVE_KEYS = {"primitive", "radius", "radius_top", "height", "segments", "caps", "tube",
                  "x", "y", "z", "points", "values", "value_range", "colormap"}
_KEYS = {
    "sphere": {"radius", "segments"},
    "cylinder": {"radius", "radius_top", "height", "segments", "caps"},
    "torus": {"radius", "tube", "segments"},
    "grid": {"x", "y", "z", "points", "values", "value_range", "colormap"},
}
MAX_SEGMENTS = 4096
MAX_SAMPLES = 1 << 22
COPLANAR = 1e-9   # a cell is one quad when its fourth corner is this close (relative) to the others' plane


def primitive_polygons(check, obj: dict, path: str):
    """Local vertices (m, 3), vertex counts (k,) and per-polygon colours (k, 3) or None."""
    kind = obj["primitive"]
    if not isinstance(kind, str) or kind not in PRIMITIVES:
        listed = ", ".join(f'"{p}"' for p in PRIMITIVES)
        check.fail(f"{path}.primitive", f"expected one of {listed}, got {_kind(kind)}")
    stray = sorted((set(obj) & PRIMITIVE_KEYS) - _KEYS[kind] - {"primitive"})
    if stray:
        check.fail(f"{path}.{stray[0]}", f"not a key of a {kind} (its keys: {', '.join(sorted(_KEYS[kind]))})")
    if "mesh" in obj or "format" in obj:
        check.fail(path, "give either mesh or primitive, not both")
    if kind == "sphere":
        nu, nv = _segments(check, obj, path, (24, 12), (3, 2))
        return (*sphere(_positive(check, obj, "radius", 1.0, path), nu, nv), None)
    if kind == "cylinder":
        n = _segments(check, obj, path, 24, 3)
        radius = _positive(check, obj, "radius", 1.0, path)
        top = check.number(obj.get("radius_top", radius), f"{path}.radius_top", 0)
        caps = obj.get("caps", True)
        if not isinstance(caps, bool):
            check.fail(f"{path}.caps", f"expected true or false, got {_kind(caps)}")
        return (*cylinder(radius, top, _positive(check, obj, "height", 1.0, path), n, caps), None)
    if kind == "torus":
        nu, nv = _segments(check, obj, path, (32, 12), (3, 3))
        radius = _positive(check, obj, "radius", 1.0, path)
        tube = _positive(check, obj, "tube", 0.25, path)
        return (*torus(radius, tube, nu, nv), None)
    return _grid(check, obj, path)


# --- The surfaces ----------------------------------------------------------------

def _circle(n: int, start: float = 0.0):
    """cos and sin of n angles around the circle (math, not numpy: the same bits everywhere)."""
    angles = [start + 2.0 * math.pi * i / n for i in range(n)]
    return np.array([math.cos(a) for a in angles]), np.array([math.sin(a) for a in angles])


def _rings_to_quads(rings: np.ndarray, closed_rows: bool):
    """Quads between consecutive rings (rows of points, each ring closed around)."""
    rows, n = rings.shape[:2]
    pairs = rows if closed_rows else rows - 1
    r0 = np.arange(pairs)
    r1 = (r0 + 1) % rows
    i0 = np.arange(n)
    i1 = (i0 + 1) % n
    quads = np.stack([rings[r0][:, i0], rings[r0][:, i1], rings[r1][:, i1], rings[r1][:, i0]], axis=2)
    return quads.reshape(-1, 3)


def sphere(radius: float, nu: int, nv: int):
    """Latitude-longitude facets: triangles at the poles, planar quads (isosceles trapezoids) between."""
    cu, su = _circle(nu)
    lat = [math.pi * j / nv for j in range(1, nv)]
    y = np.array([math.cos(a) for a in lat]) * radius
    ring_r = np.array([math.sin(a) for a in lat]) * radius
    rings = np.stack([ring_r[:, None] * cu[None, :], np.repeat(y[:, None], nu, axis=1),
                      ring_r[:, None] * su[None, :]], axis=2)            # (nv - 1, nu, 3)
    north, south = np.array([0.0, radius, 0.0]), np.array([0.0, -radius, 0.0])
    i0, i1 = np.arange(nu), (np.arange(nu) + 1) % nu
    top = np.stack([np.broadcast_to(north, (nu, 3)), rings[0][i1], rings[0][i0]], axis=1).reshape(-1, 3)
    bottom = np.stack([rings[-1][i0], rings[-1][i1], np.broadcast_to(south, (nu, 3))], axis=1).reshape(-1, 3)
    middle = _rings_to_quads(rings, False) if nv > 2 else np.zeros((0, 3))
    vertices = np.concatenate([top, middle, bottom])
    counts = np.concatenate([np.full(nu, 3), np.full(nu * (nv - 2), 4), np.full(nu, 3)]).astype(np.int64)
    return vertices, counts


def cylinder(radius: float, radius_top: float, height: float, n: int, caps: bool):
    """Side quads around the y axis (a cone's are triangles), and caps as n-gons."""
    c, s = _circle(n)
    bottom = np.stack([radius * c, np.zeros(n), radius * s], axis=1)
    top = np.stack([radius_top * c, np.full(n, height), radius_top * s], axis=1)
    i0, i1 = np.arange(n), (np.arange(n) + 1) % n
    parts, counts = [], []
    if radius_top > 0:
        parts.append(np.stack([bottom[i0], bottom[i1], top[i1], top[i0]], axis=1).reshape(-1, 3))
        counts.append(np.full(n, 4))
    else:
        apex = np.broadcast_to(np.array([0.0, height, 0.0]), (n, 3))
        parts.append(np.stack([bottom[i0], bottom[i1], apex], axis=1).reshape(-1, 3))
        counts.append(np.full(n, 3))
    if caps:
        parts.append(bottom)
        counts.append([n])
        if radius_top > 0:
            parts.append(top[::-1])
            counts.append([n])
    return np.concatenate(parts), np.concatenate(counts).astype(np.int64)


def torus(radius: float, tube: float, nu: int, nv: int):
    cu, su = _circle(nu)
    cv, sv = _circle(nv)
    ring = radius + tube * cv                                   # distance from the axis, per tube angle
    rings = np.stack([ring[None, :] * cu[:, None], np.broadcast_to(tube * sv, (nu, nv)),
                      ring[None, :] * su[:, None]], axis=2)     # (nu, nv, 3): rows around the axis
    return _rings_to_quads(rings, True), np.full(nu * nv, 4, dtype=np.int64)


def grid_polygons(points: np.ndarray, values=None):
    """Cells of a (rows, cols, 3) grid: a quad where planar, else two triangles
    along the shorter diagonal.  Returns vertices, counts and, with ``values``
    (rows, cols), each polygon's mean corner value."""
    p00, p01 = points[:-1, :-1], points[:-1, 1:]
    p11, p10 = points[1:, 1:], points[1:, :-1]
    corners = np.stack([p00, p01, p11, p10], axis=2).reshape(-1, 4, 3)
    # Distance of the fourth corner from the plane of the first three, against the cell's size.
    a, b, c, d = corners[:, 0], corners[:, 1], corners[:, 2], corners[:, 3]
    normal = np.cross(b - a, c - a)
    size2 = _sq(c - a) + _sq(d - b)
    planar = np.abs(_dot(normal, d - a)) <= COPLANAR * size2 * np.sqrt(size2 + 1e-300)
    planar &= _sq(normal) > 0
    v = None
    if values is not None:
        v = np.stack([values[:-1, :-1], values[:-1, 1:], values[1:, 1:], values[1:, :-1]], axis=2).reshape(-1, 4)
    split_ac = _sq(c - a) <= _sq(d - b)       # the shorter diagonal
    # Corner patterns per cell: a quad, or two triangles split along a-c or b-d.
    patterns = np.array([[0, 1, 2, 3, -1, -1], [0, 1, 2, 0, 2, 3], [0, 1, 3, 1, 2, 3]])
    kind = np.where(planar, 0, np.where(split_ac, 1, 2))
    n_vertices = np.where(planar, 4, 6)
    cell = np.repeat(np.arange(len(corners)), n_vertices)
    slot = np.arange(len(cell)) - np.repeat(np.cumsum(n_vertices) - n_vertices, n_vertices)
    local = patterns[kind[cell], slot]
    vertices = corners[cell, local]
    polygons_per_cell = np.where(planar, 1, 2)
    counts = np.where(np.repeat(planar, polygons_per_cell), 4, 3).astype(np.int64)
    means = None
    if v is not None:
        corner_values = v[cell, local]
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]) if len(counts) else np.zeros(0, np.int64)
        means = np.add.reduceat(corner_values, starts) / counts if len(counts) else np.zeros(0)
    return vertices, counts, means


def paper_colormap(t: np.ndarray) -> np.ndarray:
    """Figure 6's hues: t = 1 red, 0.75 orange, 0.5 yellow, 0.25 yellow-green, 0 green.

    The hue runs from 120 degrees (green) down to 0 (red) at full saturation
    and value 0.9, so no hue is brighter than the display's white."""
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    hue = 120.0 * (1.0 - t)                       # degrees
    rgb = np.zeros(t.shape + (3,))
    low = hue <= 60.0
    rgb[..., 0] = np.where(low, 1.0, 1.0 - (hue - 60.0) / 60.0)
    rgb[..., 1] = np.where(low, hue / 60.0, 1.0)
    return rgb * 0.9


def _grid(check, obj, path):
    if ("z" in obj) == ("points" in obj):
        check.fail(path, "a grid needs either z (samples of z = f(x, y)) or points (rows of [x, y, z])")
    if "points" in obj:
        if "x" in obj or "y" in obj:
            check.fail(path, "x and y ranges go with z, not with points")
        rows = _rows(check, obj["points"], f"{path}.points", point=True)
        points = np.array(rows, dtype=np.float64)
    else:
        z = np.array(_rows(check, obj["z"], f"{path}.z"), dtype=np.float64)
        ny, nx = z.shape
        x0, x1 = _range(check, obj, "x", (0.0, nx - 1.0), path)
        y0, y1 = _range(check, obj, "y", (0.0, ny - 1.0), path)
        xs = np.array([x0 + (x1 - x0) * i / (nx - 1) for i in range(nx)])
        ys = np.array([y0 + (y1 - y0) * j / (ny - 1) for j in range(ny)])
        points = np.stack([np.broadcast_to(xs[None, :], z.shape), np.broadcast_to(ys[:, None], z.shape), z], axis=2)
    values = None
    if "values" in obj:
        values = np.array(_rows(check, obj["values"], f"{path}.values"), dtype=np.float64)
        if values.shape != points.shape[:2]:
            check.fail(f"{path}.values", f"expected {points.shape[0]} rows of {points.shape[1]} numbers "
                                         f"(one per sample), got {values.shape[0]} rows of {values.shape[1]}")
    elif "value_range" in obj or "colormap" in obj:
        check.fail(path, "value_range and colormap go with values")
    vertices, counts, means = grid_polygons(points, values)
    colors = None
    if values is not None:
        cmap = obj.get("colormap", "paper")
        if cmap != "paper":
            check.fail(f"{path}.colormap", f'expected "paper", got {_kind(cmap)}')
        if "value_range" in obj:
            r = obj["value_range"]
            if not isinstance(r, list) or len(r) != 2:
                check.fail(f"{path}.value_range", f"expected [low, high], got {_kind(r)}")
            lo = check.number(r[0], f"{path}.value_range[0]")
            hi = check.number(r[1], f"{path}.value_range[1]")
            if not hi > lo:
                check.fail(f"{path}.value_range", f"high must be > low, got [{lo:g}, {hi:g}]")
        else:
            lo, hi = float(values.min()), float(values.max())
        t = (means - lo) / (hi - lo) if hi > lo else np.full(len(means), 0.5)
        colors = paper_colormap(t)
    return vertices, counts, colors


def _rows(check, value, path, point=False) -> list:
    if not isinstance(value, list) or len(value) < 2:
        check.fail(path, f"expected a list of at least 2 rows, got {_kind(value)}")
    width = None
    total = 0
    for j, row in enumerate(value):
        if not isinstance(row, list) or len(row) < 2:
            check.fail(f"{path}[{j}]", f"expected a row of at least 2 samples, got {_kind(row)}")
        if width is None:
            width = len(row)
        elif len(row) != width:
            check.fail(f"{path}[{j}]", f"rows must be the same length: row 0 has {width}, this one {len(row)}")
        total += len(row)
        if total > MAX_SAMPLES:
            check.fail(path, f"more than {MAX_SAMPLES} samples")
        for i, v in enumerate(row):
            if point:
                check.point(v, f"{path}[{j}][{i}]")
            else:
                check.number(v, f"{path}[{j}][{i}]")
    return value


def _range(check, obj, key, default, path):
    if key not in obj:
        return default
    r = obj[key]
    if not isinstance(r, list) or len(r) != 2:
        check.fail(f"{path}.{key}", f"expected [low, high], got {_kind(r)}")
    lo = check.number(r[0], f"{path}.{key}[0]")
    hi = check.number(r[1], f"{path}.{key}[1]")
    if lo == hi:
        check.fail(f"{path}.{key}", "the two ends must differ")
    return lo, hi


def _segments(check, obj, path, default, minimum):
    """A fineness: a whole number, or for two-way surfaces a pair (n alone means [n, n / 2])."""
    value = obj.get("segments", default)
    if not isinstance(minimum, tuple):
        return check.integer(value, f"{path}.segments", minimum, MAX_SEGMENTS)
    if not isinstance(value, (list, tuple)):
        n = check.integer(value, f"{path}.segments", minimum[0], MAX_SEGMENTS)
        return n, max(minimum[1], n // 2)
    if len(value) != 2:
        check.fail(f"{path}.segments", f"expected a whole number or two, got a list of {len(value)}")
    return tuple(check.integer(v, f"{path}.segments[{i}]", minimum[i], MAX_SEGMENTS) for i, v in enumerate(value))


def _positive(check, obj, key, default, path):
    return check.number(obj.get(key, default), f"{path}.{key}", 0, lo_open=True)


def _sq(v):
    return (v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1]) + v[..., 2] * v[..., 2]


def _dot(a, b):
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def _kind(value) -> str:
    from halftone.scene import _kind as kind  # scene.py imports objects.py, which imports this

    return kind(value)

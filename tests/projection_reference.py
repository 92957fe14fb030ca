"""A numpy reading of halftone.camera.project_polygons, for the tests.

The same arithmetic as csrc/project.c, written with whole-array operations
(this was the renderer's own path until the projection moved to C): the
tests compare the two bit for bit on polygons of every kind.  A polygon's
sums run over its vertices in order from the first, as in C: numpy's
reduceat sums in an order of its own.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from halftone.camera import KernelPolygons, ScreenPolygons, View
from halftone.vectors import vector_lengths

# The constants of csrc/project.c (camera.py gives their reasons).
DEGENERATE_AREA = 1e-12
FAN_CHECK_AREA = 1e-2
EDGE_ON_SINE = 1e-12

# Polygons whose depths agree within this fraction at all their vertices are
# taken to lie in one plane and share its depth key (see share_coplanar_planes);
# the candidates are those whose scaled key coefficients agree within the
# window, among this many neighbours in sorted order.
COPLANAR_TOLERANCE = 1e-10
_COPLANAR_WINDOW = 1e-8
_COPLANAR_NEIGHBOURS = 8


def _dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (n, 3) arrays, summed in index order."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _uniform_count(offsets: np.ndarray) -> int:
    """The number of vertices every polygon has, or 0 if they differ."""
    n = len(offsets) - 1
    if n < 1:
        return 0
    k = int(offsets[1] - offsets[0])
    return k if k > 0 and int(offsets[-1]) == n * k and np.all(np.diff(offsets) == k) else 0


def _per_polygon(ufunc, values: np.ndarray, offsets: np.ndarray, uniform: int) -> np.ndarray:
    """``ufunc`` over each polygon's run of ``values``, in order from its
    first vertex: ((a + b) + c) + ...  (``uniform`` is unused: kept so the
    calls read as they did)."""
    counts = np.diff(offsets)
    starts = offsets[:-1]
    out = values[starts].copy()
    for j in range(1, int(counts.max()) if len(counts) else 0):
        more = np.flatnonzero(counts > j)
        out[more] = ufunc(out[more], values[starts[more] + j])
    return out


def project_polygons(vertices: np.ndarray, offsets: np.ndarray, view: View,
                         hidden: Optional[np.ndarray] = None) -> ScreenPolygons:
    """halftone.camera.project_polygons, in numpy."""
    counts = np.diff(offsets)
    culled_hidden = 0
    shown = None  # scene index of each polygon kept, when some were hidden
    if hidden is not None and hidden.any():
        culled_hidden = int(np.count_nonzero(hidden))
        shown = np.flatnonzero(~hidden)
        vertices = np.asarray(vertices)[np.repeat(~hidden, counts)]
        counts = counts[shown]
        offsets = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
    n = len(offsets) - 1
    uniform = _uniform_count(offsets)
    pts = view.to_view(vertices)
    near = view.near

    # Clip against the near plane: most polygons are wholly in front or behind.
    if n:
        zv = pts[:, 2]
        z_min = _per_polygon(np.minimum, zv, offsets, uniform)
        z_max = _per_polygon(np.maximum, zv, offsets, uniform)
    else:
        z_min = z_max = np.zeros(0)
    behind = z_max <= near  # seen only where zv > near: a polygon on the near plane is not
    crossing = ~behind & (z_min < near)
    new_counts = np.where(behind, 0, counts)
    clipped = {}
    for k in np.flatnonzero(crossing):
        poly = _clip_near(pts[offsets[k]:offsets[k + 1]], near)
        clipped[k] = poly
        new_counts[k] = len(poly) if len(poly) >= 3 else 0
    culled_behind = int(np.count_nonzero(new_counts == 0))
    pts, offsets, keep = _rebuild(pts, offsets, counts, new_counts, clipped)
    if clipped:  # the cut polygons' counts changed
        uniform = _uniform_count(offsets)
    source_index = np.flatnonzero(keep) if shown is None else shown[keep]

    normals, h, degenerate, near_point = _planes(pts, offsets, uniform)
    if view.perspective:
        # The eye in the polygon's plane: its distance to the plane against its
        # distance to the polygon's nearest part (not its centroid: a polygon
        # reaching far away is still seen face-on near the eye).
        edge_on = np.abs(h) <= EDGE_ON_SINE * np.sqrt(_dot_rows(near_point, near_point))
    else:
        edge_on = np.abs(normals[:, 2]) <= EDGE_ON_SINE
    flat = degenerate | edge_on
    dropped = int(np.count_nonzero(flat))

    xy = view.project(pts)
    # Wholly off the image: never seen, so never given to the kernel.
    if len(source_index):
        x_min = _per_polygon(np.minimum, xy[:, 0], offsets, uniform)
        x_max = _per_polygon(np.maximum, xy[:, 0], offsets, uniform)
        y_min = _per_polygon(np.minimum, xy[:, 1], offsets, uniform)
        y_max = _per_polygon(np.maximum, xy[:, 1], offsets, uniform)
        outside = (x_max < 0) | (x_min > view.width) | (y_max < 0) | (y_min > view.height)
    else:
        outside = np.zeros(0, dtype=bool)
    outside &= ~flat
    culled_outside = int(np.count_nonzero(outside))

    use = ~(flat | outside)
    if not use.all():
        counts_now = np.diff(offsets)
        xy_keep = np.repeat(use, counts_now)
        xy = xy[xy_keep]
        offsets = np.concatenate([[0], np.cumsum(counts_now[use])]).astype(np.int64)
        normals, h, source_index = normals[use], h[use], source_index[use]

    planes = _depth_planes(normals, h, view)
    with np.errstate(all="ignore"):
        finite = np.isfinite(planes).all(axis=1)
    if not finite.all():  # a plane so nearly edge-on that its key overflowed
        dropped += int(np.count_nonzero(~finite))
        counts_now = np.diff(offsets)
        xy = xy[np.repeat(finite, counts_now)]
        offsets = np.concatenate([[0], np.cumsum(counts_now[finite])]).astype(np.int64)
        normals, h, planes, source_index = normals[finite], h[finite], planes[finite], source_index[finite]
    planes = share_coplanar_planes(planes, xy, offsets, view.width, view.height)

    return ScreenPolygons(
        kernel=KernelPolygons(xy=np.ascontiguousarray(xy), offsets=offsets, planes=planes),
        source_index=source_index, normals=normals, plane_h=h, view=view,
        dropped=dropped, culled_behind=culled_behind, culled_outside=culled_outside,
        culled_hidden=culled_hidden)


def _clip_near(poly: np.ndarray, near: float) -> np.ndarray:
    """Sutherland-Hodgman against zv >= near, for one polygon (m, 3)."""
    out = []
    prev = poly[-1]
    prev_in = prev[2] >= near
    for cur in poly:
        cur_in = cur[2] >= near
        if cur_in != prev_in:
            out.append(_near_crossing(prev, cur, near))
        if cur_in:
            out.append(cur)
        prev, prev_in = cur, cur_in
    return np.array(out).reshape(-1, 3)


def _near_crossing(a: np.ndarray, b: np.ndarray, near: float) -> np.ndarray:
    """Where the segment a-b crosses zv = near.

    Interpolated from the endpoint nearer the plane, whichever way the edge
    runs: from the far end, ``far + t * (near_end - far)`` with t close to 1
    cancels away the digits of a point a million units off; and an edge that
    two polygons share, run in opposite directions, is cut at the same point
    for both, so no crack opens between them at the near plane.
    """
    da, db = abs(a[2] - near), abs(b[2] - near)
    if db < da or (db == da and tuple(b) < tuple(a)):
        a, b = b, a
    t = (near - a[2]) / (b[2] - a[2])
    point = a + t * (b - a)
    point[2] = near  # exactly on the plane, whatever the rounding
    return point


def _rebuild(pts, offsets, counts, new_counts, clipped):
    """Vertex array and offsets after culling and clipping, polygon order kept."""
    keep = new_counts > 0
    if not clipped and keep.all():
        return pts, offsets, keep
    if not clipped:  # polygons only left out: their vertices go, the rest stay in order
        kept_offsets = np.zeros(int(np.count_nonzero(keep)) + 1, dtype=np.int64)
        np.cumsum(counts[keep], out=kept_offsets[1:])
        return pts[np.repeat(keep, counts)], kept_offsets, keep
    new_offsets = np.zeros(len(new_counts) + 1, dtype=np.int64)
    np.cumsum(new_counts, out=new_offsets[1:])
    out = np.empty((new_offsets[-1], 3))
    unchanged = keep.copy()
    unchanged[list(clipped)] = False
    mask = np.repeat(unchanged, counts)
    shift = np.repeat(new_offsets[:-1] - offsets[:-1], counts)
    src = np.flatnonzero(mask)
    out[src + shift[mask]] = pts[mask]
    for k, poly in clipped.items():
        if new_counts[k]:
            out[new_offsets[k]:new_offsets[k + 1]] = poly
    kept_offsets = np.concatenate([[0], np.cumsum(new_counts[keep])]).astype(np.int64)
    return out, kept_offsets, keep


def _planes(pts, offsets, uniform):
    """Unit normals (Newell's method), plane offsets h (n . X = h) and a degenerate
    flag; ``uniform``: the vertices every polygon has (_uniform_count), or 0."""
    n = len(offsets) - 1
    if n == 0:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=bool), np.zeros((0, 3))
    starts = offsets[:-1]
    nxt = np.arange(1, len(pts) + 1)
    nxt[offsets[1:] - 1] = starts
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    x2, y2, z2 = x[nxt], y[nxt], z[nxt]
    dx, dy, dz = x - x2, y - y2, z - z2
    normal = np.empty((n, 3))
    normal[:, 0] = _per_polygon(np.add, dy * (z + z2), offsets, uniform)
    normal[:, 1] = _per_polygon(np.add, dz * (x + x2), offsets, uniform)
    normal[:, 2] = _per_polygon(np.add, dx * (y + y2), offsets, uniform)
    # Twice the area against the sum of squared edge lengths: scale-free, and
    # zero for collinear or repeated points.
    edges2 = _per_polygon(np.add, dx * dx + dy * dy + dz * dz, offsets, uniform)
    length = vector_lengths(normal[:, 0], normal[:, 1], normal[:, 2])
    # Newell's normal cancels for outlines that cross themselves (a bow tie),
    # and where it nearly cancels what is left is mostly rounding (a figure
    # eight far from the origin): where it is short and the largest fan cross
    # product is longer, take that instead.  (For a triangle they are the same.)
    short = (length <= FAN_CHECK_AREA * edges2) & (edges2 > 0) & (np.diff(offsets) > 3)
    for k in np.flatnonzero(short):
        best, best_length = _longest_fan_cross(pts[offsets[k]:offsets[k + 1]])
        if best_length > length[k]:
            normal[k] = best
            length[k] = best_length
    degenerate = length <= DEGENERATE_AREA * edges2
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = normal / length[:, None]
    unit[degenerate] = (0.0, 0.0, 1.0)
    centroid = _per_polygon(np.add, pts, offsets, uniform) / np.diff(offsets)[:, None]
    # The plane's offset from the vertex nearest the eye: its rounding grows
    # with the point's distance, and a polygon reaching from the eye to far
    # away (a floor) has its centroid far off, where h would lose the digits
    # that matter near the eye.
    counts = np.diff(offsets)
    d2 = _dot_rows(pts, pts)
    d2_min = _per_polygon(np.minimum, d2, offsets, uniform)
    at = np.where(d2 == np.repeat(d2_min, counts), np.arange(len(pts)), len(pts))
    nearest = pts[_per_polygon(np.minimum, at, offsets, uniform)]
    h = _dot_rows(unit, nearest)
    # For the edge-on test: the nearer of the centroid and that vertex.
    near_point = np.where((_dot_rows(centroid, centroid) < d2_min)[:, None], centroid, nearest)
    return unit, h, degenerate, near_point


def _longest_fan_cross(poly: np.ndarray) -> tuple:
    """The longest cross product of a fan over polygon poly (m, 3) from its
    first vertex, and its length."""
    cross = np.cross(poly[1:-1] - poly[0], poly[2:] - poly[0])
    cross_lengths = vector_lengths(cross[:, 0], cross[:, 1], cross[:, 2])
    best = int(np.argmax(cross_lengths))
    return cross[best], cross_lengths[best]


def _depth_planes(normals, h, view: View) -> np.ndarray:
    """Depth key coefficients (A, B, C) per polygon, with key = A sx + B sy + C."""
    nx, ny, nz = normals[:, 0], normals[:, 1], normals[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        if view.perspective:
            # n . (p zv, q zv, zv) = h  =>  -1/zv = -(nx p + ny q + nz) / h
            k0, kp, kq = -nz / h, -nx / h, -ny / h
        else:
            # zv = (h - nx p - ny q) / nz
            k0, kp, kq = h / nz, -nx / nz, -ny / nz
    planes = np.empty((len(normals), 3))
    planes[:, 0] = kp * view.ax
    planes[:, 1] = kq * view.ay
    planes[:, 2] = k0 + kp * view.bx + kq * view.by
    return planes


def share_coplanar_planes(planes: np.ndarray, xy: np.ndarray, offsets: np.ndarray,
                           width: int, height: int) -> np.ndarray:
    """Give polygons that lie in one plane the same depth plane, bit for bit.

    Each polygon's plane is fitted to its own vertices, so two polygons in one
    plane get keys that differ in the last bits, and which of them is nearer
    at a pixel would be decided by rounding.  Here polygons whose keys agree
    within COPLANAR_TOLERANCE (relative) at every vertex of both are joined,
    and every polygon of a group takes the plane of its lowest-numbered one:
    their keys are then equal, and the kernel's tie rule (lower number wins)
    decides, as documented.

    Candidates are found without comparing all pairs: the coefficients scaled
    to the image, sorted by the constant one, compared with the few sorted
    neighbours before each.
    """
    n = len(planes)
    if n < 2:
        return planes
    scale = np.abs(planes[:, 0]) * width + np.abs(planes[:, 1]) * height + np.abs(planes[:, 2])
    image = np.array([width, height])
    with np.errstate(divide="ignore", invalid="ignore"):
        constant = planes[:, 2] * (1.0 / scale)
    order = stable_argsort(constant)
    constant = constant[order]
    pairs = []
    for lag in range(1, min(_COPLANAR_NEIGHBOURS, n - 1) + 1):
        at = np.flatnonzero(constant[lag:] - constant[:-lag] <= _COPLANAR_WINDOW)
        if not len(at):
            break  # sorted: no closer pairs at larger lags
        i, j = order[at], order[at + lag]
        # The slopes, scaled likewise, only for the few candidates.
        with np.errstate(divide="ignore", invalid="ignore"):
            slope_i = planes[i, :2] * (image / scale[i, None])
            slope_j = planes[j, :2] * (image / scale[j, None])
        close = np.all(np.abs(slope_j - slope_i) <= _COPLANAR_WINDOW, axis=1)
        if close.any():
            pairs.append(np.stack([i[close], j[close]], axis=1))
    if not pairs:
        return planes
    pairs = np.concatenate(pairs)
    pairs = pairs[_same_plane_at_vertices(pairs, planes, xy, offsets)]
    if not len(pairs):
        return planes
    # Connected groups, by propagating the smallest number along the pairs.
    label = np.arange(n)
    a, b = pairs[:, 0], pairs[:, 1]
    while True:
        before = label.copy()
        low = np.minimum(label[a], label[b])
        np.minimum.at(label, a, low)
        np.minimum.at(label, b, low)
        label = label[label]
        if (label == before).all():
            break
    return planes[label]


_STABLE_SORT_BELOW = 512


def stable_argsort(values: np.ndarray) -> np.ndarray:
    """np.argsort(values, kind="stable"), several times faster.

    numpy's quicksort is vectorized (x86-simd-sort) and its stable sort is
    not; the two orders differ only within runs of equal values (or of
    NaNs), which are put back in index order here.  (Below some hundreds of
    values the stable sort is the faster.)
    """
    if len(values) < _STABLE_SORT_BELOW:
        return np.argsort(values, kind="stable")
    order = np.argsort(values)
    ranked = values[order]
    same = ranked[1:] == ranked[:-1]
    if len(ranked) and np.isnan(ranked[-1]):  # NaNs sort last: one run there
        same |= np.isnan(ranked[:-1])
    if not same.any():
        return order
    # Each run of equal values: its positions, by run and then by index.
    in_run = np.zeros(len(order), dtype=bool)
    in_run[1:] |= same
    in_run[:-1] |= same
    run = np.cumsum(np.concatenate([[True], ~same]))
    at = np.flatnonzero(in_run)
    order[at] = order[at][np.lexsort((order[at], run[at]))]
    return order


def _same_plane_at_vertices(pairs, planes, xy, offsets) -> np.ndarray:
    """For pairs (i, j): do the keys of planes i and j agree at every vertex of both?"""
    counts = np.diff(offsets)
    ok = np.ones(len(pairs), dtype=bool)
    for own, other in ((0, 1), (1, 0)):
        k, o = pairs[:, own], pairs[:, other]
        n_v = counts[k]
        vertex = np.repeat(offsets[k], n_v) + (np.arange(n_v.sum()) - np.repeat(np.cumsum(n_v) - n_v, n_v))
        x, y = xy[vertex, 0], xy[vertex, 1]
        pk, po = planes[np.repeat(k, n_v)], planes[np.repeat(o, n_v)]
        key_k = pk[:, 0] * x + pk[:, 1] * y + pk[:, 2]
        key_o = po[:, 0] * x + po[:, 1] * y + po[:, 2]
        bad = np.abs(key_k - key_o) > COPLANAR_TOLERANCE * np.maximum(np.abs(key_k), np.abs(key_o))
        ok &= np.add.reduceat(bad, np.concatenate([[0], np.cumsum(n_v)[:-1]])) == 0
    return ok

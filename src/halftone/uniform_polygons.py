"""camera.project_polygons for scenes whose polygons all have k corners (a
triangle or quad mesh), in a layout made for them.

A mesh of a hundred thousand triangles spent most of its render in the
general path's geometry: its arrays are (n, 3) rows, so every per-vertex
quantity is read with a stride, every per-polygon sum goes through a
reshaped view, and each step walks offsets.  Here every quantity is an
array of shape (k, T), corner by polygon, whose rows are contiguous; the
sums over a polygon's corners are k - 1 elementwise adds.

The arithmetic is that of the general path, operation for operation and in
the same order (the same rotation, Newell's sums as ((a + b) + c) + ...,
the same fan fallback and nearest-vertex rule), so a scene gives the same
bits either way; the tests hold the two paths to that.  That order is the
general path's for k up to camera.UNIFORM_MAX (beyond, it sums with
reduceat), so this path takes k from 3 to that.  Polygons that cross the
near plane are cut into ones of other sizes, which this layout cannot
hold: such scenes return None and take the general path.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from halftone import camera
from halftone.kernel import KernelPolygons
from halftone.vectors import vector_lengths

#: Polygons taken at a time: a block's temporaries, (k, BLOCK) doubles
#: each, stay in the processor's cache, where the whole mesh's would not
#: (on the benchmark's mesh of 100k triangles 4096 to 16384 were fastest).
#: Every quantity is per polygon, so the blocks give the bits the whole would.
BLOCK = 8192


def project_uniform_polygons(vertices: np.ndarray, k: int, view: "camera.View",
                             hidden: Optional[np.ndarray] = None) -> Optional["camera.ScreenPolygons"]:
    """camera.project_polygons for vertices (k T, 3), a polygon per k rows,
    3 <= k <= camera.UNIFORM_MAX; None when a polygon crosses the near plane."""
    if not 3 <= k <= camera.UNIFORM_MAX:
        raise ValueError(f"corners per polygon must be from 3 to {camera.UNIFORM_MAX}, got {k}")
    corners = np.asarray(vertices, dtype=np.float64).reshape(-1, k, 3)
    culled_hidden = 0
    if hidden is not None and hidden.any():
        culled_hidden = int(np.count_nonzero(hidden))
        shown = np.flatnonzero(~hidden)
    else:
        shown = np.arange(len(corners))
    # The blocks' polygons that are kept are written on at `kept`: in the
    # kernel's layout for xy, so nothing is joined or rearranged after.
    total = len(shown)
    index, xy, normals, h = (np.empty(total, dtype=np.int64), np.empty((total, k, 2)),
                             np.empty((total, 3)), np.empty(total))
    counts = np.zeros(3, dtype=np.int64)  # behind the eye, dropped, off the image
    kept = 0
    for start in range(0, total, BLOCK):
        block_index = shown[start:start + BLOCK]
        block = _project_block(corners[block_index], block_index, view, counts)
        if block is None:
            return None
        block_index, sx, sy, unit, block_h = block
        end = kept + len(block_index)
        index[kept:end] = block_index
        xy[kept:end, :, 0] = sx.T
        xy[kept:end, :, 1] = sy.T
        normals[kept:end] = unit.T
        h[kept:end] = block_h
        kept = end
    index, xy, normals, h = index[:kept], xy[:kept], normals[:kept], h[:kept]
    culled_behind, dropped, culled_outside = (int(c) for c in counts)

    planes = camera._depth_planes(normals, h, view)
    with np.errstate(all="ignore"):
        finite_planes = np.isfinite(planes)
    if not finite_planes.all():  # a plane so nearly edge-on that its key overflowed
        finite = finite_planes.all(axis=1)
        dropped += int(np.count_nonzero(~finite))
        xy, normals, h, planes, index = xy[finite], normals[finite], h[finite], planes[finite], index[finite]
    xy = xy.reshape(-1, 2)
    offsets = np.arange(0, len(xy) + 1, k, dtype=np.int64)
    planes = camera._share_coplanar_planes(planes, xy, offsets, view.width, view.height)
    return camera.ScreenPolygons(
        kernel=KernelPolygons(xy=xy, offsets=offsets, planes=planes),
        source_index=index, normals=normals, plane_h=h, view=view,
        dropped=dropped, culled_behind=culled_behind, culled_outside=culled_outside,
        culled_hidden=culled_hidden)


def _project_block(corners: np.ndarray, index: np.ndarray, view, counts: np.ndarray):
    """One block of polygons, corners (b, k, 3) with their scene indices:
    those the kernel is to see, as (index, sx (k, m), sy (k, m), unit
    normals (3, m), h), adding to counts those behind the eye, dropped and
    off the image; None if one crosses the near plane."""
    x, y, z = _to_view(corners, view)
    z_min = z.min(axis=0)
    if z_min.min(initial=np.inf) <= view.near:  # some reach the near plane or behind it
        behind = z.max(axis=0) <= view.near
        if np.any(~behind & (z_min < view.near)):
            return None
        counts[0] += int(np.count_nonzero(behind))
        front = ~behind
        x, y, z, index = x[:, front], y[:, front], z[:, front], index[front]

    unit, h, degenerate, near_point = _planes(x, y, z)
    if view.perspective:
        edge_on = np.abs(h) <= camera.EDGE_ON_SINE * np.sqrt(_dot(near_point, near_point))
    else:
        edge_on = np.abs(unit[2]) <= camera.EDGE_ON_SINE
    flat = degenerate | edge_on
    counts[1] += int(np.count_nonzero(flat))

    sx, sy = _project(x, y, z, view)
    outside = ((sx.max(axis=0) < 0) | (sx.min(axis=0) > view.width)
               | (sy.max(axis=0) < 0) | (sy.min(axis=0) > view.height))
    outside &= ~flat
    counts[2] += int(np.count_nonzero(outside))
    use = ~(flat | outside)
    if not use.all():
        return index[use], sx[:, use], sy[:, use], unit[:, use], h[use]
    return index, sx, sy, unit, h


def _to_view(corners: np.ndarray, view) -> tuple:
    """World corners (b, k, 3) to view coordinates xv, yv, zv, each (k, b):
    camera._rotate's sums, written into rows."""
    eye, b = view.eye, view.basis
    dx, dy, dz = (corners[:, :, c].T - eye[c] for c in range(3))
    out = np.empty((3,) + dx.shape)
    for c in range(3):
        np.multiply(dx, b[c, 0], out=out[c])
        out[c] += dy * b[c, 1]
        out[c] += dz * b[c, 2]
    return out[0], out[1], out[2]


def _dot(a, b):
    """camera._dot_rows for vectors stored as rows: (3, m) arrays."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _sum(values: np.ndarray) -> np.ndarray:
    """The sum over a polygon's corners (rows), ((a + b) + c) + ... as
    camera._per_polygon sums."""
    out = values[0] + values[1]
    for j in range(2, len(values)):
        out += values[j]
    return out


def _planes(x, y, z):
    """camera._planes for k-gons: unit normals (3, m), plane offsets h,
    degenerate flags and the point the edge-on test measures from (3, m)."""
    k, m = x.shape
    after = np.roll(np.arange(k), -1)  # each corner's next one, the last's the first
    x2, y2, z2 = x[after], y[after], z[after]
    dx, dy, dz = x - x2, y - y2, z - z2
    normal = np.empty((3, m))
    normal[0] = _sum(dy * (z + z2))
    normal[1] = _sum(dz * (x + x2))
    normal[2] = _sum(dx * (y + y2))
    edges2 = _sum(dx * dx + dy * dy + dz * dz)
    length = vector_lengths(normal[0], normal[1], normal[2])
    if k > 3:  # Newell's normal nearly cancelled: the longest fan cross product, as camera._planes
        for j in np.flatnonzero((length <= camera.FAN_CHECK_AREA * edges2) & (edges2 > 0)):
            best, best_length = camera._longest_fan_cross(np.stack([x[:, j], y[:, j], z[:, j]], axis=1))
            if best_length > length[j]:
                normal[:, j] = best
                length[j] = best_length
    degenerate = length <= camera.DEGENERATE_AREA * edges2
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = normal / length
    unit[:, degenerate] = np.array([[0.0], [0.0], [1.0]])
    centroid = np.stack([_sum(x), _sum(y), _sum(z)])
    centroid /= k
    d2 = x * x + y * y + z * z
    d2_min = d2.min(axis=0)
    # The first corner at the least distance, as camera._planes picks it.
    nearest = np.stack([x[k - 1], y[k - 1], z[k - 1]])
    for j in range(k - 2, -1, -1):
        at_j = d2[j] == d2_min
        for c, values in enumerate((x, y, z)):
            nearest[c] = np.where(at_j, values[j], nearest[c])
    h = _dot(unit, nearest)
    near_point = np.where(_dot(centroid, centroid) < d2_min, centroid, nearest)
    return unit, h, degenerate, near_point


def _project(x, y, z, view):
    """camera.View.project for (k, m) view coordinates: screen sx, sy, each (k, m)."""
    if view.perspective:
        p, q = x / z, y / z
    else:
        p, q = x, y
    return (p - view.bx) / view.ax, (q - view.by) / view.ay

"""camera.project_polygons for scenes of triangles only, in a layout made for them.

A mesh of a hundred thousand triangles spent most of its render in the
general path's geometry: its arrays are (n, 3) rows, so every per-vertex
quantity is read with a stride, every per-polygon sum goes through a
reshaped view, and each step walks offsets.  Here every quantity is an
array of shape (3, T), corner by triangle, whose rows are contiguous; the
sums over a triangle's three corners are two elementwise adds.

The arithmetic is that of the general path, operation for operation and in
the same order (the same rotation, Newell's sums as ((a + b) + c), the same
nearest-vertex rule), so a scene gives the same bits either way; the tests
hold the two paths to that.  Triangles that cross the near plane are cut
into quadrilaterals, which this layout cannot hold: such scenes return None
and take the general path.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from halftone import camera
from halftone.kernel import KernelPolygons
from halftone.vectors import vector_lengths


#: Triangles taken at a time: a block's temporaries, (3, BLOCK) doubles
#: each, stay in the processor's cache, where the whole mesh's would not
#: (on the benchmark's mesh of 100k triangles 4096 to 16384 were fastest).
#: Every quantity is per triangle, so the blocks give the bits the whole would.
BLOCK = 8192


def project_triangles(vertices: np.ndarray, view: "camera.View",
                      hidden: Optional[np.ndarray] = None) -> Optional["camera.ScreenPolygons"]:
    """camera.project_polygons for vertices (3 T, 3), a triangle per three
    rows; None when a triangle crosses the near plane."""
    corners = np.asarray(vertices, dtype=np.float64).reshape(-1, 3, 3)
    culled_hidden = 0
    if hidden is not None and hidden.any():
        culled_hidden = int(np.count_nonzero(hidden))
        shown = np.flatnonzero(~hidden)
    else:
        shown = np.arange(len(corners))
    # The blocks' triangles that are kept are written on at `kept`: in the
    # kernel's layout for xy, so nothing is joined or rearranged after.
    total = len(shown)
    index, xy, normals, h = (np.empty(total, dtype=np.int64), np.empty((total, 3, 2)),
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
    offsets = np.arange(0, len(xy) + 1, 3, dtype=np.int64)
    planes = camera._share_coplanar_planes(planes, xy, offsets, view.width, view.height)
    return camera.ScreenPolygons(
        kernel=KernelPolygons(xy=xy, offsets=offsets, planes=planes),
        source_index=index, normals=normals, plane_h=h, view=view,
        dropped=dropped, culled_behind=culled_behind, culled_outside=culled_outside,
        culled_hidden=culled_hidden)


def _project_block(corners: np.ndarray, index: np.ndarray, view, counts: np.ndarray):
    """One block of triangles, corners (b, 3, 3) with their scene indices:
    those the kernel is to see, as (index, sx (3, k), sy (3, k), unit normals
    (3, k), h), adding to counts those behind the eye, dropped and off the
    image; None if one crosses the near plane."""
    x, y, z = _to_view(corners, view)
    z_min = np.minimum(np.minimum(z[0], z[1]), z[2])
    if z_min.min(initial=np.inf) < view.near:  # some reach behind the near plane
        z_max = np.maximum(np.maximum(z[0], z[1]), z[2])
        behind = z_max <= view.near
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
    outside = ((np.maximum(np.maximum(sx[0], sx[1]), sx[2]) < 0)
               | (np.minimum(np.minimum(sx[0], sx[1]), sx[2]) > view.width)
               | (np.maximum(np.maximum(sy[0], sy[1]), sy[2]) < 0)
               | (np.minimum(np.minimum(sy[0], sy[1]), sy[2]) > view.height))
    outside &= ~flat
    counts[2] += int(np.count_nonzero(outside))
    use = ~(flat | outside)
    if not use.all():
        return index[use], sx[:, use], sy[:, use], unit[:, use], h[use]
    return index, sx, sy, unit, h


def _to_view(corners: np.ndarray, view) -> tuple:
    """World corners (T, 3, 3) to view coordinates xv, yv, zv, each (3, T):
    camera._rotate's sums, written into rows."""
    eye, b = view.eye, view.basis
    dx, dy, dz = (corners[:, :, k].T - eye[k] for k in range(3))
    out = np.empty((3, 3, len(corners)))
    for k in range(3):
        np.multiply(dx, b[k, 0], out=out[k])
        out[k] += dy * b[k, 1]
        out[k] += dz * b[k, 2]
    return out[0], out[1], out[2]


def _dot(a, b):
    """camera._dot_rows for vectors stored as rows: (3, T) arrays."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _around(values: np.ndarray) -> np.ndarray:
    """Each corner's next corner's value, (3, T): corner 0's is corner 1's."""
    return values[[1, 2, 0]]


def _sum3(values: np.ndarray) -> np.ndarray:
    """The sum over a triangle's corners, ((a + b) + c) as camera._per_polygon sums."""
    return (values[0] + values[1]) + values[2]


def _planes(x, y, z):
    """camera._planes for triangles: unit normals (3, T), plane offsets h,
    degenerate flags and the point the edge-on test measures from (3, T)."""
    x2, y2, z2 = _around(x), _around(y), _around(z)
    dx, dy, dz = x - x2, y - y2, z - z2
    normal = np.empty((3, x.shape[1]))
    normal[0] = _sum3(dy * (z + z2))
    normal[1] = _sum3(dz * (x + x2))
    normal[2] = _sum3(dx * (y + y2))
    edges2 = _sum3(dx * dx + dy * dy + dz * dz)
    length = vector_lengths(normal[0], normal[1], normal[2])
    degenerate = length <= camera.DEGENERATE_AREA * edges2
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = normal / length
    unit[:, degenerate] = np.array([[0.0], [0.0], [1.0]])
    centroid = np.empty_like(normal)
    for k, values in enumerate((x, y, z)):
        np.add(values[0], values[1], out=centroid[k])
        centroid[k] += values[2]
    centroid /= 3
    d2 = x * x + y * y + z * z
    d2_min = np.minimum(np.minimum(d2[0], d2[1]), d2[2])
    # The first corner at the least distance, as camera._planes picks it.
    at_0, at_1 = d2[0] == d2_min, d2[1] == d2_min
    nearest = np.empty_like(normal)
    for k, values in enumerate((x, y, z)):
        nearest[k] = np.where(at_0, values[0], np.where(at_1, values[1], values[2]))
    h = _dot(unit, nearest)
    near_point = np.where(_dot(centroid, centroid) < d2_min, centroid, nearest)
    return unit, h, degenerate, near_point


def _project(x, y, z, view):
    """camera.View.project for (3, T) view coordinates: screen sx, sy, each (3, T)."""
    if view.perspective:
        p, q = x / z, y / z
    else:
        p, q = x, y
    return (p - view.bx) / view.ax, (q - view.by) / view.ay

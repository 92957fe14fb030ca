"""An independent numpy reading of halftone.closed_surfaces, for the tests.

The same conditions as csrc/closed.c, by other means: vertices welded by
sorting hashes, edges matched by sorting keys, surfaces by pointer jumping,
volumes and solid angles vectorised.  Slower, and shares no code with it.
"""
from __future__ import annotations

import numpy as np

# A face whose plane passes the eye within this fraction of the eye's
# distance is kept: too near edge-on to call its side reliably.
FACING_MARGIN = 1e-9


def hidden_back_faces(vertices: np.ndarray, offsets: np.ndarray, eye: np.ndarray,
                      forward: np.ndarray, perspective: bool, near: float,
                      opaque: np.ndarray | None = None, thickness: float = 1e-4) -> np.ndarray:
    """Bool (n,): the polygons that are back faces of closed surfaces the eye is outside.

    vertices (m, 3) and offsets (n+1,) are the scene's world polygons; the view
    looks along the unit vector ``forward`` from ``eye``, seeing depths
    ``zv > near`` only.  ``opaque`` (bool (n,)) marks the polygons that hide
    what is behind them (all, when None); a surface whose volume over its
    area is under ``thickness`` of its box's diagonal is flat, left whole.
    """
    n = len(offsets) - 1
    hidden = np.zeros(n, dtype=bool)
    if n < 4:  # a closed surface has at least four faces
        return hidden
    surface, closed = _closed_surfaces(vertices, offsets)
    if not closed.any():
        return hidden
    counts = np.diff(offsets)
    corner_surface = np.repeat(surface, counts)
    n_surfaces = len(closed)

    # In front of the near plane, every vertex; and opaque, every face.
    depth = (vertices - eye) @ forward
    ok = closed.copy()
    ok &= np.bincount(corner_surface, weights=(depth <= near), minlength=n_surfaces) == 0
    if opaque is not None:
        ok &= np.bincount(surface, weights=~opaque, minlength=n_surfaces) == 0
    if not ok.any():
        return hidden

    # Each face as a fan of triangles from its first vertex, relative to its
    # surface's box centre (volumes of far-off meshes keep their digits).
    lo, hi = _surface_boxes(vertices, offsets, surface, n_surfaces)
    centre = 0.5 * (lo + hi)
    local = vertices - centre[corner_surface]
    face, a, b, c = _fan(offsets)
    pa, pb, pc = local[a], local[b], local[c]
    volume = np.bincount(surface[face], weights=np.einsum("ij,ij->i", pa, np.cross(pb, pc)),
                         minlength=n_surfaces) / 6.0
    # A back face: its normal (by its vertex order, turned by the surface's
    # orientation to point out) points along the ray that reaches it.
    normal = np.add.reduceat(np.cross(pb - pa, pc - pa), np.cumsum(np.diff(offsets) - 2) - (np.diff(offsets) - 2))
    area = np.bincount(surface, weights=np.sqrt(np.einsum("ij,ij->i", normal, normal)),
                       minlength=n_surfaces) / 2.0
    diagonal = np.sqrt(np.sum((hi - lo) ** 2, axis=1))
    ok &= np.abs(volume) > area * thickness * diagonal
    orientation = np.sign(volume)
    if not ok.any():
        return hidden

    first = vertices[offsets[:-1]]
    ray = first - eye if perspective else np.broadcast_to(forward, first.shape)
    facing = np.einsum("ij,ij->i", normal, ray) * orientation[surface]
    margin = FACING_MARGIN * np.sqrt(np.einsum("ij,ij->i", normal, normal)
                                     * np.einsum("ij,ij->i", ray, ray))
    return ok[surface] & (facing > margin)


def _surface_boxes(vertices, offsets, surface, n_surfaces):
    """Each surface's bounding box corners (lo, hi), through its faces' boxes."""
    starts = offsets[:-1]
    face_lo = np.minimum.reduceat(vertices, starts, axis=0)
    face_hi = np.maximum.reduceat(vertices, starts, axis=0)
    order = np.argsort(surface, kind="stable")
    first = np.searchsorted(surface[order], np.arange(n_surfaces))
    return (np.minimum.reduceat(face_lo[order], first, axis=0),
            np.maximum.reduceat(face_hi[order], first, axis=0))


def _fan(offsets: np.ndarray):
    """Each polygon as the triangles (first, i, i+1): their face and corner indices."""
    counts = np.diff(offsets)
    n_tri = counts - 2
    face = np.repeat(np.arange(len(counts)), n_tri)
    start = np.repeat(offsets[:-1], n_tri)
    step = np.arange(len(face)) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    return face, start, start + step + 1, start + step + 2


def _closed_surfaces(vertices: np.ndarray, offsets: np.ndarray):
    """Each polygon's surface (faces joined at shared edges) and whether each surface is closed."""
    n = len(offsets) - 1
    point = _weld(vertices)
    nxt = np.arange(1, len(point) + 1)
    nxt[offsets[1:] - 1] = offsets[:-1]
    a, b = point, point[nxt]
    face = np.repeat(np.arange(n), np.diff(offsets))
    bad_face = np.zeros(n, dtype=bool)
    bad_face[face[a == b]] = True  # a repeated vertex: not a clean edge

    # Edges by their two ends; a good one is met exactly twice, once each way.
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo.astype(np.int64) * (int(point.max()) + 1) + hi
    order = np.argsort(key, kind="stable")
    key_sorted = key[order]
    starts = np.flatnonzero(np.r_[True, key_sorted[1:] != key_sorted[:-1]])
    run = np.diff(np.r_[starts, len(key_sorted)])
    forward = (a < b)[order]
    ways = np.add.reduceat(forward.astype(np.int64), starts)
    good_run = (run == 2) & (ways == 1)
    good_edge = np.repeat(good_run, run)
    bad_face[face[order[~good_edge]]] = True

    pair_start = starts[good_run]
    f1, f2 = face[order[pair_start]], face[order[pair_start + 1]]
    surface = _components(n, f1, f2)
    _, surface = np.unique(surface, return_inverse=True)
    n_surfaces = int(surface.max()) + 1
    closed = np.bincount(surface, weights=bad_face, minlength=n_surfaces) == 0
    return surface, closed


def _weld(vertices: np.ndarray) -> np.ndarray:
    """An index per vertex, equal exactly where the coordinates are equal."""
    bits = np.ascontiguousarray(vertices, dtype=np.float64).copy()
    bits[bits == 0] = 0.0  # -0.0 and 0.0 are one point
    words = bits.view(np.uint64)
    h = np.zeros(len(words), dtype=np.uint64)
    with np.errstate(over="ignore"):
        for column in range(3):
            h = (h ^ _mix(words[:, column])) * np.uint64(0x100000001B3)
    order = np.argsort(h)
    hs, ws = h[order], words[order]
    same_hash = hs[1:] == hs[:-1]
    same_point = same_hash & np.all(ws[1:] == ws[:-1], axis=1)
    if np.any(same_hash & ~same_point):  # a collision: do it the slow, sure way
        return np.unique(words, axis=0, return_inverse=True)[1].ravel()
    label_sorted = np.cumsum(np.r_[0, ~same_point])
    label = np.empty(len(h), dtype=np.int64)
    label[order] = label_sorted
    return label


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: every input bit moves every output bit."""
    x = x ^ (x >> np.uint64(30))
    x = x * np.uint64(0xBF58476D1CE4E5B9)
    x = x ^ (x >> np.uint64(27))
    x = x * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected components of the graph on n nodes with edges (a[i], b[i]): a root per node.

    Union by hooking each root onto the smallest root it meets, then pointer
    jumping until every node points at its root; a few rounds for a mesh.
    """
    parent = np.arange(n)
    while True:
        ra, rb = parent[a], parent[b]
        differ = ra != rb
        if not differ.any():
            return parent
        np.minimum.at(parent, np.maximum(ra, rb)[differ], np.minimum(ra, rb)[differ])
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand

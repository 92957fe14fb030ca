"""A plain vectorised numpy z-buffer: the benchmark's yardstick.

It is not used by the renderer.  It answers the same question as
``RenderResult.ids`` -- which polygon is visible at each pixel centre --
with the classic brute-force method, so the benchmark can compare the
Warnock renderer against "the obvious thing done well in numpy".

Pipeline (all vectorised, no Python loop over triangles; only a loop over
chunks of a bounded number of rows / fragments, to keep memory bounded and
arrays cache-sized):

1. ``prepare``: scene dict -> arrays.  Polygons are fan-triangulated
   (fine for convex polygons; bench scenes are triangles and quads), and
   each triangle remembers the index of its polygon.  This is the "parse"
   step and is *not* part of the timed phases.
2. ``transform``: world -> view (``xv, yv, zv``) -> screen pixels
   ``(sx, sy)`` per scene-format.md.  Asserts every vertex has
   ``zv > near`` (bench scenes never need near clipping).
3. ``setup``: per triangle, the screen-space plane of the interpolated
   depth quantity (``1/zv`` for perspective, which is affine in screen
   space and so gives perspective-correct depth; ``zv`` itself for
   orthographic), and the edge equations.  Triangles whose pixel bounding
   box holds no pixel centre are culled.  Each triangle is split at its
   middle vertex into two trapezoids with a fixed left and right edge;
   each candidate row (row centre ``y = i + 0.5``) of a trapezoid gets the
   exact span of pixel centres inside the triangle by solving the
   edge-function inequalities along that row.  This is the edge-function
   inside test done analytically per row rather than per bounding-box
   pixel, so no candidate outside the triangle is ever generated.
4. ``raster``: spans -> fragments with the np.repeat / arange trick
   (pixel index and depth for every covered pixel centre).
5. ``resolve``: nearest fragment per pixel with one ``np.maximum.at`` on a
   uint64 key ``(depth bits << 32) | polygon index``; the depth bits are the
   IEEE bits of a positive float32 (monotonic as an unsigned integer), of
   ``1/zv`` for perspective (larger is nearer) and complemented ``zv`` for
   orthographic (smaller is nearer).

Pixel centres exactly on an edge are counted inside (either way is allowed
by scene-format.md).  Polygons are two-sided: no back-face culling.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

__all__ = ["ZScene", "prepare", "rasterise", "zbuffer_ids"]

# Upper bounds on the work done per chunk.  Chunks of this size keep every
# temporary array at a few MB (fresh large allocations are expensive here:
# each one page-faults), while the per-chunk Python overhead stays small.
_SPAN_CHUNK = 1 << 16
_FRAG_CHUNK = 1 << 18

# word order of a uint64 seen as two uint32: (low word, high word)
_LO, _HI = (0, 1) if sys.byteorder == "little" else (1, 0)

_DEFAULT_CAMERA = {
    "eye": [0.0, 0.0, 5.0],
    "target": [0.0, 0.0, 0.0],
    "up": [0.0, 1.0, 0.0],
    "projection": "perspective",
    "fov": 45.0,
    "scale": 1.0,
    "near": 0.001,
}


@dataclass
class ZScene:
    """A scene reduced to what the z-buffer needs (already parsed)."""

    tris: np.ndarray       # (T, 3, 3) float64 world-space triangles
    tri_poly: np.ndarray   # (T,) int64 polygon index of each triangle
    width: int
    height: int
    eye: np.ndarray        # (3,)
    basis: np.ndarray      # (3, 3) columns r, u, f
    perspective: bool
    g: float               # 1 / tan(fov / 2) (perspective)
    scale: float           # orthographic half height
    near: float


def prepare(scene: dict) -> ZScene:
    """Turn a scene dict into triangle arrays (the untimed parse step)."""
    width = int(scene.get("width", 512))
    height = int(scene.get("height", 512))
    cam = dict(_DEFAULT_CAMERA)
    cam.update(scene.get("camera", {}) or {})
    eye = np.asarray(cam["eye"], dtype=float)
    target = np.asarray(cam["target"], dtype=float)
    up = np.asarray(cam["up"], dtype=float)
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    nr = np.linalg.norm(r)
    if nr == 0:
        raise ValueError("camera up is parallel to the view direction")
    r /= nr
    u = np.cross(r, f)
    basis = np.stack([r, u, f], axis=1)
    proj = cam.get("projection", "perspective")
    if proj not in ("perspective", "orthographic"):
        raise ValueError(f"unknown projection {proj!r}")

    polys = scene.get("polygons", []) or []
    # group polygons by vertex count so each group is one dense array
    groups: Dict[int, list] = {}
    for idx, p in enumerate(polys):
        groups.setdefault(len(p["vertices"]), []).append(idx)
    tri_list, poly_list = [], []
    for k, idxs in groups.items():
        if k < 3:
            continue
        v = np.array([polys[i]["vertices"] for i in idxs], dtype=float)
        pid = np.asarray(idxs, dtype=np.int64)
        # fan: (0, m, m+1) for m = 1 .. k-2
        for m in range(1, k - 1):
            tri_list.append(v[:, [0, m, m + 1], :])
            poly_list.append(pid)
    if tri_list:
        tris = np.concatenate(tri_list)
        tri_poly = np.concatenate(poly_list)
        order = np.argsort(tri_poly, kind="stable")
        tris, tri_poly = tris[order], tri_poly[order]
    else:
        tris = np.zeros((0, 3, 3))
        tri_poly = np.zeros(0, dtype=np.int64)
    return ZScene(
        tris=np.ascontiguousarray(tris), tri_poly=tri_poly,
        width=width, height=height, eye=eye, basis=basis,
        perspective=(proj == "perspective"),
        g=1.0 / math.tan(math.radians(float(cam["fov"])) / 2.0),
        scale=float(cam["scale"]), near=float(cam["near"]),
    )


def _transform(zs: ZScene):
    """World triangles -> screen x, y and the interpolated depth quantity w.

    Returns three (T, 3) arrays.  For perspective ``w = 1/zv`` (affine in
    screen space); for orthographic ``w = zv``.
    """
    W, H = zs.width, zs.height
    view = (zs.tris.reshape(-1, 3) - zs.eye) @ zs.basis   # (3T, 3)
    xv, yv, zv = view[:, 0], view[:, 1], view[:, 2]
    if zv.size:
        zmin = float(zv.min())
        assert zmin > zs.near, (
            f"zbuffer: a vertex is at depth {zmin} <= near {zs.near}; "
            "this yardstick does no near clipping")
    # sx = (xn + 1)/2*W with xn = g*xv/(a*zv), a = W/H  => W/2 + g*H/2*xv/zv
    if zs.perspective:
        w = 1.0 / zv
        k = zs.g * H * 0.5
        sx = W * 0.5 + k * (xv * w)
        sy = H * 0.5 - k * (yv * w)
    else:
        w = zv
        k = H * 0.5 / zs.scale
        sx = W * 0.5 + k * xv
        sy = H * 0.5 - k * yv
    T = zs.tris.shape[0]
    return sx.reshape(T, 3), sy.reshape(T, 3), w.reshape(T, 3)


def _setup(zs: ZScene, sx, sy, w):
    """Per-triangle edge/depth equations, split into two trapezoids.

    Vertices are sorted by screen y (a top, b middle, c bottom).  Rows whose
    centre y lies in ``[ya, yb)`` form the top trapezoid, bounded by the long
    edge a-c and the short edge a-b; rows with y in ``[yb, yc]`` form the
    bottom one, bounded by a-c and b-c.  In each trapezoid one edge is the
    left bound and the other the right bound on every row, so a row's span
    of inside pixel centres is ``[xl(y), xr(y)]`` with each edge stored as
    ``x(y) = q + m*y``.  A horizontal edge gets m = 0, q = x of its start,
    which gives the right span on the one row where it can matter.

    Returns a dict of per-trapezoid columns (all 1-D, same length):
    ``row0``, ``nrows``, ``mL``, ``qL``, ``mR``, ``qR``, ``pa``, ``c0``,
    ``cr``, ``poly``; the depth quantity at pixel index ``pix = i*W + j``
    on row i is ``pa*pix + c0 + cr*i``.
    """
    W, H = zs.width, zs.height
    x0, x1, x2 = sx[:, 0], sx[:, 1], sx[:, 2]
    y0, y1, y2 = sy[:, 0], sy[:, 1], sy[:, 2]

    # cull: no pixel centre in the bounding box, or zero area
    ymin = np.minimum(np.minimum(y0, y1), y2)
    ymax = np.maximum(np.maximum(y0, y1), y2)
    xmin = np.minimum(np.minimum(x0, x1), x2)
    xmax = np.maximum(np.maximum(x0, x1), x2)
    ex1, ey1 = x1 - x0, y1 - y0
    ex2, ey2 = x2 - x0, y2 - y0
    area2 = ex1 * ey2 - ex2 * ey1
    keep = ((np.maximum(np.ceil(ymin - 0.5), 0.0)
             <= np.minimum(np.floor(ymax - 0.5), H - 1.0))
            & (np.maximum(np.ceil(xmin - 0.5), 0.0)
               <= np.minimum(np.floor(xmax - 0.5), W - 1.0))
            & (np.abs(area2) > 1e-12))
    idx = np.flatnonzero(keep)
    sx, sy, w = sx[idx], sy[idx], w[idx]
    x0, y0 = x0[idx], y0[idx]
    ex1, ey1, ex2, ey2 = ex1[idx], ey1[idx], ex2[idx], ey2[idx]
    ew1 = w[:, 1] - w[:, 0]
    ew2 = w[:, 2] - w[:, 0]
    inv = 1.0 / area2[idx]

    # depth plane w = pa*x + pb*y + pc; at pixel (i, j): x = j+.5, y = i+.5
    # and j = pix - i*W, so w = pa*pix + (pc + .5*pa + .5*pb) + (pb - pa*W)*i
    pa = (ew1 * ey2 - ew2 * ey1) * inv
    pb = (ex1 * ew2 - ex2 * ew1) * inv
    pc = w[:, 0] - pa * x0 - pb * y0
    c0 = pc + 0.5 * pa + 0.5 * pb
    cr = pb - pa * W

    order = np.argsort(sy, axis=1)
    ys = np.take_along_axis(sy, order, axis=1)
    xs = np.take_along_axis(sx, order, axis=1)
    ya, yb, yc = ys[:, 0], ys[:, 1], ys[:, 2]
    xa, xb, xc = xs[:, 0], xs[:, 1], xs[:, 2]

    def edge(xs_, ys_, xe, ye):
        dy = ye - ys_
        flat = dy == 0.0
        m = np.where(flat, 0.0, (xe - xs_) / np.where(flat, 1.0, dy))
        return m, xs_ - m * ys_

    mA, qA = edge(xa, ya, xc, yc)       # long edge
    m1, q1 = edge(xa, ya, xb, yb)       # top short edge
    m2, q2 = edge(xb, yb, xc, yc)       # bottom short edge
    short_left = xb < qA + mA * yb      # b lies left of the long edge

    # rows: top   i in [ceil(ya-.5), ceil(yb-.5) - 1]
    #       bottom i in [ceil(yb-.5), floor(yc-.5)]   (clipped to the image)
    ra = np.maximum(np.ceil(ya - 0.5), 0.0)
    rb = np.ceil(yb - 0.5)
    rc = np.minimum(np.floor(yc - 0.5), H - 1.0)
    top_end = np.minimum(rb - 1.0, H - 1.0)
    bot_start = np.maximum(rb, 0.0)

    def cat(t, b):
        return np.concatenate([t, b])

    nrows = cat(top_end - ra + 1.0, rc - bot_start + 1.0)
    mL = cat(np.where(short_left, m1, mA), np.where(short_left, m2, mA))
    qL = cat(np.where(short_left, q1, qA), np.where(short_left, q2, qA))
    mR = cat(np.where(short_left, mA, m1), np.where(short_left, mA, m2))
    qR = cat(np.where(short_left, qA, q1), np.where(short_left, qA, q2))
    ok = np.flatnonzero(nrows > 0)
    poly = zs.tri_poly[idx]
    return {
        "row0": cat(ra, bot_start)[ok].astype(np.int64),
        "nrows": nrows[ok].astype(np.int64),
        "mL": mL[ok], "qL": qL[ok], "mR": mR[ok], "qR": qR[ok],
        "pa": cat(pa, pa)[ok], "c0": cat(c0, c0)[ok], "cr": cat(cr, cr)[ok],
        "poly": cat(poly, poly)[ok].astype(np.uint32),
    }


def _chunks(cum: np.ndarray, size: int):
    """Cut points splitting items with inclusive running total ``cum`` into
    consecutive groups of about ``size`` (a group holds at least one item)."""
    n = cum.size
    if n == 0:
        return []
    total = int(cum[-1])
    if total <= size:
        return [(0, n)]
    cuts = np.searchsorted(cum, np.arange(size, total, size), side="left")
    b = np.unique(np.concatenate([[0], cuts + 1, [n]]))
    b = b[b <= n]
    return list(zip(b[:-1].tolist(), b[1:].tolist()))


def rasterise(zs: ZScene, timings: Optional[dict] = None,
              span_chunk: int = _SPAN_CHUNK,
              frag_chunk: int = _FRAG_CHUNK) -> np.ndarray:
    """Z-buffer a prepared scene; returns the int32 (H, W) ids map.

    If ``timings`` is a dict, the seconds spent in each phase are stored in
    it under ``transform``, ``setup``, ``raster``, ``resolve`` and
    ``total`` (the parse step, :func:`prepare`, is not included).
    """
    clock = time.perf_counter
    t_start = clock()
    W, H = zs.width, zs.height
    persp = zs.perspective
    sx, sy, w = _transform(zs)
    t1 = clock()
    tz = _setup(zs, sx, sy, w)
    del sx, sy, w
    t2 = clock()
    t_setup = t2 - t1
    t_raster = 0.0
    t_resolve = 0.0

    buf = np.zeros(W * H, dtype=np.uint64)
    rep = np.repeat
    for g0, g1 in _chunks(np.cumsum(tz["nrows"]), span_chunk):
        tA = clock()
        # --- one span per (trapezoid, row) ---
        nr = tz["nrows"][g0:g1]
        ns = int(nr.sum())
        first = np.cumsum(nr) - nr
        rows = np.arange(ns, dtype=np.int64)
        rows += rep(tz["row0"][g0:g1] - first, nr)
        y = rows + 0.5
        xl = rep(tz["mL"][g0:g1], nr) * y
        xl += rep(tz["qL"][g0:g1], nr)
        xr = rep(tz["mR"][g0:g1], nr) * y
        xr += rep(tz["qR"][g0:g1], nr)
        # pixel centres j + .5 in [xl, xr], clipped to the image
        xl -= 0.5
        np.ceil(xl, out=xl)
        np.maximum(xl, 0.0, out=xl)
        xr -= 0.5
        np.floor(xr, out=xr)
        np.minimum(xr, W - 1.0, out=xr)
        cstart = xl.astype(np.int64)
        length = xr.astype(np.int64)
        length -= cstart
        length += 1
        np.maximum(length, 0, out=length)
        base = rows * W
        base += cstart
        pa = rep(tz["pa"][g0:g1], nr)
        cst = rep(tz["cr"][g0:g1], nr) * rows
        cst += rep(tz["c0"][g0:g1], nr)
        poly = rep(tz["poly"][g0:g1], nr)
        tB = clock()
        t_setup += tB - tA
        # --- fragments, in chunks of about frag_chunk ---
        for s0, s1 in _chunks(np.cumsum(length), frag_chunk):
            tC = clock()
            L = length[s0:s1]
            n = int(L.sum())
            if n == 0:
                continue
            start = np.cumsum(L)
            start -= L
            pix = np.arange(n, dtype=np.int64)
            pix += rep(base[s0:s1] - start, L)
            wf = rep(pa[s0:s1], L)
            wf *= pix
            wf += rep(cst[s0:s1], L)
            # key = (float32 bits of depth quantity) << 32 | polygon index,
            # assembled in place as two uint32 words
            kk = np.empty((n, 2), dtype=np.uint32)
            kk.view(np.float32)[:, _HI] = wf
            if not persp:
                np.invert(kk[:, _HI], out=kk[:, _HI])
            kk[:, _LO] = rep(poly[s0:s1], L)
            key = kk.view(np.uint64).reshape(n)
            tD = clock()
            np.maximum.at(buf, pix, key)
            tE = clock()
            t_raster += tD - tC
            t_resolve += tE - tD
    tF = clock()
    ids = buf.view(np.uint32)[_LO::2].astype(np.int32)
    ids[buf == 0] = -1
    ids = ids.reshape(H, W)
    tG = clock()
    t_resolve += tG - tF
    if timings is not None:
        timings.update(transform=t1 - t_start, setup=t_setup,
                       raster=t_raster, resolve=t_resolve,
                       total=tG - t_start)
    return ids


def zbuffer_ids(scene: dict, timings: Optional[dict] = None) -> np.ndarray:
    """ids map (int32, (height, width)) of the visible polygon per pixel.

    ``timings`` (optional dict) receives the phase times of
    :func:`rasterise`; the dict-to-array parse is excluded from them and
    reported separately as ``parse``.
    """
    t0 = time.perf_counter()
    zs = prepare(scene)
    t1 = time.perf_counter()
    ids = rasterise(zs, timings)
    if timings is not None:
        timings["parse"] = t1 - t0
    return ids

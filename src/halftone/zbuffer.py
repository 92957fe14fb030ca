"""A plain vectorised numpy z-buffer: the benchmark's yardstick.

It is not used by the renderer.  It answers the same question as
``RenderResult.ids`` -- which polygon is visible at each pixel centre --
with the classic brute-force method, so the benchmark can compare the
Warnock renderer against "the obvious thing done well in numpy".

Pipeline (all vectorised, no Python loop over triangles; the only loops
run over blocks of a few thousand triangles and, inside them, over chunks
of a bounded number of rows / fragments, so that memory stays bounded and
temporaries stay small and cache-sized):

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
   uint64 key ``(depth bits << 32) | (polygon index + 1)`` into a buffer of
   zeros (0 = nothing drawn, so the ids map is the low word minus 1); the
   depth bits are the IEEE bits of a positive float32 (monotonic as an
   unsigned integer), of ``1/zv`` for perspective (larger is nearer) and
   of ``zv`` complemented for orthographic (smaller is nearer).  Depths
   within a float32 ulp of each other count as a tie (either may win).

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

__all__ = ["ZScene", "prepare", "rasterise", "zbuffer_ids", "scaled",
           "palette", "supersampled_image"]

# Upper bounds on the work done per chunk.  They keep every temporary array
# small (tens to hundreds of kB): such arrays are recycled by the allocator
# and stay in cache, whereas every fresh multi-MB temporary costs a page
# fault per 4 kB, which on small VMs costs more than the arithmetic.  The
# per-chunk Python overhead stays small against the work per chunk.
_TRI_BLOCK = 1 << 13
_SPAN_CHUNK = 1 << 15
_FRAG_CHUNK = 1 << 16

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

    pts: np.ndarray        # (3, 3, T) world coordinates: pts[c, k, t] is
                           # coordinate c of vertex k of triangle t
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
    # structure-of-arrays layout: every later step reads contiguous rows
    pts = np.ascontiguousarray(tris.transpose(2, 1, 0))
    return ZScene(
        pts=pts, tri_poly=tri_poly,
        width=width, height=height, eye=eye, basis=basis,
        perspective=(proj == "perspective"),
        g=1.0 / math.tan(math.radians(float(cam["fov"])) / 2.0),
        scale=float(cam["scale"]), near=float(cam["near"]),
    )


def _transform(zs: ZScene, t0: int, t1: int, row0: int = 0):
    """World triangles t0..t1-1 -> screen x, y and the depth quantity w.

    Returns three (3, B) arrays (row k = vertex k of every triangle).  For
    perspective ``w = 1/zv`` (affine in screen space); for orthographic
    ``w = zv``.  ``row0`` is subtracted from y: the coordinates of a window
    of rows starting at image row ``row0``.
    """
    W, H = zs.width, zs.height
    B = t1 - t0
    view = zs.basis.T @ zs.pts[:, :, t0:t1].reshape(3, 3 * B)
    view -= (zs.basis.T @ zs.eye)[:, None]
    xv, yv, zv = view[0], view[1], view[2]
    if zv.size:
        zmin = float(zv.min())
        assert zmin > zs.near, (
            f"zbuffer: a vertex is at depth {zmin} <= near {zs.near}; "
            "this yardstick does no near clipping")
    # sx = (xn + 1)/2*W with xn = g*xv/(a*zv), a = W/H  => W/2 + g*H/2*xv/zv
    if zs.perspective:
        w = 1.0 / zv
        k = zs.g * H * 0.5
        xv *= w
        yv *= w
    else:
        w = zv
        k = H * 0.5 / zs.scale
    xv *= k
    xv += W * 0.5
    yv *= -k
    yv += H * 0.5 - row0
    return xv.reshape(3, B), yv.reshape(3, B), w.reshape(3, B)


def _edge(xs, ys, xe, ye):
    """Edge from (xs, ys) to (xe, ye) as x(y) = q + m*y (m = 0 if flat)."""
    dy = ye - ys
    flat = dy == 0.0
    dy[flat] = 1.0
    m = xe - xs
    m /= dy
    m[flat] = 0.0
    return m, xs - m * ys


def _setup(zs: ZScene, t0: int, sx, sy, w, H: Optional[int] = None):
    """Per-triangle edge/depth equations, split into two trapezoids.

    Vertices are sorted by screen y (a top, b middle, c bottom).  Rows whose
    centre y lies in ``[ya, yb)`` form the top trapezoid, bounded by the long
    edge a-c and the short edge a-b; rows with y in ``[yb, yc]`` form the
    bottom one, bounded by a-c and b-c.  On a row, the span of pixel centres
    inside the triangle is ``[min(xA, xS), max(xA, xS)]``, xA and xS being
    where the long and the short edge cross the row; each edge is stored as
    ``x(y) = q + m*y``.  A horizontal edge gets m = 0, q = x of its start,
    which gives the right span on the one row where it can matter.

    Returns ``(common, halves)``: ``common`` holds per-triangle columns
    ``mA``, ``qA`` (long edge), ``pa``, ``c0``, ``cr`` (depth: the depth
    quantity at pixel index ``pix = i*W + j`` on row i is
    ``pa*pix + c0 + cr*i``) and ``poly`` (polygon index + 1, so that
    0 can mean "nothing"); ``halves`` is a list of two dicts
    (top, bottom) with ``row0``, ``nrows``, ``mS``, ``qS``.
    ``H`` is the number of rows rasterised (default: the image's).
    """
    W = zs.width
    if H is None:
        H = zs.height
    x0, x1, x2 = sx
    y0, y1, y2 = sy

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
    n = idx.size
    sx = sx[:, idx]
    sy = sy[:, idx]
    w = w[:, idx]
    ymin, ymax = ymin[idx], ymax[idx]
    ex1, ey1, ex2, ey2 = ex1[idx], ey1[idx], ex2[idx], ey2[idx]
    inv = 1.0 / area2[idx]
    ew1 = w[1] - w[0]
    ew2 = w[2] - w[0]

    # depth plane w = pa*x + pb*y + pc; at pixel (i, j): x = j+.5, y = i+.5
    # and j = pix - i*W, so w = pa*pix + (pc + .5*pa + .5*pb) + (pb - pa*W)*i
    pa = (ew1 * ey2 - ew2 * ey1) * inv
    pb = (ex1 * ew2 - ex2 * ew1) * inv
    pc = w[0] - pa * sx[0] - pb * sy[0]
    c0 = pc + 0.5 * pa + 0.5 * pb
    cr = pb - pa * W

    # sort the vertices by y: a = first argmin, c = first argmax, b = other
    ka = np.argmin(sy, axis=0)
    kc = np.argmax(sy, axis=0)
    kb = 3 - ka - kc             # ka != kc since the area is non-zero
    ar = np.arange(n)
    fx, fy = sx.ravel(), sy.ravel()
    ia, ib, ic = ka * n + ar, kb * n + ar, kc * n + ar
    xa, xb, xc = fx[ia], fx[ib], fx[ic]
    ya, yb, yc = ymin, fy[ib], ymax

    mA, qA = _edge(xa, ya, xc, yc)       # long edge
    m1, q1 = _edge(xa, ya, xb, yb)       # top short edge
    m2, q2 = _edge(xb, yb, xc, yc)       # bottom short edge

    # rows: top    i in [ceil(ya-.5), ceil(yb-.5) - 1]
    #       bottom i in [ceil(yb-.5), floor(yc-.5)]   (clipped to the image)
    ra = np.maximum(np.ceil(ya - 0.5), 0.0)
    rb = np.ceil(yb - 0.5)
    rc = np.minimum(np.floor(yc - 0.5), H - 1.0)
    top_end = np.minimum(rb - 1.0, H - 1.0)
    bot_start = np.maximum(rb, 0.0)
    n_top = np.maximum(top_end - ra + 1.0, 0.0).astype(np.int64)
    n_bot = np.maximum(rc - bot_start + 1.0, 0.0).astype(np.int64)
    common = {"mA": mA, "qA": qA, "pa": pa, "c0": c0, "cr": cr,
              "poly": (zs.tri_poly[t0 + idx] + 1).astype(np.uint32)}
    halves = [
        {"row0": ra.astype(np.int64), "nrows": n_top, "mS": m1, "qS": q1},
        {"row0": bot_start.astype(np.int64), "nrows": n_bot,
         "mS": m2, "qS": q2},
    ]
    return common, halves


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
              tri_block: int = _TRI_BLOCK,
              span_chunk: int = _SPAN_CHUNK,
              frag_chunk: int = _FRAG_CHUNK,
              rows: Optional[tuple] = None) -> np.ndarray:
    """Z-buffer a prepared scene; returns the int32 (H, W) ids map.

    ``rows = (r0, r1)`` rasterises only image rows r0 .. r1-1 and returns
    those rows, (r1 - r0, W): the same values as the full map's rows (the
    projection is the whole image's; only the raster window is smaller).

    Triangles go through transform, setup and rasterisation in blocks of
    ``tri_block``; each block's spans are cut into groups of about
    ``span_chunk`` rows, and each group's fragments into chunks of about
    ``frag_chunk``.  The sizes only bound the temporaries; the result does
    not depend on them.

    If ``timings`` is a dict, the seconds spent in each phase are stored in
    it under ``transform``, ``setup``, ``raster``, ``resolve`` and
    ``total`` (the parse step, :func:`prepare`, is not included).
    """
    clock = time.perf_counter
    t_start = clock()
    W, H = zs.width, zs.height
    r0 = 0
    if rows is not None:
        r0, r1 = int(rows[0]), int(rows[1])
        if not 0 <= r0 < r1 <= H:
            raise ValueError(f"rows {rows!r} outside 0..{H}")
        H = r1 - r0
    persp = zs.perspective
    T = zs.pts.shape[2]
    t_transform = t_setup = t_raster = t_resolve = 0.0
    rep = np.repeat
    buf = np.zeros(W * H, dtype=np.uint64)
    t_resolve += clock() - t_start

    for b0 in range(0, T, tri_block):
        b1 = min(T, b0 + tri_block)
        tA = clock()
        sx, sy, w = _transform(zs, b0, b1, r0)
        tB = clock()
        common, halves = _setup(zs, b0, sx, sy, w, H)
        del sx, sy, w
        tC = clock()
        t_transform += tB - tA
        t_setup += tC - tB
        for half in halves:
            for g0, g1 in _chunks(np.cumsum(half["nrows"]), span_chunk):
                tA = clock()
                # --- one span per (trapezoid, row) ---
                nr = half["nrows"][g0:g1]
                ns = int(nr.sum())
                if ns == 0:
                    continue
                first = np.cumsum(nr)
                first -= nr
                rows = np.arange(ns, dtype=np.int64)
                rows += rep(half["row0"][g0:g1] - first, nr)
                y = rows + 0.5
                xa = rep(common["mA"][g0:g1], nr) * y
                xa += rep(common["qA"][g0:g1], nr)
                xs = rep(half["mS"][g0:g1], nr) * y
                xs += rep(half["qS"][g0:g1], nr)
                # pixel centres j + .5 in [lo, hi], clipped to the image
                lo = np.minimum(xa, xs)
                hi = np.maximum(xa, xs, out=xa)
                lo -= 0.5
                np.ceil(lo, out=lo)
                np.maximum(lo, 0.0, out=lo)
                hi -= 0.5
                np.floor(hi, out=hi)
                np.minimum(hi, W - 1.0, out=hi)
                cstart = lo.astype(np.int64)
                length = hi.astype(np.int64)
                length -= cstart
                length += 1
                np.maximum(length, 0, out=length)
                base = rows * W
                base += cstart
                pa = rep(common["pa"][g0:g1], nr)
                cst = rep(common["cr"][g0:g1], nr) * rows
                cst += rep(common["c0"][g0:g1], nr)
                poly = rep(common["poly"][g0:g1], nr)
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
                    # key = (float32 bits of the depth quantity) << 32
                    #       | (polygon index + 1), built as two uint32 words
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
    # low word = polygon index + 1 (0 where nothing was drawn)
    ids = buf.view(np.uint32)[_LO::2].astype(np.int32)
    ids -= 1
    ids = ids.reshape(H, W)
    tG = clock()
    t_resolve += tG - tF
    if timings is not None:
        timings.update(transform=t_transform, setup=t_setup,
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


def scaled(scene: dict, factor: int) -> dict:
    """A shallow copy of a scene dict at ``factor`` times its width and
    height: the same view (the aspect is kept), ``factor**2`` pixel centres
    per pixel of the original, on a regular grid at the centres of its
    sub-pixels."""
    out = dict(scene)
    out["width"] = int(scene.get("width", 512)) * int(factor)
    out["height"] = int(scene.get("height", 512)) * int(factor)
    return out


def _rgb(value) -> np.ndarray:
    v = np.asarray(1.0 if value is None else value, dtype=float)
    return np.repeat(v, 3) if v.ndim == 0 else v.reshape(3)


def palette(scene: dict) -> np.ndarray:
    """(n_polygons + 1, 3) float64: each polygon's colour (``color``, gray or
    RGB, default 1), and the background (default 0) last, so that
    ``palette(scene)[ids]`` is the flat-colour picture of an ids map (-1
    picks the background)."""
    polys = scene.get("polygons", []) or []
    rows = [_rgb(p.get("color")) for p in polys]
    rows.append(_rgb(scene.get("background", 0.0)))
    return np.stack(rows)


def supersampled_image(zs: ZScene, factor: int, colors: np.ndarray,
                       max_samples: int = 1 << 22) -> np.ndarray:
    """Flat-colour picture, box-filtered from ``factor x factor`` samples
    per pixel: (H // factor, W // factor, C) float64.

    ``zs`` is a scene prepared at the sample resolution (:func:`scaled`,
    then :func:`prepare`); ``colors`` is :func:`palette` (or any
    (n_polygons + 1, C) table, the background last).  Each pixel is the mean
    of the colours seen at its ``factor**2`` sample centres.  The samples
    are rasterised in bands of whole pixel rows of at most about
    ``max_samples`` samples each, so memory stays bounded for any factor.
    """
    S = int(factor)
    Ws, Hs = zs.width, zs.height
    if Ws % S or Hs % S:
        raise ValueError(f"{Ws}x{Hs} is not a multiple of the factor {S}")
    W, H = Ws // S, Hs // S
    colors = np.asarray(colors, dtype=np.float64)
    C = colors.shape[1]
    out = np.empty((H, W, C), dtype=np.float64)
    band = max(1, int(max_samples) // (Ws * S))      # pixel rows per band
    inv = 1.0 / (S * S)
    for p0 in range(0, H, band):
        p1 = min(H, p0 + band)
        ids = rasterise(zs, rows=(p0 * S, p1 * S))
        for c in range(C):
            v = colors[:, c][ids]                      # (rows, Ws)
            s = v.reshape(p1 - p0, S, W, S).sum(axis=(1, 3))
            out[p0:p1, :, c] = s * inv
    return out

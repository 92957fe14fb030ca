"""Brute-force reference for the visible-polygon map (independent of halftone).

This module deliberately imports nothing from ``halftone``: it is the yardstick
the renderer is measured against, so it must not share any code (or bugs) with
it.  It follows /work/shared/scene-format.md directly.

Method
------
1. The scene's camera gives the view frame ``f = normalize(target - eye)``,
   ``r = normalize(f x up)``, ``u = r x f``.  Every polygon vertex is moved into
   view coordinates ``(xv, yv, zv) = ((P-eye).r, (P-eye).u, (P-eye).f)``; all
   later work happens there, relative to the eye, which keeps the numbers small
   near the eye.
2. For every pixel centre ``(sx, sy) = (j + 0.5, i + 0.5)`` the screen mapping
   of the format is inverted: ``xn = 2*sx/width - 1``, ``yn = 1 - 2*sy/height``.
   - perspective (``g = 1/tan(fov/2)``, ``a = width/height``): the ray leaves the
     eye with direction ``(xn*a/g, yn/g, 1)``;
   - orthographic: the ray starts on the view plane through the eye at
     ``(xn*a*scale, yn*scale, 0)`` with direction ``(0, 0, 1)``.
   Both directions have a unit ``zv`` component, so the ray parameter ``t`` *is*
   the depth ``zv`` of the point reached.
3. Polygons are taken one at a time (vectorised over all pixels): the ray meets
   the polygon's plane at ``t = (n.c - n.O) / (n.D)`` (``c`` its vertex nearest the eye; the
   normal ``n`` by Newell's method, or, where a self-crossing outline makes the
   net area cancel, the largest cross product of vertex offsets).  Polygons
   without a plane (collinear vertices: zero normal) and rays parallel to the
   plane (``n.D == 0``, edge-on) never hit.  A hit counts only when ``t > near``.
4. Containment uses the nonzero winding rule in the polygon's own plane: the
   hit point and the outline are projected on the coordinate plane that drops
   the dominant axis of the normal (an affine bijection of the polygon's plane,
   so winding numbers only change sign), and the winding number is counted with
   the usual upward/downward crossing rule.
5. The nearest hit (smallest ``zv``) wins; on an exact tie the lowest index wins
   because polygons are visited in index order and only a strictly nearer hit
   replaces the current one.  The second-nearest containing hit is tracked too.

Ambiguous pixels
----------------
A pixel is ``ambiguous`` (its answer may legitimately go either way) when
- the two nearest containing hits have depths equal within a relative
  ``DEPTH_REL_TOL`` (1e-9), or
- its centre lies within ``EDGE_EPS_PX`` (1e-7 px) of a projected edge of a
  polygon that could be visible there.  Each polygon is clipped against the
  near plane (Sutherland-Hodgman, so the clip edge counts as an edge too), its
  vertices are projected to the screen, and the exact distance from the pixel
  centres to every edge segment is computed.  "Could be visible" means the
  depth of the closest point of that edge is not behind the visible depth at
  the pixel (or nothing is visible there).  Only about one pixel per row or
  column crossed by a segment can be that close, so each segment examines just
  those candidates.
Measuring distances to the edges (instead of probing offset rays) also catches
vertices and thin spikes that a few probe rays could miss.
"""
from __future__ import annotations

import math

import numpy as np

# Tolerances that define the ambiguous mask (see the module docstring).
EDGE_EPS_PX = 1e-7
DEPTH_REL_TOL = 1e-9
# Slack on "the edge could be visible": an edge within EDGE_EPS_PX of the centre
# lies at a depth slightly different from the surface at the centre itself.
_EDGE_DEPTH_SLACK = 1e-6

DEFAULT_CAMERA = {
    "eye": [0.0, 0.0, 5.0],
    "target": [0.0, 0.0, 0.0],
    "up": [0.0, 1.0, 0.0],
    "projection": "perspective",
    "fov": 45.0,
    "scale": 1.0,
    "near": 0.001,
}


class Camera:
    """The camera of a scene dict with the scene-format defaults applied."""

    def __init__(self, cam: dict, width: int, height: int):
        c = dict(DEFAULT_CAMERA)
        c.update(cam or {})
        self.eye = np.asarray(c["eye"], dtype=np.float64)
        target = np.asarray(c["target"], dtype=np.float64)
        up = np.asarray(c["up"], dtype=np.float64)
        self.projection = c["projection"]
        if self.projection not in ("perspective", "orthographic"):
            raise ValueError(f"unknown projection {self.projection!r}")
        self.fov = float(c["fov"])
        self.scale = float(c["scale"])
        self.near = float(c["near"])
        self.width = int(width)
        self.height = int(height)
        self.aspect = self.width / self.height
        self.g = 1.0 / math.tan(math.radians(self.fov) / 2.0)

        f = target - self.eye
        if not np.linalg.norm(f) > 0:
            raise ValueError("camera target equals eye")
        f = f / np.linalg.norm(f)
        r = np.cross(f, up)
        if not np.linalg.norm(r) > 0:
            raise ValueError("camera up is parallel to target - eye")
        r = r / np.linalg.norm(r)
        self.f, self.r, self.u = f, r, np.cross(r, f)

    @property
    def perspective(self) -> bool:
        return self.projection == "perspective"

    def to_view(self, points) -> np.ndarray:
        """World points (k, 3) -> view coordinates (k, 3) = (xv, yv, zv)."""
        d = np.asarray(points, dtype=np.float64) - self.eye
        return np.stack([d @ self.r, d @ self.u, d @ self.f], axis=-1)

    def to_screen(self, view) -> np.ndarray:
        """View points (k, 3) with zv > 0 (perspective) -> screen (k, 2) pixels."""
        view = np.asarray(view, dtype=np.float64)
        xv, yv, zv = view[:, 0], view[:, 1], view[:, 2]
        if self.perspective:
            xn = self.g * xv / (self.aspect * zv)
            yn = self.g * yv / zv
        else:
            xn = xv / (self.aspect * self.scale)
            yn = yv / self.scale
        return np.stack([(xn + 1.0) / 2.0 * self.width, (1.0 - yn) / 2.0 * self.height], axis=-1)

    def pixel_rays(self):
        """Rays through all pixel centres, row-major: (origins or None, dirs) in view coords.

        Every direction has zv component 1, so the ray parameter is the depth.
        Perspective rays all start at the eye (origin None = the view origin).
        """
        jj, ii = np.meshgrid(np.arange(self.width), np.arange(self.height))
        sx = (jj.ravel() + 0.5).astype(np.float64)
        sy = (ii.ravel() + 0.5).astype(np.float64)
        xn = 2.0 * sx / self.width - 1.0
        yn = 1.0 - 2.0 * sy / self.height
        if self.perspective:
            dirs = np.stack([xn * self.aspect / self.g, yn / self.g, np.ones_like(xn)], axis=-1)
            return None, dirs
        origins = np.stack([xn * self.aspect * self.scale, yn * self.scale, np.zeros_like(xn)], axis=-1)
        return origins, np.array([0.0, 0.0, 1.0])


def newell_normal(v: np.ndarray) -> np.ndarray:
    """Newell's normal of a closed polygon (k, 3); its length is twice the signed area."""
    w = np.roll(v, -1, axis=0)
    return np.array([
        np.sum((v[:, 1] - w[:, 1]) * (v[:, 2] + w[:, 2])),
        np.sum((v[:, 2] - w[:, 2]) * (v[:, 0] + w[:, 0])),
        np.sum((v[:, 0] - w[:, 0]) * (v[:, 1] + w[:, 1])),
    ])


def plane_normal(v: np.ndarray):
    """Normal of the plane of a planar polygon (k, 3), or None if it has no plane.

    Newell's normal is used when it is well conditioned.  Its length is twice the
    *net* signed area, which cancels for self-crossing outlines such as a
    symmetric bow-tie although the polygon has a plane and covers area; then the
    largest cross product of two vertex offsets from the centroid is used.  A
    polygon is degenerate (None: never hit) only when its vertices are collinear
    up to rounding.
    """
    if len(v) < 3 or not np.all(np.isfinite(v)):
        return None
    extent2 = float(np.max(np.ptp(v, axis=0))) ** 2
    n = newell_normal(v)
    if np.linalg.norm(n) > 1e-6 * extent2:
        return n
    d = v - v.mean(axis=0)
    cross = np.cross(d[:, None, :], d[None, :, :]).reshape(-1, 3)
    lengths = np.linalg.norm(cross, axis=1)
    k = int(np.argmax(lengths))
    if not lengths[k] > 1e-12 * extent2:
        return None
    return cross[k]


def winding_numbers(outline: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Winding numbers of the closed 2D outline (k, 2) around the points (px, py).

    Upward edges crossing the horizontal through a point with the point on their
    left count +1, downward edges with the point on their right count -1.
    """
    ax, ay = outline[:, 0][:, None], outline[:, 1][:, None]
    b = np.roll(outline, -1, axis=0)
    bx, by = b[:, 0][:, None], b[:, 1][:, None]
    px, py = px[None, :], py[None, :]
    cross = (bx - ax) * (py - ay) - (px - ax) * (by - ay)
    up = (ay <= py) & (by > py) & (cross > 0)
    down = (by <= py) & (ay > py) & (cross < 0)
    return up.sum(axis=0) - down.sum(axis=0)


def clip_near(view: np.ndarray, near: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a view-space polygon (k, 3) to zv >= near."""
    out = []
    k = len(view)
    for idx in range(k):
        a, b = view[idx], view[(idx + 1) % k]
        a_in, b_in = a[2] >= near, b[2] >= near
        if a_in:
            out.append(a)
        if a_in != b_in:
            s = (near - a[2]) / (b[2] - a[2])
            p = a + s * (b - a)
            p[2] = near  # exactly on the clip plane
            out.append(p)
    return np.array(out).reshape(-1, 3)


def _scene_parts(scene: dict):
    width = int(scene.get("width", 512))
    height = int(scene.get("height", 512))
    cam = Camera(scene.get("camera", {}), width, height)
    polys = [np.asarray(p["vertices"], dtype=np.float64) for p in scene.get("polygons", [])]
    return cam, polys


def _mark_segment(cam, a, b, za, zb, best, amb):
    """Mark in ``amb`` (H, W) the pixel centres within EDGE_EPS_PX of the screen
    segment a-b whose closest segment point is not behind ``best`` (H, W).

    ``za``, ``zb`` are the depths of the endpoints (both >= near).
    """
    W, H = cam.width, cam.height
    eps = EDGE_EPS_PX
    d = b - a
    # Walk the pixel centres along the segment's major screen axis; for each one
    # only the centre nearest the segment across the minor axis can be within
    # eps (the minor-axis gap is at most 2*eps since |slope| <= 1).
    major = 0 if abs(d[0]) >= abs(d[1]) else 1
    minor = 1 - major
    n_major = W if major == 0 else H
    n_minor = H if major == 0 else W
    lo = max(min(a[major], b[major]) - eps, 0.0)
    hi = min(max(a[major], b[major]) + eps, float(n_major))
    k0 = max(math.ceil(lo - 0.5), 0)
    k1 = min(math.floor(hi - 0.5), n_major - 1)
    if k1 < k0:
        return
    c_major = np.arange(k0, k1 + 1, dtype=np.float64) + 0.5
    m_lo, m_hi = min(a[major], b[major]), max(a[major], b[major])
    clamped = np.clip(c_major, m_lo, m_hi)
    if d[major] != 0:
        on_line = a[minor] + (clamped - a[major]) * (d[minor] / d[major])
    else:
        on_line = np.full_like(c_major, a[minor])
    k_minor = np.floor(on_line)  # centre k+0.5 nearest to on_line
    ok = (k_minor >= 0) & (k_minor < n_minor)
    if not ok.any():
        return
    c_major, k_minor = c_major[ok], k_minor[ok].astype(np.int64)
    centres = np.empty((len(c_major), 2))
    centres[:, major] = c_major
    centres[:, minor] = k_minor + 0.5

    dd = float(d @ d)
    rel = centres - a
    s = np.clip((rel @ d) / dd, 0.0, 1.0) if dd > 0 else np.zeros(len(centres))
    dist = np.hypot(*(rel - s[:, None] * d).T)
    if cam.perspective:  # 1/zv is linear along a projected segment
        z = 1.0 / ((1.0 - s) / za + s / zb)
    else:
        z = (1.0 - s) * za + s * zb
    k_major = (c_major - 0.5).astype(np.int64)
    rows = k_minor if major == 0 else k_major
    cols = k_major if major == 0 else k_minor
    vis = best[rows, cols]
    hit = (dist <= eps) & ((~np.isfinite(vis)) | (z <= vis * (1.0 + _EDGE_DEPTH_SLACK)))
    amb[rows[hit], cols[hit]] = True


def reference_ids(scene: dict):
    """Visible-polygon map of a scene dict by brute-force ray casting.

    Returns ``(ids, ambiguous)``: ``ids`` int32 (height, width), the index of the
    polygon seen at each pixel centre or -1; ``ambiguous`` bool (height, width),
    pixels where the exact answer may legitimately differ (see module docstring).
    """
    cam, polys = _scene_parts(scene)
    H, W = cam.height, cam.width
    N = H * W
    origins, dirs = cam.pixel_rays()
    near = cam.near

    ids = np.full(N, -1, dtype=np.int32)
    best = np.full(N, np.inf)
    second = np.full(N, np.inf)
    views, normals = [], []

    for index, world in enumerate(polys):
        v = cam.to_view(world)
        n = plane_normal(v)
        views.append(v)
        normals.append(n)
        if n is None:
            continue
        # The plane through the vertex nearest the eye, not the centroid: for a
        # polygon reaching from the eye to far away the centroid is far off,
        # and n.c would lose the digits that decide depths near the eye.
        c = v[int(np.argmin(np.einsum("ij,ij->i", v, v)))]
        nc = float(n @ c)
        with np.errstate(divide="ignore", invalid="ignore"):
            if cam.perspective:
                denom = dirs @ n
                t = nc / denom
            else:
                denom = np.full(N, n[2])
                t = (nc - origins @ n) / denom
        # A later polygon can only matter where it is not clearly behind the
        # current best (it could still tie with it); the rest is skipped.
        cand = np.nonzero((denom != 0) & (t > near) & (t <= best * (1.0 + DEPTH_REL_TOL)))[0]
        if cand.size == 0:
            continue
        tc = t[cand]
        if cam.perspective:
            p = dirs[cand] * tc[:, None]
        else:
            p = origins[cand].copy()
            p[:, 2] = tc
        drop = int(np.argmax(np.abs(n)))
        keep = [k for k in range(3) if k != drop]
        wn = winding_numbers(v[:, keep], p[:, keep[0]], p[:, keep[1]])
        inside = wn != 0
        if not inside.any():
            continue
        pix, h = cand[inside], tc[inside]
        nearer = h < best[pix]
        second[pix] = np.where(nearer, best[pix], np.minimum(second[pix], h))
        best[pix] = np.where(nearer, h, best[pix])
        ids[pix[nearer]] = index

    with np.errstate(invalid="ignore"):  # inf - inf where nothing is hit
        ambiguous = np.isfinite(second) & (second - best <= DEPTH_REL_TOL * best)
    ambiguous = ambiguous.reshape(H, W)
    best2d = best.reshape(H, W)

    for v, n in zip(views, normals):
        if n is None:
            continue
        clipped = clip_near(v, near)
        if len(clipped) < 2:
            continue
        screen = cam.to_screen(clipped)
        k = len(clipped)
        for e in range(k):
            e2 = (e + 1) % k
            _mark_segment(cam, screen[e], screen[e2], clipped[e, 2], clipped[e2, 2],
                          best2d, ambiguous)

    return ids.reshape(H, W), ambiguous

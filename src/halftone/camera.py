"""View, clip and project: world polygons to screen polygons with linear depth keys.

Conventions are those of shared/scene-format.md.  Each polygon gets a depth
key that is linear in screen pixels, ``key = A*sx + B*sy + C``, smaller
meaning nearer, which is what the paper's ``d = Ax + By + C`` needs:

- orthographic: ``key = zv``, the view depth itself;
- perspective: ``key = -1/zv``; reciprocal depth is linear in screen space
  for a plane, and ordering by it is ordering by ``zv`` (both are > 0).

Polygons are clipped against the near plane in view space before projection,
so a polygon partly behind the eye is cut at ``zv = near`` rather than
wrapping around through infinity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Optional

import numpy as np

from halftone import kernel
from halftone.kernel import KernelPolygons
from halftone.scene import Camera


@dataclass(frozen=True)
class View:
    """The camera frame and the affine map between pixels and view-plane coordinates.

    For a screen point (sx, sy): ``p = ax*sx + bx``, ``q = ay*sy + by``, where
    (p, q) is (xv, yv) in an orthographic view and (xv/zv, yv/zv) in a
    perspective one.
    """

    eye: np.ndarray
    basis: np.ndarray       # rows r, u, f
    perspective: bool
    near: float
    width: int
    height: int
    ax: float
    bx: float
    ay: float
    by: float

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("kernel_struct", None)  # (a kernel struct: made again)
        return state

    @cached_property
    def kernel_struct(self):
        """Its ht_view (kernel.view_struct), made once: a View is immutable."""
        return kernel.view_struct(self)

    def to_view(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) to view coordinates (xv, yv, zv)."""
        return _rotate(np.asarray(points, dtype=np.float64).reshape(-1, 3) - self.eye, self.basis)

    def direction_to_view(self, vectors: np.ndarray) -> np.ndarray:
        return _rotate(np.asarray(vectors, dtype=np.float64).reshape(-1, 3), self.basis)

    def project(self, view_points: np.ndarray) -> np.ndarray:
        """View points (n, 3), in front of the near plane, to screen pixels (n, 2)."""
        xv, yv, zv = view_points[:, 0], view_points[:, 1], view_points[:, 2]
        if self.perspective:
            p, q = xv / zv, yv / zv
        else:
            p, q = xv, yv
        out = np.empty((len(view_points), 2))
        out[:, 0] = (p - self.bx) / self.ax
        out[:, 1] = (q - self.by) / self.ay
        return out

    def unproject(self, sx: np.ndarray, sy: np.ndarray, key: np.ndarray) -> np.ndarray:
        """Screen points with their depth keys back to view coordinates (n, 3)."""
        p = self.ax * sx + self.bx
        q = self.ay * sy + self.by
        zv = -1.0 / key if self.perspective else key
        out = np.empty((len(key), 3))
        if self.perspective:
            out[:, 0] = p * zv
            out[:, 1] = q * zv
        else:
            out[:, 0] = p
            out[:, 1] = q
        out[:, 2] = zv
        return out


def _rotate(d: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """Rows of d in the frame's axes, written out rather than a matrix product:
    BLAS would pick its own summation order and threads, and the same scene
    must give the same bits on every machine (and this is faster for 3x3)."""
    out = np.empty_like(d)
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    for k in range(3):
        out[:, k] = dx * basis[k, 0] + dy * basis[k, 1] + dz * basis[k, 2]
    return out


def _unit(v: list) -> list:
    """v over its length, summed in index order, in Python floats (numpy's
    calls would cost more than the arithmetic, for the same bits).  A vector
    whose squares would overflow or underflow is first scaled by a power of
    two, which changes no bit of the result (as vectors.vector_lengths)."""
    squares = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if not 2.0 ** -960 <= squares <= 2.0 ** 960:
        largest = max(abs(v[0]), abs(v[1]), abs(v[2]))
        if not 0 < largest < math.inf:
            raise ValueError(f"camera: no direction from the vector {v} (parse_scene refuses such cameras)")
        exponent = math.frexp(largest)[1]
        v = [math.ldexp(c, -exponent) for c in v]
        squares = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    length = math.sqrt(squares)
    return [v[0] / length, v[1] / length, v[2] / length]


def _cross3(a: list, b: list) -> list:
    """The cross product of two 3-vectors, written out."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def make_view(camera: Camera, width: int, height: int) -> View:
    eye, target, up = (camera.eye.tolist(), camera.target.tolist(), camera.up.tolist())
    f = _unit([target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]])
    r = _unit(_cross3(f, up))
    u = _cross3(r, f)
    a = width / height
    if camera.projection == "perspective":
        # math.tan, not np.tan: numpy may use a SIMD tan whose last bit depends on the CPU.
        g = 1.0 / math.tan(math.radians(camera.fov) / 2)
        # xn = g p / a, yn = g q; sx = (xn + 1) W / 2, sy = (1 - yn) H / 2
        ax, bx = 2 * a / (g * width), -a / g
        ay, by = -2 / (g * height), 1 / g
    else:
        # xn = p / (a scale), yn = q / scale
        s = camera.scale
        ax, bx = 2 * a * s / width, -a * s
        ay, by = -2 * s / height, s
    basis = np.array([r, u, f])
    basis.flags.writeable = False  # (render.py keeps a scene's views)
    return View(eye=camera.eye, basis=basis, perspective=camera.projection == "perspective",
                near=camera.near, width=width, height=height, ax=ax, bx=bx, ay=ay, by=by)


@dataclass(frozen=True)
class ScreenPolygons:
    """The scene's polygons as the kernel sees them, plus what shading needs back."""

    kernel: KernelPolygons
    source_index: np.ndarray   # int64 (n,): scene index of each screen polygon
    normals: np.ndarray        # float64 (n, 3): unit normal in view space
    plane_h: np.ndarray        # float64 (n,): the plane is normals . X = plane_h in view space
    view: View
    dropped: int               # projections with no area (degenerate or edge-on)
    culled_behind: int         # wholly behind the near plane
    culled_outside: int        # wholly off the image
    culled_hidden: int = 0     # back faces of closed surfaces (closed_surfaces.py)

    def scene_lookup(self) -> np.ndarray:
        """int32 (n + 1,): each screen polygon's scene index, and -1 last, so
        that np.take(lookup, numbers) maps kernel numbers (-1 among them)."""
        return np.append(self.source_index.astype(np.int32), np.int32(-1))


def project_polygons(vertices: np.ndarray, offsets: np.ndarray, view: View,
                     hidden: Optional[np.ndarray] = None, threads: int = 1) -> ScreenPolygons:
    """World polygons (vertices, offsets) to screen polygons with depth planes.

    ``hidden`` (bool (n,)) marks polygons known to be hidden from the eye
    (closed_surfaces.hidden_back_faces), which are left out before any work.
    The arithmetic is in C (csrc/project.c), a polygon at a time, the
    polygons shared among ``threads`` (the same output on any number):

    - its vertices to view space; left out if wholly behind the near plane
      (``zv <= near`` at every vertex), cut at ``zv = near`` if it crosses
      it (Sutherland-Hodgman, each crossing interpolated from the end nearer
      the plane, so that two polygons sharing an edge are cut at one point);
    - its unit normal by Newell's method, or, where that is under 1e-2 of
      the sum of squared edge lengths (an outline crossing itself cancels
      it), the fan's longest cross product if that is longer; dropped as a
      line if the normal is under 1e-12 of that sum;
    - its plane offset h from its vertex nearest the eye (a floor reaching
      far away would lose at its centroid the digits that matter near the
      eye); dropped as edge-on if the plane passes the eye within 1e-12 of
      the distance to the nearer of its centroid and that vertex
      (perspective), or its normal is within a sine of 1e-12 of square to
      the view (orthographic);
    - projected; left out if wholly off the image;
    - its depth key coefficients; dropped if they overflow.

    Sums run over a polygon's vertices in order from the first; lengths of
    normals are taken without overflow or underflow (vectors.vector_lengths).
    Then polygons in one plane are given one depth plane (csrc/coplanar.c):
    each polygon's plane is fitted to its own vertices, so two polygons in one
    plane get keys that differ in their last bits, and which is nearer would
    be decided by rounding.  Polygons whose keys agree within 1e-10
    (relative) at every vertex of both (candidates: among the 8 neighbours in
    the order of their constant coefficients scaled to the image, within
    1e-8 there and in the slopes) take the plane of the lowest-numbered of
    their group; the kernel's tie rule (lower number wins) then decides, as
    documented.  tests/projection_reference.py is the same in numpy.
    """
    p = kernel.project(vertices, offsets, view, hidden, threads=threads)
    return ScreenPolygons(
        kernel=KernelPolygons(xy=p.xy, offsets=p.offsets, planes=p.planes),
        source_index=p.source, normals=p.normals, plane_h=p.h, view=view,
        dropped=p.dropped, culled_behind=p.culled_behind, culled_outside=p.culled_outside,
        culled_hidden=p.culled_hidden)

"""Closed surfaces in a scene, and the back faces of them no ray can reach.

Polygons are two-sided, so a face seen from behind is drawn like any other.
But where polygons join edge to edge into a closed surface, consistently
oriented, and the eye is outside it, every ray that meets the surface from
its inside (at a back face) has entered it through a front face before: the
back faces are hidden, whatever else is in the scene.  Handing them to the
kernel would only make it prove so, pixel by pixel, for half of every mesh
(which on the benchmark's meshes is half the kernel's time); dropping them
here changes no pixel whose centre is off the silhouette edges (on one, which of the two faces meeting there covers the centre is a
tie the reference leaves open too).

A surface keeps all its polygons unless every condition below holds:

- closed: with vertices joined by exact equality of their coordinates, every
  edge is shared by exactly two of its polygons, running along it in
  opposite directions (no boundary, no edge of three faces, no face flipped
  against its neighbour);
- opaque: none of its polygons is translucent (glass shows its back faces);
- wholly in front of the near plane: nothing clips it open, and the eye is
  outside it (a surface round the eye would pass behind it too, and so would
  one of its vertices);
- it encloses a volume, whose sign says which way its faces point, and is
  not flat: its mean thickness (volume over area) is at least ten times the
  non-planarity a scene's polygons may have (HALFTONE_PLANARITY) of its size.
  Two faces back to back enclose nothing, and which is nearer is a tie the
  lower index wins; two that leave their plane as far as allowed enclose a
  sliver between their diagonals, and are as much a tie.

What is assumed, not checked: that the surface does not pass through itself
so as to turn part of it inside out (a region of negative winding number).
An arm through a body is fine (winding 2 there); a dent pushed out through
the far side is not, and is a broken mesh.  ``RenderOptions(cull=False)`` /
``--no-cull`` keeps every polygon.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from halftone import kernel
from halftone.limits import Limits, current_limits


def hidden_back_faces(vertices: np.ndarray, offsets: np.ndarray, view,
                      opaque: Optional[np.ndarray] = None, limits: Optional[Limits] = None,
                      threads: int = 1, surfaces: Optional[kernel.ClosedSurfaces] = None) -> np.ndarray:
    """Bool (n,): the scene polygons that are back faces of closed surfaces the eye is outside.

    vertices (m, 3) and offsets (n+1,) are the scene's world polygons and
    ``view`` a camera.View; ``opaque`` (bool (n,)) marks the polygons that
    hide what is behind them (all, when None).  The work is in C
    (csrc/closed.c), near linear in the polygons, shared among ``threads``
    (runs of faces welded and matched each on its own, then the edges
    between them; the same answer on any number).  ``limits``: those in
    force (read from the environment when None).  ``surfaces``: what
    closed_surfaces() found of the same polygons and ``opaque`` (no view
    changes it), so that only the view's part is done.
    """
    return kernel.hidden_back_faces(vertices, offsets, view.eye, view.basis[2], view.perspective,
                                    view.near, opaque, thickness=flat_thickness(limits), threads=threads,
                                    surfaces=surfaces)


def closed_surfaces(vertices: np.ndarray, offsets: np.ndarray, opaque: Optional[np.ndarray] = None,
                    threads: int = 1) -> kernel.ClosedSurfaces:
    """The closed, opaque surfaces of world polygons, and their faces'
    normals: all of the conditions above that no view changes (welding the
    vertices and matching the edges are most of the work).  For
    hidden_back_faces(surfaces=...)."""
    return kernel.closed_surfaces(vertices, offsets, opaque, threads=threads)


def flat_thickness(limits: Optional[Limits] = None) -> float:
    """The mean thickness, over a surface's size, under which it is flat."""
    return FLAT_THICKNESS_PER_PLANARITY * (limits or current_limits()).planarity


#: A surface is flat below this many times the allowed non-planarity.
FLAT_THICKNESS_PER_PLANARITY = 10.0

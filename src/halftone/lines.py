"""Figure 5a: a hidden-line drawing from the display file's points.

The paper: "the display file consists of the points along the visible
boundaries and intersection of the polygons ... each point in the scan is
compared with the first point in the sorted display file until a match is
found, then that point can be intensified."  The points are where the
display file's records of one polygon meet records of another polygon or of
the background: mostly the subdivision's pixel-size records, which lie along
every visible edge and intersection, and the sides of larger records where an
edge passed between two rows or columns of pixel centres (halftone classifies
squares against their pixel centres, so such an edge needs no pixel records).

Of two neighbouring pixels (left-right or above-below) that show different
polygons, one is drawn, so the lines are one pixel wide: the one showing a
polygon rather than the background; of two polygons, the one nearer at the
point between the two pixel centres (its plane extended), which is the
polygon whose edge it is where one polygon hides another.  Hidden edges
give no points: nothing there changes in the visible-polygon map.  No
lighting is computed.
"""
from __future__ import annotations

import numpy as np

BAND_ROWS = 256   # rows per band: the comparison masks stay small


def line_points(ids: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """Bool (h, w): the drawn points of the visible-polygon map ``ids`` (kernel
    polygon numbers, -1 background) whose polygons have depth keys ``planes``."""
    h, w = ids.shape
    mask = np.zeros((h, w), dtype=bool)
    for r0 in range(0, h, BAND_ROWS):
        r1 = min(h, r0 + BAND_ROWS)
        band = ids[r0:r1]
        # Left-right neighbours, in this band.
        rows, cols = np.nonzero(band[:, 1:] != band[:, :-1])
        _mark(mask, planes, rows + r0, cols, rows + r0, cols + 1,
              band[rows, cols], band[rows, cols + 1], cols + 1.0, rows + r0 + 0.5)
        # Above-below neighbours, including the pair across the band's lower edge.
        r_end = min(h - 1, r1)
        if r_end > r0:
            upper, lower = ids[r0:r_end], ids[r0 + 1:r_end + 1]
            rows, cols = np.nonzero(upper != lower)
            _mark(mask, planes, rows + r0, cols, rows + r0 + 1, cols,
                  upper[rows, cols], lower[rows, cols], cols + 0.5, rows + r0 + 1.0)
    return mask


def _mark(mask, planes, ra, ca, rb, cb, a, b, mx, my):
    """Of each pair (pixel (ra, ca) showing a, pixel (rb, cb) showing b), mark one."""
    if len(a) == 0:
        return
    take_a = b < 0
    both = (a >= 0) & (b >= 0)
    if both.any():
        pa, pb = a[both], b[both]
        x, y = mx[both], my[both]
        key_a = planes[pa, 0] * x + planes[pa, 1] * y + planes[pa, 2]
        key_b = planes[pb, 0] * x + planes[pb, 1] * y + planes[pb, 2]
        take_a[both] = key_a <= key_b   # smaller key is nearer; a tie goes to the left or upper pixel
    mask[ra[take_a], ca[take_a]] = True
    mask[rb[~take_a], cb[~take_a]] = True

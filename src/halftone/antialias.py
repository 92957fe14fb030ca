"""Anti-aliased pixels: each a weighted sum of the polygons seen in it.

The kernel gives every pixel that is still complex at pixel size (it holds
an edge or a line of intersection) a list of fragments: each polygon seen in
it, with the share of its area where it is seen (``--aa N``: counted on
2^N x 2^N sub-squares; ``--aa exact``: exactly).  Every other pixel lies
wholly inside what one square shows, and keeps its value, shaded once.  An
anti-aliased pixel's value is the sum over its fragments of the share times
that polygon's shading function at the pixel's centre.
"""
from __future__ import annotations

import numpy as np

from halftone import kernel


def fragment_pixels(fragments: np.ndarray, width: int) -> np.ndarray:
    """The flat pixel index (y * width + x) of each fragment, int64."""
    return fragments["y"].astype(np.int64) * width + fragments["x"]


def composite(image: np.ndarray, fragments: np.ndarray, values: np.ndarray = None, *,
              table: np.ndarray = None) -> np.ndarray:
    """Replace the fragments' pixels of ``image`` ((h, w) or (h, w, c)) by their
    weighted sums, clipped to [0, 1].  Each fragment's value is its row of
    ``values`` (n, c), or, for a mode that gives a polygon one value all
    over, its polygon's row of ``table`` (shading.polygon_values).  A pixel's
    fragments are summed in the order given, wherever they are in the list:
    the same bits on every run.  The sums are in C (csrc/composite.c): in
    numpy they took several passes and arrays of the fragments' size."""
    if not len(fragments):
        return image
    target = image
    if image.dtype != np.float64 or not image.flags.c_contiguous:
        target = np.ascontiguousarray(image, dtype=np.float64)
    kernel.composite(target, fragments, values=values, table=table)
    if target is not image:
        image[...] = target
    return image

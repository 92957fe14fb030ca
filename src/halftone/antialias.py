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


def fragment_pixels(fragments: np.ndarray, width: int) -> np.ndarray:
    """The flat pixel index (y * width + x) of each fragment, int64."""
    return fragments["y"].astype(np.int64) * width + fragments["x"]


def composite(image: np.ndarray, fragments: np.ndarray, values: np.ndarray,
              pixels: np.ndarray = None) -> np.ndarray:
    """Replace the fragments' pixels of ``image`` ((h, w) or (h, w, c)) by their
    weighted sums; ``values`` (n, c) is each fragment's polygon's value there
    (``pixels``: their fragment_pixels, if already at hand)."""
    height, width = image.shape[:2]
    flat = image.reshape(height * width, -1)
    if not len(fragments):
        return image
    if pixels is None:
        pixels = fragment_pixels(fragments, width)
    weighted = values * fragments["weight"][:, None]
    # The kernel gives each pixel's fragments one after another: sum each run.
    starts = np.flatnonzero(np.concatenate(([True], pixels[1:] != pixels[:-1])))
    at = pixels[starts]
    if np.bincount(at, minlength=height * width).max() == 1:
        flat[at] = np.clip(np.add.reduceat(weighted, starts, axis=0), 0.0, 1.0)
        return image
    touched = np.unique(pixels)  # a pixel's fragments apart: added one by one
    flat[touched] = 0.0
    np.add.at(flat, pixels, weighted)  # a fixed order: same bits on every run
    flat[touched] = np.clip(flat[touched], 0.0, 1.0)
    return image

"""The display file: what the subdivision resolved, and its raster scan into pixels.

Each record is a square (clipped to the image) and the polygon seen in all of
it, -1 for background; polygon numbers are the scene's own indices.  For the
paper's first decision procedure the pixel-size records lie along visible
edges and visible intersections; the larger ones are areas one polygon fills.
The second (edge) procedure adds segments: squares split by one line, with a
polygon on either side.  The third (scan line) writes runs one row high.
With anti-aliasing, each pixel still complex at pixel size also has
fragments: the polygons seen in it and the share of its area each covers.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from halftone import kernel


@dataclass(frozen=True)
class DisplayFile:
    entries: np.ndarray   # int32 (n, 5): x, y, w, h, polygon (scene index or -1)
    width: int
    height: int
    segments: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=kernel.SEGMENT_DTYPE))
    fragments: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=kernel.FRAGMENT_DTYPE))

    def __len__(self) -> int:
        return len(self.entries) + len(self.segments)

    def scan(self) -> np.ndarray:
        """The visible-polygon map, int32 (height, width), by a raster-order sweep."""
        return kernel.scan(self.entries, self.width, self.height, self.segments)

    def edge_mask(self) -> np.ndarray:
        """Pixels resolved at pixel size: the display file's points (Figure 5a)."""
        mask = np.zeros((self.height, self.width), dtype=bool)
        e = self.entries
        points = e[(e[:, 2] == 1) & (e[:, 3] == 1)]
        mask[points[:, 1], points[:, 0]] = True
        return mask

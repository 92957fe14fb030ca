"""The subdivision made visible: the display file's squares drawn over the picture.

As the paper's Figures 1a and 1b show the mosaic of squares its decision
procedures produce, this draws the outline of every record of the display
file (squares, the edge method's split squares, the scan-line method's
runs) over a faded copy of the picture.  Records one pixel in size, which
line the visible edges and intersections, come out solid.
"""
from __future__ import annotations

import numpy as np

from halftone import kernel
from halftone.display_file import DisplayFile

LINE = np.array([200, 30, 30], dtype=np.uint8)    # outlines
FADE = 0.45                                        # how much of the picture shows through


def mosaic_picture(display_file: DisplayFile, image: np.ndarray) -> np.ndarray:
    """uint8 RGB (h, w, 3): the picture, faded, with each record's outline."""
    n_e, n_s = len(display_file.entries), len(display_file.segments)
    entries = display_file.entries.copy()
    entries[:, 4] = np.arange(n_e, dtype=np.int32)
    segments = display_file.segments.copy()
    segments["left"] = segments["right"] = n_e + np.arange(n_s, dtype=np.int32)
    records = kernel.scan(entries, display_file.width, display_file.height, segments)
    edge = np.zeros(records.shape, dtype=bool)
    edge[:, 1:] |= records[:, 1:] != records[:, :-1]
    edge[:, :-1] |= records[:, 1:] != records[:, :-1]
    edge[1:, :] |= records[1:, :] != records[:-1, :]
    edge[:-1, :] |= records[1:, :] != records[:-1, :]
    rgb = image if image.ndim == 3 else np.repeat(image[:, :, None], 3, axis=2)
    out = np.rint((1 - FADE) * 255 + FADE * 255 * np.clip(rgb, 0, 1)).astype(np.uint8)
    out[edge] = LINE
    return out

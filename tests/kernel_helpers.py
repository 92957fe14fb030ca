"""Build KernelPolygons from plain lists of 2D outlines, for the C kernel's tests."""
import numpy as np

from halftone.kernel import KernelPolygons


def polygons(outlines, planes=None):
    """outlines: list of [(x, y), ...] in pixels; planes: list of (A, B, C) or None (all key 0)."""
    xy = np.array([p for outline in outlines for p in outline], dtype=np.float64).reshape(-1, 2)
    offsets = np.concatenate([[0], np.cumsum([len(o) for o in outlines])]).astype(np.int64)
    if planes is None:
        planes = np.zeros((len(outlines), 3))
    return KernelPolygons(xy=xy, offsets=offsets, planes=np.array(planes, dtype=np.float64).reshape(-1, 3))

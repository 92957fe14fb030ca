"""Polygons in one plane share one depth plane (camera._share_coplanar_planes),
and the sort that finds them is numpy's stable one, only faster."""
from __future__ import annotations

import numpy as np
import pytest

from halftone.camera import _share_coplanar_planes, _stable_argsort


@pytest.mark.parametrize("seed", range(4))
def test_the_fast_stable_argsort_gives_numpys_stable_order(seed):
    rng = np.random.default_rng(seed)
    for _ in range(500):
        n = int(rng.integers(0, 80)) if rng.random() < 0.5 else int(rng.integers(500, 3000))
        values = rng.integers(0, 6, n).astype(float)  # many ties
        for special, share in ((np.nan, 0.1), (-0.0, 0.1), (0.0, 0.05), (np.inf, 0.05), (-np.inf, 0.05)):
            values[rng.random(n) < share] = special
        if rng.random() < 0.3:
            values = rng.random(n)  # no ties
        expected = np.argsort(values, kind="stable")
        assert np.array_equal(_stable_argsort(values.copy()), expected)


def test_a_fan_of_polygons_in_one_plane_takes_its_first_polygons_plane():
    # Four triangles of one plane z = 0.1 x + 0.2 y + 3, each plane fitted with
    # its own rounding, and one triangle off the plane.
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 50, size=(15, 2))
    key = 0.1 * xy[:, 0] + 0.2 * xy[:, 1] + 3.0
    key[12:] += np.array([1.0, 2.0, 0.5])
    planes = []
    for k in range(5):
        p = xy[3 * k:3 * k + 3]
        a = np.column_stack([p, np.ones(3)])
        planes.append(np.linalg.solve(a, key[3 * k:3 * k + 3]))
    planes = np.array(planes)
    assert len({tuple(p) for p in planes[:4]}) > 1  # rounding made them differ
    offsets = np.arange(0, 16, 3, dtype=np.int64)
    shared = _share_coplanar_planes(planes, xy, offsets, 64, 64)
    for k in range(4):
        assert np.array_equal(shared[k], planes[0])
    assert np.array_equal(shared[4], planes[4])

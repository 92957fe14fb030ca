"""Polygons in one plane share one depth plane (csrc/coplanar.c, through
kernel.share_coplanar_planes), as the numpy reading in
tests/projection_reference.py shares them, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from halftone import kernel

import projection_reference


def _shared(planes, xy, offsets, width=64, height=64):
    out = np.array(planes, dtype=np.float64, order="C")
    n = kernel.share_coplanar_planes(out, xy, offsets, width, height)
    return out, n


@pytest.mark.parametrize("seed", range(4))
def test_the_references_fast_stable_argsort_gives_numpys_stable_order(seed):
    rng = np.random.default_rng(seed)
    for _ in range(500):
        n = int(rng.integers(0, 80)) if rng.random() < 0.5 else int(rng.integers(500, 3000))
        values = rng.integers(0, 6, n).astype(float)  # many ties
        for special, share in ((np.nan, 0.1), (-0.0, 0.1), (0.0, 0.05), (np.inf, 0.05), (-np.inf, 0.05)):
            values[rng.random(n) < share] = special
        if rng.random() < 0.3:
            values = rng.random(n)  # no ties
        expected = np.argsort(values, kind="stable")
        assert np.array_equal(projection_reference.stable_argsort(values.copy()), expected)


def _fitted_planes(rng, xy, keys):
    """Each triangle's plane through its own three keys (its own rounding)."""
    planes = []
    for k in range(len(xy) // 3):
        a = np.column_stack([xy[3 * k:3 * k + 3], np.ones(3)])
        planes.append(np.linalg.solve(a, keys[3 * k:3 * k + 3]))
    return np.array(planes)


def test_a_fan_of_polygons_in_one_plane_takes_its_first_polygons_plane():
    # Four triangles of one plane z = 0.1 x + 0.2 y + 3, each plane fitted with
    # its own rounding, and one triangle off the plane.
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 50, size=(15, 2))
    key = 0.1 * xy[:, 0] + 0.2 * xy[:, 1] + 3.0
    key[12:] += np.array([1.0, 2.0, 0.5])
    planes = _fitted_planes(rng, xy, key)
    assert len({tuple(p) for p in planes[:4]}) > 1  # rounding made them differ
    offsets = np.arange(0, 16, 3, dtype=np.int64)
    shared, n = _shared(planes, xy, offsets)
    for k in range(4):
        assert np.array_equal(shared[k], planes[0])
    assert np.array_equal(shared[4], planes[4])
    assert n == 3


def _scene_of_groups(rng, n_groups, per_group, loners):
    """Triangles in n_groups planes (per_group each, in shuffled order) and
    loners in planes of their own, some nearly one of the groups'."""
    tris, keys = [], []
    for g in range(n_groups):
        a, b, c = rng.normal(size=3) * [0.01, 0.01, 1]
        for _ in range(per_group):
            p = rng.uniform(0, 64, size=(3, 2))
            tris.append(p)
            keys.append(a * p[:, 0] + b * p[:, 1] + c)
    for _ in range(loners):
        p = rng.uniform(0, 64, size=(3, 2))
        a, b, c = rng.normal(size=3) * [0.01, 0.01, 1]
        if rng.random() < 0.3 and keys:  # within a hair of a group's plane
            near = keys[int(rng.integers(0, len(keys)))]
            c = float(np.mean(near)) * (1 + 1e-9)
        tris.append(p)
        keys.append(a * p[:, 0] + b * p[:, 1] + c)
    order = rng.permutation(len(tris))
    xy = np.concatenate([tris[i] for i in order])
    key = np.concatenate([keys[i] for i in order])
    return xy, _fitted_planes(rng, xy, key), np.arange(0, len(xy) + 1, 3, dtype=np.int64)


@pytest.mark.parametrize("seed", range(6))
def test_groups_are_found_as_the_numpy_reading_finds_them(seed):
    rng = np.random.default_rng(seed)
    xy, planes, offsets = _scene_of_groups(rng, int(rng.integers(1, 20)), int(rng.integers(2, 12)),
                                           int(rng.integers(0, 300)))
    shared, n = _shared(planes, xy, offsets)
    expected = projection_reference.share_coplanar_planes(planes, xy, offsets, 64, 64)
    assert np.array_equal(shared.view(np.uint64), expected.view(np.uint64))
    # (a polygon may join a group whose first plane is already its own, bit for bit)
    assert n >= int(np.count_nonzero((expected != planes).any(axis=1))) > 0


@pytest.mark.parametrize("seed", range(4))
def test_ties_zeros_and_non_finite_keys_sort_as_numpy_sorts_them(seed):
    # Many equal constant coefficients (and -0.0, infinities, NaN from a zero
    # plane) put the radix sort's order to the test: the candidates, and so
    # the groups, depend on it.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 3000))
    planes = np.zeros((n, 3))
    planes[:, 2] = rng.integers(0, 4, n) * 0.5
    planes[:, :2] = rng.integers(0, 3, (n, 2)) * 1e-12
    for special, share in ((-0.0, 0.1), (np.inf, 0.02), (-np.inf, 0.02), (np.nan, 0.02)):
        planes[rng.random(n) < share, 2] = special
    planes[rng.random(n) < 0.05] = 0.0  # scale 0: the constant is NaN
    xy = rng.uniform(0, 64, size=(3 * n, 2))
    offsets = np.arange(0, 3 * n + 1, 3, dtype=np.int64)
    shared, _ = _shared(planes, xy, offsets)
    with np.errstate(all="ignore"):
        expected = projection_reference.share_coplanar_planes(planes, xy, offsets, 64, 64)
    assert np.array_equal(shared.view(np.uint64), expected.view(np.uint64))


def test_sharing_refuses_what_it_cannot_read():
    xy = np.zeros((3, 2))
    with pytest.raises(ValueError, match="offsets: expected 2 values"):
        kernel.share_coplanar_planes(np.zeros((1, 3)), xy, np.array([0, 3, 6]), 8, 8)
    with pytest.raises(ValueError, match="C-contiguous float64"):
        kernel.share_coplanar_planes(np.zeros((1, 3), dtype=np.float32), xy, np.array([0, 3]), 8, 8)
    with pytest.raises(kernel.KernelError):
        kernel.share_coplanar_planes(np.zeros((1, 3)), xy, np.array([0, 4]), 8, 8)
    assert kernel.share_coplanar_planes(np.zeros((0, 3)), np.zeros((0, 2)), np.array([0]), 8, 8) == 0

"""vectors.vector_lengths: the lengths of 3-vectors at any magnitude."""
from __future__ import annotations

import math

import numpy as np
import pytest

from halftone.vectors import vector_lengths


def _lengths(v: np.ndarray) -> np.ndarray:
    return vector_lengths(v[:, 0], v[:, 1], v[:, 2])


@pytest.mark.parametrize("power", [-1000, -600, -300, 0, 300, 500, 700])
def test_lengths_scale_with_their_vectors_by_powers_of_two(power):
    rng = np.random.default_rng(power % 97)
    v = rng.normal(size=(500, 3)) * 10.0 ** rng.uniform(-3, 3, (500, 1))
    v[::7, 2] = 0.0  # vectors in a plane of the axes, and
    v[::11] = 0.0    # zero vectors
    base = _lengths(v)
    assert np.array_equal(_lengths(np.ldexp(v, power)), np.ldexp(base, power))


def test_lengths_in_the_safe_range_are_the_plain_sum_in_index_order():
    rng = np.random.default_rng(5)
    v = rng.normal(size=(1000, 3))
    plain = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])
    assert np.array_equal(_lengths(v), plain)


def test_lengths_at_the_ends_of_the_float_range_are_right_to_rounding():
    for v in ([1e200, -3e199, 2e200], [1e-200, 5e-201, -3e-200], [3e-310, 0.0, 4e-310], [1e308, 1e308, 0.0]):
        got = float(_lengths(np.array([v]))[0])
        want = math.hypot(*v)
        assert math.isfinite(got) and abs(got - want) <= 4e-16 * want, v

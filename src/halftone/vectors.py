"""Lengths of 3-vectors that neither overflow nor underflow."""
from __future__ import annotations

import numpy as np

#: Sums of squares inside this range of powers of two were summed without
#: overflow and without squares losing digits to underflow.
_SQUARES_IN_RANGE = (2.0 ** -960, 2.0 ** 960)


def vector_lengths(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """sqrt(x*x + y*y + z*z), elementwise, for any finite components.

    A polygon's normal (Newell's, or a cross product) has the units of an
    area, so its squared length those of an area squared: at coordinates
    of 1e77 it overflows, at 1e-77 it underflows, and the polygon would be
    taken for a line.  Where the sum leaves a safe range, the vector is
    scaled by the power of two that brings its largest component near 1
    before it is squared: that changes no bit of the length but its
    exponent, so a scene scaled by a power of two gives the same pictures.
    Elsewhere the sum is the plain one, in index order, as ever.
    """
    with np.errstate(over="ignore", under="ignore"):
        squares = x * x + y * y + z * z
    out = np.sqrt(squares)
    out_of_range = ~((squares >= _SQUARES_IN_RANGE[0]) & (squares <= _SQUARES_IN_RANGE[1]))
    if out_of_range.any():
        bx, by, bz = (np.asarray(v)[out_of_range] for v in (x, y, z))
        largest = np.maximum(np.maximum(np.abs(bx), np.abs(by)), np.abs(bz))
        _, exponent = np.frexp(largest)  # largest = f 2^exponent, f in [0.5, 1); 0 for 0
        sx, sy, sz = (np.ldexp(v, -exponent) for v in (bx, by, bz))
        out[out_of_range] = np.ldexp(np.sqrt(sx * sx + sy * sy + sz * sz), exponent)
    return out

"""csrc/scan.c: the raster-order scan of a display file into the visible-polygon map."""
import numpy as np
import pytest

from halftone import kernel
from halftone.errors import KernelError


def test_scan_writes_each_record_over_its_area():
    entries = np.array([[0, 0, 4, 4, 7], [4, 0, 4, 4, -1], [0, 4, 8, 1, 3],
                        [0, 5, 2, 3, 1], [2, 5, 6, 3, 2]], dtype=np.int32)
    ids = kernel.scan(entries, 8, 8)
    expect = np.full((8, 8), -9)
    for x, y, w, h, p in entries:
        expect[y:y + h, x:x + w] = p
    assert (ids == expect).all()


def test_scan_is_independent_of_record_order():
    rng = np.random.default_rng(3)
    entries = np.array([[x, y, 1, 1, (x * 7 + y) % 5] for y in range(6) for x in range(9)], dtype=np.int32)
    ids = kernel.scan(entries, 9, 6)
    shuffled = entries[rng.permutation(len(entries))]
    assert (kernel.scan(shuffled, 9, 6) == ids).all()


@pytest.mark.parametrize("entries", [
    [[0, 0, 4, 4, 0]],                                   # does not cover
    [[0, 0, 8, 8, 0], [0, 0, 1, 1, 1]],                  # overlaps
    [[0, 0, 8, 4, 0], [1, 4, 8, 4, 0]],                  # off the image
    [[0, 0, 8, 4, 0], [0, 4, 4, 4, 1], [3, 4, 1, 4, 2], [5, 4, 3, 4, 3]],  # area right, gap and overlap
])
def test_scan_refuses_records_that_do_not_tile(entries):
    with pytest.raises(KernelError, match="tile"):
        kernel.scan(np.array(entries, dtype=np.int32), 8, 8)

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


def test_runs_in_raster_order_give_the_map_the_sweep_gives():
    # The scan-line method's display file is runs of one row in raster
    # order, which are written as they come; the same records in another
    # order go through the sweep.
    from halftone.bench_scenes import slivers
    from halftone.camera import make_view, project_polygons
    from halftone.scene import parse_scene

    scene = parse_scene(slivers(120, 90))
    view = make_view(scene.camera, 120, 90)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    entries = kernel.subdivide(screen.kernel, 120, 90, method="scanline").entries
    assert (entries[:, 3] == 1).all() and len(entries) > 90
    shuffled = entries[np.random.default_rng(5).permutation(len(entries))]
    ids = kernel.scan(entries, 120, 90)
    assert np.array_equal(ids, kernel.scan(shuffled, 120, 90))
    for x, y, w, _, p in entries:
        assert (ids[y, x:x + w] == p).all()


@pytest.mark.parametrize("entries", [
    [[0, 0, 8, 1, 0], [0, 1, 3, 1, 1], [4, 1, 4, 1, 2]],   # a gap in a row
    [[0, 0, 8, 1, 0], [0, 1, 5, 1, 1], [4, 1, 4, 1, 2]],   # an overlap in a row
    [[0, 0, 8, 1, 0], [0, 1, 9, 1, 1]],                     # past the row's end
    [[0, 0, 8, 1, 0]],                                      # rows missing
    [[0, 0, 8, 1, 0], [0, 0, 8, 1, 1]],                     # a row twice, the next missing
    [[0, 0, 3, 1, 0], [4, 0, 5, 1, 1], [0, 1, 8, 1, 2]],   # a gap, the row's width all the same
    [[0, 0, 0, 1, 0], [0, 0, 8, 1, 1], [0, 1, 8, 1, 2]],   # a run of no pixels
    [[0, 0, -1, 1, 0], [-1, 0, 9, 1, 1], [0, 1, 8, 1, 2]],  # one of -1, before the row
])
def test_runs_in_raster_order_that_do_not_tile_are_refused(entries):
    # (the last four would tile as the fast path for runs counts them, were
    # one of its checks left out: each check is needed to refuse one)
    with pytest.raises(KernelError, match="tile"):
        kernel.scan(np.array(entries, dtype=np.int32), 8, 2)


@pytest.mark.parametrize("entries", [
    [[0, 0, 4, 4, 0]],                                   # does not cover
    [[0, 0, 8, 8, 0], [0, 0, 1, 1, 1]],                  # overlaps
    [[0, 0, 8, 4, 0], [1, 4, 8, 4, 0]],                  # off the image
    [[0, 0, 8, 4, 0], [0, 4, 4, 4, 1], [3, 4, 1, 4, 2], [5, 4, 3, 4, 3]],  # area right, gap and overlap
])
def test_scan_refuses_records_that_do_not_tile(entries):
    with pytest.raises(KernelError, match="tile"):
        kernel.scan(np.array(entries, dtype=np.int32), 8, 8)


def test_bands_of_rows_on_threads_give_the_same_map():
    from halftone.bench_scenes import mesh_1k
    from halftone.camera import make_view, project_polygons
    from halftone.scene import parse_scene

    scene = parse_scene(mesh_1k(200, 150))
    view = make_view(scene.camera, 200, 150)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    for method in ("quad", "edge", "scanline"):
        d = kernel.subdivide(screen.kernel, 200, 150, method=method)
        one = kernel.scan(d.entries, 200, 150, d.segments)
        for threads in (2, 3, 7, 150, 64):
            assert np.array_equal(kernel.scan(d.entries, 200, 150, d.segments, threads=threads), one)


def test_a_tall_segment_takes_its_line_from_its_first_row_on_every_row():
    # x on row r is x_first + (r - y) * dx_dy, evaluated, not summed row by row
    segment = np.zeros(1, dtype=kernel.SEGMENT_DTYPE)
    segment[0] = (0.1, 0.1, 0, 0, 8, 1000, 1, 2)   # x_first, dx_dy, x, y, w, h, left, right
    for threads in (1, 4):
        ids = kernel.scan(np.zeros((0, 5), dtype=np.int32), 8, 1000, segment, threads=threads)
        for r in (0, 4, 5, 6, 30, 999):
            split = int(np.clip(np.ceil(0.1 + r * 0.1 - 0.5), 0, 8))
            assert (ids[r, :split] == 1).all() and (ids[r, split:] == 2).all(), r


def test_bands_refuse_what_does_not_tile_too():
    entries = np.array([[0, 0, 8, 4, 0], [0, 4, 4, 4, 1], [3, 4, 1, 4, 2], [5, 4, 3, 4, 3]], dtype=np.int32)
    for threads in (2, 5):
        with pytest.raises(KernelError, match="tile"):
            kernel.scan(entries, 8, 8, threads=threads)

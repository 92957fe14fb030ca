"""csrc/subdivide.c: Warnock's subdivision and its display file, on hand-made inputs."""
import numpy as np
import pytest

from halftone import kernel
from halftone.errors import KernelError
from kernel_helpers import polygons

BIG = [(-100, -100), (1000, -100), (1000, 1000), (-100, 1000)]


def run(polys, width, height, method="quad", **devices):
    entries, segments, _, stats, _ = kernel.subdivide(polys, width, height, method=method,
                                                devices=kernel.Devices(**devices))
    return entries, stats, kernel.scan(entries, width, height, segments)


def test_empty_scene_is_one_background_square():
    entries, stats, ids = run(polygons([]), 64, 64)
    assert entries.tolist() == [[0, 0, 64, 64, -1]]
    assert stats.squares_per_level[0] == 1 and sum(stats.squares_per_level) == 1
    assert (ids == -1).all()


def test_polygon_surrounding_the_image_is_one_square():
    entries, stats, ids = run(polygons([BIG]), 100, 60)
    assert entries.tolist() == [[0, 0, 100, 60, 0]]  # root 128, clipped to the image
    assert (ids == 0).all()


def test_front_surrounder_hides_the_rest_at_once():
    # Polygon 1 is nearer everywhere (smaller key); polygon 0 is inside the root.
    small = [(10, 10), (50, 10), (50, 50), (10, 50)]
    entries, stats, ids = run(polygons([small, BIG], [(0, 0, 5), (0, 0, 1)]), 64, 64)
    assert entries.tolist() == [[0, 0, 64, 64, 1]]
    assert stats.counts["classification_tests"] == 2


def test_pixel_squares_only_along_edges():
    square = [(16, 16), (48, 16), (48, 48), (16, 48)]  # edges on square boundaries
    entries, stats, ids = run(polygons([square]), 64, 64)
    assert (ids[16:48, 16:48] == 0).all()
    assert (ids == 0).sum() == 32 * 32
    # No pixel-size records: the edges lie on boundaries of level-2 squares,
    # and touching squares resolve as they are split.
    pixel = entries[(entries[:, 2] == 1)]
    assert len(pixel) < 4 * 32 * 2


def test_edge_pixels_are_where_the_edges_are():
    tri = [(3.3, 5.1), (60.7, 20.2), (20.4, 58.9)]
    entries, stats, ids = run(polygons([tri]), 64, 64)
    pixel = entries[entries[:, 2] == 1]
    # Every pixel-size record lies within a pixel of an edge: their count is
    # about the perimeter times a small factor, far below the 64*64 area.
    assert 0 < len(pixel) < 6 * 150
    assert len(entries) < 64 * 64 / 3


def test_nearest_at_pixel_centre_and_tie_rule():
    left = [(0, 0), (40, 0), (40, 64), (0, 64)]
    right = [(24, 0), (64, 0), (64, 64), (24, 64)]
    # Equal keys everywhere: the lower number wins in the overlap.
    _, _, ids = run(polygons([left, right], [(0, 0, 1), (0, 0, 1)]), 64, 64)
    assert (ids[:, :40] == 0).all() and (ids[:, 40:] == 1).all()
    _, _, ids = run(polygons([right, left], [(0, 0, 1), (0, 0, 1)]), 64, 64)
    assert (ids[:, 24:] == 0).all() and (ids[:, :24] == 1).all()


def test_interpenetrating_planes_split_along_their_intersection():
    # Key of 0 is x - 32, key of 1 is 32 - x: 0 nearer left of x = 32.
    full = [(0, 0), (64, 0), (64, 64), (0, 64)]
    _, _, ids = run(polygons([full, full], [(1, 0, -32), (-1, 0, 32)]), 64, 64)
    assert (ids[:, :32] == 0).all() and (ids[:, 32:] == 1).all()


def test_shelving_saves_tests_and_changes_nothing():
    rng = np.random.default_rng(7)
    outlines, planes = [], []
    for _ in range(60):
        c = rng.uniform(0, 128, 2)
        r = rng.uniform(5, 40)
        a = np.sort(rng.uniform(0, 2 * np.pi, 5))
        outlines.append(list(zip(c[0] + r * np.cos(a), c[1] + r * np.sin(a))))
        planes.append((rng.normal() * 0.01, rng.normal() * 0.01, rng.uniform(1, 2)))
    outlines.append(BIG)
    planes.append((0, 0, 0.5))  # in front of half of them
    for k in range(30):
        planes[k] = (planes[k][0], planes[k][1], 0.1 + 0.01 * k)
    p = polygons(outlines, planes)
    e1, s1, ids1 = run(p, 128, 128, shelve_hidden=True)
    e2, s2, ids2 = run(p, 128, 128, shelve_hidden=False)
    assert (ids1 == ids2).all()
    assert s1.counts["polygons_shelved"] > 0 and s2.counts["polygons_shelved"] == 0
    assert s1.counts["classification_tests"] < s2.counts["classification_tests"]


@pytest.mark.parametrize("width,height", [(1, 1), (1, 37), (37, 1), (100, 3), (65, 65)])
def test_odd_image_sizes_are_tiled(width, height):
    tri = [(0.2, 0.3), (width - 0.1, height * 0.5), (width * 0.3, height - 0.2)]
    entries, stats, ids = run(polygons([tri]), width, height)
    assert ids.shape == (height, width)
    assert (entries[:, 2] * entries[:, 3]).sum() == width * height


def test_bad_arrays_are_refused():
    p = polygons([[(0, 0), (1, 0), (0, 1)]])
    with pytest.raises(ValueError):
        kernel.subdivide(p._replace(xy=p.xy * np.nan) if hasattr(p, "_replace") else
                         type(p)(xy=p.xy * np.nan, offsets=p.offsets, planes=p.planes), 8, 8)
    bad_offsets = type(p)(xy=p.xy, offsets=np.array([0, 5]), planes=p.planes)
    with pytest.raises(KernelError, match="offsets"):
        kernel.subdivide(bad_offsets, 8, 8)
    with pytest.raises(ValueError):
        kernel.subdivide(p, 0, 8)


@pytest.mark.parametrize("tags", [True, False])
@pytest.mark.parametrize("method", ["quad", "edge"])
def test_a_triangle_touching_a_square_at_a_corner_alone_is_not_inside_it(method, tags):
    # A vertex exactly on the corner of square (0, 0, 4) grown by the margin
    # (2 + 1.5 + 1e-6), the next edge leaving at a grazing slope: rounding
    # counts one edge meeting the square, though the triangle only touches
    # it.  Its turn must not then say that a side of that edge is inside.
    tri = [(13.500001000000001, 13.500001000000001), (3.500001, 3.500001),
           (8.500001000000001, -1.4999989999999999)]
    p = polygons([tri])
    truth = np.array([[0 if kernel.winding(p, 0, x + 0.5, y + 0.5) else -1 for x in range(64)]
                      for y in range(64)])
    sub = kernel.subdivide(p, 64, 64, method=method, devices=kernel.Devices(one_edge_tags=tags))
    ids = kernel.scan(sub.entries, 64, 64, sub.segments if method == "edge" else None)
    assert np.argwhere(ids != truth).tolist() == []


@pytest.mark.parametrize("method", sorted(kernel.METHODS))
def test_polygons_between_pixel_centres_are_left_out_without_anti_aliasing(method):
    """A polygon whose box holds no pixel centre of the image is seen at no
    pixel centre: without anti-aliasing the kernel leaves it out (counted),
    and the picture is the one it would make with it; a polygon whose box
    touches a centre, or that covers one on its edge, stays."""
    back = [(0, 0), (16, 0), (16, 16), (0, 16)]
    between = [
        [(2.6, 2.6), (3.4, 2.6), (3.0, 3.4)],          # inside one pixel, off its centre
        [(4.55, 1.0), (5.45, 1.0), (5.0, 9.0)],         # tall, between two columns of centres
        [(20.0, 3.0), (30.0, 3.0), (25.0, 9.0)],        # off the image (16 wide)
        [(7.6, 15.6), (8.4, 15.6), (8.0, 18.0)],        # below the last row of centres
    ]
    staying = [
        [(10.5, 10.5), (11.2, 10.5), (10.8, 11.2)],     # a vertex on a centre
        [(12.0, 4.5), (13.0, 4.5), (12.5, 4.0)],        # a centre on its edge (seen or not: a tie)
        [(2.0, 12.0), (4.0, 12.0), (3.0, 14.0)],        # covers centres outright
    ]
    outlines = [back] + between + staying
    # Everything in front of the back square, the small ones nearest.
    planes = [(0, 0, 2)] + [(0, 0, 1)] * (len(between) + len(staying))
    polys = polygons(outlines, planes)
    entries, segments, _, stats, _ = kernel.subdivide(polys, 16, 16, method=method)
    assert stats.between_pixel_centres == len(between)
    ids = kernel.scan(entries, 16, 16, segments)
    assert {0, 5, 7} <= set(np.unique(ids).tolist()) <= {0, 5, 6, 7}
    # Ray-cast at every centre: the nearest polygon holding it (smallest key, then number).
    for i in range(16):
        for j in range(16):
            holding = [k for k in range(len(outlines)) if kernel.winding(polys, k, j + 0.5, i + 0.5) != 0]
            assert ids[i, j] == min(holding, key=lambda k: (planes[k][2], k))
    # With anti-aliasing every polygon's area counts: none is left out.
    *_, aa_stats, _ = kernel.subdivide(polys, 16, 16, method=method, aa=2)
    assert aa_stats.between_pixel_centres == 0

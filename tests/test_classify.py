"""csrc/classify.c: the paper's three relations of a polygon to a square (Figures 3a-3d)."""
import pytest

from halftone.kernel import classify, winding
from kernel_helpers import polygons

SQUARE = (10.0, 10.0, 4.0)  # x0, y0, size: the square [10, 14] x [10, 14]


def relation(outline, square=SQUARE):
    return classify(polygons([outline]), 0, *square)


def test_figure_3a_square_wholly_inside_polygon_is_surrounding():
    assert relation([(0, 0), (30, 0), (30, 30), (0, 30)]) == "surrounding"


def test_figure_3b_edge_crossing_square_is_intersecting():
    # A big triangle whose hypotenuse cuts the square diagonally.
    assert relation([(0, 0), (30, 0), (0, 24)]) == "intersecting"


def test_figure_3b_vertex_in_square_is_intersecting():
    assert relation([(12, 12), (40, 20), (20, 40)]) == "intersecting"


def test_figure_3b_polygon_inside_square_is_intersecting():
    assert relation([(11, 11), (13, 11), (12, 13)]) == "intersecting"


def test_figure_3c_polygon_outside_square_is_disjoint():
    assert relation([(20, 20), (30, 20), (25, 30)]) == "disjoint"


def test_figure_3c_bounding_boxes_overlap_but_polygon_misses():
    # Triangle whose box covers the square while the triangle passes beside it.
    assert relation([(0, 0), (30, 0), (30, 9)]) == "disjoint"
    assert relation([(15, 0), (30, 0), (30, 30)]) == "disjoint"


def test_figure_3d_surrounding_polygon_with_edge_inside_counts_as_intersecting():
    # The polygon surrounds the square except for a thin notch reaching into it:
    # "although condition 1 might be true we will assume condition 2".
    notch = [(0, 0), (30, 0), (30, 30), (12.5, 30), (12.5, 12), (11.5, 12), (11.5, 30), (0, 30)]
    assert relation(notch) == "intersecting"


def test_edge_crossing_without_vertex_inside_is_intersecting():
    # A thin band across the square: no vertex inside, edges cross it.
    assert relation([(0, 11.9), (30, 11.9), (30, 12.1), (0, 12.1)]) == "intersecting"


def test_square_in_a_concave_notch_is_disjoint():
    # A U shape; the square sits in its gap.
    u = [(0, 0), (8, 0), (8, 20), (16, 20), (16, 0), (24, 0), (24, 28), (0, 28)]
    assert relation(u) == "disjoint"
    assert relation(u, (2, 2, 4)) == "surrounding"


def test_nonzero_winding_for_self_crossing_outline():
    # A pentagram: the centre pentagon has winding number 2, so it is inside.
    import math
    star = [(50 + 40 * math.cos(math.radians(90 + 144 * i)), 50 - 40 * math.sin(math.radians(90 + 144 * i)))
            for i in range(5)]
    assert abs(winding(polygons([star]), 0, 50, 50)) == 2
    assert relation(star, (48, 48, 4)) == "surrounding"


def test_both_orientations_agree():
    cw = [(0, 0), (30, 0), (30, 30), (0, 30)]
    assert relation(cw) == relation(cw[::-1]) == "surrounding"
    assert winding(polygons([cw]), 0, 5, 5) == -winding(polygons([cw[::-1]]), 0, 5, 5) != 0


def test_touching_the_square_counts_as_intersecting():
    # Sharing only the square's right boundary: never called disjoint or surrounding
    # by rounding; the subdivision then settles it at pixel centres.
    assert relation([(14, 0), (30, 0), (30, 30), (14, 30)]) == "intersecting"
    assert relation([(0, 0), (10, 0), (10, 10)]) == "intersecting"  # touches one corner


@pytest.mark.parametrize("size", [1.0, 2.0, 1024.0])
def test_square_sizes(size):
    outline = [(-1e6, -1e6), (1e6, -1e6), (0, 1e6)]
    assert relation(outline, (0, 0, size)) == "surrounding"


def test_out_of_range_polygon_raises():
    with pytest.raises(IndexError):
        classify(polygons([[(0, 0), (1, 0), (0, 1)]]), 3, 0, 0, 1)

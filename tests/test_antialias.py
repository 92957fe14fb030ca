"""Anti-aliasing by subdivision (--aa N) and exact areas (--aa exact), against hand and reference coverage."""
import numpy as np
import pytest

from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from random_scenes import random_scene
from reference import reference_ids

METHODS = ["quad", "edge", "scanline"]

# Orthographic, 1 world unit = 1 pixel: pixel column j covers x in [j - 4, j - 3),
# pixel row i covers y in [3 - i, 4 - i) (y up).
CAMERA = {"projection": "orthographic", "scale": 4}


def flat(polygons, width=8, height=8, background=0):
    return {"width": width, "height": height, "mode": "flat", "camera": CAMERA,
            "background": background, "polygons": polygons}


def rect(x0, x1, y0, y1, z=0.0, color=1.0):
    return {"vertices": [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], "color": color}


@pytest.mark.parametrize("method", METHODS)
def test_half_covered_pixel_is_one_half(method):
    scene = parse_scene(flat([rect(0.5, 10, -10, 10)]))
    image = render(scene, RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - 0.5) < 1e-9
    assert (image[:, 5:] == 1).all() and (image[:, :4] == 0).all()


@pytest.mark.parametrize("method", METHODS)
def test_exact_coverage_of_a_triangle_corner(method):
    # The triangle x + y < -2.75 cut from the pixel [-3,-2] x [0,1]... in screen space the
    # pixel (row 4, column 1) is x in [-3, -2], y in [-1, 0]; the hypotenuse x - y = -2.5
    # leaves the triangle x in [-3, -2.5] above it: area 1/8.
    tri = {"vertices": [[-3, -0.5, 0], [-2.5, 0, 0], [-3, 0, 0]], "color": 1.0}
    scene = parse_scene(flat([tri]))
    image = render(scene, RenderOptions(aa="exact", method=method)).image
    assert abs(image[4, 1] - 0.125) < 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_two_overlapping_polygons_by_hand(method):
    # Back (gray 0.5) covers all of pixel (3, 4) = x in [0, 1], y in [0, 1];
    # front (white) covers its right 0.3: 0.3 * 1 + 0.7 * 0.5 = 0.65.
    back = rect(-10, 10, -10, 10, z=0.0, color=0.5)
    front = rect(0.7, 10, -10, 10, z=1.0, color=1.0)
    image = render(parse_scene(flat([back, front])), RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - 0.65) < 1e-9
    # Interpenetrating: z = x - 0.5 against z = 0 inside pixel x in [0, 1]: each half.
    tilted = {"vertices": [[-10, -10, -10.5], [10, -10, 9.5], [10, 10, 9.5], [-10, 10, -10.5]], "color": 1.0}
    image = render(parse_scene(flat([rect(-10, 10, -10, 10, color=0.0), tilted])),
                   RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - 0.5) < 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_a_sliver_between_pixel_centres_is_seen(method):
    # y in [0.7, 0.9] across the frame: in row 3 (y in [0, 1]) but clear of its
    # centre line y = 0.5, so sampling at centres never sees it.  Its only
    # edges in the frame are level ones: 0.2 of each pixel of the row exactly;
    # with 4 x 4 samples (rows at y = 0.125, 0.375, 0.625, 0.875) one row of four.
    scene = parse_scene(flat([rect(-10, 10, 0.7, 0.9)]))
    assert (render(scene, RenderOptions(method=method)).image == 0).all()
    exact = render(scene, RenderOptions(aa="exact", method=method))
    assert np.abs(exact.image[3] - 0.2).max() < 1e-9
    assert (np.delete(exact.image, 3, axis=0) == 0).all()
    assert exact.stats["aa_pixels"] == 8
    assert (exact.ids == -1).all()  # the map is still what the centres see
    sampled = render(scene, RenderOptions(aa=2, method=method)).image
    assert np.abs(sampled[3] - 0.25).max() < 1e-12


@pytest.mark.parametrize("method", METHODS)
def test_a_vertex_poking_into_a_pixel_below_its_centre(method):
    # Apex at y = 0.25 in row 3 (y in [0, 1]), base at y = -0.75 from x = 0 to
    # 1 (column 4): above y = 0 a similar triangle of height 0.25, base 0.25
    # (area 1/32) in pixel (3, 4); the rest, 1/2 - 1/32, in pixel (4, 4).
    tri = {"vertices": [[0, -0.75, 0], [1, -0.75, 0], [0.5, 0.25, 0]], "color": 1.0}
    image = render(parse_scene(flat([tri])), RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - 1 / 32) < 1e-9
    assert abs(image[4, 4] - (0.5 - 1 / 32)) < 1e-9
    touched = np.zeros_like(image, dtype=bool)
    touched[3:5, 4] = True
    assert (image[~touched] == 0).all()


@pytest.mark.parametrize("method", METHODS)
def test_a_line_of_intersection_between_pixel_centres_is_seen(method):
    # z = y - 0.8 cuts z = 0 along y = 0.8, in row 3 (y in [0, 1]) above its
    # centre line: the tilted (white) one is in front in the top 0.2 of it.
    tilted = {"vertices": [[-10, -10, -10.8], [10, -10, -10.8], [10, 10, 9.2], [-10, 10, 9.2]], "color": 1.0}
    scene = parse_scene(flat([rect(-10, 10, -10, 10, color=0.0), tilted]))
    image = render(scene, RenderOptions(aa="exact", method=method)).image
    assert np.abs(image[3] - 0.2).max() < 1e-9
    assert (image[:3] == 1).all() and (image[4:] == 0).all()


@pytest.mark.parametrize("aa", [1, 2, 3, "exact"])
@pytest.mark.parametrize("method", METHODS)
def test_one_polygon_filling_the_frame_is_unchanged(aa, method):
    scene = parse_scene({"width": 40, "height": 30, "polygons": [rect(-50, 50, -50, 50, color=0.7)]})
    plain = render(scene, RenderOptions(method=method)).image
    smooth = render(scene, RenderOptions(aa=aa, method=method))
    assert np.array_equal(plain, smooth.image)
    assert smooth.stats["aa_pixels"] == 0


def _reference_flat(d, samples=16):
    """Area average of flat colours by the brute-force caster on a finer grid."""
    fine = dict(d, width=d["width"] * samples, height=d["height"] * samples)
    ids, _ = reference_ids(fine)
    colors = np.array([np.broadcast_to(p.get("color", 1.0), 3) for p in d["polygons"]] + [np.broadcast_to(d.get("background", 0), 3)], dtype=float)
    picture = colors[ids]
    h, w = d["height"], d["width"]
    return picture.reshape(h, samples, w, samples, 3).mean(axis=(1, 3))


def _flat_random_scene(seed, projection):
    d = random_scene(seed, n_polygons=60, projection=projection, width=40, height=32)
    for p in d["polygons"]:
        p["color"] = [float(c) for c in np.random.default_rng(len(p["vertices"])).uniform(0, 1, 3)]
    d["mode"] = "flat"
    return d


@pytest.mark.parametrize("seed,projection", [(2, "perspective"), (9, "orthographic")])
def test_error_falls_as_levels_grow(seed, projection):
    d = _flat_random_scene(seed, projection)
    want = _reference_flat(d, samples=32)
    scene = parse_scene(d)
    for method in METHODS:
        errors = {}
        for aa in (0, 1, 2, 3, "exact"):
            image = render(scene, RenderOptions(aa=aa, method=method)).image
            errors[aa] = float(np.sqrt(((image - want) ** 2).mean()))
        assert errors[1] < errors[0] and errors[2] < errors[1] and errors[3] < errors[2], (method, errors)
        # exact is the true area average; the reference itself is a 32 x 32 sampling
        assert errors["exact"] < errors[3] and errors["exact"] < 0.01, (method, errors)


@pytest.mark.parametrize("seed,projection", [(2, "perspective"), (9, "orthographic"), (4, "perspective")])
def test_the_methods_give_the_same_anti_aliased_picture(seed, projection):
    # The sub-pixel part is the same code for all three (the same samples, or
    # exact areas), so only rounding in the exact areas may differ.
    scene = parse_scene(_flat_random_scene(seed, projection))
    for aa in (1, 2, 3, "exact"):
        quad = render(scene, RenderOptions(aa=aa, method="quad"))
        for method in ("edge", "scanline"):
            other = render(scene, RenderOptions(aa=aa, method=method))
            assert np.abs(other.image - quad.image).max() < 1e-9, (aa, method)
            assert np.array_equal(other.ids, quad.ids)
        assert quad.stats["aa_pixels"] > 0


@pytest.mark.parametrize("method", METHODS)
def test_the_map_is_the_same_with_anti_aliasing(method):
    d = random_scene(4, n_polygons=150, projection="perspective", width=64, height=48)
    scene = parse_scene(d)
    ids = render(scene, RenderOptions(method=method)).ids
    for aa in (2, "exact"):
        assert np.array_equal(render(scene, RenderOptions(aa=aa, method=method)).ids, ids)


@pytest.mark.parametrize("method", METHODS)
def test_aa_tests_counts_the_classifications_below_pixel_size_alike_for_every_method(method):
    # One triangle.  Exact areas need no classification below pixel size:
    # none counted, whether the pixel's own square was classified by the
    # quadtree (quad, edge) or again in the pixel (scanline, whose rows are
    # classified by their x-intervals).  With --aa 1 each edge pixel is split
    # once into four samples, each testing its one candidate (but where the
    # edge method takes a pixel's one line whole).
    scene = parse_scene({"width": 32, "height": 24, "camera": {"projection": "orthographic", "scale": 1.0},
                         "polygons": [{"vertices": [[-0.7, -0.5, 0], [0.8, -0.3, 0], [0.1, 0.6, 0]]}]})
    exact = render(scene, RenderOptions(aa="exact", method=method)).stats
    assert exact["aa_pixels"] > 0 and exact["aa_tests"] == 0
    one = render(scene, RenderOptions(aa=1, method=method)).stats
    assert one["aa_pixels"] > 0
    if method == "edge":
        assert one["aa_tests"] <= 4 * one["aa_pixels"]
    else:
        assert one["aa_tests"] == 4 * one["aa_pixels"]


@pytest.mark.parametrize("aa", [2, "exact"])
@pytest.mark.parametrize("method", METHODS)
def test_threads_change_nothing_with_anti_aliasing(method, aa):
    d = random_scene(6, n_polygons=200, projection="perspective", width=160, height=120)
    scene = parse_scene(d)
    one = render(scene, RenderOptions(aa=aa, method=method, threads=1))
    assert len(one.display_file.fragments) > 0
    for threads in (2, 3):
        many = render(scene, RenderOptions(aa=aa, method=method, threads=threads))
        assert np.array_equal(one.image, many.image)
        assert one.display_file.entries.tobytes() == many.display_file.entries.tobytes()
        assert one.display_file.fragments.tobytes() == many.display_file.fragments.tobytes()
        for name in ("aa_pixels", "aa_tests", "aa_exact_fallbacks", "aa_edge_to_edge"):
            assert one.stats[name] == many.stats[name]


@pytest.mark.parametrize("aa", [1, 3, "exact"])
@pytest.mark.parametrize("size", [(64, 64), (96, 72), (128, 40)])
def test_one_line_squares_above_the_threads_tiles_keep_their_fragments(aa, size):
    # A long straight edge: the edge method resolves squares larger than the
    # threads' tiles as one line, before any tile runs, and the pixels along
    # it get fragments there too (these once overflowed room the first phase
    # did not have, however much the caller gave).
    width, height = size
    half = width / 2
    triangle = {"vertices": [[-half, -height, 0], [half, -height, 0], [half, height, 0]], "color": 1.0}
    scene = parse_scene({"width": width, "height": height, "mode": "flat", "background": 0,
                         "camera": {"projection": "orthographic", "scale": height / 2},
                         "polygons": [triangle]})
    one = render(scene, RenderOptions(aa=aa, method="edge", threads=1))
    assert len(one.display_file.segments) > 0 and len(one.display_file.fragments) > 0
    for threads in (2, 4):
        many = render(scene, RenderOptions(aa=aa, method="edge", threads=threads))
        assert np.array_equal(one.image, many.image)
        for part in ("entries", "segments", "fragments"):
            assert getattr(one.display_file, part).tobytes() == getattr(many.display_file, part).tobytes()


@pytest.mark.parametrize("method", METHODS)
def test_faces_meeting_edge_to_edge_share_a_pixel_exactly(method):
    # A mesh's neighbours: the exact areas are their clipped outlines' areas.
    lower = {"vertices": [[-10, -10, 0], [10, -10, 0], [10, 10, 0]], "color": 1.0}
    upper = {"vertices": [[-10, -10, 0], [10, 10, 0], [-10, 10, 0]], "color": 0.5}
    image = render(parse_scene(flat([lower, upper])), RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - 0.75) < 1e-12   # x in [0, 1], y in [0, 1]: halved by y = x
    assert image[3, 2] == 0.5                # x in [-2, -1], y in [0, 1]: above it


def tri(a, b, c, z=0.0, color=1.0):
    return {"vertices": [[*a, z], [*b, z], [*c, z]], "color": color}


def fan(apex, z=0.0, colors=(0.1, 0.3, 0.6, 0.9)):
    """Four triangles from ``apex`` to the sides of the pixel x, y in [0, 1]
    (image[3, 4]), counter-clockwise, meeting edge to edge along the spokes."""
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    return [tri(apex, corners[i], corners[(i + 1) % 4], z, color) for i, color in enumerate(colors)]


def fan_value(apex, colors=(0.1, 0.3, 0.6, 0.9)):
    x, y = apex  # the triangles on the bottom, right, top and left sides
    return colors[0] * y / 2 + colors[1] * (1 - x) / 2 + colors[2] * (1 - y) / 2 + colors[3] * x / 2


@pytest.mark.parametrize("method", METHODS)
def test_faces_meeting_edge_to_edge_fill_a_pixel_in_their_own_areas(method):
    # The spokes are edges each run once each way, so the faces cover the
    # pixel once all over: each is seen in all of its part, no depth asked.
    stats = render(parse_scene(flat(fan((0.3, 0.6)))), RenderOptions(aa="exact", method=method))
    assert abs(stats.image[3, 4] - fan_value((0.3, 0.6))) < 1e-12
    assert stats.stats["aa_edge_to_edge"] == 1


@pytest.mark.parametrize("method", METHODS)
def test_faces_that_only_nearly_meet_are_summed_by_depth(method):
    # One spoke's end a billionth apart: not the same edge, so the pixel
    # goes the way of overlapping faces, and its areas are exact all the same.
    faces = fan((0.3, 0.6))
    faces[1]["vertices"][0] = [0.3 + 1e-9, 0.6, 0.0]
    result = render(parse_scene(flat(faces)), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - fan_value((0.3, 0.6))) < 1e-8
    assert result.stats["aa_edge_to_edge"] == 0


@pytest.mark.parametrize("method", METHODS)
def test_faces_whose_areas_add_up_to_a_pixel_but_overlap_are_cut_by_depth(method):
    # Strips x in [0, 0.6] (z = 1) and [0.4, 0.8] (z = 0): their parts add
    # up to the pixel, but they overlap by 0.2 and leave 0.2 bare.  Their
    # edges across the pixel are met by no other face.
    front = rect(0.0, 0.6, -10, 10, z=1.0, color=1.0)
    back = rect(0.4, 0.8, -10, 10, z=0.0, color=0.5)
    result = render(parse_scene(flat([back, front])), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - (1.0 * 0.6 + 0.5 * 0.2)) < 1e-12
    assert result.stats["aa_edge_to_edge"] == 0


@pytest.mark.parametrize("method", METHODS)
def test_two_layers_of_faces_meeting_edge_to_edge_are_not_one(method):
    # Every spoke of two fans is run once each way, but the pixel is covered
    # twice: not taken as one layer.  The front fan covers it once and is
    # in front of the other all over it: that front layer is taken whole,
    # and alone seen.
    faces = fan((0.7, 0.2), z=0.0, colors=(1.0, 1.0, 1.0, 1.0)) + fan((0.3, 0.6), z=1.0)
    result = render(parse_scene(flat(faces)), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - fan_value((0.3, 0.6))) < 1e-12
    assert result.stats["aa_edge_to_edge"] == 1


@pytest.mark.parametrize("method", METHODS)
def test_a_face_turned_the_other_way_is_not_taken_for_a_mesh_neighbour(method):
    # One triangle listed clockwise: its spokes run the same way as its
    # neighbours'.  The faces still meet edge to edge; the areas are exact.
    faces = fan((0.3, 0.6))
    faces[2]["vertices"] = faces[2]["vertices"][::-1]
    result = render(parse_scene(flat(faces)), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - fan_value((0.3, 0.6))) < 1e-12
    assert result.stats["aa_edge_to_edge"] == 0


@pytest.mark.parametrize("method", METHODS)
def test_a_face_and_its_reverse_over_one_half_are_not_a_tiling(method):
    # The lower half of the pixel twice, once each way round: their edges
    # are run once each way and their areas add up to the pixel, but their
    # winding numbers cancel, and the half is covered twice.  The front one
    # is seen in it; the other half is bare.
    front = tri((0, 0), (1, 0), (1, 1), z=1.0, color=1.0)
    back = tri((1, 1), (1, 0), (0, 0), z=0.0, color=0.5)
    result = render(parse_scene(flat([back, front])), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - 0.5) < 1e-12
    assert result.stats["aa_edge_to_edge"] == 0


@pytest.mark.parametrize("method", METHODS)
def test_a_five_pointed_star_is_not_taken_for_convex(method):
    # It turns the same way at every vertex, like a convex outline, but
    # overlaps itself: its pixels are not simple sums of clipped areas.
    from reference import winding_numbers

    k = np.arange(5)
    angles = np.pi / 2 + 4 * np.pi * k / 5
    outline = np.stack([0.3 + 2.6 * np.cos(angles), 0.2 + 2.6 * np.sin(angles)], axis=1)
    star = {"vertices": [[float(x), float(y), 0.0] for x, y in outline], "color": 1.0}
    image = render(parse_scene(flat([star])), RenderOptions(aa="exact", method=method)).image
    samples = 256
    offsets = (np.arange(samples) + 0.5) / samples
    for row, col in [(3, 3), (3, 5), (4, 3), (4, 4), (4, 5)]:  # where the points cross
        x0, y0 = col - 4, 3 - row  # the pixel's corner in the scene's units
        px, py = np.meshgrid(x0 + offsets, y0 + offsets)
        want = float(np.mean(winding_numbers(outline, px.ravel(), py.ravel()) != 0))
        assert abs(image[row, col] - want) < 2e-3, (row, col, image[row, col], want)


@pytest.mark.parametrize("outline", [
    # a repeated vertex: its edge of zero length must not count as separating
    [[0.2, -10], [10, -10], [10, -10], [10, 10], [0.2, 10]],
    # a spike back along its own line: a turn of zero, not a convex outline
    [[0.2, -10], [10, -10], [10, 10], [0.6, 10], [0.6, -5], [0.6, 10], [0.2, 10]],
])
def test_outlines_that_only_look_convex_are_not_summed(outline):
    # In front: the rectangle x in [-10, 0.5]; behind it, the outline from
    # x = 0.2 on.  The pixel x in [0, 1] shows the front half and the back half.
    front = rect(-10, 0.5, -10, 10, z=1.0, color=0.5)
    back = {"vertices": [[x, y, 0.0] for x, y in outline], "color": 1.0}
    for method in METHODS:
        image = render(parse_scene(flat([back, front])), RenderOptions(aa="exact", method=method)).image
        assert abs(image[3, 4] - 0.75) < 1e-12, method


@pytest.mark.parametrize("method", METHODS)
def test_faces_in_front_of_others_are_cut_out_of_them_exactly(method):
    # A mesh passing in front of itself: two triangles meeting along a
    # diagonal (z = 1) over a rectangle (z = 0), in the pixel x, y in [0, 1].
    # The triangles cover 0.32 each; the rectangle's strip x in [0.5, 1]
    # shows 0.5 - 0.3 * 0.8 = 0.26; the background the 0.10 left.
    t1 = {"vertices": [[0, 0, 1], [0.8, 0, 1], [0.8, 0.8, 1]], "color": 0.2}
    t2 = {"vertices": [[0, 0, 1], [0.8, 0.8, 1], [0, 0.8, 1]], "color": 0.4}
    back = rect(0.5, 10, -10, 10, z=0.0, color=1.0)
    image = render(parse_scene(flat([back, t1, t2])), RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - (0.2 * 0.32 + 0.4 * 0.32 + 1.0 * 0.26)) < 1e-12


@pytest.mark.parametrize("method", METHODS)
def test_a_face_behind_two_overlapping_faces_is_cut_in_pieces(method):
    # In the pixel x, y in [0, 1]: a square x, y in [0.1, 0.9] (z = 0), behind
    # a strip x in [0.3, 0.7], y < 0.5 (z = 1), behind a strip x < 0.5,
    # y in [0.2, 0.6] (z = 2).  The two in front overlap (x in [0.3, 0.5],
    # y in [0.2, 0.5]: 0.06), so the back one is seen in 0.64 less their
    # union in it: 0.16 + 0.16 - 0.06, leaving 0.38.  The middle one shows
    # 0.2 - 0.06 = 0.14, the front one 0.2, the background 0.28.
    back = rect(0.1, 0.9, 0.1, 0.9, z=0.0, color=1.0)
    middle = rect(0.3, 0.7, -10, 0.5, z=1.0, color=0.4)
    front = rect(-10, 0.5, 0.2, 0.6, z=2.0, color=0.2)
    image = render(parse_scene(flat([back, middle, front])), RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - (1.0 * 0.38 + 0.4 * 0.14 + 0.2 * 0.2)) < 1e-12
    # Behind a surrounder's worth of background instead, and cut by a
    # diagonal: the triangle x + y < 1 (z = 2) over the square [0.25, 0.75]^2
    # (z = 1) over a wall (z = 0).  The square shows its half above the
    # diagonal, 0.125; the wall 1 - (0.5 + 0.25 - 0.125) = 0.375.
    wall = rect(-10, 10, -10, 10, z=0.0, color=1.0)
    square = rect(0.25, 0.75, 0.25, 0.75, z=1.0, color=0.4)
    corner = {"vertices": [[0, 0, 2], [1, 0, 2], [0, 1, 2]], "color": 0.2}
    image = render(parse_scene(flat([wall, square, corner])), RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - (0.2 * 0.5 + 0.4 * 0.125 + 1.0 * 0.375)) < 1e-12


@pytest.mark.parametrize("method", METHODS)
def test_a_fold_seen_in_perspective_is_exact(method):
    # A mesh's silhouette: faces that meet at one vertex only, one hiding
    # part of the other, each plane fitted to its own vertices, so that
    # their depths at the shared vertex differ by rounding.  The exact areas
    # against 256 x 256 samples a pixel (each boundary crossing a pixel is
    # then off by 1/512 at most).
    from halftone import bench_scenes

    d = bench_scenes.flat_colors(bench_scenes.scene("mesh_1k", 24, 18))
    image = render(parse_scene(d), RenderOptions(aa="exact", method=method)).image
    fine = render(parse_scene(d), RenderOptions(aa=8, method=method)).image
    assert np.abs(image - fine).max() < 8 / 512
    assert np.sqrt(((image - fine) ** 2).mean()) < 1e-3


@pytest.mark.parametrize("order", [[0, 1, 2, 3], [0, 2, 1, 3]])
def test_fragments_are_summed_per_pixel_in_any_order(order):
    # The kernel writes a pixel's fragments one after another; the sum must
    # not depend on that (a pixel's fragments apart are added one by one).
    from halftone.antialias import composite
    from halftone.kernel import FRAGMENT_DTYPE

    fragments = np.zeros(4, dtype=FRAGMENT_DTYPE)
    fragments["x"] = [1, 1, 2, 2]
    fragments["y"] = [0, 0, 1, 1]
    fragments["weight"] = [0.25, 0.75, 0.5, 0.5]
    values = np.array([[1.0], [0.2], [0.4], [2.0]])
    image = np.full((2, 3), 0.9)
    composite(image, fragments[order], values[order])
    assert image[0, 1] == pytest.approx(0.25 * 1.0 + 0.75 * 0.2)
    assert image[1, 2] == 1.0            # 0.2 + 1.0, clipped
    assert image[0, 0] == 0.9 and image[1, 1] == 0.9


def _fragments(xs, ys, polygons, weights):
    from halftone.kernel import FRAGMENT_DTYPE

    fragments = np.zeros(len(xs), dtype=FRAGMENT_DTYPE)
    fragments["x"], fragments["y"] = xs, ys
    fragments["polygon"], fragments["weight"] = polygons, weights
    return fragments


def test_fragments_are_summed_in_their_order_one_by_one():
    # Sums in the list's order, each product rounded and then added: the
    # same bits on every run and machine (numpy's reduceat reorders).
    from halftone.antialias import composite

    rng = np.random.default_rng(7)
    weights, values = rng.random(9), rng.random((9, 3))
    image = np.full((1, 2, 3), 0.25)
    composite(image, _fragments([1] * 9, [0] * 9, [0] * 9, weights), values)
    expected = np.zeros(3)
    for w, v in zip(weights, values):
        expected = expected + w * v
    assert np.array_equal(image[0, 1], np.clip(expected, 0, 1))
    assert np.array_equal(image[0, 0], [0.25, 0.25, 0.25])


def test_a_table_of_polygon_values_gives_what_values_taken_from_it_give():
    # The flat mode's path: each fragment's polygon's row of the table, the
    # background (-1) its last row; the same bits as the values taken.
    from halftone.antialias import composite

    rng = np.random.default_rng(3)
    table = rng.random((5, 3))
    n = 40
    fragments = _fragments(rng.integers(0, 6, n), rng.integers(0, 4, n), rng.integers(-1, 4, n),
                           rng.random(n) / 3)
    by_table, by_values = np.full((4, 6, 3), 0.5), np.full((4, 6, 3), 0.5)
    composite(by_table, fragments, table=table)
    composite(by_values, fragments, np.take(table, fragments["polygon"].astype(np.intp), axis=0))
    assert np.array_equal(by_table, by_values)
    gray = np.full((4, 6), 0.5)  # one channel: a table of one column
    composite(gray, fragments, table=table[:, :1])
    assert np.array_equal(gray, by_values[:, :, 0])


@pytest.mark.parametrize("bad", ["x", "y", "polygon", "background"])
def test_a_fragment_off_the_image_or_the_table_is_refused_and_nothing_written(bad):
    from halftone.antialias import composite

    fragments = _fragments([0, 1], [0, 1], [0, 1], [0.5, 0.5])
    table = np.array([[0.1], [0.2], [0.0]])
    fragments[1][{"x": "x", "y": "y", "polygon": "polygon", "background": "polygon"}[bad]] = \
        {"x": 3, "y": 2, "polygon": 2, "background": -2}[bad]
    image = np.full((2, 3), 0.75)
    with pytest.raises(ValueError, match="off the image or names a polygon not in the table"):
        composite(image, fragments, table=table)
    assert np.all(image == 0.75)


def test_composite_says_what_is_wrong_with_its_arrays():
    from halftone import kernel

    fragments = _fragments([0], [0], [0], [1.0])
    with pytest.raises(ValueError, match=r"image: expected shape .* c 1 to 4, got \(2, 2, 5\)"):
        kernel.composite(np.zeros((2, 2, 5)), fragments, table=np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"table: expected shape \(n, 3\), got \(0, 3\)"):
        kernel.composite(np.zeros((2, 2, 3)), fragments, table=np.zeros((0, 3)))
    with pytest.raises(ValueError, match="values: expected 1 rows"):
        kernel.composite(np.zeros((2, 2)), fragments, values=np.zeros((3, 1)))
    # fragments of other field types are read by their names
    other = np.zeros(1, dtype=[("polygon", "<i8"), ("y", "<i8"), ("x", "<i8"), ("weight", "<f4")])
    other["x"], other["weight"] = 1, 0.5
    image = np.zeros((2, 2))
    kernel.composite(image, other, table=np.array([[1.0], [0.0]]))
    assert image.tolist() == [[0.0, 0.5], [0.0, 0.0]]


def test_a_picture_not_contiguous_is_written_all_the_same():
    from halftone.antialias import composite

    image = np.full((3, 4, 3), 0.5)[:, ::2]   # (3, 2, 3), a view with strides
    composite(image, _fragments([1], [2], [0], [0.5]), table=np.array([[1.0, 0.0, 0.5], [0, 0, 0]]))
    assert np.array_equal(image[2, 1], [0.5, 0.0, 0.25])
    assert np.all(image[:2] == 0.5) and np.all(image[2, 0] == 0.5)


@pytest.mark.parametrize("threads", [1, 2])
def test_more_fragments_than_the_first_room_are_kept(threads):
    # A fan of 120 thin triangles across a 16 x 16 picture: each is seen in
    # some 16 pixels, more fragments than the first room the kernel is given
    # (4 for each pixel and polygon), so it runs again with more.
    from halftone import kernel

    angles = np.linspace(0.0, np.pi / 2, 121)
    polys = [{"vertices": [[-4.0, -4.0, 0.0],
                           [float(-4 + 30 * np.cos(a0)), float(-4 + 30 * np.sin(a0)), 0.0],
                           [float(-4 + 30 * np.cos(a1)), float(-4 + 30 * np.sin(a1)), 0.0]],
              "color": float(k % 7) / 7}
             for k, (a0, a1) in enumerate(zip(angles[:-1], angles[1:]))]
    d = flat(polys, width=16, height=16)
    d["camera"] = {"projection": "orthographic", "scale": 8}
    result = render(parse_scene(d), RenderOptions(aa="exact", threads=threads))
    fragments = result.display_file.fragments
    capacity = 16 * 16 + (0 if threads == 1 else 2 * sum(4 ** level for level in range(2)))
    assert len(fragments) > 4 * (capacity + 120)
    pixels = fragments["y"].astype(np.int64) * 16 + fragments["x"]
    sums = np.bincount(pixels, weights=fragments["weight"], minlength=256)
    assert np.allclose(sums[np.unique(pixels)], 1.0, atol=1e-9)
    # the same picture as with room enough from the start: one thread, which
    # has all of it, against the threads' shares
    if threads > 1:
        one = render(parse_scene(d), RenderOptions(aa="exact", threads=1))
        assert np.array_equal(one.image, result.image)


@pytest.mark.parametrize("seed,projection", [(2, "perspective"), (9, "orthographic"), (5, "perspective")])
def test_aa_n_is_the_average_of_the_reference_at_the_same_sub_pixel_centres(seed, projection):
    # --aa N samples the 2^N x 2^N sub-pixel centres of the pixels that hold
    # an edge and shades the rest once: the picture is the brute-force
    # caster's at those centres, averaged (a centre on an edge or at a depth
    # tie could be decided otherwise; these scenes have none).
    d = _flat_random_scene(seed, projection)
    scene = parse_scene(d)
    for aa in (1, 2):
        want = _reference_flat(d, samples=2 ** aa)
        for method in METHODS:
            got = render(scene, RenderOptions(aa=aa, method=method)).image
            off = np.abs(got - want).max(axis=2) > 1e-12
            assert not off.any(), (aa, method, np.argwhere(off)[:5])


def _grid_of_squares(cells, splits=3):
    """The pixel x, y in [0, 1] (image[3, 4]) tiled by cells x cells squares,
    each side of each cut in `splits` (a convex outline of 4 * splits points,
    the same points as its neighbours' along a shared side), each its own gray."""
    faces = []
    for i in range(cells):
        for j in range(cells):
            x0, y0, side = i / cells, j / cells, 1 / cells
            corners = [(x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)]
            outline = []
            for c in range(4):
                (ax, ay), (bx, by) = corners[c], corners[(c + 1) % 4]
                outline += [(ax + (bx - ax) * t / splits, ay + (by - ay) * t / splits) for t in range(splits)]
            faces.append({"vertices": [[x, y, 0.0] for x, y in outline], "color": (i * cells + j + 1) / (cells * cells + 1)})
    value = sum(f["color"] for f in faces) / (cells * cells)
    return faces, value


@pytest.mark.parametrize("cells,taken_whole", [(4, 1), (6, 0)])
def test_faces_meeting_edge_to_edge_by_more_edges_than_the_table_holds_go_the_long_way(cells, taken_whole):
    # 4 x 4 squares with their sides in thirds: 72 edges across the pixel,
    # matched in the table.  6 x 6: 180, more than it holds (128), and the
    # pixel's areas are found face against face instead; exact both ways.
    faces, value = _grid_of_squares(cells)
    result = render(parse_scene(flat(faces)), RenderOptions(aa="exact", method="quad"))
    assert abs(result.image[3, 4] - value) < 1e-12
    assert result.stats["aa_edge_to_edge"] == taken_whole


@pytest.mark.parametrize("method", METHODS)
def test_faces_meeting_edge_to_edge_before_a_wall_hide_it(method):
    # A wall round the pixel, behind the fan all over it: hidden, and the
    # fan's faces taken whole.
    wall = rect(-10, 10, -10, 10, z=-1.0, color=0.0)
    result = render(parse_scene(flat([wall] + fan((0.3, 0.6)))), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - fan_value((0.3, 0.6))) < 1e-12
    assert result.stats["aa_edge_to_edge"] == 1


@pytest.mark.parametrize("method", METHODS)
def test_a_wall_through_faces_meeting_edge_to_edge_is_seen_where_it_is_in_front(method):
    # The pixel halved along y = x by two faces at z = 0 (0.2 below, 0.4
    # above), and a wall z = x - 0.5 round it, in front of them where
    # x > 0.5: the faces show 0.125 and 0.375 of the pixel, the wall 0.5.
    lower = tri((0, 0), (1, 0), (1, 1), color=0.2)
    upper = tri((0, 0), (1, 1), (0, 1), color=0.4)
    wall = {"vertices": [[-10, -10, -10.5], [10, -10, 9.5], [10, 10, 9.5], [-10, 10, -10.5]], "color": 1.0}
    result = render(parse_scene(flat([wall, lower, upper])), RenderOptions(aa="exact", method=method))
    assert abs(result.image[3, 4] - (0.2 * 0.125 + 0.4 * 0.375 + 1.0 * 0.5)) < 1e-9
    assert result.stats["aa_edge_to_edge"] == 0

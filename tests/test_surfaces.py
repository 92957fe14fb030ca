"""Curved surfaces as polygons (tessellate.py) through the objects key, and Figure 6's colour map."""
import math

import numpy as np
import pytest

from halftone.errors import SceneError
from halftone.render import render
from halftone.scene import parse_scene
from halftone.tessellate import cylinder, grid_polygons, paper_colormap, sphere, torus


def polygons_of(vertices, counts):
    offsets = np.concatenate([[0], np.cumsum(counts)])
    return [vertices[offsets[k]:offsets[k + 1]] for k in range(len(counts))]


def planarity(poly):
    """Largest distance of a vertex from the plane of the first three, over the polygon's size."""
    n = np.cross(poly[1] - poly[0], poly[2] - poly[0])
    n /= np.linalg.norm(n)
    size = np.ptp(poly, axis=0).max()
    return np.abs((poly - poly[0]) @ n).max() / size


@pytest.mark.parametrize("surface,radius_check", [
    (lambda: sphere(1.5, 16, 8), lambda p: np.allclose(np.linalg.norm(p, axis=1), 1.5)),
    (lambda: torus(1.0, 0.3, 12, 6),
     lambda p: np.allclose(np.hypot(np.hypot(p[:, 0], p[:, 2]) - 1.0, p[:, 1]), 0.3)),
    (lambda: cylinder(0.5, 0.5, 2.0, 10, True), lambda p: np.all((p[:, 1] >= 0) & (p[:, 1] <= 2))),
])
def test_facets_are_planar_and_on_the_surface(surface, radius_check):
    vertices, counts = surface()
    assert radius_check(vertices)
    for poly in polygons_of(vertices, counts):
        assert len(poly) >= 3 and planarity(poly) < 1e-12


def test_fineness_is_the_number_of_facets():
    assert len(sphere(1, 24, 12)[1]) == 24 * 12
    assert len(torus(1, 0.25, 32, 12)[1]) == 32 * 12
    v, c = cylinder(1, 1, 1, 20, True)
    assert c.tolist() == [4] * 20 + [20, 20]
    v, c = cylinder(1, 0, 1, 20, False)          # a cone: triangles, no top cap
    assert c.tolist() == [3] * 20


def test_grid_cells_are_quads_where_planar_else_two_triangles():
    # z = x: every cell is planar.  z = x * y: no cell is.
    xs, ys = np.meshgrid(np.arange(4.0), np.arange(3.0))
    flat = np.stack([xs, ys, xs], axis=2)
    v, c, _ = grid_polygons(flat)
    assert c.tolist() == [4] * 6
    saddle = np.stack([xs, ys, xs * ys], axis=2)
    v, c, means = grid_polygons(saddle, values=xs + ys)
    assert c.tolist() == [3] * 12
    for poly in polygons_of(v, c):
        assert planarity(poly) < 1e-12
    assert len(means) == 12


def test_grid_triangles_carry_the_mean_of_their_corner_values():
    xs, ys = np.meshgrid(np.arange(2.0), np.arange(2.0))
    points = np.stack([xs, ys, xs * ys], axis=2)           # one non-planar cell
    values = np.array([[0.0, 1.0], [2.0, 9.0]])
    v, c, means = grid_polygons(points, values)
    assert c.tolist() == [3, 3]
    # Each triangle's mean is that of the corners it has.
    lookup = {(x, y): values[int(y), int(x)] for x in (0, 1) for y in (0, 1)}
    for poly, mean in zip(polygons_of(v, c), means):
        assert mean == pytest.approx(np.mean([lookup[(p[0], p[1])] for p in poly]))


def test_paper_colormap_red_high_orange_yellow_green_low():
    rgb = paper_colormap(np.array([1.0, 0.75, 0.5, 0.25, 0.0]))
    assert rgb[0] == pytest.approx([0.9, 0, 0])          # red
    assert rgb[1] == pytest.approx([0.9, 0.45, 0])       # orange
    assert rgb[2] == pytest.approx([0.9, 0.9, 0])        # yellow
    assert rgb[3] == pytest.approx([0.45, 0.9, 0])       # yellow-green
    assert rgb[4] == pytest.approx([0, 0.9, 0])          # green


def test_primitives_in_objects_render_with_their_transform_and_material():
    data = {"width": 64, "height": 48, "camera": {"eye": [0, 0, 6], "fov": 40},
            "lights": [{"direction": [0, 0, -1]}],
            "materials": {"red": {"color": [1, 0, 0], "K": 1.0, "M": 0.0}},
            "objects": [{"primitive": "sphere", "radius": 1, "segments": 12, "translate": [-1.5, 0, 0],
                         "material": "red"},
                        {"primitive": "torus", "segments": [16, 8], "translate": [1.5, 0, 0], "scale": 0.8,
                         "color": [0, 0, 1]}]}
    s = parse_scene(data)
    assert s.n_polygons == 12 * 6 + 16 * 8
    assert s.colors[0].tolist() == [1, 0, 0] and s.colors[-1].tolist() == [0, 0, 1]
    result = render(s)
    left, right = result.image[24, 16], result.image[24, 48]
    assert left[0] > 0.8 and left[1] == left[2] == 0           # the red material, facing the light
    assert right[2] > 0.5 and right[0] == right[1] == 0
    assert (result.ids[24, 16] < 72) and (result.ids[24, 48] >= 72)


def test_a_grid_with_values_is_coloured_by_hue():
    n = 9
    x = np.linspace(-1, 1, n)
    z = [[float(a * a - b * b) for a in x] for b in x]
    values = [[float(2 * a * b) for a in x] for b in x]
    data = {"width": 80, "height": 80, "camera": {"eye": [0, 0, 4]}, "lights": [{"direction": [0, 0, -1]}],
            "objects": [{"primitive": "grid", "x": [-1, 1], "y": [-1, 1], "z": z, "values": values}]}
    s = parse_scene(data)
    # High values red, low green: the corner cells x*y > 0 are reddish, x*y < 0 greenish.
    k_high = 0                      # the first cell, at x = y = -1: 2xy is high
    k_low = n - 2                   # the last cell of the first row: x = 1, y = -1
    assert s.colors[k_high][0] > 0.8 and s.colors[k_high][1] < 0.5
    assert s.colors[k_low][1] > 0.8 and s.colors[k_low][0] < 0.5
    assert render(s).image.std() > 0.05


@pytest.mark.parametrize("obj,message", [
    ({"primitive": "cube"}, 'objects[0].primitive: expected one of "sphere", "cylinder", "torus", "grid"'),
    ({"primitive": "sphere", "radius": 0}, "objects[0].radius: must be > 0"),
    ({"primitive": "sphere", "segments": 2}, "objects[0].segments: must be from 3 to 4096, got 2"),
    ({"primitive": "sphere", "segments": [8, 1]}, "objects[0].segments[1]: must be from 2 to 4096"),
    ({"primitive": "sphere", "tube": 1}, "objects[0].tube: not a key of a sphere"),
    ({"primitive": "sphere", "mesh": "a.obj"}, "objects[0]: give either mesh or primitive, not both"),
    ({"mesh": "a.obj", "radius": 1}, "objects[0].radius: a key of a primitive, not of a mesh"),
    ({"primitive": "cylinder", "caps": 1}, "objects[0].caps: expected true or false"),
    ({"primitive": "grid"}, "objects[0]: a grid needs either z"),
    ({"primitive": "grid", "z": [[0, 1], [0]]}, "objects[0].z[1]: expected a row of at least 2 samples"),
    ({"primitive": "grid", "z": [[0, 1], [0, 1, 2]]}, "objects[0].z[1]: rows must be the same length"),
    ({"primitive": "grid", "z": [[0, 1], [0, 1]], "values": [[0, 1]]}, "objects[0].values: expected a list of at least 2 rows"),
    ({"primitive": "grid", "z": [[0, 1], [0, 1]], "values": [[0, 1, 2], [0, 1, 2]]},
     "objects[0].values: expected 2 rows of 2 numbers"),
    ({"primitive": "grid", "z": [[0, 1], [0, 1]], "x": [1, 1]}, "objects[0].x: the two ends must differ"),
    ({"primitive": "grid", "z": [[0, 1], [0, 1]], "values": [[0, 1], [0, 1]], "value_range": [2, 1]},
     "objects[0].value_range: high must be > low"),
    ({"primitive": "grid", "z": [[0, 1], [0, 1]], "colormap": "paper"}, "objects[0]: value_range and colormap go with values"),
    ({"primitive": "sphere", "material": "nope"}, 'objects[0].material: no material named the string "nope"'),
])
def test_bad_primitives_are_clear_errors(obj, message):
    with pytest.raises(SceneError) as e:
        parse_scene({"objects": [obj]}, "s.json")
    assert message in str(e.value)


def test_sphere_outline_is_round():
    # The tessellated sphere's silhouette is close to a circle of the projected radius.
    data = {"width": 101, "height": 101, "camera": {"eye": [0, 0, 10], "projection": "orthographic", "scale": 1.25},
            "objects": [{"primitive": "sphere", "radius": 1, "segments": [64, 32]}]}
    ids = render(parse_scene(data)).ids
    area = np.count_nonzero(ids >= 0)
    expect = math.pi * (1 / 1.25 * 50.5) ** 2
    assert abs(area - expect) / expect < 0.01

"""The three decision procedures and the inherited-information devices agree, and threads change nothing."""
import numpy as np
import pytest

from halftone import kernel
from halftone.camera import make_view, project_polygons
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from random_scenes import random_scene
from reference import reference_ids

METHODS = ["quad", "edge", "scanline"]
SEEDS = [(3, "perspective"), (4, "orthographic"), (11, "perspective"), (12, "orthographic"), (25, "perspective")]


@pytest.mark.parametrize("seed,projection", SEEDS)
def test_methods_agree_with_the_reference(seed, projection):
    d = random_scene(seed, n_polygons=250, projection=projection, width=96, height=80)
    ref, ambiguous = reference_ids(d)
    scene = parse_scene(d)
    pictures = {}
    for method in METHODS:
        result = render(scene, RenderOptions(method=method))
        bad = (result.ids != ref) & ~ambiguous
        assert not bad.any(), f"{method}: {bad.sum()} pixels differ, e.g. {np.argwhere(bad)[:4].tolist()}"
        pictures[method] = result.image
    # Same map outside ambiguous pixels, so the same picture there too.
    for method in METHODS[1:]:
        assert np.array_equal(pictures[method][~ambiguous], pictures["quad"][~ambiguous])


@pytest.mark.parametrize("devices", [
    kernel.Devices(three_part_list=False),
    kernel.Devices(shelve_hidden=False),
    kernel.Devices(one_edge_tags=False),
    kernel.Devices(False, False, False),
])
@pytest.mark.parametrize("method", METHODS)
def test_devices_change_the_work_not_the_picture(method, devices):
    d = random_scene(7, n_polygons=200, projection="perspective", width=64, height=64)
    scene = parse_scene(d)
    on = render(scene, RenderOptions(method=method))
    off = render(scene, RenderOptions(method=method, devices=devices))
    assert np.array_equal(on.ids, off.ids)
    if not devices.three_part_list:
        assert off.stats["classification_tests"] > on.stats["classification_tests"]
        assert off.stats["saved_by_three_part_list"] == 0 or method == "scanline"
    if not devices.one_edge_tags and method != "scanline":
        assert off.stats["saved_by_one_edge_tags"] == 0 < on.stats["saved_by_one_edge_tags"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("threads", [2, 3, 8])
def test_threads_give_the_same_display_file(method, threads):
    d = random_scene(5, n_polygons=300, projection="perspective", width=200, height=150)
    scene = parse_scene(d)
    view = make_view(scene.camera, 200, 150)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    e1, g1, f1, s1, _ = kernel.subdivide(screen.kernel, 200, 150, method=method)
    e2, g2, f2, s2, _ = kernel.subdivide(screen.kernel, 200, 150, method=method, threads=threads)
    assert np.array_equal(e1, e2) and g1.tobytes() == g2.tobytes()
    assert s1.squares_per_level == s2.squares_per_level
    # A pixel tests a polygon's winding only if it is nearer than the best so
    # far, so edge_tests depends on the order the polygons come in, which
    # threads change; every decision, and every other count, does not.
    c1 = {k: v for k, v in s1.counts.items() if k != "edge_tests"}
    c2 = {k: v for k, v in s2.counts.items() if k != "edge_tests"}
    assert c1 == c2
    assert abs(s1.counts["edge_tests"] - s2.counts["edge_tests"]) <= 0.01 * s1.counts["edge_tests"]


def test_edge_method_resolves_squares_with_one_line():
    # Two big triangles sharing an edge across the picture: squares along the
    # shared edge are simple for the edge method, so it visits far fewer.
    d = {"width": 256, "height": 256, "camera": {"projection": "orthographic", "scale": 1},
         "polygons": [{"vertices": [[-2, -2, 0], [2, -1.7, 0], [-2, 2, 0]]},
                      {"vertices": [[2, -1.7, 0], [2, 2, 0], [-2, 2, 0]]}]}
    scene = parse_scene(d)
    quad = render(scene, RenderOptions(method="quad"))
    edge = render(scene, RenderOptions(method="edge"))
    assert np.array_equal(quad.ids, edge.ids)
    assert edge.stats["one_line_squares"] > 0
    assert sum(edge.stats["squares_per_level"]) * 4 < sum(quad.stats["squares_per_level"])
    assert edge.stats["display_file"]["segments"] > 0

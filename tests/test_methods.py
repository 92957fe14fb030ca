"""The three decision procedures and the inherited-information devices agree, and threads change nothing."""
import numpy as np
import pytest

from halftone import kernel
from halftone.bench_scenes import mesh_n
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
    assert s1.polygons_per_level == s2.polygons_per_level
    # A pixel tests a polygon's winding only if it is nearer than the best so
    # far, so edge_tests depends on the order the polygons come in, which
    # threads change; every decision, and every other count, does not.
    c1 = {k: v for k, v in s1.counts.items() if k != "edge_tests"}
    c2 = {k: v for k, v in s2.counts.items() if k != "edge_tests"}
    assert c1 == c2
    assert abs(s1.counts["edge_tests"] - s2.counts["edge_tests"]) <= 0.01 * s1.counts["edge_tests"]


@pytest.mark.parametrize("devices", [kernel.Devices(), kernel.Devices(three_part_list=False),
                                     kernel.Devices(shelve_hidden=False), kernel.Devices(one_edge_tags=False)],
                         ids=["all", "no-three-part-list", "no-shelving", "no-tags"])
@pytest.mark.parametrize("aa", [0, 2, "exact"])
@pytest.mark.parametrize("method", ["quad", "edge"])
def test_threads_change_no_record_and_no_count_with_any_device_and_aa(devices, aa, method):
    # A mesh (the tiles' polygon lists are then a fraction of their
    # parents'), every device on and off, with and without anti-aliasing.
    scene = parse_scene(mesh_n(2000, 120, 90))
    view = make_view(scene.camera, 120, 90)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    one = kernel.subdivide(screen.kernel, 120, 90, method=method, devices=devices, aa=aa)
    for threads in (2, 4):
        many = kernel.subdivide(screen.kernel, 120, 90, method=method, devices=devices, aa=aa, threads=threads)
        for a, b in zip(one[:3], many[:3]):
            assert a.tobytes() == b.tobytes()
        assert one[3].squares_per_level == many[3].squares_per_level
        assert one[3].polygons_per_level == many[3].polygons_per_level
        counts = {k: v for k, v in one[3].counts.items() if k != "edge_tests"}
        assert counts == {k: v for k, v in many[3].counts.items() if k != "edge_tests"}


def test_one_line_squares_do_not_depend_on_the_order_of_their_polygons():
    # 23 triangles on one side of an edge and one on the other, behind a
    # surrounder: 25 to sort by side, which the edge method's sets must hold
    # whatever the order they come in (threads take the lists in others).
    a, b = (10.0, 24.3), (38.0, 24.3)
    base = [[(-100, -100), (200, -100), (200, 200), (-100, 200)]] + \
           [[a, b, (24.0 + 0.1 * i, 24.3 + 1000 + i)] for i in range(23)] + [[b, a, (24.0, 24.3 - 1000)]]
    base_keys = [10.0] + [1.0 + 0.01 * i for i in range(23)] + [0.5]
    for seed in range(12):
        rng = np.random.default_rng(seed)
        near = [[(x, y), (x + 0.8, y), (x, y + 0.8)] for x, y in rng.uniform(1, 14, (8, 2))]
        polygons, keys = base + near, base_keys + [0.1] * len(near)
        order = rng.permutation(len(polygons))
        xy = np.array([p for i in order for p in polygons[i]], dtype=np.float64)
        offsets = np.cumsum([0] + [len(polygons[i]) for i in order]).astype(np.int64)
        planes = np.array([[0.0, 0.0, keys[i]] for i in order])
        p = kernel.KernelPolygons(xy=xy, offsets=offsets, planes=planes)
        e1, g1, _, s1, _ = kernel.subdivide(p, 64, 64, method="edge", threads=1)
        e2, g2, _, s2, _ = kernel.subdivide(p, 64, 64, method="edge", threads=2)
        assert np.array_equal(e1, e2) and g1.tobytes() == g2.tobytes(), seed
        assert s1.counts["one_line_squares"] == s2.counts["one_line_squares"]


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


@pytest.mark.parametrize("aa", [0, 2, "exact"])
def test_scan_lines_sort_a_polygon_of_many_edges_on_a_row(aa):
    # A comb of 24 teeth crosses each of its rows' centre lines 48 times, and
    # a 240-gon's top and bottom rows hold dozens of its edges: more than a
    # row sorts by insertion (scanline.c's SMALL_GROUP), so sorted as a run
    # of its own.  The scan lines must see what the squares see.
    teeth = []
    for i in range(24):
        x = -0.9 + 0.075 * i
        teeth += [[x, -0.6, 0.0], [x + 0.035, 0.7, 0.0], [x + 0.07, -0.6, 0.0]]
    comb = {"vertices": teeth + [[0.9, -0.8, 0.0], [-0.9, -0.8, 0.0]], "color": [1.0, 0.6, 0.2]}
    angles = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    disc = {"vertices": [[float(0.45 * np.cos(a)), float(0.1 + 0.45 * np.sin(a)), 0.5] for a in angles], "color": [0.2, 0.5, 1.0]}
    scene = parse_scene({"width": 96, "height": 72, "mode": "flat",
                         "camera": {"projection": "orthographic", "scale": 1.0},
                         "polygons": [comb, disc]})
    quad = render(scene, RenderOptions(method="quad", aa=aa))
    scan = render(scene, RenderOptions(method="scanline", aa=aa))
    assert np.array_equal(scan.ids, quad.ids)
    assert np.abs(scan.image - quad.image).max() < 1e-9

"""Transparency (composite.py): layers composited front to back against a reference compositing.

The layer table here is built by the test itself, per pixel, from the scene's
planes (an orthographic view straight down, so each polygon's depth at a pixel
is a plane evaluated there), as the kernel's would be at pixel size; the
shading of each layer is the paper's first rule under a light along the view,
worked out by hand.  The tests check the compositing and its ordering.
"""
import numpy as np
import pytest

from halftone.camera import make_view, project_polygons
from halftone.composite import LayerTable, TransparencyError, check_layers
from halftone.render import render
from halftone.scene import parse_scene
from halftone.shading import shade, translucent_polygons

W = H = 48
SCALE = 2.0   # orthographic half-height: pixel centres span x, y in (-2, 2)


def rect(x0, x1, y0, y1, a, b, c):
    """A rectangle over [x0, x1] x [y0, y1] in the plane z = a x + b y + c."""
    return [[x, y, a * x + b * y + c] for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]


PLANES = [  # (x0, x1, y0, y1, a, b, c), colour, opacity
    ((-1.6, 1.2, -1.5, 1.4, 0.5, 0.0, 0.0), [0.9, 0.2, 0.1], 0.5),    # red, tilted in x
    ((-1.0, 1.7, -1.2, 1.7, -0.5, 0.1, 0.05), [0.1, 0.3, 0.9], 0.35),  # blue, tilted the other way: they cross
    ((-0.5, 1.9, -1.9, 0.5, 0.0, 0.0, -0.6), [0.6, 0.6, 0.6], 1.0),   # an opaque gray floor below both
    ((-1.9, -0.9, 0.6, 1.9, 0.0, 0.0, 0.8), [0.2, 0.8, 0.3], 0.6),    # green, over the red's corner
]
K, M = 0.7, 0.2
BACKGROUND = [0.05, 0.05, 0.1]


def scene_data():
    return {
        "width": W, "height": H, "background": BACKGROUND,
        "camera": {"eye": [0, 0, 10], "projection": "orthographic", "scale": SCALE},
        "lights": [{"direction": [0, 0, -1]}],
        "material": {"K": K, "M": M},
        "polygons": [{"vertices": rect(*p), "color": c, "material": {"opacity": o}} for p, c, o in PLANES],
    }


def pixel_world(row, col):
    return ((col + 0.5) / W * 2 - 1) * SCALE, (1 - (row + 0.5) / H * 2) * SCALE


def reference_layers():
    """Per pixel: the polygons covering its centre, nearest first, to the first opaque one (or -1)."""
    out = {}
    for row in range(H):
        for col in range(W):
            x, y = pixel_world(row, col)
            hits = []
            for k, ((x0, x1, y0, y1, a, b, c), _, opacity) in enumerate(PLANES):
                if x0 < x < x1 and y0 < y < y1:
                    hits.append((-(a * x + b * y + c), k))   # depth from an eye above: larger z is nearer
            hits.sort()
            layers = []
            for _, k in hits:
                layers.append(k)
                if PLANES[k][2] == 1.0:
                    break
            else:
                layers.append(-1)
            out[row, col] = layers
    return out


def shade_of(k):
    (_, _, _, _, a, b, _), color, _ = PLANES[k]
    cos = 1 / np.sqrt(a * a + b * b + 1)        # |n . (0, 0, 1)| for the normal (-a, -b, 1)
    return np.array(color) * (K * cos + M)


def reference_picture(layers):
    image = np.zeros((H, W, 3))
    for (row, col), stack in layers.items():
        remaining, acc = 1.0, np.zeros(3)
        for k in stack:
            alpha = 1.0 if k == -1 else PLANES[k][2]
            value = np.array(BACKGROUND) if k == -1 else shade_of(k)
            acc += remaining * alpha * value
            remaining *= 1 - alpha
        image[row, col] = acc
    return image


def pipeline():
    scene = parse_scene(scene_data())
    view = make_view(scene.camera, W, H)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    assert screen.source_index.tolist() == [0, 1, 2, 3]   # kernel numbers are scene numbers here
    # The visible-polygon map, whatever the opacities: render() with every polygon opaque.
    opaque = scene_data()
    for poly in opaque["polygons"]:
        del poly["material"]
    ids = render(parse_scene(opaque)).ids
    return scene, screen, ids


def pixel_layer_table(layers, ids):
    """The layer table of a display file of pixel-size records."""
    entries, offsets, polygons = [], [0], []
    for row in range(H):
        for col in range(W):
            stack = layers[row, col]
            front = stack[0]
            entries.append((col, row, 1, 1, front))
            if front != -1 and PLANES[front][2] < 1:
                polygons += stack
            offsets.append(len(polygons))
    return (np.array(entries, dtype=np.int32),
            LayerTable(np.array(offsets, dtype=np.int64), np.array(polygons, dtype=np.int32)))


def test_translucent_polygons_composite_front_to_back_in_depth_order():
    scene, screen, ids = pipeline()
    layers = reference_layers()
    # The reference's nearest polygon is the kernel's visible one (away from edges, where either may win).
    fronts = np.array([[layers[r, c][0] for c in range(W)] for r in range(H)])
    assert (fronts == ids).mean() > 0.97
    entries, table = pixel_layer_table(layers, ids)
    stats = {}
    image = shade(scene, screen, entries[:, 4].reshape(H, W), entries=entries, layers=table, stats=stats)
    expect = reference_picture(layers)
    assert np.allclose(image, expect, atol=1e-12)
    # Both orders of the crossing translucent pair occur, so the order really mattered.
    red_over_blue = sum(1 for s in layers.values() if s[:2] == [0, 1])
    blue_over_red = sum(1 for s in layers.values() if s[:2] == [1, 0])
    assert red_over_blue > 20 and blue_over_red > 20
    assert stats["translucent"]["pixels"] == sum(1 for s in layers.values() if s[0] != -1 and PLANES[s[0]][2] < 1)
    assert stats["translucent"]["layers_shaded"] == sum(len(s) for s in layers.values()
                                                       if s[0] != -1 and PLANES[s[0]][2] < 1)


def test_larger_records_composite_every_pixel():
    # One 8 x 8 record over a region where the stack is the same: red over blue over the floor.
    scene, screen, _ = pipeline()
    layers = reference_layers()
    stack = layers[30, 30]
    assert stack == [0, 1, 2] or stack == [1, 0, 2]
    region = [(r, c) for r in range(28, 36) for c in range(28, 36)]
    assert all(layers[p] == stack for p in region)
    entries = [(28, 28, 8, 8, stack[0])]
    for row in range(H):
        for col in range(W):
            if not (28 <= row < 36 and 28 <= col < 36):
                entries.append((col, row, 1, 1, layers[row, col][0]))
    entries = np.array(entries, dtype=np.int32)
    offsets, polygons = [0], []
    for e in entries:
        if e[2] == 8:
            polygons += stack
        elif e[4] != -1 and PLANES[e[4]][2] < 1:
            polygons += layers[e[1], e[0]]
        offsets.append(len(polygons))
    table = LayerTable(np.array(offsets, dtype=np.int64), np.array(polygons, dtype=np.int32))
    ids = np.full((H, W), -1, dtype=np.int32)
    for x, y, w, h, p in entries:
        ids[y:y + h, x:x + w] = p
    image = shade(scene, screen, ids, entries=entries, layers=table)
    assert np.allclose(image, reference_picture(layers), atol=1e-12)


def test_a_broken_layer_table_is_refused():
    scene, screen, ids = pipeline()
    layers = reference_layers()
    entries, table = pixel_layer_table(layers, ids)
    opacity = np.array([o for _, _, o in PLANES])
    check_layers(table, entries, opacity)
    # A list that stops at a translucent polygon.
    k = next(i for i, s in enumerate(layers.values()) if len(s) >= 2 and s[0] != -1 and PLANES[s[0]][2] < 1)
    bad = table.polygons.copy()
    end = table.offsets[k + 1] - 1
    bad[end] = 0 if bad[end] != 0 else 1
    with pytest.raises(ValueError, match="does not end with an opaque polygon"):
        check_layers(LayerTable(table.offsets, bad), entries, opacity)
    # A record whose first layer is not its own polygon.
    bad = table.polygons.copy()
    start = table.offsets[k]
    bad[start] = 2
    with pytest.raises(ValueError, match="first layer is not its own polygon"):
        check_layers(LayerTable(table.offsets, bad), entries, opacity)
    with pytest.raises(ValueError, match="offsets do not match"):
        check_layers(LayerTable(table.offsets[:-1], table.polygons), entries, opacity)


def test_translucent_polygons_without_a_layer_table_are_refused_not_ignored():
    scene, screen, ids = pipeline()
    assert translucent_polygons(scene, screen).tolist() == [True, True, False, True]
    with pytest.raises(TransparencyError, match="opacity < 1"):
        shade(scene, screen, ids)
    # lines mode ignores opacity: no table needed.
    assert translucent_polygons(scene, screen, "lines") is None
    shade(scene, screen, ids, mode="lines")


def _near_an_edge():
    """Pixels whose centre is within a pixel of a rectangle's outline, where the
    renderer and the reference may take a different side."""
    mask = np.zeros((H, W), dtype=bool)
    step = 2 * SCALE / W
    for row in range(H):
        for col in range(W):
            x, y = pixel_world(row, col)
            for (x0, x1, y0, y1, *_), _, _ in PLANES:
                near_x = min(abs(x - x0), abs(x - x1)) < step and y0 - step < y < y1 + step
                near_y = min(abs(y - y0), abs(y - y1)) < step and x0 - step < x < x1 + step
                mask[row, col] |= near_x or near_y
    return mask


@pytest.mark.parametrize("method", ["quad", "edge"])
def test_render_end_to_end_with_the_kernel_layers(method):
    from halftone.render import RenderOptions

    layers = reference_layers()
    expect = reference_picture(layers)
    result = render(parse_scene(scene_data()), RenderOptions(method=method))
    edges = _near_an_edge()
    # The crossing line of red and blue is inside the picture: pixels there are
    # ambiguous too; compare where the reference stack is the same as its neighbours'.
    stacks = np.array([[hash(tuple(layers[r, c])) for c in range(W)] for r in range(H)])
    uniform = np.ones((H, W), dtype=bool)
    uniform[1:-1, 1:-1] = ((stacks[1:-1, 1:-1] == stacks[:-2, 1:-1]) & (stacks[1:-1, 1:-1] == stacks[2:, 1:-1])
                           & (stacks[1:-1, 1:-1] == stacks[1:-1, :-2]) & (stacks[1:-1, 1:-1] == stacks[1:-1, 2:]))
    check = uniform & ~edges
    assert check.sum() > 0.6 * H * W
    assert np.allclose(result.image[check], expect[check], atol=1e-9)
    # The kernel resolved large translucent regions as squares, not only pixels.
    entries = result.display_file.entries
    assert (entries[:, 2] >= 4).sum() > 0

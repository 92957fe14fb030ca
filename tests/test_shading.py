"""src/halftone/shading.py: s = K|cos theta| + M against hand computations at chosen pixels."""
import math

import numpy as np
import pytest

from halftone.render import render
from halftone.scene import parse_scene

# A square in the plane z = 0 filling an orthographic view of half-height 2.
SQUARE = {"vertices": [[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]], "color": 0.8}
BASE = {"width": 40, "height": 40, "camera": {"eye": [0, 0, 5], "projection": "orthographic", "scale": 2},
        "material": {"K": 0.5, "M": 0.1}, "polygons": [SQUARE]}


def world_xy(row, col, width=40, height=40, scale=2.0):
    """World (x, y) on z = 0 seen at a pixel centre of BASE's camera."""
    xn = (col + 0.5) / width * 2 - 1
    yn = 1 - (row + 0.5) / height * 2
    return xn * scale * width / height, yn * scale


def test_default_point_light_at_the_eye_varies_per_pixel():
    image = render(parse_scene(BASE)).image
    assert image.shape == (40, 40)  # gray scene: one channel
    for row, col in [(0, 0), (20, 20), (5, 33), (39, 17)]:
        x, y = world_xy(row, col)
        cos = 5 / math.sqrt(x * x + y * y + 25)
        assert image[row, col] == pytest.approx(0.8 * (0.5 * cos + 0.1), abs=1e-12)


def test_directional_light_is_constant_and_two_sided():
    for direction in ([0, -math.sin(math.radians(60)), -0.5], [0, math.sin(math.radians(60)), 0.5]):
        scene = {**BASE, "lights": [{"direction": direction}]}
        image = render(parse_scene(scene)).image
        assert np.allclose(image, 0.8 * (0.5 * 0.5 + 0.1), atol=1e-12)


def test_several_coloured_lights_add_per_channel():
    scene = {**BASE, "lights": [{"direction": [0, 0, -1], "color": [1, 0, 0], "intensity": 0.5},
                                {"position": [0, 0, 3], "color": [0, 0, 1]}]}
    image = render(parse_scene(scene)).image
    assert image.shape == (40, 40, 3)
    row, col = 12, 30
    x, y = world_xy(row, col)
    cos_point = 3 / math.sqrt(x * x + y * y + 9)
    expect = 0.8 * (0.5 * np.array([0.5, 0, cos_point]) + 0.1)
    assert image[row, col] == pytest.approx(expect, abs=1e-12)


def test_perspective_point_light_off_axis():
    scene = {"width": 32, "height": 32, "camera": {"eye": [0, 0, 4], "fov": 60},
             "lights": [{"position": [1, 2, 3]}], "material": {"K": 1, "M": 0},
             "polygons": [{"vertices": [[-9, -9, 0], [9, -9, 0], [9, 9, 0], [-9, 9, 0]]}]}
    image = render(parse_scene(scene)).image
    g = 1 / math.tan(math.radians(30))
    for row, col in [(3, 4), (16, 16), (30, 9)]:
        xn, yn = (col + 0.5) / 16 - 1, 1 - (row + 0.5) / 16
        # Ray from the eye (0, 0, 4) looking down -z meets z = 0 at depth 4.
        x, y = xn / g * 4, yn / g * 4
        ray = np.array([x - 1, y - 2, -3.0])
        cos = 3 / np.linalg.norm(ray)
        assert image[row, col] == pytest.approx(cos, abs=1e-12)


def test_values_clamp_to_the_display_range_and_background_shows():
    scene = {**BASE, "background": 0.25, "material": {"K": 3, "M": 0.5},
             "polygons": [{"vertices": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]}]}
    image = render(parse_scene(scene)).image
    assert image.max() == 1.0 and image[0, 0] == 0.25

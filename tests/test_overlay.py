"""Lines and text in the shaded picture (overlay.py): hidden where a nearer surface covers them."""
import numpy as np
import pytest

from halftone.errors import SceneError
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene

# A gray floor at y = 0 seen from the front and above, and a card standing on it at z = 0.5.
BASE = {
    "width": 120, "height": 90, "background": 0.0,
    "camera": {"eye": [0, 1.5, 6], "target": [0, 0.5, 0], "fov": 40},
    "lights": [{"direction": [0, -1, -1]}],
    "material": {"K": 0.5, "M": 0.1},
    "polygons": [
        {"vertices": [[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], "color": 0.5},
        {"vertices": [[-0.6, 0, 0.5], [0.6, 0, 0.5], [0.6, 1.2, 0.5], [-0.6, 1.2, 0.5]], "color": 0.8},
    ],
}
RED = [1, 0, 0]


def red_pixels(image):
    return (image[..., 0] == 1) & (image[..., 1] == 0) & (image[..., 2] == 0)


def reddish(image):
    """Pixels the (anti-aliased) red text covers at least half."""
    return image[..., 0] - np.maximum(image[..., 1], image[..., 2]) > 0.3


def with_overlay(*items, **top):
    return parse_scene({**BASE, **top, "overlay": list(items)})


def test_a_line_behind_the_card_is_hidden_where_the_card_covers_it():
    # A horizontal line at z = -0.5 (behind the card) and one at z = 1.5 (in front), both 0.6 up.
    behind = render(with_overlay({"line": [[-2, 0.6, -0.5], [2, 0.6, -0.5]], "color": RED}))
    front = render(with_overlay({"line": [[-2, 0.6, 1.5], [2, 0.6, 1.5]], "color": RED}))
    card = behind.ids == 1
    assert red_pixels(front.image).any() and red_pixels(behind.image).any()
    assert not (red_pixels(behind.image) & card).any()        # hidden by the card
    assert (red_pixels(front.image) & (front.ids == 1)).any()  # drawn over it
    assert behind.stats["shading"]["overlay"]["pixels_hidden"] > 0
    assert front.stats["shading"]["overlay"]["pixels_hidden"] == 0


def test_an_outline_on_its_own_polygon_is_drawn_and_only_on_its_edges():
    result = render(with_overlay({"outline": [1], "color": RED}))
    red = red_pixels(result.image)
    assert red.sum() > 100
    # Every red pixel is within a pixel of where the card's region meets something else.
    card = result.ids == 1
    edge = np.zeros_like(card)
    edge[:, 1:] |= card[:, 1:] != card[:, :-1]
    edge[:, :-1] |= card[:, 1:] != card[:, :-1]
    edge[1:] |= card[1:] != card[:-1]
    edge[:-1] |= card[1:] != card[:-1]
    near = edge.copy()
    near[1:] |= edge[:-1]
    near[:-1] |= edge[1:]
    near[:, 1:] |= edge[:, :-1]
    near[:, :-1] |= edge[:, 1:]
    assert not (red & ~near).any()


def test_the_floor_outline_is_hidden_where_the_card_stands_in_front():
    result = render(with_overlay({"outline": [0], "color": RED, "width": 2}))
    assert not (red_pixels(result.image) & (result.ids == 1)).any()


def test_world_text_is_hidden_behind_the_card_and_screen_text_is_not():
    # Behind the card and wider than it: the part the card covers is hidden, the rest shows.
    hidden = render(with_overlay({"text": "HIDDEN", "at": [0, 0.6, -1], "align": "center", "size": 12, "color": RED}))
    assert reddish(hidden.image).any()
    assert not (reddish(hidden.image) & (hidden.ids == 1)).any()
    assert hidden.stats["shading"]["overlay"]["pixels_hidden"] > 0
    shown = render(with_overlay({"text": "SHOWN", "at": [0, 0.6, 1.5], "align": "center", "size": 12, "color": RED}))
    assert reddish(shown.image).sum() > 10
    screen = render(with_overlay({"text": "TOP", "at": [50, 45], "space": "screen", "size": 12, "color": RED}))
    assert reddish(screen.image).sum() > 10


def test_screen_lines_are_pixel_coordinates():
    # Row 5's centres are at y = 5.5; columns 10 to 99 have centres between x = 10 and 100.
    result = render(with_overlay({"line": [[10, 5.5], [100, 5.5]], "space": "screen", "color": RED}))
    red = red_pixels(result.image)
    assert red[5, 10:100].all() and red.sum() == 90
    # On a pixel boundary (y = 5) a one-pixel line covers one row, the one above it.
    result = render(with_overlay({"line": [[10, 5], [100, 5]], "space": "screen", "color": RED}))
    red = red_pixels(result.image)
    assert red[4, 10:100].all() and red.sum() == 90


def test_axes_make_three_lines_and_labels_and_show_in_lines_mode():
    result = render(with_overlay({"axes": [1.5, 0, 1], "length": 0.8, "width": 2}), RenderOptions(mode="lines"))
    img = result.image
    assert img.ndim == 3  # coloured axes
    colors = {tuple(np.round(c, 2)) for c in img.reshape(-1, 3)}
    assert (0.9, 0.15, 0.1) in colors and (0.1, 0.7, 0.2) in colors and (0.15, 0.3, 0.95) in colors
    assert result.stats["shading"]["overlay"]["items"] == 6


def test_overlay_lines_are_fogged_with_distance():
    fog = {"density": 0.3, "color": 0.0}
    near = render(with_overlay({"line": [[-2, 0.6, 2.5], [2, 0.6, 2.5]], "color": 1}, atmosphere=fog))
    far = render(with_overlay({"line": [[-2, 1.6, -2.5], [2, 1.6, -2.5]], "color": 1}, atmosphere=fog))
    assert near.image.max() > far.image.max() > 0


def test_a_line_crossing_the_near_plane_is_clipped():
    result = render(with_overlay({"line": [[0, 0.5, 0], [0, 0.5, 20]], "color": RED}))
    assert red_pixels(result.image).any()


@pytest.mark.parametrize("item,message", [
    ({"line": [[0, 0, 0]]}, "overlay[0].line: expected a list of at least 2 points"),
    ({"line": [[0, 0, 0], [1, 1]]}, "overlay[0].line[1]: expected 3 finite numbers"),
    ({"line": [[0, 0], [1, 1, 1]], "space": "screen"}, "overlay[0].line[1]: expected 2 finite numbers (pixels)"),
    ({"line": [[0, 0, 0], [1, 1, 1]], "width": 0}, "overlay[0].width: must be > 0"),
    ({"text": "", "at": [0, 0, 0]}, "overlay[0].text: expected a one-line, non-empty string"),
    ({"text": "a"}, "overlay[0]: missing key at"),
    ({"text": "a", "at": [0, 0, 0], "align": "middle"}, 'overlay[0].align: expected "left", "center" or "right"'),
    ({"text": "a", "at": [0, 0, 0], "space": "paper"}, 'overlay[0].space: expected "world" or "screen"'),
    ({"outline": [7]}, "overlay[0].outline[0]: must be from 0 to 1, got 7"),
    ({"outline": "some"}, 'overlay[0].outline: expected "all" or a list of polygon indices'),
    ({"line": [[0, 0, 0], [1, 1, 1]], "text": "a"}, "overlay[0]: give exactly one of line, text, axes, outline"),
    ({"axes": [0, 0, 0], "labels": ["x"]}, "overlay[0].labels: expected 3 strings"),
])
def test_bad_overlay_items_are_clear_errors(item, message):
    with pytest.raises(SceneError) as e:
        parse_scene({**BASE, "overlay": [item]}, "s.json")
    assert message in str(e.value)

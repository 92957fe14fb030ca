"""lines mode (Figure 5a, lines.py) against the visible-polygon map."""
from pathlib import Path

import numpy as np
import pytest

from halftone.render import RenderOptions, render
from halftone.scene import load_scene, parse_scene

ROOT = Path(__file__).resolve().parents[1]

# Two squares that interpenetrate along x = 0.3 (the second is tilted through
# the first, so their planes cross there), and a
# third square wholly behind the first, whose edges are hidden.
CROSSING = {
    "width": 96, "height": 80, "background": 0.3, "mode": "lines",
    "camera": {"eye": [0.4, 0.6, 6], "fov": 40},
    "lines": {"color": 0, "background": 1},
    "polygons": [
        {"vertices": [[-1.5, -1, 0], [1.5, -1, 0], [1.5, 1, 0], [-1.5, 1, 0]]},
        {"vertices": [[-0.5, -1.3, -1], [1.1, -1.3, 1], [1.1, 1.3, 1], [-0.5, 1.3, -1]]},
        {"vertices": [[-1.0, -0.5, -2], [-0.2, -0.5, -2], [-0.2, 0.5, -2], [-1.0, 0.5, -2]]},
    ],
}


def neighbours_differ(ids):
    """Bool map: the pixel's polygon differs from one of its 4 neighbours'."""
    out = np.zeros(ids.shape, dtype=bool)
    dh = ids[:, 1:] != ids[:, :-1]
    dv = ids[1:] != ids[:-1]
    out[:, 1:] |= dh
    out[:, :-1] |= dh
    out[1:] |= dv
    out[:-1] |= dv
    return out


def check_lines(result, line_value, background_value):
    image, ids = result.image, result.ids
    drawn = image == line_value if image.ndim == 2 else (image == line_value).all(axis=2)
    assert drawn.any()
    # Every drawn point borders two different visible polygons, or a polygon and the background ...
    assert not (drawn & ~neighbours_differ(ids)).any()
    # ... and every such border has a drawn point on one side or the other (no gaps).
    dh = ids[:, 1:] != ids[:, :-1]
    assert not (dh & ~drawn[:, 1:] & ~drawn[:, :-1]).any()
    dv = ids[1:] != ids[:-1]
    assert not (dv & ~drawn[1:] & ~drawn[:-1]).any()
    # Nothing else is drawn.
    rest = image[~drawn]
    assert (rest == background_value).all()
    return drawn


def test_drawn_points_are_the_visible_boundaries():
    result = render(parse_scene(CROSSING))
    drawn = check_lines(result, 0.0, 1.0)
    assert result.stats["shading"] == {"mode": "lines", "channels": 1, "lighting": False,
                                       "points_drawn": int(drawn.sum())}


def test_the_intersection_line_appears_and_hidden_edges_do_not():
    result = render(parse_scene(CROSSING))
    ids, drawn = result.ids, result.image == 0.0
    # Where polygons 0 and 1 meet in the map there is an intersection (their planes cross there):
    meet = (ids[:, 1:] == 0) & (ids[:, :-1] == 1) | (ids[:, 1:] == 1) & (ids[:, :-1] == 0)
    assert meet.sum() > 10
    rows, cols = np.nonzero(meet)
    assert (drawn[rows, cols] | drawn[rows, cols + 1]).all()
    # Polygon 2 lies wholly behind polygon 0: it is nowhere in the map, and nothing
    # is drawn inside polygon 0's region away from its own edges and the intersection.
    assert not (ids == 2).any()
    alone = render(parse_scene({**CROSSING, "polygons": CROSSING["polygons"][:2]}))
    assert np.array_equal(alone.image, result.image)


def test_line_colour_and_background_are_the_scenes_choice_and_colour_works():
    data = {**CROSSING, "lines": {"color": [1, 0.2, 0], "background": [0, 0, 0.2]}}
    result = render(parse_scene(data))
    assert result.image.shape == (80, 96, 3)
    check_lines(result, np.array([1, 0.2, 0]), np.array([0, 0, 0.2]))


def test_lines_by_default_white_on_black_and_by_option():
    data = {k: v for k, v in CROSSING.items() if k not in ("mode", "lines")}
    result = render(parse_scene(data), RenderOptions(mode="lines"))
    check_lines(result, 1.0, 0.0)
    assert result.stats["shading"]["lighting"] is False


@pytest.mark.parametrize("name", ["cubes.json", "pencils.json", "concave.json", "floor.json"])
def test_example_scenes_as_line_drawings(name):
    result = render(load_scene(str(ROOT / "scenes" / name)), RenderOptions(mode="lines"))
    check_lines(result, 1.0, 0.0)


def test_whichever_decision_procedure_made_the_display_file():
    for method in ("quad", "edge", "scanline"):
        result = render(parse_scene(CROSSING), RenderOptions(method=method))
        check_lines(result, 0.0, 1.0)

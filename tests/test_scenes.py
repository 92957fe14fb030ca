"""Every example scene in scenes/ renders, and shows what it is meant to."""
from pathlib import Path

import numpy as np
import pytest

from halftone.render import render
from halftone.scene import load_scene

SCENES = sorted((Path(__file__).resolve().parents[1] / "scenes").glob("*.json"))


def test_there_are_example_scenes():
    assert len(SCENES) >= 4


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_scene_renders(path):
    scene = load_scene(str(path))
    result = render(scene)
    gray = scene.is_gray or scene.mode == "gray"    # gray mode makes a coloured scene gray
    assert result.image.shape == ((scene.height, scene.width) if gray else (scene.height, scene.width, 3))
    assert np.isfinite(result.image).all()
    seen = np.unique(result.ids)
    assert len(seen[seen >= 0]) >= 3               # several polygons are visible
    assert (result.ids == -1).mean() < 0.9          # and they fill a good part of the frame
    assert result.image.std() > 0.02                 # the picture is not flat


FIGURES = {"fig5a": "lines", "fig5b": "gray", "fig5c": "color", "fig5d": "specular", "fig6a": "color",
           "fig6b": "color"}


@pytest.mark.parametrize("name,mode", sorted(FIGURES.items()))
def test_figure_scenes_render_in_their_mode(name, mode):
    """The paper's Figures 5a-5d and 6 (scripts/make_scenes.py): each in its display mode."""
    path = Path(__file__).resolve().parents[1] / "scenes" / f"{name}.json"
    result = render(load_scene(str(path)))
    shading = result.stats["shading"]
    assert shading["mode"] == mode
    if mode == "lines":
        assert shading["lighting"] is False and shading["points_drawn"] > 2000
    else:
        assert shading["lighting"] is True
        assert shading["evaluated"]["falloff"] == (["r"] if name.startswith("fig5") else [])
        assert bool(shading["evaluated"]["power_w"]) == (mode == "specular")
    if name.startswith("fig6"):
        # The fourth variable's hues: red, yellow and green parts of the surface are all there.
        img = result.image
        red = (img[..., 0] > 0.4) & (img[..., 1] < 0.5 * img[..., 0])
        green = (img[..., 1] > 0.4) & (img[..., 0] < 0.5 * img[..., 1])
        yellow = (img[..., 0] > 0.4) & (np.abs(img[..., 0] - img[..., 1]) < 0.1 * img[..., 0]) & (img[..., 2] < 0.3)
        assert red.sum() > 1000 and green.sum() > 1000 and yellow.sum() > 1000
        assert shading["overlay"]["pixels_drawn"] > 500


def test_figure_5_is_one_scene_in_four_modes():
    root = Path(__file__).resolve().parents[1] / "scenes"
    import json

    scenes = [json.loads((root / f"fig5{c}.json").read_text()) for c in "abcd"]
    for data in scenes:
        data.pop("mode")
        data.pop("lines", None)
        data.pop("background")
    assert all(d == scenes[0] for d in scenes[1:])

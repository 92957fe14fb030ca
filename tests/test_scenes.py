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
    assert result.image.shape == ((scene.height, scene.width) if scene.is_gray
                                  else (scene.height, scene.width, 3))
    assert np.isfinite(result.image).all()
    seen = np.unique(result.ids)
    assert len(seen[seen >= 0]) >= 3               # several polygons are visible
    assert (result.ids == -1).mean() < 0.9          # and they fill a good part of the frame
    assert result.image.std() > 0.02                 # the picture is not flat

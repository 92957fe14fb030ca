"""The golden-image suite: every example scene in scenes/ against tests/golden/NAME.png.

Exact, pixel for pixel (the renderer is deterministic).  After a change that
is meant to alter the pictures: ``python -m pytest tests/test_golden.py
--update-golden``, look at the new images, and commit them.
"""
from pathlib import Path

import pytest

from halftone.render import render
from halftone.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.json"))


def test_every_scene_has_a_golden_image():
    assert len(SCENES) >= 5
    assert sorted(p.stem for p in (ROOT / "tests" / "golden").glob("*.png")) == sorted(p.stem for p in SCENES)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_scene_matches_its_golden_image(path, golden):
    result = render(load_scene(str(path)))
    comparison = golden.check(result, f"golden/{path.stem}.png")
    assert comparison is None or (comparison.max_abs_diff == 0 and comparison.ssim == 1.0)

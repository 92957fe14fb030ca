"""The renderer's visible-polygon map against the brute-force reference.

Each case is a seeded random scene (tests/random_scenes.py): hundreds of
interpenetrating planar polygons, convex, concave and self-crossing, some
crossing the near plane.  At every pixel the reference does not call ambiguous
(centre within 1e-7 px of a relevant edge, or a depth tie), the renderer must
name exactly the polygon the reference names.
"""
import numpy as np
import pytest

from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from random_scenes import random_scene
from reference import reference_ids

# (seed, projection, placement, width, height, n_polygons)
CASES = [
    (101, "perspective", "outside", 96, 96, 200),
    (102, "perspective", "outside", 64, 48, 400),
    (103, "perspective", "inside", 96, 96, 300),
    (104, "perspective", "inside", 80, 120, 250),
    (105, "perspective", "outside", 80, 120, 150),
    (106, "perspective", "inside", 64, 48, 400),
    (201, "orthographic", "outside", 96, 96, 300),
    (202, "orthographic", "outside", 80, 120, 200),
    (203, "orthographic", "inside", 96, 96, 250),
    (204, "orthographic", "inside", 64, 48, 150),
    (205, "orthographic", "outside", 64, 48, 400),
    (206, "orthographic", "inside", 80, 120, 350),
]

MAX_AMBIGUOUS_FRACTION = 0.02


@pytest.mark.parametrize("seed, projection, placement, width, height, n_polygons", CASES,
                         ids=[f"{c[0]}-{c[1]}-{c[2]}-{c[3]}x{c[4]}-n{c[5]}" for c in CASES])
def test_ids_match_reference(seed, projection, placement, width, height, n_polygons):
    data = random_scene(seed, n_polygons=n_polygons, projection=projection,
                        width=width, height=height, placement=placement)
    want, ambiguous = reference_ids(data)
    got = render(parse_scene(data), RenderOptions()).ids

    assert got.shape == (height, width) and got.dtype == np.int32
    label = f"seed {seed} ({projection}, {placement}, {width}x{height}, {n_polygons} polygons)"
    frac = ambiguous.mean()
    assert frac < MAX_AMBIGUOUS_FRACTION, f"{label}: {frac:.2%} of pixels ambiguous"
    # The scene must actually exercise hidden-surface removal.
    assert len(np.unique(want[want >= 0])) >= 5, f"{label}: too few polygons visible"

    bad = (got != want) & ~ambiguous
    if bad.any():
        where = np.argwhere(bad)
        sample = ", ".join(f"(row {i}, col {j}): got {got[i, j]}, want {want[i, j]}"
                           for i, j in where[:8])
        pytest.fail(f"{label}: {len(where)} of {bad.size} pixels differ from the reference; "
                    f"e.g. {sample}")

"""Every stress scene against the brute-force reference, on the visible-polygon map.

The scenes (tests/stress/stress_scenes.py) are built to break hidden-surface
code: slivers, decals 1e-6 apart, vertices and edges on square boundaries and
pixel centres, polygons the size of the root square, edge-on polygons,
polygons across the near plane and behind the eye, the eye inside a closed
mesh, hundreds of polygons stacked over a pixel, and concave outlines of
thousands of vertices with collinear runs, repeated vertices and self-touching
boundaries.  At every pixel the reference does not call ambiguous (its centre
within 1e-7 px of a relevant edge, or a depth tie within 1e-9), the renderer
must name the polygon the reference names.
"""
import functools

import numpy as np
import pytest

from halftone.kernel import METHODS
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from reference import reference_ids
from stress_scenes import SCENES

# Scenes whose edges run through pixel centres by design have many ambiguous
# pixels; the rest must have almost none.
ON_CENTRES = {"on_square_boundaries", "self_touching_on_centres", "on_square_boundaries_interpenetrating",
              "root_sized"}


@functools.lru_cache(maxsize=None)
def reference_for(name):
    return reference_ids(SCENES[name]())


def mismatches(name, method):
    want, ambiguous = reference_for(name)
    got = render(parse_scene(SCENES[name]()), RenderOptions(method=method)).ids
    assert got.shape == want.shape and got.dtype == np.int32
    bad = (got != want) & ~ambiguous
    where = np.argwhere(bad)
    detail = ", ".join(f"(row {i}, col {j}): got {got[i, j]}, want {want[i, j]}" for i, j in where[:8])
    return want, ambiguous, len(where), detail


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("name", sorted(SCENES))
def test_stress_scene_matches_reference(name, method):
    want, ambiguous, n_bad, detail = mismatches(name, method)
    assert n_bad == 0, f"{name} ({method}): {n_bad} pixels differ from the reference, e.g. {detail}"
    limit = 0.15 if name in ON_CENTRES else 0.01
    assert ambiguous.mean() <= limit, f"{name}: {ambiguous.mean():.1%} of pixels ambiguous"
    # The scene must show something worth checking: a polygon seen somewhere
    # the reference is sure of.
    assert (want[~ambiguous] >= 0).any(), f"{name}: nothing visible"


def test_slivers_are_seen_where_they_cover_centres():
    # Each sliver on a row of centres covers that whole row: the map must show
    # slivers, not just the backdrop behind them.
    data = SCENES["slivers_on_centres"]()
    want, ambiguous = reference_ids(data)
    got = render(parse_scene(data)).ids
    assert len(np.unique(got[got > 0])) >= 40
    assert (got == want).mean() == 1.0 or ((got != want) <= ambiguous).all()


def test_eye_inside_a_closed_mesh_sees_it_everywhere():
    data = SCENES["eye_inside_mesh"]()
    got = render(parse_scene(data)).ids
    assert (got >= 0).all()


def test_polygons_wholly_behind_the_eye_are_never_seen():
    data = SCENES["behind_the_eye"]()
    result = render(parse_scene(data))
    behind = set(range(30))  # the first 30 polygons lie behind the eye
    assert behind.isdisjoint(np.unique(result.ids).tolist())
    assert result.stats["polygons_culled"]["behind_eye"] >= 30


def test_polygon_on_the_near_plane_is_not_seen():
    # scene-format: a point is seen only where zv > near.  A polygon lying
    # exactly on the near plane (and one from it to behind the eye) is not seen.
    data = SCENES["crossing_near_plane"]()
    n = len(data["polygons"])
    got = render(parse_scene(data)).ids
    assert n - 1 not in got and n - 2 not in got


def test_decals_win_over_their_walls():
    # Decals 1e-6 in front of a wall cover it; those 1e-6 behind are hidden.
    data = SCENES["decals"]()
    want, ambiguous = reference_ids(data)
    got = render(parse_scene(data)).ids
    walls = {0, 16, 32}  # each wall is followed by its 15 decals
    decals_seen = set(np.unique(want[~ambiguous]).tolist()) - walls - {-1}
    assert len(decals_seen) >= 10
    assert ((got == want) | ambiguous).all()

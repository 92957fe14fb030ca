"""Exactly coplanar polygons: the documented tie rule, lower polygon index wins.

Polygons are laid in one plane with coordinates that are exact in binary (an
axis plane, and a tilted plane spanned by dyadic vectors), overlapping each
other, seen by perspective and orthographic cameras from random places.
Wherever several of them cover a pixel centre, the lowest-numbered one must be
seen, at every pixel that is not on an edge.  Coverage comes from the
reference, one polygon at a time, so it shares nothing with the renderer.
"""
import numpy as np
import pytest

from halftone.kernel import METHODS
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from reference import reference_ids


def coplanar_scene(seed, projection, tilted, n=12):
    rng = np.random.default_rng(seed)
    if tilted:
        e1, e2, o = np.array([1.0, 0.5, 0.25]), np.array([0.0, 1.0, -0.5]), np.array([0.125, -0.25, 0.5])
    else:
        e1, e2, o = np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 0.3])
    polys = []
    for _ in range(n):
        c = rng.integers(-40, 40, 2) / 64
        k = int(rng.integers(3, 7))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        r = rng.integers(16, 48) / 64
        ab = np.round((c + r * np.stack([np.cos(ang), np.sin(ang)], 1)) * 1024) / 1024
        polys.append([(o + a * e1 + b * e2).tolist() for a, b in ab])
    cam = {"eye": (rng.normal(size=3) * 0.5 + [0, 0, 4]).tolist(), "target": [0, 0, 0],
           "up": [0.1, 1, 0], "projection": projection}
    if projection == "orthographic":
        cam["scale"] = 1.5
    else:
        cam["fov"] = 50
    return {"width": 64, "height": 64, "camera": cam,
            "polygons": [{"vertices": v, "color": 0.3 + 0.05 * i} for i, v in enumerate(polys)]}


def expected_lowest_index(data):
    """Per pixel, the lowest-numbered polygon whose interior holds the centre; the edge
    pixels; and how many polygons cover each pixel."""
    shape = (data["height"], data["width"])
    expect = np.full(shape, -1)
    on_edge = np.zeros(shape, dtype=bool)
    depth = np.zeros(shape, dtype=int)
    for k in reversed(range(len(data["polygons"]))):
        alone = {**data, "polygons": [data["polygons"][k]]}
        ids, ambiguous = reference_ids(alone)
        expect[ids == 0] = k
        depth += ids == 0
        on_edge |= ambiguous
    return expect, on_edge, depth


CASES = [(seed, projection, tilted) for seed in range(6)
         for projection in ("perspective", "orthographic") for tilted in (False, True)]


@pytest.mark.parametrize("seed, projection, tilted", CASES,
                         ids=[f"{s}-{p}-{'tilted' if t else 'axis'}" for s, p, t in CASES])
def test_coplanar_overlaps_go_to_the_lowest_index(seed, projection, tilted):
    data = coplanar_scene(seed, projection, tilted)
    expect, on_edge, depth = expected_lowest_index(data)
    assert (depth[~on_edge] >= 2).sum() > 100, "the polygons should overlap a good deal"
    for method in sorted(METHODS):
        got = render(parse_scene(data), RenderOptions(method=method)).ids
        bad = (got != expect) & ~on_edge
        assert not bad.any(), (f"{method}: {bad.sum()} pixels break the tie rule, e.g. "
                               + ", ".join(f"({i}, {j}): got {got[i, j]}, want {expect[i, j]}"
                                           for i, j in np.argwhere(bad)[:5]))


@pytest.mark.parametrize("seed", [0, 3])
def test_reversing_the_order_reverses_the_winner(seed):
    data = coplanar_scene(seed, "perspective", True)
    reversed_data = {**data, "polygons": data["polygons"][::-1]}
    n = len(data["polygons"])
    expect, on_edge, _ = expected_lowest_index(reversed_data)
    got = render(parse_scene(reversed_data)).ids
    assert not ((got != expect) & ~on_edge).any()
    # ... and differs from the forward order wherever two polygons overlap
    forward = render(parse_scene(data)).ids
    assert ((forward != np.where(got >= 0, n - 1 - got, -1)) & ~on_edge).any()


def test_coplanar_with_a_polygon_in_front_and_one_behind():
    data = coplanar_scene(1, "perspective", False)
    front = {"vertices": [[-0.3, -0.3, 0.6], [0.4, -0.2, 0.6], [0.0, 0.5, 0.6]], "color": 1.0}
    back = {"vertices": [[-3, -3, -1.0], [3, -3, -1.0], [3, 3, -1.0], [-3, 3, -1.0]], "color": 0.1}
    data["polygons"] = data["polygons"] + [front, back]
    n = len(data["polygons"])
    got = render(parse_scene(data)).ids
    want, ambiguous = reference_ids(data)
    expect, on_edge, _ = expected_lowest_index({**data, "polygons": data["polygons"][:n - 2]})
    # where the reference sees a coplanar polygon, the tie rule picks among them
    coplanar = (want >= 0) & (want < n - 2)
    sure = ~on_edge & ~(ambiguous & ~coplanar)
    assert ((got == n - 2) == (want == n - 2))[~ambiguous].all()
    assert ((got == n - 1) == (want == n - 1))[~ambiguous & ~on_edge].all()
    assert (got[coplanar & sure] == expect[coplanar & sure]).all()

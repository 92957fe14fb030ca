"""Scale and position do not change the picture: the same scene at 1e-6 and 1e6
units, and moved by 1e6 with its camera, gives the same visible-polygon map.

Scaling by a power of two is exact in binary, so there the maps must be equal
at every pixel.  Scaling by 1e-6 or 1e6 and moving by 1e6 round the
coordinates, so there the map must equal both the unscaled one and the
reference's for the transformed scene, except at pixels that either
reference calls ambiguous.
"""
import numpy as np
import pytest

from halftone.kernel import METHODS
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from reference import reference_ids
from stress_scenes import SCENES, scaled, translated

# many_vertices is left out only for time: its reference takes seconds.
NAMES = sorted(set(SCENES) - {"many_vertices"})

ROUNDED = {
    "scale 1e-6": lambda d: scaled(d, 1e-6),
    "scale 1e6": lambda d: scaled(d, 1e6),
    "move 1e6": lambda d: translated(d, [1e6, -1e6, 1e6]),
}


def ids(data, method=None):
    options = RenderOptions(method=method) if method else RenderOptions()
    return render(parse_scene(data), options).ids


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("exponent", [-20, 20])
def test_power_of_two_scale_gives_the_same_map_exactly(name, exponent):
    data = SCENES[name]()
    for method in sorted(METHODS):
        base = ids(data, method)
        other = ids(scaled(data, 2.0 ** exponent), method)
        assert (other == base).all(), f"{name} x 2^{exponent} ({method}): {(other != base).sum()} pixels changed"


# Not moved: reaching_far_from_the_eye.  Moved 1e6 away its vertices round by
# 1e-10, a ten-thousandth of how far its planes pass from the eye, so the moved
# scene is no longer planar at the precision that decides it.
ROUNDED_CASES = [(name, how) for name in NAMES for how in sorted(ROUNDED)
                 if not (how == "move 1e6" and name == "reaching_far_from_the_eye")]


@pytest.mark.parametrize("name, how", ROUNDED_CASES)
def test_rounded_scale_and_move_give_the_same_map(name, how):
    data = SCENES[name]()
    moved = ROUNDED[how](data)
    _, ambiguous_base = reference_ids(data)
    want, ambiguous = reference_ids(moved)
    for method in sorted(METHODS):
        base = ids(data, method)
        got = ids(moved, method)
        off_reference = (got != want) & ~ambiguous
        assert not off_reference.any(), \
            f"{name}, {how} ({method}): {off_reference.sum()} pixels differ from the reference"
        changed = (got != base) & ~ambiguous & ~ambiguous_base
        assert not changed.any(), f"{name}, {how} ({method}): {changed.sum()} pixels changed"


def test_huge_coordinates_far_from_the_origin():
    # A scene a million units across, a billion units from the origin.
    data = translated(scaled(SCENES["random_perspective"](), 1e6), [1e9, 2e9, -1e9])
    base = ids(SCENES["random_perspective"]())
    got = ids(data)
    want, ambiguous = reference_ids(data)
    assert not ((got != want) & ~ambiguous).any()
    assert (got == base).mean() > 0.99


def _half_plane(reach):
    # A square whose one edge crosses the picture through (1/16, -1/8) at a
    # slope of 2/3, its ends `reach` units (8 pixels a unit) out each way:
    # every vertex exact in binary for a power-of-two reach, so that the
    # edge is the same line however far its ends are.
    u, v, c = np.array([0.75, 0.5, 0.0]), np.array([-0.5, 0.75, 0.0]), np.array([0.0625, -0.125, 0.0])
    a, b = c - reach * u, c + reach * u
    return parse_scene({
        "width": 16, "height": 12,
        "camera": {"projection": "orthographic", "scale": 1.0, "eye": [0, 0, 5], "target": [0, 0, 0],
                   "up": [0, 1, 0]},
        "polygons": [{"vertices": [p.tolist() for p in (a, b, b + reach * v, a + reach * v)],
                      "color": [1, 1, 1]}]})


@pytest.mark.parametrize("exponent", [20, 32, 40])
@pytest.mark.parametrize("method", list(METHODS))
def test_an_edge_with_far_ends_is_placed_to_its_own_precision(method, exponent):
    # Ends 2^e units (2^(e+3) pixels) off give the picture of ends 8 units
    # off, to a few ulps of the ends' coordinates (the rounding of the
    # edge's own position, about 6e-16 of the reach here): the map at every
    # pixel, the anti-aliased pictures to 2^-47 of the reach in pixels.
    # (From 2^50 pixels on, the edge's place is itself uncertain by 1/8 of
    # a pixel, in the input as in any arithmetic of doubles.)
    reach = 2.0 ** exponent
    bound = 2.0 ** -47 * reach * 8
    for aa in (0, 2, "exact"):
        near = render(_half_plane(8.0), RenderOptions(method=method, aa=aa, mode="flat"))
        far = render(_half_plane(reach), RenderOptions(method=method, aa=aa, mode="flat"))
        assert np.array_equal(far.ids, near.ids), (aa, np.count_nonzero(far.ids != near.ids))
        assert np.abs(far.image - near.image).max() <= bound, (aa, np.abs(far.image - near.image).max())

"""Anti-aliasing by subdivision (--aa N) and exact areas (--aa exact), against hand and reference coverage."""
import numpy as np
import pytest

from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from random_scenes import random_scene
from reference import reference_ids

# Orthographic, 1 world unit = 1 pixel: pixel column j covers x in [j - 4, j - 3).
CAMERA = {"projection": "orthographic", "scale": 4}


def flat(polygons, width=8, height=8, background=0):
    return {"width": width, "height": height, "mode": "flat", "camera": CAMERA,
            "background": background, "polygons": polygons}


def rect(x0, x1, y0, y1, z=0.0, color=1.0):
    return {"vertices": [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], "color": color}


@pytest.mark.parametrize("method", ["quad", "edge"])
def test_half_covered_pixel_is_one_half(method):
    scene = parse_scene(flat([rect(0.5, 10, -10, 10)]))
    image = render(scene, RenderOptions(aa="exact", method=method)).image
    assert abs(image[3, 4] - 0.5) < 1e-9
    assert (image[:, 5:] == 1).all() and (image[:, :4] == 0).all()


@pytest.mark.parametrize("method", ["quad", "edge"])
def test_exact_coverage_of_a_triangle_corner(method):
    # The triangle x + y < -2.75 cut from the pixel [-3,-2] x [0,1]... in screen space the
    # pixel (row 4, column 1) is x in [-3, -2], y in [-1, 0]; the hypotenuse x - y = -2.5
    # leaves the triangle x in [-3, -2.5] above it: area 1/8.
    tri = {"vertices": [[-3, -0.5, 0], [-2.5, 0, 0], [-3, 0, 0]], "color": 1.0}
    scene = parse_scene(flat([tri]))
    image = render(scene, RenderOptions(aa="exact", method=method)).image
    assert abs(image[4, 1] - 0.125) < 1e-9


def test_two_overlapping_polygons_by_hand():
    # Back (gray 0.5) covers all of pixel (3, 4) = x in [0, 1], y in [0, 1];
    # front (white) covers its right 0.3: 0.3 * 1 + 0.7 * 0.5 = 0.65.
    back = rect(-10, 10, -10, 10, z=0.0, color=0.5)
    front = rect(0.7, 10, -10, 10, z=1.0, color=1.0)
    for aa in ("exact",):
        image = render(parse_scene(flat([back, front])), RenderOptions(aa=aa)).image
        assert abs(image[3, 4] - 0.65) < 1e-9
    # Interpenetrating: z = x - 0.5 against z = 0 inside pixel x in [0, 1]: each half.
    tilted = {"vertices": [[-10, -10, -10.5], [10, -10, 9.5], [10, 10, 9.5], [-10, 10, -10.5]], "color": 1.0}
    image = render(parse_scene(flat([rect(-10, 10, -10, 10, color=0.0), tilted])),
                   RenderOptions(aa="exact")).image
    assert abs(image[3, 4] - 0.5) < 1e-9


@pytest.mark.parametrize("aa", [1, 2, 3, "exact"])
@pytest.mark.parametrize("method", ["quad", "edge"])
def test_one_polygon_filling_the_frame_is_unchanged(aa, method):
    scene = parse_scene({"width": 40, "height": 30, "polygons": [rect(-50, 50, -50, 50, color=0.7)]})
    plain = render(scene, RenderOptions(method=method)).image
    smooth = render(scene, RenderOptions(aa=aa, method=method))
    assert np.array_equal(plain, smooth.image)
    assert smooth.stats["aa_pixels"] == 0


def _reference_flat(d, samples=16):
    """Area average of flat colours by the brute-force caster on a finer grid."""
    fine = dict(d, width=d["width"] * samples, height=d["height"] * samples)
    ids, _ = reference_ids(fine)
    colors = np.array([np.broadcast_to(p.get("color", 1.0), 3) for p in d["polygons"]] + [np.broadcast_to(d.get("background", 0), 3)], dtype=float)
    picture = colors[ids]
    h, w = d["height"], d["width"]
    return picture.reshape(h, samples, w, samples, 3).mean(axis=(1, 3))


@pytest.mark.parametrize("seed,projection", [(2, "perspective"), (9, "orthographic")])
def test_error_falls_as_levels_grow(seed, projection):
    d = random_scene(seed, n_polygons=60, projection=projection, width=40, height=32)
    for p in d["polygons"]:
        p["color"] = [float(c) for c in np.random.default_rng(len(p["vertices"])).uniform(0, 1, 3)]
    d["mode"] = "flat"
    want = _reference_flat(d, samples=32)
    errors = {}
    for aa in (0, 1, 2, 3, "exact"):
        image = render(parse_scene(d), RenderOptions(aa=aa)).image
        errors[aa] = float(np.sqrt(((image - want) ** 2).mean()))
    assert errors[1] < errors[0] and errors[2] < errors[1] and errors[3] < errors[2]
    # exact is the true area average; the reference itself is a 32 x 32 sampling
    assert errors["exact"] < errors[3] and errors["exact"] < 0.01


def test_the_map_is_the_same_with_anti_aliasing():
    d = random_scene(4, n_polygons=150, projection="perspective", width=64, height=48)
    scene = parse_scene(d)
    ids = render(scene).ids
    for aa in (2, "exact"):
        assert np.array_equal(render(scene, RenderOptions(aa=aa)).ids, ids)


@pytest.mark.parametrize("aa", [2, "exact"])
def test_threads_change_nothing_with_anti_aliasing(aa):
    d = random_scene(6, n_polygons=200, projection="perspective", width=160, height=120)
    scene = parse_scene(d)
    one = render(scene, RenderOptions(aa=aa))
    two = render(scene, RenderOptions(aa=aa, threads=2))
    assert np.array_equal(one.image, two.image)
    assert one.display_file.fragments.tobytes() == two.display_file.fragments.tobytes()


def test_scanline_refuses_anti_aliasing():
    with pytest.raises(ValueError, match="--aa needs --method quad or edge"):
        render(parse_scene(flat([rect(0, 1, 0, 1)])), RenderOptions(aa=2, method="scanline"))

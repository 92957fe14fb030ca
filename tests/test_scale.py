"""A scene scaled by a power of two renders to the same picture, bit for bit.

Scaling every coordinate by 2^k changes no bit of any quantity the geometry
forms but its exponent, as long as none leaves the float range.  The
squared lengths of normals (products of four coordinates) would: at
2^325 (about 7e97: the scenes reach 2e99, under the limit of 1e100) they
overflow, at 2^-300 they underflow, and at 2^-450 (about 3e-136) so do a
closed surface's volume and a face's normal against its ray (products of
three).  halftone scales those vectors by powers of two before it
multiplies them (halftone/vectors.py, csrc/closed.c), so such scenes must
give exactly the pictures of the same scene at unit size: nothing dropped
as a line, no back face kept or lost, no polygon left unchecked for
planarity.
"""
from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest

from halftone import bench_scenes
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene

from random_scenes import random_scene

FACTORS = (2.0 ** 325, 2.0 ** -300, 2.0 ** -450)


def _scaled(scene: dict, factor: float) -> dict:
    out = copy.deepcopy(scene)
    cam = out["camera"]
    for key in ("eye", "target"):
        cam[key] = [v * factor for v in cam[key]]
    cam["near"] = cam.get("near", 0.001) * factor
    if "scale" in cam:
        cam["scale"] *= factor
    for polygon in out["polygons"]:
        polygon["vertices"] = [[v * factor for v in p] for p in polygon["vertices"]]
    return out


def _render(scene: dict, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warnings either
        return render(parse_scene(scene, "scaled"), RenderOptions(**options))


def _assert_same_picture(a, b):
    assert np.array_equal(a.ids, b.ids)
    assert np.array_equal(a.image, b.image)
    for key in ("polygons_dropped", "polygons_culled"):
        assert a.stats[key] == b.stats[key], key


@pytest.mark.parametrize("factor", FACTORS, ids=["2^325", "2^-300", "2^-450"])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("seed", range(3))
def test_random_scenes_scaled_by_a_power_of_two_give_the_same_picture(seed, projection, factor):
    scene = random_scene(400 + seed, n_polygons=120, projection=projection, width=64, height=48)
    unit = _render(scene)
    _assert_same_picture(_render(_scaled(scene, factor)), unit)


@pytest.mark.parametrize("factor", FACTORS, ids=["2^325", "2^-300", "2^-450"])
def test_a_closed_mesh_scaled_by_a_power_of_two_hides_the_same_back_faces(factor):
    scene = bench_scenes.flat_colors(bench_scenes.mesh_1k(64, 48))
    unit = _render(scene, mode="flat")
    assert unit.stats["polygons_culled"]["hidden_back_faces"] > 400
    _assert_same_picture(_render(_scaled(scene, factor), mode="flat"), unit)


@pytest.mark.parametrize("factor", FACTORS, ids=["2^325", "2^-300", "2^-450"])
@pytest.mark.parametrize("aa", [2, "exact"])
def test_anti_aliased_pictures_scaled_by_a_power_of_two_are_the_same(factor, aa):
    scene = random_scene(411, n_polygons=60, width=48, height=40)
    _assert_same_picture(_render(_scaled(scene, factor), aa=aa), _render(scene, aa=aa))


def test_a_bent_polygon_is_refused_at_any_scale():
    # At 1e99 a normal's squared length overflows; before, the planarity
    # check then found a zero normal and passed every polygon.
    bent = {"polygons": [{"vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0.1], [0, 1, 0]]}]}
    for factor in (1.0, *FACTORS):
        with pytest.raises(ValueError, match="not planar"):
            parse_scene(_scaled(bent | {"camera": {"eye": [0.5, 0.5, 5], "target": [0.5, 0.5, 0]}}, factor),
                        "bent")


@pytest.mark.parametrize("factor", [2.0 ** -600, 2.0 ** 540], ids=["2^-600", "2^540"])
def test_a_camera_at_any_scale_looks_the_same_way(factor):
    # Its view direction's squared length would underflow or overflow: the
    # frame must still be the one of the camera at unit size, bit for bit.
    from halftone.camera import make_view
    from halftone.scene import Camera

    rng = np.random.default_rng(5)
    for _ in range(50):
        eye, target, up = rng.normal(size=(3, 3))
        unit = make_view(Camera(eye=eye, target=target, up=up), 64, 48)
        scaled = make_view(Camera(eye=eye * factor, target=target * factor, up=up * factor), 64, 48)
        assert np.array_equal(unit.basis, scaled.basis)
        assert np.isfinite(scaled.basis).all()

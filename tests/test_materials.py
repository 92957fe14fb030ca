"""Materials, modes, atmosphere and output keys (materials.py, modes.py, atmosphere.py): parsing and errors."""
import numpy as np
import pytest

from halftone.errors import SceneError
from halftone.materials import Material, distinct
from halftone.scene import parse_scene

TRI = {"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}


def error(data):
    with pytest.raises(SceneError) as e:
        parse_scene(data, "s.json")
    return str(e.value)


def test_defaults_and_levels_of_materials():
    s = parse_scene({"polygons": [TRI]})
    assert s.material == Material() and s.material_table is None and s.mode is None and s.bit_depth == 8
    s = parse_scene({
        "material": {"K": 0.5, "falloff": "r", "C": 2},
        "materials": {"brass": {"color": [0.8, 0.6, 0.2], "W": 0.9, "w": 30}},
        "polygons": [TRI, {**TRI, "material": "brass"}, {**TRI, "material": "brass", "color": 0.1},
                     {**TRI, "material": {"M": 0.4}}],
    })
    table = s.material_of_all()
    m = [table.entries[i] for i in table.index]
    assert m[0] == s.material and m[0].K == 0.5 and m[0].falloff == "r"
    # A named material is over the scene-wide one: it keeps K, falloff and C.
    assert (m[1].K, m[1].falloff, m[1].C, m[1].W, m[1].w) == (0.5, "r", 2.0, 0.9, 30.0)
    assert m[1] is m[2]
    assert m[3].M == 0.4 and m[3].K == 0.5
    # The material's colour is the polygon's unless the polygon has its own.
    assert s.colors[1].tolist() == [0.8, 0.6, 0.2] and s.colors[2].tolist() == [0.1, 0.1, 0.1]
    assert s.colors[0].tolist() == [1, 1, 1]


@pytest.mark.parametrize("data,message", [
    ({"material": {"K": -1}}, "s.json: material.K: must be >= 0, got -1"),
    ({"material": {"M": "x"}}, 'material.M: expected a finite number, got the string "x"'),
    ({"material": {"C": -0.5}}, "material.C: must be >= 0"),
    ({"material": {"u": 0}}, "material.u: must be > 0, got 0"),
    ({"material": {"w": 5000}}, "material.w: must be <= 1000, got 5000"),
    ({"material": {"W": -2}}, "material.W: must be >= 0"),
    ({"material": {"opacity": 1.5}}, "material.opacity: must be <= 1, got 1.5"),
    ({"material": {"falloff": "r3"}}, 'material.falloff: expected one of "none", "r", "r2", "sqrt", got the string "r3"'),
    ({"material": {"highlight": "cook"}}, 'material.highlight: expected one of "paper", "phong", "blinn"'),
    ({"material": {"color": 0.5}}, "material.color: unknown key"),
    ({"material": {"M_color": [2, 0, 0]}}, "material.M_color: colour components must be from 0 to 1"),
    ({"materials": {"a": {"k": 1}}}, "materials.a.k: unknown key"),
    ({"materials": []}, "materials: expected an object of named materials"),
    ({"polygons": [{**TRI, "material": "gold"}], "materials": {"tin": {}}},
     'polygons[0].material: no material named the string "gold" (named: tin)'),
    ({"polygons": [{**TRI, "material": {"K": -3}}]}, "polygons[0].material.K: must be >= 0"),
    ({"polygons": [{**TRI, "material": 3}]}, "polygons[0].material: expected an object, got 3"),
    ({"mode": "wire"}, 'got the string "wire"'),
    ({"mode": "wire"}, 'mode: expected one of "lines", "gray", "color", "specular"'),
    ({"lines": {"colour": 1}}, "lines.colour: unknown key"),
    ({"lines": {"color": 7}}, "lines.color: must be <= 1"),
    ({"bit_depth": 12}, "bit_depth: expected 8 or 16, got 12"),
    ({"bit_depth": True}, "bit_depth: expected 8 or 16, got true"),
    ({"atmosphere": {"density": -1}}, "atmosphere.density: must be >= 0"),
    ({"atmosphere": {"density": [0.1, 0.2]}}, "atmosphere.density: expected a number or 3 numbers"),
    ({"atmosphere": {"model": "linear"}}, "atmosphere: missing key end"),
    ({"atmosphere": {"model": "linear", "start": 5, "end": 2}}, "atmosphere.end: must be > start (5), got 2"),
    ({"atmosphere": {"model": "linear", "end": 9, "density": 1}}, "atmosphere.density: the linear model takes"),
    ({"atmosphere": {"end": 3}}, "atmosphere.end: only the linear model takes end"),
    ({"atmosphere": {"model": "smog"}}, 'atmosphere.model: expected "exponential" or "linear"'),
])
def test_bad_values_are_clear_errors(data, message):
    assert message in error(data)


def test_colours_of_the_new_keys_decide_gray_or_colour():
    assert parse_scene({"polygons": [TRI]}).is_gray
    assert not parse_scene({"polygons": [TRI], "material": {"M_color": [1, 0, 0]}}).is_gray
    assert not parse_scene({"polygons": [TRI], "atmosphere": {"color": [0.5, 0.6, 0.7]}}).is_gray
    assert not parse_scene({"polygons": [TRI], "atmosphere": {"density": [0.1, 0.2, 0.3]}}).is_gray
    assert not parse_scene({"polygons": [TRI], "overlay": [{"text": "a", "at": [0, 0, 0], "color": [1, 0, 0]}]}).is_gray
    assert parse_scene({"polygons": [TRI], "mode": "lines", "lines": {"color": 0.2}}).is_gray


def test_distinct_is_numpys_unique_for_small_codes():
    rng = np.random.default_rng(3)
    for n in (0, 1, 5, 1000):
        for dtype in (np.int8, np.int32, np.int64):
            values = rng.integers(0, 7, n).astype(dtype)
            assert np.array_equal(distinct(values), np.unique(values))


def test_translucency_is_found_per_polygon_and_all_opaque_is_none():
    opaque = parse_scene({"polygons": [TRI, TRI]})
    assert opaque.material_of_all().translucent() is None
    glass = parse_scene({"polygons": [TRI, TRI], "material": {"opacity": 0.5}})
    assert glass.material_of_all().translucent().tolist() == [True, True]
    one = parse_scene({"polygons": [TRI, {**TRI, "material": {"opacity": 0.25}}, TRI]})
    assert one.material_of_all().translucent().tolist() == [False, True, False]
    unused = parse_scene({"polygons": [TRI], "materials": {"glass": {"opacity": 0.5}}})
    assert unused.material_of_all().translucent() is None


def test_a_scene_is_gray_only_if_every_colour_is_whichever_comes_first():
    colour = [0.2, 0.4, 0.6]
    for colours in ([0.3, colour], [colour, 0.3], [0.3, 0.3, [0.5, 0.5, 0.5000001]]):
        polygons = [{**TRI, "color": c} for c in colours]
        assert not parse_scene({"polygons": polygons}).is_gray
    assert parse_scene({"polygons": [{**TRI, "color": c} for c in (0.3, [0.5, 0.5, 0.5])]}).is_gray

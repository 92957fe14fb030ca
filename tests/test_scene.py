"""src/halftone/scene.py: every field of the fixed core, and clear errors with their JSON path."""
import json

import numpy as np
import pytest

from halftone.errors import SceneError
from halftone.scene import load_scene, parse_scene

TRI = {"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}


def error(data):
    with pytest.raises(SceneError) as e:
        parse_scene(data, "s.json")
    return str(e.value)


def test_defaults_follow_the_scene_format():
    s = parse_scene({}, "s.json")
    assert (s.width, s.height) == (512, 512)
    assert s.background.tolist() == [0, 0, 0]
    assert s.camera.eye.tolist() == [0, 0, 5] and s.camera.target.tolist() == [0, 0, 0]
    assert s.camera.up.tolist() == [0, 1, 0] and s.camera.projection == "perspective"
    assert (s.camera.fov, s.camera.scale, s.camera.near) == (45, 1, 0.001)
    assert len(s.lights) == 1 and s.lights[0].position.tolist() == [0, 0, 5]
    assert s.lights[0].color.tolist() == [1, 1, 1]
    assert s.n_polygons == 0 and s.vertices.shape == (0, 3)


def test_polygons_become_arrays_in_order():
    quad = {"vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "color": [1, 0.5, 0]}
    s = parse_scene({"polygons": [TRI, quad, {**TRI, "color": 0.25}]})
    assert s.offsets.tolist() == [0, 3, 7, 10]
    assert s.vertices.dtype == np.float64 and s.vertices.shape == (10, 3)
    assert s.colors.tolist() == [[1, 1, 1], [1, 0.5, 0], [0.25, 0.25, 0.25]]
    assert not s.is_gray
    assert parse_scene({"polygons": [TRI, {**TRI, "color": 0.25}]}).is_gray


@pytest.mark.parametrize("data,message", [
    ({"polygons": [TRI, TRI, TRI, {"vertices": [[0, 0, 0], [1, 0], [0, 1, 0]]}]},
     "s.json: polygons[3].vertices[1]: expected 3 finite numbers, got 2"),
    ({"polygons": [{"vertices": [[0, 0, 0], [1, 0, 0]]}]},
     "s.json: polygons[0].vertices: a polygon needs at least 3 vertices, got 2"),
    ({"polygons": [{"color": 1}]}, "s.json: polygons[0]: missing key vertices"),
    ({"polygons": [{"vertices": [[0, 0, 0], [1, 0, "x"], [0, 1, 0]]}]},
     'polygons[0].vertices[1]: expected 3 finite numbers, got a list holding the string "x"'),
    ({"polygons": [{"vertices": [[0, 0, 0], [1, 0, True], [0, 1, 0]]}]},
     "polygons[0].vertices[1]: expected 3 finite numbers, got a list holding true"),
    ({"polygons": [{"vertices": [[0, 0, 0], [1, 0, 1e999], [0, 1, 0]]}]},
     "polygons[0].vertices[1]: expected 3 finite numbers"),
    ({"polygons": [{"vertices": [[0, 0, 0], [1, 0, 10 ** 400], [0, 1, 0]]}]},
     "polygons[0].vertices[1]: expected 3 finite numbers"),
    ({"polygons": [{"vertices": "abc"}]}, "polygons[0].vertices: expected a list"),
    ({"polygons": [{**TRI, "colour": 1}]}, "polygons[0].colour: unknown key"),
    ({"polygons": [{**TRI, "color": 1.5}]}, "polygons[0].color: must be <= 1, got 1.5"),
    ({"polygons": [{**TRI, "color": [1, 0]}]}, "polygons[0].color: expected a gray number or [r, g, b]"),
    ({"polygons": {}}, "polygons: expected a list"),
    ({"sizes": 3}, "s.json: sizes: unknown key"),
    ({"width": 0}, "width: must be from 1 to"),
    ({"width": 12.5}, "width: expected a whole number, got 12.5"),
    ({"width": True}, "width: expected a whole number, got true"),
    ({"width": 10 ** 7}, "width: must be from 1 to 65536"),
    ({"width": 60000, "height": 60000}, "width: 60000x60000 is over the limit"),
    ({"background": [0, 0, 2]}, "background: colour components must be from 0 to 1"),
    ({"camera": {"fov": 180}}, "camera.fov: must be < 180, got 180"),
    ({"camera": {"fov": 0}}, "camera.fov: must be > 0, got 0"),
    ({"camera": {"near": -1}}, "camera.near: must be > 0"),
    ({"camera": {"scale": 0, "projection": "orthographic"}}, "camera.scale: must be > 0"),
    ({"camera": {"projection": "fisheye"}}, 'camera.projection: expected "perspective" or "orthographic"'),
    ({"camera": {"eye": [1, 2, 3], "target": [1, 2, 3]}}, "camera.target: is the same point as camera.eye"),
    ({"camera": {"up": [0, 0, -2]}}, "camera.up: is parallel to the view direction"),
    ({"camera": {"up": [0, 0, 0]}}, "camera.up: is the zero vector"),
    ({"camera": {"eye": [0, 0]}}, "camera.eye: expected 3 finite numbers, got 2"),
    ({"camera": {"zoom": 2}}, "camera.zoom: unknown key"),
    ({"lights": [{"position": [0, 0, 1], "direction": [0, 0, 1]}]}, "lights[0]: give either position"),
    ({"lights": [{"intensity": -1}]}, "lights[0].intensity: must be >= 0"),
    ({"lights": [{"direction": [0, 0, 0]}]}, "lights[0].direction: is the zero vector"),
    ({"material": {"K": -1}}, "material.K: must be >= 0"),
    ([], "s.json: expected an object, got a list of 0"),
])
def test_bad_values_name_file_path_and_problem(data, message):
    assert message in error(data)


def test_errors_are_one_line():
    msg = error({"polygons": [{"vertices": [[0, 0, 0], [1, 0], [0, 1, 0]]}]})
    assert "\n" not in msg


def test_load_scene_reports_json_syntax_with_line_and_column(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"width": 10,\n "height": }')
    with pytest.raises(SceneError, match=r"bad.json: line 2, column 12: invalid JSON"):
        load_scene(str(p))


def test_load_scene_rejects_nan_literals(tmp_path):
    p = tmp_path / "nan.json"
    p.write_text('{"polygons": [{"vertices": [[0, 0, NaN], [1, 0, 0], [0, 1, 0]]}]}')
    with pytest.raises(SceneError, match="NaN is not a number JSON allows"):
        load_scene(str(p))


def test_load_scene_missing_and_unreadable(tmp_path):
    with pytest.raises(SceneError, match="cannot read: No such file"):
        load_scene(str(tmp_path / "none.json"))
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(str(tmp_path))  # a directory


def test_deeply_nested_json_is_refused(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text('{"polygons": ' + "[" * 100000 + "]" * 100000 + "}")
    with pytest.raises(SceneError, match="nested too deeply"):
        load_scene(str(p))


def test_fast_and_slow_vertex_paths_agree():
    polys = [{"vertices": [[i, 0.5, -i], [i + 1, 0, 2], [0, i * 0.25, 1]]} for i in range(50)]
    s = parse_scene({"polygons": polys})
    expect = np.array([v for p in polys for v in p["vertices"]], dtype=float)
    assert (s.vertices == expect).all()
    # A ragged polygon mixed in forces the general conversion: same values.
    polys.append({"vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]})
    s2 = parse_scene(json.loads(json.dumps({"polygons": polys})))
    assert (s2.vertices[:150] == expect).all() and s2.offsets[-1] == 154


def test_a_numpy_number_is_named_as_such():
    # parse_scene takes what JSON decodes to; a numpy float is not that, and
    # the message must not call it out of range.
    import numpy as np

    data = {"polygons": [{"vertices": [[0, 0, 0], [1, 0, np.float64(0.5)], [0, 1, 0]]}]}
    with pytest.raises(SceneError) as e:
        parse_scene(data)
    assert "polygons[0].vertices[1]" in str(e.value) and "float64, not a JSON number" in str(e.value)



@pytest.mark.parametrize("loads", [True, False])
@pytest.mark.parametrize("collecting", [True, False])
def test_load_scene_leaves_the_cycle_collector_as_it_found_it(tmp_path, loads, collecting):
    # load_scene pauses the collector while it decodes, whether the file
    # loads or fails (scene._cycle_collection_paused).
    import gc
    path = tmp_path / "scene.json"
    path.write_text(json.dumps({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0]}, "polygons": [TRI]})
                    if loads else "{not json")
    was_on = gc.isenabled()
    (gc.enable if collecting else gc.disable)()
    try:
        if loads:
            assert load_scene(str(path)).n_polygons == 1
        else:
            with pytest.raises(SceneError):
                load_scene(str(path))
        assert gc.isenabled() == collecting
    finally:
        (gc.enable if was_on else gc.disable)()


def test_overlapping_loads_share_one_pause_of_the_cycle_collector():
    # Two loads at once (threads): the first to end must not switch the
    # collector back on under the other; the last to end does.
    import gc
    from halftone.scene import _cycle_collection_paused
    was_on = gc.isenabled()
    gc.enable()
    try:
        first, second = _cycle_collection_paused(), _cycle_collection_paused()
        first.__enter__()
        second.__enter__()
        first.__exit__(None, None, None)
        assert not gc.isenabled()
        second.__exit__(None, None, None)
        assert gc.isenabled()
    finally:
        (gc.enable if was_on else gc.disable)()


def test_a_scenes_arrays_are_read_only_so_what_is_kept_from_them_stays_true():
    s = parse_scene({"polygons": [TRI, {**TRI, "color": [1, 0, 0]}], "background": 0.5})
    for name in ("background", "vertices", "offsets", "colors"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(s, name)[0] = 0
    for name in ("eye", "target", "up"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(s.camera, name)[0] = 0
    assert s.is_gray is False and s.translucent is None


def test_a_scene_rendered_at_two_sizes_keeps_a_view_for_each():
    from halftone.camera import make_view
    from halftone.render import RenderOptions, render

    s = parse_scene({"polygons": [TRI]})
    for size in ((40, 30), (30, 40), (40, 30)):
        got = render(s, RenderOptions(width=size[0], height=size[1], mode="flat"))
        view = s.derived[("view",) + size]
        expected = make_view(s.camera, *size)
        assert (view.width, view.height, view.ax, view.ay, view.bx, view.by) == (
            expected.width, expected.height, expected.ax, expected.ay, expected.bx, expected.by)
        assert got.ids.shape == size[::-1]


def test_a_rendered_scene_pickles_without_what_it_kept_and_renders_the_same():
    import pickle

    from halftone.render import RenderOptions, render

    cube = [[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1]],
            [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]], [[0, 1, 0], [1, 1, 0], [1, 1, 1], [0, 1, 1]],
            [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]], [[1, 0, 0], [1, 0, 1], [1, 1, 1], [1, 1, 0]]]
    s = parse_scene({"polygons": [{"vertices": v} for v in cube],
                     "camera": {"eye": [2.5, 3.0, 4.0], "target": [0.5, 0.5, 0.5]}})
    first = render(s, RenderOptions(width=40, height=30))
    assert s.derived  # (its view and surfaces kept)
    copy = pickle.loads(pickle.dumps(s))
    assert "derived" not in copy.__dict__ and np.array_equal(copy.vertices, s.vertices)
    again = render(copy, RenderOptions(width=40, height=30))
    assert np.array_equal(again.ids, first.ids) and np.array_equal(again.image, first.image)
    assert again.stats["polygons_culled"] == first.stats["polygons_culled"]


def test_a_scene_over_arrays_of_its_callers_makes_them_read_only_too():
    from halftone.scene import Scene

    s = parse_scene({"polygons": [TRI]})
    base = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    over_base = Scene(**{**s.__dict__, "colors": base[:1]})  # a view of the caller's array
    with pytest.raises(ValueError, match="read-only"):
        base[0, 0] = 0.5  # (else is_gray, kept, would go stale)
    raw = bytearray(np.array([[0.0, 0.0, 1.0]]).tobytes())
    over_bytes = Scene(**{**s.__dict__, "colors": np.frombuffer(raw).reshape(1, 3)})
    raw[:8] = np.float64(0.5).tobytes()  # memory numpy cannot lock: the scene took a copy
    assert over_bytes.colors.tolist() == [[0.0, 0.0, 1.0]] and not over_bytes.colors.flags.writeable
    assert over_base.is_gray is False


def test_an_unpickled_scene_is_read_only_and_works_its_values_out_again():
    import pickle

    s = parse_scene({"polygons": [TRI], "lights": [{"position": [0, 0, 3], "color": [1, 0.5, 0.5]}]})
    assert s.is_gray is False and s.translucent is None
    copy = pickle.loads(pickle.dumps(s))
    assert not {"derived", "is_gray", "translucent"} & set(copy.__dict__)
    for a in (copy.vertices, copy.colors, copy.camera.eye, copy.lights[0].color):
        assert not a.flags.writeable
    assert copy.is_gray is False

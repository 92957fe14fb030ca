"""Hostile scene files: each gets one clear line on standard error, exit code 2,
no traceback, and no output file touched (an existing one keeps its bytes,
none is created, no temporary file is left behind).

Also the limits (src/halftone/limits.py): refused up front, named with the
environment variable that overrides them, and overridable.
"""
import json
import os
import re

import numpy as np
import pytest
from click.testing import CliRunner

from halftone.cli import main
from halftone.errors import SceneError
from halftone.limits import LimitError, current_limits
from halftone.scene import load_scene, parse_scene

TRI = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def scene_text(**top):
    return json.dumps({"width": 16, "height": 12, **top})


def run_hostile(tmp_path, content, expect, env=None, binary=False):
    """Render a hostile scene file; check the refusal and that no output was touched."""
    scene = tmp_path / "scene.json"
    if binary:
        scene.write_bytes(content)
    else:
        scene.write_text(content)
    out, ids = tmp_path / "out.png", tmp_path / "ids.npy"
    out.write_bytes(b"precious")
    before = sorted(p.name for p in tmp_path.iterdir())
    r = CliRunner().invoke(main, ["render", str(scene), "-o", str(out), "--ids", str(ids)], env=env)
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 2, (r.exit_code, r.stderr, r.stdout)
    assert len(lines) == 1 and lines[0].startswith("halftone: error: "), r.stderr
    assert expect in lines[0], lines[0]
    assert "Traceback" not in r.stderr + r.stdout
    assert out.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no ids file, no temporary file
    return lines[0]


NON_PLANAR = {"vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0.1], [0, 1, 0]]}

HOSTILE = {
    # malformed JSON, with line and column
    "truncated": ('{"width": 16,\n "polygons": [', "line 2, column 15: invalid JSON"),
    "bad token": ('{\n  "width": 16,\n  "height": ]\n}', "line 3, column 13: invalid JSON"),
    "trailing comma": ('{"width": 16,}', "line 1, column 14: invalid JSON"),
    "empty": ("", "line 1, column 1: invalid JSON"),
    # wrong types
    "width a string": (scene_text(width="big"), 'width: expected a whole number, got the string "big"'),
    "polygons an object": (scene_text(polygons={}), "polygons: expected a list of polygon objects"),
    "vertices a string": (scene_text(polygons=[{"vertices": "abc"}]), "polygons[0].vertices: expected a list"),
    "vertex a number": (scene_text(polygons=[{"vertices": [[0, 0, 0], 5, [0, 1, 0]]}]),
                        "polygons[0].vertices[1]: expected 3 finite numbers, got 5"),
    "colour a string": (scene_text(polygons=[{"vertices": TRI, "color": "red"}]), "polygons[0].color"),
    "camera a list": (scene_text(camera=[]), "camera: expected an object"),
    "top a list": ("[]", "expected an object, got a list of 0"),
    # missing and too few vertices
    "no vertices": (scene_text(polygons=[{"color": 1}]), "polygons[0]: missing key vertices"),
    "two vertices": (scene_text(polygons=[{"vertices": TRI[:2]}]),
                     "polygons[0].vertices: a polygon needs at least 3 vertices, got 2"),
    # non-finite numbers
    "NaN": ('{"polygons": [{"vertices": [[0, 0, NaN], [1, 0, 0], [0, 1, 0]]}]}', "NaN is not a number JSON allows"),
    "Infinity": ('{"camera": {"fov": Infinity}}', "Infinity is not a number JSON allows"),
    "1e999": ('{"polygons": [{"vertices": [[0, 0, 1e999], [1, 0, 0], [0, 1, 0]]}]}',
              "polygons[0].vertices[0]: expected 3 finite numbers"),
    "huge vertex": (scene_text(polygons=[{"vertices": TRI}, {"vertices": [[0, 0, 0], [1e300, 0, 0], [0, 1, 0]]}]),
                    "polygons[1].vertices[1]: coordinate 1e+300 is beyond the limit of 1e+100"),
    "huge eye": (scene_text(camera={"eye": [0, 0, 1e300]}), "camera.eye: coordinate 1e+300 is beyond the limit"),
    # not planar
    "not planar": (scene_text(polygons=[{"vertices": TRI}, NON_PLANAR]),
                   "polygons[1]: not planar: vertex 2 is 0.0249 off the polygon's plane"),
    # degenerate cameras
    "up along the view": (scene_text(camera={"up": [0, 0, 1]}), "camera.up: is parallel to the view direction"),
    "up zero": (scene_text(camera={"up": [0, 0, 0]}), "camera.up: is the zero vector"),
    "fov 0": (scene_text(camera={"fov": 0}), "camera.fov: must be > 0, got 0"),
    "fov 180": (scene_text(camera={"fov": 180}), "camera.fov: must be < 180, got 180"),
    "fov negative": (scene_text(camera={"fov": -30}), "camera.fov: must be > 0, got -30"),
    "eye at target": (scene_text(camera={"eye": [1, 2, 3], "target": [1, 2, 3]}),
                      "camera.target: is the same point as camera.eye"),
    "near 0": (scene_text(camera={"near": 0}), "camera.near: must be > 0"),
    "scale 0": (scene_text(camera={"projection": "orthographic", "scale": 0}), "camera.scale: must be > 0"),
    # absurd sizes
    "width 1e7": (json.dumps({"width": 10 ** 7}), "width: must be from 1 to 65536, got 10000000"),
    "width 1e30": (json.dumps({"width": 10 ** 30}), "width: must be from 1 to 65536"),
    "too many pixels": (json.dumps({"width": 65536, "height": 65536}),
                        "65536x65536 is over the limit of 67108864 pixels (HALFTONE_MAX_PIXELS)"),
    # deeply nested JSON
    "nested": ('{"polygons": ' + "[" * 100000 + "]" * 100000 + "}", "invalid JSON: nested too deeply"),
    "nested objects": ('{"camera": ' + '{"a": ' * 50000 + "1" + "}" * 50001, "invalid JSON: nested too deeply"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_scene_is_refused_in_one_line(tmp_path, case):
    content, expect = HOSTILE[case]
    run_hostile(tmp_path, content, expect)


def test_not_utf8(tmp_path):
    run_hostile(tmp_path, b'{"width": 16, "background": "\xff"}', "not UTF-8 text (byte 29)", binary=True)


def test_huge_file_is_refused_before_reading(tmp_path):
    # A sparse 1 GiB file: nothing is read (or written to disk) before the refusal.
    scene = tmp_path / "scene.json"
    with open(scene, "wb") as f:
        f.truncate(1 << 30)
    out = tmp_path / "out.png"
    r = CliRunner().invoke(main, ["render", str(scene), "-o", str(out)])
    assert r.exit_code == 2 and not out.exists()
    assert f"file is {1 << 30} bytes, over the limit of {1 << 29} (HALFTONE_MAX_FILE_BYTES)" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_missing_and_unreadable_scene_files(tmp_path):
    out = tmp_path / "out.png"
    for path, expect in ((tmp_path / "missing.json", "cannot read: No such file or directory"),
                         (tmp_path, "cannot read")):  # a folder
        r = CliRunner().invoke(main, ["render", str(path), "-o", str(out)])
        assert r.exit_code == 2 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1
        assert "Traceback" not in r.stderr
        assert not out.exists()


@pytest.mark.parametrize("where", ["no/such/dir/out.png", "file.txt/out.png"])
def test_output_that_cannot_be_written(tmp_path, where):
    scene = tmp_path / "scene.json"
    scene.write_text(scene_text(polygons=[{"vertices": TRI}]))
    (tmp_path / "file.txt").write_text("a file, not a folder")
    r = CliRunner().invoke(main, ["render", str(scene), "-o", str(tmp_path / where)])
    assert r.exit_code == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot write" in lines[0] and "Traceback" not in r.stderr
    assert [p.name for p in tmp_path.rglob(".halftone-*")] == []


# --- Limits ----------------------------------------------------------------------------

def test_hundred_million_vertices_are_refused_before_any_array():
    # 10^8 vertices by reference to one shared list: the check must come while
    # counting, long before the conversion would need gigabytes.
    shared = [[0.0, 0.0, 0.0]] * 10_000
    data = {"polygons": [{"vertices": shared}] * 10_000}
    with pytest.raises(SceneError, match=r"polygons\[1677\]: the scene has over 16777216 vertices, "
                                         r"the limit \(HALFTONE_MAX_VERTICES\)"):
        parse_scene(data, "big.json")


def test_limits_are_overridden_by_the_environment(tmp_path):
    small = scene_text(polygons=[{"vertices": TRI}, {"vertices": TRI}])
    run_hostile(tmp_path, small, "over the limit of 100 pixels (HALFTONE_MAX_PIXELS)",
                env={"HALFTONE_MAX_PIXELS": "100"})
    run_hostile(tmp_path, small, "polygons[1]: the scene has over 5 vertices",
                env={"HALFTONE_MAX_VERTICES": "5"})
    run_hostile(tmp_path, scene_text(width=40), "width: must be from 1 to 32", env={"HALFTONE_MAX_SIDE": "32"})
    run_hostile(tmp_path, small, "over the limit of 10 (HALFTONE_MAX_FILE_BYTES)",
                env={"HALFTONE_MAX_FILE_BYTES": "10"})
    run_hostile(tmp_path, scene_text(camera={"eye": [0, 0, 5e6]}), "camera.eye: coordinate 5e+06 is beyond",
                env={"HALFTONE_MAX_COORDINATE": "1e6"})
    # ... and raised, they let through what the defaults refuse
    wide = tmp_path / "wide.json"
    wide.write_text(json.dumps({"width": 70000, "height": 1, "polygons": [{"vertices": TRI}]}))
    r = CliRunner().invoke(main, ["render", str(wide), "-o", str(tmp_path / "wide.png")],
                           env={"HALFTONE_MAX_SIDE": "70000"})
    assert r.exit_code == 0, r.stderr
    bent = tmp_path / "bent.json"
    bent.write_text(scene_text(polygons=[NON_PLANAR]))
    r = CliRunner().invoke(main, ["render", str(bent), "-o", str(tmp_path / "bent.png")],
                           env={"HALFTONE_PLANARITY": "0.1"})
    assert r.exit_code == 0, r.stderr


@pytest.mark.parametrize("name, value, expect", [
    ("HALFTONE_MAX_PIXELS", "lots", "HALFTONE_MAX_PIXELS: expected a whole number, got 'lots'"),
    ("HALFTONE_MAX_VERTICES", "0", "HALFTONE_MAX_VERTICES: must be at least 1, got 0"),
    ("HALFTONE_MAX_SIDE", "100000000", "HALFTONE_MAX_SIDE: at most 16777216 (the kernel's limit)"),
    ("HALFTONE_PLANARITY", "nan", "HALFTONE_PLANARITY: must be a finite number above 0"),
])
def test_bad_limit_variables_are_bad_input(tmp_path, name, value, expect):
    with pytest.raises(LimitError, match=expect.replace("(", r"\(").replace(")", r"\)")):
        current_limits({name: value})
    run_hostile(tmp_path, scene_text(polygons=[{"vertices": TRI}]), expect, env={name: value})


def test_limits_read_from_the_environment_as_from_a_mapping(monkeypatch):
    # current_limits() reads os.environ's own dict (a fast path); every
    # variable, set, unset and blank, must read as the mapping gives it.
    from halftone.limits import ENVIRONMENT, Limits
    values = {"max_side": "4096", "max_pixels": "1_000_000", "max_vertices": " 77 ",
              "max_file_bytes": "", "max_coordinate": "1e50", "planarity": "0.01"}
    for field, name in ENVIRONMENT.items():
        monkeypatch.setenv(name, values[field])
    mapping = {name: values[field] for field, name in ENVIRONMENT.items()}
    assert current_limits() == current_limits(mapping)
    assert current_limits() == Limits(max_side=4096, max_pixels=1_000_000, max_vertices=77,
                                      max_coordinate=1e50, planarity=0.01)
    for name in ENVIRONMENT.values():
        monkeypatch.delenv(name)
    assert current_limits() == Limits()
    monkeypatch.setenv("HALFTONE_MAX_PIXELS", "lots")
    with pytest.raises(LimitError, match="HALFTONE_MAX_PIXELS"):
        current_limits()


def test_planarity_tolerates_rounding_far_from_the_origin():
    # A unit square a billion units away is planar to 1e-7 of its size after
    # rounding; a bow tie with no net area is planar too (Newell's normal cancels).
    far = (np.array([[0, 0, 0], [1, 0, 0.3], [1, 1, 0.7], [0, 1, 0.4]]) + 1e9).tolist()
    bowtie = [[-1, -1, 0], [1, 1, 0.5], [1, -1, 0.5], [-1, 1, 0]]
    s = parse_scene({"polygons": [{"vertices": far}, {"vertices": bowtie}]})
    assert s.n_polygons == 2


def test_non_planar_message_names_polygon_vertex_and_amount():
    with pytest.raises(SceneError) as e:
        parse_scene({"polygons": [{"vertices": TRI}, {"vertices": TRI}, NON_PLANAR]}, "s.json")
    m = re.fullmatch(r"s\.json: polygons\[2\]: not planar: vertex (\d) is ([0-9.]+) off the polygon's plane, "
                     r"([0-9.]+) of its size \(at most 1e-05, HALFTONE_PLANARITY\)", str(e.value))
    assert m, str(e.value)
    # The best plane of this quad: its vertices alternate 0.025 above and below
    # (a least-squares fit, independent of the renderer's).
    v = np.array(NON_PLANAR["vertices"], dtype=float)
    centred = v - v.mean(axis=0)
    normal = np.linalg.svd(centred)[2][-1]
    distance = np.abs(centred @ normal)
    assert float(m.group(2)) == pytest.approx(distance.max(), rel=1e-2)
    assert float(m.group(3)) == pytest.approx(distance.max() / np.sqrt(2.01), rel=1e-1)
    assert distance[int(m.group(1))] == pytest.approx(distance.max(), rel=2e-2)


def test_load_scene_honours_limits_from_the_environment(tmp_path, monkeypatch):
    p = tmp_path / "s.json"
    p.write_text(scene_text(polygons=[{"vertices": TRI}]))
    monkeypatch.setenv("HALFTONE_MAX_FILE_BYTES", str(os.path.getsize(p) - 1))
    with pytest.raises(SceneError, match="over the limit"):
        load_scene(str(p))
    monkeypatch.setenv("HALFTONE_MAX_FILE_BYTES", str(os.path.getsize(p)))
    assert load_scene(str(p)).n_polygons == 1

"""The command line, through click's CliRunner: outputs, --stats keys, errors and exit codes."""
import json

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from halftone import __version__
from halftone.cli import main

SCENE = {
    "width": 40, "height": 30, "background": 0.1,
    "polygons": [
        {"vertices": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], "color": 0.8},
        {"vertices": [[-0.5, -2, -1], [2, 0, 1], [-0.5, 2, -1]], "color": 0.5},
        {"vertices": [[0, 0, 1], [1, 1, 1], [2, 2, 1]]},   # collinear: dropped
    ],
}


@pytest.fixture
def scene_file(tmp_path):
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(SCENE))
    return p


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_render_writes_png_ids_and_stats(scene_file, tmp_path):
    out, ids, stats = tmp_path / "out.png", tmp_path / "ids.npy", tmp_path / "stats.json"
    r = run("render", scene_file, "-o", out, "--ids", ids, "--stats", stats)
    assert r.exit_code == 0, r.output
    img = Image.open(out)
    assert img.size == (40, 30) and img.mode == "L"
    m = np.load(ids)
    assert m.dtype == np.int32 and m.shape == (30, 40)
    assert set(np.unique(m)) == {-1, 0, 1}
    s = json.loads(stats.read_text())
    assert set(s["time_s"]) >= {"parse", "geometry", "kernel", "scan", "encode"}
    assert all(v >= 0 for v in s["time_s"].values())
    assert s["squares_per_level"][0] == 1 and len(s["squares_per_level"]) == 7  # root 64 down to 1
    assert s["classification_tests"] > 0
    assert s["polygons_dropped"] == 1


def test_color_scene_is_rgb_and_size_overrides(scene_file, tmp_path):
    data = json.loads(scene_file.read_text())
    data["polygons"][0]["color"] = [1, 0, 0]
    scene_file.write_text(json.dumps(data))
    out = tmp_path / "out.png"
    r = run("render", scene_file, "-o", out, "--width", 64, "--height", 16)
    assert r.exit_code == 0, r.output
    img = Image.open(out)
    assert img.mode == "RGB" and img.size == (64, 16)


def test_stats_to_stderr(scene_file, tmp_path):
    r = CliRunner().invoke(main, ["render", str(scene_file), "-o", str(tmp_path / "o.png"), "--stats", "-"])
    assert r.exit_code == 0
    assert json.loads(r.stderr)["polygons_dropped"] == 1
    assert r.stdout == ""


def test_same_scene_same_bytes(scene_file, tmp_path):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert run("render", scene_file, "-o", a).exit_code == 0
    assert run("render", scene_file, "-o", b).exit_code == 0
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("method", ["quad", "edge", "scanline"])
def test_anti_aliasing_with_every_method(scene_file, tmp_path, method):
    stats = tmp_path / "stats.json"
    r = run("render", scene_file, "-o", tmp_path / "out.png", "--method", method, "--aa", "exact",
            "--stats", stats)
    assert r.exit_code == 0, r.output
    s = json.loads(stats.read_text())
    assert s["aa"] == "exact" and s["aa_pixels"] > 0 and s["display_file"]["fragments"] > 0
    r = run("render", scene_file, "-o", tmp_path / "bad.png", "--method", method, "--aa", "9")
    assert r.exit_code == 2 and "--aa must be 0 to 8 or 'exact'" in r.output


def test_bad_scene_exit_2_one_line_no_output(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"polygons": [{"vertices": [[0, 0, 0], [1, 0], [0, 1, 0]]}]}))
    out = tmp_path / "out.png"
    out.write_bytes(b"precious")
    r = run("render", bad, "-o", out, "--ids", tmp_path / "ids.npy")
    assert r.exit_code == 2
    assert r.stderr.strip() == f"halftone: error: {bad}: polygons[0].vertices[1]: expected 3 finite numbers, got 2"
    assert "Traceback" not in r.output
    assert out.read_bytes() == b"precious"
    assert not (tmp_path / "ids.npy").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".halftone-")] == []


@pytest.mark.parametrize("content,expect", [
    ('{"width": ', "line 1, column 11: invalid JSON"),
    ("", "line 1, column 1: invalid JSON"),
    ('{"camera": {"eye": [0, 0, 0], "target": [0, 0, 0]}}', "camera.target: is the same point"),
])
def test_bad_files(tmp_path, content, expect):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    r = run("render", bad, "-o", tmp_path / "o.png")
    assert r.exit_code == 2 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_missing_scene_and_unwritable_output(scene_file, tmp_path):
    r = run("render", tmp_path / "missing.json", "-o", tmp_path / "o.png")
    assert r.exit_code == 2 and "missing.json: cannot read: No such file or directory" in r.stderr
    r = run("render", scene_file, "-o", tmp_path / "no" / "such" / "dir.png")
    assert r.exit_code == 2 and "cannot write image" in r.stderr


def test_size_over_the_limit_is_bad_input(scene_file, tmp_path):
    r = run("render", scene_file, "-o", tmp_path / "o.png", "--width", 100000)
    assert r.exit_code == 2 and "width must be from 1 to 65536" in r.stderr


def test_version_and_help():
    r = run("--version")
    assert r.exit_code == 0 and __version__ in r.output
    r = run("--help")
    assert r.exit_code == 0 and "halftone render scenes/cubes.json -o cubes.png" in r.output
    r = run("render", "--help")
    assert r.exit_code == 0 and "--ids" in r.output and "--stats" in r.output and "Examples" in r.output

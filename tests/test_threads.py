"""How many threads a render takes: all the cores for a big scene, one for a small one."""
import json

import numpy as np
from click.testing import CliRunner

from halftone.bench_scenes import mesh_1k
from halftone.cli import main
from halftone.render import (THREADS_MIN_POLYGONS, RenderOptions, automatic_threads,
                             available_cores, render)
from halftone.scene import parse_scene


def test_small_scenes_take_one_thread_and_big_ones_every_core():
    assert automatic_threads(THREADS_MIN_POLYGONS - 1) == 1
    assert automatic_threads(THREADS_MIN_POLYGONS) == min(64, available_cores())


def test_the_automatic_choice_changes_nothing_but_the_time():
    scene = parse_scene(mesh_1k(96, 80))
    auto = render(scene, RenderOptions())
    one = render(scene, RenderOptions(threads=1))
    assert auto.stats["threads"] == automatic_threads(1000) and one.stats["threads"] == 1
    assert np.array_equal(auto.ids, one.ids) and np.array_equal(auto.image, one.image)
    assert np.array_equal(auto.display_file.entries, one.display_file.entries)


def test_threads_option(tmp_path):
    path = tmp_path / "mesh.json"
    path.write_text(json.dumps(mesh_1k(48, 40)))
    runner = CliRunner()
    for value, want in (("auto", automatic_threads(1000)), ("3", 3)):
        stats = tmp_path / f"{value}.json"
        result = runner.invoke(main, ["render", str(path), "-o", str(tmp_path / "m.png"),
                                      "--threads", value, "--stats", str(stats)])
        assert result.exit_code == 0, result.output
        assert json.loads(stats.read_text())["threads"] == want
    for bad in ("0", "65", "many"):
        result = runner.invoke(main, ["render", str(path), "-o", str(tmp_path / "m.png"), "--threads", bad])
        assert result.exit_code == 2
        assert f"--threads: expected a number from 1 to 64 or 'auto', got '{bad}'" in result.output


def test_scenes_side_by_side_share_the_cores(tmp_path):
    for name in ("a", "b"):
        (tmp_path / f"{name}.json").write_text(json.dumps(mesh_1k(48, 40)))
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["render", str(tmp_path / "a.json"), str(tmp_path / "b.json"),
                                       "-o", f"{out}/", "--jobs", "2", "--stats", f"{out}/stats/"])
    assert result.exit_code == 0, result.output
    for name in ("a", "b"):
        stats = json.loads((out / "stats" / f"{name}.json").read_text())
        assert stats["threads"] == max(1, available_cores() // 2)

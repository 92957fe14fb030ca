"""How many threads a render takes: all the cores for a big scene, one for a small one."""
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from halftone.bench_scenes import mesh_1k
from halftone.cli import main
from halftone.bench_scenes import slivers
from halftone.render import (GEOMETRY_THREADS_MIN_POLYGONS, SCAN_THREADS_MIN_PIXELS, SHADE_THREADS_MIN_PIXELS,
                             THREADS_MAX_POLYGONS_PER_PIXEL, geometry_threads,
                             THREADS_MIN_OUTLINE, THREADS_MIN_OUTLINE_SIDES, THREADS_MIN_PIXELS_AA,
                             THREADS_MIN_POLYGONS,
                             THREADS_MIN_POLYGONS_AA, RenderOptions, automatic_threads,
                             available_cores, outline_length, render, scan_threads, shade_threads)
from halftone.scene import load_scene, parse_scene


def kernel_polygons(stats) -> int:
    """The polygons the subdivision got: the scene's less those left out."""
    return stats["polygons"] - stats["polygons_dropped"] - sum(stats["polygons_culled"].values())


def test_small_scenes_take_one_thread_and_big_ones_every_core():
    assert automatic_threads(THREADS_MIN_POLYGONS - 1, 512 * 512) == 1
    assert automatic_threads(THREADS_MIN_POLYGONS, 512 * 512) == min(64, available_cores())


def test_few_polygons_with_long_outlines_take_threads_too():
    cores = min(64, available_cores())
    crowded = THREADS_MIN_OUTLINE_SIDES * 320  # edges as long as 24 sides of a 320 x 320 picture
    assert crowded > THREADS_MIN_OUTLINE
    assert automatic_threads(10, 320 * 320, outline=crowded - 1) == 1
    assert automatic_threads(10, 320 * 320, outline=crowded) == cores
    # long, but not crowded: a few large polygons on a large picture
    assert automatic_threads(10, 1024 * 1024, outline=crowded) == 1
    # crowded, but too short to pay: a small picture
    assert automatic_threads(10, 96 * 72, outline=THREADS_MIN_OUTLINE - 1) == 1
    assert automatic_threads(10, 512 * 512) == 1  # no outline given: by the count alone
    # (nor on a picture of too few tiles to share out)
    assert automatic_threads(10, THREADS_MIN_PIXELS_AA - 1, outline=10 * THREADS_MIN_OUTLINE) == 1
    # (but not so many polygons a pixel that each thread's copy of them costs more)
    assert automatic_threads(200, 100, outline=10 * THREADS_MIN_OUTLINE) == 1
    scene = parse_scene(slivers(160, 120))  # 49 thin triangles, some 9000 pixels of edges
    auto = render(scene, RenderOptions())
    assert auto.stats["threads"] == cores
    one = render(scene, RenderOptions(threads=1))
    assert np.array_equal(auto.ids, one.ids) and np.array_equal(auto.image, one.image)


def test_the_outline_is_the_length_of_every_edge_in_the_picture_closing_edges_too():
    xy = np.array([[0, 0], [3, 0], [3, 4], [10, 10], [11, 10], [11, 11], [10, 11]], dtype=float)
    assert outline_length(xy, np.array([0, 3, 7]), 20, 20) == 3 + 4 + 5 + 4
    assert outline_length(np.zeros((0, 2)), np.array([0]), 20, 20) == 0
    # what lies off the picture counts as far as its border: a huge square
    # round a 20 x 10 picture, as its border
    huge = np.array([[-1e6, -1e6], [1e6, -1e6], [1e6, 1e6], [-1e6, 1e6]])
    assert outline_length(huge, np.array([0, 4]), 20, 10) == 2 * (20 + 10)
    across = np.array([[-50.0, 5.0], [70.0, 5.0], [70.0, 6.0], [-50.0, 6.0]])
    assert outline_length(across, np.array([0, 4]), 20, 10) == 2 * 20 + 2 * 1  # its ends held to the sides


def test_one_large_polygon_across_the_picture_takes_one_thread():
    # a floor reaching far past the picture's sides: its outline there is not work
    floor = {"camera": {"eye": [0, 2, 5], "target": [0, 0, 0]}, "width": 160, "height": 120,
             "polygons": [{"vertices": [[-1e4, 0, -1e4], [1e4, 0, -1e4], [1e4, 0, 1e4], [-1e4, 0, 1e4]]}]}
    assert render(parse_scene(floor), RenderOptions()).stats["threads"] == 1


def test_the_automatic_choice_keeps_within_a_share_of_the_cores():
    scene = parse_scene(mesh_1k(96, 80))
    assert render(scene, RenderOptions(max_threads=1)).stats["threads"] == 1
    assert render(scene, RenderOptions(max_threads=64)).stats["threads"] == min(64, available_cores())
    small = parse_scene(mesh_1k(16, 12))  # many polygons a pixel: one thread, whatever the share
    assert render(small, RenderOptions(max_threads=64)).stats["threads"] == 1


def test_small_pictures_are_scanned_on_one_thread_and_large_ones_on_the_subdivisions():
    assert scan_threads(SCAN_THREADS_MIN_PIXELS - 1, 2) == 1
    assert scan_threads(SCAN_THREADS_MIN_PIXELS, 2) == 2
    assert scan_threads(SCAN_THREADS_MIN_PIXELS, 1) == 1


def test_anti_aliasing_takes_threads_from_fewer_polygons():
    cores = min(64, available_cores())
    for aa in (1, 3, "exact"):
        assert automatic_threads(THREADS_MIN_POLYGONS_AA - 1, 512 * 512, aa=aa) == 1
        assert automatic_threads(THREADS_MIN_POLYGONS_AA, 512 * 512, aa=aa) == cores
    assert automatic_threads(THREADS_MIN_POLYGONS_AA, 512 * 512) == 1  # without, not yet
    # and not on small pictures, whose tiles are too few to share out
    assert automatic_threads(THREADS_MIN_POLYGONS, THREADS_MIN_PIXELS_AA - 1, aa=1) == 1
    assert automatic_threads(THREADS_MIN_POLYGONS, THREADS_MIN_PIXELS_AA, aa=1) == cores


def test_small_pictures_of_many_polygons_take_one_thread():
    many = int(THREADS_MAX_POLYGONS_PER_PIXEL * 160 * 120)
    assert automatic_threads(many, 160 * 120) == 1
    assert automatic_threads(many - 1, 160 * 120) == min(64, available_cores())
    scene = parse_scene(mesh_1k(24, 20))   # about 450 front faces on 480 pixels
    assert render(scene, RenderOptions()).stats["threads"] == 1
    # an anti-aliased edge pixel is work enough for threads
    assert automatic_threads(many, 160 * 120, aa="exact") == min(64, available_cores())


def test_the_automatic_choice_changes_nothing_but_the_time():
    scene = parse_scene(mesh_1k(96, 80))
    auto = render(scene, RenderOptions())
    one = render(scene, RenderOptions(threads=1))
    assert auto.stats["threads"] == automatic_threads(kernel_polygons(auto.stats), 96 * 80)
    assert one.stats["threads"] == 1
    assert np.array_equal(auto.ids, one.ids) and np.array_equal(auto.image, one.image)
    assert np.array_equal(auto.display_file.entries, one.display_file.entries)


def test_threads_option(tmp_path):
    path = tmp_path / "mesh.json"
    path.write_text(json.dumps(mesh_1k(48, 40)))
    runner = CliRunner()
    front = kernel_polygons(render(parse_scene(mesh_1k(48, 40)), RenderOptions()).stats)
    for value, want in (("auto", automatic_threads(front, 48 * 40)), ("3", 3)):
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


@pytest.mark.parametrize("threads_for, minimum", [(shade_threads, SHADE_THREADS_MIN_PIXELS),
                                                  (geometry_threads, GEOMETRY_THREADS_MIN_POLYGONS)])
def test_shading_and_geometry_take_every_core_from_a_size_on(threads_for, minimum):
    # lit shading from a number of pixels, the geometry from a number of polygons
    cores = min(64, available_cores())
    assert threads_for(minimum - 1, RenderOptions()) == 1
    assert threads_for(minimum, RenderOptions()) == cores
    assert threads_for(minimum, RenderOptions(max_threads=1)) == 1
    assert threads_for(10, RenderOptions(threads=3)) == 3  # the render's own, as asked


def test_a_lit_picture_is_the_same_on_any_number_of_threads():
    # Point lights, a highlight, fog and --aa 2 (its fragments shaded too), on
    # a picture large enough that the shading shares its pixels out.
    path = Path(__file__).resolve().parents[1] / "scenes" / "extensions.json"
    scene = load_scene(str(path))
    one = render(scene, RenderOptions(width=200, height=150, threads=1, aa=2))
    for threads in (2, 3):
        many = render(scene, RenderOptions(width=200, height=150, threads=threads, aa=2))
        assert many.image.tobytes() == one.image.tobytes()
        assert many.stats["shading"] == one.stats["shading"]


def test_a_big_mesh_is_the_same_with_its_geometry_on_any_number_of_threads():
    # 30,000 triangles, past the size from which the geometry is shared out;
    # the near plane cuts some (the camera inside the torus's box).
    from halftone.bench_scenes import mesh_n

    data = mesh_n(30000, 96, 72)
    data["camera"] = {**data["camera"], "near": 2.9}
    scene = parse_scene(data)
    assert scene.n_polygons >= GEOMETRY_THREADS_MIN_POLYGONS
    one = render(scene, RenderOptions(threads=1, aa=2))
    assert one.stats["polygons_culled"]["behind_eye"] > 1000
    assert one.stats["polygons_culled"]["hidden_back_faces"] == 0  # (not wholly in front of the eye)
    for threads in (2, 3, 4):
        many = render(scene, RenderOptions(threads=threads, aa=2))
        assert many.image.tobytes() == one.image.tobytes()
        assert many.ids.tobytes() == one.ids.tobytes()
        for part in ("entries", "fragments"):
            assert getattr(many.display_file, part).tobytes() == getattr(one.display_file, part).tobytes()
        for key in ("polygons_dropped", "polygons_culled", "display_file"):
            assert many.stats[key] == one.stats[key]
    far = parse_scene(mesh_n(30000, 96, 72))  # the eye outside: its back faces culled
    one = render(far, RenderOptions(threads=1))
    assert one.stats["polygons_culled"]["hidden_back_faces"] > 10000
    for threads in (2, 3):
        many = render(far, RenderOptions(threads=threads))
        assert many.ids.tobytes() == one.ids.tobytes()
        assert many.stats["polygons_culled"] == one.stats["polygons_culled"]


def test_outline_length_refuses_offsets_that_do_not_fit_the_points():
    xy = np.array([[0, 0], [3, 0], [0, 4]], dtype=float)
    with pytest.raises(ValueError, match="offsets"):
        outline_length(xy, np.array([0, 4]), 20, 20)
    with pytest.raises(ValueError, match="in order"):
        outline_length(xy, np.array([0, 3, 2, 3]), 20, 20)


def _mesh_scene():
    from halftone.bench_scenes import flat_colors, scene
    return parse_scene(flat_colors(scene("mesh_1k", 96, 72)))


def test_renders_from_several_python_threads_at_once_are_each_the_same():
    """The kernel keeps its threads between calls and one call at a time has
    them; the others meanwhile start threads of their own (csrc/memory.c)."""
    from concurrent.futures import ThreadPoolExecutor

    scene = _mesh_scene()
    opts = [RenderOptions(width=96, height=72, method=m, threads=t, mode="flat", aa=aa)
            for m, t, aa in (("quad", 2, 0), ("scanline", 3, 0), ("edge", 4, 2), ("quad", 2, "exact"))]
    alone = [render(scene, o) for o in opts]
    with ThreadPoolExecutor(max_workers=4) as ex:
        together = list(ex.map(lambda o: render(scene, o), opts * 6))
    for i, got in enumerate(together):
        want = alone[i % len(opts)]
        assert np.array_equal(got.ids, want.ids) and np.array_equal(got.image, want.image)


def test_a_forked_child_renders_on_threads_of_its_own():
    """A child forked after renders on threads has none of them: it starts its own."""
    import multiprocessing
    import os

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork here")
    scene = _mesh_scene()
    opts = RenderOptions(width=96, height=72, method="quad", threads=2, mode="flat")
    want = render(scene, opts).ids  # (the parent's threads started)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: render on two threads, say whether it matched, leave at once
        ok = np.array_equal(render(scene, RenderOptions(width=96, height=72, method="quad", threads=3,
                                                        mode="flat")).ids, want)
        os.write(write, b"1" if ok else b"0")
        os._exit(0)
    os.close(write)
    import select
    ready, _, _ = select.select([read], [], [], 60.0)  # (a child waiting on its parent's threads hangs)
    answer = os.read(read, 1) if ready else b""
    os.close(read)
    if not ready:
        os.kill(pid, 9)
    _, status = os.waitpid(pid, 0)
    assert answer == b"1" and status == 0, "the child hung or rendered another picture"

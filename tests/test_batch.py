"""Batch rendering: `halftone render SCENES... -o DIR/`, manifests, streams, --jobs, --keep-going, reports."""
import io
import json
import os

import pytest
from click.testing import CliRunner

from halftone import batch
from halftone.cli import main
from halftone.render import RenderOptions

QUAD = {"vertices": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], "color": 0.8}


def scene(shift=0.0, **extra):
    tri = {"vertices": [[-0.5 + shift, -2, -1], [2, 0, 1], [-0.5, 2, -1]], "color": 0.5}
    return {"width": 40, "height": 30, "background": 0.1, "polygons": [QUAD, tri], **extra}


BAD = {"polygons": [{"vertices": [[0, 0, 0], [1, 0], [0, 1, 0]]}]}
BAD_LINE = "polygons[0].vertices[1]: expected 3 finite numbers, got 2"


@pytest.fixture
def scenes(tmp_path):
    d = tmp_path / "scenes"
    d.mkdir()
    paths = []
    for i in range(4):
        p = d / f"s{i}.json"
        p.write_text(json.dumps(scene(0.2 * i)))
        paths.append(p)
    return paths


def run(*args, input=None):
    return CliRunner().invoke(main, [str(a) for a in args], input=input)


def single(path, tmp_path):
    """The PNG bytes of one scene rendered the one-file way."""
    out = tmp_path / f"single-{os.path.basename(path)}.png"
    assert run("render", path, "-o", out).exit_code == 0
    return out.read_bytes()


def test_folder_output_one_png_per_scene_named_after_it(scenes, tmp_path):
    out = tmp_path / "out"
    r = run("render", *scenes, "-o", f"{out}/", "--jobs", 1)
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == ["s0.png", "s1.png", "s2.png", "s3.png"]
    for p in scenes:
        assert (out / f"{p.stem}.png").read_bytes() == single(p, tmp_path)
    lines = r.stderr.splitlines()
    assert lines[:4] == [f"halftone: rendered {p} -> {out}/{p.stem}.png ({line.rsplit('(', 1)[1]}"
                         for p, line in zip(scenes, lines)]
    assert lines[-1].startswith("halftone: 4 rendered, 0 failed; 4 scenes in ")
    assert r.stdout == ""


def test_parallel_processes_write_the_same_bytes(scenes, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert run("render", *scenes, "-o", a, "--jobs", 1).exit_code == 0
    r = run("render", *scenes, "-o", b, "--jobs", 2)
    assert r.exit_code == 0, r.output
    for p in scenes:
        assert (a / f"{p.stem}.png").read_bytes() == (b / f"{p.stem}.png").read_bytes()
    # Completion order may vary; each scene is reported once.
    assert sorted(line.split()[2] for line in r.stderr.splitlines()[:-1]) == sorted(map(str, scenes))


def test_ids_and_stats_folders(scenes, tmp_path):
    out = tmp_path / "out"
    r = run("render", *scenes[:2], "-o", out, "--ids", f"{tmp_path}/ids/", "--stats", f"{tmp_path}/stats/")
    assert r.exit_code == 0, r.output
    import numpy as np

    ids = np.load(tmp_path / "ids" / "s0.npy")
    assert ids.shape == (30, 40) and ids.dtype == np.int32
    stats = json.loads((tmp_path / "stats" / "s1.json").read_text())
    assert set(stats["time_s"]) >= {"parse", "geometry", "kernel", "scan", "encode"}
    assert {"squares_per_level", "classification_tests", "polygons_dropped"} <= set(stats)


def test_a_file_for_ids_with_several_scenes_is_refused(scenes, tmp_path):
    r = run("render", *scenes, "-o", tmp_path / "out", "--ids", tmp_path / "ids.npy")
    assert r.exit_code == 2 and "--ids" in r.stderr and "give a folder" in r.stderr
    assert not (tmp_path / "out").exists()


def test_names_that_clash_are_refused_before_rendering(tmp_path):
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "x.json").write_text(json.dumps(scene()))
    r = run("render", tmp_path / "a/x.json", tmp_path / "b/x.json", "-o", tmp_path / "out")
    assert r.exit_code == 2
    assert r.stderr.strip() == (f"halftone: error: scenes {tmp_path}/a/x.json and {tmp_path}/b/x.json "
                                f"would both write {tmp_path}/out/x.png")
    assert not (tmp_path / "out").exists()


def test_output_names():
    assert batch.output_name("dir/cubes.json", ".png") == "cubes.png"
    assert batch.output_name("dir/cubes.scene.JSON", ".png") == "cubes.scene.png"
    assert batch.output_name("dir/plain", ".npy") == "plain.npy"


def test_manifest_file_and_standard_input(scenes, tmp_path):
    manifest = tmp_path / "list.txt"
    manifest.write_text(f"# scenes to render\n{scenes[0]}\n\n  {scenes[1]}  \n")
    r = run("render", "--manifest", manifest, "-o", f"{tmp_path}/m/", "-j", 1)
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == ["s0.png", "s1.png"]
    r = run("render", "--manifest", "-", scenes[3], "-o", tmp_path / "n", "-j", 1,
            input="\n".join(map(str, scenes[:2])) + "\n")
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "n").iterdir()) == ["s0.png", "s1.png", "s3.png"]


def test_missing_manifest_and_no_scenes(tmp_path):
    r = run("render", "--manifest", tmp_path / "none.txt", "-o", f"{tmp_path}/o/")
    assert r.exit_code == 2 and "cannot read the manifest" in r.stderr
    r = run("render", "--manifest", "-", "-o", f"{tmp_path}/o/", input="# nothing\n")
    assert r.exit_code == 2 and "no scenes to render" in r.stderr


def test_png_to_standard_output_and_scene_from_standard_input(scenes, tmp_path):
    expect = single(scenes[0], tmp_path)
    r = run("render", scenes[0], "-o", "-")
    assert r.exit_code == 0 and r.stdout_bytes == expect and r.stderr == ""
    r = run("render", "-", "-o", "-", input=scenes[0].read_text())
    assert r.exit_code == 0 and r.stdout_bytes == expect and r.stderr == ""
    r = run("render", "-", "-o", "-", "--stats", "-", input=scenes[0].read_text())
    assert r.stdout_bytes == expect and json.loads(r.stderr)["polygons"] == 2


def test_stream_errors_go_to_standard_error(tmp_path):
    r = run("render", "-", "-o", "-", input=json.dumps(BAD))
    assert r.exit_code == 2 and r.stdout_bytes == b""
    assert r.stderr.strip() == f"halftone: error: <stdin>: {BAD_LINE}"
    r = run("render", "-", "-o", f"{tmp_path}/out/", input="{}")
    assert r.exit_code == 2 and "needs -o FILE.png or -o -" in r.stderr


def test_several_scenes_cannot_go_to_standard_output(scenes):
    r = run("render", *scenes, "-o", "-")
    assert r.exit_code == 2 and "cannot all go to standard output" in r.stderr


@pytest.fixture
def with_bad(scenes, tmp_path):
    bad = tmp_path / "scenes" / "bad.json"
    bad.write_text(json.dumps(BAD))
    return [bad] + scenes


def test_stop_at_the_first_bad_scene(with_bad, tmp_path):
    out = tmp_path / "out"
    (out).mkdir()
    (out / "bad.png").write_bytes(b"precious")
    r = run("render", *with_bad, "-o", out, "-j", 1)
    assert r.exit_code == 2
    lines = r.stderr.splitlines()
    assert lines[0] == f"halftone: error: {with_bad[0]}: {BAD_LINE}"
    assert lines[-1].startswith("halftone: 0 rendered, 1 failed, 4 not rendered (stopped at the first "
                                "failure; --keep-going renders the rest); 5 scenes in ")
    assert sorted(p.name for p in out.iterdir()) == ["bad.png"]
    assert (out / "bad.png").read_bytes() == b"precious"   # no half-written or clobbered output


@pytest.mark.parametrize("jobs", [1, 2])
def test_keep_going_renders_the_rest(with_bad, tmp_path, jobs):
    out = tmp_path / "out"
    r = run("render", *with_bad, "-o", out, "--keep-going", "--jobs", jobs)
    assert r.exit_code == 2
    assert sorted(p.name for p in out.iterdir()) == ["s0.png", "s1.png", "s2.png", "s3.png"]
    errors = [line for line in r.stderr.splitlines() if line.startswith("halftone: error:")]
    assert errors == [f"halftone: error: {with_bad[0]}: {BAD_LINE}"]
    assert r.stderr.splitlines()[-1].startswith("halftone: 4 rendered, 1 failed; 5 scenes in ")
    assert "Traceback" not in r.output


def test_a_missing_scene_is_one_failure(scenes, tmp_path):
    r = run("render", tmp_path / "nope.json", *scenes[:1], "-o", tmp_path / "out", "--keep-going", "-j", 1)
    assert r.exit_code == 2
    assert f"halftone: error: {tmp_path}/nope.json: cannot read: No such file or directory" in r.stderr


def test_unwritable_output_folder(scenes, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = run("render", *scenes, "-o", blocker)
    assert r.exit_code == 2 and "is a file, not a folder" in r.stderr


# --- The library: executors and reports ------------------------------------------

def crash_on_name(path, options, want_ids):
    """A task that kills its worker process on scenes named crash*.json (run in a worker)."""
    if os.path.basename(path).startswith("crash"):
        os._exit(3)
    return batch.render_file(path, options, want_ids)


def test_a_worker_process_that_dies_loses_nothing(scenes, tmp_path):
    crash = tmp_path / "scenes" / "crash.json"
    crash.write_text(json.dumps(scene()))
    paths = scenes[:2] + [crash] + scenes[2:]
    jobs = batch.plan_jobs([str(p) for p in paths], str(tmp_path / "out"))
    executor = batch.ProcessExecutor(2, task=crash_on_name)
    result = batch.run_batch(jobs, RenderOptions(), executor, keep_going=True)
    by_scene = {o.job.scene: o for o in result.outcomes}
    assert len(result.outcomes) == len(paths) == len(by_scene)   # one result per scene
    assert not by_scene[str(crash)].ok and by_scene[str(crash)].failure.code == 1
    assert "worker process died" in by_scene[str(crash)].failure.message
    assert all(by_scene[str(p)].ok for p in scenes)
    assert sorted(os.listdir(tmp_path / "out")) == ["s0.png", "s1.png", "s2.png", "s3.png"]
    assert result.exit_code == 1


def test_internal_failures_exit_1():
    jobs = [batch.Job(scene="a.json", output=None), batch.Job(scene="b.json", output=None)]
    result = batch.BatchResult(outcomes=[batch.Outcome(jobs[0], batch.Failure("x", 1)),
                                         batch.Outcome(jobs[1], batch.Failure("y", 2))])
    assert result.exit_code == 1
    result.outcomes.pop(0)
    assert result.exit_code == 2
    assert batch.BatchResult(outcomes=[batch.Outcome(jobs[0])]).exit_code == 0


def test_plain_report_is_one_line_per_scene():
    stream = io.StringIO()
    rep = batch.Reporter(2, stream=stream, tty=False)
    rep.done(batch.Outcome(batch.Job("a.json", "out/a.png"), seconds=0.5))
    rep.done(batch.Outcome(batch.Job("b.json", "out/b.png"), batch.Failure("b.json: width: must be ...")))
    rep.finish(batch.BatchResult(outcomes=[], seconds=1.0))
    assert stream.getvalue().splitlines() == [
        "halftone: rendered a.json -> out/a.png (0.50 s)",
        "halftone: error: b.json: width: must be ...",
        "halftone: 0 rendered, 0 failed; 0 scenes in 1.00 s",
    ]
    assert "\r" not in stream.getvalue()


def test_terminal_report_draws_a_bar_and_keeps_errors():
    stream = io.StringIO()
    rep = batch.Reporter(4, stream=stream, tty=True)
    rep.done(batch.Outcome(batch.Job("a.json", "out/a.png")))
    rep.done(batch.Outcome(batch.Job("b.json", "out/b.png"), batch.Failure("b.json: bad")))
    text = stream.getvalue()
    assert "\r\x1b[2K[" + "#" * 7 + "-" * 23 + "] 1/4 scenes" in text
    assert "\r\x1b[2Khalftone: error: b.json: bad\n" in text     # the error stays, above the bar
    assert "2/4 scenes, 1 failed" in text
    assert "rendered a.json" not in text                          # successes only move the bar


def test_progress_bar_in_a_real_terminal(scenes, tmp_path):
    """Under a pseudo-terminal the command draws the bar (and plain lines without one)."""
    import pty
    import subprocess
    import sys

    leader, follower = pty.openpty()
    proc = subprocess.run([sys.executable, "-m", "halftone", "render", *map(str, scenes), "-o",
                           str(tmp_path / "tty"), "-j", "1"], stdin=subprocess.DEVNULL,
                          stdout=subprocess.PIPE, stderr=follower, timeout=120)
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(leader)
    text = b"".join(chunks).decode()
    assert proc.returncode == 0
    assert "] 4/4 scenes" in text and "\x1b[2K" in text
    assert "halftone: rendered" not in text
    assert "halftone: 4 rendered, 0 failed; 4 scenes in " in text

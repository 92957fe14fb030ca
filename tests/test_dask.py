"""`--scheduler`: batches on Dask distributed, against a LocalCluster on the loopback interface.

Same names, same bytes, same summary and exit code as `--jobs`; a bad scene is
reported like any other; a worker killed while rendering loses nothing and
writes nothing twice.  Every test is bounded in time.
"""
import functools
import json
import logging
import os
import signal

import sys
from collections import Counter

import distributed  # the test extra installs halftone[dask]: this suite runs, never skips
import pytest
from click.testing import CliRunner

from halftone import batch
from halftone.cli import main
from halftone.render import RenderOptions

pytestmark = pytest.mark.timeout(300)

BAD = {"polygons": [{"vertices": [[0, 0, 0], [1, 0], [0, 1, 0]]}]}


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR) as c:
        assert c.scheduler_address.startswith("tcp://127.0.0.1:")
        yield c


@pytest.fixture
def scenes(tmp_path):
    d = tmp_path / "scenes"
    d.mkdir()
    paths = []
    for i in range(5):
        tri = {"vertices": [[-0.5 + 0.2 * i, -2, -1], [2, 0, 1], [-0.5, 2, -1]], "color": [0.5, 0.2, 0.1 * i]}
        quad = {"vertices": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], "color": 0.8}
        p = d / f"s{i}.json"
        p.write_text(json.dumps({"width": 48, "height": 32, "polygons": [quad, tri]}))
        paths.append(p)
    bad = d / "bad.json"
    bad.write_text(json.dumps(BAD))
    return paths + [bad]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def report(stderr):
    """The per-scene lines without their times, sorted, and the summary without its time."""
    lines = stderr.splitlines()
    per_scene = sorted(line.rsplit(" (", 1)[0] if line.startswith("halftone: rendered") else line
                       for line in lines[:-1])
    return per_scene, lines[-1].rsplit(" in ", 1)[0]


def test_scheduler_matches_jobs_names_bytes_summary_and_exit_code(cluster, scenes, tmp_path):
    local, remote = tmp_path / "local", tmp_path / "remote"
    a = run("render", *scenes, "-o", local, "--jobs", 2, "--keep-going")
    b = run("render", *scenes, "-o", remote, "--scheduler", cluster.scheduler_address, "--keep-going")
    assert a.exit_code == b.exit_code == 2, (a.output, b.output)
    names = sorted(os.listdir(local))
    assert names == sorted(os.listdir(remote)) == [f"s{i}.png" for i in range(5)]
    for name in names:
        assert (local / name).read_bytes() == (remote / name).read_bytes()
    per_scene_a, summary_a = report(a.stderr.replace(str(local), "OUT"))
    per_scene_b, summary_b = report(b.stderr.replace(str(remote), "OUT"))
    assert per_scene_a == per_scene_b
    assert summary_a == summary_b == "halftone: 5 rendered, 1 failed; 6 scenes"
    assert f"halftone: error: {scenes[-1]}: polygons[0].vertices[1]: expected 3 finite numbers, got 2" \
        in b.stderr


def test_scheduler_local_starts_its_own_cluster(scenes, tmp_path):
    r = run("render", *scenes[:2], "-o", tmp_path / "out", "--scheduler", "local", "--jobs", 1)
    assert r.exit_code == 0, r.output
    assert sorted(os.listdir(tmp_path / "out")) == ["s0.png", "s1.png"]
    assert r.stderr.splitlines()[-1].startswith("halftone: 2 rendered, 0 failed; 2 scenes in ")


def test_unreachable_scheduler_is_bad_input():
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(batch.BatchError, match=f"--scheduler tcp://127.0.0.1:{port}: cannot reach the scheduler"):
        batch.DaskExecutor(f"tcp://127.0.0.1:{port}", 1, connect_timeout=2)


def kill_worker_once(marker, scene, options, want_ids, parse_s):
    """Runs on a worker: the first task to get here kills its own worker process
    (SIGKILL, mid-task); every later one renders."""
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return batch.render_parsed(scene, options, want_ids, parse_s)
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)


def test_a_worker_killed_mid_batch_loses_nothing_and_writes_nothing_twice(cluster, scenes, tmp_path, monkeypatch):
    import cloudpickle
    import psutil

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import this test module
    try:
        good = [str(p) for p in scenes[:-1]]
        expected = tmp_path / "expected"
        assert run("render", *good, "-o", expected, "--jobs", 1).exit_code == 0

        writes = Counter()
        real_write = batch.write_atomic

        def counting_write(path, data):
            writes[path] += 1
            real_write(path, data)

        monkeypatch.setattr(batch, "write_atomic", counting_write)
        marker = tmp_path / "killed.pid"
        jobs = batch.plan_jobs(good, str(tmp_path / "out"))
        executor = batch.DaskExecutor(cluster.scheduler_address, 2,
                                      task=functools.partial(kill_worker_once, str(marker)))
        result = batch.run_batch(jobs, RenderOptions(), executor, keep_going=True)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])

    pid = int(marker.read_text())
    assert pid != os.getpid()
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE  # it died
    assert [o.ok for o in result.outcomes] == [True] * len(good), [o.failure for o in result.outcomes]
    assert sorted(o.job.scene for o in result.outcomes) == sorted(good)   # each scene once
    assert result.exit_code == 0 and result.not_rendered == 0
    assert sorted(writes.values()) == [1] * len(good)                     # each file written once
    for p in good:
        name = os.path.basename(p)[:-5] + ".png"
        assert (tmp_path / "out" / name).read_bytes() == (expected / name).read_bytes()

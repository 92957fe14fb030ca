"""How the benchmark repeats a measurement (bench_common.repeat_best), with
the runs' times made up: which runs happen is the point, not how long."""
from __future__ import annotations

import pytest

from halftone import bench_common as bc


@pytest.fixture
def runs_taking(monkeypatch):
    """Make every run take `seconds`; returns the list the runs append to."""
    def setup(seconds):
        calls = []

        def timed(fn):
            calls.append(fn())
            return calls[-1], seconds
        monkeypatch.setattr(bc, "timed", timed)
        return calls
    return setup


def test_short_runs_go_on_until_the_minimum_time(runs_taking):
    calls = runs_taking(1 / 64)  # (sums of it are exact)
    _, best, runs = bc.repeat_best(lambda: 1, repeat=9, budget_s=1.0, min_time_s=0.25)
    assert runs == len(calls) == 16 and best == {"wall": 1 / 64}


def test_runs_stop_at_the_budget_before_the_repeats(runs_taking):
    runs_taking(0.6)
    assert bc.repeat_best(lambda: 1, repeat=9, budget_s=1.0, min_time_s=0.25)[2] == 2


def test_long_runs_are_repeated_as_asked(runs_taking):
    runs_taking(0.05)
    assert bc.repeat_best(lambda: 1, repeat=9, budget_s=1.0, min_time_s=0.25)[2] == 9


def test_runs_of_nothing_stop_at_the_most_runs(runs_taking):
    runs_taking(0.0)
    assert bc.repeat_best(lambda: 1, repeat=9, budget_s=1.0, min_time_s=0.25)[2] == bc.MAX_RUNS


def test_without_a_minimum_time_the_repeats_are_as_before(runs_taking):
    runs_taking(0.001)
    assert bc.repeat_best(lambda: 1, repeat=3)[2] == 3
    assert bc.repeat_best(lambda: 1, repeat=0)[2] == 1

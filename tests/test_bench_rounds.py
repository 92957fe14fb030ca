"""How bench aa keeps a setting's rounds (bench_aa._time_halftone): each
round's times from a made-up worker, so that which round is kept is the
point, not how long a render takes."""
from __future__ import annotations

import argparse

import numpy as np

from halftone import bench_aa


class Worker:
    """Answers each run with the next of `answers`: a wall time, or a failure."""

    def __init__(self, answers):
        self.answers = list(answers)

    def run(self, *args, **kwargs):
        answer = self.answers.pop(0)
        if isinstance(answer, str):
            return answer, "made up"
        image = np.zeros((2, 2, 3))
        return "ok", {"best": {"wall": answer, "kernel": answer / 2, "shade": answer / 4},
                      "runs": 9, "image": image, "first": 2 * answer,
                      "aa_pixels": 1, "fragments": 2, "aa_exact_fallbacks": 0}


def rounds(answers):
    row = {k: None for k in bench_aa.COLUMNS}
    row.update(scene="made up", width=2, height=2)
    args = argparse.Namespace(repeat=9, budget=1.0, timeout=10.0, threads=None, min_time=0.25)
    worker, ref = Worker(answers), np.zeros((2, 2, 3))
    for rnd in range(len(answers)):
        bench_aa._time_halftone(row, worker, "quad", 0, args, ref, rnd)
    return row


def test_the_best_round_is_kept():
    row = rounds([0.003, 0.002, 0.004])
    assert row["status"] == "ok" and row["time_s"] == 0.002 and row["kernel_s"] == 0.001
    assert row["runs"] == 27 and row["first_time_s"] == 0.004


def test_a_later_round_that_fails_leaves_the_earlier_time():
    row = rounds([0.003, "timeout"])
    assert row["status"] == "ok" and row["time_s"] == 0.003 and row["note"] is None


def test_a_first_round_that_fails_is_not_run_again():
    row = rounds(["timeout", 0.001])
    assert row["status"] == "timeout" and row["time_s"] is None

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


class Peer:
    """An outside renderer whose rounds take the next of `answers` (a wall
    time, or an exception to raise)."""

    name = "made up"

    def __init__(self, answers):
        self.answers = list(answers)

    def render(self, state, setting):
        return np.zeros((2, 2, 3))


def peer_rounds(monkeypatch, answers):
    peer = Peer(answers)

    def repeat_best(fn, repeat, budget, min_time_s=0.0):
        answer = peer.answers.pop(0)
        if isinstance(answer, Exception):
            raise answer
        return fn(), {"wall": answer}, 9
    monkeypatch.setattr(bench_aa.bc, "repeat_best", repeat_best)
    row = {k: None for k in bench_aa.COLUMNS}
    args = argparse.Namespace(repeat=9, budget=1.0, min_time=0.25)
    for _ in range(len(answers)):
        bench_aa._time_peer(row, peer, None, "ss1", None, args, np.zeros((2, 2, 3)), "made up")
    return row


def test_a_peer_keeps_its_best_round(monkeypatch):
    row = peer_rounds(monkeypatch, [0.004, 0.001, 0.002])
    assert row["status"] == "ok" and row["time_s"] == 0.001 and row["runs"] == 27


def test_a_peer_round_that_fails_after_one_that_timed_leaves_its_time(monkeypatch):
    row = peer_rounds(monkeypatch, [0.004, RuntimeError("made up")])
    assert row["status"] == "ok" and row["time_s"] == 0.004 and row["note"] is None
    row = peer_rounds(monkeypatch, [RuntimeError("made up"), 0.004])
    assert row["status"] == "skipped" and row["time_s"] is None and "made up" in row["note"]

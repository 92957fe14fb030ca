"""Helpers shared by the benchmarks (:mod:`halftone.bench` and its parts).

Timing (:func:`timed`, :class:`Best`, :func:`repeat_best`), formatting of
numbers and plain-text tables, CSV writing, the optional matplotlib import
for the plots, and a warm-up.  Nothing here depends on the renderer, so the
z-buffer-only run needs none of it.
"""

from __future__ import annotations

import csv
import gc
import math
import os
import statistics
import time
from typing import Callable, Dict, Iterable, List, Optional, Sequence


def timed(fn: Callable[[], object]):
    """Run fn() with the garbage collector out of the way; return
    (result, seconds)."""
    gc.collect()
    was = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
    finally:
        if was:
            gc.enable()
    return out, dt


class Best:
    """Per-key minimum of repeated measurements (best of N)."""

    def __init__(self) -> None:
        self.values: Dict[object, float] = {}

    def add(self, key, value) -> None:
        if value is None:
            return
        v = float(value)
        old = self.values.get(key)
        if old is None or v < old:
            self.values[key] = v

    def get(self, key, default=None):
        return self.values.get(key, default)


#: Runs a setting's repeats go on to, at most, while they took less than
#: their minimum time.
MAX_RUNS = 200


def repeat_best(fn: Callable[[], object], repeat: int,
                budget_s: Optional[float] = None,
                measures: Optional[Callable[[object, float], dict]] = None,
                min_time_s: float = 0.0):
    """Run fn() ``repeat`` times (at least once) and keep the best.

    Each run is :func:`timed`.  ``measures(result, seconds)`` turns a run into
    a dict of named times (default ``{"wall": seconds}``); the minimum of each
    over the runs is returned.  Once the runs so far took ``budget_s``
    seconds of wall time, no further run is started (a slow setting is then
    the best of fewer runs).  While they took less than ``min_time_s``,
    runs go on past ``repeat`` (up to MAX_RUNS): the best of nine runs of a
    millisecond is mostly the machine's noise.  Returns
    ``(last_result, best_dict, runs)``.
    """
    best = Best()
    spent = 0.0
    result = None
    runs = 0
    while True:
        result, dt = timed(fn)
        runs += 1
        spent += dt
        got = {"wall": dt} if measures is None else measures(result, dt)
        for k, v in got.items():
            best.add(k, v)
        if budget_s is not None and spent >= budget_s:
            break
        if runs >= max(1, repeat) and (spent >= min_time_s or runs >= MAX_RUNS):
            break
    return result, dict(best.values), runs


def kernel_scan_s(stats: dict) -> float:
    """kernel + scan seconds of a render's ``stats["time_s"]``."""
    ts = stats.get("time_s", {})
    return float(ts.get("kernel", 0.0)) + float(ts.get("scan", 0.0))


def render_measures(result, wall: float) -> dict:
    """Named times of one :func:`halftone.render.render` run."""
    ts = result.stats.get("time_s", {})
    out = {"wall": wall, "kernel_scan": kernel_scan_s(result.stats)}
    for k in ("geometry", "kernel", "scan", "shade"):
        if k in ts:
            out[k] = float(ts[k])
    return out


# --- formatting -----------------------------------------------------------

def fmt_ms(v) -> str:
    return "n/a" if v is None else f"{v * 1000:.1f}"


def fmt(v, spec="") -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float) and math.isnan(v):
        return "n/a"
    return format(v, spec)


def text_table(head: Sequence[str], body: Iterable[Sequence[str]],
               left=1) -> str:
    """A plain-text table, two spaces between columns: the first ``left``
    columns (an int) or the columns whose indices are in ``left`` (a set;
    negative indices count from the end) left-aligned, the others
    right-aligned."""
    body = [list(map(str, b)) for b in body]
    widths = [max([len(h)] + [len(b[i]) for b in body])
              for i, h in enumerate(head)]
    n = len(head)
    if isinstance(left, int):
        lcols = set(range(left))
    else:
        lcols = {i % n for i in left}

    def line(cells):
        return "  ".join(c.ljust(w) if i in lcols else c.rjust(w)
                         for i, (c, w) in enumerate(zip(cells, widths))
                         ).rstrip()

    out = [line(head), "  ".join("-" * w for w in widths)]
    out.extend(line(b) for b in body)
    return "\n".join(out)


def write_csv(path: str, columns: Sequence[str], rows: Iterable[dict]) -> None:
    """One row per dict; None is written as an empty cell."""
    with open(path, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore")
        wr.writeheader()
        for r in rows:
            wr.writerow({k: ("" if r.get(k) is None else r.get(k))
                         for k in columns})


def write_text(path: str, text: str) -> None:
    with open(path, "w") as f:
        f.write(text)


def ensure_dir(path: str) -> str:
    os.makedirs(path, exist_ok=True)
    return path


def median(values: Iterable[float]) -> Optional[float]:
    vals = [v for v in values if v is not None and not math.isnan(v)]
    return statistics.median(vals) if vals else None


def geomean(values: Iterable[float]) -> Optional[float]:
    vals = [v for v in values if v is not None and v > 0]
    if not vals:
        return None
    return math.exp(sum(math.log(v) for v in vals) / len(vals))


# --- plots ----------------------------------------------------------------

def pyplot(note_prefix: str = "bench"):
    """matplotlib.pyplot with the Agg backend, or None (a note is printed)
    when matplotlib is not installed (``pip install 'halftone[bench]'``)."""
    try:
        import matplotlib
        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except Exception as e:  # ImportError, or a broken installation
        print(f"{note_prefix}: plots skipped: matplotlib is not available "
              f"({type(e).__name__}: {e}); pip install 'halftone[bench]'",
              flush=True)
        return None
    return plt


def progress(msg: str) -> None:
    import sys
    print(f"... {msg}", file=sys.stderr, flush=True)


def warm_up(renderer: bool = True) -> None:
    """One-time costs (library loading, first calls into numpy's loops) are
    not charged to the first scene measured."""
    from . import bench_scenes, zbuffer
    warm = bench_scenes.cubes(64, 64)
    zbuffer.zbuffer_ids(warm)
    if renderer:
        from .render import RenderOptions, render
        from .scene import parse_scene
        render(parse_scene(warm), RenderOptions(width=64, height=64))


def split_csv_arg(text: str) -> List[str]:
    return [s.strip() for s in text.split(",") if s.strip()]


#: Repeats per measurement of each part, the best kept.  The aa part's
#: settings mostly take a few milliseconds, where the best of three is still
#: the machine's noise; its --budget stops the slow ones sooner.
REPEATS = {"core": 3, "methods": 3, "aa": 9}


def as_the_command_line_runs() -> None:
    """Set up this process's memory as ``halftone`` does at its start
    (kernel.keep_freed_memory), so that a benchmark's renders, halftone's and
    the outside renderers' alike, run as they would from the command line."""
    from halftone.kernel import keep_freed_memory

    keep_freed_memory()


def part_main(prog: str, doc: str, add_arguments: Callable, run: Callable,
              argv: Optional[List[str]] = None, repeat: int = 3) -> int:
    """The command line of one bench part run on its own: its arguments, then
    --repeat (default ``repeat``) and --out, then ``run(args)``."""
    import argparse

    ap = argparse.ArgumentParser(prog=prog, description=doc.split("\n\n")[0])
    add_arguments(ap)
    ap.add_argument("--repeat", type=int, default=repeat)
    ap.add_argument("--out", default="bench-out")
    args = ap.parse_args(argv)
    as_the_command_line_runs()
    return run(args)


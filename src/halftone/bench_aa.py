"""Benchmark of run time against error: ``--aa`` and outside renderers.

Usage::

    python -m halftone.bench aa [--width 160 --height 120]
        [--scenes few_large,cubes,interpenetrating,slivers,mesh_1k,mesh_10k,mesh_100k]
        [--settings 0,1,2,3,exact] [--methods edge,quad,scanline]
        [--peers zbuffer,moderngl,matplotlib] [--ref-factor 64]
        [--repeat 9] [--min-time 0.25] [--budget 1] [--timeout 10]
        [--scale-scenes cubes,interpenetrating,slivers,mesh_1k]
        [--scale-sizes 320x240,640x480] [--out DIR]

Every scene is given its own 8-bit colour per polygon and a black
background (:func:`halftone.bench_scenes.flat_colors`) and drawn flat (each
polygon exactly its colour), so the right value of a pixel is the
area-weighted mean of the colours seen in it.

**Reference.**  Computed without the renderer: the numpy z-buffer of
:mod:`halftone.zbuffer` at ``S x S`` samples per pixel (``--ref-factor``,
default 64: a regular grid of sub-pixel centres), box-filtered, in bands so
memory stays bounded (:func:`halftone.zbuffer.supersampled_image`).  Its
error bound: a straight boundary between two colours crossing a pixel is
sampled, in each of the S sample columns it crosses, at the column's
centre line, where the midpoint rule is exact for a line, and rounding to
whole samples costs at most half a sample per column; so the boundary's
coverage is off by at most ``S * (1/2) / S**2 = 1/(2S)`` of the pixel, and
the pixel by at most ``n * dc / (2S)`` for n boundaries of colour jump dc
(<= 1) in it (plus terms of order 1/S**2 at vertices): 1/128 = 2.0 levels
of 255 per boundary at S = 64.  That worst case needs a boundary parallel
to the sample rows or columns (every column off the same way); the scenes
have none, and for a generic slope the column errors are spread over
(-1/2, 1/2) and mostly cancel (about ``sqrt(S/12) / S**2`` = 0.14 levels per
boundary at S = 64).  The run also measures it: the reference at S against
the same at S/2 (the larger of the two errors, which shrink at least as
1/S), printed as ``reference check``.

**Settings.**  halftone: ``render`` with ``method`` edge, quad and scanline and
``aa`` 0, 1, 2, 3 and exact, in a worker process (a run over ``--timeout``
seconds is stopped and reported as timed out).  Outside renderers at their
own settings, in the same run (:mod:`halftone.bench_peers`): the numpy
z-buffer with 1, 4, 16 and 64 samples per pixel, moderngl (MSAA 0/4/8/16;
Mesa's llvmpipe here) and matplotlib's mplot3d (Agg, antialiased off/on).
A peer that is missing or fails is reported as skipped, with the reason.
Times are the best of ``--repeat`` whole pictures, or of more until the
runs took ``--min-time`` seconds (short renders: the best of nine runs of a
millisecond is mostly the machine's noise), fewer once they took
``--budget`` seconds; every renderer alike; a scene's parse is not timed.
All the settings are timed so in ``--rounds`` rounds (every halftone
setting, then every peer's, in turn), each keeping its best round: a burst
of the shared machine's load then spoils one round of a setting, not its
time.
A scene keeps what no view changes (its closed surfaces) from its first
render, as the peers' arrays are made before their timed part, so the
repeats are of a scene rendered before; ``first_time_s`` is one render of
the same scene as new, for what a first render costs.

**Metrics** against the reference, over all pixels: RMS and maximum absolute
error, overall and per channel, and the fraction of pixels with a channel
off by more than 1/255.  Tables show errors in 8-bit levels (x 255).

**Targets.**  (a) for every point (setting) of an outside renderer, does some
halftone setting reach at most its RMS error in less time?  (b) is
``--aa exact`` at least as accurate as 16-sample supersampling (and MSAA 16
where there is one) at no more than its cost?  (c) does the cost of
``--aa N`` grow with the length of the visible edges rather than the image
area: each ``--scale-scenes`` scene at the two ``--scale-sizes`` (4x the
area), comparing the growth of ``aa_pixels`` and of the time (whole render,
and its part over ``--aa 0``) with 4x (edges grow 2x).

Written to ``--out``: ``aa.csv`` (one row per scene and setting),
``aa_scaling.csv``, ``aa_targets.csv``, ``aa.txt`` and
``aa_time_vs_error.png`` (time against RMS error, log-log, one panel per
scene, one line per renderer).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing
import os
import pickle
import sys
import time
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import bench_common as bc
from . import bench_peers, bench_scenes, zbuffer

DEFAULT_SCENES = ("few_large,cubes,interpenetrating,slivers,mesh_1k,"
                  "mesh_10k,mesh_100k")
DEFAULT_SCALE_SCENES = "cubes,interpenetrating,slivers,mesh_1k"
LEVEL = 1.0 / 255.0
SQRT8 = math.sqrt(8.0)     # halfway, in log terms, between 2x and 4x

COLUMNS = [
    "scene", "polygons", "width", "height", "renderer", "setting", "status",
    "time_s", "runs", "kernel_s", "shade_s",
    "rms", "rms_r", "rms_g", "rms_b", "max_abs", "max_r", "max_g", "max_b",
    "frac_over_1_255", "aa_pixels", "fragments", "aa_exact_fallbacks", "first_time_s", "note",
]
SCALE_COLUMNS = [
    "scene", "setting", "size_a", "size_b", "area_ratio",
    "time_a_s", "time_b_s", "time_ratio", "kernel_a_s", "kernel_b_s",
    "kernel_ratio", "aa_extra_a_s", "aa_extra_b_s", "aa_extra_ratio",
    "kernel_extra_a_s", "kernel_extra_b_s", "kernel_extra_ratio",
    "aa_pixels_a", "aa_pixels_b", "aa_pixels_ratio", "edge_like", "note",
]


# --- halftone in a worker process -----------------------------------------

def _aa_value(text):
    return "exact" if str(text) == "exact" else int(text)


def _worker_main(conn):       # pragma: no cover (subprocess)
    from .render import RenderOptions, render
    from .scene import parse_scene
    bc.as_the_command_line_runs()  # a spawned process: nothing of its parent's is set
    try:
        # The scene comes down the pipe, not as the process's arguments,
        # which the process would keep: mesh_100k's dict is a million
        # objects, and the collection before each timed render would walk
        # them all (its caches then cold, the render took 11.3 ms against
        # 8.3 here, where the command line, which drops the JSON, is).
        scene_dict = conn.recv()
        scene = parse_scene(scene_dict, source="<bench aa>")
        del scene_dict
        render(scene, RenderOptions(width=32, height=32, mode="flat"))
        conn.send(("ready", None))
    except Exception as e:
        conn.send(("error", f"{type(e).__name__}: {e}"))
        return
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        method, aa, width, height, repeat, budget, min_time, threads = msg
        try:
            opts = RenderOptions(width=width, height=height, method=method,
                                 aa=aa, mode="flat", threads=threads)
            res, best, runs = bc.repeat_best(
                lambda: render(scene, opts), repeat, budget,
                bc.render_measures, min_time)
            # The repeats render a scene rendered before, which keeps what no
            # view changes (its closed surfaces): one render more of the
            # scene as new (a copy keeps nothing), for what a first costs.
            _, first = bc.timed(lambda: render(dataclasses.replace(scene), opts))
            st = res.stats
            conn.send(("ok", {
                "best": best, "runs": runs, "image": res.image, "first": first,
                "aa_pixels": st.get("aa_pixels"),
                "aa_exact_fallbacks": st.get("aa_exact_fallbacks"),
                "fragments": st.get("display_file", {}).get("fragments"),
            }))
        except Exception as e:
            conn.send(("error", f"{type(e).__name__}: {e}"))


class HalftoneWorker:
    """halftone renders of one scene in a child process, each request
    bounded in time: one that takes too long is stopped (the child is
    killed, by its own handle, and a new one started for the next)."""

    def __init__(self, scene_dict: dict, start_timeout: float = 300.0):
        # Kept pickled, for a worker started again: one object, not the
        # dict's million, for the collections before the peers' timed runs.
        self.scene = pickle.dumps(scene_dict, protocol=pickle.HIGHEST_PROTOCOL)
        self.ctx = multiprocessing.get_context("spawn")
        self.proc = None
        self.conn = None
        self.start_timeout = start_timeout

    def _start(self):
        parent, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker_main, args=(child,), daemon=True)
        self.proc.start()
        child.close()
        self.conn = parent
        parent.send_bytes(self.scene)  # (what send() would send: recv() unpickles it)
        if not self._wait(self.start_timeout):
            self._kill()
            raise RuntimeError("halftone worker did not start")
        kind, info = parent.recv()
        if kind != "ready":
            self._kill()
            raise RuntimeError(f"halftone worker failed: {info}")

    def _wait(self, timeout: float) -> bool:
        """Wait for an answer; False on time-out.  A child that died is
        an error at once, not a time-out."""
        end = time.perf_counter() + timeout
        while True:
            left = end - time.perf_counter()
            if self.conn.poll(max(0.0, min(0.25, left))):
                return True
            if not self.proc.is_alive():
                if self.conn.poll(0):
                    return True
                raise RuntimeError(f"halftone worker died (exit code "
                                   f"{self.proc.exitcode})")
            if left <= 0:
                return False

    def _kill(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.join(10)
        if self.conn is not None:
            self.conn.close()
        self.proc = self.conn = None

    def run(self, method, aa, width, height, repeat, budget, timeout, threads=None, min_time=0.0):
        """("ok", payload) | ("timeout", reason) | ("error", reason); threads
        None: the renderer's automatic choice."""
        try:
            if self.proc is None:
                self._start()
            self.conn.send((method, aa, width, height, repeat, budget, min_time, threads))
            if self._wait(timeout + budget):
                return self.conn.recv()
        except (EOFError, OSError, RuntimeError) as e:
            self._kill()
            return ("error", f"worker: {type(e).__name__}: {e}")
        self._kill()
        return ("timeout", f"no answer in {timeout + budget:g} s: a run "
                           f"takes over about {timeout:g} s (stopped)")

    def close(self):
        if self.proc is not None:
            try:
                self.conn.send(None)
                self.proc.join(10)
            except (OSError, EOFError):
                pass
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join(10)
            self.conn.close()
        self.proc = self.conn = None


# --- metrics --------------------------------------------------------------

def _rgb(img: np.ndarray) -> np.ndarray:
    img = np.asarray(img, dtype=np.float64)
    return np.repeat(img[:, :, None], 3, axis=2) if img.ndim == 2 else img


def error_metrics(img: np.ndarray, ref: np.ndarray) -> dict:
    e = _rgb(img) - ref
    a = np.abs(e)
    sq = (e * e).mean(axis=(0, 1))
    mx = a.max(axis=(0, 1))
    return {
        "rms": float(math.sqrt(sq.mean())),
        "rms_r": float(math.sqrt(sq[0])), "rms_g": float(math.sqrt(sq[1])),
        "rms_b": float(math.sqrt(sq[2])),
        "max_abs": float(mx.max()),
        "max_r": float(mx[0]), "max_g": float(mx[1]), "max_b": float(mx[2]),
        "frac_over_1_255": float(np.mean((a > LEVEL * (1 + 1e-9)).any(axis=2))),
    }


def reference(d: dict, factor: int, colors: np.ndarray) -> np.ndarray:
    zs = zbuffer.prepare(zbuffer.scaled(d, factor))
    return zbuffer.supersampled_image(zs, factor, colors)


# --- one scene ------------------------------------------------------------

def bench_scene(name: str, width: int, height: int, args, peers,
                settings, methods) -> Tuple[List[dict], dict]:
    d = bench_scenes.flat_colors(bench_scenes.scene(name, width, height))
    colors = zbuffer.palette(d)
    npoly = len(d["polygons"])
    S = args.ref_factor
    bc.progress(f"aa {name}: reference {S}x{S} per pixel")
    ref, t_ref = bc.timed(lambda: reference(d, S, colors))
    info = {"scene": name, "polygons": npoly, "ref_s": t_ref}
    if args.ref_check and S >= 4:
        half = reference(d, S // 2, colors)
        m = error_metrics(half, ref)
        info.update(check_rms=m["rms"], check_max=m["max_abs"],
                    check_frac=m["frac_over_1_255"])
        del half
    rows: List[dict] = []

    def row(renderer, setting):
        r = {k: None for k in COLUMNS}
        r.update(scene=name, polygons=npoly, width=width, height=height,
                 renderer=renderer, setting=setting)
        rows.append(r)
        return r

    # The settings are timed in --rounds rounds, each of every halftone
    # setting and then every peer's, and each keeps its best: a burst of the
    # shared machine's load meets one setting's runs in one round, not all.
    halftone_rows = {(m, s): row(f"halftone-{m}", f"aa{s}" if s != "exact" else "exact")
                     for m in methods for s in settings}
    peer_rows = {(p.name, s): row(p.name, s) for p in peers for s in p.settings}
    worker = HalftoneWorker(d)
    states, failed = {}, {}
    try:
        for rnd in range(max(1, args.rounds)):
            for m in methods:
                for s in settings:
                    _time_halftone(halftone_rows[(m, s)], worker, m, s, args, ref, rnd)
            if rnd == 0:
                # Each peer's arrays are made (untimed) before any is timed,
                # and the scene's dict dropped then, as halftone's worker drops
                # it once parsed: the collection before each timed run would
                # walk its million objects.
                for p in peers:
                    if any(not p.setting_skip(s) for s in p.settings):
                        try:
                            states[p.name] = p.prepare(d, colors)
                        except Exception as e:
                            failed[p.name] = f"failed: {type(e).__name__}: {e}"[:300]
                d = None
            for p in peers:
                for s in p.settings:
                    _time_peer(peer_rows[(p.name, s)], p, states.get(p.name), s,
                               p.setting_skip(s) or failed.get(p.name), args, ref, name)
    finally:
        worker.close()
        for p in peers:
            if states.get(p.name) is not None:
                p.release(states[p.name])
    return rows, info


def _keep_best(r: dict, times: dict) -> None:
    """Into row r, the times of one round where its wall time is the best so far."""
    if r["time_s"] is None or times["time_s"] < r["time_s"]:
        r.update(times)


def _time_halftone(r: dict, worker, method: str, setting, args, ref, rnd: int) -> None:
    """One round of halftone's runs of one setting, into row r."""
    if r["status"] not in (None, "ok"):
        return  # (failed or timed out in an earlier round)
    bc.progress(f"aa {r['scene']}: halftone {method} --aa {setting}"
                + (f" (round {rnd + 1})" if rnd else ""))
    kind, got = worker.run(method, _aa_value(setting), r["width"], r["height"],
                           args.repeat, args.budget, args.timeout,
                           threads=args.threads, min_time=args.min_time)
    if kind != "ok":
        if r["status"] is None:  # (a later round's failure leaves an earlier round's time)
            r.update(status=kind, note=got)
        return
    best = got["best"]
    _keep_best(r, {"time_s": best.get("wall"), "kernel_s": best.get("kernel"),
                   "shade_s": best.get("shade")})
    r["runs"] = (r["runs"] or 0) + got["runs"]
    first = got["first"]
    r["first_time_s"] = first if r["first_time_s"] is None else min(r["first_time_s"], first)
    if r["status"] is None:  # (the picture is the same every round)
        r.update(status="ok", aa_pixels=got["aa_pixels"], fragments=got["fragments"],
                 aa_exact_fallbacks=got["aa_exact_fallbacks"])
        r.update(error_metrics(got["image"], ref))


def _time_peer(r: dict, peer, state, setting, why_not, args, ref, name: str) -> None:
    """One round of an outside renderer's runs of one setting, into row r."""
    if why_not or r["status"] not in (None, "ok"):
        if r["status"] is None:
            r.update(status="skipped", note=why_not)
        return
    bc.progress(f"aa {name}: {peer.name} {setting}")
    try:
        if hasattr(peer, "warm"):
            peer.warm(state, setting)
        img, best, runs = bc.repeat_best(
            lambda: peer.render(state, setting), args.repeat, args.budget,
            min_time_s=args.min_time)
    except Exception as e:
        if r["status"] is None:  # (a later round's failure leaves an earlier round's time)
            r.update(status="skipped", note=f"failed: {type(e).__name__}: {e}"[:300])
        return
    _keep_best(r, {"time_s": best["wall"]})
    r["runs"] = (r["runs"] or 0) + runs
    if r["status"] is None:
        r["status"] = "ok"
        r.update(error_metrics(img, ref))


# --- target (c): cost against edge length ----------------------------------

def _size(text: str) -> Tuple[int, int]:
    w, _, h = text.lower().partition("x")
    return int(w), int(h or w)


def bench_scaling(args, settings) -> List[dict]:
    sizes = [_size(s) for s in bc.split_csv_arg(args.scale_sizes)]
    if len(sizes) != 2:
        raise SystemExit("bench aa: --scale-sizes needs two sizes")
    (wa, ha), (wb, hb) = sizes
    out = []
    for name in bc.split_csv_arg(args.scale_scenes):
        d = bench_scenes.flat_colors(bench_scenes.scene(name, wa, ha))
        worker = HalftoneWorker(d)
        got: Dict[Tuple[str, int], dict] = {}
        try:
            for s in ["0"] + [s for s in settings if s != "0"]:
                for (w, h) in sizes:
                    bc.progress(f"aa scaling {name} {w}x{h} --aa {s}")
                    kind, res = worker.run(args.scale_method, _aa_value(s),
                                           w, h, args.scale_repeat,
                                           1.5 * args.budget, args.timeout,
                                           threads=1)  # the work, not its spread
                    got[(s, w)] = {"kind": kind, "res": res}
        finally:
            worker.close()
        for s in settings:
            if s == "0":
                continue
            r = {k: None for k in SCALE_COLUMNS}
            r.update(scene=name, setting=f"aa{s}" if s != "exact" else "exact",
                     size_a=f"{wa}x{ha}", size_b=f"{wb}x{hb}",
                     area_ratio=(wb * hb) / (wa * ha))
            a, b = got[(s, wa)], got[(s, wb)]
            a0, b0 = got[("0", wa)], got[("0", wb)]
            if a["kind"] != "ok" or b["kind"] != "ok":
                r["note"] = "; ".join(str(x["res"]) for x in (a, b)
                                      if x["kind"] != "ok")
                out.append(r)
                continue
            A, B = a["res"], b["res"]
            r.update(time_a_s=A["best"]["wall"], time_b_s=B["best"]["wall"],
                     kernel_a_s=A["best"].get("kernel"),
                     kernel_b_s=B["best"].get("kernel"),
                     aa_pixels_a=A["aa_pixels"], aa_pixels_b=B["aa_pixels"])
            r["time_ratio"] = r["time_b_s"] / r["time_a_s"]
            if r["kernel_a_s"]:
                r["kernel_ratio"] = r["kernel_b_s"] / r["kernel_a_s"]
            if A["aa_pixels"]:
                r["aa_pixels_ratio"] = B["aa_pixels"] / A["aa_pixels"]
            if a0["kind"] == "ok" and b0["kind"] == "ok":
                A0, B0 = a0["res"]["best"], b0["res"]["best"]
                # the cost of --aa N: what it adds to the --aa 0 render,
                # whole (kernel + compositing) and in the kernel alone
                for key, ta, tb in (
                        ("aa_extra", r["time_a_s"] - A0["wall"],
                         r["time_b_s"] - B0["wall"]),
                        ("kernel_extra",
                         (r["kernel_a_s"] or 0) - A0.get("kernel", 0),
                         (r["kernel_b_s"] or 0) - B0.get("kernel", 0))):
                    r[f"{key}_a_s"], r[f"{key}_b_s"] = ta, tb
                    if ta > 0 and tb > 0:
                        r[f"{key}_ratio"] = tb / ta
            lin = math.sqrt(r["area_ratio"])          # edge length growth
            lim = lin * math.sqrt(lin)                # halfway (log) to area
            checks = [r["aa_pixels_ratio"], r["kernel_extra_ratio"],
                      r["aa_extra_ratio"]]
            r["edge_like"] = all(c is not None and c < lim for c in checks)
            if r["aa_extra_ratio"] is None or r["kernel_extra_ratio"] is None:
                r["note"] = "extra time over --aa 0 too small to measure"
            out.append(r)
    return out


# --- targets ----------------------------------------------------------------

def _ok(r):
    return r["status"] == "ok" and r["rms"] is not None


def target_a(rows: List[dict], metric: str = "rms") -> Tuple[List[dict], str]:
    """Each outside point against the fastest halftone point at most as far
    off (``metric``)."""
    out = []
    for sc in dict.fromkeys(r["scene"] for r in rows):
        mine = [r for r in rows if r["scene"] == sc and _ok(r)
                and r["renderer"].startswith("halftone")]
        for p in rows:
            if p["scene"] != sc or not _ok(p) or \
                    p["renderer"].startswith("halftone"):
                continue
            cand = [h for h in mine if h[metric] <= p[metric]]
            res = {"target": f"a/{metric}", "scene": sc,
                   "peer": f"{p['renderer']} {p['setting']}",
                   "peer_error": p[metric], "peer_time_s": p["time_s"]}
            if not cand:
                res.update(halftone=None, halftone_error=None,
                           halftone_time_s=None, outcome="not reached",
                           ok=False)
            else:
                h = min(cand, key=lambda h: h["time_s"])
                res.update(halftone=f"{h['renderer'][9:]} {h['setting']}",
                           halftone_error=h[metric], halftone_time_s=h["time_s"],
                           outcome="faster" if h["time_s"] < p["time_s"]
                           else "slower", ok=h["time_s"] < p["time_s"])
                res["speedup"] = p["time_s"] / h["time_s"]
            out.append(res)
    n = len(out)
    k = sum(1 for r in out if r["ok"])
    nr = sum(1 for r in out if r["outcome"] == "not reached")
    summary = (f"TARGET (a) [{metric}]: halftone reaches the error of {k} of "
               f"{n} outside points in less time ({n - k - nr} slower, "
               f"{nr} errors not reached): "
               + ("MET" if n and k == n else "NOT MET"))
    return out, summary


def same_samples_text(rows: List[dict], methods) -> str:
    """--aa N against 4**N-sample supersampling: same sample points?"""
    pairs = {"aa1": "ss4", "aa2": "ss16", "aa3": "ss64"}
    same = total = 0
    for sc in dict.fromkeys(r["scene"] for r in rows):
        for m in methods:
            for a, z in pairs.items():
                h = next((r for r in rows if r["scene"] == sc and r[
                    "renderer"] == f"halftone-{m}" and r["setting"] == a), None)
                p = next((r for r in rows if r["scene"] == sc and r[
                    "renderer"] == "zbuffer" and r["setting"] == z), None)
                if h and p and _ok(h) and _ok(p):
                    total += 1
                    if abs(h["rms"] - p["rms"]) <= 1e-3 * p["rms"] + 1e-9 \
                            and abs(h["max_abs"] - p["max_abs"]) <= \
                            1e-3 * p["max_abs"] + 1e-9:
                        same += 1
    if not total:
        return ""
    return (f"note: --aa N and the z-buffer with 2^N x 2^N samples have the "
            f"same RMS and max error (within 0.1%) in {same} of {total} pairs: --aa N counts "
            f"the same sub-pixel centres (in complex pixels only), so it is "
            f"the same picture at a different cost.")


def target_b(rows: List[dict], methods) -> Tuple[List[dict], str]:
    out = []
    peers16 = (("zbuffer", "ss16"), ("moderngl", "msaa16"))
    for sc in dict.fromkeys(r["scene"] for r in rows):
        for m in methods:
            ex = next((r for r in rows if r["scene"] == sc
                       and r["renderer"] == f"halftone-{m}"
                       and r["setting"] == "exact"), None)
            for pn, ps in peers16:
                p = next((r for r in rows if r["scene"] == sc
                          and r["renderer"] == pn and r["setting"] == ps), None)
                if p is None or not _ok(p):
                    continue
                res = {"target": "b", "scene": sc, "peer": f"{pn} {ps}",
                       "halftone": f"{m} exact", "peer_error": p["rms"],
                       "peer_time_s": p["time_s"]}
                if ex is None or not _ok(ex):
                    res.update(outcome=(ex or {}).get("status") or "missing",
                               ok=False,
                               note=(ex or {}).get("note"))
                    out.append(res)
                    continue
                acc = ex["rms"] <= p["rms"] and ex["max_abs"] <= p["max_abs"]
                cheap = ex["time_s"] <= p["time_s"]
                res.update(halftone_error=ex["rms"],
                           halftone_time_s=ex["time_s"],
                           accurate=acc, cheaper=cheap, ok=acc and cheap,
                           speedup=p["time_s"] / ex["time_s"],
                           outcome=("as accurate" if acc else "LESS accurate")
                           + ", " + ("no dearer" if cheap else "DEARER"))
                out.append(res)
    n = len(out)
    k = sum(1 for r in out if r["ok"])
    acc = sum(1 for r in out if r.get("accurate"))
    cheap = sum(1 for r in out if r.get("cheaper"))
    summary = (f"TARGET (b): --aa exact is at least as accurate (RMS and max) "
               f"as 16-sample supersampling in {acc} of {n} comparisons, no "
               f"dearer in {cheap}, both in {k}: "
               + ("MET" if n and k == n else "NOT MET"))
    return out, summary


def target_c(scale: List[dict]) -> str:
    if not scale:
        return "TARGET (c): not measured"
    k = sum(1 for r in scale if r["edge_like"])
    n = len(scale)
    area = scale[0]["area_ratio"]
    lim = math.sqrt(area) ** 1.5

    def med(key):
        return bc.median([r[key] for r in scale if r[key]])

    meds = {key: med(key) for key in ("aa_pixels_ratio", "aa_extra_ratio",
                                      "kernel_extra_ratio", "time_ratio")}
    met = all(meds[key] is not None and meds[key] < lim
              for key in ("aa_pixels_ratio", "aa_extra_ratio",
                          "kernel_extra_ratio"))
    f = {key: bc.fmt(v, ".2f") for key, v in meds.items()}
    return (f"TARGET (c): at {area:g}x the area (edges {math.sqrt(area):g}x "
            f"longer), medians over {n} scene/setting pairs: aa_pixels grow "
            f"{f['aa_pixels_ratio']}x, the time --aa N adds over --aa 0 "
            f"{f['aa_extra_ratio']}x (in the kernel "
            f"{f['kernel_extra_ratio']}x), the whole render "
            f"{f['time_ratio']}x.  Edge-like means under {lim:.2f}x (halfway "
            f"from {math.sqrt(area):g}x to {area:g}x in log terms): the three "
            f"medians {'are' if met else 'are NOT all'}; {k} of {n} pairs "
            f"have all three under: " + ("MET" if met else "NOT MET"))


# --- text -------------------------------------------------------------------

def _lv(v, spec=".3f"):
    return "n/a" if v is None else format(v * 255.0, spec)


def results_table(rows: List[dict]) -> str:
    head = ["scene", "renderer", "setting", "time ms", "first ms", "runs", "rms",
            "rms r/g/b", "max", "frac>1/255", "aa_pixels", "fallbacks",
            "status"]
    body = []
    for r in rows:
        if r["status"] != "ok":
            body.append([r["scene"], r["renderer"], r["setting"]]
                        + ["-"] * 9 + [f"{r['status']}: {r['note']}"])
            continue
        body.append([
            r["scene"], r["renderer"], r["setting"], bc.fmt_ms(r["time_s"]),
            bc.fmt_ms(r.get("first_time_s")), str(r["runs"]), _lv(r["rms"]),
            "/".join(_lv(r[k], ".2f") for k in ("rms_r", "rms_g", "rms_b")),
            _lv(r["max_abs"], ".1f"), bc.fmt(r["frac_over_1_255"], ".4f"),
            bc.fmt(r["aa_pixels"]), bc.fmt(r["aa_exact_fallbacks"]), "ok"])
    return bc.text_table(head, body, left={0, 1, 2, -1})


def targets_table(res: List[dict]) -> str:
    head = ["scene", "outside point", "its rms", "its ms", "halftone",
            "rms", "ms", "speedup", "outcome"]
    body = []
    for r in res:
        body.append([r["scene"], r["peer"], _lv(r["peer_error"]),
                     bc.fmt_ms(r["peer_time_s"]), r.get("halftone") or "-",
                     _lv(r.get("halftone_error")),
                     bc.fmt_ms(r.get("halftone_time_s")),
                     bc.fmt(r.get("speedup"), ".2f"), r["outcome"]])
    return bc.text_table(head, body, left={0, 1, 4, -1})


def scaling_table(scale: List[dict]) -> str:
    head = ["scene", "setting", "sizes", "aa_pix a", "aa_pix b", "pix x",
            "time ms a", "time ms b", "time x", "extra ms a", "extra ms b",
            "extra x", "k extra ms a", "k extra ms b", "k extra x",
            "edge-like"]
    body = []
    for r in scale:
        body.append([
            r["scene"], r["setting"], f"{r['size_a']}->{r['size_b']}",
            bc.fmt(r["aa_pixels_a"]), bc.fmt(r["aa_pixels_b"]),
            bc.fmt(r["aa_pixels_ratio"], ".2f"), bc.fmt_ms(r["time_a_s"]),
            bc.fmt_ms(r["time_b_s"]), bc.fmt(r["time_ratio"], ".2f"),
            bc.fmt_ms(r["aa_extra_a_s"]), bc.fmt_ms(r["aa_extra_b_s"]),
            bc.fmt(r["aa_extra_ratio"], ".2f"),
            bc.fmt_ms(r["kernel_extra_a_s"]), bc.fmt_ms(r["kernel_extra_b_s"]),
            bc.fmt(r["kernel_extra_ratio"], ".2f"),
            ("yes" if r["edge_like"] else "no") if r["note"] is None
            else f"no ({r['note']})"])
    return bc.text_table(head, body, left={0, 1, 2, -1})


def reference_text(infos: List[dict], S: int) -> str:
    lines = [
        f"reference: numpy z-buffer, {S}x{S} samples per pixel (regular grid "
        f"of sub-pixel centres), box filter; bound per boundary crossing a "
        f"pixel: 1/(2S) = {_lv(1 / (2 * S), '.2f')} levels worst case "
        f"(boundary parallel to the sample grid), about "
        f"sqrt(S/12)/S^2 = {_lv(math.sqrt(S / 12) / S ** 2, '.2f')} levels "
        f"for a generic slope.",
        f"reference check, S={S} against S={S // 2} (levels of 255): about "
        f"the error of the S={S // 2} one, which is at least that of S={S}:",
    ]
    head = ["scene", "polygons", "ref s", "check rms", "check max",
            "check frac>1/255"]
    body = [[i["scene"], str(i["polygons"]), f"{i['ref_s']:.2f}",
             _lv(i.get("check_rms"), ".4f"), _lv(i.get("check_max"), ".2f"),
             bc.fmt(i.get("check_frac"), ".5f")] for i in infos]
    return "\n".join(lines) + "\n" + bc.text_table(head, body)


def plot(rows: List[dict], out: str) -> Optional[str]:
    plt = bc.pyplot("bench aa")
    if plt is None:
        return None
    from matplotlib.ticker import NullFormatter
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    ncol = min(4, len(scenes)) or 1
    nrow = (len(scenes) + ncol - 1) // ncol or 1
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.4 * ncol, 3.8 * nrow),
                             squeeze=False)
    style = {"halftone-edge": ("tab:orange", "o-"),
             "halftone-quad": ("tab:red", "s-"),
             "halftone-scanline": ("tab:brown", "P-"),
             "zbuffer": ("tab:blue", "^-"), "moderngl": ("tab:green", "D-"),
             "matplotlib": ("tab:purple", "v-")}
    floor = 1e-3   # levels: exact answers are drawn here
    for ax, sc in zip(axes.flat, scenes):
        for rend in dict.fromkeys(r["renderer"] for r in rows):
            rs = [r for r in rows if r["scene"] == sc
                  and r["renderer"] == rend and _ok(r)]
            if not rs:
                continue
            c, mk = style.get(rend, ("gray", "x-"))
            xs = [max(r["rms"] * 255, floor) for r in rs]
            ys = [r["time_s"] * 1000 for r in rs]
            ax.plot(xs, ys, mk, color=c, label=rend, ms=4, lw=1)
            for x, y, r in zip(xs, ys, rs):
                ax.annotate(r["setting"], (x, y), fontsize=6,
                            xytext=(2, 2), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        npoly = next((r["polygons"] for r in rows if r["scene"] == sc), "?")
        gone = sorted({f"{r['renderer'][9:]} {r['setting']}" for r in rows
                       if r["scene"] == sc and r["status"] == "timeout"})
        ax.set_title(f"{sc} ({npoly} polygons)"
                     + (f"\ntimed out: {', '.join(gone)}" if gone else ""),
                     fontsize=9)
        ax.set_xlabel("RMS error, levels of 255")
        ax.set_ylabel("time, ms")
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(scenes):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    w, h = rows[0]["width"], rows[0]["height"]
    fig.suptitle(f"time against error at {w}x{h}, flat colours "
                 f"(lower left is better)")
    fig.tight_layout()
    p = os.path.join(out, "aa_time_vs_error.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--height", type=int, default=120)
    ap.add_argument("--scenes", default=DEFAULT_SCENES)
    ap.add_argument("--settings", default="0,1,2,3,exact",
                    help="halftone --aa settings (default 0,1,2,3,exact)")
    ap.add_argument("--methods", default="edge,quad,scanline")
    ap.add_argument("--threads", type=int, default=None,
                    help="halftone's threads (default: its automatic choice, as a user "
                         "gets it; the outside renderers use theirs)")
    ap.add_argument("--peers", default="zbuffer,moderngl,matplotlib",
                    help="outside renderers (default all three; '' for none)")
    ap.add_argument("--ref-factor", type=int, default=64,
                    help="reference samples per pixel side (default 64)")
    ap.add_argument("--no-ref-check", dest="ref_check", action="store_false",
                    help="skip comparing the reference with one at half "
                         "the factor")
    ap.add_argument("--budget", type=float, default=1.0,
                    help="seconds of runs after which a setting stops "
                         "repeating (default 1)")
    ap.add_argument("--min-time", type=float, default=0.25,
                    help="seconds a setting's runs go on for at least, past "
                         "--repeat, every renderer alike (default 0.25; at "
                         f"most {bc.MAX_RUNS} runs, and --budget stops them first)")
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds of every renderer's settings in turn, each setting "
                         "keeping its best (default 2)")
    ap.add_argument("--timeout", type=float, default=10.0,
                    help="stop a halftone run after this many seconds "
                         "(default 10)")
    ap.add_argument("--scale-scenes", default=DEFAULT_SCALE_SCENES,
                    help="scenes of target (c) ('' to skip it)")
    ap.add_argument("--scale-sizes", default="320x240,640x480")
    ap.add_argument("--scale-method", default="edge")
    ap.add_argument("--scale-repeat", type=int, default=15,
                    help="repeats of target (c)'s renders (default 15: "
                         "they are short, and the ratios are of differences)")


def run(args) -> int:
    names = bc.split_csv_arg(args.scenes)
    for n in names + bc.split_csv_arg(args.scale_scenes):
        if not bench_scenes.known(n):
            raise SystemExit(f"bench aa: unknown scene {n!r}")
    settings = bc.split_csv_arg(args.settings)
    for s in settings:
        _aa_value(s)
    methods = bc.split_csv_arg(args.methods)
    out = bc.ensure_dir(args.out)

    t_all = time.perf_counter()
    bc.warm_up(renderer=False)
    peers = bench_peers.all_peers(bc.split_csv_arg(args.peers))
    rows: List[dict] = []
    infos: List[dict] = []
    try:
        for n in names:
            r, info = bench_scene(n, args.width, args.height, args, peers,
                                  settings, methods)
            rows.extend(r)
            infos.append(info)
    finally:
        for p in peers:
            p.close()
    scale = bench_scaling(args, settings) if bc.split_csv_arg(
        args.scale_scenes) else []
    elapsed = time.perf_counter() - t_all

    ta, sa = target_a(rows, "rms")
    ta_max, sa_max = target_a(rows, "max_abs")
    tb, sb = target_b(rows, methods)
    sc = target_c(scale)
    peer_notes = []
    for p in peers:
        if p.unavailable:
            peer_notes.append(f"  {p.name}: skipped: {p.unavailable}")
        else:
            extra = getattr(p, "renderer", None)
            if extra and "llvmpipe" in extra:
                extra += (f"; its own threads: LP_NUM_THREADS="
                          f"{os.environ.get('LP_NUM_THREADS', 'unset (one per core)')}")
            peer_notes.append(f"  {p.name}: ok" + (f" ({extra})" if extra
                                                  else ""))
    peer_notes.append(f"  halftone: {'automatic threads' if args.threads is None else args.threads} "
                      f"(target (c): 1 thread); {os.cpu_count()} cores here")
    text = "\n\n".join([
        f"halftone bench aa: {args.width}x{args.height}, flat colours, "
        f"whole-picture time, best of {args.repeat} runs or more, until they "
        f"took {args.min_time:g} s (at most {bc.MAX_RUNS}; fewer once they took "
        f"{args.budget:g} s), in each of {max(1, args.rounds)} rounds of every setting; "
        f"errors in levels of 255 against the reference",
        reference_text(infos, args.ref_factor),
        "outside renderers:\n" + "\n".join(peer_notes),
        results_table(rows),
        same_samples_text(rows, methods),
        "(a) each outside point against the fastest halftone setting at most "
        "as far off (RMS):",
        targets_table(ta),
        sa,
        sa_max + "  (the same on the maximum error)",
        "(b) --aa exact against 16-sample supersampling:",
        targets_table(tb),
        sb,
        f"(c) cost of --aa against image area, method "
        f"{args.scale_method}, best of {args.scale_repeat}:",
        scaling_table(scale),
        sc,
        f"bench aa wall time {elapsed:.1f} s",
    ]) + "\n"
    print(text, end="")
    bc.write_text(os.path.join(out, "aa.txt"), text)
    bc.write_csv(os.path.join(out, "aa.csv"), COLUMNS, rows)
    bc.write_csv(os.path.join(out, "aa_scaling.csv"), SCALE_COLUMNS, scale)
    tcols = ["target", "scene", "peer", "peer_error", "peer_time_s",
             "halftone", "halftone_error", "halftone_time_s", "speedup",
             "accurate", "cheaper", "outcome", "ok", "note"]
    bc.write_csv(os.path.join(out, "aa_targets.csv"), tcols,
                 ta + ta_max + tb)
    p = plot(rows, out)
    if p:
        print(f"wrote {p}")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    return bc.part_main("halftone bench aa", __doc__, add_arguments, run, argv, repeat=bc.REPEATS["aa"])


if __name__ == "__main__":
    sys.exit(main())

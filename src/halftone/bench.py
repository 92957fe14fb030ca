"""Benchmarks of halftone: ``python -m halftone.bench [PART] [options]``.

Parts, each of which runs alone (``halftone bench PART --help`` lists its
options); with no part, all three run, one after the other, writing into
the same ``--out`` folder (default ``bench-out/``):

``core``     the renderer against a vectorised numpy z-buffer (below);
``methods``  the three decision procedures with and without each of the
             inherited-information devices (:mod:`halftone.bench_methods`);
``aa``       run time against error of ``--aa`` and of outside renderers
             (:mod:`halftone.bench_aa`).
``all``      the three (the default); ``--quick`` makes each small.

Plots need matplotlib (``pip install 'halftone[bench]'``; ``make bench``
installs it); without it they are skipped with a note.

The core benchmark::

    python -m halftone.bench core [--sizes 512,2048] [--repeat 3] [--out DIR]
                                  [--scenes few_large,cubes,...] [--zbuffer-only]

(``python -m halftone.bench --sizes ...``, with core options and no part,
still runs the core benchmark alone.)

Every scene of :func:`halftone.bench_scenes.suite` is rendered at each size
(square images), and ``mesh_100k`` also at 1024x1024.  For each scene and
size, the best of ``--repeat`` runs is kept; the renderer and the z-buffer
are run alternately in the same process so both see the same machine load.

Reported per scene and size:

* the renderer's phase times ``geometry``, ``kernel``, ``scan`` (from
  ``result.stats["time_s"]``), the squares it visited
  (``sum(stats["squares_per_level"])``) and its ``classification_tests``;
* the z-buffer time (transform + rasterise + resolve, the dict-to-array
  parse excluded; see :mod:`halftone.zbuffer`);
* ``ratio`` = (kernel + scan) / z-buffer, both best-of-N from this run;
* ``agree`` = fraction of pixels whose ids equal the z-buffer's,
  ``mismatch`` = number of pixels that differ, and
  ``mis_int`` = how many of those are *not* next to an edge
  in the z-buffer's map (3x3 neighbourhood all one id): those are worth a
  look, the others are edge pixels that may go either way.

Then three targets: few_large kernel time 2048 vs 512 (well under 16x),
mesh_100k kernel + scan at 1024x1024 (< 0.25 s), and ``load_scene`` of
mesh_100k as a JSON file vs ``json.load`` of the same file (<= 1.5x).

The table is printed and written to ``--out`` (default ``bench-out/``) as
``bench.txt``, ``bench.csv`` (one row per scene and size) and
``summary.csv`` (the targets).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from typing import Dict, List, Optional

import numpy as np

from . import bench_common as bc
from . import bench_scenes, zbuffer

EXTRA = [("mesh_100k", 1024)]
TARGET_FEW_LARGE_KERNEL_RATIO = 16.0     # "well under" this
TARGET_MESH100K_1024_S = 0.25
TARGET_LOAD_RATIO = 1.5

COLUMNS = [
    "scene", "width", "height", "polygons",
    "geometry_s", "kernel_s", "scan_s", "squares", "classification_tests",
    "zbuffer_s", "zb_transform_s", "zb_setup_s", "zb_raster_s",
    "zb_resolve_s", "ratio", "threads", "kernel_1t_s", "scan_1t_s", "ratio_1t",
    "agree", "mismatch", "mis_int", "peak_mib", "bound_mib",
]


_timed = bc.timed
_fmt_ms = bc.fmt_ms
_fmt = bc.fmt


def _interior_mismatches(ids: np.ndarray, ref: np.ndarray) -> int:
    """Differing pixels whose 3x3 neighbourhood in ``ref`` is one id."""
    diff = ids != ref
    if not diff.any():
        return 0
    H, W = ref.shape
    p = np.pad(ref, 1, mode="edge")
    uniform = np.ones_like(diff)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            uniform &= p[dy:dy + H, dx:dx + W] == ref
    return int((diff & uniform).sum())


def bench_one(name: str, size: int, repeat: int, renderer) -> dict:
    """Benchmark one scene at one size; returns one table row."""
    scene = bench_scenes.SCENES[name](size, size)
    zs = zbuffer.prepare(scene)
    row: Dict[str, object] = {c: None for c in COLUMNS}
    row.update(scene=name, width=size, height=size,
               polygons=len(scene["polygons"]))

    hscene = None
    if renderer is not None:
        parse_scene, render, RenderOptions = renderer
        hscene = parse_scene(scene, source=f"<bench {name}>")
        opts = RenderOptions(width=size, height=size)   # threads as a user gets them
        opts_1t = RenderOptions(width=size, height=size, threads=1)

    best_zb = None
    best_h: Dict[str, float] = {}
    best_ks = best_ks_1t = None
    best_1t: Dict[str, float] = {}
    result = None
    zb_ids = None
    for _ in range(repeat):
        if hscene is not None:
            result, _ = _timed(lambda: render(hscene, opts))
            ts = result.stats.get("time_s", {})
            for k in ("geometry", "kernel", "scan"):
                if k in ts:
                    best_h[k] = min(best_h.get(k, math.inf), float(ts[k]))
            ks = float(ts.get("kernel", 0.0)) + float(ts.get("scan", 0.0))
            best_ks = ks if best_ks is None else min(best_ks, ks)
            one, _ = _timed(lambda: render(hscene, opts_1t))
            ts1 = one.stats["time_s"]
            for k in ("kernel", "scan"):
                best_1t[k] = min(best_1t.get(k, math.inf), float(ts1[k]))
            ks1 = float(ts1["kernel"]) + float(ts1["scan"])
            best_ks_1t = ks1 if best_ks_1t is None else min(best_ks_1t, ks1)
        tm: dict = {}
        zb_ids, _ = _timed(lambda: zbuffer.rasterise(zs, tm))
        if best_zb is None or tm["total"] < best_zb["total"]:
            best_zb = tm

    row.update(zbuffer_s=best_zb["total"],
               zb_transform_s=best_zb["transform"],
               zb_setup_s=best_zb["setup"],
               zb_raster_s=best_zb["raster"],
               zb_resolve_s=best_zb["resolve"])
    if result is not None:
        st = result.stats
        row.update(geometry_s=best_h.get("geometry"),
                   kernel_s=best_h.get("kernel"),
                   scan_s=best_h.get("scan"))
        spl = st.get("squares_per_level")
        row["squares"] = int(sum(spl)) if spl is not None else None
        ct = st.get("classification_tests")
        row["classification_tests"] = int(ct) if ct is not None else None
        if best_ks is not None and best_zb["total"] > 0:
            row["ratio"] = best_ks / best_zb["total"]
            row["ratio_1t"] = best_ks_1t / best_zb["total"]
        row.update(threads=st.get("threads"), kernel_1t_s=best_1t.get("kernel"),
                   scan_1t_s=best_1t.get("scan"))
        ids = np.asarray(result.ids)
        if ids.shape == zb_ids.shape:
            row["agree"] = float(np.mean(ids == zb_ids))
            row["mismatch"] = int(np.count_nonzero(ids != zb_ids))
            row["mis_int"] = _interior_mismatches(ids, zb_ids)
        else:
            row["agree"] = 0.0
        # Peak memory of one render (tracemalloc: independent of the machine's
        # load) against the documented bound (memory.py, README).
        from halftone.memory import memory_bound, peak_memory_bytes, scene_size

        row["peak_mib"] = peak_memory_bytes(scene) / 2 ** 20
        row["bound_mib"] = memory_bound(*scene_size(scene)) / 2 ** 20
    return row


def bench_load(repeat: int, load_scene, size: int = 1024) -> dict:
    """load_scene(path) vs json.load on mesh_100k written to a temp file."""
    scene = bench_scenes.mesh_100k(size, size)
    fd, path = tempfile.mkstemp(prefix="halftone-bench-", suffix=".json")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(scene, f)
        nbytes = os.path.getsize(path)
        del scene

        def jl():
            with open(path, "rb") as f:
                return json.load(f)

        t_json = min(_timed(jl)[1] for _ in range(repeat))
        t_load = None
        if load_scene is not None:
            t_load = min(_timed(lambda: load_scene(path))[1]
                         for _ in range(repeat))
    finally:
        os.unlink(path)
    return {"bytes": nbytes, "json_s": t_json, "load_s": t_load,
            "ratio": None if t_load is None else t_load / t_json}


def _table(rows: List[dict]) -> str:
    head = ["scene", "size", "polys", "geom ms", "kernel ms", "scan ms",
            "squares", "class tests", "zbuf ms", "ratio", "threads", "ratio 1t", "agree",
            "mismatch", "mis_int", "peak MiB", "bound MiB"]
    body = []
    for r in rows:
        body.append([
            r["scene"], f"{r['width']}x{r['height']}", str(r["polygons"]),
            _fmt_ms(r["geometry_s"]), _fmt_ms(r["kernel_s"]),
            _fmt_ms(r["scan_s"]), _fmt(r["squares"]),
            _fmt(r["classification_tests"]), _fmt_ms(r["zbuffer_s"]),
            _fmt(r["ratio"], ".3f"), _fmt(r["threads"]), _fmt(r["ratio_1t"], ".3f"),
            _fmt(r["agree"], ".6f"),
            _fmt(r["mismatch"]), _fmt(r["mis_int"]),
            _fmt(r.get("peak_mib"), ".1f"), _fmt(r.get("bound_mib"), ".1f"),
        ])
    return bc.text_table(head, body, left=2)


def _zb_table(rows: List[dict]) -> str:
    lines = ["z-buffer phases (ms, best total of the repeats):",
             f"{'scene':<10}  {'size':>9}  {'transform':>9}  {'setup':>7}"
             f"  {'raster':>7}  {'resolve':>7}  {'total':>7}"]
    for r in rows:
        lines.append(
            f"{r['scene']:<10}  {str(r['width']) + 'x' + str(r['height']):>9}"
            f"  {r['zb_transform_s'] * 1000:9.1f}"
            f"  {r['zb_setup_s'] * 1000:7.1f}  {r['zb_raster_s'] * 1000:7.1f}"
            f"  {r['zb_resolve_s'] * 1000:7.1f}  {r['zbuffer_s'] * 1000:7.1f}")
    return "\n".join(lines)


def _summary(rows: List[dict], load: Optional[dict]) -> List[dict]:
    def find(name, size):
        for r in rows:
            if r["scene"] == name and r["width"] == size:
                return r
        return None

    out = []
    for key, label in (("ratio", "threads as a user gets them"), ("ratio_1t", "one thread")):
        ratios = [r[key] for r in rows if r[key] is not None]
        if ratios:
            faster = sum(1 for v in ratios if v < 1)
            out.append({"metric": f"faster than the z-buffer, {label}",
                        "value": f"{faster}/{len(ratios)}", "target": "every scene",
                        "ok": faster == len(ratios)})
    a, b = find("few_large", 512), find("few_large", 2048)
    v = None
    if a and b and a["kernel_s"] and b["kernel_s"] is not None:
        v = b["kernel_s"] / a["kernel_s"]
    out.append({"metric": "few_large kernel time 2048 / 512", "value": v,
                "target": f"< {TARGET_FEW_LARGE_KERNEL_RATIO:g} (well under)",
                "ok": None if v is None
                else v < TARGET_FEW_LARGE_KERNEL_RATIO})
    m = find("mesh_100k", 1024)
    v = None
    if m and m["kernel_s"] is not None:
        v = m["kernel_s"] + (m["scan_s"] or 0.0)
    out.append({"metric": "mesh_100k 1024x1024 kernel+scan s", "value": v,
                "target": f"< {TARGET_MESH100K_1024_S:g}",
                "ok": None if v is None else v < TARGET_MESH100K_1024_S})
    if m:
        out.append({"metric": "mesh_100k 1024x1024 zbuffer s",
                    "value": m["zbuffer_s"], "target": "", "ok": None})
    if load is not None:
        out.append({"metric": "mesh_100k json.load s",
                    "value": load["json_s"],
                    "target": f"({load['bytes'] / 1e6:.1f} MB file)",
                    "ok": None})
        out.append({"metric": "mesh_100k load_scene s",
                    "value": load["load_s"], "target": "", "ok": None})
        v = load["ratio"]
        out.append({"metric": "mesh_100k load_scene / json.load",
                    "value": v, "target": f"<= {TARGET_LOAD_RATIO:g}",
                    "ok": None if v is None else v <= TARGET_LOAD_RATIO})
    return out


def _summary_text(summary: List[dict]) -> str:
    w = max(len(s["metric"]) for s in summary)
    lines = []
    for s in summary:
        ok = {None: "", True: "PASS", False: "FAIL"}[s["ok"]]
        value = s["value"] if isinstance(s["value"], str) else _fmt(s["value"], ".4g")
        lines.append(f"{s['metric']:<{w}}  {value:>9}  "
                     f"{s['target']:<16} {ok}".rstrip())
    return "\n".join(lines)


def _load_renderer():
    from .render import RenderOptions, render
    from .scene import load_scene, parse_scene
    return (parse_scene, render, RenderOptions), load_scene


def add_core_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--sizes", default="512,2048",
                    help="comma-separated square image sizes "
                         "(default 512,2048; mesh_100k is also run at 1024)")
    ap.add_argument("--scenes", default=",".join(bench_scenes.SCENES),
                    help="comma-separated subset of the suite")
    ap.add_argument("--zbuffer-only", action="store_true",
                    help="time the z-buffer alone (no renderer needed)")


def run_core(args, error=None) -> int:
    """The core benchmark (renderer against the z-buffer)."""
    def fail(msg):
        if error is not None:
            error(msg)
        raise SystemExit(f"halftone bench core: {msg}")

    try:
        sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    except ValueError:
        fail(f"bad --sizes {args.sizes!r}")
    if not sizes or min(sizes) <= 0:
        fail("--sizes must be positive integers")
    if args.repeat < 1:
        fail("--repeat must be >= 1")
    names = bc.split_csv_arg(args.scenes)
    for n in names:
        if n not in bench_scenes.SCENES:
            fail(f"unknown scene {n!r}; "
                 f"choose from {', '.join(bench_scenes.SCENES)}")

    renderer = load_scene = None
    if not args.zbuffer_only:
        renderer, load_scene = _load_renderer()

    jobs = [(n, s) for n in names for s in sizes]
    for n, s in EXTRA:
        if n in names and (n, s) not in jobs:
            jobs.append((n, s))
    jobs.sort(key=lambda j: (names.index(j[0]), j[1]))

    t_all = time.perf_counter()
    bc.warm_up(renderer=renderer is not None)
    rows = []
    for n, s in jobs:
        bc.progress(f"{n} {s}x{s}")
        rows.append(bench_one(n, s, args.repeat, renderer))
    load = None
    if "mesh_100k" in names:
        bc.progress("load_scene vs json.load (mesh_100k)")
        load = bench_load(args.repeat, load_scene)
    summary = _summary(rows, load)
    elapsed = time.perf_counter() - t_all

    text = "\n\n".join([
        f"halftone bench: best of {args.repeat}, ratio = (kernel+scan) / "
        f"zbuffer with the renderer's automatic threads (threads), ratio 1t = "
        f"the same with one thread, agree = fraction of pixels equal to the z-buffer ids, "
        f"mismatch = pixels that differ, mis_int = of those, not at an edge",
        _table(rows),
        _zb_table(rows),
        _summary_text(summary),
        f"bench wall time {elapsed:.1f} s",
    ]) + "\n"
    print(text, end="")

    bc.ensure_dir(args.out)
    bc.write_text(os.path.join(args.out, "bench.txt"), text)
    bc.write_csv(os.path.join(args.out, "bench.csv"), COLUMNS, rows)
    bc.write_csv(os.path.join(args.out, "summary.csv"),
                 ["metric", "value", "target", "ok"], summary)
    return 0


PARTS = ("core", "methods", "aa")

# --quick: each part small (a smoke run of a minute or so)
_QUICK = {
    "core": {"sizes": "512", "scenes": "few_large,cubes,mesh_10k"},
    "methods": {"sizes": "256,512", "scenes": "few_large,cubes,mesh_1k,mesh_10k"},
    "aa": {"scenes": "cubes,slivers,mesh_1k", "ref_factor": 32,
           "scale_scenes": "cubes,mesh_1k"},
}


def _common(ap: argparse.ArgumentParser, repeat=None) -> None:
    ap.add_argument("--repeat", type=int, default=repeat,
                    help="repeats per measurement, best is kept (default "
                         + (f"{repeat})" if repeat else "each part's own: "
                            + ", ".join(f"{k} {v}" for k, v in bc.REPEATS.items()) + ")"))
    ap.add_argument("--out", default="bench-out",
                    help="directory for the tables, CSV files and plots "
                         "(default bench-out/)")


def _parsers():
    from . import bench_aa, bench_methods
    top = argparse.ArgumentParser(
        prog="halftone bench",
        description="Benchmarks of halftone.  PART is core (renderer against "
                    "a numpy z-buffer), methods (the decision procedures and "
                    "devices), aa (run time against error) or all (the "
                    "default: the three in turn).",
        epilog="halftone bench PART --help lists a part's options.")
    sub = top.add_subparsers(dest="part", metavar="PART")
    p = sub.add_parser("core", help="the renderer against a numpy z-buffer")
    add_core_arguments(p)
    _common(p, bc.REPEATS["core"])
    p = sub.add_parser("methods", help="the three decision procedures and "
                                       "the inherited-information devices")
    bench_methods.add_arguments(p)
    _common(p, bc.REPEATS["methods"])
    p = sub.add_parser("aa", help="run time against error: --aa and "
                                  "outside renderers")
    bench_aa.add_arguments(p)
    _common(p, bc.REPEATS["aa"])
    p = sub.add_parser("all", help="core, methods and aa in turn (default)")
    _common(p)
    p.add_argument("--quick", action="store_true",
                   help="small grids in every part (a smoke run)")
    p.add_argument("--parts", default=",".join(PARTS),
                   help="which parts, in order (default core,methods,aa)")
    return top, sub


def _part_args(sub, part: str, common, quick: bool):
    """A part's options at their defaults, with the shared ones set."""
    ns = sub.choices[part].parse_args([])
    ns.out = common.out
    if common.repeat is not None:
        ns.repeat = common.repeat
    if quick:
        for k, v in _QUICK[part].items():
            setattr(ns, k, v)
    return ns


def run_part(part: str, args, error=None) -> int:
    from . import bench_aa, bench_methods
    if part == "core":
        return run_core(args, error)
    if part == "methods":
        return bench_methods.run(args)
    if part == "aa":
        return bench_aa.run(args)
    raise ValueError(part)


def main(argv: Optional[List[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    top, sub = _parsers()
    choices = set(sub.choices)
    if not argv or (argv[0] not in choices
                    and argv[0] not in ("-h", "--help")):
        # no part named: all, unless the options are the core's (the
        # benchmark's interface before it had parts)
        ns, rest = sub.choices["all"].parse_known_args(argv)
        if rest:
            argv = ["core"] + argv
        else:
            argv = ["all"] + argv
    args = top.parse_args(argv)
    bc.as_the_command_line_runs()
    if args.part != "all":
        return run_part(args.part, args, sub.choices[args.part].error)
    parts = bc.split_csv_arg(args.parts)
    for p in parts:
        if p not in PARTS:
            top.error(f"unknown part {p!r} in --parts")
    t0 = time.perf_counter()
    code = 0
    for p in parts:
        print(f"===== halftone bench {p} =====", flush=True)
        code = max(code, run_part(p, _part_args(sub, p, args, args.quick),
                                  sub.choices[p].error) or 0)
        print(flush=True)
    print(f"halftone bench: {', '.join(parts)} in "
          f"{time.perf_counter() - t0:.1f} s; outputs in {args.out}/",
          flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of the three decision procedures and the inherited information.

Usage::

    python -m halftone.bench methods [--sizes 256,512,1024,2048]
        [--scenes few_large,cubes,mesh_1k,mesh_10k,mesh_100k]
        [--methods quad,edge,scanline] [--repeat 3] [--budget 2]
        [--max-tests 3e8] [--no-devices] [--out DIR]

Every scene is rendered at each size (square images, ``mode="flat"``)
with each method, first with every device on, then with each of the paper's
inherited-information devices switched off in turn
(``Devices(three_part_list=False)``, ``Devices(shelve_hidden=False)``,
``Devices(one_edge_tags=False)``).  The configurations of one scene and
size are run round-robin, ``--repeat`` rounds, so all see the same load;
the best ``kernel + scan`` of ``stats["time_s"]`` is kept (a configuration
stops repeating once its runs took ``--budget`` seconds; one whose runs are
short, under 20 ms, runs up to 5 times a round).  Recorded: the
squares visited, classification / edge / depth tests, the ``saved_by_*``
counts, and whether the ids map equals the one of ``quad`` with every
device on (fraction of equal pixels).

Without the three-part list every square re-tests every polygon: the
classification tests that run would make are known beforehand from the run
with the list (``classification_tests + saved_by_three_part_list``), and a
run predicted above ``--max-tests`` is skipped (reported, not run): on a
100 000-polygon mesh it would take minutes.

Written to ``--out``: ``methods.csv`` (one row per scene, size, method and
devices), ``methods.txt`` (the tables and the verdict) and two plots,
``methods_vs_polygons.png`` and ``methods_vs_resolution.png`` (kernel + scan
time, one line per method, log scales; skipped if matplotlib is missing).
The verdict counts, over the scene/size cells, which method is fastest with
every device on, and by how much (median time ratios).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import bench_common as bc
from . import bench_scenes

DEFAULT_SIZES = "256,512,1024,2048"
DEFAULT_SCENES = "few_large,cubes,mesh_1k,mesh_10k,mesh_100k"
METHODS = ("quad", "edge", "scanline")
DEVICE_CONFIGS = ("all", "no_three_part_list", "no_shelving", "no_one_edge_tags")
RUNS_PER_ROUND = 5
ROUND_S = 0.02

COLUMNS = [
    "scene", "size", "polygons", "method", "devices", "runs", "skipped",
    "kernel_s", "scan_s", "kernel_scan_s", "wall_s", "slowdown",
    "squares", "classification_tests", "edge_tests", "depth_tests",
    "saved_by_three_part_list", "saved_by_shelving", "saved_by_one_edge_tags",
    "one_line_squares", "df_squares", "df_segments",
    "agree_quad", "mismatch_quad",
]


def _devices(label: str):
    from .kernel import Devices
    return {
        "all": Devices(),
        "no_three_part_list": Devices(three_part_list=False),
        "no_shelving": Devices(shelve_hidden=False),
        "no_one_edge_tags": Devices(one_edge_tags=False),
    }[label]


def bench_cell(name: str, size: int, methods, configs, repeat: int,
               budget_s: float, max_tests: float) -> List[dict]:
    """All (method, devices) rows of one scene at one size."""
    from .render import RenderOptions, render
    from .scene import parse_scene

    d = bench_scenes.scene(name, size, size)
    scene = parse_scene(d, source=f"<bench {name}>")
    npoly = len(d["polygons"])
    del d
    jobs = [(m, c) for m in methods for c in configs]
    rows: Dict[Tuple[str, str], dict] = {}
    best: Dict[Tuple[str, str], bc.Best] = {}
    spent: Dict[Tuple[str, str], float] = {}
    ref_ids = None
    for rnd in range(max(1, repeat)):
        for m, c in jobs:
            key = (m, c)
            if rnd == 0:
                row = {k: None for k in COLUMNS}
                row.update(scene=name, size=size, polygons=npoly, method=m,
                           devices=c, runs=0)
                rows[key] = row
                best[key] = bc.Best()
                spent[key] = 0.0
                if c == "no_three_part_list":
                    on = rows.get((m, "all"))
                    if on is not None and on["classification_tests"] is not None:
                        pred = (on["classification_tests"]
                                + on["saved_by_three_part_list"])
                        if pred > max_tests:
                            row["skipped"] = (f"predicted {pred:.3g} "
                                              f"classification tests > "
                                              f"--max-tests {max_tests:.3g}")
            row = rows[key]
            if row["skipped"] or (rnd > 0 and spent[key] >= budget_s):
                continue
            opts = RenderOptions(method=m, devices=_devices(c), mode="flat",
                                 threads=1)
            first = row["runs"] == 0
            # a short run is repeated within the round (up to
            # RUNS_PER_ROUND times, or ROUND_S seconds): the best of a few
            # millisecond-long runs says more than one of them
            try:
                result, dt = bc.timed(lambda: render(scene, opts))
                in_round = [(result, dt)]
                while len(in_round) < RUNS_PER_ROUND and \
                        sum(t for _, t in in_round) < ROUND_S:
                    in_round.append(bc.timed(lambda: render(scene, opts)))
            except Exception as e:     # report, do not stop the benchmark
                row["skipped"] = f"failed: {type(e).__name__}: {e}"
                continue
            for res, t in in_round:
                spent[key] += t
                row["runs"] += 1
                for k, v in bc.render_measures(res, t).items():
                    best[key].add(k, v)
            del in_round
            if first:
                st = result.stats
                row["squares"] = int(sum(st.get("squares_per_level", [])))
                for k in ("classification_tests", "edge_tests", "depth_tests",
                          "saved_by_three_part_list", "saved_by_shelving",
                          "saved_by_one_edge_tags", "one_line_squares"):
                    row[k] = int(st[k]) if k in st else None
                dfs = st.get("display_file", {})
                row["df_squares"] = dfs.get("squares")
                row["df_segments"] = dfs.get("segments")
                ids = np.asarray(result.ids)
                if ref_ids is None:
                    ref_ids = ids           # the first job: quad, all devices
                if ids.shape == ref_ids.shape:
                    row["agree_quad"] = float(np.mean(ids == ref_ids))
                    row["mismatch_quad"] = int(np.count_nonzero(ids != ref_ids))
                else:
                    row["agree_quad"] = 0.0
            del result
    for key, row in rows.items():
        b = best[key]
        row["kernel_s"] = b.get("kernel")
        row["scan_s"] = b.get("scan")
        row["kernel_scan_s"] = b.get("kernel_scan")
        row["wall_s"] = b.get("wall")
    for (m, c), row in rows.items():
        on = rows.get((m, "all"))
        if c != "all" and on and on["kernel_scan_s"] and row["kernel_scan_s"]:
            row["slowdown"] = row["kernel_scan_s"] / on["kernel_scan_s"]
    return [rows[k] for k in jobs]


# --- reporting ------------------------------------------------------------

def _cells(rows):
    out: Dict[Tuple[str, int], Dict[str, dict]] = {}
    for r in rows:
        if r["devices"] == "all":
            out.setdefault((r["scene"], r["size"]), {})[r["method"]] = r
    return out


def verdict(rows: List[dict], methods) -> dict:
    """Wins per method over the scene/size cells (every device on)."""
    cells = _cells(rows)
    wins = {m: [] for m in methods}      # margins (next best / winner)
    ratios = {m: [] for m in methods}    # per cell: t_m / t_best
    winners = {}
    for cell, per in cells.items():
        times = {m: per[m]["kernel_scan_s"] for m in methods
                 if m in per and per[m]["kernel_scan_s"]}
        if len(times) < 2:
            continue
        order = sorted(times, key=times.get)
        w = order[0]
        winners[cell] = (w, times[order[1]] / times[w])
        wins[w].append(times[order[1]] / times[w])
        for m in times:
            ratios[m].append(times[m] / times[w])
    overall = max(methods, key=lambda m: (len(wins[m]),
                                          -(bc.median(ratios[m]) or 0)))
    # every method against the overall winner, cell by cell
    vs = {}
    for m in methods:
        rs = []
        for cell, per in cells.items():
            a, b = per.get(m), per.get(overall)
            if a and b and a["kernel_scan_s"] and b["kernel_scan_s"]:
                rs.append(a["kernel_scan_s"] / b["kernel_scan_s"])
        vs[m] = rs
    return {"cells": len(winners), "wins": wins, "ratios": ratios,
            "winners": winners, "overall": overall, "vs_overall": vs}


def _verdict_text(v: dict, methods) -> str:
    n = v["cells"]
    ov = v["overall"]
    parts = [f"{m} {len(v['wins'][m])}" for m in methods]
    lines = [f"VERDICT (kernel+scan, every device on, {n} scene/size cells): "
             f"{ov} is fastest in {len(v['wins'][ov])} of {n} "
             f"(wins: {', '.join(parts)})."]
    for m in methods:
        w = v["wins"][m]
        if w:
            lines.append(f"  {m}: wins {len(w)}/{n}, by a median "
                         f"{bc.median(w):.2f}x over the next best "
                         f"(range {min(w):.2f}x-{max(w):.2f}x)")
        else:
            lines.append(f"  {m}: wins 0/{n}")
    for m in methods:
        if m == ov or not v["vs_overall"][m]:
            continue
        r = v["vs_overall"][m]
        lines.append(f"  time {m} / {ov}: median {bc.median(r):.2f}x "
                     f"(range {min(r):.2f}x-{max(r):.2f}x, {len(r)} cells)")
    return "\n".join(lines)


def _winner_grid(v: dict, rows: List[dict]) -> str:
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    sizes = sorted({r["size"] for r in rows})
    head = ["winner (margin)"] + [str(s) for s in sizes]
    body = []
    for sc in scenes:
        line = [sc]
        for s in sizes:
            w = v["winners"].get((sc, s))
            line.append("n/a" if w is None else f"{w[0]} {w[1]:.2f}x")
        body.append(line)
    return bc.text_table(head, body)


def _time_grid(rows: List[dict], methods) -> str:
    cells = _cells(rows)
    head = ["scene", "size", "polys"] + [f"{m} ms" for m in methods] + \
           [f"{m} squares" for m in methods]
    body = []
    for (sc, s), per in cells.items():
        line = [sc, str(s), str(next(iter(per.values()))["polygons"])]
        line += [bc.fmt_ms(per[m]["kernel_scan_s"]) if m in per else "n/a"
                 for m in methods]
        line += [bc.fmt(per[m]["squares"]) if m in per else "n/a"
                 for m in methods]
        body.append(line)
    return bc.text_table(head, body)


def _devices_summary(rows: List[dict], methods, configs) -> str:
    head = ["method", "device off", "cells", "median slowdown",
            "min", "max", "median saved tests", "skipped"]
    body = []
    for m in methods:
        for c in configs:
            if c == "all":
                continue
            rs = [r for r in rows if r["method"] == m and r["devices"] == c]
            sl = [r["slowdown"] for r in rs if r["slowdown"] is not None]
            on = {(r["scene"], r["size"]): r for r in rows
                  if r["method"] == m and r["devices"] == "all"}
            field = {"no_three_part_list": "saved_by_three_part_list",
                     "no_shelving": "saved_by_shelving",
                     "no_one_edge_tags": "saved_by_one_edge_tags"}[c]
            saved = [on[(r["scene"], r["size"])][field] for r in rs
                     if (r["scene"], r["size"]) in on
                     and on[(r["scene"], r["size"])][field] is not None]
            body.append([m, c[3:], str(len(sl)),
                         bc.fmt(bc.median(sl), ".2f") + "x" if sl else "n/a",
                         bc.fmt(min(sl), ".2f") if sl else "n/a",
                         bc.fmt(max(sl), ".2f") if sl else "n/a",
                         bc.fmt(bc.median(saved), ".3g") if saved else "n/a",
                         str(sum(1 for r in rs if r["skipped"]))])
    return bc.text_table(head, body, left=2)


def _agreement_text(rows: List[dict]) -> Tuple[str, bool]:
    lines = ["ids agreement with quad (every device on), per method and "
             "devices: worst cell"]
    ok = True
    groups: Dict[Tuple[str, str], List[dict]] = {}
    for r in rows:
        if r["agree_quad"] is not None:
            groups.setdefault((r["method"], r["devices"]), []).append(r)
    for (m, c), rs in groups.items():
        worst = min(rs, key=lambda r: r["agree_quad"])
        total = sum(r["mismatch_quad"] or 0 for r in rs)
        pix = sum(r["size"] * r["size"] for r in rs)
        if total:
            ok = False
        lines.append(f"  {m:<8} {c:<18} min agree {worst['agree_quad']:.6f}"
                     f" ({worst['scene']} {worst['size']}), "
                     f"{total} of {pix} pixels differ in all")
    lines.append("AGREEMENT: " + ("all ids maps equal"
                                  if ok else "some pixels differ (see above)"))
    return "\n".join(lines), ok


def full_table(rows: List[dict]) -> str:
    head = ["scene", "size", "method", "devices", "runs", "k+s ms",
            "slowdown", "squares", "class tests", "saved 3pl",
            "saved shelve", "saved tags", "agree", "note"]
    body = []
    for r in rows:
        if r["skipped"]:
            body.append([r["scene"], str(r["size"]), r["method"], r["devices"],
                         str(r["runs"])] + ["-"] * 8
                        + ["skipped: " + r["skipped"]])
            continue
        body.append([
            r["scene"], str(r["size"]), r["method"], r["devices"],
            str(r["runs"]), bc.fmt_ms(r["kernel_scan_s"]),
            bc.fmt(r["slowdown"], ".2f"), bc.fmt(r["squares"]),
            bc.fmt(r["classification_tests"]),
            bc.fmt(r["saved_by_three_part_list"]),
            bc.fmt(r["saved_by_shelving"]),
            bc.fmt(r["saved_by_one_edge_tags"]),
            bc.fmt(r["agree_quad"], ".6f"), ""])
    return bc.text_table(head, body, left={0, 1, 2, 3, -1})


def plots(rows: List[dict], methods, out: str) -> List[str]:
    plt = bc.pyplot("bench methods")
    if plt is None:
        return []
    written = []
    on = [r for r in rows if r["devices"] == "all" and r["kernel_scan_s"]]
    sizes = sorted({r["size"] for r in on})
    scenes = list(dict.fromkeys(r["scene"] for r in on))
    colors = {"quad": "tab:blue", "edge": "tab:orange", "scanline": "tab:green"}

    # time against polygons: one panel per size; meshes as lines, the
    # other scenes (other shapes) as single markers
    ncol = min(len(sizes), 4) or 1
    nrow = (len(sizes) + ncol - 1) // ncol or 1
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.6 * nrow),
                             squeeze=False)
    for ax, s in zip(axes.flat, sizes):
        for m in methods:
            rs = [r for r in on if r["size"] == s and r["method"] == m]
            mesh = sorted((r for r in rs if r["scene"].startswith("mesh_")),
                          key=lambda r: r["polygons"])
            other = [r for r in rs if not r["scene"].startswith("mesh_")]
            if mesh:
                ax.plot([r["polygons"] for r in mesh],
                        [r["kernel_scan_s"] * 1000 for r in mesh], "o-",
                        color=colors.get(m), label=f"{m} (torus meshes)")
            if other:
                ax.plot([r["polygons"] for r in other],
                        [r["kernel_scan_s"] * 1000 for r in other], "s",
                        mfc="none", color=colors.get(m),
                        label=f"{m} ({', '.join(r['scene'] for r in other)})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{s}x{s}")
        ax.set_xlabel("polygons")
        ax.set_ylabel("kernel + scan, ms")
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(sizes):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle("halftone decision procedures: time against polygons "
                 "(every device on, best of N)")
    fig.tight_layout()
    p = os.path.join(out, "methods_vs_polygons.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)

    # time against resolution: one panel per scene
    ncol = min(len(scenes), 3) or 1
    nrow = (len(scenes) + ncol - 1) // ncol or 1
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow),
                             squeeze=False)
    for ax, sc in zip(axes.flat, scenes):
        for m in methods:
            rs = sorted((r for r in on if r["scene"] == sc
                         and r["method"] == m), key=lambda r: r["size"])
            if rs:
                ax.plot([r["size"] for r in rs],
                        [r["kernel_scan_s"] * 1000 for r in rs], "o-",
                        color=colors.get(m), label=m)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        npoly = next((r["polygons"] for r in on if r["scene"] == sc), "?")
        ax.set_title(f"{sc} ({npoly} polygons)")
        ax.set_xlabel("image side, pixels")
        ax.set_ylabel("kernel + scan, ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(scenes):]:
        ax.set_visible(False)
    fig.suptitle("halftone decision procedures: time against resolution "
                 "(every device on, best of N)")
    fig.tight_layout()
    p = os.path.join(out, "methods_vs_resolution.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)
    return written


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--sizes", default=DEFAULT_SIZES,
                    help=f"square image sizes (default {DEFAULT_SIZES})")
    ap.add_argument("--scenes", default=DEFAULT_SCENES,
                    help="scenes; mesh_<N> or mesh_<N>k makes a torus of "
                         f"about N (thousand) triangles (default "
                         f"{DEFAULT_SCENES})")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--budget", type=float, default=2.0,
                    help="seconds of runs after which a configuration stops "
                         "repeating (default 2)")
    ap.add_argument("--max-tests", type=float, default=3e8,
                    help="skip a run without the three-part list predicted "
                         "to make more classification tests (default 3e8)")
    ap.add_argument("--no-devices", action="store_true",
                    help="only every device on (no device switched off)")


def run(args) -> int:
    sizes = [int(s) for s in bc.split_csv_arg(args.sizes)]
    names = bc.split_csv_arg(args.scenes)
    methods = bc.split_csv_arg(args.methods)
    for n in names:
        if not bench_scenes.known(n):
            raise SystemExit(f"bench methods: unknown scene {n!r}")
    for m in methods:
        if m not in METHODS:
            raise SystemExit(f"bench methods: unknown method {m!r}")
    if "quad" in methods:   # quad first: its ids map is the reference
        methods = ["quad"] + [m for m in methods if m != "quad"]
    configs = ("all",) if args.no_devices else DEVICE_CONFIGS
    out = bc.ensure_dir(args.out)

    t_all = time.perf_counter()
    bc.warm_up()
    rows: List[dict] = []
    for n in names:
        for s in sizes:
            bc.progress(f"methods {n} {s}x{s}")
            rows.extend(bench_cell(n, s, methods, configs, args.repeat,
                                   args.budget, args.max_tests))
    elapsed = time.perf_counter() - t_all

    v = verdict(rows, methods)
    agree_text, _ = _agreement_text(rows)
    text = "\n\n".join([
        f"halftone bench methods: kernel+scan (stats time_s), best of "
        f"{args.repeat} (fewer once a configuration's runs took "
        f"{args.budget:g} s), mode flat, 1 thread; slowdown = kernel+scan "
        f"with the device off / with every device on; agree = fraction of "
        f"pixels whose id equals quad's with every device on",
        "kernel+scan and squares visited, every device on:",
        _time_grid(rows, methods),
        "fastest method per scene and size (margin = next best / fastest):",
        _winner_grid(v, rows),
        _verdict_text(v, methods),
        "inherited-information devices: kernel+scan with the device off / "
        "with all on (median over the cells run), and the tests the device "
        "saved with all on:",
        _devices_summary(rows, methods, configs),
        agree_text,
        "all runs:",
        full_table(rows),
        f"bench methods wall time {elapsed:.1f} s",
    ]) + "\n"
    print(text, end="")
    bc.write_text(os.path.join(out, "methods.txt"), text)
    bc.write_csv(os.path.join(out, "methods.csv"), COLUMNS, rows)
    for p in plots(rows, methods, out):
        print(f"wrote {p}")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    return bc.part_main("halftone bench methods", __doc__, add_arguments, run, argv,
                        repeat=bc.REPEATS["methods"])


if __name__ == "__main__":
    sys.exit(main())

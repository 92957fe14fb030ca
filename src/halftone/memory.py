"""Peak memory of a render: measured, and the bound the README documents.

Everything a render holds is allocated through numpy (the C kernel allocates
nothing: its scratch and its output arrays are numpy arrays that kernel.py
passes in), and numpy reports its allocations to ``tracemalloc``; so the peak
of traced memory while a scene is parsed, rendered and encoded is the peak of
what the render allocated, the Python objects included.  It counts arrays
whole, pages touched or not (the display file's arrays are sized for the
worst case, one record a pixel, and mostly never touched), so it is an upper
bound of the resident memory the render adds, which ``peak_rss_bytes``
measures in a fresh process.

The bound (README, "Memory"), for P pixels, V vertices, N polygons and T
kernel threads::

    peak <= 160 P + 200 V + 200 (T + 1) N + 4 MiB

any method, and 120 P + 600 N more with anti-aliasing (``aa``), which keeps
fragments for edge pixels and coverage scratch per polygon.  ``memory_bound``
computes it; tests/test_memory.py checks it against ``peak_memory_bytes`` on
scenes from a few polygons to 100,000, up to 512 x 512 and 2048 wide.
"""
from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
import tracemalloc
from typing import Optional

# The documented bound: bytes a pixel, a vertex, a polygon and thread, and a constant.
PER_PIXEL = 160
PER_VERTEX = 200
PER_POLYGON_THREAD = 200     # times (threads + 1): the kernel's scratch is per thread
BASE = 4 << 20
AA_PER_PIXEL = 120
AA_PER_POLYGON = 600


def scene_size(scene_dict: dict) -> tuple:
    """(pixels, vertices, polygons) of a scene dict's own polygons (the bound's variables)."""
    polygons = scene_dict.get("polygons", [])
    vertices = sum(len(p.get("vertices", ())) for p in polygons)
    pixels = int(scene_dict.get("width", 512)) * int(scene_dict.get("height", 512))
    return pixels, vertices, len(polygons)


def memory_bound(pixels: int, vertices: int, polygons: int, threads: int = 1, aa: bool = False) -> int:
    """The documented bound on a render's peak memory, in bytes."""
    bound = PER_PIXEL * pixels + PER_VERTEX * vertices + PER_POLYGON_THREAD * (threads + 1) * polygons + BASE
    if aa:
        bound += AA_PER_PIXEL * pixels + AA_PER_POLYGON * polygons
    return bound


def peak_memory_bytes(scene_dict: dict, options=None) -> int:
    """Peak bytes allocated while ``scene_dict`` is parsed, rendered and encoded as PNG.

    ``options``: a RenderOptions (default: the defaults).  Measured with
    tracemalloc (started here when it is not already tracing): it does not
    depend on what else the machine runs, and varies from run to run by a
    few bytes of interpreter state at most.
    """
    from halftone.image import encode_png, to_uint8
    from halftone.kernel import release_scratch
    from halftone.render import render
    from halftone.scene import parse_scene

    release_scratch()  # (else scratch kept from an earlier render goes uncounted)
    gc.collect()
    started = not tracemalloc.is_tracing()
    if started:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        before = tracemalloc.get_traced_memory()[0]
        result = render(parse_scene(scene_dict), options)
        encode_png(to_uint8(result.image))
        del result
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        if started:
            tracemalloc.stop()
    return max(0, peak - before)


_RSS_CHILD = r"""
import json, resource, sys
from halftone.image import encode_png, to_uint8
from halftone.kernel import keep_freed_memory
from halftone.render import render
from halftone.scene import parse_scene

keep_freed_memory()  # as the command line runs
def status(key):
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith(key))

data = json.loads(sys.stdin.read())
scene = parse_scene(data)
render(parse_scene({**data, "width": 1, "height": 1}))  # imports and first-call costs, at one pixel
del data
before = status("VmRSS:")
with open("/proc/self/clear_refs", "w") as f:  # reset the peak (VmHWM) to the current size
    f.write("5")
encode_png(to_uint8(render(scene).image))
print(json.dumps({"before": before, "peak": status("VmHWM:")}))
"""


def peak_rss_bytes(scene_dict: dict, python: Optional[str] = None, env: Optional[dict] = None) -> int:
    """How far a render raises the resident set size above where it started (Linux).

    In a fresh process set up as the command line's, after the scene is
    parsed and the imports are done:
    the peak (VmHWM, reset just before) less the size then (VmRSS).  Pages of
    the display file's arrays that are never touched do not count, nor does
    what the interpreter holds already.
    """
    out = subprocess.run([python or sys.executable, "-c", _RSS_CHILD], input=json.dumps(scene_dict),
                         capture_output=True, text=True, check=True,
                         env=dict(os.environ) if env is None else env)
    r = json.loads(out.stdout)
    return max(0, r["peak"] - r["before"])

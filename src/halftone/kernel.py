"""Typed Python entry points to the C kernel: checks before crossing, codes to exceptions.

Every array is made C-contiguous with the dtype the header states and passed
with ``ffi.from_buffer``, which keeps it alive for the call.  Scratch and
output memory is allocated here, as the header's ``*_size()`` functions ask.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np

from halftone._kernel import ffi, lib
from halftone.composite import LayerTable
from halftone.errors import KernelError

#: numpy view of ``ht_entry``: one display file record per row.
ENTRY_FIELDS = ("x", "y", "w", "h", "polygon")


def sparse_empty(shape, dtype) -> np.ndarray:
    """np.empty for scratch and output the kernel fills only in part.

    A display file has room for a record per pixel and gets one per square,
    the threads' records spread over it by tile.  numpy asks Linux for huge
    pages on large arrays, and the first write anywhere in a huge page zeroes
    all 2 MiB of it: at 1024x1024 that zeroing was a quarter of the
    subdivision's time.  Asked for ordinary pages (before any write), only
    the pages written are ever zeroed.  (Still numpy's memory, so it counts
    in tracemalloc's peak like any other array.)
    """
    a = np.empty(shape, dtype=dtype)
    if a.nbytes:
        lib.ht_advise_sparse(ffi.from_buffer(a), a.nbytes)
    return a


#: What a process that renders keeps of the memory it frees: blocks under
#: MMAP_THRESHOLD bytes come from the C library's heap, and up to
#: TRIM_THRESHOLD bytes of free heap are kept.  Larger blocks are still
#: mapped and handed back whole.  At 4 MiB (as first set), a 100,000-triangle
#: mesh's projected points (4.8 MiB) were mapped afresh each render: 666 page
#: faults of a 19 ms render at 160x120, 260 at 16 MiB.  Blocks kept on the
#: heap leave holes that raise the resident peak: with 16 MiB a 512x512
#: render of few_large peaked at 20 MiB resident against 22 MiB allocated
#: (19 at 4 MiB), still under it (tests/test_memory.py).
MMAP_THRESHOLD = 16 << 20
TRIM_THRESHOLD = 48 << 20


def keep_freed_memory() -> bool:
    """Have this process keep the memory it frees for its next allocations;
    True where that took effect (glibc).

    A render allocates its arrays afresh: its picture, display file and
    scratch.  glibc by default hands the top of its heap back to the system
    once 128 KiB of it is free, and maps each larger block on its own and
    unmaps it when freed; asked for again, every 4 KiB page of it is zeroed
    anew by a page fault.  A 160x120 render of 24 polygons took 170 page
    faults, a quarter of its time; kept, about two.  The price is resident
    memory: up to TRIM_THRESHOLD bytes of freed heap stay with the process.
    The command line calls this at its start; a program that renders many
    pictures through the Python API can call it too.
    """
    global _keep_scratch
    kept = bool(lib.ht_keep_freed_memory(MMAP_THRESHOLD, TRIM_THRESHOLD))
    _keep_scratch = True
    return kept


#: The largest kernel scratch a thread keeps between calls
#: (see :func:`scratch_bytes`).
SCRATCH_KEPT_MAX = 256 << 20
_keep_scratch = False
_kept = threading.local()


def scratch_bytes(size: int) -> np.ndarray:
    """uint8 scratch of ``size`` bytes for one kernel call, in ordinary pages.

    Once the process keeps the memory it frees (:func:`keep_freed_memory`),
    each Python thread keeps its largest scratch, up to SCRATCH_KEPT_MAX
    bytes, and the next call reuses it: the subdivision's scratch for a
    100,000-triangle mesh with ``--aa exact`` is 42 MiB, mapped afresh on
    each render, and the 1,400 page faults of the pages it wrote were 2 ms of
    a 50 ms render.  No kernel function reads scratch it has not written
    (tests/test_memory.py renders into scratch full of garbage); scratch is
    never part of a result, so nothing returned shares it.
    """
    if not _keep_scratch or size > SCRATCH_KEPT_MAX:
        return sparse_empty(size, np.uint8)
    held = getattr(_kept, "scratch", None)
    if held is None or held.nbytes < size:
        _kept.scratch = held = None  # (the old one freed before the new one is made)
        _kept.scratch = held = sparse_empty(size, np.uint8)
    return held[:size]


def release_scratch() -> None:
    """Free the scratch this thread keeps (memory.peak_memory_bytes measures
    a render's scratch as allocated by that render)."""
    _kept.scratch = None


def _check(function: str, status: int) -> None:
    if status != lib.HT_OK:
        reason = ffi.string(lib.ht_strerror(status)).decode()
        raise KernelError(function, status, reason)


@dataclass(frozen=True)
class KernelPolygons:
    """Projected polygons in the kernel's layout (see csrc/halftone.h)."""

    xy: np.ndarray        # float64 (n_vertices, 2), pixels, y down
    offsets: np.ndarray   # int64 (n_polygons + 1,)
    planes: np.ndarray    # float64 (n_polygons, 3), depth key A x + B y + C, smaller nearer

    @property
    def n_polygons(self) -> int:
        return len(self.offsets) - 1


def _as_c(array, dtype, shape_tail, name):
    if (type(array) is np.ndarray and array.dtype == dtype and array.flags.c_contiguous
            and array.shape[1:] == shape_tail):
        return array  # (as most arrive: the checks below cost more than the call they guard)
    given = np.asarray(array)
    if given.dtype.kind not in "iub" and np.dtype(dtype).kind in "iu":
        raise ValueError(f"{name}: expected integers, got {given.dtype}")  # rather than truncate them
    a = np.ascontiguousarray(given, dtype=dtype)
    if a.shape[1:] != shape_tail:
        raise ValueError(f"{name}: expected shape (n, {', '.join(map(str, shape_tail))}), got {a.shape}")
    return a


NOT_FINITE = "polygon coordinates and planes must be finite"


class _CPolygons:
    """An ``ht_polygons`` struct over numpy arrays, holding them alive.
    ``check_finite``: refuse coordinates and planes that are not finite
    here; False where the kernel's call checks them itself (ht_subdivide,
    on its threads: numpy's check of mesh_100k's took 0.5 ms a render)."""

    def __init__(self, polygons: KernelPolygons, check_finite: bool = True):
        self.xy = _as_c(polygons.xy, np.float64, (2,), "xy")
        self.offsets = _as_c(polygons.offsets, np.int64, (), "offsets")
        self.planes = _as_c(polygons.planes, np.float64, (3,), "planes")
        n = len(self.offsets) - 1
        if n < 0 or self.planes.shape[0] != n:
            raise ValueError("offsets and planes disagree on the number of polygons")
        if check_finite and not (np.isfinite(self.xy).all() and np.isfinite(self.planes).all()):
            raise ValueError(NOT_FINITE)
        self.struct = ffi.new("ht_polygons *")
        self.struct.n_polygons = n
        self.struct.n_vertices = self.xy.shape[0]
        self.struct.xy = ffi.from_buffer("double[]", self.xy)
        self.struct.offsets = ffi.from_buffer("int64_t[]", self.offsets)
        self.struct.planes = ffi.from_buffer("double[]", self.planes)


#: numpy view of ``ht_segment``: a display file square split by one line.
SEGMENT_DTYPE = np.dtype([("x_first", "<f8"), ("dx_dy", "<f8"), ("x", "<i4"), ("y", "<i4"),
                          ("w", "<i4"), ("h", "<i4"), ("left", "<i4"), ("right", "<i4")])
assert SEGMENT_DTYPE.itemsize == ffi.sizeof("ht_segment")

#: numpy view of ``ht_fragment``: the share of an anti-aliased pixel a polygon is seen in.
FRAGMENT_DTYPE = np.dtype([("weight", "<f8"), ("x", "<i4"), ("y", "<i4"), ("polygon", "<i4"),
                           ("unused", "<i4")])
assert FRAGMENT_DTYPE.itemsize == ffi.sizeof("ht_fragment")


def copy_records(records: np.ndarray) -> np.ndarray:
    """A copy of a 1-d record array (SEGMENT_DTYPE, FRAGMENT_DTYPE): its bytes
    copied as bytes, some eight times as fast as numpy's copy of a
    structured array, which goes field by field."""
    records = np.ascontiguousarray(records)
    out = np.empty(records.shape, records.dtype)  # (an array of its own, not a view of bytes)
    out.view(np.uint8)[...] = records.view(np.uint8)
    return out


def renumbered(records: np.ndarray, fields, lookup: np.ndarray) -> np.ndarray:
    """A copy of a 1-d record array whose int32 ``fields`` are each replaced
    by its row of ``lookup`` (-1 taking the last; a value out of range is a
    ValueError).  In C (csrc/records.c), in one pass: numpy's gather into a
    field of records took four times as long."""
    records = np.ascontiguousarray(records)
    lookup = _as_c(lookup, np.int32, (), "lookup")
    if records.ndim != 1 or not len(lookup) or any(records.dtype.fields[name][0] != np.int32 for name in fields):
        raise ValueError("renumbered: expected 1-d records, int32 fields and a lookup of one row or more")
    out = np.empty(records.shape, records.dtype)
    if not len(records):
        return out
    offsets = np.array([records.dtype.fields[name][1] for name in fields], dtype=np.int64)
    status = lib.ht_renumber_records(ffi.from_buffer(records), ffi.from_buffer(out), len(records),
                                     records.dtype.itemsize, ffi.from_buffer("int64_t[]", offsets),
                                     len(offsets), ffi.from_buffer("int32_t[]", lookup), len(lookup))
    if status == lib.HT_ERR_ARGUMENT:
        raise ValueError("renumbered: a polygon number out of the lookup's range")
    _check("ht_renumber_records", status)
    return out


#: --aa settings and their ht_options.aa values.
AA_EXACT = "exact"


def aa_value(aa) -> int:
    """ht_options.aa for an --aa setting: 0..8 levels below pixel size, or "exact"."""
    if aa in (AA_EXACT, lib.HT_AA_EXACT):
        return lib.HT_AA_EXACT
    try:
        levels = int(aa)
    except (TypeError, ValueError):
        raise ValueError(f"--aa must be 0 to 8 or 'exact', got {aa!r}") from None
    if not 0 <= levels <= 8:
        raise ValueError(f"--aa must be 0 to 8 or 'exact', got {aa!r}")
    return levels


#: --method names and their ht_method values.
METHODS = {"quad": lib.HT_METHOD_QUAD, "edge": lib.HT_METHOD_EDGE, "scanline": lib.HT_METHOD_SCANLINE}


@dataclass(frozen=True)
class Devices:
    """The paper's inherited information, each switchable for measurement."""

    three_part_list: bool = True   # re-test only what intersected the parent
    shelve_hidden: bool = True     # shelve polygons hidden behind a front surrounder
    one_edge_tags: bool = True     # a polygon with one edge in a square: test only that edge


_STAT_FIELDS = ("classification_tests", "edge_tests", "depth_tests", "polygons_shelved",
                "saved_by_three_part_list", "saved_by_shelving", "saved_by_one_edge_tags",
                "one_line_squares", "aa_pixels", "aa_tests", "aa_exact_fallbacks",
                "aa_edge_to_edge")


#: Where each int64 counter of ht_stats is, in int64s from its start.
_STAT_AT = {name: ffi.offsetof("ht_stats", name) // 8
            for name in _STAT_FIELDS + ("squares_per_level", "polygons_per_level", "between_pixel_centres")}
assert ffi.sizeof("ht_stats") % 8 == 0 and all(ffi.offsetof("ht_stats", n) % 8 == 0 for n in _STAT_AT)


@dataclass(frozen=True)
class SubdivisionStats:
    squares_per_level: list
    polygons_per_level: list
    counts: dict          # the ht_stats counters named in _STAT_FIELDS
    between_pixel_centres: int = 0   # left out at the root: no pixel centre in their box (aa 0)


class Subdivision(NamedTuple):
    """What ht_subdivide wrote: the display file in arrays, and its stats."""

    entries: np.ndarray      # int32 (n, 5) squares
    segments: np.ndarray     # SEGMENT_DTYPE (m,)
    fragments: np.ndarray    # FRAGMENT_DTYPE (f,)
    stats: "SubdivisionStats"
    layers: Optional[LayerTable] = None   # with translucent polygons


def subdivide(polygons: KernelPolygons, width: int, height: int, method: str = "quad",
              devices: Devices = Devices(), threads: int = 1, aa=0,
              translucent: Optional[np.ndarray] = None) -> Subdivision:
    """Run the subdivision: entries, segments, fragments, stats (and layers).

    entries: int32 (n, 5) squares; segments: SEGMENT_DTYPE (m,), squares split
    by a line (edge method); fragments: FRAGMENT_DTYPE (f,), the shares of
    anti-aliased pixels (``aa``: 0..8 levels below pixel size, or "exact").
    ``threads`` > 1 runs tiles (rows for "scanline") in parallel, with the GIL
    released; the display file is the same record for record.  ``translucent``
    (bool (n,)) marks polygons others show through: each square record whose
    polygon is translucent then gets its layers (composite.LayerTable); one
    thread, no anti-aliasing, methods quad and edge.
    """
    c = _CPolygons(polygons, check_finite=False)
    if translucent is not None:
        flags = np.ascontiguousarray(translucent, dtype=np.uint8)
        if flags.shape != (polygons.n_polygons,):
            raise ValueError(f"translucent: expected shape ({polygons.n_polygons},), got {flags.shape}")
        if not flags.any():
            translucent = None
        elif method == "scanline":
            raise ValueError("translucent polygons need --method quad or edge")
        elif aa not in (0, "0"):
            raise ValueError("--aa does not work with translucent polygons yet")
        else:
            c.translucent = flags
            c.struct.translucent = ffi.from_buffer("uint8_t[]", flags)
    options = ffi.new("ht_options *")
    lib.ht_default_options(options)
    options.width = width
    options.height = height
    try:
        options.method = METHODS[method]
    except KeyError:
        raise ValueError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}") from None
    options.shelve_hidden = int(devices.shelve_hidden)
    options.one_edge_tags = int(devices.one_edge_tags)
    options.three_part_list = int(devices.three_part_list)
    options.threads = max(1, min(int(threads), 64))
    options.aa = aa_value(aa)
    size = lib.ht_subdivide_scratch_size(c.struct, options)
    if size == 0:
        raise ValueError(f"image size {width}x{height} or polygon count out of the kernel's range")
    scratch = scratch_bytes(size)
    # Every record covers at least one pixel of the image and no two overlap,
    # so about width*height records suffice; untouched pages cost nothing.
    capacity = lib.ht_display_file_capacity(options)
    entries = sparse_empty((capacity, 5), np.int32)
    segments = sparse_empty(capacity if method == "edge" else 0, SEGMENT_DTYPE)
    # Fragments: a few per anti-aliased pixel, and a few per polygon where
    # polygons are smaller than pixels (each is seen in the few it touches);
    # on overflow, again with more room.
    fragments = sparse_empty(4 * (capacity + polygons.n_polygons) if options.aa else 0, FRAGMENT_DTYPE)
    layer_counts = sparse_empty(capacity if translucent is not None else 0, np.int32)
    layers = sparse_empty(4 * capacity if translucent is not None else 0, np.int32)
    while True:
        out = ffi.new("ht_display_file *")
        out.entries = ffi.from_buffer("ht_entry[]", entries)
        out.entries_capacity = entries.shape[0]
        out.segments = ffi.from_buffer("ht_segment[]", segments) if len(segments) else ffi.NULL
        out.segments_capacity = len(segments)
        out.fragments = ffi.from_buffer("ht_fragment[]", fragments) if len(fragments) else ffi.NULL
        out.fragments_capacity = len(fragments)
        out.layer_counts = ffi.from_buffer("int32_t[]", layer_counts) if len(layer_counts) else ffi.NULL
        out.layers = ffi.from_buffer("int32_t[]", layers) if len(layers) else ffi.NULL
        out.layers_capacity = len(layers)
        stats = ffi.new("ht_stats *")
        status = lib.ht_subdivide(c.struct, options, ffi.from_buffer(scratch), size, out, stats)
        if status == lib.HT_ERR_CAPACITY and options.aa and len(fragments) < 64 * capacity:
            fragments = sparse_empty(2 * len(fragments), FRAGMENT_DTYPE)
            continue
        if status == lib.HT_ERR_CAPACITY and len(layers) and len(layers) < 256 * capacity:
            layers = sparse_empty(2 * len(layers), np.int32)
            continue
        break
    if status == lib.HT_ERR_NONFINITE:
        raise ValueError(NOT_FINITE)
    _check("ht_subdivide", status)
    levels = stats.levels
    # The counters in one go, as Python ints (field by field through cffi,
    # a quarter of this call's own time for a small scene)
    values = np.frombuffer(ffi.buffer(stats), dtype=np.int64).tolist()
    squares, polygons = _STAT_AT["squares_per_level"], _STAT_AT["polygons_per_level"]
    result = SubdivisionStats(
        squares_per_level=values[squares: squares + levels],
        polygons_per_level=values[polygons: polygons + levels],
        counts={name: values[_STAT_AT[name]] for name in _STAT_FIELDS},
        between_pixel_centres=values[_STAT_AT["between_pixel_centres"]],
    )
    table = None
    if translucent is not None:
        offsets = np.zeros(out.n_entries + 1, dtype=np.int64)
        np.cumsum(layer_counts[: out.n_entries], out=offsets[1:])
        table = LayerTable(offsets=offsets, polygons=layers[: out.n_layers].copy())
    # Views: the untouched tails were never paged in.
    return Subdivision(entries[: out.n_entries], segments[: out.n_segments],
                       fragments[: out.n_fragments], result, table)


def scan(entries: np.ndarray, width: int, height: int, segments: np.ndarray = None,
         threads: int = 1) -> np.ndarray:
    """Scan a display file in raster order into an int32 (height, width) map
    (in bands of rows on ``threads`` threads; the same map for any number)."""
    entries = _as_c(entries, np.int32, (5,), "entries")
    if segments is None:
        segments = np.empty(0, dtype=SEGMENT_DTYPE)
    segments = np.ascontiguousarray(segments, dtype=SEGMENT_DTYPE)
    n = entries.shape[0] + segments.shape[0]
    threads = max(1, min(int(threads), 64))
    size = lib.ht_scan_scratch_size(n, width, height, threads)
    if size == 0:
        raise ValueError(f"image size {width}x{height} or entry count out of the kernel's range")
    scratch = scratch_bytes(size)
    ids = np.empty((height, width), dtype=np.int32)
    d = ffi.new("ht_display_file *")
    d.entries = ffi.from_buffer("ht_entry[]", entries) if len(entries) else ffi.NULL
    d.n_entries = d.entries_capacity = entries.shape[0]
    d.segments = ffi.from_buffer("ht_segment[]", segments) if len(segments) else ffi.NULL
    d.n_segments = d.segments_capacity = segments.shape[0]
    status = lib.ht_scan(d, width, height, threads, ffi.from_buffer(scratch), size,
                         ffi.from_buffer("int32_t[]", ids))
    _check("ht_scan", status)
    return ids


def composite(image: np.ndarray, fragments: np.ndarray, values: Optional[np.ndarray] = None,
              table: Optional[np.ndarray] = None) -> None:
    """Each pixel the fragments name, in the float64 C-contiguous ``image``
    ((h, w) or (h, w, c)), set to the sum of its fragments' weight x value,
    clipped to [0, 1] (csrc/composite.c).  A fragment's value is its row of
    ``values`` (n, c), or else its polygon's row of ``table`` (t, c), whose
    last row is the background's (polygon -1)."""
    if image.dtype != np.float64 or not image.flags.c_contiguous or not image.flags.writeable:
        raise ValueError("image: expected a writeable C-contiguous float64 array")
    if image.ndim not in (2, 3) or min(image.shape) < 1 or (image.ndim == 3 and image.shape[2] > 4):
        raise ValueError(f"image: expected shape (h, w) or (h, w, c) with c 1 to 4, got {image.shape}")
    height, width = image.shape[:2]
    channels = image.shape[2] if image.ndim == 3 else 1
    if (values is None) == (table is None):
        raise ValueError("composite: give either values or table")
    if fragments.dtype != FRAGMENT_DTYPE:  # the fields by name, as numpy's casts would not
        given_fragments, fragments = fragments, np.zeros(len(fragments), dtype=FRAGMENT_DTYPE)
        for name in ("weight", "x", "y", "polygon"):
            fragments[name] = given_fragments[name]
    fragments = np.ascontiguousarray(fragments)
    if not len(fragments):
        return
    name = "values" if values is not None else "table"
    given = np.asarray(values if values is not None else table)
    if given.ndim not in (1, 2) or len(given) == 0:
        raise ValueError(f"{name}: expected shape (n, {channels}), got {given.shape}")
    rows = _as_c(given.reshape(len(given), -1), np.float64, (channels,), name)
    if values is not None and len(rows) != len(fragments):
        raise ValueError(f"values: expected {len(fragments)} rows, one a fragment, got {len(rows)}")
    c = ffi.new("ht_composite_input *")
    c.fragments = ffi.from_buffer("ht_fragment[]", fragments)
    c.n_fragments = len(fragments)
    buffer = ffi.from_buffer("double[]", rows)
    if values is not None:
        c.values = buffer
    else:
        c.table, c.table_rows = buffer, len(rows)
    c.width, c.height, c.channels = width, height, channels
    status = lib.ht_composite(c, ffi.from_buffer("double[]", image))
    if status == lib.HT_ERR_ARGUMENT:
        raise ValueError("composite: a fragment lies off the image or names a polygon not in the table")
    _check("ht_composite", status)


#: ht_lit_counts' fields, as lighting.py's counts name them (and two more).
LIT_COUNT_FIELDS = ("cos_theta_per_pixel", "falloff_per_pixel", "power_u", "power_w",
                    "view_vector_per_pixel", "fog_per_pixel", "evaluated", "clamped")
FOG_CODES = {None: lib.HT_FOG_NONE, "exponential": lib.HT_FOG_EXPONENTIAL, "linear": lib.HT_FOG_LINEAR}


class LitModel:
    """An ``ht_lit_model`` over numpy arrays (csrc/shade.c), holding them alive.

    The arguments are lighting.LightingModel's terms, by the struct's field
    names: per polygon (n rows), per light, and the picture's ``channels``."""

    _PER_POLYGON = {"planes": (3,), "normals": (3,), "plane_h": (), "K": (), "M": (), "C": (),
                    "u": (), "W": (), "w": ()}

    def __init__(self, *, channels: int, perspective: bool, view_plane, fog: Optional[str],
                 fog_start: float = 0.0, fog_end: float = 0.0, specular: bool, view_dependent: bool,
                 **arrays):
        if arrays.get("plane_h") is None:
            raise ValueError("lit model: plane_h missing")
        n = len(arrays["plane_h"])
        ch = int(channels)
        if ch not in (1, 3):
            raise ValueError(f"channels: expected 1 or 3, got {ch}")
        keep = {}

        def put(name, dtype, tail, rows, optional=False):
            value = arrays.get(name)
            if value is None:
                if not optional:
                    raise ValueError(f"lit model: {name} missing")
                return ffi.NULL
            a = _as_c(value, dtype, tail, name)
            if a.shape != (rows,) + tail:
                raise ValueError(f"lit model: {name}: expected shape {(rows,) + tail}, got {a.shape}")
            keep[name] = a
            ctype = {np.float64: "double[]", np.int8: "int8_t[]", np.uint8: "uint8_t[]"}[dtype]
            return ffi.from_buffer(ctype, a)

        nd = len(arrays.get("to_light", ()))
        npt = len(arrays.get("light_position", ()))
        m = ffi.new("ht_lit_model *")
        m.n_polygons, m.channels, m.perspective = n, ch, int(bool(perspective))
        m.ax, m.bx, m.ay, m.by = (float(v) for v in view_plane)
        for name, tail in self._PER_POLYGON.items():
            setattr(m, name, put(name, np.float64, tail, n))
        m.color = put("color", np.float64, (ch,), n)
        m.m_color = put("m_color", np.float64, (ch,), n, optional=True)
        m.falloff = put("falloff", np.int8, (), n)
        m.highlight = put("highlight", np.int8, (), n)
        m.dir_L = put("dir_L", np.float64, (ch,), n)
        m.dir_S = put("dir_S", np.float64, (ch,), n, optional=not specular)
        m.n_directional, m.n_point = nd, npt
        if nd:
            m.to_light = put("to_light", np.float64, (3,), nd)
            m.dir_weight = put("dir_weight", np.float64, (ch,), nd)
            m.dir_cos = put("dir_cos", np.float64, (nd,), n)
        if npt:
            m.light_position = put("light_position", np.float64, (3,), npt)
            m.point_weight = put("point_weight", np.float64, (ch,), npt)
            m.numerators = put("numerators", np.float64, (npt,), n)
            m.signed_numerators = put("signed_numerators", np.float64, (npt,), n)
        m.specular, m.view_dependent = int(bool(specular)), int(bool(view_dependent))
        if fog not in FOG_CODES:
            raise ValueError(f"fog: expected one of {sorted(k for k in FOG_CODES if k)} or None, got {fog!r}")
        m.fog = FOG_CODES[fog]
        m.fog_start, m.fog_end = float(fog_start), float(fog_end)
        if fog is not None:
            m.fog_color = put("fog_color", np.float64, (), ch)
            m.fog_density = put("fog_density", np.float64, (), ch, optional=fog == "linear")
        m.varies = put("varies", np.uint8, (), n + 1)
        m.table = put("table", np.float64, (ch,), n + 1)
        self.struct, self.arrays, self.channels, self.n_polygons = m, keep, ch, n


def shade_lit(model: LitModel, ids: np.ndarray, width: int, pixels: Optional[np.ndarray] = None,
              first: int = 0, out: Optional[np.ndarray] = None, threads: int = 1) -> tuple:
    """(values, counts): each value (len(ids), channels) that of polygon ids[i]
    (-1: background) at the centre of flat pixel pixels[i] (or first + i) of a
    picture ``width`` wide, clipped to [0, 1], on ``threads`` threads (the
    same values on any number; csrc/shade.c); counts, a dict of
    LIT_COUNT_FIELDS.  ``out``, if given, is written (float64, C-contiguous,
    len(ids) x channels values)."""
    def integers(values, dtype, name):  # refused rather than truncated or wrapped
        given = np.asarray(values).ravel()
        if given.dtype.kind not in "iu":
            raise ValueError(f"{name}: expected integers, got {given.dtype}")
        info = np.iinfo(dtype)
        if len(given) and (given.min() < info.min or given.max() > info.max):
            raise ValueError(f"{name}: values out of the range of {np.dtype(dtype).name}")
        return np.ascontiguousarray(given, dtype=dtype)

    if not 1 <= threads <= 64:
        raise ValueError(f"threads must be from 1 to 64, got {threads}")
    ids = integers(ids, np.int32, "ids")
    n = len(ids)
    if pixels is not None:
        pixels = integers(pixels, np.int64, "pixels")
        if len(pixels) != n:
            raise ValueError(f"pixels: expected {n}, one a polygon number, got {len(pixels)}")
    if out is None:
        out = np.empty((n, model.channels))
    elif (out.dtype != np.float64 or not out.flags.c_contiguous or not out.flags.writeable
          or out.size != n * model.channels):
        raise ValueError(f"out: expected a writeable C-contiguous float64 array of {n * model.channels} values")
    counts = ffi.new("ht_lit_counts *")
    status = lib.ht_shade_lit(model.struct, ffi.from_buffer("int32_t[]", ids),
                              ffi.from_buffer("int64_t[]", pixels) if pixels is not None else ffi.NULL,
                              int(first), n, int(width), int(threads),
                              ffi.from_buffer("double[]", out) if n else ffi.NULL, counts)
    if status == lib.HT_ERR_ARGUMENT:
        raise ValueError("shade_lit: a polygon number out of the model, a negative pixel, or a model "
                         "whose codes or sizes are out of range")
    _check("ht_shade_lit", status)
    return out, {name: int(getattr(counts, name)) for name in LIT_COUNT_FIELDS}


def shade_table(table: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """float64 (n, channels): each id's row of ``table`` (rows, channels), -1
    taking the last (the background's); an id out of range is a ValueError
    (csrc/shade.c).  For a map of 160x120 this is some three times as fast
    as numpy's take(), which wants native indices made first."""
    table = _as_c(table, np.float64, table.shape[1:], "table")
    if table.ndim != 2 or not 1 <= table.shape[1] <= 4 or not len(table):
        raise ValueError(f"table: expected shape (rows, 1 to 4), got {table.shape}")
    ids = np.ravel(ids)
    if ids.dtype != np.int32 and len(ids) and ids.dtype.kind in "iu" and not np.can_cast(ids.dtype, np.int32):
        if ids.min() < -1 or ids.max() > len(table) - 2:  # (before the cast would wrap them)
            raise ValueError(f"shade_table: an id out of -1 .. {len(table) - 2}")
    ids = _as_c(ids, np.int32, (), "ids")
    out = np.empty((len(ids), table.shape[1]))
    status = lib.ht_shade_table(ffi.from_buffer("double[]", table), len(table), table.shape[1],
                                ffi.from_buffer("int32_t[]", ids), len(ids), ffi.from_buffer("double[]", out))
    if status == lib.HT_ERR_ARGUMENT:
        raise ValueError(f"shade_table: an id out of -1 .. {len(table) - 2}")
    _check("ht_shade_table", status)
    return out


RELATIONS = {lib.HT_DISJOINT: "disjoint", lib.HT_INTERSECTING: "intersecting",
             lib.HT_SURROUNDING: "surrounding"}


def classify(polygons: KernelPolygons, k: int, x0: float, y0: float, size: float) -> str:
    """The paper's relation of polygon k to the square [x0, x0+size] x [y0, y0+size]."""
    c = _CPolygons(polygons)
    r = lib.ht_classify(c.struct, k, x0, y0, size)
    if r < 0:
        raise IndexError(f"polygon {k} out of range or square size {size} not positive")
    return RELATIONS[r]


def winding(polygons: KernelPolygons, k: int, x: float, y: float) -> int:
    """Nonzero-rule winding number of polygon k around (x, y)."""
    c = _CPolygons(polygons)
    return int(lib.ht_winding(c.struct, k, x, y))


class Projection(NamedTuple):
    """What ht_project wrote: the screen polygons kept, and counts of the rest."""

    xy: np.ndarray            # float64 (n_vertices, 2), pixels, y down
    offsets: np.ndarray       # int64 (n + 1,)
    planes: np.ndarray        # float64 (n, 3), depth key A x + B y + C
    normals: np.ndarray       # float64 (n, 3), unit normals in view space
    h: np.ndarray             # float64 (n,), normals . X = h in view space
    source: np.ndarray        # int64 (n,), input index of each polygon kept
    dropped: int              # no area, edge-on, or a depth key that overflowed
    culled_behind: int        # wholly behind the near plane
    culled_outside: int       # wholly off the image
    culled_hidden: int        # marked in ``hidden``


def view_struct(view):
    """The ht_view of a camera.View (or anything with its fields), checked."""
    eye, basis = [float(c) for c in view.eye], [float(c) for c in np.ravel(view.basis)]
    scalars = [float(view.near), float(view.ax), float(view.bx), float(view.ay), float(view.by)]
    if not all(math.isfinite(c) for c in eye + basis + scalars):
        raise ValueError("the view's eye, axes and scales must be finite")
    v = ffi.new("ht_view *")
    v.eye, v.basis = eye, basis
    v.near, v.ax, v.bx, v.ay, v.by = scalars
    v.width, v.height = view.width, view.height
    v.perspective = int(bool(view.perspective))
    return v


def outline_length(xy: np.ndarray, offsets: np.ndarray, width: int, height: int) -> float:
    """The summed length of screen polygons' edges, each point held to the
    image [0, width] x [0, height] first (csrc/project.c)."""
    xy = _as_c(xy, np.float64, (2,), "xy")
    offsets = _as_c(offsets, np.int64, (), "offsets")
    if len(offsets) < 1 or offsets[-1] != len(xy):
        raise ValueError(f"offsets: expected them to end at the {len(xy)} points")
    length = ffi.new("double *")
    status = lib.ht_outline_length(ffi.from_buffer("double[]", xy) if len(xy) else ffi.NULL, len(xy),
                                   ffi.from_buffer("int64_t[]", offsets), len(offsets) - 1,
                                   int(width), int(height), length)
    if status == lib.HT_ERR_ARGUMENT:
        raise ValueError("outline_length: offsets not from 0 and in order, or no picture")
    _check("ht_outline_length", status)
    return float(length[0])


def project(points: np.ndarray, offsets: np.ndarray, view,
            hidden: Optional[np.ndarray] = None, threads: int = 1) -> Projection:
    """World polygons (points (m, 3), offsets (n+1,)) to screen polygons (csrc/project.c).

    ``view`` is a camera.View; ``hidden`` (bool (n,)) marks polygons to leave
    out; ``threads`` (1 to 64) share the polygons, with the same output on
    any number.  camera.project_polygons gives the rules.
    """
    if not 1 <= threads <= 64:
        raise ValueError(f"threads must be from 1 to 64, got {threads}")
    points = _as_c(points, np.float64, (3,), "points")
    offsets = _as_c(offsets, np.int64, (), "offsets")
    n = len(offsets) - 1
    if n < 0:
        raise ValueError("offsets: expected at least one value (0 for no polygons)")
    if offsets[-1] != points.shape[0]:
        raise ValueError(f"offsets end at {offsets[-1]}, but there are {points.shape[0]} points")
    v = getattr(view, "kernel_struct", None) or view_struct(view)
    size = lib.ht_project_scratch_size(ffi.from_buffer("int64_t[]", offsets), n, points.shape[0], threads)
    if n and size == 0:
        raise ValueError("offsets must start at 0 and give every polygon 3 points or more")
    scratch = scratch_bytes(size)
    flags = ffi.NULL
    if hidden is not None:
        hidden = np.ascontiguousarray(hidden, dtype=np.bool_)
        if hidden.shape != (n,):
            raise ValueError(f"hidden: expected shape ({n},), got {hidden.shape}")
        flags = ffi.from_buffer("uint8_t[]", hidden.view(np.uint8))
    out_offsets = np.empty(n + 1, dtype=np.int64)
    planes = np.empty((n, 3))
    normals = np.empty((n, 3))
    h = np.empty(n)
    source = np.empty(n, dtype=np.int64)
    # Room for every point, and for the points cutting at the near plane
    # adds (half a polygon's at most): again with that room if short (each
    # thread has room for its own polygons' points and a share of the rest).
    for room in (points.shape[0] + 64, 2 * points.shape[0] + 2):
        xy = np.empty((room, 2))
        out = ffi.new("ht_projection *")
        out.xy = ffi.from_buffer("double[]", xy)
        out.xy_capacity = room
        out.offsets = ffi.from_buffer("int64_t[]", out_offsets)
        out.planes = ffi.from_buffer("double[]", planes)
        out.normals = ffi.from_buffer("double[]", normals)
        out.h = ffi.from_buffer("double[]", h)
        out.source = ffi.from_buffer("int64_t[]", source)
        status = lib.ht_project(ffi.from_buffer("double[]", points), points.shape[0],
                                ffi.from_buffer("int64_t[]", offsets),
                                n, flags, v, threads, ffi.from_buffer(scratch), size, out)
        if status != lib.HT_ERR_CAPACITY:
            break
    _check("ht_project", status)
    k, m = out.n_polygons, out.n_vertices
    xy, out_offsets, planes = xy[:m], out_offsets[: k + 1], planes[:k]
    # (on the buffers at hand: share_coplanar_planes' checks and conversions
    # were a fifth of this call)
    _share_coplanar(out.planes, out.xy, out.offsets, k, m, view.width, view.height)
    return Projection(xy, out_offsets, planes, normals[:k], h[:k], source[:k],
                      int(out.dropped), int(out.culled_behind), int(out.culled_outside),
                      int(out.culled_hidden))


def share_coplanar_planes(planes: np.ndarray, xy: np.ndarray, offsets: np.ndarray,
                          width: int, height: int) -> int:
    """Give polygons in one plane the plane of the lowest-numbered of them, in
    place (csrc/coplanar.c); returns how many took another's plane.

    planes (n, 3) is C-contiguous float64, written over; xy (m, 2) and
    offsets (n+1,) as for KernelPolygons; width, height: the image's.
    """
    if not (planes.dtype == np.float64 and planes.flags.c_contiguous and planes.flags.writeable
            and planes.ndim == 2 and planes.shape[1:] == (3,)):
        raise ValueError("planes: expected a writeable C-contiguous float64 array of shape (n, 3)")
    xy = _as_c(xy, np.float64, (2,), "xy")
    offsets = _as_c(offsets, np.int64, (), "offsets")
    n = planes.shape[0]
    if len(offsets) != n + 1:
        raise ValueError(f"offsets: expected {n + 1} values, got {len(offsets)}")
    return _share_coplanar(ffi.from_buffer("double[]", planes, require_writable=True),
                           ffi.from_buffer("double[]", xy), ffi.from_buffer("int64_t[]", offsets),
                           n, xy.shape[0], width, height)


def _share_coplanar(planes, xy, offsets, n: int, n_vertices: int, width: int, height: int) -> int:
    """ht_share_coplanar_planes on cffi pointers already checked; how many
    polygons took another's plane."""
    size = lib.ht_coplanar_scratch_size(n)
    scratch = scratch_bytes(size)
    shared = ffi.new("int64_t *")
    status = lib.ht_share_coplanar_planes(planes, xy, offsets, n, n_vertices, width, height,
                                          ffi.from_buffer(scratch), size, shared)
    _check("ht_share_coplanar_planes", status)
    return int(shared[0])


class ClosedSurfaces(NamedTuple):
    """What of the back faces no view changes (ht_find_closed_surfaces): the
    faces' closed, opaque surfaces and each face's normal."""

    surface_of: np.ndarray   # int32 (n,): the face's surface, -1 if on none
    normals: np.ndarray      # float64 (n, 3): twice its fan normal from its first vertex
    surfaces: np.ndarray     # float64 (m, 9): 6 volume, 2 area, box diagonal squared, box lo, box hi


def _back_faces_input(xyz, offsets, eye=(0.0, 0.0, 0.0), forward=(0.0, 0.0, -1.0), perspective=True,
                      near=0.0, opaque=None, thickness=1e-4, threads=1):
    """An ht_back_faces_input over the arrays, and what it must keep alive."""
    xyz = _as_c(xyz, np.float64, (3,), "xyz")
    offsets = _as_c(offsets, np.int64, (), "offsets")
    n = len(offsets) - 1
    if n < 0:
        raise ValueError("offsets: expected at least one value (0 for no polygons)")
    if not 1 <= threads <= 64:
        raise ValueError(f"threads must be from 1 to 64, got {threads}")
    keep_alive = [xyz, offsets]
    s = ffi.new("ht_back_faces_input *")
    s.n_polygons = n
    s.n_vertices = xyz.shape[0]
    s.xyz = ffi.from_buffer("double[]", xyz)
    s.offsets = ffi.from_buffer("int64_t[]", offsets)
    if opaque is not None:
        flags = np.ascontiguousarray(opaque, dtype=np.uint8)
        if flags.shape != (n,):
            raise ValueError(f"opaque: expected shape ({n},), got {flags.shape}")
        keep_alive.append(flags)
        s.opaque = ffi.from_buffer("uint8_t[]", flags)
    s.eye = np.asarray(eye, dtype=np.float64).tolist()
    s.forward = np.asarray(forward, dtype=np.float64).tolist()
    s.near = float(near)
    s.thickness = float(thickness)
    s.perspective = int(bool(perspective))
    s.threads = int(threads)
    return s, keep_alive


def _back_faces_scratch(n: int, n_vertices: int, threads: int) -> tuple:
    size = lib.ht_back_faces_scratch_size(n, n_vertices, threads)
    if size == 0:
        raise ValueError(f"{n} polygons or {n_vertices} vertices out of the kernel's range")
    return scratch_bytes(size), size


def hidden_back_faces(xyz: np.ndarray, offsets: np.ndarray, eye, forward, perspective: bool,
                      near: float, opaque: Optional[np.ndarray] = None,
                      thickness: float = 1e-4, threads: int = 1,
                      surfaces: Optional[ClosedSurfaces] = None) -> np.ndarray:
    """Bool (n,): the back faces of closed surfaces the eye is outside (csrc/closed.c).

    xyz (m, 3) and offsets (n+1,) are world polygons; the view looks from
    ``eye`` along the unit vector ``forward`` and sees depths above ``near``;
    ``opaque`` (bool (n,)) marks the polygons that hide what is behind them
    (all, when None); a surface thinner (volume over area) than ``thickness``
    of its box's diagonal is left whole.  See halftone.closed_surfaces for
    the conditions.  ``threads`` (1 to 64) share the faces; the answer is the
    same on any number.  ``surfaces``: closed_surfaces() of the same
    polygons and ``opaque``, found before (they depend on no view); then
    only the view's part is done.
    """
    s, keep_alive = _back_faces_input(xyz, offsets, eye, forward, perspective, near, opaque, thickness, threads)
    n = s.n_polygons
    hidden = np.zeros(n, dtype=np.uint8)
    if n < 1:
        return hidden.view(np.bool_)
    count = ffi.new("int64_t *")
    if surfaces is None:
        scratch, size = _back_faces_scratch(n, s.n_vertices, threads)
        status = lib.ht_hidden_back_faces(s, ffi.from_buffer(scratch), size,
                                          ffi.from_buffer("uint8_t[]", hidden), count)
        _check("ht_hidden_back_faces", status)
        return hidden.view(np.bool_)  # (0 or 1 each)
    surface_of = _as_c(surfaces.surface_of, np.int32, (), "surface_of")
    normals = _as_c(surfaces.normals, np.float64, (3,), "normals")
    table = _as_c(surfaces.surfaces, np.float64, (9,), "surfaces")
    if surface_of.shape != (n,) or normals.shape != (n, 3) or len(table) > n:
        raise ValueError(f"surfaces: not those of these {n} polygons")
    cs = ffi.new("ht_closed_surfaces *")
    cs.surface_of = ffi.from_buffer("int32_t[]", surface_of)
    cs.normals = ffi.from_buffer("double[]", normals)
    cs.surfaces = ffi.from_buffer("ht_closed_surface[]", table) if len(table) else ffi.NULL
    cs.n_surfaces = len(table)
    size = lib.ht_back_faces_view_scratch_size(len(table), threads)
    scratch = scratch_bytes(size)
    status = lib.ht_back_faces_in_view(s, cs, ffi.from_buffer(scratch), size,
                                       ffi.from_buffer("uint8_t[]", hidden), count)
    if status == lib.HT_ERR_ARGUMENT:
        raise ValueError("surfaces: a face's surface number out of range")
    _check("ht_back_faces_in_view", status)
    return hidden.view(np.bool_)


def closed_surfaces(xyz: np.ndarray, offsets: np.ndarray, opaque: Optional[np.ndarray] = None,
                    threads: int = 1) -> ClosedSurfaces:
    """The closed, opaque surfaces of world polygons (xyz, offsets), which
    no view changes (csrc/closed.c), for hidden_back_faces(surfaces=...)."""
    s, keep_alive = _back_faces_input(xyz, offsets, opaque=opaque, threads=threads)
    n = s.n_polygons
    surface_of = np.empty(n, dtype=np.int32)
    normals = np.empty((n, 3))
    table = np.empty((n, 9))
    if n < 1:
        return ClosedSurfaces(surface_of, normals, table)
    scratch, size = _back_faces_scratch(n, s.n_vertices, threads)
    out = ffi.new("ht_closed_surfaces *")
    out.surface_of = ffi.from_buffer("int32_t[]", surface_of)
    out.normals = ffi.from_buffer("double[]", normals)
    out.surfaces = ffi.from_buffer("ht_closed_surface[]", table)
    status = lib.ht_find_closed_surfaces(s, ffi.from_buffer(scratch), size, out)
    _check("ht_find_closed_surfaces", status)
    return ClosedSurfaces(surface_of, normals, table[: out.n_surfaces].copy())

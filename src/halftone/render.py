"""The pipeline: parsed scene -> screen polygons -> display file -> picture.

``render(scene, options)`` is what the CLI calls and what a Python user calls;
each phase hands the next a plain value and is timed for ``--stats``.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from halftone import kernel
from halftone.camera import make_view, project_polygons
from halftone.display_file import DisplayFile
from halftone.limits import Limits, current_limits
from halftone.scene import Scene
from halftone.antialias import composite, fragment_pixels
from halftone.closed_surfaces import closed_surfaces, hidden_back_faces
from halftone.shading import opaque_polygons, point_values, polygon_values, shade, translucent_polygons

#: The decision procedure used unless asked otherwise: the one that wins the
#: benchmark on most scenes (README, "The three decision procedures").
DEFAULT_METHOD = "edge"


@dataclass(frozen=True)
class RenderOptions:
    """How to render; None means "as the scene says"."""

    width: Optional[int] = None
    height: Optional[int] = None
    method: str = DEFAULT_METHOD          # the decision procedure: "quad", "edge" or "scanline"
    devices: kernel.Devices = kernel.Devices()   # the inherited-information devices in use
    threads: Optional[int] = None         # threads for geometry, subdivision, scan, shading (None: automatic); same picture for any number
    max_threads: Optional[int] = None     # the most the automatic choice may take (a batch shares the cores out)
    aa: object = 0                        # anti-aliasing: 0..8 levels below pixel size, or "exact"
    mode: Optional[str] = None            # display mode: "lines", "gray", "color", "specular", "flat" (modes.py)
    falloff: Optional[str] = None         # every material's falloff: "none", "r", "r2", "sqrt"
    highlight: Optional[str] = None       # every material's highlight: "paper", "phong", "blinn"
    bit_depth: Optional[int] = None       # PNG samples: 8 or 16 (the scene's bit_depth by default)
    cull: bool = True                     # leave out back faces of closed surfaces (closed_surfaces.py)


@dataclass(frozen=True)
class RenderResult:
    image: np.ndarray            # float64 in [0, 1]: (h, w) when gray, else (h, w, 3)
    ids: np.ndarray              # int32 (h, w): scene index of the polygon seen at each pixel centre, -1 none
    display_file: DisplayFile
    stats: dict = field(default_factory=dict)
    bit_depth: int = 8           # bits per PNG sample the picture is meant for (image.encode_picture)


#: Below this many polygons the subdivision takes well under a millisecond
#: and starting threads would cost more than they share out.
THREADS_MIN_POLYGONS = 256
#: The same with anti-aliasing, where each edge pixel is work enough: a
#: second thread costs some 0.15 ms and pays from about a millisecond of
#: subdivision.  Measured at 160x120, --aa 1 to exact, 1 thread against 2:
#: 6 and 10 polygons 6-27% slower on two, 16 polygons 3-17% faster, 49
#: polygons 14-33% faster.  Below some 7000 pixels the tiles are too few to
#: share out evenly: at 64x48, 49 polygons --aa exact were 40% slower on two,
#: from 96x72 on 8-32% faster.
THREADS_MIN_POLYGONS_AA = 16
THREADS_MIN_PIXELS_AA = 96 * 72
#: From this many polygons a pixel on, one thread too, without anti-aliasing:
#: each thread's tiles start from a copy of the polygon lists, which then
#: costs more than the tiles share out (measured on the benchmark's meshes:
#: even at 0.7 to 0.9 polygons a pixel, faster from 0.4 down).  With it,
#: each edge pixel is work enough (--aa exact 10-30% faster on two threads
#: at 1 to 2.3 polygons a pixel).
THREADS_MAX_POLYGONS_PER_PIXEL = 0.75
#: Fewer polygons take threads too when their outlines are long and
#: crowded, at least this many pixels and this many times the picture's
#: side (the square root of its pixels): the subdivision's work is in the
#: squares along the edges, and costs most where edges run close together
#: (long straight ones far apart the edge method takes whole, in large
#: squares).  Measured, the subdivision alone, one thread against two:
#: few_large and cubes (outlines 11-16 sides long) 0.17-0.41 ms against
#: 0.23-0.44 at 160x120 to 1024x1024; interpenetrating (27-31) at 160x120
#: 0.34 against 0.31 (the whole render 0.66-0.67 against 0.69-0.71: an
#: outline of 3700), at 512x512 0.66 against 0.54-0.56, at 1024x1024 0.81
#: against 0.65; slivers (66-76) 0.70 against 0.54-0.56 at 160x120 and 5.0
#: against 3.2-3.3 at 1024x1024.  With the kernel's threads kept between
#: calls (csrc/memory.c), the whole render at 160x120, best of 400 with the
#: caches cold, one thread against two: interpenetrating 0.58 against
#: 0.48-0.50 ms (scan lines; 0.59-0.61 against 0.53-0.54 with the edge
#: method), few_large 0.39-0.42 against 0.44-0.48, cubes 0.43-0.48 against
#: 0.45-0.49: from 3000 (6000 before the pool), and then the sides decide.
THREADS_MIN_OUTLINE = 3000
THREADS_MIN_OUTLINE_SIDES = 24
#: The scan takes the subdivision's threads from this many pixels, one
#: below.  Measured, the scan alone, one thread against two: 240x240 0.11
#: against 0.17-0.22 ms, 320x320 a tie, 512x512 0.26-0.28 against 0.22-0.24
#: (6 polygons) and 2.1 against 1.9 (100k), 1024x1024 0.78 against 0.52 and
#: 7.4 against 5.5-6.1.  But where the subdivision took one thread (a scene
#: of few polygons), the whole render of 512x512 was slower with the scan on
#: two (few_large 2.09-2.16 against 1.90-2.08 ms: the shading then reads a
#: map another core wrote), so the scan does not take more than it.
SCAN_THREADS_MIN_PIXELS = 320 * 320
#: The lit modes' shading takes every core from this many pixels (or
#: anti-aliased fragments), one below: its work is a pixel's, whatever the
#: scene's polygons.  Measured, the shading alone, one thread against two:
#: 160x120 cubes 0.15 against 0.17 ms, meshes 0.31 against 0.21,
#: extensions (three lights, fog) 1.18 against 0.65; 512x384 1.6 against
#: 1.0, 3.2 against 1.8 and 12.2 against 6.3.
SHADE_THREADS_MIN_PIXELS = 128 * 128


def available_cores() -> int:
    """The cores this process may run on (its affinity, not the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return max(1, os.cpu_count() or 1)


def automatic_threads(n_polygons: int, pixels: int, aa=0, outline: Optional[float] = None) -> int:
    """Threads for one subdivision of n_polygons over a picture of ``pixels``:
    one per core, but one for small scenes (unless their ``outline``, the
    length of their edges in the picture, is long and crowded and the
    picture has tiles enough to share out), for small anti-aliased pictures,
    and (without anti-aliasing) for small pictures of many polygons."""
    if aa in (0, "0"):
        if n_polygons >= THREADS_MAX_POLYGONS_PER_PIXEL * pixels:
            return 1
        long_outline = (outline is not None and outline >= THREADS_MIN_OUTLINE
                        and outline >= THREADS_MIN_OUTLINE_SIDES * math.sqrt(pixels)
                        and pixels >= THREADS_MIN_PIXELS_AA)
        if n_polygons < THREADS_MIN_POLYGONS and not long_outline:
            return 1
    elif n_polygons < THREADS_MIN_POLYGONS_AA or pixels < THREADS_MIN_PIXELS_AA:
        return 1
    return min(64, available_cores())


def scan_threads(pixels: int, threads: int) -> int:
    """Threads for scanning a picture of ``pixels`` after a subdivision on ``threads``: one for small pictures."""
    return threads if pixels >= SCAN_THREADS_MIN_PIXELS else 1


def _every_core_from(work: int, minimum: int, options: "RenderOptions") -> int:
    """The render's own threads, if it names them; else every core (up to
    the batch's share) for ``work`` of ``minimum`` or more, one below."""
    if options.threads is not None:
        return options.threads
    if work < minimum:
        return 1
    cores = min(64, available_cores())
    return max(1, min(cores, options.max_threads)) if options.max_threads is not None else cores


def shade_threads(pixels: int, options: "RenderOptions") -> int:
    """Threads for shading ``pixels`` pixels (or fragments) in a lit mode:
    every core from SHADE_THREADS_MIN_PIXELS (see _every_core_from)."""
    return _every_core_from(pixels, SHADE_THREADS_MIN_PIXELS, options)


#: Scene polygons from which the geometry (welding, matching edges and the
#: pass over the faces for the back faces; the projection) is shared among
#: the cores.  Measured on tori at 160x120 with the pass over the faces and
#: the projection shared, one thread against two: 1.13 against 1.19 ms at
#: 10k triangles, 2.12 against 2.04 at 20k, 3.19 against 2.86 at 30k, 10.5
#: against 8.6 at 100k.
GEOMETRY_THREADS_MIN_POLYGONS = 24000


def geometry_threads(n_polygons: int, options: "RenderOptions") -> int:
    """Threads for the world-space geometry of ``n_polygons`` scene polygons:
    every core from GEOMETRY_THREADS_MIN_POLYGONS (see _every_core_from)."""
    return _every_core_from(n_polygons, GEOMETRY_THREADS_MIN_POLYGONS, options)


def outline_length(xy: np.ndarray, offsets: np.ndarray, width: int, height: int) -> float:
    """The summed length, in pixels, of the edges of screen polygons (xy,
    offsets) in the picture: their points held to it first, which shortens
    what lies outside it to its border and never lengthens an edge.  In C
    (kernel.outline_length): in numpy its ten calls took some 50
    microseconds of a small render, with the caches cold."""
    return kernel.outline_length(xy, offsets, width, height)


def image_size(scene: Scene, options: RenderOptions, limits: Optional[Limits] = None) -> tuple[int, int]:
    width = options.width if options.width is not None else scene.width
    height = options.height if options.height is not None else scene.height
    if limits is None:
        limits = current_limits()  # HALFTONE_MAX_SIDE, HALFTONE_MAX_PIXELS override the defaults
    for name, value in (("width", width), ("height", height)):
        if not 1 <= value <= limits.max_side:
            raise ValueError(f"{name} must be from 1 to {limits.max_side}, got {value}")
    if width * height > limits.max_pixels:
        raise ValueError(f"{width}x{height} is over the limit of {limits.max_pixels} pixels (HALFTONE_MAX_PIXELS)")
    return width, height


def _scene_closed_surfaces(scene: Scene, opaque: Optional[np.ndarray], threads: int):
    """closed_surfaces() of a scene's polygons, found once a scene and kept
    on it (its arrays are read-only): a scene rendered again, at any size,
    only finds which faces look away.  ``opaque`` must be
    opaque_polygons(scene, mode): None, or the one mask ~scene.translucent
    (the key tells the two apart)."""
    key = ("closed_surfaces", opaque is None)
    found = scene.derived.get(key)
    if found is None:
        found = closed_surfaces(scene.vertices, scene.offsets, opaque, threads=threads)
        for a in found:
            a.flags.writeable = False  # (shared by every render of the scene)
        scene.derived[key] = found
    return found


def render(scene: Scene, options: Optional[RenderOptions] = None) -> RenderResult:
    options = options or RenderOptions()
    limits = current_limits()  # (the environment read once: a few microseconds a time)
    width, height = image_size(scene, options, limits)
    times = {}

    t = time.perf_counter()
    view = scene.derived.get(("view", width, height))
    if view is None:  # (a View is immutable: one a scene and size)
        view = scene.derived[("view", width, height)] = make_view(scene.camera, width, height)
    hidden = None
    geometry_on = geometry_threads(scene.n_polygons, options)
    if options.cull:
        opaque = opaque_polygons(scene, options.mode)
        surfaces = _scene_closed_surfaces(scene, opaque, threads=geometry_on)
        if len(surfaces.surfaces):  # (a scene with no closed surface has nothing to ask of the view)
            hidden = hidden_back_faces(scene.vertices, scene.offsets, view, opaque, limits=limits,
                                       threads=geometry_on, surfaces=surfaces)
    screen = project_polygons(scene.vertices, scene.offsets, view, hidden, threads=geometry_on)
    times["geometry"] = time.perf_counter() - t

    t = time.perf_counter()
    translucent = translucent_polygons(scene, screen, options.mode)
    n_kernel = screen.kernel.n_polygons
    if options.threads is not None:
        threads = options.threads
    else:
        outline = None  # (only where it decides, and cheap: a small scene's)
        if options.aa in (0, "0") and n_kernel < THREADS_MIN_POLYGONS:
            outline = outline_length(screen.kernel.xy, screen.kernel.offsets, width, height)
        threads = automatic_threads(n_kernel, width * height, options.aa, outline)
        if options.max_threads is not None:
            threads = max(1, min(threads, options.max_threads))
    if not 1 <= threads <= 64:
        raise ValueError(f"threads must be from 1 to 64, got {threads}")
    try:
        entries, segments, fragments, sub, layers = kernel.subdivide(
            screen.kernel, width, height, method=options.method, devices=options.devices,
            threads=threads, aa=options.aa, translucent=translucent)
    except ValueError as e:  # options this scene cannot take: say which scene
        raise ValueError(f"{scene.source}: {e}") from None
    times["kernel"] = time.perf_counter() - t

    t = time.perf_counter()
    scan_on = threads if options.threads is not None else scan_threads(width * height, threads)
    kernel_ids = kernel.scan(entries, width, height, segments, threads=scan_on)
    times["scan"] = time.perf_counter() - t

    t = time.perf_counter()
    # Kernel polygon numbers back to the scene's indices, for the map and the
    # display file: the same numbers when every polygon went to the kernel
    # (the projection keeps them in order), so nothing to look up then.  The
    # records are copied either way: the kernel's are views of buffers with
    # room for a record per pixel, which a result kept would keep whole.
    scene_entries = entries.copy()
    if len(screen.source_index) == scene.n_polygons:
        ids = kernel_ids
        scene_segments, scene_fragments = kernel.copy_records(segments), kernel.copy_records(fragments)
    else:
        lookup = screen.scene_lookup()
        ids = np.take(lookup, kernel_ids)  # -1 takes the last (and one out of range raises)
        scene_entries[:, 4] = np.take(lookup, entries[:, 4])
        scene_segments = kernel.renumbered(segments, ("left", "right"), lookup)
        scene_fragments = kernel.renumbered(fragments, ("polygon",), lookup)
    shading_stats = {}
    table = polygon_values(scene, options.mode)  # flat: each polygon's one value, by scene numbers
    image = shade(scene, screen, kernel_ids, mode=options.mode, falloff=options.falloff,
                  highlight=options.highlight, stats=shading_stats,
                  entries=entries if layers is not None else None, layers=layers,
                  threads=shade_threads(width * height, options), table=table, ids=ids)
    if len(fragments):
        if table is not None:  # (no value a fragment to make)
            composite(image, scene_fragments, table=table)
        else:
            values = point_values(scene, screen, fragment_pixels(fragments, width), fragments["polygon"],
                                  width, mode=options.mode, falloff=options.falloff,
                                  highlight=options.highlight,
                                  threads=shade_threads(len(fragments), options))
            composite(image, fragments, values)
    times["shade"] = time.perf_counter() - t

    stats = {
        "width": width,
        "height": height,
        "polygons": scene.n_polygons,
        "polygons_dropped": screen.dropped,
        "polygons_culled": {"behind_eye": screen.culled_behind, "off_image": screen.culled_outside,
                            "hidden_back_faces": screen.culled_hidden,
                            "between_pixel_centres": sub.between_pixel_centres},
        "method": options.method,
        "threads": threads,
        "squares_per_level": sub.squares_per_level,
        "polygons_per_level": sub.polygons_per_level,
        **sub.counts,
        "aa": options.aa,
        "display_file": {"squares": len(entries), "segments": len(segments),
                         "fragments": len(fragments)},
        "shading": shading_stats,
        "time_s": times,
    }
    display_file = DisplayFile(scene_entries, width, height, segments=scene_segments,
                               fragments=scene_fragments)
    return RenderResult(image=image, ids=ids, display_file=display_file, stats=stats,
                        bit_depth=options.bit_depth or scene.bit_depth)

"""Shading: the display file's picture under the scene's display mode.

The paper's scanner puts each polygon's shading function into effect along
the scan line from each display-file point until the next.  Here the map the
scan made is read in raster order (csrc/shade.c): every pixel takes its
polygon's once-per-polygon value from a table (the value of every polygon
whose shading does not vary over it, and the background), and the pixels of
polygons whose shading does vary (a point light's distance and angle, a
view-dependent highlight, fog) are evaluated at their centres, and only
those.  The formulas, and the terms built once per polygon, are in
``lighting.py``; ``lines`` mode (Figure 5a) is ``lines.py`` and computes no
lighting at all.  A gray picture is shaded in one channel.  Values leave the
display's range 0..1 only through the materials' constants; they are
clamped, and counted for ``--stats``.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from halftone import kernel
from halftone.camera import ScreenPolygons
from halftone.composite import LayerTable, TransparencyError, composite, translucent
from halftone.lighting import LightingModel, to_channels
from halftone.lines import line_points
from halftone.overlay import Canvas, draw
from halftone.scene import Scene

def resolve_mode(scene: Scene, mode: Optional[str] = None) -> str:
    """The display mode: as asked, else the scene's, else gray or color by its colours."""
    mode = mode or scene.mode
    if mode is None:
        mode = "gray" if scene.is_gray else "color"
    return mode


def picture_channels(scene: Scene, mode: str) -> int:
    """1 for a gray picture, 3 for colour."""
    if mode == "gray":
        return 1
    if mode == "lines":
        style = scene.line_style
        rgb = np.stack([style.line_rgb(), style.background_rgb()] + [item.color for item in scene.overlay])
        return 1 if np.all(rgb == rgb[:, :1]) else 3
    return 1 if scene.is_gray else 3


def shade(scene: Scene, screen: ScreenPolygons, kernel_ids: np.ndarray, *,
          mode: Optional[str] = None, falloff: Optional[str] = None, highlight: Optional[str] = None,
          stats: Optional[dict] = None, entries: Optional[np.ndarray] = None,
          layers: Optional[LayerTable] = None, threads: int = 1,
          table: Optional[np.ndarray] = None, ids: Optional[np.ndarray] = None) -> np.ndarray:
    """The picture in [0, 1]: (height, width) when gray, else (height, width, 3).

    ``kernel_ids`` is the scanned map of screen polygon numbers (-1: background).
    ``mode``, ``falloff`` and ``highlight`` override the scene's; what was
    evaluated goes into ``stats`` (a dict) if given.  Translucent polygons
    need the display file's square records ``entries`` (kernel numbers) and
    their ``layers`` (composite.py).  The lit modes evaluate their pixels on
    ``threads`` threads (the same picture on any number).  ``table`` and
    ``ids``: flat mode's polygon_values and the map in scene numbers, when
    the caller has them already.
    """
    mode = resolve_mode(scene, mode)
    channels = picture_channels(scene, mode)
    height, width = kernel_ids.shape
    info = {"mode": mode, "channels": channels}
    if mode == "lines":
        image = _lines(scene, screen, kernel_ids, channels, info)
    elif mode == "flat":
        image = _flat(scene, screen, kernel_ids, channels, info, table, ids)
    else:
        image = _lit(scene, screen, kernel_ids, mode, channels, falloff, highlight, info, entries, layers,
                     threads)
    if scene.overlay:
        info["overlay"] = _overlay(scene, screen, kernel_ids, image, channels, mode)
    if stats is not None:
        stats.update(info)
    return _shape(image, height, width, channels == 1)


def _lines(scene, screen, kernel_ids, channels, info) -> np.ndarray:
    style = scene.line_style
    height, width = kernel_ids.shape
    points = line_points(kernel_ids, screen.kernel.planes)
    image = np.empty((height * width, channels))
    image[...] = to_channels(style.background_rgb(), channels)
    image[points.ravel()] = to_channels(style.line_rgb(), channels)
    info.update({"lighting": False, "points_drawn": int(np.count_nonzero(points))})
    return image


def translucent_polygons(scene: Scene, screen: ScreenPolygons, mode: Optional[str] = None):
    """Bool (n,) of the screen polygons the kernel must layer (opacity < 1), or None."""
    if resolve_mode(scene, mode) == "lines" or len(screen.source_index) == 0:
        return None
    see_through = scene.translucent
    if see_through is None:
        return None
    mask = see_through[screen.source_index]
    return mask if mask.any() else None


def opaque_polygons(scene: Scene, mode: Optional[str] = None) -> Optional[np.ndarray]:
    """Bool (n,) of the scene polygons that hide what is behind them, or None when all do."""
    if resolve_mode(scene, mode) == "lines" or scene.n_polygons == 0:
        return None
    see_through = scene.translucent
    return None if see_through is None else ~see_through


def _lit(scene, screen, kernel_ids, mode, channels, falloff, highlight, info, entries, layers,
         threads=1) -> np.ndarray:
    height, width = kernel_ids.shape
    model = LightingModel.build(scene, screen, mode, channels, falloff=falloff, highlight=highlight)
    if layers is None and translucent(model.opacity) is not None:
        raise TransparencyError(
            f"{scene.source}: translucent polygons (opacity < 1) need the kernel's layer table "
            "(kernel.subdivide(translucent=...)), which this build of the kernel does not provide yet")
    image = np.empty((height * width, channels))
    # Every pixel in raster order, in C: its polygon's row of the table, or
    # where its shading varies the functions at its centre (shade.c).
    _, clamped = model.values(None, kernel_ids, width, out=image, threads=threads)
    per_pixel = model.evaluated_pixels
    runs = height + int(np.count_nonzero(kernel_ids[:, 1:] != kernel_ids[:, :-1]))
    if layers is not None:
        info["translucent"] = composite(model, image, entries, layers, width)
        outside = (image < 0.0) | (image > 1.0)
        if outside.any():
            np.clip(image, 0.0, 1.0, out=image)
    info.update({
        "lighting": True,
        "runs": runs,
        "pixels_per_polygon": int(np.count_nonzero(kernel_ids >= 0)) - per_pixel,
        "pixels_per_pixel": per_pixel,
        "evaluated": {
            "falloff": sorted({f for f in _names(model.falloff, "falloff") if f != "none"}),
            "highlight": sorted(_names(model.highlight[model.W > 0], "highlight")) if model.specular else [],
            "fog": model.fog is not None,
            **model.counts,
        },
        "pixels_clamped": clamped,
    })
    return image


def _overlay(scene, screen, kernel_ids, image, channels, mode) -> dict:
    fog = None
    atmosphere = scene.atmosphere
    if mode != "lines" and atmosphere is not None and not atmosphere.is_clear:
        density = atmosphere.density if channels == 3 else to_channels(atmosphere.density, 1)
        fog = (atmosphere, to_channels(atmosphere.fog_rgb(scene.background), channels), density)
    canvas = Canvas(image, kernel_ids, screen, channels, to_channels, fog)
    draw(scene.overlay, canvas, scene)
    np.clip(image, 0.0, 1.0, out=image)
    return {"items": len(scene.overlay), "pixels_drawn": canvas.drawn, "pixels_hidden": canvas.hidden}


def _names(codes: np.ndarray, kind: str) -> set:
    from halftone.materials import FALLOFFS, HIGHLIGHTS, distinct

    names = FALLOFFS if kind == "falloff" else HIGHLIGHTS
    return {names[c] for c in distinct(codes)}


def _dot(vectors: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products, summed in a fixed order (no BLAS): same bits everywhere."""
    return vectors[:, 0] * v[0] + vectors[:, 1] * v[1] + vectors[:, 2] * v[2]


def _shape(image: np.ndarray, height: int, width: int, gray: bool) -> np.ndarray:
    return image.reshape(height, width) if gray else image.reshape(height, width, 3)


def _flat_table(scene: Scene, channels: int) -> np.ndarray:
    """Each scene polygon's own colour, and the background last (read-only, kept on the scene)."""
    table = scene.derived.get(("flat_table", channels))
    if table is None:  # (contiguous: the kernel reads it as it is)
        table = np.ascontiguousarray(np.concatenate([scene.colors, scene.background[None, :]])[:, :channels])
        table.flags.writeable = False
        scene.derived[("flat_table", channels)] = table
    return table


def scene_numbers(screen: ScreenPolygons, kernel_ids: np.ndarray, n_scene: int) -> np.ndarray:
    """Screen (kernel) polygon numbers as scene ones, int32, -1 kept."""
    if len(screen.source_index) == n_scene:
        return kernel_ids  # every polygon went to the kernel, in order (the projection keeps it)
    return np.take(screen.scene_lookup(), kernel_ids)  # -1 takes the last (and one out of range raises)


def _flat(scene, screen, kernel_ids, channels, info, table=None, ids=None) -> np.ndarray:
    """`flat` mode: every polygon exactly its colour, no lighting (the error benchmark's)."""
    info.update({"lighting": False})
    if table is None:
        table = _flat_table(scene, channels)
    if ids is None:
        ids = scene_numbers(screen, kernel_ids, scene.n_polygons)
    # (by scene numbers: a table for the screen's polygons was a gather of
    # all the colours of those kept, 0.4 ms a render of mesh_100k)
    return kernel.shade_table(table, ids)


def polygon_values(scene: Scene, mode: Optional[str] = None) -> Optional[np.ndarray]:
    """(n + 1, channels): each scene polygon's value wherever it is seen, and
    the background's last, for a mode that gives a polygon one value all
    over (flat); None for the others, whose values point_values gives.
    Indexed by scene polygon numbers (shade()'s ``ids``)."""
    mode = resolve_mode(scene, mode)
    if mode != "flat":
        return None
    return _flat_table(scene, picture_channels(scene, mode))


def point_values(scene: Scene, screen: ScreenPolygons, pixels: np.ndarray, polygons: np.ndarray,
                 width: int, *, mode: Optional[str] = None, falloff: Optional[str] = None,
                 highlight: Optional[str] = None, threads: int = 1) -> np.ndarray:
    """Value (n, channels) of screen polygon polygons[i] (-1: background) at the
    centre of flat pixel index pixels[i], by the same shading functions as shade():
    what an anti-aliased pixel's fragments are weighted by (on ``threads``
    threads: the same values on any number)."""
    mode = resolve_mode(scene, mode)
    channels = picture_channels(scene, mode)
    if mode == "flat":  # (take() with native indices: four times as fast as indexing with int32)
        numbers = scene_numbers(screen, np.asarray(polygons, dtype=np.int32), scene.n_polygons)
        return np.take(_flat_table(scene, channels), numbers.astype(np.intp), axis=0)
    if mode == "lines":
        raise ValueError("lines mode draws the display file's points; it has nothing to anti-alias")
    model = LightingModel.build(scene, screen, mode, channels, falloff=falloff, highlight=highlight)
    return model.values(pixels, polygons, width, threads=threads)[0]


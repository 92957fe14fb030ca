"""Transparency (the paper's CONCLUSION): translucent polygons composited front to back.

A material's ``opacity`` alpha < 1 makes a polygon translucent: what it shows
is ``alpha s + (1 - alpha) (what is behind)``.  The order comes from the
subdivision: given which polygons are translucent, the kernel subdivides
until, in each display-file square whose polygon is translucent, the
polygons covering it keep one front-to-back order, and it returns that order
as a **layer table** (``LayerTable``): for each such record, its polygons
front to back, down to and including the first opaque one, or -1 for the
background.  Here each layer is shaded with its own polygon's function (per
pixel where it varies, fog per layer) and the layers are added front to back:

    pixel = sum_k (prod_{j<k} (1 - alpha_j)) alpha_k s_k,   alpha = 1 for the last

Each layer's value is clamped to 0..1 first (it is what that surface would
show).  The visible-polygon map stays the hidden-surface answer: the front
polygon, translucent or not.  ``lines`` mode ignores opacity.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from halftone.errors import HalftoneError

BAND_PIXELS = 1 << 14


@dataclass(frozen=True)
class LayerTable:
    """Polygons covering each display-file square record, front to back.

    Record i's layers are ``polygons[offsets[i]:offsets[i + 1]]`` (kernel
    polygon numbers): empty where the record's polygon is opaque (or the
    background); else starting with the record's own polygon and ending with
    the first opaque polygon behind it, or -1 when the background is reached.
    """

    offsets: np.ndarray    # int64 (n_records + 1,)
    polygons: np.ndarray   # int32 (offsets[-1],)


class TransparencyError(HalftoneError):
    """Translucent polygons the renderer cannot order (no layer table from the kernel)."""


def translucent(opacity: np.ndarray) -> Optional[np.ndarray]:
    """Bool (n,) of the screen polygons with opacity < 1, or None when all are opaque."""
    mask = opacity < 1.0
    return mask if mask.any() else None


def check_layers(layers: LayerTable, entries: np.ndarray, opacity: np.ndarray) -> None:
    """The table's promises, checked before use (a broken table is a kernel bug)."""
    offsets, polygons = layers.offsets, layers.polygons
    if len(offsets) != len(entries) + 1 or offsets[0] != 0 or offsets[-1] != len(polygons) \
            or np.any(np.diff(offsets) < 0):
        raise ValueError("layer table: offsets do not match the display file's records")
    counts = np.diff(offsets)
    has = counts > 0
    front = entries[:, 4]
    seen_translucent = (front >= 0) & (opacity[np.maximum(front, 0)] < 1.0)
    if np.any(has != seen_translucent):
        raise ValueError("layer table: a record of a translucent polygon has no layers, or an opaque one has")
    if not has.any():
        return
    if np.any(polygons[offsets[:-1][has]] != front[has]):
        raise ValueError("layer table: a record's first layer is not its own polygon")
    last = polygons[offsets[1:][has] - 1]
    if np.any((last != -1) & (opacity[np.maximum(last, 0)] < 1.0)):
        raise ValueError("layer table: a list does not end with an opaque polygon or the background")


def composite(model, image: np.ndarray, entries: np.ndarray, layers: LayerTable, width: int) -> dict:
    """Replace the pixels of the translucent records of ``image`` ((h*w, ch), in
    place) by their layers added front to back; return counts for --stats."""
    opacity = np.append(model.opacity, 1.0)          # -1, the background, is opaque
    check_layers(layers, entries, model.opacity)
    counts = np.diff(layers.offsets)
    records = np.flatnonzero(counts > 0)
    pixels = layer_values = 0
    if len(records) == 0:
        return {"pixels": 0, "layers_shaded": 0}
    e = entries[records].astype(np.int64)
    areas = e[:, 2] * e[:, 3]
    # Groups of whole records of about BAND_PIXELS pixels: small, reused temporaries.
    ends = np.cumsum(areas)
    group = ends // BAND_PIXELS
    bounds = np.concatenate([[0], np.flatnonzero(np.diff(group)) + 1, [len(records)]])
    for g0, g1 in zip(bounds[:-1], bounds[1:]):
        if g1 <= g0:
            continue
        pix, rid = _record_pixels(e[g0:g1], areas[g0:g1], width)
        rec = records[g0:g1][rid]
        start = layers.offsets[rec]
        depth = counts[rec]
        acc = np.zeros((len(pix), model.channels))
        remaining = np.ones(len(pix))           # what is not yet covered: prod (1 - alpha_j)
        for d in range(int(depth.max())):
            live = np.flatnonzero(depth > d)
            poly = layers.polygons[start[live] + d]
            values, _ = model.values(pix[live], poly, width)
            alpha = opacity[poly]
            acc[live] += (remaining[live] * alpha)[:, None] * values
            remaining[live] *= 1.0 - alpha
            layer_values += len(live)
        image[pix] = acc
        pixels += len(pix)
    return {"pixels": pixels, "layers_shaded": layer_values}


def _record_pixels(e: np.ndarray, areas: np.ndarray, width: int):
    """Flat pixel indices of records (x, y, w, h, ...) and the record of each."""
    rid = np.repeat(np.arange(len(e)), areas)
    local = np.arange(len(rid)) - np.repeat(np.cumsum(areas) - areas, areas)
    w = e[rid, 2]
    row, col = local // w, local % w
    return (e[rid, 1] + row) * width + e[rid, 0] + col, rid

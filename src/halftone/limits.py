"""What a scene may ask for: limits refused up front, and the planarity check.

A renderer that CI jobs trust must refuse absurd input with a clear message
before it allocates anything, rather than exhaust memory or overflow.  Every
limit has a default and an environment variable that overrides it (read at
each load, so a batch's worker processes inherit it):

| limit | default | variable |
|---|---|---|
| pixels on a side | 65536 | ``HALFTONE_MAX_SIDE`` (at most 2^24, the kernel's) |
| pixels in all | 2^26 (64 Mpixel) | ``HALFTONE_MAX_PIXELS`` |
| vertices in all | 2^24 (16.7 million) | ``HALFTONE_MAX_VERTICES`` |
| scene file size | 512 MiB | ``HALFTONE_MAX_FILE_BYTES`` |
| a coordinate's magnitude | 1e100 | ``HALFTONE_MAX_COORDINATE`` |
| non-planarity of a polygon | 1e-5 of its size | ``HALFTONE_PLANARITY`` |

The vertex limit is checked while the polygon list is walked, before any
array is made; the file size before the file is read (JSON of 512 MiB takes
some 3 GiB as Python objects).  Beyond 1e100, products of three coordinates
(a closed surface's volume) would leave the float range; the squared lengths
of normals, products of four, are taken with a scaling that keeps them in it
(vectors.py, and csrc/closed.c).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields
from typing import Mapping, Optional

import numpy as np

from halftone.vectors import vector_lengths

from halftone.errors import HalftoneError

KERNEL_MAX_SIDE = 1 << 24  # HT_MAX_SIDE in csrc/subdivide.c


class LimitError(HalftoneError, ValueError):
    """A limit's environment variable holds no usable value."""


@dataclass(frozen=True)
class Limits:
    max_side: int = 1 << 16
    max_pixels: int = 1 << 26
    max_vertices: int = 1 << 24
    max_file_bytes: int = 1 << 29
    max_coordinate: float = 1e100
    planarity: float = 1e-5


ENVIRONMENT = {
    "max_side": "HALFTONE_MAX_SIDE",
    "max_pixels": "HALFTONE_MAX_PIXELS",
    "max_vertices": "HALFTONE_MAX_VERTICES",
    "max_file_bytes": "HALFTONE_MAX_FILE_BYTES",
    "max_coordinate": "HALFTONE_MAX_COORDINATE",
    "planarity": "HALFTONE_PLANARITY",
}


#: (field, variable, whole number?) for each limit, worked out once: a render
#: reads the limits, and dataclasses.fields() is dear next to the reads.
_VARIABLES = tuple((f.name, ENVIRONMENT[f.name], f.type in ("int", int)) for f in fields(Limits))
_NONE_SET = [None] * len(_VARIABLES)
_DEFAULTS = Limits()


def _environ_keys() -> tuple:
    """The variables' names as os.environ keeps them in its own dict (its
    encodekey: bytes on POSIX), or () where it keeps none."""
    encode = getattr(os.environ, "encodekey", None)
    if not (callable(encode) and isinstance(getattr(os.environ, "_data", None), dict)
            and callable(getattr(os.environ, "decodevalue", None))):
        return ()
    return tuple(encode(name) for _, name, _ in _VARIABLES)


_ENVIRON_KEYS = _environ_keys()


def _variable_texts(environ: Optional[Mapping[str, str]]) -> list:
    """Each limit's variable's text, or None where it is not set."""
    data = getattr(os.environ, "_data", None) if environ is None and _ENVIRON_KEYS else None
    if isinstance(data, dict):
        # os.environ's own dict, looked up by the keys its encodekey makes
        # and read with its decodevalue (CPython's _Environ; os.environ[...]
        # = ... and monkeypatch.setenv keep it): six lookups, where six
        # os.environ.get()s run some thirty Python frames, 10-18
        # microseconds of a small render
        decode = os.environ.decodevalue
        return [None if v is None else decode(v) for v in map(data.get, _ENVIRON_KEYS)]
    environ = os.environ if environ is None else environ
    return [environ.get(name) for _, name, _ in _VARIABLES]


def current_limits(environ: Optional[Mapping[str, str]] = None) -> Limits:
    """The defaults, overridden by any of the HALFTONE_MAX_* variables set."""
    texts = _variable_texts(environ)
    if texts == _NONE_SET:
        return _DEFAULTS  # (as a render finds them, most of the time)
    values = {}
    for (field_name, name, whole), text in zip(_VARIABLES, texts):
        if text is None or text.strip() == "":
            continue
        if whole:
            try:
                value = int(text.strip().replace("_", ""))
            except ValueError:
                raise LimitError(f"{name}: expected a whole number, got {text!r}") from None
            if value < 1:
                raise LimitError(f"{name}: must be at least 1, got {value}")
            if field_name == "max_side" and value > KERNEL_MAX_SIDE:
                raise LimitError(f"{name}: at most {KERNEL_MAX_SIDE} (the kernel's limit), got {value}")
        else:
            try:
                value = float(text)
            except ValueError:
                raise LimitError(f"{name}: expected a number, got {text!r}") from None
            if not (math.isfinite(value) and value > 0):
                raise LimitError(f"{name}: must be a finite number above 0, got {text!r}")
        values[field_name] = value
    return Limits(**values)


def variable(limit: str) -> str:
    """The environment variable of a limit, for messages."""
    return ENVIRONMENT[limit]


# --- Planarity ----------------------------------------------------------------------

def non_planar(vertices: np.ndarray, offsets: np.ndarray, tolerance: float):
    """The first polygon farther from planar than ``tolerance`` of its size, or None.

    Returns ``(polygon, vertex, deviation, size)``: the vertex farthest from
    the polygon's plane (through its centroid, normal by Newell's method, or
    the largest fan cross product where Newell's cancels, as for a bow tie),
    its distance from it, and the polygon's size (its bounding box diagonal).
    Triangles are planar, and polygons with no plane (collinear points) are
    not judged here; they project to nothing.
    """
    counts = np.diff(offsets)
    which = np.flatnonzero(counts > 3)
    if not len(which):
        return None
    take = np.repeat(which, counts[which])
    first = np.repeat(offsets[which], counts[which])
    local_index = np.arange(len(take)) - np.repeat(np.cumsum(counts[which]) - counts[which], counts[which])
    v = vertices[first + local_index]
    starts = np.concatenate([[0], np.cumsum(counts[which])[:-1]])
    n_v = counts[which]
    centroid = np.add.reduceat(v, starts, axis=0) / n_v[:, None]
    d = v - np.repeat(centroid, n_v, axis=0)  # about the centroid: no digits lost far from the origin
    nxt = np.arange(1, len(d) + 1)
    nxt[np.cumsum(n_v) - 1] = starts
    d2 = d[nxt]
    normal = np.stack([np.add.reduceat((d[:, 1] - d2[:, 1]) * (d[:, 2] + d2[:, 2]), starts),
                       np.add.reduceat((d[:, 2] - d2[:, 2]) * (d[:, 0] + d2[:, 0]), starts),
                       np.add.reduceat((d[:, 0] - d2[:, 0]) * (d[:, 1] + d2[:, 1]), starts)], axis=1)
    length = vector_lengths(normal[:, 0], normal[:, 1], normal[:, 2])
    edges2 = np.add.reduceat(((d - d2) ** 2).sum(axis=1), starts)
    for k in np.flatnonzero(length <= 1e-2 * edges2):  # nearly cancelled: try the fan
        p = d[starts[k]:starts[k] + n_v[k]]
        cross = np.cross(p[1:-1] - p[0], p[2:] - p[0])
        cross_lengths = vector_lengths(cross[:, 0], cross[:, 1], cross[:, 2])
        best = int(np.argmax(cross_lengths))
        if cross_lengths[best] > length[k]:
            normal[k], length[k] = cross[best], cross_lengths[best]
    size = np.sqrt(((np.maximum.reduceat(v, starts, axis=0) - np.minimum.reduceat(v, starts, axis=0)) ** 2)
                   .sum(axis=1))
    has_plane = length > 1e-12 * edges2
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = normal / length[:, None]
    distance = np.abs((d * np.repeat(unit, n_v, axis=0)).sum(axis=1))
    deviation = np.maximum.reduceat(distance, starts)
    bad = np.flatnonzero(has_plane & (deviation > tolerance * size))
    if not len(bad):
        return None
    k = bad[0]
    vertex = int(np.argmax(distance[starts[k]:starts[k] + n_v[k]]))
    return int(which[k]), vertex, float(deviation[k]), float(size[k])

"""The fast path of reading a scene file: its polygons decoded straight into typed tuples.

A scene of a hundred thousand triangles is mostly numbers; decoding them into
dicts and lists and then walking those in Python costs more than the JSON
itself.  msgspec decodes ``polygons`` against a schema instead (exactly
``vertices``, at least three [x, y, z] points, and an optional ``color``;
numbers, not booleans or strings), in C, and everything else in the file as
plain JSON.  Any file that does not fit the schema, for whatever reason,
returns None here and is read by the general path, which names the problem.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import chain
from typing import Optional, Tuple, Union

import msgspec
import numpy as np

try:
    from typing import Annotated
except ImportError:  # Python 3.8
    from typing_extensions import Annotated


class _StrictPolygon(msgspec.Struct, forbid_unknown_fields=True):
    vertices: Annotated[list[Tuple[float, float, float]], msgspec.Meta(min_length=3)]
    color: Union[float, Tuple[float, float, float], None] = None


_TOP = msgspec.json.Decoder(dict[str, msgspec.Raw])
_POLYGONS = msgspec.json.Decoder(list[_StrictPolygon])
_ANY = msgspec.json.Decoder()


@dataclass(frozen=True)
class FastPolygons:
    """The ``polygons`` of a scene as arrays (what scene._parse_polygons makes)."""

    vertices: np.ndarray   # float64 (n_vertices, 3)
    counts: np.ndarray     # int64 (n,)
    colors: np.ndarray     # float64 (n, 3)

    def __len__(self) -> int:
        return len(self.counts)


def decode_scene(raw: bytes) -> Optional[dict]:
    """The scene's top-level dict with ``polygons`` as FastPolygons, or None."""
    try:
        top = _TOP.decode(raw)
        polygons = _POLYGONS.decode(top.pop("polygons")) if "polygons" in top else []
        data = {key: _ANY.decode(value) for key, value in top.items()}
    except (msgspec.DecodeError, msgspec.ValidationError, RecursionError, TypeError):
        return None
    n = len(polygons)
    counts = np.fromiter(map(len, (p.vertices for p in polygons)), dtype=np.int64, count=n)
    # Every coordinate through one iterator of floats, into an array of known
    # size: half the time of np.array over a list of 3-tuples, which first
    # works out the nesting (mesh_100k: 27 ms against 57).
    coordinates = chain.from_iterable(chain.from_iterable(p.vertices for p in polygons))
    try:
        vertices = np.fromiter(coordinates, dtype=np.float64, count=3 * int(counts.sum())).reshape(-1, 3)
    except (ValueError, TypeError):  # not what the schema promised: the general path says why
        return None
    colors = np.ones((n, 3))
    for i, p in enumerate(polygons):
        c = p.color
        if c is not None:
            colors[i] = c
    if not (np.isfinite(vertices).all() and ((colors >= 0) & (colors <= 1)).all()):
        return None
    data["polygons"] = FastPolygons(vertices=vertices, counts=counts, colors=colors)
    return data

"""Lines and text in the same picture as the shaded surfaces (the paper's CONCLUSION).

The scene's ``overlay`` key is a list of items, drawn in order over the
picture after shading:

| item | keys (defaults) | what it draws |
|------|-----------------|---------------|
| line | `line`: points; `closed` (false), `width` (1), `color` (1), `space` ("world") | a polyline |
| text | `text`: a string; `at`: a point; `size` (14), `align` ("left"), `color` (1), `space` ("world") | a label |
| axes | `axes`: origin; `length` (1, or [lx, ly, lz]), `labels` (["x", "y", "z"], or []), `width`, `color` (red, green, blue), `size` | three axes and their labels |
| outline | `outline`: "all" or a list of polygon indices; `width`, `color` | the polygons' edges |

``space`` "world" places points in 3-space ([x, y, z]): they are projected
with the camera, clipped at the near plane, fogged like surfaces, and hidden
where a nearer surface covers them: a line's point is drawn where it is not
farther than the polygon seen there, compared at the line's own screen
point against that polygon's plane (so an outline lying on its polygon's
edge is drawn, and one behind another polygon is not).  A label takes the
depth of its anchor.  ``space`` "screen" gives pixel coordinates ([x, y],
y down) and is drawn on top of everything.  Text is Pillow's built-in font
at ``size`` pixels, anti-aliased; lines are ``width`` pixels wide, sampled
at pixel centres like the surfaces.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

_LINE_KEYS = {"line", "closed", "width", "color", "space"}
_TEXT_KEYS = {"text", "at", "size", "align", "color", "space"}
_AXES_KEYS = {"axes", "length", "labels", "width", "color", "size"}
_OUTLINE_KEYS = {"outline", "width", "color"}
_KINDS = {"line": _LINE_KEYS, "text": _TEXT_KEYS, "axes": _AXES_KEYS, "outline": _OUTLINE_KEYS}
ALIGNS = {"left": "lm", "center": "mm", "right": "rm"}
AXIS_COLORS = (np.array([0.9, 0.15, 0.1]), np.array([0.1, 0.7, 0.2]), np.array([0.15, 0.3, 0.95]))
DEPTH_TOLERANCE = 1e-6   # relative, in the depth key: a line on its own polygon is not hidden by it
MAX_WIDTH = 64
MAX_TEXT_SIZE = 512


@dataclass(frozen=True)
class Line:
    points: np.ndarray      # (k, 3) world, or (k, 2) screen
    width: float
    color: np.ndarray       # (3,)
    world: bool


@dataclass(frozen=True)
class Text:
    text: str
    at: np.ndarray          # (3,) world or (2,) screen
    size: int
    anchor: str             # Pillow anchor: "lm", "mm", "rm"
    color: np.ndarray
    world: bool


@dataclass(frozen=True)
class Outline:
    polygons: Optional[np.ndarray]   # scene indices, None: all
    width: float
    color: np.ndarray


# --- Parsing -------------------------------------------------------------------

def parse_overlay(check, value, n_polygons: int) -> tuple:
    if value is None:
        return ()
    if not isinstance(value, list):
        check.fail("overlay", f"expected a list of overlay items, got {_kind(value)}")
    items = []
    for i, item in enumerate(value):
        path = f"overlay[{i}]"
        if not isinstance(item, dict):
            check.fail(path, f"expected an object, got {_kind(item)}")
        kinds = [k for k in _KINDS if k in item]
        if len(kinds) != 1:
            check.fail(path, "give exactly one of line, text, axes, outline")
        kind = kinds[0]
        obj = check.object(item, path, _KINDS[kind])
        width = check.number(obj.get("width", 1), f"{path}.width", 0, MAX_WIDTH, lo_open=True)
        if kind == "line":
            world = _space(check, obj, path)
            pts = obj["line"]
            if not isinstance(pts, list) or len(pts) < 2:
                check.fail(f"{path}.line", f"expected a list of at least 2 points, got {_kind(pts)}")
            points = np.array([_point(check, p, f"{path}.line[{j}]", world) for j, p in enumerate(pts)])
            if obj.get("closed", False) is True:
                points = np.vstack([points, points[:1]])
            elif obj.get("closed", False) is not False:
                check.fail(f"{path}.closed", f"expected true or false, got {_kind(obj['closed'])}")
            items.append(Line(points, width, check.color(obj.get("color", 1), f"{path}.color"), world))
        elif kind == "text":
            world = _space(check, obj, path)
            text = obj["text"]
            if not isinstance(text, str) or not text or "\n" in text:
                check.fail(f"{path}.text", f"expected a one-line, non-empty string, got {_kind(text)}")
            if "at" not in obj:
                check.fail(path, "missing key at (where the text goes)")
            items.append(Text(text, _point(check, obj["at"], f"{path}.at", world),
                              check.integer(obj.get("size", 14), f"{path}.size", 1, MAX_TEXT_SIZE),
                              _align(check, obj, path), check.color(obj.get("color", 1), f"{path}.color"), world))
        elif kind == "axes":
            origin = check.point(obj["axes"], f"{path}.axes")
            length = obj.get("length", 1)
            lengths = (check.point(length, f"{path}.length") if isinstance(length, list)
                       else np.full(3, check.number(length, f"{path}.length", 0, lo_open=True)))
            labels = obj.get("labels", ["x", "y", "z"])
            if not isinstance(labels, list) or len(labels) not in (0, 3) or not all(isinstance(s, str) for s in labels):
                check.fail(f"{path}.labels", "expected 3 strings (or [] for none)")
            colors = ([check.color(obj["color"], f"{path}.color")] * 3 if "color" in obj else AXIS_COLORS)
            size = check.integer(obj.get("size", 14), f"{path}.size", 1, MAX_TEXT_SIZE)
            for k in range(3):
                end = origin.copy()
                end[k] += lengths[k]
                items.append(Line(np.stack([origin, end]), width, colors[k], True))
                if labels and labels[k]:
                    beyond = origin.copy()
                    beyond[k] += lengths[k] * 1.08
                    items.append(Text(labels[k], beyond, size, "mm", colors[k], True))
        else:
            which = obj["outline"]
            if which == "all":
                polygons = None
            elif isinstance(which, list) and which:
                polygons = np.array([check.integer(v, f"{path}.outline[{j}]", 0, max(n_polygons - 1, 0))
                                     for j, v in enumerate(which)], dtype=np.int64)
                if n_polygons == 0:
                    check.fail(f"{path}.outline", "the scene has no polygons")
            else:
                check.fail(f"{path}.outline", f'expected "all" or a list of polygon indices, got {_kind(which)}')
            items.append(Outline(polygons, width, check.color(obj.get("color", 0), f"{path}.color")))
    return tuple(items)


def _space(check, obj, path) -> bool:
    space = obj.get("space", "world")
    if space not in ("world", "screen"):
        check.fail(f"{path}.space", f'expected "world" or "screen", got {_kind(space)}')
    return space == "world"


def _point(check, value, path, world: bool) -> np.ndarray:
    if world:
        return check.point(value, path)
    if not isinstance(value, list) or len(value) != 2:
        check.fail(path, f"expected 2 finite numbers (pixels), got {_kind(value)}")
    return np.array([check.number(v, f"{path}[{i}]") for i, v in enumerate(value)])


def _align(check, obj, path) -> str:
    align = obj.get("align", "left")
    if align not in ALIGNS:
        check.fail(f"{path}.align", f'expected "left", "center" or "right", got {_kind(align)}')
    return ALIGNS[align]


def overlay_colors(items: tuple) -> list:
    return [item.color for item in items]


# --- Drawing -------------------------------------------------------------------

class Canvas:
    """The picture, the visible-polygon map and what a depth test needs."""

    def __init__(self, image, kernel_ids, screen, channels, to_channels, fog=None):
        self.image = image                  # (h * w, ch) float, in place
        self.ids = kernel_ids               # (h, w) kernel polygon numbers
        self.planes = screen.kernel.planes
        self.view = screen.view
        self.h, self.w = kernel_ids.shape
        self.channels = channels
        self.to_channels = to_channels
        self.fog = fog                      # (atmosphere, fog colour (ch,), density (ch,)) or None
        self.drawn = 0
        self.hidden = 0

    def visible(self, rows, cols, key, sx, sy) -> np.ndarray:
        """Where a world-space point of depth key ``key`` at screen (sx, sy) is not behind the surface."""
        poly = self.ids[rows, cols]
        seen = poly >= 0
        out = np.ones(len(rows), dtype=bool)
        if seen.any():
            p = self.planes[poly[seen]]
            surface = p[:, 0] * sx[seen] + p[:, 1] * sy[seen] + p[:, 2]
            out[seen] = key[seen] <= surface + DEPTH_TOLERANCE * np.abs(surface)
        return out

    def put(self, rows, cols, color, alpha=None, distance=None):
        flat = rows * self.w + cols
        c = np.broadcast_to(self.to_channels(color, self.channels), (len(flat), self.channels))
        if distance is not None and self.fog is not None:
            atmosphere, fog_color, density = self.fog
            T = atmosphere.transmittance(distance, density)
            c = T * c + (1.0 - T) * fog_color
        if alpha is None:
            self.image[flat] = c
        else:
            a = alpha[:, None]
            self.image[flat] = self.image[flat] * (1.0 - a) + c * a
        self.drawn += len(flat)


def draw(items: tuple, canvas: Canvas, scene) -> None:
    for item in items:
        if isinstance(item, Line):
            _draw_polyline(canvas, item.points, item.width, item.color, item.world)
        elif isinstance(item, Text):
            _draw_text(canvas, item)
        else:
            _draw_outline(canvas, item, scene)


def _draw_outline(canvas, item: Outline, scene):
    which = range(scene.n_polygons) if item.polygons is None else item.polygons
    offsets, vertices = scene.offsets, scene.vertices
    for k in which:
        pts = vertices[offsets[k]:offsets[k + 1]]
        _draw_polyline(canvas, np.vstack([pts, pts[:1]]), item.width, item.color, True)


def _draw_polyline(canvas, points, width, color, world):
    for a, b in zip(points[:-1], points[1:]):
        if world:
            seg = _project_segment(canvas.view, a, b)
            if seg is None:
                continue
            _draw_segment(canvas, *seg, width, color)
        else:
            _draw_segment(canvas, a[0], a[1], None, b[0], b[1], None, width, color)


def _project_segment(view, a, b):
    """World segment to screen: (x0, y0, key0, x1, y1, key1), clipped at the near plane, or None."""
    va, vb = view.to_view(np.stack([a, b]))
    near = view.near
    if va[2] <= near and vb[2] <= near:
        return None
    if va[2] < near or vb[2] < near:  # cut at the near plane, a little inside it
        t = (near * (1 + 1e-9) - va[2]) / (vb[2] - va[2])
        cut = va + t * (vb - va)
        va, vb = (cut, vb) if va[2] < near else (va, cut)
    xy = view.project(np.stack([va, vb]))
    keys = (-1.0 / va[2], -1.0 / vb[2]) if view.perspective else (va[2], vb[2])
    return xy[0, 0], xy[0, 1], keys[0], xy[1, 0], xy[1, 1], keys[1]


def _draw_segment(canvas, x0, y0, k0, x1, y1, k1, width, color):
    """Pixels whose centres are within width/2 of the segment, stepping along its major axis."""
    h, w = canvas.h, canvas.w
    dx, dy = x1 - x0, y1 - y0
    steep = abs(dy) > abs(dx)
    if steep:  # work in (minor = x, major = y)
        x0, y0, x1, y1, dx, dy = y0, x0, y1, x1, dy, dx
    major_len = abs(dx)
    limit_major, limit_minor = (h, w) if steep else (w, h)
    lo = max(math.ceil(min(x0, x1) - 0.5), 0)
    hi = min(math.floor(max(x0, x1) - 0.5), limit_major - 1)
    if hi < lo:
        if major_len > 1 or not (0 <= math.floor(x0) < limit_major):
            return
        lo = hi = math.floor((x0 + x1) / 2)  # a segment shorter than a pixel: its pixel
    major = np.arange(lo, hi + 1)
    centre = major + 0.5
    t = (centre - x0) / dx if major_len > 0 else np.full(len(major), 0.5)
    np.clip(t, 0.0, 1.0, out=t)
    minor_at = y0 + t * dy
    half = width / 2 * math.sqrt(1 + (dy / dx) ** 2) if major_len > 0 else width / 2
    # Centres in [minor - half, minor + half): a line on a pixel boundary covers one row, not two.
    first = np.ceil(minor_at - half - 0.5).astype(np.int64)
    last = np.ceil(minor_at + half - 0.5).astype(np.int64) - 1
    thin = last < first
    first[thin] = last[thin] = np.floor(minor_at[thin]).astype(np.int64)
    counts = last - first + 1
    rep = np.repeat(np.arange(len(major)), counts)
    minor = first[rep] + (np.arange(len(rep)) - np.repeat(np.cumsum(counts) - counts, counts))
    maj = major[rep]
    keep = (minor >= 0) & (minor < limit_minor)
    rep, minor, maj = rep[keep], minor[keep], maj[keep]
    rows, cols = (maj, minor) if steep else (minor, maj)
    distance = None
    if k0 is not None:
        key = k0 + t[rep] * (k1 - k0)   # the depth key is linear along the screen segment
        sx_line = (minor_at[rep] if steep else centre[rep])
        sy_line = (centre[rep] if steep else minor_at[rep])
        ok = canvas.visible(rows, cols, key, sx_line, sy_line)
        canvas.hidden += int(np.count_nonzero(~ok))
        rows, cols, key = rows[ok], cols[ok], key[ok]
        sx_line, sy_line = sx_line[ok], sy_line[ok]
        if canvas.fog is not None:
            distance = _eye_distance(canvas.view, sx_line, sy_line, key)
    if len(rows):
        canvas.put(rows, cols, color, distance=distance)


def _eye_distance(view, sx, sy, key):
    pts = view.unproject(sx, sy, key)
    if view.perspective:
        return np.sqrt((pts[:, 0] ** 2 + pts[:, 1] ** 2) + pts[:, 2] ** 2)
    return pts[:, 2]


def _draw_text(canvas, item: Text):
    from PIL import Image, ImageDraw, ImageFont

    if item.world:
        va = canvas.view.to_view(item.at)[0]
        if va[2] <= canvas.view.near:
            return
        sx, sy = canvas.view.project(va[None, :])[0]
        key = -1.0 / va[2] if canvas.view.perspective else va[2]
    else:
        sx, sy = item.at
        key = None
    font = ImageFont.load_default(size=item.size)
    left, top, right, bottom = font.getbbox(item.text, anchor=item.anchor)
    ox, oy = math.floor(sx + left) - 1, math.floor(sy + top) - 1
    bw, bh = right - left + 3, bottom - top + 3
    mask = Image.new("L", (bw, bh), 0)
    ImageDraw.Draw(mask).text((sx - ox, sy - oy), item.text, fill=255, font=font, anchor=item.anchor)
    alpha = np.asarray(mask, dtype=np.float64) / 255.0
    r, c = np.nonzero(alpha)
    rows, cols = r + oy, c + ox
    inside = (rows >= 0) & (rows < canvas.h) & (cols >= 0) & (cols < canvas.w)
    r, c, rows, cols = r[inside], c[inside], rows[inside], cols[inside]
    distance = None
    if key is not None:
        keys = np.full(len(rows), key)
        ok = canvas.visible(rows, cols, keys, cols + 0.5, rows + 0.5)
        canvas.hidden += int(np.count_nonzero(~ok))
        r, c, rows, cols = r[ok], c[ok], rows[ok], cols[ok]
        if canvas.fog is not None:
            d = math.sqrt((va[0] ** 2 + va[1] ** 2) + va[2] ** 2) if canvas.view.perspective else float(va[2])
            distance = np.full(len(rows), d)
    if len(rows):
        canvas.put(rows, cols, item.color, alpha=alpha[r, c], distance=distance)


def _kind(value) -> str:
    from halftone.scene import _kind as kind  # scene.py imports this module

    return kind(value)

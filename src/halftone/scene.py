"""Read and validate a scene file into arrays (the fixed core of shared/scene-format.md).

Everything is checked before any work is done, and every complaint names the
file, the JSON path and what is wrong there.  Vertices are parsed into numpy
once: a fast path converts all of them with one ``np.array`` call, and only
when that fails does a slow path walk them to find and name the bad one.
"""
from __future__ import annotations

import gc
import json
import math
import os
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from itertools import chain
from typing import Any, Optional

import numpy as np

from halftone._fast_json import FastPolygons, decode_scene
from halftone.errors import SceneError
from halftone.limits import Limits, current_limits, non_planar, variable
from halftone.vectors import vector_lengths
from halftone.objects import PAPER_FORM_KEYS, paper_form_vertices, parse_objects
from halftone import materials as _materials
from halftone.atmosphere import Atmosphere, parse_atmosphere
from halftone.materials import Material, MaterialTable
from halftone.modes import LineStyle, parse_bit_depth, parse_line_style, parse_mode
from halftone.overlay import overlay_colors, parse_overlay

# Scene-wide limits, refused up front rather than by running out of memory:
# the defaults; HALFTONE_MAX_* variables override them (see limits.py).
MAX_PIXELS = Limits.max_pixels          # 64 Mpixel, e.g. 8192 x 8192
MAX_SIDE = Limits.max_side              # pixels on one side
MAX_FILE_BYTES = Limits.max_file_bytes  # 512 MiB of JSON

DEFAULT_WIDTH = 512
DEFAULT_HEIGHT = 512

_TOP_KEYS = {"width", "height", "background", "camera", "lights", "polygons", "material", "objects",
             "mode", "materials", "lines", "bit_depth", "atmosphere", "overlay"}
_CAMERA_KEYS = {"eye", "target", "up", "projection", "fov", "scale", "near"}
_LIGHT_KEYS = {"position", "direction", "color", "intensity"}
_POLYGON_KEYS = {"vertices", "color", "material"} | PAPER_FORM_KEYS


def freeze_arrays(obj, names) -> None:
    """Make the arrays obj.<names> read-only (a frozen dataclass's fields),
    and every array each is a view of: what is worked out from them once
    (a scene's ``derived``, is_gray) then stays true of them.  An array over
    memory something else may still write (a bytearray, say) is replaced by
    a read-only copy."""
    for name in names:
        a = getattr(obj, name)
        if not isinstance(a, np.ndarray):
            continue
        base = a
        while isinstance(base, np.ndarray):
            base.flags.writeable = False
            base = base.base
        if base is not None and not memoryview(base).readonly:
            copy = a.copy()
            copy.flags.writeable = False
            object.__setattr__(obj, name, copy)


@dataclass(frozen=True)
class Camera:
    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    projection: str = "perspective"
    fov: float = 45.0
    scale: float = 1.0
    near: float = 0.001

    def __post_init__(self):
        freeze_arrays(self, ("eye", "target", "up"))


@dataclass(frozen=True)
class Light:
    """A point light (``position``) or a directional one (``direction`` it shines along)."""

    position: Optional[np.ndarray]
    direction: Optional[np.ndarray]
    color: np.ndarray
    intensity: float = 1.0

    def __post_init__(self):
        freeze_arrays(self, ("position", "direction", "color"))


@dataclass(frozen=True)
class Scene:
    source: str
    width: int
    height: int
    background: np.ndarray          # float64 (3,)
    camera: Camera
    lights: tuple                   # of Light
    material: Material
    vertices: np.ndarray            # float64 (n_vertices, 3), world space
    offsets: np.ndarray             # int64 (n_polygons + 1,): polygon k is vertices[offsets[k]:offsets[k+1]]
    colors: np.ndarray              # float64 (n_polygons, 3)
    extra: dict = field(default_factory=dict)
    materials: Optional[np.ndarray] = None  # float64 (n_polygons, 2): K, M per polygon; None: `material` for all
    # How the picture is made (materials.py, modes.py, atmosphere.py):
    mode: Optional[str] = None              # "lines", "gray", "color", "specular", "flat"; None: gray or color
    material_table: Optional[MaterialTable] = None  # every polygon's material; None: `material` for all
    atmosphere: Optional[Atmosphere] = None
    line_style: LineStyle = field(default_factory=LineStyle)
    bit_depth: int = 8
    overlay: tuple = ()                     # lines and text drawn over the picture (overlay.py)

    #: What a scene works out from its arrays once, and keeps (not pickled).
    _KEPT = ("derived", "is_gray", "_material_of_all", "translucent")

    def __post_init__(self):
        self._freeze()

    def _freeze(self) -> None:
        # Read-only, so that what is worked out from the arrays once (is_gray,
        # the material table, ``derived``) stays true of them.
        freeze_arrays(self, ("background", "vertices", "offsets", "colors", "materials"))
        freeze_arrays(self.camera, ("eye", "target", "up"))
        for light in self.lights:
            freeze_arrays(light, ("position", "direction", "color"))
        if self.material_table is not None:
            freeze_arrays(self.material_table, ("index",))

    @property
    def n_polygons(self) -> int:
        return len(self.offsets) - 1

    def __getstate__(self) -> dict:
        """For pickle: the fields, and not what was worked out from them
        (kernel structs among it; a copy finds it again)."""
        state = dict(self.__dict__)
        for name in self._KEPT:
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._freeze()  # (unpickled arrays are writable)

    @cached_property
    def derived(self) -> dict:
        """What other modules work out from the scene once and keep here, each
        under a key of its own (render.py's views by image size, flat mode's
        colour table): a small scene's render took some 150 microseconds in
        Python, a third of it such values found again each time."""
        return {}

    @cached_property
    def is_gray(self) -> bool:
        """True when every colour in the scene is a gray, so the picture is too."""
        def gray(rgb: np.ndarray) -> bool:
            rgb = np.asarray(rgb).reshape(-1, 3)
            if len(rgb) and not rgb[0, 0] == rgb[0, 1] == rgb[0, 2]:
                return False  # most colour scenes say so at their first colour
            r = rgb[:, 0]
            return bool(np.array_equal(r, rgb[:, 1]) and np.array_equal(r, rgb[:, 2]))
        return (gray(self.background) and gray(self.colors)
                and all(gray(light.color) for light in self.lights)
                and all(gray(c) for c in self.extra_colors()))

    def extra_colors(self) -> list:
        """Colours beyond the core's: materials' M_color, the fog, the line style."""
        out = []
        out += [m.M_color for m in self.material_of_all().used() if m.M_color is not None]
        if self.atmosphere is not None:
            out += [self.atmosphere.fog_rgb(self.background), self.atmosphere.density]
        if self.mode == "lines":
            out += [self.line_style.line_rgb(), self.line_style.background_rgb()]
        return out + overlay_colors(self.overlay)

    def material_of_all(self) -> MaterialTable:
        """The material table, also when every polygon has the scene's material."""
        return self._material_of_all

    @cached_property
    def _material_of_all(self) -> MaterialTable:
        if self.material_table is not None:
            return self.material_table
        return _materials.uniform_table(self.material, self.n_polygons)

    @cached_property
    def translucent(self) -> Optional[np.ndarray]:
        """Bool (n,) of the polygons with opacity < 1, or None when all are opaque."""
        mask = self.material_of_all().translucent()
        if mask is not None:
            mask.flags.writeable = False
        return mask


# --- Reading ------------------------------------------------------------------

def _reject_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def load_json(path: str, text: Optional[str] = None, raw: Optional[bytes] = None) -> Any:
    """The JSON value of a scene file (``-`` or given text: as named), or SceneError."""
    source = path
    if text is None:
        if raw is None:
            raw = _read_raw(path)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise SceneError(source, "", f"not UTF-8 text (byte {e.start})") from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        raise SceneError(source, "", f"line {e.lineno}, column {e.colno}: invalid JSON: {e.msg}") from None
    except ValueError as e:  # NaN / Infinity literals
        raise SceneError(source, "", f"invalid JSON: {e}") from None
    except RecursionError:
        raise SceneError(source, "", "invalid JSON: nested too deeply") from None


def load_scene(path: str, text: Optional[str] = None, base_dir: Optional[str] = None) -> Scene:
    """Read and validate the scene file at ``path`` (or the given text under that name).

    Mesh files of ``objects`` are found relative to ``base_dir``: by default
    the scene file's folder, or the current one for given text.
    """
    if base_dir is None and text is None:
        base_dir = os.path.dirname(os.path.abspath(path))
    # The fast path for the common file; anything it does not take, or any
    # complaint about what it took, goes the general way, which names it.
    raw = _read_raw(path) if text is None else text.encode("utf-8")
    with _cycle_collection_paused():
        fast = decode_scene(raw)
        if fast is not None:
            try:
                return parse_scene(fast, source=path, base_dir=base_dir)
            except SceneError:
                pass
        return parse_scene(load_json(path, text, raw=raw), source=path, base_dir=base_dir)


@contextmanager
def _cycle_collection_paused():
    """Python's cycle collector off for the block, and back on after if it was.

    Decoding a mesh makes a list for every vertex and polygon, none of them
    in a cycle, and every few hundred of them the collector would walk the
    young ones again, and at times all of them: a third of mesh_100k's load
    (0.29 s, 0.18 without).  The switch is the process's: loads on several
    threads at once share one pause, which ends with the last of them.
    """
    global _pauses, _collecting_before
    with _pause_lock:
        if _pauses == 0:
            _collecting_before = gc.isenabled()
            gc.disable()
        _pauses += 1
    try:
        yield
    finally:
        with _pause_lock:
            _pauses -= 1
            if _pauses == 0 and _collecting_before:
                gc.enable()


_pause_lock = threading.Lock()
_pauses = 0                 # loads under way
_collecting_before = True   # the collector's state when the first of them began


def _read_raw(path: str) -> bytes:
    """The file's bytes, within the size limit, or SceneError."""
    try:
        size = os.path.getsize(path)
    except OSError as e:
        raise SceneError(path, "", f"cannot read: {e.strerror or e}") from None
    limit = current_limits().max_file_bytes
    if size > limit:
        raise SceneError(path, "", f"file is {size} bytes, over the limit of {limit} "
                                   f"({variable('max_file_bytes')})")
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise SceneError(path, "", f"cannot read: {e.strerror or e}") from None


# --- Validation ---------------------------------------------------------------

class _Checker:
    """Validation helpers that know the file name for their messages."""

    def __init__(self, source: str, limits: Optional[Limits] = None):
        self.source = source
        self.limits = limits if limits is not None else current_limits()

    def fail(self, path: str, message: str):
        raise SceneError(self.source, path, message)

    def object(self, value, path: str, allowed: set) -> dict:
        if not isinstance(value, dict):
            self.fail(path, f"expected an object, got {_kind(value)}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            where = f"{path}.{unknown[0]}" if path else unknown[0]
            self.fail(where, f"unknown key (allowed: {', '.join(sorted(allowed))})")
        return value

    def number(self, value, path: str, lo=None, hi=None, lo_open=False, hi_open=False) -> float:
        if not _is_number(value):
            self.fail(path, f"expected a finite number, got {_kind(value)}")
        v = float(value)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            self.fail(path, f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and (v > hi or (hi_open and v == hi)):
            self.fail(path, f"must be {'<' if hi_open else '<='} {hi:g}, got {v:g}")
        return v

    def integer(self, value, path: str, lo: int, hi: int) -> int:
        if isinstance(value, bool) or not (isinstance(value, int)
                                           or (isinstance(value, float) and value.is_integer())):
            self.fail(path, f"expected a whole number, got {_kind(value)}")
        v = int(value)
        if not lo <= v <= hi:
            self.fail(path, f"must be from {lo} to {hi}, got {v}")
        return v

    def point(self, value, path: str) -> np.ndarray:
        if not isinstance(value, list) or len(value) != 3 or not all(map(_is_number, value)):
            self.fail(path, f"expected 3 finite numbers, got {_describe_list(value)}")
        return np.array(value, dtype=np.float64)

    def coordinates(self, array: np.ndarray, path: str):
        """Refuse coordinates whose squares would overflow (HALFTONE_MAX_COORDINATE)."""
        limit = self.limits.max_coordinate
        if array.size and not np.abs(array).max() <= limit:
            self.fail(path, f"coordinate {np.abs(array).max():g} is beyond the limit of {limit:g} "
                            f"({variable('max_coordinate')})")

    def color(self, value, path: str) -> np.ndarray:
        if _is_number(value):
            v = self.number(value, path, 0, 1)
            return np.array([v, v, v])
        if isinstance(value, list) and len(value) == 3 and all(map(_is_number, value)):
            rgb = np.array(value, dtype=np.float64)
            if rgb.min() < 0 or rgb.max() > 1:
                self.fail(path, f"colour components must be from 0 to 1, got {value}")
            return rgb
        self.fail(path, f"expected a gray number or [r, g, b] from 0 to 1, got {_describe_list(value)}")


def _is_number(v) -> bool:
    t = type(v)  # not isinstance: JSON true and false are not numbers
    if t is float:
        return math.isfinite(v)
    return t is int and -_INT_LIMIT < v < _INT_LIMIT


_INT_LIMIT = 2 ** 1023  # larger integers do not fit in a float64


def _kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if type(value) not in (int, float):  # numpy's scalars, say: not what JSON decodes to
            return f"a {type(value).__name__}, not a JSON number"
        return repr(value) if _is_number(value) else "a number out of range"
    if isinstance(value, str):
        return f"the string {json.dumps(value)[:40]}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _describe_list(value) -> str:
    if isinstance(value, list):
        if len(value) == 3:
            bad = next((v for v in value if not _is_number(v)), None)
            return f"a list holding {_kind(bad)}"
        return str(len(value))
    return _kind(value)


def parse_scene(data: Any, source: str = "<scene>", base_dir: Optional[str] = None) -> Scene:
    """Validate a decoded scene (a dict as from JSON) and build its arrays.

    The polygons of ``polygons`` come first, then those of each of ``objects``
    in turn (mesh files relative to ``base_dir``, default the current folder).
    """
    check = _Checker(source)
    limits = check.limits
    top = check.object(data, "", _TOP_KEYS)

    width = check.integer(top.get("width", DEFAULT_WIDTH), "width", 1, limits.max_side)
    height = check.integer(top.get("height", DEFAULT_HEIGHT), "height", 1, limits.max_side)
    if width * height > limits.max_pixels:
        check.fail("width", f"{width}x{height} is over the limit of {limits.max_pixels} pixels "
                            f"({variable('max_pixels')})")
    background = check.color(top.get("background", 0), "background")
    camera = _parse_camera(check, top.get("camera", {}))
    lights = _parse_lights(check, top.get("lights"), camera)
    for i, light in enumerate(lights):
        for name in ("position", "direction"):
            if getattr(light, name, None) is not None:
                check.coordinates(np.asarray(getattr(light, name)), f"lights[{i}].{name}")
    material = _parse_material(check, top.get("material", {}))
    vertices, offsets, colors = _parse_polygons(check, top.get("polygons", []))
    _check_planar(check, vertices, offsets)
    resolver = _materials.MaterialResolver(check, material, _materials.parse_named(check, top.get("materials", {}), material))
    polygons = top.get("polygons", [])
    if isinstance(polygons, FastPolygons):  # the fast path takes no per-polygon materials
        material_index = [np.zeros(len(polygons), dtype=np.int32)]
    else:
        material_index = [_materials.polygon_materials(check, polygons, colors, resolver)]
    materials = None
    if "objects" in top:
        o_vertices, o_offsets, o_colors, o_materials, o_index = parse_objects(
            check, top["objects"], base_dir, material, resolver)
        if len(o_colors):
            materials = np.concatenate([np.tile([material.K, material.M], (len(colors), 1)), o_materials])
            if (materials == (material.K, material.M)).all():
                materials = None
            offsets = np.concatenate([offsets, o_offsets[1:] + offsets[-1]])
            if len(vertices) + len(o_vertices) > limits.max_vertices:
                check.fail("objects", f"the scene has {len(vertices) + len(o_vertices)} vertices, over the "
                                      f"limit of {limits.max_vertices} ({variable('max_vertices')})")
            check.coordinates(o_vertices, "objects")
            vertices = np.concatenate([vertices, o_vertices])
            colors = np.concatenate([colors, o_colors])
            material_index.append(o_index)
    index = np.concatenate(material_index)
    table = resolver.table(index) if index.any() else None
    return Scene(source=source, width=width, height=height, background=background,
                 camera=camera, lights=lights, material=material,
                 vertices=vertices, offsets=offsets, colors=colors, materials=materials,
                 mode=parse_mode(check, top.get("mode")), material_table=table,
                 atmosphere=parse_atmosphere(check, top.get("atmosphere")),
                 line_style=parse_line_style(check, top.get("lines")),
                 bit_depth=parse_bit_depth(check, top.get("bit_depth")),
                 overlay=parse_overlay(check, top.get("overlay"), len(offsets) - 1))


def _length(v: np.ndarray) -> float:
    """A 3-vector's length, without overflow or underflow."""
    return float(vector_lengths(v[0:1], v[1:2], v[2:3])[0])


def _parse_camera(check: _Checker, value) -> Camera:
    cam = check.object(value, "camera", _CAMERA_KEYS)
    eye = check.point(cam.get("eye", [0, 0, 5]), "camera.eye")
    target = check.point(cam.get("target", [0, 0, 0]), "camera.target")
    up = check.point(cam.get("up", [0, 1, 0]), "camera.up")
    for name, point in (("eye", eye), ("target", target), ("up", up)):
        check.coordinates(point, f"camera.{name}")
    projection = cam.get("projection", "perspective")
    if projection not in ("perspective", "orthographic"):
        check.fail("camera.projection", f'expected "perspective" or "orthographic", got {_kind(projection)}')
    fov = check.number(cam.get("fov", 45), "camera.fov", 0, 180, lo_open=True, hi_open=True)
    scale = check.number(cam.get("scale", 1), "camera.scale", 0, lo_open=True)
    near = check.number(cam.get("near", 0.001), "camera.near", 0, lo_open=True)
    forward = target - eye
    length = _length(forward)  # (scaled: a camera 1e-200 across is still one)
    if not length > 0:
        check.fail("camera.target", "is the same point as camera.eye: no view direction")
    if not _length(up) > 0:
        check.fail("camera.up", "is the zero vector")
    sine = np.linalg.norm(np.cross(forward / length, up / _length(up)))
    if sine < 1e-9:
        check.fail("camera.up", "is parallel to the view direction (target - eye)")
    return Camera(eye=eye, target=target, up=up, projection=projection,
                  fov=fov, scale=scale, near=near)


def _parse_lights(check: _Checker, value, camera: Camera) -> tuple:
    if value is None:
        return (Light(position=camera.eye.copy(), direction=None, color=np.ones(3)),)
    if not isinstance(value, list):
        check.fail("lights", f"expected a list of light objects, got {_kind(value)}")
    lights = []
    for i, item in enumerate(value):
        path = f"lights[{i}]"
        obj = check.object(item, path, _LIGHT_KEYS)
        if "position" in obj and "direction" in obj:
            check.fail(path, "give either position (a point light) or direction, not both")
        position = direction = None
        if "direction" in obj:
            direction = check.point(obj["direction"], f"{path}.direction")
            if not np.linalg.norm(direction) > 0:
                check.fail(f"{path}.direction", "is the zero vector")
        else:
            position = check.point(obj.get("position", camera.eye.tolist()), f"{path}.position")
        color = check.color(obj.get("color", 1), f"{path}.color")
        intensity = check.number(obj.get("intensity", 1), f"{path}.intensity", 0)
        lights.append(Light(position=position, direction=direction, color=color, intensity=intensity))
    return tuple(lights)


def _parse_material(check: _Checker, value) -> Material:
    return _materials.parse_material(check, value, "material", Material(), _materials.SCENE_MATERIAL_KEYS)


def _parse_polygons(check: _Checker, value):
    if isinstance(value, FastPolygons):  # decoded and typed already (_fast_json.py)
        return _fast_polygons(check, value)
    if not isinstance(value, list):
        check.fail("polygons", f"expected a list of polygon objects, got {_kind(value)}")
    n = len(value)
    counts = np.empty(n, dtype=np.int64)
    vertex_lists = []
    colors = np.ones((n, 3), dtype=np.float64)
    allowed = _POLYGON_KEYS
    total, max_vertices = 0, check.limits.max_vertices
    for i, poly in enumerate(value):
        if type(poly) is not dict or not poly.keys() <= allowed:
            check.object(poly, f"polygons[{i}]", allowed)
        vs = poly.get("vertices")
        if vs is None and not poly.keys().isdisjoint(PAPER_FORM_KEYS):
            vs = paper_form_vertices(check, poly, f"polygons[{i}]")
        elif "vertices" in poly and not poly.keys().isdisjoint(PAPER_FORM_KEYS):
            paper_form_vertices(check, poly, f"polygons[{i}]")  # names the clash
        if type(vs) is not list or len(vs) < 3:
            if vs is None:
                check.fail(f"polygons[{i}]", "missing key vertices")
            if not isinstance(vs, list):
                check.fail(f"polygons[{i}].vertices", f"expected a list of [x, y, z] points, got {_kind(vs)}")
            check.fail(f"polygons[{i}].vertices", f"a polygon needs at least 3 vertices, got {len(vs)}")
        counts[i] = len(vs)
        total += len(vs)
        if total > max_vertices:  # before any array is made
            check.fail(f"polygons[{i}]", f"the scene has over {max_vertices} vertices, the limit "
                                         f"({variable('max_vertices')})")
        vertex_lists.append(vs)
        if "color" in poly:
            colors[i] = check.color(poly["color"], f"polygons[{i}].color")

    flat = list(chain.from_iterable(vertex_lists))
    vertices = _fast_vertices(flat)
    if vertices is None:
        _find_bad_vertex(check, vertex_lists)
        raise AssertionError("a bad vertex was expected")  # pragma: no cover
    if len(vertices) and not np.abs(vertices).max() <= check.limits.max_coordinate:
        far = int(np.argmax(np.abs(vertices).max(axis=1)))
        i = int(np.searchsorted(np.cumsum(counts), far, side="right"))
        check.coordinates(vertices[far], f"polygons[{i}].vertices[{far - int(np.sum(counts[:i]))}]")
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return vertices, offsets, colors


def _fast_polygons(check: _Checker, value: FastPolygons):
    """The limits on polygons the fast path decoded; any breach goes the general way."""
    limits = check.limits
    if value.counts.sum() > limits.max_vertices:
        check.fail("polygons", "over the vertex limit")
    if len(value.vertices) and not np.abs(value.vertices).max() <= limits.max_coordinate:
        check.fail("polygons", "a coordinate over the limit")
    offsets = np.zeros(len(value.counts) + 1, dtype=np.int64)
    np.cumsum(value.counts, out=offsets[1:])
    return value.vertices, offsets, value.colors.copy()


def _check_planar(check: _Checker, vertices: np.ndarray, offsets: np.ndarray):
    """Refuse a polygon whose vertices leave its plane by more than HALFTONE_PLANARITY of its size."""
    tolerance = check.limits.planarity
    found = non_planar(vertices, offsets, tolerance)
    if found is not None:
        k, j, deviation, size = found
        check.fail(f"polygons[{k}]", f"not planar: vertex {j} is {deviation:.3g} off the polygon's plane, "
                                     f"{deviation / size:.2g} of its size (at most {tolerance:g}, "
                                     f"{variable('planarity')})")


def _fast_vertices(flat: list) -> Optional[np.ndarray]:
    """All vertices as float64 (n, 3) in one conversion, or None if any is not 3 finite numbers."""
    if not flat:
        return np.zeros((0, 3), dtype=np.float64)
    try:
        # numpy would quietly turn true into 1 and "2" into 2.0: check the types too.
        if set(map(type, flat)) != {list}:
            return None
        if not set(map(type, chain.from_iterable(flat))) <= {int, float}:
            return None
        array = np.array(flat, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        return None
    if array.ndim != 2 or array.shape[1] != 3 or not np.isfinite(array).all():
        return None
    return array


def _find_bad_vertex(check: _Checker, vertex_lists: list):
    for i, vs in enumerate(vertex_lists):
        for j, v in enumerate(vs):
            check.point(v, f"polygons[{i}].vertices[{j}]")

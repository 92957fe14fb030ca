"""Materials: the parameters of the paper's shading functions, per polygon.

A material holds every constant of the paper's formulas (SHADING AND COLOR):

    gray      s = K |cos theta| / (f(r) + C) + M
    color     s_R = K R |cos theta| / (f(r) + C) + M          (and G, B)
    specular  s_R = (K R |cos phi|^u + W |cos phi|^w) / (f(r) + C) + M

(the ``M`` term is multiplied by ``M_color``, by default the polygon's colour;
see the README for the choices).  A scene gives them at three levels, each
overriding the one before:

1. the scene-wide ``material`` object: the defaults for every polygon;
2. a named material in the top-level ``materials`` object, chosen by a
   polygon's ``"material": "NAME"`` (or an object's, or a surface's);
3. a polygon's own ``"material": {...}`` object.

Values outside the ranges below are an error (SceneError naming the JSON
path); the shaded result is clamped to the display's range 0..1 instead (the
paper's "acceptable range of numbers fed to the display"), and ``--stats``
counts the pixels clamped.

| key        | default  | range                              | meaning                                   |
|------------|----------|------------------------------------|-------------------------------------------|
| `color`    | —        | gray or [r, g, b], 0..1            | the polygon's R, G, B (a polygon's own `color` wins) |
| `K`        | 0.8      | >= 0                               | strength of the chromatic term            |
| `M`        | 0.2      | >= 0                               | the constant term                         |
| `M_color`  | polygon colour | gray or [r, g, b], 0..1      | colour of the constant term; 1 gives the paper's M, the same in each channel |
| `C`        | 0        | >= 0                               | added to the distance term                |
| `falloff`  | "none"   | "none", "r", "r2", "sqrt"          | f(r): none (no distance), r, r squared, square root of r |
| `u`        | 1        | > 0, <= 1000                       | exponent of the chromatic term (specular mode) |
| `W`        | 0.5      | >= 0                               | strength of the white highlight (specular mode) |
| `w`        | 10       | > 0, <= 1000                       | exponent of the highlight (specular mode) |
| `highlight`| "paper"  | "paper", "phong", "blinn"          | what phi is (specular mode)               |
| `opacity`  | 1        | 0..1                               | 1 opaque; less lets what is behind show through |
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

FALLOFFS = ("none", "r", "r2", "sqrt")
HIGHLIGHTS = ("paper", "phong", "blinn")

#: Keys of a material object; the scene-wide `material` takes all but `color`.
MATERIAL_KEYS = {"color", "K", "M", "M_color", "C", "falloff", "u", "W", "w", "highlight", "opacity"}
SCENE_MATERIAL_KEYS = MATERIAL_KEYS - {"color"}

MAX_EXPONENT = 1000.0


@dataclass(frozen=True)
class Material:
    """Every constant of the paper's shading functions for one polygon (see the module doc)."""

    K: float = 0.8
    M: float = 0.2
    C: float = 0.0
    falloff: str = "none"
    u: float = 1.0
    W: float = 0.5
    w: float = 10.0
    highlight: str = "paper"
    opacity: float = 1.0
    color: Optional[tuple] = None      # (r, g, b) or None: the polygon's own
    M_color: Optional[tuple] = None    # (r, g, b) or None: the polygon's colour


@dataclass(frozen=True)
class MaterialTable:
    """Which material each polygon has: ``entries[index[k]]`` is polygon k's.

    ``entries[0]`` is always the scene-wide material, so a table of zeros is
    "the scene's material everywhere".  Columns come out as numpy arrays per
    polygon with ``column``.
    """

    index: np.ndarray          # int32 (n_polygons,)
    entries: tuple             # of Material

    def column(self, name: str) -> np.ndarray:
        """One parameter for every polygon: float64 (n,), or a str array for falloff / highlight."""
        values = [getattr(e, name) for e in self.entries]
        if isinstance(values[0], str):
            return np.array(values)[self.index]
        return np.array(values, dtype=np.float64)[self.index]

    def translucent(self) -> Optional[np.ndarray]:
        """Bool (n,) of the polygons with opacity < 1, or None when all are
        opaque: decided on the few materials, without an array per polygon
        when none is translucent."""
        see_through = np.array([e.opacity < 1.0 for e in self.entries])
        if not see_through.any():
            return None
        mask = see_through[self.index]
        return mask if mask.any() else None

    def code(self, name: str, names: tuple) -> np.ndarray:
        """A string parameter as int8 codes into ``names``, per polygon."""
        return np.array([names.index(getattr(e, name)) for e in self.entries], dtype=np.int8)[self.index]

    def m_colors(self, colors: np.ndarray) -> np.ndarray:
        """Colour of the M term for each polygon: ``M_color``, else the polygon's colour."""
        if all(e.M_color is None for e in self.entries):
            return colors
        own = np.array([e.M_color is not None for e in self.entries])[self.index]
        table = np.array([e.M_color if e.M_color is not None else (0.0, 0.0, 0.0) for e in self.entries])
        return np.where(own[:, None], table[self.index], colors)

    def any(self, predicate) -> bool:
        """Whether some polygon's material satisfies ``predicate(material)``."""
        return any(predicate(self.entries[i]) for i in distinct(self.index))

    def used(self) -> list:
        """The materials some polygon has."""
        return [self.entries[i] for i in distinct(self.index)]


def distinct(values: np.ndarray) -> np.ndarray:
    """np.unique of small non-negative integers (material numbers, codes),
    sorted.  Not np.unique itself: its first call in a process imports
    numpy.ma, some 9 ms of every render's start."""
    values = np.asarray(values)
    if not len(values):
        return values.astype(np.intp)
    return np.flatnonzero(np.bincount(values.ravel().astype(np.intp, copy=False)))


def uniform_table(material: Material, n: int) -> MaterialTable:
    return MaterialTable(index=np.zeros(n, dtype=np.int32), entries=(material,))


# --- Parsing -------------------------------------------------------------------

def parse_material(check, value, path: str, base: Material, allowed: set = MATERIAL_KEYS) -> Material:
    """A material object's keys over ``base``; ``check`` is scene.py's validator."""
    obj = check.object(value, path, allowed)
    changes = {}
    for key in ("K", "M", "C", "W"):
        if key in obj:
            changes[key] = check.number(obj[key], f"{path}.{key}", 0)
    for key in ("u", "w"):
        if key in obj:
            changes[key] = check.number(obj[key], f"{path}.{key}", 0, MAX_EXPONENT, lo_open=True)
    if "opacity" in obj:
        changes["opacity"] = check.number(obj["opacity"], f"{path}.opacity", 0, 1)
    for key, names in (("falloff", FALLOFFS), ("highlight", HIGHLIGHTS)):
        if key in obj:
            changes[key] = choice(check, obj[key], f"{path}.{key}", names)
    for key in ("color", "M_color"):
        if key in obj:
            changes[key] = tuple(check.color(obj[key], f"{path}.{key}").tolist())
    return replace(base, **changes)


def choice(check, value, path: str, names: tuple) -> str:
    if value not in names or not isinstance(value, str):
        listed = ", ".join(f'"{n}"' for n in names)
        check.fail(path, f"expected one of {listed}, got {_kind(value)}")
    return value


def parse_named(check, value, scene_material: Material) -> dict:
    """The top-level ``materials`` object: name -> Material (over the scene's)."""
    if not isinstance(value, dict):
        check.fail("materials", f"expected an object of named materials, got {_kind(value)}")
    named = {}
    for name, item in value.items():
        if not name:
            check.fail("materials", "a material name must not be empty")
        named[name] = parse_material(check, item, f"materials.{name}", scene_material)
    return named


class MaterialResolver:
    """Turns ``material`` values (a name or an object) into table entries, sharing equal ones."""

    def __init__(self, check, scene_material: Material, named: dict):
        self.check = check
        self.scene_material = scene_material
        self.named = named
        self.entries = [scene_material]
        self._ids = {scene_material: 0}

    def _id(self, material: Material) -> int:
        i = self._ids.get(material)
        if i is None:
            i = self._ids[material] = len(self.entries)
            self.entries.append(material)
        return i

    def resolve(self, value, path: str) -> int:
        """Table index of a ``material`` value: a name in ``materials`` or an object."""
        if isinstance(value, str):
            material = self.named.get(value)
            if material is None:
                known = ", ".join(sorted(self.named)) or "none are defined"
                self.check.fail(path, f"no material named {_kind(value)} (named: {known})")
            return self._id(material)
        return self._id(parse_material(self.check, value, path, self.scene_material))

    def material_of(self, i: int) -> Material:
        return self.entries[i]

    def add(self, material: Material) -> int:
        return self._id(material)

    def table(self, index: np.ndarray) -> MaterialTable:
        return MaterialTable(index=np.asarray(index, dtype=np.int32), entries=tuple(self.entries))


def polygon_materials(check, polygons: list, colors: np.ndarray, resolver: MaterialResolver):
    """Material index of each polygon of ``polygons``; fills ``colors`` in place
    from the material where a polygon has no ``color`` of its own."""
    index = np.zeros(len(polygons), dtype=np.int32)
    for i, poly in enumerate(polygons):
        value = poly.get("material")
        if value is None:
            continue
        k = resolver.resolve(value, f"polygons[{i}].material")
        index[i] = k
        own = resolver.material_of(k).color
        if own is not None and "color" not in poly:
            colors[i] = own
    return index


def _kind(value) -> str:
    from halftone.scene import _kind as kind  # scene.py imports this module

    return kind(value)

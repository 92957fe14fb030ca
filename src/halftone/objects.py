"""Scene polygons in other forms than vertex lists: mesh objects and the paper's input forms.

scene.py calls in here for what the fixed core of the format does not cover:

- ``objects``: each names a mesh file (OBJ, STL or PLY, read by trimesh) with
  a transform (``translate``, ``rotate``, ``scale``, or a 4x4 ``matrix``), a
  ``color`` and a ``material``.  A mesh becomes triangles, in the order
  described in ``mesh_triangles``; triangles are always planar, which the
  renderer needs and a mesh's quads often are not.
- The paper's two other polygon forms, in ``polygons``: a start point with
  increments to each next vertex, and x, y points in the plane
  ``Ax + By + Cz + D = 0`` (z is solved for).

The arithmetic is written out in a fixed order (no BLAS, no numpy
transcendental functions, whose results can depend on the CPU), so a scene
gives the same vertices, and so the same picture, on every machine.
"""
from __future__ import annotations

import io
import math
import os
from typing import Optional

import numpy as np

from halftone.tessellate import PRIMITIVE_KEYS, primitive_polygons

#: Keys a polygon may have besides the core's ``vertices`` and ``color``.
PAPER_FORM_KEYS = {"start", "increments", "xy", "plane"}

_OBJECT_KEYS = {"mesh", "format", "translate", "rotate", "scale", "matrix", "color", "material"}
_OBJECT_KEYS |= PRIMITIVE_KEYS  # curved surfaces, tessellated (tessellate.py)
_MATERIAL_KEYS = {"K", "M"}

#: Mesh file formats by extension; ``format`` in an object overrides.
MESH_FORMATS = {".obj": "obj", ".stl": "stl", ".ply": "ply"}


# --- The paper's polygon forms -----------------------------------------------

def paper_form_vertices(check, poly: dict, path: str) -> list:
    """The vertices of a polygon given as start + increments or as xy + plane.

    Returns a list of ``[x, y, z]`` lists of floats (what scene.py's vertex
    path takes); ``check`` is scene.py's validator, which raises SceneError.
    """
    has_start = "start" in poly or "increments" in poly
    has_xy = "xy" in poly or "plane" in poly
    if "vertices" in poly or (has_start and has_xy):
        check.fail(path, "give one of vertices, start with increments, or xy with plane")
    if has_start:
        return _start_increments(check, poly, path)
    return _xy_plane(check, poly, path)


def _start_increments(check, poly: dict, path: str) -> list:
    for key in ("start", "increments"):
        if key not in poly:
            check.fail(path, f"missing key {key} (a start point needs increments, and increments a start)")
    start = check.point(poly["start"], f"{path}.start")
    steps = poly["increments"]
    if not isinstance(steps, list):
        check.fail(f"{path}.increments", f"expected a list of [dx, dy, dz] steps, got {_kind(check, steps)}")
    points = np.empty((len(steps) + 1, 3))
    points[0] = start
    for j, step in enumerate(steps):
        # One step at a time, in order: the same sums on every machine.
        with np.errstate(over="ignore", invalid="ignore"):
            points[j + 1] = points[j] + check.point(step, f"{path}.increments[{j}]")
        if not np.isfinite(points[j + 1]).all():
            check.fail(f"{path}.increments[{j}]", "the vertex it reaches is not a finite point")
    if len(points) > 1 and (points[-1] == points[0]).all():
        points = points[:-1]  # a last step back to the start closes the path, as it closes anyway
    if len(points) < 3:
        check.fail(f"{path}.increments", f"a polygon needs at least 3 vertices, got {len(points)}")
    return points.tolist()


def _xy_plane(check, poly: dict, path: str) -> list:
    for key in ("xy", "plane"):
        if key not in poly:
            check.fail(path, f"missing key {key} (x, y points need the plane, and the plane x, y points)")
    plane = poly["plane"]
    if not isinstance(plane, list) or len(plane) != 4:
        check.fail(f"{path}.plane", f"expected 4 finite numbers [A, B, C, D], got {_kind(check, plane)}")
    A, B, C, D = (check.number(v, f"{path}.plane[{i}]") for i, v in enumerate(plane))
    if C == 0:
        check.fail(f"{path}.plane", "C is 0: the plane is parallel to the z axis, so x, y do not fix z")
    xy = poly["xy"]
    if not isinstance(xy, list):
        check.fail(f"{path}.xy", f"expected a list of [x, y] points, got {_kind(check, xy)}")
    if len(xy) < 3:
        check.fail(f"{path}.xy", f"a polygon needs at least 3 vertices, got {len(xy)}")
    out = []
    for j, p in enumerate(xy):
        if not isinstance(p, list) or len(p) != 2:
            check.fail(f"{path}.xy[{j}]", f"expected 2 finite numbers, got {_kind(check, p)}")
        x = check.number(p[0], f"{path}.xy[{j}][0]")
        y = check.number(p[1], f"{path}.xy[{j}][1]")
        z = -((A * x + B * y) + D) / C
        if not math.isfinite(z):
            check.fail(f"{path}.xy[{j}]", "z = -(Ax + By + D) / C is not a finite number here")
        out.append([x, y, z])
    return out


def _kind(check, value) -> str:
    from halftone.scene import _kind as kind  # scene.py imports this module

    return kind(value)


# --- Transforms --------------------------------------------------------------

def _cos_sin(degrees: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees; exact at multiples of 90."""
    quarter = degrees / 90.0
    if quarter.is_integer():
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(quarter) % 4]
    r = math.radians(degrees)
    return math.cos(r), math.sin(r)


def _matmul(a: list, b: list) -> list:
    """4x4 product of nested lists, each sum in index order (plain floats: no BLAS)."""
    return [[((a[i][0] * b[0][j] + a[i][1] * b[1][j]) + a[i][2] * b[2][j]) + a[i][3] * b[3][j]
             for j in range(4)] for i in range(4)]


def _identity() -> list:
    return [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]


def object_matrix(check, obj: dict, path: str) -> list:
    """The object's 4x4 affine matrix (nested lists): ``matrix``, or translate . rotate . scale."""
    if "matrix" in obj:
        others = sorted({"translate", "rotate", "scale"} & set(obj))
        if others:
            check.fail(f"{path}.matrix", f"give either matrix or {', '.join(others)}, not both")
        m = obj["matrix"]
        if not isinstance(m, list) or len(m) != 4 or not all(isinstance(r, list) and len(r) == 4 for r in m):
            check.fail(f"{path}.matrix", "expected 4 rows of 4 finite numbers (row-major, for column vectors)")
        rows = [[check.number(v, f"{path}.matrix[{i}][{j}]") for j, v in enumerate(r)] for i, r in enumerate(m)]
        if rows[3] != [0.0, 0.0, 0.0, 1.0]:
            check.fail(f"{path}.matrix[3]", f"the last row of an affine matrix must be [0, 0, 0, 1], got {m[3]}")
        return rows

    # Scale, then rotate about x, then y, then z, then translate: p' = T Rz Ry Rx S p.
    m = _identity()
    if "scale" in obj:
        value = obj["scale"]
        if isinstance(value, list):
            s = check.point(value, f"{path}.scale").tolist()
        else:
            s = [check.number(value, f"{path}.scale")] * 3
        if 0.0 in s:
            check.fail(f"{path}.scale", "must not be 0 (it would flatten the mesh)")
        m = _matmul([[s[0], 0, 0, 0], [0, s[1], 0, 0], [0, 0, s[2], 0], [0, 0, 0, 1.0]], m)
    if "rotate" in obj:
        rx, ry, rz = check.point(obj["rotate"], f"{path}.rotate").tolist()
        c, s = _cos_sin(rx)
        m = _matmul([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]], m)
        c, s = _cos_sin(ry)
        m = _matmul([[c, 0, s, 0], [0, 1.0, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]], m)
        c, s = _cos_sin(rz)
        m = _matmul([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]], m)
    if "translate" in obj:
        t = check.point(obj["translate"], f"{path}.translate").tolist()
        m = _matmul([[1.0, 0, 0, t[0]], [0, 1.0, 0, t[1]], [0, 0, 1.0, t[2]], [0, 0, 0, 1.0]], m)
    return m


def apply_matrix(m: list, points: np.ndarray) -> np.ndarray:
    """Points (n, 3) through an affine 4x4 matrix, each coordinate summed in index order."""
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    out = np.empty_like(points, dtype=np.float64)
    for k in range(3):
        out[:, k] = ((m[k][0] * x + m[k][1] * y) + m[k][2] * z) + m[k][3]
    return out


# --- Meshes ------------------------------------------------------------------

def mesh_triangles(data: bytes, file_type: str) -> np.ndarray:
    """The triangles of a mesh file's bytes as float64 (n, 3, 3), or ValueError.

    Read with trimesh without processing (no merging, no reordering): OBJ and
    STL faces come in file order, each face of n corners as a fan of n - 2
    triangles in its place; a PLY file's triangles come first, then its faces
    of more corners as fans, each group in file order (trimesh's grouping).
    """
    import trimesh  # only scenes with meshes pay for the import

    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=file_type, force="mesh",
                            process=False, maintain_order=True)
    except Exception as e:  # trimesh raises many kinds on a bad file
        message = " ".join(str(e).split()) or type(e).__name__
        raise ValueError(f"not a readable {file_type.upper()} mesh: {message}") from None
    faces = getattr(mesh, "faces", None)
    vertices = getattr(mesh, "vertices", None)
    if faces is None or vertices is None or len(faces) == 0:
        raise ValueError(f"the {file_type.upper()} mesh has no faces")
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError("a face names a vertex the mesh does not have")
    triangles = vertices[faces]
    if not np.isfinite(triangles).all():
        raise ValueError("a vertex is not a finite point")
    return triangles


def _read_mesh(check, obj: dict, path: str, base_dir: Optional[str]) -> np.ndarray:
    name = obj.get("mesh")
    if name is None:
        check.fail(path, "missing key mesh (the mesh file to read)")
    if not isinstance(name, str) or not name:
        check.fail(f"{path}.mesh", f"expected a file name, got {_kind(check, name)}")
    if "format" in obj:
        file_type = obj["format"]
        if file_type not in MESH_FORMATS.values():
            check.fail(f"{path}.format", f'expected "obj", "stl" or "ply", got {_kind(check, file_type)}')
    else:
        file_type = MESH_FORMATS.get(os.path.splitext(name)[1].lower())
        if file_type is None:
            check.fail(f"{path}.mesh", f"{name}: unknown mesh format (use .obj, .stl or .ply, or give format)")
    full = os.path.join(base_dir or os.getcwd(), name)
    try:
        with open(full, "rb") as f:
            data = f.read()
    except OSError as e:
        check.fail(f"{path}.mesh", f"cannot read {name}: {e.strerror or e}")
    try:
        return mesh_triangles(data, file_type)
    except ValueError as e:
        check.fail(f"{path}.mesh", f"{name}: {e}")


def parse_objects(check, value, base_dir: Optional[str], material, resolver=None) -> tuple:
    """The polygons of a scene's ``objects`` list, in order.

    Returns ``(vertices (n, 3), offsets (k + 1,), colors (k, 3), materials (k, 2),
    material_index (k,))`` for the k polygons of all objects (a mesh's are
    triangles, a primitive's quads and triangles); ``material`` is the
    scene's, the default of each object's ``material``.  With a
    ``materials.MaterialResolver`` an object's ``material`` may be a name or
    any material object, and ``material_index`` says which entry each polygon has.
    """
    if not isinstance(value, list):
        check.fail("objects", f"expected a list of object definitions, got {_kind(check, value)}")
    parts, colors, materials, all_counts, indices = [], [], [], [], []
    for i, item in enumerate(value):
        path = f"objects[{i}]"
        obj = check.object(item, path, _OBJECT_KEYS)
        if resolver is not None:
            index = resolver.resolve(obj["material"], f"{path}.material") if "material" in obj else 0
            chosen = resolver.material_of(index)
            K, M = chosen.K, chosen.M
            default_color = list(chosen.color) if chosen.color is not None else 1
        else:
            index, default_color = 0, 1
            mat = check.object(obj.get("material", {}), f"{path}.material", _MATERIAL_KEYS)
            K = check.number(mat.get("K", material.K), f"{path}.material.K", 0)
            M = check.number(mat.get("M", material.M), f"{path}.material.M", 0)
        color = check.color(obj.get("color", default_color), f"{path}.color")
        matrix = object_matrix(check, obj, path)
        own_colors = None
        if "primitive" in obj:
            local, counts, own_colors = primitive_polygons(check, obj, path)
        else:
            for key in sorted(set(obj) & PRIMITIVE_KEYS):
                check.fail(f"{path}.{key}", "a key of a primitive, not of a mesh")
            triangles = _read_mesh(check, obj, path, base_dir)
            local, counts = triangles.reshape(-1, 3), np.full(len(triangles), 3, dtype=np.int64)
        with np.errstate(over="ignore", invalid="ignore"):
            points = apply_matrix(matrix, local)
        if not np.isfinite(points).all():
            check.fail(path, "the transform takes a vertex beyond the finite numbers")
        parts.append(points)
        all_counts.append(counts)
        n = len(counts)
        colors.append(own_colors if own_colors is not None else np.broadcast_to(color, (n, 3)))
        materials.append(np.broadcast_to([K, M], (n, 2)))
        indices.append(np.full(n, index, dtype=np.int32))
    if not parts:
        return (np.zeros((0, 3)), np.zeros(1, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 2)),
                np.zeros(0, dtype=np.int32))
    vertices = np.concatenate(parts)
    offsets = np.zeros(sum(len(c) for c in all_counts) + 1, dtype=np.int64)
    np.cumsum(np.concatenate(all_counts), out=offsets[1:])
    return (vertices, offsets, np.concatenate(colors).astype(np.float64),
            np.concatenate(materials).astype(np.float64), np.concatenate(indices))

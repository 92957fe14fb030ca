"""src/halftone/objects.py: mesh objects (OBJ, STL, PLY), transforms, materials, and the paper's polygon forms."""
import json
import math
import struct

import numpy as np
import pytest

from halftone.errors import SceneError
from halftone.objects import apply_matrix, object_matrix
from halftone.render import render
from halftone.scene import _Checker, load_scene, parse_scene

# A unit square in z = 0 as one quad and a triangle beside it.
OBJ = """# a quad and a triangle
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
f 1 2 3 4
f 2 5 3
"""

PLY = """ply
format ascii 1.0
element vertex 5
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
2 0 0
4 0 1 2 3
3 1 4 2
"""


def binary_stl(triangles) -> bytes:
    out = [b"\0" * 80, struct.pack("<I", len(triangles))]
    for tri in triangles:
        out.append(struct.pack("<12fH", 0, 0, 0, *[c for v in tri for c in v], 0))
    return b"".join(out)


TRI = {"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}


@pytest.fixture
def meshes(tmp_path):
    (tmp_path / "shape.obj").write_text(OBJ)
    (tmp_path / "shape.ply").write_text(PLY)
    (tmp_path / "shape.stl").write_bytes(binary_stl([[(0, 0, 0), (1, 0, 0), (1, 1, 0)],
                                                    [(1, 1, 0), (0, 1, 0), (0, 0, 0)]]))
    return tmp_path


def scene_with(tmp_path, data, name="scene.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return load_scene(str(path))


def triangles(scene):
    return [scene.vertices[scene.offsets[k]:scene.offsets[k + 1]].tolist() for k in range(scene.n_polygons)]


def test_obj_faces_become_triangles_in_file_order(meshes):
    s = scene_with(meshes, {"objects": [{"mesh": "shape.obj"}]})
    assert triangles(s) == [
        [[0, 0, 0], [1, 0, 0], [1, 1, 0]],      # the quad as a fan, in its place
        [[1, 1, 0], [0, 1, 0], [0, 0, 0]],
        [[1, 0, 0], [2, 0, 0], [1, 1, 0]],      # then the triangle
    ]
    assert s.offsets.tolist() == [0, 3, 6, 9]


def test_stl_in_file_order(meshes):
    s = scene_with(meshes, {"objects": [{"mesh": "shape.stl"}]})
    assert triangles(s) == [[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[1, 1, 0], [0, 1, 0], [0, 0, 0]]]


def test_ply_triangles_come_before_larger_faces(meshes):
    s = scene_with(meshes, {"objects": [{"mesh": "shape.ply"}]})
    assert triangles(s) == [
        [[1, 0, 0], [2, 0, 0], [1, 1, 0]],      # the PLY's triangle first (trimesh's grouping)
        [[0, 0, 0], [1, 0, 0], [1, 1, 0]],
        [[1, 1, 0], [0, 1, 0], [0, 0, 0]],
    ]


def test_polygons_first_then_objects_in_order_with_colors(meshes):
    s = scene_with(meshes, {"polygons": [{**TRI, "color": 0.5}],
                            "objects": [{"mesh": "shape.stl", "color": [1, 0, 0]},
                                        {"mesh": "shape.obj", "translate": [0, 0, 1]}]})
    assert s.n_polygons == 1 + 2 + 3
    assert s.colors.tolist() == [[0.5] * 3] + [[1, 0, 0]] * 2 + [[1, 1, 1]] * 3
    assert triangles(s)[0] == TRI["vertices"]
    assert triangles(s)[3] == [[0, 0, 1], [1, 0, 1], [1, 1, 1]]
    assert s.materials is None  # every object uses the scene's material


def test_mesh_path_is_relative_to_the_scene_file(meshes, tmp_path, monkeypatch):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "m.obj").write_text(OBJ)
    monkeypatch.chdir(meshes)  # not where the scene is
    s = scene_with(sub, {"objects": [{"mesh": "m.obj"}]})
    assert s.n_polygons == 3
    # Scene text with no file: relative to the current folder.
    s = load_scene("<stdin>", text=json.dumps({"objects": [{"mesh": "shape.obj"}]}))
    assert s.n_polygons == 3


def test_translate_rotate_scale_order():
    # scale, then rotate about x, then y, then z, then translate
    m = object_matrix(_Checker("s.json"), {"scale": [2, 3, 4], "rotate": [90, 0, 90], "translate": [10, 20, 30]}, "o")
    p = apply_matrix(m, np.array([[1.0, 1.0, 1.0]]))[0]
    # (2, 3, 4) -> rx 90: (2, -4, 3) -> rz 90: (4, 2, 3) -> + t
    assert p.tolist() == [14.0, 22.0, 33.0]


def test_rotation_by_other_angles_matches_trigonometry():
    m = object_matrix(_Checker("s.json"), {"rotate": [0, 30, 0]}, "o")
    p = apply_matrix(m, np.array([[1.0, 0.0, 0.0]]))[0]
    assert p == pytest.approx([math.cos(math.radians(30)), 0, -math.sin(math.radians(30))], abs=1e-15)


def test_matrix_is_row_major_for_column_vectors(meshes):
    matrix = [[0, -1, 0, 5], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    s = scene_with(meshes, {"objects": [{"mesh": "shape.stl", "matrix": matrix}]})
    assert triangles(s)[0] == [[5, 0, 0], [5, 1, 0], [4, 1, 0]]


def test_object_material_shades_its_polygons(meshes):
    base = {"width": 20, "height": 20, "material": {"K": 0.5, "M": 0.1},
            "camera": {"eye": [0.5, 0.5, 5], "target": [0.5, 0.5, 0], "projection": "orthographic", "scale": 0.2},
            "lights": [{"direction": [0, 0, -1]}]}
    plain = render(scene_with(meshes, {**base, "objects": [{"mesh": "shape.stl"}]}))
    shaded = render(scene_with(meshes, {**base, "objects": [{"mesh": "shape.stl", "material": {"K": 0.2}}]}))
    assert plain.image[10, 10] == pytest.approx(0.5 + 0.1)
    assert shaded.image[10, 10] == pytest.approx(0.2 + 0.1)  # M from the scene, K its own


def test_a_scene_mixing_polygons_and_meshes_renders_both(meshes):
    data = {"width": 60, "height": 40, "camera": {"eye": [1, 0.5, 4], "target": [1, 0.5, 0]},
            "polygons": [{"vertices": [[-5, -5, -1], [5, -5, -1], [5, 5, -1], [-5, 5, -1]], "color": 0.3}],
            "objects": [{"mesh": "shape.obj", "color": 0.9}]}
    result = render(scene_with(meshes, data))
    seen = set(np.unique(result.ids).tolist())
    assert {0, 1, 2, 3} <= seen  # the backdrop polygon and all three mesh triangles


@pytest.mark.parametrize("obj,message", [
    ({}, "objects[0]: missing key mesh"),
    ({"mesh": "none.obj"}, "objects[0].mesh: cannot read none.obj: No such file or directory"),
    ({"mesh": "shape.xyz"}, "objects[0].mesh: shape.xyz: unknown mesh format"),
    ({"mesh": "shape.obj", "format": "fbx"}, 'objects[0].format: expected "obj", "stl" or "ply"'),
    ({"mesh": "broken.ply"}, "objects[0].mesh: broken.ply: not a readable PLY mesh"),
    ({"mesh": "empty.obj"}, "objects[0].mesh: empty.obj: the OBJ mesh has no faces"),
    ({"mesh": "shape.obj", "scale": 0}, "objects[0].scale: must not be 0"),
    ({"mesh": "shape.obj", "rotate": [1, 2]}, "objects[0].rotate: expected 3 finite numbers, got 2"),
    ({"mesh": "shape.obj", "matrix": [[1, 0, 0, 0]]}, "objects[0].matrix: expected 4 rows of 4"),
    ({"mesh": "shape.obj", "matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]},
     "objects[0].matrix[3]: the last row of an affine matrix must be [0, 0, 0, 1]"),
    ({"mesh": "shape.obj", "matrix": [[1, 0, 0, 0]] * 4, "translate": [1, 2, 3]},
     "objects[0].matrix: give either matrix or translate, not both"),
    ({"mesh": "shape.obj", "color": 2}, "objects[0].color: must be <= 1"),
    ({"mesh": "shape.obj", "material": {"K": -1}}, "objects[0].material.K: must be >= 0"),
    ({"mesh": "shape.obj", "material": {"k": 1}}, "objects[0].material.k: unknown key"),
    ({"mesh": "shape.obj", "scale": 1e308, "translate": [1e308, 0, 0]},
     "objects[0]: the transform takes a vertex beyond the finite numbers"),
    ({"mesh": "shape.obj", "size": 2}, "objects[0].size: unknown key"),
])
def test_bad_objects_name_file_path_and_problem(meshes, obj, message):
    (meshes / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    (meshes / "empty.obj").write_text("v 0 0 0\n")
    path = meshes / "scene.json"
    path.write_text(json.dumps({"objects": [obj]}))
    with pytest.raises(SceneError) as e:
        load_scene(str(path))
    assert str(e.value).startswith(f"{path}: ")
    assert message in str(e.value) and "\n" not in str(e.value)


def test_objects_must_be_a_list():
    with pytest.raises(SceneError, match="objects: expected a list"):
        parse_scene({"objects": {"mesh": "a.obj"}}, "s.json")


# --- The paper's other input forms ---------------------------------------------------

def test_start_point_with_increments():
    s = parse_scene({"polygons": [{"start": [1, 2, 3], "increments": [[1, 0, 0], [0, 1, 0.5], [-1, 0, 0]]}]})
    assert triangles(s) == [[[1, 2, 3], [2, 2, 3], [2, 3, 3.5], [1, 3, 3.5]]]  # planar (tilted)


def test_increments_back_to_the_start_close_the_path():
    s = parse_scene({"polygons": [{"start": [0, 0, 0], "increments": [[1, 0, 0], [0, 1, 0], [-1, -1, 0]]}]})
    assert triangles(s) == [[[0, 0, 0], [1, 0, 0], [1, 1, 0]]]


def test_xy_points_with_the_plane_equation():
    # 2x + 0y + 4z - 8 = 0  ->  z = (8 - 2x) / 4
    s = parse_scene({"polygons": [{"xy": [[0, 0], [2, 0], [2, 3]], "plane": [2, 0, 4, -8], "color": 0.5}]})
    assert triangles(s) == [[[0, 0, 2], [2, 0, 1], [2, 3, 1]]]
    assert s.colors.tolist() == [[0.5] * 3]


def test_forms_mix_with_vertex_lists_in_index_order():
    s = parse_scene({"polygons": [TRI, {"start": [0, 0, 1], "increments": [[1, 0, 0], [0, 1, 0]]},
                                  {"xy": [[0, 0], [1, 0], [0, 1]], "plane": [0, 0, 1, -2]}, TRI]})
    assert s.offsets.tolist() == [0, 3, 6, 9, 12]
    assert s.vertices[3:9].tolist() == [[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 0, 2], [1, 0, 2], [0, 1, 2]]


@pytest.mark.parametrize("poly,message", [
    ({"start": [0, 0, 0]}, "polygons[0]: missing key increments"),
    ({"increments": [[1, 0, 0]]}, "polygons[0]: missing key start"),
    ({"start": [0, 0], "increments": []}, "polygons[0].start: expected 3 finite numbers, got 2"),
    ({"start": [0, 0, 0], "increments": [[1, 0, 0]]}, "polygons[0].increments: a polygon needs at least 3 vertices"),
    ({"start": [0, 0, 0], "increments": [[1, 0, 0], [0, "a", 0]]}, "polygons[0].increments[1]: expected 3 finite"),
    ({"start": [1e308, 0, 0], "increments": [[1e308, 0, 0], [0, 1, 0]]},
     "polygons[0].increments[0]: the vertex it reaches is not a finite point"),
    ({"start": [0, 0, 0], "increments": {}}, "polygons[0].increments: expected a list"),
    ({"xy": [[0, 0], [1, 0], [0, 1]]}, "polygons[0]: missing key plane"),
    ({"xy": [[0, 0], [1, 0], [0, 1]], "plane": [0, 0, 1]}, "polygons[0].plane: expected 4 finite numbers"),
    ({"xy": [[0, 0], [1, 0], [0, 1]], "plane": [1, 1, 0, 1]}, "polygons[0].plane: C is 0"),
    ({"xy": [[0, 0], [1, 0], [0, 1]], "plane": [0, 0, True, 1]}, "polygons[0].plane[2]: expected a finite number"),
    ({"xy": [[0, 0], [1, 0, 2], [0, 1]], "plane": [0, 0, 1, 1]}, "polygons[0].xy[1]: expected 2 finite numbers"),
    ({"xy": [[0, 0], [1, 0]], "plane": [0, 0, 1, 1]}, "polygons[0].xy: a polygon needs at least 3 vertices"),
    ({"xy": [[0, 0], [1e300, 0], [0, 1]], "plane": [1e300, 0, 1e-300, 0]}, "polygons[0].xy[1]: z = -(Ax + By + D) / C"),
    ({**TRI, "start": [0, 0, 0], "increments": []}, "polygons[0]: give one of vertices"),
    ({"start": [0, 0, 0], "increments": [], "xy": [], "plane": [0, 0, 1, 0]}, "polygons[0]: give one of vertices"),
])
def test_bad_paper_forms(poly, message):
    with pytest.raises(SceneError) as e:
        parse_scene({"polygons": [poly]}, "s.json")
    assert message in str(e.value), str(e.value)

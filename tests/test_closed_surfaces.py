"""Back faces of closed surfaces are left out, and the picture is the same.

csrc/closed.c is checked against an independent numpy reading of the same
conditions (tests/closed_reference.py), each condition on a scene built to
break it, and every picture culled against the same picture unculled and
against the brute-force reference.
"""
import numpy as np
import pytest

from halftone import kernel
from halftone.bench_scenes import torus_mesh
from halftone.camera import make_view
from halftone.closed_surfaces import closed_surfaces, hidden_back_faces
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
import closed_reference
from random_scenes import random_scene
from reference import reference_ids

OUTSIDE = {"eye": [0.3, 0.4, 3.7], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 45}


def cube(centre=(0.0, 0.0, 0.0), half=0.5):
    """Six outward quads (counter-clockwise seen from outside)."""
    c = np.asarray(centre, dtype=float)
    p = lambda x, y, z: (c + half * np.array([x, y, z])).tolist()  # noqa: E731
    return [
        [p(-1, -1, 1), p(1, -1, 1), p(1, 1, 1), p(-1, 1, 1)],      # +z
        [p(-1, -1, -1), p(-1, 1, -1), p(1, 1, -1), p(1, -1, -1)],  # -z
        [p(1, -1, -1), p(1, 1, -1), p(1, 1, 1), p(1, -1, 1)],      # +x
        [p(-1, -1, -1), p(-1, -1, 1), p(-1, 1, 1), p(-1, 1, -1)],  # -x
        [p(-1, 1, -1), p(-1, 1, 1), p(1, 1, 1), p(1, 1, -1)],      # +y
        [p(-1, -1, -1), p(1, -1, -1), p(1, -1, 1), p(-1, -1, 1)],  # -y
    ]


def scene_of(outlines, camera=OUTSIDE, width=64, height=64, **extra):
    polygons = [{"vertices": v, "color": [0.2 + 0.6 * (i % 5) / 4, 0.5, 0.8 - 0.6 * (i % 3) / 2]}
                for i, v in enumerate(outlines)]
    return {"width": width, "height": height, "camera": dict(camera), "polygons": polygons, **extra}


def torus(nu=24, nv=12):
    return [t.tolist() for t in torus_mesh(nu, nv)]


def hidden(data):
    scene = parse_scene(data)
    view = make_view(scene.camera, scene.width, scene.height)
    got = hidden_back_faces(scene.vertices, scene.offsets, view)
    want = closed_reference.hidden_back_faces(scene.vertices, scene.offsets, view.eye, view.basis[2],
                                              view.perspective, view.near)
    assert np.array_equal(got, want), "C and numpy readings of the conditions disagree"
    for threads in (2, 3, 7):  # the faces shared among threads: the same answer
        assert np.array_equal(hidden_back_faces(scene.vertices, scene.offsets, view, threads=threads), got)
        # in two steps, the surfaces found once and the view's part after
        surfaces = closed_surfaces(scene.vertices, scene.offsets, threads=threads)
        again = hidden_back_faces(scene.vertices, scene.offsets, view, threads=4 - threads % 3, surfaces=surfaces)
        assert np.array_equal(again, got), "the surfaces found first, then the view: another answer"
    return got


def assert_same_picture(data, method="edge", aa=0):
    scene = parse_scene(data)
    culled = render(scene, RenderOptions(method=method, aa=aa))
    whole = render(scene, RenderOptions(method=method, aa=aa, cull=False))
    want, ambiguous = reference_ids(data)
    assert np.array_equal(culled.ids[~ambiguous], want[~ambiguous])
    assert np.array_equal(culled.ids[~ambiguous], whole.ids[~ambiguous])
    differ = np.abs(culled.image - whole.image).reshape(len(want), data["width"], -1).max(axis=2)
    assert not (differ[~ambiguous] > 1e-12).any()
    return culled


def test_a_cube_seen_from_outside_loses_its_three_back_faces():
    mask = hidden(scene_of(cube(), camera=dict(OUTSIDE, eye=[2.0, 1.5, 3.7])))
    # the eye beyond the +x, +y and +z planes: the -z, -x and -y faces face away
    assert mask.tolist() == [False, True, False, True, False, True]


def test_a_torus_loses_its_back_faces_and_keeps_its_picture():
    data = scene_of(torus())
    mask = hidden(data)
    assert 0.3 * len(mask) < mask.sum() < 0.7 * len(mask)
    result = assert_same_picture(data)
    assert result.stats["polygons_culled"]["hidden_back_faces"] == int(mask.sum())


@pytest.mark.parametrize("method", ["quad", "edge", "scanline"])
def test_every_method_draws_the_same_culled_picture(method):
    assert_same_picture(scene_of(torus(20, 10) + cube((1.6, 0.2, 0.0), 0.4)), method=method)


@pytest.mark.parametrize("aa", [2, "exact"])
def test_anti_aliased_pictures_are_unchanged(aa):
    data = scene_of(torus(16, 8), mode="flat", width=32, height=32)
    culled = render(parse_scene(data), RenderOptions(aa=aa))
    whole = render(parse_scene(data), RenderOptions(aa=aa, cull=False))
    assert np.abs(culled.image - whole.image).max() < 1e-9


def test_orthographic_views_cull_too():
    camera = {"projection": "orthographic", "eye": [0.5, 0.7, 4.0], "target": [0, 0, 0],
              "up": [0, 1, 0], "scale": 0.6}
    data = scene_of(torus(), camera=camera)
    assert hidden(data).any()
    assert_same_picture(data)


def test_the_eye_within_the_box_but_outside_the_surface():
    # A cube turned 45 degrees about z leaves its box's corners empty; from
    # one of them (so the winding number is computed, and is 0) it is seen whole.
    turn = np.array([[1, -1, 0], [1, 1, 0], [0, 0, np.sqrt(2)]]) / np.sqrt(2)
    faces = [[(turn @ np.asarray(v)).tolist() for v in f] for f in cube(half=1.0)]
    camera = {"eye": [1.2, 1.2, 0.0], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 100, "near": 0.01}
    data = scene_of(faces, camera=camera)
    assert hidden(data).sum() == 5  # only the face towards the eye is in front
    assert_same_picture(data)


def test_no_culling_with_the_eye_inside():
    camera = {"eye": [0.0, 0.0, 0.0], "target": [0.3, 0.1, -1.0], "up": [0, 1, 0], "fov": 70, "near": 0.01}
    data = scene_of(cube(half=1.0), camera=camera)
    assert not hidden(data).any()
    assert_same_picture(data)


def test_no_culling_when_the_near_plane_cuts_the_surface():
    camera = dict(OUTSIDE, eye=[0.0, 0.0, 0.6], near=0.2)  # the near plane at z = 0.4 cuts the cube
    data = scene_of(cube(), camera=camera)
    assert not hidden(data).any()
    assert_same_picture(data)


def test_an_open_box_is_not_closed():
    data = scene_of(cube()[1:])  # no +z lid: its inside shows
    assert not hidden(data).any()
    assert_same_picture(data)


def test_a_face_flipped_against_its_neighbours_spoils_its_surface_only():
    faces = cube()
    faces[0] = faces[0][::-1]
    data = scene_of(faces + cube((1.5, 0.0, 0.0), 0.4))
    mask = hidden(data)
    assert not mask[:6].any() and mask[6:].sum() == 3
    assert_same_picture(data)


def test_an_edge_of_three_faces_is_not_a_closed_surface():
    faces = cube()
    fin = [[0.5, 0.5, 0.5], [0.5, -0.5, 0.5], [1.5, 0.0, 0.5]]  # shares the +z/+x edge... with a flap
    fin_edge = [[0.5, -0.5, 0.5], [0.5, 0.5, 0.5], [1.2, 0.0, 0.9]]
    data = scene_of(faces + [fin, fin_edge])
    assert not hidden(data)[:6].any()
    assert_same_picture(data)


def test_translucent_surfaces_keep_their_back_faces():
    data = scene_of(cube(), materials={"glass": {"opacity": 0.5}})
    for polygon in data["polygons"]:
        polygon["material"] = "glass"
    scene = parse_scene(data)
    result = render(scene, RenderOptions(method="edge"))
    assert result.stats["polygons_culled"]["hidden_back_faces"] == 0


def test_two_faces_back_to_back_enclose_nothing():
    square = [[-0.5, -0.5, 0.0], [0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [-0.5, 0.5, 0.0]]
    data = scene_of([square, square[::-1], cube((2, 0, 0))[0], cube((2, 0, 0))[1]])
    assert not hidden(data).any()


def test_vertices_join_only_where_exactly_equal():
    faces = cube()
    faces[2][0] = [faces[2][0][0] + 1e-12, faces[2][0][1], faces[2][0][2]]  # a hairline crack
    assert not hidden(scene_of(faces)).any()


def test_minus_zero_is_zero():
    faces = cube(half=1.0, centre=(1.0, 1.0, 1.0))  # corners at 0.0
    faces = [[[(-0.0 if c == 0 and (i + j) % 2 else c) for c in v] for j, v in enumerate(f)]
             for i, f in enumerate(faces)]
    assert hidden(scene_of(faces)).tolist() == hidden(scene_of(cube(half=1.0, centre=(1.0, 1.0, 1.0)))).tolist()
    assert hidden(scene_of(faces)).sum() == 5  # the eye is beyond the +z face only


@pytest.mark.parametrize("seed", [3, 4])
def test_random_scenes_have_no_closed_surfaces_and_lose_nothing(seed):
    data = random_scene(seed, n_polygons=120, projection="perspective", width=48, height=48,
                        placement="outside")
    assert not hidden(data).any()


def test_many_closed_surfaces_far_from_the_origin():
    # translated 1e6 with the camera: volumes and facing keep their digits
    shift = np.array([1e6, -1e6, 1e6])
    faces = [[(np.asarray(v) + shift).tolist() for v in f] for f in torus(16, 8) + cube((1.6, 0, 0), 0.3)]
    camera = dict(OUTSIDE, eye=(np.array(OUTSIDE["eye"]) + shift).tolist(), target=shift.tolist())
    data = scene_of(faces, camera=camera)
    assert hidden(data).sum() > 100
    assert_same_picture(data)


def test_no_cull_flag_keeps_every_polygon(tmp_path):
    from click.testing import CliRunner
    import json
    from halftone.cli import main

    path = tmp_path / "torus.json"
    path.write_text(json.dumps(scene_of(torus(12, 6))))
    for flag, culled in (("--cull", True), ("--no-cull", False)):
        stats = tmp_path / f"{flag}.json"
        result = CliRunner().invoke(main, ["render", str(path), "-o", str(tmp_path / "out.png"),
                                           "--stats", str(stats), flag])
        assert result.exit_code == 0, result.output
        count = json.loads(stats.read_text())["polygons_culled"]["hidden_back_faces"]
        assert (count > 0) == culled


def test_a_cone_with_thousands_of_faces_at_its_apex():
    # the edges at one point are many: they are matched by sorting, not pairwise
    n = 3000
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([0.6 * np.cos(t), 0.6 * np.sin(t), np.full(n, -0.4)], axis=1)
    apex = [0.0, 0.0, 0.6]
    sides = [[apex, ring[i].tolist(), ring[(i + 1) % n].tolist()] for i in range(n)]
    base = [ring[::-1].tolist()]
    data = scene_of(sides + base, camera=dict(OUTSIDE, eye=[0.4, -2.5, 3.0]), width=48, height=48)
    mask = hidden(data)
    assert 0.2 * n < mask.sum() < 0.8 * n
    assert_same_picture(data)


def test_faces_back_to_back_that_leave_their_plane_are_flat_still():
    # Two quads on the same four corners, once each way, the corners off
    # their plane by 0.8e-5 (the scene may have 1e-5): their diagonals
    # enclose a sliver, but which is nearer is a tie, and both stay.
    w = 0.8e-5
    quad = [[-0.5, -0.5, w], [0.5, -0.5, -w], [0.5, 0.5, w], [-0.5, 0.5, -w]]
    data = scene_of([quad[::-1], quad, cube((2, 0, 0))[0], cube((2, 0, 0))[1]])
    assert not hidden(data).any()
    assert_same_picture(data)


def test_a_surface_whose_first_face_is_tiny_keeps_its_front_faces():
    # A closed U-shaped prism of unit size, one corner cut off by a triangle
    # 1.7e-103 across, which comes first (a case a review found).  Volumes
    # are summed in units of the first face's size, in which the others'
    # overflow: the sum has lost its sign, and the surface must keep its
    # back faces rather than hide its front ones.
    height, base, wall, depth, cut = 1.0, 0.05, 0.05, 1.5, 0.75 * 2.0 ** -341
    outline = [(0, 0), (1, 0), (1, height), (1 - wall, height), (1 - wall, base), (wall, base),
               (wall, height), (0, height)]  # counter-clockwise in (x, z)

    def at(p, y):
        return (float(p[0]), float(y), float(p[1]))

    front = [at(p, 0) for p in outline][::-1]
    back = [at(p, depth) for p in outline]
    sides = [[at(a, 0), at(c, 0), at(c, depth), at(a, depth)]
             for a, c in zip(outline, outline[1:] + outline[:1])]
    faces = [front, back] + sides
    corner, tiny_edges = (0.0, 0.0, 0.0), []
    for face in faces:
        if corner in face:
            i = face.index(corner)
            towards_before = tuple(float(v) for v in np.sign(face[i - 1]) * cut)
            towards_after = tuple(float(v) for v in np.sign(face[(i + 1) % len(face)]) * cut)
            face[i:i + 1] = [towards_before, towards_after]
            tiny_edges.append((towards_after, towards_before))  # the tiny face runs it the other way
    tiny = list(tiny_edges[0])
    while len(tiny) < 3:
        tiny.append(next(c for a, c in tiny_edges if a == tiny[-1] and c != tiny[0]))
    polygons = [tiny, sides[3]] + [f for f in faces if f is not sides[3]]
    vertices = np.array([p for f in polygons for p in f])
    offsets = np.cumsum([0] + [len(f) for f in polygons]).astype(np.int64)
    eye = np.array([3.0, -4.0, 2.5])
    forward = np.array([0.5, 0.75, 0.5]) - eye
    forward /= np.linalg.norm(forward)

    # The faces that face the eye, by the true orientation (a plain volume sum).
    volume = sum(np.dot(p[0], np.cross(p[i], p[i + 1])) for p in map(np.array, polygons)
                 for i in range(1, len(p) - 1))
    hidden = kernel.hidden_back_faces(vertices, offsets, eye, forward, True, 0.001)
    for k, face in enumerate(polygons):
        p = np.array(face)
        normal = sum(np.cross(p[i] - p[0], p[i + 1] - p[0]) for i in range(1, len(p) - 1))
        assert not (hidden[k] and np.sign(volume) * np.dot(normal, p[0] - eye) < 0), f"front face {k} hidden"


def _tiny_surfaces(rng):
    """Closed surfaces of one face (folded onto itself), two (back to back)
    and four (tetrahedra), some flipped inside out."""
    polygons = []
    for _ in range(40):
        a, b, c = rng.normal(size=(3, 3)) + [0, 0, -6]
        polygons += [[a, b, c, b], [a, b, c], [a, c, b]]
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    for k in range(30):
        p = tetra * 0.3 + rng.normal(size=3) + [0, 0, -6]
        faces = [[p[0], p[2], p[1]], [p[0], p[1], p[3]], [p[1], p[2], p[3]], [p[0], p[3], p[2]]]
        polygons += [f[::-1] for f in faces] if k % 3 == 0 else faces
    return polygons


def _same_on_any_number_of_threads(polygons):
    vertices = np.array([p for f in polygons for p in f], float)
    offsets = np.cumsum([0] + [len(f) for f in polygons]).astype(np.int64)
    eye, forward = np.zeros(3), np.array([0.0, 0.0, -1.0])
    want = closed_reference.hidden_back_faces(vertices, offsets, eye, forward, True, 0.001)
    assert want.sum() > 300
    for threads in (1, 2, 3, 5, 8, 64):
        got = kernel.hidden_back_faces(vertices, offsets, eye, forward, True, 0.001, threads=threads)
        assert np.array_equal(got, want), threads


def test_meshes_in_their_order_on_any_number_of_threads():
    """Each thread a run of a mesh's faces: the edges along the cuts between
    runs are matched at the end (tiny surfaces after the meshes, some
    spread over two runs)."""
    rng = np.random.default_rng(4)
    meshes = [np.array(t) + [dx, 0, -6] for dx in (-1.5, 1.5) for t in torus_mesh(60, 30)]
    _same_on_any_number_of_threads(meshes + _tiny_surfaces(rng))


def test_a_soup_of_faces_on_any_number_of_threads():
    """Faces in no order (most points in several threads' runs: welded on
    one thread instead), and tiny closed surfaces among them."""
    rng = np.random.default_rng(5)
    mesh = [np.array(t) + [0, 0, -6] for t in torus_mesh(30, 14)]
    polygons = _tiny_surfaces(rng) + mesh
    _same_on_any_number_of_threads([polygons[i] for i in rng.permutation(len(polygons))])


def _views_round(scene_data, rng, count):
    """Cameras all round (and into) a scene's objects, as scene dicts."""
    for i in range(count):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        distance = rng.choice([0.3, 1.2, 2.0, 4.0, 9.0])  # some inside, some cut by the near plane
        camera = {"eye": (direction * distance).tolist(), "target": rng.normal(scale=0.2, size=3).tolist(),
                  "up": [0.0, 1.0, 0.0] if abs(direction[1]) < 0.9 else [1.0, 0.0, 0.0],
                  "near": float(rng.choice([0.001, 0.5, 1.5])), "fov": 50}
        if i % 3 == 0:
            camera.update(projection="orthographic", scale=2.0)
        yield {**scene_data, "camera": camera}


def test_surfaces_found_once_give_every_views_back_faces():
    rng = np.random.default_rng(7)
    outlines = torus(20, 10) + cube((1.6, 0.0, 0.0), 0.4) + cube((-1.5, 0.3, 0.2), 0.3)
    outlines.append([[0, 0, 2], [1, 0, 2], [0, 1, 2]])  # and an open face
    data = scene_of(outlines)
    base = parse_scene(data)
    surfaces = closed_surfaces(base.vertices, base.offsets)
    assert len(surfaces.surfaces) == 3 and (surfaces.surface_of >= 0).sum() == len(outlines) - 1
    seen = set()
    for view_data in _views_round(data, rng, 60):
        scene = parse_scene(view_data)
        view = make_view(scene.camera, 64, 48)
        once = hidden_back_faces(scene.vertices, scene.offsets, view)
        want = closed_reference.hidden_back_faces(scene.vertices, scene.offsets, view.eye, view.basis[2],
                                                  view.perspective, view.near)
        assert np.array_equal(once, want)
        for threads in (1, 2):
            assert np.array_equal(hidden_back_faces(scene.vertices, scene.offsets, view, threads=threads,
                                                    surfaces=surfaces), once)
        seen.add(int(once.sum()))
    assert len(seen) > 3  # views that hide all three surfaces' back faces, some, and none


@pytest.mark.parametrize("offset", [-1e-12, 0.0, 1e-12, 1e-6])
def test_a_surface_at_the_near_plane_is_decided_by_its_vertices(offset):
    """The near plane through a cube's nearest corner, or just before or
    behind it: the box's quick test cannot tell, the vertices do."""
    corner = 0.5 * np.sqrt(3.0)
    eye = np.ones(3) / np.sqrt(3.0) * 3.0  # 3 from the centre, towards that corner
    near = 3.0 - corner + offset  # the corner (0.5, 0.5, 0.5) is at depth 3 - corner
    data = scene_of(cube(), camera={"eye": eye.tolist(), "target": [0, 0, 0], "up": [0, 1, 0],
                                    "fov": 60, "near": float(near)})
    got = hidden(data)  # (the same as the reference and the one-step answer, whichever)
    if offset:
        assert got.any() == (offset < 0)


def test_a_scene_keeps_its_surfaces_and_culls_the_same_at_each_size():
    data = scene_of(torus(24, 12))
    scene = parse_scene(data)
    first = render(scene, RenderOptions(width=64, height=48, method="quad"))
    assert ("closed_surfaces", True) in scene.derived
    kept = scene.derived[("closed_surfaces", True)]
    for size in ((64, 48), (33, 71)):
        again = render(scene, RenderOptions(width=size[0], height=size[1], method="quad"))
        fresh = render(parse_scene(data), RenderOptions(width=size[0], height=size[1], method="quad"))
        assert scene.derived[("closed_surfaces", True)] is kept
        assert again.stats["polygons_culled"] == fresh.stats["polygons_culled"]
        assert np.array_equal(again.ids, fresh.ids)
    assert first.stats["polygons_culled"]["hidden_back_faces"] > 100


def test_surfaces_not_of_these_polygons_are_refused():
    scene = parse_scene(scene_of(cube()))
    view = make_view(scene.camera, 32, 32)
    surfaces = closed_surfaces(scene.vertices, scene.offsets)
    with pytest.raises(ValueError, match="not those of these 3 polygons"):
        hidden_back_faces(scene.vertices[:12], scene.offsets[:4], view, surfaces=surfaces)
    broken = surfaces._replace(surface_of=np.full(6, 5, dtype=np.int32))
    with pytest.raises(ValueError, match="surface number out of range"):
        hidden_back_faces(scene.vertices, scene.offsets, view, surfaces=broken)

"""The C kernel on hostile arrays, through its Python entry points.

Each case here was found by the fuzz target (csrc/fuzz_kernel.c, `make fuzz`)
under AddressSanitizer and UBSan; under `make sanitize` this file runs against
the sanitized build, so a regression shows as a sanitizer report.
"""
import numpy as np
import pytest

from halftone import kernel
from halftone.errors import KernelError
from halftone.kernel import KernelPolygons

INT64_MIN = np.iinfo(np.int64).min
INT64_MAX = np.iinfo(np.int64).max


def polygons(xy, offsets, planes=None):
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    offsets = np.asarray(offsets, dtype=np.int64)
    if planes is None:
        planes = np.tile([0.0, 0.0, 1.0], (len(offsets) - 1, 1))
    return KernelPolygons(xy=xy, offsets=offsets, planes=np.asarray(planes, dtype=np.float64))


SQUARE = [(1, 1), (9, 1), (9, 9), (1, 9)] * 5  # 20 vertices


@pytest.mark.parametrize("offsets", [[17, INT64_MIN], [0, INT64_MIN], [INT64_MAX, 3], [5, 7], [-1, 3], [0, 21]])
def test_classify_and_winding_refuse_offsets_out_of_range(offsets):
    # [17, INT64_MIN]: the range check computed end - begin, which overflowed
    # (undefined), passed, and ht_winding read before the start of xy.
    p = polygons(SQUARE, offsets)
    with pytest.raises(IndexError):
        kernel.classify(p, 0, 0.0, 0.0, 4.0)
    assert kernel.winding(p, 0, 5.0, 5.0) == 0


@pytest.mark.parametrize("method", sorted(kernel.METHODS))
@pytest.mark.parametrize("offsets", [[0, 3, INT64_MIN], [0, 3, INT64_MAX], [0, 4, 2], [0, 2, 8], [1, 4]])
def test_subdivide_refuses_offsets_out_of_range(offsets, method):
    # [0, 3, INT64_MIN]: end - begin overflowed in the check of the offsets.
    p = polygons(SQUARE, offsets)
    with pytest.raises(KernelError, match="offsets"):
        kernel.subdivide(p, 16, 16, method=method)


@pytest.mark.parametrize("method", sorted(kernel.METHODS))
def test_edge_with_a_tiny_rise_and_a_huge_run(method):
    # An edge from (0, 20) to (1e300, 20 + 1e-10): its dx/dy overflows to
    # infinity.  The edge method wrote that into a segment of the display
    # file, which the scanner then refused (HT_ERR_TILING: a failed render).
    # Such vertices reach the kernel from a polygon cut at a tiny near plane.
    p = polygons([(0, 20), (1e300, 20 + 1e-10), (0, 40)], [0, 3])
    d = kernel.subdivide(p, 64, 64, method=method)
    ids = kernel.scan(d.entries, 64, 64, d.segments)
    rows = np.arange(64)[:, None] + 0.5
    inside = (rows > 20) & (rows < 40) & np.ones((1, 64), dtype=bool)  # the triangle, over the image
    assert (ids == np.where(inside, 0, -1)).all()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_python_refuses_non_finite_arrays_before_the_kernel(bad):
    xy = np.array(SQUARE[:4], dtype=np.float64)
    for field in ("xy", "planes"):
        arrays = {"xy": xy.copy(), "offsets": np.array([0, 4]), "planes": np.array([[0.0, 0.0, 1.0]])}
        arrays[field].flat[1] = bad
        p = KernelPolygons(**arrays)
        for call in (lambda: kernel.subdivide(p, 8, 8), lambda: kernel.classify(p, 0, 0, 0, 1),
                     lambda: kernel.winding(p, 0, 0.5, 0.5)):
            with pytest.raises(ValueError, match="finite"):
                call()


def test_huge_finite_values_give_a_status_not_a_crash():
    # Coordinates and planes near the top of the float range: products
    # overflow to infinity inside the kernel, which must still tile the image.
    p = polygons([(-1e308, -1e308), (1e308, -1e308), (1e308, 1e308), (-1e308, 1e308), (3, 3), (60, 10), (20, 50)],
                 [0, 4, 7], planes=[[1e300, -1e300, 1e300], [0.0, 0.0, 1.0]])
    for method in sorted(kernel.METHODS):
        d = kernel.subdivide(p, 64, 64, method=method)
        ids = kernel.scan(d.entries, 64, 64, d.segments)
        assert ids.shape == (64, 64) and set(np.unique(ids)) <= {-1, 0, 1}


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("faces", [3, 4, 40])
def test_back_face_culling_refuses_non_finite_coordinates_anywhere(bad, faces):
    # Tetrahedra (four faces each, closed) or three faces of one: the check
    # is made before any work for fewer than four faces, while the vertices
    # are joined for more, and must find a bad value in any place.
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces_of = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    xyz = np.concatenate([tetra[faces_of[k % 4]] + 3.0 * (k // 4) for k in range(faces)])
    offsets = np.arange(0, 3 * faces + 1, 3, dtype=np.int64)
    eye, forward = np.array([0.3, 0.3, -10.0]), np.array([0.0, 0.0, 1.0])
    kernel.hidden_back_faces(xyz, offsets, eye, forward, True, 0.1)  # finite: fine
    for at in (0, 4, xyz.size - 1):
        hostile = xyz.copy()
        hostile.flat[at] = bad
        with pytest.raises(KernelError, match="non-finite"):
            kernel.hidden_back_faces(hostile, offsets, eye, forward, True, 0.1)


def test_records_renumbered_map_their_fields_and_nothing_else():
    from halftone.kernel import FRAGMENT_DTYPE, SEGMENT_DTYPE

    rng = np.random.default_rng(3)
    lookup = np.array([7, 3, 11, -1], dtype=np.int32)  # (-1: the background's row, taken by -1)
    fragments = np.zeros(50, dtype=FRAGMENT_DTYPE)
    fragments["polygon"] = rng.integers(-1, 3, 50)
    fragments["x"], fragments["y"], fragments["weight"] = rng.integers(0, 9, 50), rng.integers(0, 9, 50), rng.random(50)
    segments = np.zeros(20, dtype=SEGMENT_DTYPE)
    segments["left"], segments["right"] = rng.integers(-1, 3, 20), rng.integers(-1, 3, 20)
    segments["x_first"], segments["dx_dy"] = rng.random(20), rng.random(20)
    for records, fields in ((fragments, ("polygon",)), (segments, ("left", "right"))):
        given = records.copy()
        out = kernel.renumbered(records, fields, lookup)
        assert records.tobytes() == given.tobytes()  # (a copy: the kernel's records untouched)
        for name in records.dtype.names:
            want = np.take(lookup, records[name]) if name in fields else records[name]
            assert out[name].tobytes() == np.asarray(want, dtype=records.dtype[name]).tobytes(), name
    assert len(kernel.renumbered(fragments[:0], ("polygon",), lookup)) == 0


@pytest.mark.parametrize("bad", [3, -2, 2**31 - 1, -2**31])
def test_records_renumbered_refuse_a_number_out_of_the_lookup(bad):
    from halftone.kernel import FRAGMENT_DTYPE

    fragments = np.zeros(3, dtype=FRAGMENT_DTYPE)
    fragments["polygon"] = [0, bad, 1]
    with pytest.raises(ValueError, match="out of the lookup"):
        kernel.renumbered(fragments, ("polygon",), np.array([5, 6, 7, -1], dtype=np.int32))


def _subdivide_status(xy, offsets, planes, threads, method="quad"):
    """ht_subdivide's status on arrays as given (past Python's own checks)."""
    from halftone.kernel import ffi, lib

    p = ffi.new("ht_polygons *")
    p.n_polygons, p.n_vertices = len(offsets) - 1, len(xy)
    p.xy = ffi.from_buffer("double[]", xy)
    p.offsets = ffi.from_buffer("int64_t[]", offsets)
    p.planes = ffi.from_buffer("double[]", planes)
    options = ffi.new("ht_options *")
    lib.ht_default_options(options)
    options.width = options.height = 16
    options.method = kernel.METHODS[method]
    options.threads = threads
    good = np.zeros(len(offsets), dtype=np.int64)  # (sizes from sound offsets: the call is to refuse)
    good[1:] = np.arange(1, len(offsets)) * 3
    p.offsets = ffi.from_buffer("int64_t[]", good)
    size = lib.ht_subdivide_scratch_size(p, options)
    p.offsets = ffi.from_buffer("int64_t[]", offsets)
    scratch = np.zeros(size, dtype=np.uint8)
    capacity = lib.ht_display_file_capacity(options)
    entries = np.zeros((capacity, 5), dtype=np.int32)
    out = ffi.new("ht_display_file *")
    out.entries, out.entries_capacity = ffi.from_buffer("ht_entry[]", entries), capacity
    return lib.ht_subdivide(p, options, ffi.from_buffer(scratch), size, out, ffi.NULL)


@pytest.mark.parametrize("method", sorted(kernel.METHODS))
@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("case", ["bad offset late", "negative offset at a run's start",
                                  "not finite early, bad offset late", "not finite late"])
def test_a_big_scene_is_checked_on_threads_as_in_one_pass(case, threads, method):
    # 60,000 triangles: the checks run in one to three runs (16,384 a run
    # at the least).  A bad offset anywhere is reported before a number that
    # is not finite anywhere, and no run reads points through an offset the
    # run before found bad.
    from halftone.kernel import lib

    n = 60000
    rng = np.random.default_rng(5)
    xy = np.ascontiguousarray(rng.random((3 * n, 2)) * 16)
    offsets = np.arange(n + 1, dtype=np.int64) * 3
    planes = np.tile([0.0, 0.0, 1.0], (n, 1))
    if case == "bad offset late":
        offsets[55000] = offsets[55001]
    elif case == "negative offset at a run's start":
        offsets[n // 2] = offsets[n // 3] = -(1 << 40)
    elif case == "not finite early, bad offset late":
        xy[10, 1] = np.nan
        offsets[59000] = 3 * n + 7
    else:
        planes[58000, 2] = np.inf
    want = lib.HT_ERR_NONFINITE if case == "not finite late" else lib.HT_ERR_OFFSETS
    assert _subdivide_status(xy, offsets, np.ascontiguousarray(planes), threads, method) == want


@pytest.mark.parametrize("method", sorted(kernel.METHODS))
def test_edges_whose_sides_are_not_known_are_not_taken_to_miss_a_pixel(method):
    # Three half-planes as triangles with ends some 1e200 pixels off: every
    # corner's side of every edge is inf - inf, NaN.  Their parts in the
    # pixel add up to it (1/8 + 1/8 + 3/4), but two of them overlap; an
    # edge whose side is not known may enter the pixel, so the faces are
    # not taken as meeting edge to edge there.
    X = 1e200
    xy = np.array([[-X, -X / 4], [X, X / 4], [0, -X], [X, X / 2], [-X, -X / 2], [0, X],
                   [-2 * X, -X / 2], [2 * X, X / 2], [0, -2 * X]])
    p = KernelPolygons(xy=xy, offsets=np.array([0, 3, 6, 9], dtype=np.int64),
                       planes=np.array([[0, 0, 1.0], [0, 0, 3.0], [0, 0, 2.0]]))
    result = kernel.subdivide(p, 2, 2, method=method, aa="exact")
    assert result.stats.counts["aa_edge_to_edge"] == 0
    for x, y in {(int(f["x"]), int(f["y"])) for f in result.fragments}:
        mine = result.fragments[(result.fragments["x"] == x) & (result.fragments["y"] == y)]
        assert abs(mine["weight"].sum() - 1) < 1e-6

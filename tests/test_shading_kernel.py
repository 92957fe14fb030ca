"""The C shading functions (csrc/shade.c) against lighting.py's numpy reading of them.

LightingModel.evaluate computes the per-pixel terms in numpy over a batch of
pixels; kernel.shade_lit computes them one pixel at a time.  Both take the
same steps in the same order, so they agree bit for bit, except for what
each takes from its own library: powers with exponents neither whole nor
half (C's pow, numpy's power) and exponential fog (exp), a rounding or so
apart.  (And where numpy decides for a whole batch what C decides per pixel:
a polygon without a highlight, W = 0, beside one with, in a batch, gets 0 x
its falloff's inverse added in numpy, which is NaN where that inverse is
infinite, a light on the surface itself; C leaves it out.  The reference is
therefore taken both over every pixel at once and polygon by polygon.)
Scenes are drawn at random over every option the model has: lights of
either kind and several of them, falloffs, highlights, exponents, materials
per polygon, M_color, fog of either model, gray and colour, perspective and
orthographic views; and the combinations the random draw meets rarely are
asked for by name.
"""
import numpy as np
import pytest

from halftone import kernel
from halftone.camera import make_view, project_polygons
from halftone.lighting import COUNT_KEYS, LightingModel
from halftone.scene import parse_scene
from halftone.shading import picture_channels, resolve_mode

WIDTH, HEIGHT = 48, 36


def random_lit_scene(seed: int, *, exact_powers: bool, fog=False, light_kind=None, perspective=None,
                     highlight=None) -> dict:
    """fog: False, True (either model), "linear" or "exponential"; light_kind:
    None (either kind) or "point" / "directional"; perspective: None (either)
    or a bool; highlight: None (any) or every material's, in specular mode
    with a highlight on every material."""
    rng = np.random.default_rng(seed)
    polygons = []
    for _ in range(int(rng.integers(3, 9))):
        centre = rng.uniform(-1.5, 1.5, 3)
        a, b = rng.normal(size=3), rng.normal(size=3)
        corners = [centre + 0.9 * (np.cos(t) * a + np.sin(t) * b) for t in np.linspace(0, 2 * np.pi, 5)[:-1]]
        polygon = {"vertices": np.round(corners, 6).tolist(), "color": rng.uniform(0, 1, 3).round(4).tolist()}
        if rng.random() < 0.5:
            polygon["material"] = str(rng.choice(["one", "two"]))
        polygons.append(polygon)

    def exponent():
        if exact_powers:
            return float(rng.choice([1, 2, 3, 10, 0.5, 1.5, 2.5]))
        return float(rng.choice([0.7, 1.3, 7.25, 20.0]))

    def material():
        m = {"K": float(rng.uniform(0.2, 2)), "M": float(rng.uniform(0, 0.3)), "C": float(rng.uniform(0, 1)),
             "falloff": str(rng.choice(["none", "r", "r2", "sqrt"])), "u": exponent(),
             "W": float(rng.choice([0, 0.4, 0.8])) if highlight is None else 0.6, "w": exponent(),
             "highlight": highlight or str(rng.choice(["paper", "phong", "blinn"]))}
        if rng.random() < 0.4:
            m["M_color"] = rng.uniform(0, 1, 3).round(3).tolist()
        return m

    lights = []
    for _ in range(int(rng.integers(1, 4))):
        light = {"color": rng.uniform(0.3, 1, 3).round(3).tolist(), "intensity": float(rng.uniform(0.5, 2))}
        if light_kind == "point" or (light_kind is None and rng.random() < 0.6):
            light["position"] = rng.uniform(-4, 4, 3).round(3).tolist()
        else:
            light["direction"] = rng.normal(size=3).round(3).tolist()
        lights.append(light)
    perspective = rng.random() < 0.6 if perspective is None else perspective
    camera = ({"eye": [0.3, -0.5, 6], "target": [0, 0, 0], "fov": 50} if perspective
              else {"eye": [0.3, -0.5, 6], "projection": "orthographic", "scale": 2.5})
    data = {"width": WIDTH, "height": HEIGHT, "camera": camera, "polygons": polygons, "lights": lights,
            "material": material(), "materials": {"one": material(), "two": material()},
            "mode": str(rng.choice(["gray", "color", "specular"])) if highlight is None else "specular"}
    if fog:
        if fog == "exponential" or (fog is True and rng.random() < 0.5):
            data["atmosphere"] = {"color": [0.6, 0.7, 0.8], "density": rng.uniform(0.05, 0.4, 3).round(3).tolist(),
                                  "start": 2.0}
        else:
            data["atmosphere"] = {"color": [0.5, 0.5, 0.5], "model": "linear", "start": 3.0, "end": 9.0}
    return data


def model_and_pixels(data: dict, width: int = WIDTH, height: int = HEIGHT):
    """The scene's lighting model, and every polygon (and the background) at
    every pixel: what the functions give there, whether or not the polygon
    is seen at that pixel."""
    scene = parse_scene(data)
    view = make_view(scene.camera, width, height)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    mode = resolve_mode(scene)
    model = LightingModel.build(scene, screen, mode, picture_channels(scene, mode))
    n = screen.kernel.n_polygons
    pix = np.tile(np.arange(width * height), n + 1)
    poly = np.repeat(np.arange(-1, n), width * height).astype(np.int32)
    return model, pix, poly


def numpy_values(model: LightingModel, pix, poly, width):
    """The reference: evaluate() where a polygon's shading varies, its table
    row elsewhere, clamped; over all the pixels at once."""
    out = model.table[poly].copy()
    sel = np.flatnonzero(model.varies[poly])
    if len(sel):
        out[sel] = model.evaluate(pix[sel], poly[sel], width)
    clamped = int(np.count_nonzero(((out < 0) | (out > 1)).any(axis=1)))
    np.clip(out, 0.0, 1.0, out=out)
    return out, clamped


def numpy_values_by_polygon(model: LightingModel, pix, poly, width):
    """The same, each polygon's pixels a batch of their own."""
    out = np.empty((len(poly), model.channels))
    for k in np.unique(poly):
        at = np.flatnonzero(poly == k)
        out[at] = numpy_values(model, pix[at], poly[at], width)[0]
    return out


def counted(model: LightingModel, compute):
    """What compute() adds to the model's per-pixel counts."""
    before = dict(model.counts)
    result = compute()
    return result, {k: model.counts[k] - before[k] for k in COUNT_KEYS}


def check_exact(data: dict):
    model, pix, poly = model_and_pixels(data)
    (want, want_clamped), counts_numpy = counted(model, lambda: numpy_values(model, pix, poly, WIDTH))
    assert numpy_values_by_polygon(model, pix, poly, WIDTH).tobytes() == want.tobytes()
    for threads in (1, 2, 3):
        evaluated = model.evaluated_pixels
        (got, clamped), counts = counted(model, lambda: model.values(pix, poly, WIDTH, threads=threads))
        assert got.tobytes() == want.tobytes()
        assert clamped == want_clamped
        assert counts == counts_numpy
        assert model.evaluated_pixels - evaluated == int(np.count_nonzero(model.varies[poly]))
    return model, counts_numpy


@pytest.mark.parametrize("seed", range(40))
def test_the_same_bits_as_numpy_with_whole_and_half_exponents(seed):
    check_exact(random_lit_scene(seed, exact_powers=True))


@pytest.mark.parametrize("seed", range(12))
def test_the_same_bits_as_numpy_with_linear_fog(seed):
    model, counts = check_exact(random_lit_scene(200 + seed, exact_powers=True, fog="linear"))
    assert model.fog is not None and counts["fog_per_pixel"] == model.evaluated_pixels // 3 > 0


@pytest.mark.parametrize("perspective", [True, False])
@pytest.mark.parametrize("lights", ["point", "directional"])
@pytest.mark.parametrize("highlight", ["phong", "blinn", "paper"])
@pytest.mark.parametrize("seed", range(3))
def test_the_same_bits_as_numpy_for_each_light_view_and_highlight(perspective, lights, highlight, seed):
    data = random_lit_scene(300 + seed, exact_powers=True, light_kind=lights, perspective=perspective,
                            highlight=highlight)
    model, counts = check_exact(data)
    assert model.specular
    # Directional lights in an orthographic view leave nothing to vary; the
    # view vector is needed per pixel for phong and blinn otherwise.
    varies = lights == "point" or (perspective and highlight != "paper")
    assert (model.evaluated_pixels > 0) == varies
    assert (counts["view_vector_per_pixel"] > 0) == (varies and highlight != "paper")


@pytest.mark.parametrize("seed", range(40))
def test_within_a_rounding_of_numpy_with_other_exponents_and_fog(seed):
    model, pix, poly = model_and_pixels(random_lit_scene(100 + seed, exact_powers=False, fog=True))
    want, _ = numpy_values(model, pix, poly, WIDTH)
    got, _ = model.values(pix, poly, WIDTH, threads=2)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)


def test_a_light_on_the_surface_is_full_brightness_there():
    # The light at the world point a pixel centre sees: distance 0, so
    # cos theta is taken as 1 and the falloff's inverse is infinite; the
    # value is clamped to 1, polygon by polygon as in numpy.
    data = {"width": 8, "height": 8, "mode": "specular",
            "camera": {"eye": [0, 0, 5], "projection": "orthographic", "scale": 2},
            "polygons": [{"vertices": [[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]], "material": "dull"}],
            "materials": {"dull": {"W": 0, "falloff": "r", "C": 0}},
            "lights": [{"position": [0.25, 0.25, 0.0]}]}  # the centre of pixel (4, 3)
    model, pix, poly = model_and_pixels(data, 8, 8)
    got, _ = model.values(pix, poly, 8)
    want = numpy_values_by_polygon(model, pix, poly, 8)
    assert got.tobytes() == want.tobytes()
    lit = np.flatnonzero(poly == 0)
    assert np.all((got[lit] >= 0) & (got[lit] <= 1)) and got[lit[3 * 8 + 4]].min() == 1.0


def test_a_whole_picture_in_raster_order_is_the_pixels_named_one_by_one():
    model, _, _ = model_and_pixels(random_lit_scene(7, exact_powers=True, fog=True))
    ids = np.random.default_rng(1).integers(-1, model.table.shape[0] - 1, (HEIGHT, WIDTH)).astype(np.int32)
    whole, _ = model.values(None, ids, WIDTH)
    named, _ = model.values(np.arange(ids.size), ids.ravel(), WIDTH, threads=2)
    assert whole.tobytes() == named.tobytes()


def test_bad_polygon_numbers_and_pixels_are_refused_with_nothing_written():
    model, _, _ = model_and_pixels(random_lit_scene(3, exact_powers=True, fog=False))
    n = model.table.shape[0] - 1
    out = np.full((2, model.channels), 7.0)
    for ids, pixels in (([0, n], [0, 1]), ([0, -2], [0, 1]), ([0, 0], [0, -1])):
        with pytest.raises(ValueError, match="shade_lit"):
            kernel.shade_lit(model.kernel_model(), np.array(ids), WIDTH, pixels=np.array(pixels), out=out)
        assert np.all(out == 7.0)
    lit = model.kernel_model()
    for ids, pixels, match in ((np.array([2 ** 32, 0]), None, "ids: values out of the range"),
                               (np.array([0.0, 1.0]), None, "ids: expected integers"),
                               (np.array([0, 0]), np.array([0.5, 1.0]), "pixels: expected integers"),
                               (np.array([0, 0]), np.array([0]), "pixels: expected 2")):
        with pytest.raises(ValueError, match=match):
            kernel.shade_lit(lit, ids, WIDTH, pixels=pixels)
    with pytest.raises(ValueError, match="out"):
        kernel.shade_lit(lit, np.array([0, 0]), WIDTH, out=np.empty((3, model.channels)))
    for threads in (0, 65):
        with pytest.raises(ValueError, match="threads"):
            kernel.shade_lit(lit, np.array([0, 0]), WIDTH, threads=threads)


def test_a_model_with_codes_or_shapes_out_of_range_is_refused():
    model, _, _ = model_and_pixels(random_lit_scene(5, exact_powers=True, fog=False))
    good = model.kernel_model().arrays
    base = dict(channels=model.channels, perspective=model.perspective,
                view_plane=(model.view.ax, model.view.bx, model.view.ay, model.view.by), fog=None,
                specular=model.specular, view_dependent=model.view_dependent)
    for name in ("falloff", "highlight"):
        bad = dict(good, **{name: np.full_like(good[name], 4)})
        with pytest.raises(ValueError, match="codes"):
            kernel.shade_lit(kernel.LitModel(**base, **bad), np.array([0]), WIDTH)
    with pytest.raises(ValueError, match="normals: expected shape"):
        kernel.LitModel(**base, **dict(good, normals=np.ascontiguousarray(good["normals"].T)))
    with pytest.raises(ValueError, match="plane_h missing"):
        kernel.LitModel(**base, **{k: v for k, v in good.items() if k != "plane_h"})


@pytest.mark.parametrize("channels", [1, 3, 4])
def test_a_table_picture_is_each_ids_row_bit_for_bit(channels):
    rng = np.random.default_rng(channels)
    table = rng.random((6, channels))
    table[2, 0] = np.nan  # (copied as bits)
    ids = rng.integers(-1, 5, size=(37, 23)).astype(np.int32)
    ids[3, :] = 4  # a run
    got = kernel.shade_table(table, ids)
    expected = np.take(table, np.where(ids.ravel() < 0, 5, ids.ravel()), axis=0)
    assert got.shape == (ids.size, channels)
    assert got.tobytes() == expected.tobytes()


def test_a_table_picture_refuses_ids_outside_the_table():
    table = np.zeros((3, 3))
    for bad in (2, -2, 2**31 - 1):
        with pytest.raises(ValueError, match="out of -1 .. 1"):
            kernel.shade_table(table, np.array([0, bad, 1], dtype=np.int32))
    with pytest.raises(ValueError, match="out of -1 .. 1"):  # not wrapped round by the cast to int32
        kernel.shade_table(table, np.array([0, 2**32 + 1], dtype=np.int64))
    assert kernel.shade_table(table, np.array([1, -1], dtype=np.int64)).tolist() == [[0, 0, 0]] * 2
    with pytest.raises(ValueError, match="table"):
        kernel.shade_table(np.zeros((3, 5)), np.zeros(2, dtype=np.int32))
    assert kernel.shade_table(table, np.zeros(0, dtype=np.int32)).shape == (0, 3)

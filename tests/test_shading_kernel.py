"""The C shading functions (csrc/shade.c) against lighting.py's numpy reading of them.

LightingModel.evaluate computes the per-pixel terms in numpy, band by band;
kernel.shade_lit computes them one pixel at a time.  Both take the same
steps in the same order, so they agree bit for bit, except for what each
takes from its own library: powers with exponents neither whole nor half
(C's pow, numpy's power) and exponential fog (exp), a rounding or so apart.
Scenes are drawn at random over every option the model has: lights of
either kind and several of them, falloffs, highlights, exponents, materials
per polygon, M_color, fog of either model, gray and colour, perspective and
orthographic views.
"""
import numpy as np
import pytest

from halftone import kernel
from halftone.camera import make_view, project_polygons
from halftone.lighting import COUNT_KEYS, LightingModel
from halftone.scene import parse_scene
from halftone.shading import picture_channels, resolve_mode

WIDTH, HEIGHT = 48, 36


def random_lit_scene(seed: int, *, exact_powers: bool, fog: bool) -> dict:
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
             "W": float(rng.choice([0, 0.4, 0.8])), "w": exponent(),
             "highlight": str(rng.choice(["paper", "phong", "blinn"]))}
        if rng.random() < 0.4:
            m["M_color"] = rng.uniform(0, 1, 3).round(3).tolist()
        return m

    lights = []
    for _ in range(int(rng.integers(1, 4))):
        light = {"color": rng.uniform(0.3, 1, 3).round(3).tolist(), "intensity": float(rng.uniform(0.5, 2))}
        if rng.random() < 0.6:
            light["position"] = rng.uniform(-4, 4, 3).round(3).tolist()
        else:
            light["direction"] = rng.normal(size=3).round(3).tolist()
        lights.append(light)
    perspective = rng.random() < 0.6
    camera = ({"eye": [0.3, -0.5, 6], "target": [0, 0, 0], "fov": 50} if perspective
              else {"eye": [0.3, -0.5, 6], "projection": "orthographic", "scale": 2.5})
    data = {"width": WIDTH, "height": HEIGHT, "camera": camera, "polygons": polygons, "lights": lights,
            "material": material(), "materials": {"one": material(), "two": material()},
            "mode": str(rng.choice(["gray", "color", "specular"]))}
    if fog:
        if rng.random() < 0.5:
            data["atmosphere"] = {"color": [0.6, 0.7, 0.8], "density": rng.uniform(0.05, 0.4, 3).round(3).tolist(),
                                  "start": 2.0}
        else:
            data["atmosphere"] = {"color": [0.5, 0.5, 0.5], "model": "linear", "start": 3.0, "end": 9.0}
    return data


def model_and_pixels(data: dict):
    scene = parse_scene(data)
    view = make_view(scene.camera, WIDTH, HEIGHT)
    screen = project_polygons(scene.vertices, scene.offsets, view)
    mode = resolve_mode(scene)
    model = LightingModel.build(scene, screen, mode, picture_channels(scene, mode))
    n = screen.kernel.n_polygons
    # Every polygon (and the background) at every pixel: what the functions
    # give there, whether or not the polygon is seen at that pixel.
    pix = np.tile(np.arange(WIDTH * HEIGHT), n + 1)
    poly = np.repeat(np.arange(-1, n), WIDTH * HEIGHT).astype(np.int32)
    return model, pix, poly


def numpy_values(model: LightingModel, pix, poly, width):
    out = model.table[poly].copy()
    sel = np.flatnonzero(model.varies[poly])
    if len(sel):
        out[sel] = model.evaluate(pix[sel], poly[sel], width)
    clamped = int(np.count_nonzero(((out < 0) | (out > 1)).any(axis=1)))
    np.clip(out, 0.0, 1.0, out=out)
    return out, clamped


@pytest.mark.parametrize("seed", range(40))
def test_the_same_bits_as_numpy_with_whole_and_half_exponents(seed):
    model, pix, poly = model_and_pixels(random_lit_scene(seed, exact_powers=True, fog=False))
    built = dict(model.counts)  # (what the building counted, per polygon)
    want, want_clamped = numpy_values(model, pix, poly, WIDTH)
    counts_numpy = {k: model.counts[k] - built[k] for k in COUNT_KEYS}
    model.counts = dict(built)
    got, clamped = model.values(pix, poly, WIDTH)
    assert got.tobytes() == want.tobytes()
    assert clamped == want_clamped
    assert {k: model.counts[k] - built[k] for k in COUNT_KEYS} == counts_numpy
    assert model.evaluated_pixels == int(np.count_nonzero(model.varies[poly]))


@pytest.mark.parametrize("seed", range(40))
def test_within_a_rounding_of_numpy_with_other_exponents_and_fog(seed):
    model, pix, poly = model_and_pixels(random_lit_scene(100 + seed, exact_powers=False, fog=True))
    want, _ = numpy_values(model, pix, poly, WIDTH)
    got, _ = model.values(pix, poly, WIDTH)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)


def test_a_whole_picture_in_raster_order_is_the_pixels_named_one_by_one():
    model, _, _ = model_and_pixels(random_lit_scene(7, exact_powers=True, fog=True))
    ids = np.random.default_rng(1).integers(-1, model.table.shape[0] - 1, (HEIGHT, WIDTH)).astype(np.int32)
    whole, _ = model.values(None, ids, WIDTH)
    named, _ = model.values(np.arange(ids.size), ids.ravel(), WIDTH)
    assert whole.tobytes() == named.tobytes()


def test_bad_polygon_numbers_and_pixels_are_refused_with_nothing_written():
    model, _, _ = model_and_pixels(random_lit_scene(3, exact_powers=True, fog=False))
    n = model.table.shape[0] - 1
    out = np.full((2, model.channels), 7.0)
    for ids, pixels in (([0, n], [0, 1]), ([0, -2], [0, 1]), ([0, 0], [0, -1])):
        with pytest.raises(ValueError, match="shade_lit"):
            kernel.shade_lit(model.kernel_model(), np.array(ids), WIDTH, pixels=np.array(pixels), out=out)
        assert np.all(out == 7.0)
    with pytest.raises(ValueError, match="pixels"):
        kernel.shade_lit(model.kernel_model(), np.array([0, 0]), WIDTH, pixels=np.array([0]))
    with pytest.raises(ValueError, match="out"):
        kernel.shade_lit(model.kernel_model(), np.array([0, 0]), WIDTH, out=np.empty((3, model.channels)))

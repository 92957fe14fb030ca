"""The paper's shading functions (lighting.py) against hand computations at chosen pixels.

Each scene puts a plane, a light and the eye where the expected value can be
worked out with plain vector algebra here, independently of the renderer.
"""
import math

import numpy as np
import pytest

from halftone.render import RenderOptions, render
from halftone.scene import parse_scene

SIZE = 40
# The plane z = 0, filling an orthographic view of half-height 2 from above.
PLANE = {"vertices": [[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]]}
ORTHO = {"eye": [0, 0, 5], "projection": "orthographic", "scale": 2}
PIXELS = [(0, 0), (20, 20), (5, 33), (39, 17), (12, 3)]


def ortho_point(row, col):
    """World point on z = 0 seen at a pixel centre of the orthographic view."""
    xn = (col + 0.5) / SIZE * 2 - 1
    yn = 1 - (row + 0.5) / SIZE * 2
    return np.array([xn * 2, yn * 2, 0.0])


def persp_point(row, col, eye_z=4.0, fov=60):
    """World point on z = 0 seen from (0, 0, eye_z) looking at the origin."""
    g = 1 / math.tan(math.radians(fov) / 2)
    xn = (col + 0.5) / (SIZE / 2) - 1
    yn = 1 - (row + 0.5) / (SIZE / 2)
    return np.array([xn / g * eye_z, yn / g * eye_z, 0.0])


def scene(material=None, color=None, lights=None, camera=ORTHO, **top):
    poly = dict(PLANE)
    if color is not None:
        poly["color"] = color
    data = {"width": SIZE, "height": SIZE, "camera": camera, "polygons": [poly],
            "lights": lights if lights is not None else [{"position": [0.7, -0.4, 3]}]}
    if material is not None:
        data["material"] = material
    data.update(top)
    return parse_scene(data)


def shaded(data, **options):
    result = render(data, RenderOptions(**options))
    return result.image, result.stats["shading"]


def falloff_of(name, r):
    return {"none": None, "r": r, "r2": r * r, "sqrt": math.sqrt(r)}[name]


# --- gray (Figure 5b) -----------------------------------------------------------

@pytest.mark.parametrize("falloff", ["none", "r", "r2", "sqrt"])
def test_gray_with_each_falloff(falloff):
    K, M, C = 3.0, 0.05, 0.5
    light = np.array([0.7, -0.4, 3.0])
    image, stats = shaded(scene({"K": K, "M": M, "C": C, "falloff": falloff}, color=0.8, mode="gray"))
    assert image.ndim == 2
    for row, col in PIXELS:
        X = ortho_point(row, col)
        r = np.linalg.norm(X - light)
        cos = abs(light[2]) / r
        f = falloff_of(falloff, r)
        diffuse = K * cos if f is None else K * cos / (f + C)
        expect = 0.8 * (diffuse + M)
        assert image[row, col] == pytest.approx(min(expect, 1.0), abs=1e-12)
    assert stats["mode"] == "gray"
    assert stats["evaluated"]["falloff_per_pixel"] == (0 if falloff == "none" else SIZE * SIZE)
    assert stats["evaluated"]["falloff"] == ([] if falloff == "none" else [falloff])


def test_gray_mode_makes_a_coloured_scene_gray_by_luminance():
    image, stats = shaded(scene({"K": 0.6, "M": 0.2}, color=[0.9, 0.3, 0.1],
                                lights=[{"direction": [0, 0, -1]}], mode="gray"))
    luma = 0.2126 * 0.9 + 0.7152 * 0.3 + 0.0722 * 0.1
    assert image.shape == (SIZE, SIZE) and stats["channels"] == 1
    assert np.allclose(image, luma * (0.6 * 1.0 + 0.2), atol=1e-12)


def test_the_plain_rule_without_distance_is_the_default():
    data = scene({"K": 0.5, "M": 0.1}, color=0.8)
    image, stats = shaded(data)
    assert stats["mode"] == "gray"  # every colour is a gray
    X = ortho_point(5, 33)
    cos = 3 / np.linalg.norm(X - [0.7, -0.4, 3])
    assert image[5, 33] == pytest.approx(0.8 * (0.5 * cos + 0.1), abs=1e-12)


# --- color (Figure 5c) ----------------------------------------------------------

def test_color_per_channel_with_falloff_and_a_coloured_light():
    K, M, C = 2.0, 0.1, 1.0
    rgb = np.array([0.9, 0.5, 0.2])
    light_rgb, intensity = np.array([1.0, 0.8, 0.6]), 1.5
    lights = [{"position": [-1, 1, 2], "color": light_rgb.tolist(), "intensity": intensity}]
    image, stats = shaded(scene({"K": K, "M": M, "C": C, "falloff": "r"}, color=rgb.tolist(),
                                lights=lights, mode="color"))
    assert image.shape == (SIZE, SIZE, 3)
    for row, col in PIXELS:
        X = ortho_point(row, col)
        r = np.linalg.norm(X - [-1, 1, 2])
        cos = 2 / r
        expect = rgb * (K * intensity * light_rgb * cos / (r + C) + M)
        assert image[row, col] == pytest.approx(np.minimum(expect, 1), abs=1e-12)


def test_M_color_one_is_the_papers_literal_M_in_every_channel():
    rgb = np.array([0.9, 0.2, 0.1])
    image, _ = shaded(scene({"K": 0.5, "M": 0.15, "M_color": 1}, color=rgb.tolist(),
                            lights=[{"direction": [0, 0.6, -0.8]}], mode="color"))
    assert image[7, 7] == pytest.approx(0.5 * rgb * 0.8 + 0.15, abs=1e-12)


def test_several_lights_add_and_directional_lights_have_no_falloff():
    K, M, C = 1.0, 0.0, 0.5
    lights = [{"direction": [0, 0, -2], "intensity": 0.25}, {"position": [0, 0, 2], "intensity": 2.0}]
    image, _ = shaded(scene({"K": K, "M": M, "C": C, "falloff": "r2"}, lights=lights, mode="gray"))
    for row, col in PIXELS:
        X = ortho_point(row, col)
        r = np.linalg.norm(X - [0, 0, 2])
        expect = K * (0.25 * 1.0 + 2.0 * (2 / r) / (r * r + C))
        assert image[row, col] == pytest.approx(min(expect, 1.0), abs=1e-12)


# --- specular (Figure 5d) -------------------------------------------------------

@pytest.mark.parametrize("falloff", ["none", "r"])
def test_specular_exactly_as_the_paper_writes_it(falloff):
    K, M, C, u, W, w = 1.4, 0.05, 0.3, 0.5, 0.9, 10
    rgb = np.array([0.2, 0.5, 0.8])
    light = np.array([0.3, 0.2, 1.5])
    image, stats = shaded(scene({"K": K, "M": M, "C": C, "u": u, "W": W, "w": w, "falloff": falloff},
                                color=rgb.tolist(), lights=[{"position": light.tolist()}], mode="specular"))
    for row, col in PIXELS:
        X = ortho_point(row, col)
        r = np.linalg.norm(X - light)
        cos = light[2] / r                        # phi is theta, the angle at the normal
        d = 1.0 if falloff == "none" else r + C
        expect = (K * rgb * cos ** u + W * cos ** w) / d + M * rgb
        assert image[row, col] == pytest.approx(np.minimum(expect, 1), abs=1e-12)
    assert stats["evaluated"]["power_w"] == SIZE * SIZE and stats["evaluated"]["power_u"] == SIZE * SIZE
    assert stats["evaluated"]["highlight"] == ["paper"]


@pytest.mark.parametrize("highlight", ["phong", "blinn"])
def test_phong_and_blinn_highlights_use_the_view_direction(highlight):
    K, M, W, w = 0.6, 0.05, 0.8, 8
    eye = np.array([0.0, 0.0, 4.0])
    light = np.array([1.0, 0.5, 2.0])
    data = scene({"K": K, "M": M, "W": W, "w": w, "highlight": highlight}, color=0.7,
                 lights=[{"position": light.tolist()}], camera={"eye": eye.tolist(), "fov": 60}, mode="specular")
    image, stats = shaded(data)
    n = np.array([0.0, 0.0, 1.0])
    for row, col in [(3, 4), (16, 16), (30, 9), (10, 28), (24, 24)]:
        X = persp_point(row, col)
        to_light = (light - X) / np.linalg.norm(light - X)
        to_eye = (eye - X) / np.linalg.norm(eye - X)
        cos_theta = abs(n @ to_light)
        if highlight == "phong":
            reflected = 2 * (n @ to_light) * n - to_light
            spec = max(reflected @ to_eye, 0.0)
        else:
            half = (to_light + to_eye) / np.linalg.norm(to_light + to_eye)
            spec = max(n @ half, 0.0)
        expect = 0.7 * (K * cos_theta + M) + W * spec ** w
        assert image[row, col] == pytest.approx(min(expect, 1.0), abs=1e-12)
    assert stats["evaluated"]["view_vector_per_pixel"] == SIZE * SIZE


def test_phong_gives_no_highlight_with_the_light_behind_the_surface():
    # Eye above the plane, light below it: the diffuse term is two-sided (|cos theta|), the highlight not.
    data = scene({"K": 0.5, "M": 0.0, "W": 1.0, "w": 2, "highlight": "phong"}, color=1,
                 lights=[{"position": [0, 0, -1]}], camera={"eye": [0, 0, 4], "fov": 60}, mode="specular")
    image, _ = shaded(data)
    X = persp_point(20, 20)
    cos = 1 / np.linalg.norm(X - [0, 0, -1])
    assert image[20, 20] == pytest.approx(0.5 * cos, abs=1e-12)


def test_highlight_is_white_whatever_the_colour():
    # A pure red polygon still shows the highlight in green and blue: W is not tinted.
    image, _ = shaded(scene({"K": 0.5, "M": 0.0, "W": 0.6, "w": 4}, color=[1, 0, 0],
                            lights=[{"direction": [0, 0, -1]}], mode="specular"))
    assert image[10, 10, 1] == pytest.approx(0.6, abs=1e-12) and image[10, 10, 2] == pytest.approx(0.6, abs=1e-12)
    assert image[10, 10, 0] == 1.0  # 0.5 + 0.6 clamped


# --- atmosphere -----------------------------------------------------------------

def test_exponential_fog_toward_its_colour():
    fog = {"density": [0.2, 0.3, 0.5], "color": [0.8, 0.8, 0.9], "start": 1.0}
    data = scene({"K": 0.7, "M": 0.1}, color=[0.9, 0.4, 0.2], lights=[{"direction": [0, 0, -1]}],
                 camera={"eye": [0, 0, 4], "fov": 60}, atmosphere=fog)
    image, stats = shaded(data)
    for row, col in [(3, 4), (16, 16), (30, 9)]:
        X = persp_point(row, col)
        d = np.linalg.norm(X - [0, 0, 4])
        T = np.exp(-np.array(fog["density"]) * (d - 1.0))
        s = np.array([0.9, 0.4, 0.2]) * (0.7 + 0.1)
        assert image[row, col] == pytest.approx(T * s + (1 - T) * np.array(fog["color"]), abs=1e-12)
    assert stats["evaluated"]["fog"] and stats["evaluated"]["fog_per_pixel"] == SIZE * SIZE


def test_linear_fog_in_an_orthographic_view_uses_depth():
    data = scene({"K": 1.0, "M": 0.0}, color=1, lights=[{"direction": [0, 0, -1]}], background=0.0,
                 atmosphere={"model": "linear", "start": 2, "end": 10, "color": 0.5})
    image, _ = shaded(data)
    T = (10 - 5) / (10 - 2)  # every point is 5 deep
    assert np.allclose(image, T * 1.0 + (1 - T) * 0.5, atol=1e-12)


# --- what is skipped -------------------------------------------------------------

def test_directional_lights_only_are_evaluated_once_per_polygon():
    image, stats = shaded(scene({"K": 0.5, "M": 0.1, "falloff": "r"}, lights=[{"direction": [0, 1, -1]}],
                                mode="specular"))
    e = stats["evaluated"]
    assert stats["pixels_per_pixel"] == 0 and stats["pixels_per_polygon"] == SIZE * SIZE
    assert e["cos_theta_per_pixel"] == 0 and e["falloff_per_pixel"] == 0 and e["fog_per_pixel"] == 0
    assert e["cos_theta_per_polygon"] == 1
    assert stats["runs"] == SIZE  # one run a row
    assert np.allclose(image, image[0, 0])


def test_no_powers_without_a_highlight_and_no_fog_arithmetic_without_fog():
    _, stats = shaded(scene({"K": 0.5, "M": 0.1, "W": 0.0, "u": 1}, mode="specular"))
    e = stats["evaluated"]
    assert e["power_w"] == 0 and e["power_u"] == 0 and e["highlight"] == []
    assert e["fog_per_pixel"] == 0 and not e["fog"] and e["view_vector_per_pixel"] == 0
    _, stats = shaded(scene({"K": 0.5, "M": 0.1, "W": 0.9}, mode="color"))  # W is a specular-mode constant
    assert stats["evaluated"]["power_w"] == 0
    _, stats = shaded(scene(atmosphere={"density": 0}))   # a clear atmosphere is no fog
    assert stats["evaluated"]["fog_per_pixel"] == 0


def test_clamped_pixels_are_counted():
    image, stats = shaded(scene({"K": 5.0, "M": 0.5}, lights=[{"direction": [0, 0, -1]}]))
    assert image.max() == 1.0 and stats["pixels_clamped"] == SIZE * SIZE


def test_options_override_the_scene():
    data = scene({"K": 1.0, "M": 0.0, "C": 1.0, "falloff": "none", "W": 0.5, "highlight": "paper"}, color=0.5)
    plain, _ = shaded(data)
    _, stats = shaded(data, falloff="r", mode="specular", highlight="blinn")
    assert stats["mode"] == "specular" and stats["evaluated"]["falloff"] == ["r"]
    assert stats["evaluated"]["highlight"] == ["blinn"]
    X = ortho_point(20, 20)
    r = np.linalg.norm(X - [0.7, -0.4, 3])
    falloff_image, _ = shaded(data, falloff="r")
    assert falloff_image[20, 20] == pytest.approx(0.5 * (3 / r) / (r + 1.0), abs=1e-12)
    assert plain[20, 20] == pytest.approx(0.5 * (3 / r), abs=1e-12)


def test_per_polygon_materials_shade_their_own_polygons():
    left = {"vertices": [[-3, -3, 0], [0, -3, 0], [0, 3, 0], [-3, 3, 0]], "material": "bright"}
    right = {"vertices": [[0, -3, 0], [3, -3, 0], [3, 3, 0], [0, 3, 0]], "material": {"K": 0.1, "M": 0.0}}
    data = parse_scene({"width": SIZE, "height": SIZE, "camera": ORTHO, "lights": [{"direction": [0, 0, -1]}],
                        "materials": {"bright": {"K": 0.9, "M": 0.1, "color": [0.5, 0.5, 0.5]}},
                        "polygons": [left, right]})
    image, _ = shaded(data)
    assert image[20, 5] == pytest.approx(0.5 * (0.9 + 0.1), abs=1e-12)   # the material's own colour
    assert image[20, 35] == pytest.approx(1.0 * 0.1, abs=1e-12)

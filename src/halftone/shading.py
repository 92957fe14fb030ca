"""Shading functions of the paper, evaluated per polygon over the scanned picture.

The rule here is the paper's first: ``s = K |cos theta| + M``, theta the angle
between the ray from a light to the surface point and the polygon's normal
(polygons are two-sided, hence the absolute value), times the polygon's
colour.  With several lights the K terms add, each weighted by the light's
colour and intensity.

Only what varies is evaluated per pixel.  A directional light makes theta
constant over a polygon, so its term is computed once per polygon.  A point
light at L seen on the plane ``n . X = h`` gives
``|cos theta| = |h - n . L| / |X - L|``: the numerator is per polygon, and only
the distance ``|X - L|`` is computed at each pixel centre where the polygon is
seen.  A gray scene is shaded in one channel, not three.
"""
from __future__ import annotations

import numpy as np

from halftone.camera import ScreenPolygons
from halftone.scene import Scene


def shade(scene: Scene, screen: ScreenPolygons, kernel_ids: np.ndarray) -> np.ndarray:
    """The picture in [0, 1]: (height, width) for a gray scene, else (height, width, 3).

    ``kernel_ids`` is the scanned map of screen polygon numbers (-1: background).
    """
    view = screen.view
    height, width = kernel_ids.shape
    gray = scene.is_gray
    channels = slice(0, 1) if gray else slice(0, 3)
    n_channels = 1 if gray else 3
    n = len(screen.source_index)
    colors = scene.colors[screen.source_index][:, channels] if n else np.zeros((0, 3))[:, channels]
    K, M = scene.material.K, scene.material.M

    image = np.empty((height * width, n_channels))
    image[...] = scene.background[channels]

    flat = np.flatnonzero(kernel_ids.ravel() >= 0)
    if len(flat) == 0:
        return _shape(image, height, width, gray)
    ids = kernel_ids.ravel()[flat]

    # Directional lights: one value per polygon.
    per_polygon = np.zeros((n, n_channels))
    point_lights = []
    for light in scene.lights:
        weight = (light.intensity * light.color)[channels]
        if light.direction is not None:
            d = view.direction_to_view(light.direction)[0]
            d = d / np.linalg.norm(d)
            per_polygon += np.abs(_dot(screen.normals, d))[:, None] * weight
        else:
            point_lights.append((view.to_view(light.position)[0], weight))
    light_sum = per_polygon[ids]

    if point_lights:
        points = _surface_points(screen, flat, ids, width)
        for position, weight in point_lights:
            numerator = np.abs(screen.plane_h - _dot(screen.normals, position))[ids]
            distance = np.sqrt(sum((points[i] - position[i]) ** 2 for i in range(3)))
            with np.errstate(invalid="ignore", divide="ignore"):
                cos = numerator / distance
            cos[~(distance > 0)] = 1.0  # the light on the surface itself
            np.minimum(cos, 1.0, out=cos)  # rounding only
            light_sum = light_sum + cos[:, None] * weight

    image[flat] = colors[ids] * (K * light_sum + M)
    np.clip(image, 0.0, 1.0, out=image)
    return _shape(image, height, width, gray)


def _dot(vectors: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products, summed in a fixed order (no BLAS): same bits everywhere."""
    return vectors[:, 0] * v[0] + vectors[:, 1] * v[1] + vectors[:, 2] * v[2]


def _shape(image: np.ndarray, height: int, width: int, gray: bool) -> np.ndarray:
    return image.reshape(height, width) if gray else image.reshape(height, width, 3)


def _surface_points(screen: ScreenPolygons, flat: np.ndarray, ids: np.ndarray, width: int):
    """View-space (x, y, z) of each seen pixel centre, from the depth key planes."""
    view = screen.view
    sx = (flat % width) + 0.5
    sy = (flat // width) + 0.5
    planes = screen.kernel.planes
    key = planes[ids, 0] * sx + planes[ids, 1] * sy + planes[ids, 2]
    p = view.ax * sx + view.bx
    q = view.ay * sy + view.by
    if view.perspective:
        zv = -1.0 / key
        return p * zv, q * zv, zv
    return p, q, key

"""Shading functions of the paper, evaluated per polygon over the scanned picture.

The rule here is the paper's first: ``s = K |cos theta| + M``, theta the angle
between the ray from a light to the surface point and the polygon's normal
(polygons are two-sided, hence the absolute value), times the polygon's
colour.  With several lights the K terms add, each weighted by the light's
colour and intensity.  A directional light makes theta constant over a
polygon, so the shade is evaluated once per polygon; a point light makes it
vary, so it is evaluated at each pixel centre the polygon is seen at.
"""
from __future__ import annotations

import numpy as np

from halftone.camera import ScreenPolygons
from halftone.scene import Scene


def shade(scene: Scene, screen: ScreenPolygons, kernel_ids: np.ndarray) -> np.ndarray:
    """Picture (height, width, 3) in [0, 1] from the map of kernel polygon numbers."""
    view = screen.view
    height, width = kernel_ids.shape
    n = len(screen.source_index)
    colors = scene.colors[screen.source_index] if n else np.zeros((0, 3))
    K, M = scene.material.K, scene.material.M

    image = np.empty((height, width, 3))
    image[...] = scene.background
    seen = kernel_ids >= 0
    if not seen.any():
        return image

    # Lights in view space; directional ones give one value per polygon.
    constant = np.zeros((n, 3))
    point_lights = []
    for light in scene.lights:
        weight = light.intensity * light.color
        if light.direction is not None:
            d = view.direction_to_view(light.direction)
            d = d / np.linalg.norm(d)
            constant += np.abs(screen.normals @ d)[:, None] * weight
        else:
            point_lights.append((view.to_view(light.position[None, :])[0], weight))

    ids = kernel_ids[seen]
    per_pixel = constant[ids]
    if point_lights:
        rows, cols = np.nonzero(seen)
        sx, sy = cols + 0.5, rows + 0.5
        planes = screen.kernel.planes[ids]
        key = planes[:, 0] * sx + planes[:, 1] * sy + planes[:, 2]
        points = view.unproject(sx, sy, key)
        normals = screen.normals[ids]
        for position, weight in point_lights:
            ray = points - position
            length = np.linalg.norm(ray, axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                cos = np.abs(np.einsum("ij,ij->i", ray, normals)) / length
            cos[~np.isfinite(cos)] = 1.0  # the light on the surface itself
            per_pixel = per_pixel + cos[:, None] * weight
    image[seen] = colors[ids] * (K * per_pixel + M)
    np.clip(image, 0.0, 1.0, out=image)
    return image

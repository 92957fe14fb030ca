"""An atmosphere between the eye and the surfaces: fog or haze (the paper's CONCLUSION).

The scene's ``atmosphere`` object: light from a surface point at distance
``d`` along the ray from the eye reaches it attenuated by the transmittance
``T(d)``, and the atmosphere's own colour fills in the rest:

    pixel = T(d) * s + (1 - T(d)) * fog_color

| key       | default          | meaning                                                  |
|-----------|------------------|----------------------------------------------------------|
| `color`   | the background   | gray or [r, g, b], 0..1: the colour of the fog           |
| `model`   | "exponential"    | `T = exp(-density * max(d - start, 0))`, or "linear": `T = (end - d) / (end - start)` clamped to 0..1 |
| `density` | 0.1              | exponential: >= 0, per world unit; gray or [r, g, b] for a haze that filters colours differently |
| `start`   | 0                | >= 0: no attenuation nearer than this                    |
| `end`     | —                | linear only, > start: everything beyond is fog           |

``d`` is the length of the ray from the eye to the point: ``|X - eye|`` in a
perspective view and the depth ``zv`` in an orthographic one (whose rays all
start on the plane through the eye).  Where nothing is seen the background
stays as it is (it is not a surface at a distance); set ``background`` to the
fog colour for a fogged sky.  Overlay lines and text placed in 3-space are
fogged like surfaces.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

MODELS = ("exponential", "linear")
_KEYS = {"color", "model", "density", "start", "end"}


@dataclass(frozen=True)
class Atmosphere:
    color: Optional[np.ndarray]   # float64 (3,), None: the scene's background
    model: str
    density: np.ndarray           # float64 (3,)
    start: float
    end: float                    # linear only (inf otherwise)

    def fog_rgb(self, background: np.ndarray) -> np.ndarray:
        return background if self.color is None else self.color

    @property
    def is_clear(self) -> bool:
        """True when it attenuates nothing anywhere: no fog arithmetic is needed."""
        return self.model == "exponential" and not np.any(self.density > 0)

    def transmittance(self, distance: np.ndarray, density: np.ndarray) -> np.ndarray:
        """T per point and channel: float64 (len(distance), len(density)), in [0, 1].

        ``density`` is this atmosphere's density in the picture's channels (one
        for a gray picture)."""
        if self.model == "linear":
            t = (self.end - distance) / (self.end - self.start)
            np.clip(t, 0.0, 1.0, out=t)
            return np.repeat(t[:, None], len(density), axis=1)
        beyond = distance - self.start
        np.maximum(beyond, 0.0, out=beyond)
        if np.all(density == density[0]):
            t = np.exp(-density[0] * beyond)
            return np.repeat(t[:, None], len(density), axis=1)
        return np.exp(beyond[:, None] * -density[None, :])


def parse_atmosphere(check, value) -> Optional[Atmosphere]:
    if value is None:
        return None
    obj = check.object(value, "atmosphere", _KEYS)
    color = check.color(obj["color"], "atmosphere.color") if "color" in obj else None
    model = obj.get("model", "exponential")
    if not isinstance(model, str) or model not in MODELS:
        check.fail("atmosphere.model", f'expected "exponential" or "linear", got {_kind(model)}')
    start = check.number(obj.get("start", 0), "atmosphere.start", 0)
    if model == "linear":
        if "density" in obj:
            check.fail("atmosphere.density", 'the linear model takes start and end, not density')
        if "end" not in obj:
            check.fail("atmosphere", "missing key end (the distance where the linear fog is complete)")
        end = check.number(obj["end"], "atmosphere.end")
        if not end > start:
            check.fail("atmosphere.end", f"must be > start ({start:g}), got {end:g}")
        density = np.zeros(3)
    else:
        if "end" in obj:
            check.fail("atmosphere.end", 'only the linear model takes end')
        d = obj.get("density", 0.1)
        if isinstance(d, list):
            if len(d) != 3:
                check.fail("atmosphere.density", f"expected a number or 3 numbers, got a list of {len(d)}")
            density = np.array([check.number(v, f"atmosphere.density[{i}]", 0) for i, v in enumerate(d)])
        else:
            density = np.full(3, check.number(d, "atmosphere.density", 0))
        end = float("inf")
    return Atmosphere(color=color, model=model, density=density, start=start, end=end)


def _kind(value) -> str:
    from halftone.scene import _kind as kind  # scene.py imports this module

    return kind(value)

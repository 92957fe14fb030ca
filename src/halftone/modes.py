"""How the picture is made from what is seen: the display mode, the line style, the output depth.

The paper's Figure 5 shows four ways of turning the display file into a
picture; the scene's ``mode`` key chooses one (``--mode`` overrides):

| mode       | Figure | what is drawn                                               |
|------------|--------|-------------------------------------------------------------|
| `lines`    | 5a     | only the display file's points on visible edges and intersections |
| `gray`     | 5b     | `s = K|cos theta| / (f(r) + C) + M`, one channel             |
| `color`    | 5c     | the same per channel with the polygon's R, G, B              |
| `specular` | 5d     | `s = (K R|cos phi|^u + W|cos phi|^w) / (f(r) + C) + M` per channel |

Without a ``mode`` the scene is shaded as ``gray`` when every colour in it is
a gray and as ``color`` otherwise (which, with the default ``falloff`` of
"none", is the rule halftone has always used).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

MODES = ("lines", "gray", "color", "specular", "flat")
BIT_DEPTHS = (8, 16)

_LINES_KEYS = {"color", "background"}


@dataclass(frozen=True)
class LineStyle:
    """``lines`` mode: the colour of the points drawn and of everything else."""

    color: np.ndarray = None          # float64 (3,); None: white
    background: np.ndarray = None     # float64 (3,); None: black

    def line_rgb(self) -> np.ndarray:
        return np.ones(3) if self.color is None else self.color

    def background_rgb(self) -> np.ndarray:
        return np.zeros(3) if self.background is None else self.background


def parse_mode(check, value) -> Optional[str]:
    if value is None:
        return None
    if not isinstance(value, str) or value not in MODES:
        listed = ", ".join(f'"{m}"' for m in MODES)
        check.fail("mode", f"expected one of {listed}, got {_kind(value)}")
    return value


def parse_line_style(check, value) -> LineStyle:
    if value is None:
        return LineStyle()
    obj = check.object(value, "lines", _LINES_KEYS)
    color = check.color(obj["color"], "lines.color") if "color" in obj else None
    background = check.color(obj["background"], "lines.background") if "background" in obj else None
    return LineStyle(color=color, background=background)


def parse_bit_depth(check, value) -> int:
    if value is None:
        return 8
    if isinstance(value, bool) or value not in BIT_DEPTHS:
        check.fail("bit_depth", f"expected 8 or 16, got {_kind(value)}")
    return int(value)


def _kind(value) -> str:
    from halftone.scene import _kind as kind  # scene.py imports this module

    return kind(value)

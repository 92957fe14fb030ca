"""The paper's shading functions, per polygon, evaluated where the scan needs them.

For polygon k with colour c (R, G, B), material K, M, C, u, W, w, M_color Mc,
and lights l of weight I_l (intensity times colour):

    gray, color:  s = c (K sum_l I_l |cos theta_l| / D_l + M)                 (Mc = c)
                  s = c K sum_l I_l |cos theta_l| / D_l + Mc M                 (otherwise)
    specular:     s = c K sum_l I_l |cos phi_l|^u / D_l
                      + W sum_l I_l |cos phi'_l|^w / D_l + Mc M

theta_l is the angle between the ray from light l and the polygon's normal;
``D_l = f(r_l) + C`` with r_l the distance from the light to the surface
point and f the material's falloff (r, r squared, square root of r); with
falloff "none", and for a directional light (at infinity), there is no D_l.
In specular mode ``phi = phi' = theta`` for the paper's highlight (see the
README for why); for "phong" ``cos phi'`` is the cosine between the
reflected light ray and the ray to the eye, and for "blinn" between the
normal and the half vector, both 0 where the light and the eye are on
opposite sides of the polygon; ``phi`` stays theta there.  In gray mode
every colour is its luminance (Rec. 709 weights, linear values) unless it is
a gray already.

What does not vary over a polygon is computed once per polygon: with only
directional lights, no view-dependent highlight in a perspective view and no
fog, a polygon's whole value is one row of a table, put into effect along
each of its runs.  Otherwise only the varying factors are evaluated per pixel
centre, and only those the scene needs: a point light's ``|X - L|`` (for
theta, and reused as r for the falloff), the falloff, the powers (only where
an exponent is not 1 or a highlight has W > 0), the view vector (only for
phong and blinn highlights), the fog.  ``counts`` records each.  The terms
per polygon are built here in numpy; the per-pixel evaluation runs in C
(csrc/shade.c, through ``LightingModel.values``), one pixel at a time, and
``evaluate`` is its numpy reading, bit for bit the same steps.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from halftone import kernel
from halftone.camera import ScreenPolygons
from halftone.materials import FALLOFFS, HIGHLIGHTS, MaterialTable, distinct
from halftone.scene import Scene

LUMA = np.array([0.2126, 0.7152, 0.0722])   # Rec. 709, for linear values

F_NONE, F_R, F_R2, F_SQRT = (FALLOFFS.index(n) for n in ("none", "r", "r2", "sqrt"))
H_PAPER, H_PHONG, H_BLINN = (HIGHLIGHTS.index(n) for n in ("paper", "phong", "blinn"))

COUNT_KEYS = ("cos_theta_per_polygon", "cos_theta_per_pixel", "falloff_per_pixel",
              "power_u", "power_w", "view_vector_per_pixel", "fog_per_pixel")


def to_channels(rgb: np.ndarray, channels: int) -> np.ndarray:
    """Colours (..., 3) in the picture's channels: as they are, or one gray.

    A gray colour stays exactly its value (no rounding through the weights)."""
    rgb = np.asarray(rgb, dtype=np.float64)
    if channels == 3:
        return rgb
    luma = rgb[..., 0] * LUMA[0] + rgb[..., 1] * LUMA[1] + rgb[..., 2] * LUMA[2]
    gray = (rgb[..., 0] == rgb[..., 1]) & (rgb[..., 1] == rgb[..., 2])
    return np.where(gray, rgb[..., 0], luma)[..., None]


def power(base: np.ndarray, exponent: float) -> np.ndarray:
    """base ** exponent for base in [0, 1], the same bits on every machine where
    it can be: whole exponents by repeated squaring, halves with a square root
    (both correctly rounded steps); other exponents from numpy."""
    if exponent == 1.0:
        return base
    if float(exponent).is_integer() and exponent <= 1024:
        e = int(exponent)
        result, square = None, base
        while e:
            if e & 1:
                result = square if result is None else result * square
            e >>= 1
            if e:
                square = square * square
        return result
    if float(2 * exponent).is_integer() and exponent <= 1024:
        whole = power(base, float(int(exponent))) if exponent >= 1 else None
        root = np.sqrt(base)
        return root if whole is None else whole * root
    return np.power(base, exponent)


def power_each(base: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    """base ** exponents element-wise, grouped by the (few) distinct exponents."""
    values = np.unique(exponents)
    if len(values) == 1:
        return power(base, float(values[0]))
    out = np.empty_like(base)
    for e in values:
        sel = exponents == e
        out[sel] = power(base[sel], float(e))
    return out


@dataclass
class LightingModel:
    """Everything the shading functions need, per screen polygon (see the module doc)."""

    mode: str
    channels: int
    perspective: bool
    view: object
    planes: np.ndarray             # (n, 3) depth keys, for surface points
    normals: np.ndarray            # (n, 3) view space, unit
    plane_h: np.ndarray            # (n,)
    color: np.ndarray              # (n, ch)
    m_color: np.ndarray            # (n, ch) or None when it is `color`
    K: np.ndarray
    M: np.ndarray
    C: np.ndarray
    falloff: np.ndarray            # int8 codes
    u: np.ndarray
    W: np.ndarray
    w: np.ndarray
    highlight: np.ndarray          # int8 codes
    opacity: np.ndarray
    point_lights: list             # (position (3,) view space, weight (ch,))
    directional: list              # (direction to the light, unit (3,), weight (ch,))
    dir_cos: np.ndarray            # (n, n_directional) |cos theta|
    numerators: np.ndarray         # (n, n_point) |h - n . L|
    signed_numerators: np.ndarray  # (n, n_point) n . L - h (side of the light)
    fog: object                    # Atmosphere or None
    fog_color: np.ndarray          # (ch,)
    fog_density: np.ndarray        # (ch,)
    background: np.ndarray         # (ch,)
    varies: np.ndarray             # (n + 1,) bool: evaluated per pixel; last: background
    table: np.ndarray              # (n + 1, ch): value of the polygons that do not vary; last: background
    specular: bool                 # some polygon has a highlight
    view_dependent: bool           # some highlight needs the view vector per pixel
    counts: dict = field(default_factory=lambda: dict.fromkeys(COUNT_KEYS, 0))
    evaluated_pixels: int = 0      # by the shading functions (values), not from the table
    _kernel: Optional[kernel.LitModel] = None

    # --- Building ---------------------------------------------------------------

    @classmethod
    def build(cls, scene: Scene, screen: ScreenPolygons, mode: str, channels: int,
              falloff: str = None, highlight: str = None) -> "LightingModel":
        view = screen.view
        src = screen.source_index
        n = len(src)
        table: MaterialTable = scene.material_of_all()
        col = lambda name: table.column(name)[src]  # noqa: E731
        color = to_channels(scene.colors[src] if n else np.zeros((0, 3)), channels)
        m_rgb = table.m_colors(scene.colors)
        m_color = None if m_rgb is scene.colors else to_channels(m_rgb[src], channels)
        falloff_codes = (np.full(n, FALLOFFS.index(falloff), np.int8) if falloff
                         else table.code("falloff", FALLOFFS)[src])
        highlight_codes = (np.full(n, HIGHLIGHTS.index(highlight), np.int8) if highlight
                           else table.code("highlight", HIGHLIGHTS)[src])
        specular = mode == "specular"
        u = col("u") if specular else np.ones(n)
        W = col("W") if specular else np.zeros(n)

        point_lights, directional = [], []
        for light in scene.lights:
            weight = to_channels(light.intensity * light.color, channels)
            if light.direction is not None:
                d = view.direction_to_view(light.direction)[0]
                d = d / np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])  # not linalg.norm: BLAS
                directional.append((-d, weight))
            else:
                point_lights.append((view.to_view(light.position)[0], weight))

        normals = screen.normals
        dir_cos = np.empty((n, len(directional)))
        for j, (to_light, _) in enumerate(directional):
            dir_cos[:, j] = np.abs(_dot(normals, -to_light))
        numerators = np.empty((n, len(point_lights)))
        signed = np.empty((n, len(point_lights)))
        for j, (position, _) in enumerate(point_lights):
            signed[:, j] = _dot(normals, position) - screen.plane_h
            numerators[:, j] = np.abs(screen.plane_h - _dot(normals, position))

        fog = scene.atmosphere if scene.atmosphere is not None and not scene.atmosphere.is_clear else None
        background = to_channels(scene.background, channels)
        model = cls(
            mode=mode, channels=channels, perspective=view.perspective, view=view,
            planes=screen.kernel.planes, normals=normals, plane_h=screen.plane_h,
            color=color, m_color=m_color, K=col("K"), M=col("M"), C=col("C"), falloff=falloff_codes,
            u=u, W=W, w=col("w"), highlight=highlight_codes, opacity=col("opacity"),
            point_lights=point_lights, directional=directional, dir_cos=dir_cos,
            numerators=numerators, signed_numerators=signed, fog=fog,
            fog_color=to_channels(fog.fog_rgb(scene.background), channels) if fog else None,
            fog_density=(fog.density if channels == 3 else to_channels(fog.density, 1)) if fog else None,
            background=background, varies=None, table=None,
            specular=bool(specular and np.any(W > 0)), view_dependent=False)
        model._prepare()
        return model

    def _prepare(self):
        n = len(self.K)
        ch = self.channels
        has_w = self.W > 0
        needs_view = has_w & (self.highlight != H_PAPER)
        self.view_dependent = bool(np.any(needs_view) and (self.point_lights or self.perspective))
        # Per polygon: the directional lights' chromatic and highlight sums.
        self.dir_L = np.zeros((n, ch))
        self.dir_S = np.zeros((n, ch)) if self.specular else None
        for j, (to_light, weight) in enumerate(self.directional):
            cos = self.dir_cos[:, j]
            self.counts["cos_theta_per_polygon"] += n
            cu = power_each(cos, self.u) if np.any(self.u != 1) else cos
            self.dir_L += cu[:, None] * weight
            if self.specular:
                if not self.perspective:
                    # One view vector, (0, 0, -1), for the whole picture: constant per polygon.
                    spec = self._highlight_cos(cos, self.highlight, _dot(self.normals, to_light),
                                               -self.normals[:, 2], -float(to_light[2]))
                    spec = np.where(has_w, spec, 0.0)
                else:  # the view-dependent highlights are per pixel (evaluate)
                    spec = np.where(has_w & (self.highlight == H_PAPER), cos, 0.0)
                self.dir_S += (self.W * power_each(spec, self.w))[:, None] * weight
        varies = np.zeros(n + 1, dtype=bool)
        if self.point_lights or self.fog is not None:
            varies[:n] = True
        elif self.view_dependent:
            varies[:n] = needs_view
        self.varies = varies
        table = np.empty((n + 1, ch))
        table[:n] = self._combine(np.arange(n), self.dir_L, self.dir_S)
        table[n] = self.background
        self.table = table

    # --- Evaluating -------------------------------------------------------------

    def _combine(self, poly, L, S):
        """c K L + Mc M (+ S), written as c (K L + M) when Mc is c (the rule's old bits)."""
        K = self.K[poly][:, None]
        M = self.M[poly][:, None]
        if self.m_color is None:
            s = self.color[poly] * (K * L + M)
        else:
            s = self.color[poly] * (K * L) + self.m_color[poly] * M
        if S is not None:
            s += S
        return s

    @staticmethod
    def _highlight_cos(cos_theta, codes, ndl, ndv, ldv):
        """cos phi' per polygon or pixel: theta for "paper"; for "phong" the
        reflected light ray against the eye ray, for "blinn" the normal against
        the half vector; 0 where light and eye are on opposite sides."""
        same_side = ndl * ndv > 0
        phong = 2.0 * ndl * ndv - ldv
        half = np.sqrt(np.maximum(2.0 + 2.0 * ldv, 0.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            blinn = (np.abs(ndl) + np.abs(ndv)) / half
        out = np.where(codes == H_PAPER, cos_theta,
                       np.where(codes == H_PHONG, phong, blinn))
        out = np.where((codes == H_PAPER) | same_side, out, 0.0)
        out = np.where(np.isfinite(out), out, 0.0)
        np.clip(out, 0.0, 1.0, out=out)
        return out

    def surface_points(self, pix: np.ndarray, poly: np.ndarray, width: int):
        """View-space x, y, z of the pixel centres pix (flat indices) on polygons poly."""
        view = self.view
        sx = (pix % width) + 0.5
        sy = (pix // width) + 0.5
        planes = self.planes
        key = planes[poly, 0] * sx + planes[poly, 1] * sy + planes[poly, 2]
        p = view.ax * sx + view.bx
        q = view.ay * sy + view.by
        if view.perspective:
            zv = -1.0 / key
            return p * zv, q * zv, zv
        return p, q, key

    def evaluate(self, pix: np.ndarray, poly: np.ndarray, width: int) -> np.ndarray:
        """The shading functions at pixel centres ``pix`` (flat) on polygons ``poly``: (len, ch).

        The numpy reading of them, which the tests hold csrc/shade.c to
        (tests/test_shading_kernel.py); renders take ``values``, in C."""
        m = len(pix)
        counts = self.counts
        x, y, z = self.surface_points(pix, poly, width)
        L = self.dir_L[poly]
        S = self.dir_S[poly] if self.specular else None
        eye_dist = None
        has_w = self.W[poly] > 0 if self.specular else None
        hl = self.highlight[poly] if self.specular else None
        view_pix = None
        if self.view_dependent:
            view_pix = has_w & (hl != H_PAPER)
            if not view_pix.any():
                view_pix = None
        if view_pix is not None or self.fog is not None:
            eye_dist = np.sqrt((x * x + y * y) + z * z) if self.perspective else z
        if view_pix is not None:
            counts["view_vector_per_pixel"] += int(np.count_nonzero(view_pix))
            if self.perspective:
                ndv = -self.plane_h[poly] / eye_dist
            else:
                ndv = -self.normals[poly, 2]
            # Directional lights with a view vector that changes across the picture.
            if self.perspective:
                for j, (to_light, weight) in enumerate(self.directional):
                    ldv = -(((to_light[0] * x + to_light[1] * y) + to_light[2] * z) / eye_dist)
                    ndl = _dot(self.normals[poly], to_light)
                    cos = self._highlight_cos(self.dir_cos[poly, j], hl, ndl, ndv, ldv)
                    cos = np.where(view_pix, cos, 0.0)
                    S += (self.W[poly] * self._power_w(cos, poly, view_pix))[:, None] * weight

        u_pix = self.u[poly]
        any_u = bool(np.any(u_pix != 1))
        codes = self.falloff[poly]
        present = distinct(codes) if self.point_lights else ()
        for j, (position, weight) in enumerate(self.point_lights):
            dx, dy, dz = x - position[0], y - position[1], z - position[2]
            distance = np.sqrt((dx ** 2 + dy ** 2) + dz ** 2)
            counts["cos_theta_per_pixel"] += m
            with np.errstate(invalid="ignore", divide="ignore"):
                cos = self.numerators[poly, j] / distance
            cos[~(distance > 0)] = 1.0  # the light on the surface itself
            np.minimum(cos, 1.0, out=cos)  # rounding only
            inv = None
            if len(present) > 1 or present[0] != F_NONE:
                inv = self._inverse_falloff(distance, codes, present, poly)
            cu = cos
            if any_u:
                counts["power_u"] += int(np.count_nonzero(u_pix != 1))
                cu = power_each(cos, u_pix)
            term = cu if inv is None else cu * inv
            L = L + term[:, None] * weight
            if self.specular and has_w.any():
                if view_pix is not None:
                    # ndl = N.(L - X)/|L - X|; ldv = (L - X).V/|L - X| with V the unit
                    # vector to the eye: -X/|X| (the eye is the view-space origin), or
                    # (0, 0, -1) in an orthographic view.  (dx, dy, dz) is X - L.
                    with np.errstate(invalid="ignore", divide="ignore"):
                        ndl = self.signed_numerators[poly, j] / distance
                        if self.perspective:
                            ldv = ((dx * x + dy * y) + dz * z) / (distance * eye_dist)
                        else:
                            ldv = dz / distance
                    spec = np.where(has_w, self._highlight_cos(cos, hl, ndl, ndv, ldv), 0.0)
                else:
                    spec = np.where(has_w, cos, 0.0)
                hw = self.W[poly] * self._power_w(spec, poly, has_w)
                S += (hw if inv is None else hw * inv)[:, None] * weight

        s = self._combine(poly, L, S)
        if self.fog is not None:
            counts["fog_per_pixel"] += m
            T = self.fog.transmittance(eye_dist, self.fog_density)
            s = T * s + (1.0 - T) * self.fog_color
        return s

    def values(self, pix: Optional[np.ndarray], poly: np.ndarray, width: int,
               out: Optional[np.ndarray] = None, threads: int = 1) -> tuple:
        """(values, clamped): each pixel's value on its polygon (-1: background),
        clamped to 0..1, and how many pixels were: the table where the
        polygon's shading is constant, else the shading functions at the pixel
        centre (csrc/shade.c, which computes what ``evaluate`` does, one pixel
        at a time).  ``pix``: flat pixel indices, or None for 0, 1, 2, ... (a
        whole picture's map, ``poly``, in raster order), written into ``out``
        if given; on ``threads`` threads (the same values on any number)."""
        values, counts = kernel.shade_lit(self.kernel_model(), poly, width, pixels=pix, out=out,
                                          threads=threads)
        for name in COUNT_KEYS:
            if name in counts:
                self.counts[name] += counts[name]
        self.evaluated_pixels += counts["evaluated"]
        return values, counts["clamped"]

    def kernel_model(self) -> kernel.LitModel:
        """The model in the C kernel's layout: built at the first call, and
        not again (a model is not changed once built)."""
        if self._kernel is None:
            view = self.view
            fog = self.fog
            self._kernel = kernel.LitModel(
                channels=self.channels, perspective=self.perspective,
                view_plane=(view.ax, view.bx, view.ay, view.by),
                fog=None if fog is None else fog.model,
                fog_start=fog.start if fog is not None else 0.0,
                fog_end=fog.end if fog is not None and fog.model == "linear" else 0.0,
                specular=self.specular, view_dependent=self.view_dependent,
                planes=self.planes, normals=self.normals, plane_h=self.plane_h,
                color=self.color, m_color=self.m_color, K=self.K, M=self.M, C=self.C,
                u=self.u, W=self.W, w=self.w, falloff=self.falloff, highlight=self.highlight,
                dir_L=self.dir_L, dir_S=self.dir_S,
                to_light=np.array([d for d, _ in self.directional]).reshape(-1, 3),
                dir_weight=np.array([w for _, w in self.directional]).reshape(-1, self.channels),
                dir_cos=self.dir_cos,
                light_position=np.array([p for p, _ in self.point_lights]).reshape(-1, 3),
                point_weight=np.array([w for _, w in self.point_lights]).reshape(-1, self.channels),
                numerators=self.numerators, signed_numerators=self.signed_numerators,
                fog_color=self.fog_color, fog_density=self.fog_density,
                varies=self.varies, table=self.table)
        return self._kernel

    def _power_w(self, cos, poly, where):
        self.counts["power_w"] += int(np.count_nonzero(where))
        return power_each(cos, self.w[poly])

    def _inverse_falloff(self, distance, codes, present, poly):
        """1 / (f(r) + C) per pixel; 1 where the polygon's falloff is "none"."""
        self.counts["falloff_per_pixel"] += int(np.count_nonzero(codes != F_NONE))
        f = np.ones_like(distance) if F_NONE in present else np.empty_like(distance)
        for code in present:
            if code == F_NONE:
                continue
            sel = slice(None) if len(present) == 1 else codes == code
            r = distance[sel]
            f[sel] = {F_R: lambda r: r, F_R2: lambda r: r * r, F_SQRT: np.sqrt}[int(code)](r) + self.C[poly][sel]
        with np.errstate(divide="ignore"):
            inv = 1.0 / f
        if F_NONE in present:
            inv[codes == F_NONE] = 1.0
        return inv


def _dot(vectors: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products, summed in a fixed order (no BLAS): same bits everywhere."""
    return vectors[:, 0] * v[0] + vectors[:, 1] * v[1] + vectors[:, 2] * v[2]

"""Outside renderers for the anti-aliasing benchmark (:mod:`halftone.bench_aa`).

Each peer draws a flat-colour scene dict (core keys only, as
:mod:`halftone.bench_scenes` makes them) at one of its own anti-aliasing
settings and hands back a float64 (H, W, 3) picture in [0, 1]:

``zbuffer``     the plain numpy z-buffer of :mod:`halftone.zbuffer`, with
                k x k supersampling (1, 4, 16, 64 samples per pixel) and a
                box filter.  Always there.
``moderngl``    OpenGL through moderngl in a standalone (headless) context:
                on a machine without a GPU, Mesa's llvmpipe software
                rasteriser; MSAA 0/4/8/16 samples, resolved by a blit.
``matplotlib``  mplot3d's ``Poly3DCollection`` (painter's algorithm on the
                mean projected depth of each triangle, Agg rasteriser),
                antialiased off and on.

A peer that is not installed, or that fails to start or at a setting, is
reported as skipped with the reason; it never stops the benchmark.

Every peer works from :func:`halftone.zbuffer.prepare` (the scene dict as
fan-triangulated arrays, and the camera), which is not timed: the time of
``render`` is the peer's whole picture from those arrays (for moderngl:
upload, draw, resolve, read back; for matplotlib: building the collection
and drawing the figure; for the z-buffer: rasterising the samples and
filtering), as halftone's whole ``render`` is timed from a parsed scene.
Starting a GL context, compiling its shaders and allocating its
framebuffers are one-time costs and are not timed.

The peers use the scene format's camera exactly (the z-buffer's transform),
so the same pixel shows the same point of the view plane in all of them.
"""

from __future__ import annotations

import abc
import dataclasses
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import zbuffer

__all__ = ["Peer", "ZBufferPeer", "ModernGLPeer", "MatplotlibPeer",
           "all_peers", "view_matrix"]


def view_matrix(zs: zbuffer.ZScene) -> np.ndarray:
    """4x4 world -> view (xv, yv, zv, 1), scene-format.md's frame."""
    V = np.eye(4)
    V[:3, :3] = zs.basis.T
    V[:3, 3] = -(zs.basis.T @ zs.eye)
    return V


def _depth_range(zs: zbuffer.ZScene) -> Tuple[float, float]:
    V = view_matrix(zs)
    pts = zs.pts.reshape(3, -1)
    zv = V[2, :3] @ pts + V[2, 3]
    if zv.size == 0:
        return 1.0, 2.0
    return float(zv.min()), float(zv.max())


def _flat_tris(zs: zbuffer.ZScene, colors: np.ndarray):
    """(T, 3, 3) triangle corners and (T, 3) colours, polygon order."""
    tris = np.ascontiguousarray(zs.pts.transpose(2, 1, 0))   # (T, k, c)
    return tris, colors[zs.tri_poly]


class Peer(abc.ABC):
    """One outside renderer; subclasses fill in the three methods."""

    name = "peer"
    settings: List[str] = []

    def __init__(self) -> None:
        self.unavailable: Optional[str] = None   # reason, if it cannot run

    def setting_skip(self, setting: str) -> Optional[str]:
        """Why ``setting`` cannot run here (None: it can)."""
        return self.unavailable

    @abc.abstractmethod
    def prepare(self, scene: dict, colors: np.ndarray):
        """Untimed per-scene set-up; returns the state ``render`` needs."""

    @abc.abstractmethod
    def render(self, state, setting: str) -> np.ndarray:
        """The timed picture: float64 (H, W, 3) in [0, 1]."""

    def release(self, state) -> None:
        pass

    def close(self) -> None:
        pass


class ZBufferPeer(Peer):
    """The numpy z-buffer with k x k supersampling and a box filter."""

    name = "zbuffer"
    FACTORS = {"ss1": 1, "ss4": 2, "ss16": 4, "ss64": 8}
    settings = list(FACTORS)

    def prepare(self, scene, colors):
        """The prepared arrays, for every sample resolution (the same
        triangles; only the picture's size differs), so that the scene's
        dict need not be kept (the bench drops it before timing)."""
        zs = zbuffer.prepare(scene)
        return {"colors": colors,
                "zs": {k: dataclasses.replace(zs, width=zs.width * k, height=zs.height * k)
                       for k in self.FACTORS.values()}}

    def _zs(self, state, k):
        return state["zs"][k]

    def render(self, state, setting):
        k = self.FACTORS[setting]
        return zbuffer.supersampled_image(self._zs(state, k), k,
                                          state["colors"])


_VS = """
#version 330
uniform mat4 mvp;
in vec3 in_pos;
in vec3 in_col;
flat out vec3 v_col;
void main() {
    gl_Position = mvp * vec4(in_pos, 1.0);
    v_col = in_col;
}
"""
_FS = """
#version 330
flat in vec3 v_col;
out vec4 f_color;
void main() {
    f_color = vec4(v_col, 1.0);
}
"""


class ModernGLPeer(Peer):
    """moderngl, standalone context, MSAA with N samples per pixel."""

    name = "moderngl"
    SAMPLES = {"msaa0": 0, "msaa4": 4, "msaa8": 8, "msaa16": 16}
    settings = list(SAMPLES)

    def __init__(self) -> None:
        super().__init__()
        self.ctx = None
        self.renderer = None
        self.max_samples = 0
        try:
            import moderngl
        except Exception as e:
            self.unavailable = (f"moderngl not installed ({type(e).__name__}: "
                                f"{e}); pip install 'halftone[bench]'")
            return
        errors = []
        for kwargs in ({"backend": "egl"}, {}):
            try:
                self.ctx = moderngl.create_standalone_context(
                    require=330, **kwargs)
                break
            except Exception as e:
                errors.append(f"{kwargs or 'default'}: "
                              f"{type(e).__name__}: {e}".strip())
        if self.ctx is None:
            self.unavailable = ("no OpenGL 3.3 context: "
                                + "; ".join(errors))[:300]
            return
        try:
            self.prog = self.ctx.program(vertex_shader=_VS, fragment_shader=_FS)
            self.max_samples = int(self.ctx.max_samples)
            self.renderer = str(self.ctx.info.get("GL_RENDERER", "?"))
        except Exception as e:
            self.unavailable = f"GL set-up failed: {type(e).__name__}: {e}"
        self._fbos: Dict[tuple, tuple] = {}

    def setting_skip(self, setting):
        if self.unavailable:
            return self.unavailable
        s = self.SAMPLES[setting]
        if s > self.max_samples:
            return (f"{self.renderer}: GL_MAX_SAMPLES is {self.max_samples}, "
                    f"{s} asked")
        return None

    def _fbo(self, size, samples):
        key = (size, samples)
        if key not in self._fbos:
            ctx = self.ctx
            color = ctx.renderbuffer(size, components=4, samples=samples)
            depth = ctx.depth_renderbuffer(size, samples=samples)
            fbo = ctx.framebuffer(color_attachments=[color],
                                  depth_attachment=depth)
            resolve = None
            if samples:
                rc = ctx.renderbuffer(size, components=4)
                resolve = ctx.framebuffer(color_attachments=[rc])
            self._fbos[key] = (fbo, resolve)
        return self._fbos[key]

    def prepare(self, scene, colors):
        zs = zbuffer.prepare(scene)
        W, H = zs.width, zs.height
        zmin, zmax = _depth_range(zs)
        a = W / H
        P = np.zeros((4, 4))
        if zs.perspective:
            n, f = 0.9 * zmin, 1.1 * zmax
            P[0, 0] = zs.g / a
            P[1, 1] = zs.g
            P[2, 2] = (f + n) / (f - n)
            P[2, 3] = -2.0 * f * n / (f - n)
            P[3, 2] = 1.0
        else:
            pad = 0.05 * (zmax - zmin) + 1e-6
            n, f = zmin - pad, zmax + pad
            P[0, 0] = 1.0 / (a * zs.scale)
            P[1, 1] = 1.0 / zs.scale
            P[2, 2] = 2.0 / (f - n)
            P[2, 3] = -(f + n) / (f - n)
            P[3, 3] = 1.0
        mvp = P @ view_matrix(zs)
        tris, cols = _flat_tris(zs, colors)
        data = np.empty((tris.shape[0], 3, 6), dtype=np.float32)
        data[:, :, :3] = tris
        data[:, :, 3:] = cols[:, None, :3]
        bg = colors[-1]
        return {"data": data, "mvp": mvp, "size": (W, H), "bg": bg}

    def render(self, state, setting):
        ctx = self.ctx
        samples = self.SAMPLES[setting]
        W, H = state["size"]
        fbo, resolve = self._fbo((W, H), samples)
        vbo = ctx.buffer(state["data"].tobytes())
        vao = ctx.vertex_array(self.prog, [(vbo, "3f 3f", "in_pos", "in_col")])
        try:
            # GL takes matrices column-major
            self.prog["mvp"].write(state["mvp"].T.astype("f4").tobytes())
            fbo.use()
            ctx.viewport = (0, 0, W, H)
            ctx.enable(ctx.DEPTH_TEST)
            ctx.disable(ctx.CULL_FACE)
            bg = state["bg"]
            ctx.clear(float(bg[0]), float(bg[1]), float(bg[2]), 1.0, depth=1.0)
            vao.render()
            src = fbo
            if resolve is not None:
                ctx.copy_framebuffer(resolve, fbo)
                src = resolve
            raw = src.read(components=3, alignment=1)
        finally:
            vao.release()
            vbo.release()
        img = np.frombuffer(raw, dtype=np.uint8).reshape(H, W, 3)[::-1]
        return img / 255.0

    def close(self):
        if self.ctx is not None:
            try:
                self.ctx.release()
            except Exception:
                pass
            self.ctx = None


class MatplotlibPeer(Peer):
    """mplot3d's Poly3DCollection drawn by Agg, antialiased off / on."""

    name = "matplotlib"
    settings = ["aa-off", "aa-on"]

    def __init__(self) -> None:
        super().__init__()
        try:
            import matplotlib
            matplotlib.use("Agg", force=True)
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
            from mpl_toolkits.mplot3d.art3d import Poly3DCollection
        except Exception as e:
            self.unavailable = (f"matplotlib not installed ({type(e).__name__}:"
                                f" {e}); pip install 'halftone[bench]'")
            return
        self._Figure = Figure
        self._Canvas = FigureCanvasAgg
        self._Poly = Poly3DCollection

    def prepare(self, scene, colors):
        zs = zbuffer.prepare(scene)
        W, H = zs.width, zs.height
        a = W / H
        # mplot3d projects with axes.M and divides by the 4th row; its 2D
        # data coordinates are then (xn, yn), and it paints the faces in
        # decreasing order of the mean of the 3rd row / 4th row.
        P = np.zeros((4, 4))
        if zs.perspective:
            P[0, 0] = zs.g / a
            P[1, 1] = zs.g
            P[2, 3] = -1.0          # -1/zv: larger is farther, painted first
            P[3, 2] = 1.0
        else:
            P[0, 0] = 1.0 / (a * zs.scale)
            P[1, 1] = 1.0 / zs.scale
            P[2, 2] = 1.0           # zv
            P[3, 3] = 1.0
        M = P @ view_matrix(zs)
        tris, cols = _flat_tris(zs, colors)
        return {"tris": tris, "cols": cols[:, :3], "M": M, "size": (W, H),
                "bg": colors[-1][:3]}

    def render(self, state, setting):
        W, H = state["size"]
        dpi = 100.0
        fig = self._Figure(figsize=(W / dpi, H / dpi), dpi=dpi,
                           facecolor=tuple(state["bg"]))
        canvas = self._Canvas(fig)
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0), projection="3d")
        ax.set_axis_off()
        ax.patch.set_visible(False)
        M = state["M"]
        ax.get_proj = lambda: M
        ax.set_position((0.0, 0.0, 1.0, 1.0))
        ax.set_box_aspect(None)
        coll = self._Poly(state["tris"], facecolors=state["cols"],
                          edgecolors="none", linewidths=0.0,
                          antialiased=(setting == "aa-on"))
        ax.add_collection3d(coll, autolim=False)
        # pin the 2D view to the normalised device square
        ax.viewLim.intervalx = (-1.0, 1.0)
        ax.viewLim.intervaly = (-1.0, 1.0)
        ax.apply_aspect = lambda position=None: None
        canvas.draw()
        buf = np.asarray(canvas.buffer_rgba())
        if buf.shape[:2] != (H, W):
            raise RuntimeError(f"Agg gave {buf.shape[1]}x{buf.shape[0]}, "
                               f"not {W}x{H}")
        return buf[:, :, :3] / 255.0


def all_peers(names: List[str]) -> List[Peer]:
    known = {"zbuffer": ZBufferPeer, "moderngl": ModernGLPeer,
             "matplotlib": MatplotlibPeer}
    out = []
    for n in names:
        try:
            out.append(known[n]())
        except Exception as e:      # a peer that cannot even start
            p = Peer()
            p.name = n
            p.settings = list(getattr(known.get(n), "settings", []))
            p.unavailable = f"failed to start: {type(e).__name__}: {e}"
            out.append(p)
    return out

"""Write the example scenes in scenes/ (deterministic; run from the project root).

    python scripts/make_scenes.py
"""
import json
import math
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[1] / "scenes"


def box(center, size, rotation_deg=(0, 0, 0), color=1.0):
    """The six faces of a box as polygon objects."""
    cx, cy, cz = center
    sx, sy, sz = (s / 2 for s in size)
    corners = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    corners = corners @ rotation(*rotation_deg).T + np.array(center)
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return [{"vertices": np.round(corners[list(f)], 6).tolist(), "color": color} for f in faces]


def rotation(ax, ay, az):
    ax, ay, az = (math.radians(a) for a in (ax, ay, az))
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
    return rz @ ry @ rx


def pencil(start, direction, length, radius, color):
    """A hexagonal pencil: six side faces, a sharpened cone of six triangles, an end cap."""
    d = np.array(direction, float)
    d /= np.linalg.norm(d)
    a = np.cross(d, [0, 1, 0])
    if np.linalg.norm(a) < 1e-6:
        a = np.cross(d, [1, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(d, a)
    s = np.array(start, float)
    ring = [radius * (math.cos(t) * a + math.sin(t) * b) for t in np.linspace(0, 2 * math.pi, 7)[:-1] + math.pi / 6]
    body_end = s + d * length
    tip = body_end + d * radius * 3.5
    polys = []
    for i in range(6):
        p, q = ring[i], ring[(i + 1) % 6]
        polys.append({"vertices": [list(s + p), list(s + q), list(body_end + q), list(body_end + p)], "color": color})
        polys.append({"vertices": [list(body_end + p), list(body_end + q), list(tip)], "color": [0.93, 0.80, 0.62]})
    polys.append({"vertices": [list(s + p) for p in ring], "color": [0.95, 0.6, 0.65]})
    for poly in polys:
        poly["vertices"] = np.round(np.array(poly["vertices"]), 6).tolist()
    return polys


def star(center, r_out, r_in, points, normal_axis="z", color=1.0):
    cx, cy, cz = center
    verts = []
    for i in range(2 * points):
        r = r_out if i % 2 == 0 else r_in
        t = math.pi / 2 + i * math.pi / points
        verts.append([cx + r * math.cos(t), cy + r * math.sin(t), cz])
    return {"vertices": np.round(verts, 6).tolist(), "color": color}


def write(name, scene):
    (OUT / name).write_text(json.dumps(scene, indent=1) + "\n")


# --- Mesh files for scenes/meshes.json: one of each format halftone reads ------

def icosahedron_obj():
    """An icosahedron of radius 1 as OBJ text (12 vertices, 20 triangles)."""
    t = (1 + math.sqrt(5)) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    v /= np.linalg.norm(v[0])
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    lines = ["# icosahedron, radius 1"] + [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in v]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def torus_stl(major=1.0, minor=0.35, n=24, m=10):
    """A torus about the y axis as binary STL (2 n m triangles)."""
    def point(i, j):
        u, w = 2 * math.pi * i / n, 2 * math.pi * j / m
        r = major + minor * math.cos(w)
        return [round(r * math.cos(u), 6), round(minor * math.sin(w), 6), round(r * math.sin(u), 6)]
    tris = []
    for i in range(n):
        for j in range(m):
            a, b, c, d = point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)
            tris += [(a, b, c), (a, c, d)]
    records = np.zeros(len(tris), dtype=[("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    records["v"] = np.array(tris)
    return b"halftone example torus".ljust(80, b" ") + np.uint32(len(tris)).tobytes() + records.tobytes()


def pyramid_ply():
    """A square pyramid as ASCII PLY: a quad base and four triangles."""
    verts = [(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1), (0, 1.4, 0)]
    faces = [(0, 1, 2, 3), (0, 4, 1), (1, 4, 2), (2, 4, 3), (3, 4, 0)]
    head = ["ply", "format ascii 1.0", f"element vertex {len(verts)}", "property float x", "property float y",
            "property float z", f"element face {len(faces)}", "property list uchar int vertex_indices",
            "end_header"]
    body = [" ".join(map(str, v)) for v in verts] + [" ".join(map(str, (len(f),) + f)) for f in faces]
    return "\n".join(head + body) + "\n"


def main():
    OUT.mkdir(exist_ok=True)

    write("cubes.json", {
        "width": 512, "height": 384, "background": [0.08, 0.09, 0.12],
        "camera": {"eye": [4.5, 3.2, 6.5], "target": [0.2, 0.1, 0], "fov": 40},
        "lights": [{"position": [6, 8, 5]}],
        "polygons": box((0, 0, 0), (2, 2, 2), (0, 20, 0), [0.85, 0.35, 0.25])
                    + box((0.9, 0.5, 0.6), (1.6, 1.6, 1.6), (30, 40, 10), [0.3, 0.55, 0.85])
                    + box((0, -1.2, 0), (7, 0.2, 5), (0, 0, 0), 0.7),
    })

    polygons = [{"vertices": [[-6, -1.1, -4], [6, -1.1, -4], [6, -1.1, 4], [-6, -1.1, 4]], "color": [0.55, 0.38, 0.22]}]
    colors = [[0.95, 0.78, 0.1], [0.2, 0.45, 0.85], [0.85, 0.15, 0.15], [0.2, 0.65, 0.3], [0.95, 0.78, 0.1]]
    for i, c in enumerate(colors):
        ang = math.radians(-35 + 17 * i)
        polygons += pencil((-2.4 + 0.9 * i, -1.1 + 0.12, -1.5 + 0.5 * (i % 2)),
                           (math.cos(ang), 0, math.sin(ang)), 3.0, 0.12, c)
    write("pencils.json", {
        "width": 640, "height": 400, "background": [0.92, 0.93, 0.95],
        "camera": {"eye": [0, 2.6, 4.2], "target": [0, -1.0, 0], "fov": 50},
        "lights": [{"position": [-3, 6, 4], "intensity": 0.9}, {"direction": [0.3, -1, -0.2], "intensity": 0.3}],
        "polygons": polygons,
    })

    write("concave.json", {
        "width": 400, "height": 400, "background": 1,
        "camera": {"eye": [0.8, 1.2, 6], "projection": "orthographic", "scale": 2.2},
        "lights": [{"direction": [-0.3, -0.4, -1]}],
        "material": {"K": 0.7, "M": 0.15},
        "polygons": [
            star((0, 0, 0), 1.8, 0.7, 5, color=0.9),
            # planar (the renderer refuses polygons that are not): z = 0.64 x + 0.48
            {"vertices": [[-2, -2, -0.8], [0.5, -2, 0.8], [0.5, -0.8, 0.8], [-0.8, -0.8, -0.032],
                          [-0.8, 1.5, -0.032], [-2, 1.5, -0.8]], "color": 0.6},
            # and z = -0.25 x + 0.02 y + 0.17
            {"vertices": [[-1.2, -1.2, 0.446], [1.7, -1.5, -0.285], [1.4, 1.6, -0.148], [0.2, 0.1, 0.122],
                          [-1.0, 1.4, 0.448]], "color": 0.35},
        ],
    })

    # A checkered floor that runs behind the eye: clipped at the near plane.
    floor = []
    for i in range(-8, 8):
        for j in range(-12, 4):
            shade = 0.85 if (i + j) % 2 == 0 else 0.25
            floor.append({"vertices": [[i, -1, j], [i + 1, -1, j], [i + 1, -1, j + 1], [i, -1, j + 1]], "color": shade})
    floor.append({"vertices": [[-20, -1.0, 2.5], [20, -1.0, 2.5], [20, 6, 2.5], [-20, 6, 2.5]], "color": 0.5})
    write("floor.json", {
        "width": 480, "height": 320, "background": 0.6,
        "camera": {"eye": [0.3, 0.2, 1.5], "target": [0, -0.6, -4], "fov": 70, "near": 0.05},
        "polygons": floor,
    })

    # Mesh objects of each format beside the scene's own polygons, and the
    # paper's two other polygon forms (start + increments, x y + plane).
    (OUT / "meshes").mkdir(exist_ok=True)
    (OUT / "meshes" / "icosahedron.obj").write_text(icosahedron_obj())
    (OUT / "meshes" / "torus.stl").write_bytes(torus_stl())
    (OUT / "meshes" / "pyramid.ply").write_text(pyramid_ply())
    write("meshes.json", {
        "width": 480, "height": 320, "background": [0.15, 0.16, 0.2],
        "camera": {"eye": [0.5, 3.2, 7.5], "target": [0, 0.2, 0], "fov": 42},
        "lights": [{"position": [4, 7, 6]}, {"direction": [-0.5, -1, -0.3], "intensity": 0.4}],
        "polygons": [
            {"vertices": [[-5, -1, -4], [5, -1, -4], [5, -1, 4], [-5, -1, 4]], "color": 0.55},
            {"start": [-4.5, -1, -3.6], "increments": [[9, 0, 0], [0, 3.2, 0], [-9, 0, 0]], "color": 0.75},
            {"xy": [[-4.3, -1], [-3.1, -1], [-3.7, 0.5]], "plane": [0, 0.3, 1, 2.2], "color": [0.9, 0.8, 0.3]},
        ],
        "objects": [
            {"mesh": "meshes/icosahedron.obj", "translate": [-1.9, 0, 0.6], "color": [0.85, 0.3, 0.25]},
            {"mesh": "meshes/torus.stl", "rotate": [60, 0, 20], "translate": [0.4, 0.1, 0], "color": [0.3, 0.6, 0.9],
             "material": {"K": 0.7, "M": 0.25}},
            {"mesh": "meshes/pyramid.ply", "scale": 0.9, "rotate": [0, 30, 0], "translate": [2.4, -1, 0.8],
             "color": [0.4, 0.8, 0.4]},
        ],
    })
    figures()


# --- The paper's pictures (issue 3): Figures 5a-5d and 6, and the extensions ----

def table_with_pencils():
    """A table with pencils on it, as the paper's introduction imagines: a slab on
    four legs, a sheet of paper, pencils lying (two of them crossing, so their
    bodies interpenetrate) and pencils standing in a cup (a tessellated cylinder)."""
    wood, paint = "wood", "paint"
    polys = []
    for p in box((0, -1.2, 0), (7, 0.2, 4.4), color=[0.62, 0.42, 0.24]):
        polys.append({**p, "material": wood})
    for x in (-3.2, 3.2):
        for z in (-1.9, 1.9):
            polys += [{**p, "material": wood} for p in box((x, -2.55, z), (0.28, 2.5, 0.28), color=[0.5, 0.33, 0.18])]
    paper = np.array([[-2.6, -1.095, -0.2], [-0.4, -1.095, -0.55], [-0.05, -1.095, 1.45], [-2.25, -1.095, 1.8]])
    polys.append({"vertices": paper.round(6).tolist(), "color": [0.93, 0.93, 0.88], "material": "sheet"})
    lying = [((-2.3, -0.98, 0.2), -12, [0.95, 0.78, 0.1]), ((-1.9, -0.98, 1.35), 8, [0.2, 0.45, 0.85]),
             ((-0.4, -0.98, 0.15), 38, [0.85, 0.15, 0.15]), ((-0.2, -0.98, 1.5), -28, [0.2, 0.65, 0.3]),
             ((0.9, -0.98, 1.2), 15, [0.55, 0.3, 0.7])]
    for start, angle, color in lying:
        a = math.radians(angle)
        polys += [{**p, "material": paint} for p in pencil(start, (math.cos(a), 0, math.sin(a)), 2.6, 0.12, color)]
    standing = [((1.95, -1.0, -0.55), (0.25, 1, 0.18), [0.95, 0.78, 0.1]),
                ((2.2, -1.0, -0.8), (-0.05, 1, -0.3), [0.85, 0.15, 0.15]),
                ((2.4, -1.0, -0.45), (-0.3, 1, 0.05), [0.2, 0.45, 0.85])]
    for start, direction, color in standing:
        polys += [{**p, "material": paint} for p in pencil(start, direction, 2.3, 0.11, color)]
    cup = {"primitive": "cylinder", "radius": 0.5, "height": 1.05, "segments": 28, "caps": False,
           "translate": [2.2, -1.1, -0.6], "color": [0.35, 0.47, 0.62], "material": "glaze"}
    return polys, [cup]


def figure5(mode: str):
    polys, objects = table_with_pencils()
    # One point light above the table and a little to the left; falloff with r, as
    # the paper's second scheme, with K about the distances involved (r is 5 to 9 here).
    scene = {
        "width": 640, "height": 400, "background": [0.1, 0.1, 0.12], "mode": mode,
        "camera": {"eye": [1.2, 2.6, 8.2], "target": [0.2, -0.9, 0], "fov": 38},
        "lights": [{"position": [-2.5, 4.5, 3.5]}],
        "material": {"K": 6.5, "M": 0.06, "C": 0, "falloff": "r", "u": 0.7, "W": 0, "w": 10},
        "materials": {
            "wood": {"W": 1.5, "w": 4},                      # a dull finish: a broad, faint highlight
            "sheet": {"W": 0.8, "w": 3},
            "paint": {"W": 3.0, "w": 12},                    # glossy lacquer: sharp highlights
            "glaze": {"W": 5.0, "w": 30},
        },
        "polygons": polys, "objects": objects,
    }
    if mode == "lines":
        scene["lines"] = {"color": 0.05, "background": [0.97, 0.96, 0.92]}
        scene["background"] = [0.97, 0.96, 0.92]
    return scene


def monkey_saddle_grid(n=41, extent=1.0):
    """f(z) = z^3 over a square of the complex plane: height Re f, fourth variable Im f."""
    xs = [extent * (2 * i / (n - 1) - 1) for i in range(n)]
    height = [[round((x ** 3 - 3 * x * y * y) / 3, 6) for x in xs] for y in xs]
    fourth = [[round(3 * x * x * y - y ** 3, 6) for x in xs] for y in xs]
    return xs, height, fourth


def figure6(eye, axes_origin):
    xs, height, fourth = monkey_saddle_grid()
    extent = xs[-1]
    legend = []
    for i in range(101):   # a colour bar of screen-space lines: red (high) at the top to green (low)
        t = 1 - i / 100
        hue = 120 * (1 - t)
        rgb = [1.0, hue / 60, 0.0] if hue <= 60 else [1 - (hue - 60) / 60, 1.0, 0.0]
        legend.append({"line": [[574, 70 + i * 2.4], [594, 70 + i * 2.4]], "width": 3,
                       "color": [round(0.9 * c, 4) for c in rgb], "space": "screen"})
    return {
        "width": 640, "height": 480, "background": [0.06, 0.06, 0.09], "mode": "color",
        "camera": {"eye": eye, "target": [0, -0.1, 0], "fov": 36},
        "lights": [{"position": [3, 6, 5], "intensity": 0.8}, {"direction": [-0.4, -1, -0.6], "intensity": 0.35}],
        "material": {"K": 0.85, "M": 0.22},
        "objects": [{"primitive": "grid", "x": [-extent, extent], "y": [-extent, extent], "z": height,
                     "values": fourth, "rotate": [-90, 0, 0]}],
        "overlay": [
            {"axes": axes_origin, "length": [0.6, 0.6, -0.6], "labels": ["Re z", "Re f", "Im z"],
             "width": 2, "color": 0.85, "size": 13},
            {"text": "f(z) = z^3 on |Re z|, |Im z| <= 1: height Re f / 3, hue Im f", "at": [20, 24], "space": "screen", "size": 16,
             "color": 0.92},
            {"text": "Im f high", "at": [568, 62], "space": "screen", "size": 12, "align": "right", "color": 0.85},
            {"text": "low", "at": [568, 312], "space": "screen", "size": 12, "align": "right", "color": 0.85},
        ] + legend,
    }


def extensions_scene():
    """The CONCLUSION's extensions in one picture: coloured lights, fog, curved
    surfaces, lines and text placed in 3-space."""
    return {
        "width": 640, "height": 400, "background": [0.72, 0.76, 0.82], "mode": "specular",
        "camera": {"eye": [0.5, 2.4, 9.5], "target": [0, 0.4, -1], "fov": 38},
        "lights": [{"position": [-4, 5, 4], "color": [1.0, 0.85, 0.7], "intensity": 0.9},
                   {"position": [5, 3, 1], "color": [0.45, 0.6, 1.0], "intensity": 0.6},
                   {"direction": [0, -1, 0], "intensity": 0.15}],
        "material": {"K": 0.9, "M": 0.12, "u": 0.8, "W": 0.6, "w": 20, "highlight": "blinn"},
        "materials": {"floor": {"W": 0.1, "w": 4}, "chrome": {"W": 1.0, "w": 60, "K": 0.5}},
        "atmosphere": {"density": 0.07, "start": 6, "color": [0.72, 0.76, 0.82]},
        "polygons": [{"vertices": [[-8, 0, -14], [8, 0, -14], [8, 0, 5], [-8, 0, 5]], "color": [0.55, 0.55, 0.5],
                      "material": "floor"}],
        "objects": [
            {"primitive": "sphere", "radius": 0.9, "segments": [40, 20], "translate": [-2.2, 0.9, 0],
             "color": [0.85, 0.2, 0.15]},
            {"primitive": "torus", "radius": 0.8, "tube": 0.28, "segments": [40, 16], "rotate": [70, 0, 20],
             "translate": [0.3, 1.0, -0.6], "color": [0.9, 0.75, 0.2], "material": "chrome"},
            {"primitive": "cylinder", "radius": 0.6, "radius_top": 0, "height": 1.6, "segments": 32,
             "translate": [2.3, 0, 0.3], "color": [0.25, 0.6, 0.35]},
            {"primitive": "cylinder", "radius": 0.5, "height": 2.2, "segments": 32,
             "translate": [-1.0, 0, -6.5], "color": [0.3, 0.45, 0.8]},
            {"primitive": "sphere", "radius": 1.2, "segments": 32, "translate": [3.5, 1.2, -10],
             "color": [0.8, 0.4, 0.7]},
        ],
        "overlay": [
            {"axes": [-3.6, 0.01, 2.2], "length": 1.0, "width": 2},
            {"line": [[-2.2, 1.9, 0], [-2.2, 2.6, 0], [-1.4, 2.9, 0]], "color": 0.1},
            {"text": "sphere (40 x 20)", "at": [-1.35, 2.9, 0], "size": 13, "color": 0.1},
            {"text": "torus, chrome", "at": [0.3, 2.0, -0.6], "size": 13, "align": "center", "color": 0.1},
            {"text": "cone", "at": [2.3, 1.85, 0.3], "size": 13, "align": "center", "color": 0.1},
            {"text": "far in the fog", "at": [3.5, 2.7, -10], "size": 13, "align": "center", "color": 0.1},
            {"text": "hidden behind the sphere", "at": [-2.2, 0.9, -1.5], "size": 13, "align": "center",
             "color": [0.9, 0.1, 0.1]},
            {"text": "two coloured lights, fog, Blinn highlights", "at": [14, 22], "space": "screen", "size": 15,
             "color": 0.1},
        ],
    }


def transparency_scene():
    """Translucent panes cutting through each other over an opaque table and a
    sphere: the subdivision resolves their order square by square."""
    def pane(cx, cy, cz, w, h, rot, color, opacity):
        corners = np.array([[-w, -h, 0], [w, -h, 0], [w, h, 0], [-w, h, 0]]) @ rotation(*rot).T
        return {"vertices": np.round(corners + [cx, cy, cz], 6).tolist(), "color": color,
                "material": {"opacity": opacity}}
    return {
        "width": 560, "height": 400, "background": [0.9, 0.92, 0.95],
        "camera": {"eye": [0.6, 2.2, 7.5], "target": [0, 0.6, 0], "fov": 40},
        "lights": [{"position": [-3, 6, 5], "intensity": 0.9}, {"direction": [0.2, -1, -0.4], "intensity": 0.25}],
        "material": {"K": 0.8, "M": 0.2},
        "polygons": [{"vertices": [[-4, -0.01, -4], [4, -0.01, -4], [4, -0.01, 3], [-4, -0.01, 3]],
                      "color": [0.55, 0.42, 0.3]},
                     pane(-0.5, 1.2, 0.2, 1.3, 1.0, (0, 25, 0), [0.2, 0.45, 0.95], 0.45),
                     pane(0.6, 1.1, 0.0, 1.2, 1.0, (0, -30, 8), [0.95, 0.3, 0.2], 0.5),
                     pane(0.1, 0.6, 0.9, 1.6, 0.5, (-60, 0, 0), [0.3, 0.85, 0.35], 0.35)],
        "objects": [{"primitive": "sphere", "radius": 0.6, "segments": [32, 16], "translate": [0.2, 0.6, -1.4],
                     "color": [0.95, 0.8, 0.2]}],
    }


def figures():
    write("fig5a.json", figure5("lines"))      # the display file's points
    write("fig5b.json", figure5("gray"))       # s = K|cos theta| / (r + C) + M
    write("fig5c.json", figure5("color"))      # the same per channel
    write("fig5d.json", figure5("specular"))   # specular components added
    write("fig6a.json", figure6([3.0, 2.4, 3.3], [-1.15, -0.75, 1.15]))    # two views of a surface in 4-space
    write("fig6b.json", figure6([-3.4, 1.5, 2.6], [-0.7, -0.75, -1.15]))
    write("extensions.json", extensions_scene())
    write("transparency.json", transparency_scene())


if __name__ == "__main__":
    main()

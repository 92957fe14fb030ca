"""Invariants of the renderer, as property tests over seeded random scenes.

- Watertight: a plane cut into many triangles that share their edges covers
  every pixel inside its outline exactly once (by the kernel's own winding
  test), with no crack showing what is behind, and nothing outside it.
- Order: permuting the polygons permutes the ids and changes nothing else.
- Splitting a polygon in two along a line changes no pixel's colour.
- The same scene gives byte-identical PNGs, twice in a process, and in a
  fresh process with numpy's SIMD code paths switched off (as on an older
  machine), another hash seed and other thread counts.

Hypothesis draws the seeds (derandomized: CI runs the same examples every
time); every method of the kernel is checked on each example.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from halftone import kernel
from halftone.camera import make_view, project_polygons
from halftone.image import encode_png, to_uint8
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
from random_scenes import random_scene
from reference import reference_ids

METHODS = sorted(kernel.METHODS)
EXAMPLES = 50
PROPERTY = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
seeds = st.integers(min_value=0, max_value=2 ** 31 - 1)


def png(scene, method):
    return encode_png(to_uint8(render(scene, RenderOptions(method=method)).image))


# --- Watertight ------------------------------------------------------------------

def sheet(seed, exact):
    """A rectangle cut into triangles sharing edges, over a backdrop behind it.

    exact: vertices on pixel centres and square boundaries of a pixel camera
    (shared edges run through pixel centres); else a random plane in a
    random perspective or orthographic view.
    """
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 13))
    if exact:
        size = 64
        step = rng.choice([2.0, 4.0, 5.0, 8.0]) if m * 8 > 60 else 8.0
        m = min(m, int(60 // step))
        lo = float(rng.integers(0, 64 - m * step + 1))
        grid = lo + step * np.stack(np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij"), -1)
        # interior vertices moved to other pixel centres and square boundaries
        jitter = rng.choice(np.arange(-step / 4, step / 4 + 0.25, 0.5), size=grid.shape)
        jitter[[0, -1], :, :] = 0
        jitter[:, [0, -1], :] = 0
        grid = grid + jitter
        points = np.concatenate([grid, np.full(grid.shape[:2] + (1,), 20.0)], -1)
        corners = [[lo, lo, 20.0], [lo + m * step, lo, 20.0], [lo + m * step, lo + m * step, 20.0],
                   [lo, lo + m * step, 20.0]]
        backdrop = [[-5, -5, 40.0], [70, -5, 40.0], [70, 70, 40.0], [-5, 70, 40.0]]
        camera = {"eye": [32.0, 32.0, -100.0], "target": [32.0, 32.0, 0.0], "up": [0.0, -1.0, 0.0],
                  "projection": "orthographic", "scale": 32.0}
        width = height = size
    else:
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        e1 = np.cross(n, rng.normal(size=3))
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        centre = rng.uniform(-2, 2, 3)
        uv = np.stack(np.meshgrid(np.linspace(-1, 1, m + 1), np.linspace(-1, 1, m + 1), indexing="ij"), -1)
        uv[1:-1, 1:-1] += rng.uniform(-0.3, 0.3, (m - 1, m - 1, 2)) * (2 / m)
        points = centre + uv[..., :1] * e1 + uv[..., 1:] * e2
        corners = [(centre + a * e1 + b * e2).tolist() for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        view_dir = n + rng.uniform(-0.6, 0.6, 3)
        view_dir /= np.linalg.norm(view_dir)
        eye = centre + view_dir * rng.uniform(3, 6)
        back = centre - n * 2.0 * np.sign(view_dir @ n)
        backdrop = [(back + 30 * (a * e1 + b * e2)).tolist() for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        projection = "perspective" if rng.uniform() < 0.6 else "orthographic"
        camera = {"eye": eye.tolist(), "target": centre.tolist(), "up": rng.normal(size=3).tolist(),
                  "projection": projection, "fov": 45, "scale": 1.4}
        width, height = int(rng.integers(24, 64)), int(rng.integers(24, 64))
    triangles, local = [], []
    flat = uv if not exact else grid
    for i in range(m):
        for j in range(m):
            corner = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            halves = ((0, 1, 2), (0, 2, 3)) if rng.uniform() < 0.5 else ((0, 1, 3), (1, 2, 3))
            for h in halves:
                triangles.append([points[corner[c]] for c in h])
                local.append([flat[corner[c]] for c in h])
    # The jitter must not fold the sheet over itself: all triangles turn one way.
    local = np.asarray(local)
    e0, e1 = local[:, 1] - local[:, 0], local[:, 2] - local[:, 0]
    if not (e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0] > 0).all():
        return sheet(seed + 1, exact)
    polygons = [{"vertices": np.asarray(t).tolist(), "color": 0.5} for t in triangles]
    polygons.append({"vertices": backdrop, "color": 1.0})
    scene = {"width": width, "height": height, "camera": camera, "polygons": polygons}
    outline = {**scene, "polygons": [{"vertices": corners}]}
    return scene, outline, len(triangles)


def coverage_counts(scene_dict, n_triangles):
    """How many triangles hold each pixel centre, by the kernel's winding test."""
    s = parse_scene(scene_dict)
    screen = project_polygons(s.vertices, s.offsets, make_view(s.camera, s.width, s.height))
    counts = np.zeros((s.height, s.width), dtype=int)
    kp = screen.kernel
    for k, source in enumerate(screen.source_index):
        if source >= n_triangles:
            continue
        xy = kp.xy[kp.offsets[k]:kp.offsets[k + 1]]
        j0, j1 = max(int(np.floor(xy[:, 0].min() - 0.5)), 0), min(int(np.ceil(xy[:, 0].max() - 0.5)), s.width - 1)
        i0, i1 = max(int(np.floor(xy[:, 1].min() - 0.5)), 0), min(int(np.ceil(xy[:, 1].max() - 0.5)), s.height - 1)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                if kernel.winding(kp, k, j + 0.5, i + 0.5) != 0:
                    counts[i, j] += 1
    return counts


@PROPERTY
@given(seed=seeds, exact=st.booleans())
def test_watertight_sheet_covers_each_pixel_once(seed, exact):
    scene, outline, n_triangles = sheet(seed, exact)
    inside_ids, edge = reference_ids(outline)
    inside, outside = (inside_ids == 0) & ~edge, (inside_ids == -1) & ~edge
    assert inside.sum() > 20
    counts = coverage_counts(scene, n_triangles)
    assert (counts[inside] == 1).all(), f"{(counts[inside] != 1).sum()} inside pixels covered 0 or 2+ times"
    assert (counts[outside] == 0).all()
    for method in METHODS:
        ids = render(parse_scene(scene), RenderOptions(method=method)).ids
        cracks = inside & ~((ids >= 0) & (ids < n_triangles))
        assert not cracks.any(), f"{method}: {cracks.sum()} cracks, e.g. {np.argwhere(cracks)[:3].tolist()}"
        spill = outside & (ids >= 0) & (ids < n_triangles)
        assert not spill.any(), f"{method}: {spill.sum()} pixels outside the sheet show it"


# --- Order --------------------------------------------------------------------------

def small_scene(seed):
    rng = np.random.default_rng(seed)
    return random_scene(int(seed), n_polygons=int(rng.integers(20, 90)),
                        projection=str(rng.choice(["perspective", "orthographic"])),
                        width=int(rng.integers(16, 56)), height=int(rng.integers(16, 56)))


@PROPERTY
@given(seed=seeds, data=st.data())
def test_permuting_polygons_permutes_ids_and_nothing_else(seed, data):
    scene = small_scene(seed)
    n = len(scene["polygons"])
    perm = data.draw(st.permutations(range(n)))
    permuted = {**scene, "polygons": [scene["polygons"][k] for k in perm]}
    back = np.append(np.asarray(perm, dtype=np.int32), np.int32(-1))  # new index -> old, and -1 -> -1
    a, b = parse_scene(scene), parse_scene(permuted)
    for method in METHODS:
        ra, rb = render(a, RenderOptions(method=method)), render(b, RenderOptions(method=method))
        assert (back[rb.ids] == ra.ids).all(), f"{method}: {(back[rb.ids] != ra.ids).sum()} pixels changed"
        assert encode_png(to_uint8(ra.image)) == encode_png(to_uint8(rb.image)), method


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("where", ["first", "last"])
def test_a_polygon_left_out_shifts_the_ids_and_records_and_nothing_else(seed, where):
    # Where every polygon reaches the kernel, render() takes its polygon
    # numbers for the scene's indices; otherwise it looks them up.  One
    # polygon behind the eye, added first or last, takes the second way:
    # the two must agree.
    scene = random_scene(seed, n_polygons=40, width=48, height=40, placement="outside")
    # (only the polygons the projection keeps: then the first way is taken)
    parsed = parse_scene(scene)
    kept = project_polygons(parsed.vertices, parsed.offsets, make_view(parsed.camera, 48, 40)).source_index
    scene = {**scene, "polygons": [scene["polygons"][k] for k in kept]}
    cam = scene["camera"]
    eye, target = np.asarray(cam["eye"], float), np.asarray(cam["target"], float)
    behind = eye + (eye - target)
    extra = {"vertices": (behind + np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]])).tolist()}
    polygons = scene["polygons"]
    more = {**scene, "polygons": [extra] + polygons if where == "first" else polygons + [extra]}
    a, b = parse_scene(scene), parse_scene(more)
    shift = 1 if where == "first" else 0
    for method in METHODS:
        for aa in (0, 1):
            options = RenderOptions(method=method, aa=aa, cull=False)
            view = make_view(a.camera, 48, 40)
            assert len(project_polygons(a.vertices, a.offsets, view).source_index) == a.n_polygons
            ra, rb = render(a, options), render(b, options)
            assert rb.stats["polygons_culled"]["behind_eye"] == 1
            assert np.array_equal(np.where(ra.ids >= 0, ra.ids + shift, -1), rb.ids), method
            da, db = ra.display_file, rb.display_file
            assert np.array_equal(np.where(da.entries[:, 4] >= 0, da.entries[:, 4] + shift, -1), db.entries[:, 4])
            for name in ("left", "right"):
                got = da.segments[name]
                assert np.array_equal(np.where(got >= 0, got + shift, -1), db.segments[name])
            got = da.fragments["polygon"]
            assert np.array_equal(np.where(got >= 0, got + shift, -1), db.fragments["polygon"])
            assert np.array_equal(da.fragments["weight"], db.fragments["weight"])
            assert np.array_equal(ra.image, rb.image), (method, aa)
            # the records are the result's own, not views of the kernel's
            # buffers with room for a record per pixel
            for records in (da.entries, da.segments, da.fragments):
                assert records.base is None


# --- Splitting ------------------------------------------------------------------------

def _is_convex(v):
    """Is the planar polygon v (k, 3) strictly convex (and not self-crossing)?"""
    n = np.cross(v[1] - v[0], v[2] - v[0])
    for i in range(len(v)):
        if np.cross(v[(i + 1) % len(v)] - v[i], v[(i + 2) % len(v)] - v[(i + 1) % len(v)]) @ n <= 0:
            return False
    # convex turns everywhere and a total turn of one round: not a star
    angles = 0.0
    for i in range(len(v)):
        e0, e1 = v[(i + 1) % len(v)] - v[i], v[(i + 2) % len(v)] - v[(i + 1) % len(v)]
        angles += np.arctan2(np.linalg.norm(np.cross(e0, e1)), e0 @ e1)
    return abs(angles - 2 * np.pi) < 1e-6


def split(v, i, j, s, t):
    """Cut convex polygon v along the line from a point on edge i to one on edge j (i < j)."""
    k = len(v)
    p = v[i] + s * (v[(i + 1) % k] - v[i])
    q = v[j] + t * (v[(j + 1) % k] - v[j])
    first = [p] + [v[m] for m in range(i + 1, j + 1)] + [q]
    second = [q] + [v[m % k] for m in range(j + 1, i + k + 1)] + [p]
    return np.array(first), np.array(second)


@PROPERTY
@given(seed=seeds, data=st.data())
def test_splitting_a_polygon_changes_no_colour(seed, data):
    scene = small_scene(seed)
    convex = [k for k, p in enumerate(scene["polygons"]) if _is_convex(np.asarray(p["vertices"]))]
    assert convex
    chosen = data.draw(st.lists(st.sampled_from(convex), min_size=1, max_size=5, unique=True))
    polygons = list(scene["polygons"])
    for k in chosen:
        v = np.asarray(polygons[k]["vertices"])
        i = data.draw(st.integers(0, len(v) - 2))
        j = data.draw(st.integers(i + 1, len(v) - 1))
        s, t = data.draw(st.floats(0.05, 0.95)), data.draw(st.floats(0.05, 0.95))
        first, second = split(v, i, j, s, t)
        polygons[k] = {**polygons[k], "vertices": first.tolist()}
        polygons.append({**polygons[k], "vertices": second.tolist()})
    cut = {**scene, "polygons": polygons}
    whole, pieces = parse_scene(scene), parse_scene(cut)
    n = len(scene["polygons"])
    for method in METHODS:
        ra, rb = render(whole, RenderOptions(method=method)), render(pieces, RenderOptions(method=method))
        ca, cb = to_uint8(ra.image), to_uint8(rb.image)
        assert (ca == cb).all(), f"{method}: {(ca != cb).any(axis=-1).sum() if ca.ndim == 3 else (ca != cb).sum()} pixels changed colour"
        # ... and the pieces are seen exactly where the whole was
        origin = np.arange(len(polygons))
        origin[n:] = chosen
        mapped = np.where(rb.ids >= 0, origin[np.maximum(rb.ids, 0)], -1)
        assert (mapped == ra.ids).all(), method


# --- Determinism ------------------------------------------------------------------------

def lit_scene(seed):
    scene = small_scene(seed)
    scene["lights"] = [{"position": [3.0, 5.0, 4.0], "color": [1.0, 0.9, 0.8], "intensity": 0.7},
                       {"direction": [-1.0, -2.0, -0.5], "intensity": 0.4}]
    scene["polygons"][0]["color"] = [0.9, 0.3, 0.2]
    return scene


DETERMINISM_SEEDS = [11, 12, 13, 14, 15, 16]

_CHILD = r"""
import hashlib, json, sys
from halftone.image import encode_png, to_uint8
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene
out = {}
for key, scene in json.load(sys.stdin).items():
    seed, method = key.split(":")
    out[key] = hashlib.sha256(encode_png(to_uint8(render(parse_scene(scene), RenderOptions(method=method)).image))).hexdigest()
print(json.dumps(out))
"""


def _simd_features():
    """numpy's dispatchable SIMD extensions this machine has, to switch off in a child."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    return [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]


def test_same_scene_same_png_bytes_in_this_process():
    for seed in DETERMINISM_SEEDS:
        scene = parse_scene(lit_scene(seed))
        for method in METHODS:
            assert png(scene, method) == png(scene, method)


def test_same_png_bytes_in_a_fresh_process_without_simd():
    import hashlib
    scenes = {f"{seed}:{method}": lit_scene(seed) for seed in DETERMINISM_SEEDS for method in METHODS}
    here = {key: hashlib.sha256(png(parse_scene(s), key.split(":")[1])).hexdigest() for key, s in scenes.items()}
    env = dict(os.environ, PYTHONHASHSEED="12345", OMP_NUM_THREADS="2", OPENBLAS_NUM_THREADS="2",
               MKL_NUM_THREADS="2", NPY_DISABLE_CPU_FEATURES=" ".join(_simd_features()))
    child = subprocess.run([sys.executable, "-c", _CHILD], input=json.dumps(scenes), env=env,
                           capture_output=True, text=True, timeout=300)
    assert child.returncode == 0, child.stderr
    there = json.loads(child.stdout)
    differ = [key for key in here if here[key] != there[key]]
    assert not differ, f"PNG bytes differ without SIMD for {differ}"

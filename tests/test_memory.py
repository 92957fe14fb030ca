"""Peak memory of a render stays under the bound README documents (src/halftone/memory.py).

    peak <= 160 P + 200 V + 200 (T + 1) N + 4 MiB   (+ 120 P + 600 N with anti-aliasing)

for P pixels, V vertices, N polygons and T kernel threads, checked on the
benchmark's scenes and on random ones, with every method, threads and aa.
"""
import os

import pytest

from halftone import bench_scenes
from halftone.memory import memory_bound, peak_memory_bytes, peak_rss_bytes, scene_size
from halftone.render import RenderOptions
from random_scenes import random_scene

CASES = [(name, size) for name in ("few_large", "cubes", "mesh_1k", "mesh_10k") for size in (128, 512)]


def check(data, options=RenderOptions(), threads=1, aa=False):
    pixels, vertices, polygons = scene_size(data)
    peak = peak_memory_bytes(data, options)
    bound = memory_bound(pixels, vertices, polygons, threads=threads, aa=aa)
    assert 0 < peak <= bound, f"peak {peak / 2**20:.1f} MiB over the bound {bound / 2**20:.1f} MiB"
    return peak


@pytest.mark.parametrize("name, size", CASES)
def test_benchmark_scenes_stay_under_the_bound(name, size):
    data = getattr(bench_scenes, name)(size, size)
    for method in ("quad", "edge", "scanline"):
        check(data, RenderOptions(method=method))


def test_a_hundred_thousand_triangles_stay_under_the_bound():
    check(bench_scenes.mesh_100k(64, 64))


@pytest.mark.parametrize("seed, n, width, height", [(1, 50, 300, 200), (2, 3000, 64, 64), (3, 300, 2048, 64)])
def test_random_scenes_stay_under_the_bound(seed, n, width, height):
    check(random_scene(seed, n_polygons=n, width=width, height=height))


@pytest.mark.parametrize("threads", [2, 4])
def test_threads_stay_under_the_bound(threads):
    check(bench_scenes.mesh_10k(256, 256), RenderOptions(threads=threads), threads=threads)


@pytest.mark.parametrize("method", ["quad", "edge", "scanline"])
@pytest.mark.parametrize("aa", [2, "exact"])
def test_anti_aliasing_stays_under_the_bound(aa, method):
    check(bench_scenes.few_large(256, 256), RenderOptions(aa=aa, method=method), aa=True)
    check(bench_scenes.mesh_1k(256, 256), RenderOptions(aa=aa, method=method), aa=True)


def test_peak_grows_with_the_picture_and_is_steady():
    small, large = bench_scenes.few_large(256, 256), bench_scenes.few_large(1024, 1024)
    a, b = peak_memory_bytes(small), peak_memory_bytes(large)
    assert peak_memory_bytes(small) == pytest.approx(a, rel=1e-3)  # a few bytes of interpreter state at most
    assert 8 * a < b < 32 * a  # 16 times the pixels


def test_resident_memory_stays_under_what_was_allocated():
    # Measured without sanitizers (under `make sanitize` their shadow memory and
    # quarantine would count): the child imports the ordinary build.
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "PYTHONPATH", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
    data = bench_scenes.few_large(512, 512)
    rss = peak_rss_bytes(data, env=env)
    assert 0 < rss <= peak_memory_bytes(data)


def _huge_kib(a) -> int:
    """AnonHugePages (KiB) of the mappings holding array a (/proc/self/smaps;
    madvise splits a mapping where the advice changes, so there may be several)."""
    lo_a = a.__array_interface__["data"][0]
    hi_a = lo_a + a.nbytes
    huge, inside = 0, False
    with open("/proc/self/smaps") as smaps:
        for line in smaps:
            head = line.split()[0]
            if "-" in head and not head.endswith(":"):
                lo, hi = (int(v, 16) for v in head.split("-"))
                inside = lo < hi_a and lo_a < hi
            elif inside and head == "AnonHugePages:":
                huge += int(line.split()[1])
    return huge


THP = "/sys/kernel/mm/transparent_hugepage/enabled"


@pytest.mark.skipif(not os.path.exists(THP) or "[never]" in open(THP).read(),
                    reason="the system has no transparent huge pages to avoid")
def test_sparse_output_gets_ordinary_pages():
    """A display file written thinly (a record here and there, as the
    threads' tiles write theirs) is paged in only where written: numpy's own
    large arrays are given huge pages, zeroed 2 MiB at a time."""
    import numpy as np
    from halftone.kernel import sparse_empty

    size = 64 << 20
    plain, sparse = np.empty(size, np.uint8), sparse_empty(size, np.uint8)
    for a in (plain, sparse):
        a[:: 2 << 20] = 1   # a byte in every 2 MiB
    if _huge_kib(plain) == 0:
        pytest.skip("numpy's large arrays get no huge pages here: nothing to compare")
    assert _huge_kib(sparse) == 0


_FAULTS_CHILD = """
import resource, sys
import numpy as np
from halftone.kernel import keep_freed_memory
if sys.argv[1] == "keep" and not keep_freed_memory():
    print("unsupported")
    sys.exit()
def render_like():  # a few arrays of 1 MiB held at once, written, then all freed
    arrays = [np.ones(1 << 17) for _ in range(4)]
    del arrays
for _ in range(3):
    render_like()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    render_like()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def test_kept_memory_is_not_paged_in_again():
    """A process that keeps what it frees (as the command line does) writes
    fresh arrays into pages it already has; one that does not has them
    zeroed anew, 256 page faults a MiB."""
    import subprocess
    import sys

    def faults(how):
        out = subprocess.run([sys.executable, "-c", _FAULTS_CHILD, how], capture_output=True,
                             text=True, check=True).stdout.strip()
        if out == "unsupported":
            pytest.skip("this C library has no such setting (glibc's mallopt)")
        return int(out)

    kept = faults("keep")
    assert faults("default") >= 20 * 512  # at least half of the 4 MiB each time
    assert kept <= 20 * 10


KEPT_SCRATCH_CASES = [(method, aa, threads) for method in ("quad", "edge", "scanline")
                      for aa in (0, 2, "exact") for threads in (1, 2)]


@pytest.mark.parametrize("method, aa, threads", KEPT_SCRATCH_CASES)
def test_kept_scratch_full_of_garbage_changes_nothing(monkeypatch, method, aa, threads):
    """A process that keeps its scratch (the command line) reuses it dirty:
    the kernel must read none of it before writing it."""
    import numpy as np
    from halftone import kernel
    from halftone.render import render
    from halftone.scene import parse_scene

    scene = parse_scene(bench_scenes.mesh_1k(96, 72))
    options = RenderOptions(method=method, aa=aa, threads=threads, mode="flat")
    monkeypatch.setattr(kernel, "_keep_scratch", False)
    fresh = render(scene, options)
    monkeypatch.setattr(kernel, "_keep_scratch", True)
    kernel.release_scratch()
    render(scene, options)   # keeps its scratch
    results = []
    for garbage in (0xA5, 0xFF, 0x00):
        kernel._kept.scratch[...] = garbage
        results.append(render(scene, options))
    kernel.release_scratch()
    for again in results:
        np.testing.assert_array_equal(again.image, fresh.image)
        np.testing.assert_array_equal(again.ids, fresh.ids)
        for part in ("entries", "segments", "fragments"):
            assert getattr(again.display_file, part).tobytes() == getattr(fresh.display_file, part).tobytes()
        assert again.stats["display_file"] == fresh.stats["display_file"]

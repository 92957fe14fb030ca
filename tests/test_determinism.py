"""The same scene gives byte-identical PNGs: no metadata, and the same arithmetic
wherever it runs (fresh processes, other hash seeds, numpy's SIMD paths switched off)."""
import hashlib
import json
import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

from halftone.image import encode_png, to_uint8
from halftone.render import render
from halftone.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.json"))


def png_bytes(path) -> bytes:
    return encode_png(to_uint8(render(load_scene(str(path))).image))


def chunks(png: bytes):
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    pos, out = 8, []
    while pos < len(png):
        length, kind = struct.unpack(">I4s", png[pos:pos + 8])
        body = png[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", png[pos + 8 + length:pos + 12 + length])[0]
        assert crc == zlib.crc32(kind + body)
        out.append((kind.decode(), body))
        pos += 12 + length
    return out


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_png_holds_only_the_picture(path):
    """IHDR, IDAT, IEND and nothing else: no time, text, gamma or software chunks."""
    kinds = [k for k, _ in chunks(png_bytes(path))]
    assert kinds[0] == "IHDR" and kinds[-1] == "IEND"
    assert set(kinds[1:-1]) == {"IDAT"}


def _dispatched_cpu_features():
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath
    return [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]


RENDER_ALL = """
import hashlib, json, sys
from halftone.image import encode_png, to_uint8
from halftone.render import render
from halftone.scene import load_scene
print(json.dumps({p: hashlib.sha256(encode_png(to_uint8(render(load_scene(p)).image))).hexdigest()
                  for p in sys.argv[1:]}))
"""


@pytest.mark.parametrize("env", [
    {"PYTHONHASHSEED": "1"},
    {"PYTHONHASHSEED": "12345"},
    # As on a machine without AVX2, AVX-512 and the like: numpy's SIMD kernels
    # (and their fused multiply-adds and vector transcendental functions) off.
    {"NPY_DISABLE_CPU_FEATURES": " ".join(_dispatched_cpu_features())},
], ids=["hashseed-1", "hashseed-12345", "numpy-simd-off"])
def test_same_bytes_in_another_process(env):
    expect = {str(p): hashlib.sha256(png_bytes(p)).hexdigest() for p in SCENES}
    proc = subprocess.run([sys.executable, "-c", RENDER_ALL, *expect], capture_output=True, text=True,
                          env={**os.environ, **env}, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == expect


def test_same_bytes_on_every_run():
    path = ROOT / "scenes" / "meshes.json"
    assert len({png_bytes(path) for _ in range(3)}) == 1

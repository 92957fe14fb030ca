"""8- and 16-bit PNG output (image.py) and the CLI's mode and shading options."""
import json
import struct
import zlib

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from halftone.cli import main
from halftone.image import encode_picture, encode_png16

SCENE = {
    "width": 48, "height": 32, "background": 0.1,
    "lights": [{"position": [1, 2, 4]}],
    "polygons": [
        {"vertices": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], "color": [0.9, 0.5, 0.2]},
        {"vertices": [[-0.5, -2, -1], [2, 0, 1], [-0.5, 2, -1]], "color": 0.6},
    ],
}


def decode_png(data: bytes) -> np.ndarray:
    """A small PNG reader for the tests: 8/16-bit gray or RGB, all five filter types."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        assert struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0] == zlib.crc32(kind + body)
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    w, h, depth, color_type = header[:4]
    channels = {0: 1, 2: 3}[color_type]
    bpp = channels * depth // 8
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * bpp)
    out = np.zeros((h, w * bpp), dtype=np.int64)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int64)
        prev = out[y - 1] if y else np.zeros(w * bpp, dtype=np.int64)
        cur = np.zeros(w * bpp, dtype=np.int64)
        for x in range(w * bpp):
            a = cur[x - bpp] if x >= bpp else 0
            b, c = prev[x], (prev[x - bpp] if x >= bpp else 0)
            if f == 0:
                pred = 0
            elif f == 1:
                pred = a
            elif f == 2:
                pred = b
            elif f == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            cur[x] = (line[x] + pred) % 256
        out[y] = cur
    samples = out.astype(np.uint8)
    if depth == 16:
        samples = samples.reshape(h, w * channels, 2)
        values = samples[..., 0].astype(np.uint16) * 256 + samples[..., 1]
    else:
        values = samples
    return values.reshape(h, w) if channels == 1 else values.reshape(h, w, 3)


@pytest.mark.parametrize("shape", [(5, 7), (4, 6, 3)])
def test_16_bit_png_holds_every_sample_exactly(shape):
    rng = np.random.default_rng(7)
    pixels = rng.integers(0, 65536, shape).astype(np.uint16)
    data = encode_png16(pixels)
    assert np.array_equal(decode_png(data), pixels)
    with Image.open(__import__("io").BytesIO(data)) as im:   # Pillow reads it too
        assert im.size == (shape[1], shape[0])


def test_encode_picture_rounds_to_the_depth():
    image = np.array([[0.0, 0.5, 1.0, 1 / 65535]])
    assert decode_png(encode_picture(image, 16)).tolist() == [[0, 32768, 65535, 1]]
    assert decode_png(encode_picture(image, 8)).tolist() == [[0, 128, 255, 0]]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture
def scene_file(tmp_path):
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(SCENE))
    return p


def test_mode_and_bit_depth_from_the_command_line(scene_file, tmp_path):
    out, stats = tmp_path / "o.png", tmp_path / "s.json"
    r = run("render", scene_file, "-o", out, "--mode", "gray", "--bit-depth", "16", "--stats", stats)
    assert r.exit_code == 0, r.output
    pixels = decode_png(out.read_bytes())
    assert pixels.dtype == np.uint16 and pixels.shape == (32, 48)
    s = json.loads(stats.read_text())
    assert s["shading"]["mode"] == "gray" and s["shading"]["channels"] == 1
    r = run("render", scene_file, "-o", out, "--mode", "specular", "--highlight", "blinn", "--falloff", "sqrt",
            "--stats", stats)
    assert r.exit_code == 0, r.output
    s = json.loads(stats.read_text())["shading"]
    assert s["mode"] == "specular" and s["evaluated"]["highlight"] == ["blinn"] and s["evaluated"]["falloff"] == ["sqrt"]
    assert decode_png(out.read_bytes()).shape == (32, 48, 3)


def test_scene_asks_for_16_bits_and_lines(scene_file, tmp_path):
    scene_file.write_text(json.dumps({**SCENE, "bit_depth": 16, "mode": "lines"}))
    out = tmp_path / "o.png"
    assert run("render", scene_file, "-o", out).exit_code == 0
    pixels = decode_png(out.read_bytes())
    assert pixels.dtype == np.uint16 and set(np.unique(pixels)) == {0, 65535}
    assert run("render", scene_file, "-o", out, "--bit-depth", "8").exit_code == 0
    assert decode_png(out.read_bytes()).dtype == np.uint8


def test_bad_option_values_are_refused(scene_file, tmp_path):
    r = run("render", scene_file, "-o", tmp_path / "o.png", "--mode", "wire")
    assert r.exit_code == 2 and "wire" in r.output
    r = run("render", scene_file, "-o", tmp_path / "o.png", "--bit-depth", "12")
    assert r.exit_code == 2


def test_bad_material_in_a_scene_file_is_one_line_exit_2(scene_file, tmp_path):
    scene_file.write_text(json.dumps({**SCENE, "material": {"w": -1}}))
    r = run("render", scene_file, "-o", tmp_path / "o.png")
    assert r.exit_code == 2
    assert r.stderr.strip() == f"halftone: error: {scene_file}: material.w: must be > 0, got -1"

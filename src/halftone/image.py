"""Pictures to PNG files: quantise, encode, and write atomically."""
from __future__ import annotations

import os
import struct
import tempfile
import zlib

import numpy as np


def to_uint8(image: np.ndarray) -> np.ndarray:
    """Float picture in [0, 1], (h, w) gray or (h, w, 3) RGB, to 8-bit."""
    return np.rint(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)


def encode_png(pixels: np.ndarray) -> bytes:
    """8-bit gray (h, w) or RGB (h, w, 3) PNG bytes with no metadata, so the
    same pixels always give the same file.

    Each row unfiltered (PNG's filter type None), deflated by zlib at level
    6.  A rendered picture is flat regions and the same few runs of values
    row after row, which deflate's matches find as they are: on the example
    scenes this made files 17% smaller than Pillow's per-row filters did,
    and 2.6x faster (13 pictures: 243 KiB in 40 ms against 294 KiB in 104,
    Pillow warm); and it spares the first picture of a process the 12 ms
    Pillow takes to load its format plugins."""
    if pixels.dtype != np.uint8 or pixels.ndim not in (2, 3) or (pixels.ndim == 3 and pixels.shape[2] != 3):
        raise ValueError(f"encode_png: expected uint8 (h, w) or (h, w, 3), got {pixels.dtype} {pixels.shape}")
    h, w = pixels.shape[:2]
    channels = 1 if pixels.ndim == 2 else 3
    rows = np.empty((h, 1 + w * channels), dtype=np.uint8)
    rows[:, 0] = 0  # filter type None
    rows[:, 1:] = pixels.reshape(h, w * channels)
    return _png(w, h, 8, channels, rows)


def to_uint16(image: np.ndarray) -> np.ndarray:
    """Float picture in [0, 1] to 16-bit."""
    return np.rint(np.clip(image, 0.0, 1.0) * 65535.0).astype(np.uint16)


def encode_png16(pixels: np.ndarray) -> bytes:
    """16-bit gray (h, w) or RGB (h, w, 3) PNG bytes, no metadata.

    The samples big-endian, each row with PNG's "Sub" filter (the difference
    to the same sample one pixel left, byte by byte: at 16 bits a shaded
    gradient changes the low bytes at every pixel), deflated by zlib."""
    h, w = pixels.shape[:2]
    channels = 1 if pixels.ndim == 2 else pixels.shape[2]
    bpp = 2 * channels
    raw = np.ascontiguousarray(pixels, dtype=">u2").view(np.uint8).reshape(h, w * bpp)
    rows = np.empty((h, 1 + w * bpp), dtype=np.uint8)
    rows[:, 0] = 1  # filter type Sub
    rows[:, 1:1 + bpp] = raw[:, :bpp]
    np.subtract(raw[:, bpp:], raw[:, :-bpp], out=rows[:, 1 + bpp:])  # wraps mod 256, as PNG wants
    return _png(w, h, 16, channels, rows)


def _png(width: int, height: int, bit_depth: int, channels: int, rows: np.ndarray) -> bytes:
    """A PNG file of one IDAT: the filtered rows (each led by its filter
    type byte) deflated; gray (1 channel) or RGB (3), no metadata."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", width, height, bit_depth, 0 if channels == 1 else 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6)) + chunk(b"IEND", b""))


def encode_picture(image: np.ndarray, bit_depth: int = 8) -> bytes:
    """A float picture in [0, 1] as PNG bytes of 8 or 16 bits per sample."""
    if bit_depth == 16:
        return encode_png16(to_uint16(image))
    return encode_png(to_uint8(image))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str, data: bytes) -> None:
    """Write to a temporary file beside ``path`` and rename it over, so a failed
    run never leaves a half-written file or clobbers an existing one."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".halftone-", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # as open() would have made it
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise

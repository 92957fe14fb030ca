"""Compare pictures with golden ones: metrics, a tolerance, and a picture of the differences.

Values are compared in 8-bit levels (0..255; a 16-bit gray image is scaled
to that range, and a 16-bit RGB one is read at 8 bits, as Pillow reads it),
channel by channel.  A gray image compared with an RGB one is
taken as RGB with three equal channels, and an image without alpha as
opaque, so a picture is compared by what it shows, not how it is stored.

Metrics (``Comparison``):

- ``max_abs_diff``: the largest difference of one channel at one pixel;
- ``rms``: the root mean square of the differences over all channels;
- ``pixels_differing`` and ``fraction_differing``: pixels where some channel
  differs by more than ``threshold`` (the ``--tolerance``), and their share;
- ``ssim``: the mean structural similarity of Wang, Bovik, Sheikh and
  Simoncelli (2004), 1 for identical images: an 11-tap gaussian window of
  sigma 1.5, K1 = 0.01, K2 = 0.03, L = 255, edges extended by mirroring,
  averaged over pixels and then channels.

Two images are *the same* when the fraction of differing pixels is at most
``max_fraction`` (default 0) and, where given, the RMS is at most
``max_rms`` and the SSIM at least ``min_ssim``.  Different sizes, a missing
file or one that is not a picture are errors, not differences.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from halftone.errors import HalftoneError

SSIM_SIGMA = 1.5
SSIM_RADIUS = 5            # 11 taps
SSIM_K1, SSIM_K2, SSIM_L = 0.01, 0.03, 255.0


class CompareError(HalftoneError):
    """A pair that cannot be compared: a missing or unreadable file, different sizes."""


@dataclass(frozen=True)
class Tolerance:
    """When two images count as the same (see the module docstring)."""

    threshold: float = 0.0             # levels a channel may differ by before its pixel counts as differing
    max_fraction: float = 0.0          # share of differing pixels allowed
    max_rms: Optional[float] = None
    min_ssim: Optional[float] = None

    def __post_init__(self):
        for name in ("threshold", "max_fraction", "max_rms", "min_ssim"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a number >= 0, got {v!r}")
        if self.max_fraction > 1 or (self.min_ssim is not None and self.min_ssim > 1):
            raise ValueError("max_fraction and min_ssim must be from 0 to 1")


@dataclass(frozen=True)
class Comparison:
    """The result of comparing image ``a`` with image ``b``."""

    a: str
    b: str
    width: int
    height: int
    channels: int
    max_abs_diff: float
    rms: float
    pixels_differing: int
    fraction_differing: float
    ssim: float
    tolerance: Tolerance = field(default_factory=Tolerance)
    diff: Optional[str] = None          # the difference picture written, if any

    @property
    def same(self) -> bool:
        t = self.tolerance
        return (self.fraction_differing <= t.max_fraction
                and (t.max_rms is None or self.rms <= t.max_rms)
                and (t.min_ssim is None or self.ssim >= t.min_ssim))

    @property
    def status(self) -> str:
        return "same" if self.same else "different"

    def to_json(self) -> dict:
        t = self.tolerance
        return {
            "a": self.a, "b": self.b, "status": self.status, "same": self.same,
            "width": self.width, "height": self.height, "channels": self.channels,
            "max_abs_diff": self.max_abs_diff, "rms": self.rms,
            "pixels_differing": self.pixels_differing, "fraction_differing": self.fraction_differing,
            "threshold": t.threshold, "ssim": self.ssim,
            "tolerance": {"threshold": t.threshold, "max_fraction": t.max_fraction,
                          "max_rms": t.max_rms, "min_ssim": t.min_ssim},
            "diff": self.diff,
        }

    def summary(self) -> str:
        """One line for people: the status, the pair and the metrics."""
        return (f"{self.status} {self.a} {self.b}: max diff {_num(self.max_abs_diff)}, "
                f"rms {_num(self.rms)}, {self.pixels_differing} pixels ({self.fraction_differing:.4%}) "
                f"over {_num(self.tolerance.threshold)}, ssim {self.ssim:.6f}")


def _num(v: float) -> str:
    return f"{v:.4g}"


# --- Reading -------------------------------------------------------------------

def load_image(path: str) -> tuple[np.ndarray, bool]:
    """A picture file as float64 (h, w, c) in 8-bit levels, c = 1 or 3 colour
    channels plus an alpha channel when ``has_alpha``; or CompareError."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            im.load()
            return _to_levels(im)
    except FileNotFoundError:
        raise CompareError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise CompareError(f"{path}: is a folder, not an image") from None
    except UnidentifiedImageError:
        raise CompareError(f"{path}: not an image file Pillow can read") from None
    except OSError as e:
        raise CompareError(f"{path}: cannot read: {e.strerror or e}") from None


def _to_levels(im) -> tuple[np.ndarray, bool]:
    mode = im.mode
    if mode == "P":
        im = im.convert("RGBA" if "transparency" in im.info else "RGB")
    elif mode == "1":
        im = im.convert("L")
    elif mode in ("I;16", "I;16B", "I;16L", "I;16N"):
        return np.asarray(im, dtype=np.float64)[:, :, None] / 257.0, False
    elif mode in ("I", "F"):
        return np.asarray(im, dtype=np.float64)[:, :, None], False
    elif mode not in ("L", "LA", "RGB", "RGBA"):
        im = im.convert("RGBA" if "A" in mode else "RGB")
    a = np.asarray(im, dtype=np.float64)
    if a.ndim == 2:
        a = a[:, :, None]
    return a, im.mode in ("LA", "RGBA")


def common_channels(a: np.ndarray, a_alpha: bool, b: np.ndarray, b_alpha: bool) -> tuple[np.ndarray, np.ndarray]:
    """Both images with the same channels: RGB if either is, alpha if either has it."""
    def split(x, alpha):
        return (x[:, :, :-1], x[:, :, -1:]) if alpha else (x, None)

    (ca, aa), (cb, ab) = split(a, a_alpha), split(b, b_alpha)
    if ca.shape[2] != cb.shape[2]:
        ca, cb = (np.repeat(c, 3, axis=2) if c.shape[2] == 1 else c for c in (ca, cb))
    if aa is not None or ab is not None:
        aa = aa if aa is not None else np.full(ca.shape[:2] + (1,), 255.0)
        ab = ab if ab is not None else np.full(cb.shape[:2] + (1,), 255.0)
        ca, cb = np.concatenate([ca, aa], axis=2), np.concatenate([cb, ab], axis=2)
    return ca, cb


# --- Metrics -------------------------------------------------------------------

def _gaussian_taps() -> np.ndarray:
    x = np.arange(-SSIM_RADIUS, SSIM_RADIUS + 1, dtype=np.float64)
    taps = np.exp(-(x * x) / (2 * SSIM_SIGMA ** 2))
    return taps / taps.sum()


def _blur(image: np.ndarray, taps: np.ndarray) -> np.ndarray:
    """Separable gaussian filter of (h, w, c), edges mirrored, taps summed in order."""
    r = len(taps) // 2
    out = image
    for axis in (0, 1):
        pad = [(0, 0)] * 3
        pad[axis] = (r, r)
        padded = np.pad(out, pad, mode="symmetric")
        n = out.shape[axis]
        acc = np.zeros_like(out)
        for k, w in enumerate(taps):
            acc += w * np.take(padded, np.arange(k, k + n), axis=axis)
        out = acc
    return out


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    """Mean SSIM of two (h, w, c) arrays in 8-bit levels (see the module docstring)."""
    if np.array_equal(a, b):
        return 1.0
    taps = _gaussian_taps()
    c1, c2 = (SSIM_K1 * SSIM_L) ** 2, (SSIM_K2 * SSIM_L) ** 2
    mu_a, mu_b = _blur(a, taps), _blur(b, taps)
    var_a = _blur(a * a, taps) - mu_a * mu_a
    var_b = _blur(b * b, taps) - mu_b * mu_b
    cov = _blur(a * b, taps) - mu_a * mu_b
    index = ((2 * mu_a * mu_b + c1) * (2 * cov + c2)) / ((mu_a * mu_a + mu_b * mu_b + c1) * (var_a + var_b + c2))
    return float(index.mean(axis=(0, 1)).mean())


def compare_arrays(a: np.ndarray, b: np.ndarray, tolerance: Optional[Tolerance] = None,
                   names: tuple[str, str] = ("a", "b")) -> Comparison:
    """Compare two images given as (h, w) or (h, w, c) arrays in 8-bit levels (any real dtype)."""
    tolerance = tolerance or Tolerance()
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    a = a[:, :, None] if a.ndim == 2 else a
    b = b[:, :, None] if b.ndim == 2 else b
    if a.shape[:2] != b.shape[:2]:
        raise CompareError(f"size mismatch: {names[0]} is {a.shape[1]}x{a.shape[0]} pixels, "
                           f"{names[1]} is {b.shape[1]}x{b.shape[0]}")
    if a.shape[2] != b.shape[2]:
        a, b = common_channels(a, a.shape[2] in (2, 4), b, b.shape[2] in (2, 4))
    diff = np.abs(a - b)
    h, w, c = a.shape
    pixels = h * w
    over = int(np.count_nonzero((diff > tolerance.threshold).any(axis=2))) if pixels else 0
    return Comparison(
        a=names[0], b=names[1], width=w, height=h, channels=c,
        max_abs_diff=float(diff.max()) if diff.size else 0.0,
        rms=float(np.sqrt(np.mean(diff * diff))) if diff.size else 0.0,
        pixels_differing=over, fraction_differing=over / pixels if pixels else 0.0,
        ssim=ssim(a, b) if diff.size else 1.0, tolerance=tolerance)


def difference_picture(a: np.ndarray, b: np.ndarray, threshold: float) -> np.ndarray:
    """An RGB uint8 picture of where a and b differ: the first image dimmed to
    dark gray, yellow where a pixel differs within the threshold, red where it
    differs beyond it (brighter for larger differences)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    a = a[:, :, None] if a.ndim == 2 else a
    b = b[:, :, None] if b.ndim == 2 else b
    if a.shape[2] != b.shape[2]:
        a, b = common_channels(a, a.shape[2] in (2, 4), b, b.shape[2] in (2, 4))
    d = np.abs(a - b).max(axis=2)
    colour = a[:, :, :3] if a.shape[2] >= 3 else a[:, :, :1]
    gray = colour.mean(axis=2)
    out = np.repeat((gray * 0.3)[:, :, None], 3, axis=2)
    within = (d > 0) & (d <= threshold)
    out[within] = (255.0, 200.0, 0.0)
    beyond = d > threshold
    if beyond.any():
        top = d[beyond].max()
        out[beyond, 0] = 128.0 + 127.0 * d[beyond] / top
        out[beyond, 1] = 0.0
        out[beyond, 2] = 0.0
    return np.rint(out).astype(np.uint8)


# --- Files and folders ---------------------------------------------------------

def compare_files(a: str, b: str, tolerance: Optional[Tolerance] = None,
                  diff: Optional[str] = None) -> Comparison:
    """Compare two picture files; write the difference picture to ``diff`` if given.

    Raises CompareError for a missing or unreadable file or different sizes.
    """
    from halftone.image import encode_png, write_atomic

    tolerance = tolerance or Tolerance()
    (ia, alpha_a), (ib, alpha_b) = load_image(a), load_image(b)
    if ia.shape[:2] != ib.shape[:2]:
        raise CompareError(f"size mismatch: {a} is {ia.shape[1]}x{ia.shape[0]} pixels, "
                           f"{b} is {ib.shape[1]}x{ib.shape[0]}")
    ia, ib = common_channels(ia, alpha_a, ib, alpha_b)
    result = compare_arrays(ia, ib, tolerance, names=(a, b))
    if diff is not None:
        try:
            write_atomic(diff, encode_png(difference_picture(ia, ib, tolerance.threshold)))
        except OSError as e:
            raise CompareError(f"cannot write the difference picture {diff}: {e.strerror or e}") from None
        result = dataclasses.replace(result, diff=diff)
    return result


@dataclass(frozen=True)
class PairError:
    """A pair of a folder comparison that could not be compared."""

    a: str
    b: str
    error: str
    status: str = "error"

    def to_json(self) -> dict:
        return {"a": self.a, "b": self.b, "status": "error", "same": False, "error": self.error}


def is_image_name(name: str) -> bool:
    return name.lower().endswith(".png")


def pair_paths(a: str, b: str) -> list[tuple[str, str]]:
    """The pairs to compare for two paths: two files; a file and a folder
    (the folder's file of the same name); or two folders (their .png files by
    name, sorted; a name in only one of them pairs with a missing file)."""
    a_dir, b_dir = os.path.isdir(a), os.path.isdir(b)
    if a_dir and b_dir:
        names = sorted({n for d in (a, b) for n in os.listdir(d)
                        if is_image_name(n) and os.path.isfile(os.path.join(d, n))})
        return [(os.path.join(a, n), os.path.join(b, n)) for n in names]
    if a_dir:
        raise CompareError(f"{a} is a folder but {b} is not: compare two files, a file with a folder, "
                           "or two folders")
    if b_dir:
        return [(a, os.path.join(b, os.path.basename(a)))]
    return [(a, b)]


def compare_paths(a: str, b: str, tolerance: Optional[Tolerance] = None,
                  diff: Optional[str] = None) -> list:
    """Compare every pair of ``pair_paths(a, b)``: a Comparison or PairError each.

    With several pairs, ``diff`` is a folder and gets one picture per pair
    that could be compared, named as the pair's files.
    """
    pairs = pair_paths(a, b)
    several = os.path.isdir(a)
    if several and diff is not None:
        try:
            os.makedirs(diff, exist_ok=True)
        except OSError as e:
            raise CompareError(f"cannot make the folder {diff}: {e.strerror or e}") from None
    results = []
    for pa, pb in pairs:
        target = None
        if diff is not None:
            target = os.path.join(diff, os.path.basename(pa)) if several else diff
        try:
            results.append(compare_files(pa, pb, tolerance, target))
        except CompareError as e:
            results.append(PairError(a=pa, b=pb, error=str(e)))
    return results


EXIT_SAME, EXIT_DIFFERENT, EXIT_ERROR = 0, 1, 2


def exit_code(results: list) -> int:
    """0 when every pair is the same within the tolerance, 2 when any pair is
    an error, else 1."""
    if any(isinstance(r, PairError) for r in results) or not results:
        return EXIT_ERROR
    return EXIT_SAME if all(r.same for r in results) else EXIT_DIFFERENT

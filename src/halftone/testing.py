"""A pytest plugin for golden-image tests of renders (registered as ``pytest11``).

In a project's tests::

    from halftone.render import render
    from halftone.scene import load_scene

    def test_cubes(golden):
        result = render(load_scene("scenes/cubes.json"))
        golden.check(result, "golden/cubes.png")             # exact
        golden.check(result, "golden/cubes.png", tolerance=2, max_fraction=0.001)

A golden path is relative to the test file's folder.  When the render
differs, the test fails with the metrics, and the new image and a picture of
the differences are written (to the test's ``tmp_path``, or under
``--golden-output DIR``), with their paths in the message.  ``pytest
--update-golden`` writes the renders as the new golden images instead (only
those that differ, or are missing) and lists them at the end of the run.

Without the fixture: ``assert_matches_golden(actual, path, ...)``.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Optional, Union

import pytest

_UPDATED = pytest.StashKey[list]()


def pytest_addoption(parser):
    group = parser.getgroup("halftone", "halftone golden images")
    group.addoption("--update-golden", action="store_true", default=False,
                    help="Write the renders as the golden images instead of comparing with them.")
    group.addoption("--golden-output", metavar="DIR", default=None,
                    help="Where a failing golden check writes the new image and the diff "
                         "(default: the test's tmp_path).")


def pytest_configure(config):
    config.stash[_UPDATED] = []


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    updated = config.stash.get(_UPDATED, [])
    if updated:
        terminalreporter.section("halftone golden images updated")
        for path in updated:
            terminalreporter.line(str(path))


class GoldenMismatch(AssertionError):
    """A render that does not match its golden image (an AssertionError, so pytest shows it as a failure)."""


def _pixels_and_png(actual) -> tuple:
    """(uint8 pixels (h, w) or (h, w, c), PNG bytes) of what a test produced."""
    import numpy as np

    from halftone.image import encode_png, to_uint8
    from halftone.render import RenderResult

    if isinstance(actual, RenderResult):
        actual = actual.image
    if isinstance(actual, (str, os.PathLike)):
        actual = Path(actual).read_bytes()
    if isinstance(actual, (bytes, bytearray)):
        import io

        from PIL import Image

        with Image.open(io.BytesIO(actual)) as im:
            return np.asarray(im), bytes(actual)
    array = np.asarray(actual)
    if array.dtype != np.uint8:
        if not np.issubdtype(array.dtype, np.floating):
            raise TypeError(f"expected a RenderResult, PNG bytes or path, a uint8 array or a float "
                            f"array in [0, 1], got an array of {array.dtype}")
        array = to_uint8(array)
    return array, encode_png(array)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_")[:120] or "test"


def assert_matches_golden(actual, golden: Union[str, os.PathLike], *, tolerance: float = 0.0,
                          max_fraction: float = 0.0, max_rms: Optional[float] = None,
                          min_ssim: Optional[float] = None, update: bool = False,
                          output_dir: Union[str, os.PathLike, None] = None):
    """Check ``actual`` (a RenderResult, a float image in [0, 1], uint8 pixels,
    PNG bytes or a PNG path) against the golden PNG at ``golden``.

    Returns the Comparison (None when the golden file was written).  On a
    mismatch raises GoldenMismatch after writing ``NAME.new.png`` and
    ``NAME.diff.png`` into ``output_dir`` (default: beside the golden file).
    With ``update``, writes the golden file when it is missing or differs.
    """
    from halftone.compare import (CompareError, Tolerance, common_channels, compare_arrays,
                                  difference_picture, load_image)
    from halftone.image import encode_png, write_atomic

    golden = Path(golden)
    pixels, png = _pixels_and_png(actual)
    tol = Tolerance(threshold=tolerance, max_fraction=max_fraction, max_rms=max_rms, min_ssim=min_ssim)
    out_dir = Path(output_dir) if output_dir is not None else golden.parent

    def write_golden():
        golden.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(str(golden), png)

    def keep_new() -> Path:
        out_dir.mkdir(parents=True, exist_ok=True)
        new = out_dir / f"{golden.stem}.new.png"
        write_atomic(str(new), png)
        return new

    if not golden.exists():
        if update:
            write_golden()
            return None
        new = keep_new()
        raise GoldenMismatch(f"golden image {golden} does not exist; the render is at {new}; "
                             "run pytest --update-golden to create it")
    try:
        want, want_alpha = load_image(str(golden))
        got = pixels.astype("float64")
        got = got[:, :, None] if got.ndim == 2 else got
        want, got = common_channels(want, want_alpha, got, got.shape[2] in (2, 4))
        result = compare_arrays(want, got, tol, names=(str(golden), "the render"))
    except CompareError as e:
        if update:
            write_golden()
            return None
        new = keep_new()
        raise GoldenMismatch(f"{e}; the render is at {new}; run pytest --update-golden to replace "
                             "the golden image if the change is intended") from None
    if result.same and not (update and result.max_abs_diff > 0):
        return result
    if update:
        write_golden()
        return None
    new = keep_new()
    diff = out_dir / f"{golden.stem}.diff.png"
    write_atomic(str(diff), encode_png(difference_picture(want, got, tol.threshold)))
    raise GoldenMismatch(
        f"the render differs from the golden image {golden}: max diff {result.max_abs_diff:g}, "
        f"rms {result.rms:.4g}, {result.pixels_differing} pixels ({result.fraction_differing:.4%}) "
        f"over {tol.threshold:g}, ssim {result.ssim:.6f}; new image: {new}; diff: {diff}; "
        "run pytest --update-golden if the change is intended")


class Golden:
    """The ``golden`` fixture: ``golden.check(actual, path, **tolerance)``."""

    def __init__(self, base: Path, update: bool, output_dir: Path, updated: list):
        self.base = base
        self.update = update
        self.output_dir = output_dir
        self._updated = updated

    def path(self, golden) -> Path:
        golden = Path(golden)
        return golden if golden.is_absolute() else self.base / golden

    def check(self, actual, golden, *, tolerance: float = 0.0, max_fraction: float = 0.0,
              max_rms: Optional[float] = None, min_ssim: Optional[float] = None):
        """Assert that ``actual`` matches the golden PNG (see ``assert_matches_golden``)."""
        __tracebackhide__ = True
        path = self.path(golden)
        before = path.read_bytes() if self.update and path.exists() else None
        result = assert_matches_golden(actual, path, tolerance=tolerance, max_fraction=max_fraction,
                                       max_rms=max_rms, min_ssim=min_ssim, update=self.update,
                                       output_dir=self.output_dir)
        if self.update and (before is None or path.read_bytes() != before):
            self._updated.append(path)
        return result


@pytest.fixture
def golden(request, tmp_path) -> Golden:
    """Compare renders with golden images; see halftone.testing."""
    config = request.config
    output = config.getoption("--golden-output")
    out_dir = Path(output) / _safe(request.node.nodeid) if output else tmp_path
    return Golden(base=Path(request.path).parent, update=config.getoption("--update-golden"),
                  output_dir=out_dir, updated=config.stash[_UPDATED])

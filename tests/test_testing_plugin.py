"""src/halftone/testing.py: the `golden` fixture and --update-golden, run in inner pytest sessions."""
import numpy as np
import pytest
from PIL import Image

from halftone.render import render
from halftone.scene import parse_scene
from halftone.testing import GoldenMismatch, assert_matches_golden

pytest_plugins = ["pytester"]

INNER = '''
import numpy as np

def picture(change=0):
    a = np.zeros((20, 30), np.uint8)
    a[5:15, 5:25] = 200
    a[0, 0] += change
    return a

def test_exact(golden):
    golden.check(picture(), "golden/pic.png")

def test_within_tolerance(golden):
    golden.check(picture(change=3), "golden/pic.png", tolerance=3)

def test_changed(golden):
    golden.check(picture(change=40), "golden/pic.png")
'''


def golden_pixels(pytester):
    return np.asarray(Image.open(pytester.path / "golden" / "pic.png"))


def test_update_then_check_then_fail_with_files(pytester):
    pytester.makepyfile(test_inner=INNER)
    # No golden files yet: every check fails and says how to make them.
    r = pytester.runpytest("-q", "-k", "exact")
    r.assert_outcomes(failed=1)
    r.stdout.fnmatch_lines(["*golden image *pic.png does not exist; the render is at *pic.new.png; "
                            "run pytest --update-golden to create it*"])

    r = pytester.runpytest("-q", "-k", "exact", "--update-golden")
    r.assert_outcomes(passed=1)
    r.stdout.fnmatch_lines(["*halftone golden images updated*", "*golden/pic.png"])
    assert golden_pixels(pytester)[10, 10] == 200

    out = pytester.path / "artifacts"
    r = pytester.runpytest("-q", f"--golden-output={out}")
    r.assert_outcomes(passed=2, failed=1)
    r.stdout.fnmatch_lines(["*the render differs from the golden image *pic.png: max diff 40, rms *, "
                            "1 pixels (0.1667%) over 0, ssim *; new image: *pic.new.png; diff: *pic.diff.png; "
                            "run pytest --update-golden if the change is intended*"])
    written = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.png"))
    assert written == ["test_inner.py_test_changed/pic.diff.png", "test_inner.py_test_changed/pic.new.png"]
    diff = np.asarray(Image.open(out / "test_inner.py_test_changed" / "pic.diff.png"))
    assert diff[0, 0].tolist() == [255, 0, 0]

    # Updating takes the changed picture; an unchanged golden file is not rewritten.
    r = pytester.runpytest("-q", "-k", "changed", "--update-golden")
    r.assert_outcomes(passed=1)
    assert golden_pixels(pytester)[0, 0] == 40
    r = pytester.runpytest("-q", "-k", "changed", "--update-golden")
    r.assert_outcomes(passed=1)
    assert "halftone golden images updated" not in r.stdout.str()


def test_plugin_is_registered_by_entry_point(pytester):
    r = pytester.runpytest("--help")
    r.stdout.fnmatch_lines(["*--update-golden*", "*--golden-output=DIR*"])


def test_size_change_fails_plainly(tmp_path):
    golden = tmp_path / "g.png"
    Image.fromarray(np.zeros((4, 4), np.uint8)).save(golden)
    with pytest.raises(GoldenMismatch, match=r"size mismatch: .*g.png is 4x4 pixels, the render is 5x4"):
        assert_matches_golden(np.zeros((4, 5), np.uint8), golden, output_dir=tmp_path / "out")
    assert (tmp_path / "out" / "g.new.png").exists()


def test_accepts_render_results_png_bytes_and_paths(tmp_path):
    scene = parse_scene({"width": 16, "height": 12, "polygons": [
        {"vertices": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]], "color": [0.9, 0.2, 0.1]}]})
    result = render(scene)
    golden = tmp_path / "tri.png"
    assert assert_matches_golden(result, golden, update=True) is None   # written
    png = golden.read_bytes()
    assert assert_matches_golden(result, golden).same
    assert assert_matches_golden(result.image, golden).same
    assert assert_matches_golden(png, golden).same
    assert assert_matches_golden(golden, golden).same
    with pytest.raises(TypeError):
        assert_matches_golden(np.zeros((12, 16), np.int64), golden)

"""src/halftone/compare.py and `halftone compare`: metrics, tolerances, the diff picture, JSON, exit codes."""
import json

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from halftone.cli import main
from halftone.compare import (CompareError, Tolerance, compare_arrays, compare_files, difference_picture,
                              load_image, ssim)


def save(path, pixels, mode=None):
    Image.fromarray(np.asarray(pixels, dtype=np.uint8), mode=mode).save(path)
    return path


def ramp(h=32, w=48):
    y, x = np.mgrid[0:h, 0:w]
    return ((x * 5 + y * 3) % 256).astype(np.uint8)


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


# --- Metrics -------------------------------------------------------------------

def test_identical_images_are_the_same_with_zero_metrics():
    a = ramp()
    r = compare_arrays(a, a.copy())
    assert (r.max_abs_diff, r.rms, r.pixels_differing, r.fraction_differing, r.ssim) == (0, 0, 0, 0, 1.0)
    assert r.same and r.status == "same"


def test_metrics_by_hand():
    a = np.zeros((10, 10), np.uint8)
    b = a.copy()
    b[0, 0] = 10
    b[5, 5:8] = 2
    r = compare_arrays(a, b)
    assert r.max_abs_diff == 10
    assert r.rms == pytest.approx(np.sqrt((100 + 3 * 4) / 100))
    assert r.pixels_differing == 4 and r.fraction_differing == 0.04
    assert not r.same
    # Differences of 2 are within a tolerance of 2; the 10 is not.
    r = compare_arrays(a, b, Tolerance(threshold=2))
    assert r.pixels_differing == 1 and not r.same
    assert compare_arrays(a, b, Tolerance(threshold=2, max_fraction=0.01)).same
    assert compare_arrays(a, b, Tolerance(threshold=10)).same
    assert not compare_arrays(a, b, Tolerance(threshold=10, max_rms=0.5)).same
    assert not compare_arrays(a, b, Tolerance(threshold=10, min_ssim=0.999)).same


def test_a_pixel_differs_when_any_channel_does():
    a = np.zeros((4, 4, 3), np.uint8)
    b = a.copy()
    b[1, 1, 2] = 7
    r = compare_arrays(a, b)
    assert r.pixels_differing == 1 and r.fraction_differing == 1 / 16 and r.channels == 3


def test_ssim_properties():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, (40, 50)).astype(float)[:, :, None]
    assert ssim(a, a) == 1.0
    slight = np.clip(a + rng.normal(0, 2, a.shape), 0, 255)
    heavy = np.clip(a + rng.normal(0, 40, a.shape), 0, 255)
    s_slight, s_heavy = ssim(a, slight), ssim(a, heavy)
    assert 0.9 < s_slight < 1.0
    assert s_heavy < s_slight
    assert ssim(a, slight) == pytest.approx(ssim(slight, a))      # symmetric
    # A uniform shift changes only the luminance term: SSIM stays high, while
    # a change of structure with the same mean does not.
    assert ssim(a, np.clip(a + 5, 0, 255)) > s_heavy


def test_ssim_of_a_constant_pair_has_a_closed_form():
    # Constant images: every window has zero variance, so SSIM is the luminance term.
    a = np.full((12, 12, 1), 100.0)
    b = np.full((12, 12, 1), 120.0)
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    expect = (2 * 100 * 120 + c1) / (100 ** 2 + 120 ** 2 + c1) * (c2 / c2)
    assert ssim(a, b) == pytest.approx(expect, rel=1e-12)


def test_tiny_images_compare():
    assert compare_arrays(np.zeros((1, 1)), np.full((1, 1), 3)).max_abs_diff == 3


def test_size_mismatch_is_an_error():
    with pytest.raises(CompareError, match="size mismatch: a is 4x3 pixels, b is 3x4"):
        compare_arrays(np.zeros((3, 4)), np.zeros((4, 3)))


def test_gray_against_rgb_compares_what_is_shown(tmp_path):
    g = ramp()
    a = save(tmp_path / "g.png", g)
    b = save(tmp_path / "rgb.png", np.repeat(g[:, :, None], 3, axis=2))
    r = compare_files(str(a), str(b))
    assert r.same and r.channels == 3
    rgba = np.concatenate([np.repeat(g[:, :, None], 3, axis=2), np.full(g.shape + (1,), 255, np.uint8)], axis=2)
    c = save(tmp_path / "rgba.png", rgba)
    assert compare_files(str(a), str(c)).same


def test_sixteen_bit_images_are_scaled_to_8_bit_levels(tmp_path):
    p = tmp_path / "16.png"
    Image.fromarray(np.full((4, 4), 257 * 200, dtype=np.uint16)).save(p)
    pixels, alpha = load_image(str(p))
    assert pixels.shape == (4, 4, 1) and not alpha and (pixels == 200).all()


def test_difference_picture():
    a = np.full((4, 4), 100, np.uint8)
    b = a.copy()
    b[0, 0] = 110   # beyond a tolerance of 3
    b[3, 3] = 102   # within it
    d = difference_picture(a, b, 3)
    assert d.dtype == np.uint8 and d.shape == (4, 4, 3)
    assert d[0, 0].tolist() == [255, 0, 0]
    assert d[3, 3].tolist() == [255, 200, 0]
    assert d[1, 1].tolist() == [30, 30, 30]    # the first image, dimmed


@pytest.mark.parametrize("kwargs", [{"threshold": -1}, {"max_fraction": 2}, {"min_ssim": float("nan")}])
def test_bad_tolerances(kwargs):
    with pytest.raises(ValueError):
        Tolerance(**kwargs)


# --- The command ---------------------------------------------------------------

@pytest.fixture
def pair(tmp_path):
    a = ramp()
    b = a.copy()
    b[3, 4] = 255 - b[3, 4]
    b[10:12, 10] += 1
    return save(tmp_path / "a.png", a), save(tmp_path / "b.png", b)


def test_same_files_exit_0(pair, tmp_path):
    r = run("compare", pair[0], pair[0])
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith(f"same {pair[0]} {pair[0]}: max diff 0, rms 0, 0 pixels")


def test_different_files_exit_1_and_tolerances(pair):
    a, b = pair
    r = run("compare", a, b)
    assert r.exit_code == 1 and r.stdout.startswith("different ") and "3 pixels" in r.stdout
    assert run("compare", a, b, "--tolerance", 1).exit_code == 1               # one pixel is far off
    assert run("compare", a, b, "--tolerance", 1, "--max-fraction", 0.001).exit_code == 0  # 1 of 1536
    assert run("compare", a, b, "--tolerance", 255).exit_code == 0
    assert run("compare", a, b, "--tolerance", 255, "--min-ssim", 0.9999).exit_code == 1
    assert run("compare", a, b, "--tolerance", 255, "--max-rms", 0.1).exit_code == 1


def test_json_report(pair):
    a, b = pair
    r = run("compare", a, b, "--json", "--tolerance", 1)
    assert r.exit_code == 1
    doc = json.loads(r.stdout)
    assert doc["status"] == "different" and doc["same"] is False
    assert doc["max_abs_diff"] > 100 and doc["pixels_differing"] == 1 and doc["threshold"] == 1
    assert doc["fraction_differing"] == pytest.approx(1 / (32 * 48))
    assert 0 < doc["ssim"] < 1 and doc["rms"] > 0
    assert (doc["width"], doc["height"]) == (48, 32)
    assert set(doc) >= {"a", "b", "tolerance", "diff"}


def test_diff_picture_is_written(pair, tmp_path):
    a, b = pair
    out = tmp_path / "d.png"
    r = run("compare", a, b, "--diff", out, "--json")
    assert r.exit_code == 1 and json.loads(r.stdout)["diff"] == str(out)
    d = np.asarray(Image.open(out))
    assert d.shape == (32, 48, 3)
    assert d[3, 4].tolist() == [255, 0, 0]
    assert (d[0, 0] == d[0, 0, 0]).all()   # gray where nothing differs


@pytest.mark.parametrize("make,expect", [
    (lambda d, a: (d / "missing.png", a), "missing.png: no such file"),
    (lambda d, a: (a, save(d / "small.png", np.zeros((5, 6), np.uint8))),
     "size mismatch: {a} is 48x32 pixels, {d}/small.png is 6x5"),
    (lambda d, a: ((d / "text.png").write_text("hello") and d / "text.png", a), "not an image file"),
])
def test_errors_exit_2_one_line(pair, tmp_path, make, expect):
    x, y = make(tmp_path, pair[0])
    r = run("compare", x, y)
    assert r.exit_code == 2, r.output
    assert r.stderr.startswith("halftone: error: ")
    assert expect.format(a=pair[0], d=tmp_path) in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.output
    r = run("compare", x, y, "--json")
    assert r.exit_code == 2 and json.loads(r.stdout)["status"] == "error"


def test_bad_option_is_exit_2(pair):
    assert run("compare", *pair, "--tolerance", -1).exit_code == 2


def test_folder_against_folder(tmp_path):
    golden, out, diffs = tmp_path / "golden", tmp_path / "out", tmp_path / "diffs"
    golden.mkdir()
    out.mkdir()
    for name in ("a", "b", "c"):
        save(golden / f"{name}.png", ramp())
    save(out / "a.png", ramp())
    changed = ramp()
    changed[0, 0] += 9
    save(out / "b.png", changed)
    save(out / "c.png", ramp())
    (out / "notes.txt").write_text("not an image")

    r = run("compare", golden, out)
    assert r.exit_code == 1
    lines = r.stdout.splitlines()
    assert lines[0].startswith(f"same {golden}/a.png {out}/a.png")
    assert lines[1].startswith(f"different {golden}/b.png {out}/b.png: max diff 9")
    assert lines[-1] == "2 same, 1 different, 0 errors; 3 pairs"

    r = run("compare", golden, out, "--tolerance", 9, "--diff", diffs)
    assert r.exit_code == 0
    assert sorted(p.name for p in diffs.iterdir()) == ["a.png", "b.png", "c.png"]

    (out / "c.png").unlink()
    save(out / "extra.png", ramp())
    r = run("compare", golden, out, "--json")
    assert r.exit_code == 2
    doc = json.loads(r.stdout)
    assert (doc["same"], doc["different"], doc["error"]) == (1, 1, 2)
    assert [p["status"] for p in doc["pairs"]] == ["same", "different", "error", "error"]
    assert "c.png: no such file" in doc["pairs"][2]["error"]
    assert "extra.png: no such file" in doc["pairs"][3]["error"]
    assert len(r.stderr.strip().splitlines()) == 2


def test_file_against_folder_takes_the_same_name(tmp_path):
    (tmp_path / "g").mkdir()
    a = save(tmp_path / "x.png", ramp())
    save(tmp_path / "g" / "x.png", ramp())
    r = run("compare", a, tmp_path / "g")
    assert r.exit_code == 0 and f"{tmp_path}/g/x.png" in r.stdout
    r = run("compare", tmp_path / "g", a)
    assert r.exit_code == 2 and "is a folder but" in r.stderr


def test_empty_folders_are_an_error(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    r = run("compare", tmp_path / "a", tmp_path / "b")
    assert r.exit_code == 2 and "no .png files" in r.stderr

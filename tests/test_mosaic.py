"""--mosaic: the display file's squares drawn over the picture (the paper's Figures 1a, 1b)."""
import json

import numpy as np
from click.testing import CliRunner
from PIL import Image

from halftone.cli import main
from halftone.mosaic import LINE, mosaic_picture
from halftone.render import RenderOptions, render
from halftone.scene import parse_scene

SCENE = {"width": 64, "height": 64, "camera": {"projection": "orthographic", "scale": 1},
         "polygons": [{"vertices": [[-0.6, -0.7, 0], [0.7, -0.5, 0], [0.1, 0.8, 0]]}]}


def test_outlines_follow_the_records():
    result = render(parse_scene(SCENE), RenderOptions(method="quad"))
    picture = mosaic_picture(result.display_file, result.image)
    assert picture.shape == (64, 64, 3) and picture.dtype == np.uint8
    outline = (picture == LINE).all(axis=2)
    # every pixel-size record is drawn solid, and a large empty corner square is not
    e = result.display_file.entries
    for x, y, w, h, _ in e[(e[:, 2] == 1)]:
        assert outline[y, x]
    big = e[np.argmax(e[:, 2])]
    x, y, w, h, _ = big
    assert not outline[y + h // 2, x + w // 2]


def test_edge_method_draws_fewer_squares(tmp_path):
    p = tmp_path / "s.json"
    p.write_text(json.dumps(SCENE))
    counts = {}
    for method in ("quad", "edge"):
        m = tmp_path / f"{method}.png"
        r = CliRunner().invoke(main, ["render", str(p), "-o", str(tmp_path / "o.png"), "--method", method,
                                      "--mosaic", str(m)])
        assert r.exit_code == 0, r.output
        counts[method] = int((np.asarray(Image.open(m)) == LINE).all(axis=2).sum())
    assert counts["edge"] < counts["quad"]


def test_mosaic_takes_one_scene(tmp_path):
    p = tmp_path / "s.json"
    p.write_text(json.dumps(SCENE))
    r = CliRunner().invoke(main, ["render", str(p), str(p), "-o", str(tmp_path) + "/", "--mosaic",
                                  str(tmp_path / "m.png")])
    assert r.exit_code == 2 and "--mosaic takes one scene" in r.stderr

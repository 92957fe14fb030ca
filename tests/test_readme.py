"""The README's command-line examples, run as written, in order, in a scratch folder.

``sh`` blocks of the section "The command line" run in bash and must exit 0;
a ``python`` block whose first line names a ``test_*.py`` file is written to
that file (the following ``sh`` block runs it with pytest), and any other
``python`` block is run as a script.  The folder holds a copy of ``scenes/``
and their renders as ``golden/`` (made here, so that these examples test the
commands, not whether tests/golden/ is up to date: test_golden.py does that).
"""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from halftone.scene import parse_scene

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
FENCE = re.compile(r"^```(\w*)\n(.*?)^```$", re.S | re.M)


def section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start:end if end > 0 else None]


def blocks(text: str):
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(text)]


CLI = blocks(section("The command line"))


def test_the_section_has_the_examples_the_issue_asks_for():
    code = "\n".join(body for lang, body in CLI if lang == "sh")
    for needle in ["halftone render scenes/*.json -o out/", "--manifest -", "--jobs", "--keep-going",
                   "halftone render - -o -", "halftone compare", "--tolerance", "--diff", "--json",
                   "--scheduler tcp://", "--scheduler local", "for png in", "pytest"]:
        assert needle in code, needle
    assert any(lang == "python" and body.startswith("# test_") for lang, body in CLI)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.timeout(600)
def test_command_line_examples_run(tmp_path):
    work = tmp_path / "work"
    shutil.copytree(ROOT / "scenes", work / "scenes")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    subprocess.run([sys.executable, "-m", "halftone", "render", *sorted(map(str, (work / "scenes").glob("*.json"))),
                    "-o", str(work / "golden"), "--jobs", "1"], check=True, capture_output=True, timeout=300)
    port = str(free_port())
    ran = 0
    for lang, body in CLI:
        if lang == "python":
            first = body.splitlines()[0]
            if re.fullmatch(r"# test_\w+\.py", first):
                (work / first[2:]).write_text(body)
                continue
            proc = subprocess.run([sys.executable, "-c", body], cwd=work, env=env,
                                  capture_output=True, text=True, timeout=300)
        elif lang == "sh":
            proc = subprocess.Popen(["bash", "-e", "-c", body.replace("8786", port)], cwd=work, env=env,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
            try:
                out, err = proc.communicate(timeout=300)
            finally:
                try:  # nothing an example started outlives it
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            proc = subprocess.CompletedProcess(body, proc.returncode, out, err)
        else:
            continue
        assert proc.returncode == 0, f"README example failed:\n{body}\n--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
        ran += 1
    assert ran >= 7

    # What the examples left behind is what they say they make.
    scenes = sorted(p.stem for p in (work / "scenes").glob("*.json"))
    assert sorted(p.stem for p in (work / "out").glob("*.png")) == scenes
    assert (work / "cubes.png").read_bytes() == (work / "out" / "cubes.png").read_bytes()
    assert json.loads((work / "report.json").read_text())["status"] == "same"
    assert json.loads((work / "stats.json").read_text())["width"] == 160
    assert sorted(p.name for p in (work / "stats").glob("*.json")) == ["cubes.json", "floor.json"]
    assert sorted(p.stem for p in (work / "diffs").glob("*.png")) == scenes


def test_scene_format_examples_parse():
    for lang, body in blocks(section("Scene files")):
        if lang != "json":
            continue
        text = body.strip()
        if text.startswith('{"width"') or "\n" in text and text.startswith("{\n"):
            parse_scene(json.loads(text), "README")
        else:  # one polygon a line
            polygons = [json.loads(line) for line in text.splitlines()]
            assert parse_scene({"polygons": polygons}, "README").n_polygons == len(polygons)

"""The command line: parse arguments into options, call the library, write files.

Exit codes: 0 success, 1 an internal failure, 2 bad input (a scene file, an
option, an output path); every error is one line on standard error.
"""
from __future__ import annotations

import io
import json
import sys
import time

import click
import numpy as np

from halftone import __version__
from halftone.errors import HalftoneError
from halftone.image import encode_png, to_uint8, write_atomic
from halftone.render import RenderOptions, render
from halftone.scene import load_scene

EXIT_BAD_INPUT = 2


class BadInput(click.ClickException):
    """A one-line error about the user's input; exit code 2."""

    exit_code = EXIT_BAD_INPUT

    def show(self, file=None):
        click.echo(f"halftone: error: {self.format_message()}", err=True)


def _write(path: str, data: bytes, what: str) -> None:
    try:
        write_atomic(path, data)
    except OSError as e:
        raise BadInput(f"cannot write {what} {path}: {e.strerror or e}") from None


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="halftone")
def main():
    """halftone: shaded pictures of planar polygons in 3-space, hidden surfaces
    removed by Warnock's area subdivision (1969).

    \b
    Examples:
      halftone render scenes/cubes.json -o cubes.png
      halftone render scenes/cubes.json -o cubes.png --ids cubes-ids.npy --stats -
      halftone render scenes/cubes.json -o big.png --width 2048 --height 2048
    """


@main.command("render")
@click.argument("scene", type=click.Path(dir_okay=False, allow_dash=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="PNG file to write (8-bit gray when every colour is gray, else RGB).")
@click.option("--ids", "ids_path", type=click.Path(dir_okay=False),
              help="Also write the visible-polygon map: int32 (height, width) .npy, -1 for none.")
@click.option("--width", type=click.IntRange(min=1), help="Image width in pixels (overrides the scene).")
@click.option("--height", type=click.IntRange(min=1), help="Image height in pixels (overrides the scene).")
@click.option("--stats", "stats_path", type=click.Path(dir_okay=False, allow_dash=True),
              help="Write phase times and subdivision counts as JSON ('-': standard error).")
def render_command(scene, output, ids_path, width, height, stats_path):
    """Render SCENE (a JSON scene file) to a PNG.

    \b
    Examples:
      halftone render scenes/cubes.json -o cubes.png
      halftone render scene.json -o out.png --ids ids.npy --stats stats.json
    """
    try:
        t0 = time.perf_counter()
        if scene == "-":
            parsed = load_scene("<stdin>", text=sys.stdin.read())
        else:
            parsed = load_scene(scene)
        parse_s = time.perf_counter() - t0
        options = RenderOptions(width=width, height=height)
        result = render(parsed, options)
    except HalftoneError as e:
        raise BadInput(str(e)) from None
    except ValueError as e:  # options the scene cannot take (e.g. a size over the limit)
        raise BadInput(str(e)) from None

    t0 = time.perf_counter()
    png = encode_png(to_uint8(result.image))
    if ids_path:
        buffer = io.BytesIO()
        np.save(buffer, result.ids)
        _write(ids_path, buffer.getvalue(), "ids file")
    _write(output, png, "image")
    encode_s = time.perf_counter() - t0

    if stats_path:
        stats = dict(result.stats)
        stats["time_s"] = {"parse": parse_s, **stats["time_s"], "encode": encode_s}
        text = json.dumps(stats, indent=2) + "\n"
        if stats_path == "-":
            click.echo(text, err=True, nl=False)
        else:
            _write(stats_path, text.encode(), "stats file")


@main.command("bench", add_help_option=False,
              context_settings={"ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def bench_command(args):
    """Run the benchmark suite (same as `make bench`; `halftone bench --help` for options)."""
    from halftone.bench import main as bench_main

    sys.exit(bench_main(list(args)))


if __name__ == "__main__":  # pragma: no cover
    main()

"""The command line: parse arguments into options, call the library, write files.

Exit codes: 0 success, 1 an internal failure, 2 bad input (a scene file, an
option, an output path); every error is one line on standard error.
"""
from __future__ import annotations

import json
import os
import sys

import click

from halftone.render import DEFAULT_METHOD, RenderOptions

EXIT_BAD_INPUT = 2


class BadInput(click.ClickException):
    """A one-line error about the user's input; exit code 2."""

    exit_code = EXIT_BAD_INPUT

    def show(self, file=None):
        click.echo(f"halftone: error: {self.format_message()}", err=True)


def _threads_option(value: str):
    """--threads as RenderOptions.threads: None (automatic) or 1..64."""
    if value == "auto":
        return None
    try:
        threads = int(value)
    except ValueError:
        threads = 0
    if not 1 <= threads <= 64:
        raise BadInput(f"--threads: expected a number from 1 to 64 or 'auto', got {value!r}")
    return threads


def _aa_option(value: str):
    """--aa as RenderOptions.aa: 0..8 or "exact"; a clear error otherwise."""
    from halftone.kernel import aa_value

    try:
        aa_value(value)
    except ValueError as e:
        raise BadInput(str(e)) from None
    return value if value == "exact" else int(value)


def _print_version(ctx: click.Context, param, value) -> None:
    """--version, as click's own option prints it, with the version looked up
    only when asked (see halftone.__getattr__)."""
    if not value or ctx.resilient_parsing:
        return
    import halftone

    click.echo(f"halftone, version {halftone.__version__}")
    ctx.exit()


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True, callback=_print_version,
              help="Show the version and exit.")
def main():
    """halftone: shaded pictures of planar polygons in 3-space, hidden surfaces
    removed by Warnock's area subdivision (1969).

    \b
    Examples:
      halftone render scenes/cubes.json -o cubes.png
      halftone render scenes/cubes.json -o cubes.png --ids cubes-ids.npy --stats -
      halftone render scenes/cubes.json -o big.png --width 2048 --height 2048
      halftone render scenes/*.json -o out/ --keep-going
      halftone compare golden/ out/ --tolerance 1 --diff diffs/
    """
    from halftone.kernel import keep_freed_memory

    keep_freed_memory()  # renders reuse what the last one freed (kernel.keep_freed_memory)


@main.command("render")
@click.argument("scenes", nargs=-1, type=click.Path(allow_dash=True))
@click.option("-o", "--output", required=True, type=click.Path(allow_dash=True),
              help="PNG file to write ('-': standard output), or a folder (ending in /, or with several "
                   "scenes) to get one PNG per scene, named after it.")
@click.option("--ids", "ids_path", type=click.Path(),
              help="Also write the visible-polygon map: int32 (height, width) .npy, -1 for none "
                   "(a folder in a batch).")
@click.option("--width", type=click.IntRange(min=1), help="Image width in pixels (overrides the scene).")
@click.option("--height", type=click.IntRange(min=1), help="Image height in pixels (overrides the scene).")
@click.option("--stats", "stats_path", type=click.Path(allow_dash=True),
              help="Write phase times and subdivision counts as JSON ('-': standard error; a folder in a batch).")
@click.option("--manifest", type=click.Path(allow_dash=True),
              help="Also render the scenes listed in this file, one path a line ('-': standard input).")
@click.option("-j", "--jobs", type=click.IntRange(min=1),
              help="Scenes rendered at once, in worker processes (default: the number of cores).")
@click.option("--keep-going", is_flag=True, help="After a scene fails, render the rest (default: stop).")
@click.option("--mode", type=click.Choice(["lines", "gray", "color", "specular", "flat"]),
              help="Display mode (overrides the scene's): Figure 5a lines, 5b gray, 5c color, 5d specular.")
@click.option("--falloff", type=click.Choice(["none", "r", "r2", "sqrt"]),
              help="Distance falloff f(r) of every material (overrides the scene's).")
@click.option("--highlight", type=click.Choice(["paper", "phong", "blinn"]),
              help="Highlight of every material in specular mode (overrides the scene's).")
@click.option("--bit-depth", type=click.Choice(["8", "16"]), help="Bits per PNG sample (overrides the scene's).")
@click.option("--scheduler", metavar="ADDRESS",
              help="Render on Dask distributed workers: tcp://HOST:PORT, or 'local' for a local cluster "
                   "of --jobs workers (needs halftone[dask]).")
@click.option("--method", type=click.Choice(["quad", "edge", "scanline"]), default=DEFAULT_METHOD,
              show_default=True,
              help="The paper's decision procedure: squares until empty or covered (quad), "
                   "also stopping at one edge or intersection line (edge), or scan lines "
                   "subdivided in halves (scanline).")
@click.option("--aa", default="0", show_default=True, metavar="N|exact",
              help="Anti-aliasing: pixels still holding an edge are subdivided N (0-8) levels "
                   "more and given the area-weighted average, or their exact visible areas "
                   "(exact). Pixels inside one polygon are shaded once.")
@click.option("--mosaic", "mosaic_path", type=click.Path(dir_okay=False),
              help="Also write the subdivision's squares drawn over the picture (as the paper's "
                   "Figures 1a and 1b); one scene only.")
@click.option("--threads", default="auto", show_default=True, metavar="N|auto",
              help="Threads for one render's geometry (closed surfaces, projection), subdivision "
                   "(tiles, or rows for scanline), scan and shading, 1-64; "
                   "auto: one per core for a single scene of 256 polygons or more, the cores "
                   "shared out among --jobs otherwise. The picture is the same for any number.")
@click.option("--cull/--no-cull", default=True, show_default=True,
              help="Leave out the back faces of closed opaque surfaces the eye is outside, "
                   "which no ray reaches (the picture is the same); --no-cull hands every "
                   "polygon to the subdivision.")
def render_command(scenes, output, ids_path, width, height, stats_path, manifest, jobs, keep_going,
                   mode, falloff, highlight, bit_depth, scheduler, method, aa, mosaic_path, threads,
                   cull):
    """Render SCENES (JSON scene files, '-' for standard input) to PNG.

    One scene and -o FILE.png (or -o -) renders it there; with -o DIR/ every
    scene becomes DIR/NAME.png, rendered in parallel, with a progress bar on a
    terminal (else one line per scene) and a summary on standard error.
    Exit codes: 0 all rendered, 2 bad input (a scene, an option, an output
    path), 1 another failure.

    \b
    Examples:
      halftone render scenes/cubes.json -o cubes.png
      halftone render scene.json -o out.png --ids ids.npy --stats stats.json
      halftone render scenes/*.json -o out/ --jobs 2 --keep-going
      find scenes -name '*.json' | halftone render --manifest - -o out/
      halftone render - -o - < scene.json > picture.png
    """
    from halftone import batch

    scene_list = list(scenes)
    if manifest:
        if manifest == "-" and "-" in scene_list:
            raise BadInput("standard input cannot hold both the manifest and a scene")
        try:
            scene_list += batch.read_manifest(manifest)
        except batch.BatchError as e:
            raise BadInput(str(e)) from None
    if not scene_list:
        raise BadInput("no scenes to render: give scene files or --manifest")
    options = RenderOptions(width=width, height=height, mode=mode, falloff=falloff, highlight=highlight,
                            bit_depth=int(bit_depth) if bit_depth else None, method=method,
                            threads=_threads_option(threads), aa=_aa_option(aa), cull=cull)
    single = output == "-" or (len(scene_list) == 1 and not batch.is_folder(output) and not scheduler)
    if single:
        if len(scene_list) > 1:
            raise BadInput(f"-o -: {len(scene_list)} scenes cannot all go to standard output; give a folder")
        _render_one(scene_list[0], output, ids_path, stats_path, options, mosaic_path)
        return
    if mosaic_path:
        raise BadInput("--mosaic takes one scene")

    try:
        if scheduler and not batch.is_folder(output) and len(scene_list) == 1:
            raise batch.BatchError("--scheduler writes into a folder: give -o DIR/")
        planned = batch.plan_jobs(scene_list, output, ids_path, stats_path)
        executor = batch.make_executor(jobs, scheduler, len(planned))
    except batch.BatchError as e:
        raise BadInput(str(e)) from None
    reporter = batch.Reporter(len(planned), stream=sys.stderr)
    result = batch.run_batch(planned, options, executor, keep_going=keep_going, reporter=reporter)
    reporter.finish(result)
    sys.exit(result.exit_code)


def _render_one(scene, output, ids_path, stats_path, options, mosaic_path=None):
    """One scene to one PNG file (or standard output)."""
    from halftone import batch

    if ids_path == "-":
        raise BadInput("--ids -: the ids map needs a file")
    out = batch.render_file(scene, options, want_ids=bool(ids_path), want_mosaic=bool(mosaic_path))
    if isinstance(out, batch.Failure):
        _fail(out)
    job = batch.Job(scene=scene, output=output, ids=ids_path, stats=stats_path, mosaic=mosaic_path)
    failure = batch.write_outputs(job, out, stdout=getattr(sys.stdout, "buffer", sys.stdout),
                                  stderr=sys.stderr)
    if failure:
        _fail(failure)


def _fail(failure):
    error = BadInput(failure.message)
    error.exit_code = failure.code
    raise error


@main.command("compare")
@click.argument("a", type=click.Path())
@click.argument("b", type=click.Path())
@click.option("--tolerance", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Levels (0-255) a channel may differ by before its pixel counts as differing.")
@click.option("--max-fraction", type=click.FloatRange(0, 1), default=0.0, show_default=True,
              help="Share of pixels that may differ (beyond --tolerance) for the images to be the same.")
@click.option("--max-rms", type=click.FloatRange(min=0), help="Also require the RMS difference (levels) to be at most this.")
@click.option("--min-ssim", type=click.FloatRange(max=1), help="Also require the SSIM to be at least this.")
@click.option("--diff", "diff_path", type=click.Path(),
              help="Write a picture of where they differ (a folder when comparing folders).")
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON, for machines.")
def compare_command(a, b, tolerance, max_fraction, max_rms, min_ssim, diff_path, as_json):
    """Compare picture A with B (e.g. a golden image), or folder A with folder B.

    Prints max abs difference, RMS, the pixels differing by more than
    --tolerance and SSIM.  Exit codes: 0 the same within the tolerance,
    1 different, 2 error (a missing file, different sizes).

    \b
    Examples:
      halftone compare golden/cubes.png out/cubes.png
      halftone compare golden/ out/ --tolerance 2 --max-fraction 0.001 --diff diffs/
      halftone compare golden.png new.png --min-ssim 0.99 --json
    """
    from halftone import compare

    try:
        tol = compare.Tolerance(threshold=tolerance, max_fraction=max_fraction, max_rms=max_rms, min_ssim=min_ssim)
        try:
            results = compare.compare_paths(a, b, tol, diff_path)
        except compare.CompareError as e:
            results = [compare.PairError(a=a, b=b, error=str(e))]
        several = os.path.isdir(a) and os.path.isdir(b)
        if several and not results:
            results = [compare.PairError(a=a, b=b, error=f"no .png files in {a} or {b}")]
        for r in results:
            if isinstance(r, compare.PairError):
                click.echo(f"halftone: error: {r.error}", err=True)
            elif not as_json:
                click.echo(r.summary())
        code = compare.exit_code(results)
        if as_json:
            if several:
                counts = {s: sum(r.status == s for r in results) for s in ("same", "different", "error")}
                doc = {"a": a, "b": b, "status": ("same", "different", "error")[code],
                       "pairs": [r.to_json() for r in results], **counts}
            else:
                doc = results[0].to_json()
            click.echo(json.dumps(doc, indent=2))
        elif several:
            counts = [sum(r.status == s for r in results) for s in ("same", "different", "error")]
            click.echo(f"{counts[0]} same, {counts[1]} different, {counts[2]} errors; {len(results)} pairs")
    except Exception as e:  # a crash must not read as "different" (1) in CI
        click.echo(f"halftone: error: internal error: {type(e).__name__}: {e}", err=True)
        code = compare.EXIT_ERROR
    sys.exit(code)


@main.command("bench", add_help_option=False,
              context_settings={"ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def bench_command(args):
    """Run the benchmark suite (same as `make bench`; `halftone bench --help` for options)."""
    from halftone.bench import main as bench_main

    sys.exit(bench_main(list(args)))


if __name__ == "__main__":  # pragma: no cover
    main()

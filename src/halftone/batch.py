"""Many scenes at once: render each to bytes in parallel, write the files here, report.

The unit of work is one scene: a worker reads it, renders it and encodes the
PNG (and the ids map and the stats), and hands back bytes; this process
writes every file, atomically, once per scene, so a worker that dies never
leaves a half-written file and a retried scene is never written twice.  The
same function renders in this process, in local worker processes
(``--jobs``) and on Dask workers (``--scheduler``), so the bytes are the same
whichever ran it.

Outputs are named after the scene file: ``scenes/cubes.json`` with ``-o
out/`` gives ``out/cubes.png`` (and ``cubes.npy``, ``cubes.json`` in the
``--ids`` and ``--stats`` folders).
"""
from __future__ import annotations

import abc
import dataclasses
import io
import json
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, Optional

import numpy as np

from halftone.errors import HalftoneError
from halftone.image import encode_picture, encode_png, write_atomic
from halftone.render import RenderOptions, available_cores, render
from halftone.scene import Scene, load_scene

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class BatchError(HalftoneError):
    """A batch that cannot start: clashing output names, a bad option, no scheduler."""


# --- One scene -------------------------------------------------------------------

@dataclass(frozen=True)
class Job:
    """One scene to render and where its files go (None: not wanted)."""

    scene: str                       # the path as given; "-" is standard input
    output: Optional[str]            # PNG path; "-" is standard output
    ids: Optional[str] = None
    stats: Optional[str] = None
    mosaic: Optional[str] = None


@dataclass(frozen=True)
class Rendered:
    """What a worker hands back: the encoded files of one scene."""

    png: bytes
    ids: Optional[bytes]
    stats: dict
    mosaic: Optional[bytes] = None   # the display file's squares over the picture (--mosaic)


@dataclass(frozen=True)
class Failure:
    """A scene that could not be rendered, in one line; ``code`` is its exit code
    (2: bad input, as a scene file or an output path; 1: anything else)."""

    message: str
    code: int = EXIT_BAD_INPUT


def render_scene(scene: Scene, options: RenderOptions, want_ids: bool = False,
                 parse_s: float = 0.0, want_mosaic: bool = False) -> Rendered:
    """Render a parsed scene and encode its PNG (and ids map); raises as render does."""
    result = render(scene, options)
    t = time.perf_counter()
    png = encode_picture(result.image, result.bit_depth)
    ids = None
    if want_ids:
        buffer = io.BytesIO()
        np.save(buffer, result.ids)
        ids = buffer.getvalue()
    mosaic = None
    if want_mosaic:
        from halftone.mosaic import mosaic_picture

        mosaic = encode_png(mosaic_picture(result.display_file, result.image))
    encode_s = time.perf_counter() - t
    stats = dict(result.stats)
    stats["time_s"] = {"parse": parse_s, **stats["time_s"], "encode": encode_s}
    return Rendered(png=png, ids=ids, stats=stats, mosaic=mosaic)


def _failure(e: BaseException) -> Failure:
    if isinstance(e, (HalftoneError, ValueError)) and not isinstance(e, RuntimeError):
        return Failure(" ".join(str(e).split()))  # a scene or option the renderer refuses
    return Failure(f"internal error: {type(e).__name__}: {' '.join(str(e).split())}", EXIT_FAILED)


def render_parsed(scene: Scene, options: RenderOptions, want_ids: bool = False,
                  parse_s: float = 0.0, want_mosaic: bool = False):
    """``render_scene`` that returns a Failure instead of raising: what a Dask worker runs."""
    try:
        return render_scene(scene, options, want_ids, parse_s, want_mosaic)
    except Exception as e:
        return _failure(e)


def read_scene(path: str, stdin_text: Optional[str] = None):
    """The parsed scene and seconds taken, or a Failure."""
    t = time.perf_counter()
    try:
        if path == "-":
            scene = load_scene("<stdin>", text=sys.stdin.read() if stdin_text is None else stdin_text)
        else:
            scene = load_scene(path)
    except Exception as e:
        return _failure(e), 0.0
    return scene, time.perf_counter() - t


def render_file(path: str, options: RenderOptions, want_ids: bool = False,
                stdin_text: Optional[str] = None, want_mosaic: bool = False):
    """Read, render and encode one scene file: Rendered or Failure (never raises).

    What a local worker process runs.
    """
    scene, parse_s = read_scene(path, stdin_text)
    if isinstance(scene, Failure):
        return scene
    return render_parsed(scene, options, want_ids, parse_s, want_mosaic)


def write_outputs(job: Job, rendered: Rendered, stdout=None, stderr=None) -> Optional[Failure]:
    """Write a scene's files (ids, then PNG, then stats), each atomically."""
    def write(path, data, what):
        if path == "-":
            stream = stdout if what == "image" else stderr
            stream.write(data)
            stream.flush()
            return None
        try:
            write_atomic(path, data)
        except OSError as e:
            return Failure(f"cannot write {what} {path}: {e.strerror or e}")
        return None

    if job.ids and rendered.ids is not None:
        failure = write(job.ids, rendered.ids, "ids file")
        if failure:
            return failure
    if job.output:
        failure = write(job.output, rendered.png, "image")
        if failure:
            return failure
    if job.mosaic and rendered.mosaic is not None:
        failure = write(job.mosaic, rendered.mosaic, "mosaic")
        if failure:
            return failure
    if job.stats:
        text = json.dumps(rendered.stats, indent=2) + "\n"
        return write(job.stats, text if job.stats == "-" else text.encode(), "stats file")
    return None


# --- Naming the outputs ----------------------------------------------------------

def is_folder(path: str) -> bool:
    """A path meant as a folder: one that exists as a folder or ends with a slash."""
    return path.endswith(("/", os.sep)) or os.path.isdir(path)


def output_name(scene_path: str, extension: str) -> str:
    """``scenes/cubes.json`` -> ``cubes.png``: the file name without its last extension."""
    base = os.path.basename(scene_path.rstrip("/" + os.sep))
    stem = base[:-5] if base.lower().endswith(".json") else os.path.splitext(base)[0] or base
    return stem + extension


def read_manifest(path: str, stdin=None) -> list[str]:
    """Scene paths from a manifest (``-``: standard input): one per line; blank
    lines and lines starting with ``#`` are skipped."""
    try:
        if path == "-":
            text = (stdin or sys.stdin).read()
        else:
            with open(path, encoding="utf-8") as f:
                text = f.read()
    except OSError as e:
        raise BatchError(f"cannot read the manifest {path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise BatchError(f"{path}: the manifest is not UTF-8 text") from None
    return [s for s in (line.strip() for line in text.splitlines()) if s and not s.startswith("#")]


def plan_jobs(scenes: list[str], output: str, ids: Optional[str] = None,
              stats: Optional[str] = None) -> list[Job]:
    """The jobs for a folder output; BatchError for names that clash or cannot be made."""
    if not scenes:
        raise BatchError("no scenes to render: give scene files or --manifest")
    if "-" in scenes:
        raise BatchError("the scene from standard input (-) needs -o FILE.png or -o -, not a folder")
    several = len(scenes) > 1
    targets = {}
    for flag, path, ext in (("-o", output, ".png"), ("--ids", ids, ".npy"), ("--stats", stats, ".json")):
        if path is None:
            continue
        folder = is_folder(path) or (flag == "-o")
        if path == "-" or (not folder and several):
            raise BatchError(f"{flag} {path}: with several scenes, give a folder (end it with /)")
        if folder and os.path.exists(path) and not os.path.isdir(path):
            raise BatchError(f"{flag} {path}: is a file, not a folder")
        targets[flag] = (path, folder, ext)

    jobs, seen = [], {}
    for scene in scenes:
        paths = {}
        for flag, (path, folder, ext) in targets.items():
            paths[flag] = os.path.join(path, output_name(scene, ext)) if folder else path
        png = paths["-o"]
        key = os.path.normpath(os.path.abspath(png))
        if key in seen:
            raise BatchError(f"scenes {seen[key]} and {scene} would both write {png}")
        seen[key] = scene
        jobs.append(Job(scene=scene, output=png, ids=paths.get("--ids"), stats=paths.get("--stats")))
    for flag, (path, folder, _) in targets.items():
        if folder:
            try:
                os.makedirs(path, exist_ok=True)
            except OSError as e:
                raise BatchError(f"{flag} {path}: cannot make the folder: {e.strerror or e}") from None
    return jobs


# --- Running many ----------------------------------------------------------------

@dataclass
class Outcome:
    job: Job
    failure: Optional[Failure] = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.failure is None


@dataclass
class BatchResult:
    outcomes: list = field(default_factory=list)
    not_rendered: int = 0
    seconds: float = 0.0
    interrupted: bool = False

    @property
    def rendered(self) -> int:
        return sum(o.ok for o in self.outcomes)

    @property
    def failed(self) -> int:
        return sum(not o.ok for o in self.outcomes)

    @property
    def exit_code(self) -> int:
        """0 when every scene was rendered; 2 when the failures are all bad input; else 1."""
        failures = [o.failure for o in self.outcomes if o.failure]
        if self.interrupted:
            return 130
        if not failures and not self.not_rendered:
            return EXIT_OK
        if failures and all(f.code == EXIT_BAD_INPUT for f in failures):
            return EXIT_BAD_INPUT
        return EXIT_FAILED

    def summary(self) -> str:
        total = len(self.outcomes) + self.not_rendered
        text = f"{self.rendered} rendered, {self.failed} failed"
        if self.not_rendered:
            why = "interrupted" if self.interrupted else "stopped at the first failure; --keep-going renders the rest"
            text += f", {self.not_rendered} not rendered ({why})"
        return f"{text}; {total} scene{'s' if total != 1 else ''} in {self.seconds:.2f} s"


class Executor(abc.ABC):
    """Runs render work somewhere and yields ``(job, Rendered or Failure, seconds)``
    in the order the work finishes.  ``stop()`` ends the taking of new jobs."""

    def __init__(self):
        self.stopped = False

    def stop(self) -> None:
        self.stopped = True

    @abc.abstractmethod
    def results(self, jobs: Iterable[Job], options: RenderOptions) -> Iterator[tuple]:
        """Yield (job, Rendered or Failure, seconds) as each job finishes."""

    def close(self) -> None:
        pass

    def threads_per_render(self) -> Optional[int]:
        """Threads each render may take, when the options leave it open:
        None, the automatic choice (a render at a time has the cores)."""
        return None


class SerialExecutor(Executor):
    """In this process, one scene after another."""

    def __init__(self, task: Callable = render_file):
        super().__init__()
        self.task = task

    def results(self, jobs, options):
        for job in jobs:
            if self.stopped:
                return
            t = time.perf_counter()
            out = self.task(job.scene, options, bool(job.ids))
            yield job, out, time.perf_counter() - t


def default_jobs() -> int:
    """The number of cores this process may run on."""
    return available_cores()


def _mp_context():
    import multiprocessing

    # forkserver (spawn where there is none): workers start from a clean
    # process, not a fork of one that may hold threads or locks.
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload(["halftone.batch"])
    return ctx


class ProcessExecutor(Executor):
    """Local worker processes (``--jobs N``).

    If a worker process dies (a crash, a kill), the pool breaks and every
    scene then in flight is run again, alone, in a fresh process: the one that
    dies again is reported as failed, the others are rendered.  Nothing is
    lost and each scene gives one result.
    """

    def __init__(self, jobs: int, task: Callable = render_file):
        super().__init__()
        self.jobs = max(1, jobs)
        self.task = task
        self._pool = None
        self._ctx = _mp_context()

    def threads_per_render(self) -> int:
        """Scenes side by side share the cores out."""
        return max(1, available_cores() // self.jobs)

    def _new_pool(self, workers: int):
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=workers, mp_context=self._ctx)

    def results(self, jobs, options):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        pending = iter(jobs)
        window = 2 * self.jobs
        self._pool = self._new_pool(self.jobs)
        running = {}  # future -> (job, start time)
        try:
            while True:
                while not self.stopped and len(running) < window:
                    job = next(pending, None)
                    if job is None:
                        break
                    future = self._pool.submit(self.task, job.scene, options, bool(job.ids))
                    running[future] = (job, time.perf_counter())
                if not running:
                    return
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                broken = []
                for future in sorted(done, key=lambda f: running[f][1]):
                    job, start = running.pop(future)
                    try:
                        out = future.result()
                    except BrokenProcessPool:
                        broken.append(job)
                        continue
                    except Exception as e:  # the result could not come back (e.g. not picklable)
                        out = _failure(e)
                    yield job, out, time.perf_counter() - start
                if broken or any(_is_broken(f) for f in running):
                    suspects = broken + [job for job, _ in running.values()]
                    running.clear()
                    self._pool.shutdown(wait=True, cancel_futures=True)
                    for job in suspects:
                        yield self._isolated(job, options)
                    self._pool = self._new_pool(self.jobs)
        finally:
            self.close()

    def _isolated(self, job, options):
        """Run one job alone in a new process: its own result, or a Failure if the process dies."""
        from concurrent.futures.process import BrokenProcessPool

        start = time.perf_counter()
        pool = self._new_pool(1)
        try:
            out = pool.submit(self.task, job.scene, options, bool(job.ids)).result()
        except BrokenProcessPool:
            out = Failure("the worker process died while rendering it (a crash or a kill)", EXIT_FAILED)
        except Exception as e:
            out = _failure(e)
        finally:
            pool.shutdown(wait=True)
        return job, out, time.perf_counter() - start

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _is_broken(future) -> bool:
    from concurrent.futures.process import BrokenProcessPool

    return future.done() and isinstance(future.exception(), BrokenProcessPool)


class DaskExecutor(Executor):
    """Dask distributed workers (``--scheduler tcp://HOST:PORT``, or ``local``
    for a LocalCluster of ``jobs`` single-threaded worker processes on the
    loopback interface).

    Scenes are read here (mesh files too, so workers need no shared files)
    and sent parsed; workers render and encode and send the bytes back, and
    this process writes them.  A task whose worker dies is run again
    elsewhere by the scheduler; after ``distributed.scheduler.allowed-failures``
    deaths (default 3) it is reported as failed.
    """

    def __init__(self, scheduler: str, jobs: int, task: Callable = render_parsed,
                 connect_timeout: float = 30.0):
        super().__init__()
        try:
            import distributed
        except ImportError:
            raise BatchError("--scheduler needs Dask distributed: pip install 'halftone[dask]'") from None
        self._distributed = distributed
        self.task = task
        self.cluster = None
        try:
            if scheduler == "local":
                import logging

                self.cluster = distributed.LocalCluster(
                    n_workers=max(1, jobs), threads_per_worker=1, processes=True,
                    host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
                address = self.cluster.scheduler_address
            else:
                address = scheduler
            self.client = distributed.Client(address, timeout=connect_timeout, set_as_default=False)
        except Exception as e:
            self.close()
            raise BatchError(f"--scheduler {scheduler}: cannot reach the scheduler: "
                             f"{' '.join(str(e).split()) or type(e).__name__}") from None

    def threads_per_render(self) -> int:
        """One: a worker machine runs as many scenes as it has worker threads."""
        return 1

    def results(self, jobs, options):
        distributed = self._distributed
        pending = iter(jobs)
        threads = sum(self.client.nthreads().values()) or 1
        window = 2 * threads
        running = distributed.as_completed(loop=self.client.loop)
        meta = {}  # future key -> (job, start)
        try:
            while True:
                while not self.stopped and running.count() < window:
                    job = next(pending, None)
                    if job is None:
                        break
                    start = time.perf_counter()
                    scene, parse_s = read_scene(job.scene)
                    if isinstance(scene, Failure):
                        yield job, scene, time.perf_counter() - start
                        continue
                    future = self.client.submit(self.task, scene, options, bool(job.ids), parse_s, pure=False)
                    meta[future.key] = (job, start)
                    running.add(future)
                if running.is_empty():
                    return
                future = next(running)
                job, start = meta.pop(future.key)
                try:
                    out = future.result()
                except distributed.KilledWorker:
                    out = Failure("the Dask workers rendering it died too often (KilledWorker)", EXIT_FAILED)
                except Exception as e:
                    out = _failure(e)
                future.release()
                yield job, out, time.perf_counter() - start
        finally:  # stopped early (interrupted): cancel what is still queued
            for future in list(running.futures):
                future.cancel()

    def close(self):
        client, self.client = getattr(self, "client", None), None
        if client is not None:
            client.close()
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None


def make_executor(jobs: Optional[int], scheduler: Optional[str], n_scenes: int) -> Executor:
    jobs = default_jobs() if jobs is None else jobs
    if scheduler:
        return DaskExecutor(scheduler, jobs)
    workers = min(jobs, n_scenes)
    return SerialExecutor() if workers <= 1 else ProcessExecutor(workers)


def run_batch(jobs: list[Job], options: RenderOptions, executor: Executor,
              keep_going: bool = False, reporter=None) -> BatchResult:
    """Render every job with the executor and write its files here.

    Without ``keep_going`` no new scene is started after the first failure
    (those already running finish and are written).
    """
    result = BatchResult()
    t0 = time.perf_counter()
    if options.threads is None:  # the automatic choice, within the executor's share of the cores
        options = dataclasses.replace(options, max_threads=executor.threads_per_render())
    try:
        for job, out, seconds in executor.results(jobs, options):
            if isinstance(out, Rendered):
                out = write_outputs(job, out)
            outcome = Outcome(job=job, failure=out, seconds=seconds)
            result.outcomes.append(outcome)
            if reporter:
                reporter.done(outcome)
            if outcome.failure and not keep_going:
                executor.stop()
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        executor.close()
    result.not_rendered = len(jobs) - len(result.outcomes)
    result.seconds = time.perf_counter() - t0
    return result


# --- Reporting -------------------------------------------------------------------

class Reporter:
    """Progress on standard error: a bar on a terminal, else one line per scene.

    Lines start with ``halftone:``; a failed scene's is ``halftone: error: ``
    and the one-line reason, naming the file and the JSON path.
    """

    BAR = 30

    def __init__(self, total: int, stream=None, tty: Optional[bool] = None):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.total = total
        self.done_count = 0
        self.failed = 0
        self.start = time.perf_counter()
        if self.tty:
            self._draw()

    def _line(self, text: str) -> None:
        if self.tty:
            self.stream.write("\r\x1b[2K")
        self.stream.write(text + "\n")

    def _draw(self) -> None:
        filled = self.BAR * self.done_count // max(1, self.total)
        bar = "#" * filled + "-" * (self.BAR - filled)
        failed = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\r\x1b[2K[{bar}] {self.done_count}/{self.total} scenes{failed}, "
                          f"{time.perf_counter() - self.start:.1f} s")
        self.stream.flush()

    def done(self, outcome: Outcome) -> None:
        self.done_count += 1
        if outcome.failure:
            self.failed += 1
            self._line(f"halftone: error: {outcome.failure.message}")
        elif not self.tty:
            self._line(f"halftone: rendered {outcome.job.scene} -> {outcome.job.output} "
                       f"({outcome.seconds:.2f} s)")
        if self.tty:
            self._draw()
        self.stream.flush()

    def finish(self, result: BatchResult) -> None:
        self._line(f"halftone: {result.summary()}")
        self.stream.flush()

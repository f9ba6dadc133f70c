"""``slcompile batch``: many entries, one output each, streamed through worker processes.

The workers (forked, ``--jobs`` of them) are started first.  The inputs are then read in the
main process, in steps (:func:`slcompile.syntax.parse_in_steps`), and their entries cut into
fixed tasks (:mod:`slcompile.batch.work`) as they come: each task goes to the workers with its
entries as soon as they are read, so the compiling starts while a dictionary is still being
read.  Workers compile and write, returning only small report records, so memory stays flat
however large the input: no clip outlives its task.  Records come back in any order and are
written in input order (:class:`~slcompile.batch.report.ReportWriter`).  SIGINT and SIGTERM
stop the workers, remove their temporary files and report the entries not done (SW412); so
does the first failure with ``fail_fast``.  A signal that comes while the inputs are read
waits until they are, so that every input entry gets exactly one record.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import queue
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence, TextIO

from slcompile import errors
from slcompile.batch import naming, resume
from slcompile.batch.progress import Progress
from slcompile.batch.reading import Reading
from slcompile.batch.report import ReportWriter, Tally, entry_record
from slcompile.batch.work import CHUNK_ENTRIES, Job, Task, Width, run_task, set_job, written_records
from slcompile.pipeline import frozen_for_workers, settled_worker, start_worker_process
from slcompile.sources import DEFAULT_MAX_BYTES

BUNDLE_ENTRIES = 500
"""Input entries (so at most this many clips) in one bundle part, by default."""
TASKS_PER_WORKER = 24
"""A worker is replaced (forked afresh) after this many tasks: the pages of the inputs it
touched, which fork had shared, are given back, so memory stays flat as the input grows."""
LAYOUT = 1
"""The version of the output layout (file names, tasks, stamps), part of every fingerprint."""


class Interrupted(BaseException):
    """SIGTERM or SIGINT arrived (a BaseException, like KeyboardInterrupt, so that no handler
    of compile errors takes it for one)."""

    def __init__(self, signal_number: int):
        super().__init__(signal.Signals(signal_number).name)
        self.signal_number = signal_number


@dataclass(frozen=True)
class Summary:
    total: int
    tally: Tally
    seconds: float
    stopped: str | None
    """Why the run stopped early ("SIGTERM", "SIGINT", "fail-fast"), or None."""

    @property
    def exit_code(self) -> int:
        if self.stopped in ("SIGINT", "SIGTERM"):
            return 128 + signal.Signals[self.stopped].value
        return 1 if self.tally.failed else 0

    def line(self) -> str:
        t = self.tally
        text = (f"{self.total} entries in {self.seconds:.1f} s: {t.compiled} compiled "
                f"({t.warnings} with warnings"
                + (f", {t.resumed} reused" if t.resumed else "") + f"), {t.failed} failed")
        return text + (f"; stopped early ({self.stopped})" if self.stopped else "")


def run_batch(inputs: Sequence[str], out_dir: Path, *, options, avatar, avatar_key: str,
              fmt: str | None = None, max_bytes: int = DEFAULT_MAX_BYTES,
              resume_run: bool = False, report: Path | None = None, bundle: bool = False,
              bundle_entries: int = BUNDLE_ENTRIES, chunk_entries: int = CHUNK_ENTRIES,
              fail_fast: bool = False, progress: TextIO | None = None,
              show_progress: bool = True) -> Summary:
    """Read the files ``inputs`` (``fmt`` forces a format) and compile every entry into
    ``out_dir`` (see the module docstring)."""
    started = time.monotonic()
    out_dir.mkdir(parents=True, exist_ok=True)
    resume.remove_partials(out_dir)
    settings = {"layout": LAYOUT, "avatar": avatar_key, "fps": options.fps,
                "speed": options.speed, "left_handed": options.left_handed,
                "sentence": options.sentence, "mesh": options.mesh if bundle else False}
    job = Job(Width(shared=options.jobs > 1), out_dir, avatar, options, settings, resume_run,
              chunk_entries)
    if not bundle:
        from slcompile.api import atomic_write

        atomic_write(out_dir / naming.AVATAR_FILE, avatar.emit(()).glb())
    reading = Reading(inputs, fmt, max_bytes, bundle_entries if bundle else chunk_entries,
                       bundle, 0 if bundle or options.jobs <= 1 else options.jobs)
    writer = ReportWriter(report)
    stop = _Stop()
    previous = stop.install()
    try:
        stopped = _run(job, reading, writer, stop, fail_fast, out_dir, progress, show_progress)
    finally:
        stop.uninstall(previous)
    return Summary(reading.total, writer.tally, time.monotonic() - started, stopped)


def _run(job: Job, reading: Reading, writer: ReportWriter, stop: "_Stop", fail_fast: bool,
         out_dir: Path, progress: TextIO | None, show_progress: bool) -> str | None:
    """Read the inputs, handing out each task as it is cut, then write each task's records as
    it finishes and, when the run stops early, those of the tasks not heard back from;
    returns why it stopped early, or None."""
    stopped = None
    done: set[int] = set()
    meter = None
    workers = _Workers(job)  # forked before anything is read: small, and ready for the first
    try:
        with stop.held():  # every entry read is reported, whenever a signal comes
            for task in reading.tasks():
                workers.submit(task)
            job.width.set(naming.digits_for(reading.total))
            for index, records in reading.own_records():
                writer.add(index, records)
            meter = Progress(reading.total, progress, enabled=show_progress)
        for number, records in workers.finished():
            with stop.held():  # a task is reported whole and once, whenever a signal comes
                done.add(number)
                writer.add(reading.slot_of[number], records)
                meter.update(meter.done + sum(r["entry"] is not None for r in records))
            if fail_fast and any(r["status"] == "error" for r in records):
                stopped = "fail-fast"
                break
    except Interrupted as exc:
        stopped = signal.Signals(exc.signal_number).name
    except KeyboardInterrupt:
        stopped = "SIGINT"
    finally:
        stop.holding = True  # stopping now: later signals wait until the report is whole
        workers.close()  # the workers are stopped before their temporary files are swept
        resume.remove_partials(out_dir)
    if meter is not None:
        meter.finish()
    for task in reading.handed:
        if task.index not in done:
            writer.add(reading.slot_of[task.index], _not_done(job, reading.whole(task), stopped))
    writer.close()
    return stopped


class _Workers:
    """Where the tasks run: ``jobs`` forked worker processes, started before anything is
    read (so they are small, and ready for the first task as soon as it is cut), or, for one
    job, this process once everything is read."""

    def __init__(self, job: Job):
        set_job(job)
        self.waiting: list[Task | None] = []
        self.count = 0
        self.pool = None
        self._stack = contextlib.ExitStack()
        if job.options.jobs > 1:
            # the workers' collector leaves alone what they inherit, and results are unpickled
            # here without passes over what exists when they come (the inputs read)
            self._freeze_read = self._stack.enter_context(frozen_for_workers())
            self._results: queue.SimpleQueue = queue.SimpleQueue()
            try:
                self.pool = multiprocessing.get_context("fork").Pool(
                    job.options.jobs, initializer=_start_worker,
                    maxtasksperchild=TASKS_PER_WORKER)
            except BaseException:
                self._stack.close()
                raise

    def submit(self, task: Task) -> None:
        self.count += 1
        if self.pool is None:
            self.waiting.append(task)
        else:
            self.pool.apply_async(_run_in_worker, (task,), callback=self._results.put,
                                  error_callback=self._results.put)

    def finished(self) -> Iterator[tuple[int, list[dict]]]:
        """(task number, records) as the tasks finish."""
        if self.pool is None:
            for k, task in enumerate(self.waiting):
                self.waiting[k] = None  # a task's piece is let go once it has run
                yield run_task(task)
            return
        self._freeze_read()
        for _ in range(self.count):
            result = self._results.get()
            if isinstance(result, BaseException):
                raise result
            yield result
        self.pool.close()

    def close(self) -> None:
        """Stop the workers (also when stopped early: their .part files are then swept)."""
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None
        self._stack.close()


def _start_worker() -> None:
    """Workers leave SIGINT to the main process, which stops them with SIGTERM (and tune
    their heap and collector: :func:`slcompile.pipeline.start_worker_process`)."""
    start_worker_process()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _run_in_worker(task: Task) -> tuple[int, list[dict]]:
    done = run_task(task)
    settled_worker()
    return done


class _Stop:
    """SIGTERM and SIGINT in the main process, raised as :class:`Interrupted`, except while
    :meth:`held`: then the signal waits until the held block has finished."""

    def __init__(self) -> None:
        self.holding = False
        self.pending: int | None = None

    def __call__(self, number, frame) -> None:
        if self.holding:
            self.pending = number
            return
        raise Interrupted(number)

    @contextlib.contextmanager
    def held(self):
        self.holding = True
        try:
            yield
        finally:
            self.holding = False
            if self.pending is not None:
                number, self.pending = self.pending, None
                raise Interrupted(number)

    def install(self):
        if sys.platform == "win32":
            return None
        return {number: signal.signal(number, self) for number in (signal.SIGTERM, signal.SIGINT)}

    def uninstall(self, previous) -> None:
        for number, handler in (previous or {}).items():
            signal.signal(number, handler)


def _not_done(job: Job, task: Task, why: str | None) -> list[dict]:
    """Records of a task the run stopped before hearing back from: what its worker wrote
    whole, and SW412 for the rest."""
    reason = "the first failure stopped the run (--fail-fast)" if why == "fail-fast" else \
        f"the run was stopped ({why})"
    entries = task.piece.entries
    return [written or entry_record(task.piece.name, entry, [errors.error(
        "SW412", f"entry {entry.id or entry.number} was not compiled: {reason}",
        hint="run the same command with --resume to finish", entry=entry.number)])
        for entry, written in zip(entries, written_records(job, task))]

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Sequence, TextIO

from slcompile import errors
from slcompile.batch import naming, resume
from slcompile.batch.progress import Progress
from slcompile.batch.report import ReportWriter, Tally, entry_record
from slcompile.batch.work import (CHUNK_ENTRIES, Job, Piece, Task, Width, run_task, set_job,
                                  written_records)
from slcompile.errors import Diagnostic
from slcompile.ir.sign import Document, Entry
from slcompile.pipeline import (finer_slices, frozen_for_workers, settled_worker,
                                start_worker_process)
from slcompile.sources import DEFAULT_MAX_BYTES, read_source
from slcompile.syntax import Step, parse_in_steps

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
    reading = _Reading(inputs, fmt, max_bytes, bundle_entries if bundle else chunk_entries,
                       bundle, 0 if bundle or options.jobs <= 1 else options.jobs)
    writer = ReportWriter(report)
    stop = _Stop()
    previous = stop.install()
    try:
        stopped = _run(job, reading, writer, stop, fail_fast, out_dir, progress, show_progress)
    finally:
        stop.uninstall(previous)
    return Summary(reading.total, writer.tally, time.monotonic() - started, stopped)


def _run(job: Job, reading: "_Reading", writer: ReportWriter, stop: "_Stop", fail_fast: bool,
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


@dataclass
class _Input:
    """One input as far as it is read: its entries, the parser's diagnostics by entry, and
    its slots in the report (its own record, if any, then its tasks)."""

    number: int
    name: str
    text: str | None
    first: int
    """The run-wide position (from 1) of its first entry."""
    format: str = "unknown"
    entries: list[Entry] = field(default_factory=list)
    found: dict[int | None, list[Diagnostic]] = field(default_factory=dict)
    document: Document | None = None
    tasks: list[int] = field(default_factory=list)

    def take(self, step: Step) -> None:
        self.format = step.format
        self.entries.extend(step.entries)
        for diagnostic in step.diagnostics:
            self.found.setdefault(diagnostic.entry, []).append(diagnostic)
        if step.document is not None:
            self.document = step.document

    def piece(self, start: int, stop: int) -> Piece:
        entries = tuple(self.entries[start:stop])
        text = self.text or ""
        return Piece(self.name, self.format, entries,
                     tuple(d for e in entries for d in self.found.get(e.number, ())),
                     tuple(text[e.span.start:e.span.end] for e in entries), self.first + start)


class _Reading:
    """The inputs, read in steps and cut into tasks as their entries come (:meth:`tasks`):
    slices of ``size`` of each input's entries, the run's last ``tail`` of them (of entry
    files: a task's slice does not change its files) cut as a compile's last parts are
    (:func:`slcompile.pipeline.finer_slices`), so that no worker is left with a whole task
    when the others are done.  Once read: the report's slots, in input order, an input's own
    record (:meth:`own_records`) before its tasks."""

    def __init__(self, inputs: Sequence[str], fmt: str | None, max_bytes: int, size: int,
                 bundle: bool, tail: int):
        self.inputs, self.fmt, self.max_bytes = inputs, fmt, max_bytes
        self.size, self.bundle, self.tail = size, bundle, tail
        self.read: list[_Input] = []
        self.handed: list[Task] = []
        """Every task handed out, without its piece (:meth:`whole` gives it back)."""
        self.slot_of: dict[int, int] = {}
        """A task's number -> its slot in the report (once every input is read)."""
        self._records: list[tuple[int, list[dict]]] = []

    @property
    def total(self) -> int:
        return sum(len(read.entries) for read in self.read)

    def tasks(self) -> Iterator[Task]:
        held: list[tuple[_Input, int, int]] = []  # the last slices, not handed out yet
        position = 1
        for number, path in enumerate(self.inputs):
            source = read_source(path, self.max_bytes)
            read = _Input(number, source.name, source.text, position)
            self.read.append(read)
            steps = parse_in_steps(source.text, name=source.name, fmt=self.fmt) \
                if source.text is not None else \
                [Step.whole(Document(source.name, "unknown", (), (source.problem,)))]
            cut = 0
            for step in steps:
                read.take(step)
                whole = step.document is not None
                while cut + self.size <= len(read.entries) or (whole and cut < len(read.entries)):
                    held.append((read, cut, min(cut + self.size, len(read.entries))))
                    cut = held[-1][2]
                    if self._not_last(read, cut - 1, held[-1][1]):  # nor those before it
                        while held:
                            yield self._hand_out(*held.pop(0))
                    elif len(held) > self.tail:
                        yield self._hand_out(*held.pop(0))
            position += len(read.entries)
        for read, start, stop in held:
            for first, end in finer_slices(start, stop) if self.tail else [(start, stop)]:
                yield self._hand_out(read, first, end)
        self._number_slots()

    def _not_last(self, read: _Input, last: int, first: int) -> bool:
        """Whether the slice of entries ``first`` to ``last`` cannot be among the run's last
        ``tail`` slices, by the input's text after it (at least ``tail`` times the slice's
        own): then it need not wait until the end to be known, and the workers start on it
        while the rest is read.  (A guess on what is yet to come only ever changes which
        slices are cut finer, never the outputs.)"""
        if not self.tail or read.text is None:
            return False
        start, end = read.entries[first].span.start, read.entries[last].span.end
        return len(read.text) - end >= self.tail * max(1, end - start)

    def whole(self, task: Task) -> Task:
        """A task of :attr:`handed` with its piece."""
        return task._replace(piece=self.read[task.document].piece(task.start, task.stop))

    def own_records(self) -> list[tuple[int, list[dict]]]:
        """(slot, [record]) of each input's own problems (or of an input without entries)."""
        return self._records

    def _hand_out(self, read: _Input, start: int, stop: int) -> Task:
        number = len(self.handed)
        task = Task(number, read.number, start, stop, number + 1 if self.bundle else None,
                    read.piece(start, stop))
        read.tasks.append(number)
        self.handed.append(task._replace(piece=None))  # the workers' copy is the one sent
        return task

    def _number_slots(self) -> None:
        slot = 0
        for read in self.read:
            record = _input_record(read.document)
            if record is not None:
                self._records.append((slot, [record]))
                slot += 1
            for number in read.tasks:
                self.slot_of[number] = slot
                slot += 1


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


def _input_record(document: Document) -> dict | None:
    """The record of an input's own problems (or of an input without entries), if any."""
    found = [d for d in document.diagnostics if d.entry is None]
    if not found and document.entries:
        return None
    if not found:
        found = [errors.error("SW410", f"{document.name} has no entries to compile",
                              hint="give FSW or SWU lines or a dictionary with signs")]
    return entry_record(document.name, None, found)

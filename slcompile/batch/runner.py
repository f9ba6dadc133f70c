"""``slcompile batch``: many entries, one output each, streamed through worker processes.

The inputs are read in the main process; their entries are cut into fixed tasks
(:mod:`slcompile.batch.work`) that workers (forked, ``--jobs`` of them) compile and write,
returning only small report records, so memory stays flat however large the input: no clip
outlives its task.  Records come back in any order and are written in input order
(:class:`~slcompile.batch.report.ReportWriter`).  SIGINT and SIGTERM stop the workers, remove
their temporary files and report the entries not done (SW412); so does the first failure with
``fail_fast``.  Every input entry gets exactly one record.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence, TextIO

from slcompile import errors
from slcompile.batch import naming, resume
from slcompile.batch.progress import Progress
from slcompile.batch.report import ReportWriter, Tally, entry_record
from slcompile.batch.work import CHUNK_ENTRIES, Job, Task, run_task, set_job, written_records
from slcompile.ir.sign import Document
from slcompile.pipeline import finer_slices, frozen_for_workers
from slcompile.sources import DEFAULT_MAX_BYTES, read_source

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


def read_inputs(inputs: Iterable[str], fmt: str | None, max_bytes: int = DEFAULT_MAX_BYTES
                ) -> tuple[tuple[Document, ...], tuple[str | None, ...]]:
    from slcompile.api import parse

    documents, texts = [], []
    for path in inputs:
        source = read_source(path, max_bytes)
        if source.text is None:
            documents.append(Document(source.name, "unknown", (), (source.problem,)))
        else:
            documents.append(parse(source.text, name=source.name, fmt=fmt))
        texts.append(source.text)
    return tuple(documents), tuple(texts)


def run_batch(documents: Sequence[Document], texts: Sequence[str | None], out_dir: Path, *,
              options, avatar, avatar_key: str, resume_run: bool = False,
              report: Path | None = None, bundle: bool = False,
              bundle_entries: int = BUNDLE_ENTRIES, chunk_entries: int = CHUNK_ENTRIES,
              fail_fast: bool = False, progress: TextIO | None = None,
              show_progress: bool = True) -> Summary:
    """Compile every entry of ``documents`` into ``out_dir`` (see the module docstring)."""
    started = time.monotonic()
    out_dir.mkdir(parents=True, exist_ok=True)
    resume.remove_partials(out_dir)
    total = sum(len(d.entries) for d in documents)
    firsts, position = [], 1
    for document in documents:
        firsts.append(position)
        position += len(document.entries)
    settings = {"layout": LAYOUT, "avatar": avatar_key, "fps": options.fps,
                "speed": options.speed, "left_handed": options.left_handed,
                "sentence": options.sentence, "mesh": options.mesh if bundle else False}
    job = Job(tuple(documents), tuple(texts), tuple(firsts), naming.digits_for(total), out_dir,
              avatar, options, settings, resume_run, chunk_entries)
    if not bundle:
        from slcompile.api import atomic_write

        atomic_write(out_dir / naming.AVATAR_FILE, avatar.emit(()).glb())
    writer = ReportWriter(report)
    tasks = []
    for slot in _slots(documents, bundle_entries if bundle else chunk_entries, bundle,
                       0 if bundle or options.jobs <= 1 else options.jobs):
        if isinstance(slot, Task):
            tasks.append(slot)
        else:  # an input's own record, before its entries
            writer.add(*slot)
    meter = Progress(total, progress, enabled=show_progress)
    stop = _Stop()
    previous = stop.install()
    try:
        stopped = _run(job, tasks, writer, meter, stop, fail_fast, out_dir)
    finally:
        stop.uninstall(previous)
    return Summary(total, writer.tally, time.monotonic() - started, stopped)


def _run(job: Job, tasks: list[Task], writer: ReportWriter, meter: Progress, stop: "_Stop",
         fail_fast: bool, out_dir: Path) -> str | None:
    """Run the tasks, writing each one's records as it finishes and, when the run stops early,
    those of the tasks not heard back from; returns why it stopped early, or None."""
    stopped = None
    done: set[int] = set()
    results = _results(job, tasks, job.options.jobs)
    try:
        for index, records in results:
            with stop.held():  # a task is reported whole and once, whenever a signal comes
                done.add(index)
                writer.add(index, records)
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
        results.close()  # the workers are stopped before their temporary files are swept
        resume.remove_partials(out_dir)
    meter.finish()
    for task in tasks:
        if task.index not in done:
            writer.add(task.index, _not_done(job, task, stopped))
    writer.close()
    return stopped


def _slots(documents: Sequence[Document], size: int, bundle: bool, tail: int = 0):
    """In input order, numbered: (number, [record]) for an input's own problems, and the
    tasks, slices of ``size`` of each input's entries, the last ``tail`` of them (of entry
    files: a task's slice does not change its files) cut as a compile's last parts are
    (:func:`slcompile.pipeline.finer_slices`), so that no worker is left with a whole task
    when the others are done."""
    slots: list = []
    for number, document in enumerate(documents):
        record = _input_record(document)
        if record is not None:
            slots.append([record])
        slots.extend((number, start, min(start + size, len(document.entries)))
                     for start in range(0, len(document.entries), size))
    at = [k for k, slot in enumerate(slots) if isinstance(slot, tuple)][-tail:] if tail else []
    for k in reversed(at):
        number, start, stop = slots[k]
        slots[k:k + 1] = [(number, first, end) for first, end in finer_slices(start, stop)]
    part = 0
    for index, slot in enumerate(slots):
        if isinstance(slot, list):
            yield index, slot
        else:
            part += 1
            yield Task(index, *slot, part if bundle else None)


def _results(job: Job, tasks: list[Task], jobs: int):
    """(task index, records) as tasks finish: in this process, or in ``jobs`` forked ones."""
    set_job(job)
    if jobs <= 1 or len(tasks) <= 1:
        for task in tasks:
            yield run_task(task)
        return
    with frozen_for_workers():  # the workers' collector leaves the inputs alone
        pool = multiprocessing.get_context("fork").Pool(jobs, initializer=_worker_signals,
                                                        maxtasksperchild=TASKS_PER_WORKER)
        try:
            yield from pool.imap_unordered(run_task, tasks, chunksize=1)
            pool.close()
        finally:
            pool.terminate()  # also when stopped: the workers die, their .part files are swept
            pool.join()


def _worker_signals() -> None:
    """Workers leave SIGINT to the main process, which stops them with SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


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
    document = job.documents[task.document]
    reason = "the first failure stopped the run (--fail-fast)" if why == "fail-fast" else \
        f"the run was stopped ({why})"
    entries = document.entries[task.start:task.stop]
    return [written or entry_record(document.name, entry, [errors.error(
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

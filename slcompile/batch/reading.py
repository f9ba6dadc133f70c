"""The inputs of a batch, read in steps and cut into tasks as their entries come
(:class:`Reading`): each task can go to the workers as soon as its entries are read, while the
rest of a large dictionary is still being read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Sequence

from slcompile import errors
from slcompile.batch.report import entry_record
from slcompile.batch.work import Piece, Task
from slcompile.errors import Diagnostic
from slcompile.ir.sign import Document, Entry
from slcompile.pipeline import finer_slices
from slcompile.sources import read_source
from slcompile.syntax import Step, parse_in_steps


@dataclass
class InputRead:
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


class Reading:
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
        self.read: list[InputRead] = []
        self.handed: list[Task] = []
        """Every task handed out, without its piece (:meth:`whole` gives it back)."""
        self.slot_of: dict[int, int] = {}
        """A task's number -> its slot in the report (once every input is read)."""
        self._records: list[tuple[int, list[dict]]] = []

    @property
    def total(self) -> int:
        return sum(len(read.entries) for read in self.read)

    def tasks(self) -> Iterator[Task]:
        held: list[tuple[InputRead, int, int]] = []  # the last slices, not handed out yet
        position = 1
        for number, path in enumerate(self.inputs):
            source = read_source(path, self.max_bytes)
            read = InputRead(number, source.name, source.text, position)
            self.read.append(read)
            steps = parse_in_steps(source.text, name=source.name, fmt=self.fmt) \
                if source.text is not None else \
                [Step.whole(Document(source.name, "unknown", (), (source.problem,)))]
            cut = 0
            for step in steps:
                read.take(step)
                # whole slices as they are read, the input's last (smaller) one at its end
                stop = len(read.entries) if step.document is not None else \
                    cut + (len(read.entries) - cut) // self.size * self.size
                for start in range(cut, stop, self.size):
                    held.append((read, start, min(start + self.size, stop)))
                    yield from self._released(held)
                cut = stop
            position += len(read.entries)
        for read, start, stop in held:
            for first, end in finer_slices(start, stop) if self.tail else [(start, stop)]:
                yield self._hand_out(read, first, end)
        self._number_slots()

    def _released(self, held: list[tuple[InputRead, int, int]]) -> Iterator[Task]:
        """The tasks of the held slices that need not wait any longer, now that the last of
        them is cut: all of them when that one plainly is not among the run's last, else the
        first beyond ``tail``."""
        read, first, end = held[-1]
        if self._not_last(read, end - 1, first):  # nor those before it
            while held:
                yield self._hand_out(*held.pop(0))
        elif len(held) > self.tail:
            yield self._hand_out(*held.pop(0))

    def _not_last(self, read: InputRead, last: int, first: int) -> bool:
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

    def _hand_out(self, read: InputRead, start: int, stop: int) -> Task:
        number = len(self.handed)
        task = Task(number, read.number, start, stop, number + 1 if self.bundle else None,
                    read.piece(start, stop))
        read.tasks.append(number)
        self.handed.append(task._replace(piece=None))  # the workers' copy is the one sent
        return task

    def _number_slots(self) -> None:
        slot = 0
        for read in self.read:
            record = input_record(read.document)
            if record is not None:
                self._records.append((slot, [record]))
                slot += 1
            for number in read.tasks:
                self.slot_of[number] = slot
                slot += 1


def input_record(document: Document) -> dict | None:
    """The record of an input's own problems (or of an input without entries), if any."""
    found = [d for d in document.diagnostics if d.entry is None]
    if not found and document.entries:
        return None
    if not found:
        found = [errors.error("SW410", f"{document.name} has no entries to compile",
                              hint="give FSW or SWU lines or a dictionary with signs")]
    return entry_record(document.name, None, found)

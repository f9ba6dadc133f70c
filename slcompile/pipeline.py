"""The only module that chains the stages: parse -> (lint) -> analyse for ``check``, and on
through resolve and solve for ``compile`` (the caller emits the clips)."""

from __future__ import annotations

import contextlib
import copyreg
import gc
import multiprocessing
from collections import Counter, deque
from concurrent.futures import ProcessPoolExecutor
from types import MappingProxyType
from dataclasses import dataclass
from typing import Any, Callable, Iterator, NamedTuple, Sequence

from slcompile import errors
from slcompile.analyse import analyse
from slcompile.errors import Diagnostic
from slcompile.ir.phonology import Reading
from slcompile.ir.plan import Plan
from slcompile.ir.pose import Clip
from slcompile.ir.sign import Document, Entry, Punctuation, Sign
from slcompile.lexicon.templates import load_templates
from slcompile.native.heap import keep_heap_top
from slcompile.resolve import SignKeyframes, load_keyframes, resolve
from slcompile.solve.body import BodyModel
from slcompile.solve.motion import BATCH, MotionOptions, SolvedSign, solved_one_by_one
from slcompile.solve.sentence import sentence_clip
from slcompile.syntax.lint import lint


class Checked(NamedTuple):
    """A document with the analysis of each of its signs: ``readings[(entry, item)]`` for the
    item-th item (from 0) of entry number ``entry``; diagnostics of every stage, in order."""

    document: Document
    readings: dict[tuple[int, int], Reading]
    pauses: dict[tuple[int, int], float]
    """Seconds of pause of each punctuation item, keyed like ``readings``."""


def check(document: Document, *, left_handed: bool = False) -> Checked:
    linted = lint(document)
    readings: dict[tuple[int, int], Reading] = {}
    pauses: dict[tuple[int, int], float] = {}
    templates = load_templates()
    found = list(linted.diagnostics)
    for entry in linted.entries:
        for position, item in enumerate(entry.items):
            if isinstance(item, Punctuation):
                pauses[(entry.number, position)] = templates.pause(item.symbol.base) or 0.0
            if isinstance(item, Sign):
                reading = analyse(item, left_handed=left_handed, entry=entry.number)
                readings[(entry.number, position)] = reading
                found.extend(reading.diagnostics)
    found.sort(key=lambda d: (d.entry or 0, d.span.start if d.span else -1))
    return Checked(linted._replace(diagnostics=tuple(found)), readings, pauses)


# --- compile: parse -> analyse -> resolve -> solve -> (emit by the caller) -------------------

# Worker processes get their input and give their results by pickle; the frozen data model
# keeps read-only mappings, which pickle as the dicts they wrap.
def _read_only(mapping: dict) -> MappingProxyType:
    return MappingProxyType(mapping)


copyreg.pickle(MappingProxyType, lambda proxy: (_read_only, (dict(proxy),)))

TEXT_FORMATS = frozenset({"fsw", "swu"})
"""Input formats that hold running text: several signs there make a sentence."""
PART_ENTRIES = BATCH
"""Entries compiled together (a worker's share of work at a time; what is held at once): one
solver batch.  A sign's clip does not depend on the signs solved with it
(tests/test_compile_independent.py), so neither do the bytes on how the work is cut."""
AHEAD = 2
"""Parts under way per worker process."""
TAIL_CUTS = 4
"""With worker processes, the last part of each is cut in this many: a worker that is done
takes a small part while the others end theirs, rather than waiting for a whole one."""


@dataclass(frozen=True)
class CompileOptions:
    """What ``compile`` may vary: timing (frames per second, a speed factor), handedness,
    whether texts also get their ``sentence`` clip."""

    fps: float = 30.0
    speed: float = 1.0
    left_handed: bool = False
    sentence: bool = True
    jobs: int = 1
    """Worker processes for the analysis and the solver (1: this process only)."""


class Compiled(NamedTuple):
    """The clips of the documents (one per compiled sign, then ``sentence``), every
    diagnostic by document (in the documents' order), the names of the signs that could
    not be compiled, and by document the keys of the symbols no rule of the analysis
    realises, by entry number (entries with none left out; each is also reported)."""

    clips: tuple[Clip, ...]
    per_document: tuple[tuple[Diagnostic, ...], ...]
    failed: tuple[str, ...]
    unrealised: tuple[dict[int, tuple[str, ...]], ...] = ()

    @property
    def diagnostics(self) -> tuple[Diagnostic, ...]:
        return tuple(d for found in self.per_document for d in found)


class _Part(NamedTuple):
    """A slice of one document's entries to compile, with the clip name of each sign (names
    are given out in input order before the work is split, so they never depend on it)."""

    document: int
    name: str
    format: str
    entries: tuple[Entry, ...]
    names: dict[tuple[int, int], str]


class _Done(NamedTuple):
    document: int
    diagnostics: tuple[Diagnostic, ...]
    clips: tuple  # the clips, or what ``prepare`` made of them
    names: tuple[str, ...]
    signs: tuple[SolvedSign, ...]
    pauses: tuple[float, ...]
    failed: tuple[str, ...]
    unrealised: tuple[tuple[int, tuple[str, ...]], ...]


def compile_documents(documents: Sequence[Document], body: BodyModel,
                      options: CompileOptions = CompileOptions(),
                      keyframes: SignKeyframes | None = None, *,
                      on_clip: Callable[[Any], None] | None = None,
                      prepare: Callable[[Clip], Any] | None = None,
                      names_per_entry: bool = False) -> Compiled:
    """Compile the signs of ``documents`` (in order) into clips on ``body``; with
    ``options.jobs`` > 1 the entries are shared among that many worker processes (the result
    is the same, byte for byte).  With ``on_clip``, each clip goes to it as soon as it is made
    (in order, the ``sentence`` last) and is not kept (``clips`` is then empty): the work is
    done ``PART_ENTRIES`` entries at a time, so memory stays flat in the number of signs
    (except for the signs of a text, which its sentence needs).  With ``prepare`` (picklable),
    each clip is replaced by ``prepare(clip)`` where it is made (in the worker process: what
    comes back may be cheaper to send than the clip) before it is taken or kept.  Signs are
    named uniquely among all the documents' signs, or with ``names_per_entry`` only among
    their entry's (each as compiling that entry alone names it, in clips and diagnostics: for
    a caller writing each entry's clips to a file of its own)."""
    keyframes = keyframes if keyframes is not None else load_keyframes()
    kept: list[Clip] = []
    take = on_clip if on_clip is not None else kept.append
    texts = any(document.format in TEXT_FORMATS for document in documents)
    for_sentence = options.sentence and texts
    per_document: list[list[Diagnostic]] = [list(d.diagnostics) for d in documents]
    unrealised: list[dict[int, tuple[str, ...]]] = [{} for _ in documents]
    solved: list[SolvedSign] = []
    gaps: list[float] = []
    failed: list[str] = []
    taken: set[str] = set()
    for result in _results(_parts(documents, names_per_entry), body, options, keyframes,
                           for_sentence, prepare):
        per_document[result.document].extend(result.diagnostics)
        unrealised[result.document].update(result.unrealised)
        taken.update(result.names)
        for clip in result.clips:
            take(clip)
        if for_sentence:
            solved.extend(result.signs)
            gaps.extend(result.pauses)
        failed.extend(result.failed)
    for found in per_document:
        found.sort(key=lambda d: (d.entry or 0, d.span.start if d.span else -1))
    if for_sentence and len(solved) > 1:
        motion = MotionOptions(fps=options.fps, speed=options.speed)
        sentence = sentence_clip(unique_name("sentence", taken), solved, gaps, body, motion)
        take(prepare(sentence) if prepare is not None else sentence)
    return Compiled(tuple(kept), tuple(tuple(f) for f in per_document), tuple(failed),
                    tuple(unrealised))


def _results(parts: list[_Part], body: BodyModel, options: CompileOptions,
             keyframes: SignKeyframes, for_sentence: bool,
             prepare: Callable[[Clip], Any] | None) -> Iterator[_Done]:
    """Each part compiled, in order: here, or by ``options.jobs`` worker processes with at
    most ``AHEAD`` parts per worker under way (so results never pile up)."""
    if options.jobs <= 1 or len(parts) <= 1:
        for part in parts:
            yield _compile_part(part, body.skeleton, options, for_sentence, prepare,
                                keyframes, body)
        return
    parts = _finer_tail(parts, options.jobs)
    context = multiprocessing.get_context("fork")
    with frozen_for_workers(), ProcessPoolExecutor(
            max_workers=options.jobs, mp_context=context, initializer=_start_worker,
            initargs=(body.skeleton,)) as pool:
        pending: deque = deque()
        for part in parts:
            pending.append(pool.submit(_part_in_worker, part, options, for_sentence, prepare))
            if len(pending) >= AHEAD * options.jobs:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()


@contextlib.contextmanager
def frozen_for_workers() -> Iterator[Callable[[], None]]:
    """While forked workers run: what exists now (the parsed documents above all) kept out of
    the garbage collector's passes, here and in the workers (where a pass would also copy
    every page it touches): Python's advice for fork, :func:`gc.freeze`.  Results coming back
    are then unpickled without passes over the documents (5x faster).  Gives the function
    that freezes what has been made since (a batch reads its inputs after forking).  Left
    alone when the caller keeps objects frozen itself (unfreezing would give them back too)."""
    freeze = gc.get_freeze_count() == 0
    if freeze:
        gc.freeze()
    try:
        yield gc.freeze if freeze else _nothing
    finally:
        if freeze:
            gc.unfreeze()


def _nothing() -> None:
    pass


_WORKER: dict[str, object] = {}
"""In a worker process only: its body model and keyframes, made once by
:func:`_start_worker` (the body model's memo of hand poses then serves every part), and
whether it has settled (:func:`settled_worker`)."""


YOUNG_OBJECTS = 10_000
"""The collector threshold for new objects of the processes slcompile runs (Python's default is
700): a part or a batch task makes millions, most freed by reference counting before a pass
would look at them (with what a worker keeps frozen, :func:`settled_worker`, a batch worker's
collector took 0.06 s of the dev dictionary instead of 0.19 s; ``slcompile batch --jobs 1``
took 6% less CPU)."""


def collect_less() -> None:
    """This process's collector starts a pass after ``YOUNG_OBJECTS`` new objects: for the
    processes slcompile owns (its command line's, its workers), never a library caller's."""
    gc.set_threshold(YOUNG_OBJECTS, *gc.get_threshold()[1:])


def start_worker_process() -> None:
    """What each worker process slcompile forks does first: its heap keeps its top
    (:func:`slcompile.native.heap.keep_heap_top`) and it collects less
    (:func:`collect_less`; the caller's own process is left as it is)."""
    keep_heap_top()
    collect_less()


def settled_worker() -> None:
    """In a worker, after its first part or task: what it keeps for good (the lexicons, the
    body model's memo, an avatar's writer parts) frozen out of the collector's passes, as
    what it inherited already is (once)."""
    if "settled" not in _WORKER:
        gc.freeze()
        _WORKER["settled"] = True


def _start_worker(skeleton) -> None:
    start_worker_process()
    _WORKER["body"] = BodyModel(skeleton)
    _WORKER["keyframes"] = load_keyframes()
    gc.freeze()  # these are kept for the worker's life too


def _part_in_worker(part: _Part, options: CompileOptions, for_sentence: bool,
                    prepare: Callable[[Clip], Any] | None) -> _Done:
    done = _compile_part(part, None, options, for_sentence, prepare)
    settled_worker()
    return done


def _finer_tail(parts: list[_Part], jobs: int) -> list[_Part]:
    """``parts`` with the last ``jobs`` of them cut in ``TAIL_CUTS`` each (the same entries,
    in the same order)."""
    cut = [part._replace(entries=part.entries[first:end])
           for part in parts[-jobs:] for first, end in finer_slices(0, len(part.entries))]
    return parts[:-jobs] + cut if cut else parts


def finer_slices(start: int, stop: int) -> list[tuple[int, int]]:
    """``start:stop`` cut in ``TAIL_CUTS`` slices of one size (the last smaller), the way the
    work's last parts are cut (here, and a batch's last tasks); an empty one kept whole."""
    step = max(1, -(-(stop - start) // TAIL_CUTS))
    return [(first, min(first + step, stop))
            for first in range(start, max(stop, start + 1), step)]


def _parts(documents: Sequence[Document], names_per_entry: bool = False) -> list[_Part]:
    """The documents' entries in slices of ``PART_ENTRIES``, with the clip name of each of
    their signs (given in input order, so that they do not depend on how the work is shared;
    unique among all, or ``names_per_entry`` among their entry's)."""
    taken: set[str] = set()
    number = 0
    parts = []
    for index, document in enumerate(documents):
        for start in range(0, max(1, len(document.entries)), PART_ENTRIES):
            entries = document.entries[start:start + PART_ENTRIES]
            names: dict[tuple[int, int], str] = {}
            for entry in entries:
                if names_per_entry:
                    taken, number = set(), 0
                for position, item in enumerate(entry.items):
                    if isinstance(item, Sign):
                        number += 1
                        names[(entry.number, position)] = unique_name(_name(entry, number),
                                                                      taken)
            parts.append(_Part(index, document.name, document.format, entries, names))
    return parts


class _Planned(NamedTuple):
    """A part checked and resolved: its diagnostics, its plans with the entry number of each,
    the pause before each plan, the signs that could not be compiled and the unrealised
    symbols by entry."""

    found: list[Diagnostic]
    plans: list[Plan]
    entries: list[int]
    pauses: list[float]
    failed: list[str]
    unrealised: list[tuple[int, tuple[str, ...]]]


def _planned(part: _Part, options: CompileOptions, keyframes: SignKeyframes) -> _Planned:
    """Check and resolve one slice of entries."""
    checked = check(Document(part.name, part.format, part.entries, ()),
                    left_handed=options.left_handed)
    done = _Planned(list(checked.document.diagnostics), [], [], [], [], [])
    for entry in part.entries:
        keys = tuple(item.symbols[i].key for position, item in enumerate(entry.items)
                     if isinstance(item, Sign)
                     for i in checked.readings[(entry.number, position)].unrealised)
        if keys:
            done.unrealised.append((entry.number, keys))
        pause = 0.0
        for position, item in enumerate(entry.items):
            if isinstance(item, Punctuation):
                pause += checked.pauses.get((entry.number, position), 0.0)
                continue
            name = part.names[(entry.number, position)]
            reading = checked.readings[(entry.number, position)]
            if not any(s for _, s in reading.timelines):
                done.failed.append(name)
                done.found.append(errors.error(
                    "SW401", f"sign {name} has nothing the body can do", item.span,
                    "write a hand, or a head, face or trunk symbol", entry.number))
                continue
            gloss = entry.glosses[0] if entry.glosses else None
            done.plans.append(resolve(item, reading, name=name, gloss=gloss, entry=entry.id,
                                      keyframes=keyframes))
            done.entries.append(entry.number)
            done.pauses.append(pause)
            pause = 0.0
    return done


def _compile_part(part: _Part, skeleton, options: CompileOptions, for_sentence: bool,
                  prepare: Callable[[Clip], Any] | None = None,
                  keyframes: SignKeyframes | None = None,
                  body: BodyModel | None = None) -> _Done:
    """Check, resolve and solve one slice of entries (in a worker process or in this one);
    the solved signs come back too when a sentence needs them."""
    keyframes = keyframes or _WORKER.get("keyframes") or load_keyframes()
    body = body or _WORKER.get("body") or BodyModel(skeleton)
    planned = _planned(part, options, keyframes)
    clips, names, signs = [], [], []
    for sign, clip in _made(planned.plans, body, options, prepare):
        names.append(sign.plan.name)
        clips.append(clip)
        if for_sentence:
            signs.append(sign)
    return _Done(part.document, tuple(planned.found), tuple(clips), tuple(names), tuple(signs),
                 tuple(planned.pauses), tuple(planned.failed), tuple(planned.unrealised))


def _made(plans: Sequence[Plan], body: BodyModel, options: CompileOptions,
          prepare: Callable[[Clip], Any] | None) -> Iterator[tuple[SolvedSign, Any]]:
    """Each plan's sign, solved, with its clip (or what ``prepare`` makes of it), as soon as
    it is solved: the caller never holds all of a batch's keys, clips and what was prepared of
    them at once."""
    for sign in solved_one_by_one(plans, body, MotionOptions(fps=options.fps,
                                                              speed=options.speed)):
        clip = sign.clip()  # named by its plan
        yield sign, prepare(clip) if prepare is not None else clip


class CompiledEntry(NamedTuple):
    """One entry compiled by :func:`compile_entries`: its clips (or what ``prepare`` made of
    them), the compiler's diagnostics of it (in source order; the parser's are the
    document's) and the keys of its symbols that no rule of the analysis realises."""

    entry: Entry
    clips: tuple
    diagnostics: tuple[Diagnostic, ...]
    unrealised: tuple[str, ...]


def compile_entries(document: Document, body: BodyModel,
                    options: CompileOptions = CompileOptions(),
                    keyframes: SignKeyframes | None = None, *,
                    prepare: Callable[[Clip], Any] | None = None) -> Iterator[CompiledEntry]:
    """Each entry of ``document`` compiled in this process, in order, as soon as its clips are
    made (``PART_ENTRIES`` entries solved together, none held once handed out): for a caller
    that writes each entry on its own, as a batch does.  No ``sentence`` is made, and the
    signs are named as compiling each entry alone names them (``names_per_entry``)."""
    keyframes = keyframes if keyframes is not None else load_keyframes()
    for part in _parts([document], names_per_entry=True):
        planned = _planned(part, options, keyframes)
        by_entry: dict[int, list[Diagnostic]] = {e.number: [] for e in part.entries}
        for diagnostic in planned.found:
            if diagnostic.entry not in by_entry:
                raise ValueError(f"a diagnostic of no entry of the part: {diagnostic.code}")
            by_entry[diagnostic.entry].append(diagnostic)
        unrealised = dict(planned.unrealised)
        planned_signs = Counter(planned.entries)  # the plans are in entry order
        made = _made(planned.plans, body, options, prepare)
        for entry in part.entries:
            clips = tuple(next(made)[1] for _ in range(planned_signs[entry.number]))
            found = sorted(by_entry[entry.number], key=lambda d: d.span.start if d.span else -1)
            yield CompiledEntry(entry, clips, tuple(found),
                                unrealised.get(entry.number, ()))


def _name(entry: Entry, number: int) -> str:
    if entry.glosses and entry.glosses[0].strip():
        return entry.glosses[0].strip()
    if entry.id:
        return str(entry.id)
    return f"sign-{number}"


def unique_name(name: str, taken: set[str]) -> str:
    """``name``, or ``name-2``, ``name-3``... the first not in ``taken`` (which it joins)."""
    candidate, n = name, 1
    while candidate in taken:
        n += 1
        candidate = f"{name}-{n}"
    taken.add(candidate)
    return candidate

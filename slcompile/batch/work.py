"""One batch task, in a worker process or in the main one: compile a slice of entries and
write each entry's .glb (or the slice's bundle) as soon as it is made.

A task is a slice of one input's entries (``--chunk-entries``, the run's last ones smaller when
there are several workers; or a bundle's part, the same whatever ``--jobs`` is), and it carries
what its worker needs of the input (:class:`Piece`): workers are forked before the inputs are
read.  A sign's clip does not depend on the signs solved with it, and an entry's signs are
named as if it were compiled alone (:func:`slcompile.pipeline.compile_entries`), so each
entry's file and report line are, byte for byte, what compiling that entry alone gives, on the
avatar's skeleton: its clip is named by its gloss, else its id, else ``sign-1`` (clips of a
bundle get ``-2``, ``-3``... when names repeat).  Entries with one sign are compiled together
(each clip staged for its file as it is solved, the files written once the task is solved); an
entry with several (a text) alone, with its ``sentence``; an entry without a sign is reported
(SW410); an entry whose file a resumed run finds whole is not compiled again.  A failure inside
the compiler makes the entries not handed out yet compile one by one, so that only the entry
that causes it is lost (SW411).
"""

from __future__ import annotations

import dataclasses
import io
import multiprocessing
import threading
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable, Iterator, NamedTuple, Sequence

from slcompile import errors
from slcompile.api import atomic_write
from slcompile.batch import naming, resume
from slcompile.batch.report import entry_record, status_of
from slcompile.compiler import emit_on
from slcompile.emit.animation import StagedAnimation
from slcompile.emit.gltf import GltfOutput, head
from slcompile.emit.writer import GltfWriter, json_text
from slcompile.errors import Diagnostic
from slcompile.ir.pose import Clip
from slcompile.ir.sign import Document, Entry
from slcompile.pipeline import unique_name
from slcompile.solve.motion import BATCH

CHUNK_ENTRIES = BATCH
"""Entries compiled together (one solver batch) by default: a task, when not bundling.  The
solver's cost is much of it per batch (on the dev dictionary with --jobs 2, 256 took 1.6 s
more CPU than 512; see ``BATCH`` for 768).  Each clip is made ready for its file as it is
solved, so a task holds its clips' staged bytes rather than their keys (at 512 the process
tree's peak went from 303 MB to 279 MB by that)."""


class Piece(NamedTuple):
    """What a task's worker needs of its input: the input's name and format, the task's
    entries with the parser's diagnostics of them, each entry's source text (for the
    fingerprints) and the run-wide position (from 1) of the first of them."""

    name: str
    format: str
    entries: tuple[Entry, ...]
    diagnostics: tuple[Diagnostic, ...]
    texts: tuple[str, ...]
    first: int


class Task(NamedTuple):
    index: int
    """The task's number, in the order tasks are handed out."""
    document: int
    start: int
    stop: int
    bundle: int | None
    """The bundle part (from 1) this task writes, or None for one file per entry."""
    piece: Piece | None
    """What its worker needs of the input (None in the runner's list of tasks handed out)."""


class Width:
    """The width entry numbers are padded to in file names (:func:`naming.digits_for` of the
    run's total), known once every input is read: set by the main process and, with
    ``shared``, waited for by workers forked before that (in memory fork shares)."""

    def __init__(self, shared: bool = False):
        if shared:
            context = multiprocessing.get_context("fork")
            self._digits, self._known = context.RawValue("i", 0), context.Event()
        else:
            self._digits, self._known = SimpleNamespace(value=0), threading.Event()

    def set(self, digits: int) -> None:
        self._digits.value = digits
        self._known.set()

    def get(self) -> int:
        self._known.wait()
        return self._digits.value


@dataclasses.dataclass(frozen=True, eq=False)
class Job:
    """What every task of a run shares (given to worker processes by fork)."""

    width: Width
    out_dir: Path
    avatar: Any
    options: Any
    """The slcompile.api.Options of the run."""
    settings: dict
    """What goes into every fingerprint besides the entries."""
    resume: bool
    chunk_entries: int = CHUNK_ENTRIES
    """Entries solved together (a task's entries, or a bundle's, this many at a time)."""


_STATE: dict = {}
"""The run's :class:`Job`, set by the runner just before it forks its workers, which inherit
it: a module variable because fork shares the avatar, its memo and the run's :class:`Width`
this way, without pickling them for every task."""


def set_job(job: Job) -> None:
    _STATE.clear()
    _STATE["job"] = job


def run_task(task: Task) -> tuple[int, list[dict]]:
    """The report records of the task's entries (after writing their outputs)."""
    job: Job = _STATE["job"]
    if task.bundle is None:
        return task.index, _entry_files(job, task.piece)
    return task.index, _bundle(job, task, task.piece)


def written_records(job: Job, task: Task) -> list[dict | None]:
    """For a task a stopped run did not hear back from: the record of each entry whose file
    was written whole (read back from its stamp), else None."""
    piece = task.piece
    if task.bundle is not None:
        return [None] * len(piece.entries)
    reused = _reused(piece, _paths(job, piece), _prints(job, piece))
    return [{**reused[k], "resumed": job.resume} if k in reused else None
            for k in range(len(piece.entries))]


def _prints(job: Job, piece: Piece) -> list[str]:
    """The fingerprint of each of the piece's entries (stamped in its file)."""
    return [resume.fingerprint(job.settings, [_entry_input(piece, k)])
            for k in range(len(piece.entries))]


def _reused(piece: Piece, paths: Sequence[Path], prints: Sequence[str]) -> dict[int, dict]:
    """The resumed record of each of the piece's entries (by place) whose file is whole and
    made from the same input, options and version (its stamp says so)."""
    reused = {}
    for k, (entry, path, print_) in enumerate(zip(piece.entries, paths, prints)):
        core = _entry_core(resume.reusable(path, print_))
        if core is not None:
            reused[k] = _resumed(piece, entry, core, path)
    return reused


def _paths(job: Job, piece: Piece) -> list[Path]:
    """The files of the piece's entries (once the run's width is known)."""
    digits = job.width.get()
    return [job.out_dir / naming.entry_file_name(piece.first + k, entry, digits)
            for k, entry in enumerate(piece.entries)]


def _entry_files(job: Job, piece: Piece) -> list[dict]:
    entries = piece.entries
    prints = _prints(job, piece)
    paths = _paths(job, piece) if job.resume else None  # else named once compiled
    records = _reused(piece, paths, prints) if paths is not None else {}
    todo = [k for k in range(len(entries)) if k not in records]
    started = time.perf_counter()
    # the files written once the task is solved: writing each one as soon as its clip was
    # solved (no clips held) took the dev dictionary 0.5 s longer with --jobs 2 (10.7 s
    # against 10.2 s), the solver's and the writer's work interleaved sign by sign
    compiled = list(_compile(job, piece, [entries[k] for k in todo], _stager(job)))
    paths = paths or _paths(job, piece)
    own = 0.0  # the seconds of writing the files: the rest is the entries' share of compiling
    written = []
    for k, (clips, found, unrealised) in zip(todo, compiled):
        mark = time.perf_counter()
        found = list(found)
        output = size = None
        if clips:
            core = _core(found, True, unrealised)
            data = _skeleton_glb(job, clips, {"fingerprint": prints[k], "records": [core]})
            try:
                atomic_write(paths[k], data)
                output, size = str(paths[k]), len(data)
            except OSError as exc:
                found.append(errors.error("SW413", f"cannot write {paths[k]}: {exc.strerror}",
                                          entry=entries[k].number))
        seconds = time.perf_counter() - mark
        own += seconds
        written.append((k, found, output, size, seconds, unrealised))
    share = (time.perf_counter() - started - own) / max(1, len(todo))
    for k, found, output, size, seconds, unrealised in written:
        records[k] = entry_record(piece.name, entries[k], found, output=output, size=size,
                                  seconds=share + seconds, unrealised=unrealised)
    return [records[k] for k in range(len(entries))]


def _bundle(job: Job, task: Task, piece: Piece) -> list[dict]:
    entries = piece.entries
    path = job.out_dir / naming.bundle_file_name(task.bundle)
    print_ = resume.fingerprint({**job.settings, "bundle": task.bundle},
                                [_entry_input(piece, k) for k in range(len(entries))])
    stamp = resume.reusable(path, print_) if job.resume else None
    if stamp is not None and len(stamp.get("records", ())) == len(entries):
        return [_resumed(piece, e, core, path) for e, core in zip(entries, stamp["records"])]
    started = time.perf_counter()
    clips: list[Clip] = []
    taken: set[str] = set()
    cores, founds, unrealised_of, has_clips = [], [], [], []
    chunk = job.chunk_entries
    for start in range(0, len(entries), chunk):
        chunk_entries = entries[start:start + chunk]
        for entry, (entry_clips, found, unrealised) in zip(
                chunk_entries, list(_compile(job, piece, chunk_entries))):
            clips.extend(_bundle_names(entry_clips, taken))
            founds.append(list(found))
            unrealised_of.append(unrealised)
            has_clips.append(bool(entry_clips))
            cores.append(_core(found, bool(entry_clips), unrealised))
    output = size = None
    if clips:
        gltf, _ = emit_on(job.avatar, clips, mesh=job.options.mesh)
        data = _glb(gltf, {"fingerprint": print_, "records": cores})
        try:
            atomic_write(path, data)
            output, size = str(path), len(data)
        except OSError as exc:
            founds = [f + [errors.error("SW413", f"cannot write {path}: {exc.strerror}",
                                        entry=e.number)] for f, e in zip(founds, entries)]
    share = (time.perf_counter() - started) / max(1, len(entries))
    return [entry_record(piece.name, entry, found, output=output if has else None,
                         size=size if has else None, seconds=share, unrealised=unrealised)
            for entry, found, has, unrealised in zip(entries, founds, has_clips, unrealised_of)]


# --- compiling ---------------------------------------------------------------------------

def _compile(job: Job, piece: Piece, entries: Sequence[Entry],
             staged: Callable[[Clip], StagedAnimation] | None = None
             ) -> Iterator[tuple[tuple[Any, ...], tuple[Diagnostic, ...], list[str]]]:
    """Each entry's clips (as compiling it alone names them), diagnostics and unrealised
    symbols (their keys), in order, each as soon as it is compiled; with ``staged``
    (:meth:`GltfWriter.stager`), each clip made ready for a writer as it is solved.  Entries
    with one sign are solved together; should that fail, those not handed out yet are
    compiled one by one, so that only the entry that causes it is lost."""
    parsed: dict[int | None, list[Diagnostic]] = {}
    for diagnostic in piece.diagnostics:
        parsed.setdefault(diagnostic.entry, []).append(diagnostic)
    single = [e for e in entries if len(e.signs) == 1]
    together = _compile_together(job, piece, parsed, single, staged) if single else None
    for entry in entries:
        if together is not None and len(entry.signs) == 1:
            try:
                yield next(together)
                continue
            except Exception:  # noqa: BLE001 - find the entry that fails, keep the others
                together = None
        yield _compile_alone(job, piece, tuple(parsed.get(entry.number, ())), entry, staged)


def _compile_together(job: Job, piece: Piece, parsed: dict, entries: Sequence[Entry],
                      staged: Callable[[Clip], StagedAnimation] | None) -> Iterator[tuple]:
    from slcompile.pipeline import compile_entries

    for done in compile_entries(Document(piece.name, piece.format, tuple(entries), ()),
                                _body(job), job.options.pipeline_options(sentence=False, jobs=1),
                                prepare=staged):
        found = tuple(parsed.get(done.entry.number, ())) + done.diagnostics
        if any(d.code == "SW401" for d in found) != (not done.clips) or len(done.clips) > 1:
            raise RuntimeError("clips and entries do not match")  # compiled one by one
        yield done.clips, _sorted(found), list(done.unrealised)


def _compile_alone(job: Job, piece: Piece, found: tuple[Diagnostic, ...], entry: Entry,
                   staged: Callable[[Clip], StagedAnimation] | None):
    """The entry compiled by itself, ``found`` the parser's diagnostics of it."""
    from slcompile.pipeline import compile_documents

    if not entry.signs and any(d.is_error for d in found):
        return (), _sorted(found), []  # its errors say why it has no sign
    if not entry.signs:
        return (), _sorted(found + (errors.error(
            "SW410", f"entry {entry.id or entry.number} has nothing to compile: no sign",
            entry.span, "give the entry a sign (FSW) term", entry.number),)), []
    try:
        compiled = compile_documents([Document(piece.name, piece.format, (entry,), ())],
                                     _body(job), job.options.pipeline_options(jobs=1),
                                     prepare=staged)
    except Exception as exc:  # noqa: BLE001 - reported for this entry, the run goes on
        found += (errors.error(
            "SW411", f"internal error compiling entry {entry.id or entry.number}: "
            f"{type(exc).__name__}: {exc}", entry.span,
            "please report this with the entry's text", entry.number),)
        return (), _sorted(found), _unrealised(job, entry)
    return (tuple(compiled.clips), _sorted(found + compiled.diagnostics),
            list(compiled.unrealised[0].get(entry.number, ())))


def _body(job: Job):
    from slcompile.compiler import body_model

    return body_model(job.avatar)


def _sorted(found) -> tuple[Diagnostic, ...]:
    return tuple(sorted(found, key=lambda d: (d.span.start if d.span else -1)))


def _bundle_names(clips: Sequence[Clip], taken: set[str]) -> list[Clip]:
    """An entry's clips named uniquely in their bundle (``-2``, ``-3``... in input order),
    the names a ``sentence`` lists of its signs renamed with them."""
    names = {clip.name: unique_name(clip.name, taken) for clip in clips}
    renamed = []
    for clip in clips:
        extras = clip.extras
        if "signs" in extras:
            extras = {**extras, "signs": tuple({**sign, "name": names.get(sign["name"],
                                                                          sign["name"])}
                                               for sign in extras["signs"])}
        renamed.append(clip if names[clip.name] == clip.name and extras is clip.extras else
                       dataclasses.replace(clip, name=names[clip.name], extras=extras))
    return renamed


# --- records and stamps ------------------------------------------------------------------

def _entry_input(piece: Piece, k: int) -> dict:
    """What the fingerprint of the piece's ``k``-th entry is made of."""
    entry = piece.entries[k]
    return {"text": piece.texts[k], "format": piece.format, "entry": entry.number,
            "offset": entry.span.start}


def _unrealised(job: Job, entry: Entry) -> list[str]:
    """Keys of the symbols of the entry's signs that no rule of the analysis realises, by
    analysing them again (for an entry the compiler failed on; the others have them from
    the compiler)."""
    from slcompile.analyse import analyse

    keys = []
    for sign in entry.signs:
        try:
            reading = analyse(sign, left_handed=job.options.left_handed, entry=entry.number)
        except Exception:  # noqa: BLE001 - the analysis itself failed: SW411 says so
            continue
        keys.extend(sign.symbols[i].key for i in reading.unrealised)
    return keys


def _entry_core(stamp: dict | None) -> dict | None:
    """The record core in one entry's stamp, if the stamp is whole."""
    records = stamp.get("records") if stamp is not None else None
    if isinstance(records, list) and len(records) == 1 and isinstance(records[0], dict) and \
            {"status", "diagnostics", "unrealised", "written"} <= set(records[0]):
        return records[0]
    return None


def _core(found, has_output: bool, unrealised: list[str]) -> dict:
    """What a resumed run reports of an entry, from its output's stamp."""
    diagnostics = [d.as_dict() for d in found]
    return {"status": status_of(diagnostics, has_output), "diagnostics": diagnostics,
            "unrealised": unrealised, "written": has_output}


def _resumed(piece: Piece, entry: Entry, core: dict, path: Path) -> dict:
    has_output = bool(core.get("written"))
    return entry_record(piece.name, entry, core["diagnostics"],
                        output=str(path) if has_output else None,
                        size=path.stat().st_size if has_output else None,
                        unrealised=core["unrealised"], resumed=True, status=core["status"])


def _stager(job: Job) -> Callable[[Clip], StagedAnimation]:
    """What makes a clip ready for :func:`_skeleton_glb`'s writer (made once per avatar)."""
    return _skeleton_parts(job)[2]


def _skeleton_parts(job: Job):
    """The skeleton's head (document, buffer, nodes), its members serialised once, the
    writer's stager and its frames, kept in the avatar's memo: the same for every entry's
    file."""
    memo = getattr(job.avatar, "memo", {})
    if "skeleton_head" not in memo:
        memo["skeleton_head"] = head(job.avatar.skeleton)
        # the skeleton's nodes, skin and scene, the same in every file: serialised once
        document = memo["skeleton_head"][0]
        memo["skeleton_json"] = {key: (document[key], json_text(document[key]))
                                 for key in ("nodes", "skins", "scenes")}
        memo["skeleton_stager"] = GltfWriter(*memo["skeleton_head"]).stager()
        memo["skeleton_frames"] = {}
    return (memo["skeleton_head"], memo["skeleton_json"], memo["skeleton_stager"],
            memo["skeleton_frames"])


def _skeleton_glb(job: Job, clips: Sequence[StagedAnimation], stamp: dict) -> bytes:
    """The .glb of ``emit_gltf(skeleton, clips)`` (clips made ready by :func:`_stager`) with
    ``stamp`` in its asset, written straight from the clip-by-clip writer, with the
    skeleton's part of the file made once per avatar rather than once per entry (the heads
    differ only in their assets, which are given to the writer as text: the writers share
    the head's JSON cut at what they fill in)."""
    (document, blob, index), known, _, frames = _skeleton_parts(job)
    stamped = resume.stamped(document, stamp)
    writer = GltfWriter(stamped, blob, index, frames=frames)
    for clip in clips:
        writer.add_staged(clip)
    out = io.BytesIO()
    writer.write(out, known={**known, "asset": (stamped["asset"], json_text(stamped["asset"]))})
    return out.getvalue()


def _glb(gltf: GltfOutput, stamp: dict) -> bytes:
    return GltfOutput(resume.stamped(gltf.document, stamp), gltf.blob, gltf.known).glb()

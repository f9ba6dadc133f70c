"""Adding clips to a glTF one at a time, in memory or spooled to disk: :class:`GltfWriter`.

Owns the animation part of the file's layout and its serialisation.  The writer starts from a
*head* (the glTF JSON and buffer of the skeleton, skin, mesh and morph targets, which
:func:`slcompile.emit.gltf.emit_gltf` builds) and appends each clip's arrays to two shared
bufferViews after it, ``animation-input`` (times) and ``animation-output`` (values), and its
accessors and animation object to the document.  Identical arrays among the last
``RECENT_ARRAYS`` written share one accessor.  A clip comes as it is (:meth:`add`) or made
ready for the file where it was solved (:meth:`add_staged`, with :meth:`stager`'s
:func:`~slcompile.emit.animation.staged_animation`: the animation's JSON text but for its
accessor indices).

The accessors' and animations' JSON is kept as text, written directly (the staged
animation's: the json module would cost more than the rest of the writer).
With ``spool=True`` it goes, with the arrays, to temporary files as it is made, so that
memory stays flat however many clips a file holds; :meth:`write` then streams the .glb (or
.gltf) out.  Without it everything is kept in memory for :meth:`result`.  Both give the same
bytes: the JSON is compact with sorted keys (as :func:`json_text` writes it) and the pieces
are spliced into it in the same order.
"""

from __future__ import annotations

import base64
import functools
import io
import itertools
import json
import re
import struct
import tempfile
from collections.abc import Callable, Mapping
from json.encoder import encode_basestring
from types import MappingProxyType
from typing import Any, BinaryIO

from slcompile.emit.animation import (INPUT_VIEW, OUTPUT_VIEW, StagedAnimation,
                                      staged_animation)
from slcompile.emit.buffers import ALIGNMENT
from slcompile.ir.pose import Clip, ClipError

RECENT_ARRAYS = 65536
"""How many recently written arrays are remembered for sharing (bounded: memory stays flat)."""
COPY_BYTES = 1 << 20
DATA_URI = "data:application/octet-stream;base64,"


def json_text(value: Any) -> str:
    """The glTF's JSON form: compact, sorted keys, no NaN, UTF-8 text as it is.  Frozen JSON
    data (:func:`slcompile.ir.pose.freeze_json`: read-only mappings, tuples) is written as
    the dicts and lists it stands for."""
    return _ENCODER.encode(value)


def _as_dict(value: Any) -> dict:
    if type(value) is MappingProxyType or isinstance(value, Mapping):  # frozen extras first
        return dict(value)
    raise TypeError(f"{type(value).__name__} cannot be written as JSON")


_ENCODER = json.JSONEncoder(sort_keys=True, separators=(",", ":"), allow_nan=False,
                            ensure_ascii=False, default=_as_dict)
"""What ``json.dumps`` with these options makes for each call, made once (it keeps no state
between calls: a clip's name and extras are written many thousand times in a batch)."""


def json_text_spliced(value: Mapping[str, Any], known: Mapping[str, tuple[Any, str]]) -> str:
    """:func:`json_text` of a JSON object with the text of members serialised before spliced
    in: ``known[key] = (member, json_text(member))``, used where ``value[key]`` is that very
    object (the same bytes, without serialising a skeleton's nodes once per file)."""
    pieces = _framed(lambda mark: (dict(value), []), known)
    return "".join(piece if isinstance(piece, str) else known[piece[0]][1] for piece in pieces)


def _framed(build: Callable[[Callable[[str], str]], tuple[dict, list[str]]],
            known: Mapping[str, tuple[Any, str]]) -> list[str | tuple[str]]:
    """The JSON text of the document ``build(mark)`` gives, cut where the members it names go
    (it puts ``mark(name)`` there) and where each member of ``known`` (as
    :func:`json_text_spliced` takes them) is: its pieces in order, ``(name,)`` at each cut.
    The marks are chosen to occur nowhere else in the document's JSON (a batch stamp's extras
    could hold any string)."""
    pieces = None
    for attempt in itertools.count():
        suffix = str(attempt) if attempt else ""

        def mark(name: str) -> str:
            return f"\u0001{name}{suffix}"

        document, placed = build(mark)
        spliced = [key for key, (member, _) in known.items() if document.get(key) is member]
        document = {**document, **{key: mark(key) for key in spliced}}
        pieces = _cut_at_marks(json_text(document),
                               {name: mark(name) for name in placed + spliced})
        if pieces is not None:
            break
    return pieces


def _cut_at_marks(text: str, marks: Mapping[str, str]) -> list[str | tuple[str]] | None:
    """``text`` (JSON) cut where the JSON string of each of ``marks`` (name -> mark) is: its
    pieces in order, ``(name,)`` where the mark was; None unless every mark is there once."""
    written = {encode_basestring(mark): name for name, mark in marks.items()}  # as json_text
    if any(text.count(mark) != 1 for mark in written):
        return None
    if not written:
        return [text]
    cut = re.split("(" + "|".join(map(re.escape, written)) + ")", text)
    return [piece if k % 2 == 0 else (written[piece],) for k, piece in enumerate(cut)]


class _Store:
    """Bytes appended in order, in memory or in a temporary file."""

    def __init__(self, spool: bool) -> None:
        # a large buffer: a clip appends a few small pieces, each would be a system call
        self.file: BinaryIO = tempfile.TemporaryFile(buffering=COPY_BYTES) if spool \
            else io.BytesIO()
        self.size = 0

    def append(self, data: bytes) -> None:
        self.file.write(data)
        self.size += len(data)

    def copy_to(self, out: BinaryIO) -> None:
        for chunk in self.chunks():
            out.write(chunk)

    def chunks(self):
        """The bytes so far, a megabyte at a time (appending may go on afterwards)."""
        self.file.seek(0)
        while chunk := self.file.read(COPY_BYTES):
            yield chunk
        self.file.seek(0, io.SEEK_END)

    def close(self) -> None:
        self.file.close()


class _Items:
    """The JSON objects of one top-level array as their comma-joined text (each item's
    ``json_text``), in memory or on disk."""

    def __init__(self, spool: bool) -> None:
        self.text = _Store(spool)
        self.count = 0

    def extend(self, texts: list[str]) -> None:
        if not texts:
            return
        self.text.append((b"," if self.count else b"") + ",".join(texts).encode())
        self.count += len(texts)

    def value(self) -> str:
        """The text so far (of a writer in memory)."""
        return self.text.file.getvalue().decode()

    def close(self) -> None:
        self.text.close()


class GltfWriter:
    """A glTF being written: the head ``document`` (JSON without ``buffers``; not changed) and
    ``blob`` (its buffer, a multiple of 4 bytes), nodes by joint name in ``index``."""

    def __init__(self, document: Mapping[str, Any], blob: bytes, index: Mapping[str, int], *,
                 spool: bool = False, frames: dict | None = None) -> None:
        """``frames``: where :meth:`write` keeps the head's JSON text cut at the members it
        fills in (and the text of the head's own accessors), to share it between writers
        whose heads are the same but for the members they pass as ``known`` (a batch's entry
        files, whose heads differ in their stamps)."""
        if len(blob) % ALIGNMENT:
            raise ValueError("the head buffer must be a multiple of 4 bytes")
        self._head = dict(document)
        self._blob = blob
        self._index = index
        self._views = {INPUT_VIEW: _Store(spool), OUTPUT_VIEW: _Store(spool)}
        self._view_number = {INPUT_VIEW: len(document["bufferViews"]),
                             OUTPUT_VIEW: len(document["bufferViews"]) + 1}
        self._accessors = _Items(spool)
        self._animations = _Items(spool)
        self._first = len(document["accessors"])
        self._spool = spool
        self._recent: dict[bytes, int] = {}
        self._names: set[str] = set()
        self._frames = {} if frames is None else frames

    def __enter__(self) -> GltfWriter:
        return self

    def __exit__(self, *_) -> None:
        self.close()

    @property
    def clips(self) -> int:
        return self._animations.count

    def add(self, clip: Clip) -> None:
        """Append one clip (ClipError for a name used before or a joint the skeleton lacks;
        then nothing of it is written)."""
        self.add_staged(staged_animation(clip, self._index, json_text))

    def stager(self) -> Callable[[Clip], StagedAnimation]:
        """What makes a clip ready for :meth:`add_staged` (a picklable callable: it may run
        in another process, where the clip is solved)."""
        return functools.partial(staged_animation, index=dict(self._index), text_of=json_text)

    def add_staged(self, staged: StagedAnimation) -> None:
        """Append one clip made ready by :meth:`stager` (ClipError for a name used before;
        then nothing of it is written): its arrays that are not among the recent ones go to
        the end of their views, each with a new accessor."""
        if staged.name in self._names:
            raise ClipError(f"clip name {staged.name!r} is used twice; names must be unique")
        recent = self._recent
        sizes = {view: store.size for view, store in self._views.items()}
        pieces: dict[str, list] = {view: [] for view in self._views}
        view_number = self._view_number
        accessors: list[str] = []
        numbers: list[int] = []
        first_number = self._first + self._accessors.count
        data = memoryview(staged.data)
        start = 0
        for key, view, end, accessor in staged.arrays:
            number = recent.get(key)
            if number is None:
                size = end - start
                accessors.append(accessor % (view_number[view], sizes[view]))
                pieces[view].append(data[start:end])
                if size % ALIGNMENT:
                    pieces[view].append(b"\0" * (-size % ALIGNMENT))
                sizes[view] += size + (-size % ALIGNMENT)
                number = first_number + len(accessors) - 1
            numbers.append(number)
            start = end
        for view, store in self._views.items():
            store.append(b"".join(pieces[view]))
        self._accessors.extend(accessors)
        # the new arrays are remembered, the oldest forgotten past RECENT_ARRAYS (none of the
        # new ones: a clip has far fewer)
        for array, number in zip(staged.arrays, numbers):
            if number >= first_number:
                recent[array[0]] = number
        for _ in range(len(recent) - RECENT_ARRAYS):
            del recent[next(iter(recent))]
        self._animations.extend([staged.text_with(numbers)])
        self._names.add(staged.name)

    # --- the finished file -------------------------------------------------------------

    def _document(self, accessors: Any, animations: Any, views: Any = None) -> dict:
        document = dict(self._head)
        document["accessors"] = accessors
        if self._animations.count:
            document["animations"] = animations
        document["bufferViews"] = self._buffer_views() if views is None else views
        return document

    def _buffer_views(self) -> list[dict]:
        """The head's bufferViews, then the animations' two (when there are clips)."""
        views = list(self._head["bufferViews"])
        if self._animations.count:
            offset = len(self._blob)
            for view in (INPUT_VIEW, OUTPUT_VIEW):
                views.append({"buffer": 0, "byteOffset": offset,
                              "byteLength": self._views[view].size})
                offset += self._views[view].size
        return views

    @property
    def _length(self) -> int:
        return len(self._blob) + sum(store.size for store in self._views.values())

    def result(self) -> tuple[dict, bytes, dict[str, tuple[Any, str]]]:
        """The whole document (without ``buffers``), buffer and the text of its accessors
        and animations (as :func:`json_text_spliced` takes it: the file is written without
        serialising them again), in memory (not spooled)."""
        if self._spool:
            raise ValueError("a spooled writer has no result in memory; use write()")
        known: dict[str, tuple[Any, str]] = {}
        for key, text in (("accessors", self._accessors_text(self._accessors.value())),
                          ("animations", f"[{self._animations.value()}]")):
            known[key] = (json.loads(text), text)
        document = self._document(known["accessors"][0], known["animations"][0])
        blob = self._blob + b"".join(store.file.getvalue() for store in self._views.values())
        return document, blob, known

    def _accessors_text(self, added: str) -> str:
        """The accessors' JSON text: the head's, then ``added`` (the writer's)."""
        head = ",".join(json_text(a) for a in self._head["accessors"])
        return f"[{head}{',' if head and added else ''}{added}]"

    def write(self, out: BinaryIO, fmt: str = "glb",
              known: Mapping[str, tuple[Any, str]] | None = None) -> int:
        """Write the file to ``out`` as .glb or (``fmt="gltf"``) .gltf text with the buffer as
        a data URI; returns the bytes written.  ``known``: members of the head serialised
        before (as :func:`json_text_spliced` takes them)."""
        if fmt not in ("glb", "gltf"):
            raise ValueError("fmt must be glb or gltf")
        placed = ["accessors", *(["animations"] if self._animations.count else []),
                  "bufferViews", "buffers"]
        known = known or {}
        spliced = tuple(key for key, (member, _) in known.items() if self._head.get(key) is member)

        def build(mark: Callable[[str], str]) -> tuple[dict, list[str]]:
            return ({**self._document(mark("accessors"), mark("animations"),
                                      mark("bufferViews")), "buffers": mark("buffers")}, placed)

        # the frame does not depend on the clips: only on which members are filled in
        frame_key = (bool(self._animations.count), spliced)
        if frame_key not in self._frames:
            self._frames[frame_key] = _framed(build, known)
        pieces: list[bytes | _Store | tuple] = []
        for piece in self._frames[frame_key]:
            if isinstance(piece, str):
                pieces.append(piece.encode())
            elif piece[0] == "accessors":
                head = self._frames.get("head accessors")  # the head's own: the same in all
                if head is None:
                    head = self._frames["head accessors"] = self._accessors_text("")
                joiner = "," if len(head) > 2 and self._accessors.count else ""
                pieces.append((head[:-1] + joiner).encode())
                pieces.append(self._accessors.text)
                pieces.append(b"]")
            elif piece[0] == "animations":
                pieces.append(b"[")
                pieces.append(self._animations.text)
                pieces.append(b"]")
            elif piece[0] == "bufferViews":
                pieces.append(json_text(self._buffer_views()).encode())
            elif piece[0] == "buffers":  # [{"byteLength":..., "uri": the data as base64}]
                pieces.append(b'[{"byteLength":%d' % self._length)
                if fmt == "gltf":
                    pieces.extend([b',"uri":"' + DATA_URI.encode(), ("base64",), b'"'])
                pieces.append(b"}]")
            else:
                pieces.append(known[piece[0]][1].encode())
        base64_size = 4 * -(-self._length // 3)
        size = sum(_size(p, base64_size) for p in pieces)
        if fmt == "gltf":
            for piece in pieces:
                self._put(out, piece)
            out.write(b"\n")
            return size + 1
        padding = -size % 4
        total = 12 + 8 + size + padding + 8 + self._length
        head = struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", size + padding,
                                                                     b"JSON")
        binary = b" " * padding + struct.pack("<I4s", self._length, b"BIN\0")
        if not self._spool:  # in memory (a batch's small files): written in one piece
            out.write(b"".join([head, *(p if isinstance(p, bytes) else p.file.getvalue()
                                        for p in pieces), binary, self._blob,
                                *(store.file.getvalue() for store in self._views.values())]))
            return total
        out.write(head)
        for piece in pieces:
            self._put(out, piece)
        out.write(binary)
        out.write(self._blob)
        for store in self._views.values():
            store.copy_to(out)
        return total

    def _put(self, out: BinaryIO, piece) -> None:
        if isinstance(piece, bytes):
            out.write(piece)
        elif isinstance(piece, _Store):
            piece.copy_to(out)
        else:  # the buffer as base64, encoded in runs of whole 3-byte groups
            carry = b""
            for chunk in self._buffer_chunks():
                chunk = carry + chunk
                cut = len(chunk) - len(chunk) % 3
                out.write(base64.b64encode(chunk[:cut]))
                carry = chunk[cut:]
            out.write(base64.b64encode(carry))

    def _buffer_chunks(self):
        yield self._blob
        for store in self._views.values():
            yield from store.chunks()

    def close(self) -> None:
        for store in self._views.values():
            store.close()
        self._accessors.close()
        self._animations.close()


def _size(piece, base64_size: int) -> int:
    if isinstance(piece, bytes):
        return len(piece)
    if isinstance(piece, _Store):
        return piece.size
    return base64_size


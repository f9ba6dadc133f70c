"""The Python API: what the command line does, as functions (``slcompile.compile``, ``parse``,
``analyse``, ``build``), with the options as one frozen :class:`Options` and input errors as a
:class:`CompileError` that carries every diagnostic.

A *source* is input text (``str``: FSW, SWU or any XML format), encoded input (``bytes``,
decoded as the command line decodes files), a file (``os.PathLike``, e.g. a ``pathlib.Path``; a
plain ``str`` is always text, never a path), an already parsed
:class:`~slcompile.ir.sign.Document`, or a list or tuple of these.  ``docs/api.md`` documents
the API and its semantic-versioning promise; the command line's ``compile`` and ``batch`` go
through it.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, NamedTuple, Sequence, Union

from slcompile.errors import Diagnostic, SlcompileError
from slcompile.ir.sign import Document
from slcompile.sources import DEFAULT_MAX_BYTES, decode, read_source

Source = Union[str, bytes, os.PathLike, Document]


@dataclass(frozen=True)
class Options:
    """Everything ``compile`` may vary.  ``avatar`` is a packaged avatar (man, bigman, woman,
    boy) or the path of an avatar .glb; ``mesh`` false writes the skeleton alone; ``fps`` the
    key frame rate; ``speed`` plays every sign that many times faster; ``sentence`` adds a text's
    ``sentence`` clip; ``jobs`` worker processes (the bytes do not depend on it)."""

    avatar: str = "man"
    mesh: bool = True
    fps: float = 30.0
    speed: float = 1.0
    left_handed: bool = False
    sentence: bool = True
    jobs: int = 1

    def __post_init__(self) -> None:
        if not 1 <= self.fps <= 240:
            raise ValueError(f"fps must be between 1 and 240, not {self.fps}")
        if not 0.1 <= self.speed <= 10:
            raise ValueError(f"speed must be between 0.1 and 10, not {self.speed}")
        if not 1 <= self.jobs <= 64:
            raise ValueError(f"jobs must be between 1 and 64, not {self.jobs}")

    def pipeline_options(self, **changes):
        """The :class:`slcompile.pipeline.CompileOptions` these options ask for."""
        from slcompile.pipeline import CompileOptions

        fields = {"fps": float(self.fps), "speed": float(self.speed),
                  "left_handed": self.left_handed, "sentence": self.sentence, "jobs": self.jobs}
        return CompileOptions(**{**fields, **changes})


class CompileError(SlcompileError):
    """Input that could not be compiled (entirely or in part).  ``diagnostics`` holds every
    problem found; ``result`` the :class:`Build` (what did compile), or None when nothing
    could even be started (an avatar that cannot be read)."""

    def __init__(self, diagnostics: tuple[Diagnostic, ...], source_name: str = "<input>",
                 result: "Build | None" = None):
        super().__init__(tuple(diagnostics), source_name)
        self.result = result


class Build(NamedTuple):
    """A compile, whatever its input's problems: the glTF in memory (from :func:`build`; None
    from :func:`build_file` or when no sign compiled), the bytes written (:func:`build_file`),
    the documents read, every diagnostic by document, the names of the signs not compiled and
    the number of clips."""

    gltf: object | None
    size: int
    documents: tuple[Document, ...]
    per_document: tuple[tuple[Diagnostic, ...], ...]
    failed: tuple[str, ...]
    clips: int

    @property
    def diagnostics(self) -> tuple[Diagnostic, ...]:
        return tuple(d for found in self.per_document for d in found)

    @property
    def ok(self) -> bool:
        """True when every sign compiled and nothing was an error."""
        return self.clips > 0 and not self.failed and not any(
            d.is_error for d in self.diagnostics)


def parse(source: Source, *, fmt: str | None = None, name: str | None = None,
          max_bytes: int = DEFAULT_MAX_BYTES) -> Document:
    """Read one source into the sign model.  Input problems are kept in the document's
    ``diagnostics`` (a dictionary with one bad entry is still read); see :func:`analyse`."""
    from slcompile.syntax import parse as parse_text

    if isinstance(source, Document):
        return source
    if isinstance(source, str):
        return parse_text(source, name=name or "<input>", fmt=fmt)
    if isinstance(source, bytes):
        read = decode(name or "<input>", source, max_bytes)
    elif isinstance(source, os.PathLike):
        read = read_source(os.fspath(source), max_bytes)
    else:
        raise TypeError(f"a source is text, bytes, a path or a Document, not "
                        f"{type(source).__name__}")
    if read.text is None:
        return Document(name or read.name, "unknown", (), (read.problem,))
    return parse_text(read.text, name=name or read.name, fmt=fmt)


def parse_all(sources: Source | Sequence[Source], *, fmt: str | None = None
              ) -> tuple[Document, ...]:
    """:func:`parse` of each source (one source or a list or tuple of them)."""
    if isinstance(sources, (list, tuple)) and not isinstance(sources, Document):
        return tuple(parse(s, fmt=fmt) for s in sources)
    return (parse(sources, fmt=fmt),)


def analyse(source: Source, *, fmt: str | None = None, left_handed: bool = False):
    """Read one source and analyse each sign: a :class:`slcompile.pipeline.Checked` (the
    document with every diagnostic, each sign's reading, each punctuation's pause)."""
    from slcompile.pipeline import check

    return check(parse(source, fmt=fmt), left_handed=left_handed)


def build(sources: Source | Sequence[Source], *, fmt: str | None = None,
          options: Options = Options()) -> Build:
    """Compile ``sources`` into one glTF in memory, reporting, not raising, input problems.
    CompileError only for an avatar that cannot be used."""
    from slcompile.compiler import compile_to_gltf

    documents = parse_all(sources, fmt=fmt)
    output = compile_to_gltf(documents, avatar=resolve_avatar(options), mesh=options.mesh,
                             options=options.pipeline_options())
    return Build(output.gltf if output.clips else None, 0, documents, output.per_document,
                 output.failed, output.clips)


def build_file(sources: Source | Sequence[Source], output: str | os.PathLike | BinaryIO, *,
               fmt: str | None = None, options: Options = Options(),
               keep=lambda result: result.clips > 0) -> Build:
    """Compile ``sources`` straight into ``output`` as the clips are solved (memory stays flat
    however many signs there are): a path ending in .glb or .gltf, ``"-"`` for stdout (.glb),
    or a binary file object.  A path is written under a temporary name and renamed into place
    only when ``keep(result)`` (by default: some sign compiled), so a failed or interrupted
    compile never leaves a file, whole or half.  Input problems are reported in the result;
    CompileError only for an avatar that cannot be used."""
    from slcompile.compiler import compile_to_file

    documents = parse_all(sources, fmt=fmt)
    avatar = resolve_avatar(options)
    pipeline = options.pipeline_options()

    def into(out, kind: str) -> Build:
        written = compile_to_file(documents, out, avatar=avatar, mesh=options.mesh,
                                  options=pipeline, fmt=kind)
        return Build(None, written.size, documents, written.per_document, written.failed,
                     written.clips)

    if output == "-":
        result = into(sys.stdout.buffer, "glb")
        sys.stdout.buffer.flush()
        return result
    if not isinstance(output, (str, os.PathLike)):
        return into(output, "glb")
    path = Path(output)
    suffix = path.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise ValueError(f"{path}: the output must end in .glb or .gltf")
    partial = path.with_name(f".{path.name}.part")
    try:
        with open(partial, "wb") as out:
            result = into(out, suffix[1:])
        if keep(result):
            partial.replace(path)
        return result
    finally:
        partial.unlink(missing_ok=True)


def compile(sources: Source | Sequence[Source], *, fmt: str | None = None,
            options: Options = Options(), output: str | os.PathLike | None = None):
    """Compile ``sources`` to a glTF: the .glb bytes or, given ``output`` (a .glb or .gltf
    path), the file, written atomically, and its Path.  CompileError if any input has an
    error or a sign cannot be compiled; nothing is written then."""
    if output is None:
        result = build(sources, fmt=fmt, options=options)
    else:
        result = build_file(sources, output, fmt=fmt, options=options,
                            keep=lambda r: r.ok)
    if not result.ok:
        names = [d.name for d in result.documents]
        raise CompileError(result.diagnostics or _nothing(), names[0] if names else "<input>",
                           result)
    return result.gltf.glb() if output is None else Path(output)


def resolve_avatar(options: Options):
    """The avatar ``options`` name; CompileError (SW403) if it cannot be used."""
    from slcompile.compiler import AvatarError, choose_avatar

    try:
        return choose_avatar(options.avatar)
    except AvatarError as exc:
        raise CompileError((exc.diagnostic,), "slcompile") from None


def write_output(gltf, output: str | os.PathLike) -> bytes:
    """Write ``gltf`` to ``output`` (.glb or .gltf by its suffix) through a temporary file
    renamed into place, so that no half-written file is ever seen; return the bytes."""
    path = Path(output)
    suffix = path.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise ValueError(f"{path}: the output must end in .glb or .gltf")
    data = gltf.glb() if suffix == ".glb" else gltf.gltf().encode("utf-8")
    atomic_write(path, data)
    return data


def atomic_write(path: Path, data: bytes) -> None:
    """``data`` into ``path`` by way of ``.<name>.part`` in the same folder and a rename."""
    partial = path.with_name(f".{path.name}.part")
    try:
        partial.write_bytes(data)
        partial.replace(path)
    except BaseException:  # not renamed: nothing of it is left (a batch writes thousands)
        partial.unlink(missing_ok=True)
        raise


def _nothing() -> tuple[Diagnostic, ...]:
    from slcompile import errors

    return (errors.error("SW410", "nothing to compile: the input has no sign",
                         hint="give FSW, SWU or a dictionary with signs"),)

"""The compile job as a library: documents -> glTF on an avatar, and fingerspelling.

What ``slcompile compile`` and ``slcompile fingerspell`` do, without the command line: choose
the body (a packaged avatar by name, or an avatar file), run the pipeline
(:func:`slcompile.pipeline.compile_documents`) and emit the clips with the avatar's mesh or the
skeleton alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import BinaryIO, NamedTuple, Sequence

from slcompile import errors
from slcompile.avatars import AVATARS, Avatar, load_avatar, read_avatar
from slcompile.emit.gltf import GltfOutput, emit_gltf, head
from slcompile.emit.writer import GltfWriter
from slcompile.errors import Diagnostic, Span
from slcompile.ir.sign import Document, Entry
from slcompile.lexicon.alphabets import UnknownLetter, WordBreak, load_alphabet
from slcompile.pipeline import CompileOptions, Compiled, compile_documents
from slcompile.solve.body import BodyModel
from slcompile.syntax import parse

DEFAULT_AVATAR = "man"


class AvatarError(ValueError):
    """The avatar named cannot be used; ``diagnostic`` says why (SW403)."""

    def __init__(self, diagnostic: Diagnostic):
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic


class Output(NamedTuple):
    """A compiled file: the glTF (in memory, from :func:`compile_to_gltf`; None from
    :func:`compile_to_file`), the diagnostics, the signs that could not be compiled, the
    number of clips and the bytes written (:func:`compile_to_file`; 0 when no sign compiled
    and nothing was written)."""

    gltf: GltfOutput | None
    per_document: tuple[tuple[Diagnostic, ...], ...]
    failed: tuple[str, ...]
    clips: int
    size: int = 0

    @property
    def diagnostics(self) -> tuple[Diagnostic, ...]:
        return tuple(d for found in self.per_document for d in found)


def choose_avatar(name_or_path: str = DEFAULT_AVATAR) -> Avatar:
    """A packaged avatar by name (man, bigman, woman, boy), or an avatar .glb file written by
    ``slcompile avatar build``."""
    if name_or_path.lower() in AVATARS:
        return load_avatar(name_or_path.lower())
    path = Path(name_or_path)
    if not path.exists():
        raise AvatarError(errors.error(
            "SW403", f"no avatar {name_or_path!r}",
            hint=f"use one of {', '.join(sorted(AVATARS))} or the path of an avatar .glb"))
    try:
        return read_avatar(path, name=path.stem)
    except (ValueError, KeyError, OSError):
        pass  # not one of ours: a foreign rig, retargeted onto (issue #8)
    from slcompile.retarget import RetargetError
    from slcompile.retarget.avatar import foreign_avatar

    try:
        return foreign_avatar(path)
    except RetargetError as exc:
        raise AvatarError(exc.diagnostic) from None


def body_model(avatar: Avatar) -> BodyModel:
    """The solver's model of ``avatar``'s body, made once per avatar and kept with it, so
    that the hand poses it works out serve every later compile on the same avatar."""
    memo = getattr(avatar, "memo", None)
    if memo is None:
        return BodyModel(avatar.skeleton)
    if "body" not in memo:
        memo["body"] = BodyModel(avatar.skeleton)
    return memo["body"]


def compile_to_gltf(documents: Sequence[Document], *, avatar: Avatar,
                    mesh: bool = True, options: CompileOptions = CompileOptions()) -> Output:
    """Compile ``documents`` and emit them on ``avatar`` (its mesh too unless ``mesh`` is
    false)."""
    compiled: Compiled = compile_documents(documents, body_model(avatar), options)
    gltf, per_document = emit_on(avatar, compiled.clips, compiled.per_document, mesh=mesh)
    return Output(gltf, per_document, compiled.failed, len(compiled.clips))


def emit_on(avatar: Avatar, clips: Sequence, per_document: tuple = (), *, mesh: bool = True
            ) -> tuple[GltfOutput, tuple]:
    """The glTF of ``clips`` on ``avatar`` (its mesh too unless ``mesh`` is false; a foreign
    rig's file retargeted, issue #8), and ``per_document`` with the retargeting's notes added
    to the first document's diagnostics."""
    if mesh and hasattr(avatar, "retargeted"):
        gltf, notes = avatar.retargeted(clips)
        if per_document:
            per_document = ((*per_document[0], *notes),) + tuple(per_document[1:])
        return gltf, per_document
    if mesh:
        return avatar.emit(clips), per_document
    return emit_gltf(avatar.skeleton, clips), per_document


def compile_to_file(documents: Sequence[Document], out: BinaryIO, *, avatar: Avatar,
                    mesh: bool = True, options: CompileOptions = CompileOptions(),
                    fmt: str = "glb") -> Output:
    """Compile ``documents`` and write them on ``avatar`` to ``out`` as .glb (or
    ``fmt="gltf"``), the same bytes as :func:`compile_to_gltf` gives.  Each clip is spooled
    to disk as soon as it is solved, so memory stays flat however many signs there are;
    nothing is written to ``out`` when no sign could be compiled."""
    if mesh and hasattr(avatar, "retargeted"):  # a foreign rig (issue #8): in memory
        done = compile_to_gltf(documents, avatar=avatar, mesh=mesh, options=options)
        data = (done.gltf.glb() if fmt == "glb" else done.gltf.gltf().encode()) \
            if done.clips else b""
        out.write(data)
        return done._replace(gltf=None, size=len(data))
    document, blob, index = head(avatar.skeleton, mesh=avatar.mesh if mesh else None,
                                 morphs=avatar.morphs if mesh else ())
    with GltfWriter(document, blob, index, spool=True) as writer:
        # each clip made ready for the file where it is solved (so with --jobs, in the
        # worker processes): far fewer bytes to send back than its keys
        compiled = compile_documents(documents, body_model(avatar), options,
                                     on_clip=writer.add_staged, prepare=writer.stager())
        size = writer.write(out, fmt) if writer.clips else 0
        return Output(None, compiled.per_document, compiled.failed, writer.clips, size)


def fingerspelling(word: str, alphabet: str) -> Document:
    """A text document of the letters of ``word`` in the manual alphabet ``alphabet`` (an
    ISO 639-3 code of ``lexicon/alphabets/``), each letter an entry glossed by itself.
    Characters the alphabet lacks are reported (SW402), not dropped silently."""
    letters = load_alphabet(alphabet)
    entries: list[Entry] = []
    found: list[Diagnostic] = []
    for part in letters.spell(word):
        if isinstance(part, WordBreak):
            continue
        span = Span(part.offset, part.offset + len(part.text), 1, part.offset + 1)
        if isinstance(part, UnknownLetter):
            found.append(errors.error(
                "SW402", f"the {letters.name} manual alphabet has no letter {part.text!r}",
                span, "spell with the letters of lexicon/alphabets/" + alphabet + ".tsv"))
            continue
        document = parse(part.letter.fsw, name=f"{alphabet}:{part.letter.letter}", fmt="fsw")
        items = document.entries[0].items if document.entries else ()
        entries.append(Entry(number=len(entries) + 1, items=items, span=span,
                             glosses=(part.letter.letter,)))
    return Document(f"fingerspelling {word!r}", "fsw", tuple(entries), tuple(found))

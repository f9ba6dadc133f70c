"""Stage 1, parse (package `slcompile.syntax`, so that `slcompile.parse` stays the API function):
input text in any supported format -> :class:`~slcompile.ir.sign.Document`.

The format is recognised from the content (:func:`detect_format`) unless named.  Each reader is
a pure function ``(text, name) -> Document``; the dispatch is the plain table ``READERS``.
"""

from __future__ import annotations

from typing import Callable, Iterator, NamedTuple

from slcompile import errors
from slcompile.errors import Diagnostic, Span
from slcompile.ir.sign import Document, Entry
from slcompile.syntax import fsw, swu

Reader = Callable[[str, str], Document]


class Step(NamedTuple):
    """A step of a reading (:func:`parse_in_steps`): the document's format, the entries
    completed since the step before and the diagnostics found since; the last step also has
    the whole ``document``."""

    format: str
    entries: tuple[Entry, ...]
    diagnostics: tuple[Diagnostic, ...]
    document: Document | None = None

    @classmethod
    def whole(cls, document: Document) -> "Step":
        """The one step of a document read at once."""
        return cls(document.format, document.entries, document.diagnostics, document)


READERS: dict[str, Reader] = {
    "fsw": fsw.parse_fsw,
    "swu": swu.parse_swu,
}

FORMATS = ("fsw", "swu", "spml", "swml-s", "sbml", "swml", "ksw")


def detect_format(text: str) -> str | None:
    """Name the format of ``text`` from its content, or None if it is none of ours."""
    head = text.lstrip("\ufeff \t\r\n")
    if head.startswith("<"):
        from slcompile.syntax import xmlformats

        return xmlformats.detect_xml_format(head)
    for char in head[:64]:
        code = ord(char)
        if 0x1D800 <= code <= 0x1D9FF or 0x40000 <= code <= 0x4F428:
            return "swu"
    if head[:1] in ("A", "B", "L", "M", "R", "S"):
        return "fsw"
    return None


def parse(text: str, *, name: str = "<input>", fmt: str | None = None) -> Document:
    """Read ``text`` (already decoded) into a Document; ``fmt`` forces a format."""
    chosen = fmt or detect_format(text)
    if chosen is None:
        if not text.strip():
            problem = errors.error("SW003", "the input is empty", Span(0, 0, 1, 1))
        else:
            problem = errors.error(
                "SW001", "cannot tell the format of the input", Span(0, 1, 1, 1),
                "expected FSW, SWU or XML (SPML, SWML-S, SBML, SWML, KSW); name it with --from")
        return Document(name, "unknown", (), (problem,))
    if chosen in READERS:
        return READERS[chosen](text, name)
    from slcompile.syntax import xmlformats

    return xmlformats.parse_xml(text, name, chosen)


def parse_in_steps(text: str, *, name: str = "<input>", fmt: str | None = None
                   ) -> Iterator[Step]:
    """:func:`parse` as it goes, for a caller that starts on the first entries of a large
    document while the rest is read: each :class:`Step` has the entries completed since the
    one before (each final, its diagnostics given with it or before) and the diagnostics
    found since; the last one also has the whole document, the one :func:`parse` gives.  XML
    is read in steps of ``xmlsafe.CHUNK`` characters; FSW and SWU text (read many times
    faster) in one.  One reading at a time in a thread: lxml's error log is the thread's."""
    chosen = fmt or detect_format(text)
    if chosen is None or chosen in READERS:
        yield Step.whole(parse(text, name=name, fmt=fmt))
        return
    from slcompile.syntax import xmlformats

    yield from xmlformats.parse_xml_in_steps(text, name, chosen)

"""Safe, streaming XML loading for the XML readers: limits, refusals, validation and spans.

This module owns everything the XML readers share below the level of signs:

* the limits (input length, nesting depth) and the refusals: a DOCTYPE internal subset (the only
  place an ``<!ENTITY`` can be declared) is refused before lxml sees the text, so neither entity
  expansion ("billion laughs") nor external entities can happen; the document's own DTD is never
  loaded and the network is never used;
* the streaming loop (:func:`read`, and :func:`read_in_steps`, which hands out the entries after
  each chunk): the text is fed to an ``lxml`` pull parser in chunks and each *unit* element (an
  SPML ``<entry>``, an SWML-S ``<sign>`` ...) is handed to the format's reader as soon as it is
  complete, validated against slcompile's own DTD in ``grammar/``, then replaced by an empty stub
  so memory stays flat; a syntax error keeps every unit completed before it;
* source positions come from :class:`~slcompile.syntax.xmlspans.Context`, which walks the text
  in document order (``xmlspans.py``).

A format's reader subclasses :class:`XmlReader`; ``slcompile.syntax.xmlformats`` dispatches to them.
"""

from __future__ import annotations

import functools
import io
import re
from typing import Iterator, NamedTuple

from lxml import etree

from slcompile import errors
from slcompile.errors import Diagnostic, Span
from slcompile.ir.sign import Document, Entry
from slcompile.resources import data_file
from slcompile.syntax import Step
from slcompile.syntax.xmlspans import _START_TAG_REST, Context, doctype_end, syntax_details

MAX_CHARS = 64 * 1024 * 1024
"""Default limit on the length of the (decoded) input text, in characters."""
MAX_DEPTH = 64
"""Default limit on element nesting (the root is depth 1)."""
CHUNK = 1 << 16
"""How many characters are fed to the parser at a time."""
MAX_DTD_ERRORS = 20
"""At most this many DTD complaints are reported for one unit or for the document skeleton."""

PARSER_OPTIONS = {
    "resolve_entities": False,
    "no_network": True,
    "load_dtd": False,
    "dtd_validation": False,
    "attribute_defaults": False,
    "huge_tree": False,
    "recover": False,
}

_NAME_START = re.compile(r"<[A-Za-z_:\u00c0-\uffff]")
_ATTRIBUTES = re.compile(r"""([^\s=/>"']+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_POSITION_SUFFIX = re.compile(r",\s*line \d+,\s*column \d+\s*$")


# --- the prolog: everything before the root element ---

class Prolog(NamedTuple):
    """What comes before the root element, found without parsing the document."""

    root: str | None
    """Name of the root element, or None when the prolog could not be read up to it."""
    root_start: int
    """Offset of the ``<`` of the root's start tag (-1 when not found)."""
    attributes: dict[str, str]
    """The root's attributes as written (best effort, entities not decoded)."""
    doctype: tuple[int, int] | None
    """Offsets of the DOCTYPE declaration, if there is one."""
    subset: bool
    """Whether the DOCTYPE has an internal subset (``[...]``)."""


def scan_prolog(text: str, limit: int = 1 << 20) -> Prolog:
    """Walk the XML declaration, comments, processing instructions and DOCTYPE at the start of
    ``text`` up to the root element's start tag (looking at most ``limit`` characters in)."""
    at = 1 if text.startswith("\ufeff") else 0
    doctype: tuple[int, int] | None = None
    subset = False
    end = min(len(text), limit)
    while at < end:
        while at < end and text[at] in " \t\r\n":
            at += 1
        if text.startswith("<?", at):
            close = text.find("?>", at + 2)
            if close < 0:
                break
            at = close + 2
        elif text.startswith("<!--", at):
            close = text.find("-->", at + 4)
            if close < 0:
                break
            at = close + 3
        elif text.startswith("<!DOCTYPE", at):
            close, has_subset = doctype_end(text, at + 9)
            subset = subset or has_subset
            doctype = (at, close if close > 0 else len(text))
            if close < 0:
                break
            at = close
        elif _NAME_START.match(text, at):
            name_end = at + 1
            while name_end < len(text) and text[name_end] not in " \t\r\n/>":
                name_end += 1
            tag = _START_TAG_REST.match(text, name_end)
            attributes: dict[str, str] = {}
            if tag is not None:
                for match in _ATTRIBUTES.finditer(text, name_end, tag.end()):
                    value = match.group(2) if match.group(2) is not None else match.group(3)
                    attributes.setdefault(match.group(1), value)
            return Prolog(text[at + 1 : name_end], at, attributes, doctype, subset)
        else:
            break
    return Prolog(None, -1, {}, doctype, subset)


# --- DTDs ---

@functools.cache
def load_dtd(file_name: str) -> etree.DTD:
    """slcompile's own DTD ``grammar/<file_name>``, loaded once."""
    with open(data_file("grammar", file_name), "rb") as handle:
        return etree.DTD(handle)


@functools.cache
def skeleton_dtd(file_name: str, units: frozenset[str]) -> etree.DTD:
    """The same DTD with each unit element allowed to hold ANY content and no attributes, for
    checking the structure around units after they were read and replaced by empty stubs."""
    text = data_file("grammar", file_name).read_text(encoding="utf-8")
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    for unit in units:
        text = re.sub(rf"<!ELEMENT\s+{re.escape(unit)}\s[^>]*>", f"<!ELEMENT {unit} ANY>", text)
        text = re.sub(rf"<!ATTLIST\s+{re.escape(unit)}\s[^>]*>", "", text)
    return etree.DTD(io.StringIO(text))


def validate_unit(ctx: Context, el: etree._Element, entry: int | None) -> list[Diagnostic]:
    """Check one unit element against the format's DTD; complaints become SW202 errors that
    belong to ``entry``, placed on the element of the line libxml2 names."""
    if ctx.dtd is None:
        return []
    dtd = load_dtd(ctx.dtd)
    if dtd.validate(el):
        return []
    return _dtd_diagnostics(ctx, dtd.error_log, el, entry)

def _dtd_diagnostics(ctx: Context, log, el: etree._Element,
                     entry: int | None) -> list[Diagnostic]:
    by_line: dict[int, etree._Element] = {}
    for node in el.iter():
        if isinstance(node.tag, str) and node.sourceline is not None:
            by_line.setdefault(node.sourceline, node)
    found: list[Diagnostic] = []
    problems = list(log)
    for problem in problems[:MAX_DTD_ERRORS]:
        node = by_line.get(problem.line)
        span = ctx.tag_span(node) if node is not None else ctx.line_span(problem.line)
        found.append(errors.error(
            "SW202", f"not valid by slcompile's DTD: {problem.message}", span,
            f"grammar/{ctx.dtd} and grammar/README-xml.md say what this format may hold",
            entry))
    if len(problems) > MAX_DTD_ERRORS:
        found.append(errors.error(
            "SW202", f"{len(problems) - MAX_DTD_ERRORS} more complaints from the DTD",
            ctx.tag_span(el), entry=entry))
    return found


# --- readers ---

class XmlReader:
    """One format's reader: told about the root and about each unit element as it completes.

    Subclasses set ``format`` (the Document's format name), ``dtd`` (a file in ``grammar/``),
    ``units`` (the element names handed to :meth:`unit`, outermost only) and may set
    ``fragment_roots`` (root names that are wrapped in a synthetic ``wrapper`` element so that a
    sequence of them is read as one document).
    """

    format = "xml"
    dtd: str | None = None
    units: frozenset[str] = frozenset()
    fragment_roots: frozenset[str] = frozenset()
    wrapper = ""

    def __init__(self) -> None:
        self.entries: list[Entry] = []
        self.diagnostics: list[Diagnostic] = []

    def check_root(self, root: etree._Element, ctx: Context) -> Diagnostic | None:
        """Return SW201 when ``root`` is not one of the format's roots; may choose ``self.dtd``."""
        raise NotImplementedError

    def start(self, root: etree._Element, ctx: Context) -> None:
        """The root's start tag has been read (its attributes are known)."""

    def unit(self, el: etree._Element, ctx: Context) -> None:
        """One unit element is complete; read it into entries and diagnostics."""
        raise NotImplementedError

    def finish(self, root: etree._Element, ctx: Context, complete: bool) -> None:
        """The document ended (``complete`` is False after a syntax error or a refusal)."""


class _Stop(Exception):
    """Ends the walk early; the diagnostic is already recorded."""


def read(text: str, name: str, reader: XmlReader, *, max_chars: int = MAX_CHARS,
         max_depth: int = MAX_DEPTH) -> Document:
    """Read ``text`` with ``reader``, safely; never raises on any input text."""
    for step in read_in_steps(text, name, reader, max_chars=max_chars, max_depth=max_depth):
        pass
    return step.document


def read_in_steps(text: str, name: str, reader: XmlReader, *, max_chars: int = MAX_CHARS,
                  max_depth: int = MAX_DEPTH) -> Iterator[Step]:
    """:func:`read` as it goes: a :class:`Step` after each chunk of the text, the last with
    the document.  An entry is final when it comes, and so are its diagnostics, which come
    with it or before it (a reader reports on a unit before it completes the entry), so a
    caller can compile the entries of a large document while the rest is still being read."""
    fmt = reader.format
    if len(text) > max_chars:
        yield Step.whole(Document(name, fmt, (), (errors.error(
            "SW004", f"the input has {len(text):,} characters, more than the limit of "
            f"{max_chars:,}", None, "split the input, or raise the limit (max_chars)"),)))
        return
    if not text.strip(" \t\r\n\ufeff"):
        yield Step.whole(Document(name, fmt, (), (errors.error("SW003", "the input is empty",
                                                            Span(0, 0, 1, 1)),)))
        return
    ctx = Context(text, name, fmt)
    prolog = scan_prolog(text)
    if prolog.subset:
        start, end = prolog.doctype or (0, 0)
        yield Step.whole(Document(name, fmt, (), (errors.error(
            "SW203", "the DOCTYPE has an internal subset; entity declarations are refused for "
            "safety", ctx.span(start, end),
            "remove the [...] part of the DOCTYPE and any <!ENTITY> in it; slcompile never "
            "expands entities and checks documents against its own DTDs"),)))
        return
    walk = _Walk(ctx, reader, max_depth)
    wrap = prolog.root is not None and prolog.root in reader.fragment_roots
    if wrap:
        ctx.synthetic_root = True
        walk.wrap_line, walk.wrap_column = ctx.line_col(prolog.root_start)
        pieces = [text[: prolog.root_start], f"<{reader.wrapper}>", text[prolog.root_start :]]
    else:
        pieces = [text]
    entries, found = 0, [0, 0]  # how many of each were handed out
    for _ in walk.steps(pieces):
        if len(reader.entries) > entries:  # diagnostics alone wait for the end
            yield Step(fmt, tuple(reader.entries[entries:]), _since(reader, walk, found))
            entries = len(reader.entries)
    document = Document(name, fmt, tuple(reader.entries),
                        tuple(reader.diagnostics) + tuple(walk.diagnostics))
    yield Step(fmt, tuple(reader.entries[entries:]), _since(reader, walk, found), document)


def _since(reader: XmlReader, walk: "_Walk", found: list[int]) -> tuple[Diagnostic, ...]:
    """The reader's and the walk's diagnostics after the ``found`` counts (then updated)."""
    new = tuple(reader.diagnostics[found[0]:]) + tuple(walk.diagnostics[found[1]:])
    found[:] = len(reader.diagnostics), len(walk.diagnostics)
    return new


class _Walk:
    """The streaming loop over parser events for one document."""

    def __init__(self, ctx: Context, reader: XmlReader, max_depth: int):
        self.ctx = ctx
        self.reader = reader
        self.max_depth = max_depth
        self.diagnostics: list[Diagnostic] = []
        self.root: etree._Element | None = None
        self.depth = 0
        self.unit: etree._Element | None = None
        self.last_stub: etree._Element | None = None
        self.closing = False
        self.accepted = False
        self.wrap_line = 0
        self.wrap_column = 0

    def steps(self, pieces: list[str]) -> Iterator[None]:
        """The walk, pausing after each chunk's events (the reader's entries then grown)."""
        etree.clear_error_log()  # else a syntax error's log also holds older parsers' errors
        parser = etree.XMLPullParser(events=("start", "end"), **PARSER_OPTIONS)
        complete = False
        try:
            try:
                for piece in pieces:
                    for at in range(0, len(piece), CHUNK):
                        parser.feed(piece[at : at + CHUNK])
                        self.events(parser)
                        yield
                self.closing = True
                parser.close()
                self.events(parser)
                complete = True
            except etree.XMLSyntaxError as exc:
                # lxml then reports end events for the elements still open; only those whose
                # end tag really stands before the error are taken
                self.events(parser, self.error_offset(exc))
                complete = self.syntax_error(exc)
        except _Stop:
            complete = False
        except (UnicodeError, ValueError) as exc:  # lone surrogates and the like
            self.diagnostics.append(errors.error(
                "SW002", f"the text cannot be read as XML: {exc}", Span(0, 0, 1, 1),
                "the input must be valid Unicode text"))
        if self.root is None or not self.accepted:
            return
        self.reader.finish(self.root, self.ctx, complete)
        if complete:
            if not self.reader.entries:
                self.diagnostics.append(errors.error(
                    "SW003", "the document holds no entries", self.ctx.tag_span(self.root),
                    "see grammar/README-xml.md for what each format's entries look like"))
            self.skeleton()

    def events(self, parser: etree.XMLPullParser, limit: int | None = None) -> None:
        ctx = self.ctx
        for event, el in parser.read_events():
            if not isinstance(el.tag, str):
                continue
            if limit is not None and not ctx._before(el, event == "start", limit):
                return
            if event == "start":
                self.depth += 1
                if self.root is None:
                    self.start_root(el)
                    continue
                ctx._open(el)
                if self.depth > self.max_depth + (1 if ctx.synthetic_root else 0):
                    depth = self.depth - (1 if ctx.synthetic_root else 0)
                    self.diagnostics.append(errors.error(
                        "SW204", f"the XML is nested {depth} elements deep, more than the "
                        f"limit of {self.max_depth}", ctx.tag_span(el),
                        "no format slcompile reads nests deeper than a few levels"))
                    raise _Stop
                if self.unit is None and el.tag in self.reader.units:
                    self.unit = el
            else:
                self.depth -= 1
                if el is self.root:
                    if not ctx.synthetic_root:
                        ctx._close(el)
                    continue
                ctx._close(el)
                if el is self.unit:
                    self.unit = None
                    self.reader.unit(el, ctx)
                    self.stub(el)

    def start_root(self, el: etree._Element) -> None:
        ctx = self.ctx
        self.root = el
        if ctx.synthetic_root:
            ctx._where[el] = [0, 0, -1, -1]
        else:
            ctx._open(el)
        internal = el.getroottree().docinfo.internalDTD
        if internal is not None and (any(internal.iterentities())
                                     or any(internal.iterelements())):
            # pragma: no cover - refused before parsing; kept as a second line of defence
            self.diagnostics.append(errors.error(
                "SW203", "the DOCTYPE has an internal subset (refused for safety)",
                Span(0, 0, 1, 1)))
            raise _Stop
        problem = self.reader.check_root(el, ctx)
        if problem is not None:
            self.diagnostics.append(problem)
            raise _Stop
        ctx.dtd = self.reader.dtd
        self.accepted = True
        self.reader.start(el, ctx)

    def stub(self, el: etree._Element) -> None:
        """Replace a read unit by an empty element (or drop it after an identical stub), keeping
        what the skeleton check needs: its name, its place and any stray text after it."""
        self.ctx._forget(el)
        parent = el.getparent()
        previous = el.getprevious()
        if parent is not None and previous is not None and previous is self.last_stub \
                and previous.tag == el.tag:
            tail = (el.tail or "").strip()
            if tail:
                previous.tail = (previous.tail or "") + tail
            parent.remove(el)
            return
        tail = el.tail
        el.clear()
        el.tail = tail if tail is None or not tail.strip() else tail.strip()
        self.last_stub = el

    def error_offset(self, exc: etree.XMLSyntaxError) -> int:
        """Offset in the source of a syntax error's line and column."""
        line, column, _ = syntax_details(exc)
        if self.ctx.synthetic_root and line == self.wrap_line and column > self.wrap_column:
            column = max(self.wrap_column, column - len(self.reader.wrapper) - 2)
        return self.ctx.offset_of(line, column)

    def syntax_error(self, exc: etree.XMLSyntaxError) -> bool:
        """Record a syntax error; True when it is only the missing end of a synthetic wrapper."""
        ctx = self.ctx
        if (self.closing and ctx.synthetic_root and self.depth == 1 and self.unit is None
                and self.root is not None):
            return True
        message = _POSITION_SUFFIX.sub("", syntax_details(exc)[2])
        offset = self.error_offset(exc)
        span = ctx.span(offset, min(offset + 1, len(ctx.text)))
        if "Excessive depth" in message:
            self.diagnostics.append(errors.error(
                "SW204", f"the XML is nested deeper than the parser allows: {message}", span,
                f"slcompile's limit is {self.max_depth} levels"))
            return False
        stop_line = span.line
        if self.unit is not None:
            where = ctx.located(self.unit)
            if where is not None:
                stop_line = ctx.line_col(where.start)[0]
        read = len(self.reader.entries)
        self.diagnostics.append(errors.error(
            "SW200", f"the XML is not well formed: {message}; nothing from line {stop_line} on "
            f"could be read ({read} complete {'entry' if read == 1 else 'entries'} before it "
            f"{'was' if read == 1 else 'were'} kept)", span,
            "check the file is complete and its tags are balanced"))
        return False

    def skeleton(self) -> None:
        """Check the document's structure around the units (which are now stubs)."""
        ctx = self.ctx
        if ctx.dtd is None or self.root is None:
            return
        dtd = skeleton_dtd(ctx.dtd, frozenset(self.reader.units))
        if dtd.validate(self.root):
            return
        self.diagnostics.extend(_dtd_diagnostics(ctx, dtd.error_log, self.root, None))

"""The XML front end: format detection, dispatch to the readers, and what the readers share
above the XML level (symbols, coordinates, building canonical signs).

* :func:`detect_xml_format` names the format from the root element (and ``<swml>``'s
  ``dialect``) without parsing the document;
* :func:`parse_xml` runs the named format's reader (``READERS``) through
  :func:`slcompile.syntax.xmlsafe.read`, which owns safety, limits, validation and spans;
* :func:`read_symbol`, :func:`coordinate` and :func:`make_sign` turn XML symbols and coordinates
  into the same canonical FSW fields the FSW reader produces, so that the same sign gives equal
  models from every format.

What each reader accepts is documented in ``grammar/README-xml.md``.
"""

from __future__ import annotations

import importlib
import re
from typing import Iterator

from lxml import etree

from slcompile import errors
from slcompile.errors import Diagnostic, Span
from slcompile.ir.sign import Document, ElementSpans, Punctuation, Sign, Symbol
from slcompile.ir.symbols import iswa2010
from slcompile.syntax import fsw, swu, xmlsafe

READERS: dict[str, tuple[str, str]] = {
    "spml": ("slcompile.syntax.spml", "SpmlReader"),
    "swml-s": ("slcompile.syntax.swmls", "SwmlsReader"),
    "sbml": ("slcompile.syntax.swmls", "SbmlReader"),
    "swml": ("slcompile.syntax.swml", "SwmlReader"),
    "ksw": ("slcompile.syntax.ksw", "KswReader"),
}
"""Format name -> (module, reader class); modules are imported on first use."""

_ROOTS = {"spml": "spml", "sbml": "sbml", "signbox": "ksw", "punc": "ksw", "ksw": "ksw"}


def detect_xml_format(head: str) -> str | None:
    """Name the XML format of a document from its start (root element name, and for ``<swml>``
    the ``dialect`` attribute), or None when the root is none of ours."""
    prolog = xmlsafe.scan_prolog(head)
    root = prolog.root
    if root is None:
        return None
    if root == "swml":
        return "swml-s" if is_dialect_s(prolog.attributes.get("dialect")) else "swml"
    return _ROOTS.get(root)


def is_dialect_s(value: str | None) -> bool:
    return value is not None and value.strip().upper() == "S"


def parse_xml(text: str, name: str, fmt: str, *, max_chars: int = xmlsafe.MAX_CHARS,
              max_depth: int = xmlsafe.MAX_DEPTH) -> Document:
    """Read XML ``text`` (already decoded) as format ``fmt``; every problem is a diagnostic."""
    if fmt not in READERS:
        return Document(name, fmt, (), (errors.error(
            "SW001", f"{fmt!r} is not an XML format slcompile reads", None,
            f"XML formats: {', '.join(READERS)}"),))
    module, cls = READERS[fmt]
    reader = getattr(importlib.import_module(module), cls)()
    return xmlsafe.read(text, name, reader, max_chars=max_chars, max_depth=max_depth)


def parse_xml_in_steps(text: str, name: str, fmt: str) -> Iterator[xmlsafe.Step]:
    """:func:`parse_xml` as it goes (:func:`slcompile.syntax.xmlsafe.read_in_steps`)."""
    if fmt not in READERS:
        yield xmlsafe.Step.whole(parse_xml(text, name, fmt))
        return
    module, cls = READERS[fmt]
    yield from xmlsafe.read_in_steps(text, name, getattr(importlib.import_module(module), cls)())


def wrong_root(ctx: xmlsafe.Context, root: etree._Element, fmt: str, expected: str,
               hint: str | None = None) -> Diagnostic:
    """SW201 for a root element that is not this format's."""
    found = f"<{root.tag}>" if isinstance(root.tag, str) else "no element"
    if hint is None:
        other = detect_xml_format(ctx.text)
        hint = (f"this looks like {other}; read it with --from {other}" if other and other != fmt
                else f"a {fmt} document's root element is {expected}")
    return errors.error("SW201", f"the root element is {found}, not {expected}",
                        ctx.tag_span(root), hint)


# --- symbols ---

_KEY = re.compile(r"S[0-9a-fA-F]{5}")
_SYMID = re.compile(r"\d{2}-\d{2}-\d{3}-\d{2}-\d{2}-\d{2}")
_SYMID_LIKE = re.compile(r"[\d-]+")
_INT = re.compile(r"\s*([+-]?\d{1,9})\s*")


def element_text(el: etree._Element) -> str:
    """The character data of an element (comments and processing instructions left out)."""
    return (el.text or "") if len(el) == 0 else "".join(el.itertext())


def read_symbol(text: str, span: Span, entry: int | None, diagnostics: list[Diagnostic],
                prefix: bool = False) -> str | None:
    """The FSW key of a symbol written as an FSW key (any case), a 6-part ISWA 2010 id
    ``cc-gg-bbb-vv-ff-rr`` or one SWU symbol character; None with a diagnostic otherwise.
    ``prefix`` allows the null symbol S00000 (temporal prefixes only)."""
    table = iswa2010()
    value = text.strip()
    if _KEY.fullmatch(value):
        key = "S" + value[1:].lower()
        if table.is_valid(key) or (prefix and key == fsw.NULL):
            return key
        diagnostics.append(unknown_key(key, span, entry))
        return None
    if _SYMID.fullmatch(value):
        key = table.key_from_symid(value)
        if key is not None:
            return key
        diagnostics.append(errors.error(
            "SW206", f"{value} is not a symbol id of ISWA 2010", span, symid_hint(value), entry))
        return None
    if len(value) == 1 and 0x40001 <= ord(value) <= 0x4F428:
        key = swu.key_from_code(ord(value))
        if table.is_valid(key):
            return key
        diagnostics.append(unknown_key(key, span, entry))
        return None
    if _SYMID_LIKE.fullmatch(value):
        diagnostics.append(errors.error(
            "SW206", f"malformed ISWA symbol id {value!r}", span,
            "an ISWA 2010 symbol id has six parts cc-gg-bbb-vv-ff-rr, e.g. 01-05-001-01-03-01 "
            "(fill ff 01-06 and rotation rr 01-16 count from 1)", entry))
        return None
    shown = value if len(value) <= 40 else value[:40] + "..."
    diagnostics.append(errors.error(
        "SW101", f"expected a symbol, found {shown!r}", span,
        "write an FSW key such as S14c20 or an ISWA id such as 01-05-001-01-03-01", entry))
    return None


def unknown_key(key: str, span: Span, entry: int | None) -> Diagnostic:
    base = iswa2010().bases.get(key[:4])
    if base is None:
        hint = "ISWA 2010 bases run from S100 to S38b"
    else:
        hint = (f"{base.key} ({base.iswa_name}) takes fills {','.join(base.fills)} and "
                f"rotations {','.join(base.rotations)}")
    return errors.error("SW101", f"{key} is not a symbol of ISWA 2010", span, hint, entry)


def symid_hint(symid: str) -> str:
    table = iswa2010()
    base_key = table.base_by_symid.get(symid[:12])
    if base_key is None:
        first, last = table.bases["S100"].symid, table.bases["S38b"].symid
        return f"no ISWA 2010 base has id {symid[:12]}; base ids run from {first} to {last}"
    base = table.bases[base_key]
    fills = ",".join(f"{int(f) + 1:02d}" for f in base.fills)
    rotations = ",".join(f"{int(r, 16) + 1:02d}" for r in base.rotations)
    return (f"{symid[:12]} is {base.key} ({base.iswa_name}); it takes fills {fills} and "
            f"rotations {rotations} (1-based in ids)")


# --- coordinates ---

def integer(ctx: xmlsafe.Context, el: etree._Element, attr: str, entry: int | None,
            diagnostics: list[Diagnostic]) -> int | None:
    """An integer attribute; None when absent (the DTD says whether it must be there) or, with
    SW208, when it is not a whole number."""
    raw = el.get(attr)
    if raw is None:
        return None
    match = _INT.fullmatch(raw)
    if match is None:
        shown = raw if len(raw) <= 20 else raw[:20] + "..."
        diagnostics.append(errors.error(
            "SW208", f"{attr}=\"{shown}\" on <{el.tag}> is not a whole number",
            ctx.attribute_span(el, attr), f"write {attr} as an integer, e.g. {attr}=\"12\"",
            entry))
        return None
    return int(match.group(1))


def coordinate(ctx: xmlsafe.Context, el: etree._Element, attr: str, offset: int,
               convention: str, entry: int | None, diagnostics: list[Diagnostic],
               default: int | None = None) -> int | None:
    """The FSW coordinate of an integer attribute written in a format whose coordinates are FSW
    ones minus ``offset``; SW102 when it falls outside 250-749."""
    value = integer(ctx, el, attr, entry, diagnostics)
    if value is None:
        if el.get(attr) is not None or default is None:
            return None
        value = default
    placed = value + offset
    if not 250 <= placed <= 749:
        diagnostics.append(errors.error(
            "SW102", f"{attr}=\"{value}\" on <{el.tag}> is FSW {placed}, outside 250-749",
            ctx.attribute_span(el, attr), convention, entry))
        return None
    return placed


# --- signs ---

def make_sign(box: str, prefix: list[tuple[str, Span]],
              symbols: list[tuple[str, int, int, Span]], maximum: tuple[int | None, int | None],
              span: Span, entry: int | None, diagnostics: list[Diagnostic]) -> Sign | None:
    """A canonical sign from symbols in FSW coordinates, checking what the FSW grammar checks
    (no punctuation in the prefix; no punctuation or detailed location in the box).  A missing
    maximum is computed as FSW defines it, max(x + width, y + height); an empty box's is 500,500
    (its centre)."""
    table = iswa2010()
    ok = True
    for key, where in prefix:
        if key != fsw.NULL and table.base(key).kind == "punctuation":
            diagnostics.append(errors.error(
                "SW103", f"punctuation {key} cannot stand in a temporal prefix", where,
                "write punctuation between signs", entry))
            ok = False
    for key, _x, _y, where in symbols:
        kind = table.base(key).kind
        if kind in ("punctuation", "location"):
            diagnostics.append(errors.error(
                "SW103", f"{kind} symbol {key} cannot stand in a sign box", where,
                "punctuation goes between signs; detailed location symbols only in the "
                "temporal prefix", entry))
            ok = False
    max_x, max_y = maximum
    if max_x is None or max_y is None:
        if symbols:
            far_x = max(x + table.size(key)[0] for key, x, _y, _s in symbols)
            far_y = max(y + table.size(key)[1] for key, _x, y, _s in symbols)
        else:
            far_x = far_y = 500
        max_x = far_x if max_x is None else max_x
        max_y = far_y if max_y is None else max_y
        if max_x > 749 or max_y > 749:
            diagnostics.append(errors.error(
                "SW102", f"the sign box reaches {max_x}x{max_y}, past 749", span,
                "move the symbols up and left: FSW coordinates run from 250 to 749", entry))
            ok = False
    if not ok:
        return None
    return Sign(box, max_x, max_y, "".join(key for key, _ in prefix),
                fsw.compose_symbols(tuple((key, x, y) for key, x, y, _ in symbols)), span,
                ElementSpans(tuple(where for _, where in prefix),
                             tuple(where for *_, where in symbols)))


def make_punctuation(key: str, x: int, y: int, span: Span, entry: int | None,
                     diagnostics: list[Diagnostic]) -> Punctuation | None:
    if iswa2010().base(key).kind != "punctuation":
        diagnostics.append(errors.error(
            "SW103", f"{key} is not punctuation", span,
            "only punctuation (S387-S38b) stands alone between signs", entry))
        return None
    return Punctuation(Symbol.placed(key, x, y, span))

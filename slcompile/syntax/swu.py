"""SignWriting in Unicode (SWU): conversion to and from FSW, and the SWU reader.

SWU (draft-10 §1.2) writes each symbol as one plane-4 character (U+40001-U+4F428), each number
250-749 as one character U+1D80C-U+1D9FF, and the markers A, B, L, M, R as U+1D800-U+1D804.
The reader converts a sign to FSW character by character and reads that with the FSW grammar,
keeping spans in SWU characters; so both forms give the same model.

Example::

    >>> fsw_from_swu(swu_from_fsw("M518x529S14c20481x471")) == "M518x529S14c20481x471"
    True
"""

from __future__ import annotations

import re

from slcompile import errors
from slcompile.errors import Diagnostic, Span
from slcompile.ir.sign import SWU_LAYOUT, Document, Item, Punctuation, Symbol
from slcompile.syntax import fsw

SYMBOL_FIRST, SYMBOL_LAST = 0x40001, 0x4F428
NUMBER_FIRST, NUMBER_LAST = 0x1D80C, 0x1D9FF
MARKERS = {0x1D800: "A", 0x1D801: "B", 0x1D802: "L", 0x1D803: "M", 0x1D804: "R"}
MARKER_CODES = {letter: code for code, letter in MARKERS.items()}
NULL_CODE = 0x40000

_SYMBOL = "[\U00040001-\U0004F428]"
_NUMBER = "[\U0001D80C-\U0001D9FF]"
_SIGN_RE = re.compile(
    f"(?:\U0001D800(?:\U00040000|{_SYMBOL})+)?[\U0001D801-\U0001D804]{_NUMBER}{_NUMBER}"
    f"(?:{_SYMBOL}{_NUMBER}{_NUMBER})*"
)
_PUNCT_RE = re.compile(f"[\U0004F2A1-\U0004F428]{_NUMBER}{_NUMBER}")
_FSW_TOKEN_RE = re.compile(r"A|[BLMR]|S[0-9a-f]{5}|[0-9]{3}x[0-9]{3}|[0-9]{3}")
HEX = "0123456789abcdef"


def key_from_code(code: int) -> str:
    """FSW key of an SWU symbol code point (U+40000 is the null symbol S00000)."""
    if code == NULL_CODE:
        return fsw.NULL
    index = code - SYMBOL_FIRST
    return f"S{0x100 + index // 96:x}{index % 96 // 16}{HEX[index % 16]}"


def code_from_key(key: str) -> int:
    if key == fsw.NULL:
        return NULL_CODE
    return SYMBOL_FIRST + (int(key[1:4], 16) - 0x100) * 96 + int(key[4]) * 16 + int(key[5], 16)


def fsw_from_swu(text: str) -> str:
    """Convert SWU text (signs, punctuation, spaces) to FSW; other characters are kept as they
    are, so that the FSW reader reports them."""
    out = []
    previous_number = False
    for char in text:
        code = ord(char)
        if NUMBER_FIRST <= code <= NUMBER_LAST:
            out.append(("x" if previous_number else "") + str(code - NUMBER_FIRST + 250))
            previous_number = not previous_number
            continue
        if SYMBOL_FIRST - 1 <= code <= SYMBOL_LAST:
            out.append(key_from_code(code))
        else:
            out.append(MARKERS.get(code, char))
        previous_number = False
    return "".join(out)


def swu_from_fsw(text: str) -> str:
    """Convert FSW text to SWU.  Raises ValueError on anything that is not FSW."""
    out = []
    for piece in re.split(r"( )", text):
        if piece == " " or not piece:
            out.append(piece)
            continue
        at = 0
        for match in _FSW_TOKEN_RE.finditer(piece):
            if match.start() != at:
                break
            token = match.group()
            if token in MARKER_CODES:
                out.append(chr(MARKER_CODES[token]))
            elif token.startswith("S"):
                out.append(chr(code_from_key(token)))
            else:
                for number in token.split("x"):
                    value = int(number)
                    if not 250 <= value <= 749:
                        raise ValueError(f"number {value} outside 250-749 at offset {at}")
                    out.append(chr(NUMBER_FIRST + value - 250))
            at = match.end()
        if at != len(piece):
            raise ValueError(f"not FSW at {piece[at:at + 10]!r}")
    return "".join(out)


def parse_swu(text: str, name: str = "<swu>") -> Document:
    """Read SWU text: one entry per non-blank line, signs and punctuation separated by spaces."""
    return fsw.read_lines(text, name, "swu", _read_line)


def _read_line(content: str, start: int, line: int, column: int,
               entry: int) -> tuple[tuple[Item, ...], list[Diagnostic]]:
    items: list[Item] = []
    diagnostics: list[Diagnostic] = []
    at = 0
    for token in content.split(" "):
        if token:
            span = Span(start + at, start + at + len(token), line, column + at)
            item = _read_token(token, span, entry, diagnostics)
            if item is not None:
                items.append(item)
        at += len(token) + 1
    return tuple(items), diagnostics


def _read_token(token: str, span: Span, entry: int, diagnostics: list[Diagnostic]) -> Item | None:
    if _PUNCT_RE.fullmatch(token):
        key = key_from_code(ord(token[0]))
        x, y = (ord(c) - NUMBER_FIRST + 250 for c in token[1:])
        return Punctuation(Symbol.placed(key, x, y, span))
    if _SIGN_RE.fullmatch(token):
        found = fsw.parse_sign(fsw_from_swu(token), span.start, span.line, span.column, entry)
        if found.sign is not None:
            return found.sign._replace(span=span, layout=SWU_LAYOUT)
    diagnostics.append(_explain(token, span, entry))
    return None


def _explain(token: str, span: Span, entry: int) -> Diagnostic:
    """Explain an SWU token that failed the grammar: a stray character, or the FSW reader's
    first complaint about the converted token, mapped back to SWU characters."""
    for at, char in enumerate(token):
        code = ord(char)
        if not (SYMBOL_FIRST - 1 <= code <= SYMBOL_LAST or NUMBER_FIRST <= code <= NUMBER_LAST
                or code in MARKERS):
            return errors.error(
                "SW110", f"U+{code:04X} is not an SWU character", _at(span, at),
                "an SWU sign is an optional U+1D800 prefix, a box marker U+1D801-1D804, two "
                "numbers, then symbols each followed by two numbers", entry)
    converted, origin = _convert_with_origin(token)
    fsw_span = Span(0, len(converted), 1, 1)
    if converted.startswith("S"):
        found = next(fsw._explain_punctuation(converted, fsw_span, entry), None)
    else:
        found = next(fsw._explain(converted, 0, 1, 1, entry), None)
    if found is None or found.span is None:
        return errors.error("SW110", "malformed SWU sign", span, entry=entry)
    at = origin[min(found.span.start, len(origin) - 1)]
    return errors.error("SW110" if found.code == "SW100" else found.code, found.message,
                        _at(span, at), found.hint, entry)


def _convert_with_origin(token: str) -> tuple[str, list[int]]:
    """FSW of an SWU token and, for each FSW character, the index of its SWU character."""
    pieces: list[str] = []
    origin: list[int] = []
    previous_number = False
    for at, char in enumerate(token):
        code = ord(char)
        if NUMBER_FIRST <= code <= NUMBER_LAST:
            piece = ("x" if previous_number else "") + str(code - NUMBER_FIRST + 250)
            previous_number = not previous_number
        else:
            piece = key_from_code(code) if code not in MARKERS else MARKERS[code]
            previous_number = False
        pieces.append(piece)
        origin.extend([at] * len(piece))
    return "".join(pieces), origin


def _at(span: Span, at: int) -> Span:
    return Span(span.start + at, span.start + at + 1, span.line, span.column + at)

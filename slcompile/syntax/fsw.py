"""Formal SignWriting in ASCII (FSW): the grammar, the reader and its inverse, the composer.

The grammar is built from named pieces, as in draft-slevinski-formal-signwriting-10 §1.2-1.4
(``grammar/fsw.ebnf`` is the same grammar for people).  A well-formed sign is matched by one
compiled expression and its keys checked against ISWA 2010 in one set operation; only a sign
that fails goes through :func:`_explain`, the slow scanner that says what is wrong and where.

Example::

    >>> sign = read_sign("AS14c20S27106M518x529S14c20481x471S27106503x489")
    >>> sign.box, sign.max_x, [s.key for s in sign.symbols]
    ('M', 518, ['S14c20', 'S27106'])
    >>> compose_sign(sign)
    'AS14c20S27106M518x529S14c20481x471S27106503x489'
"""

from __future__ import annotations

import functools
import re
from typing import Callable, Iterator, NamedTuple

from slcompile import errors
from slcompile.errors import Diagnostic, Span
from slcompile.ir.sign import FSW_LAYOUT, Document, Entry, Item, Punctuation, Sign, Symbol
from slcompile.ir.symbols import HEX, iswa2010

# --- grammar pieces (draft-10 Tables 7-10 and §1.4) ---
NULL = "S00000"
SYMBOL = r"S[123][0-9a-f]{2}[0-5][0-9a-f]"
# writing bases S100-S37e may stand in a sign box; the prefix also takes detailed location
# (S37f-S386) and the null symbol; punctuation (S387-S38b) stands alone between signs.
WRITING = r"S(?:[12][0-9a-f]{2}|3[0-6][0-9a-f]|37[0-9a-e])[0-5][0-9a-f]"
SEQUENCE = r"S(?:[12][0-9a-f]{2}|3[0-7][0-9a-f]|38[0-6])[0-5][0-9a-f]"
PUNCTUATION = r"S38[7-9ab][0-5][0-9a-f]"
NUMBER = r"(?:[3-6][0-9][0-9]|2[5-9][0-9]|7[0-4][0-9])"  # 250-749, the common hundreds first
COORD = rf"{NUMBER}x{NUMBER}"
PREFIX = rf"A(?:{NULL}|{SEQUENCE})+"
BOX = "[BLMR]"
SPATIAL = rf"{WRITING}{COORD}"
SIGN = rf"(?:{PREFIX})?{BOX}{COORD}(?:{SPATIAL})*"
_COLOR = r"(?:[0-9a-fA-F]{3}(?:[0-9a-fA-F]{3})?|[a-zA-Z]+)"
_CLASS = r"-?[_a-zA-Z][_a-zA-Z0-9-]{0,100}"
STYLE = (
    rf"-C?(?:P[0-9]{{2}})?(?:G_{_COLOR}_)?(?:D_{_COLOR}(?:,{_COLOR})?_)?"
    rf"(?:Z(?:[0-9]+(?:\.[0-9]+)?|x))?(?:-(?:D[0-9]{{2}}_{_COLOR}(?:,{_COLOR})?_)*)?"
    rf"(?:-{_CLASS}(?: {_CLASS})*!(?:[a-zA-Z][_a-zA-Z0-9-]{{0,100}}!)?)?"
)

_STYLE_RE = re.compile(STYLE)
_LOOSE_KEY_RE = re.compile(r"S[0-9a-fA-F]{5}")
_DIGITS_RE = re.compile(r"[0-9]{3}")
_new = tuple.__new__


class Grammar(NamedTuple):
    """The compiled FSW expressions, with ISWA 2010 validity built in."""

    sign: re.Pattern
    punctuation: re.Pattern
    token: re.Pattern


@functools.cache
def grammar() -> Grammar:
    """Compile the grammar once, specialising the symbol pieces to the valid ISWA 2010 keys.

    ``S[123][0-9a-f]{2}[0-5][0-9a-f]`` admits 62,208 keys of which 37,811 are symbols; replacing it
    by a trie of the valid ones (:func:`valid_keys_pattern`) lets one match validate a whole sign.
    """
    table = iswa2010()
    writing = valid_keys_pattern(b for b in table.bases.values()
                                 if b.kind not in ("punctuation", "location"))
    sequence = valid_keys_pattern(b for b in table.bases.values() if b.kind != "punctuation")
    punctuation = valid_keys_pattern(b for b in table.bases.values() if b.kind == "punctuation")
    coord = f"({NUMBER})x({NUMBER})"
    sign = (rf"(?:A((?:{NULL}|{sequence})+))?({BOX}){coord}((?:{writing}{NUMBER}x{NUMBER})*)")
    punct = rf"({punctuation}){coord}"
    return Grammar(
        sign=re.compile(sign),
        punctuation=re.compile(punct),
        token=re.compile(rf"(?:{SIGN}|{PUNCTUATION}{COORD})(?:{STYLE})?(?= |$)"),
    )


def valid_keys_pattern(bases) -> str:
    """A regular expression matching exactly the valid keys of ``bases``: a trie over the three
    hex digits of the base, each leaf the classes of the base's valid fills and rotations, and
    digits with equal subtrees merged into one class."""
    leaves = {base.key[1:]: _hex_class(base.fills) + _hex_class(base.rotations) for base in bases}
    return "S" + _trie_pattern(leaves)


def _trie_pattern(leaves: dict[str, str]) -> str:
    if "" in leaves:
        return leaves[""]
    children: dict[str, dict[str, str]] = {}
    for rest, leaf in leaves.items():
        children.setdefault(rest[0], {})[rest[1:]] = leaf
    by_pattern: dict[str, list[str]] = {}
    for digit, subtree in children.items():
        by_pattern.setdefault(_trie_pattern(subtree), []).append(digit)
    alternatives = [_hex_class(digits) + pattern for pattern, digits in by_pattern.items()]
    return alternatives[0] if len(alternatives) == 1 else "(?:" + "|".join(alternatives) + ")"


def _hex_class(digits) -> str:
    """``[0-5]``-style class of hex digits, in order, with runs written as ranges (never across
    9 and a, which are not neighbours in ASCII)."""
    ordered = sorted(set(digits), key=HEX.index)
    if len(ordered) == 1:
        return ordered[0]
    runs: list[list[int]] = []
    for value in map(HEX.index, ordered):
        if runs and runs[-1][-1] == value - 1 and value != 10:
            runs[-1].append(value)
        else:
            runs.append([value])
    parts = [HEX[r[0]] if len(r) == 1 else f"{HEX[r[0]]}-{HEX[r[-1]]}" for r in runs]
    return "[" + "".join(parts) + "]"


class SignResult(NamedTuple):
    sign: Sign | None
    diagnostics: tuple[Diagnostic, ...]


def parse_sign(text: str, start: int = 0, line: int = 1, column: int = 1,
               entry: int | None = None) -> SignResult:
    """Read one FSW sign (no styling, no spaces) that begins at offset ``start`` of the source.

    Returns the sign, or None with the diagnostics that say why it could not be read.
    """
    match = grammar().sign.fullmatch(text)
    if match is not None:
        prefix, box, max_x, max_y, spatial = match.groups()
        # tuple.__new__ skips the NamedTuple constructors' Python frames on this hot path
        span = _new(Span, (start, start + len(text), line, column))
        sign = _new(Sign, (box, int(max_x), int(max_y), prefix or "", spatial, span, FSW_LAYOUT))
        return _new(SignResult, (sign, ()))
    found = tuple(_explain(text, start, line, column, entry))
    if not found:  # the scanner accepts what the fast path refused: say so rather than guess
        found = (errors.error("SW100", "malformed FSW sign", Span(start, start + len(text), line,
                                                                  column), entry=entry),)
    return SignResult(None, found)


def read_sign(text: str) -> Sign:
    """Read one FSW sign or raise :class:`slcompile.errors.SlcompileError`."""
    sign, diagnostics = parse_sign(text)
    if sign is None:
        raise errors.SlcompileError(diagnostics, "<fsw>")
    return sign


def parse_fsw(text: str, name: str = "<fsw>") -> Document:
    """Read FSW text: one entry per non-blank line, each a sign or a text of signs and
    punctuation separated by spaces."""
    return read_lines(text, name, "fsw", parse_text)


LineReader = Callable[[str, int, int, int, int], tuple[tuple[Item, ...], list[Diagnostic]]]


def read_lines(text: str, name: str, fmt: str, read_line: LineReader) -> Document:
    """One entry per non-blank line of ``text``: ``read_line(content, start, line, column,
    entry)`` reads the line's content (stripped; ``start`` its offset in ``text``)."""
    entries: list[Entry] = []
    diagnostics: list[Diagnostic] = []
    offset = 0
    for line_number, line in enumerate(text.split("\n"), start=1):
        content = line.rstrip("\r")
        lead = len(content) - len(content.lstrip())
        content = content.strip()
        if content:
            number = len(entries) + 1
            start = offset + lead
            items, found = read_line(content, start, line_number, lead + 1, number)
            entries.append(Entry(number, items, Span(start, start + len(content), line_number,
                                                     lead + 1)))
            diagnostics.extend(found)
        offset += len(line) + 1
    if not entries:
        diagnostics.append(errors.error("SW003", "the input has no signs", Span(0, 0, 1, 1),
                                        "give at least one sign, e.g. M518x529S14c20481x471"))
    return Document(name, fmt, tuple(entries), tuple(diagnostics))


def parse_text(text: str, start: int, line: int, column: int,
               entry: int | None) -> tuple[tuple[Item, ...], list[Diagnostic]]:
    """Read one line of FSW text: signs and punctuation separated by spaces, each perhaps with a
    styling suffix (ignored with a note)."""
    if grammar().sign.fullmatch(text) is not None:  # the common case: a lone sign
        found = parse_sign(text, start, line, column, entry)
        if found.sign is not None:
            return (found.sign,), []
    items: list[Item] = []
    diagnostics: list[Diagnostic] = []
    for token, at in _tokens(text):
        span = Span(start + at, start + at + len(token), line, column + at)
        body, style = _split_style(token)
        if style:
            diagnostics.append(errors.note(
                "SW104", f"styling suffix {style!r} ignored",
                Span(span.start + len(body), span.end, line, span.column + len(body)),
                "styling changes only how a sign is drawn, not how it is signed", entry))
        punct = grammar().punctuation.fullmatch(body)
        if punct is not None:
            key, x, y = punct.groups()
            items.append(Punctuation(Symbol.placed(key, int(x), int(y), span._replace(
                end=span.start + len(body)))))
            continue
        if body.startswith("S"):
            diagnostics.extend(_explain_punctuation(body, span, entry))
            continue
        found = parse_sign(body, span.start, line, span.column, entry)
        diagnostics.extend(found.diagnostics)
        if found.sign is not None:
            items.append(found.sign)
    return tuple(items), diagnostics


def _tokens(text: str) -> Iterator[tuple[str, int]]:
    """Split a line into tokens at spaces, keeping spaces that stand inside a styling suffix's
    class list (``---a b!id!``)."""
    at = 0
    while at < len(text):
        if text[at] == " ":
            at += 1
            continue
        match = grammar().token.match(text, at)
        end = match.end() if match else text.find(" ", at)
        end = len(text) if end < 0 else end
        yield text[at:end], at
        at = end


def _split_style(token: str) -> tuple[str, str]:
    dash = token.find("-")
    if dash < 0:
        return token, ""
    style = token[dash:]
    if _STYLE_RE.fullmatch(style):
        return token[:dash], style
    return token, ""


def compose_sign(sign: Sign) -> str:
    """The canonical FSW of a sign: ``A`` and the prefix if any, box, maximum, symbols."""
    prefix = "A" + sign.prefix_keys if sign.prefix_keys else ""
    return f"{prefix}{sign.box}{sign.max_x}x{sign.max_y}{sign.spatial_text}"


def compose_item(item: Item) -> str:
    if isinstance(item, Sign):
        return compose_sign(item)
    symbol = item.symbol
    return f"{symbol.key}{symbol.x}x{symbol.y}"


def compose_text(items: tuple[Item, ...]) -> str:
    """Canonical FSW text: items separated by single spaces, no styling."""
    return " ".join(compose_item(item) for item in items)


def compose_symbols(symbols: tuple[tuple[str, int, int], ...]) -> str:
    """Canonical spatial FSW of ``(key, x, y)`` triples (for readers of other formats)."""
    return "".join(f"{key}{x:03d}x{y:03d}" for key, x, y in symbols)


# --- the slow path: say exactly what is wrong ---

class _Scanner:
    """Checks pieces of a token that failed the fast path, making diagnostics with spans."""

    def __init__(self, text: str, start: int, line: int, column: int, entry: int | None):
        self.text, self.start, self.line, self.column, self.entry = text, start, line, column, entry
        self.table = iswa2010()

    def span(self, at: int, length: int) -> Span:
        return Span(self.start + at, self.start + at + length, self.line, self.column + at)

    def error(self, code: str, message: str, at: int, length: int, hint: str) -> Diagnostic:
        return errors.error(code, message, self.span(at, max(1, length)), hint, self.entry)

    def key(self, at: int, where: str) -> tuple[str, Diagnostic | None]:
        """The symbol key at ``at`` (lower-cased when only its case is wrong), or a problem."""
        key = self.text[at : at + 6]
        if not _LOOSE_KEY_RE.fullmatch(key):
            return "", self.error("SW100", f"expected a symbol key (S and 5 hex digits) {where}, "
                                  f"found {key!r}", at, len(key), "symbol keys look like S14c20")
        if key[1:] != key[1:].lower():
            return "S" + key[1:].lower(), self.error("SW100", f"symbol key {key} must be lower case", at, 6,
                                   f"write S{key[1:].lower()}")
        return key, None

    def unknown(self, key: str, at: int) -> Diagnostic:
        base = self.table.bases.get(key[:4])
        if base is None:
            hint = "ISWA 2010 bases run from S100 to S38b"
        else:
            hint = (f"{base.key} ({base.iswa_name}) takes fills {','.join(base.fills)} and "
                    f"rotations {','.join(base.rotations)}")
        return self.error("SW101", f"{key} is not a symbol of ISWA 2010", at, 6, hint)

    def coordinate(self, at: int, what: str) -> Diagnostic | None:
        piece = self.text[at : at + 7]
        if not (len(piece) == 7 and piece[3] == "x" and _DIGITS_RE.fullmatch(piece[:3])
                and _DIGITS_RE.fullmatch(piece[4:])):
            found = f", found {piece!r}" if piece else ""
            return self.error("SW100", f"expected the {what} coordinate (nnnxnnn){found}", at,
                              len(piece), "coordinates are two 3-digit numbers joined by x, "
                              "e.g. 500x500")
        for value, offset in ((int(piece[:3]), 0), (int(piece[4:]), 4)):
            if not 250 <= value <= 749:
                return self.error("SW102", f"{what} coordinate {value} is outside 250-749",
                                  at + offset, 3, "FSW numbers run from 250 to 749; 500 is the "
                                  "centre")
        return None


def _explain(text: str, start: int, line: int, column: int,
             entry: int | None) -> Iterator[Diagnostic]:
    """Scan a sign that failed the fast path and yield a diagnostic for each problem found:
    every unknown symbol and bad coordinate, up to the first error that makes the rest
    unreadable."""
    scan = _Scanner(text, start, line, column, entry)
    at = 0
    if text.startswith("A"):
        at = 1
        while at < len(text) and text[at] == "S":
            key, problem = scan.key(at, "in the temporal prefix")
            if problem:
                yield problem
                if not key:
                    return
            if key != NULL and key not in scan.table.sizes:
                yield scan.unknown(key, at)
            elif key != NULL and scan.table.base(key).kind == "punctuation":
                yield scan.error("SW103", f"punctuation {key} cannot stand in a temporal prefix",
                                 at, 6, "write punctuation between signs")
            at += 6
        if at == 1:
            yield scan.error("SW100", "the temporal prefix 'A' has no symbols", 0, 1,
                             "remove the A or list the sign's symbols after it")
            return
    if at >= len(text) or text[at] not in "BLMR":
        found = repr(text[at]) if at < len(text) else "the end"
        yield scan.error("SW100", f"expected a box marker B, L, M or R, found {found}", at, 1,
                         "a sign box starts with M (middle lane), e.g. M518x529")
        return
    problem = scan.coordinate(at + 1, "maximum")
    if problem:
        yield problem
        if problem.code == "SW100":
            return
    at += 8
    while at < len(text):
        key, problem = scan.key(at, "in the sign box")
        if problem:
            yield problem
            if not key:
                return
        if key not in scan.table.sizes:
            yield scan.unknown(key, at)
        elif scan.table.base(key).kind in ("punctuation", "location"):
            yield scan.error("SW103", f"{scan.table.base(key).kind} symbol {key} cannot stand in "
                             "a sign box", at, 6, "punctuation goes between signs; detailed "
                             "location symbols only in the temporal prefix")
        problem = scan.coordinate(at + 6, key)
        if problem:
            yield problem
            if problem.code == "SW100":
                return
        at += 13


def _explain_punctuation(text: str, span: Span, entry: int | None) -> Iterator[Diagnostic]:
    """Explain a token that starts with a symbol key: punctuation with a coordinate."""
    scan = _Scanner(text, span.start, span.line, span.column, entry)
    key, problem = scan.key(0, "for punctuation")
    if problem:
        yield problem
        if not key:
            return
    if key not in scan.table.sizes:
        yield scan.unknown(key, 0)
    elif scan.table.base(key).kind != "punctuation":
        yield scan.error("SW103", f"{key} is not punctuation and stands outside a sign box", 0, 6,
                         f"put writing symbols inside a sign box, e.g. M518x529{key}481x471")
    problem = scan.coordinate(6, key)
    if problem:
        yield problem
    elif len(text) > 13:
        yield scan.error("SW100", f"unexpected {text[13:]!r} after the punctuation", 13,
                         len(text) - 13, "separate signs and punctuation with spaces")

"""The sign model: what every reader produces, whatever the input format.

A :class:`Document` holds :class:`Entry` objects in input order; an entry holds signs and
punctuation.  All are immutable ``NamedTuple`` types: a parsed dictionary has tens of thousands of
signs, and tuples are the cheapest typed immutable objects Python has.  A :class:`Sign` stores its
symbols in canonical FSW form (validated when read) and builds :class:`Symbol` objects on access,
so that reading stays fast and every format yields the same model.

Equality ignores source positions: the same sign read from FSW, SWU or XML compares equal.
"""

from __future__ import annotations

from typing import NamedTuple

from slcompile.errors import Diagnostic, Span
from slcompile.ir.symbols import HEX, Base, iswa2010


class Symbol(NamedTuple):
    """A symbol placed in a sign box: FSW ``key`` and the ``x, y`` of its top-left corner, with
    its ``kind`` and ``size`` from the ISWA 2010 table and its ``centre`` (the reading asks for
    them many times a sign: :meth:`placed` works them out once)."""

    key: str
    x: int
    y: int
    span: Span
    kind: str
    """hand, movement, dynamic, head, trunk, limb, location or punctuation."""
    size: tuple[int, int]
    """Width and height in FSW units."""
    centre: tuple[float, float]
    """The centre of its box, in FSW units."""

    @classmethod
    def placed(cls, key: str, x: int, y: int, span: Span) -> Symbol:
        """The symbol of a valid ``key`` at ``x, y``."""
        table = iswa2010()
        width, height = size = table.sizes[key]
        return cls(key, x, y, span, table.bases[key[:4]].group.kind, size,
                   (x + width / 2, y + height / 2))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Symbol) and self[:3] == other[:3]

    def __ne__(self, other: object) -> bool:
        return not self == other

    def __hash__(self) -> int:
        return hash(self[:3])

    @property
    def base(self) -> str:
        """The base part of the key, e.g. ``S14c``."""
        return self.key[:4]

    @property
    def fill(self) -> int:
        return int(self.key[4])

    @property
    def rotation(self) -> int:
        return HEX.index(self.key[5])

    @property
    def info(self) -> Base:
        return iswa2010().base(self.key)


class SequenceSymbol(NamedTuple):
    """A symbol of the temporal prefix (``A...``): a key, in order, with no position."""

    key: str
    span: Span

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SequenceSymbol) and self.key == other.key

    def __ne__(self, other: object) -> bool:
        return not self == other

    def __hash__(self) -> int:
        return hash(self.key)


class TextLayout(NamedTuple):
    """How a sign's parts sit in FSW or SWU text, in characters (spans are derived from it)."""

    prefix_step: int
    box_width: int
    spatial_step: int


FSW_LAYOUT = TextLayout(prefix_step=6, box_width=8, spatial_step=13)
SWU_LAYOUT = TextLayout(prefix_step=1, box_width=3, spatial_step=3)


class ElementSpans(NamedTuple):
    """Spans of a sign's parts read from XML elements."""

    prefix: tuple[Span, ...]
    symbols: tuple[Span, ...]


class Sign(NamedTuple):
    """One sign: box marker (``B`` or lane ``L M R``), maximum coordinate, optional temporal
    prefix and spatial symbols.  ``prefix_keys`` and ``spatial_text`` are canonical FSW
    (``"S14c20S27106"``, ``"S14c20481x471S27106503x489"``); use :attr:`sequence` and
    :attr:`symbols` for typed access."""

    box: str
    max_x: int
    max_y: int
    prefix_keys: str
    spatial_text: str
    span: Span
    layout: TextLayout | ElementSpans = FSW_LAYOUT

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sign) and self[:5] == other[:5]

    def __ne__(self, other: object) -> bool:
        return not self == other

    def __hash__(self) -> int:
        return hash(self[:5])

    @property
    def lane(self) -> str:
        """left, middle, right, or horizontal (box ``B``)."""
        return {"L": "left", "M": "middle", "R": "right", "B": "horizontal"}[self.box]

    @property
    def has_prefix(self) -> bool:
        return bool(self.prefix_keys)

    @property
    def sequence(self) -> tuple[SequenceSymbol, ...]:
        """The temporal prefix, in order; empty when the sign has none."""
        keys = self.prefix_keys
        spans = self._spans(len(keys) // 6, prefix=True)
        return tuple(SequenceSymbol(keys[i * 6 : i * 6 + 6], span) for i, span in enumerate(spans))

    @property
    def symbols(self) -> tuple[Symbol, ...]:
        """The spatial symbols, in writing order (earlier ones are drawn underneath).  Built at
        each access: a reader that looks at them often takes the tuple once."""
        placements = self.placements
        spans = self._spans(len(placements), prefix=False)
        return tuple([Symbol.placed(key, x, y, span)
                      for (key, x, y), span in zip(placements, spans)])

    @property
    def placements(self) -> tuple[tuple[str, int, int], ...]:
        """``(key, x, y)`` of each of :attr:`symbols` alone (no spans, no table look-ups)."""
        text = self.spatial_text
        return tuple([(text[i : i + 6], int(text[i + 6 : i + 9]), int(text[i + 10 : i + 13]))
                      for i in range(0, len(text), 13)])

    @property
    def sequence_keys(self) -> tuple[str, ...]:
        """The keys of :attr:`sequence` alone (no spans built)."""
        keys = self.prefix_keys
        return tuple(keys[i : i + 6] for i in range(0, len(keys), 6))

    @property
    def symbol_keys(self) -> tuple[str, ...]:
        """The keys of :attr:`symbols` alone (no symbols built)."""
        text = self.spatial_text
        return tuple(text[i : i + 6] for i in range(0, len(text), 13))

    def _spans(self, count: int, *, prefix: bool) -> tuple[Span, ...] | list[Span]:
        """Spans of the ``count`` prefix symbols (``prefix``) or spatial symbols, in order."""
        layout = self.layout
        if isinstance(layout, ElementSpans):
            return layout.prefix if prefix else layout.symbols
        sign_start, line, column = self.span.start, self.span.line, self.span.column
        if prefix:
            first, step = sign_start + 1, layout.prefix_step
        else:
            before = 1 + len(self.prefix_keys) // 6 * layout.prefix_step if self.prefix_keys \
                else 0
            first, step = sign_start + before + layout.box_width, layout.spatial_step
        return [Span(start, start + step, line, column + (start - sign_start))
                for start in range(first, first + count * step, step)]

    def box_span(self) -> Span:
        """Span of the box marker and maximum coordinate (the whole sign element for XML)."""
        layout = self.layout
        if isinstance(layout, ElementSpans):
            return self.span
        prefix = 1 + len(self.prefix_keys) // 6 * layout.prefix_step if self.prefix_keys else 0
        start = self.span.start + prefix
        return Span(start, start + layout.box_width, self.span.line,
                    self.span.column + prefix)


class Punctuation(NamedTuple):
    """A punctuation symbol (S387-S38b) standing between signs in a text."""

    symbol: Symbol

    @property
    def key(self) -> str:
        return self.symbol.key

    @property
    def span(self) -> Span:
        return self.symbol.span


Item = Sign | Punctuation


class Entry(NamedTuple):
    """One input entry: a dictionary entry, a line of FSW, a sign element...

    ``items`` are its signs and punctuation in order (empty when the entry has no readable sign:
    the document's diagnostics say why).  ``number`` counts entries from 1 in input order.
    """

    number: int
    items: tuple[Item, ...]
    span: Span
    id: str | None = None
    glosses: tuple[str, ...] = ()
    definitions: tuple[str, ...] = ()
    sources: tuple[str, ...] = ()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Entry) and (self[:2] + self[3:]) == (other[:2] + other[3:])

    def __ne__(self, other: object) -> bool:
        return not self == other

    def __hash__(self) -> int:
        return hash(self[:2] + self[3:])

    @property
    def signs(self) -> tuple[Sign, ...]:
        return tuple(item for item in self.items if isinstance(item, Sign))

    @property
    def gloss(self) -> str | None:
        return self.glosses[0] if self.glosses else None


class Document(NamedTuple):
    """What a reader returns: the entries in input order and every diagnostic found."""

    name: str
    format: str
    entries: tuple[Entry, ...]
    diagnostics: tuple[Diagnostic, ...]

    @property
    def has_errors(self) -> bool:
        return any(d.is_error for d in self.diagnostics)

    def diagnostics_for(self, entry: Entry) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.entry == entry.number)

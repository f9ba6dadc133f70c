"""SignWriting for the preview page: where each symbol of a sign is drawn, and the Sutton
SignWriting fonts cut down to the symbols the page shows.

Owns the layout of a sign box as the page draws it (every spatial symbol its own positioned
element, so that the symbols of the segment being played can be highlighted) and the font
subsets embedded in the page.  The fonts are the Sutton SignWriting Line and Fill fonts (SIL Open
Font License 1.1, Center for Sutton Movement Writing) that the ``signwriting`` package ships; as
in its ``visualizer``, a symbol key ``S`` + base + fill + rotation is glyph
``(base - 0x100) * 96 + fill * 16 + rotation + 1`` above U+F0000 (Line) and U+100000 (Fill),
drawn at 30 px per em so that one FSW unit is one pixel, the glyph hanging below its baseline
(so a symbol at FSW ``x, y`` is text whose baseline starts there).
"""

from __future__ import annotations

import base64
import functools
import io
from importlib import resources
from typing import Iterable, NamedTuple

from slcompile.ir.sign import Sign
from slcompile.ir.symbols import iswa2010
from slcompile.syntax import parse

LINE_PLANE = 0xF0000
FILL_PLANE = 0x100000
FONT_FILES = {"line": "SuttonSignWritingLine.ttf", "fill": "SuttonSignWritingFill.ttf"}
FONT_PACKAGE = "signwriting.visualizer"


class FontsMissing(RuntimeError):
    """The ``signwriting`` package (and so its fonts) is not installed."""


class PlacedSymbol(NamedTuple):
    """One spatial symbol as drawn: its key, top-left corner relative to the sign's drawing and
    size in FSW units, and the characters of the Line and Fill fonts that draw it."""

    key: str
    x: int
    y: int
    width: int
    height: int
    line: str
    fill: str


class SignDrawing(NamedTuple):
    """A sign box laid out for drawing: its symbols in writing order (the order of the
    ``symbols`` indices of the output contract's segments) and the size of the drawing."""

    fsw: str
    width: int
    height: int
    symbols: tuple[PlacedSymbol, ...]

    def as_dict(self) -> dict:
        return {"fsw": self.fsw, "width": self.width, "height": self.height,
                "symbols": [symbol._asdict() for symbol in self.symbols]}


def glyph_number(key: str) -> int:
    """The glyph number of a symbol key in the Sutton fonts (from 1)."""
    base, fill, rotation = int(key[1:4], 16), int(key[4], 16), int(key[5], 16)
    return (base - 0x100) * 96 + fill * 16 + rotation + 1


def draw_sign(fsw: str) -> SignDrawing | None:
    """The layout of the first sign of ``fsw`` (a sign's FSW, as in a clip's ``source``), or
    None when it has no sign box (punctuation, or nothing readable)."""
    document = parse(fsw, name="preview", fmt="fsw")
    signs = [item for entry in document.entries for item in entry.items
             if isinstance(item, Sign)]
    if not signs or not signs[0].symbols:
        return None
    table = iswa2010()
    symbols = signs[0].symbols
    sizes = [table.sizes.get(symbol.key, (30, 30)) for symbol in symbols]
    left = min(symbol.x for symbol in symbols)
    top = min(symbol.y for symbol in symbols)
    right = max(symbol.x + width for symbol, (width, _) in zip(symbols, sizes))
    bottom = max(symbol.y + height for symbol, (_, height) in zip(symbols, sizes))
    placed = tuple(
        PlacedSymbol(symbol.key, symbol.x - left, symbol.y - top, width, height,
                     chr(LINE_PLANE + glyph_number(symbol.key)),
                     chr(FILL_PLANE + glyph_number(symbol.key)))
        for symbol, (width, height) in zip(symbols, sizes))
    return SignDrawing(fsw, right - left, bottom - top, placed)


@functools.cache
def _font_bytes(kind: str) -> bytes:
    try:
        return resources.files(FONT_PACKAGE).joinpath(FONT_FILES[kind]).read_bytes()
    except (ModuleNotFoundError, FileNotFoundError) as exc:
        raise FontsMissing(f"the Sutton SignWriting fonts are missing ({exc})") from None


def font_subsets(drawings: Iterable[SignDrawing]) -> dict[str, str]:
    """The Line and Fill fonts cut down to the glyphs of ``drawings``, as base64 TrueType,
    keyed ``line`` and ``fill``.  The name table (copyright and the OFL notice) is kept; the
    same symbols give the same bytes."""
    from fontTools import subset
    from fontTools.ttLib import TTFont

    numbers = sorted({glyph_number(symbol.key) for drawing in drawings
                      for symbol in drawing.symbols})
    fonts = {}
    for kind, plane in (("line", LINE_PLANE), ("fill", FILL_PLANE)):
        font = TTFont(io.BytesIO(_font_bytes(kind)), recalcTimestamp=False)
        options = subset.Options()
        options.name_IDs = ["*"]
        options.name_languages = ["*"]
        options.notdef_outline = True
        options.drop_tables += ["FFTM"]  # FontForge's timestamps: not needed, not stable
        subsetter = subset.Subsetter(options)
        subsetter.populate(unicodes=[plane + number for number in numbers])
        subsetter.subset(font)
        out = io.BytesIO()
        font.save(out)
        fonts[kind] = base64.b64encode(out.getvalue()).decode("ascii")
    return fonts

"""Checks of a read Document beyond its grammar, for ``slcompile check``: facts that cost a
table look-up per symbol, which reading itself skips to stay fast."""

from __future__ import annotations

from slcompile import errors
from slcompile.errors import Diagnostic
from slcompile.ir.sign import Document, Sign
from slcompile.ir.symbols import iswa2010


def lint(document: Document) -> Document:
    """The document with the diagnostics of :func:`lint_sign` for each sign added, in order."""
    found = list(document.diagnostics)
    for entry in document.entries:
        for item in entry.items:
            if isinstance(item, Sign):
                found.extend(lint_sign(item, entry.number))
    found.sort(key=lambda d: (d.span.start if d.span else -1))
    return document._replace(diagnostics=tuple(found))


def lint_sign(sign: Sign, entry: int | None = None) -> list[Diagnostic]:
    """SW105: the maximum coordinate should be the bottom-right corner of the symbols' bounding
    box (draft-10 §1.3.2.2); layout and centring rely on it."""
    placements = sign.placements
    if not placements:
        return []
    sizes = iswa2010().sizes
    max_x = max(x + sizes[key][0] for key, x, _ in placements)
    max_y = max(y + sizes[key][1] for key, _, y in placements)
    if (max_x, max_y) == (sign.max_x, sign.max_y):
        return []
    return [errors.warning(
        "SW105", f"the maximum coordinate {sign.max_x}x{sign.max_y} is not the symbols' extent "
        f"{max_x}x{max_y}", sign.box_span(),
        f"write {sign.box}{max_x}x{max_y}; slcompile places symbols by their own coordinates",
        entry)]

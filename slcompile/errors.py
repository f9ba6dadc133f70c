"""Diagnostics: source spans, stable codes, severities, and their rendering for people.

Every problem slcompile finds in its input is a :class:`Diagnostic`; stages collect them and
never print.  ``render`` draws one with its source line and a caret.  The codes are stable
(tests and tools match on them); ``CODES`` documents each one.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple


class Span(NamedTuple):
    """Where something came from: character offsets ``[start, end)`` into the decoded input text,
    and the 1-based line and column of ``start``.  ``column`` is 0 where only the line is known."""

    start: int
    end: int
    line: int
    column: int


class Severity(enum.Enum):
    ERROR = "error"
    """The entry (or the document) could not be read as written."""
    WARNING = "warning"
    """Read, but something is probably not what the writer meant."""
    NOTE = "note"
    """Read; something was accepted and ignored."""


CODES: dict[str, str] = {
    # input and format
    "SW001": "the input format could not be recognised",
    "SW002": "the input could not be read or decoded",
    "SW003": "the input is empty",
    "SW004": "the input is larger than the size limit",
    # FSW and SWU text
    "SW100": "malformed FSW",
    "SW101": "a symbol that is not in ISWA 2010",
    "SW102": "a coordinate outside 250-749",
    "SW103": "a symbol that is not allowed where it stands",
    "SW104": "a styling suffix, accepted and ignored",
    "SW105": "the maximum coordinate does not match the symbols",
    "SW110": "malformed SWU",
    # XML
    "SW200": "the XML is not well formed",
    "SW201": "the root element is not one of this format's",
    "SW202": "the document does not follow slcompile's DTD for its format",
    "SW203": "a DOCTYPE internal subset or entity declaration (refused for safety)",
    "SW204": "the XML is nested deeper than the limit",
    "SW205": "an entry has no sign",
    "SW206": "an ISWA symbol id that is malformed or unknown",
    "SW207": "a symbol set slcompile cannot map to ISWA 2010",
    "SW208": "an attribute value that is not a number where one is needed",
    # analysis
    "SW301": "a movement or contact with no hand to act on",
    "SW302": "a hand written more than once with nothing to order its shapes",
    "SW303": "a contact written far from every hand",
    "SW304": "an ambiguous hand assignment (two hands written with symbols of one half)",
    "SW305": "a hand written out of reach of the body",
    "SW306": "an arrow for a hand that is not written",
    "SW307": "a symbol that no rule of the analysis realises",
    "SW401": "a sign with nothing the body can do (no hand, head, face or trunk symbol)",
    "SW402": "a letter that the chosen manual alphabet does not have",
    "SW403": "an avatar that cannot be read or cannot carry the animation",
    # retargeting onto foreign rigs (slcompile/retarget/)
    "SW440": "an avatar file that is not a glTF 2.0 slcompile can read",
    "SW441": "a rig that no table of lexicon/rigs/ recognises",
    "SW442": "a rig that cannot carry signing (a hand or its fingers missing)",
    "SW443": "bones of the avatar's rig that no joint of ours drives (they follow their parents)",
    "SW444": "joints of ours that the rig lacks, folded into their neighbours",
    "SW445": "how the face is carried (ARKit blendshapes, or not at all)",
    "SW446": "a clips file with no animation on slcompile's skeleton",
    # batch and the API
    "SW410": "an entry or input with nothing to compile (no sign the body can do)",
    "SW411": "an entry whose compilation failed inside slcompile (a bug: please report it)",
    "SW412": "an entry not compiled because the run stopped early (--fail-fast, a signal)",
    "SW413": "an output file that could not be written",
    # the preview page
    "SW420": "the preview page cannot be drawn: the SignWriting fonts are not installed",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Diagnostic:
    """One problem, with a stable ``code`` (see ``CODES``), where it is and how to fix it.

    ``entry`` is the 1-based number of the input entry it belongs to, or None for the document.
    """

    code: str
    severity: Severity
    message: str
    span: Span | None = None
    hint: str | None = None
    entry: int | None = None

    @property
    def is_error(self) -> bool:
        return self.severity is Severity.ERROR

    def as_dict(self) -> dict:
        return {
            "code": self.code,
            "severity": self.severity.value,
            "message": self.message,
            "line": self.span.line if self.span else None,
            "column": self.span.column if self.span else None,
            "offset": self.span.start if self.span else None,
            "hint": self.hint,
            "entry": self.entry,
        }


def error(code: str, message: str, span: Span | None = None, hint: str | None = None,
          entry: int | None = None) -> Diagnostic:
    return Diagnostic(code=code, severity=Severity.ERROR, message=message, span=span, hint=hint,
                      entry=entry)


def warning(code: str, message: str, span: Span | None = None, hint: str | None = None,
            entry: int | None = None) -> Diagnostic:
    return Diagnostic(code=code, severity=Severity.WARNING, message=message, span=span, hint=hint,
                      entry=entry)


def note(code: str, message: str, span: Span | None = None, hint: str | None = None,
         entry: int | None = None) -> Diagnostic:
    return Diagnostic(code=code, severity=Severity.NOTE, message=message, span=span, hint=hint,
                      entry=entry)


class SlcompileError(Exception):
    """Raised by the Python API when input has errors; carries every diagnostic found."""

    def __init__(self, diagnostics: tuple[Diagnostic, ...], source_name: str = "<input>"):
        self.diagnostics = diagnostics
        self.source_name = source_name
        first = next((d for d in diagnostics if d.is_error), diagnostics[0] if diagnostics else None)
        super().__init__(render(first, source_name) if first else "input has errors")


def render(diagnostic: Diagnostic, source_name: str, text: str | None = None) -> str:
    """Return ``name:line:col: severity[CODE]: message``, the source line with a caret under the
    span when ``text`` is given, and the hint."""
    span = diagnostic.span
    where = source_name
    if span is not None:
        where += f":{span.line}:{span.column}" if span.column else f":{span.line}"
    out = [f"{where}: {diagnostic.severity.value}[{diagnostic.code}]: {diagnostic.message}"]
    if span is not None and text is not None and span.column:
        line_start = span.start - (span.column - 1)
        line_end = text.find("\n", line_start)
        line = text[line_start : line_end if line_end >= 0 else len(text)].rstrip("\r")
        if len(line) <= 200:
            width = max(1, min(span.end, line_start + len(line)) - span.start)
            out.append("  | " + line)
            out.append("  | " + " " * (span.column - 1) + "^" * width)
    if diagnostic.hint:
        out.append(f"  = hint: {diagnostic.hint}")
    return "\n".join(out)

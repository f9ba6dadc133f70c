"""The batch report: one JSON line per input entry, in input order, and the summary.

A record holds ``input`` (the input's name), ``entry`` (its number there), ``id``, ``gloss``,
``status`` (``ok``, ``warning`` or ``error``), ``diagnostics`` (as ``Diagnostic.as_dict``),
``output`` (the file written or reused, else null), ``bytes`` (its size), ``seconds`` (the
entry's share of its chunk's compile time plus its own emit and write), ``unrealised`` (the
keys of the symbols no segment of the animation realises) and ``resumed`` (true when
``--resume`` reused the output).  An input that could not be read, or that has problems of its
own (not of one entry), gets one more record with ``entry`` null.  :class:`ReportWriter` takes
records as workers finish them, in any order, and writes them in input order through a
temporary file renamed into place when the run ends.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from slcompile.errors import Diagnostic
from slcompile.ir.sign import Entry


def status_of(diagnostics: Iterable[dict], has_output: bool) -> str:
    severities = {d["severity"] for d in diagnostics}
    if "error" in severities or not has_output:
        return "error"
    return "warning" if "warning" in severities else "ok"


def entry_record(input_name: str, entry: Entry | None, diagnostics: Iterable[Diagnostic | dict],
                 *, output: str | None = None, size: int | None = None, seconds: float = 0.0,
                 unrealised: Iterable[str] = (), resumed: bool = False,
                 status: str | None = None) -> dict:
    found = [d.as_dict() if isinstance(d, Diagnostic) else dict(d) for d in diagnostics]
    return {
        "input": input_name,
        "entry": entry.number if entry is not None else None,
        "id": entry.id if entry is not None else None,
        "gloss": entry.glosses[0] if entry is not None and entry.glosses else None,
        "status": status or status_of(found, output is not None),
        "diagnostics": found,
        "output": output,
        "bytes": size,
        "seconds": round(seconds, 4),
        "unrealised": list(unrealised),
        "resumed": resumed,
    }


@dataclass
class Tally:
    compiled: int = 0
    warnings: int = 0
    failed: int = 0
    resumed: int = 0

    def add(self, record: dict) -> None:
        if record["entry"] is None:  # an input's own problems: counted as failed if errors
            self.failed += record["status"] == "error"
            return
        if record["status"] == "error":
            self.failed += 1
            return
        self.compiled += 1
        self.warnings += record["status"] == "warning"
        self.resumed += bool(record["resumed"])


@dataclass
class ReportWriter:
    """Records of numbered tasks in, JSON lines in task order out (``path`` None: counted
    only)."""

    path: Path | None
    tally: Tally = field(default_factory=Tally)
    _pending: dict[int, list[dict]] = field(default_factory=dict)
    _next: int = 0
    _handle: object = None

    def __post_init__(self) -> None:
        if self.path is not None:
            self._partial = self.path.with_name(f".{self.path.name}.part")
            self._handle = open(self._partial, "w", encoding="utf-8", newline="\n")

    def add(self, task: int, records: list[dict]) -> None:
        self._pending[task] = records
        while self._next in self._pending:
            for record in self._pending.pop(self._next):
                self.tally.add(record)
                if self._handle is not None:
                    self._handle.write(json.dumps(record, ensure_ascii=False) + "\n")
            self._next += 1

    def close(self) -> None:
        """Write what is still pending (in task order) and move the report into place."""
        for task in sorted(self._pending):
            self._next = task
            self.add(task, self._pending[task])
        if self._handle is not None:
            self._handle.close()
            self._partial.replace(self.path)
            self._handle = None

    def discard(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._partial.unlink(missing_ok=True)
            self._handle = None

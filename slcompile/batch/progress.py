"""Progress of a batch on stderr: a bar redrawn in place on a terminal, plain lines otherwise.

``Progress.update(done)`` is cheap to call often: a terminal is redrawn at most every
``REDRAW_S``, and a log (a file or pipe) gets a line every ``LINE_S`` and a last one at the end,
e.g. ``1200/10708 entries, 410/s, 23 s left``.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

REDRAW_S = 0.1
LINE_S = 5.0
BAR_WIDTH = 30


class Progress:
    def __init__(self, total: int, stream: TextIO | None = None, *, enabled: bool = True,
                 clock=time.monotonic):
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        self.clock = clock
        self.started = clock()
        self.done = 0
        self._shown_at = None

    def update(self, done: int) -> None:
        self.done = done
        if not self.enabled:
            return
        now = self.clock()
        every = REDRAW_S if self.terminal else LINE_S
        if self._shown_at is not None and now - self._shown_at < every and done < self.total:
            return
        if self._shown_at is None and not self.terminal and done < self.total and \
                now - self.started < LINE_S:
            return
        self._shown_at = now
        self._show(now)

    def finish(self) -> None:
        """End the bar's line (a terminal) so that the summary starts on its own."""
        if self.enabled and self.terminal and self._shown_at is not None:
            self.stream.write("\n")
            self.stream.flush()

    def line(self, now: float | None = None) -> str:
        now = self.clock() if now is None else now
        elapsed = max(now - self.started, 1e-9)
        rate = self.done / elapsed
        text = f"{self.done}/{self.total} entries, {rate:.0f}/s"
        if self.done < self.total and rate > 0:
            text += f", {(self.total - self.done) / rate:.0f} s left"
        elif self.done >= self.total:
            text += f", {elapsed:.1f} s"
        return text

    def _show(self, now: float) -> None:
        if self.terminal:
            filled = int(BAR_WIDTH * self.done / self.total) if self.total else BAR_WIDTH
            bar = "#" * filled + "." * (BAR_WIDTH - filled)
            self.stream.write(f"\r[{bar}] {self.line(now)}\033[K")
        else:
            self.stream.write(self.line(now) + "\n")
        self.stream.flush()

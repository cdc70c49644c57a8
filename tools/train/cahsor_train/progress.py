"""One-line progress bars on stderr (redrawn at most 4 times a second on a terminal; one line per
finished bar otherwise, so a CI log stays short)."""

from __future__ import annotations

import sys
import time


class Bar:
    def __init__(self, label: str, total: int, enabled: bool = True, stream=None):
        self.label, self.total = label, max(int(total), 0)
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()
        self.last = 0.0
        self.done = 0
        self.note = ""

    def _line(self) -> str:
        el = time.monotonic() - self.t0
        f = self.done / self.total if self.total else 0.0
        width = 28
        bar = "#" * int(f * width) + "." * (width - int(f * width))
        eta = (el / self.done * (self.total - self.done)) if self.done else 0.0
        return (f"{self.label:<22} [{bar}] {100 * f:3.0f}% {self.done}/{self.total} "
                f"{el:6.1f} s  eta {eta:5.0f} s  {self.note}")

    def update(self, n: int = 1, note: str | None = None) -> None:
        self.done += n
        if note is not None:
            self.note = note
        if not self.tty:
            return
        now = time.monotonic()
        if now - self.last >= 0.25 or self.done >= self.total:
            self.last = now
            self.stream.write("\r" + self._line()[:160].ljust(160))
            self.stream.flush()

    def close(self, note: str | None = None) -> float:
        if note is not None:
            self.note = note
        el = time.monotonic() - self.t0
        if self.enabled:
            self.done = max(self.done, self.total) if self.total else self.done
            self.stream.write(("\r" if self.tty else "") + self._line()[:160].ljust(160 if self.tty else 0)
                              + "\n")
            self.stream.flush()
        return el

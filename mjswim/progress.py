"""A small progress reporter for long runs (stderr, one line, no dependency).

``with Progress(total, "sweep") as bar: bar.update()``.  Prints nothing when ``enabled`` is
False (``--json`` output, tests) and redraws at most a few times a second.
"""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total: int, label: str = "", *, enabled: bool = True, stream=None,
                 min_interval: float = 0.2):
        self.total = max(int(total), 0)
        self.label = label
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.min_interval = min_interval
        self.done = 0
        self._start = time.monotonic()
        self._last = 0.0

    def update(self, n: int = 1, note: str = "") -> None:
        self.done += n
        now = time.monotonic()
        if self.enabled and (now - self._last >= self.min_interval or self.done >= self.total):
            self._last = now
            elapsed = now - self._start
            frac = self.done / self.total if self.total else 1.0
            eta = elapsed / frac - elapsed if frac > 0 else float("nan")
            width = 24
            bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
            self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} "
                              f"{elapsed:5.1f}s elapsed, ~{eta:5.1f}s left {note}\x1b[K")
            self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()

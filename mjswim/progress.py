"""Progress of long runs on stderr (no dependency).

``with Progress(total, "sweep") as bar: bar.update()``.  On a terminal: one line redrawn in
place at most a few times a second.  Redirected to a file or a pipe (a log): plain lines, no
carriage returns or escape codes, one every ``log_interval`` seconds and one at the end.
Prints nothing when ``enabled`` is False (``--json`` output, tests).  :class:`SlowProgress`:
lines that appear only once a job has run a second, so a short job prints nothing.
"""

from __future__ import annotations

import sys
import time


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class Progress:
    def __init__(self, total: int, label: str = "", *, enabled: bool = True, stream=None,
                 min_interval: float = 0.2, log_interval: float = 10.0):
        self.total = max(int(total), 0)
        self.label = label
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.terminal = _is_terminal(self.stream)
        self.min_interval = min_interval if self.terminal else log_interval
        self.done = 0
        self._start = time.monotonic()
        self._last = 0.0
        self._shown = 0

    def _text(self, note: str) -> str:
        elapsed = time.monotonic() - self._start
        frac = self.done / self.total if self.total else 1.0
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        if self.terminal:
            width = 24
            bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
            return (f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.1f}s elapsed, "
                    f"~{eta:5.1f}s left {note}\x1b[K")
        return (f"{self.label}: {self.done}/{self.total} ({100 * frac:.0f} %), {elapsed:.1f} s "
                f"elapsed, ~{eta:.1f} s left {note}".rstrip() + "\n")

    def update(self, n: int = 1, note: str = "") -> None:
        self.done += n
        now = time.monotonic()
        last = self.done >= self.total
        if self.enabled and (now - self._last >= self.min_interval or (last and self._shown < self.done)):
            self._last = now
            self._shown = self.done
            self.stream.write(self._text(note))
            self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.enabled and self.terminal:
            self.stream.write("\n")
            self.stream.flush()


class SlowProgress:
    """Progress lines on stderr (:class:`Progress`) that appear only once the job has run
    ``after`` seconds, so a short job prints nothing; never when ``quiet`` (``--json``).
    :meth:`line` starts a new line (closing the previous one)."""

    def __init__(self, quiet: bool, after: float = 1.0):
        self._quiet, self._after, self._t0 = quiet, after, time.monotonic()
        self.bar = None

    def line(self, total: int, label: str) -> Progress:
        self.close()
        self.bar = Progress(total, label, enabled=self.shown())
        return self.bar

    def shown(self) -> bool:
        return not self._quiet and time.monotonic() - self._t0 > self._after

    def update(self, n: int = 1, note: str = "") -> None:
        if not self.bar.enabled and self.shown():
            self.bar.enabled = True
        self.bar.update(n, note)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None

    def __enter__(self) -> "SlowProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["Progress", "SlowProgress"]

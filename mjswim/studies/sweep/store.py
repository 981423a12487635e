"""The sweep's file while a sweep runs: one writer at a time, resumed only by the same sweep,
rewritten whole and atomically.

* :func:`locked`: an advisory lock (``fcntl.flock``) on a lock file beside the CSV, held for the
  whole run (reading the file, computing, the last rewrite) and released on exit, also when the
  process is killed (the kernel drops it).  A second sweep onto the same file is refused with
  the first one's pid, instead of both rewriting it and one losing the other's rows.
* :func:`resume`: the file's meta line for this run, or a :class:`SweepError` naming every
  setting that differs; a grid not in the file yet is recorded (``extended``).
* :class:`Table`: the rows, kept in memory and rewritten through a temporary file and a rename
  (:func:`mjswim.files.atomic_write`), in the canonical order of the points, so that a reader
  or a killed sweep finds the previous complete file or the new one, never a torn row, and the
  same rows always make the same bytes.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from pathlib import Path
from typing import Iterator

from ...files import atomic_write
from .csvfile import FORMAT_VERSION, read_sweep
from .errors import FileBusy, SweepError
from .grid import Axis

#: Rewrites of a sweep file are spaced by this many times their own cost (see Table).
SPACING = 20


def lock_path(out: Path) -> Path:
    """The lock file of the sweep file ``out`` (hidden, beside it)."""
    return out.with_name(f".{out.name}.lock")


@contextlib.contextmanager
def locked(out: Path) -> Iterator[int]:
    """Hold the lock of the sweep file ``out`` for the block; yields the lock's descriptor
    (pool workers close their inherited copy).  :class:`FileBusy` if another sweep holds it.

    The lock file is removed on exit while still locked; a sweep that opened it just before
    finds, once it holds the lock, that the name points elsewhere, and tries again.  Where
    ``fcntl`` does not exist (Windows) there is no lock."""
    try:
        import fcntl
    except ImportError:        # pragma: no cover - not POSIX
        yield -1
        return
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
            os.close(fd)
            who = f" ({holder})" if holder else ""
            raise FileBusy(f"{out} is being written by another mjswim sweep{who}: wait for it to "
                           "finish and run this one again (it adds its grid's points to the same "
                           "file), or give another --out") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)           # removed by the sweep that held it: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}".encode(), 0)
        yield fd
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)


def _short(value) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 80 else text[:77] + "..."


def resume(out: Path, meta: dict, axes: list[Axis], keys):
    """The file's meta for this run (``extended`` by this grid if new) and the file, or a
    :class:`SweepError` naming every setting among ``keys`` (and the log axes) that differs."""
    try:
        existing = read_sweep(out)
    except SweepError as err:
        raise SweepError(f"{err}; give another --out, or delete the file to start again") from None
    old = existing.meta
    diffs = []
    for key in keys:
        if old.get(key) != meta[key]:
            diffs.append(f"{key} (file: {_short(old.get(key))}, now: {_short(meta[key])})")
    if sorted(old.get("log", [])) != sorted(meta["log"]):
        diffs.append(f"log axes (file: {_short(sorted(old.get('log', [])))}, now: "
                     f"{_short(sorted(meta['log']))})")
    if diffs:
        raise SweepError(f"{out} holds a different sweep: differs in: {'; '.join(diffs)}; give the "
                         "same settings to resume it, another --out, or delete the file to start "
                         "again")
    merged = dict(old, version=FORMAT_VERSION)
    grid = [a.as_dict() for a in axes]
    extended = list(old.get("extended", []))
    if grid != old["grid"] and grid not in extended:
        extended.append(grid)      # honest meta: every grid that ran into this file
    if extended:
        merged["extended"] = extended
    return merged, existing


class Table:
    """The rows of a sweep file, kept in memory and rewritten whole.

    ``rows`` maps a point's key to ``(order, CSV line, error)``; :meth:`save` writes them
    sorted by ``order`` (:func:`~.grid.point_order`) under ``header``; :meth:`maybe_save`
    rewrites only once the time since the last rewrite is :data:`SPACING` times what that
    rewrite took, so that rewriting costs at most ~1/SPACING of the run however large the file
    (for points that take a second, every point is saved at once).
    """

    def __init__(self, path: Path, header: str, rows: dict, *, dirty: bool = False):
        self.path, self.header, self.rows = path, header, rows
        self.dirty = dirty
        self._last, self._cost = 0.0, 0.0

    def put(self, key, order: tuple, line: str, error: str) -> None:
        self.rows[key] = (order, line, error)    # a retried point replaces its error row
        self.dirty = True

    def error(self, key) -> str | None:
        """The error of the point's row (empty: none), or None if the point has no row."""
        entry = self.rows.get(key)
        return None if entry is None else entry[2]

    def save(self) -> None:
        t0 = time.perf_counter()
        with atomic_write(self.path, newline="") as fh:
            fh.write(self.header)
            fh.writelines(line for _, line, _ in sorted(self.rows.values(), key=lambda e: e[0]))
        self._last = time.perf_counter()
        self._cost = self._last - t0
        self.dirty = False

    def maybe_save(self) -> None:
        if self.dirty and time.perf_counter() - self._last >= SPACING * self._cost:
            self.save()


__all__ = ["locked", "lock_path", "resume", "Table", "SPACING"]

"""Running a sweep into its file: :func:`run_sweep`.

The order of things is what makes failures leave the file as it was: the inputs and the
scheduler's address are checked, the file is locked (:func:`~.store.locked`) and read back
(:func:`~.store.resume`), the executor started (a Dask connection made), and only then is the
file written: a refused input, a busy file or a scheduler that does not answer leaves no file,
or the previous one.  Rows are written as points finish; on Ctrl-C, SIGTERM or a lost scheduler
the rows computed so far reach the file before the sweep stops.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ...files import terminate_as_interrupt
from . import executors, store
from .csvfile import FORMAT, FORMAT_VERSION, RowFormatter, format_cell, header_text
from .errors import SweepError
from .grid import Axis, grid_points, point_key, point_order


@dataclass(frozen=True)
class SweepResult:
    """What a call of :func:`run_sweep` did."""

    path: Path
    total: int           # points in the grid
    computed: int        # evaluated in this call
    skipped: int         # already in the file
    failed: int          # of those computed, how many have an error
    errors: tuple[tuple[dict, str], ...]   # (point, message) of the failures computed now
    wall_s: float
    backend: str
    failed_in_grid: int = 0   # points of the grid whose row in the file has an error (after the call)

    @property
    def all_failed(self) -> bool:
        """Every point of the grid has an error row: nothing came out of the sweep."""
        return self.total > 0 and self.failed_in_grid == self.total


def sweep_meta(sweep, axes: list[Axis]) -> dict:
    """The meta line of a sweep over ``axes``: what is swept (``inputs``, ``grid``, ``log``),
    what is fixed (the sweep's :meth:`signature` and :meth:`fixed` without the swept names),
    the columns; through JSON, so that it compares equal to a file's (lists, not tuples)."""
    names = [a.name for a in axes]
    return json.loads(json.dumps({
        "format": FORMAT, "version": FORMAT_VERSION, **sweep.signature(names),
        "fixed": sweep.fixed(names), "inputs": names, "outputs": list(sweep.outputs()),
        "grid": [a.as_dict() for a in axes], "log": [a.name for a in axes if a.log],
        **({"name": sweep.name} if sweep.name else {}), **sweep.notes()}))


def _executor(sweep, workers: int, scheduler: str | None, lock_fd: int):
    if scheduler is not None:
        return executors.Dask(scheduler)
    if workers == 1:
        return executors.InProcess()
    if sweep.route == "mujoco":
        return executors.Threads(workers)
    return executors.Processes(workers, inherited=(lock_fd,) if lock_fd >= 0 else ())


def run_sweep(sweep, axes: list[Axis], out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, progress: Callable | bool = False,
              retry_errors: bool = False) -> SweepResult:
    """Evaluate every grid point not yet in ``out`` and add its row (see the package docstring
    for the file and the resume rules).

    ``workers``: processes on this machine, threads for the mujoco route (default: all cores;
    1 runs in this process).  ``scheduler``: address of a running Dask scheduler (then
    ``workers`` is ignored).  ``progress``: True for a progress bar on stderr.
    ``retry_errors``: recompute the points whose row in the file has an error; the new row
    replaces it.  Raises :class:`~.errors.FileBusy` if another sweep is writing ``out``,
    :class:`~.errors.SchedulerError` if the scheduler cannot be used and
    :class:`~.errors.SchedulerLost` if it goes away (the rows computed until then are in the
    file).
    """
    sweep.check_axes(axes)
    out = Path(out)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise SweepError(f"--workers {workers}: need at least 1")
    if scheduler is not None:
        executors.check_address(scheduler)          # a malformed address: nothing else happens
    names = [a.name for a in axes]
    columns = names + list(sweep.outputs())
    meta = sweep_meta(sweep, axes)
    line = RowFormatter()
    points = grid_points(axes)
    with store.locked(out) as lock_fd:
        rows: dict = {}
        changed = False
        if out.exists() and out.stat().st_size > 0:
            keys = [*sweep.signature(names), "fixed", "inputs", "outputs"]
            meta, existing = store.resume(out, meta, axes, keys)
            for r in existing.rows:
                rows[point_key(r, names)] = (point_order(r, names), line([r[c] for c in columns]),
                                             r["error"])
            changed = meta != existing.meta
        table = store.Table(out, header_text(meta, columns), rows, dirty=changed)

        def pending(p) -> bool:
            error = table.error(point_key(p, names))
            return error is None or (retry_errors and bool(error))

        todo = [p for p in points if pending(p)]
        from ...progress import Progress

        bar = Progress(len(todo), f"sweep ({sweep.route})", enabled=bool(progress) and bool(todo))
        errors = []
        start = time.perf_counter()

        def write(batch):
            for row in batch:
                table.put(point_key(row, names), point_order(row, names),
                          line([format_cell(row[c]) for c in columns]), row["error"])
                if row["error"]:
                    errors.append(({n: row[n] for n in names}, row["error"]))
            table.maybe_save()
            bar.update(len(batch), f"{len(errors)} failed" if errors else "")

        executor = _executor(sweep, workers, scheduler, lock_fd) if todo else executors.InProcess()
        with terminate_as_interrupt():
            with executor:              # connects (Dask) before the file is touched
                try:
                    with bar:
                        executor.run(sweep, todo, write)
                finally:
                    # Also on Ctrl-C, SIGTERM or a lost scheduler: the rows computed so far.
                    if table.dirty:
                        table.save()
    failed_in_grid = sum(1 for p in points if table.error(point_key(p, names)))
    return SweepResult(path=out, total=len(points), computed=len(todo), skipped=len(points) - len(todo),
                       failed=len(errors), errors=tuple(errors), wall_s=time.perf_counter() - start,
                       backend=executor.name if todo else "none", failed_in_grid=failed_in_grid)


__all__ = ["run_sweep", "SweepResult", "sweep_meta"]

"""Where a sweep's points run: in this process, in a pool of processes, in threads, or on a
Dask cluster.  Each executor takes tasks (lists of points), evaluates each with
:func:`~.routes.evaluate_batch` and hands its rows to ``write`` as it finishes; since a row
depends on its point alone, how the points are cut into tasks changes only the speed.

* :class:`InProcess`: one point at a time, here.
* :class:`Processes`: a :class:`concurrent.futures.ProcessPoolExecutor` whose workers end with
  the sweep, even when it is killed with SIGKILL (:func:`guard_worker`).
* :class:`Threads`: for the mujoco route (MuJoCo steps outside the GIL and its engine plugins
  are per model: one process, one plugin library, no start-up per worker).
* :class:`Dask`: a running scheduler; its address is checked before anything runs
  (:func:`check_address`), the connection made within :data:`CONNECT_TIMEOUT_S` before the file
  is touched, and a scheduler lost midway is a :class:`~.errors.SchedulerLost` (the rows
  computed until then are kept by the caller).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

from .errors import SchedulerError, SchedulerLost
from .routes import evaluate_batch

#: Seconds to reach a Dask scheduler before the sweep gives up (nothing written).
CONNECT_TIMEOUT_S = 5.0
#: The address schemes of Dask's distributed scheduler.
DASK_SCHEMES = ("tcp", "tls", "inproc", "ucx", "ws", "wss")
#: How often a pool worker checks that the sweep that started it is still there (seconds).
PARENT_POLL_S = 0.5


def batch_size(sweep, n: int, workers: int) -> int:
    """Points per task.  A theory point takes ~0.2 ms and a collocation orbit of the paper's
    swimmers a few ms, far below a task's overhead (pickling, a process round trip): group
    them, at least 4 tasks per worker for the balance and at most ~0.5 s of work each so the
    file stays current.  A MuJoCo run takes seconds, and so does a shooting orbit or an orbit
    of the passive arm or of a swimmer file: one per task."""
    if sweep.route == "theory":
        most = 2048
    elif (sweep.route == "ode" and sweep.variant not in ("passive-arm", "swimmer")
          and sweep.options.get("solver", "collocation") == "collocation"):
        most = 64
    else:
        return 1
    return max(1, min(most, n // (4 * max(workers, 1))))


def batches(points: list[dict], size: int) -> list[list[dict]]:
    return [points[i:i + size] for i in range(0, len(points), size)]


class InProcess:
    """Every point in this process, one at a time (each row written as it comes)."""

    name = "serial"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def run(self, sweep, todo: list[dict], write) -> None:
        for p in todo:
            write(evaluate_batch(sweep, [p]))


# -- processes -------------------------------------------------------------------------------------

def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:
            os._exit(1)


def guard_worker(parent: int, inherited=()) -> None:
    """A pool worker's start: close the descriptors it inherited that must not outlive the
    sweep (its file lock), and end when the sweep ``parent`` ends, however it ends: on Linux the
    kernel sends SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``), and everywhere a
    thread checks every :data:`PARENT_POLL_S` that the parent is still there (a worker reparented
    to init exits at once), so that a sweep killed with SIGKILL leaves no worker computing."""
    for fd in inherited:
        with contextlib.suppress(OSError):
            os.close(fd)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            PR_SET_PDEATHSIG = 1
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:          # the parent died before the death signal was set
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="mjswim-parent-watch").start()


def _drain(pool, tasks: list[tuple], write) -> None:
    """Submit every ``(function, *args)`` of ``tasks`` (each returns a list of rows) to ``pool``
    and ``write`` each task's rows as it finishes."""
    from concurrent.futures import FIRST_COMPLETED, wait

    try:
        pending = {pool.submit(*task) for task in tasks}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                write(fut.result())
    finally:
        # On an interrupt, drop the queued points at once (the rows written so far are kept).
        pool.shutdown(wait=True, cancel_futures=True)


class Processes:
    """A pool of ``workers`` processes on this machine; ``inherited``: descriptors of this
    process the workers close (the file lock)."""

    def __init__(self, workers: int, inherited=()):
        self.workers, self.inherited = workers, tuple(inherited)
        self.name = f"processes x{workers}"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def run(self, sweep, todo: list[dict], write) -> None:
        from concurrent.futures import ProcessPoolExecutor

        tasks = batches(todo, batch_size(sweep, len(todo), self.workers))
        pool = ProcessPoolExecutor(max_workers=min(self.workers, len(tasks)), initializer=guard_worker,
                                   initargs=(os.getpid(), self.inherited))
        _drain(pool, [(evaluate_batch, sweep, b) for b in tasks], write)


class Threads:
    """``workers`` threads of this process, one point per task."""

    def __init__(self, workers: int):
        self.workers = workers
        self.name = f"threads x{workers}"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def run(self, sweep, todo: list[dict], write) -> None:
        from concurrent.futures import ThreadPoolExecutor

        _drain(ThreadPoolExecutor(max_workers=min(self.workers, len(todo))),
               [(evaluate_batch, sweep, [p]) for p in todo], write)


# -- Dask --------------------------------------------------------------------------------------

def check_address(address: str) -> str:
    """The scheduler's address as Dask takes it (``tcp://HOST:PORT``; a bare ``HOST:PORT`` is
    TCP), or a :class:`SchedulerError` saying what to write.  Checked before anything runs."""
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    example = "e.g. tcp://127.0.0.1:8786"
    if scheme in ("http", "https"):
        raise SchedulerError(f"--scheduler {address}: an http address is a web page (the Dask "
                             "dashboard's); the scheduler listens at tcp://HOST:PORT, by "
                             f"default on port 8786 ({example})")
    if scheme not in DASK_SCHEMES:
        raise SchedulerError(f"--scheduler {address}: unknown scheme {scheme!r}; a Dask "
                             f"scheduler's address is {'|'.join(DASK_SCHEMES)}://HOST:PORT "
                             f"({example})")
    if scheme == "inproc":
        return text
    host, colon, port = rest.rpartition(":")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SchedulerError(f"--scheduler {address}: expected {scheme}://HOST:PORT with a port "
                             f"from 1 to 65535 ({example})")
    return f"{scheme}://{host}:{int(port)}"


@contextlib.contextmanager
def _quiet_distributed():
    """Dask's own loggers silenced but for CRITICAL, for the block."""
    import logging

    names = ["distributed"] + [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _host_port(address: str) -> tuple[str, int]:
    rest = address.partition("://")[2]
    host, _, port = rest.rpartition(":")
    return host.strip("[]"), int(port)


class Dask:
    """The tasks on a running Dask scheduler at ``address`` (checked now)."""

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT_S):
        self.address = check_address(address)
        self.timeout = timeout
        self.name = f"dask {self.address}"
        self.client = None
        self.lost = False

    def __enter__(self):
        try:
            from distributed import Client
        except ImportError:
            raise SchedulerError("--scheduler needs Dask's distributed scheduler: "
                                 "pip install 'mjswim[cluster]'") from None
        if not self.address.startswith(("inproc", "ucx")):
            # A plain connection first: refused or unreachable, say so within the timeout and
            # without a Client that retries (and complains at exit) in the background.
            import socket

            try:
                with socket.create_connection(_host_port(self.address), timeout=self.timeout):
                    pass
            except OSError as err:
                raise SchedulerError(self._unreachable(err)) from None
        try:
            self.client = Client(self.address, timeout=f"{self.timeout}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as err:
            raise SchedulerError(self._unreachable(err)) from None
        return self

    def _unreachable(self, err: BaseException) -> str:
        reason = getattr(err, "strerror", None) or str(err) or type(err).__name__
        return (f"no Dask scheduler answers at {self.address} within {self.timeout:g} s "
                f"({reason}): start one (dask scheduler), or check --scheduler")

    def __exit__(self, *exc):
        if self.client is not None:
            # After a loss the client's cancelled reconnection logs its traceback as it closes:
            # the sweep says in one line what happened.
            with _quiet_distributed() if self.lost else contextlib.nullcontext():
                with contextlib.suppress(Exception):
                    self.client.close(timeout=2)
        return False

    def run(self, sweep, todo: list[dict], write) -> None:
        from distributed import as_completed

        client = self.client
        done = 0
        try:
            nworkers = max(1, len(client.scheduler_info().get("workers", {})))
            tasks = batches(todo, batch_size(sweep, len(todo), nworkers))
            futures = client.map(evaluate_batch, [sweep] * len(tasks), tasks, pure=False)
            for fut in as_completed(futures, loop=client.loop):
                if fut.status == "error":
                    fut.result()            # the task's own exception: a bug, with its traceback
                if fut.status != "finished":
                    raise SchedulerLost(self._lost(done, len(todo), fut.status))
                rows = fut.result()
                done += len(rows)
                write(rows)
        except SchedulerLost:
            self.lost = True
            raise
        except Exception as err:
            if not self._gone(err):
                raise
            self.lost = True
            raise SchedulerLost(self._lost(done, len(todo), type(err).__name__)) from None

    def _gone(self, err: BaseException) -> bool:
        """Whether ``err`` is the loss of the scheduler or of the connection to it (not a
        task's own error)."""
        from concurrent.futures import CancelledError

        try:
            from distributed.comm.core import CommClosedError
        except ImportError:         # pragma: no cover
            CommClosedError = OSError
        if isinstance(err, (CancelledError, CommClosedError, TimeoutError)):
            return True
        return isinstance(err, OSError) and self.client.status != "running"

    def _lost(self, done: int, total: int, why: str) -> str:
        return (f"lost the Dask scheduler at {self.address} after {done} of {total} points "
                f"({why})")


__all__ = ["InProcess", "Processes", "Threads", "Dask", "check_address", "guard_worker",
           "batch_size", "batches", "CONNECT_TIMEOUT_S", "DASK_SCHEMES"]

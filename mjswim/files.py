"""Files the package writes and reads: output paths checked before any work, atomic writes,
strict JSON.

* :func:`check_output` says whether an output path can be written *before* anything is
  computed, and creates nothing: a missing parent folder is fine (it is made when the file is
  written, by every command alike); a parent that is a file, a folder that cannot be written
  (probed by making a file there, so that a read-only file system is caught even as root), or
  a path that is a folder is an :class:`OutputError` naming the fix.
* :func:`atomic_write` (a file object) and :func:`atomic_path` (a path, for writers that want a
  file name: ffmpeg, matplotlib) write to a temporary file in the destination's folder and
  ``os.replace`` it onto the destination when the block succeeds; on an error or an interrupt
  the temporary file is removed.  A reader therefore sees the previous file or the new one,
  never half of one.  A process killed with SIGKILL can leave its hidden temporary file
  ``.NAME.PID.*.tmp*`` behind (never a partial file under NAME); its name carries the writer's
  process id, and the next write to NAME removes the temporaries of writers no longer running
  (:func:`remove_stale_temporaries`; a folder shared by several machines is not expected).
* :func:`terminate_as_interrupt` turns SIGTERM into KeyboardInterrupt, so that a killed command
  cleans up as after Ctrl-C.
* :func:`json_text`: the one JSON encoder of the command line, strict (NaN and infinities
  become ``null``, numpy values plain numbers); :func:`read_json` and :func:`parse_json` read
  JSON with one-line messages that name the file and the line.

Kept free of heavy imports (no numpy at import time) so that ``mjswim --help`` stays instant.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path
from typing import IO, Iterable, Iterator

from .errors import MjswimError, ParameterError


class OutputError(MjswimError, OSError):
    """An output file that cannot be written where asked."""


# -- output paths --------------------------------------------------------------------------------

def _nearest_existing(path: Path) -> Path:
    while not os.path.lexists(path) and path != path.parent:
        path = path.parent
    return path


def _probe_writable(folder: Path) -> str | None:
    """None if a file can be made in ``folder``, else the reason (strerror)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".mjswim-probe-")
    except OSError as err:
        return err.strerror or str(err)
    os.close(fd)
    os.unlink(name)
    return None


def check_output(path: str | os.PathLike, *, folder: bool = False,
                 suffixes: Iterable[str] | None = None, option: str = "--out") -> Path:
    """``path`` as a Path if it can be written, else an :class:`OutputError` naming the fix.

    ``folder``: ``path`` is an output folder (made if missing) rather than a file.
    ``suffixes``: the file name must end in one of these (e.g. ``(".mp4", ".gif")``).
    Nothing is created; missing folders are made when the file is written.
    """
    text = os.fspath(path)
    p = Path(text).expanduser()
    where = f"{option} {text}" if option else text
    if not text.strip():
        raise OutputError(f"{option or 'the output'}: give a file name, not an empty string")
    suffixes = tuple(suffixes) if suffixes is not None and not folder else None
    if folder:
        if p.exists() and not p.is_dir():
            raise OutputError(f"{where} is a file, not a folder: give a folder name (it is "
                              "created if missing)")
        target = p
    else:
        if p.is_dir():
            raise OutputError(f"{where} is a folder: give a file name inside it, e.g. "
                              f"{p / ('out' + (suffixes[0] if suffixes else ''))}")
        if suffixes and p.suffix.lower() not in suffixes:
            raise OutputError(f"{where}: give a name ending in {' or '.join(suffixes)}")
        target = p.parent
    existing = _nearest_existing(target)
    if not existing.is_dir():
        raise OutputError(f"{where}: {existing} is a file, not a folder, so nothing can be "
                          "written below it: choose another path")
    reason = _probe_writable(existing)
    if reason is not None:
        raise OutputError(f"{where}: cannot write in {existing} ({reason}): choose a folder you "
                          "can write to")
    return p


# -- atomic writes -------------------------------------------------------------------------------

def _make_folder(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"cannot make the folder {folder} ({err.strerror or err}): choose "
                          "another path") from None


def _final_mode(path: Path) -> int:
    """The mode the new file gets: the replaced file's, else what open() would give."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _running(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine (another user's counts)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except PermissionError:       # it exists, under another user
        return True
    except (ProcessLookupError, OverflowError):
        return False
    return True


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files of :func:`atomic_path` for ``path`` whose writer is no longer
    running (a process killed by SIGKILL cannot remove its own); return what was removed.

    A temporary is ``.NAME.PID.XXXXXXXX.tmpSUFFIX`` beside ``path``; those of a running process
    are left alone, whatever it is (a pid that was reused keeps its file until the next write)."""
    path = Path(path)
    head, tail = f".{path.name}.", f".tmp{path.suffix}"
    removed = []
    try:
        names = os.listdir(path.parent)
    except OSError:
        return removed
    for name in names:
        if not (name.startswith(head) and name.endswith(tail)) or len(name) <= len(head) + len(tail):
            continue
        pid = name[len(head):].split(".", 1)[0]
        if not pid.isdigit() or _running(int(pid)):
            continue
        with contextlib.suppress(OSError):
            os.unlink(path.parent / name)
            removed.append(path.parent / name)
    return removed


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write; renamed onto ``path`` when the
    block succeeds, removed when it raises or is interrupted.  The parent folder is made if
    missing; temporaries that killed writers left for ``path`` are removed first
    (:func:`remove_stale_temporaries`).  A ``path`` that is a symbolic link is written through:
    the file it points to is replaced and the link kept."""
    path = Path(path)
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    _make_folder(path.parent)
    remove_stale_temporaries(path)
    try:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.",
                                    suffix=f".tmp{path.suffix}")
    except OSError as err:
        raise OutputError(f"cannot write {path} ({err.strerror or err}): choose a folder you "
                          "can write to") from None
    os.close(fd)
    tmp = Path(name)
    try:
        try:
            yield tmp
        except OSError as err:
            if isinstance(err, MjswimError):
                raise
            # the writer's own failure (a full disk, a size limit): one line naming the file
            raise OutputError(f"cannot write {path} ({err.strerror or err})") from None
        try:
            os.chmod(tmp, _final_mode(path))
            _fsync(tmp)       # the data reaches the disk before the name points at it
            os.replace(tmp, path)
        except OSError as err:
            raise OutputError(f"cannot write {path} ({err.strerror or err})") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", *, newline: str | None = None,
                 encoding: str | None = "utf-8") -> Iterator[IO]:
    """``open(path, mode)`` that leaves the previous file or the complete new one (see
    :func:`atomic_path`).  ``mode``: ``"w"`` (text) or ``"wb"``."""
    if mode not in ("w", "wb"):
        raise ParameterError(f"atomic_write: mode={mode!r}: choose 'w' or 'wb'")
    with atomic_path(path) as tmp:
        kwargs = {} if "b" in mode else {"newline": newline, "encoding": encoding}
        try:
            with open(tmp, mode, **kwargs) as fh:
                yield fh
        except OutputError:
            raise
        except OSError as err:
            # Writing the data itself failed (a full disk): say which file, not a traceback.
            raise OutputError(f"cannot write {path} ({err.strerror or err})") from None


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; return the path."""
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Turn SIGTERM into KeyboardInterrupt inside the block (main thread only), so that a
    killed command removes its temporary files and stops its workers as after Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


# -- JSON ----------------------------------------------------------------------------------------

def json_ready(value):
    """``value`` with NaN and infinities as None, numpy scalars and arrays as plain Python,
    tuples as lists, paths as strings: what strict JSON can hold."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, int):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    tolist = getattr(value, "tolist", None)      # numpy scalars and arrays
    if tolist is not None:
        return json_ready(tolist())
    raise TypeError(f"cannot write {type(value).__name__} as JSON: {value!r}")


def json_text(data, indent: int | None = 2) -> str:
    """Strict JSON (no NaN, no Infinity: those become null) of ``data``."""
    return json.dumps(json_ready(data), indent=indent, allow_nan=False)


class _DuplicateKey(ValueError):
    pass


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def parse_json(text: str, where: str):
    """``json.loads(text)`` with a one-line error naming ``where`` and the line: also for a key
    given twice in one object (JSON leaves that undefined; Python would keep the last) and for
    nesting too deep to read."""
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as err:
        raise ParameterError(f"{where}, line {err.lineno} column {err.colno}: not valid JSON "
                             f"({err.msg}): fix or replace the file") from None
    except _DuplicateKey as err:
        raise ParameterError(f"{where}: key {err.args[0]!r} is given twice in one object: keep "
                             "one") from None
    except RecursionError:
        raise ParameterError(f"{where}: nested too deeply to be a swimmer, forcing or sweep "
                             "file") from None


def read_json(path: str | os.PathLike, what: str):
    """The JSON value in the file ``path`` (``"-"``: standard input; a pipe or a device is read
    like a file); ``what`` names it in messages ("forcing file")."""
    try:
        if str(path) == "-":
            import sys

            data = sys.stdin.buffer.read()
        else:
            data = Path(path).read_bytes()
    except OSError as err:
        raise ParameterError(f"cannot read {what} {path}: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterError(f"{what} {path}: not UTF-8 text (byte {err.start}): give a JSON "
                             "file") from None
    return parse_json(text, f"{what} {path}")


__all__ = ["OutputError", "check_output", "remove_stale_temporaries", "atomic_path", "atomic_write", "write_text",
           "write_bytes", "terminate_as_interrupt", "json_ready", "json_text", "parse_json",
           "read_json"]

"""The native callbacks of the multibody swimmer: compile, load, install.

``mjswim/native/hydro_callbacks.c`` is compiled at run time with the system C compiler against
the headers shipped in the installed ``mujoco`` wheel, into a per-user cache directory keyed by
a hash of the source, the headers and the compiler, then loaded with :mod:`ctypes`.

MuJoCo's ``mjcb_*`` callbacks are process-wide, so they are only ever installed inside the
:func:`callbacks` context manager, which restores whatever was installed before.  The C
functions do nothing for models that do not carry the ``mjswim_hydro``/``mjswim_ctrl``
numeric fields, so other models stepped meanwhile are unaffected.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from importlib import resources
from pathlib import Path

import mujoco
from .errors import PluginUnavailable as NativeUnavailable

SOURCE = "hydro_callbacks.c"


def _source_text() -> str:
    return resources.files("mjswim").joinpath("native", SOURCE).read_text()


def include_dir() -> Path:
    """The MuJoCo headers shipped with the installed wheel."""
    return Path(mujoco.__file__).resolve().parent / "include"


def compiler() -> str | None:
    """The C compiler to use: ``$CC``, else the first of cc, gcc, clang on the PATH."""
    env = os.environ.get("CC")
    if env:
        return shutil.which(env) or env
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def cache_dir() -> Path:
    """``$MJSWIM_CACHE``, else ``$XDG_CACHE_HOME/mjswim``, else ``~/.cache/mjswim``."""
    if os.environ.get("MJSWIM_CACHE"):
        return Path(os.environ["MJSWIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "mjswim"


def _key(cc: str) -> str:
    h = hashlib.sha256()
    h.update(_source_text().encode())
    h.update(mujoco.__version__.encode())
    for header in ("mjmodel.h", "mjdata.h", "mjtnum.h"):
        path = include_dir() / "mujoco" / header
        if path.exists():
            h.update(path.read_bytes())
    h.update(cc.encode())
    return h.hexdigest()[:16]


def build() -> Path:
    """Compile the callbacks if the cache does not hold them; return the shared library path."""
    cc = compiler()
    if cc is None:
        raise NativeUnavailable("no C compiler found (set $CC, or install cc/gcc/clang)")
    out = cache_dir() / f"hydro_callbacks-{_key(cc)}.so"
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / SOURCE
        src.write_text(_source_text())
        tmp_lib = Path(tmp) / "lib.so"
        cmd = [cc, "-O2", "-shared", "-fPIC", "-std=c99", f"-I{include_dir()}", str(src),
               "-o", str(tmp_lib), "-lm"]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired) as err:
            raise NativeUnavailable(f"running {cc} failed: {err}") from err
        if proc.returncode != 0:
            raise NativeUnavailable(f"compiling {SOURCE} failed:\n{' '.join(cmd)}\n{proc.stderr}")
        # Atomic rename: concurrent processes may build the same library.
        fd, staged = tempfile.mkstemp(dir=out.parent, suffix=".so")
        os.close(fd)
        shutil.copyfile(tmp_lib, staged)
        os.replace(staged, out)
    return out


@functools.lru_cache(maxsize=1)
def load() -> ctypes.CDLL:
    """The loaded library (built on first use)."""
    lib = ctypes.CDLL(str(build()))
    for name in ("mjswim_passive", "mjswim_control"):
        fn = getattr(lib, name)
        fn.restype = None
        fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    return lib


def available() -> bool:
    """True if the native callbacks can be built and loaded here."""
    try:
        load()
    except (NativeUnavailable, OSError):
        return False
    return True


@contextlib.contextmanager
def callbacks():
    """Install ``mjswim_passive`` and ``mjswim_control`` as mjcb_passive/mjcb_control.

    Restores the previously installed callbacks on exit, also on error.
    """
    lib = load()
    previous = (mujoco.get_mjcb_passive(), mujoco.get_mjcb_control())
    mujoco.set_mjcb_passive(lib.mjswim_passive)
    mujoco.set_mjcb_control(lib.mjswim_control)
    try:
        yield lib
    finally:
        mujoco.set_mjcb_passive(previous[0])
        mujoco.set_mjcb_control(previous[1])


_warned = False


def warn_fallback(reason: str) -> None:
    """Say on stderr, once per process, that the slow pure-Python force is used instead of the
    native one.  The figure is compare/bench_mujoco.py's: the Python loop ran at 0.058 of bare
    mj_step's steps per second, the runner with the native force at 0.93 (Table 1, 40 000 steps)."""
    global _warned
    if _warned:
        return
    _warned = True
    print(f"mjswim: native hydrodynamic callback unavailable ({reason}); using the pure-Python "
          "force (same results, about 16x slower: compare/bench_mujoco.py)", file=sys.stderr)

"""Building and loading the C library of mjswim's engine plugins.

The library (``mjswim/engine/native/``) is compiled at run time with the system C compiler
against the headers of the installed ``mujoco`` wheel and linked to that wheel's ``libmujoco``
(the ABI is exact-version: a library built for another MuJoCo refuses to register its plugins),
into a per-user cache keyed by a hash of everything that goes into it (sources, the generated
layout header of :mod:`mjswim.engine.layout`, MuJoCo's version and headers, the compiler and its
flags).  :func:`load` registers it once per process with ``mujoco.mj_loadPluginLibrary`` and
checks that the library reports this table's digest and this MuJoCo's version.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from importlib import resources
from pathlib import Path

import mujoco

from ..errors import ParameterError, PluginUnavailable
from .layout import BEND, HILL, HYDRO, PLUGINS, SIGNAL, layout_digest, layout_header

# -- build ---------------------------------------------------------------------------------------

SOURCE = "mjswim_plugin.c"
"""The library's registration source (``mjPLUGIN_LIB_INIT``), compiled first."""
HEADER = "mjswim_layout.h"
CFLAGS = ("-O3", "-std=c99", "-fno-math-errno", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra")
LDFLAGS = ("-shared",)


def native_files() -> dict[str, str]:
    """Every source and header of the library (``native/*.c``, ``native/*.h``) by name: what the
    build compiles and the cache key covers."""
    folder = resources.files("mjswim.engine").joinpath("native")
    names = sorted(f.name for f in folder.iterdir() if f.name.endswith((".c", ".h")))
    return {name: folder.joinpath(name).read_text() for name in names if name != HEADER}


def sources() -> tuple[str, ...]:
    """The C files the build compiles, :data:`SOURCE` first (each its own object)."""
    names = [n for n in native_files() if n.endswith(".c")]
    return (SOURCE, *sorted(n for n in names if n != SOURCE))


def source_text(name: str = SOURCE) -> str:
    """The text of one of the library's files (default: its registration, :data:`SOURCE`)."""
    return resources.files("mjswim.engine").joinpath("native", name).read_text()


def include_dir() -> Path:
    """The MuJoCo headers shipped with the installed wheel."""
    return Path(mujoco.__file__).resolve().parent / "include"


def mujoco_library() -> Path:
    """The installed wheel's ``libmujoco`` (exact version: the plugin ABI is not stable)."""
    root = Path(mujoco.__file__).resolve().parent
    v = mujoco.__version__
    for name in (f"libmujoco.so.{v}", f"libmujoco.{v}.dylib", "libmujoco.so", "libmujoco.dylib"):
        if (root / name).exists():
            return root / name
    raise PluginUnavailable(f"no libmujoco in the mujoco package at {root} (a wheel for this "
                            "platform ships one; the plugin needs it to link against)")


def compiler() -> str:
    """The C compiler: ``$CC``, else the first of cc, gcc, clang on the PATH."""
    env = os.environ.get("CC")
    if env:
        path = shutil.which(env)
        if path is None:
            raise PluginUnavailable(f"$CC={env!r} is not an executable C compiler (unset CC to use "
                                    "cc, gcc or clang from the PATH)")
        return path
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    raise PluginUnavailable("no C compiler found (install cc, gcc or clang, or set $CC)")


def cache_dir() -> Path:
    """``$MJSWIM_CACHE``, else ``$XDG_CACHE_HOME/mjswim``, else ``~/.cache/mjswim``."""
    if os.environ.get("MJSWIM_CACHE"):
        return Path(os.environ["MJSWIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "mjswim"


def _compiler_identity(cc: str) -> str:
    try:
        proc = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
        return cc + "\n" + proc.stdout
    except (OSError, subprocess.TimeoutExpired) as err:
        raise PluginUnavailable(f"running {cc} --version failed: {err}") from None


def _key(cc: str, include: Path, header: str) -> str:
    h = hashlib.sha256()
    parts = (header, mujoco.__version__, _compiler_identity(cc), " ".join(CFLAGS),
             " ".join(LDFLAGS))
    for part in parts:
        h.update(part.encode())
        h.update(b"\0")
    for name, text in native_files().items():
        h.update(name.encode())
        h.update(b"\0")
        h.update(text.encode())
        h.update(b"\0")
    for path in sorted((include / "mujoco").glob("*.h")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _first_error_line(stderr: str) -> str:
    for line in stderr.splitlines():
        if "error" in line.lower():
            return line.strip()
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    return lines[0] if lines else "no output"


def library_path() -> Path:
    """Where the cache keeps (or will keep) the library for this source, table, MuJoCo and
    compiler."""
    return cache_dir() / f"mjswim_plugin-{_key(compiler(), include_dir(), layout_header())}.so"


def build() -> Path:
    """Compile the plugin library unless the cache holds it; return its path."""
    cc = compiler()
    include = include_dir()
    header = layout_header()
    lib = mujoco_library()
    out = cache_dir() / f"mjswim_plugin-{_key(cc, include, header)}.so"
    if out.exists():
        return out
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise PluginUnavailable(f"cannot create the plugin cache {out.parent}: {err.strerror} "
                                "(set $MJSWIM_CACHE to a writable directory)") from None
    # Built in a temporary directory inside the cache (same file system), then renamed into
    # place: concurrent processes may build the same library, and a rename is atomic.
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=".build-") as tmp:
        for name, text in native_files().items():
            (Path(tmp) / name).write_text(text)
        (Path(tmp) / HEADER).write_text(header)
        objects = [Path(tmp) / (name[:-2] + ".o") for name in sources()]
        # one compiler per source, all at once; the first failure in source order is reported
        jobs = [[cc, *CFLAGS, f"-I{tmp}", f"-I{include}", "-c", str(Path(tmp) / name), "-o",
                 str(obj)] for name, obj in zip(sources(), objects)]
        for name, proc in zip(sources(), _run_all(cc, jobs)):
            if proc.returncode != 0:
                raise PluginUnavailable(f"compiling {name} with {cc} failed: "
                                        f"{_first_error_line(proc.stderr)}")
        staged = Path(tmp) / out.name
        link = [cc, *LDFLAGS, *map(str, objects), "-o", str(staged), str(lib),
                f"-Wl,-rpath,{lib.parent}", "-lm"]
        (proc,) = _run_all(cc, [link])
        if proc.returncode != 0:
            raise PluginUnavailable(f"linking {out.name} with {cc} failed: "
                                    f"{_first_error_line(proc.stderr)}")
        os.replace(staged, out)
    return out


def _run_all(cc: str, commands: list[list[str]]) -> list[subprocess.CompletedProcess]:
    """Run the commands concurrently; their completed processes, in order."""
    procs = []
    try:
        for cmd in commands:
            procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                          text=True))
        done = []
        for cmd, proc in zip(commands, procs):
            stdout, stderr = proc.communicate(timeout=300)
            done.append(subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr))
        return done
    except (OSError, subprocess.TimeoutExpired) as err:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        raise PluginUnavailable(f"running {cc} failed: {err}") from None


# -- load ----------------------------------------------------------------------------------------

_lock = threading.Lock()
_loaded: tuple[Path, ctypes.CDLL] | None = None
_failed: dict[tuple, PluginUnavailable] = {}
_slot_cache: dict[str, int] = {}


def _environment() -> tuple:
    names = ("CC", "PATH", "MJSWIM_CACHE", "XDG_CACHE_HOME", "HOME")
    return tuple(os.environ.get(k) for k in names)


def _probe_xml() -> str:
    return f"""<mujoco>
  <extension>
    <plugin plugin="{HYDRO}"><instance name="hydro">
      <config key="bodies" value="b"/><config key="radius" value="0.1"/>
      <config key="mobility" value="oseen"/></instance></plugin>
    <plugin plugin="{SIGNAL}"><instance name="signal"/></plugin>
    <plugin plugin="{HILL}"><instance name="hill">
      <config key="K" value="1"/><config key="B" value="1"/><config key="s0" value="0.5"/>
      <config key="c0" value="0.5"/></instance></plugin>
    <plugin plugin="{BEND}"><instance name="bend">
      <config key="bodies" value="b c e"/><config key="bends" value="0 1 2"/>
      <config key="stiffness" value="1"/></instance></plugin>
  </extension>
  <worldbody>
    <body name="b"><joint name="x" type="slide"/><geom size="0.1"/></body>
    <body name="c" pos="1 0 0"><joint type="slide"/><geom size="0.1"/></body>
    <body name="e" pos="2 0 0"><joint type="slide"/><geom size="0.1"/></body>
  </worldbody>
  <tendon><fixed name="t"><joint joint="x" coef="1"/></fixed></tendon>
  <actuator>
    <plugin instance="signal" joint="x"/>
    <plugin instance="hill" tendon="t" actdim="1"/>
  </actuator>
</mujoco>"""


def _load(allow_build: bool) -> tuple[Path, ctypes.CDLL]:
    if allow_build:
        path = build()
    else:
        path = library_path()
        if not path.exists():
            raise PluginUnavailable(f"the plugin library is not built yet ({path}): "
                                    "mjswim.engine.plugin.load() builds it")
    mujoco.mj_loadPluginLibrary(str(path))
    # dlopen of the same file returns the handle mj_loadPluginLibrary opened: no second
    # registration, just access to the library's own report.
    lib = ctypes.CDLL(str(path))
    lib.mjswim_header_version.restype = ctypes.c_int
    lib.mjswim_layout_digest.restype = ctypes.c_char_p
    lib.mjswim_init_error.restype = ctypes.c_char_p
    lib.mjswim_clear_init_error.restype = None
    lib.mjswim_plugin_slot.restype = ctypes.c_int
    lib.mjswim_plugin_slot.argtypes = [ctypes.c_char_p]
    lib.mjswim_run.restype = ctypes.c_int
    lib.mjswim_run.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                               ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                               ctypes.c_int]
    lib.mjswim_run_error.restype = ctypes.c_char_p
    lib.mjswim_is_model_and_data.restype = ctypes.c_int
    lib.mjswim_is_model_and_data.argtypes = [ctypes.c_void_p] * 4
    built_for, running = lib.mjswim_header_version(), mujoco.mj_version()
    if built_for != running:
        raise PluginUnavailable(
            f"the plugin library {path.name} was compiled against MuJoCo headers {built_for} but "
            f"the loaded MuJoCo library is {running}; reinstall mujoco so that headers and "
            "library match, or delete the cache to rebuild")
    if lib.mjswim_layout_digest().decode() != layout_digest():
        raise PluginUnavailable(f"the plugin library {path} was built from another layout table "
                                "than this mjswim; delete it to rebuild")
    try:
        model = mujoco.MjModel.from_xml_string(_probe_xml())
        mujoco.MjData(model)
    except Exception as err:  # mujoco raises ValueError / FatalError here
        reason = lib.mjswim_init_error().decode() or str(err).strip().splitlines()[0]
        raise PluginUnavailable(f"the plugins of {path.name} do not work here: {reason}") from None
    return path, lib


def load(build: bool = True) -> Path:
    """Build if needed and register the plugins in this process (once); return the library path.

    Thread-safe and idempotent.  Raises :class:`PluginUnavailable` with a one-line reason.
    ``build=False``: only register a library the cache already holds.
    """
    global _loaded
    with _lock:
        if _loaded is not None:
            return _loaded[0]
        key = (_environment(), build)
        if key in _failed:
            raise _failed[key]
        try:
            _loaded = _load(build)
        except PluginUnavailable as err:
            _failed[key] = err
            raise
        return _loaded[0]


def load_if_built() -> Path | None:
    """Register the plugins if the cache already holds the library; never compiles or raises.

    Meant for a ``mujoco.plugins`` entry point (``mjswim = "mjswim.engine.plugin:load_if_built"``),
    which ``import mujoco`` calls: MJCF files that declare the plugins then load anywhere,
    e.g. in ``python -m mujoco.viewer``, once mjswim has built the library.
    """
    try:
        return load(build=False)
    except PluginUnavailable:
        return None


def available() -> bool:
    """True if the plugins can be built and registered here."""
    return unavailable_reason() is None


def unavailable_reason() -> str | None:
    """Why the plugins cannot be used here (one line), or None if they can."""
    try:
        load()
    except PluginUnavailable as err:
        return str(err)
    return None


def handle() -> ctypes.CDLL:
    """The loaded library (built and registered first if it is not yet): its own exports,
    ``mjswim_run`` among them."""
    load()
    assert _loaded is not None
    return _loaded[1]


def slots() -> dict[str, int]:
    # The process-wide registry slot of each plugin (what model.plugin holds per instance).
    if not _slot_cache:
        lib = handle()
        for name in PLUGINS:
            _slot_cache[name] = int(lib.mjswim_plugin_slot(name.encode()))
    return _slot_cache


def init_error() -> str:
    """Why the last plugin ``init`` in this thread failed ("" if none did since it was cleared)."""
    return handle().mjswim_init_error().decode()


@contextlib.contextmanager
def init_errors():
    """Inside this block, a failed plugin init raises :class:`ParameterError` with the plugin's
    reason (the attribute to fix).  MuJoCo itself only says "plugin->init failed for plugin
    id k": compiling a model makes an mjData (a ``ValueError`` there), and so does
    ``mujoco.MjData`` (a ``mujoco.FatalError``)."""
    handle().mjswim_clear_init_error()
    try:
        yield
    except (ValueError, mujoco.FatalError) as err:
        reason = init_error()
        if reason and "plugin->init failed" in str(err):
            raise ParameterError(reason) from err
        raise


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """``spec.compile()`` with :func:`init_errors`."""
    with init_errors():
        return spec.compile()


def make_data(model: mujoco.MjModel) -> mujoco.MjData:
    """``mujoco.MjData(model)`` with :func:`init_errors`."""
    with init_errors():
        return mujoco.MjData(model)

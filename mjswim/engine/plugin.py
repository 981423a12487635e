"""The MuJoCo engine plugins of mjswim: their one table of names and numbers, build and load.

The C library in ``mjswim/engine/native/`` (laid out as MuJoCo's own ``plugin/`` folder: what the
plugins share in ``common.h`` / ``common.c``, one file per plugin, the registration in
``mjswim_plugin.c``) registers four plugins, each configured per instance in the MJCF and
keeping everything it computes in the ``mjData`` it is stepping (so two runs in two threads, or
many ``mjData`` of one model in ``mujoco.rollout``, never see each other):

* ``mjswim.hydro`` (passive force, ``hydro.c``): the hydrodynamic force on N spheres in 3D,
  :func:`mjswim.hydro.drag_forces` plus ``b0_i v_i`` (the part of the isolated drag the model
  carries as implicit joint damping), with the admissibility checks of :data:`ERRORS`;
* ``mjswim.signal`` (actuator, ``signal.c``): a Fourier series in time, the active tension
  ``sigma(t) = eps sigma~(t)`` of :class:`mjswim.forcing.Forcing` or a servo's feed-forward;
* ``mjswim.hill`` (actuator with one activation, the contractile-element length; ``hill.c``): the
  paper's Hill muscle on a tendon (eqs. ODE3-ODE4);
* ``mjswim.bend`` (passive force, ``bend.c``): bending springs at spheres, energy
  ``k_b (1 + cos theta)`` per triple of spheres, :meth:`mjswim.swimmers.BendSpec.forces`.

The library also exports ``mjswim_run`` (``run.c``), a whole run of ``mj_step`` with the runner's
checks in one C call, which :func:`run_chunks` wraps.

Everything the C code and Python must agree on (plugin names, config attributes, the layout of
the plugin state, error codes, mobility codes, the cg solver's constants) is defined once, in
:mod:`mjswim.engine.layout`; the build and the loading of the library are
:mod:`mjswim.engine.library`.  This module is the one place the rest of the package goes to:
it reads the plugin state, writes the plugins' configuration, and runs whole runs in C, and it
gives the table's names and the library's functions under its own name.

The library is compiled at run time with the system C compiler against the headers of the
installed ``mujoco`` wheel and linked to that wheel's ``libmujoco`` (the ABI is exact-version:
a library built for another MuJoCo refuses to register its plugins), into a per-user cache keyed
by a hash of everything that goes into it.  :func:`load` registers it once per process with
``mujoco.mj_loadPluginLibrary``.
"""

from __future__ import annotations

import math
import sys
import threading
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import MjswimError, ParameterError, SimulationError
from .layout import (ATTRIBUTES, BEND, CG_CERTIFIED, CG_DEFINITE, CG_ESTIMATE_ITERATIONS,
                     CG_MARGIN_FRACTIONS, CG_MAX_ITERATIONS, CG_MIN_SPHERES, CG_REFERENCE_SHIFT,
                     CG_ROUNDING, CG_TOLERANCE, ERRORS, HILL, HYDRO, HYDRO_CG_FIELDS,
                     MOBILITY_CODES, NSTATE, PLUGINS, SIGNAL, SOLVER_CODES, SOLVERS,
                     STATE_FIELDS, ErrorCode, code, layout_digest, layout_header)
from .library import (available, build, cache_dir, compile_spec, compiler, handle, include_dir,
                      init_error, init_errors, library_path, load, load_if_built, make_data,
                      mujoco_library, native_files, slots, source_text, sources,
                      unavailable_reason)

# -- reading the plugin state --------------------------------------------------------------------

@dataclass(frozen=True)
class PluginError:
    """The first error recorded by one plugin instance (see :data:`ERRORS`)."""

    instance: int
    plugin: str
    code: int
    time: float
    i: int
    j: int
    value: float

    @property
    def entry(self) -> ErrorCode:
        return ERRORS[self.code]

    @property
    def message(self) -> str:
        if self.code not in ERRORS:
            return f"t={self.time:.6g}: unknown error code {self.code} from {self.plugin}"
        return f"{self.plugin}: " + self.entry.message(self.time, self.i, self.j, self.value)

    def exception(self) -> MjswimError:
        """The exception to raise for it (``raise err.exception()``)."""
        return (self.entry.error if self.code in ERRORS else SimulationError)(self.message)


def instance_plugin(model: mujoco.MjModel, instance: int) -> str | None:
    """The name of the plugin of ``instance`` if it is one of mjswim's, else None."""
    slot = int(model.plugin[instance])
    for name, registered in slots().items():
        if registered == slot:
            return name
    return None


def state(model: mujoco.MjModel, data: mujoco.MjData, instance: int) -> np.ndarray:
    """The plugin state of ``instance`` (a view into ``data.plugin_state``)."""
    adr, num = int(model.plugin_stateadr[instance]), int(model.plugin_statenum[instance])
    return data.plugin_state[adr:adr + num]


def errors(model: mujoco.MjModel, data: mujoco.MjData) -> list[PluginError]:
    """The errors recorded by every mjswim instance of ``model`` in ``data``, earliest first."""
    out = []
    for k in range(model.nplugin):
        name = instance_plugin(model, k)
        if name is None or NSTATE[name] == 0:
            continue
        s = state(model, data, k)
        if s[0] != 0:
            out.append(PluginError(k, name, int(s[0]), float(s[1]), int(s[2]), int(s[3]),
                                   float(s[4])))
    return sorted(out, key=lambda e: e.time)


def solver_state(model: mujoco.MjModel, data: mujoco.MjData, instance: int) -> dict | None:
    """The cg solver's part of an ``mjswim.hydro`` instance's state (:data:`HYDRO_CG_FIELDS`:
    ``reference``, ``iterations``, ``x_ref`` (N, 3), views into ``data.plugin_state``), or None
    if the instance solves exactly."""
    s = state(model, data, instance)
    if instance_plugin(model, instance) != HYDRO or len(s) == NSTATE[HYDRO]:
        return None
    k = len(STATE_FIELDS)
    out = {name: s[k + i] for i, name in enumerate(HYDRO_CG_FIELDS)}
    out["x_ref"] = s[k + len(HYDRO_CG_FIELDS):].reshape(-1, 3)
    return out


def first_error(model: mujoco.MjModel, data: mujoco.MjData) -> PluginError | None:
    """The earliest error of :func:`errors`, or None."""
    errs = errors(model, data)
    return errs[0] if errs else None


# -- configuration -------------------------------------------------------------------------------

def _num(x) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise ParameterError(f"plugin config value {x!r} must be finite")
    return repr(x)  # round-trips: the C reads back the same double


def _nums(values) -> str:
    return " ".join(_num(v) for v in np.atleast_1d(np.asarray(values, float)))


def _harmonics(harmonics) -> str:
    out = []
    for term in harmonics:
        j, a, b = term
        if int(j) != j or j < 1:
            raise ParameterError(f"harmonic index j={j!r} must be an integer >= 1")
        out += [str(int(j)), _num(a), _num(b)]
    return " ".join(out)


def hydro_config(bodies, radius, mobility: str, *, viscosity: float = 1.0, damping=0.0,
                 nodes=(), solver: str = "auto") -> dict[str, str]:
    """Config of an ``mjswim.hydro`` instance.

    ``bodies``: names of the N sphere bodies; ``radius``, ``damping`` (b0): a number or N;
    ``nodes``: ``(cejoint, bodyA, bodyB)`` per muscle node; ``solver``: one of :data:`SOLVERS`.
    """
    if solver not in SOLVERS:
        raise ParameterError(f"solver={solver!r}: choose one of {', '.join(SOLVERS)}")
    cfg = {"bodies": " ".join(bodies), "radius": _nums(radius), "viscosity": _num(viscosity),
           "mobility": str(mobility), "damping": _nums(damping)}
    if nodes:
        cfg["nodes"] = " ".join(" ".join(map(str, triple)) for triple in nodes)
    if solver != "auto":
        cfg["solver"] = solver
    return cfg


def signal_config(*, c0: float = 0.0, omega: float = 1.0, harmonics=()) -> dict[str, str]:
    """Config of an ``mjswim.signal`` instance; ``harmonics``: ``(j, a_j, b_j)`` terms."""
    return {"c0": _num(c0), "omega": _num(omega), "harmonics": _harmonics(harmonics)}


def hill_config(*, K: float, B: float, s0: float, c0: float, kp: float = 0.0, omega: float = 1.0,
                sigma0: float = 0.0, sigma_harmonics=()) -> dict[str, str]:
    """Config of an ``mjswim.hill`` instance (series spring K and rest length s0, dashpot B,
    parallel spring kp, CE rest length c0, active tension sigma(t) as a Fourier series)."""
    return {"K": _num(K), "kp": _num(kp), "B": _num(B), "s0": _num(s0), "c0": _num(c0),
            "omega": _num(omega), "sigma0": _num(sigma0),
            "sigma_harmonics": _harmonics(sigma_harmonics)}


def bend_config(bodies, bends, stiffness) -> dict[str, str]:
    """Config of an ``mjswim.bend`` instance: ``bodies``, the names of the sphere bodies;
    ``bends``, triples ``(i, j, k)`` of indices into ``bodies`` (the bend at j, between the
    directions to i and k); ``stiffness``, k_b, one number or one per bend."""
    triples = []
    for triple in bends:
        if len(triple) != 3 or any(int(k) != k or not 0 <= k < len(bodies) for k in triple):
            raise ParameterError(f"bend {tuple(triple)!r}: must be three indices into the "
                                 f"{len(bodies)} bodies")
        triples.append(" ".join(str(int(k)) for k in triple))
    return {"bodies": " ".join(bodies), "bends": " ".join(triples), "stiffness": _nums(stiffness)}


def add_instance(spec: mujoco.MjSpec, plugin: str, name: str, config: dict[str, str]):
    """Declare an instance of ``plugin`` named ``name`` in ``spec`` (its ``<extension>``); the
    plugins are loaded first (:func:`load`)."""
    if plugin not in PLUGINS:
        raise ParameterError(f"plugin={plugin!r}: choose one of {', '.join(PLUGINS)}")
    unknown = set(config) - set(ATTRIBUTES[plugin])
    if unknown:
        raise ParameterError(f"{plugin} has no attribute {sorted(unknown)[0]!r}: its attributes "
                             f"are {', '.join(ATTRIBUTES[plugin])}")
    load()
    spec.activate_plugin(plugin)
    instance = spec.add_plugin(name=name, plugin_name=plugin, active=True)
    instance.config = dict(config)
    return instance


def add_actuator(spec: mujoco.MjSpec, instance: str, plugin: str, name: str, *,
                 joint: str | None = None, tendon: str | None = None, gear: float = 1.0):
    """An actuator driven by the instance ``instance`` of ``plugin`` (``mjswim.signal`` or
    ``mjswim.hill``) on ``joint`` or ``tendon``; the MJCF ``<actuator><plugin .../>`` element.
    ``mjswim.hill`` gets its one activation (``actdim="1"``), the CE length."""
    if plugin not in (SIGNAL, HILL):
        raise ParameterError(f"plugin={plugin!r}: actuators are {SIGNAL} or {HILL}")
    if (joint is None) == (tendon is None):
        raise ParameterError("give exactly one of joint= and tendon=")
    trn = mujoco.mjtTrn.mjTRN_JOINT if joint is not None else mujoco.mjtTrn.mjTRN_TENDON
    act = spec.add_actuator(name=name, trntype=trn, target=joint if joint is not None else tendon,
                            gear=[float(gear), 0, 0, 0, 0, 0], actdim=1 if plugin == HILL else 0)
    act.plugin.plugin_name = plugin
    act.plugin.name = instance
    act.plugin.active = True
    return act


# -- a whole run in C ------------------------------------------------------------------------------

RUN_SPEC = int(mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS
               | mujoco.mjtState.mjSTATE_QVEL | mujoco.mjtState.mjSTATE_ACT)
"""The state :func:`run_chunks` records by default: time, qpos, qvel, act (the runner's
:class:`~mjswim.engine.runner.Recorder`)."""


def error_addresses(model: mujoco.MjModel) -> tuple[int, ...]:
    """Addresses in ``plugin_state`` of the error record of every mjswim instance of ``model``
    that keeps one (``mjswim.hydro``, ``mjswim.hill``; layout :data:`STATE_FIELDS`)."""
    out = []
    for k in range(model.nplugin):
        name = instance_plugin(model, k)
        if name is not None and NSTATE[name]:
            out.append(int(model.plugin_stateadr[k]))
    return tuple(out)


def run_chunks(model: mujoco.MjModel, data: mujoco.MjData, chunks, spec: int = RUN_SPEC,
               error_adr=None) -> tuple[np.ndarray, np.ndarray, int]:
    """Step ``data`` through ``chunks`` (steps per chunk) in one C call, ``mjswim_run`` (run.c).

    Returns ``(states, sensors, completed)``: ``states`` row 0 is ``mj_getState(model, data,
    spec)`` at the start and row k + 1 the state after chunk k, ``sensors`` the same rows of
    ``data.sensordata``, for the ``completed + 1`` samples that passed the checks.  After the
    start and after every chunk the run stops if an error record at ``error_adr`` (default:
    :func:`error_addresses`) is set, if MuJoCo counted a bad qpos, qvel or qacc since the start,
    or if the time is not finite: then ``completed < len(chunks)`` and ``data`` holds the state
    that failed (its record intact, :func:`errors` reads it).  The states are those of
    ``mujoco.mj_step(model, data, nstep=c)`` per chunk to the last bit.

    The GIL is released for the whole run: runs of different ``MjData`` in different threads
    proceed in parallel.  A MuJoCo error inside the run raises ``mujoco.FatalError``.
    """
    lib = handle()
    m, d = model._address, data._address  # the raw mjModel* and mjData* of the bindings
    if not lib.mjswim_is_model_and_data(m, d, model.body_pos.ctypes.data, data.xpos.ctypes.data):
        raise MjswimError("run_chunks: model._address and data._address are not this MuJoCo's "
                          "mjModel* and mjData* (the bindings changed: update run_chunks)")
    sizes = {"qpos": model.nq, "qvel": model.nv, "act": model.na,
             "plugin_state": model.npluginstate, "sensordata": model.nsensordata}
    for field, size in sizes.items():
        if getattr(data, field).shape != (size,):
            raise ParameterError(f"run_chunks: data.{field} has shape "
                                 f"{getattr(data, field).shape}, not ({size},): data belongs to "
                                 "another model")
    steps = np.array(chunks, dtype=np.int32).reshape(-1)
    if np.any(steps < 0):
        raise ParameterError("run_chunks: every chunk must be a number of steps >= 0")
    spec = int(spec)
    width = mujoco.mj_stateSize(model, spec)  # raises for a spec that is not a state
    adr = np.array(error_addresses(model) if error_adr is None else error_adr, dtype=np.int32)
    if adr.size and (adr.min() < 0 or adr.max() >= model.npluginstate):
        raise ParameterError(f"run_chunks: error_adr {adr.tolist()} must lie in plugin_state "
                             f"(0 .. {model.npluginstate - 1})")
    n = len(steps)
    states = np.empty((n + 1, width))
    sensors = np.empty((n + 1, model.nsensordata))
    completed = lib.mjswim_run(m, d, n, steps.ctypes.data, spec, states.ctypes.data,
                               sensors.ctypes.data if model.nsensordata else None,
                               adr.ctypes.data, len(adr))
    if completed < 0:
        raise mujoco.FatalError(lib.mjswim_run_error().decode())
    return states[:completed + 1], sensors[:completed + 1], completed


# -- the fallback ----------------------------------------------------------------------------------

_warned = threading.Event()

#: Steps per second of ``simulate``'s runner on the engine plugins over the same runner on the
#: pure-Python force path, Table 1 swimmer: ``python_slowdown`` of ``python
#: compare/bench_mujoco.py --json`` to the nearest ten (42.9 in compare/report/bench_mujoco.json,
#: its last line on two cores; 41 and 44 before: the Python path's step, about 0.24 ms, is
#: numpy's per-call overhead on arrays of three spheres, against 6 us for a step on the
#: plugins); the fallback's warning quotes it.
PYTHON_SLOWDOWN = 40


def warn_fallback(reason: str) -> None:
    """Say once per process, on stderr, that the pure-Python force replaces the plugins."""
    if _warned.is_set():
        return
    _warned.set()
    print(f"mjswim: engine plugin unavailable ({reason}); using the pure-Python force through "
          f"qfrc_applied instead: same results, about {PYTHON_SLOWDOWN:g}x slower: "
          "compare/bench_mujoco.py", file=sys.stderr)


__all__ = ["HYDRO", "SIGNAL", "HILL", "BEND", "PLUGINS", "bend_config", "CG_DEFINITE",
           "CG_CERTIFIED", "CG_MARGIN_FRACTIONS", "CG_ESTIMATE_ITERATIONS", "CG_ROUNDING", "ATTRIBUTES", "STATE_FIELDS", "NSTATE",
           "MOBILITY_CODES", "ERRORS", "ErrorCode", "PluginError", "layout_header",
           "layout_digest", "state", "errors", "first_error", "instance_plugin", "hydro_config",
           "signal_config", "hill_config", "add_instance", "add_actuator", "build", "load",
           "load_if_built", "available", "unavailable_reason", "library_path", "init_error",
           "init_errors", "handle", "slots", "compile_spec", "make_data", "compiler", "cache_dir", "include_dir",
           "mujoco_library", "source_text", "native_files", "sources", "code", "warn_fallback",
           "RUN_SPEC", "error_addresses", "run_chunks", "SOLVERS", "SOLVER_CODES",
           "CG_MIN_SPHERES", "CG_TOLERANCE", "CG_REFERENCE_SHIFT", "CG_MAX_ITERATIONS",
           "HYDRO_CG_FIELDS", "solver_state"]


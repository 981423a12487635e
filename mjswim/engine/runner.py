"""The one stepping loop of the MuJoCo swimmer, with per-sample hooks.

:func:`samples` advances a :class:`~mjswim.engine.swimmer.Swimmer`'s ``MjData`` through a list of
chunks of steps and calls every hook after each chunk (a *sample*); :func:`run` runs it to the
end.  Everything that watches a run
subscribes to it instead of copying the loop: :class:`Checks` (the per-step safety record and
MuJoCo's own warnings; always first), :class:`Recorder` (time, qpos and actuator forces of every
sample), :class:`ProgressHook` (a progress bar), and the video's frame hook
(:mod:`mjswim.outputs.video`).

A chunk is stepped on the swimmer's force path (:func:`advance`):

* ``"plugin"``: ``mujoco.mj_step(m, d, nstep=k)``; the engine plugins apply the hydrodynamic
  force and the drives and check every step, writing the first violation into their plugin
  state, which :class:`Checks` reads after the chunk;
* ``"python"``: before every ``mj_step`` the same checks in Python, the drives into ``ctrl`` and
  the interaction force into ``qfrc_applied``.

A swimmer is anything with ``model``, ``force_path``, ``error_states`` (addresses of its
plugin instances' error records in ``plugin_state``), ``check_state(data)``,
``apply_python_forces(data)`` and ``raise_for(code, t, i, j, value)`` (the error in its own
words): :class:`mjswim.engine.swimmer.Swimmer`, what the one builder makes of every swimmer.

:func:`run` steps a whole run in C, in one call (:func:`mjswim.engine.plugin.run_chunks`, the
GIL released throughout) where the swimmer is on the plugins and every hook can take its
samples afterwards (``in_c``: :class:`Recorder`, :class:`ProgressHook`, :class:`Checks`): the
states are those of the Python loop to the last bit, with no Python between samples.  A hook
that must see ``MjData`` itself at every sample (the video's frames) runs the Python loop.  With
a progress bar the run is cut into a few C calls (about :data:`BLOCK_SECONDS` each) so that the
bar moves.

Either way a run that meets a state where its numbers would be meaningless (spheres that
overlap, a muscle node that leaves its segment, loss of definiteness, divergence) stops with an
exception naming the cause; no number is returned.  ``mj_step`` releases the GIL, so runs of
different ``MjData`` proceed in parallel in threads.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import mujoco
import numpy as np

from . import plugin
from ..errors import ParameterError, SimulationError


def error_records(sw, data: mujoco.MjData) -> list[tuple]:
    """The error records ``(code, t, i, j, value)`` the swimmer's plugin instances hold in
    ``data`` (layout: :data:`mjswim.engine.plugin.STATE_FIELDS`), earliest first."""
    n = len(plugin.STATE_FIELDS)
    out = []
    for adr in sw.error_states:
        rec = data.plugin_state[adr:adr + n]
        if rec[0]:
            out.append((int(rec[0]), float(rec[1]), int(rec[2]), int(rec[3]), float(rec[4])))
    return sorted(out, key=lambda r: r[1])


_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                 mujoco.mjtWarning.mjWARN_BADQACC)


class Hook:
    """Something that watches a run: ``start`` before the first step, ``sample`` after every
    chunk (and once at step 0), ``finish`` after the last chunk.  Subclasses override what they
    need; raising stops the run.  ``in_c``: the hook can instead take the samples of a run
    stepped in C afterwards, through ``samples_from(sw, states, steps)`` (rows of
    ``mj_getState(RUN_SPEC)``, the steps taken at each)."""

    in_c = False

    def start(self, sw, data: mujoco.MjData, nsamples: int) -> None:
        pass

    def sample(self, sw, data: mujoco.MjData, step: int) -> None:
        pass

    def samples_from(self, sw, states: np.ndarray, steps: np.ndarray) -> None:
        pass

    def finish(self, sw, data: mujoco.MjData) -> None:
        pass


class Checks(Hook):
    """The safety record after each chunk: the plugins' first error (they check every step,
    finiteness included; on the Python path the swimmer's ``check_state`` raises inside the
    chunk) and MuJoCo's bad-state warnings.  The C loop makes the same checks after each chunk
    and stops at the first that fails; :func:`run` then raises what this hook would."""

    in_c = True

    def start(self, sw, data, nsamples):
        self._warnings = [data.warning[w] for w in _BAD_WARNINGS]
        self._codes = list(sw.error_states)   # where each record's error code (0: none) sits
        sw.check_state(data)

    def sample(self, sw, data, step):
        # Cheap when all is well (this runs after every chunk, a few MuJoCo steps): the
        # plugins check every step, finiteness included, and leave a code; MuJoCo counts its
        # bad-state warnings; the Python path raises inside the chunk.
        if self._codes:
            codes = data.plugin_state
            for a in self._codes:
                if codes[a]:
                    sw.raise_for(*error_records(sw, data)[0])
        w = self._warnings
        if w[0].number or w[1].number or w[2].number or not math.isfinite(data.time):
            sw.raise_for(plugin.code("NONFINITE"), float(data.time), -1, -1, math.nan)


class Recorder(Hook):
    """Time, state and activations at every sample (arrays ``t`` (n,), ``qpos`` (n, nq),
    ``qvel`` (n, nv), ``act`` (n, na), and ``steps`` (n,) taken at each), filled in place."""

    in_c = True

    def start(self, sw, data, nsamples):
        m = sw.model
        self._m = m
        # One C call per sample (mj_getState into a row) keeps the loop's Python work small.
        self._views(np.empty((nsamples, mujoco.mj_stateSize(m, RUN_SPEC))), m)
        self.steps = np.empty(nsamples, dtype=np.int64)
        self._k = 0

    def _views(self, state, m):
        nq, nv = m.nq, m.nv
        self._state = state
        self.t = state[:, 0]
        self.qpos = state[:, 1:1 + nq]
        self.qvel = state[:, 1 + nq:1 + nq + nv]
        self.act = state[:, 1 + nq + nv:]

    def sample(self, sw, data, step):
        k = self._k
        mujoco.mj_getState(self._m, data, self._state[k], RUN_SPEC)
        self.steps[k] = step
        self._k = k + 1

    def samples_from(self, sw, states, steps):
        k = self._k
        self._state[k:k + len(states)] = states
        self.steps[k:k + len(states)] = steps
        self._k = k + len(states)


class ProgressHook(Hook):
    """Advance a :class:`mjswim.progress.Progress` by the steps of each chunk."""

    in_c = True

    def __init__(self, bar):
        self.bar = bar
        self._last = 0

    def sample(self, sw, data, step):
        if step > self._last:
            self.bar.update(step - self._last)
            self._last = step

    def samples_from(self, sw, states, steps):
        if len(steps):
            self.sample(sw, None, int(steps[-1]))


def forward(sw, data: mujoco.MjData) -> None:
    """``mj_forward`` with the forces the force path applies at the current state: on the
    Python path the swimmer's controls and interaction force are set first, so that a start
    state reads the same actuator forces and accelerations on both paths."""
    if sw.force_path == "python":
        sw.apply_python_forces(data)
    mujoco.mj_forward(sw.model, data)


def advance(sw, data: mujoco.MjData, steps: int) -> None:
    """``steps`` MuJoCo steps on the swimmer's force path."""
    if sw.force_path == "plugin":
        mujoco.mj_step(sw.model, data, nstep=int(steps))
        return
    for _ in range(int(steps)):
        sw.check_state(data)
        sw.apply_python_forces(data)
        mujoco.mj_step(sw.model, data)


def chunks(steps_per_period: int, samples_per_period: int, periods: int,
           coarse: int | None = None) -> list[int]:
    """Steps between samples: ``samples_per_period`` chunks a period, as even as integers allow.

    ``coarse``: the steps per period of the coarsest run of an extrapolation (a divisor of
    ``steps_per_period``).  The samples are then that run's, each of its chunks times
    ``steps_per_period // coarse``, so that every level samples the same times (an even split
    of each level on its own would round differently) and at most ``coarse`` samples a period.
    """
    coarse = steps_per_period if coarse is None else int(coarse)
    if steps_per_period < 1 or samples_per_period < 1 or periods < 1 or coarse < 1:
        raise ParameterError("steps, samples per period and periods must be positive")
    if steps_per_period % coarse:
        raise ParameterError(f"{steps_per_period} steps per period is not a multiple of the coarsest "
                             f"run's {coarse}: the levels cannot share their sample times")
    samples_per_period = min(samples_per_period, coarse)
    edges = np.round(np.linspace(0, coarse, samples_per_period + 1)).astype(int)
    return [int(c) * (steps_per_period // coarse) for c in np.diff(edges)] * int(periods)


def samples(sw, data: mujoco.MjData, steps: Sequence[int], hooks: Sequence[Hook] = ()):
    """The loop: step ``data`` through the chunks ``steps``; after every chunk (and once at the
    start) call the hooks, then yield the number of steps taken so far.

    :class:`Checks` runs first at every sample whether or not it is among ``hooks``.  A
    generator, so that a consumer (the video) can act between chunks without a loop of its own.
    """
    hooks = [Checks()] + [h for h in hooks if not isinstance(h, Checks)]
    nsamples = len(steps) + 1
    for h in hooks:
        h.start(sw, data, nsamples)
    done = 0
    for h in hooks:
        h.sample(sw, data, done)
    yield done
    for c in steps:
        advance(sw, data, c)
        done += int(c)
        for h in hooks:
            h.sample(sw, data, done)
        yield done
    for h in hooks:
        h.finish(sw, data)


#: Wall time of one C call of a run with a progress bar (the bar moves between calls).
BLOCK_SECONDS = 0.25
#: What the recorded state holds: time, qpos, qvel, act.
RUN_SPEC = (mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS
            | mujoco.mjtState.mjSTATE_QVEL | mujoco.mjtState.mjSTATE_ACT)


def in_c(sw, hooks: Sequence[Hook]) -> bool:
    """Whether a run of ``sw`` with ``hooks`` is stepped in C (module docstring)."""
    return sw.force_path == "plugin" and all(h.in_c for h in hooks)


def run(sw, data: mujoco.MjData, steps: Sequence[int], hooks: Sequence[Hook] = ()) -> int:
    """Step ``data`` through the chunks ``steps`` with ``hooks`` (:func:`samples`, or in C where
    :func:`in_c`); return the steps taken.  The same states either way, to the last bit."""
    if not in_c(sw, hooks):
        done = 0
        for done in samples(sw, data, steps, hooks):
            pass
        return done
    hooks = [Checks()] + [h for h in hooks if not isinstance(h, Checks)]
    steps = [int(c) for c in steps]
    nsamples = len(steps) + 1
    for h in hooks:
        h.start(sw, data, nsamples)
    done, k = 0, 0
    states0 = np.empty((1, mujoco.mj_stateSize(sw.model, RUN_SPEC)))
    mujoco.mj_getState(sw.model, data, states0[0], RUN_SPEC)
    for h in hooks:
        if h is not hooks[0]:
            h.samples_from(sw, states0, np.array([0]))
    # One call for the whole run, or calls of about BLOCK_SECONDS with a progress bar.
    block = len(steps) if not any(isinstance(h, ProgressHook) for h in hooks) else None
    rate = None
    while k < len(steps):
        n = block or (max(1, int(rate * BLOCK_SECONDS)) if rate else max(1, len(steps) // 100))
        chunk = steps[k:k + n]
        t0 = time.perf_counter()
        states, _, completed = plugin.run_chunks(sw.model, data, chunk, RUN_SPEC, sw.error_states)
        wall = time.perf_counter() - t0
        rate = completed / wall if wall > 0 and completed else rate
        taken = done + np.cumsum(chunk[:completed])
        for h in hooks[1:]:
            h.samples_from(sw, states[1:completed + 1], taken)
        done = int(taken[-1]) if completed else done
        if completed < len(chunk):
            hooks[0].sample(sw, data, done)         # raises for what stopped the run
            raise SimulationError(f"the run stopped at t* = {data.time:.6g} without an error "
                                  "record: report this as a bug")
        k += len(chunk)
    for h in hooks:
        h.finish(sw, data)
    return done


__all__ = ["Hook", "Checks", "Recorder", "ProgressHook", "forward", "advance", "chunks", "samples",
           "run", "in_c", "error_records", "RUN_SPEC", "BLOCK_SECONDS"]

"""The one stepping loop of the MuJoCo swimmer, with per-sample hooks.

:func:`samples` advances a :class:`~mjswim.multibody.Swimmer`'s ``MjData`` through a list of
chunks of steps and calls every hook after each chunk (a *sample*); :func:`run` runs it to the
end.  Everything that watches a run
subscribes to it instead of copying the loop: :class:`Checks` (the per-step safety record and
MuJoCo's own warnings; always first), :class:`Recorder` (time, qpos and actuator forces of every
sample), :class:`ProgressHook` (a progress bar), and the video's frame hook
(:mod:`mjswim.video`).

A chunk is stepped on the swimmer's force path (:func:`advance`):

* ``"plugin"``: ``mujoco.mj_step(m, d, nstep=k)``; the engine plugins apply the hydrodynamic
  force and the drives and check every step, writing the first violation into the hydro
  instance's plugin state, which :class:`Checks` reads after the chunk;
* ``"python"``: before every ``mj_step`` the same checks in Python (:func:`check_state`), the
  drives into ``ctrl`` and the interaction force into ``qfrc_applied``.

Either way a run that meets a state where its numbers would be meaningless (spheres that
overlap, a muscle node that leaves its segment, loss of definiteness, divergence) stops with an
exception naming the cause; no number is returned.  ``mj_step`` releases the GIL, so runs of
different ``MjData`` proceed in parallel in threads.
"""

from __future__ import annotations

import math
from typing import Sequence

import mujoco
import numpy as np

from . import hydro, multibody, plugin
from .errors import HydroError, ParameterError, SimulationError
from .multibody import Swimmer
from .settings import PERIOD


class NodeCrossingError(SimulationError):
    """A muscle's internal node reached one of its spheres (CE or series spring length <= 0)."""


class DivergenceError(SimulationError):
    """The state became non-finite, a sphere jumped by more than its radius in one step, or
    MuJoCo reported a bad acceleration."""


# -- the checks ----------------------------------------------------------------------------------

_CODE = {e.name: c for c, e in plugin.ERRORS.items()}

def raise_for(sw: Swimmer, code: int, t: float, i: int, j: int, value: float):
    """Raise the exception for an error record ``(code, t, i, j, value)`` (layout and codes:
    :data:`mjswim.plugin.ERRORS`), in the words of this swimmer (arms, rest-length split)."""
    where = f"at t* = {t:.6g} (period {t / PERIOD:.3f})"
    name = plugin.ERRORS[code].name if code in plugin.ERRORS else "UNKNOWN"
    if name == "NONFINITE":
        raise DivergenceError(
            f"the state became non-finite {where}: the integration diverged; use a smaller --dt "
            "or a larger --stokes-number")
    if name == "UNSTABLE":
        raise DivergenceError(
            f"sphere {i + 1} moved more than its radius in one step {where} (speed {value:.3g}, "
            f"dt = {sw.timestep:.3g}): the integration is unstable; use a smaller --dt or a larger "
            "--stokes-number")
    if name == "OVERLAP":
        arm = f"arm {min(i, j) + 1}" if abs(i - j) == 1 else f"spheres {i + 1} and {j + 1}"
        raise HydroError(
            f"spheres overlap {where}: {arm} has length {value:.6g} < 2a = {2 * sw.alpha:.6g}. "
            "The mobility relations hold only for separated spheres; reduce the forcing amplitude "
            "eps or the radius alpha")
    if name == "INDEFINITE":
        raise HydroError(
            f"the {sw.mobility} mobility matrix is not positive definite {where} (pivot {value:.3g}): "
            "the spheres are too close for this mobility model; use a smaller eps or alpha, or "
            "--mobility rpy")
    if name in ("CE_LENGTH", "SERIES_LENGTH"):
        arm = _node_arm(sw, i)
        part = "contractile element" if name == "CE_LENGTH" else "series spring"
        raise NodeCrossingError(
            f"the {part} of arm {arm + 1} reached length {value:.6g} <= 0 {where}: the internal "
            f"node left the segment between its spheres. Reduce eps, or move the rest-length "
            f"split (ce_fraction = {sw.ce_fraction:g}, CE rest length {sw.c0[arm]:.4g}, series "
            f"spring {sw.s0[arm]:.4g}) towards the element that runs out of length")
    raise SimulationError(f"unknown error code {code} {where}")


def _node_arm(sw: Swimmer, node: int) -> int:
    """The arm of the ``node``-th muscle node (the hydro plugin's ``nodes`` order)."""
    arms = [i for i in range(2) if sw.ce_qpos[i] is not None]
    return arms[node] if 0 <= node < len(arms) else max(node, 0)


def check_state(sw: Swimmer, data: mujoco.MjData) -> None:
    """The plugin's per-step checks in Python: raise if the state is not admissible."""
    q, v = data.qpos, data.qvel
    t = float(data.time)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        raise_for(sw, _CODE["NONFINITE"], t, -1, -1, math.nan)
    vs = v[list(sw.sphere_dof)]
    for i in range(3):
        if abs(vs[i]) * sw.timestep > sw.alpha:
            raise_for(sw, _CODE["UNSTABLE"], t, i, -1, vs[i])
    L = sw.arm_lengths(q)
    for i in range(2):
        if L[i] <= 2.0 * sw.alpha:
            raise_for(sw, _CODE["OVERLAP"], t, i, i + 1, L[i])
    node = 0
    for i in range(2):
        if sw.ce_qpos[i] is not None:
            c = q[sw.ce_qpos[i]]
            if not c > 0:
                raise_for(sw, _CODE["CE_LENGTH"], t, node, -1, c)
            if not L[i] - c > 0:
                raise_for(sw, _CODE["SERIES_LENGTH"], t, node, -1, L[i] - c)
            node += 1


_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                 mujoco.mjtWarning.mjWARN_BADQACC)


class Hook:
    """Something that watches a run: ``start`` before the first step, ``sample`` after every
    chunk (and once at step 0), ``finish`` after the last chunk.  Subclasses override what they
    need; raising stops the run."""

    def start(self, sw: Swimmer, data: mujoco.MjData, nsamples: int) -> None:
        pass

    def sample(self, sw: Swimmer, data: mujoco.MjData, step: int) -> None:
        pass

    def finish(self, sw: Swimmer, data: mujoco.MjData) -> None:
        pass


class Checks(Hook):
    """The safety record after each chunk: the plugin's first error (or, on the Python path,
    what :func:`check_state` raised inside the chunk), MuJoCo's bad-state warnings, finiteness."""

    def start(self, sw, data, nsamples):
        self._warnings = [data.warning[w] for w in _BAD_WARNINGS]
        check_state(sw, data)

    def sample(self, sw, data, step):
        if sw.hydro_state is not None:
            rec = data.plugin_state[sw.hydro_state:sw.hydro_state + len(plugin.STATE_FIELDS)]
            if rec[0]:
                raise_for(sw, int(rec[0]), float(rec[1]), int(rec[2]), int(rec[3]), float(rec[4]))
        if any(w.number > 0 for w in self._warnings) or not (
                np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            raise_for(sw, _CODE["NONFINITE"], float(data.time), -1, -1, math.nan)


class Recorder(Hook):
    """Time, qpos and actuator forces at every sample (arrays ``t`` (n,), ``qpos`` (n, nq),
    ``actuator_force`` (n, nu)), filled in place."""

    def start(self, sw, data, nsamples):
        self.t = np.empty(nsamples)
        self.qpos = np.empty((nsamples, sw.model.nq))
        self.actuator_force = np.empty((nsamples, sw.model.nu))
        self.steps = np.empty(nsamples, dtype=np.int64)
        self._k = 0

    def sample(self, sw, data, step):
        k = self._k
        self.t[k], self.qpos[k], self.actuator_force[k], self.steps[k] = (
            data.time, data.qpos, data.actuator_force, step)
        self._k = k + 1


class ProgressHook(Hook):
    """Advance a :class:`mjswim.progress.Progress` by the steps of each chunk."""

    def __init__(self, bar):
        self.bar = bar
        self._last = 0

    def sample(self, sw, data, step):
        if step > self._last:
            self.bar.update(step - self._last)
            self._last = step


def forward(sw: Swimmer, data: mujoco.MjData) -> None:
    """``mj_forward`` with the forces the force path applies at the current state: on the
    Python path the drives (ctrl) and the interaction force (qfrc_applied) are set first, so that
    a start state reads the same actuator forces and accelerations on both paths."""
    if sw.force_path == "python":
        data.ctrl[:] = sw.controls(data.time)
        data.qfrc_applied[:] = multibody.interaction_force(sw, data.qpos, data.qvel)
    mujoco.mj_forward(sw.model, data)


def advance(sw: Swimmer, data: mujoco.MjData, steps: int) -> None:
    """``steps`` MuJoCo steps on the swimmer's force path."""
    if sw.force_path == "plugin":
        mujoco.mj_step(sw.model, data, nstep=int(steps))
        return
    for _ in range(int(steps)):
        check_state(sw, data)
        data.ctrl[:] = sw.controls(data.time)
        data.qfrc_applied[:] = multibody.interaction_force(sw, data.qpos, data.qvel)
        mujoco.mj_step(sw.model, data)


def chunks(steps_per_period: int, samples_per_period: int, periods: int) -> list[int]:
    """Steps between samples: ``samples_per_period`` chunks a period, as even as integers allow."""
    if steps_per_period < 1 or samples_per_period < 1 or periods < 1:
        raise ParameterError("steps, samples per period and periods must be positive")
    samples_per_period = min(samples_per_period, steps_per_period)
    edges = np.round(np.linspace(0, steps_per_period, samples_per_period + 1)).astype(int)
    return [int(c) for c in np.diff(edges)] * int(periods)


def samples(sw: Swimmer, data: mujoco.MjData, steps: Sequence[int], hooks: Sequence[Hook] = ()):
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


def run(sw: Swimmer, data: mujoco.MjData, steps: Sequence[int], hooks: Sequence[Hook] = ()) -> int:
    """:func:`samples` to the end; return the steps taken."""
    done = 0
    for done in samples(sw, data, steps, hooks):
        pass
    return done


__all__ = ["Hook", "Checks", "Recorder", "ProgressHook", "forward", "advance", "chunks", "samples", "run", "check_state",
           "raise_for", "NodeCrossingError", "DivergenceError"]

"""A compiled MuJoCo swimmer and what the runner needs to read, drive and check it.

:class:`Swimmer` is what :func:`mjswim.engine.builder.build` returns for any swimmer file
(:class:`~mjswim.swimmers.SwimmerSpec`), the paper's swimmers included.  Whatever the joint
layout the builder chose (:data:`mjswim.engine.builder.LAYOUTS`), the swimmer reads its state
the same way: sphere centres ``(N, 3)``, arm lengths and tensions per arm, in the spec's own
numbering (sphere ``i`` of the file is ``sphere{i}`` in the model, arm ``k`` is ``arm{k}``).

The runner's protocol (:mod:`mjswim.engine.runner`): ``model``, ``force_path``,
``error_states`` (addresses of the plugins' error records in ``plugin_state``),
``check_state(data)`` and ``apply_python_forces(data)`` (the Python force path's checks and
forces, what the engine plugins do in C) and ``raise_for(code, t, i, j, value)`` (an error
record in the swimmer's words).

Units are the package's dimensionless ones (mu = omega = 1, lengths in the file's reference
length, time t* = omega t).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .. import hydro
from . import plugin
from .runner import forward
from ..errors import DivergenceError, HydroError, NodeCrossingError, ParameterError, SimulationError
from ..forcing import fourier
from ..settings import PERIOD, WALL_MOBILITIES
from ..swimmers import BendSpec, SwimmerSpec


@dataclass(frozen=True)
class Signal:
    """A time signal driving one actuator: ``c0 + sum_j a_j sin(j t*) + b_j cos(j t*)``: a
    muscle's active tension sigma(t*) or a servo's feed-forward.  The same numbers are the
    config of the actuator's ``mjswim.signal`` instance (``instance``) and, on the Python force
    path, the control written each step."""

    actuator: int
    instance: str
    c0: float
    harmonics: tuple[tuple[int, float, float], ...]

    def value(self, t):
        return fourier(t, self.harmonics, self.c0)

    def config(self) -> dict:
        """The plugin instance's config attributes."""
        return plugin.signal_config(c0=self.c0, harmonics=self.harmonics)


@dataclass(frozen=True)
class Muscle:
    """A muscle arm's Hill element in the model (paper, eqs. ODE3-ODE4, in the arm's own
    direction): series spring ``K`` of rest length ``s0``, dashpot ``B``, parallel spring ``kp``
    of rest length ``c0`` (the contractile element's, CE), active tension ``sigma(t*)`` of
    ``harmonics`` (eps already in them).

    The CE length ``c`` is either a joint (``ce_qpos``/``ce_dof``: a node body sliding along a
    line layout's axis, mass St B) or the activation of an ``mjswim.hill`` actuator
    (``ce_act``: a massless node); ``actuator`` drives it (sigma on the node's joint, or the Hill
    actuator on the arm's tendon)."""

    arm: int
    actuator: int
    K: float
    kp: float
    B: float
    s0: float
    c0: float
    harmonics: tuple[tuple[int, float, float], ...]
    ce_qpos: int | None = None
    ce_dof: int | None = None
    ce_act: int | None = None

    def length(self, qpos, act) -> float:
        """The CE length c of the state."""
        return float(qpos[self.ce_qpos] if self.ce_qpos is not None else act[self.ce_act])

    def tension(self, L: float, c: float) -> float:
        """tau = K (L - c - s0): the series spring's force (positive pulls the spheres together)."""
        return self.K * (L - c - self.s0)

    def sigma(self, t: float) -> float:
        return float(fourier(t, self.harmonics))

    def rate(self, t: float, L: float, c: float) -> float:
        """dc/dt* from the CE force balance tau = sigma + B c' + kp (c - c0) (eqs. ODE3-ODE4)."""
        return (self.tension(L, c) - self.sigma(t) - self.kp * (c - self.c0)) / self.B


@dataclass(frozen=True)
class Swimmer:
    """A compiled MuJoCo swimmer (see the module docstring).

    ``layout``: ``"line"`` (every sphere on one slide joint along ``axis``, the arms fixed
    tendons, muscles as node bodies) or ``"space"`` (three slide joints per sphere, the arms
    spatial tendons, muscles as ``mjswim.hill`` actuators); ``sphere_qpos`` / ``sphere_dof``
    (N, 3): the address of each coordinate of each sphere centre, -1 for a coordinate the
    layout holds fixed (``fixed`` gives it).  ``drag`` (N,): Stokes drag 6 pi a_i;
    ``implicit_drag`` times it is joint damping (implicit).  ``signals``: the drives of the
    ``mjswim.signal`` actuators (servo feed-forward, the active tension of node muscles);
    ``muscles``: the Hill elements.  ``spec``: the MjSpec it was compiled from
    (``spec.to_xml()`` is the swimmer as an MJCF file).  ``bends``: the bending springs the
    model applies (the file's in the space layout; none on a line, where they exert no force),
    by an ``mjswim.bend`` instance or, on the Python force path, :meth:`apply_python_forces`.
    """

    model: mujoco.MjModel = field(repr=False, compare=False)
    spec: mujoco.MjSpec = field(repr=False, compare=False)
    swimmer: SwimmerSpec = field(repr=False)
    eps: float
    mobility: str
    layout: str
    axis: int | None
    stokes_number: float
    timestep: float
    integrator: str
    implicit_drag: float
    ce_fraction: float | None
    force_path: str
    radii: np.ndarray = field(repr=False)
    drag: np.ndarray = field(repr=False)
    fixed: np.ndarray = field(repr=False)
    sphere_qpos: np.ndarray = field(repr=False)
    sphere_dof: np.ndarray = field(repr=False)
    muscles: tuple[Muscle, ...]
    signals: tuple[Signal, ...]
    error_states: tuple[int, ...]
    bends: tuple[BendSpec, ...] = ()

    # -- reading the state ----------------------------------------------------------------------
    @property
    def steps_per_period(self) -> int:
        return int(round(PERIOD / self.timestep))

    @property
    def n_spheres(self) -> int:
        return len(self.radii)

    @property
    def alpha(self) -> float:
        """The largest sphere radius (the paper's alpha for its equal spheres)."""
        return float(np.max(self.radii))

    def positions(self, qpos) -> np.ndarray:
        """(N, 3) sphere centres of ``qpos`` (nq,), or (S, N, 3) of ``qpos`` (S, nq)."""
        q = np.asarray(qpos)
        if self.layout == "space":
            return q[..., self.sphere_qpos]
        if q.ndim == 1:                               # one state (the Python path's every step)
            out = self.fixed.copy()
            out[:, self.axis] = q[self.sphere_qpos[:, self.axis]]
            return out
        out = np.broadcast_to(self.fixed, q.shape[:-1] + self.fixed.shape).copy()
        out[..., self.axis] = q[..., self.sphere_qpos[:, self.axis]]
        return out

    def velocities(self, qvel) -> np.ndarray:
        """(N, 3) sphere velocities of ``qvel`` (nv,) (or (S, N, 3) of (S, nv))."""
        v = np.asarray(qvel)
        if self.layout == "space":
            return v[..., self.sphere_dof]
        out = np.zeros(v.shape[:-1] + self.fixed.shape)
        out[..., self.axis] = v[..., self.sphere_dof[:, self.axis]]
        return out

    def centroid(self, qpos) -> np.ndarray:
        """The unweighted mean of the sphere centres, (3,) (or (S, 3))."""
        return self.positions(qpos).mean(axis=-2)

    def arm_lengths(self, x) -> np.ndarray:
        """Arm lengths (arms,) of sphere centres ``x`` (N, 3) (or (S, arms) of (S, N, 3))."""
        first, second = self._arm_ends
        d = x[..., second, :] - x[..., first, :]
        return np.sqrt(np.sum(d * d, axis=-1))

    @functools.cached_property
    def _arm_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """The arms' first and second spheres (arms,) each."""
        pairs = np.array([arm.spheres for arm in self.swimmer.arms])
        return pairs[:, 0], pairs[:, 1]

    @functools.cached_property
    def _live_dofs(self) -> tuple[np.ndarray, np.ndarray]:
        """The spheres' degrees of freedom that exist (``sphere_dof >= 0``) and their mask."""
        live = self.sphere_dof >= 0
        return self.sphere_dof[live], live

    @functools.cached_property
    def _radii2(self) -> np.ndarray:
        return self.radii**2

    @functools.cached_property
    def _pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every pair of spheres (i < j) and the square of its radii sum (the overlap check)."""
        i, j = np.triu_indices(len(self.radii), 1)
        return i, j, (self.radii[i] + self.radii[j]) ** 2

    def fluid_forces(self, x, v) -> np.ndarray:
        """The forces ``-R v`` (N, 3) the fluid exerts on spheres at ``x`` moving at ``v`` (N, 3),
        or of samples at once ((S, N, 3)): on a line layout the along-line system
        (:func:`mjswim.hydro.line_drag_forces`, the plugin's collinear path), else the whole one
        (:func:`mjswim.hydro.drag_forces`)."""
        x, v = np.asarray(x, float), np.asarray(v, float)
        if self.layout == "line":
            out = np.zeros_like(v)
            out[..., self.axis] = hydro.line_drag_forces(x[..., self.axis], self.radii,
                                                         v[..., self.axis], 1.0, self.mobility)
            return out
        if x.ndim == 2:
            return hydro.drag_forces(x, self.radii, v, 1.0, self.mobility)
        return np.array([hydro.drag_forces(xs, self.radii, vs, 1.0, self.mobility)
                         for xs, vs in zip(x, v)])

    def tensions_of(self, t: float, qpos, qvel, act) -> np.ndarray:
        """Arm tensions (arms,) of the state at ``t``: :meth:`tensions_many` of one sample."""
        return self.tensions_many(np.asarray(qpos)[None], np.asarray(qvel)[None],
                                  np.asarray(act)[None])[0]

    def tensions_many(self, qpos, qvel, act) -> np.ndarray:
        """Arm tensions (S, arms) of samples (qpos (S, nq), qvel (S, nv), act (S, na)), positive
        where the arm pulls its spheres together: a spring's ``stiffness (L - rest) + damping
        L'``, a muscle's ``K (L - c - s0)``, and the prescribed arms' from the force balance of
        the spheres, the arms' forces and the bends' against the fluid's ``-R v`` (least
        squares; the spheres' inertia, O(St), is left to the extrapolation).  Not from the servo
        law: its velocity gain multiplies the O(dt) error of the tracking velocity by 1e4 times
        the drag."""
        qpos, qvel, act = (np.asarray(a, float) for a in (qpos, qvel, act))
        x, v = self.positions(qpos), self.velocities(qvel)
        arms = self.swimmer.arms
        pairs = np.array([arm.spheres for arm in arms])
        d = x[:, pairs[:, 1]] - x[:, pairs[:, 0]]                  # (S, arms, 3)
        L = np.sqrt(np.sum(d * d, axis=-1))
        e = d / L[..., None]
        T = np.zeros(L.shape)
        for k, arm in enumerate(arms):
            if arm.kind == "spring":
                i, j = arm.spheres
                rate = np.sum(e[:, k] * (v[:, j] - v[:, i]), axis=-1)
                T[:, k] = arm.stiffness * (L[:, k] - arm.rest) + arm.damping * rate
        for m in self.muscles:
            c = qpos[:, m.ce_qpos] if m.ce_qpos is not None else act[:, m.ce_act]
            T[:, m.arm] = m.tension(L[:, m.arm], c)
        prescribed = list(self.swimmer.prescribed)
        if prescribed:
            S, N = x.shape[:2]
            B = np.zeros((S, N, 3, len(arms)))                    # force on the spheres per unit tension
            k = np.arange(len(arms))
            B[:, pairs[:, 0], :, k] = np.swapaxes(e, 0, 1)
            B[:, pairs[:, 1], :, k] = -np.swapaxes(e, 0, 1)
            B = B.reshape(S, 3 * N, len(arms))
            rest = -self.fluid_forces(x, v).reshape(S, -1) - np.einsum("sij,sj->si", B, T)
            for bend in self.bends:
                rest = rest - np.array([bend.forces(xs).ravel() for xs in x])
            Bp = B[:, :, prescribed]
            # least squares, sample by sample: (Bp^T Bp) T_p = Bp^T rest
            lhs = np.einsum("sik,sil->skl", Bp, Bp)
            rhs = np.einsum("sik,si->sk", Bp, rest)
            T[:, prescribed] = np.linalg.solve(lhs, rhs[..., None])[..., 0]
        return T

    # -- the runner's protocol -------------------------------------------------------------------
    def apply_python_forces(self, data: mujoco.MjData) -> None:
        """The Python force path's share of a step: the drives into ``ctrl``, each massless
        muscle's CE rate into its integrator actuator's ``ctrl``, and the fluid force beyond the
        joint damping, ``-(R v) + b0 v`` (:func:`mjswim.hydro.drag_forces`), with the bends'
        forces (:meth:`mjswim.swimmers.BendSpec.forces`), into ``qfrc_applied``."""
        t = float(data.time)
        for sig in self.signals:
            data.ctrl[sig.actuator] = sig.value(t)
        x = self.positions(data.qpos)
        if any(m.ce_act is not None for m in self.muscles):
            L = self.arm_lengths(x)
            for m in self.muscles:
                if m.ce_act is not None:
                    data.ctrl[m.actuator] = m.rate(t, L[m.arm], data.act[m.ce_act])
        v = self.velocities(data.qvel)
        f = self.fluid_forces(x, v) + (self.implicit_drag * self.drag)[:, None] * v
        for bend in self.bends:
            f = f + bend.forces(x)
        data.qfrc_applied[:] = 0.0
        dofs, live = self._live_dofs
        data.qfrc_applied[dofs] = f[live]

    def check_state(self, data: mujoco.MjData) -> None:
        """The plugins' per-step checks in Python (the Python force path): raise if the state is
        not admissible."""
        t = float(data.time)
        if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
            self.raise_for(plugin.code("NONFINITE"), t, -1, -1, math.nan)
        v = self.velocities(data.qvel)
        step2 = (v * v).sum(axis=1) * self.timestep**2
        unstable = step2 > self._radii2
        if unstable.any():
            i = int(np.argmax(unstable))
            self.raise_for(plugin.code("UNSTABLE"), t, i, -1, math.sqrt(step2[i]))
        x = self.positions(data.qpos)
        i, j, contact2 = self._pairs
        d = x[j] - x[i]
        r2 = (d * d).sum(axis=1)
        if (r2 <= contact2).any():      # as the plugin: squared distances, no root unless it fails
            k = int(np.argmax(r2 <= contact2))
            self.raise_for(plugin.code("OVERLAP"), t, int(i[k]), int(j[k]), math.sqrt(r2[k]))
        if self.mobility in WALL_MOBILITIES:
            low = np.nonzero(~(x[:, 2] > self.radii))[0]
            if len(low):
                self.raise_for(plugin.code("WALL"), t, int(low[0]), -1, float(x[low[0], 2]))
        L = self.arm_lengths(x)
        for k, m in enumerate(self.muscles):
            c = m.length(data.qpos, data.act)
            if not c > 0:
                self.raise_for(plugin.code("CE_LENGTH"), t, k, -2, c)
            if not L[m.arm] - c > 0:
                self.raise_for(plugin.code("SERIES_LENGTH"), t, k, -2, L[m.arm] - c)

    def raise_for(self, code: int, t: float, i: int, j: int, value: float):
        """Raise the exception for an error record ``(code, t, i, j, value)`` (layout and codes:
        :data:`mjswim.engine.plugin.ERRORS`) in this swimmer's words.  A muscle's index ``i`` is
        the hydro plugin's node (line layout), the Hill actuator (space layout), or, with
        ``j = -2``, the position in :attr:`muscles` (the Python checks)."""
        where = f"at t* = {t:.6g} (period {t / PERIOD:.3f})"
        name = plugin.ERRORS[code].name if code in plugin.ERRORS else "UNKNOWN"
        if name == "NONFINITE":
            raise DivergenceError(f"the state became non-finite {where}: the integration diverged; "
                                  "use a smaller --dt or a larger --stokes-number")
        if name == "UNSTABLE":
            raise DivergenceError(f"sphere {i} moved {value:.3g}, more than its radius, in one step "
                                  f"{where} (dt = {self.timestep:.3g}): the integration is unstable; "
                                  "use a smaller --dt or a larger --stokes-number")
        if name == "OVERLAP":
            raise HydroError(f"spheres {i} and {j} overlap {where} (centres {value:.6g} apart, less "
                             "than the sum of their radii): the mobility relations hold only for "
                             "separated spheres; reduce the forcing amplitude eps, the stroke or "
                             "the radii")
        if name == "WALL":
            raise HydroError(f"sphere {i} touched the wall {where} (centre {value:.6g} above it, "
                             f"radius {self.radii[i]:.6g}): the {self.mobility} mobility holds only "
                             "for spheres in the fluid above the wall z = 0; reduce the forcing "
                             "amplitude eps or the stroke, or start the swimmer higher")
        if name == "INDEFINITE":
            raise HydroError(f"the {self.mobility} mobility matrix is not positive definite {where} "
                             f"(pivot {value:.3g}): the spheres are too close for this mobility "
                             "model; reduce eps, the stroke or the radii, or use --mobility "
                             f"{'rpy-wall' if self.mobility in WALL_MOBILITIES else 'rpy'}")
        if name in ("CE_LENGTH", "SERIES_LENGTH"):
            muscle = self._muscle_of(i, j)
            part = "contractile element" if name == "CE_LENGTH" else "series spring"
            detail = (f"ce_fraction = {self.ce_fraction:g}, CE rest length {muscle.c0:.4g}, series "
                      f"spring {muscle.s0:.4g}") if muscle is not None else f"ce_fraction = {self.ce_fraction}"
            arm = f"arms[{muscle.arm}]" if muscle is not None else f"muscle {i}"
            raise NodeCrossingError(
                f"the {part} of {arm} reached length {value:.6g} <= 0 {where}: the internal node "
                f"left the segment between its spheres. Reduce eps, or move the rest-length split "
                f"({detail}) towards the element that runs out of length")
        raise SimulationError(f"unknown error code {code} {where}")

    def _muscle_of(self, i: int, j: int) -> Muscle | None:
        if j == -2:
            return self.muscles[i] if 0 <= i < len(self.muscles) else None
        nodes = [m for m in self.muscles if m.ce_qpos is not None]
        by_actuator = {m.actuator: m for m in self.muscles if m.ce_act is not None}
        if i in by_actuator:
            return by_actuator[i]
        return nodes[i] if 0 <= i < len(nodes) else None


def start_state(sw: Swimmer, data: mujoco.MjData, orbit=None, start: str = "orbit") -> None:
    """Set ``data`` to the start of a run and check it.

    ``"orbit"``: the overdamped orbit at t* = 0 (``orbit``, an :class:`mjswim.models.orbit.Orbit`
    or anything with ``positions``, ``velocities``, ``lengths``, ``tensions`` sampled from
    t* = 0): sphere centres and velocities, each muscle's CE length from its tension,
    ``c = L - s0 - tau / K``, and a node's CE rate from the CE force balance; so no relaxation
    transient is carried.  ``"rest"``: the file's configuration, every spring at rest and
    nothing moving.
    """
    mujoco.mj_resetData(sw.model, data)
    if start == "orbit":
        if orbit is None:
            raise ParameterError("start='orbit' needs the overdamped orbit to start from")
        x0, v0 = np.asarray(orbit.positions[0]), np.asarray(orbit.velocities[0])
        live = sw.sphere_qpos >= 0
        data.qpos[sw.sphere_qpos[live]] = x0[live]
        data.qvel[sw.sphere_dof[live]] = v0[live]
        for m in sw.muscles:
            L, T = float(orbit.lengths[0, m.arm]), float(orbit.tensions[0, m.arm])
            c = L - m.s0 - T / m.K
            if m.ce_qpos is not None:
                data.qpos[m.ce_qpos] = c
                data.qvel[m.ce_dof] = (T - m.sigma(0.0) - m.kp * (c - m.c0)) / m.B
            else:
                data.act[m.ce_act] = c
    elif start == "rest":
        for m in sw.muscles:
            if m.ce_act is not None:
                data.act[m.ce_act] = m.c0
    else:
        raise ParameterError(f"start={start!r}: choose orbit or rest")
    forward(sw, data)
    sw.check_state(data)


__all__ = ["Swimmer", "Muscle", "Signal", "start_state"]

"""Run the MuJoCo swimmer, check it as it goes, extrapolate to the overdamped limit.

* :func:`run` advances a :class:`~mjswim.multibody.Swimmer` for a number of periods with
  ``mujoco.mj_step(m, d, nstep=k)`` in chunks, the hydrodynamic interaction coming from the
  native mjcb_passive (:mod:`mjswim.native`), or from the pure-Python reference (write
  ``qfrc_applied`` before every ``mj_step``) when no C compiler is available or when asked.
  Every step is checked (natively, or in Python): sphere overlap, loss of definiteness of the
  mobility, a contractile element or a series spring whose length reaches zero, non-finite
  state.  Any of these stops the run with an exception naming the cause; no number is returned.
* :func:`simulate` does two or three runs at Stokes numbers St, St/2, St/4 and extrapolates
  (Richardson, first order in St, then second) to St -> 0, with an error estimate, and compares
  with the reduced model's periodic orbit (:func:`mjswim.reduced.periodic_orbit`).

Units are the paper's dimensionless ones; delta_x is the net displacement of the centroid of the
three spheres over the last period, in body lengths.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from . import hydro, metrics, multibody, native
from .errors import SimulationError
from .forcing import Forcing
from .multibody import Stroke, Swimmer
from .params import ParameterError, Params
from .reduced import rest_length_split

PERIOD = 2.0 * math.pi

# Defaults of the coarsest run: with three levels (St and dt halved together) 20 periods take
# 140 000 steps and agree with the reduced model to ~1e-6 on Table 1 (compare/bench_mujoco.py).
DEFAULT_STOKES_NUMBER = 1e-2
DEFAULT_TIMESTEP = PERIOD / 1000


class NodeCrossingError(SimulationError):
    """A muscle's internal node reached one of its spheres (CE or series spring length <= 0)."""


class DivergenceError(SimulationError):
    """The state became non-finite or MuJoCo reported a bad acceleration."""


def _raise_for(sw: Swimmer, code: int, t: float, arm: int, value: float):
    where = f"at t* = {t:.6g} (period {t / PERIOD:.3f})"
    if code == 1:
        raise DivergenceError(
            f"the state became non-finite {where}: the integration diverged; use a smaller --dt "
            "or a larger --stokes-number")
    if code == 6:
        raise DivergenceError(
            f"a sphere moved more than its radius in one step {where} (velocity {value:.3g}, "
            f"dt = {sw.timestep:.3g}): the integration is unstable; use a smaller --dt or a larger "
            "--stokes-number")
    if code == 2:
        raise hydro.HydroError(
            f"spheres overlap {where}: arm {arm + 1} has length {value:.6g} < 2a = {2 * sw.alpha:.6g}. "
            "The mobility relations hold only for separated spheres; reduce the forcing amplitude "
            "eps or the radius alpha")
    if code == 3:
        raise hydro.HydroError(
            f"the {sw.mobility} mobility matrix is not positive definite {where} (pivot {value:.3g}): "
            "the spheres are too close for this mobility model; use a smaller eps or alpha, or "
            "--mobility rpy")
    if code in (4, 5):
        part = "contractile element" if code == 4 else "series spring"
        raise NodeCrossingError(
            f"the {part} of arm {arm + 1} reached length {value:.6g} <= 0 {where}: the internal "
            f"node left the segment between its spheres. Reduce eps, or move the rest-length "
            f"split (ce_fraction = {sw.ce_fraction:g}, CE rest length {sw.c0[arm]:.4g}, series "
            f"spring {sw.s0[arm]:.4g}) towards the element that runs out of length")
    raise SimulationError(f"unknown error code {code} {where}")


def check_state(sw: Swimmer, data: mujoco.MjData) -> None:
    """Python version of the native per-step checks: raise if the state is not admissible."""
    q, v = data.qpos, data.qvel
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        _raise_for(sw, 1, data.time, -1, math.nan)
    vs = v[list(sw.sphere_dof)]
    for i in range(3):
        if abs(vs[i]) * sw.timestep > sw.alpha:
            _raise_for(sw, 6, data.time, -1, vs[i])
    L = sw.arm_lengths(q)
    for i in range(2):
        if L[i] < 2.0 * sw.alpha:
            _raise_for(sw, 2, data.time, i, L[i])
    for i in range(2):
        if sw.ce_qpos[i] is not None:
            c = q[sw.ce_qpos[i]]
            if not c > 0:
                _raise_for(sw, 4, data.time, i, c)
            if not L[i] - c > 0:
                _raise_for(sw, 5, data.time, i, L[i] - c)


_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                 mujoco.mjtWarning.mjWARN_BADQACC)


def _check_chunk(sw: Swimmer, data: mujoco.MjData) -> None:
    code = int(data.userdata[0])
    if code:
        _raise_for(sw, code, float(data.userdata[1]), int(data.userdata[2]), float(data.userdata[3]))
    if any(data.warning[w].number > 0 for w in _BAD_WARNINGS):
        _raise_for(sw, 1, data.time, -1, math.nan)
    if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
        _raise_for(sw, 1, data.time, -1, math.nan)


# -- initial state -------------------------------------------------------------------------------

def set_state(sw: Swimmer, data: mujoco.MjData, Lambda, tau, t: float = 0.0) -> None:
    """Put the swimmer at arm lengths ``Lambda`` and tensions ``tau`` with overdamped velocities.

    Sphere velocities from the mobility relations, v = M(Lambda) E tau; a muscle's node from
    tau = K (s - s0) and its CE rate from the CE force balance tau = sigma + B c' + k_p (c - c0).
    The centroid is put at 0.
    """
    mujoco.mj_resetData(sw.model, data)
    Lambda = np.asarray(Lambda, float)
    tau = np.asarray(tau, float)
    x1 = -(2.0 * Lambda[0] + Lambda[1]) / 3.0
    x = np.array([x1, x1 + Lambda[0], x1 + Lambda[0] + Lambda[1]])
    v = hydro.mobility_matrix(Lambda[0], Lambda[1], sw.alpha, 1.0, sw.mobility) @ hydro.E @ tau
    data.time = t
    data.qpos[list(sw.sphere_qpos)] = x
    data.qvel[list(sw.sphere_dof)] = v
    if sw.params is not None:
        sigma = sw.eps * sw.forcing.sigma_tilde(t)
        for i in sw.params.muscle_arms:
            K, Js, Jp = sw.params.K[i], sw.params.Js[i], sw.params.Jp[i]
            B = K / Js
            c = Lambda[i] - (sw.s0[i] + tau[i] / K)
            data.qpos[sw.ce_qpos[i]] = c
            data.qvel[sw.ce_dof[i]] = (tau[i] - sigma[i] - Jp * B * (c - sw.c0[i])) / B
    mujoco.mj_forward(sw.model, data)
    data.userdata[:] = 0.0


def set_stroke_state(sw: Swimmer, data: mujoco.MjData, t: float = 0.0) -> None:
    """Prescribed swimmer on its stroke at ``t``: lengths, rates and the force-free velocity."""
    mujoco.mj_resetData(sw.model, data)
    L, Ld = sw.stroke.lengths(t), sw.stroke.rates(t)
    x1 = -(2.0 * L[0] + L[1]) / 3.0
    x = np.array([x1, x1 + L[0], x1 + L[0] + L[1]])
    u = np.array([0.0, Ld[0], Ld[0] + Ld[1]])
    R = hydro.resistance_matrix(L[0], L[1], sw.alpha, 1.0, sw.mobility)
    vc = -np.sum(R @ u) / np.sum(R)
    data.time = t
    data.qpos[list(sw.sphere_qpos)] = x
    data.qvel[list(sw.sphere_dof)] = u + vc
    mujoco.mj_forward(sw.model, data)
    data.userdata[:] = 0.0


def set_rest_state(sw: Swimmer, data: mujoco.MjData) -> None:
    """All springs at rest, nothing moving (the --from-rest start)."""
    mujoco.mj_resetData(sw.model, data)
    mujoco.mj_forward(sw.model, data)


# -- one run -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Run:
    """One MuJoCo run at fixed St and dt.  Samples ``t`` (rescaled time), sphere positions ``x``
    (3, n), arm lengths ``Lambda`` (2, n), tensions ``tau`` (2, n), centroid ``xi`` (n,)."""

    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    Lambda: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    xi: np.ndarray = field(repr=False)
    delta_x: float
    stokes_number: float
    timestep: float
    steps: int
    periods: int
    samples_per_period: int
    native: bool
    start: str
    wall_s: float
    steps_per_second: float

    def last_period(self) -> slice:
        return slice(len(self.t) - self.samples_per_period - 1, len(self.t))


def _chunks(steps_per_period: int, samples: int) -> np.ndarray:
    edges = np.round(np.linspace(0, steps_per_period, samples + 1)).astype(int)
    return np.diff(edges)


def start_state(sw: Swimmer, data: mujoco.MjData, start: str, orbit=None) -> None:
    """Set ``data`` to the start of a run and check it.

    ``"orbit"``: the reduced model's periodic orbit at t = 0 (``orbit``), so that no relaxation
    transient is carried (the prescribed swimmer starts on its stroke); ``"rest"``; ``"stroke"``.
    """
    if start == "orbit":
        if sw.variant == "prescribed":
            set_stroke_state(sw, data)
        else:
            if orbit is None:
                raise ParameterError("start='orbit' needs the reduced model's orbit")
            Lambda, tau = orbit.state_at(0.0)
            set_state(sw, data, Lambda, tau)
    elif start == "stroke":
        set_stroke_state(sw, data)
    elif start == "rest":
        set_rest_state(sw, data)
    else:
        raise ParameterError(f"start={start!r}: choose orbit, rest or stroke")
    check_state(sw, data)


def python_steps(sw: Swimmer, data: mujoco.MjData, steps: int) -> None:
    """The pure-Python reference path: before every ``mj_step`` check the state, set the
    controls and write the interaction force into ``qfrc_applied`` (no callbacks)."""
    for _ in range(int(steps)):
        check_state(sw, data)
        data.ctrl[:] = sw.controls(data.time)
        data.qfrc_applied[:] = multibody.interaction_force(sw, data.qpos, data.qvel)
        mujoco.mj_step(sw.model, data)


def model_choices(params: Params | Stroke, mobility: str, orbit=None, ce_fraction: float | None = None,
                  implicit_drag: float | None = None) -> tuple[float, float]:
    """(ce_fraction, implicit_drag) as every MuJoCo run makes them unless given.

    The rest-length split from the orbit (:func:`mjswim.reduced.rest_length_split`), the implicit share of the
    drag sized over the arm lengths the run will see (:func:`multibody.implicit_drag_factor`).
    """
    if isinstance(params, Stroke):
        lengths = params.lengths(np.linspace(0.0, PERIOD, 65))
    else:
        if orbit is None:
            raise ParameterError("a muscle swimmer's model choices need the reduced model's orbit")
        if ce_fraction is None:
            ce_fraction = rest_length_split(params, orbit)
        lengths = np.concatenate([orbit.Lambda, np.array(params.lambdas)[:, None]], axis=1)
    if ce_fraction is None:
        ce_fraction = multibody.DEFAULT_CE_FRACTION
    if implicit_drag is None:
        implicit_drag = multibody.implicit_drag_factor(params.alpha, mobility, lengths)
    return ce_fraction, implicit_drag


def run(sw: Swimmer, periods: int, *, start: str = "orbit", orbit=None, samples_per_period: int = 100,
        use_native: bool | None = None) -> Run:
    """Advance ``sw`` for ``periods`` periods; record ``samples_per_period`` samples per period.

    ``start``: ``"orbit"`` (the reduced model's periodic orbit at t = 0, given as ``orbit``, so
    that no relaxation transient is carried), ``"rest"``, or for the prescribed swimmer
    ``"stroke"``.  ``use_native``: None = native if it can be built (else warn and fall back to
    Python), True = native or raise, False = the pure-Python reference.
    """
    if int(periods) != periods or periods < 1:
        raise ParameterError(f"periods={periods!r} must be a positive integer")
    periods = int(periods)
    n = sw.steps_per_period
    if abs(n * sw.timestep - PERIOD) > 1e-9 * PERIOD:
        raise ParameterError(f"timestep={sw.timestep!r} does not divide the period 2 pi; use "
                             "timestep_for() to pick one that does")
    samples_per_period = max(1, min(samples_per_period, n))
    if use_native is None:
        use_native = True
        try:
            native.load()
        except (native.NativeUnavailable, OSError) as err:
            native.warn_fallback(str(err).splitlines()[0])
            use_native = False
    m = sw.model
    d = mujoco.MjData(m)
    start_state(sw, d, start, orbit)

    nsamp = periods * samples_per_period + 1
    Q = np.empty((nsamp, m.nq))
    F = np.empty((nsamp, m.nu))
    steps_at = np.empty(nsamp, dtype=np.int64)
    chunks = [int(c) for c in _chunks(n, samples_per_period)]
    # Only copies per chunk; positions and tensions are computed from them afterwards, so the
    # Python work per chunk stays small next to the chunk's mj_step calls.
    Q[0], F[0], steps_at[0] = d.qpos, d.actuator_force, 0
    step = 0
    k = 1
    warns = [d.warning[w] for w in _BAD_WARNINGS]
    wall0 = time.perf_counter()
    if use_native:
        with native.callbacks():
            for _ in range(periods):
                for c in chunks:
                    mujoco.mj_step(m, d, nstep=c)
                    step += c
                    if d.userdata[0] or warns[0].number or warns[1].number or warns[2].number:
                        _check_chunk(sw, d)
                    Q[k], F[k], steps_at[k] = d.qpos, d.actuator_force, step
                    k += 1
    else:
        for _ in range(periods):
            for c in chunks:
                python_steps(sw, d, c)
                step += c
                _check_chunk(sw, d)
                Q[k], F[k], steps_at[k] = d.qpos, d.actuator_force, step
                k += 1
    wall = time.perf_counter() - wall0
    _check_chunk(sw, d)
    t = steps_at * sw.timestep
    X = Q[:, list(sw.sphere_qpos)].T
    tau = sw.tensions_of(Q.T, F.T)
    xi = X.mean(axis=0)
    Lam = np.array([X[1] - X[0], X[2] - X[1]])
    last = slice(nsamp - samples_per_period - 1, nsamp)
    dx = float(xi[-1] - xi[last.start])
    return Run(t=t, x=X, Lambda=Lam, tau=tau, xi=xi, delta_x=dx, stokes_number=sw.stokes_number,
               timestep=sw.timestep, steps=step, periods=periods,
               samples_per_period=samples_per_period, native=bool(use_native), start=start,
               wall_s=wall, steps_per_second=step / wall if wall > 0 else math.inf)


def bare_steps_per_second(sw: Swimmer, steps: int) -> float:
    """Rate of plain ``mj_step`` on the same compiled model, no callbacks, no checks."""
    d = mujoco.MjData(sw.model)
    mujoco.mj_forward(sw.model, d)
    t0 = time.perf_counter()
    mujoco.mj_step(sw.model, d, nstep=int(steps))
    wall = time.perf_counter() - t0
    return steps / wall if wall > 0 else math.inf


def timestep_for(dt: float) -> float:
    """The largest timestep <= ``dt`` that divides the period 2 pi."""
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt={dt!r} must be positive")
    return PERIOD / math.ceil(PERIOD / dt - 1e-9)


# -- extrapolation to St -> 0 and comparison with the reduced model -------------------------------

EXTRAPOLATIONS = ("joint", "st", "none")


def richardson(values) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Extrapolate values at h, h/2, h/4 (first order in h, then second) to h -> 0.

    Returns ``(value, error estimate, observed order)``.  Two levels: ``2 D1 - D0``, error
    estimate the size of that correction, no order.  Three levels: the second-order
    extrapolation, error estimate its difference from the finer first-order one, observed order
    ``log2 |D0 - D1| / |D1 - D2|`` (of scalars only).
    """
    D = [np.asarray(v, float) for v in values]
    if len(D) == 1:
        return D[0], np.full_like(D[0], np.nan), None
    r1 = [2.0 * D[k + 1] - D[k] for k in range(len(D) - 1)]
    if len(D) == 2:
        return r1[0], np.abs(r1[0] - D[1]), None
    if len(D) != 3:
        raise ParameterError("richardson takes one, two or three levels")
    r2 = (4.0 * r1[1] - r1[0]) / 3.0
    order = None
    if D[0].ndim == 0:
        num, den = abs(float(D[0] - D[1])), abs(float(D[1] - D[2]))
        order = math.log2(num / den) if num > 0 and den > 0 else None
    return r2, np.abs(r2 - r1[1]), order


@dataclass(frozen=True)
class Level:
    """One run of an extrapolation: its St, dt, steps and delta_x."""

    stokes_number: float
    timestep: float
    steps: int
    delta_x: float


@dataclass(frozen=True)
class Result:
    """A MuJoCo result with everything that produced it.

    ``delta_x``: net centroid displacement over the last period (body lengths), extrapolated to
    St -> 0 unless ``extrapolation == "none"``; ``delta_x_raw``: the run at the requested St and
    dt; ``delta_x_error``: the extrapolation's error estimate.  ``loop_error`` (body lengths)
    and ``tension_error`` (in units of max |tau| of the reference) are max differences over the
    last period from the reduced model's orbit with the same mobility (the prescribed stroke for
    the prescribed swimmer); ``*_raw`` the same for the run at the requested St and dt.
    ``reference_delta_x``: the reduced model's exact mean (``orb.delta_x_oseen``), or for the
    prescribed swimmer the quadrature of the exact mean velocity along the stroke; ``V0_delta_x``
    the Golestanian-Ajdari leading order (prescribed only).
    """

    variant: str
    mobility: str
    eps: float
    periods: int
    extrapolation: str
    integrator: str
    implicit_drag: float
    stokes_number: float
    timestep: float
    steps: int
    delta_x: float
    delta_x_raw: float
    delta_x_error: float
    observed_order: float | None
    loop_error: float
    loop_error_raw: float
    tension_error: float | None
    tension_error_raw: float | None
    reference_delta_x: float
    V0_delta_x: float | None
    steps_per_second: float
    bare_steps_per_second: float
    native: bool
    start: str
    levels: tuple[Level, ...]
    params: Params | None = field(repr=False)
    forcing: Forcing | None = field(repr=False)
    stroke: Stroke | None = field(repr=False)
    t: np.ndarray = field(repr=False)
    Lambda: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    xi: np.ndarray = field(repr=False)

    samples_per_period: int = 100

    def last_period(self) -> slice:
        """The samples of the last period (endpoints included)."""
        return slice(len(self.t) - self.samples_per_period - 1, len(self.t))

    @property
    def work(self) -> float | None:
        """W of the active elements over the last period (eq. power, units mu omega l^3), from the
        extrapolated samples; None for the prescribed stroke (no active elements)."""
        if self.params is None:
            return None
        sl = self.last_period()
        t = self.t[sl]
        K = [self.params.K[i] if i in self.params.muscle_arms else None for i in range(2)]
        return metrics.work_from_samples(t, metrics.sigma_dot(self.forcing, self.eps, t),
                                         self.tau[:, sl], self.Lambda[:, sl], K)

    @property
    def relative_error(self) -> float:
        """(delta_x - reference) / |reference|."""
        ref = self.reference_delta_x
        return (self.delta_x - ref) / abs(ref) if ref != 0 else math.nan


def stroke_reference(stroke: Stroke, mobility: str, n: int = 4096) -> float:
    """Exact net displacement per period of the prescribed stroke under ``mobility``.

    ``x' = c(L) . L'`` with ``c = w G^-1`` (:func:`hydro.mean_velocity_one_form`), integrated by
    the trapezoidal rule on the periodic integrand (spectrally accurate).
    """
    t = np.linspace(0.0, PERIOD, n, endpoint=False)
    L, Ld = stroke.lengths(t), stroke.rates(t)
    vals = [hydro.mean_velocity_one_form(L[0, k], L[1, k], stroke.alpha, 1.0, mobility) @ Ld[:, k]
            for k in range(n)]
    return float(np.sum(vals) * PERIOD / n)


def simulate(params: Params | Stroke, forcing: Forcing | None = None, eps: float = 0.0, *,
             periods: int = 20, mobility: str = "oseen", stokes_number: float | None = None,
             timestep: float | None = None, extrapolation: str = "joint", levels: int = 3,
             start: str = "orbit", ce_fraction: float | None = None,
             integrator: str | None = None, use_native: bool | None = None,
             samples_per_period: int = 100, orbit=None, implicit_drag: float | None = None) -> Result:
    """Run the MuJoCo swimmer at ``levels`` Stokes numbers and extrapolate to St -> 0.

    ``extrapolation``: ``"joint"`` halves St and dt together (the leading errors are first order
    in both, so one Richardson step removes both; this is the default), ``"st"`` halves St at
    fixed dt (converges to the overdamped limit of the fixed-dt scheme), ``"none"`` one run.
    The reduced model's orbit (same mobility) gives the start (``start="orbit"``) and the
    reference, and the arm lengths over which :func:`multibody.implicit_drag_factor` sizes the
    implicit part of the drag (unless ``implicit_drag`` is given).  ``ce_fraction``: None picks
    a split that keeps every element positive on the orbit (:func:`mjswim.reduced.rest_length_split`).
    """
    stokes_number = DEFAULT_STOKES_NUMBER if stokes_number is None else stokes_number
    timestep = DEFAULT_TIMESTEP if timestep is None else timestep
    if extrapolation not in EXTRAPOLATIONS:
        raise ParameterError(f"extrapolation={extrapolation!r}: choose one of {', '.join(EXTRAPOLATIONS)}")
    if extrapolation == "none":
        levels = 1
    if levels not in (1, 2, 3) or (extrapolation != "none" and levels == 1):
        raise ParameterError(f"levels={levels!r}: extrapolation uses 2 or 3 runs")
    hydro.check_mobility(mobility)
    dt0 = timestep_for(timestep)
    prescribed = isinstance(params, Stroke)
    if prescribed:
        if start == "orbit":
            start = "stroke"
        ref = stroke_reference(params, mobility)
    else:
        if orbit is None:
            from .reduced import periodic_orbit
            orbit = periodic_orbit(params, forcing, eps, mobility)
        ref = orbit.delta_x_oseen
    ce_fraction, implicit_drag = model_choices(params, mobility, orbit, ce_fraction, implicit_drag)

    runs, sws = [], []
    for k in range(levels):
        St = stokes_number / 2**k
        dt = dt0 / 2**k if extrapolation == "joint" else dt0
        sw = multibody.build(params, forcing, eps, mobility=mobility, stokes_number=St, timestep=dt,
                             ce_fraction=ce_fraction, integrator=integrator,
                             implicit_drag=implicit_drag)
        runs.append(run(sw, periods, start=start, orbit=orbit,
                        samples_per_period=samples_per_period, use_native=use_native))
        sws.append(sw)
    dx, dx_err, order = richardson([r.delta_x for r in runs])
    Lam, _, _ = richardson([r.Lambda for r in runs])
    tau, _, _ = richardson([r.tau for r in runs])
    xi, _, _ = richardson([r.xi for r in runs])
    r0 = runs[0]
    last = r0.last_period()
    tl = r0.t[last]
    if prescribed:
        L_ref = params.lengths(tl)
        tau_ref = None
    else:
        states = [orbit.state_at(tt) for tt in tl]
        L_ref = np.array([s[0] for s in states]).T
        tau_ref = np.array([s[1] for s in states]).T

    def loop_err(L):
        return float(np.max(np.abs(L[:, last] - L_ref)))

    def tension_err(T):
        if tau_ref is None:
            return None
        scale = float(np.max(np.abs(tau_ref)))
        return float(np.max(np.abs(T[:, last] - tau_ref))) / scale

    steps = sum(r.steps for r in runs)
    wall = sum(r.wall_s for r in runs)
    bare = bare_steps_per_second(sws[-1], min(runs[-1].steps, 200_000))
    return Result(
        variant=sws[0].variant, mobility=mobility, eps=float(eps), periods=int(periods),
        extrapolation=extrapolation if levels > 1 else "none", integrator=sws[0].integrator,
        implicit_drag=float(implicit_drag),
        stokes_number=float(stokes_number),
        timestep=dt0, steps=steps, delta_x=float(dx), delta_x_raw=r0.delta_x,
        delta_x_error=float(dx_err), observed_order=order, loop_error=loop_err(Lam),
        loop_error_raw=loop_err(r0.Lambda), tension_error=tension_err(tau),
        tension_error_raw=tension_err(r0.tau), reference_delta_x=float(ref),
        V0_delta_x=params.golestanian_ajdari() if prescribed else None,
        steps_per_second=steps / wall if wall > 0 else math.inf, bare_steps_per_second=bare,
        native=all(r.native for r in runs), start=start,
        levels=tuple(Level(r.stokes_number, r.timestep, r.steps, r.delta_x) for r in runs),
        params=None if prescribed else params, forcing=forcing, stroke=params if prescribed else None,
        t=r0.t, Lambda=Lam, tau=tau, xi=xi, samples_per_period=r0.samples_per_period)

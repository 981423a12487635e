"""Run the MuJoCo swimmer and extrapolate to the overdamped limit.

* :func:`run` advances a :class:`~mjswim.engine.multibody.Swimmer` for a number of periods through the
  one stepping loop (:func:`mjswim.engine.runner.run`), recording samples; the engine plugins (or, on
  the Python force path, the same force and checks in Python) stop it with an exception naming
  the cause if the state leaves where the numbers mean anything.
* :func:`simulate` does two or three runs at Stokes numbers St, St/2, St/4 (and time steps
  halved with them) and extrapolates (Richardson, :func:`richardson`) to St, dt -> 0, with an
  error estimate.  It starts on the reduced model's periodic orbit; the comparison with that
  orbit is the cross-check's (:func:`mjswim.studies.crosscheck.agreement`).

Units are the paper's dimensionless ones; delta_x is the net displacement of the centroid of the
three spheres over the last period, in body lengths.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from . import hydro, metrics
from .engine import multibody, runner
from .errors import DivergenceError, NodeCrossingError, SimulationError  # noqa: F401  (re-exported)
from .forcing import Forcing
from .engine.multibody import Stroke, Swimmer
from .params import ParameterError, Params
from .models.reduced import rest_length_split
from .settings import PERIOD, RunSettings

DEFAULTS = RunSettings()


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
    runner.forward(sw, data)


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
    runner.forward(sw, data)


def set_rest_state(sw: Swimmer, data: mujoco.MjData) -> None:
    """All springs at rest, nothing moving (the --from-rest start)."""
    mujoco.mj_resetData(sw.model, data)
    runner.forward(sw, data)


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
    force_path: str
    start: str
    wall_s: float
    steps_per_second: float

    def last_period(self) -> slice:
        return slice(len(self.t) - self.samples_per_period - 1, len(self.t))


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
    sw.check_state(data)


def model_choices(params: Params | Stroke, mobility: str, orbit=None, ce_fraction: float | None = None,
                  implicit_drag: float | None = None) -> tuple[float, float]:
    """(ce_fraction, implicit_drag) as every MuJoCo run makes them unless given.

    The rest-length split from the orbit (:func:`mjswim.models.reduced.rest_length_split`), the implicit share of the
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
        hooks=(), coarse: int | None = None) -> Run:
    """Advance ``sw`` for ``periods`` periods; record ``samples_per_period`` samples per period.

    ``start``: ``"orbit"`` (the reduced model's periodic orbit at t = 0, given as ``orbit``, so
    that no relaxation transient is carried), ``"rest"``, or for the prescribed swimmer
    ``"stroke"``.  ``hooks``: more :class:`mjswim.engine.runner.Hook` objects (progress, frames).
    ``coarse``: steps per period of the coarsest level, whose sample times every level takes
    (:func:`mjswim.engine.runner.chunks`).
    """
    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise ParameterError(f"periods={periods!r} must be a positive integer")
    periods = int(periods)
    n = sw.steps_per_period
    if abs(n * sw.timestep - PERIOD) > 1e-9 * PERIOD:
        raise ParameterError(f"timestep={sw.timestep!r} does not divide the period 2 pi; use "
                             "timestep_for() to pick one that does")
    samples_per_period = max(1, min(int(samples_per_period), coarse or n))
    d = mujoco.MjData(sw.model)
    start_state(sw, d, start, orbit)
    rec = runner.Recorder()
    wall0 = time.perf_counter()
    steps = runner.run(sw, d, runner.chunks(n, samples_per_period, periods, coarse), [rec, *hooks])
    wall = time.perf_counter() - wall0
    t = rec.steps * sw.timestep
    X = rec.qpos[:, list(sw.sphere_qpos)].T
    tau = sw.tensions_of(rec.qpos.T, rec.actuator_force.T)
    xi = X.mean(axis=0)
    Lam = np.array([X[1] - X[0], X[2] - X[1]])
    nsamp = len(t)
    last = slice(nsamp - samples_per_period - 1, nsamp)
    dx = float(xi[-1] - xi[last.start])
    return Run(t=t, x=X, Lambda=Lam, tau=tau, xi=xi, delta_x=dx, stokes_number=sw.stokes_number,
               timestep=sw.timestep, steps=steps, periods=periods,
               samples_per_period=samples_per_period, force_path=sw.force_path, start=start,
               wall_s=wall, steps_per_second=steps / wall if wall > 0 else math.inf)


def bare_steps_per_second(sw: Swimmer, steps: int, repeats: int = 3) -> float:
    """Rate of plain ``mj_step`` on the same compiled model: the plugins run, no hooks.

    The best of ``repeats`` runs of ``steps`` steps (a run of a few hundredths of a second
    is easily slowed by anything else on the machine)."""
    d = mujoco.MjData(sw.model)
    best = math.inf
    for _ in range(repeats):
        mujoco.mj_resetData(sw.model, d)
        mujoco.mj_forward(sw.model, d)
        t0 = time.perf_counter()
        mujoco.mj_step(sw.model, d, nstep=int(steps))
        best = min(best, time.perf_counter() - t0)
    return steps / best if best > 0 else math.inf


def timestep_for(dt: float) -> float:
    """The largest timestep <= ``dt`` that divides the period 2 pi."""
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt={dt!r} must be positive")
    return PERIOD / math.ceil(PERIOD / dt - 1e-9)


# -- extrapolation to St -> 0 ---------------------------------------------------------------------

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
    St -> 0 unless ``settings.extrapolation == "none"``; ``delta_x_raw``: the run at the
    requested St and dt; ``delta_x_error``: the extrapolation's error estimate;
    ``observed_order``: of the three-level extrapolation.  ``t``, ``Lambda``, ``tau``, ``xi``:
    the extrapolated samples; ``runs``: each run's own.  ``settings``: the settings as used (the
    rest-length split and implicit drag filled in), ``orbit``: the reduced model's periodic orbit
    the runs started from (None for the prescribed stroke).
    """

    variant: str
    eps: float
    settings: RunSettings
    integrator: str
    timestep: float
    steps: int
    delta_x: float
    delta_x_raw: float
    delta_x_error: float
    observed_order: float | None
    steps_per_second: float
    force_path: str
    levels: tuple[Level, ...]
    params: Params | None = field(repr=False)
    forcing: Forcing | None = field(repr=False)
    stroke: Stroke | None = field(repr=False)
    orbit: object = field(repr=False)
    runs: tuple[Run, ...] = field(repr=False)
    t: np.ndarray = field(repr=False)
    Lambda: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    xi: np.ndarray = field(repr=False)
    samples_per_period: int = 100
    finest: Swimmer | None = field(default=None, repr=False, compare=False)

    # The settings' fields a report quotes, under the names results have always had.
    @property
    def mobility(self) -> str:
        return self.settings.mobility

    @property
    def periods(self) -> int:
        return self.settings.periods

    @property
    def stokes_number(self) -> float:
        return self.settings.stokes_number

    @property
    def extrapolation(self) -> str:
        return self.settings.extrapolation

    @property
    def implicit_drag(self) -> float:
        return self.settings.implicit_drag

    @property
    def start(self) -> str:
        return self.settings.start

    def last_period(self) -> slice:
        """The samples of the last period (endpoints included)."""
        return slice(len(self.t) - self.samples_per_period - 1, len(self.t))

    @functools.cached_property
    def bare_steps_per_second(self) -> float:
        """Rate of plain ``mj_step`` (best of 3 x 20 000 steps, no hooks) on the finest run's
        model, measured when first asked (a report quotes it once; a study of many results need
        not pay it)."""
        return bare_steps_per_second(self.finest, 20_000)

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


def swimmer(params: Params | Stroke, forcing: Forcing | None = None, eps: float = 0.0, *,
            settings: RunSettings | None = None, orbit=None, level: int = 0,
            **overrides) -> tuple[Swimmer, object, RunSettings]:
    """The MuJoCo swimmer of one run as every run is made: ``(swimmer, orbit, settings)``.

    The reduced model's orbit (computed unless given; None for the prescribed stroke), the
    rest-length split and the implicit share of the drag sized over it
    (:func:`model_choices`), the force path resolved; ``level`` k has St / 2^k and, for the
    joint extrapolation, dt / 2^k.  The settings come back with those choices filled in, so a
    result can say how it was obtained.  :func:`simulate` and the video both build here.
    """
    settings = (settings or DEFAULTS).replace(**overrides)
    prescribed = isinstance(params, Stroke)
    if prescribed:
        orbit = None
    elif orbit is None:
        from .models.reduced import periodic_orbit
        orbit = periodic_orbit(params, forcing, eps, settings.mobility)
    ce_fraction, implicit_drag = model_choices(params, settings.mobility, orbit,
                                               settings.ce_fraction, settings.implicit_drag)
    start = "stroke" if prescribed and settings.start == "orbit" else settings.start
    settings = settings.replace(ce_fraction=None if prescribed else ce_fraction,
                                implicit_drag=implicit_drag, start=start,
                                force_path=multibody.resolve_force_path(settings.force_path))
    dt = timestep_for(settings.timestep)
    sw = multibody.build(params, forcing, eps, mobility=settings.mobility,
                         stokes_number=settings.stokes_number / 2**level,
                         timestep=dt / 2**level if settings.extrapolation == "joint" else dt,
                         ce_fraction=ce_fraction, integrator=settings.integrator,
                         implicit_drag=implicit_drag, force_path=settings.force_path)
    return sw, orbit, settings


def simulate(params: Params | Stroke, forcing: Forcing | None = None, eps: float = 0.0, *,
             settings: RunSettings | None = None, orbit=None, **overrides) -> Result:
    """Run the MuJoCo swimmer at ``settings.levels`` Stokes numbers and extrapolate to St -> 0.

    ``settings``: a :class:`~mjswim.settings.RunSettings` (default: its defaults); keyword
    ``overrides`` replace its fields (``periods=``, ``stokes_number=``, ``timestep=``,
    ``mobility=``, ...; None keeps the default).  Extrapolation ``"joint"`` halves St and dt
    together (the leading errors are first order in both, so one Richardson step removes both;
    the default), ``"st"`` halves St at fixed dt (the overdamped limit of the fixed-dt scheme),
    ``"none"`` one run.  The reduced model's orbit (same mobility; computed unless ``orbit`` is
    given) gives the start (``start="orbit"``) and the arm lengths over which
    :func:`multibody.implicit_drag_factor` sizes the implicit part of the drag and
    :func:`mjswim.models.reduced.rest_length_split` the rest-length split (unless set).
    """
    settings = (settings or DEFAULTS).replace(**overrides)
    prescribed = isinstance(params, Stroke)
    if not prescribed and not (math.isfinite(eps) and eps > 0):
        raise ParameterError(f"eps={eps!r}: the MuJoCo swimmer needs an active tension eps > 0 "
                             "(at eps = 0 nothing moves and the relative errors are undefined)")
    first, orbit, settings = swimmer(params, forcing, eps, settings=settings, orbit=orbit)
    sws = [first] + [swimmer(params, forcing, eps, settings=settings, orbit=orbit, level=k)[0]
                     for k in range(1, settings.levels)]
    runs = [run(sw, settings.periods, start=settings.start, orbit=orbit,
                samples_per_period=settings.samples_per_period, coarse=first.steps_per_period)
            for sw in sws]
    dx, dx_err, order = richardson([r.delta_x for r in runs])
    Lam, _, _ = richardson([r.Lambda for r in runs])
    tau, _, _ = richardson([r.tau for r in runs])
    xi, _, _ = richardson([r.xi for r in runs])
    steps = sum(r.steps for r in runs)
    wall = sum(r.wall_s for r in runs)
    r0 = runs[0]
    return Result(
        variant=sws[0].variant, eps=float(eps), settings=settings, integrator=sws[0].integrator,
        timestep=sws[0].timestep, steps=steps, delta_x=float(dx), delta_x_raw=r0.delta_x,
        delta_x_error=float(dx_err), observed_order=order,
        steps_per_second=steps / wall if wall > 0 else math.inf,
        force_path=sws[0].force_path,
        levels=tuple(Level(r.stokes_number, r.timestep, r.steps, r.delta_x) for r in runs),
        params=None if prescribed else params, forcing=forcing, stroke=params if prescribed else None,
        orbit=orbit, runs=tuple(runs), t=r0.t, Lambda=Lam, tau=tau, xi=xi,
        samples_per_period=r0.samples_per_period, finest=sws[-1])

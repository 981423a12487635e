"""The MuJoCo route: run any swimmer's multibody model and extrapolate to the overdamped limit.

* :func:`swimmer_model` makes the model of one run as every run is made: the overdamped orbit
  it starts from (computed unless given), the rest-length split and the implicit share of the
  drag sized over that orbit, the force path resolved (:mod:`mjswim.engine.builder`).
* :func:`run` advances it for a number of periods through the one stepping loop
  (:func:`mjswim.engine.runner.run`), recording samples; the engine plugins (or, on the Python
  force path, the same force and checks in Python) stop it with an exception naming the cause
  if the state leaves where the numbers mean anything.
* :func:`simulate` does two or three runs at Stokes numbers St, St/2, St/4 (and time steps
  halved with them) and extrapolates (Richardson, :func:`richardson`) to St, dt -> 0, with an
  error estimate.  Its comparison with the overdamped orbit is :func:`mjswim.agreement.agreement`.

The motion per period is measured as :meth:`mjswim.models.beads.BeadModel.period_motion`
measures the overdamped one: the centroid's displacement and the rotation of the best rigid
fit over the last period, in the swimmer's frame at its start; ``delta_x`` is the displacement
along x of a swimmer that lies on the x axis in free space (the paper's swimmers).  Units are
the package's dimensionless ones (body lengths per period; W in mu omega l^3).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .engine import builder, runner
from .engine.swimmer import Swimmer, start_state
from .errors import DivergenceError, NodeCrossingError, ParameterError, SimulationError  # noqa: F401  (re-exported)
from .forcing import fourier
from .models.orbit import PaperNames
from .settings import PERIOD, RunSettings
from .swimmers import SwimmerSpec

DEFAULTS = RunSettings()
#: Seconds of one timed run of bare ``mj_step`` behind :attr:`Result.bare_steps_per_second`.
BARE_SECONDS = 0.25


def timestep_for(dt: float) -> float:
    """The largest timestep <= ``dt`` that divides the period 2 pi."""
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt={dt!r} must be positive")
    return PERIOD / math.ceil(PERIOD / dt - 1e-9)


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


def work(spec: SwimmerSpec, eps: float, t: np.ndarray, lengths: np.ndarray,
         tensions: np.ndarray) -> float:
    """W of the active elements over one period from samples ``t`` (S,) spanning it, endpoints
    included, arm ``lengths`` and ``tensions`` (S, arms) (eq. power): a muscle delivers
    ``int sigma (tau'/K - L') dt = -int sigma' (tau/K - L) dt`` (by parts; the boundary term
    vanishes on a periodic orbit, sigma' exact), a prescribed arm ``-int T L' dt`` with its exact
    rate L'; the trapezoidal rule on these periodic integrands is spectrally accurate."""
    total = 0.0
    for k, arm in enumerate(spec.arms):
        if arm.kind == "muscle":
            dsigma = eps * fourier(t, arm.forcing, derivative=1)
            total -= float(np.trapezoid(dsigma * (tensions[:, k] / arm.K - lengths[:, k]), t))
        elif arm.kind == "prescribed":
            total -= float(np.trapezoid(tensions[:, k] * arm.rate(t), t))
    return total


def _period_motion(spec: SwimmerSpec, eps: float, first, last) -> tuple[np.ndarray, np.ndarray]:
    from .models.beads import BeadModel

    return BeadModel(spec, eps if spec.muscles else None).period_motion(first, last)


# -- one run ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Run:
    """One MuJoCo run at fixed St and dt: samples ``t`` (S,), sphere ``positions`` (S, N, 3),
    arm ``lengths`` and ``tensions`` (S, arms); ``displacement``, ``rotation`` over the last
    period (the swimmer's frame at its start)."""

    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    displacement: np.ndarray
    rotation: np.ndarray
    stokes_number: float
    timestep: float
    steps: int
    periods: int
    samples_per_period: int
    force_path: str
    start: str
    wall_s: float
    collinear_x: bool = False

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else math.inf

    @property
    def delta_x(self) -> float | None:
        return float(self.displacement[0]) if self.collinear_x else None

    def last_period(self) -> slice:
        return slice(len(self.t) - self.samples_per_period - 1, len(self.t))


def run(sw: Swimmer, periods: int, orbit=None, *, start: str = "orbit",
        samples_per_period: int = 100, hooks=(), coarse: int | None = None) -> Run:
    """Advance ``sw`` for ``periods`` periods from ``start`` (``"orbit"``: the overdamped
    ``orbit`` at t* = 0; ``"rest"``: the file's configuration at rest), with
    ``samples_per_period`` samples a period (:func:`mjswim.engine.runner.chunks`; ``coarse``:
    the steps per period of the coarsest level of an extrapolation, whose sample times every
    level takes).  ``hooks``: more :class:`mjswim.engine.runner.Hook` objects (progress,
    frames)."""
    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise ParameterError(f"periods={periods!r} must be a positive integer")
    periods = int(periods)
    n = sw.steps_per_period
    if abs(n * sw.timestep - PERIOD) > 1e-9 * PERIOD:
        raise ParameterError(f"timestep={sw.timestep!r} does not divide the period 2 pi; use "
                             "timestep_for() to pick one that does")
    samples_per_period = max(1, min(int(samples_per_period), coarse or n))
    data = mujoco.MjData(sw.model)
    start_state(sw, data, orbit, start)
    rec = runner.Recorder()
    wall0 = time.perf_counter()
    steps = runner.run(sw, data, runner.chunks(n, samples_per_period, periods, coarse), [rec, *hooks])
    wall = time.perf_counter() - wall0
    X = sw.positions(rec.qpos)
    T = sw.tensions_many(rec.qpos, rec.qvel, rec.act)
    disp, rot = _period_motion(sw.swimmer, sw.eps, X[-samples_per_period - 1], X[-1])
    return Run(t=rec.steps * sw.timestep, positions=X, lengths=sw.arm_lengths(X), tensions=T,
               displacement=disp, rotation=rot, stokes_number=sw.stokes_number,
               timestep=sw.timestep, steps=steps, periods=periods,
               samples_per_period=samples_per_period, force_path=sw.force_path, start=start,
               wall_s=wall, collinear_x=sw.swimmer.collinear_x)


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


# -- the model of a run ------------------------------------------------------------------------

def prepared(spec: SwimmerSpec, eps: float | None, settings: RunSettings | None,
             overrides: dict) -> tuple[SwimmerSpec, float | None, RunSettings]:
    """``(spec, eps, settings)`` as every MuJoCo run takes them, checked before any work: the
    ``overrides`` applied to the settings, the mobility they name (else the file's) given to
    the spec, ``eps`` checked (> 0 where the swimmer has muscles; None where it has none)."""
    settings = (settings or DEFAULTS).replace(**overrides)
    spec = spec.with_mobility(overrides.get("mobility") or spec.mobility)
    settings = settings.replace(mobility=spec.mobility)
    if spec.muscles and not (eps is not None and math.isfinite(eps) and eps > 0):
        raise ParameterError(f"eps={eps!r}: a swimmer with muscle arms needs an active tension "
                             "eps > 0 (--eps; at eps = 0 nothing moves and the relative errors "
                             "are undefined)")
    return spec, (float(eps) if spec.muscles else None), settings


def level_swimmers(spec: SwimmerSpec, eps: float | None, *, settings: RunSettings, orbit,
                   **overrides) -> tuple[list[Swimmer], object, RunSettings]:
    """The swimmers of every level of an extrapolation (:func:`swimmer_model` at levels 0 to
    ``settings.levels - 1``, all sized on the first's orbit and settings)."""
    first, orbit, settings = swimmer_model(spec, eps, settings=settings, orbit=orbit, **overrides)
    return ([first] + [swimmer_model(spec, eps, settings=settings, orbit=orbit, level=k)[0]
                       for k in range(1, settings.levels)], orbit, settings)


def swimmer_model(spec: SwimmerSpec, eps: float | None = None, *, settings: RunSettings | None = None,
                  orbit=None, level: int = 0, **overrides) -> tuple[Swimmer, object, RunSettings]:
    """The MuJoCo swimmer of one run as every run is made: ``(swimmer, orbit, settings)``.

    The mobility is the file's unless the settings name one (``mobility=`` in ``overrides``);
    ``orbit``: the overdamped orbit to start from and size the model on (the general bead
    model's, :func:`mjswim.models.beads.periodic_orbit`, unless given: the cross-check gives
    the paper's reduced model's); the rest-length split
    (:func:`mjswim.models.orbit.rest_length_split`) and the
    implicit share of the drag (:func:`mjswim.engine.builder.implicit_drag_factor`) are sized
    over it unless set, the force path resolved; ``level`` k has St / 2^k and, for the joint
    extrapolation, dt / 2^k.  The settings come back with those choices filled in, so a result
    can say how it was obtained.
    """
    spec, eps, settings = prepared(spec, eps, settings, overrides)
    if orbit is None:
        from .models.beads import periodic_orbit

        orbit = periodic_orbit(spec, eps)
    ce = settings.ce_fraction
    if ce is None and spec.muscles:
        from .models.orbit import rest_length_split

        ce = rest_length_split(spec, orbit)
    kappa = settings.implicit_drag
    if kappa is None:
        kappa = builder.implicit_drag_factor(spec.radii, spec.mobility,
                                             np.concatenate([orbit.positions, [spec.positions]]))
    settings = settings.replace(ce_fraction=ce, implicit_drag=kappa,
                                force_path=builder.resolve_force_path(settings.force_path))
    dt = timestep_for(settings.timestep)
    sw = builder.build(spec, eps, stokes_number=settings.stokes_number / 2**level,
                       timestep=dt / 2**level if settings.extrapolation == "joint" else dt,
                       ce_fraction=ce, integrator=settings.integrator, implicit_drag=kappa,
                       force_path=settings.force_path, layout=settings.layout)
    return sw, orbit, settings


# -- the extrapolated result ---------------------------------------------------------------------

@dataclass(frozen=True)
class Level:
    """One run of an extrapolation: its St, dt, steps, and motion over the last period."""

    stokes_number: float
    timestep: float
    steps: int
    displacement: np.ndarray
    rotation: np.ndarray
    delta_x: float | None

    def as_dict(self) -> dict:
        return {"stokes_number": self.stokes_number, "timestep": self.timestep, "steps": self.steps,
                "displacement": self.displacement.tolist(), "rotation": self.rotation.tolist(),
                "delta_x": self.delta_x}


@dataclass(frozen=True)
class Result(PaperNames):
    """The MuJoCo route on a swimmer, with everything that produced it.

    ``displacement`` and ``rotation`` (3,) over the last period extrapolated to St, dt -> 0
    (unless ``settings.extrapolation == "none"``); ``*_raw``: the coarsest run (the requested St
    and dt); ``*_error``: the extrapolation's estimate (max over the components);
    ``observed_order``: of the three-level extrapolation of the displacement's largest
    component.  ``delta_x``: the displacement along x where the swimmer lies on the x axis in
    free space (None otherwise).  ``work``: W of the active elements over the last period, from
    the extrapolated lengths and tensions (:func:`work`); ``work_raw``: the coarsest run's.  ``t``, ``positions`` (S, N, 3),
    ``lengths``, ``tensions`` (S, arms): the samples, every level's at the same times,
    extrapolated as the displacement is; ``runs``: each run's own.  ``settings``: as used (the
    rest-length split and implicit drag filled in); ``orbit``: the overdamped orbit the runs
    started from.
    """

    spec: SwimmerSpec = field(repr=False)
    eps: float | None
    settings: RunSettings
    integrator: str
    layout: str
    timestep: float
    steps: int
    displacement: np.ndarray
    rotation: np.ndarray
    displacement_raw: np.ndarray
    rotation_raw: np.ndarray
    displacement_error: float
    rotation_error: float
    observed_order: float | None
    work: float | None
    work_raw: float | None
    force_path: str
    levels: tuple[Level, ...]
    orbit: object = field(repr=False)
    runs: tuple[Run, ...] = field(repr=False)
    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    samples_per_period: int = 100
    finest: Swimmer | None = field(default=None, repr=False, compare=False)

    # -- per period (distance, angle: PaperNames) ---------------------------------------------
    @property
    def delta_x(self) -> float | None:
        return float(self.displacement[0]) if self.spec.collinear_x else None

    @property
    def delta_x_raw(self) -> float | None:
        return float(self.displacement_raw[0]) if self.spec.collinear_x else None

    @property
    def delta_x_error(self) -> float | None:
        return self.displacement_error if self.spec.collinear_x else None

    # -- the settings' fields a report quotes --------------------------------------------------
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

    @property
    def steps_per_second(self) -> float:
        wall = sum(r.wall_s for r in self.runs)
        return self.steps / wall if wall > 0 else math.inf

    def last_period(self) -> slice:
        """The samples of the last period (endpoints included)."""
        return slice(len(self.t) - self.samples_per_period - 1, len(self.t))

    @functools.cached_property
    def bare_steps_per_second(self) -> float:
        """Rate of plain ``mj_step`` (best of 3 runs, no hooks) on the finest run's model,
        measured when first asked (a report quotes it once; a study of many results need not
        pay it).  Each run takes :data:`BARE_SECONDS` at the runs' own rate (20 000 steps at
        most, 200 at least): 20 000 steps are 0.1 s on the paper's swimmer but a minute on a
        chain of 200 spheres."""
        steps = int(min(20_000, max(200, BARE_SECONDS * self.steps_per_second)))
        return bare_steps_per_second(self.finest, steps)

    def as_dict(self) -> dict:
        """The JSON output of a MuJoCo run (its agreement with the orbit:
        :func:`mjswim.agreement.agreement`)."""
        return {"displacement": self.displacement.tolist(), "rotation": self.rotation.tolist(),
                "distance": self.distance, "angle": self.angle, "delta_x": self.delta_x,
                "displacement_raw": self.displacement_raw.tolist(),
                "rotation_raw": self.rotation_raw.tolist(), "delta_x_raw": self.delta_x_raw,
                "delta_x_error": self.delta_x_error, "displacement_error": self.displacement_error,
                "rotation_error": self.rotation_error, "observed_order": self.observed_order,
                "work": self.work, "work_raw": self.work_raw, "steps": self.steps, "timestep": self.timestep,
                "force_path": self.force_path, "integrator": self.integrator,
                "layout": self.layout, "settings": self.settings.as_dict(),
                "levels": [lv.as_dict() for lv in self.levels]}


def simulate(spec: SwimmerSpec, eps: float | None = None, *, settings: RunSettings | None = None,
             orbit=None, **overrides) -> Result:
    """Run the swimmer's MuJoCo model at ``settings.levels`` Stokes numbers and extrapolate to
    St -> 0.

    ``settings``: a :class:`~mjswim.settings.RunSettings` (default: its defaults); keyword
    ``overrides`` replace its fields (``periods=``, ``stokes_number=``, ``timestep=``,
    ``mobility=``, ...; None keeps the default).  Extrapolation ``"joint"`` halves St and dt
    together (the leading errors are first order in both, so one Richardson step removes both;
    the default), ``"st"`` halves St at fixed dt (the overdamped limit of the fixed-dt scheme),
    ``"none"`` one run.  ``orbit``: the overdamped orbit to start from (see
    :func:`swimmer_model`).
    """
    sws, orbit, settings = level_swimmers(spec, eps, settings=settings, orbit=orbit, **overrides)
    first = sws[0]
    runs = [run(sw, settings.periods, orbit, start=settings.start,
                samples_per_period=settings.samples_per_period, coarse=first.steps_per_period)
            for sw in sws]
    disp, derr, _ = richardson([r.displacement for r in runs])
    rot, rerr, _ = richardson([r.rotation for r in runs])
    big = int(np.argmax(np.abs(runs[0].displacement)))
    _, _, order = richardson([r.displacement[big] for r in runs])
    positions, _, _ = richardson([r.positions for r in runs])
    lengths, _, _ = richardson([r.lengths for r in runs])
    tensions, _, _ = richardson([r.tensions for r in runs])
    r0 = runs[0]
    last = r0.last_period()
    W = work(first.swimmer, first.eps, r0.t[last], lengths[last], tensions[last])
    W_raw = work(first.swimmer, first.eps, r0.t[last], r0.lengths[last], r0.tensions[last])
    return Result(
        spec=first.swimmer, eps=None if not spec.muscles else float(eps), settings=settings,
        integrator=first.integrator, layout=first.layout, timestep=first.timestep,
        steps=sum(r.steps for r in runs), displacement=np.asarray(disp), rotation=np.asarray(rot),
        displacement_raw=r0.displacement, rotation_raw=r0.rotation,
        displacement_error=float(np.nanmax(derr)) if len(runs) > 1 else math.nan,
        rotation_error=float(np.nanmax(rerr)) if len(runs) > 1 else math.nan,
        observed_order=order, work=W, work_raw=W_raw, force_path=first.force_path,
        levels=tuple(Level(r.stokes_number, r.timestep, r.steps, r.displacement, r.rotation,
                           r.delta_x) for r in runs),
        orbit=orbit, runs=tuple(runs), t=r0.t, positions=positions, lengths=lengths,
        tensions=tensions, samples_per_period=r0.samples_per_period, finest=sws[-1])


__all__ = ["simulate", "swimmer_model", "level_swimmers", "prepared", "run", "Run", "Result", "Level", "richardson",
           "timestep_for", "work", "bare_steps_per_second", "DEFAULTS"]

"""Trajectories of the general bead model over whole periods, and the states above a wall.

:func:`trajectory` integrates :class:`~mjswim.models.beads.BeadModel` (every arm, bend and
sphere of the file together, several swimmers included: the hydrodynamic interaction couples
them) from the swimmer's state at t* = 0 as the file gives it (muscles at zero tension), or from
a given state (an orbit's start, the end of an earlier trajectory, positions), over a whole number
of periods, and returns a :class:`Trajectory`: samples, and per period (at t* = 2 pi k) the
centroid of the file, of each swimmer, and above a wall each swimmer's height and tilt.

The integrator is LSODA (scipy's wrapper of ODEPACK) with the model's analytic Jacobian
(:mod:`mjswim.models.bead_jacobian`), chosen by measurement (``compare/bench_beads.py
--trajectory``, quoted at :data:`METHODS`): the bead model is stiff only where springs or
muscles relax much faster than the period, and LSODA switches between Adams (non-stiff, up to
order 12: few steps at the tight tolerances the acceptance asks, 1e-9 over 20 periods) and BDF
with the Jacobian (stiff) by itself; on the swimmers measured it stays in Adams and is the
cheapest, BDF taking 1.7 to 3 times its evaluations and Radau 11 to 20 times (Radau's simplified
Newton iterations at rtol 1e-10).  The integration is stepped by hand (scipy's ``OdeSolver``
interface), so that a sphere reaching the wall ends the run with a record of where and when
instead of an error from inside the solver.

Above a wall a swimmer's height comes back after a period only on a relative periodic orbit
(:func:`mjswim.models.beads.periodic_orbit` finds one where it exists); in general it drifts.
:func:`classify_wall_state` names the outcome from the per-period heights (and tilts):
``trapped``, ``escaping``, ``gliding`` or ``undetermined`` (rules in its docstring).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import hydro
from ..errors import OrbitError, ParameterError
from ..files import json_ready
from ..settings import PERIOD, WALL_MOBILITIES, check_choice
from ..swimmers import SwimmerSpec, axis_tilt

#: The integrators :func:`trajectory` offers (scipy.integrate's classes).  Measured over 5
#: periods at rtol 1e-10 (``compare/bench_beads.py --trajectory``; rhs evaluations): the
#: triangle LSODA 700, BDF 2125, Radau 13245; the tetrahedron 799, 2314, 15900; Table 1's file
#: 2209, 3795, 24621; the tetrahedron above a wall 740, 2069, 12118.  LSODA never needed the
#: Jacobian there; Radau and BDF are there for a check of a stiff swimmer.
METHODS = ("LSODA", "Radau", "BDF")
#: Relative tolerance of the default run: two runs at 1e-10 and 1e-11 agree to 1e-9 over 20
#: periods on the tests' swimmers (tests/test_beads_trajectory.py).
RTOL = 1e-10
#: A sphere whose gap to the wall (z - a) falls below this fraction of its radius is in contact:
#: the run stops there (the mobility has no lubrication; the record says which sphere, when).
CONTACT_GAP = 0.02


@dataclass(frozen=True)
class TrajectorySettings:
    """How a :class:`Trajectory` was integrated: ``periods``, ``method`` (:data:`METHODS`),
    ``rtol``, ``atol`` (None: ``rtol / 100``, positions and tensions being of order one),
    ``samples_per_period`` (samples per period, t* = 2 pi k / samples_per_period), ``start``
    (what the run started from: ``"file"``, ``"orbit"``, ``"trajectory"`` or ``"state"``)."""

    periods: int = 1
    method: str = "LSODA"
    rtol: float = RTOL
    atol: float | None = None
    samples_per_period: int = 100
    start: str = "file"

    def __post_init__(self) -> None:
        for name, low in (("periods", 1), ("samples_per_period", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ParameterError(f"{name}={v!r} must be an integer >= {low}")
            object.__setattr__(self, name, int(v))
        check_choice("method", self.method, METHODS)
        for name in ("rtol", "atol"):
            v = getattr(self, name)
            if v is None and name == "atol":
                continue
            number = isinstance(v, (int, float)) and not isinstance(v, bool)
            if not (number and math.isfinite(v) and v > 0):
                raise ParameterError(f"{name}={v!r} must be a positive number")
        if self.rtol < 1e-13:
            raise ParameterError(f"rtol={self.rtol!r} must be at least 1e-13 (the integrators cannot "
                                 "work to a tighter relative tolerance)")

    @property
    def absolute(self) -> float:
        return self.rtol * 1e-2 if self.atol is None else float(self.atol)

    def as_dict(self) -> dict:
        return {"periods": self.periods, "method": self.method, "rtol": self.rtol,
                "atol": self.absolute, "samples_per_period": self.samples_per_period,
                "start": self.start}


@dataclass(frozen=True, eq=False)        # (arrays: compared by identity)
class Trajectory:
    """A run of the bead model in the lab frame.

    Samples (``t`` (S,) rescaled times from 0, ``samples_per_period`` a period): ``positions``
    (S, N, 3) sphere centres, ``lengths`` and ``tensions`` (S, arms), ``muscle_tensions`` (S,
    muscles) (the muscles' states).  Per period, at t* = 2 pi k for k = 0 .. ``periods``:
    ``centroids`` (periods + 1, 3) the mean of all centres, ``group_centroids`` (groups,
    periods + 1, 3) each swimmer's (:attr:`~mjswim.swimmers.SwimmerSpec.groups`); above a wall
    (else None) ``heights`` (groups, periods + 1) each swimmer's centroid z above the wall z = 0,
    ``gaps`` (groups, periods + 1) the smallest ``z_i - a_i`` of its spheres, and ``tilts`` (groups,
    periods + 1) the angle in radians of its principal axis (the best-fit line of its centres)
    to the wall plane, positive where the axis, oriented from the swimmer's first sphere to its
    last, rises.

    ``periods`` is the number of whole periods run; ``contact`` (None unless a sphere reached the
    wall, which ends the run) the one line saying which sphere and when, ``contact_time`` its
    t*.  ``spec``, ``eps``, ``mobility``; ``solver`` (a dict: method, steps, rhs and Jacobian
    evaluations, LU decompositions, seconds) and ``settings`` (:class:`TrajectorySettings`).
    """

    spec: SwimmerSpec = field(repr=False)
    eps: float | None
    mobility: str
    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    muscle_tensions: np.ndarray = field(repr=False)
    centroids: np.ndarray = field(repr=False)
    group_centroids: np.ndarray = field(repr=False)
    heights: np.ndarray | None = field(repr=False)
    gaps: np.ndarray | None = field(repr=False)
    tilts: np.ndarray | None = field(repr=False)
    periods: int
    contact: str | None
    contact_time: float | None
    solver: dict
    settings: TrajectorySettings

    @property
    def displacements(self) -> np.ndarray:
        """(periods, 3): the file's centroid's displacement over each period."""
        return np.diff(self.centroids, axis=0)

    @property
    def group_displacements(self) -> np.ndarray:
        """(groups, periods, 3): each swimmer's centroid's displacement over each period."""
        return np.diff(self.group_centroids, axis=1)

    def end_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions (N, 3), muscle tensions) at the end of the run."""
        return self.positions[-1].copy(), self.muscle_tensions[-1].copy()

    def as_dict(self) -> dict:
        """The run's per-period numbers, the swimmer, the solver and its settings (strict JSON;
        the samples are :meth:`samples_dict`)."""
        opt = lambda a: None if a is None else a
        return json_ready({
            "model": "beads", "name": self.spec.name, "swimmer": self.spec.as_dict(),
            "eps": self.eps, "mobility": self.mobility, "periods": self.periods,
            "groups": [list(g) for g in self.spec.groups],
            "centroids": self.centroids, "group_centroids": self.group_centroids,
            "displacements": self.displacements, "heights": opt(self.heights),
            "gaps": opt(self.gaps), "tilts": opt(self.tilts), "contact": self.contact,
            "contact_time": self.contact_time, "solver": self.solver,
            "settings": self.settings.as_dict()})

    def samples_dict(self) -> dict:
        """The samples as lists."""
        return json_ready({"t": self.t, "positions": self.positions, "lengths": self.lengths,
                           "tensions": self.tensions, "muscle_tensions": self.muscle_tensions})


def _start_state(model, start) -> tuple[np.ndarray, str]:
    """The state (n,) a run starts from, and what it was (``TrajectorySettings.start``)."""
    from .orbit import Orbit

    if start is None:
        return model.start(), "file"
    if isinstance(start, Orbit):
        if start.spec != model.spec:
            raise ParameterError("start: the orbit is of another swimmer or mobility than the run's")
        tau = start.tensions[0][list(model.muscles)]
        return model.state_of(start.positions[0], tau), "orbit"
    if isinstance(start, Trajectory):
        if start.contact is not None:
            raise ParameterError("start: that trajectory ended at the wall (" + start.contact + ")")
        return model.state_of(*start.end_state()), "trajectory"
    if isinstance(start, tuple) and len(start) == 2:
        return model.state_of(start[0], start[1]), "state"
    x = np.asarray(start, float)
    if x.shape == (model.N, 3):
        return model.state_of(x), "state"
    raise ParameterError(f"start: give an Orbit, a Trajectory, positions ({model.N}, 3) or "
                         f"(positions, muscle tensions); got {type(start).__name__} of shape "
                         f"{getattr(x, 'shape', None)}")


def trajectory(spec: SwimmerSpec, eps: float | None = None, periods: int = 1, *,
               mobility: str | None = None, rtol: float = RTOL, atol: float | None = None,
               start=None, samples_per_period: int = 100, method: str = "LSODA") -> Trajectory:
    """Integrate the bead model of ``spec`` for ``periods`` whole periods (module docstring).

    ``eps`` scales the muscles' forcing (needed where there are muscles); ``mobility`` None: the
    file's.  ``start``: None (the file's configuration, muscles at zero tension), an
    :class:`~mjswim.models.orbit.Orbit` of the same swimmer (its state at t* = 0, in its
    swimmer's frame), a :class:`Trajectory` (its end: a run that goes on), positions (N, 3)
    (muscles at zero tension) or ``(positions, muscle tensions)``; the run starts at t* = 0 in
    every case.  ``rtol``, ``atol``, ``method``, ``samples_per_period``:
    :class:`TrajectorySettings`.  Overlapping spheres raise :class:`~mjswim.errors.HydroError`
    (one line naming them); a sphere that reaches the wall ends the run (``Trajectory.contact``).
    """
    from .beads import BeadModel

    model = BeadModel(spec, eps, mobility)
    y0, kind = _start_state(model, start)
    settings = TrajectorySettings(periods, method, rtol, atol, samples_per_period, kind)
    hydro.check_spheres(model.lab(model.positions(y0)), model.radii, model.mobility)
    return _run(model, y0, settings)


def _run(model, y0, settings: TrajectorySettings) -> Trajectory:
    import scipy.integrate

    S = settings.samples_per_period
    t_end = settings.periods * PERIOD
    grid = PERIOD * np.arange(settings.periods * S + 1) / S
    counts = {"rhs": 0, "jacobian": 0}

    def fun(t, y):
        counts["rhs"] += 1
        return model.evaluate(t, y).dy[:, 0]

    def jac(t, y):
        counts["jacobian"] += 1
        return model.evaluate(t, y, jacobian=True).J[0]

    solver_class = getattr(scipy.integrate, settings.method)
    solver = solver_class(fun, 0.0, y0, t_end, rtol=settings.rtol, atol=settings.absolute, jac=jac)
    Y = np.empty((len(grid), model.n))
    Y[0] = y0
    filled, steps = 1, 0
    contact = contact_time = None
    t0 = time.perf_counter()
    while solver.status == "running":
        t_old = solver.t
        try:
            solver.step()
        except hydro.HydroError as err:
            if not (model.wall and "wall" in str(err)):
                raise
            contact_time = float(t_old)
            contact = f"{err}".split(";")[0] + f" (the step from t* = {t_old:.6g} reached the wall)"
            break
        if solver.status == "failed":
            raise OrbitError(f"the integration failed at t* = {solver.t:.6g}: {solver.message}")
        steps += 1
        dense = solver.dense_output()
        if model.wall:
            hit = _wall_contact(model, dense, t_old, solver.t, solver.y)
            if hit is not None:
                contact_time, contact = hit
                while filled < len(grid) and grid[filled] <= contact_time:
                    Y[filled] = dense(grid[filled])
                    filled += 1
                break
        while filled < len(grid) and grid[filled] <= solver.t + 1e-12 * t_end:
            at_end = abs(grid[filled] - solver.t) <= 1e-12 * t_end
            Y[filled] = solver.y if at_end else dense(grid[filled])
            filled += 1
    seconds = time.perf_counter() - t0
    Y = Y[:filled]
    t = grid[:filled]
    ev = model.evaluate(t, Y.T)
    xs = Y[:, :model.nx].reshape(-1, model.N, model.d)
    positions = model.lab(xs)
    done = (filled - 1) // S
    per = positions[: done * S + 1: S]
    centroids, gc, heights, gaps, tilts = period_quantities(model.spec, per)
    stats = {"method": settings.method, "steps": steps, "rhs_evaluations": counts["rhs"],
             "jacobian_evaluations": counts["jacobian"],
             "lu_decompositions": int(getattr(solver, "nlu", 0)), "seconds": seconds}
    return Trajectory(spec=model.spec, eps=model.eps if model.spec.muscles else None,
                      mobility=model.mobility, t=t, positions=positions, lengths=ev.L,
                      tensions=ev.T, muscle_tensions=Y[:, model.nx:], centroids=centroids,
                      group_centroids=gc, heights=heights, gaps=gaps, tilts=tilts, periods=done,
                      contact=contact, contact_time=contact_time, solver=stats, settings=settings)


def period_quantities(spec: SwimmerSpec, per: np.ndarray):
    """What a run records per period, from the sphere centres ``per`` (K, N, 3) at t* = 2 pi k
    (lab frame): ``(centroids (K, 3), group_centroids (groups, K, 3), heights, gaps, tilts)``,
    the last three (groups, K) above a wall and None in free space (:class:`Trajectory`).  The
    one definition of these numbers: the MuJoCo route's trajectory
    (:mod:`mjswim.engine.trajectory`) reads its runs through it too."""
    per = np.asarray(per, float)
    groups = spec.groups
    gc = np.array([per[:, list(g)].mean(axis=1) for g in groups])
    heights = gaps = tilts = None
    if spec.mobility in WALL_MOBILITIES:
        radii = spec.radii
        heights = gc[:, :, 2]
        gaps = np.array([(per[:, list(g), 2] - radii[list(g)]).min(axis=1) for g in groups])
        tilts = np.array([[axis_tilt(p[list(g)]) for p in per] for g in groups])
    return per.mean(axis=1), gc, heights, gaps, tilts


def _wall_contact(model, dense, t_old, t_new, y_new):
    """(t*, one line) where a sphere's gap to the wall first falls to :data:`CONTACT_GAP` of its
    radius within the step (t_old, t_new], or None."""
    def margin(y):
        z = model.heights(model.positions(y))
        return z - model.radii * (1.0 + CONTACT_GAP)

    if np.all(margin(y_new) > 0):
        return None
    from scipy.optimize import brentq

    g = lambda tt: float(np.min(margin(dense(tt))))
    tc = t_new if g(t_old) <= 0 else brentq(g, t_old, t_new, xtol=1e-12 * max(1.0, t_new))
    k = int(np.argmin(margin(dense(tc))))
    return float(tc), (f"sphere {k} reached the wall at t* = {tc:.6g} (its gap to the wall z = 0 "
                       f"fell to {CONTACT_GAP:g} of its radius {model.radii[k]:.6g})")



# -- states above a wall ------------------------------------------------------------------------------

#: A height has settled where its change over the last period, and the change still to come
#: by the geometric decay of the last changes, are below this fraction of the height (and the
#: tilt's below this many radians).
SETTLED = 1e-4
#: A settled swimmer whose lowest sphere's gap to the wall is below this many of its radii is
#: trapped at the wall rather than gliding above it.
NEAR_WALL = 1.0
#: Periods at the end of the run that the rules read (at least 3 are needed).
WINDOW = 6
#: An escaping swimmer's height has risen by at least this fraction of its first height over
#: the run (a rise of 1e-6 per period is a drift still to be decided, not an escape).
ESCAPE_RISE = 0.1


@dataclass(frozen=True)
class WallState:
    """A swimmer's state above a wall (:func:`classify_wall_state`): ``state`` (``"trapped"``,
    ``"escaping"``, ``"gliding"`` or ``"undetermined"``), ``reason`` (one line: the numbers the
    rule read), ``height`` (the last per-period height; for gliding the limit it converges to),
    ``rate`` (the height's change over the last period)."""

    state: str
    reason: str
    height: float
    rate: float

    def as_dict(self) -> dict:
        return json_ready({"state": self.state, "reason": self.reason, "height": self.height,
                           "rate": self.rate})


def classify_heights(heights, tilts=None, gaps=None, radius: float = 0.0,
                     contact: str | None = None) -> WallState:
    """The state of a swimmer from its per-period ``heights`` (its centroid's z at t* = 2 pi k),
    ``tilts`` (radians, same times), ``gaps`` (its lowest sphere's z - a) and ``radius`` (its
    spheres' largest), ``contact`` (the run's contact line, if it ended at the wall).

    Rules, in order, over the last :data:`WINDOW` periods (``dh_k`` the height's change over
    period k, ``h`` the last height):

    * ``trapped``: the run ended at the wall (``contact``), or the height has settled (below)
      with the lowest gap under :data:`NEAR_WALL` radii;
    * ``gliding``: the height has settled above that: ``|dh|`` of the last period and the change
      still to come, ``|dh| r / (1 - r)`` with ``r`` the ratio of the last two changes (a
      geometric approach), are below :data:`SETTLED` ``h`` (the tilt's likewise below
      :data:`SETTLED` radians), and the changes shrink (``r < 1``);
    * ``escaping``: the height rises over every period of the window, does not settle
      geometrically (``r >= 1``, or the change still to come is above the height itself), and
      has risen by :data:`ESCAPE_RISE` of its first height over the run;
    * ``undetermined`` otherwise (e.g. falling towards the wall but not there yet, or
      converging too slowly to tell): run more periods.
    """
    h = np.asarray(heights, float)
    if contact is not None:
        rate = float(h[-1] - h[-2]) if len(h) > 1 else 0.0
        return WallState("trapped", f"trapped: {contact}", float(h[-1]), rate)
    if len(h) < 3:
        raise ParameterError(f"a state above the wall needs the heights of at least 2 periods, got "
                             f"{len(h) - 1}")
    w = h[-min(len(h), WINDOW + 1):]
    dh = np.diff(w)
    last, prev = float(dh[-1]), float(dh[-2])
    scale = max(abs(float(w[-1])), 1e-300)
    r = abs(last) / abs(prev) if prev != 0.0 else (0.0 if last == 0.0 else math.inf)
    to_come = abs(last) * r / (1.0 - r) if r < 1.0 else math.inf
    settled = abs(last) <= SETTLED * scale and to_come <= SETTLED * scale
    if tilts is not None:
        dt = np.diff(np.asarray(tilts, float)[-len(w):])
        rt = abs(dt[-1]) / abs(dt[-2]) if dt[-2] != 0.0 else (0.0 if dt[-1] == 0.0 else math.inf)
        tilt_to_come = abs(dt[-1]) * rt / (1.0 - rt) if rt < 1.0 else math.inf
        settled = settled and abs(dt[-1]) <= SETTLED and tilt_to_come <= SETTLED
    limit = float(w[-1] + (last * r / (1.0 - r) if r < 1.0 else 0.0))
    if settled:
        gap = None if gaps is None else float(np.asarray(gaps, float)[-1])
        if gap is not None and gap < NEAR_WALL * radius:
            return WallState("trapped", f"trapped: settled at height {limit:.6g} with its lowest "
                             f"sphere {gap:.3g} from the wall (under {NEAR_WALL:g} radius)", limit, last)
        return WallState("gliding", f"gliding: its height settles at {limit:.6g} (last change "
                         f"{last:.2g} per period, ratio {r:.2g} per period)", limit, last)
    if np.all(dh > 0) and (r >= 1.0 or to_come > scale) and w[-1] - h[0] >= ESCAPE_RISE * abs(h[0]):
        return WallState("escaping", f"escaping: its height grows over each of the last {len(dh)} "
                         f"periods ({last:.3g} in the last, ratio {r:.3g} to the one before: not "
                         "slowing geometrically)", float(w[-1]), last)
    return WallState("undetermined", f"undetermined: height {w[-1]:.6g}, last change {last:.3g} per "
                     f"period (ratio {r:.3g}); run more periods", float(w[-1]), last)


#: The states :func:`classify_heights` names.
STATES = ("trapped", "escaping", "gliding", "undetermined")
#: Periods a sweep's trajectory route runs by default (:class:`StateSettings`).
STATE_PERIODS = 20
#: Relative tolerance of a sweep's trajectory route by default: the rules read changes of the
#: height of SETTLED (1e-4) of it per period, which this resolves with three digits to spare.
STATE_RTOL = 1e-8


@dataclass(frozen=True)
class StateSettings:
    """How ``mjswim sweep --route trajectory`` classifies a point: ``periods`` integrated from
    the point's configuration (at least 2: the rules read changes of the per-period height),
    ``rtol`` and ``method`` of :class:`TrajectorySettings`."""

    periods: int = STATE_PERIODS
    rtol: float = STATE_RTOL
    method: str = "LSODA"

    def __post_init__(self) -> None:
        TrajectorySettings(self.periods, self.method, self.rtol)      # the same checks
        if self.periods < 2:
            raise ParameterError(f"periods={self.periods!r}: a state above the wall needs at least "
                                 "2 periods (it reads the height's changes from period to period)")
        object.__setattr__(self, "periods", int(self.periods))
        object.__setattr__(self, "rtol", float(self.rtol))

    def as_dict(self) -> dict:
        return {"periods": self.periods, "rtol": self.rtol, "method": self.method}


def classify_wall_state(traj: Trajectory, group: int = 0) -> WallState:
    """The state above the wall of swimmer ``group`` of a run (:func:`classify_heights` on its
    per-period heights, tilts and gaps)."""
    if traj.heights is None:
        raise ParameterError(f"the run is in free space (mobility {traj.mobility}): there is no "
                             "wall to be trapped at or escape from; use rpy-wall or oseen-wall")
    members = list(traj.spec.groups[group])
    return classify_heights(traj.heights[group], traj.tilts[group], traj.gaps[group],
                            float(traj.spec.radii[members].max()), traj.contact)


__all__ = ["Trajectory", "TrajectorySettings", "WallState", "StateSettings", "STATES",
           "STATE_PERIODS", "STATE_RTOL", "trajectory", "classify_wall_state", "period_quantities",
           "classify_heights", "METHODS", "RTOL", "CONTACT_GAP", "SETTLED", "NEAR_WALL", "WINDOW",
           "ESCAPE_RISE"]

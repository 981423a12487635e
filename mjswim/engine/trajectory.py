"""The MuJoCo route over whole periods: any swimmer file, walls and several swimmers included.

:func:`mujoco_trajectory` is the MuJoCo counterpart of the overdamped
:func:`mjswim.models.trajectory.trajectory`: the same start (the file's positions, every muscle
at zero tension, the sphere velocities the overdamped ones of that state, so that no inertial
transient is carried), the same per-period numbers at t* = 2 pi k
(:func:`~mjswim.models.trajectory.period_quantities`: the file's centroid, each swimmer's, above a wall each swimmer's
height, lowest gap and tilt), at ``settings.levels`` Stokes numbers St, St/2, St/4 (with the time
steps halved for ``"joint"``) and extrapolated to St, dt -> 0 as :func:`mjswim.simulate.simulate`
extrapolates (:func:`mjswim.simulate.richardson`, each per-period number on its own, with its
error estimate).

Nothing here steps a model: each level is :func:`mjswim.simulate.run` (the one builder through
:func:`mjswim.simulate.swimmer_model`, the runner's loop and its
:class:`~mjswim.engine.runner.Recorder`).  The model is sized (the muscles' rest-length split, the implicit share of the drag)
over the overdamped trajectory of the same start, as a periodic run is sized over its orbit.

A sphere that reaches the wall stops the run: the hydro plugin's WALL record (or the Python
path's check) raises :class:`~mjswim.errors.HydroError` in one line naming the sphere and the
wall, and no number is returned.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..files import json_ready
from ..settings import RunSettings
from ..swimmers import SwimmerSpec

#: The start every level is set to, named as :class:`mjswim.models.trajectory.TrajectorySettings`
#: names the overdamped route's.
START = "file"
#: Samples a period of the overdamped run that the MuJoCo model is sized on (at least).
SIZING_SAMPLES = 20


@dataclass(frozen=True, eq=False)        # (arrays: compared by identity)
class RunStart:
    """What :func:`mjswim.engine.swimmer.start_state` reads to start a run (the fields of an
    orbit it uses, sampled from t* = 0) and what :func:`mjswim.simulate.swimmer_model` sizes the
    model on: ``positions`` (S, N, 3) the overdamped run's sphere centres (the first the file's),
    ``velocities`` (1, N, 3) the overdamped sphere velocities at t* = 0, ``lengths`` and
    ``tensions`` (S, arms) (at t* = 0 every muscle's tension is zero)."""

    positions: np.ndarray
    velocities: np.ndarray
    lengths: np.ndarray
    tensions: np.ndarray
    #: what a video's shape panel calls the reference loop
    label: str = "overdamped run from the file's state"


def run_start(reference) -> RunStart:
    """The :class:`RunStart` of an overdamped run from the file's state (a
    :class:`mjswim.models.trajectory.Trajectory` with ``settings.start == "file"``)."""
    from ..models.beads import BeadModel

    if reference.settings.start != START:
        raise ParameterError(f"the MuJoCo trajectory starts from the file's state; the reference "
                             f"run started from {reference.settings.start!r}")
    model = BeadModel(reference.spec, reference.eps, reference.mobility)
    ev = model.evaluate(0.0, model.start())
    v = model.embed(ev.v.reshape(model.N, model.d))
    # The sizing reads extremes over the run: SIZING_SAMPLES a period see them (a thousand
    # periods at 100 samples each would cost a second of eigenvalues for nothing).
    step = max(1, reference.settings.samples_per_period // SIZING_SAMPLES)
    return RunStart(positions=reference.positions[::step], velocities=v[None],
                    lengths=reference.lengths[::step], tensions=reference.tensions[::step])


@dataclass(frozen=True, eq=False)
class TrajectoryLevel:
    """One run of the extrapolation: its St, dt, steps, wall time and per-period numbers."""

    stokes_number: float
    timestep: float
    steps: int
    wall_s: float
    centroids: np.ndarray = field(repr=False)
    group_centroids: np.ndarray = field(repr=False)
    heights: np.ndarray | None = field(repr=False)
    tilts: np.ndarray | None = field(repr=False)

    def as_dict(self) -> dict:
        return json_ready({"stokes_number": self.stokes_number, "timestep": self.timestep,
                           "steps": self.steps, "centroids": self.centroids,
                           "group_centroids": self.group_centroids, "heights": self.heights,
                           "tilts": self.tilts})


@dataclass(frozen=True, eq=False)
class MujocoTrajectory:
    """The MuJoCo route over ``periods`` whole periods, extrapolated to St, dt -> 0.

    Per period, at t* = 2 pi k for k = 0 .. ``periods`` (as
    :class:`mjswim.models.trajectory.Trajectory`): ``centroids`` (periods + 1, 3), ``group_centroids`` (groups, periods + 1, 3);
    above a wall (else None) ``heights``, ``gaps`` and ``tilts`` (groups, periods + 1; body
    lengths, radians).  ``*_error``: the extrapolation's estimate, the largest over the array
    (NaN for one level).  ``t`` (S,), ``positions`` (S, N, 3): the samples, extrapolated as the
    numbers are.  ``levels``: each run's own numbers; ``settings``: as used (the rest-length split
    and implicit drag filled in); ``reference``: the overdamped run the model was sized on.
    """

    spec: SwimmerSpec = field(repr=False)
    eps: float | None
    mobility: str
    periods: int
    centroids: np.ndarray = field(repr=False)
    group_centroids: np.ndarray = field(repr=False)
    heights: np.ndarray | None = field(repr=False)
    gaps: np.ndarray | None = field(repr=False)
    tilts: np.ndarray | None = field(repr=False)
    centroid_error: float
    height_error: float | None
    tilt_error: float | None
    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    samples_per_period: int
    levels: tuple[TrajectoryLevel, ...]
    settings: RunSettings
    integrator: str
    layout: str
    force_path: str
    reference: object = field(repr=False)
    finest: object = field(default=None, repr=False)

    @property
    def steps(self) -> int:
        return sum(lv.steps for lv in self.levels)

    @property
    def wall_s(self) -> float:
        return sum(lv.wall_s for lv in self.levels)

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else math.inf

    @property
    def displacements(self) -> np.ndarray:
        """(periods, 3): the file's centroid's displacement over each period."""
        return np.diff(self.centroids, axis=0)

    def as_dict(self) -> dict:
        """The per-period numbers, their error estimates, each level's and the settings (strict
        JSON)."""
        return json_ready({
            "route": "mujoco", "name": self.spec.name, "eps": self.eps, "mobility": self.mobility,
            "periods": self.periods, "groups": [list(g) for g in self.spec.groups],
            "centroids": self.centroids, "group_centroids": self.group_centroids,
            "displacements": self.displacements, "heights": self.heights, "gaps": self.gaps,
            "tilts": self.tilts, "centroid_error": self.centroid_error,
            "height_error": self.height_error, "tilt_error": self.tilt_error,
            "steps": self.steps, "steps_per_second": self.steps_per_second,
            "integrator": self.integrator, "layout": self.layout, "force_path": self.force_path,
            "start": START, "settings": self.settings.as_dict(),
            "levels": [lv.as_dict() for lv in self.levels]})


def _largest(err) -> float:
    err = np.asarray(err, float)
    return float(np.nanmax(err)) if err.size and np.isfinite(err).any() else math.nan


def file_start(spec: SwimmerSpec, eps: float | None, periods: int, reference=None):
    """``(reference, start)``: the overdamped run from the file's state over ``periods`` whole
    periods (:func:`mjswim.models.trajectory.trajectory`, computed unless ``reference`` is given)
    that a MuJoCo run from that state starts from and is sized on, and its :func:`run_start`;
    refused where the overdamped run reaches the wall first."""
    from ..models.trajectory import trajectory

    if reference is None:
        reference = trajectory(spec, eps, periods, samples_per_period=SIZING_SAMPLES)
    if reference.periods < periods:
        raise ParameterError(f"the overdamped run from the file's state reaches the wall after "
                             f"{reference.periods} whole periods ({reference.contact}): no MuJoCo "
                             f"run over {periods}; start the swimmer higher or run fewer periods")
    if (reference.spec.positions.tolist() != spec.positions.tolist()
            or reference.mobility != spec.mobility):
        raise ParameterError("reference: an overdamped run of another swimmer or mobility")
    return reference, run_start(reference)


def mujoco_trajectory(spec: SwimmerSpec, eps: float | None = None, periods: int = 1, *,
                      settings: RunSettings | None = None, reference=None, hooks=(),
                      progress=None, **overrides) -> MujocoTrajectory:
    """Run the MuJoCo model of ``spec`` for ``periods`` periods from the file's state at every
    level of ``settings`` and extrapolate the per-period numbers to St, dt -> 0 (module
    docstring).

    ``settings``: a :class:`~mjswim.settings.RunSettings` (default: its defaults), keyword
    ``overrides`` replacing its fields (``stokes_number=``, ``timestep=``, ``levels=``,
    ``extrapolation=``, ``mobility=``, ...; ``periods`` and ``start`` are this function's: a
    run from rest or from an orbit is :func:`mjswim.simulate.simulate`'s).  ``reference``: the
    overdamped run from the file's state (:func:`mjswim.models.trajectory.trajectory`) that sizes
    the model (computed, at 20 samples a period, unless given; one that reached the wall is
    refused where it did not run the whole periods, naming the sphere).  ``hooks``: more runner
    hooks for every level; ``progress``: None, or a callable taking the steps of all levels and
    returning a :class:`mjswim.progress.Progress` (a context manager) that
    :class:`~mjswim.engine.runner.ProgressHook` advances.
    """
    from ..models.trajectory import period_quantities
    from ..simulate import level_swimmers, prepared, richardson, run
    from . import runner

    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise ParameterError(f"periods={periods!r} must be an integer >= 1")
    periods = int(periods)
    for name in ("periods", "start"):
        if name in overrides:
            raise ParameterError(f"{name}= is not a setting of mujoco_trajectory: the run is "
                                 f"{periods} periods from the file's state")
    spec, eps, settings = prepared(spec, eps, settings, overrides)
    settings = settings.replace(periods=periods, start="orbit")
    reference, start = file_start(spec, eps, periods, reference)
    sws, _, settings = level_swimmers(spec, eps, settings=settings, orbit=start)
    first = sws[0]
    bar = contextlib.nullcontext()
    if progress is not None:
        bar = progress(periods * sum(sw.steps_per_period for sw in sws))
    with bar:
        runs = [run(sw, periods, start, start="orbit",
                    samples_per_period=settings.samples_per_period, coarse=first.steps_per_period,
                    hooks=[*hooks, *([runner.ProgressHook(bar)] if progress is not None else [])])
                for sw in sws]
    S = runs[0].samples_per_period
    levels = []
    for r in runs:
        c, gc, h, _, tilt = period_quantities(spec, r.positions[::S])
        levels.append(TrajectoryLevel(r.stokes_number, r.timestep, r.steps, r.wall_s, c, gc, h, tilt))

    def extrapolated(name):
        values = [getattr(lv, name) for lv in levels]
        if values[0] is None:
            return None, None
        value, err, _ = richardson(values)
        return np.asarray(value), _largest(err)

    centroids, c_err = extrapolated("centroids")
    gc, gc_err = extrapolated("group_centroids")
    heights, h_err = extrapolated("heights")
    tilts, t_err = extrapolated("tilts")
    positions, _, _ = richardson([r.positions for r in runs])
    positions = np.asarray(positions)
    gaps = period_quantities(spec, positions[::S])[3]
    return MujocoTrajectory(
        spec=first.swimmer, eps=eps, mobility=spec.mobility, periods=periods, centroids=centroids,
        group_centroids=gc, heights=heights, gaps=gaps, tilts=tilts,
        centroid_error=max(c_err, gc_err) if len(runs) > 1 else math.nan,
        height_error=h_err, tilt_error=t_err, t=runs[0].t, positions=positions,
        samples_per_period=S, levels=tuple(levels), settings=settings,
        integrator=first.integrator, layout=first.layout, force_path=first.force_path,
        reference=reference, finest=sws[-1])


__all__ = ["mujoco_trajectory", "file_start", "MujocoTrajectory", "TrajectoryLevel", "RunStart", "run_start",
           "START"]

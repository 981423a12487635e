"""The one periodic-orbit entry point and the one orbit record, for every model.

Each model writes itself as a :class:`~mjswim.models.periodic.PeriodicField` (the paper's
reduced model: :class:`mjswim.models.reduced.CollocationField`; the bead swimmers of a file:
:class:`mjswim.models.beads.BeadField`; the passive arm's one-state ODE:
:class:`mjswim.models.passive_arm.CollocationField`) and then

* :func:`solve` finds the field's (relative) periodic orbit, by Fourier collocation
  (:mod:`mjswim.models.collocation`, the default) or by shooting (:mod:`mjswim.models.shooting`,
  the independent check), as one :class:`~mjswim.models.periodic.PeriodicSolution` whichever
  solver;
* :func:`periodic_orbit` solves and returns the field's :class:`Orbit`, the one record: the
  swimmer as a bead swimmer file, samples over one period, the per-period measures, the Floquet
  multipliers and how it was obtained, with one JSON form (:meth:`Orbit.as_dict`);
* :func:`continuation` follows an orbit along a parameter, each from its neighbour's.

Every solver setting and tolerance is an :class:`~mjswim.settings.OrbitSettings` field; no model
has one of its own.

The names mean the same whichever model describes a swimmer: ``delta_x`` is the exact mean
displacement per period under the model's mobility (the centroid's, along x), ``zeta`` and
``eta`` are built from it; the paper's small-radius velocity formula (eq. ODEsystem3, "V_0"), where
it applies (three equal spheres on the x axis), has its own names, ``delta_x_paper``,
``zeta_paper``, ``eta_paper`` and ``xi_paper``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import OrbitError
from ..files import json_ready
from ..forcing import Forcing
from ..metrics import efficiency, work_per_distance
from ..settings import SPANS, OrbitSettings, check_choice
from ..swimmers import SwimmerSpec
from . import collocation, shooting
from .periodic import PeriodicField, PeriodicSolution, SolverStats, one_blas_thread


class UnrealisableMuscle(OrbitError):
    """On this orbit a muscle would need a series spring or contractile element of negative length."""


def solve(field: PeriodicField, settings: OrbitSettings | None = None, *, guess=None,
          floquet: bool = True) -> PeriodicSolution:
    """The (relative) periodic orbit of ``field`` by ``settings.solver``.

    ``guess``: None (the field's reference state), a neighbouring :class:`Orbit` or
    :class:`PeriodicSolution` (of either solver), a state (n,), or states at 2K + 1 collocation
    nodes (n, 2K + 1).  ``floquet`` False: no Floquet multipliers (for a record that has no use
    for them).  Raises :class:`~mjswim.errors.OrbitError` where the orbit cannot be found (no
    convergence; a forcing beyond the collocation's resolution, with what to change), and the
    field's own errors (``HydroError`` for spheres that overlap) for an orbit outside its domain.
    """
    settings = OrbitSettings() if settings is None else settings
    if isinstance(guess, Orbit):
        guess = guess.solution
    solver = shooting.solve if settings.solver == "shooting" else collocation.solve
    return solver(field, settings, guess=guess, floquet=floquet)


def periodic_orbit(field: PeriodicField, settings: OrbitSettings | None = None, *,
                   guess=None) -> "Orbit":
    """:func:`solve`, then the field's record of the solution (its :class:`Orbit`)."""
    record = getattr(field, "record", None)
    if record is None:
        raise OrbitError(f"{type(field).__name__} has no record(solution, settings): use "
                         "mjswim.models.orbit.solve for its PeriodicSolution")
    settings = OrbitSettings() if settings is None else settings
    # The record's small dense products (a bead swimmer's 401 group motions) on one BLAS thread
    # too, as the solvers': on busy cores a threaded 7x7 product waits milliseconds.
    with one_blas_thread():
        sol = solve(field, settings, guess=guess, floquet=getattr(field, "needs_monodromy", True))
        return record(sol, settings)


def continuation(make_field: Callable[[float], PeriodicField], values,
                 settings: OrbitSettings | None = None, *, guess=None):
    """The :class:`Orbit` of ``make_field(v)`` for each ``v`` in ``values``, each from its
    neighbour's.

    A generator of :class:`mjswim.models.collocation.Step` (``value``, ``solution``: the
    :class:`Orbit`, or ``error``: the :class:`~mjswim.errors.MjswimError` for that value) from
    :func:`mjswim.models.collocation.continuation`: the collocation solver starts each orbit from
    the secant through the last two, the shooting solver from the last orbit.  ``guess``: the
    start of the first value (anything :func:`solve` takes).
    """
    settings = OrbitSettings() if settings is None else settings
    return collocation.continuation(make_field, values, settings=settings, guess=guess,
                                    solve_one=lambda fld, s, g: periodic_orbit(fld, s, guess=g),
                                    start_of=lambda orb: orb.solution,
                                    secant=settings.solver == "collocation")


# -- the record -----------------------------------------------------------------------------------

class PaperNames:
    """The paper's names for samples of a swimmer's motion, and the sizes of its motion per
    period, on any record that has ``lengths`` and ``tensions`` (S, arms), ``positions`` (S, N,
    3), ``displacement`` and ``rotation`` (3,): an :class:`Orbit`, a MuJoCo result."""

    @property
    def distance(self) -> float:
        """|displacement| per period (body lengths)."""
        return float(np.linalg.norm(self.displacement))

    @property
    def angle(self) -> float:
        """|rotation| per period (radians)."""
        return float(np.linalg.norm(self.rotation))

    @property
    def Lambda(self) -> np.ndarray:
        """Arm lengths (arms, S): the paper's Lambda_i(t*)."""
        return self.lengths.T

    @property
    def tau(self) -> np.ndarray:
        """Arm tensions (arms, S): the paper's tau_i(t*)."""
        return self.tensions.T

    @property
    def xi(self) -> np.ndarray:
        """The centroid's x at the samples (S,): the mean of the sphere positions."""
        return self.positions[:, :, 0].mean(axis=1)


@dataclass(frozen=True, eq=False)        # (arrays: compared by identity)
class Orbit(PaperNames):
    """One period of a swimmer on its steady (relative) periodic orbit, whichever model.

    The swimmer: ``model`` (``"reduced"``, ``"beads"``, ``"passive-arm"``), ``spec`` (the swimmer
    as a bead swimmer file, :class:`~mjswim.swimmers.SwimmerSpec`), ``eps`` (the forcing
    amplitude of the muscles; None where there are none), ``mobility``, ``params`` (the model's
    own parameters: :class:`~mjswim.params.Params`,
    :class:`~mjswim.models.passive_arm.PassiveArmParams`, or None for a file) and ``forcing``
    (:class:`~mjswim.forcing.Forcing`, or None).

    Samples over one period, endpoints included (``settings.samples`` of them): ``t`` (S,)
    rescaled times; ``positions``, ``velocities`` (S, N, 3) in the swimmer's frame at the start
    of the period (:mod:`mjswim.models.beads`: the frame in which the file's configuration, moved
    by its best rigid fit onto the period's first configuration, is that fit; for a swimmer on
    the x axis the spheres stay on it, their centroid at the file's, 0 for the paper's swimmers,
    at t* = 0); ``lengths`` (S, arms), ``tensions`` (S, arms) in mu omega l^2 (positive pulls the
    two spheres together).

    Per period: ``displacement`` (3,) of the centroid and ``rotation`` (3,, a rotation vector in
    radians) in that frame, ``distance`` and ``angle`` their norms; ``delta_x`` = the exact mean
    ``displacement[0]`` where the swimmer is collinear along x (else None); ``delta_x_paper``, the
    paper's velocity formula (eq. ODEsystem3) where it applies (three equal spheres on the x
    axis; else None); ``work`` W of the active elements (mu omega l^3); ``zeta = W / distance``;
    ``eta`` Lighthill's efficiency ``3 sum(a_i) distance^2 / W`` (= ``9 alpha delta_x^2 / W`` for
    three spheres); ``zeta_paper``, ``eta_paper`` the same from ``delta_x_paper``.

    ``floquet_multipliers`` (complex, largest modulus first; of the shape dynamics for a file's
    swimmer, :mod:`mjswim.models.beads`), ``stable`` (all inside the unit circle), ``periodic``
    (False where nothing but prescribed arms moves the shape: the period is then the first one),
    ``internal_dof`` (the shape's free directions), ``dimension`` (of the space the spheres span).

    How it was obtained: ``solver`` (:class:`~mjswim.models.periodic.SolverStats`), ``settings``
    (:class:`~mjswim.settings.OrbitSettings`) and ``solution`` (the
    :class:`~mjswim.models.periodic.PeriodicSolution`: a start for a neighbouring orbit).

    The paper's names, as views: ``Lambda`` (arms, S) = ``lengths.T``, ``tau`` = ``tensions.T``,
    ``xi`` (S,) the centroid's x (the exact mean), ``xi_paper`` (S,) the centroid by the paper's
    formula (None where it does not apply), both from the file's centroid at t* = 0.
    """

    model: str
    spec: SwimmerSpec = field(repr=False)
    eps: float | None
    mobility: str
    params: object = field(repr=False)
    forcing: Forcing | None = field(repr=False)
    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    velocities: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    displacement: np.ndarray
    rotation: np.ndarray
    delta_x: float | None
    delta_x_paper: float | None
    work: float
    floquet_multipliers: np.ndarray
    periodic: bool
    internal_dof: int
    dimension: int
    solver: SolverStats
    settings: OrbitSettings = field(repr=False)
    solution: PeriodicSolution = field(repr=False, compare=False)
    xi_paper: np.ndarray | None = field(repr=False)
    _dense: Callable = field(repr=False, compare=False)   # times (m,) -> the 4 samples at them

    # -- per period ---------------------------------------------------------------------------
    @property
    def zeta(self) -> float:
        """W / distance: work per travelled body length (inf for a swimmer that does not move)."""
        return work_per_distance(self.work, self.distance)

    @property
    def eta(self) -> float:
        """Lighthill's efficiency ``3 sum(a_i) distance^2 / W`` (metrics.efficiency with the mean
        radius over three: ``9 alpha delta_x^2 / W`` for three spheres of radius alpha)."""
        return efficiency(float(np.sum(self.spec.radii)) / 3.0, self.distance, self.work)

    @property
    def zeta_paper(self) -> float | None:
        """W / |delta_x_paper| (None where the paper's formula does not apply)."""
        return None if self.delta_x_paper is None else work_per_distance(self.work, self.delta_x_paper)

    @property
    def eta_paper(self) -> float | None:
        """``9 alpha delta_x_paper^2 / W`` (None where the paper's formula does not apply)."""
        if self.delta_x_paper is None:
            return None
        return efficiency(float(np.sum(self.spec.radii)) / 3.0, self.delta_x_paper, self.work)

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle (True where there are none)."""
        m = self.floquet_multipliers
        return bool(len(m) == 0 or np.max(np.abs(m)) < 1.0)

    # -- dense access ---------------------------------------------------------------------------
    def samples_at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, lengths, tensions) at ``t``, from one evaluation of the
        orbit: a scalar time gives one of each, an array of times gives them stacked."""
        times = np.asarray(t, float)
        out = self._dense(np.atleast_1d(times))
        return tuple(o[0] for o in out) if times.ndim == 0 else tuple(out)

    def _at(self, t, k: int) -> np.ndarray:
        return self.samples_at(t)[k]

    def positions_at(self, t) -> np.ndarray:
        """(N, 3) sphere positions at rescaled time t (any t >= 0: a later period is the first
        moved by the period's rigid motion), in the frame of ``positions``; (m, N, 3) at an
        array of m times."""
        return self._at(t, 0)

    def velocities_at(self, t) -> np.ndarray:
        """(N, 3) sphere velocities at rescaled time t, in the frame of ``velocities`` ((m, N, 3)
        at m times)."""
        return self._at(t, 1)

    def lengths_at(self, t) -> np.ndarray:
        """(arms,) arm lengths at rescaled time t ((m, arms) at m times)."""
        return self._at(t, 2)

    def tensions_at(self, t) -> np.ndarray:
        """(arms,) arm tensions at rescaled time t ((m, arms) at m times)."""
        return self._at(t, 3)

    # -- realisability --------------------------------------------------------------------------
    @property
    def realisable(self) -> bool:
        """Whether some rest-length split keeps every muscle element at positive length, the
        muscle spanning the distance between sphere centres (as the MuJoCo model's node does).
        :meth:`realisable_with` asks the same for the stricter span between the surfaces."""
        return self.realisable_with("centres")

    def realisable_with(self, span: str = "centres") -> bool:
        """:attr:`realisable` for a muscle that spans ``"centres"`` (length L) or only the
        ``"surfaces"`` of its spheres (length L - a_i - a_j); see :func:`rest_length_split`."""
        try:
            rest_length_split(self.spec, self, span=span)
        except UnrealisableMuscle:
            return False
        return True

    # -- output ---------------------------------------------------------------------------------
    def as_dict(self) -> dict:
        """The JSON form of every model's orbit (strict JSON: NaN and infinities as null): the
        swimmer, the model's inputs, the per-period numbers, the solver and its settings."""
        return json_ready({
            "model": self.model, "name": self.spec.name, "swimmer": self.spec.as_dict(),
            "eps": self.eps, "mobility": self.mobility,
            "params": None if self.params is None else self.params.as_dict(),
            "forcing": None if self.forcing is None else self.forcing.as_dict(),
            "displacement": [float(v) for v in self.displacement],
            "rotation": [float(v) for v in self.rotation],
            "distance": self.distance, "angle": self.angle,
            "delta_x": _float(self.delta_x), "delta_x_paper": _float(self.delta_x_paper),
            "work": float(self.work), "zeta": self.zeta, "eta": self.eta,
            "zeta_paper": _float(self.zeta_paper), "eta_paper": _float(self.eta_paper),
            "floquet_multipliers": [[float(m.real), float(m.imag)] for m in self.floquet_multipliers],
            "stable": self.stable, "periodic": self.periodic, "internal_dof": int(self.internal_dof),
            "dimension": int(self.dimension), "solver": self.solver.as_dict(),
            "settings": self.settings.as_dict(),
            "lengths_min": self.lengths.min(axis=0).tolist(),
            "lengths_max": self.lengths.max(axis=0).tolist(),
            "tension_max": np.abs(self.tensions).max(axis=0).tolist()})

    def samples_dict(self) -> dict:
        """The orbit's samples as lists (for a MuJoCo comparison, a video or a file)."""
        return json_ready({"t": self.t, "positions": self.positions, "velocities": self.velocities,
                           "lengths": self.lengths, "tensions": self.tensions, "xi": self.xi,
                           "xi_paper": self.xi_paper})


def _float(value):
    return None if value is None else float(value)


def rest_length_split(spec: SwimmerSpec, orbit: Orbit, margin: float = 0.5, *,
                      span: str = "centres") -> float | None:
    """A rest-length split (CE share of each muscle's rest length) that keeps every element
    positive on ``orbit``, or None for a swimmer without muscles.

    The split between the series spring and the contractile element does not enter the
    dynamics (only the arm length and the tension do), but neither element can have a negative
    length, and the MuJoCo model's internal node must stay between its spheres.  The muscle
    spans ``span``: ``"centres"`` (length L, rest length ``rest``; the MuJoCo model's node spans
    the centres) or ``"surfaces"`` (the gap between the sphere surfaces, length L - a_i - a_j,
    rest length ``rest - a_i - a_j``: stricter).  With that length ``ell`` on the orbit the series
    spring has length ``s0 + tau/K`` and the CE ``ell - s0 - tau/K``; this returns the point at
    ``margin`` of the feasible range of ``ce_fraction = 1 - s0/ell0`` over all muscle arms
    (``ell0`` the rest length), or raises :class:`UnrealisableMuscle` if it is empty.
    """
    check_choice("span", span, SPANS)
    if not isinstance(spec, SwimmerSpec):
        raise TypeError(f"rest_length_split takes the swimmer as a SwimmerSpec (the orbit's own is "
                        f"orbit.spec), not {type(spec).__name__}")
    if not spec.muscles:
        return None
    radii = spec.radii
    lo, hi = 0.0, 1.0
    worst = None
    for k in spec.muscles:
        arm = spec.arms[k]
        i, j = arm.spheres
        inset = radii[i] + radii[j] if span == "surfaces" else 0.0
        stretch = orbit.tensions[:, k] / arm.K
        length = orbit.lengths[:, k] - inset
        s0_min = max(0.0, -float(np.min(stretch)))
        s0_max = float(np.min(length - stretch))
        rest = arm.rest - inset
        lo, hi = max(lo, 1.0 - s0_max / rest), min(hi, 1.0 - s0_min / rest)
        if s0_min >= s0_max and worst is None:
            worst = (k, float(np.min(stretch)), float(np.max(stretch)), float(np.min(length)))
    if not lo < hi:
        detail = ""
        if worst is not None:
            k, smin, smax, Lmin = worst
            what = "arm" if span == "centres" else "gap between its spheres"
            detail = (f" (arm {k + 1}: the series spring's extension tau/K runs from {smin:.3g} to "
                      f"{smax:.3g} body lengths while the {what} is as short as {Lmin:.3g})")
        raise UnrealisableMuscle(
            "no split of the muscle arms' rest length keeps both the series spring and the "
            f"contractile element at positive length on this orbit{detail}: the paper's linear "
            "muscle is not physically realisable here; reduce eps (or raise K)")
    return lo + margin * (hi - lo)


__all__ = ["Orbit", "PeriodicSolution", "SolverStats", "UnrealisableMuscle", "solve", "periodic_orbit",
           "continuation", "rest_length_split"]

"""Settings of each stage, as frozen dataclasses that own their defaults.

One object per stage: :class:`RunSettings` (a MuJoCo run and its extrapolation to the
overdamped limit), :class:`OrbitSettings` (the periodic-orbit solver).  The command line reads
its defaults and help texts from here, results echo the settings that produced them
(``as_dict()``), and every choice is checked where the object is made: a misspelt value is a
:class:`~mjswim.errors.ParameterError` naming the choices, never a silent default.

Kept free of heavy imports (no mujoco, scipy) so that ``mjswim --help`` stays instant.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .errors import ParameterError

PERIOD = 2.0 * math.pi
"""One period in the rescaled time t* = omega t."""

MOBILITIES = ("oseen", "rpy", "stokes", "rpy-wall", "oseen-wall")
"""The hydrodynamic interactions of :mod:`mjswim.hydro`: in free space point forces (``oseen``),
Rotne-Prager-Yamakawa (``rpy``) or none (``stokes``); above a plane no-slip wall at z = 0,
Swan & Brady's Rotne-Prager tensor (``rpy-wall``) or Blake's point forces (``oseen-wall``).
The order is the C plugin's mobility code."""
WALL_MOBILITIES = ("rpy-wall", "oseen-wall")
"""The mobilities above a plane no-slip wall at z = 0."""
FREE_SPACE_MOBILITIES = tuple(m for m in MOBILITIES if m not in WALL_MOBILITIES)
"""The mobilities of an unbounded fluid: a swimmer on a line keeps to it
(:mod:`mjswim.engine.builder`), and the paper's collinear formulas hold."""
PAPER_FORMULA_MOBILITIES = ("oseen", "rpy")
"""Where the paper's small-radius velocity formula (eq. ODEsystem3, the leading order in a/l of
interacting spheres in free space) applies: not under ``stokes`` (no interaction: nothing moves)
nor above a wall."""
EXTRAPOLATIONS = ("joint", "st", "none")
INTEGRATORS = ("implicitfast", "implicit", "discrete", "euler")
FORCE_PATHS = ("auto", "plugin", "python")
STARTS = ("orbit", "rest")
LAYOUTS = ("auto", "line", "space")
"""The MuJoCo model's joint layout (:func:`mjswim.engine.builder.layout_for`)."""
ORBIT_SOLVERS = ("collocation", "shooting")
SPANS = ("centres", "surfaces")
"""What a muscle arm spans: the distance between sphere centres, or the gap between surfaces."""
# leading order, reduced ODE orbit, MuJoCo; a sweep's trajectory route: a swimmer file's state
# above a wall (mjswim.models.trajectory.StateSettings)
ROUTES = ("theory", "ode", "mujoco", "trajectory")
VELOCITIES = ("paper", "oseen")                 # delta_x: eq. ODEsystem3, or the exact mean
CONVENTIONS = ("fixed-eps", "fixed-force")      # forcing amplitude across frequencies


def check_choice(name: str, value, choices) -> str:
    """``value`` if it is one of ``choices``, else a ParameterError naming them."""
    if value not in choices:
        raise ParameterError(f"{name}={value!r}: choose one of {', '.join(map(str, choices))}")
    return value


def _positive(name: str, value, hint: str = "") -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}={value!r} must be a number{hint}") from None
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{name}={value!r} must be a positive finite number{hint}")
    return v


class _Settings:
    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def replace(self, **changes):
        """A copy with ``changes`` (None values are ignored: "use the default")."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})


@dataclass(frozen=True)
class RunSettings(_Settings):
    """A MuJoCo run of the swimmer and its extrapolation to St, dt -> 0.

    ``stokes_number`` St = m omega / (6 pi mu a) and ``timestep`` (rescaled time, rounded down to
    divide 2 pi) of the coarsest run; ``levels`` runs with St (and, for ``"joint"``, dt) halved
    each time, extrapolated by Richardson (``"joint"``: St and dt halved together; ``"st"``: St
    halved at fixed dt; ``"none"``: one run).  With the defaults, 20 periods take 140 000 steps
    and agree with the reduced model to ~3e-7 on Table 1 (compare/bench_mujoco.py).
    ``integrator`` None: :func:`mjswim.engine.builder.default_integrator` (implicitfast, or
    discrete where a servo or a damped spring couples spheres).  ``ce_fraction`` None: the
    middle of the rest-length splits that keep every muscle element at positive length on the
    overdamped orbit.  ``implicit_drag`` None: sized over the orbit (0: the whole drag
    explicit).  ``force_path``: ``"plugin"`` (the native engine plugin), ``"python"`` (the
    pure-Python force through qfrc_applied, slow), ``"auto"`` (the plugin where it can be built,
    else Python with a warning).  ``start``: ``"orbit"`` (the overdamped orbit at t* = 0, so
    that no relaxation transient is carried) or ``"rest"`` (the swimmer file's configuration,
    every spring at rest).  ``layout``: the joint layout of the model (``"auto"``: one slide
    joint per sphere where the swimmer lies on a coordinate line in free space, else three;
    :func:`mjswim.engine.builder.layout_for`).
    """

    periods: int = 20
    stokes_number: float = 1e-2
    timestep: float = PERIOD / 1000
    levels: int = 3
    extrapolation: str = "joint"
    mobility: str = "oseen"
    integrator: str | None = None
    ce_fraction: float | None = None
    implicit_drag: float | None = None
    force_path: str = "auto"
    start: str = "orbit"
    samples_per_period: int = 100
    layout: str = "auto"

    def __post_init__(self) -> None:
        if isinstance(self.periods, bool) or int(self.periods) != self.periods or self.periods < 1:
            raise ParameterError(f"periods={self.periods!r} must be a positive integer")
        object.__setattr__(self, "periods", int(self.periods))
        object.__setattr__(self, "stokes_number", _positive(
            "stokes_number", self.stokes_number, " (the masses regularise the overdamped model; "
            "St -> 0 is reached by extrapolation, not by St = 0)"))
        dt = _positive("timestep", self.timestep, " (rescaled time; the period is 2 pi)")
        if dt > 0.5:
            raise ParameterError(f"timestep={dt!r} must be at most 0.5 (the period is 2 pi)")
        object.__setattr__(self, "timestep", dt)
        check_choice("extrapolation", self.extrapolation, EXTRAPOLATIONS)
        if self.extrapolation == "none":
            object.__setattr__(self, "levels", 1)
        elif self.levels not in (2, 3):
            raise ParameterError(f"levels={self.levels!r}: an extrapolation uses 2 or 3 runs "
                                 "(or extrapolation='none' for one run)")
        check_choice("mobility", self.mobility, MOBILITIES)
        if self.integrator is not None:
            check_choice("integrator", self.integrator, INTEGRATORS)
        if self.ce_fraction is not None and not 0.0 < self.ce_fraction < 1.0:
            raise ParameterError(f"ce_fraction={self.ce_fraction!r} must lie in (0, 1): the "
                                 "contractile element and the series spring share the arm's rest length")
        if self.implicit_drag is not None and not (
                self.implicit_drag == 0.0 or (math.isfinite(self.implicit_drag) and self.implicit_drag >= 1.0)):
            raise ParameterError(f"implicit_drag={self.implicit_drag!r} must be >= 1 (joint damping "
                                 "in units of the Stokes drag 6 pi alpha), or 0 (all explicit)")
        check_choice("force_path", self.force_path, FORCE_PATHS)
        check_choice("start", self.start, STARTS)
        check_choice("layout", self.layout, LAYOUTS)
        if int(self.samples_per_period) != self.samples_per_period or self.samples_per_period < 1:
            raise ParameterError(f"samples_per_period={self.samples_per_period!r} must be a "
                                 "positive integer")

    @property
    def steps_per_period(self) -> int:
        """Steps of the coarsest run in one period (the timestep rounded down to divide 2 pi)."""
        return int(math.ceil(PERIOD / self.timestep - 1e-9))


@dataclass(frozen=True)
class OrbitSettings(_Settings):
    """The periodic-orbit solver of every model (:func:`mjswim.models.orbit.solve`): the one
    set of tolerances, whichever model the field is.

    ``solver``: ``"collocation"`` (Fourier collocation with Newton, :mod:`mjswim.models.collocation`;
    cost independent of the stiffness) or ``"shooting"`` (Newton on the period map, monodromy
    from the variational equations, :mod:`mjswim.models.shooting`; the independent check).  Both
    stop when a Newton correction (of the node values; of the start and the group velocity) is
    below ``tol`` (max norm), within ``max_iter`` iterations.  ``samples``: points of the
    stored orbit over one period, endpoints included.

    Collocation only: ``modes`` harmonics to start with (2 modes + 1 nodes; at least twice the
    field's highest forcing harmonic, and a forcing beyond ``max_modes / 2`` is refused); while
    the top quarter of the harmonics holds more than ``tail_tol`` of a component's amplitude the
    solve is repeated with more, up to ``max_modes``.  ``floquet_steps``: steps of the
    three-stage Radau IIA integration of the variational equation along the orbit that gives the
    monodromy matrix, per period of the highest forcing harmonic (error ~ steps^-5; 64 give the
    multipliers of Tables 1 and 2 to ~1e-11).

    Shooting only (LSODA, relative and absolute tolerances): ``rtol``, ``atol`` for the period
    maps whose residual Newton drives to zero; ``variational_rtol``, ``variational_atol``
    for the period maps with the variational equations (the monodromy and the derivative in the
    group velocity: they steer Newton and give the multipliers); ``final_rtol``, ``final_atol``
    for the converged period integrated once more with its quadratures and dense output.
    """

    solver: str = "collocation"
    tol: float = 1e-10
    max_iter: int = 30
    samples: int = 401
    modes: int = 16
    max_modes: int = 256
    tail_tol: float = 1e-10
    floquet_steps: int = 64
    rtol: float = 1e-11
    atol: float = 1e-13
    variational_rtol: float = 1e-8
    variational_atol: float = 1e-10
    final_rtol: float = 1e-12
    final_atol: float = 1e-14

    def __post_init__(self) -> None:
        check_choice("solver", self.solver, ORBIT_SOLVERS)
        for name in ("tol", "tail_tol", "rtol", "atol", "variational_rtol", "variational_atol",
                     "final_rtol", "final_atol"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("rtol", "variational_rtol", "final_rtol"):
            # LSODA raises tolerances below 100 machine epsilons itself, with a warning
            if getattr(self, name) < 1e-13:
                raise ParameterError(f"{name}={getattr(self, name)!r} must be at least 1e-13 "
                                     "(LSODA cannot work to a tighter relative tolerance)")
        for name, low in (("max_iter", 1), ("samples", 2), ("modes", 1), ("max_modes", 1),
                          ("floquet_steps", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < low:
                raise ParameterError(f"{name}={value!r} must be an integer >= {low}")
            object.__setattr__(self, name, int(value))
        if self.max_modes < self.modes:
            raise ParameterError(f"max_modes={self.max_modes} must be at least modes={self.modes}")


__all__ = ["RunSettings", "OrbitSettings", "check_choice", "PERIOD", "MOBILITIES",
           "FREE_SPACE_MOBILITIES", "WALL_MOBILITIES", "PAPER_FORMULA_MOBILITIES", "LAYOUTS", "STARTS",
           "EXTRAPOLATIONS", "INTEGRATORS", "FORCE_PATHS", "STARTS", "ORBIT_SOLVERS", "ROUTES",
           "VELOCITIES", "CONVENTIONS"]

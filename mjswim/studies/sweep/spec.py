"""What a sweep keeps fixed (:class:`Sweep`), and the swimmer it describes at each grid point
as a :class:`mjswim.cases.Case`, the one description every route takes."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields

from ...forcing import Forcing
from ...params import VARIANTS, ParameterError, Params, preset, preset_with
from ...models.trajectory import StateSettings
from ...settings import MOBILITIES, ROUTES, WALL_MOBILITIES, OrbitSettings, RunSettings, check_choice
from . import columns
from .errors import SweepError
from .fields import field_problem, with_field
from .grid import (PARAM_NAMES, PASSIVE_ARM, PASSIVE_NAMES, PLACEMENT_NAMES, SWEEP_VARIANTS,
                   SWEEPABLE, SWIMMER, Axis, grid_points)

#: Options each route takes, checked when a Sweep is made: ode, the OrbitSettings fields;
#: mujoco, the RunSettings fields but the mobility (the Sweep's own) and the force path (chosen
#: as every MuJoCo command chooses it: the plugins where they can be built); trajectory, the
#: StateSettings fields.  A new field of any is an option here without a second list.
ROUTE_OPTIONS = {
    "theory": (),
    "ode": tuple(f.name for f in fields(OrbitSettings)),
    "mujoco": tuple(f.name for f in fields(RunSettings) if f.name not in ("mobility", "force_path")),
    "trajectory": tuple(f.name for f in fields(StateSettings)),
}
PHASE_CONVENTION = "arm 2 advanced: sigma~_2(t*) -> sigma~_2(t* + phase)"


@dataclass(frozen=True)
class Sweep:
    """Everything a sweep keeps fixed.

    ``variant``: one of the paper's swimmers (``two-muscle``, ``muscle-spring``), the passive
    arm (``passive-arm``) or a swimmer file (``swimmer``, the file in ``swimmer`` as
    :meth:`mjswim.swimmers.SwimmerSpec.as_dict` gives it, ``name`` its name for the record).
    ``base`` holds the fixed overrides of the defaults: for the paper's swimmers the PARAMS of
    the variant's table at omega = 1 (``Js``, ``Jp``, ``K``, ``H``, ``alpha``, ``lambda1``) and
    ``omega``; for the passive arm fields of :class:`~mjswim.models.passive_arm.PassiveArmParams`
    (:data:`PASSIVE_NAMES`); nothing for a file.  ``forcing``: the paper's swimmers' base
    forcing that the swept a1..b2, phase modify.  ``eps``: the amplitude of the active tension
    where it is not swept (None: the paper's 0.7; the passive arm has none; a file needs one
    only with a muscle).  ``mobility`` None: ``oseen`` (a file: the file's).  ``options``: the
    route's settings (:data:`ROUTE_OPTIONS`).
    """

    route: str
    variant: str
    eps: float | None = None
    base: dict = field(default_factory=dict)
    forcing: Forcing | None = None
    mobility: str | None = None
    options: dict = field(default_factory=dict)
    swimmer: dict | None = None
    name: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.route not in ROUTES:
            raise SweepError(f"route={self.route!r}: choose one of {', '.join(ROUTES)}")
        if self.variant not in SWEEP_VARIANTS:
            raise SweepError(f"variant={self.variant!r}: choose one of {', '.join(SWEEP_VARIANTS)}")
        if self.route == "trajectory" and self.variant != SWIMMER:
            raise SweepError("the trajectory route classifies a swimmer file's state above a wall: "
                             "give --swimmer NAME|FILE with --mobility rpy-wall or oseen-wall")
        if self.variant == SWIMMER:
            self._init_swimmer()
        elif self.variant == PASSIVE_ARM:
            self._init_passive_arm()
        else:
            self._init_paper()
        self._check_options()

    def _init_paper(self) -> None:
        unknown = set(self.base) - set(PARAM_NAMES)
        if unknown:
            raise SweepError(f"unknown base parameter(s) {sorted(unknown)}: choose from "
                             f"{', '.join(PARAM_NAMES)}")
        if self.forcing is None:
            from ...forcing import table_forcing
            object.__setattr__(self, "forcing", table_forcing(self.variant))
        base = {k: float(v) for k, v in self.base.items() if v is not None}
        base.setdefault("omega", 1.0)
        object.__setattr__(self, "base", base)
        if self.eps is None:
            from ...params import TABLE_EPS
            object.__setattr__(self, "eps", TABLE_EPS)
        object.__setattr__(self, "mobility", self.mobility or "oseen")
        if self.variant == "two-muscle" and "H" in base:
            raise SweepError("H is the passive spring of the muscle-spring variant; the two-muscle "
                             "swimmer has none (drop it or use --variant muscle-spring)")

    def _init_passive_arm(self) -> None:
        unknown = set(self.base) - set(PASSIVE_NAMES)
        if unknown:
            raise SweepError(f"unknown base parameter(s) {sorted(unknown)} of the passive arm: "
                             f"choose from {', '.join(PASSIVE_NAMES)}")
        if self.eps is not None:
            raise SweepError("the passive arm has no eps: its stroke amplitude is d2 (give it in "
                             "base, or sweep it)")
        if self.forcing is not None:
            raise SweepError("the passive arm has no forcing: its arm 2 is prescribed (d2, phi2)")
        base = {k: float(v) for k, v in self.base.items() if v is not None}
        object.__setattr__(self, "base", base)     # checked with the grid: check_axes
        object.__setattr__(self, "mobility", self.mobility or "oseen")

    def _init_swimmer(self) -> None:
        from ...swimmers import swimmer_from_dict

        if not isinstance(self.swimmer, dict):
            raise SweepError("variant 'swimmer' needs the swimmer file (swimmer=SwimmerSpec.as_dict())")
        if self.route == "theory":
            raise SweepError("the theory route is the leading order of the paper's swimmers and "
                             "the passive arm; a swimmer file sweeps through --route ode or mujoco")
        if self.base or self.forcing is not None:
            raise SweepError("a swimmer file's sweep takes no base parameters or forcing: the file "
                             "holds them (sweep its fields by path)")
        spec = swimmer_from_dict(self.swimmer).with_mobility(self.mobility)
        object.__setattr__(self, "mobility", spec.mobility)
        object.__setattr__(self, "swimmer", json.loads(json.dumps(spec.as_dict())))
        if self.route == "trajectory":
            if spec.mobility not in WALL_MOBILITIES:
                raise SweepError(f"the trajectory route classifies the state above a wall, and "
                                 f"the mobility is {spec.mobility} (free space): give --mobility "
                                 f"{' or '.join(WALL_MOBILITIES)}")
            if len(spec.groups) > 1:
                raise SweepError(f"the trajectory route classifies one swimmer's state above the "
                                 f"wall; this file holds {len(spec.groups)} (use mjswim trajectory)")

    def _check_options(self) -> None:
        """A misspelt or invalid route option is an error now, not a column of failed rows;
        the options kept are those that differ from the settings' defaults."""
        check_choice("mobility", self.mobility, MOBILITIES)
        allowed = ROUTE_OPTIONS[self.route]
        unknown = sorted(set(self.options) - set(allowed))
        if unknown:
            choices = ", ".join(allowed) if allowed else "none"
            raise SweepError(f"option {unknown[0]!r} does not apply to the {self.route} route "
                             f"(its options: {choices})")
        if self.route != "theory":
            # The file records what changes the numbers: the fields that differ from the
            # defaults, as the settings hold them (extrapolation='none' is levels=1 too).
            kind = {"ode": OrbitSettings, "mujoco": RunSettings,
                    "trajectory": StateSettings}[self.route]
            default = kind().as_dict()
            given = kind(**self.options).as_dict()
            object.__setattr__(self, "options", {k: v for k, v in given.items()
                                                 if k in allowed and v != default[k]})

    # -- what varies ---------------------------------------------------------------------------
    def name_problem(self, name: str) -> str | None:
        """Why ``name`` cannot be swept for this swimmer, or None."""
        if self.variant == PASSIVE_ARM:
            if name in PASSIVE_NAMES:
                return None
            hint = " (its stroke amplitude is d2)" if name == "eps" else ""
            return (f"cannot sweep {name!r} for the passive-arm swimmer{hint}; choose from "
                    f"{', '.join(PASSIVE_NAMES)}")
        if self.variant == SWIMMER:
            if name == "eps":
                if self.swimmer_spec().muscles:
                    return None
                return "cannot sweep 'eps': this swimmer file has no muscle arm"
            if name in PLACEMENT_NAMES:
                return self._placement_problem(name)
            return field_problem(self.swimmer, name)
        return None if name in SWEEPABLE else f"cannot sweep {name!r}; choose from {', '.join(SWEEPABLE)}"

    def _placement_problem(self, name: str) -> str | None:
        """Why a swimmer file's ``height`` or ``tilt`` cannot be swept, or None."""
        spec = self.swimmer_spec()
        if self.mobility not in WALL_MOBILITIES:
            return (f"cannot sweep {name!r}: it places the swimmer above a wall and the mobility "
                    f"is {self.mobility} (free space, where a rigid move changes nothing); give "
                    f"--mobility {' or '.join(WALL_MOBILITIES)}")
        if len(spec.groups) > 1:
            return (f"cannot sweep {name!r}: the file holds {len(spec.groups)} swimmers and it "
                    "places one")
        return None

    def outputs(self) -> tuple[str, ...]:
        """The output columns (:func:`mjswim.studies.sweep.columns.outputs`)."""
        return columns.outputs(self.route, self.variant)

    def never_filled(self) -> tuple[str, ...]:
        """The outputs this sweep leaves empty at every point
        (:func:`mjswim.studies.sweep.columns.never_filled`)."""
        return columns.never_filled(self.route, self.mobility)

    def check_axes(self, axes: list[Axis]) -> None:
        """Raise for a grid this sweep cannot take (before anything runs)."""
        names = [a.name for a in axes]
        if not axes:
            raise SweepError("nothing to sweep: give at least one --param NAME=START:STOP:COUNT")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise SweepError(f"--param given twice for {', '.join(sorted(dup))}")
        for n in names:
            problem = self.name_problem(n)
            if problem:
                raise SweepError(f"--param {n}: {problem}")
        both = sorted(set(names) & (set(self.base) - {"omega"}))
        if both:
            raise SweepError(f"{both[0]} is both fixed (base) and swept: drop one")
        if self.variant == PASSIVE_ARM:
            self._check_fixed_values(axes)
            return
        if self.variant == SWIMMER:
            self._check_eps(axes)
            return
        if self.variant == "two-muscle" and "H" in names:
            raise SweepError("cannot sweep H for the two-muscle swimmer (it has no passive spring): "
                             "use --variant muscle-spring")
        if self.variant == "muscle-spring":
            bad = [n for n in ("a1", "b1") if n in names]
            if bad:
                raise SweepError(f"cannot sweep {', '.join(bad)} for the muscle-spring swimmer: arm 1 "
                                 "is the passive spring; its muscle is arm 2 (a2, b2)")
        self._check_eps(axes)
        self._check_fixed_values(axes)

    def _check_fixed_values(self, axes: list[Axis]) -> None:
        """Refuse fixed values no grid point can use.  They are fine if they make a valid swimmer
        with the defaults; if not, they may still be with the swept values (a small lambda1 with
        a swept alpha: the default alpha is what clashes), so they are refused only if no grid
        point makes a valid swimmer either.  A grid point that is invalid while the fixed values
        are fine becomes an error row, as a point that fails to compute does."""
        make = self.passive_params if self.variant == PASSIVE_ARM else self.build
        try:
            make({})
            return
        except ParameterError as err:
            first = err
        for point in grid_points(axes):
            try:
                make(point)
                return
            except ParameterError:
                pass
        raise first

    def _check_eps(self, axes: list[Axis]) -> None:
        """eps swept: every value > 0.  Fixed: a swimmer file's given where the file has a
        muscle and refused where it has none (:func:`mjswim.cases.file_case`, the check of
        every command), and > 0."""
        # eps = 0 is refused as by every command: no active tension, the swimmer stays at rest
        # and zeta, eta are undefined.
        for axis in axes:
            if axis.name == "eps":
                if not all(v > 0 for v in axis.grid()):
                    raise SweepError(f"--param eps: every value must be > 0 (eps = 0 is no active "
                                     f"tension: the swimmer stays at rest), got {axis.grid().min():g}")
                return
        if self.variant == SWIMMER:
            from ...cases import file_case

            file_case(self.swimmer_spec(), self.eps)
        if self.eps is not None and not (math.isfinite(self.eps) and self.eps > 0):
            raise SweepError(f"eps={self.eps!r} must be > 0 (eps = 0 is no active tension: the "
                             "swimmer stays at rest)")

    # -- one point -----------------------------------------------------------------------------
    def case(self, point: dict):
        """The swimmer at one grid point, as the one description every route takes
        (:class:`mjswim.cases.Case`; its spec under the sweep's mobility).  An invalid point
        raises the :class:`~mjswim.errors.ParameterError` that names what is wrong."""
        from ... import cases

        if self.variant == PASSIVE_ARM:
            return cases.passive_arm_case(self.passive_params(point), self.mobility)
        if self.variant == SWIMMER:
            spec = self.swimmer_spec(point)
            eps = float(point["eps"]) if "eps" in point else self.eps
            return cases.file_case(spec, eps if spec.muscles else None)
        params, forcing, eps = self.build(point)
        omega = float(point.get("omega", self.base["omega"]))
        return cases.paper_case(params, forcing, eps, self.mobility, omega)

    def build(self, point: dict) -> tuple[Params, Forcing, float]:
        """(params at the point's omega, forcing, eps) for one grid point (the paper's swimmers)."""
        values = dict(self.base)
        values.update({k: v for k, v in point.items() if k in PARAM_NAMES})
        omega = values.pop("omega")
        params = preset_with(self.variant, omega=omega, **values)
        forcing = self.forcing
        coeffs = {k: point[k] for k in ("a1", "b1", "a2", "b2") if k in point}
        if coeffs:
            first = forcing.coefficients(1)
            c = {"a1": first[0, 0], "b1": first[0, 1], "a2": first[1, 0], "b2": first[1, 1]}
            c.update(coeffs)
            rest = [[(j, a, b) for j, a, b in arm if j != 1] for arm in forcing.arms]
            forcing = Forcing(arm1=[(1, c["a1"], c["b1"])] + rest[0],
                              arm2=[(1, c["a2"], c["b2"])] + rest[1])
        if "phase" in point:
            forcing = advance_arm2(forcing, point["phase"])
        eps = float(point.get("eps", self.eps))
        return params, forcing, eps

    def passive_params(self, point: dict | None = None):
        """The passive arm's :class:`~mjswim.models.passive_arm.PassiveArmParams` at a grid point."""
        from ...models.passive_arm import PassiveArmParams

        return PassiveArmParams(**{**self.base, **(point or {})})

    def swimmer_spec(self, point: dict | None = None):
        """The swimmer file's :class:`~mjswim.swimmers.SwimmerSpec` at a grid point (its fields
        set; checked: an invalid value is a ParameterError naming the field), under the sweep's
        mobility; a point's ``height`` and ``tilt`` then place it above the wall
        (:meth:`~mjswim.swimmers.SwimmerSpec.placed`)."""
        from ...swimmers import swimmer_from_dict

        data = self.swimmer
        point = point or {}
        for name, value in point.items():
            if name != "eps" and name not in PLACEMENT_NAMES:
                data = with_field(data, name, value)
        try:
            spec = swimmer_from_dict(data, self.name).with_mobility(self.mobility)
            if any(n in point for n in PLACEMENT_NAMES):
                spec = spec.placed(point.get("height"), point.get("tilt"))
            return spec
        except ParameterError as err:
            raise ParameterError(f"the swimmer file at this point: {err}") from None

    # -- the record ----------------------------------------------------------------------------
    def signature(self, swept=()) -> dict:
        """What must match for a file to be resumed, with the grid's ``swept`` names: what a
        point takes from the sweep rather than from its grid values.  A swept name is not in it
        (eps ``None``, base without it; a swimmer file's swept fields ``None``)."""
        swept = set(swept)
        eps = None if "eps" in swept else self.eps
        out = {"route": self.route, "variant": self.variant, "eps": eps,
               "base": {k: v for k, v in sorted(self.base.items()) if k not in swept},
               "forcing": None if self.forcing is None else self.forcing.as_dict(),
               "mobility": self.mobility, "options": dict(sorted(self.options.items()))}
        if self.variant == SWIMMER:
            data = {k: v for k, v in self.swimmer.items() if k != "description"}
            for name in sorted(swept - {"eps"} - set(PLACEMENT_NAMES)):
                data = with_field(data, name, None)
            out["swimmer"] = data
        return out

    def fixed(self, swept=()) -> dict:
        """Every sweepable value that is the same at all points, with the grid's ``swept``
        names: for the paper's swimmers the PARAMS (at omega = 1: Js, Jp, K, H scale as
        1/omega), omega, eps, the first harmonic's a1..b2 and phase (0: arm 2 not advanced);
        for the passive arm its parameters; for a file eps (its fields are in ``swimmer``)."""
        swept = set(swept)
        if self.variant == SWIMMER:
            return {"eps": self.eps} if self.eps is not None and "eps" not in swept else {}
        if self.variant == PASSIVE_ARM:
            from dataclasses import fields as dc_fields

            from ...models.passive_arm import PassiveArmParams

            defaults = {f.name: f.default for f in dc_fields(PassiveArmParams)}
            return {n: self.base.get(n, defaults[n]) for n in PASSIVE_NAMES if n not in swept}
        table = preset(self.variant).as_dict()
        out = {}
        for n in PARAM_NAMES:
            if n in swept or (n == "H" and table["H"] is None):
                continue
            if n in self.base:
                out[n] = self.base[n]
            else:
                value = table[n]
                out[n] = value[0] if isinstance(value, list) and value[0] == value[1] else value
        if "eps" not in swept:
            out["eps"] = self.eps
        first = self.forcing.coefficients(1)
        coeffs = {"a1": first[0, 0], "b1": first[0, 1], "a2": first[1, 0], "b2": first[1, 1]}
        arms = ("a2", "b2") if self.variant == "muscle-spring" else ("a1", "b1", "a2", "b2")
        out.update({n: float(coeffs[n]) for n in arms if n not in swept})
        if "phase" not in swept:
            out["phase"] = 0.0
        return out

    def notes(self) -> dict:
        """What the file's meta line says of conventions (the paper's swimmers' phase)."""
        return {"phase_convention": PHASE_CONVENTION} if self.variant in VARIANTS else {}


def advance_arm2(forcing: Forcing, phase: float) -> Forcing:
    """The forcing with sigma~_2(t*) replaced by sigma~_2(t* + phase) (phase in radians)."""
    arm2 = []
    for j, a, b in forcing.arm2:
        c, s = math.cos(j * phase), math.sin(j * phase)
        # a sin(j(t+p)) + b cos(j(t+p)) = (a c - b s) sin(jt) + (a s + b c) cos(jt)
        arm2.append((j, a * c - b * s, a * s + b * c))
    return Forcing(arm1=forcing.arm1, arm2=tuple(arm2))


__all__ = ["Sweep", "ROUTE_OPTIONS", "advance_arm2", "PHASE_CONVENTION"]

"""Parameter sweeps: a grid of parameters and forcing coefficients through any route.

A sweep is a :class:`Sweep` (what is fixed: route, variant, base parameters and forcing, eps,
mobility, route options) and a list of :class:`Axis` (what varies, ``NAME=START:STOP:COUNT``).
Each grid point is evaluated by :func:`evaluate_point` — a pure function of picklable values, so
it runs the same in this process, in a :class:`concurrent.futures.ProcessPoolExecutor` or on a
Dask cluster — and gives one CSV row:

    swept inputs..., delta_x, work, zeta, eta, route extras..., error

Output columns are named as ``mjswim ode --json`` names them: ``delta_x`` is the paper's
velocity formula (eq. ODEsystem3; ``zeta`` and ``eta`` are computed from it), ``delta_x_oseen``
the exact mean of the sphere velocities (``eta_oseen`` from it).  The MuJoCo route measures the
centroid, i.e. the exact mean: it fills ``delta_x_oseen`` and ``eta_oseen`` and leaves
``delta_x``, ``zeta`` and ``eta`` empty (:data:`ABSENT`), so that two routes side by side
compare the same quantity.  An empty cell: the route does not compute that column; ``nan``: the
point failed or the value is undefined.

The CSV starts with ``#`` comment lines holding the metadata as JSON (``# meta: {...}``); the
first non-comment line is the header (``pandas.read_csv(path, comment="#")`` reads it).  The
file is rewritten atomically (a temporary file, then a rename) as points finish: a reader, or
an interrupted or killed sweep, finds the previous complete file or the new one, never a torn
row.  Rewrites are spaced so that they take at most ~5 % of the run (for orbits and MuJoCo
runs, that is after every point); on Ctrl-C or SIGTERM the rows computed so far are written
before the sweep stops, so an interrupted sweep loses nothing (only SIGKILL or a power cut can
lose the rows since the last rewrite).  A rerun skips the points already in the file
(:func:`run_sweep`): with the same settings and another grid it adds the new points and
records that grid in the meta line (``extended``); any other difference is refused, named.

A point that fails with one of the package's own errors (spheres collide, no periodic orbit,
invalid parameters: :class:`~mjswim.errors.MjswimError`) gives a row with NaN metrics and the
reason in ``error``; the sweep goes on.  Any other exception is a bug and stops the sweep.

Swept names (all dimensionless, as in the paper):

* PARAMS: ``omega`` (Js, Jp, K, H scale as 1/omega, :meth:`Params.at_frequency`), ``Js``,
  ``Jp``, ``K`` (both muscle arms), ``H``, ``alpha``, ``lambda1``;
* ``eps``, the amplitude of the active tension;
* FORCING (first harmonic, eqs. sigmatilde1-sigmatilde2): ``a1``, ``b1``, ``a2``, ``b2``, and
  ``phase``: arm 2's forcing advanced by ``phase`` radians, sigma~_2(t*) -> sigma~_2(t* + phase)
  (harmonic j of arm 2 is rotated by j * phase).

Two more kinds of swimmer (``variant``):

* ``"passive-arm"``, the 2015 swimmer (:mod:`mjswim.models.passive_arm`), swept over
  :data:`PASSIVE_NAMES` (H, damping, d2, phi2, alpha, lambda1) through the same three routes
  (theory: leading order in d2; ode: its one-state orbit; mujoco: the swimmer-file route on
  :func:`mjswim.models.passive_arm.swimmer_spec`) with the same output columns; the mujoco route
  leaves empty what it does not measure (:func:`absent_columns`).
* ``"swimmer"``, a swimmer file (:mod:`mjswim.swimmers`; ``Sweep.swimmer`` holds it as
  :meth:`~mjswim.swimmers.SwimmerSpec.as_dict` gives it), through the ode route
  (:func:`mjswim.models.beads.periodic_orbit`) or the mujoco route
  (:func:`mjswim.engine.bead_multibody.simulate_swimmer`), swept over ``eps`` (files with a muscle)
  and any numeric field of the file named by its path (:func:`field_path`):
  ``spheres[i].radius``, ``spheres[i].position[k]``, ``arms[k].rest`` / ``stiffness`` /
  ``damping`` (spring), ``arms[k].rest`` / ``Js`` / ``Jp`` / ``K`` / ``forcing[h][1]`` /
  ``forcing[h][2]`` (muscle: a_j, b_j of its harmonic h); not a prescribed arm's rest,
  amplitude or phase, nor the position of a sphere it joins, since the file's positions must
  agree with the stroke at t* = 0 (:func:`field_problem`).  Outputs :data:`SWIMMER_METRICS`
  (distance, angle, the displacement's and the rotation's components, work) and the route's
  :data:`SWIMMER_EXTRAS`.  A value that makes the file invalid (spheres that overlap) gives an
  error row naming the field, as any failing point does.
"""

from __future__ import annotations

import copy
import csv
import io
import itertools
import json
import math
import os
import re
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from ..errors import MjswimError
from ..files import atomic_write, terminate_as_interrupt
from ..forcing import Forcing
from ..params import VARIANTS, ParameterError, Params, preset, preset_with
from ..settings import MOBILITIES, ROUTES, OrbitSettings, RunSettings, check_choice
PARAM_NAMES = ("omega", "Js", "Jp", "K", "H", "alpha", "lambda1")
FORCING_NAMES = ("a1", "b1", "a2", "b2", "phase")
SWEEPABLE = PARAM_NAMES + ("eps",) + FORCING_NAMES
#: The passive-arm swimmer's swept names (the fields of mjswim.models.passive_arm.PassiveArmParams).
PASSIVE_ARM = "passive-arm"
PASSIVE_NAMES = ("H", "damping", "d2", "phi2", "alpha", "lambda1")
#: A swimmer file's sweep (Sweep.swimmer holds the file).
SWIMMER = "swimmer"
#: Every kind of swimmer a sweep takes.
SWEEP_VARIANTS = VARIANTS + (PASSIVE_ARM, SWIMMER)
METRICS = ("delta_x", "work", "zeta", "eta")
EXTRAS = {
    # theory: metrics at order eps^2; max_re_eig < 0 is the linear stability of rest.
    "theory": ("delta_x_oseen", "eta_oseen", "max_re_eigenvalue"),
    # ode: the steady orbit; max_floquet = max |Floquet multiplier| (< 1: stable),
    # min_arm = shortest arm length over the orbit (spheres touch at 2 alpha).
    # continued = 1: Newton from rest failed and the orbit was reached by continuation in eps.
    "ode": ("delta_x_oseen", "eta_oseen", "max_floquet", "min_arm", "newton_iterations",
            "continued"),
    # mujoco: delta_x_oseen is the centroid displacement extrapolated to St -> 0 (the exact
    # mean, as the ode route's delta_x_oseen); work from the extrapolated tensions and arm
    # lengths; delta_x_raw (one run at St, dt) and reference_delta_x (the reduced model's
    # delta_x_oseen) are exact means too.
    "mujoco": ("delta_x_oseen", "eta_oseen", "delta_x_error", "delta_x_raw", "reference_delta_x",
               "relative_error", "loop_error", "steps"),
}
#: Columns a route does not compute: left empty.  MuJoCo has no counterpart of the paper's
#: velocity formula (delta_x), nor of zeta and eta, which are defined from it.
ABSENT = {"theory": (), "ode": (), "mujoco": ("delta_x", "zeta", "eta")}
#: A swimmer file's outputs on both routes: displacement and rotation (a rotation vector,
#: radians) per period in the swimmer's frame, their norms, and W of the active elements.
SWIMMER_METRICS = ("distance", "angle", "displacement_x", "displacement_y", "displacement_z",
                   "rotation_x", "rotation_y", "rotation_z", "work")
SWIMMER_EXTRAS = {
    # ode: zeta = W / distance, eta = 3 sum(a_i) distance^2 / W, max |shape Floquet multiplier|.
    "ode": ("zeta", "eta", "max_floquet", "newton_iterations"),
    # mujoco: extrapolation error estimates (max over the components), the overdamped orbit's
    # distance and angle it started from, and the relative errors of the norms against them.
    "mujoco": ("displacement_error", "rotation_error", "reference_distance", "reference_angle",
               "distance_relative_error", "angle_relative_error", "steps"),
}
#: Columns left empty by the passive arm's and the swimmer files' routes.  Their MuJoCo route
#: measures the centroid and the rotation (the exact mean: delta_x_oseen, and the measures built
#: on it) and W, but not the paper's velocity formula, nor a shape-loop comparison (loop_error).
_ABSENT_MORE = {
    PASSIVE_ARM: {"theory": (), "ode": (), "mujoco": ("delta_x", "zeta", "eta", "loop_error")},
    SWIMMER: {"ode": (), "mujoco": ()},
}


def absent_columns(route: str, variant: str) -> tuple[str, ...]:
    """The output columns ``route`` leaves empty for swimmers of ``variant``."""
    return _ABSENT_MORE.get(variant, ABSENT)[route]
#: Options each route takes, checked when a Sweep is made: ode, keyword arguments of
#: reduced.periodic_orbit (the OrbitSettings fields); mujoco, the RunSettings fields of
#: simulate.simulate but the mobility (the Sweep's own) and the force path (chosen as every
#: MuJoCo command chooses it: the plugins where they can be built).
ROUTE_OPTIONS = {
    "theory": (),
    "ode": tuple(f.name for f in fields(OrbitSettings)),
    "mujoco": tuple(f.name for f in fields(RunSettings) if f.name not in ("mobility", "force_path")),
}
FORMAT = "mjswim-sweep"
FORMAT_VERSION = 2
#: Versions this module reads (version 1: the mujoco route's centroid was in delta_x).
READABLE_VERSIONS = (1, 2)
#: Significant digits used to recognise a point already in the file.
KEY_DIGITS = 12


class SweepError(ParameterError):
    """A sweep that cannot run as specified (bad --param, unknown name, mismatched file)."""


class SchedulerError(MjswimError, RuntimeError):
    """The Dask scheduler cannot be used (not installed, not reachable)."""


# -- fields of a swimmer file ----------------------------------------------------------------------

_FIELD = re.compile(r"^(spheres|arms)\[(\d+)\]\.([A-Za-z_]\w*)((?:\[\d+\])*)$")
#: The numeric fields of each arm kind that a sweep may vary.
ARM_FIELDS = {"spring": ("rest", "stiffness", "damping"), "muscle": ("rest", "Js", "Jp", "K"),
              "prescribed": ()}
FIELD_EXAMPLES = "e.g. arms[2].stiffness, spheres[0].radius, spheres[1].position[0]"


def field_path(name: str) -> tuple:
    """The keys of a swimmer file's field ``name`` (``arms[2].stiffness`` -> ``("arms", 2,
    "stiffness")``), or a SweepError if ``name`` is not written as a field path."""
    m = _FIELD.match(name)
    if m is None:
        raise SweepError(f"{name!r} is not a field of a swimmer file: write spheres[I].FIELD or "
                         f"arms[K].FIELD ({FIELD_EXAMPLES})")
    tail = tuple(int(k) for k in re.findall(r"\[(\d+)\]", m.group(4)))
    return (m.group(1), int(m.group(2)), m.group(3)) + tail


def field_problem(swimmer: dict, name: str) -> str | None:
    """Why ``name`` is not a field of ``swimmer`` (a file as SwimmerSpec.as_dict gives it) that
    a sweep can vary, or None if it is."""
    try:
        top, i, key, *tail = field_path(name)
    except SweepError as err:
        return str(err)
    items = swimmer[top]
    if i >= len(items):
        return (f"{name}: the swimmer has {len(items)} {top} (indices 0 to {len(items) - 1})")
    item, where = items[i], f"{top}[{i}]"
    if top == "spheres":
        if key == "radius" and not tail:
            return None
        if key == "position" and len(tail) == 1 and tail[0] < 3:
            fixed = [k for k, arm in enumerate(swimmer["arms"])
                     if arm["kind"] == "prescribed" and i in arm["spheres"]]
            if fixed:
                return (f"{name}: sphere {i} is joined by the prescribed arms[{fixed[0]}], whose "
                        "length at t* = 0 fixes where it is: write one file per configuration "
                        "instead")
            return None
        return f"{name}: a sphere's numeric fields are radius and position[0], [1], [2]"
    kind = item["kind"]
    if kind == "prescribed" and key in ("rest", "amplitude", "phase") and not tail:
        return (f"{name}: a prescribed arm's rest, amplitude and phase fix its length at t* = 0, "
                "which the file's positions must match: write one file per stroke instead")
    if kind == "muscle" and key == "forcing":
        if len(tail) == 2 and tail[0] < len(item["forcing"]) and tail[1] in (1, 2):
            return None
        return (f"{name}: {where}.forcing[h][1] and [h][2] are a_j and b_j of its harmonic h "
                f"(h from 0 to {len(item['forcing']) - 1}; [h][0] is the index j)")
    if key in ARM_FIELDS[kind] and not tail:
        return None
    fields_ = list(ARM_FIELDS[kind]) + (["forcing[h][1]", "forcing[h][2]"] if kind == "muscle" else [])
    return (f"{name}: not a numeric field of {where}, a {kind} arm (its fields to sweep: "
            f"{', '.join(fields_) or 'none'})")


def with_field(swimmer: dict, name: str, value: float) -> dict:
    """A copy of the file ``swimmer`` with field ``name`` set to ``value``."""
    out = copy.deepcopy(swimmer)
    keys = field_path(name)
    node = out
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = float(value)
    return out


def _is_field_name(name: str) -> bool:
    return _FIELD.match(name) is not None


# -- the grid ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Axis:
    """One swept input: ``count`` values from ``start`` to ``stop`` (log-spaced if ``log``),
    or an explicit list ``values``."""

    name: str
    start: float
    stop: float
    count: int
    log: bool = False
    values: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.name not in SWEEPABLE + PASSIVE_NAMES and not _is_field_name(self.name):
            raise SweepError(f"cannot sweep {self.name!r}: choose from {', '.join(SWEEPABLE)} (the "
                             f"passive arm: {', '.join(PASSIVE_NAMES)}; a swimmer file: a field "
                             f"path, {FIELD_EXAMPLES})")
        if self.values is None:
            if not isinstance(self.count, int) or self.count < 1:
                raise SweepError(f"{self.name}: COUNT={self.count!r} must be an integer >= 1")
            for label, v in (("START", self.start), ("STOP", self.stop)):
                if not math.isfinite(v):
                    raise SweepError(f"{self.name}: {label}={v!r} must be a finite number")
            if self.log and not (self.start > 0 and self.stop > 0):
                raise SweepError(f"--log {self.name}: START and STOP must be > 0 for a log-spaced "
                                 f"axis (got {self.start:g}:{self.stop:g})")
        elif self.log and any(v <= 0 for v in self.values):
            raise SweepError(f"--log {self.name}: all values must be > 0")

    def grid(self) -> np.ndarray:
        if self.values is not None:
            return np.array(self.values, float)
        if self.count == 1:
            return np.array([self.start])
        space = np.geomspace if self.log else np.linspace
        return space(self.start, self.stop, self.count)

    def as_dict(self) -> dict:
        d = {"name": self.name, "log": self.log}
        if self.values is not None:
            d["values"] = list(self.values)
        else:
            d.update(start=self.start, stop=self.stop, count=self.count)
        return d


def _paper_name_problem(name: str) -> str | None:
    return None if name in SWEEPABLE else f"cannot sweep {name!r}; choose from {', '.join(SWEEPABLE)}"


def _known_name_problem(name: str) -> str | None:
    """Any name some sweep takes (the sweep itself checks its own: Sweep.check_axes)."""
    if name in SWEEPABLE + PASSIVE_NAMES or _is_field_name(name):
        return None
    return (f"cannot sweep {name!r}; choose from {', '.join(SWEEPABLE)} (the passive arm: "
            f"{', '.join(PASSIVE_NAMES)}; a swimmer file: a field path, {FIELD_EXAMPLES})")


def parse_axis(text: str, log_names: Iterable[str] = (),
               name_problem: Callable[[str], str | None] | None = None) -> Axis:
    """``NAME=START:STOP:COUNT`` (or ``NAME=V1,V2,...``) -> :class:`Axis`.  ``name_problem``:
    why NAME cannot be swept, or None (default: any name some sweep takes, left to
    :meth:`Sweep.check_axes`; a sweep's own check: :meth:`Sweep.name_problem`)."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise SweepError(f"--param {text!r}: expected NAME=START:STOP:COUNT, e.g. eps=0.1:0.7:7, "
                         "or NAME=V1,V2,... ")
    problem = (name_problem or _known_name_problem)(name)
    if problem:
        raise SweepError(f"--param {text!r}: {problem}")
    log = name in set(log_names)
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise SweepError(f"--param {text!r}: expected NAME=START:STOP:COUNT (three fields "
                             f"separated by ':'), got {len(parts)}")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise SweepError(f"--param {text!r}: START and STOP must be numbers")
        try:
            count = int(parts[2])
        except ValueError:
            raise SweepError(f"--param {text!r}: COUNT={parts[2]!r} must be an integer >= 1")
        return Axis(name, start, stop, count, log)
    try:
        values = tuple(float(v) for v in spec.split(","))
    except ValueError:
        raise SweepError(f"--param {text!r}: expected NAME=START:STOP:COUNT or a comma-separated "
                         "list of numbers")
    if not all(math.isfinite(v) for v in values):
        raise SweepError(f"--param {text!r}: values must be finite")
    return Axis(name, values[0], values[-1], len(values), log, values)


def grid_points(axes: list[Axis]) -> list[dict]:
    """The Cartesian product of the axes, the last varying fastest, as dicts name -> value."""
    names = [a.name for a in axes]
    return [dict(zip(names, (float(v) for v in combo)))
            for combo in itertools.product(*(a.grid() for a in axes))]


# -- what is fixed -------------------------------------------------------------------------------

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
    (None: the paper's 0.7; the passive arm has none; a file needs one only with a muscle).
    ``mobility`` None: ``oseen`` (a file: the file's).  ``options``: the route's settings
    (:data:`ROUTE_OPTIONS`).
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
            raise SweepError(f"unknown base parameter(s) {sorted(unknown)}: choose from {', '.join(PARAM_NAMES)}")
        if self.forcing is None:
            from ..forcing import table_forcing
            object.__setattr__(self, "forcing", table_forcing(self.variant))
        base = {k: float(v) for k, v in self.base.items() if v is not None}
        base.setdefault("omega", 1.0)
        object.__setattr__(self, "base", base)
        if self.eps is None:
            from ..params import TABLE_EPS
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
        from ..swimmers import swimmer_from_dict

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
        if self.eps is not None:
            if not spec.muscles:
                raise SweepError("eps scales the muscles' forcing: this swimmer file has no muscle "
                                 "arm; drop it")
            if not (math.isfinite(self.eps) and self.eps > 0):
                raise SweepError(f"eps={self.eps!r} must be > 0 (eps = 0 is no active tension)")

    def _check_options(self) -> None:
        """A misspelt or invalid route option is an error now, not a column of failed rows."""
        check_choice("mobility", self.mobility, MOBILITIES)
        allowed = ROUTE_OPTIONS[self.route]
        unknown = sorted(set(self.options) - set(allowed))
        if unknown:
            choices = ", ".join(allowed) if allowed else "none"
            raise SweepError(f"option {unknown[0]!r} does not apply to the {self.route} route "
                             f"(its options: {choices})")
        if self.route == "ode":
            OrbitSettings(**self.options)
        elif self.route == "mujoco":
            RunSettings(**self.options)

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
            return field_problem(self.swimmer, name)
        return _paper_name_problem(name)

    def outputs(self) -> tuple[str, ...]:
        if self.variant == SWIMMER:
            return SWIMMER_METRICS + SWIMMER_EXTRAS[self.route] + ("error",)
        return METRICS + EXTRAS[self.route] + ("error",)

    def absent(self) -> tuple[str, ...]:
        """The outputs this sweep's route leaves empty (:func:`absent_columns`)."""
        return absent_columns(self.route, self.variant)

    def check_axes(self, axes: list[Axis]) -> None:
        """Raise for a grid this variant cannot take (before anything runs)."""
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
        if self.variant == PASSIVE_ARM:
            self._check_fixed_values(axes)
            return
        if self.variant == SWIMMER:
            if "eps" in names:
                self._check_eps_axis(axes)
            elif self.swimmer_spec().muscles and self.eps is None:
                raise SweepError("this swimmer file has muscle arms: give eps (--eps), or sweep it "
                                 "(--param eps=...)")
            return
        if self.variant == "two-muscle" and "H" in names:
            raise SweepError("cannot sweep H for the two-muscle swimmer (it has no passive spring): "
                             "use --variant muscle-spring")
        if self.variant == "muscle-spring":
            bad = [n for n in ("a1", "b1") if n in names]
            if bad:
                raise SweepError(f"cannot sweep {', '.join(bad)} for the muscle-spring swimmer: arm 1 "
                                 "is the passive spring; its muscle is arm 2 (a2, b2)")
        self._check_eps_axis(axes)
        if "eps" not in names and not (math.isfinite(self.eps) and self.eps > 0):
            raise SweepError(f"eps={self.eps!r} must be > 0 (eps = 0 is no active tension: the "
                             "swimmer stays at rest)")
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

    @staticmethod
    def _check_eps_axis(axes: list[Axis]) -> None:
        # eps = 0 is refused as by every command: no active tension, the swimmer stays at rest
        # and zeta, eta are undefined.
        for axis in axes:
            if axis.name == "eps" and not all(v > 0 for v in axis.grid()):
                raise SweepError(f"--param eps: every value must be > 0 (eps = 0 is no active "
                                 f"tension: the swimmer stays at rest), got {axis.grid().min():g}")

    # -- one point -----------------------------------------------------------------------------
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
        from ..models.passive_arm import PassiveArmParams

        return PassiveArmParams(**{**self.base, **(point or {})})

    def swimmer_spec(self, point: dict | None = None):
        """The swimmer file's :class:`~mjswim.swimmers.SwimmerSpec` at a grid point (its fields
        set; checked: an invalid value is a ParameterError naming the field), under the sweep's
        mobility."""
        from ..swimmers import swimmer_from_dict

        data = self.swimmer
        for name, value in (point or {}).items():
            if name != "eps":
                data = with_field(data, name, value)
        try:
            return swimmer_from_dict(data, self.name).with_mobility(self.mobility)
        except ParameterError as err:
            raise ParameterError(f"the swimmer file at this point: {err}") from None

    def signature(self) -> dict:
        """What must match for a file to be resumed."""
        out = {"route": self.route, "variant": self.variant, "eps": self.eps,
               "base": dict(sorted(self.base.items())),
               "forcing": None if self.forcing is None else self.forcing.as_dict(),
               "mobility": self.mobility, "options": dict(sorted(self.options.items()))}
        if self.variant == SWIMMER:
            out["swimmer"] = {k: v for k, v in self.swimmer.items() if k != "description"}
        return out

    def reference(self) -> dict:
        """What the file's meta line records of the defaults the sweep starts from."""
        if self.variant == SWIMMER:
            return {"name": self.name}
        if self.variant == PASSIVE_ARM:
            from ..models.passive_arm import PassiveArmParams
            return {"reference_params": PassiveArmParams().as_dict()}
        return {"reference_params": preset(self.variant).as_dict(),
                "phase_convention": "arm 2 advanced: sigma~_2(t*) -> sigma~_2(t* + phase)"}


def advance_arm2(forcing: Forcing, phase: float) -> Forcing:
    """The forcing with sigma~_2(t*) replaced by sigma~_2(t* + phase) (phase in radians)."""
    arm2 = []
    for j, a, b in forcing.arm2:
        c, s = math.cos(j * phase), math.sin(j * phase)
        # a sin(j(t+p)) + b cos(j(t+p)) = (a c - b s) sin(jt) + (a s + b c) cos(jt)
        arm2.append((j, a * c - b * s, a * s + b * c))
    return Forcing(arm1=forcing.arm1, arm2=tuple(arm2))


# -- one point -----------------------------------------------------------------------------------

def _metrics(sweep: Sweep, params: Params, forcing: Forcing, eps: float,
             warm: dict | None = None) -> dict:
    """The route's outputs at one point.  ``warm`` (ode route): ``{"orbit": ...}``, the previous
    point's orbit in the same task, used as the start when it is a grid neighbour."""
    from ..metrics import efficiency

    if sweep.route == "theory":
        from ..models.theory import leading_order

        th = leading_order(params, forcing, sweep.mobility)
        out = th.at_eps(eps)
        out["eta_oseen"] = efficiency(params.alpha, out["delta_x_oseen"], out["work"])
        out["max_re_eigenvalue"] = float(np.max(th.eigenvalues.real))
        return out
    if sweep.route == "ode":
        guess = None if warm is None else warm.get("orbit")
        orb, continued = _orbit(params, forcing, eps, sweep.mobility, sweep.options, guess=guess)
        if warm is not None:
            warm["orbit"] = orb
        return {"delta_x": orb.delta_x, "work": orb.work, "zeta": orb.zeta, "eta": orb.eta,
                "delta_x_oseen": orb.delta_x_oseen, "eta_oseen": orb.eta_oseen,
                "max_floquet": float(np.max(np.abs(orb.floquet_multipliers))),
                "min_arm": float(orb.Lambda.min()), "newton_iterations": orb.newton_iterations,
                "continued": float(continued)}
    from .crosscheck import agreement
    from ..simulate import simulate

    res = simulate(params, forcing, eps, mobility=sweep.mobility, **sweep.options)
    ag = agreement(res)
    W = res.work
    # The centroid's displacement is the exact mean (delta_x_oseen); delta_x, zeta, eta: ABSENT.
    return {"delta_x_oseen": res.delta_x, "work": W,
            "eta_oseen": efficiency(params.alpha, res.delta_x, W),
            "delta_x_error": res.delta_x_error, "delta_x_raw": res.delta_x_raw,
            "reference_delta_x": ag.reference_delta_x, "relative_error": ag.relative_error,
            "loop_error": ag.loop_error, "steps": res.steps}


def _passive_arm_metrics(sweep: Sweep, point: dict) -> dict:
    """The passive arm's outputs at one point, under the paper's swimmers' column names."""
    from ..metrics import efficiency

    p = sweep.passive_params(point)
    if sweep.route == "theory":
        from ..models.passive_arm import leading_order

        th = leading_order(p, sweep.mobility)
        out = th.at_d2()
        out["eta_oseen"] = efficiency(p.alpha, out["delta_x_oseen"], out["work"])
        out["max_re_eigenvalue"] = -th.kappa     # the linearised arm: u1' = -kappa u1 + ...
        return out
    if sweep.route == "ode":
        from ..models.passive_arm import periodic_orbit

        orb = periodic_orbit(p, sweep.mobility, settings=OrbitSettings(**sweep.options))
        return {"delta_x": orb.delta_x, "work": orb.work, "zeta": orb.zeta, "eta": orb.eta,
                "delta_x_oseen": orb.delta_x_oseen, "eta_oseen": orb.eta_oseen,
                "max_floquet": abs(orb.floquet_multiplier), "min_arm": float(orb.Lambda.min()),
                "newton_iterations": orb.newton_iterations, "continued": 0.0}
    from ..engine.bead_multibody import simulate_swimmer
    from ..models.passive_arm import swimmer_spec

    from .crosscheck import swimmer_agreement

    res = simulate_swimmer(swimmer_spec(p).with_mobility(sweep.mobility), None, **sweep.options)
    ag = swimmer_agreement(res)
    dx = ag["delta_x"]
    return {"delta_x_oseen": dx, "work": res.work, "eta_oseen": efficiency(p.alpha, dx, res.work),
            "delta_x_error": res.displacement_error,
            "delta_x_raw": float(res.displacement_raw[0]), "reference_delta_x": ag["reference_delta_x"],
            "relative_error": ag["relative_error"], "steps": res.steps}


def _swimmer_metrics(sweep: Sweep, point: dict) -> dict:
    """A swimmer file's outputs at one point (:data:`SWIMMER_METRICS` and the route's extras)."""
    spec = sweep.swimmer_spec(point)
    eps = float(point["eps"]) if "eps" in point else sweep.eps
    eps = eps if spec.muscles else None

    def motion(displacement, rotation) -> dict:
        d, r = np.asarray(displacement, float), np.asarray(rotation, float)
        out = {"distance": float(np.linalg.norm(d)), "angle": float(np.linalg.norm(r))}
        out.update({f"displacement_{c}": float(v) for c, v in zip("xyz", d)})
        out.update({f"rotation_{c}": float(v) for c, v in zip("xyz", r)})
        return out

    if sweep.route == "ode":
        from ..models.beads import periodic_orbit

        orb = periodic_orbit(spec, eps, settings=OrbitSettings(**sweep.options))
        m = np.abs(orb.floquet_multipliers)
        return {**motion(orb.displacement, orb.rotation), "work": orb.work, "zeta": orb.zeta,
                "eta": orb.eta, "max_floquet": float(m.max()) if m.size else math.nan,
                "newton_iterations": orb.newton_iterations}
    from ..engine.bead_multibody import simulate_swimmer
    from .crosscheck import swimmer_agreement

    res = simulate_swimmer(spec, eps, **sweep.options)
    ag = swimmer_agreement(res)
    return {**motion(res.displacement, res.rotation), "work": res.work,
            "displacement_error": res.displacement_error, "rotation_error": res.rotation_error,
            **{k: ag[k] for k in ("reference_distance", "reference_angle",
                                  "distance_relative_error", "angle_relative_error")},
            "steps": res.steps}


def _orbit(params, forcing, eps, mobility, options, steps: int = 7, guess=None):
    """(orbit, continued): the orbit from ``guess`` (a neighbouring point's orbit) if given,
    else from rest; if Newton fails from there (near a collision an iterate can stray into one
    although the orbit exists), from rest, and then by continuation in eps
    (:func:`mjswim.models.reduced.continuation`) through eps (1 - 2^-k), k < steps, steps that shrink
    as the orbit nears the collision, then eps.  ``options``: :class:`OrbitSettings` fields."""
    from ..hydro import HydroError
    from ..models.reduced import OrbitError, ReducedModel, continuation, periodic_orbit
    from ..settings import OrbitSettings

    settings = OrbitSettings(**options)
    first = None
    for start in ([guess] if guess is not None else []) + [None]:
        try:
            return periodic_orbit(params, forcing, eps, mobility, settings=settings, guess=start), False
        except (HydroError, OrbitError) as err:
            first = first or err
    values = [eps * (1 - 0.5**k) for k in range(1, steps)] + [eps]
    for step in continuation(lambda e: ReducedModel(params, forcing, e, mobility), values, settings):
        if step.error is not None:
            raise first from None
    return step.solution, True


def _clean_message(err: BaseException) -> str:
    # One line, no '#' (readers that skip comments would cut the row there).
    text = f"{type(err).__name__}: {err}"
    return " ".join(text.replace("#", "no.").split())


def evaluate_point(sweep: Sweep, point: dict, warm: dict | None = None) -> dict:
    """One CSV row (as a dict) for ``point``.

    A failure with one of the package's own errors (:class:`~mjswim.errors.MjswimError`) gives
    NaN metrics and the reason in ``error``; any other exception propagates (a bug: it stops the
    sweep with its traceback).  Columns the route does not compute (:data:`ABSENT`) are None
    (an empty cell).  ``warm``: state carried from the previous point of a batch (see
    :func:`evaluate_batch`).
    """
    row = dict(point)
    try:
        if sweep.variant == PASSIVE_ARM:
            values = _passive_arm_metrics(sweep, point)
        elif sweep.variant == SWIMMER:
            values = _swimmer_metrics(sweep, point)
        else:
            params, forcing, eps = sweep.build(point)
            values = _metrics(sweep, params, forcing, eps, warm)
        error = ""
    except MjswimError as err:  # a failing point must not stop the sweep: record why
        values, error = {}, _clean_message(err)
    absent = sweep.absent()
    for name in sweep.outputs()[:-1]:
        if name in absent:
            row[name] = None
        else:
            v = values.get(name, math.nan)
            row[name] = float(v) if v is not None else math.nan
    row["error"] = error
    return row


def evaluate_batch(sweep: Sweep, points: list[dict]) -> list[dict]:
    """:func:`evaluate_point` over a list (one task for a worker), in order.

    The points come in grid order (the last axis fastest), so consecutive points are mostly
    neighbours along the last axis: on the ode route each such point's orbit starts from the
    previous one's (a point after a change of row starts from rest).  The metrics do not depend
    on the start (Newton converges to round-off); ``newton_iterations`` does.
    """
    rows, warm, prev = [], {}, None
    for p in points:
        if prev is None or sum(prev[k] != p[k] for k in p) != 1:
            warm = {}
        rows.append(evaluate_point(sweep, p, warm))
        prev = p
    return rows


# -- the file ------------------------------------------------------------------------------------

def point_key(point: dict, names: Iterable[str]) -> tuple:
    """Identity of a grid point in the file: its swept values to KEY_DIGITS significant digits."""
    return tuple(f"{float(point[n]):.{KEY_DIGITS}g}" for n in names)


def _format(value) -> str:
    if value is None:
        return ""          # a column the route does not compute
    if isinstance(value, str):
        return value
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**53 and not math.isinf(value):
        return repr(value)
    return repr(float(value))


def cell_value(text: str) -> float:
    """A numeric cell as a float: NaN for an empty cell (a column the route does not compute)."""
    return float(text) if text != "" else math.nan


@dataclass
class SweepFile:
    """A sweep's CSV: metadata comment lines, header, rows (dicts of the cells' text)."""

    path: Path
    meta: dict
    columns: list[str]
    rows: list[dict]

    @property
    def inputs(self) -> list[str]:
        return list(self.meta["inputs"])

    @property
    def absent(self) -> tuple[str, ...]:
        """Output columns the file's route leaves empty (:func:`absent_columns`)."""
        if self.meta.get("version", 1) < 2:
            return ()
        return absent_columns(self.meta["route"], self.meta["variant"])

    def column(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise SweepError(f"{self.path}: no column {name!r}; columns are {', '.join(self.columns)}")
        if name == "error":
            return np.array([r["error"] for r in self.rows], dtype=object)
        return np.array([cell_value(r[name]) for r in self.rows], float)


def _bad_meta(path, field: str, problem: str) -> SweepError:
    return SweepError(f"{path}: the '# meta:' line's field {field!r} {problem} (the file is "
                      "damaged or was not written by mjswim sweep)")


def _axis_from_meta(d, path, where: str) -> Axis:
    if not isinstance(d, dict) or not isinstance(d.get("name"), str):
        raise _bad_meta(path, where, "must be an object with a 'name'")
    try:
        if "values" in d:
            values = tuple(float(v) for v in d["values"])
            return Axis(d["name"], values[0], values[-1], len(values), bool(d.get("log")), values)
        return Axis(d["name"], float(d["start"]), float(d["stop"]), d["count"], bool(d.get("log")))
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise _bad_meta(path, where, f"is not a grid axis ({type(err).__name__}: {err})") from None
    except SweepError as err:
        raise _bad_meta(path, where, f"is not a valid axis ({err})") from None


def _check_meta(meta, path) -> None:
    """Every field of the meta line that the readers use, with a message naming the field."""
    if not isinstance(meta, dict):
        raise SweepError(f"{path}: the '# meta:' line must hold a JSON object")
    if meta.get("format") != FORMAT:
        raise SweepError(f"{path} is not an mjswim sweep file (its '# meta:' line has format "
                         f"{meta.get('format')!r}, not {FORMAT!r})")
    if meta.get("version") not in READABLE_VERSIONS:
        raise _bad_meta(path, "version", f"is {meta.get('version')!r}; this mjswim reads versions "
                        f"{', '.join(map(str, READABLE_VERSIONS))}")
    for name, choices in (("route", ROUTES), ("variant", SWEEP_VARIANTS), ("mobility", MOBILITIES)):
        if meta.get(name) not in choices:
            raise _bad_meta(path, name, f"is {meta.get(name)!r}, not one of {', '.join(choices)}")
    variant = meta["variant"]
    paper = variant in VARIANTS
    eps = meta.get("eps")
    if not (eps is None and not paper) and (isinstance(eps, bool) or not isinstance(eps, (int, float))
                                            or not math.isfinite(eps)):
        raise _bad_meta(path, "eps", f"is {eps!r}, not a finite number")
    inputs = meta.get("inputs")
    names, what = {PASSIVE_ARM: (PASSIVE_NAMES, ", ".join(PASSIVE_NAMES)),
                   SWIMMER: (None, f"eps or fields of the swimmer file, {FIELD_EXAMPLES}")}.get(
        variant, (SWEEPABLE, ", ".join(SWEEPABLE)))

    def known(n) -> bool:
        return n in names if names is not None else isinstance(n, str) and (n == "eps" or _is_field_name(n))

    if (not isinstance(inputs, list) or not inputs or len(set(map(str, inputs))) != len(inputs)
            or not all(known(n) for n in inputs)):
        raise _bad_meta(path, "inputs", f"is {inputs!r}, not a list of distinct swept names ({what})")
    outputs = meta.get("outputs")
    if not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs) \
            or not outputs or outputs[-1] != "error":
        raise _bad_meta(path, "outputs", f"is {outputs!r}, not a list of column names ending "
                        "in 'error'")
    base = meta.get("base")
    base_names = {PASSIVE_ARM: PASSIVE_NAMES, SWIMMER: ()}.get(variant, PARAM_NAMES)
    if not isinstance(base, dict) or any(k not in base_names or isinstance(v, bool)
                                         or not isinstance(v, (int, float)) for k, v in base.items()):
        raise _bad_meta(path, "base", f"is {base!r}, not an object of numbers named "
                        f"{', '.join(base_names) or '(none)'}")
    forcing = meta.get("forcing")
    if paper:
        if not isinstance(forcing, dict) or not set(forcing) <= {"arm1", "arm2"}:
            raise _bad_meta(path, "forcing", f"is {forcing!r}, not {{'arm1': [...], 'arm2': [...]}}")
        try:
            Forcing(arm1=forcing.get("arm1", ()), arm2=forcing.get("arm2", ()))
        except ParameterError as err:
            raise _bad_meta(path, "forcing", f"is not a valid forcing ({err})") from None
    elif forcing is not None:
        raise _bad_meta(path, "forcing", f"is {forcing!r}: the {variant} sweep has none (null)")
    if variant == SWIMMER and not isinstance(meta.get("swimmer"), dict):
        raise _bad_meta(path, "swimmer", "must hold the swimmer file (an object)")
    if not isinstance(meta.get("options"), dict):
        raise _bad_meta(path, "options", f"is {meta.get('options')!r}, not an object")
    grids = [("grid", meta.get("grid"))]
    extended = meta.get("extended", [])
    if not isinstance(extended, list):
        raise _bad_meta(path, "extended", "must be a list of grids")
    grids += [(f"extended[{k}]", g) for k, g in enumerate(extended)]
    for label, grid in grids:
        if not isinstance(grid, list) or len(grid) != len(inputs):
            raise _bad_meta(path, label, f"must be a list of {len(inputs)} axes, one per input")
        names = [_axis_from_meta(d, path, f"{label}[{k}]").name for k, d in enumerate(grid)]
        if names != inputs:
            raise _bad_meta(path, label, f"names the axes {names}, not the inputs {inputs}")
    log = meta.get("log")
    if not isinstance(log, list) or any(n not in inputs for n in log):
        raise _bad_meta(path, "log", f"is {log!r}, not a list of swept inputs")


def read_sweep(path: str | Path) -> SweepFile:
    """Read a sweep CSV written by :func:`run_sweep`, checking the meta line, the header and
    every row (a :class:`SweepError` naming the file, the line and the field).  A last line
    without its newline, which an older mjswim could leave when killed while appending, is
    dropped."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as err:
        raise SweepError(f"cannot read {path}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise SweepError(f"{path} is not an mjswim sweep file (not UTF-8 text)") from None
    if not text.strip():
        raise SweepError(f"{path} is empty, not an mjswim sweep file")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]   # a torn last line
    meta = None
    body = []
    for number, line in enumerate(text.splitlines(), start=1):
        if line.startswith("#"):
            if line.startswith("# meta: "):
                try:
                    meta = json.loads(line[len("# meta: "):])
                except json.JSONDecodeError as err:
                    raise SweepError(f"{path} line {number}: the '# meta:' line is not valid JSON "
                                     f"({err.msg} at column {err.colno + len('# meta: ')}): the "
                                     "file is damaged; restore it or use another file") from None
        elif line.strip():
            body.append((number, line))
    if meta is None:
        raise SweepError(f"{path} is not an mjswim sweep file (no '# meta:' line)")
    _check_meta(meta, path)
    if not body:
        raise SweepError(f"{path}: no header line under the '# meta:' line")
    header_number, header = body[0]
    columns = next(csv.reader([header]))
    expected = list(meta["inputs"]) + list(meta["outputs"])
    if columns != expected:
        raise SweepError(f"{path} line {header_number}: the header {','.join(columns)} does not "
                         f"match the meta line's inputs and outputs {','.join(expected)}")
    rows = []
    numeric = columns[:-1]
    for number, line in body[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(columns):
            raise SweepError(f"{path} line {number}: {len(cells)} fields, the header has "
                             f"{len(columns)} (the row is damaged: delete that line)")
        row = dict(zip(columns, cells))
        for name in numeric:
            try:
                value = cell_value(row[name])
            except ValueError:
                raise SweepError(f"{path} line {number}: column {name} is {row[name]!r}, not a "
                                 "number (the row is damaged: delete that line)") from None
            if name in meta["inputs"] and not math.isfinite(value):
                raise SweepError(f"{path} line {number}: the swept input {name} is "
                                 f"{row[name]!r}, not a finite number")
        rows.append(row)
    return SweepFile(path=path, meta=meta, columns=columns, rows=rows)


def _header_text(meta: dict, columns: list[str]) -> str:
    lines = ["# mjswim sweep: one row per grid point; metadata as JSON on the next line",
             "# meta: " + json.dumps(meta, sort_keys=True)]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(columns)
    return "\n".join(lines) + "\n" + buf.getvalue()


# -- running -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SweepResult:
    """What a call of :func:`run_sweep` did."""

    path: Path
    total: int           # points in the grid
    computed: int        # evaluated in this call
    skipped: int         # already in the file
    failed: int          # of those computed, how many have an error
    errors: tuple[tuple[dict, str], ...]   # (point, message) of the failures computed now
    wall_s: float
    backend: str
    failed_in_grid: int = 0   # points of the grid whose row in the file has an error (after the call)

    @property
    def all_failed(self) -> bool:
        """Every point of the grid has an error row: nothing came out of the sweep."""
        return self.total > 0 and self.failed_in_grid == self.total


def _batches(points: list[dict], size: int) -> list[list[dict]]:
    return [points[i:i + size] for i in range(0, len(points), size)]


def _batch_size(route: str, n: int, workers: int, variant: str = "two-muscle") -> int:
    """Points per task.  A theory point takes ~0.2 ms and an orbit a few ms (collocation), far
    below a task's overhead (pickling, a process round trip): group them, in chunks of
    consecutive grid points so that orbits continue from their neighbours, at least 4 tasks per
    worker for the balance and at most ~0.5 s of work each so the file stays current.  A MuJoCo
    run takes seconds, and so does an orbit of the passive arm or of a swimmer file (Newton on
    the period map): one per task."""
    if route == "mujoco" or (route == "ode" and variant in (PASSIVE_ARM, SWIMMER)):
        return 1
    most = 2048 if route == "theory" else 64
    return max(1, min(most, n // (4 * max(workers, 1))))


#: Rewrites of a sweep file are spaced by this many times their own cost (see _Table).
SPACING = 20


class _Table:
    """The rows of a sweep file, kept in memory and rewritten atomically.

    ``rows`` maps a point's key to (CSV line, error).  :meth:`save` rewrites the whole file
    through a temporary file and a rename (:func:`mjswim.files.atomic_write`), so the file on
    disk is always complete; :meth:`maybe_save` rewrites only once the time since the last
    rewrite is :data:`SPACING` times what that rewrite took, so that rewriting costs at most
    ~1/SPACING of the run however large the file (for points that take a second, every point is
    saved at once).
    """

    def __init__(self, path: Path, header: str, rows: dict):
        self.path, self.header, self.rows = path, header, rows
        self.dirty = False
        self._last, self._cost = 0.0, 0.0

    def put(self, key, line: str, error: str) -> None:
        self.rows[key] = (line, error)    # a retried point replaces its error row, in place
        self.dirty = True

    def save(self) -> None:
        t0 = time.perf_counter()
        with atomic_write(self.path, newline="") as fh:
            fh.write(self.header)
            fh.writelines(line for line, _ in self.rows.values())
        self._last = time.perf_counter()
        self._cost = self._last - t0
        self.dirty = False

    def maybe_save(self) -> None:
        if self.dirty and time.perf_counter() - self._last >= SPACING * self._cost:
            self.save()


class _RowFormatter:
    """One CSV row as text; one csv.writer reused (cheaper than a writer per row)."""

    def __init__(self):
        self._writer = csv.writer(self, lineterminator="\n")
        self._text = ""

    def write(self, text: str) -> None:
        self._text = text

    def __call__(self, cells) -> str:
        self._writer.writerow(cells)
        return self._text


def _short(value) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 80 else text[:77] + "..."


def _resume(out: Path, meta: dict, axes: list[Axis], keys) -> tuple[dict, SweepFile]:
    """The file's meta for this run (``extended`` by this grid if new) and the file, or a
    :class:`SweepError` naming every setting among ``keys`` (and the log axes) that differs."""
    try:
        existing = read_sweep(out)
    except SweepError as err:
        raise SweepError(f"{err}; give another --out, or delete the file to start again") from None
    old = existing.meta
    diffs = []
    for key in keys:
        if old.get(key) != meta[key]:
            diffs.append(f"{key} (file: {_short(old.get(key))}, now: {_short(meta[key])})")
    if sorted(old.get("log", [])) != sorted(meta["log"]):
        diffs.append(f"log axes (file: {_short(sorted(old.get('log', [])))}, now: "
                     f"{_short(sorted(meta['log']))})")
    if diffs:
        raise SweepError(f"{out} holds a different sweep: differs in: {'; '.join(diffs)}; give the "
                         "same settings to resume it, another --out, or delete the file to start "
                         "again")
    merged = dict(old, version=FORMAT_VERSION)
    grid = [a.as_dict() for a in axes]
    extended = list(old.get("extended", []))
    if grid != old["grid"] and grid not in extended:
        extended.append(grid)      # honest meta: every grid that ran into this file
    if extended:
        merged["extended"] = extended
    return merged, existing


def run_sweep(sweep: Sweep, axes: list[Axis], out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, progress: Callable | bool = False,
              retry_errors: bool = False) -> SweepResult:
    """Evaluate every grid point not yet in ``out`` and add its row (see the module docstring
    for the file and the resume rules).

    ``workers``: processes on this machine, threads for the mujoco route (default: all cores;
    1 runs in this process).
    ``scheduler``: address of a running Dask scheduler (then ``workers`` is ignored).
    ``progress``: True for a progress bar on stderr.  ``retry_errors``: recompute the points
    whose row in the file has an error; the new row replaces it.
    """
    sweep.check_axes(axes)
    out = Path(out)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise SweepError(f"--workers {workers}: need at least 1")
    names = [a.name for a in axes]
    columns = names + list(sweep.outputs())
    # Through JSON, so that the comparison with a file's meta sees lists, not tuples.
    meta = json.loads(json.dumps({
        "format": FORMAT, "version": FORMAT_VERSION, **sweep.signature(),
        "inputs": names, "outputs": list(sweep.outputs()),
        "grid": [a.as_dict() for a in axes],
        "log": [a.name for a in axes if a.log], **sweep.reference()}))
    line = _RowFormatter()
    rows: dict = {}
    fresh = not (out.exists() and out.stat().st_size > 0)
    if not fresh:
        meta, existing = _resume(out, meta, axes, [*sweep.signature(), "inputs", "outputs"])
        for r in existing.rows:    # the last row of a key wins (files of version 1)
            rows[point_key(r, names)] = (line([r[c] for c in columns]), r["error"])
    table = _Table(out, _header_text(meta, columns), rows)
    table.dirty = True             # header, meta (extended grids, version), rows normalised
    table.save()

    points = grid_points(axes)
    todo = [p for p in points
            if not (point_key(p, names) in rows and not (retry_errors and rows[point_key(p, names)][1]))]
    from ..progress import Progress

    bar = Progress(len(todo), f"sweep ({sweep.route})", enabled=bool(progress) and bool(todo))
    errors = []
    start = time.perf_counter()

    def write(batch):
        for row in batch:
            table.put(point_key(row, names), line([_format(row[c]) for c in columns]),
                      row["error"])
            if row["error"]:
                errors.append(({n: row[n] for n in names}, row["error"]))
        table.maybe_save()
        bar.update(len(batch), f"{len(errors)} failed" if errors else "")

    with bar, terminate_as_interrupt():
        try:
            if not todo:
                backend = "none"
            elif scheduler is not None:
                backend = f"dask {scheduler}"
                _run_dask(sweep, todo, scheduler, write)
            elif workers == 1:
                backend = "serial"
                for p in todo:
                    write([evaluate_point(sweep, p)])
            elif sweep.route == "mujoco":
                # MuJoCo steps outside the GIL and its engine plugins are per model: threads
                # share one process (one plugin library, no start-up per worker).
                backend = f"threads x{workers}"
                _run_threads(sweep, todo, workers, write)
            else:
                backend = f"processes x{workers}"
                _run_processes(sweep, todo, workers, write)
        finally:
            # Also on Ctrl-C or SIGTERM: the rows computed so far reach the file.
            if table.dirty:
                table.save()
    failed_in_grid = sum(1 for p in points if table.rows.get(point_key(p, names), ('', ''))[1])
    return SweepResult(path=out, total=len(points), computed=len(todo), skipped=len(points) - len(todo),
                       failed=len(errors), errors=tuple(errors), wall_s=time.perf_counter() - start,
                       backend=backend, failed_in_grid=failed_in_grid)


def _run_processes(sweep: Sweep, todo: list[dict], workers: int, write) -> None:
    from concurrent.futures import ProcessPoolExecutor

    batches = _batches(todo, _batch_size(sweep.route, len(todo), workers, sweep.variant))
    _drain(ProcessPoolExecutor(max_workers=min(workers, len(batches))),
           [(evaluate_batch, sweep, b) for b in batches], write)


def _run_threads(sweep: Sweep, todo: list[dict], workers: int, write) -> None:
    from concurrent.futures import ThreadPoolExecutor

    _drain(ThreadPoolExecutor(max_workers=min(workers, len(todo))),
           [(evaluate_batch, sweep, [p]) for p in todo], write)


def _drain(pool, tasks: list[tuple], write) -> None:
    """Submit every ``(function, *args)`` of ``tasks`` (each returns a list of rows) to ``pool``
    and ``write`` each task's rows as it finishes."""
    from concurrent.futures import FIRST_COMPLETED, wait

    try:
        pending = {pool.submit(*task) for task in tasks}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                write(fut.result())
    finally:
        # On an interrupt, drop the queued points at once (the rows written so far are kept).
        pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(sweep: Sweep, todo: list[dict], scheduler: str, write) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SchedulerError("--scheduler needs Dask's distributed scheduler: "
                           "pip install 'mjswim[cluster]'") from None
    try:
        client = Client(scheduler, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise SchedulerError(f"cannot connect to the Dask scheduler at {scheduler}: {err}") from None
    try:
        nworkers = max(1, len(client.scheduler_info().get("workers", {})))
        batches = _batches(todo, _batch_size(sweep.route, len(todo), nworkers, sweep.variant))
        futures = client.map(evaluate_batch, [sweep] * len(batches), batches, pure=False)
        for fut in as_completed(futures, loop=client.loop):
            write(fut.result())
    finally:
        client.close()


def latest_rows(sf: SweepFile) -> list[dict]:
    """Rows with one per point: the last written (a retried point supersedes its failure)."""
    names = sf.inputs
    keep = {}
    for r in sf.rows:
        keep[point_key(r, names)] = r
    return list(keep.values())


__all__ = ["Axis", "Sweep", "SweepError", "SchedulerError", "ABSENT", "absent_columns",
           "PASSIVE_NAMES", "SWIMMER_METRICS", "SWIMMER_EXTRAS", "field_path", "field_problem",
           "with_field", "cell_value", "SweepFile", "SweepResult", "SWEEPABLE", "ROUTES",
           "parse_axis", "grid_points", "evaluate_point", "run_sweep", "read_sweep", "advance_arm2",
           "latest_rows"]

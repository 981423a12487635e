"""The grid of a sweep: the names it can vary, one :class:`Axis` per swept input
(``NAME=START:STOP:COUNT`` or ``NAME=V1,V2,...``), the points of their product, and the identity
and canonical order of a point in a file.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from ...params import VARIANTS
from .errors import SweepError
from .fields import FIELD_EXAMPLES, is_field_name

#: The paper's swimmers' parameters (at omega = 1; Js, Jp, K, H scale as 1/omega).
PARAM_NAMES = ("omega", "Js", "Jp", "K", "H", "alpha", "lambda1")
#: The first harmonic's coefficients and arm 2's phase advance (radians).
FORCING_NAMES = ("a1", "b1", "a2", "b2", "phase")
#: Every name a sweep of the paper's swimmers takes.
SWEEPABLE = PARAM_NAMES + ("eps",) + FORCING_NAMES
#: The passive-arm swimmer and its swept names (the fields of PassiveArmParams).
PASSIVE_ARM = "passive-arm"
PASSIVE_NAMES = ("H", "damping", "d2", "phi2", "alpha", "lambda1")
#: A swimmer file's sweep (Sweep.swimmer holds the file).
SWIMMER = "swimmer"
#: A swimmer file's placement above a wall (SwimmerSpec.placed): its centroid's height and
#: its axis' tilt (radians).
PLACEMENT_NAMES = ("height", "tilt")
#: Every kind of swimmer a sweep takes.
SWEEP_VARIANTS = VARIANTS + (PASSIVE_ARM, SWIMMER)
#: Significant digits that identify a point already in a file.
KEY_DIGITS = 12


def known_name_problem(name: str) -> str | None:
    """Why no sweep takes ``name``, or None (each sweep checks its own: Sweep.name_problem)."""
    if name in SWEEPABLE + PASSIVE_NAMES + PLACEMENT_NAMES or is_field_name(name):
        return None
    return (f"cannot sweep {name!r}; choose from {', '.join(SWEEPABLE)} (the passive arm: "
            f"{', '.join(PASSIVE_NAMES)}; a swimmer file: a field path, {FIELD_EXAMPLES}, or "
            "height, tilt above a wall)")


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
        problem = known_name_problem(self.name)
        if problem:
            raise SweepError(problem)
        if self.values is None:
            if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count < 1:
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
        """The axis' values, in the order given."""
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

    @classmethod
    def from_dict(cls, d: dict) -> "Axis":
        """The axis of :meth:`as_dict` (KeyError, TypeError, ValueError or SweepError if not one)."""
        if "values" in d:
            values = tuple(float(v) for v in d["values"])
            return cls(d["name"], values[0], values[-1], len(values), bool(d.get("log")), values)
        return cls(d["name"], float(d["start"]), float(d["stop"]), d["count"], bool(d.get("log")))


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
    problem = (name_problem or known_name_problem)(name)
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
            raise SweepError(f"--param {text!r}: START and STOP must be numbers") from None
        try:
            count = int(parts[2])
        except ValueError:
            raise SweepError(f"--param {text!r}: COUNT={parts[2]!r} must be an integer >= 1") from None
        return Axis(name, start, stop, count, log)
    try:
        values = tuple(float(v) for v in spec.split(","))
    except ValueError:
        raise SweepError(f"--param {text!r}: expected NAME=START:STOP:COUNT or a comma-separated "
                         "list of numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise SweepError(f"--param {text!r}: values must be finite")
    return Axis(name, values[0], values[-1], len(values), log, values)


def grid_points(axes: list[Axis]) -> list[dict]:
    """The Cartesian product of the axes, the last varying fastest, as dicts name -> value."""
    names = [a.name for a in axes]
    return [dict(zip(names, (float(v) for v in combo)))
            for combo in itertools.product(*(a.grid() for a in axes))]


def point_key(point: dict, names: Iterable[str]) -> tuple:
    """Identity of a grid point in a file: its swept values to KEY_DIGITS significant digits
    (``point`` may hold the values or a row's cells)."""
    return tuple(f"{float(point[n]):.{KEY_DIGITS}g}" for n in names)


def point_order(point: dict, names: Iterable[str]) -> tuple:
    """The canonical place of a point in a file: its swept values as numbers, the first input
    slowest.  Rows sorted by it come out the same however the grid was run or extended."""
    return tuple(float(point[n]) for n in names)


__all__ = ["Axis", "SweepError", "parse_axis", "grid_points", "point_key", "point_order",
           "PARAM_NAMES", "FORCING_NAMES", "SWEEPABLE", "PASSIVE_ARM", "PASSIVE_NAMES", "SWIMMER",
           "SWEEP_VARIANTS", "KEY_DIGITS", "known_name_problem", "PLACEMENT_NAMES"]

"""Active tensions sigma_i(t*) = eps * sigma~_i(t*), each sigma~_i a Fourier series.

Paper, eqs. sigmatilde1-sigmatilde2 (one harmonic) and the appendix (any number):
``sigma~_i(t*) = sum_j a_ij sin(j t*) + b_ij cos(j t*)`` with j >= 1, so sigma~ has zero
mean and period 2 pi in the rescaled time t* = omega t.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .params import ParameterError, TABLE_EPS

Harmonic = tuple[int, float, float]  # (j, a_j multiplying sin(j t*), b_j multiplying cos(j t*))


def _clean(terms, arm: str) -> tuple[Harmonic, ...]:
    out: dict[int, list[float]] = {}
    for term in terms:
        try:
            j, a, b = term
        except (TypeError, ValueError):
            raise ParameterError(f"{arm}: each harmonic is [j, a_j, b_j], got {term!r}")
        if isinstance(j, float) and j.is_integer():
            j = int(j)
        if not isinstance(j, int) or isinstance(j, bool) or j < 1:
            raise ParameterError(f"{arm}: harmonic index j={j!r} must be an integer >= 1 "
                                 "(sigma~ has zero mean; j = 0 is not allowed)")
        a, b = float(a), float(b)
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ParameterError(f"{arm}: coefficients of harmonic {j} must be finite, got {a!r}, {b!r}")
        if j in out:
            raise ParameterError(f"{arm}: harmonic j={j} is given twice")
        out[j] = [a, b]
    return tuple((j, a, b) for j, (a, b) in sorted(out.items()) if a != 0.0 or b != 0.0)


@dataclass(frozen=True)
class Forcing:
    """Fourier coefficients of sigma~ on each arm (dimensionless, order one).

    ``arm1`` and ``arm2`` are tuples of ``(j, a_j, b_j)``.  A passive arm has no harmonics.
    """

    arm1: tuple[Harmonic, ...] = ()
    arm2: tuple[Harmonic, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "arm1", _clean(self.arm1, "arm1"))
        object.__setattr__(self, "arm2", _clean(self.arm2, "arm2"))

    @classmethod
    def first_harmonic(cls, a1: float = 0.0, b1: float = 0.0, a2: float = 0.0,
                       b2: float = 0.0) -> "Forcing":
        """sigma~_i = a_i sin t* + b_i cos t* (eqs. sigmatilde1-sigmatilde2)."""
        return cls(arm1=((1, a1, b1),), arm2=((1, a2, b2),))

    @classmethod
    def from_json(cls, path: str | Path) -> "Forcing":
        """Read ``{"arm1": [[j, a_j, b_j], ...], "arm2": [...]}``."""
        try:
            data = json.loads(Path(path).read_text())
        except OSError as err:
            raise ParameterError(f"cannot read forcing file {path}: {err.strerror}")
        except json.JSONDecodeError as err:
            raise ParameterError(f"forcing file {path} is not valid JSON: {err}")
        if not isinstance(data, dict) or not set(data) <= {"arm1", "arm2"}:
            raise ParameterError(f"forcing file {path}: expected an object with keys 'arm1' "
                                 "and/or 'arm2', each a list of [j, a_j, b_j]")
        return cls(arm1=tuple(data.get("arm1", ())), arm2=tuple(data.get("arm2", ())))

    @property
    def arms(self) -> tuple[tuple[Harmonic, ...], tuple[Harmonic, ...]]:
        return (self.arm1, self.arm2)

    @property
    def harmonics(self) -> tuple[int, ...]:
        """All harmonic indices present on either arm, ascending."""
        return tuple(sorted({j for arm in self.arms for j, _, _ in arm}))

    def coefficients(self, j: int) -> np.ndarray:
        """Array ``[[a_1j, b_1j], [a_2j, b_2j]]`` of harmonic ``j`` (zeros where absent)."""
        out = np.zeros((2, 2))
        for i, arm in enumerate(self.arms):
            for jj, a, b in arm:
                if jj == j:
                    out[i] = (a, b)
        return out

    def swapped(self) -> "Forcing":
        """The forcing with the two arms exchanged."""
        return Forcing(arm1=self.arm2, arm2=self.arm1)

    def sigma_tilde(self, t: float | np.ndarray, derivative: int = 0) -> np.ndarray:
        """sigma~_1, sigma~_2 at rescaled time ``t`` (shape (2,) + shape of t), or their
        ``derivative``-th derivative in t*."""
        t = np.asarray(t, dtype=float)
        return np.stack([fourier(t, arm, derivative=derivative) for arm in self.arms])

    def check_active(self, muscle_arms: tuple[int, ...]) -> None:
        """Raise if a passive arm is forced or no muscle arm is."""
        for i, arm in enumerate(self.arms):
            if arm and i not in muscle_arms:
                raise ParameterError(
                    f"arm {i + 1} is the passive spring in this variant and cannot be forced: "
                    f"set its coefficients to zero (the active arm is arm {muscle_arms[0] + 1})")

    def as_dict(self) -> dict:
        return {"arm1": [list(h) for h in self.arm1], "arm2": [list(h) for h in self.arm2]}


def fourier(t, harmonics, c0: float = 0.0, omega: float = 1.0, derivative: int = 0) -> np.ndarray:
    """``c0 + sum_j a_j sin(j omega t) + b_j cos(j omega t)`` for ``harmonics`` = ((j, a_j, b_j),
    ...), or its ``derivative``-th derivative in t.

    The one evaluation of a Fourier series in the package: the active tensions sigma~, the
    drives of the MuJoCo model's actuators (whose engine plugin ``mjswim.signal`` computes the
    same series in C, tested against this) and their derivatives all come from here.
    """
    t = np.asarray(t, dtype=float)
    if derivative < 0 or int(derivative) != derivative:
        raise ParameterError(f"derivative={derivative!r} must be an integer >= 0")
    out = np.full(t.shape, float(c0) if derivative == 0 else 0.0)
    for j, a, b in harmonics:
        w = j * omega
        phase = w * t
        # d^k/dt^k [a sin + b cos] cycles through (a, b) -> (-b, a) times w per derivative.
        ca, cb = a, b
        for _ in range(int(derivative)):
            ca, cb = -cb * w, ca * w
        out = out + ca * np.sin(phase) + cb * np.cos(phase)
    return out


def table_forcing(variant: str) -> Forcing:
    """The forcing of the paper's tables: Table 1 (a~1 = 1, a~2 = 0.25), Table 2 (a~ = 1)."""
    if variant == "two-muscle":
        return Forcing.first_harmonic(a1=1.0, b1=0.0, a2=0.25, b2=0.0)
    if variant == "muscle-spring":
        return Forcing(arm2=((1, 1.0, 0.0),))
    raise ParameterError(f"unknown variant {variant!r}")


__all__ = ["Forcing", "Harmonic", "fourier", "table_forcing", "TABLE_EPS"]

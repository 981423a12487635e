"""Active tensions sigma_i(t*) = eps * sigma~_i(t*), each sigma~_i a Fourier series.

Paper, eqs. sigmatilde1-sigmatilde2 (one harmonic) and the appendix (any number):
``sigma~_i(t*) = sum_j a_ij sin(j t*) + b_ij cos(j t*)`` with j >= 1, so sigma~ has zero
mean and period 2 pi in the rescaled time t* = omega t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .params import ParameterError, TABLE_EPS

Harmonic = tuple[int, float, float]  # (j, a_j multiplying sin(j t*), b_j multiplying cos(j t*))


def _number(value, what: str) -> float:
    """A finite real coefficient (an int or float, not a bool or a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{what} must be finite, got {value!r}")
    return v


def _index(value, what: str) -> int:
    """A harmonic index j >= 1 (an integer, or a float with an integral value)."""
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ParameterError(f"{what}: harmonic index j={value!r} must be an integer >= 1 "
                             "(sigma~ has zero mean; j = 0 is not allowed)")
    return int(value)


def _clean(terms, arm: str) -> tuple[Harmonic, ...]:
    if terms is None or isinstance(terms, (str, bytes, dict)) or not hasattr(terms, "__iter__"):
        raise ParameterError(f"{arm} must be a list of harmonics [j, a_j, b_j], got {terms!r} "
                             f"(e.g. {arm}: [[1, 1.0, 0.0]])")
    out: dict[int, list[float]] = {}
    for k, term in enumerate(terms):
        where = f"{arm}[{k}]"
        if isinstance(term, (str, bytes, dict)) or not hasattr(term, "__len__") or len(term) != 3:
            hint = (f" (a list of harmonics: wrap it, {arm}: [[j, a_j, b_j]])"
                    if isinstance(term, (int, float)) else "")
            raise ParameterError(f"{where}: each harmonic is [j, a_j, b_j] (three numbers), "
                                 f"got {term!r}{hint}")
        j = _index(term[0], where)
        a = _number(term[1], f"{where}: a_{j} (the sin({j} t*) coefficient)")
        b = _number(term[2], f"{where}: b_{j} (the cos({j} t*) coefficient)")
        if j in out:
            raise ParameterError(f"{where}: harmonic j={j} is given twice on {arm}: merge them")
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
        """Read ``{"arm1": [[j, a_j, b_j], ...], "arm2": [...]}`` (either key may be left out).

        Every field is checked; a mistake is a :class:`ParameterError` naming the file and the
        field (``forcing file f.json: arm1[0]: a_1 ... must be a number, got '0.5'``).
        """
        from .files import read_json

        data = read_json(path, "forcing file")
        if not isinstance(data, dict):
            raise ParameterError(f"forcing file {path}: the top level must be an object "
                                 '{"arm1": [[j, a_j, b_j], ...], "arm2": [...]}, got '
                                 f"{type(data).__name__ if data is not None else 'null'}")
        unknown = sorted(set(data) - {"arm1", "arm2"})
        if unknown:
            raise ParameterError(f"forcing file {path}: unknown key {unknown[0]!r}: the keys are "
                                 "'arm1' and 'arm2', each a list of [j, a_j, b_j]")
        try:
            return cls(arm1=data.get("arm1", ()), arm2=data.get("arm2", ()))
        except ParameterError as err:
            raise ParameterError(f"forcing file {path}: {err}") from None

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
    if derivative < 0 or int(derivative) != derivative:
        raise ParameterError(f"derivative={derivative!r} must be an integer >= 0")
    if isinstance(t, float) and derivative == 0:
        # one time (the Python force path's drive every step): on floats, the same sum
        value = float(c0)
        for j, a, b in harmonics:
            phase = j * omega * t
            value = value + a * math.sin(phase) + b * math.cos(phase)
        return np.float64(value)
    t = np.asarray(t, dtype=float)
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

"""The Najafi-Golestanian swimmer: three spheres whose two arm lengths are prescribed.

``L_i(t*) = lambda_i + d_i cos(t* + phi_i)`` (Najafi & Golestanian 2004).  :class:`Stroke` holds
the parameters (the defaults of ``--variant prescribed``), :meth:`Stroke.spec` the same swimmer
as a swimmer file for the one MuJoCo route and the general bead model, and two independent
references for its net displacement per period:

* :meth:`Stroke.golestanian_ajdari`: the leading order in a/l and d/l (Golestanian & Ajdari
  2008), ``V0 * 2 pi`` with ``V0 = (a/6) (1/l1^2 + 1/l2^2 - 1/(l1 + l2)^2) d1 d2 w sin(phi1 -
  phi2)``, positive (towards sphere 3) when arm 1 leads;
* :func:`exact_displacement`: the exact displacement under a mobility model, the quadrature of
  the exact mean velocity along the stroke.

Dimensionless: lengths in body lengths, time t* = omega t, ``alpha = a / l``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import hydro
from ..errors import ParameterError
from ..settings import PERIOD


@dataclass(frozen=True)
class Stroke:
    """Prescribed arm lengths ``L_i(t*) = lambda_i + d_i cos(t* + phi_i)``: sphere radius
    ``alpha``, arm 1's rest length ``lambda1`` (arm 2's is 1 - lambda1), amplitudes ``d`` and
    phases ``phi`` (arm 1 a quarter period ahead by default: it swims towards sphere 3)."""

    alpha: float = 0.05
    lambda1: float = 0.5
    d: tuple[float, float] = (0.05, 0.05)
    phi: tuple[float, float] = (math.pi / 2, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", tuple(float(v) for v in self.d))
        object.__setattr__(self, "phi", tuple(float(v) for v in self.phi))
        if not (math.isfinite(self.alpha) and self.alpha > 0):
            raise ParameterError(f"alpha={self.alpha!r} must be positive (sphere radius / body length)")
        if not 0.0 < self.lambda1 < 1.0:
            raise ParameterError(f"lambda1={self.lambda1!r} must lie in (0, 1)")
        for i, (lam, d) in enumerate(zip(self.lambdas, self.d), start=1):
            if not (math.isfinite(d) and d >= 0):
                raise ParameterError(f"d{i}={d!r} must be a finite amplitude >= 0")
            if lam - d <= 2.0 * self.alpha:
                raise ParameterError(
                    f"arm {i} would shrink to {lam - d:.4g} <= 2 alpha = {2 * self.alpha:.4g}: the "
                    f"spheres would overlap; need d{i} < {lam - 2 * self.alpha:.4g} or a smaller alpha")

    @property
    def lambdas(self) -> tuple[float, float]:
        return (self.lambda1, 1.0 - self.lambda1)

    def lengths(self, t) -> np.ndarray:
        """L_1, L_2 at rescaled time ``t`` (shape (2,) + shape of t)."""
        t = np.asarray(t, float)
        return np.array([lam + d * np.cos(t + p) for lam, d, p in zip(self.lambdas, self.d, self.phi)])

    def rates(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        return np.array([-d * np.sin(t + p) for d, p in zip(self.d, self.phi)])

    def golestanian_ajdari(self) -> float:
        """V0 * 2 pi: leading-order net displacement per period in body lengths (module
        docstring)."""
        l1, l2 = self.lambdas
        V0 = (self.alpha / 6.0) * (1 / l1**2 + 1 / l2**2 - 1 / (l1 + l2) ** 2) \
            * self.d[0] * self.d[1] * math.sin(self.phi[0] - self.phi[1])
        return 2.0 * math.pi * V0

    def spec(self, description: str = ""):
        """The swimmer as a swimmer file (:func:`mjswim.swimmers.prescribed_three_sphere`)."""
        from ..swimmers import prescribed_three_sphere

        return prescribed_three_sphere(self.alpha, self.lambda1, self.d, self.phi, description)

    def as_dict(self) -> dict:
        return {"alpha": self.alpha, "lambda1": self.lambda1, "d": list(self.d), "phi": list(self.phi)}


def exact_displacement(stroke: Stroke, mobility: str, n: int = 4096) -> float:
    """Exact net displacement per period of the prescribed stroke under ``mobility``.

    ``x' = c(L) . L'`` with ``c = w G^-1`` (:func:`mjswim.hydro.mean_velocity_one_form`),
    integrated by the trapezoidal rule on the periodic integrand (spectrally accurate).
    """
    t = np.linspace(0.0, PERIOD, n, endpoint=False)
    L, Ld = stroke.lengths(t), stroke.rates(t)
    vals = [hydro.mean_velocity_one_form(L[0, k], L[1, k], stroke.alpha, 1.0, mobility) @ Ld[:, k]
            for k in range(n)]
    return float(np.sum(vals) * PERIOD / n)


__all__ = ["Stroke", "exact_displacement"]

"""Per-period performance measures (paper, section "Optimization")."""

from __future__ import annotations

import math

import numpy as np


def work_per_distance(work: float, delta_x: float) -> float:
    """zeta = W / |delta_x|: work per travelled body length (inf when the swimmer does not move)."""
    return math.inf if delta_x == 0.0 else work / abs(delta_x)


def efficiency(alpha: float, delta_x: float, work: float) -> float:
    """Lighthill's efficiency eta = 9 alpha delta_x^2 / W.

    The power to drag three spheres (drag 18 pi mu a) at the mean speed, over the mean power
    of the active elements; in the paper's units it reduces to 9 alpha delta_x^2 / W.
    """
    return math.nan if work == 0.0 else 9.0 * alpha * delta_x**2 / work


def measures(alpha: float, delta_x: float, work: float) -> dict:
    """The per-period measures of a route: ``{delta_x, work, zeta, eta}`` (zeta = W/|delta_x|,
    eta = 9 alpha delta_x^2 / W), the one place they are put together."""
    return {"delta_x": delta_x, "work": work, "zeta": work_per_distance(work, delta_x),
            "eta": efficiency(alpha, delta_x, work)}


def work_from_samples(t: np.ndarray, dsigma: np.ndarray, tau: np.ndarray, Lambda: np.ndarray,
                      K) -> float:
    """W = int sigma (tau'/K - Lambda') dt over one period from samples (eq. power).

    Integrated by parts, ``W = -int sigma' (tau/K - Lambda) dt`` (sigma is periodic and the
    boundary term vanishes on a periodic orbit), with sigma' known exactly (dsigma, from sigma_dot); the trapezoidal rule
    on a periodic integrand is spectrally accurate.  ``t`` spans one period, endpoints included.
    """
    total = 0.0
    for i in range(2):
        if K[i] is None:
            continue
        f = -dsigma[i] * (tau[i] / K[i] - Lambda[i])
        total += float(np.trapezoid(f, t))
    return total


def sigma_dot(forcing, eps: float, t: np.ndarray) -> np.ndarray:
    """d sigma_i / dt* of sigma = eps * sigma~ (a Forcing), shape (2, len(t))."""
    return eps * forcing.sigma_tilde(t, derivative=1)

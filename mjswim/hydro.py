"""The one hydrodynamic force law, shared by the reduced model and the MuJoCo model.

Three spheres of radius ``a`` on a line, in a fluid of viscosity ``mu``.  The velocities ``v``
and the forces ``f`` the spheres exert on the fluid (projected on the axis) are related by
``v = M(x) f`` (paper, eqs. oseen1-oseen3); the fluid exerts ``-f = -R(x) v`` on the spheres
with ``R = M^-1``.  Mobility models for the pair term along the line of centres:

* ``oseen``: ``1 / (4 pi mu r)``, the paper's (point forces);
* ``rpy``: Rotne-Prager-Yamakawa, ``(1 / (4 pi mu r)) (1 - 2 a^2 / (3 r^2))`` (finite size);
* ``stokes``: no interaction; the swimmer then cannot move (each sphere feels only its own
  Stokes drag, and the arm forces sum to zero).

Units are whatever the caller uses consistently; the dimensionless model uses ``mu = 1`` and
lengths in body lengths, so ``a = alpha``.
"""

from __future__ import annotations

import math

import numpy as np

MOBILITIES = ("oseen", "rpy", "stokes")

# f = E T: arm tensions (arm 1, arm 2) to forces the spheres exert on the fluid
# (eqs. balance1-balance3); the arm lengths change as L' = -E^T v (eqs. kine1-kine2).
E = np.array([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]])


class HydroError(ValueError):
    """The geometry is outside where the mobility model holds (overlap, loss of definiteness)."""


def check_mobility(model: str) -> str:
    if model not in MOBILITIES:
        raise ValueError(f"mobility={model!r}: choose one of {', '.join(MOBILITIES)}")
    return model


def pair_mobility(r: float, a: float, mu: float, model: str) -> tuple[float, float]:
    """Pair mobility along the line of centres at distance ``r`` and its derivative in ``r``."""
    if model == "oseen":
        m = 1.0 / (4.0 * math.pi * mu * r)
        return m, -m / r
    if model == "rpy":
        c = 1.0 / (4.0 * math.pi * mu)
        return c * (1.0 / r - 2.0 * a * a / (3.0 * r**3)), c * (-1.0 / r**2 + 2.0 * a * a / r**4)
    if model == "stokes":
        return 0.0, 0.0
    raise ValueError(f"mobility={model!r}: choose one of {', '.join(MOBILITIES)}")


def check_geometry(L1: float, L2: float, a: float) -> None:
    """Raise :class:`HydroError` if two spheres overlap (an arm shorter than 2a)."""
    for i, L in enumerate((L1, L2), start=1):
        if not math.isfinite(L):
            raise HydroError(f"arm {i} length is {L}: the integration diverged")
        if L < 2.0 * a:
            raise HydroError(
                f"spheres overlap: arm {i} has length {L:.6g} < 2a = {2 * a:.6g}. The mobility "
                "relations hold only for separated spheres; reduce the forcing amplitude eps or "
                "the radius alpha")


def mobility_matrix(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """The 3x3 mobility ``M`` with ``v = M f`` for arm lengths L1, L2 (eqs. oseen1-oseen3)."""
    self_term = 1.0 / (6.0 * math.pi * mu * a)
    m12, _ = pair_mobility(L1, a, mu, model)
    m23, _ = pair_mobility(L2, a, mu, model)
    m13, _ = pair_mobility(L1 + L2, a, mu, model)
    return np.array([[self_term, m12, m13], [m12, self_term, m23], [m13, m23, self_term]])


def mobility_derivatives(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """``dM/dL1`` and ``dM/dL2``, shape (2, 3, 3)."""
    _, d12 = pair_mobility(L1, a, mu, model)
    _, d23 = pair_mobility(L2, a, mu, model)
    _, d13 = pair_mobility(L1 + L2, a, mu, model)
    dM = np.zeros((2, 3, 3))
    dM[0, 0, 1] = dM[0, 1, 0] = d12
    dM[1, 1, 2] = dM[1, 2, 1] = d23
    dM[:, 0, 2] = dM[:, 2, 0] = d13
    return dM


def resistance_matrix(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """``R = M^-1``: the fluid exerts ``-R v`` on the spheres.  Checks overlap and definiteness."""
    check_geometry(L1, L2, a)
    M = mobility_matrix(L1, L2, a, mu, model)
    eig = np.linalg.eigvalsh(M)
    if eig[0] <= 0.0:
        raise HydroError(
            f"the {model} mobility matrix is not positive definite at L1={L1:.6g}, L2={L2:.6g} "
            f"(a={a:.6g}; smallest eigenvalue {eig[0]:.3g}): the spheres are too close for this "
            "mobility model; use a smaller eps or alpha, or --mobility rpy")
    return np.linalg.inv(M)


def arm_mobility(L1: float, L2: float, a: float, mu: float, model: str) -> tuple[np.ndarray, np.ndarray]:
    """``G`` (2x2) and ``w`` (2,) with ``L' = G T`` and ``x' = w . T`` for arm tensions ``T``.

    ``x`` is the mean of the three sphere positions.  For ``oseen`` ``G`` is eqs. ODE1-ODE2;
    ``w`` is the exact Oseen mean velocity (not the paper's small-radius formula V_0).
    """
    M = mobility_matrix(L1, L2, a, mu, model)
    ME = M @ E
    return -E.T @ ME, ME.sum(axis=0) / 3.0


def arm_mobility_derivatives(L1: float, L2: float, a: float, mu: float,
                             model: str) -> tuple[np.ndarray, np.ndarray]:
    """``dG/dL_k`` (2, 2, 2) and ``dw/dL_k`` (2, 2), index k first."""
    dM = mobility_derivatives(L1, L2, a, mu, model)
    dME = dM @ E
    return -np.einsum("ji,kjl->kil", E, dME), dME.sum(axis=1) / 3.0


def paper_velocity_coefficients(L1: float, L2: float, a: float) -> np.ndarray:
    """``c`` with ``x' = c . L'``: the paper's leading-order-in-a/L velocity, eq. V_0 (ODEsystem3)."""
    s = L1 + L2
    return (a / 6.0) * np.array([-1.0 / s + 2.0 / L2 - 1.0 / L1, 1.0 / s - 2.0 / L1 + 1.0 / L2])


def paper_velocity_coefficient_derivatives(L1: float, L2: float, a: float) -> np.ndarray:
    """``dc/dL_k``, shape (2 [k], 2 [component])."""
    s2 = (L1 + L2) ** 2
    return (a / 6.0) * np.array([
        [1.0 / s2 + 1.0 / L1**2, -1.0 / s2 + 2.0 / L1**2],
        [1.0 / s2 - 2.0 / L2**2, -1.0 / s2 - 1.0 / L2**2],
    ])


def mean_velocity_one_form(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """``c`` with ``x' = c . L'`` for the exact mean velocity of the mobility model: ``w G^-1``."""
    G, w = arm_mobility(L1, L2, a, mu, model)
    return np.linalg.solve(G.T, w)

"""Leading-order theory in the active tension eps, for any Fourier forcing and any lambda1.

The reduced model linearised about rest, ``X' = A X + g(t*)`` (paper, eqs. variational_system,
A, B, g), is solved harmonic by harmonic (eq. linear_system_compact_appendix): for each j,

    [[-A, -j I], [j I, -A]] [X_s; X_c] = [g_s; g_c],

and the per-period metrics follow at order eps^2:

* ``delta_x`` from the paper's velocity formula, eq. deltax_nondim, extended to harmonics:
  ``(alpha/6)(1/lambda1^2 + 1/lambda2^2 - 1) sum_j 2 pi j (a_2j b_1j - a_1j b_2j)``;
* ``delta_x_oseen`` from the exact mean velocity of the mobility model: the mean velocity is a
  one-form ``c(Lambda) . Lambda'`` in shape space, and over a small loop its integral is
  ``curl c`` at rest times the signed area (Stokes' theorem);
* ``work`` from eq. power: ``pi sum_j j sum_i [(b~ c - a~ d)/K_i - (b~ a - a~ b)]``.

Everything here is built from :mod:`mjswim.hydro` (the same force law as the reduced model) but
not from the reduced model's code, so the two can be tested against each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import hydro
from ..forcing import Forcing
from ..metrics import efficiency, work_per_distance
from ..params import Params
from ..settings import PAPER_FORMULA_MOBILITIES


def linear_system(params: Params, mobility: str = "oseen") -> tuple[np.ndarray, np.ndarray]:
    """``A`` (n x n) and the forcing map ``F`` (n x 2) with ``g = F sigma~`` at rest.

    State ``(u1, u2, tau_1, tau_2)`` for two muscles (eq. A), ``(u1, u2, tau_2)`` for the
    muscle-spring swimmer (eq. B); ``u_i = Lambda_i - lambda_i``.
    """
    p = params
    G0, _ = hydro.arm_mobility(p.lambda1, p.lambda2, p.alpha, 1.0, mobility)
    muscles = p.muscle_arms
    n = 2 + len(muscles)
    A = np.zeros((n, n))
    F = np.zeros((n, 2))
    # Lambda' = G0 tau, with tau_1 = H u1 for the spring arm.
    for k, i in enumerate(muscles):
        A[:2, 2 + k] = G0[:, i]
    if p.variant == "muscle-spring":
        A[:2, 0] += G0[:, 0] * p.H
    # tau_i' = -(Js + Jp) tau_i + Js sigma_i + Jp K u_i + K Lambda_i'
    for k, i in enumerate(muscles):
        A[2 + k] = p.K[i] * A[i]
        A[2 + k, i] += p.Jp[i] * p.K[i]
        A[2 + k, 2 + k] -= p.Js[i] + p.Jp[i]
        F[2 + k, i] = p.Js[i]
    return A, F


def harmonic_response(A: np.ndarray, g_s: np.ndarray, g_c: np.ndarray, j: int) -> tuple[np.ndarray, np.ndarray]:
    """(X_s, X_c) solving eq. linear_system_compact_appendix for harmonic ``j``."""
    n = A.shape[0]
    I = np.eye(n)
    big = np.block([[-A, -j * I], [j * I, -A]])
    x = np.linalg.solve(big, np.concatenate([g_s, g_c]))
    return x[:n], x[n:]


def characteristic_polynomial(A: np.ndarray) -> np.ndarray:
    """Coefficients [1, c_{n-1}, ..., c_0] of det(x I - A), by Faddeev-LeVerrier.

    Computed from matrix products only, so it is independent of the eigenvalue solver.
    """
    n = A.shape[0]
    coeffs = [1.0]
    Mk = np.zeros_like(A)
    c = 1.0
    for k in range(1, n + 1):
        Mk = A @ Mk + c * np.eye(n)
        c = -np.trace(A @ Mk) / k
        coeffs.append(c)
    return np.array(coeffs)


def routh_hurwitz(coeffs: np.ndarray) -> tuple[bool, list[float]]:
    """Routh's criterion: (all roots in the open left half-plane, first column of the table)."""
    coeffs = np.asarray(coeffs, float)
    n = len(coeffs) - 1
    rows = [list(coeffs[0::2]), list(coeffs[1::2])]
    width = len(rows[0])
    rows = [r + [0.0] * (width - len(r)) for r in rows]
    for _ in range(n - 1):
        upper, lower = rows[-2], rows[-1]
        if lower[0] == 0.0:
            return False, [r[0] for r in rows]
        new = [(lower[0] * upper[k + 1] - upper[0] * lower[k + 1]) / lower[0] for k in range(width - 1)]
        rows.append(new + [0.0])
    first = [r[0] for r in rows]
    return bool(all(v > 0 for v in first)), first


def exact_velocity_curl(params: Params, mobility: str) -> float:
    """``d c_2/d Lambda1 - d c_1/d Lambda2`` at rest for the exact mean velocity one-form ``c``."""
    p = params
    L1, L2 = p.lambda1, p.lambda2
    G, w = hydro.arm_mobility(L1, L2, p.alpha, 1.0, mobility)
    dG, dw = hydro.arm_mobility_derivatives(L1, L2, p.alpha, 1.0, mobility)
    c = np.linalg.solve(G.T, w)
    # c = G^-T w  =>  dc/dL_k = G^-T (dw_k - dG_k^T c)
    dc = [np.linalg.solve(G.T, dw[k] - dG[k].T @ c) for k in range(2)]
    return float(dc[0][1] - dc[1][0])


def paper_velocity_curl(params: Params) -> float:
    """The same curl for the paper's formula V_0: (alpha/3)(1/lambda1^2 + 1/lambda2^2 - 1)."""
    dc = hydro.paper_velocity_coefficient_derivatives(params.lambda1, params.lambda2, params.alpha)
    return float(dc[0][1] - dc[1][0])


@dataclass(frozen=True)
class Theory:
    """Leading-order results; every ``*_per_eps2`` is the coefficient of eps^2.

    ``delta_x_per_eps2``: from the exact mean velocity of the mobility model (as the orbits'
    ``delta_x``); ``delta_x_paper_per_eps2``: from the paper's small-radius velocity formula (eq.
    deltax_nondim), None where it does not apply (:data:`~mjswim.settings.PAPER_FORMULA_MOBILITIES`);
    ``zeta`` = W/|delta_x| and ``eta_per_eps2`` from the first, ``zeta_paper`` and
    ``eta_paper_per_eps2`` from the second (zeta does not depend on eps at leading order).
    """

    harmonics: dict          # j -> (X_s, X_c): first-order state coefficients
    A: np.ndarray
    delta_x_per_eps2: float
    delta_x_paper_per_eps2: float | None
    work_per_eps2: float
    zeta: float
    eta_per_eps2: float
    zeta_paper: float | None
    eta_paper_per_eps2: float | None
    eigenvalues: np.ndarray
    characteristic_polynomial: np.ndarray
    routh_first_column: list
    stable: bool
    params: Params
    forcing: Forcing
    mobility: str

    def first_order(self, t) -> np.ndarray:
        """X(t*) = sum_j X_s sin(j t*) + X_c cos(j t*): the O(eps) state divided by eps."""
        t = np.asarray(t, float)
        out = np.zeros((self.A.shape[0],) + t.shape)
        for j, (Xs, Xc) in self.harmonics.items():
            out += np.multiply.outer(Xs, np.sin(j * t)) + np.multiply.outer(Xc, np.cos(j * t))
        return out

    def loop(self, eps: float, t) -> np.ndarray:
        """Leading-order shape loop (Lambda1, Lambda2)(t*) at amplitude eps."""
        u = self.first_order(t)[:2]
        return np.array([self.params.lambda1, self.params.lambda2])[:, None] + eps * u

    def tensions(self, eps: float, t) -> np.ndarray:
        """Leading-order tensions (tau_1, tau_2)(t*) at amplitude eps."""
        X = self.first_order(t)
        if self.params.variant == "muscle-spring":
            return eps * np.array([self.params.H * X[0], X[2]])
        return eps * X[2:4]

    def at_eps(self, eps: float) -> dict:
        """delta_x, delta_x_paper, work, zeta, eta, zeta_paper, eta_paper at amplitude eps
        (leading order; the paper's None where its formula does not apply)."""
        e2 = eps**2
        paper = self.delta_x_paper_per_eps2 is not None
        return {"delta_x": self.delta_x_per_eps2 * e2,
                "delta_x_paper": self.delta_x_paper_per_eps2 * e2 if paper else None,
                "work": self.work_per_eps2 * e2, "zeta": self.zeta,
                "eta": self.eta_per_eps2 * e2, "zeta_paper": self.zeta_paper,
                "eta_paper": self.eta_paper_per_eps2 * e2 if paper else None}


def leading_order(params: Params, forcing: Forcing, mobility: str = "oseen") -> Theory:
    """The O(eps) periodic solution and the O(eps^2) per-period metrics."""
    hydro.check_mobility(mobility)
    forcing.check_active(params.muscle_arms)
    p = params
    A, F = linear_system(p, mobility)
    muscles = p.muscle_arms
    harmonics = {}
    area = 0.0   # sum_j j (a_2j b_1j - a_1j b_2j) = (1/(2 pi)) int (u1 u2' - u1' u2) dt*
    work = 0.0
    for j in forcing.harmonics:
        coeff = forcing.coefficients(j)      # [[a~1, b~1], [a~2, b~2]]
        Xs, Xc = harmonic_response(A, F @ coeff[:, 0], F @ coeff[:, 1], j)
        harmonics[j] = (Xs, Xc)
        (a1, a2), (b1, b2) = Xs[:2], Xc[:2]
        area += j * (a2 * b1 - a1 * b2)
        for k, i in enumerate(muscles):
            at, bt = coeff[i]
            c, d = Xs[2 + k], Xc[2 + k]
            a, b = Xs[i], Xc[i]
            work += math.pi * j * ((bt * c - at * d) / p.K[i] - (bt * a - at * b))
    dx = exact_velocity_curl(p, mobility) * math.pi * area
    dx_paper = paper_velocity_curl(p) * math.pi * area if mobility in PAPER_FORMULA_MOBILITIES else None
    poly = characteristic_polynomial(A)
    stable, first_column = routh_hurwitz(poly)
    return Theory(harmonics=harmonics, A=A, delta_x_per_eps2=dx, delta_x_paper_per_eps2=dx_paper,
                  work_per_eps2=work, zeta=work_per_distance(work, dx),
                  eta_per_eps2=efficiency(p.alpha, dx, work),
                  zeta_paper=None if dx_paper is None else work_per_distance(work, dx_paper),
                  eta_paper_per_eps2=None if dx_paper is None else efficiency(p.alpha, dx_paper, work),
                  eigenvalues=np.linalg.eigvals(A),
                  characteristic_polynomial=poly, routh_first_column=first_column, stable=stable,
                  params=p, forcing=forcing, mobility=mobility)

"""The paper's closed-form results and proof steps, implemented exactly as printed.

No simulation or metric of mjswim is computed from these: they are the paper's side of each
comparison, read by the tests and by :func:`mjswim.studies.crosscheck.errata_checks`, which set every
printed formula against an independent route (the linear solves and the Faddeev-LeVerrier /
Routh computations of :mod:`mjswim.models.theory`, the reduced model) and record where the paper is
wrong (see ERRATA.md).  Each function names the equation (or, where the paper gives none, the
step) it transcribes.  Only the paper's special cases are covered: identical muscle arms with
lambda1 = lambda2 = 1/2 (section 2), and the muscle-spring swimmer (section 3).
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Params

PI = math.pi


# --- Two muscle-like arms (section 2) ------------------------------------------------------

def QR(alpha: float) -> tuple[float, float]:
    """Q and R below eq. A (lambda1 = lambda2 = 1/2)."""
    return (1 / PI) * (1 - 1 / (3 * alpha)), (1 / PI) * (1 / (6 * alpha) - 3 / 4)


def _identical(p: Params) -> tuple[float, float, float, float]:
    if p.variant != "two-muscle" or p.Js[0] != p.Js[1] or p.Jp[0] != p.Jp[1] or p.K[0] != p.K[1] \
            or p.lambda1 != 0.5:
        raise ValueError("the paper's closed forms hold for identical arms with lambda1 = 1/2")
    return p.Js[0], p.Jp[0], p.K[0], p.Js[0] + p.Jp[0]


def matrix_A(p: Params) -> np.ndarray:
    """Eq. A."""
    Js, Jp, K, Jt = _identical(p)
    return matrix_A_of(Js, Jp, K, *QR(p.alpha))


def matrix_A_of(Js: float, Jp: float, K: float, Q: float, R: float) -> np.ndarray:
    """Eq. A for given Q and R (so that it can be evaluated beyond the admissible alpha)."""
    Jt = Js + Jp
    return np.array([[0, 0, Q, R], [0, 0, R, Q], [Jp * K, 0, K * Q - Jt, K * R],
                     [0, Jp * K, K * R, K * Q - Jt]], float)


def char_poly_A(p: Params) -> np.ndarray:
    """Eq. characteristic_poly: [1, a3, a2, a1, a0]."""
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    a3 = 2 * (Jt - K * Q)
    a2 = K**2 * (Q**2 - R**2) + Jt**2 - 2 * Jt * K * Q - 2 * Jp * K * Q
    a1 = Jp * K**2 * (Q**2 - R**2) - 2 * Jp * K * Q * Jt
    a0 = (Jp * K) ** 2 * (Q**2 - R**2)
    return np.array([1.0, a3, a2, a1, a0])


def routh_b3_steps(p: Params) -> tuple[float, float]:
    """The second and third lines of the derivation of b3 = a2 - a1/a3 in section 2.1:

    ``a2 + (2 Jp K Q J~ - Jp (KQ)^2 + Jp (KR)^2) / (2 (J~ - KQ))`` and
    ``a2 + Jp K Q / 2 + Jp K Q (J~ - (KR)^2/(KQ)) / (2 (J~ - KQ))``, with the printed a2.
    """
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    a2 = char_poly_A(p)[2]
    line2 = a2 + (2 * Jp * K * Q * Jt - Jp * (K * Q) ** 2 + Jp * (K * R) ** 2) / (2 * (Jt - K * Q))
    line3 = a2 + Jp * K * Q / 2 + Jp * K * Q * (Jt - (K * R) ** 2 / (K * Q)) / (2 * (Jt - K * Q))
    return line2, line3


def routh_step_inequality(p: Params) -> tuple[float, float]:
    """Both sides of the step "since |Q| < R, J~ - (KR)^2/(KQ) <= J~ - KQ" (section 2.1)."""
    Js, Jp, K, Jt = _identical(p)
    return routh_step_inequality_of(Jt, K, *QR(p.alpha))


def routh_step_inequality_of(Jt: float, K: float, Q: float, R: float) -> tuple[float, float]:
    """:func:`routh_step_inequality` for given J~, K, Q, R (also for Q, R no alpha gives)."""
    return Jt - (K * R) ** 2 / (K * Q), Jt - K * Q


def routh_b3_lower_bound(p: Params) -> float:
    """Right-hand side of eq. lower_bound_b3: K^2(Q^2-R^2) + J~^2 - 3 Jp K Q - 2 Js K Q."""
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    return K**2 * (Q**2 - R**2) + Jt**2 - 3 * Jp * K * Q - 2 * Js * K * Q


def routh_c2_lower_bound(p: Params) -> float:
    """The printed lower bound of a1 b3 - a3 b2 (section 2.1, the step after eq. lower_bound_b3)::

        (Q^2-R^2)[2 Jp K^4 Q^2 + 2 Jp J~^2 K^2 - 4 Jp Js K^3 Q - 6 Jp^2 K^3 J~ Q]
        - 2 Jp J~ K^3 Q (Q^2-R^2) - 2 Jp J~^3 K Q + 4 (Jp K)^2 J~ Q^2
        + 4 Jp Js J~ (KQ)^2 + 2 (J~ - KQ)(Jp K)^2 R^2

    as printed (erratum 10: it is not a lower bound).
    """
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    S = Q**2 - R**2
    return (S * (2 * Jp * K**4 * Q**2 + 2 * Jp * Jt**2 * K**2 - 4 * Jp * Js * K**3 * Q
                 - 6 * Jp**2 * K**3 * Jt * Q)
            - 2 * Jp * Jt * K**3 * Q * S - 2 * Jp * Jt**3 * K * Q + 4 * (Jp * K) ** 2 * Jt * Q**2
            + 4 * Jp * Js * Jt * (K * Q) ** 2 + 2 * (Jt - K * Q) * (Jp * K) ** 2 * R**2)


def M_entries(p: Params, j: int = 1) -> tuple[float, float, float, float]:
    """M_1..M_4 below eq. M (j = 1) and the entries of the appendix's M(j)."""
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    return j + Jp * K * Q / j, Jp * K * R / j, Jt - K * Q, K * R


def matrix_M(p: Params, j: int = 1) -> np.ndarray:
    """Eq. M (j = 1) and the appendix's M(j)."""
    M1, M2, M3, M4 = M_entries(p, j)
    return np.array([[M1, M2, M3, -M4], [M2, M1, -M4, M3], [-M3, M4, M1, M2], [M4, -M3, M2, M1]])


def det_M(p: Params) -> float:
    """The printed closed form of det(M)."""
    M1, M2, M3, M4 = M_entries(p)
    return ((M1**2 - M2**2) ** 2 + (M3**2 - M4**2) ** 2 + 2 * (M1 * M3 + M2 * M4) ** 2
            + 2 * (M1 * M4 + M2 * M3) ** 2)


def m_coefficients(p: Params) -> tuple[float, float, float, float]:
    """m_1..m_4 below eq. M^-1."""
    M1, M2, M3, M4 = M_entries(p)
    m1 = M1**3 + 2 * M2 * M3 * M4 + M1 * M3**2 - M1 * M2**2 + M1 * M4**2
    m2 = M2**3 + 2 * M1 * M3 * M4 + M2 * M4**2 + M2 * M3**2 - M1**2 * M2
    m3 = -(M3**3) - 2 * M1 * M2 * M4 + M3 * M4**2 - M1**2 * M3 - M2**2 * M3
    m4 = -(M4**3) - 2 * M1 * M2 * M3 - M1**2 * M4 + M3**2 * M4 - M2**2 * M4
    return m1, m2, m3, m4


def M_inverse(p: Params) -> np.ndarray:
    """The printed M^-1 = (1/det M) [[m1, m2, m3, -m4], ...], with the printed det M."""
    m1, m2, m3, m4 = m_coefficients(p)
    return np.array([[m1, m2, m3, -m4], [m2, m1, -m4, m3], [-m3, m4, m1, m2],
                     [m4, -m3, m2, m1]]) / det_M(p)


def first_order_coefficients(p: Params, at1: float, bt1: float, at2: float, bt2: float) -> dict:
    """(c, d) from eq. c,d with the printed M^-1, then (a, b) from eqs. linear_sys_1-4."""
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    c1, c2, d1, d2 = Js * M_inverse(p) @ np.array([bt1, bt2, -at1, -at2])
    return {"a1": Q * d1 + R * d2, "a2": R * d1 + Q * d2, "b1": -Q * c1 - R * c2,
            "b2": -R * c1 - Q * c2, "c1": c1, "c2": c2, "d1": d1, "d2": d2}


def delta_x_ab(alpha: float, a1: float, b1: float, a2: float, b2: float) -> float:
    """Eq. deltax_ab divided by eps^2: (7 pi alpha / 3)(a2 b1 - a1 b2)."""
    return 7 * PI * alpha / 3 * (a2 * b1 - a1 * b2)


def delta_x_final(p: Params, at1: float, bt1: float, at2: float, bt2: float) -> float:
    """Eq. deltax_final_formula divided by eps^2."""
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    m1, m2, m3, m4 = m_coefficients(p)
    return (7 * PI * p.alpha / 3 * (Q**2 - R**2) * (Js / det_M(p)) ** 2
            * ((m1 * m4 + m2 * m3) * (at2**2 + bt2**2 - at1**2 - bt1**2)
               + (m1**2 - m2**2 + m3**2 - m4**2) * (bt1 * at2 - bt2 * at1)))


def delta_x_synchronised(p: Params, at1: float, bt1: float, ratio: float) -> float:
    """The printed leading term for (a~2, b~2) = eta (a~1, b~1), divided by eps^2 (factor eta - 1)."""
    Js, Jp, K, Jt = _identical(p)
    Q, R = QR(p.alpha)
    m1, m2, m3, m4 = m_coefficients(p)
    return (7 * PI * p.alpha / 3 * (Q**2 - R**2) * (Js / det_M(p)) ** 2 * (m1 * m4 + m2 * m3)
            * (at1**2 + bt1**2) * (ratio - 1))


def work_two_muscle(p: Params, at1, bt1, at2, bt2, coeffs: dict) -> float:
    """The printed W divided by eps^2 (section 2.4)."""
    K = p.K[0]
    c = coeffs
    return PI * ((bt1 * c["c1"] - at1 * c["d1"] + bt2 * c["c2"] - at2 * c["d2"]) / K
                 + at1 * c["b1"] + at2 * c["b2"] - bt1 * c["a1"] - bt2 * c["a2"])


#: Section 2.4's asymptotics of the leading-order measures, as printed (section 3.4: "exactly
#: the same"): ``{(measure, end): p}`` for "= O(omega^p)", ``end`` "high" for omega -> infinity
#: and "low" for omega -> 0.  Each is an upper bound; ERRATA.md entry 6 says which hold.
ASYMPTOTIC_CLAIMS = {("delta_x", "high"): -2, ("delta_x", "low"): 2, ("zeta", "high"): 2,
                     ("zeta", "low"): -1, ("eta", "high"): -4, ("eta", "low"): 3}


# --- One muscle-like arm and one passive spring (section 3) --------------------------------

def PQR(p: Params) -> tuple[float, float, float]:
    """P, Q, R below eq. B."""
    l1, l2, a = p.lambda1, p.lambda2, p.alpha
    return ((1 / PI) * (1 / (2 * l1) - 1 / (3 * a)), (1 / PI) * (1 / (2 * l2) - 1 / (3 * a)),
            (1 / PI) * (1 / (6 * a) - 1 / (4 * l1) - 1 / (4 * l2) + 1 / 4))


def _spring(p: Params) -> tuple[float, float, float, float, float]:
    if p.variant != "muscle-spring":
        raise ValueError("section 3's closed forms are for the muscle-spring swimmer")
    return p.Js[1], p.Jp[1], p.K[1], p.Js[1] + p.Jp[1], p.H


def matrix_B(p: Params) -> np.ndarray:
    """Eq. B."""
    Js, Jp, K, Jt, H = _spring(p)
    P, Q, R = PQR(p)
    return np.array([[P * H, 0, R], [R * H, 0, Q], [K * H * R, Jp * K, K * Q - Jt]])


def forcing_vector_elastic(p: Params) -> np.ndarray:
    """Eq. g_elastic as printed: (0, 0, Jp) times sigma~."""
    Js, Jp, K, Jt, H = _spring(p)
    return np.array([0.0, 0.0, Jp])


def char_poly_B(p: Params) -> np.ndarray:
    """Eq. characteristic_poly_elastic: [1, a2, a1, a0]."""
    Js, Jp, K, Jt, H = _spring(p)
    P, Q, R = PQR(p)
    return np.array([1.0, Jt - K * Q - P * H,
                     K * H * (P * Q - R**2) - P * Jt * H - Jp * K * Q,
                     Jp * K * H * (P * Q - R**2)])


def routh_b2_elastic_numerator(p: Params) -> float:
    """The second line of a1 a2 - a0 in section 3.1 (the numerator of b2 = (a1 a2 - a0)/a2):
    ``(Js - QK - PH)(KH(PQ - R^2) - PH J~ - QK Jp) + Jp(-PH J~ - QK Jp)``."""
    Js, Jp, K, Jt, H = _spring(p)
    P, Q, R = PQR(p)
    return ((Js - Q * K - P * H) * (K * H * (P * Q - R**2) - P * H * Jt - Q * K * Jp)
            + Jp * (-P * H * Jt - Q * K * Jp))


def N_entries(p: Params, j: int = 1) -> tuple[float, float]:
    """N_1, N_2 below eq. linear_problem_N (j = 1), and the appendix's N_1(j), N_2(j) as printed
    (its ``J^2 K Q`` read as ``j^2 K Q``)."""
    Js, Jp, K, Jt, H = _spring(p)
    P, Q, R = PQR(p)
    if j == 1:
        N1 = Jt * (1 + P**2 * H**2) + K * H**2 * (P * R**2 - P**2 * Q) + K * H * Jp * R**2 - K * Q
        N2 = 1 + H**2 * P**2 + K * H * R**2 + K * H**2 * Jp * (P**2 * Q - P * R**2) + Q * K * Jp
        return N1, N2
    N1 = (Jt * (j**2 + P**2 * H**2) + K * H**2 * (P * R**2 - P**2 * Q) + K * H * Jp * R**2 / j**2
          - j**2 * K * Q)
    N2 = (j**3 + j * H**2 * P**2 + j * K * H * R**2 + K * H**2 * Jp * (P**2 * Q - P * R**2)
          + j**2 * Q * K * Jp)
    return N1, N2


def matrix_N(p: Params, j: int = 1) -> np.ndarray:
    """Eq. N (j = 1) and the appendix's N(j)."""
    P, Q, R = PQR(p)
    N1, N2 = N_entries(p, j)
    return np.array([[N1, -N2], [N2, N1]]) / (j**2 + P**2 * p.H**2)


def first_order_coefficients_elastic(p: Params, at: float, bt: float) -> dict:
    """(c, d) = Js N^-1 (a~, b~), then a1, a2, b1, b2 from eqs. ale001-ale004."""
    Js, Jp, K, Jt, H = _spring(p)
    P, Q, R = PQR(p)
    c, d = Js * np.linalg.solve(matrix_N(p), np.array([at, bt]))
    D = 1 + P**2 * H**2
    return {"c": c, "d": d,
            "a1": -P * R * H / D * c + R / D * d,
            "a2": R * H * (P**2 * R * H**2 / D - R) * c + (Q - P * R**2 * H**2 / D) * d,
            "b1": (P**2 * R * H**2 / D - R) * c - P * R * H / D * d,
            "b2": (P * R**2 * H**2 / D - Q) * c - R**2 * H / D * d}


def work_elastic(p: Params, at: float, bt: float, coeffs: dict) -> float:
    """The printed W divided by eps^2 (section 3.4), reading c_2, d_2 as c, d."""
    K = p.K[1]
    c = coeffs
    return PI * ((bt * c["c"] - at * c["d"]) / K + at * c["b2"] - bt * c["a2"])

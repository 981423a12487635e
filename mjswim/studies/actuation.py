"""Optimal first-harmonic actuation at leading order in eps.

With sigma~_i = a~_i sin t* + b~_i cos t* (eqs. sigmatilde1-sigmatilde2), the O(eps) response is
linear in the coefficients ``x`` and the per-period metrics are quadratic forms at O(eps^2):

    delta_x / eps^2 = x^T D x,      W / eps^2 = x^T W x,
    eta / eps^2 = 9 alpha (x^T D x)^2 / (x^T W x)        (eta = 9 alpha delta_x^2 / W),

with ``x = (a~1, b~1, a~2, b~2)`` for two muscles and ``x = (a~2, b~2)`` for the muscle-spring
swimmer (arm 2 is the muscle).  D and W are built from :func:`mjswim.models.theory.leading_order` by
polarisation, ``M_ij = (q(e_i + e_j) - q(e_i - e_j)) / 4``, exact for a quadratic form.

Optima (all at leading order, so independent of eps apart from the eps^2 factor):

* :func:`max_displacement`: unit-norm x maximising |delta_x|: the eigenvector of D with the
  largest |eigenvalue|;
* :func:`max_efficiency`: unit-norm x maximising eta (eta grows with |x|^2, so the norm is fixed);
* :func:`min_zeta`: x minimising zeta = W/|delta_x| (scale-free: the generalized eigenproblem
  D v = mu W v, largest |mu|);
* :func:`constrained_optimum`: the best x under the paper's bound |a~_j| + |b~_j| <= 1 per arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize

from ..forcing import Forcing
from ..params import Params
from ..models.theory import leading_order

COORDINATES = {"two-muscle": ("a1", "b1", "a2", "b2"), "muscle-spring": ("a2", "b2")}


def forcing_of(x, variant: str) -> Forcing:
    """The first-harmonic forcing with coefficients ``x`` (see :data:`COORDINATES`)."""
    x = [float(v) for v in x]
    if variant == "muscle-spring":
        return Forcing(arm2=((1, x[0], x[1]),))
    return Forcing.first_harmonic(*x)


def coefficients_of(forcing: Forcing, variant: str) -> np.ndarray:
    """``x`` of a forcing's first harmonic (other harmonics are not part of this model)."""
    c = forcing.coefficients(1)
    return c[1].copy() if variant == "muscle-spring" else c.ravel().copy()


@dataclass(frozen=True)
class QuadraticForms:
    """D, D_oseen and W with delta_x = x^T D x eps^2, W = x^T W x eps^2 (symmetric matrices).

    ``D`` uses the paper's velocity formula (eq. deltax_nondim), ``D_oseen`` the exact mean
    velocity of the mobility model; ``W`` the work of eq. power (units mu omega l^3).
    """

    D: np.ndarray
    D_oseen: np.ndarray
    W: np.ndarray
    names: tuple[str, ...]
    params: Params
    mobility: str

    def delta_x(self, x, *, oseen: bool = False) -> float:
        """delta_x / eps^2 for coefficients x."""
        x = np.asarray(x, float)
        return float(x @ (self.D_oseen if oseen else self.D) @ x)

    def work(self, x) -> float:
        """W / eps^2 for coefficients x."""
        x = np.asarray(x, float)
        return float(x @ self.W @ x)

    def eta(self, x, *, oseen: bool = False) -> float:
        """eta / eps^2 = 9 alpha (x^T D x)^2 / (x^T W x)."""
        return 9.0 * self.params.alpha * self.delta_x(x, oseen=oseen) ** 2 / self.work(x)


def quadratic_forms(params: Params, mobility: str = "oseen") -> QuadraticForms:
    """D, D_oseen and W by polarisation of :func:`mjswim.models.theory.leading_order`."""
    names = COORDINATES[params.variant]
    n = len(names)
    basis = np.eye(n)

    def q(x):
        if not np.any(x):
            return np.zeros(3)
        th = leading_order(params, forcing_of(x, params.variant), mobility)
        return np.array([th.delta_x_paper_per_eps2, th.delta_x_per_eps2, th.work_per_eps2])

    M = np.zeros((3, n, n))
    for i in range(n):
        for j in range(i, n):
            M[:, i, j] = M[:, j, i] = (q(basis[i] + basis[j]) - q(basis[i] - basis[j])) / 4.0
    return QuadraticForms(D=M[0], D_oseen=M[1], W=M[2], names=names, params=params, mobility=mobility)


@dataclass(frozen=True)
class ForcingOptimum:
    """An optimal forcing ``x`` and its leading-order metrics per eps^2, of the velocity the
    optimisation used: the paper's formula (the forms' ``D``, as the paper's section on
    optimisation does), or the exact mean (``D_oseen``, ``oseen=True``)."""

    kind: str
    x: np.ndarray
    delta_x_per_eps2: float
    work_per_eps2: float
    eta_per_eps2: float
    zeta: float

    @property
    def norm(self) -> float:
        return float(np.linalg.norm(self.x))

    def forcing(self, variant: str) -> Forcing:
        return forcing_of(self.x, variant)


def time_shift(x, phase: float) -> np.ndarray:
    """x of the forcing delayed by ``phase`` on every arm: sigma~(t*) -> sigma~(t* + phase).

    The metrics do not change (the orbit is only shifted in time), so the optima come in
    one-parameter families; see :func:`_optimum`.
    """
    x = np.asarray(x, float).reshape(-1, 2)
    c, s = math.cos(phase), math.sin(phase)
    return np.column_stack([x[:, 0] * c - x[:, 1] * s, x[:, 0] * s + x[:, 1] * c]).ravel()


def _optimum(Q: QuadraticForms, kind: str, x, oseen: bool, canonical: str | None = "shift") -> ForcingOptimum:
    x = np.asarray(x, float)
    if canonical == "shift":
        # Pick the member of the time-shift family with the first arm's forcing a pure sine
        # (b~ = 0, a~ > 0), as in the paper's tables.
        a, b = x[0], x[1]
        x = time_shift(x, -math.atan2(b, a)) if a or b else x
        x[1] = 0.0 if abs(x[1]) < 1e-14 else x[1]
    elif canonical == "sign":
        # x and -x give the same metrics (a half-period shift): largest component positive.
        x = x * (1.0 if x[np.argmax(np.abs(x))] >= 0 else -1.0)
    dx, W = Q.delta_x(x, oseen=oseen), Q.work(x)
    return ForcingOptimum(kind=kind, x=x, delta_x_per_eps2=dx, work_per_eps2=W,
                   eta_per_eps2=Q.eta(x, oseen=oseen), zeta=W / abs(dx) if dx else math.inf)


def max_displacement(Q: QuadraticForms, *, oseen: bool = False) -> ForcingOptimum:
    """Unit-norm x maximising |delta_x|: eigenvector of D with the largest |eigenvalue|."""
    vals, vecs = np.linalg.eigh(Q.D_oseen if oseen else Q.D)
    k = int(np.argmax(np.abs(vals)))
    return _optimum(Q, "max |delta_x|, |x| = 1", vecs[:, k], oseen)


def min_zeta(Q: QuadraticForms, *, oseen: bool = False) -> ForcingOptimum:
    """x minimising zeta = W/|delta_x| (any norm; returned at |x| = 1).

    zeta = x^T W x / |x^T D x|, so the optimum is the generalized eigenvector of D v = mu W v
    with the largest |mu| (W is positive definite), and zeta_min = 1/|mu|.
    """
    vals, vecs = linalg.eigh(Q.D_oseen if oseen else Q.D, Q.W)
    k = int(np.argmax(np.abs(vals)))
    v = vecs[:, k]
    return _optimum(Q, "min zeta", v / np.linalg.norm(v), oseen)


def max_efficiency(Q: QuadraticForms, *, oseen: bool = False, starts: int = 32,
                   seed: int = 0) -> ForcingOptimum:
    """Unit-norm x maximising eta ~ (x^T D x)^2 / (x^T W x).

    A smooth function on the unit sphere: multi-start quasi-Newton on y/|y| from the
    eigenvectors of D, the generalized eigenvectors and random points; the best is kept.
    """
    D = Q.D_oseen if oseen else Q.D
    n = D.shape[0]

    def neg(y):
        x = y / np.linalg.norm(y)
        return -(x @ D @ x) ** 2 / (x @ Q.W @ x)

    rng = np.random.default_rng(seed)
    candidates = list(np.linalg.eigh(D)[1].T) + list(linalg.eigh(D, Q.W)[1].T)
    candidates += list(rng.normal(size=(starts, n)))
    best = None
    for y0 in candidates:
        res = optimize.minimize(neg, y0, method="BFGS", options={"gtol": 1e-12})
        if best is None or res.fun < best.fun:
            best = res
    x = best.x / np.linalg.norm(best.x)
    return _optimum(Q, "max eta, |x| = 1", x, oseen)


def _l1_direction(theta):
    """Points of the unit L1 sphere |a| + |b| = 1, parametrised by an angle."""
    c, s = np.cos(theta), np.sin(theta)
    norm = np.abs(c) + np.abs(s)
    return np.stack([c / norm, s / norm], axis=-1)


def _constrained_x(p, narms):
    """x from (theta_1, r_1, ..., theta_k, r_k) with 0 <= r <= 1."""
    parts = [np.clip(p[2 * k + 1], 0.0, 1.0) * _l1_direction(p[2 * k]) for k in range(narms)]
    return np.concatenate(parts)


def constrained_optimum(Q: QuadraticForms, objective: str = "delta_x", *, oseen: bool = False,
                        grid: int = 360, radii: int = 41) -> ForcingOptimum:
    """The best x under |a~_j| + |b~_j| <= 1 on each muscle arm (the paper's constraint).

    ``objective``: ``"delta_x"`` (max |delta_x|) or ``"eta"`` (max eta).  Both are homogeneous of
    degree 2 in x, so one arm is on its boundary at the optimum; the other arm's radius r is
    searched on [0, 1].  A grid over the boundary angles of both arms (and r) finds the basin,
    which Nelder-Mead refines; vertices (a~ or b~ = +-1) lie on the grid exactly.
    """
    if objective not in ("delta_x", "eta"):
        raise ValueError(f"objective={objective!r}: choose 'delta_x' or 'eta'")
    D = Q.D_oseen if oseen else Q.D
    narms = len(Q.names) // 2
    theta = np.linspace(0.0, 2 * np.pi, 4 * (grid // 4), endpoint=False)  # contains k pi/2
    dirs = _l1_direction(theta)                                     # (g, 2)

    def value(X):
        # X: (..., n) -> objective, vectorised
        d = np.einsum("...i,ij,...j->...", X, D, X)
        if objective == "delta_x":
            return np.abs(d)
        w = np.einsum("...i,ij,...j->...", X, Q.W, X)
        return d**2 / np.where(w > 0, w, np.inf)

    if narms == 1:
        k = int(np.argmax(value(dirs)))
        p0 = np.array([theta[k], 1.0])
    else:
        r = np.linspace(0.0, 1.0, radii)
        best, p0 = -np.inf, None
        for full in (0, 1):                       # which arm sits on its boundary
            u, v = slice(2 * full, 2 * full + 2), slice(2 - 2 * full, 4 - 2 * full)

            def split(M):
                # x^T M x = c0 + 2 r c1 + r^2 c2 for x = (u-arm at dirs[i], v-arm at r dirs[j])
                c0 = np.einsum("ia,ab,ib->i", dirs, M[u, u], dirs)[:, None]
                c1 = np.einsum("ia,ab,jb->ij", dirs, M[u, v], dirs)
                c2 = np.einsum("ja,ab,jb->j", dirs, M[v, v], dirs)[None, :]
                return [c[..., None] for c in (c0, c1, c2)]

            d0, d1, d2 = split(D)
            d = d0 + 2 * r * d1 + r**2 * d2
            if objective == "delta_x":
                V = np.abs(d)
            else:
                w0, w1, w2 = split(Q.W)
                V = d**2 / (w0 + 2 * r * w1 + r**2 * w2)
            i, j, k = np.unravel_index(int(np.argmax(V)), V.shape)
            if V[i, j, k] > best:
                best = V[i, j, k]
                pu, pv = [theta[i], 1.0], [theta[j], r[k]]
                p0 = np.array(pu + pv if full == 0 else pv + pu)
    f = lambda p: -float(value(_constrained_x(p, narms)))  # noqa: E731
    res = optimize.minimize(f, p0, method="Nelder-Mead",
                            options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 4000})
    p = res.x if res.fun <= f(p0) else p0
    x = _constrained_x(p, narms)
    label = "max |delta_x|" if objective == "delta_x" else "max eta"
    return _optimum(Q, f"{label}, |a~_j| + |b~_j| <= 1", x, oseen, canonical="sign")


def evaluate(Q: QuadraticForms, x, kind: str = "given", *, oseen: bool = False) -> ForcingOptimum:
    """The leading-order metrics of a given x, in the same form as the optima."""
    return _optimum(Q, kind, x, oseen, canonical=None)


def gains(Q: QuadraticForms, x, reference, *, oseen: bool = False) -> dict:
    """Leading-order gains of forcing ``x`` over ``reference``: ``{"delta_x": |delta_x(x)| /
    |delta_x(reference)|, "eta": eta(x) / eta(reference)}``.  Both ratios are of O(eps^2)
    coefficients, so they hold as eps -> 0; the reduced ODE's at finite eps differ."""
    return {"delta_x": abs(Q.delta_x(x, oseen=oseen) / Q.delta_x(reference, oseen=oseen)),
            "eta": Q.eta(x, oseen=oseen) / Q.eta(reference, oseen=oseen)}


__all__ = ["COORDINATES", "QuadraticForms", "ForcingOptimum", "quadratic_forms", "forcing_of",
           "coefficients_of", "time_shift", "max_displacement", "max_efficiency", "min_zeta",
           "constrained_optimum", "evaluate", "gains"]

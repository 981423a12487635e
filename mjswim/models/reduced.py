"""The paper's reduced model: arm lengths, arm tensions and position as ODEs.

Two-muscle swimmer: the five ODEs ODEsystem1-ODEsystem5 in (xi, Lambda1, Lambda2, tau1, tau2).
Muscle-spring swimmer: ODEsystem1-3 and ODEsystem5 with tau1 = H (Lambda1 - lambda1)
(eq. tau1_elastic), four unknowns (xi, Lambda1, Lambda2, tau2).

xi does not enter the vector field, so the dynamic state is ``y = (Lambda1, Lambda2, tau of
each muscle arm)``; the position and the work are quadratures along the solution:

* ``xi``: the paper's velocity formula, eq. ODEsystem3 (eq. V_0, leading order in alpha);
* ``xi_oseen``: the exact mean of the three sphere velocities from the mobility relations;
* ``work``: the work of the active elements, ``W = int sigma_i (tau_i'/K_i - Lambda_i') dt*``
  (eq. power in the paper's units: ``mu omega l^3 W`` is the work per period).

The steady periodic orbit (:func:`periodic_orbit`) comes from one of two solvers
(``OrbitSettings.solver``):

* ``"collocation"`` (default): Fourier collocation with Newton (:mod:`mjswim.models.collocation`) on
  :class:`CollocationField`, the model vectorised over time in the deviation from rest; its
  cost does not depend on the stiffness (at low omega the relaxation rates grow as 1/omega)
  and the drift per period is exact for the periodic loop (at high omega it is 1e-12);
* ``"shooting"``: Newton on the period map with the monodromy matrix from the variational
  equations, integrated by LSODA on :class:`ReducedModel` point by point: the independent
  check.  Its cost grows with the stiffness, and its drift per period carries the period
  map's residual (times the velocity coefficient), which swamps delta_x at high omega.

:func:`continuation` follows the orbit along a parameter, each orbit started from its
neighbour's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from . import collocation
from .. import hydro
from ..errors import OrbitError
from ..forcing import Forcing
from ..params import Params, ParameterError
from ..settings import PERIOD, SPANS, OrbitSettings, check_choice



class UnrealisableMuscle(OrbitError):
    """On this orbit a muscle would need a series spring or contractile element of negative length."""


class ReducedModel:
    """Right-hand side of the reduced model for one parameter set, forcing and eps."""

    def __init__(self, params: Params, forcing: Forcing, eps: float, mobility: str = "oseen"):
        if not math.isfinite(eps) or eps < 0:
            raise ParameterError(f"eps={eps!r} must be a finite number >= 0")
        forcing.check_active(params.muscle_arms)
        self.params = params
        self.forcing = forcing
        self.eps = float(eps)
        self.mobility = hydro.check_mobility(mobility)
        self.muscles = params.muscle_arms
        self.n = 2 + len(self.muscles)
        self._last_key, self._last = None, None
        self.rest = np.array([params.lambda1, params.lambda2] + [0.0] * len(self.muscles))
        # (j, [a_1j, a_2j], [b_1j, b_2j]) for a fast sigma(t).
        self._harm = [(j, c[:, 0].copy(), c[:, 1].copy())
                      for j in forcing.harmonics for c in [forcing.coefficients(j)]]

    # -- pieces -----------------------------------------------------------------------------
    def sigma(self, t: float) -> np.ndarray:
        """sigma_1, sigma_2 = eps * sigma~_i(t*)."""
        out = np.zeros(2)
        for j, a, b in self._harm:
            out += a * math.sin(j * t) + b * math.cos(j * t)
        return self.eps * out

    def tensions(self, y: np.ndarray) -> np.ndarray:
        """Arm tensions tau_1, tau_2 (the spring arm from eq. tau1_elastic)."""
        tau = np.empty(2)
        if self.params.variant == "muscle-spring":
            tau[0] = self.params.H * (y[0] - self.params.lambda1)
            tau[1] = y[2]
        else:
            tau[:] = y[2:4]
        return tau

    def _geometry(self, y):
        """(G, w) at the arm lengths of ``y``.  The state, its quadratures and the Jacobian ask
        for the same lengths at each evaluation, so the last answer is kept."""
        key = (float(y[0]), float(y[1]))
        if key != self._last_key:
            hydro.check_geometry(*key, self.params.alpha)
            self._last = hydro.arm_mobility(*key, self.params.alpha, 1.0, self.mobility)
            self._last_key = key
        return self._last

    # -- vector field -----------------------------------------------------------------------
    def rates(self, t: float, y: np.ndarray):
        """(y', Lambda', tau, sigma): the state derivative and the pieces the metrics need."""
        p = self.params
        G, _ = self._geometry(y)
        tau = self.tensions(y)
        dL = G @ tau
        sig = self.sigma(t)
        dy = np.empty(self.n)
        dy[:2] = dL
        for k, i in enumerate(self.muscles):
            dy[2 + k] = (-(p.Js[i] + p.Jp[i]) * tau[i] + p.Js[i] * sig[i]
                         + p.Jp[i] * p.K[i] * (y[i] - p.lambdas[i]) + p.K[i] * dL[i])
        return dy, dL, tau, sig

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt* for y = (Lambda1, Lambda2, tau of the muscle arms), eqs. ODEsystem1-5."""
        return self.rates(t, y)[0]

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """d(rhs)/dy, analytic (the mobility derivatives come from :mod:`mjswim.hydro`)."""
        p = self.params
        G, _ = self._geometry(y)
        dG, _ = hydro.arm_mobility_derivatives(y[0], y[1], p.alpha, 1.0, self.mobility)
        tau = self.tensions(y)
        # dtau/dy (2 x n)
        dtau = np.zeros((2, self.n))
        if p.variant == "muscle-spring":
            dtau[0, 0] = p.H
            dtau[1, 2] = 1.0
        else:
            dtau[0, 2] = dtau[1, 3] = 1.0
        J = np.zeros((self.n, self.n))
        J[:2] = G @ dtau
        J[:2, 0] += dG[0] @ tau
        J[:2, 1] += dG[1] @ tau
        for k, i in enumerate(self.muscles):
            row = p.K[i] * J[i].copy()
            row[2 + k] -= p.Js[i] + p.Jp[i]
            row[i] += p.Jp[i] * p.K[i]
            J[2 + k] = row
        return J

    def quadrature_rates(self, t: float, y: np.ndarray):
        """(y', [xi' (paper's formula), xi' (exact mean), power])."""
        p = self.params
        dy, dL, tau, sig = self.rates(t, y)
        _, w = self._geometry(y)
        c = hydro.paper_velocity_coefficients(y[0], y[1], p.alpha)
        power = 0.0
        for k, i in enumerate(self.muscles):
            power += sig[i] * (dy[2 + k] / p.K[i] - dL[i])
        return dy, np.array([c @ dL, w @ tau, power])

    def augmented(self, t: float, z: np.ndarray) -> np.ndarray:
        """State, quadratures and the variational equation Phi' = J Phi, flattened."""
        n = self.n
        y = z[:n]
        dy, dq = self.quadrature_rates(t, y)
        Phi = z[n + 3:].reshape(n, n)
        return np.concatenate([dy, dq, (self.jacobian(t, y) @ Phi).ravel()])

    def with_quadratures(self, t: float, z: np.ndarray) -> np.ndarray:
        dy, dq = self.quadrature_rates(t, z[:self.n])
        return np.concatenate([dy, dq])


def arm_mobility_many(L1: np.ndarray, L2: np.ndarray, a: float, mobility: str):
    """:func:`mjswim.hydro.arm_mobility` and its derivatives at many arm lengths at once.

    Returns ``G`` (m, 2, 2), ``w`` (m, 2) and ``dG/dL_k`` (2 [k], m, 2, 2), assembled from the same
    pair mobility (:func:`mjswim.hydro.pair_mobility`, which takes arrays) as the pointwise
    functions, with ``G = -E^T M E`` and ``w = 1^T M E / 3``.
    """
    shape = np.shape(L1)
    pair = [hydro.pair_mobility(r, a, 1.0, mobility) for r in (L1, L2, L1 + L2)]
    # (the stokes model gives scalar zeros)
    (m12, d12), (m23, d23), (m13, d13) = [(v if np.shape(v) == shape else np.full(shape, v),
                                           d if np.shape(d) == shape else np.full(shape, d))
                                          for v, d in pair]
    m = len(L1)
    M = np.zeros((m, 3, 3))
    M[:, 0, 0] = M[:, 1, 1] = M[:, 2, 2] = 1.0 / (6.0 * math.pi * a)
    M[:, 0, 1] = M[:, 1, 0] = m12
    M[:, 1, 2] = M[:, 2, 1] = m23
    M[:, 0, 2] = M[:, 2, 0] = m13
    ME = M @ hydro.E
    G = -np.einsum("ji,mjk->mik", hydro.E, ME)
    dM = np.zeros((2, m, 3, 3))
    dM[0, :, 0, 1] = dM[0, :, 1, 0] = d12
    dM[1, :, 1, 2] = dM[1, :, 2, 1] = d23
    dM[:, :, 0, 2] = dM[:, :, 2, 0] = d13
    dG = -np.einsum("ji,kmjl->kmil", hydro.E, dM @ hydro.E)
    return G, ME.sum(axis=1) / 3.0, dG


_GAUSS = np.polynomial.legendre.leggauss(12)


def _pair_difference(d: np.ndarray, r0: float, a: float, mobility: str) -> np.ndarray:
    """``m(r0 + d) - m(r0)`` of the axial pair mobility (:func:`mjswim.hydro.pair_mobility`)
    without cancelling digits: ``d int_0^1 m'(r0 + s d) ds`` by 12-point Gauss-Legendre, from
    the deviation ``d`` itself (``(r0 + d) - r0`` in floating point would lose them already).
    m' is analytic away from r = 0, so the rule is exact to round-off (relative to the
    difference) for every separated pair, |d| < 0.6 r0 (error ~ 4.4^-24 at the worst)."""
    x, w = _GAUSS
    s = 0.5 * (x + 1.0)
    _, slope = hydro.pair_mobility(r0 + np.multiply.outer(d, s), a, 1.0, mobility)
    return d * (np.broadcast_to(slope, np.shape(d) + s.shape) @ (0.5 * w))


class CollocationField:
    """The reduced model as a :class:`mjswim.models.collocation.PeriodicField`.

    The same equations as :class:`ReducedModel` (ODEsystem1-5, tau1_elastic), vectorised over
    time points and written in the deviation ``u = y - rest``: at very low or very high omega
    the arms move by 1e-4 of their length, and ``Lambda - lambda`` formed from ``Lambda`` would
    keep only 12 of its digits.  Quadratures (``xi``, ``xi_oseen``, ``work``):

    * ``xi``: the paper's velocity ``c(Lambda) . Lambda'`` (eq. V_0) as the rate
      ``(c(Lambda) - c(rest)) . u'`` (differences of reciprocals taken exactly) plus the
      potential ``c(rest) . u``, whose integral over a period vanishes;
    * ``xi_oseen``: the exact mean velocity ``w . tau = c_e(Lambda) . Lambda'`` with
      ``c_e = G^-T w``, split the same way, with ``c_e - c_e(rest) = G^-T (dw - dG^T c_e(rest))``
      and ``dG``, ``dw`` from the pair mobilities' differences (:func:`_pair_difference`);
    * ``work``: eq. power, ``sum_i sigma_i (tau_i'/K_i - Lambda_i')``.
    """

    quadrature_names = ("xi", "xi_oseen", "work")

    def __init__(self, model: ReducedModel):
        p = model.params
        self.model = model
        self.n = model.n
        self.reference = model.rest.copy()
        self.muscles = model.muscles
        self.max_step = np.array([0.25 * min(p.lambdas)] * 2 + [math.inf] * len(self.muscles))
        self._lam = np.array(p.lambdas)
        self._c0 = hydro.paper_velocity_coefficients(p.lambda1, p.lambda2, p.alpha)
        self._ce0 = hydro.mean_velocity_one_form(p.lambda1, p.lambda2, p.alpha, 1.0, model.mobility)
        dtau = np.zeros((2, self.n))      # tensions = dtau @ u
        if p.variant == "muscle-spring":
            dtau[0, 0], dtau[1, 2] = p.H, 1.0
        else:
            dtau[0, 2] = dtau[1, 3] = 1.0
        self._dtau = dtau

    def sigma(self, t: np.ndarray) -> np.ndarray:
        """sigma_1, sigma_2 = eps sigma~_i(t*), shape (2, m)."""
        return self.model.eps * self.model.forcing.sigma_tilde(t)

    def tensions(self, u: np.ndarray) -> np.ndarray:
        """Arm tensions tau_1, tau_2 (eq. tau1_elastic for the spring arm), shape (2, m)."""
        return self._dtau @ u

    def _rates(self, t, u, jacobian: bool):
        p = self.model.params
        L = self._lam[:, None] + u[:2]
        G, _, dG = arm_mobility_many(L[0], L[1], p.alpha, self.model.mobility)
        tau = self.tensions(u)
        dL = np.einsum("mij,jm->im", G, tau)
        sig = self.sigma(t)
        F = np.empty_like(u)
        F[:2] = dL
        for k, i in enumerate(self.muscles):
            F[2 + k] = (-(p.Js[i] + p.Jp[i]) * tau[i] + p.Js[i] * sig[i]
                        + p.Jp[i] * p.K[i] * u[i] + p.K[i] * dL[i])
        if not jacobian:
            return F, None
        J = np.zeros((u.shape[1], self.n, self.n))
        J[:, :2] = G @ self._dtau
        J[:, :2, 0] += np.einsum("mij,jm->mi", dG[0], tau)
        J[:, :2, 1] += np.einsum("mij,jm->mi", dG[1], tau)
        for k, i in enumerate(self.muscles):
            J[:, 2 + k] = p.K[i] * J[:, i]
            J[:, 2 + k, 2 + k] -= p.Js[i] + p.Jp[i]
            J[:, 2 + k, i] += p.Jp[i] * p.K[i]
        return F, J

    def rhs(self, t: np.ndarray, u: np.ndarray) -> np.ndarray:
        """u' at times t (m,) and states u (n, m)."""
        return self._rates(t, u, False)[0]

    def linearise(self, t: np.ndarray, u: np.ndarray):
        """(u', du'/du) with the Jacobian as (m, n, n)."""
        return self._rates(t, u, True)

    def quadratures(self, t: np.ndarray, u: np.ndarray, du: np.ndarray):
        """(rates, potentials), each (3, m), of xi, xi_oseen and the work."""
        p = self.model.params
        lam, a = self._lam, p.alpha
        L = lam[:, None] + u[:2]
        # c(L) - c(rest) for eq. V_0, with 1/x - 1/x0 = -(x - x0)/(x x0)
        ds = -(u[0] + u[1]) / (L[0] + L[1])          # lambda1 + lambda2 = 1
        d1 = -u[0] / (L[0] * lam[0])
        d2 = -u[1] / (L[1] * lam[1])
        dc = (a / 6.0) * np.array([-ds + 2.0 * d2 - d1, ds - 2.0 * d1 + d2])
        mobility = self.model.mobility
        G, _, _ = arm_mobility_many(L[0], L[1], a, mobility)
        dM = np.zeros((u.shape[1], 3, 3))    # M(Lambda) - M(rest): the self terms cancel
        dM[:, 0, 1] = dM[:, 1, 0] = _pair_difference(u[0], lam[0], a, mobility)
        dM[:, 1, 2] = dM[:, 2, 1] = _pair_difference(u[1], lam[1], a, mobility)
        dM[:, 0, 2] = dM[:, 2, 0] = _pair_difference(u[0] + u[1], 1.0, a, mobility)
        dME = dM @ hydro.E
        dG = -np.einsum("ji,mjk->mik", hydro.E, dME)
        dw = dME.sum(axis=1) / 3.0
        # G^T c_e = w and G0^T c_e0 = w0 give G^T (c_e - c_e0) = dw - dG^T c_e0
        dce = np.linalg.solve(np.transpose(G, (0, 2, 1)),
                              (dw - np.einsum("mji,j->mi", dG, self._ce0))[..., None])[..., 0].T
        sig = self.sigma(t)
        power = np.zeros(u.shape[1])
        for k, i in enumerate(self.muscles):
            power += sig[i] * (du[2 + k] / p.K[i] - du[i])
        rates = np.array([np.sum(dc * du[:2], axis=0),
                          np.sum(dce * du[:2], axis=0), power])
        potentials = np.array([self._c0 @ u[:2], self._ce0 @ u[:2], np.zeros(u.shape[1])])
        return rates, potentials

    def check(self, u: np.ndarray) -> None:
        """:class:`~mjswim.hydro.HydroError` at the first state whose spheres overlap."""
        L = self._lam[:, None] + u[:2]
        bad = ~np.all(np.isfinite(L) & (L >= 2.0 * self.model.params.alpha), axis=0)
        if np.any(bad):
            k = int(np.argmax(bad))
            hydro.check_geometry(float(L[0, k]), float(L[1, k]), self.model.params.alpha)


@dataclass(frozen=True)
class Trajectory:
    """A solution of the reduced model from a given start (for relaxation plots)."""

    t: np.ndarray            # rescaled times t*
    Lambda: np.ndarray       # (2, n) arm lengths / l
    tau: np.ndarray          # (2, n) arm tensions / (mu omega l^2)
    xi: np.ndarray           # centroid position / l, paper's velocity formula
    xi_oseen: np.ndarray     # centroid position / l, exact mean of the mobility model
    rhs_evaluations: int


@dataclass(frozen=True)
class Orbit:
    """The steady periodic orbit over one period and its per-period metrics.

    ``delta_x`` uses the paper's velocity formula (eq. ODEsystem3), ``delta_x_oseen`` the exact
    mean velocity of the chosen mobility model; both in body lengths per period.  ``work`` is
    W (eq. power, units mu omega l^3), ``zeta = W/|delta_x|``, ``eta = 9 alpha delta_x^2 / W``
    (both from ``delta_x``).

    How it was obtained: ``solver`` (``"collocation"`` or ``"shooting"``), ``settings`` (the
    :class:`~mjswim.settings.OrbitSettings` as a dict), ``newton_iterations`` and ``residual``
    (the last Newton correction, collocation; the period map's move of the start, shooting),
    ``rhs_evaluations`` and ``jacobian_evaluations`` (per time point), ``modes`` (harmonics of
    the collocation, 0 for shooting) and ``solution`` (the collocation's
    :class:`~mjswim.models.collocation.PeriodicSolution`, a start for a neighbouring orbit).
    """

    t: np.ndarray
    Lambda: np.ndarray
    tau: np.ndarray
    xi: np.ndarray
    xi_oseen: np.ndarray
    y0: np.ndarray
    delta_x: float
    delta_x_oseen: float
    work: float
    zeta: float
    eta: float
    eta_oseen: float
    floquet_multipliers: np.ndarray
    newton_iterations: int
    residual: float
    rhs_evaluations: int
    params: Params
    forcing: Forcing
    eps: float
    mobility: str
    _dense: Callable = field(repr=False, compare=False)
    _tensions: Callable = field(repr=False, compare=False)
    solver: str = "shooting"
    jacobian_evaluations: int = 0
    modes: int = 0
    settings: dict = field(default_factory=dict, repr=False, compare=False)
    solution: object = field(default=None, repr=False, compare=False)

    def state_at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(Lambda (2,), tau (2,)) at rescaled time t (taken modulo the period)."""
        y = self._dense(float(t) % PERIOD)[: len(self.y0)]
        return y[:2].copy(), self._tensions(y)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.floquet_multipliers)) < 1.0)

    @property
    def realisable(self) -> bool:
        """Whether some rest-length split keeps every muscle element at positive length, the
        muscle spanning the distance between sphere centres (as the MuJoCo model's node does).
        :meth:`realisable_with` asks the same for the stricter span between the surfaces."""
        return self.realisable_with("centres")

    def realisable_with(self, span: str = "centres") -> bool:
        """:attr:`realisable` for a muscle that spans ``"centres"`` (length L) or only the
        ``"surfaces"`` of its spheres (length L - 2 alpha); see :func:`rest_length_split`."""
        try:
            rest_length_split(self.params, self, span=span)
        except UnrealisableMuscle:
            return False
        return True


def rest_length_split(params: Params, orbit, margin: float = 0.5, *, span: str = "centres") -> float:
    """A rest-length split (CE share of each muscle's rest length) that keeps every element positive.

    The split between the series spring and the contractile element does not enter the
    dynamics (only the arm length and the tension do), but neither element can have a negative
    length, and the MuJoCo model's internal node must stay between its spheres.  The muscle
    spans ``span``: ``"centres"`` (length L, rest length lambda; the MuJoCo model's node spans
    the centres) or ``"surfaces"`` (the gap between the sphere surfaces, length L - 2 alpha,
    rest length lambda - 2 alpha: stricter).  With that length ``ell`` on the orbit the series
    spring has length ``s0 + tau/K`` and the CE ``ell - s0 - tau/K``; this returns the point at
    ``margin`` of the feasible range of ``ce_fraction = 1 - s0/ell0`` over both muscle arms
    (``ell0`` the rest length), or raises :class:`UnrealisableMuscle` if it is empty.
    """
    check_choice("span", span, SPANS)
    inset = 2.0 * params.alpha if span == "surfaces" else 0.0
    lo, hi = 0.0, 1.0
    worst = None
    for i in params.muscle_arms:
        stretch = orbit.tau[i] / params.K[i]
        length = orbit.Lambda[i] - inset
        s0_min = max(0.0, -float(np.min(stretch)))
        s0_max = float(np.min(length - stretch))
        rest = params.lambdas[i] - inset
        lo, hi = max(lo, 1.0 - s0_max / rest), min(hi, 1.0 - s0_min / rest)
        if s0_min >= s0_max and worst is None:
            worst = (i, float(np.min(stretch)), float(np.max(stretch)), float(np.min(length)))
    if not lo < hi:
        detail = ""
        if worst is not None:
            i, smin, smax, Lmin = worst
            what = "arm" if span == "centres" else "gap between its spheres"
            detail = (f" (arm {i + 1}: the series spring's extension tau/K runs from {smin:.3g} to "
                      f"{smax:.3g} body lengths while the {what} is as short as {Lmin:.3g})")
        raise UnrealisableMuscle(
            "no split of the muscle arms' rest length keeps both the series spring and the "
            f"contractile element at positive length on this orbit{detail}: the paper's linear "
            "muscle is not physically realisable here; reduce eps (or raise K)")
    return lo + margin * (hi - lo)


# LSODA switches between Adams (non-stiff) and BDF (stiff) methods by itself: at low omega the
# muscles' relaxation rates (Js + Jp ~ 1/omega) make the system stiff and an explicit method
# would need ever more steps per period; at high omega Adams is cheaper than DOP853.
_METHOD = "LSODA"
_TOL = dict(rtol=1e-11, atol=1e-13)
_TOL_FINAL = dict(rtol=1e-12, atol=1e-14)


def _reporting(fun, report):
    """``fun`` that also tells ``report`` the time it is evaluated at (for a progress line)."""
    if report is None:
        return fun

    def wrapped(t, z):
        report(t)
        return fun(t, z)
    return wrapped


def _period_map(model: ReducedModel, y0: np.ndarray, t0: float = 0.0, report=None):
    n = model.n
    z0 = np.concatenate([y0, np.zeros(3), np.eye(n).ravel()])
    sol = solve_ivp(_reporting(model.augmented, report), (t0, t0 + PERIOD), z0, method=_METHOD, **_TOL)
    if not sol.success:
        raise OrbitError(f"integration over one period failed: {sol.message}")
    z = sol.y[:, -1]
    if not np.all(np.isfinite(z)):
        raise OrbitError("the integration diverged (non-finite state)")
    return z[:n], z[n + 3:].reshape(n, n), sol.nfev


def _metrics(params: Params, dx: float, dxo: float, work: float) -> dict:
    from ..metrics import efficiency, work_per_distance
    return dict(delta_x=dx, delta_x_oseen=dxo, work=work, zeta=work_per_distance(work, dx),
                eta=efficiency(params.alpha, dx, work), eta_oseen=efficiency(params.alpha, dxo, work))


def _shooting(model: ReducedModel, settings: OrbitSettings, y0, progress=None) -> Orbit:
    """Newton's method on the period map; Floquet multipliers from the monodromy matrix."""
    params = model.params
    y = model.rest.copy() if y0 is None else np.asarray(y0, float).copy()
    nfev = 0
    residual = math.inf
    def report(iteration):
        return None if progress is None else (lambda t: progress(iteration, t, residual))

    for iteration in range(1, settings.max_iter + 1):
        yT, Phi, nf = _period_map(model, y, report=report(iteration))
        nfev += nf
        F = yT - y
        residual = float(np.max(np.abs(F)))
        if residual < settings.tol:
            break
        step = np.linalg.solve(Phi - np.eye(model.n), -F)
        # Damped Newton: never step further than the arms can stretch or shrink.
        scale = min(1.0, 0.25 * min(params.lambdas) / max(np.max(np.abs(step[:2])), 1e-300))
        y = y + scale * step
    else:
        raise OrbitError(f"Newton on the period map did not converge in {settings.max_iter} "
                         f"iterations (residual {residual:.3g}); the orbit may not exist or be "
                         f"unstable at eps={model.eps}: try a smaller eps")
    multipliers = np.linalg.eigvals(Phi)
    multipliers = multipliers[np.argsort(-np.abs(multipliers), kind="stable")]
    jacobians = nfev
    # One more period from the converged start, with the quadratures and dense output.
    sol = solve_ivp(_reporting(model.with_quadratures, report(iteration + 1)), (0.0, PERIOD),
                    np.concatenate([y, np.zeros(3)]), method=_METHOD, dense_output=True, **_TOL_FINAL)
    nfev += sol.nfev
    samples = settings.samples
    t = np.linspace(0.0, PERIOD, samples)
    z = sol.sol(t)
    Lambda = z[:2]
    tau = np.array([model.tensions(z[: model.n, k]) for k in range(samples)]).T
    for k in range(samples):
        hydro.check_geometry(Lambda[0, k], Lambda[1, k], params.alpha)
    dx, dxo, work = (float(v) for v in sol.y[model.n:, -1])
    return Orbit(t=t, Lambda=Lambda, tau=tau, xi=z[model.n], xi_oseen=z[model.n + 1], y0=y,
                 **_metrics(params, dx, dxo, work), floquet_multipliers=multipliers,
                 newton_iterations=iteration, residual=residual, rhs_evaluations=nfev,
                 params=params, forcing=model.forcing, eps=model.eps, mobility=model.mobility,
                 _dense=sol.sol, _tensions=model.tensions, solver="shooting",
                 jacobian_evaluations=jacobians, settings=settings.as_dict())


def _collocation(model: ReducedModel, settings: OrbitSettings, start) -> Orbit:
    """Fourier collocation (:func:`mjswim.models.collocation.solve`) on :class:`CollocationField`."""
    field_ = CollocationField(model)
    sol = collocation.solve(field_, settings, guess=start)
    t = np.linspace(0.0, PERIOD, settings.samples)
    u, (xi, xi_oseen, _) = sol.sample(t)
    field_.check(u)
    dx, dxo, work = (float(v) for v in sol.drift)
    return Orbit(t=t, Lambda=field_.reference[:2, None] + u[:2], tau=field_.tensions(u), xi=xi,
                 xi_oseen=xi_oseen, y0=sol.state(0.0), **_metrics(model.params, dx, dxo, work),
                 floquet_multipliers=sol.floquet_multipliers, newton_iterations=sol.newton_iterations,
                 residual=sol.residual, rhs_evaluations=sol.rhs_evaluations, params=model.params,
                 forcing=model.forcing, eps=model.eps, mobility=model.mobility,
                 _dense=sol.state, _tensions=model.tensions, solver="collocation",
                 jacobian_evaluations=sol.jacobian_evaluations, modes=sol.modes,
                 settings=settings.as_dict(), solution=sol)


def _start(start, solver: str):
    """A start for ``solver`` from a neighbouring Orbit, a PeriodicSolution or states."""
    if isinstance(start, Orbit):
        start = start.solution if (solver == "collocation" and start.solution is not None) else start.y0
    if solver == "shooting":
        if isinstance(start, collocation.PeriodicSolution):
            return start.state(0.0)
        if start is not None and np.ndim(start) == 2:
            return np.asarray(start, float)[:, 0]      # states at the nodes, the first at t* = 0
    return start


def solve_orbit(model: ReducedModel, settings: OrbitSettings | None = None, start=None, *,
                progress=None) -> Orbit:
    """The steady periodic orbit of ``model`` with ``settings`` from ``start``.

    ``start``: None (rest), a neighbouring :class:`Orbit`, a
    :class:`~mjswim.models.collocation.PeriodicSolution`, a state ``y0`` (n,), or states at 2K + 1
    collocation nodes (n, 2K + 1).  ``progress(iteration, t, residual)``: called by the shooting
    solver as it integrates period map ``iteration`` (at time t; ``residual`` of the previous
    map, inf at first); the collocation solver takes milliseconds and does not call it.
    """
    settings = OrbitSettings() if settings is None else settings
    start = _start(start, settings.solver)
    if settings.solver == "shooting":
        return _shooting(model, settings, start, progress)
    return _collocation(model, settings, start)


def periodic_orbit(params: Params, forcing: Forcing, eps: float, mobility: str = "oseen", *,
                   settings: OrbitSettings | None = None, solver: str | None = None,
                   tol: float | None = None, max_iter: int | None = None, samples: int | None = None,
                   modes: int | None = None, y0: np.ndarray | None = None, guess=None,
                   progress=None) -> Orbit:
    """The steady periodic orbit of the reduced model and its per-period metrics.

    ``settings`` (default :class:`~mjswim.settings.OrbitSettings`: Fourier collocation) with the
    keywords ``solver`` (``"collocation"`` or ``"shooting"``), ``tol``, ``max_iter``,
    ``samples``, ``modes`` overriding its fields.  ``guess``: a neighbouring :class:`Orbit` (or
    anything :func:`solve_orbit` takes as a start); ``y0``: a start state (n,), kept for the
    shooting solver's callers.  The Floquet multipliers are the eigenvalues of the monodromy
    matrix on the orbit, largest modulus first.
    """
    settings = (OrbitSettings() if settings is None else settings).replace(
        solver=solver, tol=tol, max_iter=max_iter, samples=samples, modes=modes)
    model = ReducedModel(params, forcing, eps, mobility)
    return solve_orbit(model, settings, guess if guess is not None else y0, progress=progress)


def continuation(make_model: Callable[[float], ReducedModel], values, settings: OrbitSettings | None = None,
                 *, guess=None):
    """The orbit of ``make_model(v)`` for each ``v`` in ``values``, each from its neighbour's.

    A generator of :class:`mjswim.models.collocation.Step` (``value``, ``solution``: the
    :class:`Orbit`, or ``error``: the :class:`~mjswim.errors.MjswimError` for that value) from
    :func:`mjswim.models.collocation.continuation`: the collocation solver starts each orbit from the
    secant through the last two, the shooting solver from the last orbit's y0.  ``guess``: the
    start of the first value (an Orbit, a state, ...).
    """
    settings = OrbitSettings() if settings is None else settings
    if settings.solver == "collocation":
        return collocation.continuation(make_model, values, settings=settings, guess=guess,
                                        solve_one=solve_orbit, start_of=lambda orb: orb.solution)
    return collocation.continuation(make_model, values, settings=settings, guess=guess,
                                    solve_one=solve_orbit, start_of=lambda orb: orb, secant=False)


def integrate(params: Params, forcing: Forcing, eps: float, periods: float, mobility: str = "oseen",
              *, y0: np.ndarray | None = None, samples_per_period: int = 200) -> Trajectory:
    """Integrate from ``y0`` (default: rest) for ``periods`` periods, eqs. ODEsystem1-5."""
    if not periods > 0:
        raise ParameterError(f"periods={periods!r} must be positive")
    model = ReducedModel(params, forcing, eps, mobility)
    y = model.rest if y0 is None else np.asarray(y0, float)
    t_end = periods * PERIOD
    t_eval = np.linspace(0.0, t_end, int(math.ceil(periods * samples_per_period)) + 1)
    sol = solve_ivp(model.with_quadratures, (0.0, t_end), np.concatenate([y, np.zeros(3)]),
                    method=_METHOD, t_eval=t_eval, **_TOL_FINAL)
    if not sol.success:
        raise OrbitError(f"integration failed: {sol.message}")
    tau = np.array([model.tensions(sol.y[: model.n, k]) for k in range(sol.y.shape[1])]).T
    return Trajectory(t=sol.t, Lambda=sol.y[:2], tau=tau, xi=sol.y[model.n],
                      xi_oseen=sol.y[model.n + 1], rhs_evaluations=sol.nfev)

"""The paper's reduced model: arm lengths, arm tensions and position as ODEs.

Two-muscle swimmer: the five ODEs ODEsystem1-ODEsystem5 in (xi, Lambda1, Lambda2, tau1, tau2).
Muscle-spring swimmer: ODEsystem1-3 and ODEsystem5 with tau1 = H (Lambda1 - lambda1)
(eq. tau1_elastic), four unknowns (xi, Lambda1, Lambda2, tau2).

xi does not enter the vector field, so the dynamic state is ``y = (Lambda1, Lambda2, tau of
each muscle arm)``; the position and the work are quadratures along the solution:

* ``xi``: the centroid, the exact mean of the three sphere velocities from the mobility
  relations;
* ``xi_paper``: the centroid by the paper's velocity formula, eq. ODEsystem3 (eq. V_0, leading
  order in alpha);
* ``work``: the work of the active elements, ``W = int sigma_i (tau_i'/K_i - Lambda_i') dt*``
  (eq. power in the paper's units: ``mu omega l^3 W`` is the work per period).

Two routes to the same equations: :class:`ReducedModel`, point by point (:func:`integrate`, the
trajectory from a given start), and :class:`CollocationField`, vectorised over time in the
deviation from rest, the :class:`~mjswim.models.periodic.PeriodicField` whose steady periodic
orbit :func:`periodic_orbit` finds (:mod:`mjswim.models.orbit`: Fourier collocation, or shooting
with ``OrbitSettings(solver="shooting")``) and records as an :class:`~mjswim.models.orbit.Orbit`.
:func:`continuation` follows the orbit along a parameter, each orbit started from its
neighbour's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .. import hydro
from ..errors import OrbitError
from ..forcing import Forcing
from ..params import Params, ParameterError
from ..settings import PAPER_FORMULA_MOBILITIES, PERIOD, OrbitSettings
from . import orbit as orbits
from . import shooting
# The one rest-length split and its error live with the orbit record; importers of this module
# have found them here.
from .orbit import Orbit, UnrealisableMuscle, rest_length_split  # noqa: F401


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
        # (j, (a_1j, a_2j), (b_1j, b_2j)) as floats, for a fast sigma(t)
        self._harm = [(j, tuple(c[:, 0].tolist()), tuple(c[:, 1].tolist()))
                      for j in forcing.harmonics for c in [forcing.coefficients(j)]]

    # -- pieces -----------------------------------------------------------------------------
    def sigma(self, t: float) -> np.ndarray:
        """sigma_1, sigma_2 = eps * sigma~_i(t*)."""
        return np.array(self._sigma(t))

    def _sigma(self, t: float) -> list[float]:
        out = [0.0, 0.0]
        for j, a, b in self._harm:
            s, c = math.sin(j * t), math.cos(j * t)
            out = [out[i] + (a[i] * s + b[i] * c) for i in range(2)]
        return [self.eps * v for v in out]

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
        """(y', Lambda', tau, sigma): the state derivative and the pieces the metrics need, as
        lists of floats (the integrators call it at one point at a time, where numpy's scalars
        cost more than the arithmetic, which is the same, in the same order, as on arrays)."""
        p = self.params
        G, _ = self._geometry(y)
        tau = self.tensions(y)
        dL = (G @ tau).tolist()
        tau, sig, yl = tau.tolist(), self._sigma(t), y.tolist()
        dy = dL + [(-(p.Js[i] + p.Jp[i]) * tau[i] + p.Js[i] * sig[i]
                    + p.Jp[i] * p.K[i] * (yl[i] - p.lambdas[i]) + p.K[i] * dL[i])
                   for i in self.muscles]
        return dy, dL, tau, sig

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt* for y = (Lambda1, Lambda2, tau of the muscle arms), eqs. ODEsystem1-5."""
        return np.array(self.rates(t, y)[0])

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
        dy, dq = self._quadrature_rates(t, y)
        return np.array(dy), np.array(dq)

    def _quadrature_rates(self, t: float, y: np.ndarray):
        p = self.params
        dy, dL, tau, sig = self.rates(t, y)
        _, w = self._geometry(y)
        c = hydro.paper_velocity_coefficients(y[0], y[1], p.alpha).tolist()
        w = w.tolist()
        power = 0.0
        for k, i in enumerate(self.muscles):
            power += sig[i] * (dy[2 + k] / p.K[i] - dL[i])
        return dy, [c[0] * dL[0] + c[1] * dL[1], w[0] * tau[0] + w[1] * tau[1], power]

    def with_quadratures(self, t: float, z: np.ndarray) -> np.ndarray:
        dy, dq = self._quadrature_rates(t, z[:self.n])
        return np.array(dy + dq)


def _pairs(L1: np.ndarray, L2: np.ndarray, a: float, mobility: str):
    """``((m12, d12), (m23, d23), (m13, d13))``: the axial pair mobilities of the three pairs and
    their derivatives at arm lengths L1, L2 (arrays of one shape; the stokes model's scalar
    zeros broadcast to it)."""
    shape = np.shape(L1)
    return [(v if np.shape(v) == shape else np.full(shape, v),
             d if np.shape(d) == shape else np.full(shape, d))
            for v, d in (hydro.pair_mobility(r, a, 1.0, mobility) for r in (L1, L2, L1 + L2))]


def _stack2(block, m: int) -> np.ndarray:
    out = np.empty((m, 2, 2))
    for i in range(2):
        for k in range(2):
            out[:, i, k] = block[i][k]
    return out


def arm_mobility_many(L1: np.ndarray, L2: np.ndarray, a: float, mobility: str, derivatives: bool = True,
                      mean: bool = True):
    """:func:`mjswim.hydro.arm_mobility` and its derivatives at many arm lengths at once.

    Returns ``G`` (m, 2, 2), ``w`` (m, 2; None unless ``mean``) and ``dG/dL_k`` (2 [k], m, 2, 2;
    None unless ``derivatives``), from the same pair mobility as the pointwise functions, with
    ``G = -E^T M E`` and ``w = 1^T M E / 3`` written out entry by entry (the shooting solver
    evaluates one time point at a time, where array products cost more than the arithmetic).
    """
    (m12, d12), (m23, d23), (m13, d13) = _pairs(L1, L2, a, mobility)
    s = 1.0 / (6.0 * math.pi * a)
    m = len(L1)
    block, w = hydro.arm_block([(s, m12, m13), (m12, s, m23), (m13, m23, s)], mean)
    G, w = _stack2(block, m), (np.stack(w, axis=1) if mean else None)
    if not derivatives:
        return G, w, None
    dG = np.empty((2, m, 2, 2))
    dG[0] = _stack2(hydro.arm_block([(0.0, d12, d13), (d12, 0.0, 0.0), (d13, 0.0, 0.0)])[0], m)
    dG[1] = _stack2(hydro.arm_block([(0.0, 0.0, d13), (0.0, 0.0, d23), (d13, d23, 0.0)])[0], m)
    return G, w, dG


def mobility_many(L1: np.ndarray, L2: np.ndarray, a: float, mobility: str) -> np.ndarray:
    """The axial 3x3 mobility (:func:`mjswim.hydro.mobility_matrix`) at many arm lengths at once,
    ``M`` (m, 3, 3), from the same pair mobility (:func:`mjswim.hydro.pair_mobility`)."""
    (m12, _), (m23, _), (m13, _) = _pairs(L1, L2, a, mobility)
    M = np.zeros((len(L1), 3, 3))
    M[:, 0, 0] = M[:, 1, 1] = M[:, 2, 2] = 1.0 / (6.0 * math.pi * a)
    M[:, 0, 1] = M[:, 1, 0] = m12
    M[:, 1, 2] = M[:, 2, 1] = m23
    M[:, 0, 2] = M[:, 2, 0] = m13
    return M


def three_spheres(L: np.ndarray, tau: np.ndarray, centroid: np.ndarray, a: float, mobility: str):
    """Positions and velocities (m, 3, 3) of three spheres of radius ``a`` on the x axis with arm
    lengths ``L`` (2, m), arm tensions ``tau`` (2, m) and centroid x ``centroid`` (m,): the spheres
    at ``centroid + (-(2 L1 + L2), L1 - L2, L1 + 2 L2) / 3``, moving at ``v = M E tau`` (the
    mobility relations, eqs. balance1-3 and oseen1-3)."""
    M = mobility_many(L[0], L[1], a, mobility)
    m = L.shape[1]
    x = np.zeros((m, 3, 3))
    x[:, :, 0] = centroid[:, None] + np.stack([-(2 * L[0] + L[1]), L[0] - L[1], L[0] + 2 * L[1]], axis=1) / 3.0
    v = np.zeros((m, 3, 3))
    v[:, :, 0] = np.einsum("mij,jm->mi", M @ hydro.E, tau)
    return x, v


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
    """The reduced model as a :class:`~mjswim.models.periodic.PeriodicField`: the field both
    orbit solvers take (named for the first of them).

    The same equations as :class:`ReducedModel` (ODEsystem1-5, tau1_elastic), vectorised over
    time points and written in the deviation ``u = y - rest``: at very low or very high omega
    the arms move by 1e-4 of their length, and ``Lambda - lambda`` formed from ``Lambda`` would
    keep only 12 of its digits.  Quadratures (``xi_paper``, ``xi``, ``work``):

    * ``xi_paper``: the paper's velocity ``c(Lambda) . Lambda'`` (eq. V_0) as the rate
      ``(c(Lambda) - c(rest)) . u'`` (differences of reciprocals taken exactly) plus the
      potential ``c(rest) . u``, whose integral over a period vanishes;
    * ``xi``: the exact mean velocity ``w . tau = c_e(Lambda) . Lambda'`` with
      ``c_e = G^-T w``, split the same way, with ``c_e - c_e(rest) = G^-T (dw - dG^T c_e(rest))``
      and ``dG``, ``dw`` from the pair mobilities' differences (:func:`_pair_difference`);
    * ``work``: eq. power, ``sum_i sigma_i (tau_i'/K_i - Lambda_i')``.

    :meth:`record` makes a solution the model's :class:`~mjswim.models.orbit.Orbit`.
    """

    quadrature_names = ("xi_paper", "xi", "work")

    def __init__(self, model: ReducedModel):
        p = model.params
        self.model = model
        self.n = model.n
        self.reference = model.rest.copy()
        self.max_harmonic = max(model.forcing.harmonics, default=1)
        self.muscles = model.muscles
        self.max_step = np.array([0.25 * min(p.lambdas)] * 2 + [math.inf] * len(self.muscles))
        self._lam = np.array(p.lambdas)
        self._c0 = hydro.paper_velocity_coefficients(p.lambda1, p.lambda2, p.alpha)
        self._ce0 = hydro.mean_velocity_one_form(p.lambda1, p.lambda2, p.alpha, 1.0, model.mobility)
        # (j as a float, ((arm, a_j, b_j), ...)) for sigma(t)
        self._harmonics = [(float(j), [(i, a, b) for i, arm in enumerate(model.forcing.arms)
                                       for jj, a, b in arm if jj == j])
                           for j in model.forcing.harmonics]
        dtau = np.zeros((2, self.n))      # tensions = dtau @ u
        if p.variant == "muscle-spring":
            dtau[0, 0], dtau[1, 2] = p.H, 1.0
        else:
            dtau[0, 2] = dtau[1, 3] = 1.0
        self._dtau = dtau

    def sigma(self, t: np.ndarray) -> np.ndarray:
        """sigma_1, sigma_2 = eps sigma~_i(t*), shape (2, m): :func:`mjswim.forcing.fourier`'s
        sums term by term (the same arithmetic), each harmonic's sine and cosine taken once for
        both arms (the shooting solver calls this at one time point at a time)."""
        t = np.asarray(t, float)
        out = np.zeros((2,) + t.shape)
        for j, terms in self._harmonics:
            phase = j * t
            s, c = np.sin(phase), np.cos(phase)
            for i, a, b in terms:
                out[i] = out[i] + a * s + b * c
        return self.model.eps * out

    def tensions(self, u: np.ndarray) -> np.ndarray:
        """Arm tensions tau_1, tau_2 (eq. tau1_elastic for the spring arm), shape (2, m)."""
        return self._dtau @ u

    def _rates(self, t, u, jacobian: bool):
        p = self.model.params
        L = self._lam[:, None] + u[:2]
        G, _, dG = arm_mobility_many(L[0], L[1], p.alpha, self.model.mobility, jacobian, mean=False)
        tau = self.tensions(u)
        dL = G[:, :, 0].T * tau[0] + G[:, :, 1].T * tau[1]          # G tau, node by node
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
        for k in range(2):                                           # (dG/dL_k) tau
            J[:, :2, k] += dG[k][:, :, 0] * tau[0][:, None] + dG[k][:, :, 1] * tau[1][:, None]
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
        """(rates, potentials), each (3, m), of xi_paper, xi and the work."""
        p = self.model.params
        lam, a = self._lam, p.alpha
        L = lam[:, None] + u[:2]
        # c(L) - c(rest) for eq. V_0, with 1/x - 1/x0 = -(x - x0)/(x x0)
        ds = -(u[0] + u[1]) / (L[0] + L[1])          # lambda1 + lambda2 = 1
        d1 = -u[0] / (L[0] * lam[0])
        d2 = -u[1] / (L[1] * lam[1])
        dc = (a / 6.0) * np.array([-ds + 2.0 * d2 - d1, ds - 2.0 * d1 + d2])
        mobility = self.model.mobility
        G, _, _ = arm_mobility_many(L[0], L[1], a, mobility, derivatives=False, mean=False)
        # M(Lambda) - M(rest) (the self terms cancel) and its dG = -E^T dM E, dw = 1^T dM E / 3
        d12 = _pair_difference(u[0], lam[0], a, mobility)
        d23 = _pair_difference(u[1], lam[1], a, mobility)
        d13 = _pair_difference(u[0] + u[1], 1.0, a, mobility)
        dG, dw = hydro.arm_block([(0.0, d12, d13), (d12, 0.0, d23), (d13, d23, 0.0)])
        # G^T c_e = w and G0^T c_e0 = w0 give G^T (c_e - c_e0) = dw - dG^T c_e0
        c0 = self._ce0
        rhs = np.stack([dw[i] - (dG[0][i] * c0[0] + dG[1][i] * c0[1]) for i in range(2)], axis=1)
        dce = np.linalg.solve(np.transpose(G, (0, 2, 1)), rhs[..., None])[..., 0].T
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
        if L.min() >= 2.0 * self.model.params.alpha:       # (False for a NaN too)
            return
        bad = ~np.all(np.isfinite(L) & (L >= 2.0 * self.model.params.alpha), axis=0)
        if np.any(bad):
            k = int(np.argmax(bad))
            hydro.check_geometry(float(L[0, k]), float(L[1, k]), self.model.params.alpha)


    def record(self, solution, settings: OrbitSettings) -> Orbit:
        """The :class:`~mjswim.models.orbit.Orbit` of a solution: ``settings.samples`` samples over
        the period (three spheres on the x axis, centroid 0 at t* = 0, the exact mean ``xi``),
        the drifts of the quadratures as ``delta_x`` and ``delta_x_paper``."""
        from ..swimmers import from_params

        m, p = self.model, self.model.params
        t = np.linspace(0.0, PERIOD, settings.samples)
        u, Q = solution.sample(t)
        self.check(u)
        L, tau = self._lam[:, None] + u[:2], self.tensions(u)
        positions, velocities = three_spheres(L, tau, Q[1], p.alpha, m.mobility)
        dx_paper, dx, work = (float(v) for v in solution.drift)
        model_mobility_ok = m.mobility in PAPER_FORMULA_MOBILITIES   # the paper's formula applies

        def dense(tq: np.ndarray):
            uq, Qq = solution.sample(tq)
            Lq, tq_tau = self._lam[:, None] + uq[:2], self.tensions(uq)
            x, v = three_spheres(Lq, tq_tau, Qq[1], p.alpha, m.mobility)
            return x, v, Lq.T, tq_tau.T

        return Orbit(model="reduced", spec=from_params(p, m.forcing).with_mobility(m.mobility),
                     eps=m.eps, mobility=m.mobility, params=p, forcing=m.forcing, t=t,
                     positions=positions, velocities=velocities, lengths=L.T, tensions=tau.T,
                     displacement=np.array([dx, 0.0, 0.0]), rotation=np.zeros(3), delta_x=dx,
                     delta_x_paper=dx_paper if model_mobility_ok else None, work=work,
                     floquet_multipliers=solution.floquet_multipliers, periodic=True,
                     internal_dof=self.n, dimension=1, solver=solution.solver, settings=settings,
                     solution=solution, xi_paper=Q[0] if model_mobility_ok else None, _dense=dense)


@dataclass(frozen=True)
class Trajectory:
    """A solution of the reduced model from a given start (for relaxation plots)."""

    t: np.ndarray            # rescaled times t*
    Lambda: np.ndarray       # (2, n) arm lengths / l
    tau: np.ndarray          # (2, n) arm tensions / (mu omega l^2)
    xi: np.ndarray           # centroid position / l, exact mean of the mobility model
    xi_paper: np.ndarray     # centroid position / l, paper's velocity formula
    rhs_evaluations: int


def periodic_orbit(params: Params, forcing: Forcing, eps: float, mobility: str = "oseen", *,
                   settings: OrbitSettings | None = None, guess=None) -> Orbit:
    """The steady periodic orbit of the reduced model and its per-period metrics
    (:func:`mjswim.models.orbit.periodic_orbit` on :class:`CollocationField`).

    ``settings``: :class:`~mjswim.settings.OrbitSettings` (default: Fourier collocation);
    ``guess``: a neighbouring :class:`~mjswim.models.orbit.Orbit` or anything
    :func:`mjswim.models.orbit.solve` takes as a start.  The Floquet multipliers are the
    eigenvalues of the monodromy matrix on the orbit, largest modulus first.
    """
    return orbits.periodic_orbit(CollocationField(ReducedModel(params, forcing, eps, mobility)),
                                 settings, guess=guess)


def continuation(make_model: Callable[[float], ReducedModel], values, settings: OrbitSettings | None = None,
                 *, guess=None):
    """The orbit of ``make_model(v)`` for each ``v`` in ``values``, each from its neighbour's:
    :func:`mjswim.models.orbit.continuation` on the models' :class:`CollocationField`."""
    return orbits.continuation(lambda v: CollocationField(make_model(v)), values, settings, guess=guess)


def integrate(params: Params, forcing: Forcing, eps: float, periods: float, mobility: str = "oseen",
              *, y0: np.ndarray | None = None, samples_per_period: int = 200,
              settings: OrbitSettings | None = None) -> Trajectory:
    """Integrate from ``y0`` (default: rest) for ``periods`` periods, eqs. ODEsystem1-5, by
    LSODA at the tolerances of the shooting solver's final period (``settings.final_rtol``,
    ``final_atol``)."""
    from scipy.integrate import solve_ivp

    if not periods > 0:
        raise ParameterError(f"periods={periods!r} must be positive")
    settings = OrbitSettings() if settings is None else settings
    model = ReducedModel(params, forcing, eps, mobility)
    y = model.rest if y0 is None else np.asarray(y0, float)
    t_end = periods * PERIOD
    t_eval = np.linspace(0.0, t_end, int(math.ceil(periods * samples_per_period)) + 1)
    sol = solve_ivp(model.with_quadratures, (0.0, t_end), np.concatenate([y, np.zeros(3)]),
                    method=shooting.METHOD, t_eval=t_eval, rtol=settings.final_rtol,
                    atol=settings.final_atol)
    if not sol.success:
        raise OrbitError(f"integration failed: {sol.message}")
    tau = np.array([model.tensions(sol.y[: model.n, k]) for k in range(sol.y.shape[1])]).T
    return Trajectory(t=sol.t, Lambda=sol.y[:2], tau=tau, xi=sol.y[model.n + 1],
                      xi_paper=sol.y[model.n], rhs_evaluations=sol.nfev)

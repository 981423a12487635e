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

The steady periodic orbit is found by Newton's method on the period map, with the monodromy
matrix from the variational equations, so its cost does not grow with the relaxation time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from . import hydro
from .errors import OrbitError
from .forcing import Forcing
from .params import Params, ParameterError
from .settings import SPANS, check_choice

PERIOD = 2.0 * math.pi
VELOCITIES = ("paper", "oseen")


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


# LSODA switches between Adams (non-stiff) and BDF (stiff) methods by itself: at low omega the
# muscles' relaxation rates (Js + Jp ~ 1/omega) make the system stiff and an explicit method
# would need ever more steps per period; at high omega Adams is cheaper than DOP853.
_METHOD = "LSODA"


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


_TOL = dict(rtol=1e-11, atol=1e-13)
_TOL_FINAL = dict(rtol=1e-12, atol=1e-14)


def _period_map(model: ReducedModel, y0: np.ndarray, t0: float = 0.0):
    n = model.n
    z0 = np.concatenate([y0, np.zeros(3), np.eye(n).ravel()])
    sol = solve_ivp(model.augmented, (t0, t0 + PERIOD), z0, method=_METHOD, **_TOL)
    if not sol.success:
        raise OrbitError(f"integration over one period failed: {sol.message}")
    z = sol.y[:, -1]
    if not np.all(np.isfinite(z)):
        raise OrbitError("the integration diverged (non-finite state)")
    return z[:n], z[n + 3:].reshape(n, n), sol.nfev


def periodic_orbit(params: Params, forcing: Forcing, eps: float, mobility: str = "oseen", *,
                   tol: float = 1e-10, max_iter: int = 30, samples: int = 401,
                   y0: np.ndarray | None = None) -> Orbit:
    """The steady periodic orbit by Newton's method on the period map.

    Converged when the period map moves the start by less than ``tol`` (max norm).  The
    Floquet multipliers are the eigenvalues of the monodromy matrix on the orbit.
    """
    model = ReducedModel(params, forcing, eps, mobility)
    y = model.rest.copy() if y0 is None else np.asarray(y0, float).copy()
    nfev = 0
    residual = math.inf
    for iteration in range(1, max_iter + 1):
        yT, Phi, nf = _period_map(model, y)
        nfev += nf
        F = yT - y
        residual = float(np.max(np.abs(F)))
        if residual < tol:
            break
        step = np.linalg.solve(Phi - np.eye(model.n), -F)
        # Damped Newton: never step further than the arms can stretch or shrink.
        scale = min(1.0, 0.25 * min(params.lambdas) / max(np.max(np.abs(step[:2])), 1e-300))
        y = y + scale * step
    else:
        raise OrbitError(f"Newton on the period map did not converge in {max_iter} iterations "
                         f"(residual {residual:.3g}); the orbit may not exist or be unstable at "
                         f"eps={eps}: try a smaller eps")
    multipliers = np.linalg.eigvals(Phi)
    # One more period from the converged start, with the quadratures and dense output.
    sol = solve_ivp(model.with_quadratures, (0.0, PERIOD), np.concatenate([y, np.zeros(3)]),
                    method=_METHOD, dense_output=True, **_TOL_FINAL)
    nfev += sol.nfev
    t = np.linspace(0.0, PERIOD, samples)
    z = sol.sol(t)
    Lambda = z[:2]
    tau = np.array([model.tensions(z[: model.n, k]) for k in range(samples)]).T
    for k in range(samples):
        hydro.check_geometry(Lambda[0, k], Lambda[1, k], params.alpha)
    dx, dxo, work = (float(v) for v in sol.y[model.n:, -1])
    from .metrics import efficiency, work_per_distance
    return Orbit(t=t, Lambda=Lambda, tau=tau, xi=z[model.n], xi_oseen=z[model.n + 1], y0=y,
                 delta_x=dx, delta_x_oseen=dxo, work=work, zeta=work_per_distance(work, dx),
                 eta=efficiency(params.alpha, dx, work), eta_oseen=efficiency(params.alpha, dxo, work),
                 floquet_multipliers=multipliers, newton_iterations=iteration, residual=residual,
                 rhs_evaluations=nfev, params=params, forcing=forcing, eps=eps, mobility=mobility,
                 _dense=sol.sol, _tensions=model.tensions)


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

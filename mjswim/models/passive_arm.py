"""The three-sphere swimmer with one prescribed and one passive elastic arm (Montino & DeSimone,
Eur. Phys. J. E 38, 42 (2015)).

Arm 1 (spheres 1-2, the tail arm) is a passive linear spring of stiffness ``H`` and rest length
``lambda1``, with an optional dashpot: tension ``tau1 = H (Lambda1 - lambda1) + damping Lambda1'``.
Arm 2's length is prescribed, ``Lambda2 = lambda2 + d2 cos(t* + phi2)`` (as arm 2 of
``--variant prescribed``; the stroke amplitude is d2, there is no eps).  Units are the
package's: lengths in body lengths l = l1 + l2, t* = omega t, ``H = h / (mu omega l)``,
``damping = b / (mu l)``, tensions in mu omega l^2, work in mu omega l^3.

With ``L' = G tau`` (:func:`mjswim.hydro.arm_mobility`), the prescribed rate fixes
``tau2 = (Lambda2' - G21 tau1) / G22`` and the passive arm obeys one ODE,

    Lambda1' = (g H (Lambda1 - lambda1) + h Lambda2') / (1 - g damping),
    g = G11 - G12 G21 / G22 (< 0),  h = G12 / G22,

with G evaluated at (Lambda1, Lambda2(t*)).  Linearised about rest it is
``u1' = -kappa u1 + beta u2'`` with the relaxation rate ``kappa = -g0 H / (1 - g0 damping)`` and
``beta = h0 / (1 - g0 damping)``, so that over one period (leading order in d2)

    delta_x = curl * pi * beta * kappa / (1 + kappa^2) * d2^2,

``curl`` being that of the velocity one-form at rest (the paper's formula V_0 or the exact mean
velocity of the mobility model, as in :mod:`mjswim.models.theory`).  The displacement is largest at
``kappa = 1`` (the arm relaxes at the actuation frequency): ``H_opt = (1 - g0 damping) / (-g0)``.

:func:`leading_order` gives those numbers, :func:`periodic_orbit` the steady orbit of the ODE
and its one Floquet multiplier (:func:`mjswim.models.orbit.periodic_orbit` on
:class:`CollocationField`: Fourier collocation by default, Newton on the period map with
``OrbitSettings(solver="shooting")``), :func:`swimmer_spec` the same swimmer as a bead swimmer
file for the general model (:mod:`mjswim.models.beads`), an independent route to the same orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import hydro
from ..errors import ParameterError
from ..metrics import efficiency, work_per_distance
from ..settings import PAPER_FORMULA_MOBILITIES, PERIOD, OrbitSettings
from . import orbit as orbits
from .orbit import Orbit


def _finite(name: str, value, *, minimum: float | None = None, strict: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{name}={value!r} must be a finite number")
    value = float(value)
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        raise ParameterError(f"{name}={value!r} must be {'>' if strict else '>='} {minimum:g}")
    return value


@dataclass(frozen=True)
class PassiveArmParams:
    """Dimensionless parameters of the passive-arm swimmer.

    The 2015 paper's own values could not be established here, so the defaults are the
    package's reference swimmer: the geometry of the 2017 paper's tables (alpha = 0.1,
    lambda1 = 1/2), its passive spring H = 5 (Table 2), no dashpot, and a stroke of d2 = 0.1
    body lengths (a fifth of arm 2's rest length) starting at its longest (phi2 = 0).
    """

    alpha: float = 0.1
    lambda1: float = 0.5
    H: float = 5.0
    damping: float = 0.0
    d2: float = 0.1
    phi2: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", _finite("alpha", self.alpha, minimum=0.0))
        lam = _finite("lambda1", self.lambda1)
        if not 0.0 < lam < 1.0:
            raise ParameterError(f"lambda1={lam!r} must lie in (0, 1): arm 1's rest length over "
                                 "the body length (lambda2 = 1 - lambda1)")
        object.__setattr__(self, "lambda1", lam)
        object.__setattr__(self, "H", _finite("H", self.H, minimum=0.0))
        object.__setattr__(self, "damping", _finite("damping", self.damping, minimum=0.0, strict=False))
        object.__setattr__(self, "d2", _finite("d2", self.d2, minimum=0.0, strict=False))
        object.__setattr__(self, "phi2", _finite("phi2", self.phi2))
        if self.lambda1 <= 2.0 * self.alpha:
            raise ParameterError(f"alpha={self.alpha!r} makes spheres 1 and 2 overlap at rest: need "
                                 f"alpha < lambda1 / 2 = {self.lambda1 / 2:g}")
        if self.lambda2 - self.d2 <= 2.0 * self.alpha:
            raise ParameterError(
                f"d2={self.d2!r}: arm 2 would shrink to {self.lambda2 - self.d2:.4g} <= 2 alpha = "
                f"{2 * self.alpha:.4g}, the spheres would overlap; need d2 < "
                f"{self.lambda2 - 2 * self.alpha:.4g}")

    @property
    def lambda2(self) -> float:
        return 1.0 - self.lambda1

    def Lambda2(self, t):
        """Arm 2's prescribed length lambda2 + d2 cos(t* + phi2)."""
        return self.lambda2 + self.d2 * np.cos(np.asarray(t, float) + self.phi2)

    def Lambda2_rate(self, t):
        return -self.d2 * np.sin(np.asarray(t, float) + self.phi2)

    def with_H(self, H: float) -> "PassiveArmParams":
        return PassiveArmParams(self.alpha, self.lambda1, H, self.damping, self.d2, self.phi2)

    def as_dict(self) -> dict:
        return {"variant": "passive-arm", "alpha": self.alpha, "lambda1": self.lambda1, "H": self.H,
                "damping": self.damping, "d2": self.d2, "phi2": self.phi2}


def _filter(params: PassiveArmParams, mobility: str) -> tuple[float, float]:
    """(g0, h0) at rest: u1' = (g0 tau1 + h0 u2') once tau2 is eliminated."""
    G, _ = hydro.arm_mobility(params.lambda1, params.lambda2, params.alpha, 1.0, mobility)
    return G[0, 0] - G[0, 1] * G[1, 0] / G[1, 1], G[0, 1] / G[1, 1]


def _curls(params: PassiveArmParams, mobility: str) -> tuple[float, float]:
    """(paper's V_0, exact mean) curls of the velocity one-form at rest (:mod:`mjswim.models.theory`)."""
    from ..params import Params
    from .theory import exact_velocity_curl, paper_velocity_curl

    # Only alpha and lambda1 enter the curls; the muscle constants are placeholders.
    geometry = Params(alpha=params.alpha, lambda1=params.lambda1)
    return paper_velocity_curl(geometry), exact_velocity_curl(geometry, mobility)


@dataclass(frozen=True)
class PassiveArmTheory:
    """Leading order in d2 (every ``*_per_d2sq`` is the coefficient of d2^2).

    ``kappa``: relaxation rate of the passive arm (the linearised multiplier is
    ``exp(-2 pi kappa)``); ``lag``: phase by which arm 1's oscillation lags arm 2's, in (0, pi/2)
    radians; ``H_opt``: the stiffness that maximises |delta_x| (kappa = 1), with the
    displacement there.  ``delta_x`` from the exact mean velocity of the mobility model (as the
    orbits'), ``delta_x_paper`` from the paper's velocity formula V_0 (None where it does not
    apply, :data:`~mjswim.settings.PAPER_FORMULA_MOBILITIES`); ``zeta``, ``eta`` from the
    first, ``zeta_paper``, ``eta_paper`` from the second.  Negative delta_x: the swimmer moves
    towards sphere 1, with the passive arm ahead.
    """

    kappa: float
    beta: float
    lag: float
    delta_x_per_d2sq: float
    delta_x_paper_per_d2sq: float | None
    work_per_d2sq: float
    zeta: float
    eta_per_d2sq: float
    zeta_paper: float | None
    eta_paper_per_d2sq: float | None
    H_opt: float
    delta_x_opt_per_d2sq: float
    delta_x_paper_opt_per_d2sq: float | None
    params: PassiveArmParams
    mobility: str

    def at_d2(self, d2: float | None = None) -> dict:
        d2 = self.params.d2 if d2 is None else d2
        paper = self.delta_x_paper_per_d2sq is not None
        return {"delta_x": self.delta_x_per_d2sq * d2**2,
                "delta_x_paper": self.delta_x_paper_per_d2sq * d2**2 if paper else None,
                "work": self.work_per_d2sq * d2**2, "zeta": self.zeta,
                "eta": self.eta_per_d2sq * d2**2, "zeta_paper": self.zeta_paper,
                "eta_paper": self.eta_paper_per_d2sq * d2**2 if paper else None}

    def as_dict(self) -> dict:
        return {"params": self.params.as_dict(), "mobility": self.mobility, "kappa": self.kappa,
                "beta": self.beta, "lag": self.lag, "delta_x_per_d2sq": self.delta_x_per_d2sq,
                "delta_x_paper_per_d2sq": self.delta_x_paper_per_d2sq,
                "work_per_d2sq": self.work_per_d2sq, "zeta": self.zeta,
                "eta_per_d2sq": self.eta_per_d2sq, "zeta_paper": self.zeta_paper,
                "eta_paper_per_d2sq": self.eta_paper_per_d2sq, "H_opt": self.H_opt,
                "delta_x_opt_per_d2sq": self.delta_x_opt_per_d2sq,
                "delta_x_paper_opt_per_d2sq": self.delta_x_paper_opt_per_d2sq,
                "leading_arm": "passive (arm 1)" if self.delta_x_per_d2sq < 0 else "prescribed (arm 2)",
                **{k: v for k, v in self.at_d2().items()}}


def leading_order(params: PassiveArmParams, mobility: str = "oseen") -> PassiveArmTheory:
    """delta_x, W per d2^2 and the optimal H at leading order in d2 (module docstring)."""
    hydro.check_mobility(mobility)
    p = params
    g, h = _filter(p, mobility)
    G, _ = hydro.arm_mobility(p.lambda1, p.lambda2, p.alpha, 1.0, mobility)
    one = 1.0 - g * p.damping
    kappa, beta = -g * p.H / one, h / one
    curl_paper, curl_exact = _curls(p, mobility)
    shape = math.pi * beta * kappa / (1.0 + kappa**2)       # (1/d2^2) * loop integral of u1 du2
    # Complex amplitudes per unit d2 (u = Re(U e^{i t*})): V of u2, U of u1, tau1 = (H + i b) U.
    V = complex(math.cos(p.phi2), math.sin(p.phi2))
    U = beta * 1j * V / (kappa + 1j)
    tau1 = (p.H + 1j * p.damping) * U
    dV = 1j * V
    # W = -int tau2 u2' dt*, tau2 = (u2' - G21 tau1) / G22; int Re(A e) Re(B e) = pi Re(A B*).
    work = -math.pi * ((dV * dV.conjugate()).real - G[1, 0] * (tau1 * dV.conjugate()).real) / G[1, 1]
    dx = curl_exact * shape
    dx_paper = curl_paper * shape if mobility in PAPER_FORMULA_MOBILITIES else None
    return PassiveArmTheory(
        kappa=kappa, beta=beta, lag=math.atan(1.0 / kappa) if kappa > 0 else math.pi / 2,
        delta_x_per_d2sq=dx, delta_x_paper_per_d2sq=dx_paper, work_per_d2sq=work,
        zeta=work_per_distance(work, dx), eta_per_d2sq=efficiency(p.alpha, dx, work),
        zeta_paper=None if dx_paper is None else work_per_distance(work, dx_paper),
        eta_paper_per_d2sq=None if dx_paper is None else efficiency(p.alpha, dx_paper, work),
        H_opt=one / -g, delta_x_opt_per_d2sq=curl_exact * math.pi * beta / 2.0,
        delta_x_paper_opt_per_d2sq=None if dx_paper is None else curl_paper * math.pi * beta / 2.0,
        params=p, mobility=mobility)


# -- the one-state ODE -----------------------------------------------------------------------------

class PassiveArmModel:
    """The passive arm's ODE (module docstring), point by point: vector field and Jacobian."""

    def __init__(self, params: PassiveArmParams, mobility: str = "oseen"):
        self.params = params
        self.mobility = hydro.check_mobility(mobility)

    def tensions(self, t: float, L1: float, u1: float | None = None):
        """(tau (2,), G, L2, L2'): arm tensions solving the spring law and the prescribed rate.
        ``u1``: ``L1 - lambda1`` itself where the caller holds it (the spring's ``H u1`` then
        keeps its digits: formed from ``L1`` it carries L1's round-off times H)."""
        p = self.params
        L2, dL2 = float(p.Lambda2(t)), float(p.Lambda2_rate(t))
        hydro.check_geometry(L1, L2, p.alpha)
        G, _ = hydro.arm_mobility(L1, L2, p.alpha, 1.0, self.mobility)
        S = np.array([[1.0 - p.damping * G[0, 0], -p.damping * G[0, 1]], G[1]])
        stretch = L1 - p.lambda1 if u1 is None else u1
        tau = np.linalg.solve(S, [p.H * stretch, dL2])
        return tau, G, S, L2, dL2

    def rhs(self, t: float, y, u1: float | None = None) -> np.ndarray:
        """d Lambda1 / dt* (y = (Lambda1,); ``u1`` as for :meth:`tensions`)."""
        tau, G, *_ = self.tensions(t, float(y[0]), u1)
        return np.array([G[0] @ tau])

    def jacobian(self, t: float, y, u1: float | None = None) -> np.ndarray:
        """d rhs / d Lambda1, analytic (mobility derivatives from :mod:`mjswim.hydro`)."""
        p = self.params
        L1 = float(y[0])
        tau, G, S, L2, _ = self.tensions(t, L1, u1)
        dG, _ = hydro.arm_mobility_derivatives(L1, L2, p.alpha, 1.0, self.mobility)
        dG1 = dG[0]
        dS = np.array([[-p.damping * dG1[0, 0], -p.damping * dG1[0, 1]], dG1[1]])
        dtau = np.linalg.solve(S, np.array([p.H, 0.0]) - dS @ tau)
        return np.array([[dG1[0] @ tau + G[0] @ dtau]])


class CollocationField:
    """The ODE as a :class:`~mjswim.models.periodic.PeriodicField` (the field both orbit solvers
    take) in the deviation ``u = Lambda1 - lambda1`` (the spring's tension ``H u`` then keeps its
    digits at any H: from Lambda1 it would carry Lambda1's round-off times H), with the
    quadratures xi_paper (V_0), xi (the exact mean) and W; the part of each velocity that is an
    exact derivative at rest (``c(rest) . L'``) is a potential, so that it does not swamp the
    drift.  :meth:`record` makes a solution the swimmer's :class:`~mjswim.models.orbit.Orbit`."""

    quadrature_names = ("xi_paper", "xi", "work")
    n = 1
    max_harmonic = 1          # arm 2's stroke, cos(t* + phi2)

    def __init__(self, model: PassiveArmModel):
        p = self.params = model.params
        self.model = model
        self.reference = np.array([p.lambda1])
        self.max_step = np.array([0.25 * p.lambda1])
        self._c0 = hydro.paper_velocity_coefficients(p.lambda1, p.lambda2, p.alpha)
        self._ce0 = hydro.mean_velocity_one_form(p.lambda1, p.lambda2, p.alpha, 1.0, model.mobility)

    def _points(self, t, u):
        return zip(np.asarray(t, float), self.params.lambda1 + u[0], u[0])

    def rhs(self, t, u):
        return np.array([[self.model.rhs(tk, [L1], u1)[0] for tk, L1, u1 in self._points(t, u)]])

    def linearise(self, t, u):
        J = np.array([self.model.jacobian(tk, [L1], u1) for tk, L1, u1 in self._points(t, u)])
        return self.rhs(t, u), J.reshape(len(J), 1, 1)

    def quadratures(self, t, u, du):
        p, rates, potentials = self.params, [], []
        for tk, L1, u1 in self._points(t, u):
            tau, G, _, L2, dL2 = self.model.tensions(tk, L1, u1)
            dL = np.array([float(G[0] @ tau), dL2])
            c = hydro.paper_velocity_coefficients(L1, L2, p.alpha)
            ce = hydro.mean_velocity_one_form(L1, L2, p.alpha, 1.0, self.model.mobility)
            shape = np.array([u1, L2 - p.lambda2])
            rates.append([(c - self._c0) @ dL, (ce - self._ce0) @ dL, -tau[1] * dL2])
            potentials.append([self._c0 @ shape, self._ce0 @ shape, 0.0])
        return np.array(rates).T, np.array(potentials).T

    def check(self, u):
        L1 = self.params.lambda1 + u[0]
        bad = ~(np.isfinite(L1) & (L1 >= 2.0 * self.params.alpha))
        if np.any(bad):
            hydro.check_geometry(float(L1[np.argmax(bad)]), self.params.lambda2, self.params.alpha)


    def record(self, solution, settings: OrbitSettings) -> Orbit:
        """The :class:`~mjswim.models.orbit.Orbit` of a solution: ``settings.samples`` samples over
        the period (three spheres on the x axis, centroid 0 at t* = 0), ``delta_x`` the exact
        mean, ``delta_x_paper`` from V_0, W of the prescribed arm."""
        from .reduced import three_spheres

        p, model = self.params, self.model

        def at(t, u, Q):
            L = np.array([p.lambda1 + u[0], p.Lambda2(t)])
            tau = np.array([model.tensions(tk, L1, u1)[0] for tk, L1, u1 in zip(t, L[0], u[0])]).T
            x, v = three_spheres(L, tau, Q[1], p.alpha, model.mobility)
            return x, v, L, tau

        t = np.linspace(0.0, PERIOD, settings.samples)
        u, Q = solution.sample(t)
        self.check(u)
        positions, velocities, L, tau = at(t, u, Q)
        dx_paper, dx, work = (float(v) for v in solution.drift)
        model_mobility_ok = model.mobility in PAPER_FORMULA_MOBILITIES   # the paper's formula applies

        def dense(tq: np.ndarray):
            x, v, Lq, tauq = at(tq, *solution.sample(tq))
            return x, v, Lq.T, tauq.T

        return Orbit(model="passive-arm", spec=swimmer_spec(p).with_mobility(model.mobility),
                     eps=None, mobility=model.mobility, params=p, forcing=None, t=t,
                     positions=positions, velocities=velocities, lengths=L.T, tensions=tau.T,
                     displacement=np.array([dx, 0.0, 0.0]), rotation=np.zeros(3), delta_x=dx,
                     delta_x_paper=dx_paper if model_mobility_ok else None, work=work,
                     floquet_multipliers=solution.floquet_multipliers, periodic=True,
                     internal_dof=1, dimension=1, solver=solution.solver, settings=settings,
                     solution=solution, xi_paper=Q[0] if model_mobility_ok else None, _dense=dense)


def periodic_orbit(params: PassiveArmParams, mobility: str = "oseen", *,
                   settings: OrbitSettings | None = None) -> Orbit:
    """The steady orbit of the passive arm and its Floquet multiplier
    (:func:`mjswim.models.orbit.periodic_orbit` on :class:`CollocationField`): by Fourier
    collocation (the default: cost independent of the stiffness H) or by shooting
    (``OrbitSettings(solver="shooting")``)."""
    return orbits.periodic_orbit(CollocationField(PassiveArmModel(params, mobility)), settings)


def swimmer_spec(params: PassiveArmParams, description: str = ""):
    """The same swimmer as a bead swimmer (:class:`mjswim.swimmers.SwimmerSpec`): spheres 0, 1, 2
    on the x axis at t* = 0 with arm 1 at rest, arm 1 (spheres 0-1) the spring, arm 2 (1-2)
    prescribed."""
    from ..swimmers import PrescribedArm, SphereSpec, SpringArm, SwimmerSpec, collinear_positions

    p = params
    arm2 = PrescribedArm((1, 2), p.lambda2, p.d2, p.phi2)
    arms = (SpringArm((0, 1), p.lambda1, p.H, p.damping), arm2)
    spheres = tuple(SphereSpec(p.alpha, x)
                    for x in collinear_positions([p.lambda1, float(arm2.length(0.0))]))
    return SwimmerSpec(spheres, arms, "oseen", description, name="passive-arm")


__all__ = ["PassiveArmParams", "PassiveArmTheory", "PassiveArmModel", "CollocationField",
           "leading_order", "periodic_orbit", "swimmer_spec"]

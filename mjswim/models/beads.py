"""The general overdamped bead model: N spheres, any graph of prescribed, spring and muscle arms.

Sphere velocities are the full mobility (:func:`mjswim.hydro.mobility_3n`, the one force law)
times the forces the arms exert, ``v = M(x) B(x) T``: arm k joining spheres i and j with unit
vector ``e_k = (x_j - x_i) / L_k`` pulls sphere i by ``+T_k e_k`` and sphere j by ``-T_k e_k``
(``B`` holds those directions), so its length changes as ``L' = G T`` with
``G = -B^T M B`` (for three spheres on a line this is the reduced model's
:func:`mjswim.hydro.arm_mobility`).  The tensions ``T`` solve one linear system per evaluation:

* prescribed arm p: ``(G T)_p = L_p'(t*) - kappa (L_p - L_p(t*))`` (the prescribed rate; the
  ``kappa`` term, zero on the stroke, pulls a start that is off the stroke back onto it at rate
  kappa, so that Newton's method below sees no neutral directions);
* spring arm s: ``T_s - damping (G T)_s = stiffness (L_s - rest)``;
* muscle arm m: ``T_m = tau_m``, a state, with the paper's ``tau' = -(Js + Jp) tau +
  Js eps sigma~ + Jp K (L - rest) + K L'`` (eqs. ODEsystem4-5; reduced.py's ``ReducedModel.rates``
  in the arm's own direction).  The muscle's state is its tension tau, as in the reduced model.

State ``y = (x, tau of the muscle arms)``: the sphere positions in the affine subspace the file's
configuration spans (a line, a plane or space; the dynamics never leaves it, since every force
lies in it and the mobility maps such forces to velocities in it), flattened, then the muscle
tensions.  The work W of the active elements is a quadrature: prescribed arms deliver
``-T_p L_p'``, muscles ``eps sigma~ (tau'/K - L')`` (reduced.py's eq. power).

The vector field (:meth:`BeadModel.rhs`) and its Jacobian (:meth:`BeadModel.jacobian`, central
finite differences of the vector field) are separate methods; :class:`BeadField` is the model as a
:class:`~mjswim.models.periodic.PeriodicField`, which both orbit solvers take.

The field is equivariant under the rigid motions of the subspace (the mobility and the arm forces
turn and move with the spheres; tensions and lengths do not change), so the steady motion is a
*relative* periodic orbit: the shape comes back after a period, the positions up to a rigid
motion.  :func:`periodic_orbit` finds it (:func:`mjswim.models.orbit.periodic_orbit`) with the
field's :func:`rigid_generators` (translations, and rotations about the subspace's origin) as its
symmetry: a co-moving state ``w(t)`` and a constant rigid velocity ``xi``,
``y(t) = exp(t xi) . w(t)``, by Fourier collocation (the default: no time stepping, so its cost
does not grow with the stiffness of springs or muscles) or by shooting (Newton on the co-moving
period map; the independent check).

The Floquet multipliers are those of the shape dynamics: the (co-moving) monodromy restricted to
the directions that keep the prescribed lengths and are orthogonal to rigid motions (so without
the trivial multipliers 1 of rigid motions, nor the ``exp(-2 pi kappa)`` of the off-stroke
directions).  Where nothing but prescribed arms moves the shape there are none, and the period
is that from the file's configuration (every period is the same up to a rigid motion).

Outputs (:class:`~mjswim.models.orbit.Orbit`) are in the swimmer's frame at the start of the period: the frame in
which the period's first configuration, moved by the rigid motion that best fits it (least
squares over the sphere centres) to the file's configuration, *is* that fit.  Concretely
``positions[0]`` is the rigid motion of the period's first configuration closest to the file's
positions (it equals them where nothing but prescribed arms move the shape, and in the first
period), ``displacement`` is ``centroid(positions[-1]) - centroid(positions[0])`` (the
centroid is the unweighted mean of the centres) and ``rotation`` is the rotation vector of the
rigid motion that maps ``positions[0]`` onto ``positions[-1]``.  Both are thus expressed in the
file's axes: moving the file by a rigid motion (R, b) turns them by R, and leaves ``distance``
(|displacement|) and ``angle`` (|rotation|) unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import null_space
from scipy.spatial.transform import Rotation

from .. import hydro
from ..errors import OrbitError, ParameterError
from ..settings import PAPER_FORMULA_MOBILITIES, PERIOD, OrbitSettings
from ..swimmers import SwimmerSpec
from . import orbit as orbits
from . import shooting
from .orbit import Orbit
from .periodic import largest_first

#: Rate at which a prescribed arm's length error decays (see the module docstring).
KAPPA = 1.0
# Relative step of the central differences of the Jacobian: truncation ~h^2, rounding ~1e-16/h.
_FD_STEP = 1e-6


def kabsch(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The proper rigid motion ``(R, b)`` minimising ``sum |R p_i + b - q_i|^2`` (rows of P, Q
    in d dimensions; for d = 1, R = [[1]])."""
    pc, qc = P.mean(axis=0), Q.mean(axis=0)
    H = (P - pc).T @ (Q - qc)
    U, _, Vt = np.linalg.svd(H)
    D = np.eye(len(pc))
    D[-1, -1] = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ D @ U.T
    return R, qc - R @ pc


def _subspace(x: np.ndarray) -> np.ndarray:
    """Orthonormal basis (3, d) of the directions the centred configuration spans."""
    X = x - x.mean(axis=0)
    _, s, Vt = np.linalg.svd(X)
    scale = max(float(s[0]), 1e-300)
    d = max(1, int(np.sum(s > 1e-9 * scale)))
    return Vt[:d].T.copy()


class BeadModel:
    """Vector field of a bead swimmer for one forcing amplitude ``eps`` and mobility model."""

    def __init__(self, spec: SwimmerSpec, eps: float | None = None, mobility: str | None = None, *,
                 kappa: float = KAPPA):
        spec = spec.with_mobility(mobility)
        if spec.muscles:
            if eps is None:
                raise ParameterError("this swimmer has muscle arms: give eps, the amplitude that "
                                     "scales every muscle's forcing (--eps)")
        eps = 0.0 if eps is None else eps
        if isinstance(eps, bool) or not isinstance(eps, (int, float)) or not (math.isfinite(eps) and eps >= 0):
            raise ParameterError(f"eps={eps!r} must be a finite number >= 0")
        self.spec, self.eps, self.mobility, self.kappa = spec, float(eps), spec.mobility, float(kappa)
        x0 = spec.positions
        self.origin = x0.mean(axis=0)
        self.basis = _subspace(x0)                       # (3, d)
        self.d = self.basis.shape[1]
        self.N = len(x0)
        self.radii = spec.radii
        self.pairs = np.array([arm.spheres for arm in spec.arms], int)
        self.n_arms = len(spec.arms)
        self.muscles = spec.muscles
        self.prescribed = spec.prescribed
        self.springs = tuple(k for k, arm in enumerate(spec.arms) if arm.kind == "spring")
        self.nx = self.N * self.d
        self.n = self.nx + len(self.muscles)
        self.x_file = (x0 - self.origin) @ self.basis    # (N, d), centroid 0
        self._P = np.kron(np.eye(self.N), self.basis)    # (3N, N d): subspace -> lab
        self._key, self._M = None, None
        self._iu = np.triu_indices(self.N, 1)
        self._contact = self.radii[self._iu[0]] + self.radii[self._iu[1]]

    # -- coordinates ---------------------------------------------------------------------------
    def start(self) -> np.ndarray:
        """The file's configuration with every muscle at zero tension."""
        return np.concatenate([self.x_file.ravel(), np.zeros(len(self.muscles))])

    def positions(self, y) -> np.ndarray:
        """(N, d) sphere positions in the subspace coordinates."""
        return np.asarray(y[:self.nx]).reshape(self.N, self.d)

    def lab(self, xd) -> np.ndarray:
        """(N, 3) positions of subspace coordinates (N, d)."""
        return self.origin + np.asarray(xd) @ self.basis.T

    def embed(self, vd) -> np.ndarray:
        """(..., 3) vectors of subspace vectors (..., d) (no origin)."""
        return np.asarray(vd) @ self.basis.T

    def rotation_3d(self, R: np.ndarray) -> np.ndarray:
        """The 3D rotation that acts as ``R`` (d x d) in the subspace and fixes its complement."""
        B = self.basis
        return B @ R @ B.T + (np.eye(3) - B @ B.T)

    # -- pieces --------------------------------------------------------------------------------
    def mobility_matrix(self, xd) -> np.ndarray:
        """(N d, N d) mobility in the subspace: :func:`hydro.mobility_3n` projected on it."""
        key = np.asarray(xd, float).tobytes()
        if key != self._key:
            x = self.lab(xd)
            gap = np.linalg.norm(x[self._iu[0]] - x[self._iu[1]], axis=1) - self._contact
            if not np.all(gap > 0):
                hydro.check_spheres(x, self.radii)     # raises, naming the spheres
            self._M = self._P.T @ hydro.mobility_3n(x, self.radii, 1.0, self.mobility) @ self._P
            self._key = key
        return self._M

    def arm_geometry(self, xd):
        """(lengths (n_arms,), unit vectors (n_arms, d) from sphere i to sphere j)."""
        diff = xd[self.pairs[:, 1]] - xd[self.pairs[:, 0]]
        L = np.linalg.norm(diff, axis=1)
        return L, diff / L[:, None]

    def directions(self, e) -> np.ndarray:
        """``B`` (N d, n_arms): column k is the force per unit tension of arm k on each sphere."""
        B = np.zeros((self.N, self.d, self.n_arms))
        k = np.arange(self.n_arms)
        B[self.pairs[:, 0], :, k] = e
        B[self.pairs[:, 1], :, k] = -e
        return B.reshape(self.nx, self.n_arms)

    def sigma(self, t: float) -> np.ndarray:
        """Active tensions eps sigma~(t*) of the muscle arms."""
        return np.array([self.eps * self.spec.arms[k].sigma_tilde(t) for k in self.muscles])

    def solve(self, t: float, y: np.ndarray):
        """(T, v, L, L') at (t, y): arm tensions from the linear system of the module docstring,
        sphere velocities (N d,), arm lengths and their rates."""
        xd = self.positions(y)
        L, e = self.arm_geometry(xd)
        if np.any(~np.isfinite(L)) or np.any(L <= 0):
            raise hydro.HydroError("an arm length is not positive: the integration diverged")
        M = self.mobility_matrix(xd)
        B = self.directions(e)
        MB = M @ B
        G = -B.T @ MB
        S = np.zeros((self.n_arms, self.n_arms))
        r = np.zeros(self.n_arms)
        arms = self.spec.arms
        for k in self.prescribed:
            S[k] = G[k]
            r[k] = arms[k].rate(t) - self.kappa * (L[k] - arms[k].length(t))
        for k in self.springs:
            S[k] = -arms[k].damping * G[k]
            S[k, k] += 1.0
            r[k] = arms[k].stiffness * (L[k] - arms[k].rest)
        for q, k in enumerate(self.muscles):
            S[k, k] = 1.0
            r[k] = y[self.nx + q]
        try:
            T = np.linalg.solve(S, r)
        except np.linalg.LinAlgError:
            raise hydro.HydroError(
                f"the prescribed arms' tensions are not determined at t* = {t:.6g} (their rates "
                "are not independent in this configuration: are some prescribed arms redundant?)") from None
        return T, MB @ T, L, G @ T

    # -- vector field ----------------------------------------------------------------------------
    def rates(self, t: float, y: np.ndarray):
        """(y', T, L, L', power): the vector field and the pieces the outputs need."""
        T, v, L, dL = self.solve(t, y)
        dy = np.empty(self.n)
        dy[:self.nx] = v
        power = 0.0
        arms = self.spec.arms
        for k in self.prescribed:
            power -= T[k] * dL[k]
        if self.muscles:
            sig = self.sigma(t)
            for q, k in enumerate(self.muscles):
                a = arms[k]
                dtau = (-(a.Js + a.Jp) * T[k] + a.Js * sig[q] + a.Jp * a.K * (L[k] - a.rest)
                        + a.K * dL[k])
                dy[self.nx + q] = dtau
                power += sig[q] * (dtau / a.K - dL[k])
        return dy, T, L, dL, power

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt* (the vector field f(t, y))."""
        return self.rates(t, y)[0]

    def power(self, t: float, y: np.ndarray) -> float:
        """Power of the active elements (prescribed arms and muscles' contractile elements)."""
        return self.rates(t, y)[4]

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """d(rhs)/dy by central differences (step 1e-6 (1 + |y_k|): error ~1e-10 relative)."""
        J = np.empty((self.n, self.n))
        y = np.asarray(y, float)
        for k in range(self.n):
            h = _FD_STEP * (1.0 + abs(y[k]))
            yp, ym = y.copy(), y.copy()
            yp[k] += h
            ym[k] -= h
            J[:, k] = (self.rhs(t, yp) - self.rhs(t, ym)) / (2.0 * h)
        return J

    # -- gauge -----------------------------------------------------------------------------------
    def rigid_tangents(self, y) -> np.ndarray:
        """Orthonormal basis (n, p) of the infinitesimal rigid motions of the configuration of y
        (the span of :func:`rigid_generators` at y: translations, and rotations where d > 1)."""
        L, c = rigid_generators(self)
        q, r = np.linalg.qr((L @ np.asarray(y, float) + c).T)
        keep = np.abs(np.diag(r)) > 1e-12 * max(1.0, float(np.max(np.abs(r))))
        return q[:, keep]

    def constraint_rows(self, y) -> np.ndarray:
        """(n_prescribed, n): gradients of the prescribed arms' lengths."""
        xd = self.positions(y)
        _, e = self.arm_geometry(xd)
        B = self.directions(e)
        C = np.zeros((len(self.prescribed), self.n))
        for row, k in enumerate(self.prescribed):
            C[row, :self.nx] = -B[:, k]
        return C

    def shape_directions(self, y) -> np.ndarray:
        """Orthonormal basis of the state directions that keep the prescribed lengths and are
        orthogonal to rigid motions: the internal degrees of freedom (may be empty)."""
        rows = [self.constraint_rows(y), self.rigid_tangents(y).T]
        return null_space(np.vstack(rows), rcond=1e-10)

    def period_motion(self, first, last) -> tuple[np.ndarray, np.ndarray]:
        """``(displacement, rotation)`` from the configuration ``first`` to ``last`` ((N, 3) lab
        positions), in the swimmer's frame at ``first`` (the module docstring): the centroid's
        displacement and the rotation vector of the best rigid fit of ``first`` onto ``last``."""
        xf = (np.asarray(first, float) - self.origin) @ self.basis
        xl = (np.asarray(last, float) - self.origin) @ self.basis
        R0, b0 = kabsch(self.x_file, xf)
        f, g = (xf - b0) @ R0, (xl - b0) @ R0
        R, _ = kabsch(f, g)
        return (self.embed(g.mean(axis=0) - f.mean(axis=0)),
                Rotation.from_matrix(self.rotation_3d(R)).as_rotvec())


def rigid_generators(model: BeadModel) -> tuple[np.ndarray, np.ndarray]:
    """The infinitesimal rigid motions of the subspace acting on the state, ``(L, c)``: motion
    ``j`` moves a state ``y`` by ``L_j y + c_j`` (translations along each subspace axis, then
    rotations about the origin: one in a plane, three in space; muscle tensions do not move)."""
    d, n, nx = model.d, model.n, model.nx
    Ls, cs = [], []
    for a in range(d):
        c = np.zeros(n)
        c[:nx] = np.tile(np.eye(d)[a], model.N)
        Ls.append(np.zeros((n, n)))
        cs.append(c)
    if d == 2:
        spins = [np.array([[0.0, -1.0], [1.0, 0.0]])]
    elif d == 3:
        e = np.eye(3)
        spins = [np.column_stack([np.cross(e[a], e[k]) for k in range(3)]) for a in range(3)]
    else:
        spins = []
    for S in spins:
        L = np.zeros((n, n))
        L[:nx, :nx] = np.kron(np.eye(model.N), S)
        Ls.append(L)
        cs.append(np.zeros(n))
    return np.array(Ls), np.array(cs)


class BeadField:
    """The bead model as a :class:`~mjswim.models.periodic.PeriodicField` (its Jacobian by the
    model's finite differences), with the rigid motions of its subspace as the symmetry
    (:func:`rigid_generators`) and the quadratures, both invariant under them: ``work`` (W of the
    active elements) and, for three equal spheres on the x axis, ``xi_paper`` (the paper's
    velocity formula, eq. ODEsystem3, in the arm lengths between neighbours along x: rate
    ``(c(L) - c(L_file)) . L'``, potential ``c(L_file) . L``, as the reduced model splits it).
    :meth:`record` makes a solution the swimmer's :class:`~mjswim.models.orbit.Orbit`."""

    def __init__(self, model: BeadModel):
        self.model = model
        self.n = model.n
        self.reference = model.start()
        self.symmetry = rigid_generators(model)
        arms = model.spec.arms
        # a prescribed arm moves at the first harmonic; a muscle at those of its forcing
        self.max_harmonic = max([1] + [j for k in model.muscles for j, _, _ in arms[k].forcing])
        shortest = min(float(min(arm.rest for arm in arms)), 1.0)
        self.max_step = np.full(model.n, math.inf)
        self.max_step[:model.nx] = 0.25 * shortest      # a quarter of the shortest arm
        self.internal_dof = int(model.shape_directions(model.start()).shape[1])
        self.needs_monodromy = self.internal_dof > 0
        self._paper = self._paper_chain()
        self.quadrature_names = ("work",) + (() if self._paper is None else ("xi_paper",))

    def _paper_chain(self):
        """(sphere order along +x, sign of the subspace axis along x, radius, c at the file's
        lengths) where the paper's formula applies (three equal spheres on the x axis), else
        None."""
        m = self.model
        collinear_x = m.d == 1 and abs(abs(m.basis[0, 0]) - 1.0) < 1e-12
        if not (collinear_x and m.N == 3 and np.ptp(m.radii) == 0.0
                and m.mobility in PAPER_FORMULA_MOBILITIES):
            return None
        sign = float(np.sign(m.basis[0, 0]))
        order = np.argsort(sign * m.x_file[:, 0], kind="stable")
        L = np.diff(sign * m.x_file[order, 0])
        return order, sign, float(m.radii[0]), hydro.paper_velocity_coefficients(L[0], L[1], m.radii[0])

    def _states(self, u):
        return self.reference[:, None] + u

    def rhs(self, t, u):
        y = self._states(u)
        return np.array([self.model.rhs(float(tk), y[:, k]) for k, tk in enumerate(t)]).T.reshape(u.shape)

    def linearise(self, t, u):
        y = self._states(u)
        J = np.array([self.model.jacobian(float(tk), y[:, k]) for k, tk in enumerate(t)])
        return self.rhs(t, u), J.reshape(len(t), self.n, self.n)

    def _lengths(self, y):
        """Arm lengths between neighbours along x (2,) of a state's positions (paper's chain)."""
        order, sign = self._paper[0], self._paper[1]
        return np.diff(sign * self.model.positions(y)[order, 0])

    def quadratures(self, t, u, du):
        y, m = self._states(u), len(t)
        q = len(self.quadrature_names)
        rates, potentials = np.zeros((q, m)), np.zeros((q, m))
        for k, tk in enumerate(t):
            rates[0, k] = self.model.power(float(tk), y[:, k])
            if self._paper is not None:
                _, _, a, c0 = self._paper
                L, dL = self._lengths(y[:, k]), self._lengths(du[:, k])
                rates[1, k] = (hydro.paper_velocity_coefficients(L[0], L[1], a) - c0) @ dL
                potentials[1, k] = c0 @ L
        return rates, potentials

    def check(self, u):
        y = self._states(u)
        for k in range(u.shape[1]):
            xd = self.model.positions(y[:, k])
            L, _ = self.model.arm_geometry(xd)
            if np.any(~np.isfinite(L)) or np.any(L <= 0):
                raise hydro.HydroError("an arm length is not positive")
            self.model.mobility_matrix(xd)      # raises for spheres that overlap

    def record(self, solution, settings: OrbitSettings) -> Orbit:
        """The :class:`~mjswim.models.orbit.Orbit` of a solution in the swimmer's frame at the
        start of the period (module docstring)."""
        model = self.model
        t = np.linspace(0.0, PERIOD, settings.samples)
        y0 = solution.lab_state(0.0)
        multipliers = np.zeros(0, complex)
        if self.internal_dof and solution.monodromy_matrix is not None:
            W = model.shape_directions(y0)
            multipliers = largest_first(np.linalg.eigvals(W.T @ solution.monodromy_matrix @ W))
        ys = np.array([solution.lab_state(tk) for tk in t])
        # The swimmer's frame: fit the file's configuration onto the first one.
        R0, b0 = kabsch(model.x_file, model.positions(ys[0]))

        def to_frame(xd):
            return model.lab((np.asarray(xd) - b0) @ R0)          # R0^T (x - b0), then to 3D

        def at(tk, yk):
            dy, T, L, _, _ = model.rates(tk, yk)
            v = model.positions(dy[:model.nx])
            return to_frame(model.positions(yk)), model.embed(v @ R0), L, T

        samples = [at(tk, yk) for tk, yk in zip(t, ys)]
        positions, velocities, lengths, tensions = (np.array(s) for s in zip(*samples))
        for yk in ys:
            hydro.mobility_cholesky(model.lab(model.positions(yk)), model.radii, 1.0, model.mobility)
        displacement, rotation = model.period_motion(model.lab(model.positions(ys[0])),
                                                     model.lab(model.positions(ys[-1])))
        collinear_x = model.d == 1 and abs(abs(model.basis[0, 0]) - 1.0) < 1e-12
        xi_paper = dx_paper = None
        if self._paper is not None:
            _, Q = solution.sample(t)
            xi_paper = positions[0, :, 0].mean() + Q[1]
            dx_paper = float(solution.drift[1])
        spec = model.spec
        return Orbit(model="beads", spec=spec, eps=model.eps if spec.muscles else None,
                     mobility=model.mobility, params=None, forcing=None, t=t, positions=positions,
                     velocities=velocities, lengths=lengths, tensions=tensions,
                     displacement=displacement, rotation=rotation,
                     delta_x=float(displacement[0]) if collinear_x else None,
                     delta_x_paper=dx_paper, work=float(solution.drift[0]),
                     floquet_multipliers=multipliers, periodic=bool(self.internal_dof),
                     internal_dof=self.internal_dof, dimension=model.d, solver=solution.solver,
                     settings=settings, solution=solution, xi_paper=xi_paper,
                     _dense=lambda tq: tuple(np.array(v) for v in zip(
                         *(at(tk, solution.lab_state(tk)) for tk in tq))))


def periodic_orbit(spec: SwimmerSpec, eps: float | None = None, mobility: str | None = None, *,
                   settings: OrbitSettings | None = None, guess=None) -> Orbit:
    """The steady periodic orbit (or the one period) of a bead swimmer:
    :func:`mjswim.models.orbit.periodic_orbit` on its :class:`BeadField`.

    ``eps`` scales every muscle's forcing (needed where there are muscles); ``mobility`` None:
    the file's.  ``settings``: :class:`~mjswim.settings.OrbitSettings` (the solver, its
    tolerances, Newton iterations and number of samples); ``guess``: a neighbouring orbit, or a
    start in the model's subspace coordinates (default: the file's configuration, muscles at
    zero tension).
    """
    return orbits.periodic_orbit(BeadField(BeadModel(spec, eps, mobility)), settings, guess=guess)


@dataclass(frozen=True)
class BeadTrajectory:
    """A run from the file's configuration (lab frame): ``t`` (S,), ``positions`` (S, N, 3),
    ``tensions`` (S, n_arms), and per period the centroid ``displacements`` (periods, 3)."""

    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    displacements: np.ndarray
    rhs_evaluations: int


def integrate(spec: SwimmerSpec, eps: float | None = None, mobility: str | None = None, *,
              periods: int = 1, samples_per_period: int = 200,
              settings: OrbitSettings | None = None) -> BeadTrajectory:
    """Integrate from the file's configuration (muscles at zero tension) for ``periods`` periods,
    by LSODA at the tolerances of the shooting solver's final period (``settings.final_rtol``,
    ``final_atol``)."""
    from scipy.integrate import solve_ivp

    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise ParameterError(f"periods={periods!r} must be a positive integer")
    settings = OrbitSettings() if settings is None else settings
    model = BeadModel(spec, eps, mobility)
    n_t = int(periods) * samples_per_period + 1
    t = np.linspace(0.0, periods * PERIOD, n_t)
    sol = solve_ivp(model.rhs, (0.0, t[-1]), model.start(), method=shooting.METHOD, t_eval=t,
                    rtol=settings.final_rtol, atol=settings.final_atol)
    if not sol.success:
        raise OrbitError(f"integration failed: {sol.message}")
    positions = np.array([model.lab(model.positions(y)) for y in sol.y.T])
    tensions = np.array([model.solve(tk, y)[0] for tk, y in zip(sol.t, sol.y.T)])
    c = positions.mean(axis=1)[::samples_per_period]
    return BeadTrajectory(t=sol.t, positions=positions, tensions=tensions,
                          displacements=np.diff(c, axis=0), rhs_evaluations=sol.nfev)


__all__ = ["BeadModel", "BeadField", "BeadTrajectory", "periodic_orbit", "integrate", "kabsch", "KAPPA",
           "rigid_generators"]

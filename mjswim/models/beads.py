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
finite differences of the vector field) are separate methods, so that any periodic-orbit solver
of the form "f(t, y), Jacobian, quadratures, period 2 pi" can use them.

The field is equivariant under the rigid motions of the subspace (the mobility and the arm forces
turn and move with the spheres; tensions and lengths do not change), so the steady motion is a
*relative* periodic orbit: the shape comes back after a period, the positions up to a rigid
motion.  :func:`periodic_orbit` finds it with one of two solvers (``OrbitSettings.solver``):

* ``"collocation"`` (default): Fourier collocation of the co-moving state ``w(t)`` and a
  constant rigid velocity ``xi`` (translations, and rotations about the subspace's origin),
  ``y(t) = exp(t xi) . w(t)`` (:mod:`mjswim.models.collocation` with this model's
  :func:`rigid_generators` as the field's symmetry): no time stepping, so its cost does not grow
  with the stiffness of springs or muscles;
* ``"shooting"``: Newton's method on the period map with the variational equations (LSODA),
  the rigid-motion gauge handled explicitly (the unknowns are the start ``y`` and the rigid
  motion ``g`` that maps the end of the period back onto the start; ``g . Phi(y) = y`` is
  bordered by the condition that the correction is orthogonal to the rigid motions of the
  start): the independent check.

The Floquet multipliers are those of the shape dynamics: the (co-moving) monodromy restricted to
the directions that keep the prescribed lengths and are orthogonal to rigid motions (so without
the trivial multipliers 1 of rigid motions, nor the ``exp(-2 pi kappa)`` of the off-stroke
directions).  Where nothing but prescribed arms moves the shape there are none, and the period
is that from the file's configuration (every period is the same up to a rigid motion).

Outputs (:class:`BeadOrbit`) are in the swimmer's frame at the start of the period: the frame in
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
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import null_space
from scipy.spatial.transform import Rotation

from .. import hydro
from ..errors import OrbitError, ParameterError
from ..metrics import efficiency, work_per_distance
from ..settings import PERIOD, OrbitSettings
from ..swimmers import SwimmerSpec

#: Rate at which a prescribed arm's length error decays (see the module docstring).
KAPPA = 1.0
# LSODA as in reduced.py: stiff at low frequency, non-stiff otherwise.
_METHOD = "LSODA"
_TOL = dict(rtol=1e-11, atol=1e-13)
_TOL_FINAL = dict(rtol=1e-12, atol=1e-14)
# The monodromy only steers Newton and gives the multipliers: a looser tolerance is enough
# (multipliers to ~1e-7) and keeps the n^2 variational equations cheap.
_TOL_VARIATIONAL = dict(rtol=1e-8, atol=1e-10)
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

    def augmented(self, t: float, z: np.ndarray) -> np.ndarray:
        """State, work and the variational equation Phi' = J Phi, flattened."""
        n = self.n
        y = z[:n]
        dy, *_, power = self.rates(t, y)
        Phi = z[n + 1:].reshape(n, n)
        return np.concatenate([dy, [power], (self.jacobian(t, y) @ Phi).ravel()])

    def with_work(self, t: float, z: np.ndarray) -> np.ndarray:
        dy, *_, power = self.rates(t, z[:self.n])
        return np.concatenate([dy, [power]])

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

    def align(self, y_end, y_start):
        """(R, b, aligned y_end): y_end's configuration moved by the best rigid fit onto y_start's."""
        R, b = kabsch(self.positions(y_end), self.positions(y_start))
        out = np.array(y_end, float)
        out[:self.nx] = (self.positions(y_end) @ R.T + b).ravel()
        return R, b, out


# -- results -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BeadOrbit:
    """One period of a bead swimmer (the steady orbit where it has internal states).

    ``t`` (S,) rescaled times over one period; ``positions`` (S, N, 3), ``velocities`` (S, N, 3)
    in the swimmer's frame at the start of the period (module docstring); ``lengths``,
    ``tensions`` (S, n_arms) (tension positive when the arm pulls its spheres together, in
    mu omega l^2).  ``displacement`` (3,) and ``rotation`` (3,, a rotation vector in radians)
    over the period in that frame; ``delta_x`` = ``displacement[0]`` where the swimmer is
    collinear along x, else None; ``work`` W of the active elements per period (mu omega l^3);
    ``zeta = W / |displacement|``; ``eta`` Lighthill's efficiency ``3 sum(a_i) |displacement|^2 / W``
    (the reduced model's 9 alpha delta_x^2 / W for three spheres).  ``floquet_multipliers``: of
    the shape dynamics (empty where nothing but prescribed arms move the shape, ``periodic`` is
    then False and the period is the first one from the file's configuration).
    ``y0``: the state at t* = 0 in the model's subspace coordinates (:class:`BeadModel`).
    """

    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    velocities: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    displacement: np.ndarray
    rotation: np.ndarray
    delta_x: float | None
    work: float
    zeta: float
    eta: float
    floquet_multipliers: np.ndarray
    periodic: bool
    internal_dof: int
    dimension: int
    newton_iterations: int
    residual: float
    rhs_evaluations: int
    y0: np.ndarray = field(repr=False)
    spec: SwimmerSpec = field(repr=False)
    eps: float
    mobility: str
    _state: Callable = field(repr=False, compare=False)

    def state_at(self, t) -> np.ndarray:
        """(N, 3) positions at rescaled time t in [0, 2 pi], same frame as ``positions``."""
        return self._state(float(t))

    @property
    def stable(self) -> bool:
        """All shape multipliers inside the unit circle (True where there are none)."""
        m = self.floquet_multipliers
        return bool(len(m) == 0 or np.max(np.abs(m)) < 1.0)

    def as_dict(self) -> dict:
        """The JSON output: the swimmer, the settings and the per-period numbers."""
        return {"swimmer": self.spec.as_dict(), "name": self.spec.name, "eps": self.eps,
                "mobility": self.mobility,
                "displacement": [float(v) for v in self.displacement],
                "rotation": [float(v) for v in self.rotation],
                "distance": float(np.linalg.norm(self.displacement)),
                "angle": float(np.linalg.norm(self.rotation)),
                "delta_x": None if self.delta_x is None else float(self.delta_x),
                "work": float(self.work), "zeta": float(self.zeta), "eta": float(self.eta),
                "floquet_multipliers": [[float(m.real), float(m.imag)] for m in self.floquet_multipliers],
                "stable": self.stable, "periodic": self.periodic, "internal_dof": self.internal_dof,
                "dimension": self.dimension, "newton_iterations": self.newton_iterations,
                "residual": float(self.residual), "rhs_evaluations": self.rhs_evaluations,
                "lengths_min": self.lengths.min(axis=0).tolist(),
                "lengths_max": self.lengths.max(axis=0).tolist(),
                "tension_max": np.abs(self.tensions).max(axis=0).tolist()}

    def samples_dict(self) -> dict:
        """The orbit samples as lists (for a MuJoCo comparison, a video or a file)."""
        return {"t": self.t.tolist(), "positions": self.positions.tolist(),
                "velocities": self.velocities.tolist(), "lengths": self.lengths.tolist(),
                "tensions": self.tensions.tolist()}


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


def collocation_field(model: BeadModel):
    """The model as a :class:`mjswim.models.collocation.PeriodicField` with its rigid motions as
    the symmetry and W as the one quadrature (the power is invariant under rigid motions)."""
    from .collocation import Pointwise

    shortest = min(float(min(arm.rest for arm in model.spec.arms)), 1.0)
    limit = np.full(model.n, math.inf)
    limit[:model.nx] = 0.25 * shortest      # as the shooting solver: a quarter of the shortest arm

    def check(y):
        L, _ = model.arm_geometry(model.positions(y))
        if np.any(~np.isfinite(L)) or np.any(L <= 0):
            raise hydro.HydroError("an arm length is not positive")
        model.mobility_matrix(model.positions(y))      # raises for spheres that overlap

    return Pointwise(model.rhs, model.jacobian, model.start(),
                     quadratures=lambda t, y, dy: (np.array([model.power(t, y)]), np.zeros(1)),
                     quadrature_names=("work",), check=check, max_step=limit,
                     symmetry=rigid_generators(model))


def _period_map(model: BeadModel, y0: np.ndarray, monodromy: bool):
    """(y(2 pi), monodromy or None, rhs evaluations) from y(0) = y0."""
    n = model.n
    if monodromy:
        z0 = np.concatenate([y0, [0.0], np.eye(n).ravel()])
        sol = solve_ivp(model.augmented, (0.0, PERIOD), z0, method=_METHOD, **_TOL_VARIATIONAL)
        evaluations = sol.nfev * (2 * n + 1)
    else:
        sol = solve_ivp(model.with_work, (0.0, PERIOD), np.concatenate([y0, [0.0]]),
                        method=_METHOD, **_TOL)
        evaluations = sol.nfev
    if not sol.success:
        raise OrbitError(f"integration over one period failed: {sol.message}")
    z = sol.y[:, -1]
    if not np.all(np.isfinite(z)):
        raise OrbitError("the integration diverged (non-finite state)")
    return z[:n], (z[n + 1:].reshape(n, n) if monodromy else None), evaluations


def _rotate_states(model: BeadModel, R: np.ndarray) -> np.ndarray:
    """The linear map of a rigid rotation R on the state (positions rotated, tensions kept)."""
    G = np.eye(model.n)
    G[:model.nx, :model.nx] = np.kron(np.eye(model.N), R)
    return G


def _newton(model: BeadModel, y: np.ndarray, settings: OrbitSettings):
    """Newton on ``g . Phi(y) = y`` with the gauge bordered; returns (y, monodromy, g's R,
    iterations, residual, rhs evaluations).

    The monodromy is kept from one iteration to the next while the residual falls at least
    tenfold per iteration (a chord step costs one period instead of n^2 variational equations),
    and recomputed at the converged start unless it was taken within 1e-6 of it.
    """
    nfev, residual, previous = 0, math.inf, math.inf
    Phi, at = None, None
    shortest = min(float(min(arm.rest for arm in model.spec.arms)), 1.0)
    for iteration in range(1, settings.max_iter + 1):
        yT, _, nf = _period_map(model, y, False)
        nfev += nf
        R, _, gyT = model.align(yT, y)
        F = gyT - y
        residual = float(np.max(np.abs(F)))
        if residual < settings.tol:
            if Phi is None or float(np.max(np.abs(y - at))) > 1e-6:
                _, Phi, nf = _period_map(model, y, True)
                nfev += nf
            return y, Phi, R, iteration, residual, nfev
        if Phi is None or residual > 0.1 * previous:
            _, Phi, nf = _period_map(model, y, True)
            nfev += nf
            at = y.copy()
        previous = residual
        T0 = model.rigid_tangents(y)
        Tg = model.rigid_tangents(gyT)
        p = T0.shape[1]
        A = np.zeros((model.n + p, model.n + p))
        A[:model.n, :model.n] = _rotate_states(model, R) @ Phi - np.eye(model.n)
        A[:model.n, model.n:] = Tg
        A[model.n:, :model.n] = T0.T
        rhs = np.concatenate([-F, np.zeros(p)])
        try:
            step = np.linalg.solve(A, rhs)[:model.n]
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(A, rhs, rcond=None)[0][:model.n]
        # Damped Newton: never move a sphere by more than a quarter of the shortest arm.
        big = float(np.max(np.abs(step[:model.nx]))) if model.nx else 0.0
        y = y + min(1.0, 0.25 * shortest / max(big, 1e-300)) * step
    raise OrbitError(f"Newton on the period map did not converge in {settings.max_iter} iterations "
                     f"(residual {residual:.3g}): the orbit may not exist or be unstable, or the "
                     "arms may leave a shape mode free (a multiplier near 1); try a smaller "
                     "amplitude or add arms")


def _by_collocation(model: BeadModel, y: np.ndarray, settings: OrbitSettings, internal: int):
    """The relative periodic orbit by Fourier collocation from the constant start ``y``:
    (y(0), y(t) as a function, W, co-moving monodromy (None without internal states: no
    multipliers to give), Newton iterations, last correction, right-hand-side evaluations,
    those of the finite-difference Jacobians included)."""
    from .collocation import solve

    sol = solve(collocation_field(model), settings, guess=y, floquet=bool(internal))
    nfev = sol.rhs_evaluations + 2 * model.n * sol.jacobian_evaluations
    return (sol.lab_state(0.0), sol.lab_state, float(sol.drift[0]), sol.monodromy_matrix,
            sol.newton_iterations, sol.residual, nfev)


def _by_shooting(model: BeadModel, y: np.ndarray, settings: OrbitSettings, internal: int):
    """The same by Newton on the period map (where there are internal states; else the period
    from ``y``), then one period integrated at a tight tolerance for the samples; the monodromy
    is aligned (followed by the rotation that maps the period's end back onto its start)."""
    aligned, iterations, residual, nfev = None, 0, 0.0, 0
    if internal:
        y, Phi, R, iterations, residual, nfev = _newton(model, y, settings)
        aligned = _rotate_states(model, R) @ Phi
    sol = solve_ivp(model.with_work, (0.0, PERIOD), np.concatenate([y, [0.0]]), method=_METHOD,
                    dense_output=True, **_TOL_FINAL)
    if not sol.success:
        raise OrbitError(f"integration over one period failed: {sol.message}")
    nfev += sol.nfev
    return (y, lambda tq: sol.sol(tq)[:model.n], float(sol.y[model.n, -1]), aligned, iterations,
            residual, nfev)


def periodic_orbit(spec: SwimmerSpec, eps: float | None = None, mobility: str | None = None, *,
                   settings: OrbitSettings | None = None, y0: np.ndarray | None = None) -> BeadOrbit:
    """The steady periodic orbit (or the one period) of a bead swimmer; see :class:`BeadOrbit`.

    ``mobility`` None: the file's.  ``settings``: the solver (module docstring), its tolerance
    (collocation: the last Newton correction; shooting: the aligned period-map residual, both in
    max norm), Newton iterations and number of samples (:class:`~mjswim.settings.OrbitSettings`).
    ``y0``: a start in the model's subspace coordinates (default: the file's configuration,
    muscles at zero tension).
    """
    settings = OrbitSettings() if settings is None else settings
    model = BeadModel(spec, eps, mobility)
    y = model.start() if y0 is None else np.asarray(y0, float).copy()
    internal = model.shape_directions(model.start()).shape[1]
    t = np.linspace(0.0, PERIOD, settings.samples)
    solver = _by_collocation if settings.solver == "collocation" else _by_shooting
    y, lab_state, work, Phi, iterations, residual, nfev = solver(model, y, settings, internal)
    if internal:
        W = model.shape_directions(y)
        multipliers = np.linalg.eigvals(W.T @ Phi @ W)
    else:
        multipliers = np.zeros(0, complex)
    ys = np.array([lab_state(tk) for tk in t])
    # The swimmer's frame: fit the file's configuration onto the first one.
    R0, b0 = kabsch(model.x_file, model.positions(ys[0]))

    def to_frame(xd):
        return model.lab((np.asarray(xd) - b0) @ R0)          # R0^T (x - b0), then to 3D

    positions = np.array([to_frame(model.positions(yk)) for yk in ys])
    velocities, lengths, tensions = [], [], []
    for tk, yk in zip(t, ys):
        dy, T, L, _, _ = model.rates(tk, yk)
        v = model.positions(dy[:model.nx])
        velocities.append(model.embed(v @ R0))
        lengths.append(L)
        tensions.append(T)
    for yk in ys:
        hydro.mobility_cholesky(model.lab(model.positions(yk)), model.radii, 1.0, model.mobility)
    displacement, rotation = model.period_motion(model.lab(model.positions(ys[0])),
                                                 model.lab(model.positions(ys[-1])))
    collinear_x = model.d == 1 and abs(abs(model.basis[0, 0]) - 1.0) < 1e-12
    distance = float(np.linalg.norm(displacement))
    # Lighthill's efficiency of N spheres: 3 sum(a_i) |d|^2 / W, i.e. metrics.efficiency with
    # the mean radius over three (three spheres of radius alpha: 9 alpha delta_x^2 / W).
    eta = efficiency(float(np.sum(model.radii)) / 3.0, distance, work)

    def state(tq):
        return to_frame(model.positions(lab_state(tq)))

    return BeadOrbit(
        t=t, positions=positions, velocities=np.array(velocities), lengths=np.array(lengths),
        tensions=np.array(tensions), displacement=displacement, rotation=rotation,
        delta_x=float(displacement[0]) if collinear_x else None, work=work,
        zeta=work_per_distance(work, distance), eta=eta,
        floquet_multipliers=multipliers, periodic=bool(internal), internal_dof=int(internal),
        dimension=model.d, newton_iterations=iterations, residual=residual, rhs_evaluations=nfev,
        y0=y, spec=model.spec, eps=model.eps, mobility=model.mobility, _state=state)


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
              periods: int = 1, samples_per_period: int = 200) -> BeadTrajectory:
    """Integrate from the file's configuration (muscles at zero tension) for ``periods`` periods."""
    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise ParameterError(f"periods={periods!r} must be a positive integer")
    model = BeadModel(spec, eps, mobility)
    n_t = int(periods) * samples_per_period + 1
    t = np.linspace(0.0, periods * PERIOD, n_t)
    sol = solve_ivp(model.rhs, (0.0, t[-1]), model.start(), method=_METHOD, t_eval=t, **_TOL_FINAL)
    if not sol.success:
        raise OrbitError(f"integration failed: {sol.message}")
    positions = np.array([model.lab(model.positions(y)) for y in sol.y.T])
    tensions = np.array([model.solve(tk, y)[0] for tk, y in zip(sol.t, sol.y.T)])
    c = positions.mean(axis=1)[::samples_per_period]
    return BeadTrajectory(t=sol.t, positions=positions, tensions=tensions,
                          displacements=np.diff(c, axis=0), rhs_evaluations=sol.nfev)


__all__ = ["BeadModel", "BeadOrbit", "BeadTrajectory", "periodic_orbit", "integrate", "kabsch", "KAPPA",
           "rigid_generators", "collocation_field"]

"""The general overdamped bead model: N spheres, any graph of prescribed, spring and muscle arms,
bending springs, in free space or above a plane wall.

Sphere velocities are the full mobility (:func:`mjswim.hydro.mobility_3n`, the one force law)
times the forces on the spheres, ``v = M(x) (B(x) T + F_b(x))``: arm k joining spheres i and j
with unit vector ``e_k = (x_j - x_i) / L_k`` pulls sphere i by ``+T_k e_k`` and sphere j by
``-T_k e_k`` (``B`` holds those directions), and the bends (:class:`~mjswim.swimmers.BendSpec`)
add their forces ``F_b``.  The arm lengths change as ``L' = -B^T v = G T - a`` with
``G = -B^T M B`` (for three spheres on a line the reduced model's
:func:`mjswim.hydro.arm_mobility`) and ``a = B^T M F_b``.  The tensions ``T`` solve one linear
system per evaluation:

* prescribed arm p: ``L_p' = L_p'(t*) - kappa (L_p - L_p(t*))`` (the prescribed rate; the
  ``kappa`` term, zero on the stroke, pulls a start that is off the stroke back onto it at rate
  kappa, so that Newton's method below sees no neutral directions);
* spring arm s: ``T_s - damping L_s' = stiffness (L_s - rest)``;
* muscle arm m: ``T_m = tau_m``, a state, with the paper's ``tau' = -(Js + Jp) tau +
  Js eps sigma~ + Jp K (L - rest) + K L'`` (eqs. ODEsystem4-5; reduced.py's ``ReducedModel.rates``
  in the arm's own direction).  The muscle's state is its tension tau, as in the reduced model.

The bends' forces thus enter the arms' equations too (through ``a``: a prescribed arm's rate
and a spring's length are those of the total velocities).

State ``y = (x, tau of the muscle arms)``: the sphere positions in the affine subspace the file's
configuration spans (a line, a plane or space; in free space the dynamics never leaves it, since
every force lies in it and the mobility maps such forces to velocities in it), flattened, then
the muscle tensions.  Above a wall (``rpy-wall``, ``oseen-wall``) the wall breaks that symmetry
(a force parallel to the wall moves the fluid towards or away from it), so the state is always
the full 3D positions, in the lab's axes.  The work W of the active elements is a quadrature:
prescribed arms deliver ``-T_p L_p'``, muscles ``eps sigma~ (tau'/K - L')`` (reduced.py's eq.
power).

The vector field and its analytic Jacobian are :mod:`mjswim.models.bead_jacobian`'s
:func:`~mjswim.models.bead_jacobian.evaluate`, vectorised over time points (each point's
mobility built once for the rates, the Jacobian and the power); :class:`BeadModel` holds the
swimmer and its coordinates, :class:`BeadField` is the model as a
:class:`~mjswim.models.periodic.PeriodicField`, which both orbit solvers take.

The field is equivariant under the rigid motions of the subspace (the mobility and the arm forces
turn and move with the spheres; tensions and lengths do not change), or above a wall under those
the wall keeps (translations along x and y, rotations about z), so the steady motion is a
*relative* periodic orbit: the shape comes back after a period, the positions up to such a
motion.  :func:`periodic_orbit` finds it (:func:`mjswim.models.orbit.periodic_orbit`) with the
field's :func:`rigid_generators` as its symmetry: a co-moving state ``w(t)`` and a constant
rigid velocity ``xi``, ``y(t) = exp(t xi) . w(t)``, by Fourier collocation (the default: no time
stepping, so its cost does not grow with the stiffness of springs or muscles) or by shooting
(Newton on the co-moving period map; the independent check).  Above a wall such an orbit
exists only where the swimmer's height (and tilt) come back after a period; most swimmers drift
towards or away from the wall (:func:`mjswim.models.trajectory.trajectory` follows them,
:func:`mjswim.models.trajectory.classify_wall_state` names the outcome).

Refused before Newton starts, each with a one-line reason: a file with several swimmers (groups
of spheres that no chain of arms joins: they move each with its own rigid motion, so there is no
periodic orbit of one rigid body: ``mjswim trajectory`` follows them), and a swimmer whose arms
leave a shape mode free (:meth:`BeadModel.free_shape_mode`: the rigidity matrix of the arms and
bends has rank below ``d N`` less the rigid motions, so that nothing restores that shape and
Newton would wander).

The Floquet multipliers are those of the shape dynamics: the (co-moving) monodromy restricted to
the directions that keep the prescribed lengths and are orthogonal to the symmetry's motions (so
without the trivial multipliers 1 of rigid motions, nor the ``exp(-2 pi kappa)`` of the
off-stroke directions; above a wall the height and tilt are among them).  Where nothing but
prescribed arms moves the shape there are none, and the period is that from the file's
configuration (every period is the same up to a rigid motion).

Outputs (:class:`~mjswim.models.orbit.Orbit`) are in the swimmer's frame at the start of the
period: the frame in which the period's first configuration, moved by the rigid motion that best
fits it (least squares over the sphere centres) to the file's configuration, *is* that fit
(above a wall the fit is among the wall's motions, so that heights stay the lab's).  Concretely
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

import numpy as np
from scipy.linalg import expm, null_space
from scipy.spatial.transform import Rotation

from .. import hydro
from ..errors import OrbitError, ParameterError
from ..settings import PAPER_FORMULA_MOBILITIES, PERIOD, WALL_MOBILITIES, OrbitSettings
from ..swimmers import (BendSpec, PrescribedArm, SphereSpec, SpringArm, SwimmerSpec,
                        collinear_positions)
from . import bead_jacobian, bead_rigidity
from . import orbit as orbits
from .orbit import Orbit
from .periodic import Unreachable, largest_first

#: Rate at which a prescribed arm's length error decays (see the module docstring).
KAPPA = 1.0
#: Above a wall, how far (as a fraction of the file's centroid height) Newton's iterates may move
#: the swimmer's height before the orbit is given up as not near the file's configuration.
WALL_EXCURSION = 0.5
#: Mobilities that are positive definite for every configuration of separated spheres (above
#: the wall for rpy-wall; hydro's docstring), so that a record needs no Cholesky check.
_DEFINITE = ("rpy", "rpy-wall", "stokes")


def kabsch(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The proper rigid motion ``(R, b)`` minimising ``sum |R p_i + b - q_i|^2`` (rows of P, Q
    in d dimensions; for d = 1, R = [[1]]).  Points on one line in 3D leave the turn about that
    line free (every such turn fits equally well): the fit is then the least rotation, the one
    that turns P's line onto Q's about their common normal, so that a collinear swimmer above a
    wall is not reported as spinning about its own axis."""
    pc, qc = P.mean(axis=0), Q.mean(axis=0)
    H = (P - pc).T @ (Q - qc)
    U, s, Vt = np.linalg.svd(H)
    if len(pc) == 3 and s[1] <= 1e-9 * max(float(s[0]), 1e-300):
        R = _least_rotation(U[:, 0], Vt[0])
        return R, qc - R @ pc
    D = np.eye(len(pc))
    D[-1, -1] = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ D @ U.T
    return R, qc - R @ pc


def _least_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation by the least angle that turns unit vector ``a`` onto ``b`` (Rodrigues)."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -1.0 + 1e-12:            # opposite: half a turn about any normal of a
        n = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        n /= np.linalg.norm(n)
        return 2.0 * np.outer(n, n) - np.eye(3)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def wall_kabsch(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`kabsch` among the motions a wall at z = 0 keeps (a rotation about z and a
    translation along x and y) for rows of P, Q in 3D."""
    R2, b2 = kabsch(P[:, :2], Q[:, :2])
    R = np.eye(3)
    R[:2, :2] = R2
    return R, np.array([b2[0], b2[1], 0.0])


def _subspace(x: np.ndarray) -> np.ndarray:
    """Orthonormal basis (3, d) of the directions the centred configuration spans."""
    X = x - x.mean(axis=0)
    _, s, Vt = np.linalg.svd(X)
    scale = max(float(s[0]), 1e-300)
    d = max(1, int(np.sum(s > 1e-9 * scale)))
    return Vt[:d].T.copy()


def chain_spec(N: int, *, rest: float = 0.5, radius: float = 0.05, amplitude: float = 0.05,
               stiffness: float = 5.0, wave: float = math.pi / 2, mobility: str = "oseen",
               bend: float | None = None) -> SwimmerSpec:
    """A straight chain of ``N`` spheres on the x axis, sphere k joined to k + 1 by arm k:
    prescribed arms (even k, ``rest + amplitude cos(t* + phase)``, the m-th prescribed arm's
    phase ``m wave``: a travelling wave) alternating with springs of ``stiffness`` (odd k), all
    of rest length ``rest``, spheres of ``radius``; ``bend``: a bending spring of that stiffness
    at every inner sphere (None: none).  The scaling benchmark's swimmer
    (``compare/bench_beads.py``): N = 3 is a prescribed arm behind a passive one."""
    if isinstance(N, bool) or int(N) != N or N < 2:
        raise ParameterError(f"N={N!r}: a chain needs an integer number of spheres >= 2")
    N = int(N)
    arms = [PrescribedArm((k, k + 1), rest, amplitude, (k // 2) * wave) if k % 2 == 0
            else SpringArm((k, k + 1), rest, stiffness) for k in range(N - 1)]
    lengths = [float(a.length(0.0)) if a.kind == "prescribed" else a.rest for a in arms]
    spheres = tuple(SphereSpec(radius, p) for p in collinear_positions(lengths))
    bends = () if bend is None else tuple(BendSpec((k - 1, k, k + 1), bend) for k in range(1, N - 1))
    return SwimmerSpec(spheres, tuple(arms), mobility, f"a chain of {N} spheres", f"chain{N}", bends)


class BeadModel:
    """Vector field of a bead swimmer for one forcing amplitude ``eps`` and mobility model (the
    module docstring; the evaluation is :mod:`mjswim.models.bead_jacobian`'s)."""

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
        self.wall = spec.mobility in WALL_MOBILITIES
        x0 = spec.positions
        if self.wall:
            hydro.check_spheres(x0, spec.radii, spec.mobility)       # one line: the sphere, "wall"
        self.origin = x0.mean(axis=0)
        self.basis = np.eye(3) if self.wall else _subspace(x0)      # (3, d)
        self.identity_basis = bool(np.array_equal(self.basis, np.eye(3)))
        self.d = self.basis.shape[1]
        self.N = len(x0)
        self.radii = spec.radii
        arms = spec.arms
        self.pairs = np.array([arm.spheres for arm in arms], int)
        self.n_arms = len(arms)
        self.muscles = spec.muscles
        self.prescribed = spec.prescribed
        self.springs = tuple(k for k, arm in enumerate(arms) if arm.kind == "spring")
        self.nx = self.N * self.d
        self.n = self.nx + len(self.muscles)
        self.x_file = (x0 - self.origin) @ self.basis    # (N, d), centroid 0
        self.iu = np.triu_indices(self.N, 1)
        self.contact = self.radii[self.iu[0]] + self.radii[self.iu[1]]
        # the arms' parameters as arrays, by kind (bead_jacobian.evaluate reads them)
        self.prescribed_idx = np.array(self.prescribed, int)
        self.spring_idx = np.array(self.springs, int)
        self.muscle_idx = np.array(self.muscles, int)
        pres = [arms[k] for k in self.prescribed]
        self.pres_rest = np.array([a.rest for a in pres])
        self.pres_amp = np.array([a.amplitude for a in pres])
        self.pres_phase = np.array([a.phase for a in pres])
        spr = [arms[k] for k in self.springs]
        self.spring_rest = np.array([a.rest for a in spr])
        self.spring_stiffness = np.array([a.stiffness for a in spr])
        self.spring_damping = np.array([a.damping for a in spr])
        mus = [arms[k] for k in self.muscles]
        self.mus_Js, self.mus_Jp, self.mus_K = (np.array([getattr(a, key) for a in mus])
                                                for key in ("Js", "Jp", "K"))
        self.mus_rest = np.array([a.rest for a in mus])
        self.bend_spheres = np.array([b.spheres for b in spec.bends], int).reshape(-1, 3)
        self.bend_stiffness = np.array([b.stiffness for b in spec.bends])
        # bead_jacobian.bend_forces: row i sums the bends' forces on sphere i (their spheres in
        # the order bend 0's three, bend 1's, ...)
        self.bend_scatter = np.zeros((self.N, 3 * len(spec.bends)))
        self.bend_scatter[self.bend_spheres.ravel(), np.arange(self.bend_spheres.size)] = 1.0
        self._cache = None

    # -- coordinates ---------------------------------------------------------------------------
    def start(self) -> np.ndarray:
        """The file's configuration with every muscle at zero tension."""
        return np.concatenate([self.x_file.ravel(), np.zeros(len(self.muscles))])

    def state_of(self, positions, muscle_tensions=None) -> np.ndarray:
        """The state of lab positions (N, 3) (which must lie in the model's subspace) and muscle
        tensions (default zero)."""
        x = np.asarray(positions, float)
        if x.shape != (self.N, 3):
            raise ParameterError(f"positions: must be an ({self.N}, 3) array, got shape {x.shape}")
        xd = (x - self.origin) @ self.basis
        off = float(np.max(np.abs(self.lab(xd) - x)))
        if off > 1e-9 * (1.0 + float(np.max(np.abs(x)))):
            raise ParameterError(f"positions: {off:.3g} off the {self.d}D subspace of the file's "
                                 "configuration (in free space the swimmer never leaves it)")
        tau = (np.zeros(len(self.muscles)) if muscle_tensions is None
               else np.asarray(muscle_tensions, float))
        if tau.shape != (len(self.muscles),):
            raise ParameterError(f"muscle tensions: must be {len(self.muscles)} numbers, got shape "
                                 f"{tau.shape}")
        return np.concatenate([xd.ravel(), tau])

    def positions(self, y) -> np.ndarray:
        """(N, d) sphere positions in the subspace coordinates."""
        return np.asarray(y[:self.nx]).reshape(self.N, self.d)

    def lab(self, xd) -> np.ndarray:
        """(..., N, 3) positions of subspace coordinates (..., N, d)."""
        return self.origin + np.asarray(xd) @ self.basis.T

    def embed(self, vd) -> np.ndarray:
        """(..., 3) vectors of subspace vectors (..., d) (no origin)."""
        return np.asarray(vd) @ self.basis.T

    def rotation_3d(self, R: np.ndarray) -> np.ndarray:
        """The 3D rotation that acts as ``R`` (d x d) in the subspace and fixes its complement."""
        B = self.basis
        return B @ R @ B.T + (np.eye(3) - B @ B.T)

    def frame_fit(self, P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The best fit of subspace points P onto Q among the motions of the field's symmetry
        (:func:`wall_kabsch` above a wall, else :func:`kabsch`)."""
        return wall_kabsch(P, Q) if self.wall else kabsch(P, Q)

    # -- the field -----------------------------------------------------------------------------
    def sigma(self, t) -> np.ndarray:
        """Active tensions eps sigma~(t*) of the muscle arms, (m, muscles) for times t (m,)."""
        t = np.atleast_1d(np.asarray(t, float))
        arms = self.spec.arms
        out = np.zeros((len(t), len(self.muscles)))
        for col, k in enumerate(self.muscles):
            for j, a, b in arms[k].forcing:
                out[:, col] += a * np.sin(j * t) + b * np.cos(j * t)
        return self.eps * out

    def evaluate(self, t, Y, jacobian: bool = False) -> bead_jacobian.Evaluation:
        """:func:`mjswim.models.bead_jacobian.evaluate` at times ``t`` (m,) and states ``Y``
        (n, m); the last evaluation is kept, so that the rates, the Jacobian and the quadratures
        of the same points share one mobility per point."""
        t = np.atleast_1d(np.asarray(t, float))
        Y = np.asarray(Y, float).reshape(self.n, len(t))
        key = (t.tobytes(), Y.tobytes())
        if self._cache is not None and self._cache[0] == key:
            if self._cache[1].J is not None or not jacobian:
                return self._cache[1]
        out = bead_jacobian.evaluate(self, t, Y, jacobian)
        self._cache = (key, out)
        return out

    def rates(self, t: float, y: np.ndarray):
        """(y', T, L, L', power) at one point: the vector field and the pieces the outputs need."""
        ev = self.evaluate(t, y)
        return ev.dy[:, 0], ev.T[0], ev.L[0], ev.dL[0], float(ev.power[0])

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt* (the vector field f(t, y))."""
        return self.evaluate(t, y).dy[:, 0]

    def power(self, t: float, y: np.ndarray) -> float:
        """Power of the active elements (prescribed arms and muscles' contractile elements)."""
        return float(self.evaluate(t, y).power[0])

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """d(rhs)/dy, analytic (:mod:`mjswim.models.bead_jacobian`)."""
        return self.evaluate(t, y, jacobian=True).J[0]

    # -- geometry ------------------------------------------------------------------------------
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

    def heights(self, xd) -> np.ndarray:
        """Heights (..., N) above the wall z = 0 of subspace coordinates (..., N, d)."""
        return self.lab(xd)[..., 2]

    # -- gauge -----------------------------------------------------------------------------------
    def rigid_tangents(self, y) -> np.ndarray:
        """Orthonormal basis (n, p) of the symmetry's infinitesimal motions at the configuration
        of y (the span of :func:`rigid_generators` at y: translations, and rotations where they
        move the configuration)."""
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
        orthogonal to the symmetry's motions: the internal degrees of freedom (may be empty;
        above a wall the height and tilt are among them)."""
        rows = [self.constraint_rows(y), self.rigid_tangents(y).T]
        return null_space(np.vstack(rows), rcond=1e-10)

    def free_shape_mode(self, y=None) -> str | None:
        """None where every shape mode of the configuration of ``y`` (default: the file's) is
        held by an arm or a bend, else the one-line reason why there is no periodic orbit
        (:func:`mjswim.models.bead_rigidity.free_shape_mode`)."""
        return bead_rigidity.free_shape_mode(self, y)

    # -- the period's motion -----------------------------------------------------------------------
    def period_motion(self, first, last) -> tuple[np.ndarray, np.ndarray]:
        """``(displacement, rotation)`` from the configuration ``first`` to ``last`` ((N, 3) lab
        positions), in the swimmer's frame at ``first`` (the module docstring): the centroid's
        displacement and the rotation vector of the best rigid fit of ``first`` onto ``last``."""
        xf = (np.asarray(first, float) - self.origin) @ self.basis
        xl = (np.asarray(last, float) - self.origin) @ self.basis
        R0, b0 = self.frame_fit(self.x_file, xf)
        f, g = (xf - b0) @ R0, (xl - b0) @ R0
        R, _ = kabsch(f, g)
        return (self.embed(g.mean(axis=0) - f.mean(axis=0)),
                Rotation.from_matrix(self.rotation_3d(R)).as_rotvec())


def _motions(model: BeadModel) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The symmetry's translations (subspace vectors) and rotation generators (d x d skew
    matrices, about the subspace's origin): in free space every rigid motion of the subspace
    (one rotation in a plane, three in space, none on a line); above a wall those it keeps
    (translations along x and y, the rotation about z)."""
    d = model.d
    e = np.eye(d)
    if model.wall:
        return [e[0], e[1]], [np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])]
    spins = ([np.array([[0.0, -1.0], [1.0, 0.0]])] if d == 2 else
             [np.column_stack([np.cross(e[a], e[k]) for k in range(3)]) for a in range(3)] if d == 3
             else [])
    return list(e), spins


def rigid_generators(model: BeadModel) -> tuple[np.ndarray, np.ndarray]:
    """The infinitesimal motions of the field's symmetry acting on the state, ``(L, c)``: motion
    ``j`` moves a state ``y`` by ``L_j y + c_j`` (:func:`_motions`: the translations first, then
    the rotations).  Muscle tensions do not move."""
    n, nx = model.n, model.nx
    moves, spins = _motions(model)
    Ls, cs = [], []
    for move in moves:
        c = np.zeros(n)
        c[:nx] = np.tile(move, model.N)
        Ls.append(np.zeros((n, n)))
        cs.append(c)
    for S in spins:
        L = np.zeros((n, n))
        L[:nx, :nx] = np.kron(np.eye(model.N), S)
        Ls.append(L)
        cs.append(np.zeros(n))
    return np.array(Ls), np.array(cs)


class BeadField:
    """The bead model as a :class:`~mjswim.models.periodic.PeriodicField` (its analytic
    Jacobian, :mod:`mjswim.models.bead_jacobian`), with the symmetry's motions
    (:func:`rigid_generators`) and the quadratures, both invariant under them: ``work`` (W of the
    active elements) and, for three equal spheres on the x axis, ``xi_paper`` (the paper's
    velocity formula, eq. ODEsystem3, in the arm lengths between neighbours along x: rate
    ``(c(L) - c(L_file)) . L'``, potential ``c(L_file) . L``, as the reduced model splits it).
    :meth:`record` makes a solution the swimmer's :class:`~mjswim.models.orbit.Orbit`.

    Refuses (:class:`~mjswim.errors.OrbitError`, one line) a file with several swimmers and a
    swimmer whose arms leave a shape mode free (module docstring)."""

    def __init__(self, model: BeadModel):
        groups = model.spec.groups
        if len(groups) > 1:
            shown = "; ".join(str(list(g)) if len(g) <= 6 else f"[{g[0]}, ..., {g[-1]}]"
                              for g in groups[:4]) + ("; ..." if len(groups) > 4 else "")
            raise OrbitError(f"this file holds {len(groups)} swimmers (spheres {shown}: no chain "
                             "of arms joins them), which move each with its own rigid motion: "
                             "there is no periodic orbit of one rigid body; follow them with "
                             "mjswim trajectory")
        free = model.free_shape_mode()
        if free is not None:
            raise OrbitError(free)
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
        self._height = float(model.origin[2]) if model.wall else None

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
        return self.model.evaluate(t, self._states(u)).dy.reshape(u.shape)

    def linearise(self, t, u):
        ev = self.model.evaluate(t, self._states(u), jacobian=True)
        return ev.dy.reshape(u.shape), ev.J

    def act(self, xi, t, w):
        """``exp(t xi) . w`` for states ``w`` (n, m) at times ``t`` (m,): each time's rigid
        motion of the subspace applied to the positions, (d + 1)^2 exponentials instead of
        (n + 1)^2 (:meth:`mjswim.models.periodic.PeriodicSolution.lab_state`)."""
        m, d, nx = self.model, self.model.d, self.model.nx
        w = np.asarray(w, float).reshape(self.n, -1)
        t = np.broadcast_to(np.asarray(t, float), (w.shape[1],))
        moves, spins = _motions(m)
        X = np.zeros((d + 1, d + 1))
        for j, move in enumerate(moves):
            X[:d, d] += xi[j] * move
        for j, S in enumerate(spins):
            X[:d, :d] += xi[len(moves) + j] * S
        out = w.copy()
        for k, tk in enumerate(t):
            A = expm(tk * X)
            out[:nx, k] = (m.positions(w[:, k]) @ A[:d, :d].T + A[:d, d]).ravel()
        return out

    def _lengths(self, xs):
        """Arm lengths between neighbours along x (m, 2) of positions (m, 3, 1) (paper's chain)."""
        order, sign = self._paper[0], self._paper[1]
        return np.diff(sign * xs[:, order, 0], axis=1)

    def quadratures(self, t, u, du):
        m = len(t)
        q = len(self.quadrature_names)
        rates, potentials = np.zeros((q, m)), np.zeros((q, m))
        rates[0] = self.model.evaluate(t, self._states(u)).power
        if self._paper is not None:
            _, _, a, c0 = self._paper
            model = self.model
            y = self._states(u)
            L = self._lengths(y[:model.nx].T.reshape(m, model.N, 1))
            dL = self._lengths(du[:model.nx].T.reshape(m, model.N, 1))
            c = np.array([hydro.paper_velocity_coefficients(L[k, 0], L[k, 1], a) for k in range(m)])
            rates[1] = np.einsum("mk,mk->m", c - c0, dL)
            potentials[1] = L @ c0
        return rates, potentials

    def check(self, u):
        model = self.model
        y = self._states(u)
        xs = y[:model.nx].T.reshape(-1, model.N, model.d)
        diff = xs[:, model.pairs[:, 1]] - xs[:, model.pairs[:, 0]]
        L = np.sqrt(np.einsum("mkc,mkc->mk", diff, diff))
        if np.any(~np.isfinite(L)) or np.any(L <= 0):
            raise hydro.HydroError("an arm length is not positive")
        x = bead_jacobian.lab_positions(model, xs)
        bead_jacobian.check_geometry(model, x)      # raises for overlap, or a sphere at the wall
        if self._height is not None:
            h = x[:, :, 2].mean(axis=1)
            far = int(np.argmax(np.abs(h - self._height)))
            if abs(h[far] - self._height) > WALL_EXCURSION * self._height:
                raise Unreachable(
                    "above the wall there is no relative periodic orbit near the file's "
                    f"configuration: Newton's iterates moved the swimmer's height from z = "
                    f"{self._height:.4g} to {h[far]:.4g} (its height does not come back after a "
                    "period there: it drifts towards or away from the wall); follow it with "
                    "mjswim trajectory")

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
        ys = solution.lab_states(t)                                    # (n, S)
        xs0 = model.positions(ys[:, 0])
        # The swimmer's frame: fit the file's configuration onto the first one.
        R0, b0 = model.frame_fit(model.x_file, xs0)

        def to_frame(xd):
            return model.lab((np.asarray(xd) - b0) @ R0)          # R0^T (x - b0), then to 3D

        def at(tq, Y):
            ev = model.evaluate(tq, Y)
            xs = Y[:model.nx].T.reshape(-1, model.N, model.d)
            v = ev.v.reshape(-1, model.N, model.d)
            return to_frame(xs), model.embed(v @ R0), ev.L, ev.T

        positions, velocities, lengths, tensions = at(t, ys)
        if model.mobility not in _DEFINITE:
            _check_definite(model, ys)
        displacement, rotation = model.period_motion(model.lab(model.positions(ys[:, 0])),
                                                     model.lab(model.positions(ys[:, -1])))
        collinear_x = model.d == 1 and abs(abs(model.basis[0, 0]) - 1.0) < 1e-12
        xi_paper = dx_paper = None
        if self._paper is not None:
            _, Q = solution.sample(t)
            xi_paper = positions[0, :, 0].mean() + Q[1]
            dx_paper = float(solution.drift[1])
        spec = model.spec

        def dense(tq):                                   # times (m,) -> the samples at them
            tq = np.atleast_1d(np.asarray(tq, float))
            return at(tq, solution.lab_states(tq))

        return Orbit(model="beads", spec=spec, eps=model.eps if spec.muscles else None,
                     mobility=model.mobility, params=None, forcing=None, t=t, positions=positions,
                     velocities=velocities, lengths=lengths, tensions=tensions,
                     displacement=displacement, rotation=rotation,
                     delta_x=float(displacement[0]) if collinear_x else None,
                     delta_x_paper=dx_paper, work=float(solution.drift[0]),
                     floquet_multipliers=multipliers, periodic=bool(self.internal_dof),
                     internal_dof=self.internal_dof, dimension=model.d, solver=solution.solver,
                     settings=settings, solution=solution, xi_paper=xi_paper, _dense=dense)


def _check_definite(model: BeadModel, ys: np.ndarray) -> None:
    """Raise (hydro's message) where the full 3N mobility at a state of ``ys`` (n, S) is not
    positive definite (point forces, ``oseen``, can lose definiteness when spheres come close)."""
    xs = ys[:model.nx].T.reshape(-1, model.N, model.d)
    step = max(1, bead_jacobian.CHUNK_BYTES // (8 * 2 * (3 * model.N) ** 2))
    for k in range(0, len(xs), step):
        x = bead_jacobian.lab_positions(model, xs[k:k + step])
        M = bead_jacobian.lab_mobility(model, x)
        try:
            np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            for xk in x:
                hydro.mobility_cholesky(xk, model.radii, 1.0, model.mobility)   # raises


def periodic_orbit(spec: SwimmerSpec, eps: float | None = None, mobility: str | None = None, *,
                   settings: OrbitSettings | None = None, guess=None) -> Orbit:
    """The steady periodic orbit (or the one period) of a bead swimmer:
    :func:`mjswim.models.orbit.periodic_orbit` on its :class:`BeadField`.

    ``eps`` scales every muscle's forcing (needed where there are muscles); ``mobility`` None:
    the file's.  ``settings``: :class:`~mjswim.settings.OrbitSettings` (the solver, its
    tolerances, Newton iterations and number of samples); ``guess``: a neighbouring orbit, or a
    start in the model's subspace coordinates (default: the file's configuration, muscles at
    zero tension).  Refuses a file with several swimmers, and a swimmer whose arms leave a shape
    mode free (:class:`BeadField`); above a wall, where Newton finds no orbit near the file's
    height, says so (the swimmer drifts: :func:`mjswim.models.trajectory.trajectory`).
    """
    model = BeadModel(spec, eps, mobility)
    field = BeadField(model)
    if not model.wall:
        return orbits.periodic_orbit(field, settings, guess=guess)
    try:
        return orbits.periodic_orbit(field, settings, guess=guess)
    except Unreachable:
        raise
    except (OrbitError, hydro.HydroError) as err:
        raise OrbitError(f"above the wall Newton found no relative periodic orbit near the file's "
                         f"configuration ({err}); most swimmers drift towards or away from the "
                         "wall: follow it with mjswim trajectory") from None


# The trajectory of a bead swimmer is its own module (an integrator on this model); its names
# are the bead model's API too (beads.trajectory), so they are imported here, after the model.
from .trajectory import Trajectory, classify_wall_state, trajectory  # noqa: E402

__all__ = ["BeadModel", "BeadField", "Trajectory", "periodic_orbit", "trajectory",
           "classify_wall_state", "chain_spec", "kabsch", "wall_kabsch", "KAPPA",
           "rigid_generators"]

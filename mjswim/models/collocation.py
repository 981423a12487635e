"""Periodic orbits of a 2 pi-periodic vector field by Fourier collocation; Floquet multipliers.

The problem: the 2 pi-periodic solution ``u(t)`` of ``u' = f(t, u)``, with quadratures along it
(a displacement, a work) and the Floquet multipliers of the orbit.  Any model can use this
module: it only needs to be a :class:`PeriodicField`.

Method
------
``u`` is represented by its values at ``N = 2 K + 1`` equispaced nodes ``t_k = 2 pi k / N`` (the
trigonometric interpolant with ``K`` harmonics), and the equations ``D u = f(t_k, u_k)`` at the
nodes (``D`` the Fourier differentiation matrix) are solved by Newton's method with the
analytic Jacobian ``D (x) I - diag(J(t_k, u_k))``.  Why this and not shooting:

* no time stepping, so the cost does not depend on the stiffness: at low omega the relaxation
  rates of the reduced model grow as 1/omega and a period map needs ever more steps, while
  the collocation equations only get a larger (better-conditioned) diagonal;
* the orbit is analytic and the forcing has a few harmonics, so the error falls geometrically
  with ``K`` (spectral accuracy) and 16-32 harmonics reach round-off for the paper's tables;
* periodicity is exact: the drift per period of a quadrature is the integral of a
  trigonometric interpolant, with no residual of a period map leaking into it (at omega = 1e4
  the drift is 1e-12 while the arms move by 1e-4).

The harmonics are chosen adaptively: after convergence, if the top quarter of the harmonics
of some component holds more than ``tail_tol`` of its amplitude, the solve is repeated with
more harmonics (estimated from the geometric decay), from the interpolated solution.

Floquet multipliers are the eigenvalues of the monodromy matrix, from the variational equation
``Phi' = J(t, u(t)) Phi`` integrated along the converged orbit by a fixed-step three-stage
Radau IIA method (order 5, L-stable, stiffly accurate).  Each step's propagator is one small
linear solve and all steps are solved at once; stiff modes are damped, not resolved (their
multipliers are below 1e-8 anyway: a mode with rate r has multiplier exp(-2 pi r) while the
method's factor over a step is O(1/(h r))), so the cost is the fixed number of steps.  This
is cheaper and less fragile than Hill's method (the eigenvalues of the collocation Jacobian,
(n N)^3 work and a selection of the n relevant ones among n N).

Continuation (:func:`continuation`) solves a family of fields along a parameter, each from its
neighbour's orbit (and a secant predictor through the last two).

The field must be forced (non-autonomous, period exactly 2 pi); an autonomous limit cycle would
need a phase condition on time.  A state that comes back only up to a symmetry (the sphere
positions of a swimmer that moves and turns come back up to a rigid motion) is a *relative*
periodic orbit: give the field its ``symmetry`` (the generators of the group, acting affinely,
under which the field is equivariant) and the solver finds ``y(t) = exp(t xi) . w(t)`` with
``w`` 2 pi-periodic and the group velocity ``xi`` constant, from ``w' = f(t, w) - xi . w`` at
the nodes and one phase condition per generator (the Newton correction orthogonal to the
group orbit); the motion over a period is ``exp(2 pi xi)``.  :class:`Pointwise` adapts
functions of one time point.
"""

from __future__ import annotations

import contextlib
import math
import threading
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, Iterable, Iterator, Protocol

import numpy as np

from ..errors import MjswimError, OrbitError
from ..settings import PERIOD, OrbitSettings


class PeriodicField(Protocol):
    """What the solver needs from a model: a 2 pi-periodic vector field, vectorised over time.

    The state is ``y = reference + u``; the solver's unknown is the deviation ``u``, so write
    the field in terms of ``u`` wherever a difference from the reference would cancel digits
    (an arm length minus its rest length).  Times ``t`` come as arrays of shape ``(m,)``,
    states ``u`` as ``(n, m)``.

    * ``n``: the state dimension; ``reference``: ``(n,)``, the state at ``u = 0`` (rest);
    * ``rhs(t, u)``: ``u'``, shape ``(n, m)``;
    * ``linearise(t, u)``: ``(u', J)`` with ``J[k] = df/du`` at ``(t_k, u_k)``, shape ``(m, n, n)``;
    * ``quadratures(t, u, du)``: ``(rates, potentials)``, each ``(q, m)``: quadrature ``j`` is
      ``Q_j(t) = int_0^t rates_j + potentials_j(t) - potentials_j(0)``.  Put the part of a rate
      that is an exact derivative (``c(rest) . u'``: it integrates to zero over a period) in the
      potential, so that round-off in it does not swamp a small drift;
    * ``quadrature_names``: ``q`` names;
    * ``check(u)``: raise a :class:`~mjswim.errors.MjswimError` (e.g. ``HydroError``) if a
      column of ``u`` is outside the model's domain (spheres that overlap);
    * ``max_step``: ``(n,)`` largest Newton correction per component (``inf``: no limit);
    * ``symmetry`` (optional attribute; absent or None: none): ``(L, c)`` of shapes
      ``(p, n, n)`` and ``(p, n)``, generator ``j`` moving a state ``y`` by ``L_j y + c_j``
      (``y = reference + u``), with ``f(t, g . y) = g . f(t, y)`` for every ``g`` the
      generators make.  The solution is then relative periodic (module docstring) and
      ``rhs``, ``linearise``, ``quadratures`` and ``check`` see the co-moving state ``w``
      (quadratures must be invariant under the group).
    """

    n: int
    reference: np.ndarray
    quadrature_names: tuple[str, ...]
    max_step: np.ndarray

    def rhs(self, t: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def linearise(self, t: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def quadratures(self, t: np.ndarray, u: np.ndarray, du: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def check(self, u: np.ndarray) -> None: ...


class Pointwise:
    """A :class:`PeriodicField` from functions of one time point, for a model that is not
    vectorised (each evaluation a Python call: slower, but the same solver).

    ``rhs(t, y) -> (n,)`` and ``jacobian(t, y) -> (n, n)`` in the model's own state ``y``;
    ``quadratures(t, y, dy) -> (rates (q,), potentials (q,))`` (default: none); ``check(y)``
    raises for a state outside the model's domain (default: every state is fine).  The
    deviation is ``u = y - reference``: the functions see ``y`` itself, so nothing is gained
    against cancellation (write a :class:`PeriodicField` directly for that).
    """

    def __init__(self, rhs, jacobian, reference, *, quadratures=None, quadrature_names=(),
                 check=None, max_step=None, symmetry=None):
        self._rhs, self._jac, self._quad, self._check = rhs, jacobian, quadratures, check
        self.reference = np.asarray(reference, float).copy()
        self.n = len(self.reference)
        self.quadrature_names = tuple(quadrature_names)
        self.max_step = np.full(self.n, math.inf) if max_step is None else np.asarray(max_step, float)
        self.symmetry = None if symmetry is None else _checked_symmetry(symmetry, self.n)

    def _states(self, u):
        return self.reference[:, None] + u

    def rhs(self, t, u):
        y = self._states(u)
        return np.array([self._rhs(float(tk), y[:, k]) for k, tk in enumerate(t)]).T.reshape(u.shape)

    def linearise(self, t, u):
        y = self._states(u)
        J = np.array([self._jac(float(tk), y[:, k]) for k, tk in enumerate(t)]).reshape(len(t), self.n, self.n)
        return self.rhs(t, u), J

    def quadratures(self, t, u, du):
        q = len(self.quadrature_names)
        if self._quad is None or q == 0:
            return np.zeros((q, len(t))), np.zeros((q, len(t)))
        y = self._states(u)
        out = [self._quad(float(tk), y[:, k], du[:, k]) for k, tk in enumerate(t)]
        return (np.array([r for r, _ in out]).T.reshape(q, len(t)),
                np.array([p for _, p in out]).T.reshape(q, len(t)))

    def check(self, u):
        if self._check is not None:
            for k in range(u.shape[1]):
                self._check(self.reference + u[:, k])


def _checked_symmetry(symmetry, n: int):
    """``(L (p, n, n), c (p, n))`` as float arrays, or an error naming the shape."""
    L, c = (np.asarray(a, float) for a in symmetry)
    if L.ndim != 3 or L.shape[1:] != (n, n) or c.shape != (len(L), n):
        raise OrbitError(f"a symmetry is (L, c) of shapes (p, {n}, {n}) and (p, {n}); got "
                         f"{L.shape} and {c.shape}")
    return L, c


def _symmetry(f: PeriodicField):
    """The field's symmetry generators ``(L, c)``, or None."""
    sym = getattr(f, "symmetry", None)
    return None if sym is None or len(sym[1]) == 0 else sym


def _velocity(f: PeriodicField, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(L_xi, c_xi)``: the group velocity ``xi`` as one affine motion, ``y -> L_xi y + c_xi``."""
    L, c = _symmetry(f)
    return np.tensordot(xi, L, axes=1), np.asarray(xi) @ c


def group_matrix(f: PeriodicField, xi: np.ndarray, t: float) -> np.ndarray:
    """``exp(t xi)`` as an ``(n + 1, n + 1)`` affine matrix: ``y = M[:n, :n] w + M[:n, n]``."""
    from scipy.linalg import expm

    n = f.n
    X = np.zeros((n + 1, n + 1))
    X[:n, :n], X[:n, n] = _velocity(f, xi)
    return expm(t * X)


class _CoMoving:
    """The field of the co-moving state ``w' = f(t, w) - xi . w`` at a fixed group velocity:
    what Newton solves for at the current ``xi`` and what the monodromy of a relative periodic
    orbit is taken of."""

    def __init__(self, f: PeriodicField, xi: np.ndarray):
        self.f, self.n, self.reference = f, f.n, f.reference
        self._L, self._c = _velocity(f, xi)

    def linearise(self, t, u):
        F, J = self.f.linearise(t, u)
        w = np.asarray(self.reference, float)[:, None] + u
        return F - (self._L @ w + self._c[:, None]), J - self._L


def _co_moving(f: PeriodicField, xi: np.ndarray):
    """``f`` itself without symmetry, else its co-moving field at ``xi``."""
    return _CoMoving(f, xi) if len(xi) else f


# -- Fourier pieces -------------------------------------------------------------------------------

def nodes(modes: int) -> np.ndarray:
    """The ``2 modes + 1`` collocation times in [0, 2 pi)."""
    N = 2 * modes + 1
    return PERIOD * np.arange(N) / N


@lru_cache(maxsize=32)
def differentiation_matrix(modes: int) -> np.ndarray:
    """Fourier differentiation matrix on ``2 modes + 1`` nodes (Trefethen, Spectral Methods in
    MATLAB, ch. 3): ``(D v)_j = v'(t_j)`` for the trigonometric interpolant of ``v``."""
    N = 2 * modes + 1
    k = np.arange(N)
    d = k[:, None] - k[None, :]
    off = d != 0
    D = np.zeros((N, N))
    D[off] = 0.5 * (-1.0) ** d[off] / np.sin(d[off] * math.pi / N)
    D.setflags(write=False)
    return D


def coefficients(u: np.ndarray) -> np.ndarray:
    """Complex Fourier coefficients ``c_k``, k = 0..K, of node values ``u`` (..., 2K+1), with
    ``u(t) = Re(c_0 + 2 sum_k c_k e^{ikt})``."""
    return np.fft.rfft(u, axis=-1) / u.shape[-1]


def evaluate(c: np.ndarray, t, derivative: int = 0) -> np.ndarray:
    """The interpolant with coefficients ``c`` (..., K+1) (or its derivative) at times ``t``."""
    t = np.asarray(t, float)
    k = np.arange(c.shape[-1])
    kt = np.multiply.outer(k, t)
    # u(t) = Re c_0 + 2 sum_k (Re c_k cos kt - Im c_k sin kt); d/dt multiplies c_k by i k
    ck = c * (1j * k) ** derivative
    ck[..., 1:] *= 2.0
    return (np.tensordot(ck.real, np.cos(kt), axes=([-1], [0]))
            - np.tensordot(ck.imag, np.sin(kt), axes=([-1], [0])))


def resample(u: np.ndarray, modes: int) -> np.ndarray:
    """Node values of the interpolant of ``u`` (n, N) on ``2 modes + 1`` nodes (the extra
    harmonics are zero, surplus ones dropped)."""
    if u.shape[-1] == 2 * modes + 1:
        return u.copy()
    c = coefficients(u)
    K = min(c.shape[-1] - 1, modes)
    return evaluate(c[..., :K + 1], nodes(modes))


def _antiderivative(rates: np.ndarray):
    """(mean rate, coefficients of the zero-mean antiderivative) of node values (q, N)."""
    c = coefficients(rates)
    k = np.arange(c.shape[-1])
    anti = np.zeros_like(c)
    anti[..., 1:] = c[..., 1:] / (1j * k[1:])
    return c[..., 0].real, anti


# -- the solution ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class PeriodicSolution:
    """A periodic orbit of a :class:`PeriodicField` and what it cost.

    ``u`` holds the deviation from the field's reference at the ``2 modes + 1`` nodes ``t``;
    ``drift[j]`` is quadrature ``j`` over one period; ``residual`` the last Newton correction
    (max norm); ``tail`` the largest share of a component's amplitude in its top quarter of
    harmonics (the truncation indicator).  Evaluation counts are per time point.
    ``group_velocity``: ``xi`` (p,) of a field with a symmetry (empty otherwise), ``u`` then
    being the co-moving state (:meth:`lab_state` gives ``exp(t xi) . w(t)``);
    ``monodromy_matrix``: the co-moving monodromy, whose eigenvalues are the multipliers (None
    when :func:`solve` was asked for none).
    """

    t: np.ndarray
    u: np.ndarray
    reference: np.ndarray
    modes: int
    drift: np.ndarray
    quadrature_names: tuple[str, ...]
    floquet_multipliers: np.ndarray
    newton_iterations: int
    residual: float
    tail: float
    rhs_evaluations: int
    jacobian_evaluations: int
    group_velocity: np.ndarray
    monodromy_matrix: np.ndarray | None = field(repr=False)
    field: PeriodicField = field(repr=False, compare=False)

    def deviation(self, t, derivative: int = 0) -> np.ndarray:
        """``u`` (or its derivative) at times ``t``: shape (n,) for a scalar t, else (n, len(t))."""
        return evaluate(coefficients(self.u), t, derivative)

    def state(self, t) -> np.ndarray:
        """The state ``reference + u`` at times ``t`` (co-moving, where there is a symmetry)."""
        u = self.deviation(t)
        return (self.reference if u.ndim == 1 else self.reference[:, None]) + u

    def lab_state(self, t: float) -> np.ndarray:
        """The state at time ``t`` itself: ``exp(t xi) . w(t)`` (``state(t)`` without symmetry)."""
        w = self.state(float(t))
        if len(self.group_velocity) == 0:
            return w
        M = group_matrix(self.field, self.group_velocity, float(t))
        return M[:-1, :-1] @ w + M[:-1, -1]

    def sample(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``(u, Q)`` at the times ``t`` (an array): the deviation (n, m) and each quadrature
        from 0 to t, ``Q_j(t) = int_0^t rates_j + potentials_j(t) - potentials_j(0)`` (q, m), the
        rates' periodic part integrated term by term."""
        t = np.asarray(t, float)
        tt = np.concatenate([[0.0], t])
        c = coefficients(self.u)
        u, du = evaluate(c, tt), evaluate(c, tt, 1)
        f = self.field
        rates, _ = f.quadratures(self.t, self.u, self.u @ differentiation_matrix(self.modes).T)
        mean, anti = _antiderivative(rates)
        _, pot = f.quadratures(tt, u, du)
        periodic = evaluate(anti, tt)
        Q = mean[:, None] * tt + periodic + pot
        return u[:, 1:], Q[:, 1:] - Q[:, :1]


# -- Newton on the collocation equations ----------------------------------------------------------

def _tail(u: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(largest share of a component's harmonic amplitude in its top quarter of harmonics,
    the slowest geometric decay rate per harmonic among the components that set it)."""
    a = np.abs(coefficients(u))[:, 1:]
    K = a.shape[1]
    scale = a.max(axis=1)
    # A component that does not oscillate (harmonics at round-off) has no tail to speak of.
    live = scale > 1e-13 * (1.0 + np.abs(reference))
    if not np.any(live) or K < 4:
        return 0.0, math.inf
    a, scale = a[live], scale[live]
    # Harmonics at round-off of the state's size are no tail: a component that barely moves
    # (a very stiff spring's length) would otherwise ask for harmonics without end.
    floor = 1e-15 * (1.0 + np.abs(reference))[live]
    top = np.maximum(a[:, K - max(1, K // 4):].max(axis=1) - floor, 0.0) / scale
    worst = int(np.argmax(top))
    half = np.arange(K // 2, K)
    logs = np.log(np.maximum(a[worst, half], 1e-300))
    rate = -float(np.polyfit(half, logs, 1)[0]) if len(half) > 1 else 0.0
    return float(top[worst]), rate


def _newton(f: PeriodicField, modes: int, u: np.ndarray, xi: np.ndarray, settings: OrbitSettings,
            counts: dict):
    """Newton on D u - f(t, u) (+ xi . w) = 0 at 2 modes + 1 nodes from ``(u, xi)``:
    (u, xi, iterations, last step)."""
    t = nodes(modes)
    N, n = len(t), f.n
    D = differentiation_matrix(modes)
    base = np.kron(np.eye(n), D)
    diag = np.arange(N)
    limit = np.asarray(f.max_step, float)
    sym = _symmetry(f)
    p = 0 if sym is None else len(sym[1])
    ref = np.asarray(f.reference, float)[:, None]
    step = math.inf
    for iteration in range(1, settings.max_iter + 1):
        F, J = _co_moving(f, xi).linearise(t, u)      # w' = f - xi . w where there is a symmetry
        counts["rhs"] += N
        counts["jacobian"] += N
        A = base.copy()
        A.reshape(n, N, n, N)[:, diag, :, diag] -= J
        residual = u @ D.T - F
        if p:
            # xi is an unknown too: its columns are the generators' action at each node, and
            # one phase condition per generator keeps the correction orthogonal to the group
            # orbit (summed over the nodes).
            L, c = sym
            G = np.einsum("jab,bk->jak", L, ref + u) + c[:, :, None]       # (p, n, N)
            Gm = G.reshape(p, n * N)
            A = np.block([[A, Gm.T], [Gm / N, np.zeros((p, p))]])
            rhs = -np.concatenate([residual.ravel(), np.zeros(p)])
        else:
            rhs = -residual.ravel()
        try:
            delta = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            raise OrbitError("the collocation equations are singular at this iterate: the orbit "
                             "may not be isolated here; start from a nearby orbit") from None
        if not np.all(np.isfinite(delta)):
            raise OrbitError("the Newton correction of the collocation equations is not finite")
        du, dxi = delta[:n * N].reshape(n, N), delta[n * N:]
        step = float(np.max(np.abs(delta)))
        # Damped Newton: no component moves further than the model allows in one step, and an
        # iterate outside the model's domain (overlapping spheres) is pulled back.
        peak = np.max(np.abs(du), axis=1)
        scale = min(1.0, float(np.min(np.where(peak > 0, limit / np.maximum(peak, 1e-300), math.inf))))
        for attempt in range(12):
            trial = u + scale * du
            try:
                f.check(trial)
                break
            except MjswimError:
                if attempt == 11:
                    raise
                scale *= 0.5
        u, xi = trial, xi + scale * dxi
        if step < settings.tol and scale == 1.0:
            return u, xi, iteration, step
    raise OrbitError(f"Newton on the collocation equations ({modes} harmonics) did not converge in "
                     f"{settings.max_iter} iterations (last correction {step:.3g}); the orbit may not "
                     "exist, or the start is too far from it: continue from a nearby orbit "
                     "(mjswim.models.collocation.continuation) or try a smaller eps")


def _guess_values(f: PeriodicField, guess, modes: int) -> np.ndarray:
    """Node values of the deviation from a guess: None (rest), a PeriodicSolution (resampled,
    re-referenced), a state (n,) held constant, or states at 2K + 1 nodes (n, 2K + 1)."""
    N = 2 * modes + 1
    if guess is None:
        return np.zeros((f.n, N))
    if isinstance(guess, PeriodicSolution):
        u = resample(guess.u, modes)
        return u + (guess.reference - f.reference)[:, None]
    g = np.asarray(guess, float)
    if g.shape == (f.n,):
        return np.repeat((g - f.reference)[:, None], N, axis=1)
    if g.ndim == 2 and g.shape[0] == f.n and g.shape[1] % 2 == 1:
        return resample(g - f.reference[:, None], modes)
    raise OrbitError(f"a guess must be a PeriodicSolution, a state of shape ({f.n},) or states at "
                     f"an odd number of nodes, shape ({f.n}, 2K + 1); got shape {g.shape}")


_BLAS: dict = {"lock": threading.Lock(), "inside": 0, "saved": None, "libraries": None}

#: Names OpenBLAS builds give their thread-count functions (plain, and the prefixed / suffixed
#: symbols of the builds numpy and scipy wheels ship).
_OPENBLAS_SYMBOLS = [(f"{prefix}openblas_get_num_threads{suffix}", f"{prefix}openblas_set_num_threads{suffix}")
                     for prefix in ("", "scipy_") for suffix in ("", "64_", "_64")]


def _blas_libraries() -> list:
    """``(get, set)`` ctypes functions of every OpenBLAS loaded in the process (found once)."""
    if _BLAS["libraries"] is None:
        found = []
        try:
            import ctypes

            from threadpoolctl import ThreadpoolController

            for lib in ThreadpoolController().select(internal_api="openblas").lib_controllers:
                dll = ctypes.CDLL(lib.filepath)
                for get, set_ in _OPENBLAS_SYMBOLS:
                    if hasattr(dll, get) and hasattr(dll, set_):
                        getter, setter = getattr(dll, get), getattr(dll, set_)
                        getter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
                        found.append((getter, setter))
                        break
        except (ImportError, OSError):
            pass
        _BLAS["libraries"] = found
    return _BLAS["libraries"]


@contextlib.contextmanager
def _one_blas_thread():
    """A context in which BLAS/LAPACK run on one thread.

    The dense LUs here have a few hundred unknowns (0.2 ms each); OpenBLAS splits those over
    threads, which on a machine whose cores are busy (other processes, a sweep's own workers)
    wait on each other: a 0.2 ms solve then takes up to 60 ms.  On one thread the results are
    also the same to the last bit whichever thread solves (OpenBLAS's split depends on its
    thread count and on whether its pool is busy).  OpenBLAS has one thread count for the whole
    process, so the limit is counted: set when the first solve of any thread begins, lifted
    when the last one ends.  It is set through OpenBLAS's own functions (found with
    threadpoolctl): threadpoolctl's limits only act from the first thread that used them, and a
    solve may run in any thread (a sweep's, a Dask worker's).  Without OpenBLAS, a no-op.
    """
    state = _BLAS
    with state["lock"]:
        if state["inside"] == 0:
            libraries = _blas_libraries()
            state["saved"] = [get() for get, _ in libraries]
            for _, set_ in libraries:
                set_(1)
        state["inside"] += 1
    try:
        yield
    finally:
        with state["lock"]:
            state["inside"] -= 1
            if state["inside"] == 0:
                for (_, set_), n in zip(_blas_libraries(), state["saved"]):
                    set_(n)


def solve(f: PeriodicField, settings: OrbitSettings | None = None, *, guess=None,
          floquet: bool = True) -> PeriodicSolution:
    """The periodic orbit of ``f``, its quadratures over one period and Floquet multipliers.

    ``guess``: see :func:`_guess_values` (default: the reference state).  ``floquet`` False:
    no monodromy (its multipliers empty, its matrix None), for a caller that has no use for
    them (a bead swimmer whose shape is all prescribed).  Raises
    :class:`~mjswim.errors.OrbitError` if Newton does not converge or ``settings.max_modes``
    harmonics do not resolve the orbit, and whatever ``f.check`` raises for an orbit that leaves
    the model's domain.
    """
    with _one_blas_thread():
        return _solve(f, OrbitSettings() if settings is None else settings, guess, floquet)


def _solve(f: PeriodicField, settings: OrbitSettings, guess, floquet: bool) -> PeriodicSolution:
    modes = settings.modes
    if isinstance(guess, PeriodicSolution):
        modes = max(modes, guess.modes)
    elif guess is not None and np.ndim(guess) == 2 and np.shape(guess)[1] % 2 == 1:
        modes = max(modes, (np.shape(guess)[1] - 1) // 2)
    modes = min(modes, settings.max_modes)
    u = _guess_values(f, guess, modes)
    sym = _symmetry(f)
    xi = np.zeros(0 if sym is None else len(sym[1]))
    if isinstance(guess, PeriodicSolution) and guess.group_velocity.shape == xi.shape:
        xi = guess.group_velocity.copy()
    counts = {"rhs": 0, "jacobian": 0}
    iterations = 0
    while True:
        u, xi, it, step = _newton(f, modes, u, xi, settings, counts)
        iterations += it
        tail, rate = _tail(u, np.asarray(f.reference, float))
        if tail <= settings.tail_tol:
            break
        if modes >= settings.max_modes:
            raise OrbitError(f"the orbit is not resolved by {modes} harmonics (the top quarter holds "
                             f"{tail:.2g} of the amplitude, above tail_tol={settings.tail_tol:g}): "
                             "raise OrbitSettings.max_modes, or reduce eps (the orbit may be close "
                             "to a collision)")
        more = math.ceil(math.log(tail / settings.tail_tol) / rate) + 2 if rate > 0.05 else modes
        modes = min(settings.max_modes, max(modes + more, math.ceil(1.25 * modes)))
        u = resample(u, modes)
    t = nodes(modes)
    du = u @ differentiation_matrix(modes).T
    rates, _ = f.quadratures(t, u, du)
    counts["rhs"] += len(t)
    drift = PERIOD * rates.mean(axis=1)
    Phi, multipliers = None, np.zeros(0, complex)
    if floquet:
        Phi = monodromy(_co_moving(f, xi), u, settings.floquet_steps)
        multipliers = _largest_first(np.linalg.eigvals(Phi))
        counts["jacobian"] += 3 * settings.floquet_steps
    return PeriodicSolution(t=t, u=u, reference=np.asarray(f.reference, float).copy(), modes=modes,
                            drift=drift, quadrature_names=tuple(f.quadrature_names),
                            floquet_multipliers=multipliers, newton_iterations=iterations,
                            residual=step, tail=tail, rhs_evaluations=counts["rhs"],
                            jacobian_evaluations=counts["jacobian"], group_velocity=xi,
                            monodromy_matrix=Phi, field=f)


# -- Floquet multipliers --------------------------------------------------------------------------

_S6 = math.sqrt(6.0)
#: Radau IIA, three stages (Hairer & Wanner, Solving ODEs II, table 5.6): order 5, stage order 3.
RADAU_A = np.array([[(88 - 7 * _S6) / 360, (296 - 169 * _S6) / 1800, (-2 + 3 * _S6) / 225],
                    [(296 + 169 * _S6) / 1800, (88 + 7 * _S6) / 360, (-2 - 3 * _S6) / 225],
                    [(16 - _S6) / 36, (16 + _S6) / 36, 1 / 9]])
RADAU_C = np.array([(4 - _S6) / 10, (4 + _S6) / 10, 1.0])


def monodromy(f: PeriodicField, u: np.ndarray, steps: int) -> np.ndarray:
    """Monodromy matrix over one period along the orbit with node values ``u``: ``steps`` steps of
    three-stage Radau IIA on ``Phi' = J(t, u(t)) Phi``.

    Step m's stages solve ``(I - h A (x) J) X = 1 (x) I`` with J at the stage times; Radau IIA is
    stiffly accurate, so the last stage is the step's propagator.
    """
    n = f.n
    h = PERIOD / steps
    ts = ((np.arange(steps)[:, None] + RADAU_C[None, :]) * h).ravel()
    _, J = f.linearise(ts, evaluate(coefficients(u), ts))
    J = J.reshape(steps, 3, n, n)
    S = np.broadcast_to(np.eye(3 * n), (steps, 3 * n, 3 * n)).copy()
    Sv = S.reshape(steps, 3, n, 3, n)
    for i in range(3):
        for j in range(3):
            Sv[:, i, :, j, :] -= h * RADAU_A[i, j] * J[:, j]
    X = np.linalg.solve(S, np.broadcast_to(np.tile(np.eye(n), (3, 1)), (steps, 3 * n, n)))
    P = X[:, 2 * n:]
    # Ordered product P[-1] ... P[0], pairwise so that it costs log2(steps) batched products.
    while len(P) > 1:
        odd = P[-1:] if len(P) % 2 else P[:0]
        P = np.concatenate([P[1::2][: len(P) // 2] @ P[0::2][: len(P) // 2], odd])
    return P[0]


def floquet_multipliers(f: PeriodicField, u: np.ndarray, steps: int) -> np.ndarray:
    """Eigenvalues of :func:`monodromy`, largest modulus first."""
    return _largest_first(np.linalg.eigvals(monodromy(f, u, steps)))


def _largest_first(multipliers: np.ndarray) -> np.ndarray:
    return multipliers[np.argsort(-np.abs(multipliers), kind="stable")]


# -- continuation ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Step:
    """One value of a continuation: the field made for it and its solution, or the error."""

    value: float
    field: PeriodicField | None
    solution: object | None          # a PeriodicSolution, or what the continuation's solve_one returns
    error: MjswimError | None = None

    @property
    def ok(self) -> bool:
        return self.solution is not None


def predict(prev: list[tuple[float, PeriodicSolution]], value: float):
    """Start for ``value``: the last solution, moved along the secant through the last two."""
    if not prev:
        return None
    v1, s1 = prev[-1]
    if len(prev) < 2:
        return s1
    v0, s0 = prev[-2]
    if v1 == v0:
        return s1
    modes = max(s0.modes, s1.modes)
    y1 = resample(s1.u, modes) + s1.reference[:, None]
    y0 = resample(s0.u, modes) + s0.reference[:, None]
    return y1 + (value - v1) / (v1 - v0) * (y1 - y0)


def continuation(make_field: Callable[[float], PeriodicField], values: Iterable[float], *,
                 settings: OrbitSettings | None = None, guess=None,
                 solve_one: Callable | None = None, start_of: Callable | None = None,
                 secant: bool = True) -> Iterator[Step]:
    """Solve ``make_field(v)`` for each ``v`` in ``values``, each from its neighbour's orbit.

    The start for a value is the secant through the last two orbits found (the last one alone
    after a single success, ``guess`` before any); if Newton fails from the secant it is retried
    from the last orbit itself.  A value whose orbit cannot be found yields a :class:`Step` with
    the error (any :class:`~mjswim.errors.MjswimError`, including one raised by
    ``make_field``); the continuation goes on from the last success, and the caller decides when
    to stop (it is a generator).

    ``solve_one(field, settings, guess)`` replaces :func:`solve` and may return a richer result
    (the reduced model's Orbit); ``start_of(result)`` then gives its :class:`PeriodicSolution`
    for the predictor (with ``secant=False`` the last result itself is the next start, and
    ``start_of`` may return anything ``solve_one`` takes).  ``Step.solution`` is what
    ``solve_one`` returned.
    """
    solve_one = solve_one or (lambda fld, s, g: solve(fld, s, guess=g))
    start_of = start_of or (lambda result: result)
    found: list[tuple[float, PeriodicSolution]] = []
    for value in values:
        value = float(value)
        fld = None
        try:
            fld = make_field(value)
            starts = [(predict(found, value) if secant else found[-1][1])] if found else [guess]
            if secant and len(found) > 1:
                starts.append(found[-1][1])
            for k, start in enumerate(starts):
                try:
                    result = solve_one(fld, settings, start)
                    break
                except MjswimError:
                    if k == len(starts) - 1:
                        raise
        except MjswimError as err:
            yield Step(value, fld, None, err)
            continue
        found = (found + [(value, start_of(result))])[-2:]
        yield Step(value, fld, result)


__all__ = ["PeriodicField", "Pointwise", "PeriodicSolution", "Step", "solve", "continuation", "predict",
           "monodromy", "floquet_multipliers", "nodes", "differentiation_matrix", "coefficients",
           "evaluate", "resample", "RADAU_A", "RADAU_C"]

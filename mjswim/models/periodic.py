"""The periodic-orbit problem both solvers share: the field, its symmetry, and the solution.

A model that wants its steady periodic orbit writes itself as a :class:`PeriodicField` (a
2 pi-periodic vector field vectorised over time, with quadratures along the solution and,
optionally, a symmetry group); :func:`mjswim.models.orbit.solve` then finds the orbit by
Fourier collocation (:mod:`mjswim.models.collocation`) or by shooting
(:mod:`mjswim.models.shooting`) and returns the same :class:`PeriodicSolution` either way.

A state that comes back only up to a symmetry (the sphere positions of a swimmer that moves and
turns come back up to a rigid motion) is a *relative* periodic orbit ``y(t) = exp(t xi) . w(t)``
with ``w`` 2 pi-periodic and the group velocity ``xi`` constant.  Both solvers solve the
co-moving field ``w' = f(t, w) - xi . w`` (:class:`CoMoving`) for ``(w, xi)`` with one phase
condition per generator, so a model needs no gauge code of its own.

This module also holds :func:`one_blas_thread`, the context in which both solvers run their
small dense linear algebra.
"""

from __future__ import annotations

import contextlib
import math
import threading
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..errors import MjswimError, OrbitError
from ..settings import PERIOD


class PeriodicField(Protocol):
    """What the solvers need from a model: a 2 pi-periodic vector field, vectorised over time.

    The state is ``y = reference + u``; the solver's unknown is the deviation ``u``, so write
    the field in terms of ``u`` wherever a difference from the reference would cancel digits
    (an arm length minus its rest length).  Times ``t`` come as arrays of shape ``(m,)``,
    states ``u`` as ``(n, m)``.

    * ``n``: the state dimension; ``reference``: ``(n,)``, the state at ``u = 0`` (rest);
    * ``max_harmonic``: the highest harmonic of the forcing (an integer >= 1: ``f`` depends on
      ``t`` through ``sin(j t)``, ``cos(j t)`` with ``j <= max_harmonic``).  The collocation
      starts with enough harmonics to resolve it and refuses where it cannot: a harmonic above
      its resolution would alias onto a low one without any sign in the spectrum;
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
      (quadratures must be invariant under the group);
    * ``act(xi, t, w)`` (optional): ``exp(t xi) . w`` for states ``w`` (n, m) at times ``t``
      (m,), where the field can apply its group motion more cheaply than the ``(n + 1)^2``
      exponential of :func:`group_matrix` (a bead swimmer's rigid motion acts sphere by sphere);
    * ``check`` may raise :class:`Unreachable` for an iterate from which the solvers should not
      go on (no orbit near it): they let it through at once instead of shortening the step;
    * ``needs_monodromy`` (optional, default True): False where the model's record has no use
      for the Floquet multipliers (a bead swimmer whose shape is all prescribed);
    * ``record(solution, settings)`` (optional): the model's :class:`~mjswim.models.orbit.Orbit`
      of a solution, for :func:`~mjswim.models.orbit.periodic_orbit`.
    """

    n: int
    reference: np.ndarray
    max_harmonic: int
    quadrature_names: tuple[str, ...]
    max_step: np.ndarray

    def rhs(self, t: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def linearise(self, t: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def quadratures(self, t: np.ndarray, u: np.ndarray, du: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def check(self, u: np.ndarray) -> None: ...


class Unreachable(OrbitError):
    """Raised by a field's ``check`` where Newton's iterate has left the region in which the
    field can have the orbit asked for (a swimmer above a wall whose height has moved far from
    the start): both solvers stop with it at once, instead of shortening the step."""


def damped_step(f: PeriodicField, u: np.ndarray, du: np.ndarray, peak: np.ndarray,
                limit: float, shape=lambda trial: trial) -> tuple[np.ndarray, float]:
    """The damped Newton step of both solvers: ``(u + scale du, scale)``.

    No component moves further than ``limit`` in one step (``peak``: each component's largest
    move ``|du|``), and an iterate outside the model's domain (overlapping spheres: ``f.check``
    raises) is pulled back by halving, up to 11 times; :class:`Unreachable` (the iterate has
    left the region where an orbit can be) stops at once.  ``shape``: the trial as ``f.check``
    takes it (states by columns)."""
    scale = min(1.0, float(np.min(np.where(peak > 0, limit / np.maximum(peak, 1e-300), math.inf))))
    for attempt in range(12):
        trial = u + scale * du
        try:
            f.check(shape(trial))
            break
        except Unreachable:
            raise
        except MjswimError:
            if attempt == 11:
                raise
            scale *= 0.5
    return trial, scale


def max_harmonic(f: PeriodicField) -> int:
    """The field's declared highest forcing harmonic, or an error saying how to declare it."""
    j = getattr(f, "max_harmonic", None)
    if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or j < 1:
        raise OrbitError(f"{type(f).__name__} must declare max_harmonic, the highest harmonic j >= 1 "
                         f"of its forcing (got {j!r}): the collocation needs it to choose a "
                         "resolution that does not alias the forcing")
    return int(j)


class Pointwise:
    """A :class:`PeriodicField` from functions of one time point, for a model that is not
    vectorised (each evaluation a Python call: slower, but the same solvers).

    ``rhs(t, y) -> (n,)`` and ``jacobian(t, y) -> (n, n)`` in the model's own state ``y``;
    ``max_harmonic``: the forcing's highest harmonic (:class:`PeriodicField`);
    ``quadratures(t, y, dy) -> (rates (q,), potentials (q,))`` (default: none); ``check(y)``
    raises for a state outside the model's domain (default: every state is fine).  The
    deviation is ``u = y - reference``: the functions see ``y`` itself, so nothing is gained
    against cancellation (write a :class:`PeriodicField` directly for that).
    """

    def __init__(self, rhs, jacobian, reference, *, max_harmonic: int, quadratures=None,
                 quadrature_names=(), check=None, max_step=None, symmetry=None):
        self._rhs, self._jac, self._quad, self._check = rhs, jacobian, quadratures, check
        self.reference = np.asarray(reference, float).copy()
        self.n = len(self.reference)
        self.max_harmonic = max_harmonic
        self.quadrature_names = tuple(quadrature_names)
        self.max_step = np.full(self.n, math.inf) if max_step is None else np.asarray(max_step, float)
        self.symmetry = None if symmetry is None else checked_symmetry(symmetry, self.n)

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


# -- symmetry -------------------------------------------------------------------------------------

def checked_symmetry(symmetry, n: int):
    """``(L (p, n, n), c (p, n))`` as float arrays, or an error naming the shape."""
    L, c = (np.asarray(a, float) for a in symmetry)
    if L.ndim != 3 or L.shape[1:] != (n, n) or c.shape != (len(L), n):
        raise OrbitError(f"a symmetry is (L, c) of shapes (p, {n}, {n}) and (p, {n}); got "
                         f"{L.shape} and {c.shape}")
    return L, c


def symmetry_of(f: PeriodicField):
    """The field's symmetry generators ``(L, c)``, or None."""
    sym = getattr(f, "symmetry", None)
    return None if sym is None or len(sym[1]) == 0 else sym


def generators(f: PeriodicField) -> int:
    """``p``, the number of symmetry generators (0 without symmetry)."""
    sym = symmetry_of(f)
    return 0 if sym is None else len(sym[1])


def velocity(f: PeriodicField, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(L_xi, c_xi)``: the group velocity ``xi`` as one affine motion, ``y -> L_xi y + c_xi``."""
    L, c = symmetry_of(f)
    return np.tensordot(xi, L, axes=1), np.asarray(xi) @ c


def orbit_tangents(f: PeriodicField, y: np.ndarray) -> np.ndarray:
    """``(p, n, ...)``: each generator's action ``L_j y + c_j`` at states ``y`` ``(n, ...)``."""
    L, c = symmetry_of(f)
    y = np.asarray(y, float)
    return np.einsum("jab,b...->ja...", L, y) + c.reshape(c.shape + (1,) * (y.ndim - 1))


def group_matrix(f: PeriodicField, xi: np.ndarray, t: float) -> np.ndarray:
    """``exp(t xi)`` as an ``(n + 1, n + 1)`` affine matrix: ``y = M[:n, :n] w + M[:n, n]``."""
    from scipy.linalg import expm

    n = f.n
    X = np.zeros((n + 1, n + 1))
    X[:n, :n], X[:n, n] = velocity(f, xi)
    return expm(t * X)


class CoMoving:
    """The field of the co-moving state ``w' = f(t, w) - xi . w`` at a fixed group velocity:
    what both solvers' Newton iterations solve at the current ``xi`` and what the monodromy of
    a relative periodic orbit is taken of (``f`` itself where there is no symmetry)."""

    def __init__(self, f: PeriodicField, xi: np.ndarray):
        self.f, self.n, self.reference = f, f.n, np.asarray(f.reference, float)
        self._moving = len(xi) > 0
        if self._moving:
            self._L, self._c = velocity(f, xi)

    def rhs(self, t, u):
        F = self.f.rhs(t, u)
        if not self._moving:
            return F
        return F - (self._L @ (self.reference[:, None] + u) + self._c[:, None])

    def linearise(self, t, u):
        F, J = self.f.linearise(t, u)
        if not self._moving:
            return F, J
        return F - (self._L @ (self.reference[:, None] + u) + self._c[:, None]), J - self._L


# -- the solution ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class SolverStats:
    """How an orbit was found: the ``name`` of the solver (``"collocation"`` or ``"shooting"``),
    its ``newton_iterations`` and ``residual`` (the last Newton correction, in max norm: of the
    node values, or of the start and the group velocity), evaluations of the field per time
    point (``rhs_evaluations``; ``jacobian_evaluations``, each a linearisation), and for the
    collocation the ``modes`` (harmonics) and ``tail`` (the largest share of a component's
    amplitude in its top quarter of harmonics, the truncation indicator) and
    ``linear_iterations``, the GMRES iterations of its structured Newton solves over all Newton
    steps (0 where the systems were small enough to solve as one dense matrix,
    :data:`mjswim.models.collocation.DENSE_LIMIT`); shooting has ``modes = 0`` and
    ``tail = None``."""

    name: str
    newton_iterations: int
    residual: float
    rhs_evaluations: int
    jacobian_evaluations: int
    modes: int = 0
    tail: float | None = None
    linear_iterations: int = 0

    def as_dict(self) -> dict:
        return {"name": self.name, "newton_iterations": int(self.newton_iterations),
                "residual": float(self.residual), "rhs_evaluations": int(self.rhs_evaluations),
                "jacobian_evaluations": int(self.jacobian_evaluations), "modes": int(self.modes),
                "tail": None if self.tail is None else float(self.tail),
                "linear_iterations": int(self.linear_iterations)}


class Path(Protocol):
    """How a solver holds the co-moving deviation over one period ``[0, 2 pi]``: collocation's
    Fourier nodes (:class:`mjswim.models.collocation.FourierPath`) or shooting's dense output
    (:class:`mjswim.models.shooting.DensePath`)."""

    def deviation(self, t, derivative: int = 0) -> np.ndarray: ...

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True, eq=False)        # (arrays: compared by identity)
class PeriodicSolution:
    """A periodic (or relative periodic) orbit of a :class:`PeriodicField`, whichever solver
    found it.

    ``path``: the co-moving deviation over one period (collocation: Fourier node values,
    ``path.u`` at ``path.t``; shooting: LSODA's dense output); ``drift[j]``: quadrature ``j``
    over one period (``quadrature_names``); ``group_velocity``: ``xi`` (p,) of a field with a
    symmetry (empty otherwise), the states of ``path`` then being co-moving (:meth:`lab_state`
    gives ``exp(t xi) . w(t)``); ``floquet_multipliers`` (largest modulus first) and
    ``monodromy_matrix``: of the co-moving field (empty and None when the solve was asked for
    none, :func:`mjswim.models.orbit.solve`); ``solver``: :class:`SolverStats`.
    """

    path: Path = field(repr=False)
    reference: np.ndarray
    drift: np.ndarray
    quadrature_names: tuple[str, ...]
    group_velocity: np.ndarray
    floquet_multipliers: np.ndarray
    monodromy_matrix: np.ndarray | None = field(repr=False)
    solver: SolverStats
    field: PeriodicField = field(repr=False, compare=False)

    def deviation(self, t, derivative: int = 0) -> np.ndarray:
        """``u`` (or its time derivative) at times ``t`` (any real; ``u`` is 2 pi-periodic, and
        ``t`` in [0, 2 pi] is the path's own, its end included: shooting's integrated end differs
        from its start by the last residual): shape (n,) for a scalar t, else (n, len(t))."""
        return self.path.deviation(_within(t)[0], derivative)

    def state(self, t) -> np.ndarray:
        """The state ``reference + u`` at times ``t`` (co-moving, where there is a symmetry)."""
        u = self.deviation(t)
        return (self.reference if u.ndim == 1 else self.reference[:, None]) + u

    def lab_state(self, t: float) -> np.ndarray:
        """The state at time ``t`` itself: ``exp(t xi) . w(t)`` (``state(t)`` without symmetry)."""
        return self.lab_states(np.array([float(t)]))[:, 0]

    def lab_states(self, t) -> np.ndarray:
        """:meth:`lab_state` at the times ``t`` (m,): shape (n, m) (by the field's ``act`` where
        it has one)."""
        t = np.atleast_1d(np.asarray(t, float))
        w = self.state(t)
        if len(self.group_velocity) == 0:
            return w
        act = getattr(self.field, "act", None)
        if act is not None:
            return act(self.group_velocity, t, w)
        out = np.empty_like(w)
        for k, tk in enumerate(t):
            M = group_matrix(self.field, self.group_velocity, float(tk))
            out[:, k] = M[:-1, :-1] @ w[:, k] + M[:-1, -1]
        return out

    def sample(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``(u, Q)`` at the times ``t`` (an array, any reals >= 0): the deviation (n, m) and each
        quadrature from 0 to t, ``Q_j(t) = int_0^t rates_j + potentials_j(t) - potentials_j(0)``
        (q, m); a whole period adds ``drift``."""
        inside, periods = _within(np.asarray(t, float))
        u, Q = self.path.sample(inside)
        return u, Q + self.drift[:, None] * periods


def _within(t):
    """``(t - k 2 pi, k)`` with the first in [0, 2 pi]: ``k`` whole periods before ``t`` (a time in
    (2 pi k, 2 pi (k + 1)] belongs to period k, so that 2 pi is the first period's end)."""
    t = np.asarray(t, float)
    k = np.where(t > 0, np.ceil(t / PERIOD) - 1.0, np.floor(t / PERIOD))
    return t - k * PERIOD, k


# -- BLAS on one thread ---------------------------------------------------------------------------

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

            # scipy ships an OpenBLAS of its own, loaded with scipy.linalg: load it before the
            # one scan, so that a solver importing scipy later (shooting's LSODA) is limited too.
            import scipy.linalg  # noqa: F401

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
def one_blas_thread():
    """A context in which BLAS/LAPACK run on one thread.

    The dense LUs of the solvers have a few hundred unknowns (0.2 ms each); OpenBLAS splits
    those over threads, which on a machine whose cores are busy (other processes, a sweep's own
    workers) wait on each other: a 0.2 ms solve then takes up to 60 ms.  On one thread the
    results are also the same to the last bit whichever thread solves (OpenBLAS's split depends
    on its thread count and on whether its pool is busy).  OpenBLAS has one thread count for the
    whole process, so the limit is counted: set when the first solve of any thread begins,
    lifted when the last one ends.  It is set through OpenBLAS's own functions (found with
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


def largest_first(multipliers: np.ndarray) -> np.ndarray:
    """Floquet multipliers sorted by decreasing modulus (stable for ties)."""
    return multipliers[np.argsort(-np.abs(multipliers), kind="stable")]


__all__ = ["PeriodicField", "Pointwise", "Unreachable", "PeriodicSolution", "SolverStats",
           "CoMoving", "Path", "group_matrix", "checked_symmetry", "symmetry_of", "generators", "velocity",
           "orbit_tangents", "max_harmonic", "one_blas_thread", "largest_first"]

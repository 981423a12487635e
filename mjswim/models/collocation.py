"""Periodic orbits of a 2 pi-periodic vector field by Fourier collocation; Floquet multipliers.

The problem: the 2 pi-periodic solution ``u(t)`` of ``u' = f(t, u)`` of a
:class:`~mjswim.models.periodic.PeriodicField`, with quadratures along it (a displacement, a
work) and the Floquet multipliers of the orbit.  This is the default solver of
:func:`mjswim.models.orbit.solve`; :mod:`mjswim.models.shooting` solves the same fields by
shooting, the independent check.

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

The Newton system ``D (x) I - diag(J_k)`` (bordered by the group's columns and phase rows) has
``(n N)^2`` entries; as one dense matrix it costs ``(n N)^3 / 3`` to factor, 24 s for a chain of
200 beads on 33 nodes.  It is dense only within a time point (``J_k``) and, in Fourier space,
diagonal in ``D``, so above :data:`DENSE_LIMIT` unknowns it is solved with that structure:
flexible GMRES right-preconditioned by the same system with the time-averaged Jacobian, which
decouples into one ``n x n`` solve per harmonic (:class:`FourierPreconditioner`; each GMRES
iteration is ``N`` products with the node Jacobians).  Measured on the chains of
``compare/bench_beads.py --solve`` (one Newton system at 16 harmonics, one BLAS thread): 6 GMRES
iterations to a relative residual of 1e-12 at every size, against the dense LU 0.003 s / 0.015 s
at 330 unknowns, 0.025 / 0.011 s at 660, 0.17 / 0.013 s at 1320, 0.52 / 0.012 s at 1980 and
24 / 0.04 s at 6600; the corrections agree to 1e-12.  Below the limit (every field of the
paper's tables and the shipped swimmer files) the dense solve is the faster one and is kept.

The harmonics are chosen adaptively: the solve starts with ``OrbitSettings.modes`` harmonics,
and at least twice the field's highest forcing harmonic (``max_harmonic``), so that the forcing
and its first products sit at their own harmonics where the tail test sees them: on fewer nodes
a harmonic ``j > K`` aliases onto ``|j - N|``, a low harmonic whose amplitude says nothing, and
the orbit comes out wrong without a sign.  Where twice the forcing harmonic is above
``OrbitSettings.max_modes`` the solve is refused.  After convergence, if the top quarter of the
harmonics of some component holds more than ``tail_tol`` of its amplitude, the solve is
repeated with more harmonics (estimated from the geometric decay), from the interpolated
solution.

Floquet multipliers are the eigenvalues of the monodromy matrix, from the variational equation
``Phi' = J(t, u(t)) Phi`` integrated along the converged orbit by a fixed-step three-stage
Radau IIA method (order 5, L-stable, stiffly accurate), ``OrbitSettings.floquet_steps`` steps
per period of the highest forcing harmonic.  Each step's propagator is one small linear solve
and all steps are solved at once; stiff modes are damped, not resolved (their multipliers are
below 1e-8 anyway: a mode with rate r has multiplier exp(-2 pi r) while the method's factor over
a step is O(1/(h r))), so the cost is the fixed number of steps.  This is cheaper and less
fragile than Hill's method (the eigenvalues of the collocation Jacobian, (n N)^3 work and a
selection of the n relevant ones among n N).

Continuation (:func:`continuation`) solves a family of fields along a parameter, each from its
neighbour's orbit (and a secant predictor through the last two): the engine of
:func:`mjswim.models.orbit.continuation`.

The field must be forced (non-autonomous, period exactly 2 pi); an autonomous limit cycle would
need a phase condition on time.  A field with a ``symmetry`` has a *relative* periodic orbit
(:mod:`mjswim.models.periodic`): the solver finds ``w`` and the group velocity ``xi`` from
``w' = f(t, w) - xi . w`` at the nodes and one phase condition per generator (the Newton
correction orthogonal to the group orbit, summed over the nodes); the motion over a period is
``exp(2 pi xi)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable, Iterable, Iterator

import numpy as np

from ..errors import MjswimError, OrbitError
from ..settings import PERIOD, OrbitSettings
from .periodic import (CoMoving, PeriodicField, PeriodicSolution, SolverStats, damped_step, generators,
                       largest_first, max_harmonic, one_blas_thread, orbit_tangents)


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


#: Unknowns (n times the nodes) up to which the Newton system is solved as one dense matrix:
#: below it a dense LU is faster than the structured solve (:class:`FourierPreconditioner`; the
#: crossover lies between 330 and 660 unknowns, measured on the bead chains of
#: compare/bench_beads.py --solve, module docstring), and the small fields keep their digits.
DENSE_LIMIT = 500
#: GMRES on the structured Newton system: relative residual, Krylov vectors per cycle, cycles.
GMRES_RTOL = 1e-12
GMRES_BASIS = 60
GMRES_CYCLES = 5


def _newton(f: PeriodicField, modes: int, u: np.ndarray, xi: np.ndarray, settings: OrbitSettings,
            counts: dict):
    """Newton on D u - f(t, u) (+ xi . w) = 0 at 2 modes + 1 nodes from ``(u, xi)``:
    (u, xi, iterations, last step)."""
    t = nodes(modes)
    N, n = len(t), f.n
    D = differentiation_matrix(modes)
    limit = np.asarray(f.max_step, float)
    p = generators(f)
    ref = np.asarray(f.reference, float)[:, None]
    step = math.inf
    for iteration in range(1, settings.max_iter + 1):
        F, J = CoMoving(f, xi).linearise(t, u)      # w' = f - xi . w where there is a symmetry
        counts["rhs"] += N
        counts["jacobian"] += N
        residual = u @ D.T - F
        # xi is an unknown too: its columns are the generators' action at each node, and one
        # phase condition per generator keeps the correction orthogonal to the group orbit
        # (summed over the nodes).
        Gm = orbit_tangents(f, ref + u) if p else None                    # (p, n, N)
        if n * N <= DENSE_LIMIT:
            du, dxi = _dense_correction(D, J, residual, Gm)
        else:
            du, dxi = FourierPreconditioner(D, J, Gm).solve(-residual, counts)
        if not (np.all(np.isfinite(du)) and np.all(np.isfinite(dxi))):
            raise OrbitError("the Newton correction of the collocation equations is not finite")
        step = max(float(np.max(np.abs(du))), float(np.max(np.abs(dxi), initial=0.0)))
        # Damped Newton (periodic.damped_step): bounded moves, pulled back into the domain.
        trial, scale = damped_step(f, u, du, np.max(np.abs(du), axis=1), limit)
        u, xi = trial, xi + scale * dxi
        if step < settings.tol and scale == 1.0:
            return u, xi, iteration, step
    raise OrbitError(f"Newton on the collocation equations ({modes} harmonics) did not converge in "
                     f"{settings.max_iter} iterations (last correction {step:.3g}); the orbit may not "
                     "exist, or the start is too far from it: continue from a nearby orbit "
                     "(mjswim.models.orbit.continuation) or try a smaller eps")


_SINGULAR = ("the collocation equations are singular at this iterate: the orbit may not be "
             "isolated here; start from a nearby orbit")


def _dense_correction(D, J, residual, Gm):
    """The Newton correction ``(du (n, N), dxi (p,))`` from the whole system as one dense
    matrix: ``kron(I, D) - blockdiag(J_k)``, bordered by the generators' columns and the phase
    rows, (n N + p)^2 entries."""
    n, N = residual.shape
    A = np.kron(np.eye(n), D)
    diag = np.arange(N)
    A.reshape(n, N, n, N)[:, diag, :, diag] -= J
    if Gm is not None:
        p = len(Gm)
        Gf = Gm.reshape(p, n * N)
        A = np.block([[A, Gf.T], [Gf / N, np.zeros((p, p))]])
        rhs = -np.concatenate([residual.ravel(), np.zeros(p)])
    else:
        rhs = -residual.ravel()
    try:
        delta = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        raise OrbitError(_SINGULAR) from None
    return delta[:n * N].reshape(n, N), delta[n * N:]


class FourierPreconditioner:
    """The Newton system of the collocation solved with its structure: GMRES on
    ``D du - J_k du_k + G_k^T dxi = r`` (with the phase rows ``sum_k G_k du_k / N = 0``),
    right-preconditioned by the same system with the time-averaged Jacobian ``J_bar`` and
    generators ``G_bar``.

    In Fourier space ``D`` is diagonal, so the preconditioner decouples into one ``n x n``
    system per harmonic: ``(i m - J_bar) c_m = r_m`` for m = 1..K (one complex Schur form of
    ``J_bar``, then a triangular solve per harmonic) and, for the mean, the bordered
    ``[[-J_bar, G_bar^T], [G_bar, 0]]`` (one LU).  A product with the system itself is ``N``
    products with the node Jacobians (the system is block-diagonal in time apart from ``D``, dense
    only within a time point): O(n^2 N) per GMRES iteration instead of the dense
    ``(n N)^3 / 3`` factorisation.  The preconditioned operator is the identity plus
    ``(J_k - J_bar)`` seen through the averaged system, so GMRES needs as many iterations as the
    Jacobian's variation over the period takes (the module docstring gives the measured counts).
    """

    def __init__(self, D: np.ndarray, J: np.ndarray, Gm: np.ndarray | None):
        from scipy.linalg import lu_factor, schur

        self.D, self.J = D, J
        self.N, self.n = J.shape[0], J.shape[1]
        self.Gm = Gm
        self.p = 0 if Gm is None else len(Gm)
        Jbar = J.mean(axis=0)
        self._T, self._Z = schur(Jbar, output="complex")
        n, p = self.n, self.p
        A0 = np.zeros((n + p, n + p))
        A0[:n, :n] = -Jbar
        if p:
            G0 = Gm.mean(axis=2)                                             # (p, n)
            A0[:n, n:], A0[n:, :n] = G0.T, G0
        try:
            self._mean = lu_factor(A0, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            raise OrbitError(_SINGULAR) from None

    def _split(self, z):
        nN = self.n * self.N
        return z[:nN].reshape(self.n, self.N), z[nN:]

    def matvec(self, z: np.ndarray) -> np.ndarray:
        """The Newton matrix times ``z = (du, dxi)``."""
        du, dxi = self._split(z)
        out = du @ self.D.T - np.einsum("kij,jk->ik", self.J, du)
        if not self.p:
            return out.ravel()
        out = out + np.einsum("j,jik->ik", dxi, self.Gm)
        phase = np.einsum("jik,ik->j", self.Gm, du) / self.N
        return np.concatenate([out.ravel(), phase])

    def precondition(self, z: np.ndarray) -> np.ndarray:
        """The averaged system's solution for the right-hand side ``z`` (class docstring)."""
        from scipy.linalg import lu_solve, solve_triangular

        ru, rp = self._split(z)
        n, N = self.n, self.N
        c = np.fft.rfft(ru, axis=1) / N                                       # (n, K + 1)
        x0 = lu_solve(self._mean, np.concatenate([c[:, 0].real, rp]), check_finite=False)
        out = np.empty_like(c)
        out[:, 0] = x0[:n]
        w = self._Z.conj().T @ c[:, 1:]
        T = -self._T
        diag = np.arange(n)
        base = T[diag, diag].copy()
        for m in range(1, c.shape[1]):
            T[diag, diag] = base + 1j * m
            w[:, m - 1] = solve_triangular(T, w[:, m - 1], check_finite=False)
        out[:, 1:] = self._Z @ w
        du = np.fft.irfft(out * N, n=N, axis=1)
        return np.concatenate([du.ravel(), x0[n:]])

    def solve(self, rhs_u: np.ndarray, counts: dict | None = None):
        """``(du, dxi)`` with the phase rows' right-hand side zero, by flexible GMRES (restarted
        every :data:`GMRES_BASIS` vectors, at most :data:`GMRES_CYCLES` cycles) to a relative
        residual of :data:`GMRES_RTOL`."""
        b = np.concatenate([rhs_u.ravel(), np.zeros(self.p)])
        x, iterations, rel = gmres(self.matvec, self.precondition, b, GMRES_RTOL, GMRES_BASIS,
                                   GMRES_CYCLES)
        if counts is not None:
            counts["gmres"] = counts.get("gmres", 0) + iterations
        if rel > 1e3 * GMRES_RTOL:
            raise OrbitError(f"GMRES on the collocation's Newton system stalled at a relative "
                             f"residual {rel:.2g} after {iterations} iterations (the Jacobian varies "
                             "too much over the period for its average to precondition it): the "
                             "orbit may be close to a collision; try a smaller amplitude")
        return self._split(x)


def gmres(matvec, precondition, b: np.ndarray, rtol: float, basis: int, cycles: int):
    """Flexible GMRES (right preconditioning, so the residual is that of the system itself),
    classical Gram-Schmidt applied twice: ``(x, iterations, relative residual)``."""
    from scipy.linalg import solve_triangular

    beta0 = float(np.linalg.norm(b))
    x = np.zeros_like(b)
    if beta0 == 0.0:
        return x, 0, 0.0
    total, r = 0, b.copy()
    rel = 1.0
    for _ in range(cycles):
        beta = float(np.linalg.norm(r))
        V = np.empty((basis + 1, len(b)))
        Z = np.empty((basis, len(b)))
        H = np.zeros((basis + 1, basis))
        cs, sn = np.zeros(basis), np.zeros(basis)
        g = np.zeros(basis + 1)
        g[0] = beta
        V[0] = r / beta
        k = 0
        for j in range(basis):
            Z[j] = precondition(V[j])
            w = matvec(Z[j])
            h = V[:j + 1] @ w
            w -= h @ V[:j + 1]
            h2 = V[:j + 1] @ w
            w -= h2 @ V[:j + 1]
            H[:j + 1, j] = h + h2
            H[j + 1, j] = float(np.linalg.norm(w))
            if H[j + 1, j] > 0.0:
                V[j + 1] = w / H[j + 1, j]
            for i in range(j):
                a, c = H[i, j], H[i + 1, j]
                H[i, j], H[i + 1, j] = cs[i] * a + sn[i] * c, -sn[i] * a + cs[i] * c
            rho = math.hypot(H[j, j], H[j + 1, j])
            cs[j], sn[j] = (1.0, 0.0) if rho == 0.0 else (H[j, j] / rho, H[j + 1, j] / rho)
            H[j, j], H[j + 1, j] = rho, 0.0
            g[j + 1] = -sn[j] * g[j]
            g[j] = cs[j] * g[j]
            k = j + 1
            total += 1
            if abs(g[j + 1]) <= rtol * beta0 or H[j + 1, j] == 0.0 and rho == 0.0:
                break
        y = solve_triangular(H[:k, :k], g[:k], check_finite=False)
        x = x + y @ Z[:k]
        r = b - matvec(x)
        rel = float(np.linalg.norm(r)) / beta0
        if rel <= rtol:
            break
    return x, total, rel


def _guess_values(f: PeriodicField, guess, modes: int) -> np.ndarray:
    """Node values of the deviation from a guess: None (rest), a PeriodicSolution (resampled,
    re-referenced; a shooting solution sampled at the nodes), a state (n,) held constant, or
    states at 2K + 1 nodes (n, 2K + 1)."""
    N = 2 * modes + 1
    if guess is None:
        return np.zeros((f.n, N))
    if isinstance(guess, PeriodicSolution):
        if isinstance(guess.path, FourierPath):
            u = resample(guess.path.u, modes)
        else:
            u = guess.deviation(nodes(modes))
        return u + (guess.reference - f.reference)[:, None]
    g = np.asarray(guess, float)
    if g.shape == (f.n,):
        return np.repeat((g - f.reference)[:, None], N, axis=1)
    if g.ndim == 2 and g.shape[0] == f.n and g.shape[1] % 2 == 1:
        return resample(g - f.reference[:, None], modes)
    raise OrbitError(f"a guess must be a PeriodicSolution, a state of shape ({f.n},) or states at "
                     f"an odd number of nodes, shape ({f.n}, 2K + 1); got shape {g.shape}")


def starting_modes(f: PeriodicField, settings: OrbitSettings, guess=None) -> int:
    """The harmonics the collocation starts with: ``settings.modes``, those of a guess on more
    nodes, and at least twice the field's highest forcing harmonic (module docstring); an
    :class:`~mjswim.errors.OrbitError` where that is above ``settings.max_modes``."""
    j = max_harmonic(f)
    if 2 * j > settings.max_modes:
        raise OrbitError(f"the forcing has harmonic {j}, beyond the collocation's resolution "
                         f"(it needs at least {2 * j} harmonics, max_modes={settings.max_modes}): "
                         "use solver='shooting' or raise OrbitSettings.max_modes")
    modes = max(settings.modes, 2 * j)
    if isinstance(guess, PeriodicSolution) and isinstance(guess.path, FourierPath):
        modes = max(modes, guess.path.modes)
    elif guess is not None and np.ndim(guess) == 2 and np.shape(guess)[1] % 2 == 1:
        modes = max(modes, (np.shape(guess)[1] - 1) // 2)
    return min(modes, settings.max_modes)


class FourierPath:
    """The co-moving deviation of a collocation orbit: node values ``u`` (n, 2 modes + 1) at the
    nodes ``t``, and the trigonometric interpolant through them (a
    :class:`~mjswim.models.periodic.Path`)."""

    def __init__(self, f: PeriodicField, u: np.ndarray):
        self.field, self.u = f, u
        self.modes = (u.shape[1] - 1) // 2
        self.t = nodes(self.modes)
        self._c = coefficients(u)
        self._anti = None

    def deviation(self, t, derivative: int = 0) -> np.ndarray:
        return evaluate(self._c, t, derivative)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(u, Q)`` at times ``t`` in [0, 2 pi] (:meth:`PeriodicSolution.sample`), the rates'
        periodic part integrated term by term."""
        tt = np.concatenate([[0.0], np.asarray(t, float)])
        u, du = evaluate(self._c, tt), evaluate(self._c, tt, 1)
        f = self.field
        if self._anti is None:      # the rates at the nodes, integrated once per orbit
            rates, _ = f.quadratures(self.t, self.u, self.u @ differentiation_matrix(self.modes).T)
            self._anti = _antiderivative(rates)
        mean, anti = self._anti
        _, pot = f.quadratures(tt, u, du)
        Q = mean[:, None] * tt + evaluate(anti, tt) + pot
        return u[:, 1:], Q[:, 1:] - Q[:, :1]


def solve(f: PeriodicField, settings: OrbitSettings | None = None, *, guess=None,
          floquet: bool = True) -> PeriodicSolution:
    """The periodic orbit of ``f`` by collocation, its quadratures over one period and Floquet
    multipliers (:func:`mjswim.models.orbit.solve` with the default solver).

    ``guess``: see :func:`_guess_values` (default: the reference state).  ``floquet`` False:
    no monodromy (its multipliers empty, its matrix None), for a caller that has no use for
    them (a bead swimmer whose shape is all prescribed).  Raises
    :class:`~mjswim.errors.OrbitError` if Newton does not converge, the forcing is beyond
    ``settings.max_modes`` or that many harmonics do not resolve the orbit, and whatever
    ``f.check`` raises for an orbit that leaves the model's domain.
    """
    settings = OrbitSettings() if settings is None else settings
    modes = starting_modes(f, settings, guess)
    with one_blas_thread():
        return _solve(f, settings, guess, floquet, modes)


def _solve(f: PeriodicField, settings: OrbitSettings, guess, floquet: bool, modes: int) -> PeriodicSolution:
    u = _guess_values(f, guess, modes)
    xi = np.zeros(generators(f))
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
        steps = floquet_steps(f, settings)
        Phi = monodromy(CoMoving(f, xi), u, steps)
        multipliers = largest_first(np.linalg.eigvals(Phi))
        counts["jacobian"] += 3 * steps
    stats = SolverStats("collocation", iterations, step, counts["rhs"], counts["jacobian"], modes, tail,
                        counts.get("gmres", 0))
    return PeriodicSolution(path=FourierPath(f, u), reference=np.asarray(f.reference, float).copy(),
                            drift=drift, quadrature_names=tuple(f.quadrature_names),
                            group_velocity=xi, floquet_multipliers=multipliers,
                            monodromy_matrix=Phi, solver=stats, field=f)


def floquet_steps(f: PeriodicField, settings: OrbitSettings) -> int:
    """Radau steps of the monodromy: ``settings.floquet_steps`` per period of the field's highest
    forcing harmonic (64 per period resolve a first-harmonic orbit's multipliers to ~1e-11, but
    not a Jacobian that oscillates 40 times a period)."""
    return settings.floquet_steps * max_harmonic(f)


# -- Floquet multipliers --------------------------------------------------------------------------

_S6 = math.sqrt(6.0)
#: Radau IIA, three stages (Hairer & Wanner, Solving ODEs II, table 5.6): order 5, stage order 3.
RADAU_A = np.array([[(88 - 7 * _S6) / 360, (296 - 169 * _S6) / 1800, (-2 + 3 * _S6) / 225],
                    [(296 + 169 * _S6) / 1800, (88 + 7 * _S6) / 360, (-2 - 3 * _S6) / 225],
                    [(16 - _S6) / 36, (16 + _S6) / 36, 1 / 9]])
RADAU_C = np.array([(4 - _S6) / 10, (4 + _S6) / 10, 1.0])


#: Bytes the monodromy's stage systems of one chunk of Radau steps may hold (each step: the
#: 3n x 3n stage matrix, its Jacobians and propagator, ~15 n^2 doubles); more steps than fit are
#: taken chunk by chunk, their propagators multiplied in order.
MONODROMY_CHUNK_BYTES = 128 * 2**20


def monodromy(f: PeriodicField, u: np.ndarray, steps: int) -> np.ndarray:
    """Monodromy matrix over one period along the orbit with node values ``u``: ``steps`` steps of
    three-stage Radau IIA on ``Phi' = J(t, u(t)) Phi``.

    Step m's stages solve ``(I - h A (x) J) X = 1 (x) I`` with J at the stage times; Radau IIA is
    stiffly accurate, so the last stage is the step's propagator.  The steps are taken in chunks
    of at most :data:`MONODROMY_CHUNK_BYTES` (all at once for a small state: one chunk).
    """
    n = f.n
    h = PERIOD / steps
    c = coefficients(u)
    chunk = max(1, min(steps, MONODROMY_CHUNK_BYTES // (8 * 15 * n * n)))
    Phi = None
    for first in range(0, steps, chunk):
        m = min(chunk, steps - first)
        ts = ((first + np.arange(m)[:, None] + RADAU_C[None, :]) * h).ravel()
        _, J = f.linearise(ts, evaluate(c, ts))
        J = J.reshape(m, 3, n, n)
        S = np.broadcast_to(np.eye(3 * n), (m, 3 * n, 3 * n)).copy()
        Sv = S.reshape(m, 3, n, 3, n)
        for i in range(3):
            for j in range(3):
                Sv[:, i, :, j, :] -= h * RADAU_A[i, j] * J[:, j]
        del J
        X = np.linalg.solve(S, np.broadcast_to(np.tile(np.eye(n), (3, 1)), (m, 3 * n, n)))
        del S
        P = X[:, 2 * n:]
        # Ordered product P[-1] ... P[0], pairwise so that it costs log2(steps) batched products.
        while len(P) > 1:
            odd = P[-1:] if len(P) % 2 else P[:0]
            P = np.concatenate([P[1::2][: len(P) // 2] @ P[0::2][: len(P) // 2], odd])
        Phi = P[0] if Phi is None else P[0] @ Phi
    return Phi


def floquet_multipliers(f: PeriodicField, u: np.ndarray, steps: int) -> np.ndarray:
    """Eigenvalues of :func:`monodromy`, largest modulus first."""
    return largest_first(np.linalg.eigvals(monodromy(f, u, steps)))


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
    """Start for ``value``: the last solution, moved along the secant through the last two
    (collocation solutions; the last one itself otherwise)."""
    if not prev:
        return None
    v1, s1 = prev[-1]
    if len(prev) < 2:
        return s1
    v0, s0 = prev[-2]
    if v1 == v0 or not all(isinstance(s.path, FourierPath) for s in (s0, s1)):
        return s1
    modes = max(s0.path.modes, s1.path.modes)
    y1 = resample(s1.path.u, modes) + s1.reference[:, None]
    y0 = resample(s0.path.u, modes) + s0.reference[:, None]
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
    (an :class:`~mjswim.models.orbit.Orbit`); ``start_of(result)`` then gives its
    :class:`PeriodicSolution` for the predictor (with ``secant=False`` the last one itself is the
    next start, and ``start_of`` may return anything ``solve_one`` takes).  ``Step.solution`` is
    what ``solve_one`` returned.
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


__all__ = ["FourierPath", "Step", "solve", "continuation", "predict", "starting_modes",
           "floquet_steps", "monodromy", "floquet_multipliers", "nodes", "differentiation_matrix",
           "coefficients", "evaluate", "resample", "RADAU_A", "RADAU_C"]

"""Periodic orbits by shooting: Newton on the period map, the independent check of the collocation.

The same problem as :mod:`mjswim.models.collocation`, on the same
:class:`~mjswim.models.periodic.PeriodicField`, by the other classical method: the unknowns are
the state at t* = 0, ``w0``, and the group velocity ``xi`` (empty without symmetry), and Newton's
method drives the period map of the co-moving field ``w' = f(t, w) - xi . w`` back onto its
start, ``P(w0, xi) - w0 = 0``, with one phase condition per generator (the correction orthogonal
to the group orbit at ``w0``), as the collocation does at its nodes.  A relative periodic orbit
(a swimmer that moves and turns) thus needs no gauge code of its own: its period map comes back
onto ``w0`` in the co-moving frame, and the rigid motion over a period is ``exp(2 pi xi)``.

The Newton matrix ``[[Phi - I, Psi], [G(w0), 0]]`` comes from the variational equations along
the period, ``Phi' = J_c Phi`` (the monodromy, ``J_c`` the co-moving Jacobian) and
``Psi' = J_c Psi - G(w)`` (the derivative of the end in ``xi``, ``G`` the generators' action).
Newton stops, as the collocation's, when its correction is below ``OrbitSettings.tol`` (the
period map's residual alone does not bound the distance to the orbit: where a multiplier is
near 1 the residual is ``1 - mu`` times that distance).  Each iteration integrates the state
alone over the period at ``OrbitSettings.rtol``, for the residual; the variational equations,
``n (n + p)`` more components, are integrated (with the state) at ``variational_rtol``, only
where the residual did not fall tenfold since they were last taken (a chord step otherwise: one
state period instead of ``n (n + p)`` more equations, each with the field's Jacobian), and once
more at the converged start for the Floquet multipliers.  Where the group turns, ``xi`` starts
from the field's mean rigid velocity at the start state (:func:`_frozen_velocity`).  The
converged period is then integrated at ``final_rtol`` with the quadrature rates and a dense
output (:class:`DensePath`).  The drift of a quadrature is the integral of its rate: its
potential, whose difference over a period is zero on a periodic orbit, would only carry the
period map's residual into it.

All integrations are LSODA, which switches between Adams (non-stiff) and BDF (stiff) methods by
itself: at low omega the relaxation rates (~1/omega) make the system stiff and an explicit method
would need ever more steps per period.  Its cost grows with the stiffness all the same (the
collocation's does not), which is why it is the check and not the default.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import OrbitError
from ..settings import PERIOD, OrbitSettings
from .periodic import (CoMoving, PeriodicField, PeriodicSolution, SolverStats, damped_step, generators,
                       largest_first, max_harmonic, one_blas_thread, orbit_tangents)

METHOD = "LSODA"


def solve(f: PeriodicField, settings: OrbitSettings | None = None, *, guess=None,
          floquet: bool = True) -> PeriodicSolution:
    """The periodic (or relative periodic) orbit of ``f`` by shooting, its quadratures over one
    period and Floquet multipliers (:func:`mjswim.models.orbit.solve` with ``solver="shooting"``).

    ``guess``: None (the reference state), a :class:`~mjswim.models.periodic.PeriodicSolution`
    (its state and group velocity at t* = 0), a state (n,), or states at 2K + 1 collocation nodes
    (n, 2K + 1: the first is at t* = 0).  ``floquet`` False: no monodromy at the converged start
    (the multipliers empty, the matrix None).  Raises :class:`~mjswim.errors.OrbitError` if
    Newton does not converge or an integration fails, and whatever ``f.check`` raises for a
    state outside the model's domain met along the way.
    """
    settings = OrbitSettings() if settings is None else settings
    with one_blas_thread():
        return _solve(f, settings, guess, floquet)


def _start(f: PeriodicField, guess) -> tuple[np.ndarray, np.ndarray]:
    """(u0, xi) of a guess (see :func:`solve`); xi from the guess's solution, else
    :func:`_frozen_velocity`."""
    ref = np.asarray(f.reference, float)
    p = generators(f)
    if isinstance(guess, PeriodicSolution):
        u0 = guess.state(0.0) - ref
        if guess.group_velocity.shape == (p,):
            return u0, guess.group_velocity.copy()
        return u0, _frozen_velocity(f, u0)
    if guess is None:
        u0 = np.zeros(f.n)
    else:
        g = np.asarray(guess, float)
        if g.shape == (f.n,):
            u0 = g - ref
        elif g.ndim == 2 and g.shape[0] == f.n and g.shape[1] % 2 == 1:
            u0 = g[:, 0] - ref
        else:
            raise OrbitError(f"a guess must be a PeriodicSolution, a state of shape ({f.n},) or "
                             f"states at an odd number of nodes, shape ({f.n}, 2K + 1); got shape "
                             f"{g.shape}")
    return u0, _frozen_velocity(f, u0)


def _frozen_velocity(f: PeriodicField, u0: np.ndarray) -> np.ndarray:
    """The start of the group velocity: the mean over a period of the field at the fixed state
    ``u0``, least squares in the generators' action there (empty without symmetry).

    The period map is far from linear in ``xi`` where the group turns (a rotation by ``2 pi xi``
    per period), and ``xi + 1`` turns the same way over a period as ``xi`` does; Newton started
    from this mean rigid velocity (the collocation's first step, at a state held constant) stays on
    the branch where the co-moving state does not itself turn once per period."""
    p = generators(f)
    if p == 0:
        return np.zeros(0)
    N = 16 * max_harmonic(f) + 1
    t = PERIOD * np.arange(N) / N
    mean = f.rhs(t, np.repeat(u0[:, None], N, axis=1)).mean(axis=1)
    G = orbit_tangents(f, np.asarray(f.reference, float) + u0)          # (p, n)
    return np.linalg.lstsq(G.T, mean, rcond=None)[0]


def _integrate(fun, z0, rtol, atol, dense: bool = False, jac=None):
    """One period of ``z' = fun(t, z)`` from ``z0`` by LSODA; an OrbitError if it fails."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(fun, (0.0, PERIOD), z0, method=METHOD, rtol=rtol, atol=atol, dense_output=dense,
                    jac=jac)
    if not sol.success:
        raise OrbitError(f"integration over one period failed: {sol.message}")
    if not np.all(np.isfinite(sol.y[:, -1])):
        raise OrbitError("the integration diverged (non-finite state)")
    return sol


def _state_map(f, xi, u0, settings, counts) -> np.ndarray:
    """The co-moving period map ``u(2 pi)`` from ``u0``."""
    co = CoMoving(f, xi)

    def fun(t, u):
        col = u[:, None]
        f.check(col)
        counts["rhs"] += 1
        return co.rhs(np.array([t]), col)[:, 0]

    return _integrate(fun, u0, settings.rtol, settings.atol).y[:, -1]


def _variational_map(f, xi, u0, settings, counts):
    """``(Phi, Psi)`` over one period from ``u0``: the co-moving monodromy (n, n) and the end's
    derivative in the group velocity (n, p), by the variational equations (with the state, all
    at ``variational_rtol``, ``variational_atol``)."""
    from scipy.linalg import block_diag

    n, p = f.n, generators(f)
    co = CoMoving(f, xi)
    ref = np.asarray(f.reference, float)

    def fun(t, z):
        col = z[:n, None]
        f.check(col)
        counts["rhs"] += 1
        counts["jacobian"] += 1
        F, J = co.linearise(np.array([t]), col)
        J = J[0]
        out = [F[:, 0], (J @ z[n:n + n * n].reshape(n, n)).ravel()]
        if p:
            Psi = z[n + n * n:].reshape(n, p)
            out.append((J @ Psi - orbit_tangents(f, ref + z[:n]).T).ravel())
        return np.concatenate(out)

    def jac(t, z):
        # For LSODA's stiff (BDF) steps: the variational equations' own Jacobian, block by block
        # (their dependence on the state, through J's derivatives, left out: the corrector
        # iteration converges with an approximate Jacobian), instead of finite differences over
        # all n (1 + n + p) components.
        counts["jacobian"] += 1
        _, J = co.linearise(np.array([t]), z[:n, None])
        J = J[0]
        return block_diag(J, np.kron(J, np.eye(n)), np.kron(J, np.eye(p)))

    z0 = np.concatenate([u0, np.eye(n).ravel(), np.zeros(n * p)])
    z = _integrate(fun, z0, settings.variational_rtol, settings.variational_atol, jac=jac).y[:, -1]
    return z[n:n + n * n].reshape(n, n), z[n + n * n:].reshape(n, p)


def _newton_step(f, u0, R, Phi, Psi):
    """``(du, dxi)`` from the bordered system ``[[Phi - I, Psi], [G(w0), 0]] (du, dxi) = (-R, 0)``."""
    n, p = f.n, generators(f)
    A = Phi - np.eye(n)
    rhs = -R
    if p:
        G = orbit_tangents(f, np.asarray(f.reference, float) + u0)          # (p, n)
        A = np.block([[A, Psi], [G, np.zeros((p, p))]])
        rhs = np.concatenate([rhs, np.zeros(p)])
    try:
        delta = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        delta = np.linalg.lstsq(A, rhs, rcond=None)[0]
    if not np.all(np.isfinite(delta)):
        raise OrbitError("the Newton correction of the period map is not finite")
    return delta[:n], delta[n:]


def _solve(f: PeriodicField, settings: OrbitSettings, guess, floquet: bool) -> PeriodicSolution:
    u0, xi = _start(f, guess)
    f.check(u0[:, None])
    limit = np.asarray(f.max_step, float)
    counts = {"rhs": 0, "jacobian": 0}
    Phi = Psi = at = None
    residual, previous, step = math.inf, math.inf, math.inf
    for iteration in range(1, settings.max_iter + 1):
        R = _state_map(f, xi, u0, settings, counts) - u0
        residual = float(np.max(np.abs(R)))
        # A chord step (the last monodromy again: one state period instead of n (n + p) more
        # equations) while Newton contracts tenfold per iteration; a fresh one otherwise.
        if Phi is None or residual > 0.1 * previous:
            Phi, Psi = _variational_map(f, xi, u0, settings, counts)
            at = (u0.copy(), xi.copy())
        previous = residual
        du, dxi = _newton_step(f, u0, R, Phi, Psi)
        step = float(np.max(np.abs(np.concatenate([du, dxi]))))
        # Damped Newton (periodic.damped_step): bounded moves, pulled back into the domain.
        trial, scale = damped_step(f, u0, du, np.abs(du), limit, lambda trial: trial[:, None])
        u0, xi = trial, xi + scale * dxi
        # The Newton correction, as the collocation's: the period map's residual alone does not
        # bound the distance to the orbit where a multiplier is near 1 (it is (1 - mu) times it).
        if step < settings.tol and scale == 1.0:
            break
    else:
        raise OrbitError(f"Newton on the period map did not converge in {settings.max_iter} "
                         f"iterations (last correction {step:.3g}, residual {residual:.3g}); the "
                         "orbit may not exist or be unstable, or the arms may leave a shape mode "
                         "free (a multiplier near 1): start from a nearby orbit "
                         "(mjswim.models.orbit.continuation) or try a smaller amplitude")
    multipliers = np.zeros(0, complex)
    if floquet:
        if at is None or not (np.array_equal(at[0], u0) and np.array_equal(at[1], xi)):
            Phi, Psi = _variational_map(f, xi, u0, settings, counts)
        multipliers = largest_first(np.linalg.eigvals(Phi))
    else:
        Phi = None
    path, drift = _final_period(f, xi, u0, settings, counts)
    stats = SolverStats("shooting", iteration, step, counts["rhs"], counts["jacobian"])
    return PeriodicSolution(path=path, reference=np.asarray(f.reference, float).copy(), drift=drift,
                            quadrature_names=tuple(f.quadrature_names), group_velocity=xi,
                            floquet_multipliers=multipliers, monodromy_matrix=Phi, solver=stats,
                            field=f)


def _final_period(f, xi, u0, settings, counts):
    """The converged period at the final tolerance, with the quadrature rates: (DensePath,
    drift = the rates' integrals)."""
    n, q = f.n, len(f.quadrature_names)
    co = CoMoving(f, xi)

    def fun(t, z):
        col = z[:n, None]
        f.check(col)
        counts["rhs"] += 1
        tt = np.array([t])
        F = co.rhs(tt, col)
        rates, _ = f.quadratures(tt, col, F)
        return np.concatenate([F[:, 0], rates[:, 0]])

    sol = _integrate(fun, np.concatenate([u0, np.zeros(q)]), settings.final_rtol,
                     settings.final_atol, dense=True)
    return DensePath(f, co, sol.sol), sol.y[n:, -1].copy()


class DensePath:
    """The co-moving deviation of a shooting orbit: LSODA's dense output over ``[0, 2 pi]`` of
    the state and of the quadrature rates' integrals (a :class:`~mjswim.models.periodic.Path`)."""

    def __init__(self, f: PeriodicField, co: CoMoving, dense):
        self.field, self._co, self._dense = f, co, dense

    def deviation(self, t, derivative: int = 0) -> np.ndarray:
        scalar = np.ndim(t) == 0
        tt = np.atleast_1d(np.asarray(t, float))
        u = self._dense(tt)[:self.field.n]
        if derivative == 1:
            u = self._co.rhs(tt, u)
        elif derivative != 0:
            raise ValueError(f"derivative={derivative!r}: a dense output gives 0 or 1")
        return u[:, 0] if scalar else u

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(u, Q)`` at times ``t`` in [0, 2 pi] (:meth:`PeriodicSolution.sample`): the rates'
        integrals from the dense output, the potentials at the sampled states."""
        n = self.field.n
        tt = np.concatenate([[0.0], np.asarray(t, float)])
        z = self._dense(tt)
        u = z[:n]
        _, pot = self.field.quadratures(tt, u, self._co.rhs(tt, u))
        Q = z[n:] + pot
        return u[:, 1:], Q[:, 1:] - Q[:, :1]


__all__ = ["solve", "DensePath", "METHOD"]

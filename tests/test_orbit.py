"""The orbit solvers: Fourier collocation against shooting, convergence, both ends of omega,
Floquet multipliers, continuation, both solvers on fields with closed-form orbits, a forcing
beyond the collocation's resolution, and the one orbit record."""

import math

import numpy as np
import pytest

from conftest import fitted_order
from mjswim.models import collocation, orbit, periodic
from mjswim import hydro
from mjswim.errors import OrbitError, ParameterError
from mjswim.forcing import Forcing, table_forcing
from mjswim.params import preset, table1
from mjswim.models.reduced import (CollocationField, ReducedModel, arm_mobility_many, continuation,
                                   periodic_orbit)
from mjswim.settings import OrbitSettings
from mjswim.models.theory import leading_order

EPS = 0.7
SHOOTING = OrbitSettings(solver="shooting")


def _at(table, omega):
    p, f = table
    return p.at_frequency(omega), f


# -- the fast path against the pointwise model ----------------------------------------------------

@pytest.mark.parametrize("mobility", ["oseen", "rpy", "stokes"])
def test_batched_mobility_is_hydro_pointwise(mobility):
    rng = np.random.default_rng(1)
    L1, L2 = 0.3 + 0.4 * rng.random(7), 0.3 + 0.4 * rng.random(7)
    G, w, dG = arm_mobility_many(L1, L2, 0.1, mobility)
    for k in range(7):
        G0, w0 = hydro.arm_mobility(L1[k], L2[k], 0.1, 1.0, mobility)
        dG0, _ = hydro.arm_mobility_derivatives(L1[k], L2[k], 0.1, 1.0, mobility)
        assert np.allclose(G[k], G0, rtol=1e-14, atol=1e-15)
        assert np.allclose(w[k], w0, rtol=1e-14, atol=1e-15)
        assert np.allclose(dG[:, k], dG0, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("mobility", ["oseen", "rpy"])
def test_collocation_field_is_the_reduced_model(table, mobility):
    """Tier 2: the vectorised field in deviations against ReducedModel point by point."""
    p, f = table
    model = ReducedModel(p, f, EPS, mobility)
    fld = CollocationField(model)
    rng = np.random.default_rng(2)
    m = 9
    t = 2 * math.pi * rng.random(m)
    u = 0.1 * rng.standard_normal((model.n, m))
    F, J = fld.linearise(t, u)
    du = rng.standard_normal((model.n, m))
    rates, pot = fld.quadratures(t, u, du)
    c0 = hydro.paper_velocity_coefficients(p.lambda1, p.lambda2, p.alpha)
    ce0 = hydro.mean_velocity_one_form(p.lambda1, p.lambda2, p.alpha, 1.0, mobility)
    for k in range(m):
        y = model.rest + u[:, k]
        assert np.allclose(F[:, k], model.rhs(t[k], y), rtol=1e-13, atol=1e-14)
        assert np.allclose(J[k], model.jacobian(t[k], y), rtol=1e-13, atol=1e-14)
        # the rates with du = y' are the pointwise quadrature rates less c(rest) . Lambda'
        dy, q = model.quadrature_rates(t[k], y)
        r, _ = fld.quadratures(t[k:k + 1], u[:, k:k + 1], dy[:, None])
        assert r[0, 0] + c0 @ dy[:2] == pytest.approx(q[0], rel=1e-12, abs=1e-15)
        assert r[1, 0] + ce0 @ dy[:2] == pytest.approx(q[1], rel=1e-12, abs=1e-15)
        assert r[2, 0] == pytest.approx(q[2], rel=1e-12, abs=1e-15)
        assert pot[0, k] == pytest.approx(c0 @ u[:2, k]) and pot[2, k] == 0.0
    # and the analytic Jacobian against central differences of the field
    h = 1e-6
    for j in range(model.n):
        e = np.zeros((model.n, 1))
        e[j] = h
        fd = (fld.rhs(t[:1], u[:, :1] + e) - fld.rhs(t[:1], u[:, :1] - e))[:, 0] / (2 * h)
        assert np.allclose(J[0][:, j], fd, rtol=1e-7, atol=1e-7)


# -- against the shooting solver ------------------------------------------------------------------

@pytest.mark.parametrize("omega", [1.0, 100.0])
def test_collocation_agrees_with_shooting(table, omega):
    p, f = _at(table, omega)
    col = periodic_orbit(p, f, EPS)
    sh = periodic_orbit(p, f, EPS, settings=SHOOTING)
    assert col.solver.name == "collocation" and sh.solver.name == "shooting"
    # shooting integrates with rtol 1e-11 (quadratures 1e-12) and stops at a residual of 1e-10
    for name in ("delta_x", "delta_x_paper", "work"):
        assert getattr(col, name) == pytest.approx(getattr(sh, name), rel=1e-9), name
    assert np.allclose(col.solution.state(0.0), sh.solution.state(0.0), atol=1e-9)
    assert np.max(np.abs(col.Lambda - sh.Lambda)) < 1e-9
    assert np.max(np.abs(col.tau - sh.tau)) < 1e-9
    assert np.max(np.abs(col.xi - sh.xi)) < 1e-10
    assert np.max(np.abs(col.xi_paper - sh.xi_paper)) < 1e-10
    assert np.max(np.abs(col.positions - sh.positions)) < 1e-9
    assert np.max(np.abs(col.velocities - sh.velocities)) < 1e-9
    # Floquet multipliers, largest first in both (those below 1e-15 are round-off in both); the
    # shooting solver's monodromy is integrated at variational_rtol = 1e-8
    assert np.max(np.abs(col.floquet_multipliers - sh.floquet_multipliers)) < 1e-8
    for at in ("lengths_at", "tensions_at", "positions_at", "velocities_at"):
        assert np.allclose(getattr(col, at)(1.0), getattr(sh, at)(1.0), atol=1e-9), at


def test_misspelt_solver_is_a_parameter_error():
    p, f = table1(), table_forcing("two-muscle")
    with pytest.raises(ParameterError, match="solver='shoting': choose one of collocation, shooting"):
        periodic_orbit(p, f, 0.3, settings=OrbitSettings(solver="shoting"))
    with pytest.raises(ParameterError, match="modes"):
        OrbitSettings(modes=0)
    assert OrbitSettings().solver == "collocation"


# -- convergence ----------------------------------------------------------------------------------

def test_error_falls_geometrically_with_the_harmonics(table):
    """Spectral accuracy: log(error) is linear in the number of harmonics, not in its log."""
    p, f = table
    ref = periodic_orbit(p, f, EPS, settings=OrbitSettings(modes=40))
    modes = np.arange(4, 13, 2)
    err_loop, err_dx = [], []
    for k in modes:
        o = periodic_orbit(p, f, EPS, settings=OrbitSettings(modes=int(k), tail_tol=1.0))
        assert o.solver.modes == k               # tail_tol = 1: no refinement
        err_loop.append(np.max(np.abs(o.Lambda - ref.Lambda)))
        err_dx.append(max(abs(getattr(o, dx) / getattr(ref, dx) - 1) for dx in ("delta_x", "delta_x_paper")))
    slope, intercept = np.polyfit(modes, np.log(err_loop), 1)
    resid = np.log(err_loop) - (slope * modes + intercept)
    # measured: the loop error falls by e^1.7 ~ 5.5 per harmonic for both tables
    assert slope < -1.5 and np.max(np.abs(resid)) < 0.5
    # an algebraic rate would show a straight line in log-log instead: its slope keeps growing
    assert fitted_order(modes[-3:], err_loop[-3:]) < 1.5 * fitted_order(modes[:3], err_loop[:3])
    # the metrics converge faster still (they are quadratic in the loop): 1e-13 by 10 harmonics
    assert err_dx[3] < 1e-12
    # and the adaptive default stops where the spectrum has decayed to tail_tol
    auto = periodic_orbit(p, f, EPS)
    assert auto.solver.tail <= OrbitSettings().tail_tol
    assert auto.delta_x == pytest.approx(ref.delta_x, rel=1e-13)
    assert auto.delta_x_paper == pytest.approx(ref.delta_x_paper, rel=1e-13)


# -- both ends of omega ---------------------------------------------------------------------------

def _relative_to_leading_order(p, f, eps):
    th = leading_order(p, f)
    o = periodic_orbit(p, f, eps)
    return (o.delta_x_paper / (th.delta_x_paper_per_eps2 * eps**2) - 1,
            o.delta_x / (th.delta_x_per_eps2 * eps**2) - 1,
            o.work / (th.work_per_eps2 * eps**2) - 1)


def test_high_omega_drift_is_the_leading_order_plus_its_eps4_term(table):
    """At omega = 1e4 the arms move by 4e-4 and delta_x is 1e-12, far below what a period map
    to 1e-10 can resolve.  Here delta_x - LO is the eps^4 term: it scales as eps^2 relative to
    LO (fitted order 2 over three eps) and is ~1e-8 of it, so the round-off left is well below."""
    p, f = _at(table, 1e4)
    eps = np.array([0.175, 0.35, 0.7])
    rel = np.array([_relative_to_leading_order(p, f, e) for e in eps])
    for col in range(2):                        # paper's velocity, exact Oseen mean
        assert fitted_order(eps, rel[:, col]) == pytest.approx(2.0, abs=0.02)
        assert 0 < abs(rel[-1, col]) < 1e-7
        # an eps^2 law through the largest eps predicts the others to 1e-11 of LO: the eps^6
        # term is ~1e-16 of LO here, so that is the accuracy of delta_x itself
        assert np.max(np.abs(rel[:, col] - rel[-1, col] * (eps / eps[-1]) ** 2)) < 1e-11
    # the relative eps^4 term shrinks as omega^-2 (the loop's amplitude ~ 1/omega)
    p3, _ = _at(table, 1e3)
    r3 = _relative_to_leading_order(p3, f, 0.7)[0]
    assert r3 / rel[-1, 0] == pytest.approx(100.0, rel=0.02)


def test_low_omega_orbit_is_quasi_static(table):
    """omega = 1e-4: relaxation rates ~1e4, multipliers below 1e-90, and the shooting solver
    would need minutes.  The muscle arms follow the quasi-static balance of the springs,
    Lambda_i - lambda_i = -Js_i sigma_i / (Jp_i K_i), with an O(omega) lag."""
    p0, f = table
    omegas = np.array([1e-4, 2e-4, 4e-4])
    dev, dx, work = [], [], []
    for w in omegas:
        p = p0.at_frequency(w)
        o = periodic_orbit(p, f, EPS)
        sig = EPS * f.sigma_tilde(o.t)
        worst = 0.0
        for i in p.muscle_arms:
            quasi = -p.Js[i] * sig[i] / (p.Jp[i] * p.K[i])
            u = o.Lambda[i] - p.lambdas[i]
            worst = max(worst, np.max(np.abs(u - quasi)) / np.max(np.abs(quasi)))
        dev.append(worst)
        dx.append(o.delta_x)
        work.append(o.work)
        assert np.max(np.abs(o.floquet_multipliers)) < 1e-90
        # bounded cost: the same harmonics and no more Newton iterations than at omega = 1
        assert o.solver.modes == OrbitSettings().modes and o.solver.newton_iterations <= 4
    assert dev[0] < 1e-3
    assert fitted_order(omegas, dev) == pytest.approx(1.0, abs=0.05)
    # the exponents of the low-frequency asymptotics (ERRATA.md): delta_x ~ omega^3, W ~ omega^2
    assert fitted_order(omegas, dx) == pytest.approx(3.0, abs=0.01)
    assert fitted_order(omegas, work) == pytest.approx(2.0, abs=0.01)
    # and the leading order is exact to the eps^4 term, ~1e-9 relative here
    rel = _relative_to_leading_order(p0.at_frequency(1e-4), f, EPS)
    assert max(abs(r) for r in rel) < 1e-8


# -- Floquet multipliers --------------------------------------------------------------------------

def test_floquet_multipliers_converge_in_the_radau_steps(table):
    p, f = table
    orb = periodic_orbit(p, f, EPS)
    fld, u = orb.solution.field, orb.solution.path.u
    ref = collocation.floquet_multipliers(fld, u, 512)
    steps = np.array([16, 32, 64])
    err = [np.max(np.abs(collocation.floquet_multipliers(fld, u, s) - ref)) for s in steps]
    # three-stage Radau IIA: order 5 (measured 4.9 for both tables)
    assert fitted_order(steps, err) == pytest.approx(-5.0, abs=0.4)
    assert err[-1] < 1e-10
    assert np.max(np.abs(orb.floquet_multipliers - ref)) == err[-1]


def test_floquet_multipliers_tend_to_exp_of_the_eigenvalues(table):
    p, f = table
    orb = periodic_orbit(p, f, 1e-4)
    expected = np.exp(2 * math.pi * leading_order(p, f).eigenvalues)
    expected = expected[np.argsort(-np.abs(expected))]
    # the orbit's Jacobian differs from A by O(eps); Radau's error at 64 steps is ~1e-11
    assert np.allclose(orb.floquet_multipliers, expected, rtol=1e-6, atol=1e-10)


# -- continuation ---------------------------------------------------------------------------------

def test_continuation_reproduces_independent_solves(table):
    p0, f = table
    omegas = [0.5, 0.7, 1.0, 1.4, 2.0]
    steps = list(continuation(lambda w: ReducedModel(p0.at_frequency(w), f, EPS), omegas))
    assert [s.value for s in steps] == omegas and all(s.ok for s in steps)
    iterations = []
    for s in steps:
        alone = periodic_orbit(p0.at_frequency(s.value), f, EPS)
        for name in ("delta_x", "delta_x_paper", "work"):
            assert getattr(s.solution, name) == pytest.approx(getattr(alone, name), rel=1e-12)
        assert np.max(np.abs(s.solution.Lambda - alone.Lambda)) < 1e-12
        iterations.append((s.solution.solver.newton_iterations, alone.solver.newton_iterations))
    # from the secant the later orbits need fewer Newton iterations than from rest
    assert all(cont < rest for cont, rest in iterations[2:])


def test_continuation_reports_a_lost_value_and_goes_on():
    p, f = table1(), table_forcing("two-muscle")
    steps = list(continuation(lambda e: ReducedModel(p, f, e), [0.5, 3.0, 0.6]))
    assert steps[0].ok and not steps[1].ok and steps[2].ok
    assert "overlap" in str(steps[1].error) or "converge" in str(steps[1].error)
    assert steps[2].solution.delta_x == pytest.approx(periodic_orbit(p, f, 0.6).delta_x, rel=1e-12)
    bad = list(continuation(lambda e: ReducedModel(p, f, e), [-1.0]))
    assert isinstance(bad[0].error, ParameterError)


def test_shooting_continuation_starts_from_the_neighbour(table):
    p, f = table
    steps = list(continuation(lambda e: ReducedModel(p, f, e), [0.3, 0.35], SHOOTING))
    assert all(s.ok and s.solution.solver.name == "shooting" for s in steps)
    alone = periodic_orbit(p, f, 0.35, settings=SHOOTING)
    assert steps[1].solution.delta_x == pytest.approx(alone.delta_x, rel=1e-9)
    assert steps[1].solution.solver.newton_iterations < alone.solver.newton_iterations


# -- the solver on its own ------------------------------------------------------------------------

class Relaxation:
    """u' = -a u + cos t: the orbit (a cos t + sin t)/(1 + a^2), multiplier exp(-2 pi a)."""

    n = 1
    reference = np.zeros(1)
    max_harmonic = 1
    quadrature_names = ("u2", "u")
    max_step = np.array([math.inf])

    def __init__(self, a):
        self.a = a

    def rhs(self, t, u):
        return -self.a * u + np.cos(t)

    def linearise(self, t, u):
        return self.rhs(t, u), np.full((len(t), 1, 1), -self.a)

    def quadratures(self, t, u, du):
        # int u^2 (a rate) and int u' (all in the potential: it integrates to u(t) - u(0))
        return np.array([u[0] ** 2, np.zeros(len(t))]), np.array([np.zeros(len(t)), u[0]])

    def check(self, u):
        pass


# Per solver: relative accuracy of the state and of the drift, and of the multiplier with its
# absolute floor (collocation: round-off; shooting: LSODA at final_rtol 1e-12, the monodromy at
# variational_rtol 1e-8 and atol 1e-10).  a = 1e6 is for the collocation, whose cost and accuracy
# do not depend on the stiffness; shooting is checked on a stiff field at a = 30.
CLOSED_FORM = {("collocation", 0.3): (1e-12, 1e-12, 1e-9, 0.0),
               ("collocation", 1e6): (1e-12, 1e-12, 0.0, 1e-200),   # Radau damps it by ~1/(h a)
               ("shooting", 0.3): (1e-10, 1e-10, 1e-7, 0.0),
               ("shooting", 30.0): (1e-10, 1e-9, 0.0, 1e-9)}


@pytest.mark.parametrize("solver, a", sorted(CLOSED_FORM))
def test_a_field_with_a_closed_form_orbit(solver, a):
    state_tol, drift_tol, mult_rel, mult_abs = CLOSED_FORM[solver, a]
    sol = orbit.solve(Relaxation(a), OrbitSettings(modes=4, solver=solver))
    assert sol.solver.name == solver
    t = np.linspace(0, 2 * math.pi, 9)
    exact = (a * np.cos(t) + np.sin(t)) / (1 + a * a)
    scale = 1 / math.sqrt(1 + a * a)                       # the orbit's amplitude
    assert np.allclose(sol.deviation(t)[0], exact, rtol=0, atol=state_tol * scale)
    assert sol.drift[0] == pytest.approx(math.pi / (1 + a * a), rel=drift_tol)
    u, Q = sol.sample(t)
    assert np.allclose(Q[1], exact - exact[0], rtol=0, atol=state_tol * scale)
    # Q_0(t) = int_0^t u^2, in closed form
    c = 1 / (1 + a * a)
    ts, tc = np.sin(2 * t) / 2, (1 - np.cos(2 * t)) / 2
    q0 = c * c * (a * a * (t / 2 + ts / 2) + (t / 2 - ts / 2) + 2 * a * tc / 2)
    assert np.allclose(Q[0], q0, rtol=max(1e-10, drift_tol), atol=1e-16)
    # a later period adds the drift (2 pi is the first period's end: the path's own, which for
    # shooting is its start moved by the last residual)
    later = sol.sample(t[1:] + 2 * math.pi)[1]
    assert later == pytest.approx(Q[:, 1:] + sol.drift[:, None], rel=1e-12, abs=1e-15)
    assert sol.sample([2 * math.pi])[1][:, 0] == pytest.approx(sol.drift, rel=0, abs=state_tol * scale)
    assert sol.floquet_multipliers[0] == pytest.approx(math.exp(-2 * math.pi * a), rel=mult_rel, abs=mult_abs)
    # linear: the first Newton step lands on the orbit, the second confirms it
    assert sol.solver.newton_iterations == 2
    assert sol.solver.modes == (4 if solver == "collocation" else 0)


def test_pointwise_functions_give_the_vectorised_field(table):
    """A model written point by point (as the bead model is) solved through Pointwise."""
    p, f = table
    model = ReducedModel(p, f, EPS)
    fast = collocation.solve(CollocationField(model))

    def quadratures(t, y, dy):
        _, q = model.quadrature_rates(t, y)
        return np.array([q[2]]), np.zeros(1)      # the work; the drifts need care, not tested here
    slow = collocation.solve(periodic.Pointwise(model.rhs, model.jacobian, model.rest, max_harmonic=1,
                                                quadratures=quadratures, quadrature_names=("work",),
                                                max_step=CollocationField(model).max_step))
    assert slow.solver.modes == fast.solver.modes
    assert np.max(np.abs(slow.path.u - fast.path.u)) < 1e-12
    assert slow.drift[0] == pytest.approx(fast.drift[2], rel=1e-10)
    assert np.max(np.abs(slow.floquet_multipliers - fast.floquet_multipliers)) < 1e-12


def test_guesses_of_every_kind(table):
    p, f = table
    model = ReducedModel(p, f, EPS)
    base = collocation.solve(CollocationField(model))
    for guess in (base, base.state(collocation.nodes(10)), base.state(0.0)):
        sol = collocation.solve(CollocationField(model), guess=guess)
        assert sol.drift == pytest.approx(base.drift, rel=1e-12)
    with pytest.raises(collocation.OrbitError, match="guess"):
        collocation.solve(CollocationField(model), guess=np.zeros((model.n, 4)))


def test_unresolved_orbit_is_an_error_that_says_what_to_change():
    p, f = table1(), table_forcing("two-muscle")
    with pytest.raises(collocation.OrbitError, match="max_modes"):
        periodic_orbit(p, f, EPS, settings=OrbitSettings(modes=4, max_modes=6))


def test_costs_do_not_grow_with_stiffness():
    """Counts, not times: the evaluations per orbit from omega = 1e-4 to 1e4 stay within 3x."""
    p0, f = table1(), table_forcing("two-muscle")
    costs = [periodic_orbit(p0.at_frequency(w), f, EPS).solver.jacobian_evaluations
             for w in (1e-4, 1e-2, 1.0, 1e2, 1e4)]
    assert max(costs) / min(costs) < 3.0
    assert preset("two-muscle") == table1()


# -- relative periodic orbits (a state that comes back up to a symmetry) --------------------------

def _spinning_point(a: float, b: float, v: float, k: float):
    """A point in the plane turned about the origin at the rate a + b cos t while its log radius
    rho relaxes at rate k under a push v sin t: y' = (a + b cos t) J y + (v sin t - k rho) y.
    Rotations about the origin are its symmetry; rho = v (k sin t - cos t) / (1 + k^2) on the
    orbit and the angle grows by a t + b sin t, so xi = a."""
    J = np.array([[0.0, -1.0], [1.0, 0.0]])

    def rhs(t, y):
        rho = math.log(math.hypot(*y))
        return (a + b * math.cos(t)) * (J @ y) + (v * math.sin(t) - k * rho) * y

    def jacobian(t, y):
        rho = math.log(math.hypot(*y))
        return ((a + b * math.cos(t)) * J + (v * math.sin(t) - k * rho) * np.eye(2)
                - k * np.outer(y, y) / (y @ y))

    return periodic.Pointwise(rhs, jacobian, [1.0, 0.0], max_harmonic=1, symmetry=([J], [[0.0, 0.0]]))


@pytest.mark.parametrize("solver, tol", [("collocation", 1e-12), ("shooting", 1e-9)])
def test_a_relative_periodic_orbit_in_closed_form(solver, tol):
    """Both solvers on the same co-moving formulation (unknowns w and xi, one phase condition
    per generator): the shooting solver needs no gauge code of its own."""
    a, b, v, k = 0.3, 0.5, 0.2, 0.7
    sol = orbit.solve(_spinning_point(a, b, v, k), OrbitSettings(modes=16, solver=solver))
    assert sol.group_velocity == pytest.approx([a], rel=tol)
    t = np.linspace(0.0, 2 * math.pi, 7)
    y = np.array([sol.lab_state(tk) for tk in t])
    rho = np.log(np.hypot(y[:, 0], y[:, 1]))
    assert np.allclose(rho, v * (k * np.sin(t) - np.cos(t)) / (1 + k * k), atol=tol)
    angle = np.unwrap(np.arctan2(y[:, 1], y[:, 0]))
    assert np.allclose(angle - angle[0], a * t + b * np.sin(t), atol=tol)
    # Over a period the lab state turns by 2 pi a: exp(2 pi xi) is that rotation.
    M = periodic.group_matrix(sol.field, sol.group_velocity, 2 * math.pi)
    c, s = math.cos(2 * math.pi * a), math.sin(2 * math.pi * a)
    assert np.allclose(M[:2, :2], [[c, -s], [s, c]], atol=tol)
    # The co-moving monodromy: 1 along the symmetry, exp(-2 pi k) for the radius.
    assert np.abs(sol.floquet_multipliers) == pytest.approx([1.0, math.exp(-2 * math.pi * k)],
                                                            rel=1e-8 if solver == "collocation" else 1e-6)


def test_a_symmetry_of_the_wrong_shape_is_refused():
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    with pytest.raises(OrbitError, match=r"\(p, 2, 2\) and \(p, 2\)"):
        periodic.Pointwise(lambda t, y: J @ y, lambda t, y: J, [1.0, 0.0], max_harmonic=1,
                           symmetry=([J], [[0.0, 0.0, 0.0]]))


def test_orbits_solved_in_threads_are_the_serial_ones_to_the_last_bit():
    """BLAS runs on one thread during every solve, whichever thread solves (OpenBLAS's split of
    an LU over its threads changes the rounding, and depends on whether its pool is busy)."""
    import threading

    p0, f = table1(), table_forcing("two-muscle")
    omegas = (0.5, 2 / 3, 5 / 6, 1.0)
    serial = {w: periodic_orbit(p0.at_frequency(w), f, EPS).delta_x for w in omegas}
    for _ in range(3):
        found: dict = {}

        def solve(ws):
            for w in ws:
                found[w] = periodic_orbit(p0.at_frequency(w), f, EPS).delta_x

        threads = [threading.Thread(target=solve, args=(omegas[k::2],)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert found == serial
    assert periodic._BLAS["inside"] == 0         # the limit is lifted again
    # The limit holds in a thread that is not the first to have set one (threadpoolctl's own
    # limits would not act there).
    from threadpoolctl import threadpool_info

    seen = []

    def inside():
        with periodic.one_blas_thread():
            seen.extend(i["num_threads"] for i in threadpool_info() if i["internal_api"] == "openblas")

    t = threading.Thread(target=inside)
    t.start()
    t.join()
    assert seen and set(seen) == {1}


# -- a forcing beyond the collocation's resolution ------------------------------------------------

def test_a_forcing_harmonic_beyond_the_default_resolution_is_resolved():
    """Harmonic 40 on arm 1, above the 16 harmonics the collocation starts with by default: on
    33 nodes it would alias onto harmonic 7.  The field declares it (max_harmonic), the solve
    starts with at least twice as many harmonics and the multipliers' Radau steps per period of
    it; collocation then equals shooting, which integrates the forcing as it is."""
    p, j = table1(), 40
    f = Forcing(arm1=((j, 1.0, 0.0),), arm2=((1, 0.25, 0.0),))
    assert CollocationField(ReducedModel(p, f, EPS)).max_harmonic == j
    col = periodic_orbit(p, f, EPS)
    sh = periodic_orbit(p, f, EPS, settings=SHOOTING)
    assert col.solver.modes >= 2 * j and col.solver.tail <= OrbitSettings().tail_tol
    for name in ("delta_x", "delta_x_paper", "work"):
        assert getattr(col, name) == pytest.approx(getattr(sh, name), rel=1e-9), name
    assert np.max(np.abs(col.Lambda - sh.Lambda)) < 1e-9
    assert np.max(np.abs(col.floquet_multipliers - sh.floquet_multipliers)) < 1e-8


@pytest.mark.parametrize("j", [200, 1000])
def test_a_forcing_beyond_max_modes_is_refused_not_aliased(j):
    """Before, harmonic 200 (1000) on arm 1 gave delta_x = 7.7e-4 (-3.35e-4) on Table 1 and the
    swimmer file's route +5.76e-3 (+7.31e-5): the forcing aliased onto a low harmonic at the 16
    harmonics the solve started with, and nothing in the spectrum said so.  Now the collocation
    refuses, saying what to change, before any Newton step."""
    from mjswim.models import beads
    from mjswim.swimmers import load_swimmer, swimmer_from_dict

    f = Forcing(arm1=((j, 1.0, 0.0),), arm2=((1, 0.25, 0.0),))
    with pytest.raises(OrbitError, match=rf"harmonic {j}.*solver='shooting'.*OrbitSettings.max_modes"):
        periodic_orbit(table1(), f, EPS)
    data = load_swimmer("table1").as_dict()
    data["arms"][0]["forcing"] = [[j, 1.0, 0.0]]
    with pytest.raises(OrbitError, match=rf"harmonic {j}.*solver='shooting'"):
        beads.periodic_orbit(swimmer_from_dict(data), EPS)
    # the limit is the settings': twice the harmonic must fit in max_modes
    fld = CollocationField(ReducedModel(table1(), f, EPS))
    assert collocation.starting_modes(fld, OrbitSettings(max_modes=2 * j)) == 2 * j


def test_a_field_must_declare_its_forcing_harmonic():
    class Undeclared(Relaxation):
        max_harmonic = None

    with pytest.raises(OrbitError, match="must declare max_harmonic"):
        orbit.solve(Undeclared(0.3))


# -- the record -----------------------------------------------------------------------------------

def test_the_record_is_one_period_of_three_spheres_on_the_x_axis(table):
    p, f = table
    o = periodic_orbit(p, f, EPS)
    S = OrbitSettings().samples
    assert o.model == "reduced" and o.params == p and o.forcing == f and o.eps == EPS
    assert o.t.shape == (S,) and o.positions.shape == (S, 3, 3) and o.lengths.shape == (S, 2)
    assert o.spec.positions.mean(axis=0) == pytest.approx(np.zeros(3), abs=1e-15)
    assert np.all(o.positions[:, :, 1:] == 0.0) and o.dimension == 1 and o.periodic
    # centroid 0 at t* = 0, the lengths between the spheres, the exact mean's centroid
    assert o.xi[0] == pytest.approx(0.0, abs=1e-15) and o.xi_paper[0] == 0.0
    assert np.allclose(np.diff(o.positions[:, :, 0], axis=1), o.lengths, rtol=0, atol=1e-15)
    assert o.xi[-1] - o.xi[0] == pytest.approx(o.delta_x, rel=1e-12)
    assert o.xi_paper[-1] == pytest.approx(o.delta_x_paper, rel=1e-12)
    assert o.displacement == pytest.approx([o.delta_x, 0, 0]) and o.distance == abs(o.delta_x)
    assert o.angle == 0.0 and o.Lambda.shape == (2, S) and np.array_equal(o.tau, o.tensions.T)
    # per period: W / distance, Lighthill's efficiency, and the same from the paper's formula
    assert o.zeta == pytest.approx(o.work / abs(o.delta_x))
    assert o.eta == pytest.approx(9 * p.alpha * o.delta_x**2 / o.work)
    assert o.zeta_paper == pytest.approx(o.work / abs(o.delta_x_paper))
    assert o.eta_paper == pytest.approx(9 * p.alpha * o.delta_x_paper**2 / o.work)
    # the velocities are the positions' derivative (central differences on 401 samples: ~1e-6)
    dt = o.t[1] - o.t[0]
    central = (o.positions[2:] - o.positions[:-2]) / (2 * dt)
    assert np.max(np.abs(central - o.velocities[1:-1])) < 1e-5
    assert np.allclose(o.velocities[:, :, 0].mean(axis=1), np.gradient(o.xi, dt), atol=1e-4)
    # dense access is the samples between them, and a later period the first moved by delta_x
    k = 123
    assert np.allclose(o.positions_at(o.t[k]), o.positions[k], atol=1e-14)
    assert np.allclose(o.velocities_at(o.t[k]), o.velocities[k], atol=1e-14)
    assert np.allclose(o.lengths_at(o.t[k]), o.lengths[k], atol=1e-14)
    assert np.allclose(o.tensions_at(o.t[k]), o.tensions[k], atol=1e-14)
    P, V, L, T = o.samples_at(o.t[[k, k + 1]])          # all four at once, times stacked
    for got, want in ((P, o.positions), (V, o.velocities), (L, o.lengths), (T, o.tensions)):
        assert np.allclose(got, want[[k, k + 1]], atol=1e-14)
    later = o.positions_at(o.t[k] + 2 * math.pi)
    assert np.allclose(later, o.positions[k] + o.displacement, atol=1e-14)


def test_the_record_has_one_strict_json_form():
    import json

    o = periodic_orbit(table1(), table_forcing("two-muscle"), EPS)
    d = json.loads(json.dumps(o.as_dict(), allow_nan=False))
    assert d["model"] == "reduced" and d["delta_x"] == o.delta_x and d["delta_x_paper"] == o.delta_x_paper
    assert d["zeta"] == o.zeta and d["eta_paper"] == o.eta_paper and d["params"] == table1().as_dict()
    assert d["solver"]["name"] == "collocation" and d["settings"] == OrbitSettings().as_dict()
    assert [complex(*m) for m in d["floquet_multipliers"]] == list(o.floquet_multipliers)
    assert d["swimmer"] == o.spec.as_dict() and len(d["displacement"]) == 3
    samples = json.loads(json.dumps(o.samples_dict(), allow_nan=False))
    assert np.array(samples["positions"]).shape == o.positions.shape and samples["xi"][0] == o.xi[0]
    # a swimmer that does not move (no stroke): zeta is infinite, eta undefined, null in JSON
    from mjswim.models.passive_arm import PassiveArmParams
    from mjswim.models.passive_arm import periodic_orbit as passive_orbit

    still = passive_orbit(PassiveArmParams(d2=0.0))
    assert still.delta_x == 0.0 and still.zeta == math.inf and math.isnan(still.eta)
    d = json.loads(json.dumps(still.as_dict(), allow_nan=False))
    assert d["zeta"] is None and d["eta"] is None and d["model"] == "passive-arm"

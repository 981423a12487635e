"""The Fourier collocation orbit solver: against shooting, convergence, both ends of omega,
Floquet multipliers, continuation, and the solver on a field with a closed-form orbit."""

import math

import numpy as np
import pytest

from conftest import fitted_order
from mjswim.models import collocation
from mjswim import hydro
from mjswim.errors import ParameterError
from mjswim.forcing import table_forcing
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
    assert col.solver == "collocation" and sh.solver == "shooting"
    # shooting integrates with rtol 1e-11 (quadratures 1e-12) and stops at a residual of 1e-10
    for name in ("delta_x", "delta_x_oseen", "work"):
        assert getattr(col, name) == pytest.approx(getattr(sh, name), rel=1e-9), name
    assert np.allclose(col.y0, sh.y0, atol=1e-9)
    assert np.max(np.abs(col.Lambda - sh.Lambda)) < 1e-9
    assert np.max(np.abs(col.tau - sh.tau)) < 1e-9
    assert np.max(np.abs(col.xi - sh.xi)) < 1e-10
    assert np.max(np.abs(col.xi_oseen - sh.xi_oseen)) < 1e-10
    # Floquet multipliers, largest first in both (those below 1e-15 are round-off in both)
    assert np.max(np.abs(col.floquet_multipliers - sh.floquet_multipliers)) < 1e-9
    L, tau = col.state_at(1.0)
    L_sh, tau_sh = sh.state_at(1.0)
    assert np.allclose(L, L_sh, atol=1e-9) and np.allclose(tau, tau_sh, atol=1e-9)


def test_misspelt_solver_is_a_parameter_error():
    p, f = table1(), table_forcing("two-muscle")
    with pytest.raises(ParameterError, match="solver='shoting': choose one of collocation, shooting"):
        periodic_orbit(p, f, 0.3, solver="shoting")
    with pytest.raises(ParameterError, match="modes"):
        OrbitSettings(modes=0)
    assert OrbitSettings().solver == "collocation"


# -- convergence ----------------------------------------------------------------------------------

def test_error_falls_geometrically_with_the_harmonics(table):
    """Spectral accuracy: log(error) is linear in the number of harmonics, not in its log."""
    p, f = table
    ref = periodic_orbit(p, f, EPS, modes=40)
    modes = np.arange(4, 13, 2)
    err_loop, err_dx = [], []
    for k in modes:
        o = periodic_orbit(p, f, EPS, settings=OrbitSettings(modes=int(k), tail_tol=1.0))
        assert o.modes == k                      # tail_tol = 1: no refinement
        err_loop.append(np.max(np.abs(o.Lambda - ref.Lambda)))
        err_dx.append(abs(o.delta_x / ref.delta_x - 1))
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
    assert auto.solution.tail <= OrbitSettings().tail_tol
    assert auto.delta_x == pytest.approx(ref.delta_x, rel=1e-13)


# -- both ends of omega ---------------------------------------------------------------------------

def _relative_to_leading_order(p, f, eps):
    th = leading_order(p, f)
    o = periodic_orbit(p, f, eps)
    return (o.delta_x / (th.delta_x_per_eps2 * eps**2) - 1,
            o.delta_x_oseen / (th.delta_x_oseen_per_eps2 * eps**2) - 1,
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
        assert o.modes == OrbitSettings().modes and o.newton_iterations <= 4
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
    fld, u = orb.solution.field, orb.solution.u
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
        for name in ("delta_x", "delta_x_oseen", "work"):
            assert getattr(s.solution, name) == pytest.approx(getattr(alone, name), rel=1e-12)
        assert np.max(np.abs(s.solution.Lambda - alone.Lambda)) < 1e-12
        iterations.append((s.solution.newton_iterations, alone.newton_iterations))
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
    assert all(s.ok and s.solution.solver == "shooting" for s in steps)
    alone = periodic_orbit(p, f, 0.35, settings=SHOOTING)
    assert steps[1].solution.delta_x == pytest.approx(alone.delta_x, rel=1e-9)
    assert steps[1].solution.newton_iterations < alone.newton_iterations


# -- the solver on its own ------------------------------------------------------------------------

class Relaxation:
    """u' = -a u + cos t: the orbit (a cos t + sin t)/(1 + a^2), multiplier exp(-2 pi a)."""

    n = 1
    reference = np.zeros(1)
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


@pytest.mark.parametrize("a", [0.3, 1e6])
def test_a_field_with_a_closed_form_orbit(a):
    sol = collocation.solve(Relaxation(a), OrbitSettings(modes=4))
    t = np.linspace(0, 2 * math.pi, 9)
    exact = (a * np.cos(t) + np.sin(t)) / (1 + a * a)
    assert np.allclose(sol.deviation(t)[0], exact, rtol=1e-12, atol=1e-16)
    assert sol.drift[0] == pytest.approx(math.pi / (1 + a * a), rel=1e-12)
    u, Q = sol.sample(t)
    assert np.allclose(Q[1], exact - exact[0], atol=1e-15)
    # Q_0(t) = int_0^t u^2, in closed form
    c = 1 / (1 + a * a)
    ts, tc = np.sin(2 * t) / 2, (1 - np.cos(2 * t)) / 2
    q0 = c * c * (a * a * (t / 2 + ts / 2) + (t / 2 - ts / 2) + 2 * a * tc / 2)
    assert np.allclose(Q[0], q0, rtol=1e-10, atol=1e-16)
    if a < 1:
        assert sol.floquet_multipliers[0] == pytest.approx(math.exp(-2 * math.pi * a), rel=1e-9)
    else:   # exp(-2 pi 1e6) underflows; Radau damps the mode by ~1/(h a) per step instead
        assert abs(sol.floquet_multipliers[0]) < 1e-200
    # linear: the first Newton step lands on the orbit, the second confirms it (step ~1e-16)
    assert sol.newton_iterations == 2 and sol.modes == 4


def test_pointwise_functions_give_the_vectorised_field(table):
    """A model written point by point (as the bead model is) solved through Pointwise."""
    p, f = table
    model = ReducedModel(p, f, EPS)
    fast = collocation.solve(CollocationField(model))

    def quadratures(t, y, dy):
        _, q = model.quadrature_rates(t, y)
        return np.array([q[2]]), np.zeros(1)      # the work; the drifts need care, not tested here
    slow = collocation.solve(collocation.Pointwise(model.rhs, model.jacobian, model.rest,
                                                   quadratures=quadratures, quadrature_names=("work",),
                                                   max_step=CollocationField(model).max_step))
    assert slow.modes == fast.modes
    assert np.max(np.abs(slow.u - fast.u)) < 1e-12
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
    costs = [periodic_orbit(p0.at_frequency(w), f, EPS).jacobian_evaluations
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

    return collocation.Pointwise(rhs, jacobian, [1.0, 0.0], symmetry=([J], [[0.0, 0.0]]))


def test_a_relative_periodic_orbit_in_closed_form():
    a, b, v, k = 0.3, 0.5, 0.2, 0.7
    sol = collocation.solve(_spinning_point(a, b, v, k), OrbitSettings(modes=16))
    assert sol.group_velocity == pytest.approx([a], rel=1e-12)
    t = np.linspace(0.0, 2 * math.pi, 7)
    y = np.array([sol.lab_state(tk) for tk in t])
    rho = np.log(np.hypot(y[:, 0], y[:, 1]))
    assert np.allclose(rho, v * (k * np.sin(t) - np.cos(t)) / (1 + k * k), atol=1e-12)
    angle = np.unwrap(np.arctan2(y[:, 1], y[:, 0]))
    assert np.allclose(angle - angle[0], a * t + b * np.sin(t), atol=1e-12)
    # Over a period the lab state turns by 2 pi a: exp(2 pi xi) is that rotation.
    M = collocation.group_matrix(sol.field, sol.group_velocity, 2 * math.pi)
    c, s = math.cos(2 * math.pi * a), math.sin(2 * math.pi * a)
    assert np.allclose(M[:2, :2], [[c, -s], [s, c]], atol=1e-12)
    # The co-moving monodromy: 1 along the symmetry, exp(-2 pi k) for the radius.
    assert np.abs(sol.floquet_multipliers) == pytest.approx([1.0, math.exp(-2 * math.pi * k)],
                                                            rel=1e-8)


def test_a_symmetry_of_the_wrong_shape_is_refused():
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    with pytest.raises(collocation.OrbitError, match=r"\(p, 2, 2\) and \(p, 2\)"):
        collocation.Pointwise(lambda t, y: J @ y, lambda t, y: J, [1.0, 0.0],
                              symmetry=([J], [[0.0, 0.0, 0.0]]))


def test_orbits_solved_in_threads_are_the_serial_ones_to_the_last_bit():
    """BLAS runs on one thread during every solve, whichever thread solves (OpenBLAS's split of
    an LU over its threads changes the rounding, and depends on whether its pool is busy)."""
    import threading

    p0, f = table1(), table_forcing("two-muscle")
    omegas = (0.5, 2 / 3, 5 / 6, 1.0)
    serial = {w: periodic_orbit(p0.at_frequency(w), f, EPS).delta_x_oseen for w in omegas}
    for _ in range(3):
        found: dict = {}

        def solve(ws):
            for w in ws:
                found[w] = periodic_orbit(p0.at_frequency(w), f, EPS).delta_x_oseen

        threads = [threading.Thread(target=solve, args=(omegas[k::2],)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert found == serial
    assert collocation._BLAS["inside"] == 0      # the limit is lifted again
    # The limit holds in a thread that is not the first to have set one (threadpoolctl's own
    # limits would not act there).
    from threadpoolctl import threadpool_info

    seen = []

    def inside():
        with collocation._one_blas_thread():
            seen.extend(i["num_threads"] for i in threadpool_info() if i["internal_api"] == "openblas")

    t = threading.Thread(target=inside)
    t.start()
    t.join()
    assert seen and set(seen) == {1}

"""Optimal actuation: the quadratic forms, their optima, brute force, and the reduced ODE."""

import numpy as np
import pytest

from mjswim.studies.actuation import (coefficients_of, constrained_optimum, evaluate, forcing_of,
                              max_displacement, max_efficiency, min_zeta, quadratic_forms,
                              time_shift)
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2
from mjswim.models.theory import leading_order


@pytest.fixture(scope="module", params=["two-muscle", "muscle-spring"])
def forms(request):
    p = table1() if request.param == "two-muscle" else table2()
    return quadratic_forms(p)


def random_unit(n, count, seed=1):
    x = np.random.default_rng(seed).normal(size=(count, n))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def test_forms_reproduce_leading_order_exactly(forms):
    p = forms.params
    assert np.allclose(forms.D, forms.D.T) and np.allclose(forms.W, forms.W.T)
    for x in np.random.default_rng(3).normal(size=(5, len(forms.names))):
        th = leading_order(p, forcing_of(x, p.variant))
        assert forms.delta_x(x) == pytest.approx(th.delta_x_paper_per_eps2, rel=1e-12, abs=1e-17)
        assert forms.delta_x(x, oseen=True) == pytest.approx(th.delta_x_per_eps2, rel=1e-12, abs=1e-17)
        assert forms.work(x) == pytest.approx(th.work_per_eps2, rel=1e-12)
        assert forms.eta(x) == pytest.approx(th.eta_paper_per_eps2, rel=1e-11)
        assert forms.eta(x, oseen=True) == pytest.approx(th.eta_per_eps2, rel=1e-11)


def test_work_is_positive_definite(forms):
    assert np.all(np.linalg.eigvalsh(forms.W) > 0)


def test_time_shift_leaves_the_metrics_unchanged(forms):
    x = np.random.default_rng(4).normal(size=len(forms.names))
    y = time_shift(x, 0.9)
    assert forms.delta_x(y) == pytest.approx(forms.delta_x(x), rel=1e-12)
    assert forms.work(y) == pytest.approx(forms.work(x), rel=1e-12)


def test_eigen_solution_matches_brute_force(forms):
    xs = random_unit(len(forms.names), 200_000)
    dx = np.abs(np.einsum("ki,ij,kj->k", xs, forms.D, xs))
    w = np.einsum("ki,ij,kj->k", xs, forms.W, xs)
    eta = 9 * forms.params.alpha * dx**2 / w
    best_dx, best_eta = max_displacement(forms), max_efficiency(forms)
    assert best_dx.norm == pytest.approx(1.0) and best_eta.norm == pytest.approx(1.0)
    # The optimum is at least the best sample, and the samples come close to it.
    assert abs(best_dx.delta_x_per_eps2) >= dx.max() * (1 - 1e-12)
    assert abs(best_dx.delta_x_per_eps2) == pytest.approx(dx.max(), rel=2e-3)
    assert best_eta.eta_per_eps2 >= eta.max() * (1 - 1e-12)
    assert best_eta.eta_per_eps2 == pytest.approx(eta.max(), rel=2e-3)
    z = min_zeta(forms)
    assert z.zeta <= np.min(w / dx) * (1 + 1e-12)


def test_optimum_beats_the_paper_and_random_forcings(forms):
    v = forms.params.variant
    paper = coefficients_of(table_forcing(v), v)
    paper_unit = evaluate(forms, paper / np.linalg.norm(paper))
    best_dx, best_eta = max_displacement(forms), max_efficiency(forms)
    assert abs(best_dx.delta_x_per_eps2) >= abs(paper_unit.delta_x_per_eps2) * (1 - 1e-12)
    assert best_eta.eta_per_eps2 >= paper_unit.eta_per_eps2 * (1 - 1e-12)
    for x in random_unit(len(forms.names), 50, seed=7):
        r = evaluate(forms, x)
        assert abs(r.delta_x_per_eps2) <= abs(best_dx.delta_x_per_eps2) * (1 + 1e-12)
        assert r.eta_per_eps2 <= best_eta.eta_per_eps2 * (1 + 1e-12)
    if v == "two-muscle":
        # The paper's in-phase forcing is far from optimal: at unit norm a quarter-period lag
        # between the arms moves the swimmer almost four times as far.
        assert abs(best_dx.delta_x_per_eps2) > 3 * abs(paper_unit.delta_x_per_eps2)
    else:
        # One muscle: every unit forcing is a time shift of the paper's a~ = 1.
        assert best_dx.delta_x_per_eps2 == pytest.approx(paper_unit.delta_x_per_eps2, rel=1e-10)


def _inside(x):
    return np.all(np.abs(x).reshape(-1, 2).sum(axis=1) <= 1 + 1e-9)


def test_constrained_optimum_beats_every_admissible_sample(forms):
    n = len(forms.names)
    rng = np.random.default_rng(11)
    # Samples of the product of L1 balls: interior points and boundary points.
    xs = rng.uniform(-1, 1, size=(100_000, n))
    xs = xs.reshape(-1, n // 2, 2)
    xs /= np.maximum(1.0, np.abs(xs).sum(axis=2, keepdims=True))
    xs = xs.reshape(-1, n)
    dx = np.abs(np.einsum("ki,ij,kj->k", xs, forms.D, xs))
    eta = 9 * forms.params.alpha * dx**2 / np.einsum("ki,ij,kj->k", xs, forms.W, xs)
    for objective, samples in (("delta_x", dx), ("eta", eta)):
        opt = constrained_optimum(forms, objective)
        assert _inside(opt.x)
        value = abs(opt.delta_x_per_eps2) if objective == "delta_x" else opt.eta_per_eps2
        assert value >= samples.max() * (1 - 1e-9)
        v = forms.params.variant
        paper = evaluate(forms, coefficients_of(table_forcing(v), v))
        ref = abs(paper.delta_x_per_eps2) if objective == "delta_x" else paper.eta_per_eps2
        assert value >= ref * (1 - 1e-12)


def test_reduced_ode_confirms_the_unit_norm_optimum():
    from mjswim.models.reduced import periodic_orbit

    Q = quadratic_forms(table1())
    paper = coefficients_of(table_forcing("two-muscle"), "two-muscle")
    paper = paper / np.linalg.norm(paper)
    best = max_displacement(Q).x
    eps = 0.1
    orb_p = periodic_orbit(table1(), forcing_of(paper, "two-muscle"), eps)
    orb_b = periodic_orbit(table1(), forcing_of(best, "two-muscle"), eps)
    assert abs(orb_b.delta_x_paper) > 3 * abs(orb_p.delta_x_paper)
    assert orb_b.delta_x_paper == pytest.approx(Q.delta_x(best) * eps**2, rel=0.05)
    # the exact mean: the same gain, D_oseen being D times the ratio of the curls at rest
    assert abs(orb_b.delta_x) > 3 * abs(orb_p.delta_x)
    assert orb_b.delta_x == pytest.approx(Q.delta_x(best, oseen=True) * eps**2, rel=0.05)


def test_leading_order_gain_of_the_constrained_optimum_over_the_papers_forcing():
    """Under |a~_j| + |b~_j| <= 1 the best forcing of Table 1 is (1, 0, 0, 1) (a quarter-period lag)
    or, equally good, (1, 0, 0, -1), the same stroke run backwards (it swims the other way): at
    leading order either swims 6.69 times as far as the paper's (1, 0, 0.25, 0) with 21.6 times
    the efficiency.  The solver may return either vertex (which one is a tie-break of the grid
    search and of the BLAS rounding), so the test asserts the optimum's value and that it is one
    of the two, not which.  Independent route: eq. deltax_final_formula (checked in
    test_paper_formulas) gives delta_x(1, 0, 0, 1) / delta_x(1, 0, 1/4, 0) =
    (m1^2 - m2^2 + m3^2 - m4^2) / ((1 - 1/16)(m1 m4 + m2 m3)) up to sign."""
    import mjswim.models.paper_formulas as pf
    from mjswim.studies.actuation import gains

    p = table1()
    Q = quadratic_forms(p)
    paper = coefficients_of(table_forcing("two-muscle"), "two-muscle")
    vertices = np.array([[1.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, -1.0]])
    # the two vertices are equally good and swim in opposite directions
    assert Q.delta_x(vertices[1]) == pytest.approx(-Q.delta_x(vertices[0]), rel=1e-12)
    assert Q.work(vertices[1]) == pytest.approx(Q.work(vertices[0]), rel=1e-12)
    for objective in ("delta_x", "eta"):
        opt = constrained_optimum(Q, objective)
        # x and -x are the same stroke (the objectives are quadratic): compare up to sign
        x = opt.x * np.sign(opt.x[0])
        assert min(np.max(np.abs(x - v)) for v in vertices) < 1e-9, opt.x
    g = gains(Q, opt.x, paper)
    assert gains(Q, vertices[0], paper)["delta_x"] == pytest.approx(g["delta_x"], rel=1e-10)
    m1, m2, m3, m4 = pf.m_coefficients(p)
    closed = abs((m1**2 - m2**2 + m3**2 - m4**2) / ((1 - 1 / 16) * (m1 * m4 + m2 * m3)))
    assert g["delta_x"] == pytest.approx(closed, rel=1e-10)
    # eta = 9 alpha delta_x^2 / W: the eta gain is the delta_x gain squared times the work ratio
    assert g["eta"] == pytest.approx(closed**2 * Q.work(paper) / Q.work(opt.x), rel=1e-10)
    assert (round(g["delta_x"], 3), round(g["eta"], 2)) == (6.692, 21.57)
    # the exact Oseen mean velocity scales delta_x by the same curl for every forcing: same gains
    assert gains(Q, opt.x, paper, oseen=True)["delta_x"] == pytest.approx(g["delta_x"], rel=1e-10)


def test_reduced_ode_gain_at_the_papers_eps_is_larger_than_the_leading_order_one():
    """At eps = 0.7 the reduced ODE gives 7.72 (|delta_x|) and 28.6 (eta), the figures quoted
    before as the gains; the leading order's 6.69 and 21.6 are their eps -> 0 limits (both by
    the paper's velocity formula, as the leading order's D: the orbit's delta_x_paper, eta_paper)."""
    from mjswim.models.reduced import periodic_orbit

    p = table1()
    paper = periodic_orbit(p, table_forcing("two-muscle"), 0.7)
    best = periodic_orbit(p, forcing_of([1.0, 0.0, 0.0, 1.0], "two-muscle"), 0.7)
    g_dx, g_eta = abs(best.delta_x_paper / paper.delta_x_paper), best.eta_paper / paper.eta_paper
    assert (round(g_dx, 2), round(g_eta, 1)) == (7.72, 28.6)
    small_p = periodic_orbit(p, table_forcing("two-muscle"), 0.05)
    small_b = periodic_orbit(p, forcing_of([1.0, 0.0, 0.0, 1.0], "two-muscle"), 0.05)
    # the ODE's gain tends to the leading order's as eps -> 0: at eps = 0.05 the O(eps^2)
    # corrections are (0.05/0.7)^2 of those at 0.7, i.e. 6.69 + (7.72 - 6.69)/196 ~ 6.697
    assert abs(small_b.delta_x_paper / small_p.delta_x_paper) == pytest.approx(6.692, abs=0.01)

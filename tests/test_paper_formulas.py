"""The paper's printed closed forms against the linear solves of mjswim.models.theory.

Where a printed formula is wrong the test asserts the discrepancy (and that the corrected form
holds), so ERRATA.md stays true: if someone "fixes" a transcription, the test says so.
"""

import numpy as np
import pytest

import mjswim.models.paper_formulas as pf
from mjswim.forcing import Forcing
from mjswim.params import Params, table1, table2
from mjswim.models.theory import characteristic_polynomial, leading_order, linear_system, routh_hurwitz

FORCINGS = [(1.0, 0.0, 0.25, 0.0), (0.3, 0.7, -0.2, 0.5), (0.0, 1.0, 0.0, 0.0)]
TWO = [table1(), Params(Js=2.5, Jp=0.7, K=5.0, alpha=0.05)]
SPRING = [table2(), Params(variant="muscle-spring", Js=1.5, Jp=2.0, K=3.0, H=0.8, alpha=0.06, lambda1=0.4)]


def coefficients(th, j=1):
    Xs, Xc = th.harmonics[j]
    return Xs, Xc


@pytest.mark.parametrize("p", TWO)
def test_two_muscle_closed_forms_that_hold(p):
    A, _ = linear_system(p)
    assert np.allclose(A, pf.matrix_A(p), atol=1e-14)
    M = pf.matrix_M(p)
    assert pf.det_M(p) == pytest.approx(np.linalg.det(M), rel=1e-12)
    assert np.allclose(pf.M_inverse(p), np.linalg.inv(M), atol=1e-14)
    poly = characteristic_polynomial(A)
    printed = pf.char_poly_A(p)
    for k in (0, 1, 2, 4):     # x^4, a3, a2, a0 are right
        assert printed[k] == pytest.approx(poly[k], rel=1e-12)
    for at1, bt1, at2, bt2 in FORCINGS:
        th = leading_order(p, Forcing.first_harmonic(at1, bt1, at2, bt2))
        Xs, Xc = coefficients(th)
        c = pf.first_order_coefficients(p, at1, bt1, at2, bt2)
        assert np.allclose([c["a1"], c["a2"], c["c1"], c["c2"]], Xs, atol=1e-13)
        assert np.allclose([c["b1"], c["b2"], c["d1"], c["d2"]], Xc, atol=1e-13)
        assert pf.delta_x_ab(p.alpha, Xs[0], Xc[0], Xs[1], Xc[1]) == pytest.approx(th.delta_x_paper_per_eps2, rel=1e-12)
        assert pf.delta_x_final(p, at1, bt1, at2, bt2) == pytest.approx(th.delta_x_paper_per_eps2, rel=1e-10, abs=1e-16)
        assert pf.work_two_muscle(p, at1, bt1, at2, bt2, c) == pytest.approx(th.work_per_eps2, rel=1e-12)


@pytest.mark.parametrize("j", [2, 3, 5])
def test_appendix_M_of_j_holds(j):
    p = table1()
    f = Forcing(arm1=((j, 0.4, 0.2),), arm2=((j, -0.1, 0.3),))
    Xs, Xc = coefficients(leading_order(p, f), j)
    cd = p.Js[0] * np.linalg.solve(pf.matrix_M(p, j), [0.2, 0.3, -0.4, 0.1])
    assert np.allclose(cd, np.r_[Xs[2:], Xc[2:]], atol=1e-14)


@pytest.mark.parametrize("p", TWO)
def test_erratum_a1_of_the_characteristic_polynomial(p):
    """Eq. characteristic_poly: a1 is 2 Jp K^2 (Q^2 - R^2) - 2 Jp K Q J~, not Jp K^2 (...) - ..."""
    Js, Jp, K, Jt = pf._identical(p)
    Q, R = pf.QR(p.alpha)
    a1 = characteristic_polynomial(linear_system(p)[0])[3]
    assert pf.char_poly_A(p)[3] != pytest.approx(a1, rel=1e-3)
    assert a1 == pytest.approx(2 * Jp * K**2 * (Q**2 - R**2) - 2 * Jp * K * Q * Jt, rel=1e-12)


def admissible_two_muscle(count, seed):
    """Random identical-arm swimmers: Js, Jp, K log-uniform on [1e-2, 1e2], 0 < alpha < 1/4
    (alpha < lambda/2: the spheres do not overlap at rest), with Table 1 first."""
    rng = np.random.default_rng(seed)
    out = [table1()]
    for _ in range(count):
        Js, Jp, K = 10 ** rng.uniform(-2, 2, 3)
        out.append(Params(Js=Js, Jp=Jp, K=K, alpha=rng.uniform(1e-3, 0.2499)))
    return out


def true_routh(p):
    """Coefficients [1, a3, a2, a1, a0] and first Routh column [1, a3, b3, c2, a0] from A."""
    poly = characteristic_polynomial(linear_system(p)[0])
    return poly, routh_hurwitz(poly)[1]


@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.1, 0.15, 0.2, 0.24])
def test_erratum_Q_R_inequality(alpha):
    """Section 2.1 claims |Q| < R for small alpha; in fact Q < -|R|, i.e. |Q| > |R| (needed for
    Q^2 - R^2 > 0), for every admissible alpha < 1/4."""
    Q, R = pf.QR(alpha)
    assert Q < 0 and abs(Q) > abs(R)
    assert not abs(Q) < R


def test_the_signs_of_Q_and_R_change_where_the_algebra_says():
    # Q = 0 at alpha = 1/3, R = 0 at 2/9, Q + R = 0 at 2/3, Q - R = 0 at 2/7 (compare/derive_errata.py);
    # so R > 0 (the paper's claim) fails for 2/9 <= alpha < 1/4, which the proof never needs.
    for f, root in ((lambda a: pf.QR(a)[0], 1 / 3), (lambda a: pf.QR(a)[1], 2 / 9),
                    (lambda a: sum(pf.QR(a)), 2 / 3), (lambda a: pf.QR(a)[0] - pf.QR(a)[1], 2 / 7)):
        assert f(root) == pytest.approx(0, abs=1e-15)
        assert f(root * (1 - 1e-6)) * f(root * (1 + 1e-6)) < 0
    assert pf.QR(0.23)[1] < 0


def test_erratum_routh_step_holds_because_Q_exceeds_R():
    """The step "since |Q| < R, J~ - (KR)^2/(KQ) <= J~ - KQ": for Q < 0 it holds exactly when
    R^2 <= Q^2, so the true relation |Q| > |R| proves it and the paper's |Q| < R would reverse it."""
    for p in admissible_two_muscle(200, seed=5):
        lhs, rhs = pf.routh_step_inequality(p)
        assert lhs <= rhs
    rng = np.random.default_rng(6)
    for _ in range(200):
        Jt, K = 10 ** rng.uniform(-2, 2, 2)
        Q = -rng.uniform(0.01, 3.0)
        R = rng.uniform(-3.0, 3.0)
        lhs, rhs = pf.routh_step_inequality_of(Jt, K, Q, R)
        assert (lhs <= rhs) == (R**2 <= Q**2)
    lhs, rhs = pf.routh_step_inequality_of(7.0, 2.0, -0.3, 0.5)   # |Q| < R, as the paper assumes
    assert lhs > rhs


def test_erratum_b3_third_line_sign():
    """Section 2.1, b3: the second line is a2 - a1/a3 with the printed a1 (erratum 3); the third
    line flips the sign of its (KR)^2 term (J~ - (KR)^2/(KQ) must read J~ + (KR)^2/(KQ)).  The true
    b3 = a2 + Jp K Q + Jp K^2 R^2 / (J~ - KQ), so eq. lower_bound_b3 holds with no condition on R."""
    for p in admissible_two_muscle(100, seed=7):
        Js, Jp, K, Jt = pf._identical(p)
        Q, R = pf.QR(p.alpha)
        printed = pf.char_poly_A(p)
        line2, line3 = pf.routh_b3_steps(p)
        assert line2 == pytest.approx(printed[2] - printed[3] / printed[1], rel=1e-12)
        # a difference of two numbers of size a2: rounding leaves ~1e-16 |a2| per operation
        assert line3 - line2 == pytest.approx(-Jp * K**2 * R**2 / (Jt - K * Q), rel=1e-8, abs=1e-13 * abs(line2))
        _, first = true_routh(p)
        b3 = first[2]
        assert b3 == pytest.approx(printed[2] + Jp * K * Q + Jp * K**2 * R**2 / (Jt - K * Q), rel=1e-12)
        assert b3 > pf.routh_b3_lower_bound(p) > 0
    line2, line3 = pf.routh_b3_steps(table1())
    b3 = true_routh(table1())[1][2]
    assert (round(b3, 3), round(line2, 3), round(line3, 3), round(pf.routh_b3_lower_bound(table1()), 3)) \
        == (76.239, 76.569, 76.448, 76.119)


def test_erratum_lower_bound_of_c2():
    """The printed lower bound of a1 b3 - a3 b2 is not one: for Table 1 a1 b3 - a3 a0 = 5325.02
    while the bound says >= 6277.04.  It is not a1 (a2 + Jp K Q) - a3 a0 (the bound that
    eq. lower_bound_b3 gives), and not even homogeneous: its term 6 Jp^2 K^3 J~ Q has degree 6 in
    the rates (Js, Jp, KQ, KR), every other term degree 5."""
    poly, first = true_routh(table1())
    _, a3, a2, a1, a0 = poly
    actual = a1 * first[2] - a3 * a0
    assert first[3] * first[2] == pytest.approx(actual, rel=1e-12)        # c2 = (a1 b3 - a3 b2)/b3
    assert (round(actual, 2), round(pf.routh_c2_lower_bound(table1()), 2)) == (5325.02, 6277.04)
    exceeded = 0
    for p in admissible_two_muscle(200, seed=8):
        Js, Jp, K, Jt = pf._identical(p)
        Q, R = pf.QR(p.alpha)
        poly, first = true_routh(p)
        _, a3, a2, a1, a0 = poly
        actual = a1 * first[2] - a3 * a0
        # exact (compare/derive_errata.py): a1 b3 - a3 a0 = (J~ - K(Q+R))(J~ - K(Q-R))(a3 a1 + 4 Jp^2 K^2 R^2)/a3
        closed = (Jt - K * (Q + R)) * (Jt - K * (Q - R)) * (a3 * a1 + 4 * (Jp * K * R) ** 2) / a3
        assert actual == pytest.approx(closed, rel=1e-9)
        S = Q**2 - R**2
        bound = a1 * (a2 + Jp * K * Q) - a3 * a0
        assert bound == pytest.approx(2 * Jp * K * (K**3 * S**2 + Js * Jt * K * S - 3 * Jt * K**2 * Q * S
                                                    - Jt**3 * Q + Jt * (3 * Jp + 2 * Js) * K * Q**2), rel=1e-9)
        assert 0 < bound <= actual * (1 + 1e-12)
        exceeded += pf.routh_c2_lower_bound(p) > actual
    assert exceeded > 100     # most samples: the printed ">=" is false there
    # degree: scaling every rate by t scales the true quantities by t^5, not the printed bound
    p, q = table1(), Params(Js=8.0, Jp=6.0, K=4.0, alpha=0.1)      # (Js, Jp, K) doubled, Q, R fixed
    assert (true_routh(q)[0][3] * true_routh(q)[1][2] - true_routh(q)[0][1] * true_routh(q)[0][4]) \
        == pytest.approx(32 * 5325.02, rel=1e-6)
    assert pf.routh_c2_lower_bound(q) / pf.routh_c2_lower_bound(p) != pytest.approx(32, rel=1e-3)


def test_two_muscle_linearisation_is_stable_exactly_when_both_arm_mobilities_are_negative():
    """p_A factors into x^2 + (J~ - K q) x - Jp K q for q = Q + R and Q - R, so A is Hurwitz iff
    Q + R < 0 and Q - R < 0: for all Js, Jp, K > 0 and alpha < 2/7, which contains every admissible
    alpha < 1/4.  The paper's conclusion survives, for all admissible parameters."""
    rng = np.random.default_rng(9)
    for _ in range(300):
        Js, Jp, K = 10 ** rng.uniform(-2, 2, 3)
        Q, R = rng.uniform(-3, 3, 2)
        eig = np.linalg.eigvals(pf.matrix_A_of(Js, Jp, K, Q, R))
        assert bool(np.all(eig.real < 0)) == (Q + R < 0 and Q - R < 0)
    for p in admissible_two_muscle(200, seed=10):
        stable, first = routh_hurwitz(characteristic_polynomial(linear_system(p)[0]))
        assert stable and len(first) == 5
    # the exact boundary, beyond the admissible range: a0 = (Jp K)^2 (Q^2 - R^2) changes sign at 2/7
    for alpha, stable in ((2 / 7 * (1 - 1e-6), True), (2 / 7 * (1 + 1e-6), False)):
        A = pf.matrix_A_of(4.0, 3.0, 2.0, *pf.QR(alpha))
        assert routh_hurwitz(characteristic_polynomial(A))[0] is stable
        assert bool(np.all(np.linalg.eigvals(A).real < 0)) is stable


def admissible_spring(count, seed):
    rng = np.random.default_rng(seed)
    out = list(SPRING)
    for _ in range(count):
        Js, Jp, K, H = 10 ** rng.uniform(-2, 2, 4)
        lambda1 = rng.uniform(0.02, 0.98)
        alpha = rng.uniform(1e-3, 0.4999 * min(lambda1, 1 - lambda1))
        out.append(Params(variant="muscle-spring", Js=Js, Jp=Jp, K=K, H=H, alpha=alpha, lambda1=lambda1))
    return out


def test_erratum_section_3_1_hypotheses():
    """Section 3.1 assumes |P| < R and |Q| < R; then PQ < R^2 and a0 = Jp K H (PQ - R^2) < 0.
    What holds is PQ > R^2 (with P, Q < 0), on the whole admissible set alpha < min(lambda)/2."""
    P, Q, R = pf.PQR(table2())
    assert P < 0 and Q < 0 and not (abs(P) < R or abs(Q) < R) and P * Q > R**2
    # dense grid of the admissible (lambda1, alpha); pi^2 (PQ - R^2) grows like 3/(4 (3 alpha)^2),
    # so alpha^2 (PQ - R^2) is the quantity bounded away from 0
    worst = np.inf
    for lambda1 in np.linspace(0.01, 0.99, 99):
        for frac in np.linspace(0.001, 0.9999, 100):
            alpha = frac * min(lambda1, 1 - lambda1) / 2
            P, Q, R = pf.PQR(Params(variant="muscle-spring", H=1.0, alpha=alpha, lambda1=lambda1))
            assert P < 0 and Q < 0
            worst = min(worst, alpha**2 * (P * Q - R**2))
    assert worst > 5e-4
    for p in admissible_spring(200, seed=11):
        Js, Jp, K, Jt, H = pf._spring(p)
        P, Q, R = pf.PQR(p)
        B = linear_system(p)[0]
        poly = characteristic_polynomial(B)
        # Faddeev-LeVerrier's a0 = -tr(B M3)/3 rounds on the scale |B|^3, not |a0|
        scale = np.linalg.norm(B, 2) ** 3
        assert poly[3] == pytest.approx(Jp * K * H * (P * Q - R**2), rel=1e-9, abs=1e-14 * scale)
        assert Jp * K * H * (P * Q - R**2) > 0


def test_section_3_1_routh_step_holds_and_the_conclusion_survives():
    """The printed decomposition of a1 a2 - a0 is right, each of its factors is positive once
    P, Q < 0 and PQ > R^2, and B is Hurwitz on every admissible sample."""
    for p in admissible_spring(200, seed=12):
        Js, Jp, K, Jt, H = pf._spring(p)
        P, Q, R = pf.PQR(p)
        _, a2, a1, a0 = characteristic_polynomial(linear_system(p)[0])
        assert pf.routh_b2_elastic_numerator(p) == pytest.approx(a1 * a2 - a0, rel=1e-9, abs=1e-12)
        assert Js - Q * K - P * H > 0 and K * H * (P * Q - R**2) - P * H * Jt - Q * K * Jp > 0
        stable, first = routh_hurwitz(characteristic_polynomial(linear_system(p)[0]))
        assert stable and first[2] * a2 == pytest.approx(a1 * a2 - a0, rel=1e-9)


@pytest.mark.parametrize("ratio", [0.25, 2.0, -1.0])
def test_erratum_synchronised_factor(ratio):
    """The printed (eta - 1) factor is (eta^2 - 1): the displacement is even in eta."""
    p = table1()
    th = leading_order(p, Forcing.first_harmonic(0.6, 0.3, 0.6 * ratio, 0.3 * ratio))
    printed = pf.delta_x_synchronised(p, 0.6, 0.3, ratio)
    corrected = printed / (ratio - 1) * (ratio**2 - 1)
    assert corrected == pytest.approx(th.delta_x_paper_per_eps2, rel=1e-10)
    assert printed != pytest.approx(th.delta_x_paper_per_eps2, rel=1e-3)


@pytest.mark.parametrize("p", SPRING)
def test_muscle_spring_closed_forms(p):
    B, F = linear_system(p)
    assert np.allclose(B, pf.matrix_B(p), atol=1e-13)
    assert np.allclose(pf.char_poly_B(p), characteristic_polynomial(B), rtol=1e-12)
    # Erratum: eq. g_elastic prints Jp; eq. ODEsystem5 (and the paper's own g_s, g_c) give Js.
    assert F[2, 1] == p.Js[1] != pf.forcing_vector_elastic(p)[2]
    for at, bt in ((1.0, 0.0), (0.3, 0.6)):
        th = leading_order(p, Forcing(arm2=((1, at, bt),)))
        Xs, Xc = coefficients(th)
        c = pf.first_order_coefficients_elastic(p, at, bt)
        assert np.allclose([c["a1"], c["a2"], c["c"]], Xs, atol=1e-13)
        assert np.allclose([c["b1"], c["b2"], c["d"]], Xc, atol=1e-13)
        # eq. deltax_ab "remains valid" only for lambda1 = 1/2 (Table 2); in general the factor
        # 7/6 = (1/lambda1^2 + 1/lambda2^2 - 1)/6 of eq. deltax_nondim changes with lambda1.
        factor = (1 / p.lambda1**2 + 1 / p.lambda2**2 - 1) / 7
        assert factor * pf.delta_x_ab(p.alpha, Xs[0], Xc[0], Xs[1], Xc[1]) == pytest.approx(
            th.delta_x_paper_per_eps2, rel=1e-12)
        assert pf.work_elastic(p, at, bt, c) == pytest.approx(th.work_per_eps2, rel=1e-12)


@pytest.mark.parametrize("j", [2, 3])
def test_erratum_appendix_N_of_j(j):
    """The appendix's N_1(j), N_2(j) do not solve the harmonic-j problem for j >= 2."""
    p = table2()
    cols = []
    for a, b in ((1.0, 0.0), (0.0, 1.0)):
        Xs, Xc = coefficients(leading_order(p, Forcing(arm2=((j, a, b),))), j)
        cols.append([Xs[2], Xc[2]])
    true_N = p.Js[1] * np.linalg.inv(np.array(cols).T)
    assert not np.allclose(pf.matrix_N(p, j), true_N, rtol=1e-3)
    # and for j = 1 the printed N is right
    Xs, Xc = coefficients(leading_order(p, Forcing(arm2=((1, 0.7, 0.2),))))
    assert np.allclose(p.Js[1] * np.linalg.solve(pf.matrix_N(p, 1), [0.7, 0.2]), [Xs[2], Xc[2]])


def test_erratum_two_muscle_sign_of_delta_x():
    """The caption of the figure 'displacement' says delta_x < 0 for Table 1; the paper's own
    eq. deltax_final_formula (and the orbit) give delta_x > 0.  Table 2 is negative, as stated."""
    assert pf.delta_x_final(table1(), 1.0, 0.0, 0.25, 0.0) > 0
    th2 = leading_order(table2(), Forcing(arm2=((1, 1.0, 0.0),)))
    assert th2.delta_x_paper_per_eps2 < 0


def _comparisons(two, spring, dx_two, dx_spring):
    """Comparisons as crosscheck.routes_and_budget makes them, with given delta_x on every route."""
    from mjswim.studies.crosscheck import LO_PAPER, SwimmerComparison
    from mjswim.forcing import table_forcing

    names = (LO_PAPER, "reduced ODE (exact Oseen mean)", "MuJoCo (St, dt -> 0)")
    return [SwimmerComparison(p.variant, p, table_forcing(p.variant), 0.7, routes={k: {"delta_x": dx} for k in names})
            for p, dx in ((two, dx_two), (spring, dx_spring))]


def test_errata_rows_compute_their_verdicts():
    """crosscheck.errata_checks: every verdict comes from its two sides, so it follows the inputs."""
    from mjswim.studies.crosscheck import errata_checks

    dx1 = leading_order(table1(), Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0)).delta_x_paper_per_eps2 * 0.49
    dx2 = leading_order(table2(), Forcing(arm2=((1, 1.0, 0.0),))).delta_x_paper_per_eps2 * 0.49
    rows = {r["claim"]: r for r in errata_checks(_comparisons(table1(), table2(), dx1, dx2))}
    assert set(next(iter(rows.values()))) == {"claim", "paper", "routes", "holds"}
    holding = {k for k, r in rows.items() if r["holds"]}
    assert holding == {"every eigenvalue of A has negative real part (section 2.1's conclusion)",
                       "delta_x = O(1/omega^2) as omega -> infinity (section 2.4)",
                       "Table 2 swims with the passive arm ahead (delta_x < 0)"}
    assert len(rows) == 13
    # the sign rows read the routes: flip them and the verdicts flip
    flipped = {r["claim"]: r["holds"] for r in errata_checks(_comparisons(table1(), table2(), -dx1, -dx2))}
    sign_rows = [k for k in rows if "swims" in k or "negative (caption" in k]
    assert len(sign_rows) == 2 and all(flipped[k] != rows[k]["holds"] for k in sign_rows)
    # eq. g_elastic's Jp is right where Jp = Js: the row says so
    same = Params(variant="muscle-spring", Js=3.0, Jp=3.0, K=2.0, H=5.0, alpha=0.1)
    g_claim = "forcing of the muscle-spring system is Jp sigma~ (eq. g_elastic)"
    g_row = [r for r in errata_checks(_comparisons(table1(), same, dx1, dx2)) if r["claim"] == g_claim]
    assert g_row[0]["holds"] is True and rows[g_claim]["holds"] is False

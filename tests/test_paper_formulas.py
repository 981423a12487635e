"""The paper's printed closed forms against the linear solves of mjswim.theory.

Where a printed formula is wrong the test asserts the discrepancy (and that the corrected form
holds), so ERRATA.md stays true: if someone "fixes" a transcription, the test says so.
"""

import numpy as np
import pytest

import mjswim.paper_formulas as pf
from mjswim.forcing import Forcing
from mjswim.params import Params, table1, table2
from mjswim.theory import characteristic_polynomial, leading_order, linear_system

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
        assert pf.delta_x_ab(p.alpha, Xs[0], Xc[0], Xs[1], Xc[1]) == pytest.approx(th.delta_x_per_eps2, rel=1e-12)
        assert pf.delta_x_final(p, at1, bt1, at2, bt2) == pytest.approx(th.delta_x_per_eps2, rel=1e-10, abs=1e-16)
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


@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.1, 0.15])
def test_erratum_Q_R_inequality(alpha):
    """Section 2.1 claims |Q| < R for small alpha; in fact |Q| > R (needed for Q^2 - R^2 > 0)."""
    Q, R = pf.QR(alpha)
    assert Q < 0 < R and abs(Q) > R


@pytest.mark.parametrize("ratio", [0.25, 2.0, -1.0])
def test_erratum_synchronised_factor(ratio):
    """The printed (eta - 1) factor is (eta^2 - 1): the displacement is even in eta."""
    p = table1()
    th = leading_order(p, Forcing.first_harmonic(0.6, 0.3, 0.6 * ratio, 0.3 * ratio))
    printed = pf.delta_x_synchronised(p, 0.6, 0.3, ratio)
    corrected = printed / (ratio - 1) * (ratio**2 - 1)
    assert corrected == pytest.approx(th.delta_x_per_eps2, rel=1e-10)
    assert printed != pytest.approx(th.delta_x_per_eps2, rel=1e-3)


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
            th.delta_x_per_eps2, rel=1e-12)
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
    assert th2.delta_x_per_eps2 < 0

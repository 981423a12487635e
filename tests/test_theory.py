import math

import numpy as np
import pytest

from mjswim.forcing import Forcing
from mjswim.params import Params, table1
from mjswim.models.reduced import ReducedModel
from mjswim.models.theory import leading_order, linear_system, routh_hurwitz


def numerical_jacobian(model, y, h=1e-7):
    return np.array([(model.rhs(0.0, y + h * e) - model.rhs(0.0, y - h * e)) / (2 * h)
                     for e in np.eye(model.n)]).T


@pytest.mark.parametrize("lambda1", [0.5, 0.35])
@pytest.mark.parametrize("mobility", ["oseen", "rpy"])
def test_A_is_the_jacobian_of_the_reduced_model_at_rest(table, lambda1, mobility):
    p, f = table
    p = Params(**{**p.as_dict(), "lambda1": lambda1, "Js": (4.0, 3.0), "K": (2.0, 2.5)})
    A, _ = linear_system(p, mobility)
    model = ReducedModel(p, f, 0.0, mobility)
    assert np.allclose(A, numerical_jacobian(model, model.rest), atol=1e-7)
    assert np.allclose(A, model.jacobian(0.0, model.rest), atol=1e-13)


def test_harmonic_solution_satisfies_the_linear_ode(table):
    p, _ = table
    f = Forcing(arm1=((1, 0.3, -0.2), (3, 0.1, 0.4)) if p.variant == "two-muscle" else (),
                arm2=((1, 1.0, 0.0), (2, -0.5, 0.25)))
    th = leading_order(p, f)
    t = np.linspace(0, 2 * math.pi, 17)
    h = 1e-6
    dX = (th.first_order(t + h) - th.first_order(t - h)) / (2 * h)
    _, F = linear_system(p)
    residual = dX - th.A @ th.first_order(t) - F @ f.sigma_tilde(t)
    assert np.max(np.abs(residual)) < 1e-8


def test_swapping_the_arms_flips_delta_x():
    p = table1()
    for f in (Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0), Forcing.first_harmonic(0.3, 0.5, -0.7, 0.1),
              Forcing(arm1=((2, 0.4, 0.0),), arm2=((1, 0.0, 1.0),))):
        a, b = leading_order(p, f), leading_order(p, f.swapped())
        assert b.delta_x_paper_per_eps2 == pytest.approx(-a.delta_x_paper_per_eps2, rel=1e-12)
        assert b.delta_x_per_eps2 == pytest.approx(-a.delta_x_per_eps2, rel=1e-12)
        assert b.work_per_eps2 == pytest.approx(a.work_per_eps2, rel=1e-12)


def test_synchronised_arms():
    p = table1()
    equal = leading_order(p, Forcing.first_harmonic(0.6, 0.3, 0.6, 0.3))
    assert abs(equal.delta_x_paper_per_eps2) < 1e-16 and abs(equal.delta_x_per_eps2) < 1e-16
    unequal = leading_order(p, Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0))
    assert abs(unequal.delta_x_paper_per_eps2) > 1e-3
    # only one arm active still swims (the paper's remark below eq. deltax_final_formula)
    assert abs(leading_order(p, Forcing.first_harmonic(1.0, 0.0, 0.0, 0.0)).delta_x_paper_per_eps2) > 1e-3


def test_delta_x_is_quadratic_form_in_the_forcing():
    # delta_x(f + g) + delta_x(f - g) = 2 delta_x(f) + 2 delta_x(g) for a quadratic form
    p = table1()
    f, g = (0.4, 0.1, -0.3, 0.2), (-0.2, 0.5, 0.1, 0.6)
    dx = lambda c: leading_order(p, Forcing.first_harmonic(*c)).delta_x_paper_per_eps2
    plus, minus = (np.add(f, g)), (np.subtract(f, g))
    assert dx(plus) + dx(minus) == pytest.approx(2 * dx(f) + 2 * dx(g), rel=1e-12)


def test_characteristic_polynomial_and_routh_agree_with_eigenvalues(table):
    p, f = table
    th = leading_order(p, f)
    assert np.allclose(np.sort_complex(np.roots(th.characteristic_polynomial)),
                       np.sort_complex(th.eigenvalues), rtol=1e-9)
    assert th.stable == bool(np.all(th.eigenvalues.real < 0)) is True


@pytest.mark.parametrize("roots, stable", [
    ([-1, -2, -3], True), ([-1, -2, 1], False), ([-1 + 2j, -1 - 2j, -0.5, -4], True),
    ([0.1 + 1j, 0.1 - 1j, -3], False)])
def test_routh_hurwitz_on_known_polynomials(roots, stable):
    assert routh_hurwitz(np.real(np.poly(roots)))[0] is stable


def test_leading_order_velocity_formulas_agree_as_alpha_vanishes():
    # the paper's V_0 is the small-alpha limit of the exact Oseen mean velocity
    ratios = []
    for alpha in (0.004, 0.008, 0.016):
        th = leading_order(Params(alpha=alpha), Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0))
        ratios.append(th.delta_x_per_eps2 / th.delta_x_paper_per_eps2 - 1)
    slope = np.polyfit(np.log([0.004, 0.008, 0.016]), np.log(np.abs(ratios)), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.1)


def test_golestanian_ajdari_first_order_coefficient_in_the_radius():
    """V/V0 = 1 + (10/7) alpha + O(alpha^2) for equal arms with the full Oseen mobility, alpha = a
    over the body length (compare/derive_errata.py; ERRATA.md).  V/V0 is the ratio of the curls
    of the exact mean-velocity one-form and of eq. V_0 at rest, the small-stroke limit of the
    prescribed stroke."""
    from mjswim.models.theory import exact_velocity_curl, paper_velocity_curl

    c = 10 / 7
    alphas = np.array([0.002, 0.004, 0.008, 0.016, 0.032])
    ratio = np.array([exact_velocity_curl(Params(alpha=a), "oseen") / paper_velocity_curl(Params(alpha=a))
                      for a in alphas])
    slope_c = (ratio - 1) / alphas
    remainder = slope_c - c
    # the remaining error is O(alpha): fitted order 1, and its coefficient tends to 81/28 (the
    # next term of the series); remainder/alpha still moves by ~12 alpha, 7 % at alpha = 0.016
    assert np.polyfit(np.log(alphas), np.log(remainder), 1)[0] == pytest.approx(1.0, abs=0.05)
    assert remainder[:4] / alphas[:4] == pytest.approx(81 / 28, rel=0.08)
    # Richardson on the two smallest radii removes the O(alpha) term: c to O(alpha^2) ~ 1e-5
    assert 2 * slope_c[0] - slope_c[1] == pytest.approx(c, abs=1e-4)
    # The paper README's "about 4 % above 1 when a is 0.05 of one arm's length" (alpha = 0.025)
    # and "8 % at a = 0.05 of the body length": the full ratio gives 3.8 % and 8.0 % (the
    # first-order term alone, c alpha, 3.6 % and 7.1 %).
    full = [exact_velocity_curl(Params(alpha=a), "oseen") / paper_velocity_curl(Params(alpha=a)) - 1
            for a in (0.025, 0.05)]
    assert full == pytest.approx([0.0377, 0.0804], abs=1e-4)

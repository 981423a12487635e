import pytest

from conftest import fitted_order
from mjswim.studies.optimize import eps_at, optimal_frequencies, orbit_metrics, theory_metrics
from mjswim.params import ParameterError


def test_erratum_asymptotic_exponents(table):
    """Section 2.4 (and 3.4): the true exponents for the tables' forcings; the printed ones are upper
    bounds, zeta's as omega -> inf false, four not sharp (ERRATA.md entry 6)."""
    p, f = table
    expected = {"low": {"delta_x": 3, "work": 2, "zeta": -1, "eta": 4},
                "high": {"delta_x": -3, "work": 0, "zeta": 3, "eta": -6}}
    for end, omegas in (("low", [1e-4, 2e-4, 4e-4]), ("high", [1e3, 2e3, 4e3])):
        values = {k: [] for k in expected[end]}
        for w in omegas:
            m = theory_metrics(p, f, 1.0)(w)
            for k in values:
                values[k].append(m[k])
        for k, order in expected[end].items():
            assert fitted_order(omegas, values[k]) == pytest.approx(order, abs=0.01), (end, k)


def test_leading_order_optima_do_not_depend_on_eps_with_fixed_eps(table):
    p, f = table
    a = optimal_frequencies(theory_metrics(p, f, 0.1), grid=15)
    b = optimal_frequencies(theory_metrics(p, f, 0.7), grid=15)
    for k in a:
        assert a[k].omega == pytest.approx(b[k].omega, rel=1e-3)
        assert not a[k].at_boundary


def test_fixed_force_convention_shifts_the_optima_down(table):
    # eps ~ 1/omega penalises high frequencies: |delta_x| and eta peak at lower omega
    p, f = table
    eps_fixed = optimal_frequencies(theory_metrics(p, f, 0.5), grid=15)
    force_fixed = optimal_frequencies(theory_metrics(p, f, 0.5, "fixed-force"), grid=15)
    assert force_fixed["delta_x"].omega < eps_fixed["delta_x"].omega
    assert force_fixed["eta"].omega < eps_fixed["eta"].omega
    assert force_fixed["zeta"].omega == pytest.approx(eps_fixed["zeta"].omega, rel=1e-3)


def test_numerical_optima_approach_the_leading_order_as_eps_vanishes(table):
    p, f = table
    lo = optimal_frequencies(theory_metrics(p, f, 1.0), omega_range=(0.2, 5.0), grid=9)
    num = optimal_frequencies(orbit_metrics(p, f, 0.05), omega_range=(0.2, 5.0), grid=9, xtol=1e-3)
    for k in lo:
        assert num[k].omega == pytest.approx(lo[k].omega, rel=5e-3), k


def test_bad_convention_and_range():
    with pytest.raises(ParameterError, match="convention"):
        eps_at(1.0, 0.5, "fixed-power")
    with pytest.raises(ParameterError, match="range"):
        optimal_frequencies(lambda w: {}, omega_range=(2.0, 1.0))


def test_known_grid_gives_the_same_optima_without_recomputing(table):
    import numpy as np

    p, f = table
    at = theory_metrics(p, f, 0.5)
    omegas = np.geomspace(0.1, 10.0, 15)
    calls = []

    def counting(w):
        calls.append(w)
        return at(w)

    plain = optimal_frequencies(at, (0.1, 10.0), grid=15)
    seeded = optimal_frequencies(counting, known={w: at(w) for w in omegas})
    assert all(not np.any(np.isclose(c, omegas, rtol=1e-12)) for c in calls)  # grid not redone
    for k in plain:
        assert seeded[k].omega == pytest.approx(plain[k].omega, rel=1e-3)

import math

import numpy as np
import pytest

from conftest import fitted_order
from mjswim.forcing import Forcing
from mjswim.hydro import HydroError
from mjswim.params import ParameterError, table1
from mjswim.models.reduced import OrbitError, integrate, periodic_orbit
from mjswim.models.theory import leading_order
from mjswim.settings import OrbitSettings


@pytest.mark.parametrize("solver", ["collocation", "shooting"])
def test_orbit_is_the_limit_of_long_integration(table, solver):
    p, f = table
    orb = periodic_orbit(p, f, 0.5, settings=OrbitSettings(solver=solver))
    assert orb.solver.name == solver
    traj = integrate(p, f, 0.5, periods=30, samples_per_period=100)
    last = slice(-101, None)
    # the slowest Floquet multiplier is ~0.11 per period: after 29 periods the transient is gone
    assert np.max(np.abs(traj.Lambda[:, last] - orb.Lambda[:, ::4])) < 1e-9
    assert np.max(np.abs(traj.tau[:, last] - orb.tau[:, ::4])) < 1e-9
    assert traj.xi[-1] - traj.xi[-101] == pytest.approx(orb.delta_x, rel=1e-8)
    assert traj.xi_paper[-1] - traj.xi_paper[-101] == pytest.approx(orb.delta_x_paper, rel=1e-8)
    # and the centroid over the last period, both ways, is the orbit's from its start
    for name in ("xi", "xi_paper"):
        run = getattr(traj, name)[last]
        assert np.max(np.abs(run - run[0] - getattr(orb, name)[::4])) < 1e-9, name


def test_orbit_lengths_and_tensions_at_are_periodic(table):
    p, f = table
    orb = periodic_orbit(p, f, 0.3)
    assert np.allclose(orb.lengths_at(0.0), orb.lengths_at(2 * math.pi))
    assert np.allclose(orb.tensions_at(0.0), orb.tensions_at(2 * math.pi))
    assert np.allclose(orb.Lambda[:, 0], orb.Lambda[:, -1], atol=1e-10)
    # the positions come back moved by the period's displacement
    assert np.allclose(orb.positions_at(2 * math.pi), orb.positions_at(0.0) + orb.displacement)


def test_delta_x_error_against_leading_order_is_fourth_order(table):
    # sigma -> -sigma with t -> t + pi maps orbits to orbits, so odd powers of eps vanish:
    # delta_x = d2 eps^2 + d4 eps^4 + ...  The fitted order of the error must be 4.
    p, f = table
    th = leading_order(p, f)
    eps = np.array([0.025, 0.05, 0.1])
    orbits = [periodic_orbit(p, f, e) for e in eps]
    for attr, lo in (("delta_x_paper", th.delta_x_paper_per_eps2), ("delta_x", th.delta_x_per_eps2),
                     ("work", th.work_per_eps2)):
        err = [getattr(o, attr) - lo * e**2 for o, e in zip(orbits, eps)]
        assert fitted_order(eps, err) == pytest.approx(4.0, abs=0.05), attr
    # the orbit itself converges at second order in eps after dividing by eps
    t = orbits[0].t
    loop_err = [np.max(np.abs(o.Lambda - th.loop(e, t))) for o, e in zip(orbits, eps)]
    assert fitted_order(eps, loop_err) == pytest.approx(2.0, abs=0.1)


@pytest.mark.parametrize("solver", ["collocation", "shooting"])
def test_floquet_multipliers_tend_to_exp_of_the_eigenvalues(table, solver):
    p, f = table
    orb = periodic_orbit(p, f, 1e-3, settings=OrbitSettings(solver=solver))
    expected = np.exp(2 * math.pi * leading_order(p, f).eigenvalues)
    assert np.allclose(np.sort(np.abs(orb.floquet_multipliers)), np.sort(np.abs(expected)),
                       rtol=1e-4, atol=1e-12)
    assert orb.stable


def test_stokes_mobility_does_not_swim(table):
    p, f = table
    orb = periodic_orbit(p, f, 0.5, mobility="stokes")
    assert abs(orb.delta_x) < 1e-12
    # The paper's formula presumes interacting spheres: it is not offered under stokes (where it
    # would say the swimmer moves), nor are the measures made from it.
    assert orb.delta_x_paper is None and orb.xi_paper is None and orb.zeta_paper is None


def test_metrics_are_consistent(table):
    p, f = table
    orb = periodic_orbit(p, f, 0.7)
    assert orb.zeta_paper == pytest.approx(orb.work / abs(orb.delta_x_paper))
    assert orb.eta_paper == pytest.approx(9 * p.alpha * orb.delta_x_paper**2 / orb.work)
    assert orb.zeta == pytest.approx(orb.work / abs(orb.delta_x))
    assert orb.eta == pytest.approx(9 * p.alpha * orb.delta_x**2 / orb.work)
    assert orb.work > 0


@pytest.mark.parametrize("solver", ["collocation", "shooting"])
def test_collision_is_an_error_not_a_number(solver):
    with pytest.raises((HydroError, OrbitError), match="overlap|converge"):
        periodic_orbit(table1(), Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0), 3.0,
                       settings=OrbitSettings(solver=solver))


def test_the_orbit_echoes_its_settings():
    settings = OrbitSettings(samples=101, modes=12)
    orb = periodic_orbit(table1(), Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0), 0.3, settings=settings)
    assert orb.solver.name == "collocation" and orb.t.shape == (101,) and orb.solver.modes >= 12
    assert orb.settings == settings and orb.as_dict()["settings"]["samples"] == 101


def test_bad_eps():
    with pytest.raises(ParameterError, match="eps"):
        periodic_orbit(table1(), Forcing.first_harmonic(1.0), -0.1)

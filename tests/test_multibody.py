"""The MuJoCo swimmer against the reduced model, the native force against the Python one,
convergence in the Stokes number, and the errors that must stop a run."""

import math

import mujoco
import numpy as np
import pytest

from conftest import fitted_order
from mjswim import hydro, multibody, native, simulate
from mjswim.forcing import table_forcing
from mjswim.params import Params, table1, table2
from mjswim.reduced import periodic_orbit

needs_native = pytest.mark.skipif(not native.available(), reason="no C compiler")


@pytest.fixture(scope="module")
def orbits():
    cache = {}

    def get(variant, mobility="oseen", eps=0.7):
        key = (variant, mobility, eps)
        if key not in cache:
            p = table1() if variant == "two-muscle" else table2()
            cache[key] = (p, table_forcing(variant), periodic_orbit(p, table_forcing(variant), eps, mobility))
        return cache[key]
    return get


# -- the force law -------------------------------------------------------------------------------

@needs_native
@pytest.mark.parametrize("mobility", hydro.MOBILITIES)
def test_native_force_matches_python_force(mobility):
    p, f = table1(), table_forcing("two-muscle")
    sw = multibody.build(p, f, 0.7, mobility=mobility)
    m, d = sw.model, mujoco.MjData(sw.model)
    rng = np.random.default_rng(1)
    lib = native.load()
    for _ in range(20):
        mujoco.mj_resetData(m, d)
        d.qpos[list(sw.sphere_qpos)] = [-0.5, 0.0, 0.5] + rng.uniform(-0.1, 0.1, 3)
        d.qvel[:] = rng.normal(size=m.nv)
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)  # passive forces without the callback
        base = d.qfrc_passive.copy()
        d.qfrc_passive[:] = 0.0
        lib.mjswim_passive(m._address, d._address)
        expected = multibody.interaction_force(sw, d.qpos, d.qvel)
        np.testing.assert_allclose(d.qfrc_passive, expected, rtol=1e-12, atol=1e-12)
        assert d.userdata[0] == 0
        # Total fluid force on the spheres: joint damping + interaction = -R v.
        x = d.qpos[list(sw.sphere_qpos)]
        R = hydro.resistance_matrix(x[1] - x[0], x[2] - x[1], p.alpha, 1.0, mobility)
        v = d.qvel[list(sw.sphere_dof)]
        total = -sw.implicit_drag * sw.drag * v + d.qfrc_passive[list(sw.sphere_dof)]
        np.testing.assert_allclose(total, -R @ v, rtol=1e-12, atol=1e-12)
        assert np.any(base)  # the springs and dashpots are there too


@needs_native
@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring", "prescribed"])
def test_native_run_matches_python_reference_run(variant, orbits):
    if variant == "prescribed":
        sw, orbit = multibody.build(multibody.Stroke(), timestep=2 * math.pi / 200), None
    else:
        p, f, orbit = orbits(variant)
        sw = multibody.build(p, f, 0.7, timestep=2 * math.pi / 200)
    a = simulate.run(sw, 1, orbit=orbit, use_native=True)
    b = simulate.run(sw, 1, orbit=orbit, use_native=False)
    assert a.native and not b.native
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-12)


# -- the reduced model's answers -----------------------------------------------------------------

@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring"])
def test_table_eps07_20_periods_matches_reduced_model(variant, orbits):
    p, f, orbit = orbits(variant)
    res = simulate.simulate(p, f, 0.7, periods=20, orbit=orbit)
    assert abs(res.relative_error) < 1e-3
    assert res.loop_error < 1e-3
    assert res.tension_error < 1e-3
    # The estimate is honest: the actual error is within a few estimates.
    assert abs(res.delta_x - res.reference_delta_x) < 10 * res.delta_x_error + 1e-12
    # the default run: within 1e-4 of the reduced model in at most 2e5 steps
    assert res.steps == 20 * (1000 + 2000 + 4000) <= 200_000
    assert abs(res.relative_error) < 1e-4
    assert (res.delta_x < 0) == (variant == "muscle-spring")  # passive arm ahead (Montino-DeSimone)


def test_stokes_mobility_does_not_move(orbits):
    p, f, orbit = orbits("two-muscle", "stokes")
    res = simulate.simulate(p, f, 0.7, periods=20, mobility="stokes", orbit=orbit, levels=2)
    assert abs(res.delta_x) < 1e-9 and abs(res.delta_x_raw) < 1e-9
    assert all(abs(lv.delta_x) < 1e-9 for lv in res.levels)


def test_from_rest_relaxes_to_the_orbit(orbits):
    p, f, orbit = orbits("two-muscle")
    res = simulate.simulate(p, f, 0.7, periods=20, start="rest", orbit=orbit, levels=2)
    assert abs(res.relative_error) < 1e-3 and res.loop_error < 1e-3


def test_error_falls_with_stokes_number_first_order(orbits):
    """Error against the reduced model along St -> 0: fitted order 1 in St (dt halved along)."""
    p, f, orbit = orbits("two-muscle")
    St = np.array([0.02, 0.01, 0.005])
    errs, dxs = [], []
    for k, s in enumerate(St):
        sw = multibody.build(p, f, 0.7, stokes_number=s, timestep=2 * math.pi / (250 * 2**k))
        r = simulate.run(sw, 3, orbit=orbit, samples_per_period=50)
        sl = r.last_period()
        L = np.array([orbit.state_at(t)[0] for t in r.t[sl]]).T
        errs.append(np.max(np.abs(r.Lambda[:, sl] - L)))
        dxs.append(r.delta_x - orbit.delta_x_oseen)
    assert fitted_order(St, errs) == pytest.approx(1.0, abs=0.1)
    assert fitted_order(St, dxs) == pytest.approx(1.0, abs=0.1)
    # Richardson removes the first-order term: the extrapolated errors fall at second order.
    r1 = [2 * dxs[k + 1] - dxs[k] for k in range(2)]
    assert abs(r1[1]) < abs(r1[0]) / 3


def test_error_falls_with_stokes_number_at_fixed_dt(orbits):
    """At fixed dt the differences between St and St/2 halve: first order in St."""
    p, f, orbit = orbits("two-muscle")
    dt = 2 * math.pi / 2000
    St = [0.04, 0.02, 0.01]
    dx = [simulate.run(multibody.build(p, f, 0.7, stokes_number=s, timestep=dt), 3, orbit=orbit,
                       samples_per_period=10).delta_x for s in St]
    assert fitted_order(St[:2], [dx[0] - dx[1], dx[1] - dx[2]]) == pytest.approx(1.0, abs=0.1)


def test_large_timestep_is_stable_with_tiny_mass(orbits):
    """The drag is implicit: dt = 2 pi / 200 runs with St = 1e-6 (dt * 6 pi a / m ~ 3e4)."""
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7, stokes_number=1e-6, timestep=2 * math.pi / 200)
    r = simulate.run(sw, 3, orbit=orbit)
    assert abs(r.delta_x / orbit.delta_x_oseen - 1) < 0.1


def test_close_spheres_need_more_implicit_drag():
    """alpha = 0.2: R reaches 3.5 x 6 pi alpha, the lagged interaction with kappa = 1 is unstable
    at St << dt and stops with a divergence error; the automatic kappa runs and agrees."""
    p = Params(variant="two-muscle", Js=4.0, Jp=3.0, K=2.0, alpha=0.2, lambda1=0.5)
    f = table_forcing("two-muscle")
    orbit = periodic_orbit(p, f, 0.3)
    kw = dict(stokes_number=1e-4, timestep=2 * math.pi / 500)
    with pytest.raises(simulate.DivergenceError, match="unstable"):
        simulate.run(multibody.build(p, f, 0.3, implicit_drag=1.0, **kw), 2, orbit=orbit)
    kappa = multibody.implicit_drag_factor(p.alpha, "oseen", orbit.Lambda)
    assert kappa > 2
    r = simulate.run(multibody.build(p, f, 0.3, implicit_drag=kappa, **kw), 3, orbit=orbit)
    assert abs(r.delta_x / orbit.delta_x_oseen - 1) < 0.05


def test_richardson_on_known_series():
    h = np.array([1.0, 0.5, 0.25])
    value, err, order = simulate.richardson(3.0 + 2.0 * h + 0.1 * h**2)
    assert value == pytest.approx(3.0, abs=1e-12) and order == pytest.approx(1.0, abs=0.2)
    value2, err2, _ = simulate.richardson(3.0 + 2.0 * h[:2] + 0.1 * h[:2] ** 2)
    assert abs(value2 - 3.0) <= 2 * err2


# -- the prescribed stroke against Golestanian-Ajdari --------------------------------------------

def test_prescribed_stroke_tends_to_golestanian_ajdari():
    ratios = []
    for alpha in (0.1, 0.05, 0.025):
        st = multibody.Stroke(alpha=alpha, d=(0.02, 0.02))
        res = simulate.simulate(st, periods=2, levels=2)
        assert res.delta_x > 0  # arm 1 leads: towards sphere 3
        assert res.relative_error == pytest.approx(0, abs=1e-4)  # the exact mean velocity
        ratios.append(res.delta_x / res.V0_delta_x)
    excess = np.array(ratios) - 1
    assert np.all(excess > 0) and np.all(np.diff(excess) < 0)
    assert fitted_order([0.1, 0.05, 0.025], excess) == pytest.approx(1.0, abs=0.2)
    swapped = simulate.simulate(multibody.Stroke(alpha=0.05, d=(0.02, 0.02), phi=(0.0, math.pi / 2)),
                                periods=2, levels=2)
    assert swapped.delta_x == pytest.approx(-ratios[1] * swapped.V0_delta_x * -1, rel=1e-3)
    assert swapped.delta_x < 0


# -- safety ---------------------------------------------------------------------------------------

def test_ce_rest_length_too_short_stops_with_node_crossing(orbits):
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7, ce_fraction=0.45)  # CE rest 0.225 < its shortening 0.258
    with pytest.raises(simulate.NodeCrossingError, match="contractile element of arm 1"):
        simulate.run(sw, 2, orbit=orbit)


def test_series_spring_too_short_stops_with_node_crossing(orbits):
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7, ce_fraction=0.75)  # series rest 0.125 < its shortening 0.16
    with pytest.raises(simulate.NodeCrossingError, match="series spring of arm 1"):
        simulate.run(sw, 2, orbit=orbit)


@pytest.mark.parametrize("use_native", [True, False])
def test_sphere_overlap_stops_the_run(use_native):
    if use_native and not native.available():
        pytest.skip("no C compiler")
    # Big spheres (2a = 0.4 of the rest length 0.5): arm 1 shrinks below 2a in the first period.
    p = Params(variant="two-muscle", Js=4.0, Jp=3.0, K=2.0, alpha=0.2, lambda1=0.5)
    f = table_forcing("two-muscle")
    sw = multibody.build(p, f, 0.7, ce_fraction=0.5)
    with pytest.raises(hydro.HydroError, match="spheres overlap"):
        simulate.run(sw, 2, start="rest", use_native=use_native)


@needs_native
def test_mobility_not_positive_definite_is_reported():
    # No separated pair of spheres loses definiteness with oseen or rpy (smallest eigenvalue of
    # M stays above 0.11 / (6 pi a)); break the model's force-law record to reach the check.
    p, f = table1(), table_forcing("two-muscle")
    sw = multibody.build(p, f, 0.7)
    h = sw.model.numeric("mjswim_hydro")
    sw.model.numeric_data[h.adr[0] + 2] = -1.0  # mu < 0
    with pytest.raises(hydro.HydroError, match="not positive definite"):
        simulate.run(sw, 1, start="rest", use_native=True)


def test_non_finite_state_is_divergence(orbits):
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7)
    d = mujoco.MjData(sw.model)
    simulate.set_state(sw, d, *orbit.state_at(0.0))
    d.qvel[0] = math.nan
    with pytest.raises(simulate.DivergenceError, match="diverged"):
        simulate.check_state(sw, d)


def test_explicit_drag_at_tiny_mass_diverges_with_an_error(orbits):
    """Without the implicit joint damping the drag is explicit and m/(6 pi a) << dt blows up."""
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7, stokes_number=1e-4, timestep=2 * math.pi / 200, native_drag=False)
    for use_native in ([True, False] if native.available() else [False]):
        with pytest.raises(simulate.DivergenceError, match="unstable"):
            simulate.run(sw, 1, orbit=orbit, use_native=use_native)


def test_bad_settings_are_rejected_with_advice():
    p, f = table1(), table_forcing("two-muscle")
    with pytest.raises(ValueError, match="extrapolation"):
        multibody.build(p, f, 0.7, stokes_number=0.0)
    with pytest.raises(ValueError, match="overlap"):
        multibody.Stroke(alpha=0.1, d=(0.35, 0.05))
    with pytest.raises(ValueError, match="divide"):
        simulate.run(multibody.build(p, f, 0.7, timestep=0.001), 1, start="rest")

"""The MuJoCo swimmer against the reduced model, the engine plugin's force against the Python
one, convergence in the Stokes number, and the errors that must stop a run."""

import math

import mujoco
import numpy as np
import pytest

from conftest import fitted_order
from mjswim import hydro, simulate
from mjswim.engine import multibody, plugin, runner
from mjswim.studies.crosscheck import agreement
from mjswim.forcing import table_forcing
from mjswim.params import Params, table1, table2
from mjswim.models.reduced import periodic_orbit

needs_plugin = pytest.mark.skipif(not plugin.available(), reason="no C compiler")
FORCE_PATHS = ["plugin", "python"] if plugin.available() else ["python"]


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

@needs_plugin
@pytest.mark.parametrize("mobility", hydro.MOBILITIES)
def test_plugin_force_matches_python_force(mobility):
    p, f = table1(), table_forcing("two-muscle")
    with_plugin = multibody.build(p, f, 0.7, mobility=mobility, force_path="plugin")
    without = multibody.build(p, f, 0.7, mobility=mobility, force_path="python")
    m1, d1 = with_plugin.model, mujoco.MjData(with_plugin.model)
    m0, d0 = without.model, mujoco.MjData(without.model)
    assert m1.nq == m0.nq and m1.nv == m0.nv and with_plugin.sphere_dof == without.sphere_dof
    rng = np.random.default_rng(1)
    for _ in range(20):
        for m, d in ((m1, d1), (m0, d0)):
            mujoco.mj_resetData(m, d)
        q = d0.qpos.copy()
        q[list(without.sphere_qpos)] = [-0.5, 0.0, 0.5] + rng.uniform(-0.1, 0.1, 3)
        v = rng.normal(size=m0.nv)
        for m, d in ((m1, d1), (m0, d0)):
            d.qpos[:], d.qvel[:] = q, v
            mujoco.mj_forward(m, d)
        # the plugin model's passive force = springs, dashpots and joint damping (the same in
        # both models) + the hydrodynamic interaction
        expected = d0.qfrc_passive + multibody.interaction_force(without, q, v)
        np.testing.assert_allclose(d1.qfrc_passive, expected, rtol=1e-12, atol=1e-12)
        assert d1.plugin_state[with_plugin.hydro_state] == 0
        # Total fluid force on the spheres (joint damping + plugin) = -R v: what is left of the
        # plugin model's passive force without the arms' springs.
        x = q[list(without.sphere_qpos)]
        R = hydro.resistance_matrix(x[1] - x[0], x[2] - x[1], p.alpha, 1.0, mobility)
        vs = v[list(without.sphere_dof)]
        springs = d0.qfrc_passive[list(without.sphere_dof)] + without.implicit_drag * without.drag * vs
        total = d1.qfrc_passive[list(with_plugin.sphere_dof)] - springs
        np.testing.assert_allclose(total, -R @ vs, rtol=1e-12, atol=1e-12)


@needs_plugin
@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring", "prescribed"])
def test_plugin_run_matches_python_reference_run(variant, orbits):
    """The same run on both force paths: the engine plugins (force and drives in C) against the
    stripped model stepped from Python (qfrc_applied and ctrl), to round-off."""
    if variant == "prescribed":
        args, orbit = (multibody.Stroke(),), None
    else:
        p, f, orbit = orbits(variant)
        args = (p, f, 0.7)
    models = [multibody.build(*args, timestep=2 * math.pi / 200, force_path=path)
              for path in ("plugin", "python")]
    a, b = (simulate.run(sw, 1, orbit=orbit) for sw in models)
    assert a.force_path == "plugin" and b.force_path == "python"
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    # A prescribed arm's tension is its servo's kp (L* - L) + kv (L*' - L'): the round-off of the
    # lengths (1e-16 of them, measured 8e-16) times kp (1.9e5 here) is what the two paths may
    # differ by (measured 2.5e-10); the muscles' tensions (kp = 0) agree to 1e-12 as positions do.
    kp = float(np.abs(models[0].model.actuator_biasprm[:, 1]).max())
    np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-12 + 1e-14 * kp)


# -- the reduced model's answers -----------------------------------------------------------------

@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring"])
def test_table_eps07_20_periods_matches_reduced_model(variant, orbits):
    p, f, orbit = orbits(variant)
    res = simulate.simulate(p, f, 0.7, periods=20, orbit=orbit)
    ag = agreement(res)
    assert abs(ag.relative_error) < 1e-3
    assert ag.loop_error < 1e-3
    assert ag.tension_error < 1e-3
    # The estimate is honest: the actual error is within a few estimates.
    assert abs(res.delta_x - ag.reference_delta_x) < 10 * res.delta_x_error + 1e-12
    # the default run: within 1e-4 of the reduced model in at most 2e5 steps
    assert res.steps == 20 * (1000 + 2000 + 4000) <= 200_000
    assert abs(ag.relative_error) < 1e-4
    assert (res.delta_x < 0) == (variant == "muscle-spring")  # passive arm ahead (Montino-DeSimone)


def test_stokes_mobility_does_not_move(orbits):
    p, f, orbit = orbits("two-muscle", "stokes")
    res = simulate.simulate(p, f, 0.7, periods=20, mobility="stokes", orbit=orbit, levels=2)
    assert abs(res.delta_x) < 1e-9 and abs(res.delta_x_raw) < 1e-9
    assert all(abs(lv.delta_x) < 1e-9 for lv in res.levels)


def test_from_rest_relaxes_to_the_orbit(orbits):
    p, f, orbit = orbits("two-muscle")
    res = simulate.simulate(p, f, 0.7, periods=20, start="rest", orbit=orbit, levels=2)
    ag = agreement(res)
    assert abs(ag.relative_error) < 1e-3 and ag.loop_error < 1e-3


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
        ag = agreement(res)
        assert res.delta_x > 0  # arm 1 leads: towards sphere 3
        assert ag.relative_error == pytest.approx(0, abs=1e-4)  # the exact mean velocity
        ratios.append(res.delta_x / ag.V0_delta_x)
    excess = np.array(ratios) - 1
    assert np.all(excess > 0) and np.all(np.diff(excess) < 0)
    assert fitted_order([0.1, 0.05, 0.025], excess) == pytest.approx(1.0, abs=0.2)
    swapped = simulate.simulate(multibody.Stroke(alpha=0.05, d=(0.02, 0.02), phi=(0.0, math.pi / 2)),
                                periods=2, levels=2)
    assert swapped.delta_x == pytest.approx(ratios[1] * agreement(swapped).V0_delta_x, rel=1e-3)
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


@pytest.mark.parametrize("force_path", FORCE_PATHS)
def test_sphere_overlap_stops_the_run(force_path):
    # Big spheres (2a = 0.4 of the rest length 0.5): arm 1 shrinks below 2a in the first period.
    p = Params(variant="two-muscle", Js=4.0, Jp=3.0, K=2.0, alpha=0.2, lambda1=0.5)
    f = table_forcing("two-muscle")
    sw = multibody.build(p, f, 0.7, ce_fraction=0.5, force_path=force_path)
    with pytest.raises(hydro.HydroError, match="spheres overlap"):
        simulate.run(sw, 2, start="rest")


@needs_plugin
def test_plugin_error_records_become_named_errors():
    # The plugin writes its first error into its state (tests/test_plugin.py triggers each one
    # in C); the runner turns the record into the swimmer's own words.
    p, f = table1(), table_forcing("two-muscle")
    sw = multibody.build(p, f, 0.7, force_path="plugin")
    d = mujoco.MjData(sw.model)
    mujoco.mj_forward(sw.model, d)
    check = runner.Checks()
    check.start(sw, d, 1)
    cases = {"INDEFINITE": (hydro.HydroError, "not positive definite"),
             "OVERLAP": (hydro.HydroError, "arm 2 has length 0.15"),
             "CE_LENGTH": (simulate.NodeCrossingError, "contractile element of arm 2"),
             "SERIES_LENGTH": (simulate.NodeCrossingError, "series spring of arm 1"),
             "UNSTABLE": (simulate.DivergenceError, "unstable"),
             "NONFINITE": (simulate.DivergenceError, "diverged")}
    node = {"CE_LENGTH": 1, "SERIES_LENGTH": 0}
    for name, (error, text) in cases.items():
        code = next(c for c, e in plugin.ERRORS.items() if e.name == name)
        i, j = (1, 2) if name == "OVERLAP" else (node.get(name, 0), -1)
        d.plugin_state[sw.hydro_state:sw.hydro_state + 5] = [code, 1.5, i, j, 0.15]
        with pytest.raises(error, match=text):
            check.sample(sw, d, 0)


def test_non_finite_state_is_divergence(orbits):
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7)
    d = mujoco.MjData(sw.model)
    simulate.set_state(sw, d, *orbit.state_at(0.0))
    d.qvel[0] = math.nan
    with pytest.raises(simulate.DivergenceError, match="diverged"):
        sw.check_state(d)


@pytest.mark.parametrize("force_path", FORCE_PATHS)
def test_explicit_drag_at_tiny_mass_diverges_with_an_error(orbits, force_path):
    """Without the implicit joint damping the drag is explicit and m/(6 pi a) << dt blows up."""
    p, f, orbit = orbits("two-muscle")
    sw = multibody.build(p, f, 0.7, stokes_number=1e-4, timestep=2 * math.pi / 200,
                         implicit_drag=0.0, force_path=force_path)
    with pytest.raises(simulate.DivergenceError, match="unstable"):
        simulate.run(sw, 1, orbit=orbit)


def test_bad_settings_are_rejected_with_advice():
    p, f = table1(), table_forcing("two-muscle")
    with pytest.raises(ValueError, match="extrapolation"):
        multibody.build(p, f, 0.7, stokes_number=0.0)
    with pytest.raises(ValueError, match="overlap"):
        multibody.Stroke(alpha=0.1, d=(0.35, 0.05))
    with pytest.raises(ValueError, match="divide"):
        simulate.run(multibody.build(p, f, 0.7, timestep=0.001), 1, start="rest")

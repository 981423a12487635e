"""The one MuJoCo route (mjswim.engine.builder, mjswim.simulate): against the overdamped orbits
(the paper's reduced model for Tables 1 and 2, the general bead model for every swimmer file),
the two joint layouts and the two force paths against each other, convergence in the Stokes
number, the prescribed stroke against Golestanian-Ajdari, and the errors that must stop a run."""

import math

import mujoco
import numpy as np
import pytest

from conftest import fitted_order
from mjswim import cases, hydro, simulate
from mjswim.agreement import agreement
from mjswim.engine import builder, plugin, runner
from mjswim.engine.swimmer import start_state
from mjswim.errors import DivergenceError, NodeCrossingError
from mjswim.forcing import table_forcing
from mjswim.models.orbit import rest_length_split
from mjswim.models.stroke import Stroke
from mjswim.params import Params, table1, table2
from mjswim.settings import WALL_MOBILITIES
from mjswim.swimmers import example_names, load_swimmer

needs_plugin = pytest.mark.skipif(not plugin.available(), reason="no C compiler")
FORCE_PATHS = ["plugin", "python"] if plugin.available() else ["python"]

# Four periods started on the overdamped orbit, three levels of St and dt halved together from
# St = 1e-2, dt = 2 pi / 1000 (28 000 steps): the extrapolated displacement, rotation and W agree
# with the overdamped route to 1e-5 or better on every example (measured: 8e-6 at worst, the
# tetrahedron's small displacement), ten times inside the 1e-4 asked for.  Asserted at 2e-5: the
# runs are deterministic, so that is what the measurement supports with a margin of two.
RUN = dict(periods=4, levels=3)
TOL = 2e-5
# A displacement or rotation that vanishes: round-off (~1e-16) in the overdamped route, and in
# MuJoCo what the extrapolation leaves of the spheres' inertia (measured: up to 6e-10 for the
# rotating tetrahedron under stokes): below 1e-6 of the swimmer's size, while the translations
# of the examples under oseen and rpy are 1e-4 to 1e-2 of it.
ZERO = 1e-6
# The examples whose prescribed arms' servos carry large tensions: a servo follows its length to
# tension / k_p, so MuJoCo's prescribed stroke differs from the overdamped one's by
# O(1 / builder.SERVO_KV), a modelling gap the extrapolation in St and dt does not remove.  The
# flagellum's rails bend a truss of springs (measured, rpy, 4 periods: distance -6.4e-4, and
# -1.6e-4 with SERVO_KV four times larger; the extrapolation's own estimate 3e-9).  It is not
# held to TOL but checked by that convergence (test_the_flagellums_gap_is_its_servos_first_order).
SERVO_LIMITED = ("flagellum",)


def _eps(spec):
    return 0.7 if spec.muscles else None


@pytest.fixture(scope="module")
def paper():
    """(case, reduced-model orbit) of Table 1 / Table 2 at eps (cached)."""
    cache = {}

    def get(variant, mobility="oseen", eps=0.7, params=None):
        key = (variant, mobility, eps, params)
        if key not in cache:
            p = params or (table1() if variant == "two-muscle" else table2())
            case = cases.paper_case(p, table_forcing(variant), eps, mobility)
            cache[key] = (case, case.reference_orbit())
        return cache[key]
    return get


@pytest.fixture(scope="module")
def files():
    """(spec, bead orbit) of a shipped swimmer file under a mobility (cached)."""
    cache = {}

    def get(name, mobility="oseen"):
        if (name, mobility) not in cache:
            spec = load_swimmer(name).with_mobility(mobility)
            case = cases.file_case(spec, _eps(spec))
            cache[name, mobility] = (spec, case.reference_orbit())
        return cache[name, mobility]
    return get


def _build(case, **kw):
    return builder.build(case.spec, case.eps, **kw)


# -- the force law in the model ------------------------------------------------------------------

@needs_plugin
@pytest.mark.parametrize("layout", ["line", "space"])
@pytest.mark.parametrize("mobility", ["oseen", "rpy", "stokes"])
def test_plugin_force_is_the_python_force(mobility, layout, paper):
    """The hydro plugin's generalised force is the Python force path's, -(R v) + b0 v through the
    joints, to round-off, in both layouts: the total fluid force on the spheres is -R v."""
    case, _ = paper("two-muscle", mobility)
    with_plugin = _build(case, force_path="plugin", layout=layout)
    without = _build(case, force_path="python", layout=layout)
    m1, d1 = with_plugin.model, mujoco.MjData(with_plugin.model)
    m0, d0 = without.model, mujoco.MjData(without.model)
    assert m1.nq == m0.nq and m1.nv == m0.nv
    assert np.array_equal(with_plugin.sphere_dof, without.sphere_dof)
    rng = np.random.default_rng(1)
    live = without.sphere_qpos >= 0
    for _ in range(10):
        for m, d in ((m1, d1), (m0, d0)):
            mujoco.mj_resetData(m, d)
        q = d0.qpos.copy()
        x = case.spec.positions + np.where(live, rng.uniform(-0.05, 0.05, (3, 3)), 0.0)
        q[without.sphere_qpos[live]] = x[live]
        v = rng.normal(size=m0.nv)
        for m, d in ((m1, d1), (m0, d0)):
            d.qpos[:], d.qvel[:] = q, v
            for muscle in without.muscles:       # a massless node's CE at its rest length
                if muscle.ce_act is not None:
                    d.act[muscle.ce_act] = muscle.c0
            mujoco.mj_forward(m, d)
        without.apply_python_forces(d0)
        expected = d0.qfrc_passive + d0.qfrc_applied
        np.testing.assert_allclose(d1.qfrc_passive, expected, rtol=1e-12, atol=1e-12)
        assert not runner.error_records(with_plugin, d1)
        # the fluid's force on the spheres, joint damping included, is -R v
        vs = without.velocities(v)
        R = hydro.resistance_3n(x, without.radii, 1.0, mobility)
        fluid = -(R @ vs.ravel()).reshape(-1, 3)
        # plugin model: springs - b0 v (joint damping) + (-R v + b0 v); python model's passive
        # force: springs - b0 v
        b0v = without.implicit_drag * without.drag[:, None] * vs
        total = (d1.qfrc_passive[with_plugin.sphere_dof[live]]
                 - d0.qfrc_passive[without.sphere_dof[live]] - b0v[live])
        np.testing.assert_allclose(total, fluid[live], rtol=1e-11, atol=1e-12)


@needs_plugin
@pytest.mark.parametrize("name", ["table1", "table2", "najafi-golestanian", "triangle", "passive-arm"])
def test_the_plugins_and_the_python_force_step_the_same_swimmer(name, files):
    """One period on both force paths from the same start: the engine plugins (force and drives
    in C) against the stripped model stepped from Python (qfrc_applied and ctrl).  They agree to
    round-off; where the discrete integrator's implicit step sees the plugin's force and the
    applied one differently (servos on tendons whose directions turn: the triangle, on mujoco
    4.0.1) the gap falls at least as dt^2 down to the round-off of one period (ROUND_OFF)."""
    spec, orb = files(name)
    eps = _eps(spec)

    def difference(n):
        runs = [simulate.run(builder.build(spec, eps, timestep=2 * math.pi / n, force_path=path,
                                           ce_fraction=rest_length_split(spec, orb)
                                           if spec.muscles else None), 1, orb)
                for path in ("plugin", "python")]
        assert runs[0].force_path == "plugin" and runs[1].force_path == "python"
        return float(np.max(np.abs(runs[0].positions - runs[1].positions)))

    coarse = difference(200)
    if name == "triangle":
        fine = difference(800)
        assert coarse < 1e-7 and fine < max(coarse / 16, ROUND_OFF)
    else:
        assert coarse < 1e-12


ROUND_OFF = 1e-10


# -- the overdamped orbits' answers ---------------------------------------------------------------

@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring"])
def test_table_eps07_20_periods_matches_the_reduced_model(variant, paper):
    case, orbit = paper(variant)
    res = simulate.simulate(case.spec, 0.7, periods=20, orbit=orbit)
    ag = agreement(res)
    assert res.layout == "line"
    assert abs(ag.relative_error) < 1e-4 and ag.loop_error < 1e-4 and ag.tension_error < 1e-4
    assert ag.passed
    # The estimate is honest: the actual error is within a few estimates.
    assert abs(res.delta_x - ag.reference_delta_x) < 10 * res.delta_x_error + 1e-12
    # the default run: 20 periods of 1000 + 2000 + 4000 steps
    assert res.steps == 20 * (1000 + 2000 + 4000)
    assert (res.delta_x < 0) == (variant == "muscle-spring")  # passive arm ahead (Montino-DeSimone)
    assert res.work == pytest.approx(orbit.work, rel=1e-5)


@pytest.mark.parametrize("name", ["table1", "table2"])
def test_the_two_layouts_are_one_model(name, files, paper):
    """The line layout (one slide joint per sphere, node muscles with mass St B) and the space
    layout (three per sphere, massless Hill actuators) of the same swimmer differ at finite St
    but extrapolate to the same overdamped limit, the reduced model's (an independent route)."""
    spec, orb = files(name)
    _, reduced = paper("two-muscle" if name == "table1" else "muscle-spring")
    line = simulate.simulate(spec, 0.7, orbit=orb, layout="line", **RUN)
    space = simulate.simulate(spec, 0.7, orbit=orb, layout="space", **RUN)
    assert (line.layout, space.layout) == ("line", "space")
    for res in (line, space):
        assert res.delta_x == pytest.approx(reduced.delta_x, rel=TOL)
        assert res.work == pytest.approx(reduced.work, rel=TOL)
        assert np.all(np.abs(res.displacement[1:]) < 1e-14) and res.angle < 1e-14  # on the axis
    assert abs(line.delta_x_raw - space.delta_x_raw) > 1e-6   # the node's inertia is St B


# The examples with a periodic orbit: one swimmer in free space (the wall example and the file of
# two swimmers are followed by mjswim trajectory: tests/test_trajectory_cli.py).
ORBIT_EXAMPLES = [n for n in example_names() if load_swimmer(n).mobility not in WALL_MOBILITIES
                  and len(load_swimmer(n).groups) == 1 and n not in SERVO_LIMITED]


@pytest.mark.parametrize("mobility", ["oseen", "rpy", "stokes"])
@pytest.mark.parametrize("name", ORBIT_EXAMPLES)
def test_every_example_agrees_with_the_overdamped_route(name, mobility, files):
    spec, orb = files(name, mobility)
    res = simulate.simulate(spec, _eps(spec), orbit=orb, **RUN)
    ag = agreement(res)
    tol = TOL
    assert res.settings.mobility == mobility
    size = float(np.ptp(spec.positions, axis=0).max())
    for key in ("distance", "angle"):
        if getattr(ag, f"reference_{key}") < 1e-14:     # vanishes (stokes): round-off, ~1e-16
            assert getattr(res, key) < ZERO * (size if key == "distance" else 1.0), (key, ag)
        else:
            assert abs(getattr(ag, f"{key}_relative_error")) < tol, (key, ag)
    if orb.work != 0:
        assert abs(ag.work_relative_error) < tol, ag
    if mobility == "stokes":
        # Each sphere feels only its own drag: the drag-weighted centre (here the centroid: equal
        # radii) cannot move; a swimmer whose shape loop encloses area in a plane still turns.
        assert res.distance < ZERO * size
        if name in ("triangle", "tetrahedron"):
            assert res.angle > 0.01


def test_the_flagellums_gap_is_its_servos_first_order(files, monkeypatch):
    # The flagellum against the overdamped route at the servo gain of the runs and at four times
    # it (2 periods, 2 levels): the gap is first order in 1 / SERVO_KV (measured 6.35e-4 ->
    # 1.55e-4, a ratio of 4.1; asserted 3 to 5), so it is the servos' and goes to zero with them;
    # at the runs' gain it is below 1e-3.
    spec, orb = files("flagellum", "rpy")
    gaps, kv = [], builder.SERVO_KV
    for factor in (1.0, 4.0):
        monkeypatch.setattr(builder, "SERVO_KV", kv * factor)
        res = simulate.simulate(spec, None, orbit=orb, periods=2, levels=2)
        gaps.append(abs(agreement(res).distance_relative_error))
    assert gaps[0] < 1e-3 and 3.0 < gaps[0] / gaps[1] < 5.0, gaps


def test_the_same_swimmer_named_two_ways_gives_the_same_numbers(paper, files):
    """--variant two-muscle and --swimmer table1 are one swimmer: same delta_x, W, same model."""
    case, reduced = paper("two-muscle")
    spec, orb = files("table1")
    assert case.spec == spec
    a = simulate.simulate(case.spec, 0.7, orbit=reduced, periods=2, levels=2)
    b = simulate.simulate(spec, 0.7, orbit=orb, periods=2, levels=2)
    assert a.layout == b.layout == "line"
    assert a.delta_x == pytest.approx(b.delta_x, rel=1e-9)
    assert a.work == pytest.approx(b.work, rel=1e-9)


def test_stokes_mobility_does_not_move(paper):
    case, orbit = paper("two-muscle", "stokes")
    res = simulate.simulate(case.spec, 0.7, periods=20, orbit=orbit, levels=2)
    assert abs(res.delta_x) < 1e-9 and abs(res.delta_x_raw) < 1e-9
    assert all(abs(lv.delta_x) < 1e-9 for lv in res.levels)


def test_from_rest_relaxes_to_the_orbit(paper):
    case, orbit = paper("two-muscle")
    res = simulate.simulate(case.spec, 0.7, periods=20, start="rest", orbit=orbit, levels=2)
    ag = agreement(res)
    assert abs(ag.relative_error) < 1e-3 and ag.loop_error < 1e-3


def test_error_falls_with_stokes_number_first_order(paper):
    """Error against the reduced model along St -> 0: fitted order 1 in St (dt halved along)."""
    case, orbit = paper("two-muscle")
    St = np.array([0.02, 0.01, 0.005])
    errs, dxs = [], []
    for k, s in enumerate(St):
        sw = _build(case, stokes_number=s, timestep=2 * math.pi / (250 * 2**k))
        r = simulate.run(sw, 3, orbit, samples_per_period=50)
        sl = r.last_period()
        L = np.array([orbit.lengths_at(t) for t in r.t[sl]])
        errs.append(np.max(np.abs(r.lengths[sl] - L)))
        dxs.append(r.delta_x - orbit.delta_x)
    assert fitted_order(St, errs) == pytest.approx(1.0, abs=0.1)
    assert fitted_order(St, dxs) == pytest.approx(1.0, abs=0.1)
    # Richardson removes the first-order term: the extrapolated errors fall at second order.
    r1 = [2 * dxs[k + 1] - dxs[k] for k in range(2)]
    assert abs(r1[1]) < abs(r1[0]) / 3


def test_error_falls_with_stokes_number_at_fixed_dt(paper):
    """At fixed dt the differences between St and St/2 halve: first order in St."""
    case, orbit = paper("two-muscle")
    dt = 2 * math.pi / 2000
    St = [0.04, 0.02, 0.01]
    dx = [simulate.run(_build(case, stokes_number=s, timestep=dt), 3, orbit,
                       samples_per_period=10).delta_x for s in St]
    assert fitted_order(St[:2], [dx[0] - dx[1], dx[1] - dx[2]]) == pytest.approx(1.0, abs=0.1)


def test_large_timestep_is_stable_with_tiny_mass(paper):
    """The drag is implicit: dt = 2 pi / 200 runs with St = 1e-6 (dt * 6 pi a / m ~ 3e4)."""
    case, orbit = paper("two-muscle")
    r = simulate.run(_build(case, stokes_number=1e-6, timestep=2 * math.pi / 200), 3, orbit)
    assert abs(r.delta_x / orbit.delta_x - 1) < 0.1


def test_close_spheres_need_more_implicit_drag(paper):
    """alpha = 0.2: R reaches 3.5 x 6 pi alpha, the lagged interaction with kappa = 1 is unstable
    at St << dt and stops with a divergence error; the automatic kappa runs and agrees."""
    p = Params(variant="two-muscle", Js=4.0, Jp=3.0, K=2.0, alpha=0.2, lambda1=0.5)
    case, orbit = paper("two-muscle", eps=0.3, params=p)
    kw = dict(stokes_number=1e-4, timestep=2 * math.pi / 500,
              ce_fraction=rest_length_split(case.spec, orbit))
    with pytest.raises(DivergenceError, match="unstable"):
        simulate.run(_build(case, implicit_drag=1.0, **kw), 2, orbit)
    kappa = builder.implicit_drag_factor(case.spec.radii, "oseen", orbit.positions)
    assert kappa > 2
    r = simulate.run(_build(case, implicit_drag=kappa, **kw), 3, orbit)
    assert abs(r.delta_x / orbit.delta_x - 1) < 0.05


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
        case = cases.stroke_case(Stroke(alpha=alpha, d=(0.02, 0.02)))
        res = simulate.simulate(case.spec, periods=2, levels=2)
        refs = case.references()
        assert res.delta_x > 0  # arm 1 leads: towards sphere 3
        # against the exact quadrature along the stroke (an independent route)
        assert res.delta_x == pytest.approx(refs["quadrature_delta_x"], rel=1e-4)
        ratios.append(res.delta_x / refs["V0_delta_x"])
    excess = np.array(ratios) - 1
    assert np.all(excess > 0) and np.all(np.diff(excess) < 0)
    assert fitted_order([0.1, 0.05, 0.025], excess) == pytest.approx(1.0, abs=0.2)
    swapped = cases.stroke_case(Stroke(alpha=0.05, d=(0.02, 0.02), phi=(0.0, math.pi / 2)))
    res = simulate.simulate(swapped.spec, periods=2, levels=2)
    assert res.delta_x == pytest.approx(ratios[1] * swapped.references()["V0_delta_x"], rel=1e-3)
    assert res.delta_x < 0


# -- safety ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("layout", ["line", "space"])
@pytest.mark.parametrize("force_path", FORCE_PATHS)
def test_a_contractile_element_that_runs_out_of_length_stops_the_run(force_path, layout, paper):
    case, orbit = paper("two-muscle")
    sw = _build(case, ce_fraction=0.3, force_path=force_path, layout=layout)
    with pytest.raises(NodeCrossingError, match=r"contractile element of arms\[0\]"):
        simulate.run(sw, 2, orbit)


def test_series_spring_too_short_stops_with_node_crossing(paper):
    case, orbit = paper("two-muscle")
    sw = _build(case, ce_fraction=0.75)  # series rest 0.125 < its shortening 0.16
    with pytest.raises(NodeCrossingError, match=r"series spring of arms\[0\]"):
        simulate.run(sw, 2, orbit)


@pytest.mark.parametrize("force_path", FORCE_PATHS)
def test_sphere_overlap_stops_the_run(force_path):
    # Big spheres (2a = 0.4 of the rest length 0.5): arm 0 shrinks below 2a in the first period.
    p = Params(variant="two-muscle", Js=4.0, Jp=3.0, K=2.0, alpha=0.2, lambda1=0.5)
    case = cases.paper_case(p, table_forcing("two-muscle"), 0.7)
    sw = _build(case, ce_fraction=0.5, force_path=force_path)
    with pytest.raises(hydro.HydroError, match="spheres 0 and 1 overlap"):
        simulate.run(sw, 2, start="rest")


@needs_plugin
def test_plugin_error_records_become_named_errors(paper):
    # The plugins write their first error into their state (tests/test_plugin.py triggers each
    # one in C); the runner turns the record into the swimmer's own words.
    case, _ = paper("two-muscle")
    sw = _build(case, force_path="plugin")
    d = mujoco.MjData(sw.model)
    mujoco.mj_forward(sw.model, d)
    check = runner.Checks()
    check.start(sw, d, 1)
    expected = {"INDEFINITE": (hydro.HydroError, "not positive definite"),
                "OVERLAP": (hydro.HydroError, "spheres 1 and 2 overlap"),
                "CE_LENGTH": (NodeCrossingError, r"contractile element of arms\[1\]"),
                "SERIES_LENGTH": (NodeCrossingError, r"series spring of arms\[0\]"),
                "UNSTABLE": (DivergenceError, "unstable"),
                "NONFINITE": (DivergenceError, "diverged")}
    node = {"CE_LENGTH": 1, "SERIES_LENGTH": 0}
    adr = sw.error_states[0]
    for name, (error, text) in expected.items():
        code = plugin.code(name)
        i, j = (1, 2) if name == "OVERLAP" else (node.get(name, 0), -1)
        d.plugin_state[adr:adr + 5] = [code, 1.5, i, j, 0.15]
        with pytest.raises(error, match=text):
            check.sample(sw, d, 0)


def test_non_finite_state_is_divergence(paper):
    case, orbit = paper("two-muscle")
    sw = _build(case)
    d = mujoco.MjData(sw.model)
    start_state(sw, d, orbit)
    d.qvel[0] = math.nan
    with pytest.raises(DivergenceError, match="diverged"):
        sw.check_state(d)


@pytest.mark.parametrize("force_path", FORCE_PATHS)
def test_explicit_drag_at_tiny_mass_diverges_with_an_error(paper, force_path):
    """Without the implicit joint damping the drag is explicit and m/(6 pi a) << dt blows up."""
    case, orbit = paper("two-muscle")
    sw = _build(case, stokes_number=1e-4, timestep=2 * math.pi / 200, implicit_drag=0.0,
                force_path=force_path)
    with pytest.raises(DivergenceError, match="unstable"):
        simulate.run(sw, 1, orbit)


def test_bad_settings_are_rejected_with_advice(paper):
    case, _ = paper("two-muscle")
    with pytest.raises(ValueError, match="extrapolation"):
        _build(case, stokes_number=0.0)
    with pytest.raises(ValueError, match="overlap"):
        Stroke(alpha=0.1, d=(0.35, 0.05))
    with pytest.raises(ValueError, match="divide"):
        simulate.run(_build(case, timestep=0.001), 1, start="rest")
    with pytest.raises(ValueError, match="layout='line' does not hold"):
        builder.build(load_swimmer("triangle"), layout="line")


def test_the_model_has_named_elements_and_its_runs_repeat(files):
    spec, orb = files("tetrahedron")
    sw = builder.build(spec, None, timestep=2 * math.pi / 250)
    m = sw.model
    assert sw.layout == "space" and m.nbody == 1 + 4 and m.njnt == 12 and m.ntendon == 6
    for i in range(m.nu):
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
    if sw.force_path == "plugin":
        assert "mjswim.hydro" in sw.spec.to_xml()
    a, b = simulate.run(sw, 1, orb), simulate.run(sw, 1, orb)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.tensions, b.tensions)
    d = mujoco.MjData(m)
    start_state(sw, d, orb)
    assert not runner.error_records(sw, d)

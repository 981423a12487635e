"""Swimmer files through MuJoCo (spheres free in 3D, engine plugins) against the general
overdamped route, every shipped example under every mobility; the two force paths; the checks."""

import math

import mujoco
import numpy as np
import pytest

from mjswim.engine import bead_multibody as bm
from mjswim.models import beads
from mjswim.engine import plugin, runner
from mjswim.studies.crosscheck import swimmer_agreement
from mjswim.errors import NodeCrossingError
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2
from mjswim.models.reduced import periodic_orbit
from mjswim.swimmers import example_names, load_swimmer

# Four periods started on the overdamped orbit, three levels of St and dt halved together from
# St = 1e-2, dt = 2 pi / 1000 (28 000 steps): the extrapolated displacement, rotation and W agree
# with the overdamped route to 1e-5 or better on every example (measured: 8e-6 at worst, the
# tetrahedron's small displacement), ten times inside the 1e-4.  Asserted at 2e-5: the
# runs are deterministic, so that is what the measurement supports with a margin of two.
RUN = dict(periods=4, levels=3)
TOL = 2e-5
# A displacement or rotation that vanishes: round-off (~1e-16) in the overdamped route, and in
# MuJoCo what the extrapolation leaves of the spheres' inertia (measured: up to 6e-10 for the
# rotating tetrahedron under stokes): below 1e-6 of the swimmer's size, while the translations
# of the examples under oseen and rpy are 1e-4 to 1e-2 of it.
ZERO = 1e-6


def _eps(spec):
    return 0.7 if spec.muscles else None


@pytest.fixture(scope="module")
def orbits():
    cache = {}

    def get(name, mobility):
        if (name, mobility) not in cache:
            spec = load_swimmer(name).with_mobility(mobility)
            cache[name, mobility] = (spec, beads.periodic_orbit(spec, _eps(spec)))
        return cache[name, mobility]
    return get


@pytest.mark.parametrize("mobility", ["oseen", "rpy", "stokes"])
@pytest.mark.parametrize("name", example_names())
def test_every_example_agrees_with_the_overdamped_route(name, mobility, orbits):
    spec, orb = orbits(name, mobility)
    res = bm.simulate_swimmer(spec, _eps(spec), orbit=orb, **RUN)
    ag = swimmer_agreement(res)
    assert res.settings.mobility == mobility
    size = float(np.ptp(spec.positions, axis=0).max())
    for key in ("distance", "angle"):
        if ag[f"reference_{key}"] < 1e-14:     # vanishes (stokes): round-off, ~1e-16
            assert getattr(res, key) < ZERO * (size if key == "distance" else 1.0), (key, ag)
        else:
            assert abs(ag[f"{key}_relative_error"]) < TOL, (key, ag)
    if orb.work != 0:
        assert abs(ag["work_relative_error"]) < TOL, ag
    if mobility == "stokes":
        # Each sphere feels only its own drag: the drag-weighted centre (here the centroid: equal
        # radii) cannot move; a swimmer whose shape loop encloses area in a plane still turns.
        assert res.distance < ZERO * size
        if name in ("triangle", "tetrahedron"):
            assert res.angle > 0.01


def test_the_papers_tables_from_their_files_give_the_reduced_model(orbits):
    for name, params in (("table1", table1()), ("table2", table2())):
        spec, orb = orbits(name, "oseen")
        reduced = periodic_orbit(params, table_forcing(params.variant), 0.7)
        res = bm.simulate_swimmer(spec, 0.7, orbit=orb, **RUN)
        assert res.displacement[0] == pytest.approx(reduced.delta_x_oseen, rel=TOL)
        assert res.work == pytest.approx(reduced.work, rel=TOL)
        assert np.all(np.abs(res.displacement[1:]) < 1e-14) and res.angle < 1e-14  # on the axis


ROUND_OFF = 1e-10


@pytest.mark.skipif(not plugin.available(), reason="no C compiler")
@pytest.mark.parametrize("name", ["table1", "najafi-golestanian", "triangle"])
def test_the_plugins_and_the_python_force_step_the_same_swimmer(name, orbits):
    # Hill muscles (act = CE length) and servo feed-forward in C against the builtin actuators
    # stepped from Python: one period.  Collinear swimmers agree to round-off.  The planar
    # triangle's servos act on tendons whose directions turn: there the discrete integrator's
    # implicit step sees the plugin's force and the applied one differently, and the two runs
    # differ by a term that falls faster than dt^2 (measured 1.8e-8 at 200 steps a period,
    # 3.7e-10 at 800 on mujoco 4.0.1): two integrations of one model converging together.
    # MuJoCo 4.1.0 treats the two alike: they agree to round-off (1.7e-12 at 200 steps).  The
    # property asserted is the convergence: the gap falls at least as dt^2 until it reaches the
    # round-off of one period's positions (ROUND_OFF, 100 x that measured 1.7e-12).
    spec, orb = orbits(name, "oseen")

    def difference(n):
        runs = [bm.run(bm.swimmer_model(spec, _eps(spec), orbit=orb, timestep=2 * math.pi / n,
                                        force_path=path)[0], 1, orb) for path in ("plugin", "python")]
        return float(np.max(np.abs(runs[0].positions - runs[1].positions)))

    if name == "triangle":
        coarse, fine = difference(200), difference(800)
        assert coarse < 1e-7 and fine < max(coarse / 16, ROUND_OFF)
    else:
        assert difference(200) < 1e-13


@pytest.mark.parametrize("force_path", ["plugin", "python"] if plugin.available() else ["python"])
def test_a_contractile_element_that_runs_out_of_length_stops_the_run(force_path, orbits):
    spec, orb = orbits("table1", "oseen")
    sw, _, _ = bm.swimmer_model(spec, 0.7, orbit=orb, ce_fraction=0.3, force_path=force_path)
    with pytest.raises(NodeCrossingError, match=r"contractile element of arms\[0\]"):
        bm.run(sw, 1, orb)


def test_the_model_is_a_file_with_named_elements_and_its_runs_repeat(orbits):
    spec, orb = orbits("tetrahedron", "oseen")
    sw, _, _ = bm.swimmer_model(spec, None, orbit=orb, timestep=2 * math.pi / 250)
    m = sw.model
    assert m.nbody == 1 + 4 and m.njnt == 12 and m.ntendon == 6
    for i in range(m.nu):
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
    if sw.force_path == "plugin":
        assert "mjswim.hydro" in sw.spec.to_xml()
    a, b = bm.run(sw, 1, orb), bm.run(sw, 1, orb)
    assert np.array_equal(a.positions, b.positions)
    # the checks see every sample: runner.Checks is first in the loop
    d = mujoco.MjData(m)
    bm.start_state(sw, d, orb)
    assert not runner.error_records(sw, d)

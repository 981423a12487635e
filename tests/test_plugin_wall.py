"""The wall mobilities of the mjswim.hydro plugin (rpy-wall, oseen-wall: spheres above a plane
no-slip wall at z = 0) against mjswim.hydro, and the WALL error on both force paths.

The plugin is pinned to :func:`mjswim.hydro.drag_forces` as the free-space mobilities are
(tests/test_plugin.py), over random spheres near contact and near the wall, with the exact
factorisation and with cg at its documented tolerance; a sphere whose centre comes to its radius
from the wall stops a run on the plugins and on the Python force path with the same one-line
message.
"""

import math

import mujoco
import numpy as np
import pytest

from mjswim import hydro
from mjswim.engine import builder, plugin, runner
from mjswim.engine.swimmer import start_state
from mjswim.errors import HydroError
from mjswim.settings import WALL_MOBILITIES
from mjswim.swimmers import SphereSpec, SpringArm, SwimmerSpec

from test_plugin import (COMPILER, REASON, assert_every_pair_covered,
                         cg_over_random_configurations, force_against_drag_forces, hydro_model,
                         random_spheres)

pytestmark = pytest.mark.skipif(COMPILER is None, reason=f"plugins unavailable: {REASON}")


def lift(rng, x, a, near_wall):
    """x moved along z so that every sphere is above the wall: the lowest (its gap z - a the
    smallest) at a gap of 1e-6 to 0.1 of its radius (``near_wall``) or of 0.1 to 2 radii."""
    k = int(np.argmin(x[:, 2] - a))
    gap = 10 ** rng.uniform(-6, -1) if near_wall else rng.uniform(0.1, 2.0)
    out = x.copy()
    out[:, 2] += a[k] * (1 + gap) - x[k, 2]
    return out


# -- the force against mjswim.hydro ----------------------------------------------------------------

def test_wall_force_is_drag_forces_plus_b0_v_over_the_admissible_domain():
    # test_plugin.force_against_drag_forces (random N, radii, positions down to 1e-6 of the radii
    # from contact, velocities, b0, mu) above the wall, half the cases with the lowest sphere
    # 1e-6 to 0.1 of its radius from it: both wall mobilities, each with every joint layout on a
    # line along a coordinate axis (parallel to the wall, or normal to it) moving along it
    # (three slides, a free joint or one slide along the axis per sphere) and off it.  The
    # free-space models' collinear solves do not apply (the wall pulls a line parallel to it out
    # of line), so the force has components across the line that the full solve gives.
    # Tolerance as for the free-space models (test_plugin.py): both sides solve M y = v by a
    # backward-stable Cholesky of M assembled to a few ulps per entry, a relative error of at
    # most about 3N eps cond(M) each in y; the b0 v term adds eps |b0 v|.  Measured: at most
    # 0.1 of that bound (0.093: oseen-wall, three slides).
    counts, run, compared = force_against_drag_forces(
        20250101, WALL_MOBILITIES, solver="cholesky",
        place=lambda rng, x, a: lift(rng, x, a, near_wall=rng.random() < 0.5))
    assert counts["compared"] > 250 and counts["refused"] >= 5, counts
    assert counts["collinear"] >= 100 and counts["across"] >= 20, counts
    assert counts["near_contact"] > 20 and counts["near_wall"] > 50, counts
    assert_every_pair_covered(run, compared, WALL_MOBILITIES)


def place_above_the_wall(rng, x, a, case):
    """x lifted above the wall (the lowest sphere near it in the even cases), then by half the
    renewal distance more: room for the reference's shift."""
    x = lift(rng, x, a, case % 2 == 0)
    x[:, 2] += 0.5 * plugin.CG_REFERENCE_SHIFT * a.max()
    return x


@pytest.mark.parametrize("mobility, spacing", [("rpy-wall", "near contact"),
                                              ("oseen-wall", "spaced"),
                                              ("oseen-wall", "near contact")])
def test_wall_cg_force_is_the_exact_force_within_its_tolerance(mobility, spacing):
    # As tests/test_plugin.py's for free space: clouds of 20 to 48 spheres of unequal radii
    # (near contact, or spaced), above the wall (the lowest 1e-6 to 0.1, or 0.1 to 2, radii from
    # it); the reference shifted at random by 0.3 to 0.95 of the renewal distance and translated
    # parallel to the wall (the renewal rule takes out a mean shift along it only: one normal to
    # it changes M), lifted where it would dip into the wall.  oseen-wall iterates only on its
    # certificate of definiteness and otherwise records what solver="cholesky" records.
    cg_over_random_configurations(17, mobility, spacing, place=place_above_the_wall,
                                  translation=lambda rng: [*rng.normal(size=2), 0.0])


def test_wall_cg_renews_when_the_spheres_move_normal_to_the_wall():
    # A translation parallel to the wall leaves M as it is; one normal to it does not: half a
    # radius down renews the reference (the exact solve), the same parallel to the wall does not.
    rng = np.random.default_rng(18)
    n = 24
    a = np.full(n, 0.05)
    x = lift(rng, random_spheres(rng, n, a), a, False)
    x[:, 2] += 0.1
    model = hydro_model(x, a, "rpy-wall", timestep=1e-6)
    data = plugin.make_data(model)
    data.qvel[:] = rng.normal(size=3 * n)
    mujoco.mj_forward(model, data)
    st = plugin.solver_state(model, data, 0)
    assert st["reference"] == 1 and st["iterations"] == 0
    for move, renews in (([0.03, -0.02, 0.0], False), ([0.0, 0.0, -0.03], True)):
        data.qpos[:] = np.tile(move, n)
        mujoco.mj_forward(model, data)
        assert (plugin.solver_state(model, data, 0)["iterations"] == 0) == renews, move


# -- the WALL error --------------------------------------------------------------------------------

@pytest.mark.parametrize("mobility", WALL_MOBILITIES)
@pytest.mark.parametrize("n, joint, solver", [(3, "slide", "auto"), (3, "line", "auto"),
                                              (24, "free", "cg"), (24, "slide", "cholesky")])
def test_a_sphere_at_the_wall_is_recorded_and_stops_the_force(mobility, n, joint, solver):
    # Sphere 1 with its centre at its radius from the wall (z = a): code WALL, sphere 1, value
    # its height; no force once recorded.  Spheres along x (the line layout's one slide per
    # sphere included: the free-space collinear step does not serve a wall).  A free-space
    # mobility has no wall: the same spheres are no error.
    a = 0.05
    x = np.zeros((n, 3))
    x[:, 0] = 0.2 * np.arange(n)
    x[:, 2] = 0.3
    x[1, 2] = a
    model = hydro_model(x, a, mobility, joint=joint, timestep=1e-3, solver=solver)
    data = plugin.make_data(model)
    data.qvel[:] = 0.01
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)[:5]
    assert (code, i, j, value) == (plugin.code("WALL"), 1, -1, a)
    assert np.all(data.qfrc_passive == 0)
    err = plugin.first_error(model, data)
    assert isinstance(err.exception(), HydroError) and "wall" in err.message
    free = hydro_model(x, a, "rpy", joint=joint, timestep=1e-3)
    fdata = plugin.make_data(free)
    mujoco.mj_forward(free, fdata)
    assert plugin.first_error(free, fdata) is None


def pushed_pair(mobility):
    """Two spheres (radius 0.05) above the wall, one over the other, 0.3 apart, joined by a
    spring of rest length 0.8 (stiffness 2): it pushes them apart, the lower one into the wall."""
    spheres = (SphereSpec(0.05, (0.0, 0.0, 0.08)), SphereSpec(0.05, (0.02, 0.0, 0.38)))
    return SwimmerSpec(spheres, (SpringArm((0, 1), 0.8, 2.0),), mobility)


WALL_MESSAGE = (r"^sphere 0 touched the wall at t\* = \S+ \(period \S+\) \(centre 0\.0[45]\d* above "
                r"it, radius 0\.05\): ")


@pytest.mark.parametrize("mobility", WALL_MOBILITIES)
def test_a_sphere_driven_into_the_wall_stops_the_run_on_both_force_paths(mobility):
    # The same step on both paths: the plugins record WALL inside mj_step, the Python path's
    # check_state raises before the step that would use the state; one line that names the
    # sphere and says "wall", the time and its height.
    times = {}
    for path in ("plugin", "python"):
        sw = builder.build(pushed_pair(mobility), force_path=path)
        assert sw.force_path == path and sw.layout == "space"
        data = plugin.make_data(sw.model) if path == "plugin" else mujoco.MjData(sw.model)
        start_state(sw, data, start="rest")
        with pytest.raises(HydroError, match=WALL_MESSAGE) as info:
            runner.run(sw, data, runner.chunks(sw.steps_per_period, 20, 2))
        message = str(info.value)
        assert "\n" not in message and "wall" in message
        times[path] = float(message.split("t* = ")[1].split()[0])
    assert times["plugin"] == times["python"] > 0


def test_a_start_at_the_wall_is_refused_on_both_force_paths():
    # The plugin path: the Swimmer's check of the start; the Python path meets the force law's
    # own refusal first (mjswim.hydro.check_spheres, in the force it applies at the start).
    spec = pushed_pair("rpy-wall").moved(np.eye(3), (0.0, 0.0, -0.03))  # sphere 0 at z = a
    for path, message in (("plugin", r"^sphere 0 touched the wall at t\* = 0 "),
                          ("python", r"^sphere 0 is not above the wall: ")):
        sw = builder.build(spec, force_path=path)
        data = plugin.make_data(sw.model) if path == "plugin" else mujoco.MjData(sw.model)
        with pytest.raises(HydroError, match=message):
            start_state(sw, data, start="rest")
    with pytest.raises(HydroError, match="wall"):
        hydro.check_spheres(spec.positions, spec.radii, "rpy-wall")

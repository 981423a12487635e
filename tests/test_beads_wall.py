"""The bead model above a plane wall: the state in space with the wall's symmetry, a sphere into
the wall in one line, free space as the wall recedes, no relative orbit where the height drifts
(said at once), a run that ends at the wall, and the classification of the states above it."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import fitted_order
from mjswim.errors import HydroError, OrbitError, ParameterError
from mjswim.models import beads
from mjswim.models.trajectory import (CONTACT_GAP, ESCAPE_RISE, SETTLED, classify_heights,
                                      classify_wall_state)
from mjswim.swimmers import BendSpec, SphereSpec, SwimmerSpec, load_swimmer

UP = np.eye(3)


def _ng_bent(mobility: str = "rpy-wall") -> SwimmerSpec:
    """The Najafi-Golestanian swimmer with a bend at its middle sphere: in space (above a wall)
    its two arms alone would leave it free to bend."""
    ng = load_swimmer("najafi-golestanian")
    return SwimmerSpec(ng.spheres, ng.arms, mobility, bends=(BendSpec((0, 1, 2), 1.0),))


def test_above_a_wall_the_state_is_in_space_with_the_walls_symmetry():
    """A swimmer on the x axis: free space keeps it on its line (3 coordinates); the wall does
    not (its images push the spheres towards or away from it), so 9, and the symmetry is the
    translations along x, y and the rotation about z."""
    free = beads.BeadModel(_ng_bent("rpy"))
    wall = beads.BeadModel(_ng_bent().moved(UP, (0.0, 0.0, 1.0)))
    assert (free.d, free.n) == (1, 3) and (wall.d, wall.n) == (3, 9)
    L, c = beads.rigid_generators(wall)
    assert len(c) == 3
    y = wall.start()
    v = wall.rhs(0.7, y)
    # the field is equivariant under the wall's motions: turned about z and moved along x, y
    R = Rotation.from_rotvec([0.0, 0.0, 0.8]).as_matrix()
    moved = (wall.positions(y) @ R.T + [0.3, -0.2, 0.0]).ravel()
    assert np.allclose(wall.rhs(0.7, moved), (wall.positions(v) @ R.T).ravel(), atol=1e-15)
    # ... but not under a vertical move: the wall is there
    assert not np.allclose(wall.rhs(0.7, y + np.tile([0.0, 0.0, 0.5], 3)), v, atol=1e-9)
    assert np.max(np.abs(wall.positions(v)[:, 2])) > 1e-6            # it leaves the line


def test_a_sphere_into_the_wall_is_one_line():
    spec = _ng_bent().moved(UP, (0.0, 0.0, 0.05))        # centres at z = a: touching
    with pytest.raises(HydroError) as err:
        beads.BeadModel(spec)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("sphere 0 is not above the wall")
    low = _ng_bent().positions + [0.0, 0.0, 1.0]
    low[2, 2] = 0.03                                      # below its radius 0.05
    with pytest.raises(HydroError, match="sphere 2 is not above the wall"):
        beads.trajectory(_ng_bent().moved(UP, (0.0, 0.0, 1.0)), start=low)


def test_far_from_the_wall_a_swimmer_tends_to_free_space():
    """Its displacement over a period less free space's (rpy, the wall mobility's own free part)
    falls with the height h: a force-free swimmer's image is a force dipole's, so the wall's
    correction falls at least as h^-2 (fitted -2.5 from h = 1 to 8)."""
    free = beads.trajectory(_ng_bent("rpy"), periods=1, samples_per_period=2).displacements[0]
    hs = np.array([1.0, 2.0, 4.0, 8.0])
    corr = []
    for h in hs:
        run = beads.trajectory(_ng_bent().moved(UP, (0.0, 0.0, h)), periods=1, samples_per_period=2)
        assert run.heights.shape == (1, 2) and run.heights[0, 0] == pytest.approx(h, abs=1e-15)
        corr.append(np.linalg.norm(run.displacements[0] - free))
    assert np.all(np.diff(corr) < 0) and corr[-1] < 1e-4 * np.linalg.norm(free)
    assert fitted_order(hs, corr) < -2.0


def test_no_relative_orbit_where_the_height_drifts_is_said_at_once():
    """Above the wall this swimmer's height does not come back after a period: Newton's iterates
    go after a height where the mean vertical velocity vanishes, and are stopped once they have
    moved it by half the file's height, with one line pointing to a trajectory."""
    with pytest.raises(OrbitError) as err:
        beads.periodic_orbit(_ng_bent().moved(UP, (0.0, 0.0, 0.5)))
    msg = str(err.value)
    assert "\n" not in msg and "above the wall" in msg and "mjswim trajectory" in msg
    assert "height from z = 0.5" in msg


def _tilted_down(gap: float) -> SwimmerSpec:
    """The bent Najafi-Golestanian swimmer pitched down towards +x, its lowest sphere ``gap``
    radii above contact."""
    spec = _ng_bent()
    R = Rotation.from_rotvec([0.0, 0.5, 0.0]).as_matrix()
    z = (spec.positions @ R.T)[:, 2].min()
    return spec.moved(R, (0.0, 0.0, 0.05 * (1.0 + gap) - z))


def test_a_run_that_reaches_the_wall_ends_there_trapped():
    run = beads.trajectory(_tilted_down(0.05), periods=3, samples_per_period=20)
    assert run.contact is not None and "\n" not in run.contact
    assert run.contact.startswith("sphere 2 reached the wall at t* = ")
    assert 0 < run.contact_time < 3 * 2 * math.pi and run.periods < 3
    assert run.t[-1] <= run.contact_time and len(run.heights[0]) == run.periods + 1
    # the gap where it stopped is the contact gap, and it fell period after period
    z = run.positions[-1][:, 2] - 0.05
    assert z.min() > 0 and np.all(np.diff(run.gaps[0]) < 0)
    state = classify_wall_state(run)
    assert state.state == "trapped" and "reached the wall" in state.reason
    assert CONTACT_GAP * 0.05 < run.gaps[0, 0]
    # a tilt towards the wall: the axis from sphere 0 to sphere 2 falls
    assert np.all(run.tilts[0] < 0)


def test_a_free_space_run_has_no_wall_state():
    run = beads.trajectory(load_swimmer("triangle"), periods=1, samples_per_period=2)
    with pytest.raises(ParameterError, match="no wall"):
        classify_wall_state(run)


# -- the classification on clear cases ------------------------------------------------------------

K = np.arange(13)


def test_classify_escaping():
    h = 1.0 + 0.05 * K                                    # rising at a steady rate
    state = classify_heights(h, tilts=0.3 + 0 * K, gaps=h - 0.1, radius=0.05)
    assert state.state == "escaping" and state.rate == pytest.approx(0.05)
    # the same rise, too small to call over this run: a drift to be decided
    small = 1.0 + 1e-6 * K
    assert classify_heights(small).state == "undetermined"
    assert (small[-1] - small[0]) < ESCAPE_RISE * small[0]


def test_classify_gliding():
    h = 0.5 + 0.2 * 0.3 ** K                              # geometric approach to 0.5
    state = classify_heights(h, tilts=0.1 + 0.05 * 0.3 ** K, gaps=h - 0.1, radius=0.05)
    assert state.state == "gliding" and state.height == pytest.approx(0.5, abs=1e-8)
    # still settling (the change to come above SETTLED of the height): not yet
    early = 0.5 + 0.2 * 0.9 ** K
    assert classify_heights(early).state == "undetermined"
    # the tilt must settle too
    assert classify_heights(h, tilts=0.01 * K).state == "undetermined"
    # exactly periodic (a relative periodic orbit above the wall)
    assert classify_heights(0.5 + 0 * K).state == "gliding"
    assert SETTLED < 1e-3


def test_classify_trapped():
    h = 0.06 + 0.2 * 0.3 ** K                             # settles with its lowest sphere near
    state = classify_heights(h, gaps=h - 0.05, radius=0.05)
    assert state.state == "trapped" and "from the wall" in state.reason
    hit = classify_heights(1.0 - 0.1 * K[:5], contact="sphere 1 reached the wall at t* = 25")
    assert hit.state == "trapped" and "sphere 1 reached the wall" in hit.reason
    # falling towards the wall, not there yet
    assert classify_heights(1.0 - 0.01 * K, gaps=0.9 - 0.01 * K, radius=0.05).state == "undetermined"
    with pytest.raises(ParameterError, match="at least 2 periods"):
        classify_heights([1.0, 1.1])


def test_the_walls_group_acts_as_its_exponential_and_measures_the_period():
    """BeadField.act (the rigid motion sphere by sphere) against the (n + 1)^2 exponential of the
    generators, in free space (six) and above the wall (three); and period_motion of a
    configuration moved by the wall's motion is that motion (heights unchanged)."""
    from mjswim.models.periodic import group_matrix

    rng = np.random.default_rng(3)
    for spec in (load_swimmer("tetrahedron"), load_swimmer("tetrahedron").with_mobility("rpy-wall")
                 .moved(UP, (0.0, 0.0, 1.0))):
        fld = beads.BeadField(beads.BeadModel(spec))
        xi = rng.normal(size=len(fld.symmetry[1]))
        w = fld.reference + 0.01 * rng.normal(size=fld.n)
        M = group_matrix(fld, xi, 1.3)
        assert np.allclose(fld.act(xi, np.array([1.3]), w[:, None])[:, 0], M[:-1, :-1] @ w + M[:-1, -1],
                           atol=1e-13)
    model = beads.BeadModel(load_swimmer("tetrahedron").with_mobility("rpy-wall")
                            .moved(Rotation.from_rotvec([0, 0.2, 0]).as_matrix(), (0, 0, 1.0)))
    first = model.lab(model.x_file)
    R = Rotation.from_rotvec([0.0, 0.0, 0.3]).as_matrix()
    last = first @ R.T + [0.2, 0.1, 0.0]
    d, rot = model.period_motion(first, last)
    assert np.allclose(rot, [0.0, 0.0, 0.3], atol=1e-13)
    assert d[2] == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(d) == pytest.approx(np.linalg.norm(last.mean(0) - first.mean(0)), rel=1e-13)

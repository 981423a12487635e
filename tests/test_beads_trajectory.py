"""Trajectories of the general bead model: the integrator's accuracy (two tolerances, and a run
started on an orbit against the orbit's rigid motion), a run that goes on from another's end,
several swimmers in one file (refused by periodic_orbit; far apart, each as if alone to the
order of their interaction), bends (a straight chain feels none, a bent one straightens), the
record's JSON."""

import json
import math

import numpy as np
import pytest

from conftest import fitted_order
from mjswim.errors import OrbitError, ParameterError
from mjswim.models import beads
from mjswim.models.trajectory import Trajectory, TrajectorySettings
from mjswim.swimmers import BendSpec, PrescribedArm, SphereSpec, SpringArm, SwimmerSpec, load_swimmer


def test_two_tolerances_agree_over_twenty_periods():
    """Acceptance: rtol 1e-10 (the default) and 1e-11 over 20 periods of the triangle (it turns
    and translates): every sample within 1e-9 (measured 5e-11)."""
    spec = load_swimmer("triangle")
    a = beads.trajectory(spec, periods=20, samples_per_period=10)
    b = beads.trajectory(spec, periods=20, samples_per_period=10, rtol=1e-11)
    assert a.periods == b.periods == 20 and a.positions.shape == (201, 3, 3)
    assert np.max(np.abs(a.positions - b.positions)) < 1e-9
    assert np.max(np.abs(a.tensions - b.tensions)) < 1e-9
    assert a.settings.rtol == 1e-10 and a.solver["method"] == "LSODA"


def test_a_run_started_on_the_orbit_is_the_orbits_rigid_motion_period_after_period():
    """Acceptance: from the orbit's state at t* = 0, the run at t* = 2 pi k is the orbit's first
    configuration moved k times by its rigid motion per period (Orbit.positions_at), to 1e-8
    over 20 periods (measured 2e-11: the orbit is found to 1e-10, the run integrated at 1e-10)."""
    spec = load_swimmer("tetrahedron")
    orb = beads.periodic_orbit(spec)
    run = beads.trajectory(spec, periods=20, start=orb, samples_per_period=5)
    assert run.settings.start == "orbit"
    for k in range(21):
        assert np.max(np.abs(run.positions[5 * k] - orb.positions_at(2 * math.pi * k))) < 1e-8
    # the period's displacement, in the lab, is the orbit's turned by the accumulated rotation
    assert np.linalg.norm(run.displacements[0] - orb.displacement) < 1e-8


def test_a_muscle_swimmer_starts_from_the_orbits_tensions():
    spec = load_swimmer("table1")
    orb = beads.periodic_orbit(spec, 0.7)
    run = beads.trajectory(spec, 0.7, 2, start=orb, samples_per_period=8)
    assert np.allclose(run.muscle_tensions[0], orb.tensions[0], atol=1e-15)
    assert np.max(np.abs(run.tensions[::8] - orb.tensions[0])) < 1e-8
    assert np.allclose(run.displacements[:, 0], orb.delta_x, rtol=1e-7, atol=0)


def test_a_run_goes_on_from_the_end_of_another():
    spec = load_swimmer("chain4")
    whole = beads.trajectory(spec, periods=2, samples_per_period=4)
    first = beads.trajectory(spec, periods=1, samples_per_period=4)
    rest = beads.trajectory(spec, periods=1, samples_per_period=4, start=first)
    assert rest.settings.start == "trajectory"
    assert np.max(np.abs(rest.positions[-1] - whole.positions[-1])) < 1e-9
    # and from positions alone (muscles at zero tension)
    again = beads.trajectory(spec, periods=1, samples_per_period=4, start=spec.positions)
    assert np.array_equal(again.positions, first.positions)


def test_bad_starts_and_settings_are_one_line_errors():
    spec = load_swimmer("triangle")
    with pytest.raises(ParameterError, match=r"start: give .* positions \(3, 3\) .* shape \(4, 3\)"):
        beads.trajectory(spec, start=np.zeros((4, 3)))
    with pytest.raises(ParameterError, match="off the 2D subspace"):
        beads.trajectory(spec, start=spec.positions + [0.0, 0.0, 0.1])
    with pytest.raises(ParameterError, match="periods=0 must be an integer >= 1"):
        beads.trajectory(spec, periods=0)
    with pytest.raises(ParameterError, match="method='RK4': choose one of LSODA, Radau, BDF"):
        beads.trajectory(spec, method="RK4")
    with pytest.raises(ParameterError, match="another swimmer"):
        beads.trajectory(spec, start=beads.periodic_orbit(load_swimmer("najafi-golestanian")))
    with pytest.raises(ParameterError, match="give eps"):
        beads.trajectory(load_swimmer("table1"))


def test_the_record_is_strict_json():
    run = beads.trajectory(load_swimmer("triangle"), periods=2, samples_per_period=4)
    out = json.loads(json.dumps(run.as_dict(), allow_nan=False))
    assert out["periods"] == 2 and len(out["centroids"]) == 3 and len(out["displacements"]) == 2
    assert out["heights"] is None and out["tilts"] is None and out["contact"] is None
    assert out["groups"] == [[0, 1, 2]] and out["settings"] == run.settings.as_dict()
    assert set(out["solver"]) >= {"method", "steps", "rhs_evaluations", "jacobian_evaluations"}
    samples = json.loads(json.dumps(run.samples_dict(), allow_nan=False))
    assert np.array(samples["positions"]).shape == (9, 3, 3)
    assert np.allclose(run.centroids, run.positions[::4].mean(axis=1))
    assert isinstance(run, Trajectory) and isinstance(run.settings, TrajectorySettings)


# -- several swimmers ---------------------------------------------------------------------------

def _two(D: float) -> SwimmerSpec:
    """Two Najafi-Golestanian swimmers on the x axis, D apart."""
    ng = load_swimmer("najafi-golestanian")
    moved = tuple(SphereSpec(s.radius, (s.position[0] + D, 0.0, 0.0)) for s in ng.spheres)
    arms = tuple(PrescribedArm((a.spheres[0] + 3, a.spheres[1] + 3), a.rest, a.amplitude, a.phase)
                 for a in ng.arms)
    return SwimmerSpec(ng.spheres + moved, ng.arms + arms, "oseen")


def test_several_swimmers_have_no_periodic_orbit_of_one_body():
    with pytest.raises(OrbitError) as err:
        beads.periodic_orbit(_two(5.0))
    msg = str(err.value)
    assert "\n" not in msg and "2 swimmers" in msg and "[0, 1, 2]; [3, 4, 5]" in msg
    assert "no periodic orbit of one rigid body" in msg and "mjswim trajectory" in msg


def test_far_apart_swimmers_move_each_as_alone_to_the_order_of_their_interaction():
    """Each swimmer's far field is a force dipole: the other's velocity differs from its own
    alone by O(D^-2) (fitted order -2, measured -2.0), and its displacement over the periods by
    no more (measured O(D^-3): the dipole's oscillation averages out over a period)."""
    alone = beads.trajectory(load_swimmer("najafi-golestanian"), periods=2, samples_per_period=4)
    Ds = np.array([8.0, 16.0, 32.0])
    worst, drift = [], []
    for D in Ds:
        run = beads.trajectory(_two(D), periods=2, samples_per_period=4)
        assert run.group_centroids.shape == (2, 3, 3)
        second = run.positions[:, 3:] - [D, 0.0, 0.0]
        worst.append(max(np.max(np.abs(run.positions[:, :3] - alone.positions)),
                         np.max(np.abs(second - alone.positions))))
        drift.append(np.max(np.abs(run.group_displacements - alone.displacements[None])))
    assert fitted_order(Ds, worst) == pytest.approx(-2.0, abs=0.2)
    assert all(d < w for d, w in zip(drift, worst)) and worst[-1] < 1e-5


# -- bends --------------------------------------------------------------------------------------

def test_a_straight_chain_feels_no_bend():
    """A bend's force vanishes where its three spheres are in line, and the arms' equations see
    nothing of it: the chain with bends runs as the one without, to round-off."""
    with_bends = beads.chain_spec(5, bend=2.0).moved(
        np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), (0.1, 0.2, 0.3))
    without = SwimmerSpec(with_bends.spheres, with_bends.arms, with_bends.mobility)
    a = beads.trajectory(with_bends, periods=1, samples_per_period=8)
    b = beads.trajectory(without, periods=1, samples_per_period=8)
    assert np.max(np.abs(a.positions - b.positions)) < 1e-13
    # and it stays on its line (the y axis of the lab, after the rotation)
    assert np.max(np.abs(a.positions[:, :, [0, 2]] - [0.1, 0.3])) < 1e-13


def _bent_chain(stiffness: float) -> SwimmerSpec:
    """Five spheres on an arc in the (x, y) plane, springs at rest, bends at the inner three."""
    angles = np.radians([-40.0, -20.0, 0.0, 20.0, 40.0])
    R = 0.5 / (2 * math.sin(math.radians(10.0)))          # chord 0.5 between neighbours
    pts = [(R * math.sin(a), R * (1 - math.cos(a)), 0.0) for a in angles]
    spheres = tuple(SphereSpec(0.05, p) for p in pts)
    arms = tuple(SpringArm((k, k + 1), 0.5, 5.0) for k in range(4))
    bends = tuple(BendSpec((k - 1, k, k + 1), stiffness) for k in range(1, 4))
    return SwimmerSpec(spheres, arms, "oseen", bends=bends)


def _bend_angle(x):
    """The largest bend (pi - theta, radians) along a chain of centres (..., N, 3)."""
    u = x[..., :-2, :] - x[..., 1:-1, :]
    w = x[..., 2:, :] - x[..., 1:-1, :]
    c = np.sum(u * w, axis=-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(w, axis=-1))
    return (math.pi - np.arccos(np.clip(c, -1.0, 1.0))).max(axis=-1)


def test_a_bent_chain_straightens():
    """No actuation: the bends' and springs' energy is dissipated (its rate is -f . M f < 0), so
    it falls at every sample and the arc relaxes to a straight line, exponentially (the largest
    bend first grows a little, 0.349 -> 0.355 rad, as the end bends pass theirs inwards)."""
    spec = _bent_chain(0.2)
    run = beads.trajectory(spec, periods=3, samples_per_period=20)
    phi = _bend_angle(run.positions)
    assert phi[0] == pytest.approx(math.radians(20.0), rel=1e-12)
    assert np.all(np.diff(phi[5:]) < 0) and phi[-1] < 1e-4 * phi[0]
    energy = np.array([sum(b.energy(x) for b in spec.bends) for x in run.positions])
    energy += sum(a.stiffness / 2 * (run.lengths[:, k] - a.rest) ** 2 for k, a in enumerate(spec.arms))
    assert np.all(np.diff(energy) < 0)
    # a stiffer bend straightens faster
    stiff = beads.trajectory(_bent_chain(0.4), periods=1, samples_per_period=20)
    assert _bend_angle(stiff.positions[-1]) < _bend_angle(run.positions[20])


def test_the_arms_equations_see_the_bends():
    """A bent chain with strong bends, two prescribed arms and a damped spring: the bends' forces
    enter the arms' equations, so a prescribed arm keeps its prescribed length (were they left
    out, the arm's rate would be off by the bends' share and its length would lag behind by
    that over kappa), and the spring's tension is k (L - rest) + c L' with L' the rate of the
    run's own lengths."""
    angles = np.radians([0.0, 30.0, 50.0, 90.0])
    pts, p = [np.zeros(3)], np.zeros(3)
    lengths = [0.5 + 0.05, 0.5, 0.5 + 0.05 * math.cos(1.0)]
    for a, L in zip(angles[1:], lengths):
        p = p + L * np.array([math.cos(a), math.sin(a), 0.0])
        pts.append(p)
    spheres = tuple(SphereSpec(0.05, tuple(q)) for q in pts)
    arms = (PrescribedArm((0, 1), 0.5, 0.05, 0.0), SpringArm((1, 2), 0.5, 2.0, 0.5),
            PrescribedArm((2, 3), 0.5, 0.05, 1.0))
    spec = SwimmerSpec(spheres, arms, "oseen", bends=(BendSpec((0, 1, 2), 3.0), BendSpec((1, 2, 3), 3.0)))
    run = beads.trajectory(spec, periods=1, samples_per_period=400)
    for k in (0, 2):
        assert np.max(np.abs(run.lengths[:, k] - arms[k].length(run.t))) < 1e-8
    # (after the start-up transient, where the rate changes too fast for central differences)
    dt = run.t[1] - run.t[0]
    rate = (run.lengths[2:, 1] - run.lengths[:-2, 1]) / (2 * dt)      # error ~ dt^2 / 6 x L'''
    want = 2.0 * (run.lengths[1:-1, 1] - 0.5) + 0.5 * rate
    late = run.t[1:-1] > 1.0
    assert np.max(np.abs(run.tensions[1:-1, 1] - want)[late]) < 1e-5
    # and the bends did act: the chain's angles changed
    assert abs(_bend_angle(run.positions[-1]) - _bend_angle(run.positions[0])) > 1e-2

"""The general overdamped bead model against independent routes: the paper's reduced model, the
Najafi-Golestanian quadrature, the passive arm's own ODE, plain relaxation in the lab frame, and
the symmetries (rigid motions of the file, no translation without hydrodynamic interaction)."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mjswim.models import beads, reduced
from mjswim.errors import ParameterError
from mjswim.forcing import table_forcing
from mjswim.models.stroke import Stroke, exact_displacement
from mjswim.params import TABLE_EPS, table1, table2
from mjswim.settings import OrbitSettings
from mjswim.models.passive_arm import PassiveArmParams
from mjswim.models.passive_arm import periodic_orbit as passive_orbit
from mjswim.models.passive_arm import swimmer_spec
from mjswim.swimmers import (PrescribedArm, SphereSpec, SpringArm, SwimmerSpec, from_params,
                             load_swimmer, prescribed_three_sphere)

# The reduced model and the bead model's collocation both converge Newton to 1e-10 in the state
# (and the shooting solver integrates at rtol 1e-11..1e-12), so their per-period numbers agree to
# ~1e-10 relative; 1e-8 (the acceptance tolerance) leaves a margin of a hundred.  Both records
# name them alike: delta_x the exact mean, delta_x_paper the paper's formula.
REL = 1e-8
SHOOTING = OrbitSettings(solver="shooting")


@pytest.mark.parametrize("name, params", [("table1", table1()), ("table2", table2())])
def test_table_files_reproduce_the_reduced_model(name, params):
    forcing = table_forcing(params.variant)
    ref = reduced.periodic_orbit(params, forcing, TABLE_EPS)
    orb = beads.periodic_orbit(load_swimmer(name), TABLE_EPS)
    assert orb.model == "beads" and ref.model == "reduced" and orb.spec == ref.spec
    # one meaning per name, whichever model describes the swimmer
    for key in ("delta_x", "delta_x_paper", "work", "zeta", "eta", "zeta_paper", "eta_paper", "distance"):
        assert getattr(orb, key) == pytest.approx(getattr(ref, key), rel=REL), key
    assert np.allclose(orb.displacement[1:], 0.0) and np.allclose(orb.rotation, 0.0)
    assert np.allclose(orb.displacement, ref.displacement, rtol=REL, atol=0)
    assert (orb.internal_dof, orb.dimension, orb.periodic) == (ref.internal_dof, ref.dimension, True)
    # the samples in the swimmer's frame: the same spheres on the x axis, moving alike
    assert np.max(np.abs(orb.positions - ref.positions)) < 1e-8
    assert np.max(np.abs(orb.velocities - ref.velocities)) < 1e-7
    assert np.max(np.abs(orb.xi - ref.xi)) < 1e-10 and np.max(np.abs(orb.xi_paper - ref.xi_paper)) < 1e-10
    assert set(orb.as_dict()) == set(ref.as_dict())
    # The shape multipliers are the reduced model's (same count: x modulo translation = the two
    # arm lengths, plus the muscle tensions); the monodromy is integrated at rtol 1e-8.
    mine = np.sort(np.abs(orb.floquet_multipliers))[::-1]
    theirs = np.sort(np.abs(ref.floquet_multipliers))[::-1]
    assert len(mine) == len(theirs)
    assert mine[0] == pytest.approx(theirs[0], rel=1e-6)
    # The orbit samples are the reduced model's loop.
    L = orb.lengths.T
    assert np.max(np.abs(L - ref.Lambda)) < 1e-8
    assert np.max(np.abs(orb.tensions.T - ref.tau)) < 1e-7


def test_the_vector_field_is_the_reduced_models_on_a_line():
    """Tier 2: at arbitrary states the bead model's rates equal reduced.ReducedModel's."""
    rng = np.random.default_rng(3)
    for params in (table1(), table2()):
        forcing = table_forcing(params.variant)
        ref = reduced.ReducedModel(params, forcing, 0.7)
        model = beads.BeadModel(from_params(params, forcing), 0.7)
        for _ in range(5):
            L1, L2 = 0.5 + 0.15 * rng.uniform(-1, 1, 2)
            taus = rng.normal(size=len(params.muscle_arms))
            t = rng.uniform(0, 2 * math.pi)
            x = np.array([[0.0], [L1], [L1 + L2]])
            y = np.concatenate([x.ravel(), taus])
            dy = model.rhs(t, y)
            dL = np.array([dy[1] - dy[0], dy[2] - dy[1]])
            want = ref.rhs(t, np.concatenate([[L1, L2], taus]))
            assert np.allclose(dL, want[:2], rtol=1e-12, atol=1e-14)
            assert np.allclose(dy[3:], want[2:], rtol=1e-12, atol=1e-14)
            # Mean sphere velocity: the reduced model's exact quadrature w . tau.
            _, q = ref.quadrature_rates(t, np.concatenate([[L1, L2], taus]))
            assert np.mean(dy[:3]) == pytest.approx(q[1], rel=1e-12)


def test_the_jacobian_is_the_derivative_of_the_vector_field():
    model = beads.BeadModel(load_swimmer("tetrahedron"))
    y = model.start()
    J = model.jacobian(0.4, y)
    rng = np.random.default_rng(0)
    for _ in range(3):
        v = rng.normal(size=model.n)
        h = 1e-4
        fd4 = (-model.rhs(0.4, y + 2 * h * v) + 8 * model.rhs(0.4, y + h * v)
               - 8 * model.rhs(0.4, y - h * v) + model.rhs(0.4, y - 2 * h * v)) / (12 * h)
        assert np.allclose(J @ v, fd4, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("mobility", ["oseen", "rpy"])
def test_collinear_prescribed_file_reproduces_najafi_golestanian(mobility):
    stroke = Stroke()
    spec = load_swimmer("najafi-golestanian")
    orb = beads.periodic_orbit(spec, mobility=mobility)
    assert not orb.periodic and orb.internal_dof == 0 and len(orb.floquet_multipliers) == 0
    assert orb.delta_x == pytest.approx(exact_displacement(stroke, mobility), rel=REL)
    # positions[0] is the file's configuration (first period, nothing to fit).
    assert np.allclose(orb.positions[0], spec.positions, atol=1e-15)


def test_a_different_stroke_and_phase_order_flips_the_direction():
    """Arm 2 leading instead of arm 1 swims the other way by the same amount (mirror image)."""
    a = beads.periodic_orbit(prescribed_three_sphere(0.05, 0.5, (0.04, 0.06), (math.pi / 2, 0.0)))
    b = beads.periodic_orbit(prescribed_three_sphere(0.05, 0.5, (0.06, 0.04), (0.0, math.pi / 2)))
    assert a.delta_x > 0 and b.delta_x == pytest.approx(-a.delta_x, rel=1e-9)
    assert a.delta_x == pytest.approx(exact_displacement(Stroke(0.05, 0.5, (0.04, 0.06), (math.pi / 2, 0.0)),
                                                       "oseen"), rel=REL)


@pytest.mark.parametrize("damping", [0.0, 0.3])
def test_spring_arm_reproduces_the_passive_arm_ode(damping):
    """A spring (with and without dashpot) and a prescribed arm: the passive arm's own 1D ODE
    (mjswim.models.passive_arm, analytic Jacobian) is the independent route.  H = 0.5 makes the
    multiplier (~0.14) large enough to compare."""
    p = PassiveArmParams(H=0.5, damping=damping)
    ref = passive_orbit(p)
    orb = beads.periodic_orbit(swimmer_spec(p))
    assert orb.internal_dof == 1 == ref.internal_dof and orb.spec == ref.spec
    for key in ("delta_x", "delta_x_paper", "work", "zeta", "eta"):
        assert getattr(orb, key) == pytest.approx(getattr(ref, key), rel=REL), key
    assert orb.floquet_multipliers[0].real == pytest.approx(ref.floquet_multipliers[0].real, rel=1e-6)
    assert np.max(np.abs(orb.lengths[:, 0] - ref.Lambda[0])) < 1e-8
    assert np.max(np.abs(orb.positions - ref.positions)) < 1e-8


def test_the_passive_arm_example_is_the_passive_arm_swimmer():
    ref = passive_orbit(PassiveArmParams())
    orb = beads.periodic_orbit(load_swimmer("passive-arm"))
    assert orb.delta_x == pytest.approx(ref.delta_x, rel=REL)
    assert orb.work == pytest.approx(ref.work, rel=REL)


def _random_motion(seed):
    rng = np.random.default_rng(seed)
    return Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3)


@pytest.mark.parametrize("name", ["triangle", "tetrahedron"])
def test_a_rigid_motion_of_the_file_moves_the_results_with_it(name):
    """The swimmer's frame is the file's, rigidly following the swimmer: moving the file by
    (R, b) turns displacement and rotation by R and leaves the angle, the distance and W alone."""
    spec = load_swimmer(name)
    orb = beads.periodic_orbit(spec)
    R, b = _random_motion(7)
    moved = beads.periodic_orbit(spec.moved(R, b))
    # Newton's residual (1e-10) and the integration tolerance bound the difference.
    assert np.allclose(moved.displacement, R @ orb.displacement, rtol=1e-7, atol=1e-11)
    assert np.allclose(moved.rotation, R @ orb.rotation, rtol=1e-7, atol=1e-11)
    assert np.linalg.norm(moved.rotation) == pytest.approx(np.linalg.norm(orb.rotation), rel=1e-7, abs=1e-12)
    assert moved.work == pytest.approx(orb.work, rel=1e-9)
    assert np.allclose(moved.positions[0], spec.moved(R, b).positions, atol=0.05)


def test_the_triangle_turns_about_its_normal():
    orb = beads.periodic_orbit(load_swimmer("triangle"))
    assert orb.dimension == 2 and orb.internal_dof == 1 and orb.stable
    assert abs(orb.rotation[2]) > 1e-2                      # 0.0205 rad per period
    assert np.allclose(orb.rotation[:2], 0.0, atol=1e-14)  # in its plane (x, y)
    assert np.allclose(orb.displacement[2], 0.0, atol=1e-14)
    # The last configuration is the first one moved by that rigid motion (shape is periodic).
    Rm = Rotation.from_rotvec(orb.rotation).as_matrix()
    first, last = orb.positions[0], orb.positions[-1]
    c0, c1 = first.mean(axis=0), last.mean(axis=0)
    assert np.allclose((first - c0) @ Rm.T + c1, last, atol=1e-9)


def test_the_3d_swimmer_agrees_with_plain_relaxation_in_the_lab():
    """The gauge-fixed Newton orbit against another route: integrate from the file for six
    periods in the lab frame (multipliers <= 0.015, so the transient is below 1e-10 by then)
    and read the last period's rigid motion there."""
    spec = load_swimmer("tetrahedron")
    orb = beads.periodic_orbit(spec)
    assert orb.dimension == 3 and orb.internal_dof == 3 and orb.stable
    assert np.linalg.norm(orb.rotation) > 1e-2 and np.linalg.norm(orb.displacement) > 1e-5
    run = beads.trajectory(spec, periods=6, samples_per_period=50)
    start, end = run.positions[-51], run.positions[-1]
    R, b = beads.kabsch(start, end)
    R0, _ = beads.kabsch(spec.positions, start)            # the swimmer's frame at that start
    rot = R0.T @ Rotation.from_matrix(R).as_rotvec()
    disp = R0.T @ (end.mean(axis=0) - start.mean(axis=0))
    assert np.allclose(rot, orb.rotation, rtol=1e-6, atol=1e-10)
    assert np.allclose(disp, orb.displacement, rtol=1e-6, atol=1e-11)
    assert np.allclose(run.displacements[-1], end.mean(axis=0) - start.mean(axis=0))


@pytest.mark.parametrize("name", ["najafi-golestanian", "chain4", "passive-arm", "triangle", "tetrahedron"])
def test_without_hydrodynamic_interaction_nothing_translates(name):
    """With ``stokes`` each sphere feels only its own drag 6 pi a_i v_i, and the arm forces are
    internal (they sum to zero), so sum a_i v_i = 0 at every instant: the drag-weighted centre
    never moves, at any amplitude.  The arm forces are also central (each along its arm), so
    sum a_i x_i x v_i = sum x_i x F_i = 0 too: a zero 'angular momentum' with weights a_i.
    Unlike the linear constraint, that one is not integrable: as a falling cat turns with zero
    angular momentum, a swimmer whose shape loop encloses area in a plane turns (triangle,
    tetrahedron); collinear swimmers cannot."""
    orb = beads.periodic_orbit(load_swimmer(name), mobility="stokes")
    assert np.linalg.norm(orb.displacement) < 1e-12
    if name in ("triangle", "tetrahedron"):
        assert np.linalg.norm(orb.rotation) > 1e-2
    else:
        assert np.linalg.norm(orb.rotation) == 0.0


def test_without_interaction_unequal_spheres_rotate_about_their_drag_weighted_centre():
    spec = load_swimmer("triangle")
    radii = (0.03, 0.05, 0.08)
    spec = SwimmerSpec(tuple(SphereSpec(a, s.position) for a, s in zip(radii, spec.spheres)),
                       spec.arms, "stokes")
    orb = beads.periodic_orbit(spec)
    a = np.array(radii)
    weighted = np.einsum("snk,n->sk", orb.positions, a) / a.sum()   # drag-weighted centre
    assert np.max(np.abs(weighted - weighted[0])) < 1e-12
    assert np.linalg.norm(orb.rotation) > 1e-2
    # ... so the plain centroid moves only by that rotation about the weighted centre.
    Rm = Rotation.from_rotvec(orb.rotation).as_matrix()
    c0 = orb.positions[0].mean(axis=0)
    assert np.allclose(orb.displacement, (Rm - np.eye(3)) @ (c0 - weighted[0]), atol=1e-12)
    assert np.linalg.norm(orb.displacement) > 1e-5


def test_a_muscle_file_needs_eps_and_prescribed_files_ignore_it():
    with pytest.raises(ParameterError, match="muscle arms: give eps"):
        beads.BeadModel(load_swimmer("table1"))
    with pytest.raises(ParameterError, match="eps=-1"):
        beads.BeadModel(load_swimmer("table1"), -1.0)
    a = beads.periodic_orbit(load_swimmer("najafi-golestanian"))
    b = beads.periodic_orbit(load_swimmer("najafi-golestanian"), eps=0.5)
    assert a.displacement[0] == b.displacement[0]


def test_the_output_is_json_and_echoes_the_swimmer():
    orb = beads.periodic_orbit(load_swimmer("triangle"), mobility="rpy")
    out = json.loads(json.dumps(orb.as_dict(), allow_nan=False))
    assert out["mobility"] == "rpy" and out["swimmer"]["mobility"] == "rpy"
    assert len(out["displacement"]) == 3 and len(out["rotation"]) == 3 and out["delta_x"] is None
    assert out["delta_x_paper"] is None and out["zeta_paper"] is None and out["params"] is None
    assert out["name"] == "triangle" and out["periodic"] is True and out["model"] == "beads"
    assert out["distance"] == orb.distance > 0 and out["angle"] == orb.angle > 0
    samples = json.loads(json.dumps(orb.samples_dict(), allow_nan=False))
    assert np.array(samples["positions"]).shape == (len(orb.t), 3, 3)


def test_velocities_are_the_time_derivative_of_the_positions():
    orb = beads.periodic_orbit(load_swimmer("triangle"))
    dt = orb.t[1] - orb.t[0]
    central = (orb.positions[2:] - orb.positions[:-2]) / (2 * dt)
    # Second-order central differences on 401 samples: error ~ dt^2 |x'''| / 6 ~ 1e-6.
    assert np.max(np.abs(central - orb.velocities[1:-1])) < 1e-5


def test_delta_x_only_for_swimmers_along_x():
    spec = load_swimmer("najafi-golestanian")
    R, b = _random_motion(11)
    orb, moved = beads.periodic_orbit(spec), beads.periodic_orbit(spec.moved(R, b))
    assert moved.delta_x is None and orb.delta_x is not None
    assert np.allclose(moved.displacement, R @ orb.displacement, rtol=1e-9, atol=1e-15)


def test_overlapping_spheres_during_the_motion_are_reported():
    spec = SwimmerSpec(
        (SphereSpec(0.1, (0.0, 0.0, 0.0)), SphereSpec(0.1, (0.5, 0.0, 0.0)), SphereSpec(0.1, (0.75, 0.0, 0.0))),
        (SpringArm((0, 1), 0.5, 0.05), PrescribedArm((1, 2), 0.45, 0.2, math.pi)), "oseen")
    # The prescribed arm shrinks to 0.25 > 0.2, but the soft spring lets spheres 0 and 1 be
    # pushed together: the orbit is refused rather than computed through an overlap.
    with pytest.raises(Exception) as err:
        beads.periodic_orbit(dataclasses.replace(spec, arms=(SpringArm((0, 1), 0.21, 0.05),
                                                             spec.arms[1])))
    assert "overlap" in str(err.value) or "not positive definite" in str(err.value)


# -- the two solvers -----------------------------------------------------------------------------

@pytest.mark.parametrize("name, mobility", [("triangle", "oseen"), ("triangle", "stokes"),
                                            ("tetrahedron", "rpy"), ("chain4", "oseen"),
                                            ("table2", "oseen"), ("najafi-golestanian", "rpy")])
def test_collocation_and_shooting_find_the_same_relative_orbit(name, mobility):
    spec = load_swimmer(name)
    eps = TABLE_EPS if spec.muscles else None
    a = beads.periodic_orbit(spec, eps, mobility)
    b = beads.periodic_orbit(spec, eps, mobility, settings=SHOOTING)
    # 1e-15: round-off of positions of order one (under Stokes nothing translates at all).
    assert np.linalg.norm(a.displacement - b.displacement) < REL * np.linalg.norm(b.displacement) + 1e-15
    assert np.linalg.norm(a.rotation - b.rotation) < REL * np.linalg.norm(b.rotation) + 1e-15
    assert a.work == pytest.approx(b.work, rel=REL)
    assert np.allclose(a.positions, b.positions, atol=1e-9)
    # The shape multipliers: the shooting monodromy is integrated at rtol 1e-8.
    assert np.allclose(np.sort(np.abs(a.floquet_multipliers)), np.sort(np.abs(b.floquet_multipliers)),
                       atol=1e-7)


def _stiffer(spec, factor):
    """The same swimmer with every stiffness (Js, Jp, K, a spring's) times ``factor``: in the
    package's units, the swimmer actuated ``factor`` times slower."""
    from mjswim.swimmers import swimmer_from_dict

    data = spec.as_dict()
    for arm in data["arms"]:
        for key in ("Js", "Jp", "K", "stiffness"):
            if key in arm:
                arm[key] = arm[key] * factor
    return swimmer_from_dict(data)


def test_the_cost_does_not_grow_with_stiffness_and_stays_the_reduced_models():
    """Table 1 slowed to omega = 1e-2 (Js, Jp, K times 100: relaxation 100 times faster than the
    period; shooting takes minutes there): the same evaluations within 3x of omega = 1, and the
    reduced model's drift and work (it computes the drift as a quadrature; here it is a
    difference of positions, so its relative accuracy is round-off over the drift)."""
    costs = []
    for omega in (1.0, 1e-2):
        spec = _stiffer(load_swimmer("table1"), 1.0 / omega)
        orb = beads.periodic_orbit(spec, TABLE_EPS)
        ref = reduced.periodic_orbit(table1().at_frequency(omega), table_forcing("two-muscle"), TABLE_EPS)
        assert orb.delta_x == pytest.approx(ref.delta_x, rel=1e-8, abs=1e-16)
        assert orb.work == pytest.approx(ref.work, rel=1e-8)
        # (each Jacobian analytic, from the point's one mobility: bead_jacobian)
        costs.append(orb.solver.rhs_evaluations + orb.solver.jacobian_evaluations)
    assert max(costs) / min(costs) < 3.0

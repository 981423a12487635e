"""The bead route at scale: the analytic Jacobian against central differences, the field
vectorised over time points against one point at a time, the structured Newton solve against
the dense one, the chunked monodromy, the chain's digits against the earlier solver, and the
one-line refusal of a swimmer whose arms leave a shape mode free."""

import math

import numpy as np
import pytest

from mjswim.errors import OrbitError
from mjswim.models import bead_jacobian, beads, collocation
from mjswim.params import TABLE_EPS
from mjswim.settings import OrbitSettings
from mjswim.swimmers import (BendSpec, PrescribedArm, SphereSpec, SpringArm, SwimmerSpec,
                             example_names, load_swimmer)


def _central_differences(model, t, y, h=1e-6):
    """d(rhs)/dy by central differences, step h (1 + |y_k|)."""
    J = np.empty((model.n, model.n))
    for k in range(model.n):
        step = h * (1.0 + abs(y[k]))
        yp, ym = y.copy(), y.copy()
        yp[k] += step
        ym[k] -= step
        J[:, k] = (model.rhs(t, yp) - model.rhs(t, ym)) / (2.0 * step)
    return J


def _cases():
    tet = load_swimmer("tetrahedron")
    bent = SwimmerSpec(tet.spheres, tet.arms, "rpy",
                       bends=(BendSpec((1, 0, 2), 0.7), BendSpec((0, 2, 3), 0.3)))
    above = np.eye(3), (0.0, 0.0, 1.0)
    damped = SwimmerSpec(tet.spheres, tet.arms[:3] + tuple(
        SpringArm(a.spheres, a.rest, a.stiffness, 0.4) for a in tet.arms[3:]), "oseen")
    return [("tetrahedron", tet, None), ("table1 (muscles)", load_swimmer("table1"), TABLE_EPS),
            ("table2", load_swimmer("table2"), TABLE_EPS),
            ("triangle rpy", load_swimmer("triangle").with_mobility("rpy"), None),
            ("damped springs", damped, None), ("bends in 3D", bent, None),
            ("rpy-wall", tet.with_mobility("rpy-wall").moved(*above), None),
            ("oseen-wall, chain with bends",
             beads.chain_spec(6, bend=0.5, mobility="oseen-wall").moved(*above), None),
            ("chain on a line", beads.chain_spec(9), None)]


@pytest.mark.parametrize("name, spec, eps", _cases(), ids=[c[0] for c in _cases()])
def test_the_analytic_jacobian_is_the_central_differences(name, spec, eps):
    """Tier 2.  Central differences with step h = 1e-6 have truncation error ~h^2 |f'''| ~ 1e-12
    and rounding ~1e-16 |f| / h ~ 1e-10 (relative to the field's scale, |J| ~ |f| / length):
    1e-8 of the largest entry leaves a margin of a hundred (measured: 1e-11 to 8e-11)."""
    model = beads.BeadModel(spec, eps)
    rng = np.random.default_rng(4)
    y = model.start() + 0.02 * rng.normal(size=model.n)
    t = 0.4
    J = model.jacobian(t, y)
    fd = _central_differences(model, t, y)
    assert np.max(np.abs(J - fd)) <= 1e-8 * np.max(np.abs(J))


def test_the_bend_forces_are_the_specs():
    tet = load_swimmer("tetrahedron")
    spec = SwimmerSpec(tet.spheres, tet.arms, bends=(BendSpec((1, 0, 2), 0.7), BendSpec((0, 2, 3), 0.3),
                                                     BendSpec((3, 1, 2), 1.1)))
    model = beads.BeadModel(spec)
    rng = np.random.default_rng(2)
    xs = model.x_file + 0.05 * rng.normal(size=model.x_file.shape)
    F = bead_jacobian.bend_forces(model, xs[None])[0]
    x = model.lab(xs)
    want = sum(b.forces(x) for b in spec.bends)
    assert np.allclose(model.embed(F), want, rtol=1e-13, atol=1e-15)   # subspace to lab axes


def test_the_field_at_many_points_is_the_field_at_each(monkeypatch):
    """One batched evaluation (mobilities of all points at once, in chunks) against one point at
    a time: the same numbers, and chunks of one point change nothing."""
    spec = load_swimmer("table1")
    model = beads.BeadModel(spec, TABLE_EPS)
    rng = np.random.default_rng(7)
    t = rng.uniform(0, 2 * math.pi, 5)
    Y = model.start()[:, None] + 0.01 * rng.normal(size=(model.n, 5))
    ev = bead_jacobian.evaluate(model, t, Y, jacobian=True)
    for k in range(5):
        one = bead_jacobian.evaluate(model, t[k:k + 1], Y[:, k:k + 1], jacobian=True)
        assert np.allclose(ev.dy[:, k], one.dy[:, 0], rtol=1e-14, atol=1e-17)
        assert np.allclose(ev.J[k], one.J[0], rtol=1e-13, atol=1e-16)
        assert ev.power[k] == pytest.approx(one.power[0], rel=1e-13, abs=1e-18)
    monkeypatch.setattr(bead_jacobian, "CHUNK_BYTES", 1)
    chunked = bead_jacobian.evaluate(model, t, Y, jacobian=True)
    assert np.array_equal(chunked.dy, ev.dy) and np.array_equal(chunked.J, ev.J)


@pytest.mark.parametrize("name", ["table1", "tetrahedron"])
def test_the_structured_newton_solve_keeps_the_dense_digits(name, monkeypatch):
    """GMRES preconditioned in Fourier space (forced on a small field) finds the orbit the dense
    Newton solve finds: Newton stops at a correction below 1e-10 either way and GMRES solves to
    1e-12, so the orbits differ by round-off."""
    spec = load_swimmer(name)
    eps = TABLE_EPS if spec.muscles else None
    dense = beads.periodic_orbit(spec, eps)
    assert dense.solver.linear_iterations == 0
    monkeypatch.setattr(collocation, "DENSE_LIMIT", 0)
    fast = beads.periodic_orbit(spec, eps)
    assert fast.solver.linear_iterations > 0
    assert fast.solver.newton_iterations == dense.solver.newton_iterations
    assert np.allclose(fast.displacement, dense.displacement, rtol=1e-11, atol=1e-16)
    assert np.allclose(fast.rotation, dense.rotation, rtol=1e-11, atol=1e-16)
    assert fast.work == pytest.approx(dense.work, rel=1e-11)
    assert np.max(np.abs(fast.positions - dense.positions)) < 1e-13
    assert np.allclose(fast.floquet_multipliers, dense.floquet_multipliers, atol=1e-12)


def test_the_monodromy_in_chunks_is_the_monodromy_at_once(monkeypatch):
    orb = beads.periodic_orbit(load_swimmer("triangle"))
    fld, u = orb.solution.field, orb.solution.path.u
    whole = collocation.monodromy(fld, u, 64)
    monkeypatch.setattr(collocation, "MONODROMY_CHUNK_BYTES", 1)      # one step per chunk
    assert np.allclose(collocation.monodromy(fld, u, 64), whole, rtol=0, atol=1e-13)


#: The chain's delta_x and W from the earlier solver (finite-difference Jacobian, one dense
#: Newton matrix; commit 4250b4a), chain_spec(N) of this module's defaults, printed with repr.
EARLIER = {3: (6.219358270354025e-05, 0.00547686320998087),
           10: (-0.001283236404161503, 0.034423691630165475),
           20: (-0.0014055073702410326, 0.06990430451954673)}


@pytest.mark.parametrize("N", sorted(EARLIER))
def test_the_chain_keeps_the_earlier_solvers_digits(N):
    """Both stop Newton at a correction below 1e-10 (the orbit to ~1e-20 by then) from the same
    start; the earlier Jacobian's error (1e-10) only slowed Newton, so the numbers agree to
    round-off of the quadratures (measured 7e-14 relative)."""
    orb = beads.periodic_orbit(beads.chain_spec(N))
    dx, work = EARLIER[N]
    assert orb.delta_x == pytest.approx(dx, rel=1e-12)
    assert orb.work == pytest.approx(work, rel=1e-12)
    assert orb.solver.tail <= OrbitSettings().tail_tol
    assert orb.internal_dof == (N - 1) // 2 and orb.stable


def test_the_chain_builder():
    spec = beads.chain_spec(7, bend=0.3)
    assert [a.kind for a in spec.arms] == ["prescribed", "spring"] * 3
    assert [a.phase for a in spec.arms if a.kind == "prescribed"] == pytest.approx([0, math.pi / 2, math.pi])
    assert len(spec.bends) == 5 and spec.axis == 0 and len(spec.groups) == 1
    assert np.mean(spec.positions[:, 0]) == pytest.approx(0.0, abs=1e-15)


def _square(diagonal: bool):
    a = 0.5
    spheres = tuple(SphereSpec(0.05, p) for p in ((0, 0, 0), (a, 0, 0), (a, a, 0), (0, a, 0)))
    arms = (PrescribedArm((0, 1), 0.45, 0.05, 0.0), SpringArm((1, 2), 0.5, 1.0),
            PrescribedArm((2, 3), 0.45, 0.05, 0.0), SpringArm((3, 0), 0.5, 1.0))
    if diagonal:
        arms += (SpringArm((0, 2), math.sqrt(2) * a, 1.0),)
    return SwimmerSpec(spheres, arms, "oseen")


def test_a_floppy_square_is_refused_in_one_line_before_newton():
    """A square without a diagonal: one shape mode (shearing it into a rhombus) no arm holds.
    Newton used to wander until spheres 0 and 2 met ("overlap ... reduce the stroke")."""
    with pytest.raises(OrbitError) as err:
        beads.periodic_orbit(_square(False))
    msg = str(err.value)
    assert "\n" not in msg and "the arms leave a shape mode free" in msg
    assert "add an arm, e.g. a diagonal between spheres 0 and 2" in msg and "overlap" not in msg
    # with the diagonal it has its orbit (it turns in its plane)
    orb = beads.periodic_orbit(_square(True))
    assert orb.internal_dof == 3 and orb.stable


def test_other_free_modes_are_named_with_what_would_hold_them():
    # above a wall a straight three-sphere swimmer bends freely (two modes): a bend holds them
    ng = load_swimmer("najafi-golestanian").with_mobility("rpy-wall").moved(np.eye(3), (0, 0, 1.0))
    with pytest.raises(OrbitError, match=r"2 such modes; .*add a bend, e\.g\. .*\[0, 1, 2\]"):
        beads.periodic_orbit(ng)
    bent = SwimmerSpec(ng.spheres, ng.arms, ng.mobility, bends=(BendSpec((0, 1, 2), 1.0),))
    assert beads.BeadModel(bent).free_shape_mode() is None
    # a spring of stiffness 0 is a dashpot: it does not restore its length
    pa = load_swimmer("passive-arm")
    dashpot = SwimmerSpec(pa.spheres, (SpringArm((0, 1), pa.arms[0].rest, 0.0, 1.0), pa.arms[1]))
    with pytest.raises(OrbitError, match=r"give arms\[0\] a stiffness > 0"):
        beads.periodic_orbit(dashpot)


@pytest.mark.parametrize("name", example_names())
def test_the_shipped_swimmers_have_no_free_shape_mode(name):
    spec = load_swimmer(name)
    assert beads.BeadModel(spec, TABLE_EPS if spec.muscles else None).free_shape_mode() is None

"""The mjswim.bend plugin (bend.c) against :meth:`mjswim.swimmers.BendSpec.forces`, and bent
swimmers on both force paths: a bend straightens its swimmer, and keeps a collinear swimmer in
line above a wall, where nothing else would."""

import math

import mujoco
import numpy as np
import pytest

from mjswim.engine import builder, plugin, runner
from mjswim.engine.swimmer import start_state
from mjswim.errors import ParameterError
from mjswim.swimmers import BendSpec, SphereSpec, SpringArm, SwimmerSpec, prescribed_three_sphere

from test_plugin import AXES, COMPILER, EPS, REASON, sphere_spec, translational

pytestmark = pytest.mark.skipif(COMPILER is None, reason=f"plugins unavailable: {REASON}")


def bend_model(x, bends, joint="slide"):
    """Spheres s0.. at x (N, 3) on three slides each or a free joint, and one mjswim.bend
    instance of ``bends`` (BendSpec) over them; nothing else exerts a force."""
    spec = sphere_spec(x, 0.01, joint=joint, timestep=1e-6)
    plugin.add_instance(spec, plugin.BEND, "bends", plugin.bend_config(
        [f"s{i}" for i in range(len(x))], [b.spheres for b in bends], [b.stiffness for b in bends]))
    return plugin.compile_spec(spec)


def random_bend(rng, n, x):
    """A bend of three distinct spheres of x, its middle sphere moved (a third of the cases)
    onto the line of the other two (nearly straight, 1e-9 to 1e-3 off it, the cancellation in
    e_w - c e_u) or next to one of them (nearly folded)."""
    i, j, k = (int(s) for s in rng.choice(n, 3, replace=False))
    kind = rng.integers(3)
    if kind == 0:
        t = rng.uniform(0.2, 0.8)
        x[j] = x[i] + t * (x[k] - x[i]) + 10 ** rng.uniform(-9, -3) * rng.normal(size=3)
    elif kind == 1:
        x[k] = x[i] + 10 ** rng.uniform(-6, -2) * rng.normal(size=3) + 1e-2 * (x[i] - x[j])
    return BendSpec((i, j, k), float(10 ** rng.uniform(-1, 1)))


def test_bend_force_is_bendspec_forces_over_random_configurations():
    # Random N, positions, one to five bends (spheres shared among them), nearly straight and
    # nearly folded ones among them, stiffnesses 0.1 to 10, slide and free joints.  The plugin
    # evaluates BendSpec.forces' formulas in its order; they may differ by the rounding of a dot
    # product and a square root (numpy's and libm's: a few ulps of the unit vectors), per bend
    # at most 8 eps k (1/|u| + 1/|w|) on each sphere (measured: none, the same bits in every
    # case).
    rng = np.random.default_rng(41)
    for case in range(200):
        n = int(rng.integers(3, 9))
        x = rng.uniform(-1, 1, (n, 3))
        bends = [random_bend(rng, n, x) for _ in range(int(rng.integers(1, 6)))]
        joint = "free" if case % 2 else "slide"
        model = bend_model(x, bends, joint)
        data = plugin.make_data(model)
        mujoco.mj_forward(model, data)
        xs = data.xpos[1:]
        expected = sum(b.forces(xs) for b in bends)
        tol = 0.0
        for b in bends:
            i, j, k = b.spheres
            tol += 8 * EPS * b.stiffness * (1 / np.linalg.norm(xs[i] - xs[j])
                                            + 1 / np.linalg.norm(xs[k] - xs[j]))
        got = translational(model, data, data.qfrc_passive, joint)
        err = np.abs(got - expected).max()
        assert err <= tol, (case, err / tol)
        if joint == "free":  # a force at the body origin has no moment about it
            assert np.all(data.qfrc_passive.reshape(n, 6)[:, 3:] == 0)


def test_a_straight_bend_exerts_no_force():
    # On a line along a coordinate axis every bend is exactly straight (or folded): no force,
    # to the bit, which is why the builder's line layout needs no instance.
    x = np.zeros((4, 3))
    x[:, 1] = [0.0, 0.5, 1.1, 1.4]
    model = bend_model(x, [BendSpec((0, 1, 2), 3.0), BendSpec((1, 2, 3), 1.0),
                           BendSpec((2, 0, 1), 2.0)])
    data = plugin.make_data(model)
    mujoco.mj_forward(model, data)
    assert np.all(data.qfrc_passive == 0)


@pytest.mark.parametrize("change, message", [
    ({"bends": "0 1"}, "attribute 'bends' must be triples"),
    ({"bends": "0 1 3"}, "attribute 'bends'=\"0 1 3\": every entry must be an index 0 .. 2"),
    ({"bends": "0 1.5 2"}, "every entry must be an index"),
    ({"bends": "0 1 0"}, "bend 0 \\(0 1 0\\) must join three different bodies"),
    ({"stiffness": "0"}, "attribute 'stiffness': value 0 must be > 0"),
    ({"stiffness": "1 2"}, "attribute 'stiffness'=\"1 2\" must be one finite number or 1"),
    ({"bodies": "s0 s1"}, "attribute 'bodies' must name at least three"),
    ({"bodies": "s0 s1 s1"}, "body 's1' is given twice"),
])
def test_malformed_bend_config_fails_init_naming_the_attribute(change, message, monkeypatch,
                                                                tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo's default warning handler writes MUJOCO_LOG.TXT here
    spec = sphere_spec([[0, 0, 0], [0.5, 0, 0], [1, 0.2, 0]], 0.1)
    cfg = plugin.bend_config(["s0", "s1", "s2"], [(0, 1, 2)], 1.0)
    cfg.update(change)
    plugin.add_instance(spec, plugin.BEND, "bends", cfg)
    with pytest.raises(ParameterError, match=f"mjswim.bend instance bends: .*{message}"):
        plugin.compile_spec(spec)
    with pytest.raises(ParameterError, match="three indices into the 3 bodies"):
        plugin.bend_config(["s0", "s1", "s2"], [(0, 1, 3)], 1.0)


# -- bent swimmers -------------------------------------------------------------------------------

def bent_three(angle, stiffness, mobility="oseen"):
    """Three spheres (radius 0.05) joined by two springs at rest (length 0.5, stiffness 5),
    bent by ``angle`` at the middle one, with a bend of ``stiffness`` there."""
    u = np.array([math.cos(angle), math.sin(angle), 0.0])
    x = [(-0.5, 0.0, 0.0), (0.0, 0.0, 0.0), tuple(0.5 * u)]
    arms = (SpringArm((0, 1), 0.5, 5.0), SpringArm((1, 2), 0.5, 5.0))
    return SwimmerSpec(tuple(SphereSpec(0.05, p) for p in x), arms, mobility,
                       bends=(BendSpec((0, 1, 2), stiffness),))


def deviation(x):
    """pi - theta (S,) of the bend at sphere 1 between spheres 0 and 2 of centres x (S, 3, 3), as
    atan2(|u x w|, -u.w): well conditioned near straight, where arccos is not."""
    u, w = x[:, 0] - x[:, 1], x[:, 2] - x[:, 1]
    return np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), -np.sum(u * w, axis=1))


def recorded(sw, periods, samples=20):
    data = plugin.make_data(sw.model) if sw.force_path == "plugin" else mujoco.MjData(sw.model)
    start_state(sw, data, start="rest")
    rec = runner.Recorder()
    runner.run(sw, data, runner.chunks(sw.steps_per_period, samples, periods), [rec])
    return sw.positions(rec.qpos)


def test_a_bent_swimmer_straightens_on_both_force_paths():
    # Bent by 60 degrees, a stiff bend (k_b = 1, against a rotational drag of about 6 pi a L^2 =
    # 0.24 per arm) straightens it within a period: measured 2e-3 rad after 1/40 of one, 5e-6
    # after 2/40, round-off (1e-16) from 6/40 on.  The plugins (mjswim.bend, mjswim.hydro) and
    # the Python path (BendSpec.forces and drag_forces into qfrc_applied) give the same run to
    # round-off (measured: 3e-16).
    spec = bent_three(math.radians(60), 1.0)
    runs = {}
    for path in ("plugin", "python"):
        sw = builder.build(spec, force_path=path)
        assert sw.layout == "space" and sw.bends == spec.bends
        assert (mujoco.mj_name2id(sw.model, mujoco.mjtObj.mjOBJ_PLUGIN, builder.BEND_INSTANCE)
                >= 0) == (path == "plugin")
        runs[path] = recorded(sw, 1, samples=40)
    phi = deviation(runs["plugin"])
    assert phi[0] == pytest.approx(math.radians(60), rel=1e-12)
    assert np.all(np.diff(phi[:6]) < 0) and phi[2] < 1e-4 and phi[6:].max() < 1e-14, phi
    assert np.abs(runs["plugin"] - runs["python"]).max() <= 1e-13
    # without the bend it keeps its angle (the springs are at rest; the fluid does not unbend it)
    free = SwimmerSpec(spec.spheres, spec.arms, spec.mobility)
    assert deviation(recorded(builder.build(free, force_path="plugin"), 1))[-1] > 0.9


def test_the_line_layout_needs_no_bend():
    # In free space a swimmer on a line keeps to it: the builder puts it on the line layout,
    # where every bend is straight, and declares no instance.
    straight = bent_three(0.0, 1.0)
    sw = builder.build(straight, force_path="plugin")
    assert sw.layout == "line" and sw.bends == ()
    assert mujoco.mj_name2id(sw.model, mujoco.mjtObj.mjOBJ_PLUGIN, builder.BEND_INSTANCE) == -1


def walled_stroke(stiffness):
    """The Najafi-Golestanian swimmer (Stroke's defaults: radius 0.05, arms 0.5 +- 0.05) along x,
    0.15 above the wall (rpy-wall), with a bend of ``stiffness`` at its middle sphere, or none."""
    spec = prescribed_three_sphere(0.05, 0.5, (0.05, 0.05), (math.pi / 2, 0.0))
    spec = spec.with_mobility("rpy-wall").moved(np.eye(3), (0.0, 0.0, 0.15))
    bends = (BendSpec((0, 1, 2), stiffness),) if stiffness else ()
    return SwimmerSpec(spec.spheres, spec.arms, spec.mobility, bends=bends)


def test_a_bend_keeps_a_collinear_swimmer_in_line_above_a_wall():
    # Above a wall a swimmer on a line parallel to it does not stay on its line: the wall slows
    # its spheres' motions normal to it unequally (measured without a bend: a bend of 6.2e-3
    # rad every period).  A bend holds it straight to the balance of its torque with the wall's,
    # pi - theta ~ 2.3e-4 / k_b (measured: 2.27e-4 at k_b = 1, 7.6e-5 at 3, 2.27e-5 at 10), on
    # both force paths alike (measured: 1e-15 apart); the swimmer as a whole tilts (its ends 7e-4 up and down in two
    # periods), in its plane normal to the wall.
    free = deviation(recorded(builder.build(walled_stroke(0.0), force_path="plugin"), 2))
    soft = deviation(recorded(builder.build(walled_stroke(1.0), force_path="plugin"), 2))
    runs = {path: recorded(builder.build(walled_stroke(10.0), force_path=path), 2)
            for path in ("plugin", "python")}
    stiff = deviation(runs["plugin"])
    assert free.max() > 5e-3 and stiff.max() < 3e-5, (free.max(), stiff.max())
    assert 9 < soft.max() / stiff.max() < 11  # ~ 1 / k_b
    assert np.abs(runs["plugin"] - runs["python"]).max() <= 1e-12
    assert np.all(runs["plugin"][:, :, 1] == 0)  # in its plane normal to the wall

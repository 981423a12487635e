"""The MuJoCo engine plugins (mjswim/engine/native/: hydro.c, signal.c, hill.c) against
mjswim's Python routes.

Each plugin is checked against an independent Python evaluation of the same law: the hydro
force against :func:`mjswim.hydro.drag_forces` (numpy's Cholesky; its cg solve of many spheres
against numpy's exact solve, to its documented tolerance), the signal against
:meth:`Forcing.sigma_tilde`, the Hill muscle against the paper's reduced model
(:class:`mjswim.models.reduced.ReducedModel`).  Then: every error code, thread safety and rollout to
the last bit, and the build/load paths in fresh processes.

Without a C compiler the plugins cannot exist here and the module is skipped; with one, a
library that does not build or load is a failure (the first test says why), not a skip.
"""

import json
import math
import os
import subprocess
import sys
import textwrap
import threading
from collections import Counter

import mujoco
import mujoco.rollout
import numpy as np
import pytest

from mjswim import hydro
from mjswim.engine import layout, plugin
from mjswim.errors import HydroError, ParameterError, PluginUnavailable, SimulationError
from mjswim.forcing import Forcing
from mjswim.params import Params
from mjswim.models.reduced import ReducedModel
from mjswim.settings import FREE_SPACE_MOBILITIES



def _compiler():
    try:
        return plugin.compiler()
    except PluginUnavailable:
        return None


COMPILER = _compiler()
REASON = plugin.unavailable_reason()
pytestmark = pytest.mark.skipif(COMPILER is None, reason=f"plugins unavailable: {REASON}")

EPS = np.finfo(float).eps
AXES = np.eye(3)
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


# -- models built in the tests -------------------------------------------------------------------

def sphere_spec(x, radii, *, joint="slide", axis=0, timestep=1e-3, mass=1.0, damping=0.0):
    """Bodies s0.. at ``x`` (N, 3) with three slide joints each ("slide"), a free joint
    ("free") or one slide joint along coordinate axis ``axis`` ("line", joints s0x, ...) and a
    site at the centre; joint damping ``damping`` on the translational dofs."""
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep
    spec.option.gravity = [0, 0, 0]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    for i, (p, a) in enumerate(zip(np.asarray(x, float), np.broadcast_to(radii, len(x)))):
        body = spec.worldbody.add_body(name=f"s{i}", pos=list(map(float, p)))
        if joint == "slide":
            for c, axis in zip("xyz", AXES):
                body.add_joint(name=f"s{i}{c}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis),
                               damping=[damping, 0, 0])
        elif joint == "free":
            body.add_freejoint(name=f"s{i}")
        else:
            body.add_joint(name=f"s{i}{'xyz'[axis]}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                           axis=list(AXES[axis]), damping=[damping, 0, 0])
        body.add_geom(size=[float(a), 0, 0], mass=mass)
        body.add_site(name=f"c{i}")
    return spec


def hydro_model(x, radii, mobility, *, b0=0.0, mu=1.0, joint="slide", axis=0, timestep=1e-9,
                solver="auto"):
    spec = sphere_spec(x, radii, joint=joint, axis=axis, timestep=timestep)
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
        [f"s{i}" for i in range(len(x))], radii, mobility, viscosity=mu, damping=b0,
        solver=solver))
    return plugin.compile_spec(spec)


def set_velocities(model, data, v, joint, rng, axis=0):
    n = len(v)
    if joint == "slide":
        data.qvel[:] = v.ravel()
    elif joint == "line":
        data.qvel[:] = v[:, axis]
    else:  # free joints: world-frame linear velocity, and a spin that must not matter
        q = data.qvel.reshape(n, 6)
        q[:, :3] = v
        q[:, 3:] = rng.normal(size=(n, 3))


def translational(model, data, vec, joint, axis=0):
    n = model.nbody - 1
    if joint == "line":
        out = np.zeros((n, 3))
        out[:, axis] = vec
        return out
    return vec.reshape(n, 3) if joint == "slide" else vec.reshape(n, 6)[:, :3]


def random_spheres(rng, n, a, axis=None, chain=False):
    """Centres of n separated spheres: uniform in a cube (or on coordinate axis ``axis``), about
    half of them placed next to an earlier one with a gap of 1e-6 to 0.1 of the radii sum; with
    ``chain``, each next to the previous one in roughly one direction, gaps up to 1e-3 (where
    the Oseen mobility loses definiteness)."""
    x = np.zeros((n, 3))
    direction = rng.normal(size=3) if axis is None else AXES[axis]
    for i in range(n):
        while True:
            if i and (chain or rng.random() < 0.5):
                j = i - 1 if chain else rng.integers(i)
                if axis is not None:
                    u = AXES[axis] * (1 if chain else rng.choice([-1, 1]))
                else:
                    u = direction + (0.2 if chain else 3.0) * rng.normal(size=3)
                gap = 10 ** rng.uniform(-6, -3 if chain else -1) * (a[i] + a[j])
                p = x[j] + (a[i] + a[j] + gap) * u / np.linalg.norm(u)
            else:
                p = rng.uniform(-1, 1, 3) if axis is None else rng.uniform(-1, 1) * AXES[axis]
            if all(np.linalg.norm(p - x[k]) > a[i] + a[k] for k in range(i)):
                x[i] = p
                break
    return x


def first_failing_pivot(M):
    """The first row whose Cholesky pivot is not > 0, by the textbook loop (or None)."""
    L = np.zeros_like(M)
    for r in range(len(M)):
        for c in range(r):
            L[r, c] = (M[r, c] - L[r, :c] @ L[c, :c]) / L[c, c]
        s = M[r, r] - L[r, :r] @ L[r, :r]
        if not s > 0:
            return r
        L[r, r] = math.sqrt(s)
    return None


# -- the build and the table ---------------------------------------------------------------------

def test_the_plugins_build_and_load_wherever_a_c_compiler_is():
    assert REASON is None, f"a C compiler ({COMPILER}) is here but the plugins are not: {REASON}"


def test_the_library_reports_the_layout_table_it_was_built_from(tmp_path):
    header = plugin.layout_header()
    for code, entry in plugin.ERRORS.items():
        assert f"#define MJSWIM_ERR_{entry.name} {code}" in header
        entry.message(1.5, 2, 1, 0.25)  # every template formats with the state's fields
    for name, attributes in plugin.ATTRIBUTES.items():
        assert ", ".join(f'"{a}"' for a in attributes) in header
    digest = plugin.layout_digest()
    assert f'#define MJSWIM_LAYOUT_DIGEST "{digest}"' in header and len(digest) == 16
    lib = plugin.handle()
    assert lib.mjswim_layout_digest().decode() == digest
    assert lib.mjswim_header_version() == mujoco.mj_version()
    assert plugin.STATE_FIELDS == ("code", "time", "i", "j", "value")
    # A library built from another table (here one constant changed), found where this table's
    # library belongs, is refused by its digest.
    other, cache = tmp_path / "other", tmp_path / "cache"
    proc = run_python("""
        from mjswim.engine import layout, plugin
        layout.CG_MAX_ITERATIONS += 1
        print(plugin.layout_digest(), plugin.build())
        """, env={"MJSWIM_CACHE": str(other)})
    assert proc.returncode == 0, proc.stderr
    other_digest, built = proc.stdout.split()
    assert other_digest != digest
    proc = run_python(f"""
        import shutil
        from mjswim.engine import plugin
        from mjswim.errors import PluginUnavailable
        target = plugin.library_path()
        target.parent.mkdir(parents=True)
        shutil.copy({built!r}, target)
        try:
            plugin.load()
        except PluginUnavailable as err:
            print("refused:", err)
        """, env={"MJSWIM_CACHE": str(cache)})
    assert proc.returncode == 0, proc.stderr
    assert "refused:" in proc.stdout and "built from another layout table" in proc.stdout


def test_c_names_from_the_table_hold_any_name(monkeypatch):
    assert layout._macro("rpy-wall") == "RPY_WALL"
    assert layout._macro("mjswim.hydro") == "MJSWIM_HYDRO"
    monkeypatch.setattr(layout, "MOBILITY_CODES", {**layout.MOBILITY_CODES, "rpy-wall": 3})
    header = plugin.layout_header()
    assert "#define MJSWIM_MOBILITY_RPY_WALL 3" in header and '"rpy-wall"' in header
    monkeypatch.setattr(layout, "MOBILITY_CODES", {**layout.MOBILITY_CODES, "rpy_wall": 4})
    with pytest.raises(ValueError, match="MJSWIM_MOBILITY_RPY_WALL"):
        plugin.layout_header()


# -- mjswim.hydro against mjswim.hydro.drag_forces -----------------------------------------------

ON_AXIS_JOINTS = ("slide", "free", "line")
OFF_AXIS_JOINTS = ("slide", "free")


def force_against_drag_forces(seed, mobilities, *, cases=351, place=None, solver="auto"):
    """The plugin's force against drag_forces + b0 v over ``cases`` random cases (the body of the
    free-space test below and of the wall's in test_plugin_wall.py): random N, radii, positions
    down to 1e-6 of the radii from contact, velocities, b0, mu; a third of the cases on a line
    along a coordinate axis moving along it; two fifths dense chains of 8 to 12 spheres.  The
    mobility (of ``mobilities``) and the joint layout vary independently, so that each pair
    runs on and off the line: on it three slides, a free joint or one slide along the axis
    ("line") per sphere, off it three slides or a free joint.  ``place`` (rng, x, a) -> x moves
    the spheres (above a wall).  Where one side refuses and the other does not, M's smallest
    eigenvalue is within rounding (3N eps |M|) of zero; where neither does, the forces differ by
    at most 2 3N eps cond(M) |drag| + 4 eps (|drag| + |b0 v|) (both sides solve M y = v by a
    backward-stable Cholesky).  Returns the counts and Counters of the cases run and of those
    compared (not refused), by (mobility, joint, on a line)."""
    rng = np.random.default_rng(seed)
    counts, run, compared = Counter(), Counter(), Counter()
    for case in range(cases):
        chain = case % 5 < 2
        n = int(rng.integers(8 if chain else 1, 13))
        a = rng.uniform(0.08, 0.12, n) if chain else rng.uniform(0.02, 0.2, n)
        axis = int(rng.integers(3)) if case % 3 == 0 else None
        x = random_spheres(rng, n, a, axis, chain)
        if place is not None:
            x = place(rng, x, a)
        k = case // 3  # mobility k % M, on a line joint k // M % 3: each pair once in 9 M cases
        mobility = mobilities[k % len(mobilities)]
        joint = (OFF_AXIS_JOINTS[case % 3 - 1] if axis is None
                 else ON_AXIS_JOINTS[k // len(mobilities) % 3])
        run[mobility, joint, axis is not None] += 1
        b0 = rng.uniform(0, 2, n) if rng.random() < 0.7 else float(rng.uniform(0, 2))
        mu = float(rng.uniform(0.5, 2.0))
        v = rng.normal(size=(n, 3))
        if axis is not None:
            v = v * AXES[axis]
            counts["collinear"] += 1
        model = hydro_model(x, a, mobility, b0=b0, mu=mu, joint=joint, axis=axis or 0,
                            solver=solver)
        data = plugin.make_data(model)
        set_velocities(model, data, v, joint, rng, axis or 0)
        mujoco.mj_forward(model, data)
        xs = data.xpos[1:]
        gaps = [np.linalg.norm(xs[i] - xs[j]) / (a[i] + a[j]) - 1
                for i in range(n) for j in range(i)]
        counts["near_contact"] += int(bool(gaps) and min(gaps) < 1e-4)
        if place is not None:
            counts["near_wall"] += int(np.min(xs[:, 2] / a) - 1 < 1e-4)
        code = plugin.state(model, data, 0)[0]
        M = hydro.mobility_3n(xs, a, mu, mobility)
        lam = np.linalg.eigvalsh(M)
        try:
            f = hydro.drag_forces(xs, a, v, mu, mobility)
        except HydroError:
            counts["refused"] += 1
            assert code == 3 or abs(lam[0]) <= 3 * n * EPS * lam[-1], (case, code)
            continue
        if code == 3:
            assert abs(lam[0]) <= 3 * n * EPS * lam[-1], case
            continue
        assert code == 0, (case, plugin.first_error(model, data).message)
        got = translational(model, data, data.qfrc_passive, joint, axis or 0)
        expected = f + np.reshape(b0, (-1, 1)) * v
        if joint == "line":  # one slide along the axis: the force's component along it
            expected = expected * AXES[axis]
        drag = np.abs(f * AXES[axis] if joint == "line" else f).max()
        scale = drag + np.abs(np.reshape(b0, (-1, 1)) * v).max()
        tol = 2 * 3 * n * EPS * (lam[-1] / lam[0]) * drag + 4 * EPS * scale
        err = np.abs(got - expected).max()
        assert err <= tol, (case, mobility, joint, err / tol)
        counts["worst"] = max(counts["worst"], float(err / tol))
        if joint == "free":  # a force at the body origin has no moment about it
            assert np.all(data.qfrc_passive.reshape(n, 6)[:, 3:] == 0)
        if axis is not None and n > 1:  # a drag force with components across the line
            counts["across"] += int(np.abs(np.delete(f, axis, 1)).max() > 1e-3 * np.abs(f).max())
        counts["compared"] += 1
        compared[mobility, joint, axis is not None] += 1
    return counts, run, compared


def assert_every_pair_covered(run, compared, mobilities, *, runs=8, compares=6):
    """Every (mobility, joint) pair run at least ``runs`` times on a line and off it, and compared
    (not refused) at least ``compares`` times: no pair left out by the choice of the cases."""
    pairs = {(m, j, True) for m in mobilities for j in ON_AXIS_JOINTS} | \
            {(m, j, False) for m in mobilities for j in OFF_AXIS_JOINTS}
    assert set(run) == pairs and min(run.values()) >= runs, run
    assert set(compared) == pairs and min(compared.values()) >= compares, compared


def test_hydro_force_is_drag_forces_plus_b0_v_over_the_admissible_domain():
    # force_against_drag_forces over all three mobilities, each with every joint layout on a line
    # (the plugin's along-the-line solve, and its one-dimensional step with one slide per
    # sphere) and off it; the dense chains are where Oseen loses definiteness: both sides must
    # refuse.  On a line moving along it the free-space drag has no component across it.
    # Tolerance: both sides solve M y = v by a backward-stable Cholesky, so each has a relative
    # error of at most about 3N eps cond(M) in y, and they differ by at most twice that
    # (measured: below 0.3 of one bound); the b0 v term adds eps |b0 v|.  Near a loss of
    # definiteness the two factorisations may decide differently only if the smallest
    # eigenvalue of M is within rounding (3N eps |M|) of zero.
    counts, run, compared = force_against_drag_forces(20240611, FREE_SPACE_MOBILITIES)
    assert counts["compared"] > 250 and counts["refused"] >= 5, counts
    assert counts["collinear"] >= 100 and counts["across"] == 0, counts
    assert counts["near_contact"] > 20, counts
    assert_every_pair_covered(run, compared, FREE_SPACE_MOBILITIES)


def test_hydro_force_enters_through_the_jacobian_of_any_joint_layout():
    # A sphere on a hinge arm (its centre moves on a circle) and one on a slide: the plugin's
    # generalised force is J^T f with J from mj_jacBody, f from drag_forces at J qvel.
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-6
    arm = spec.worldbody.add_body(name="arm", pos=[0, 0, 0])
    arm.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    arm.add_geom(size=[0.01, 0, 0], mass=0.1)
    s0 = arm.add_body(name="s0", pos=[0.4, 0.1, 0.0])
    s0.add_joint(name="radial", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    s0.add_geom(size=[0.05, 0, 0], mass=1)
    s1 = spec.worldbody.add_body(name="s1", pos=[-0.3, 0.2, 0.1])
    s1.add_joint(name="slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.6, 0.8, 0])
    s1.add_geom(size=[0.07, 0, 0], mass=1)
    a = np.array([0.05, 0.07])
    plugin.add_instance(spec, plugin.HYDRO, "hydro",
                        plugin.hydro_config(["s0", "s1"], a, "rpy", damping=[0.3, 0.1]))
    model = plugin.compile_spec(spec)
    data = plugin.make_data(model)
    data.qpos[:] = [0.7, 0.05, -0.2]
    data.qvel[:] = [1.3, -0.4, 0.9]
    mujoco.mj_forward(model, data)
    J = np.zeros((2, 3, model.nv))
    for i, name in enumerate(("s0", "s1")):
        mujoco.mj_jacBody(model, data, J[i], None, model.body(name).id)
    v = J @ data.qvel
    f = hydro.drag_forces(data.xpos[[model.body("s0").id, model.body("s1").id]], a, v, 1.0, "rpy") \
        + np.array([0.3, 0.1])[:, None] * v
    expected = np.einsum("ipk,ip->k", J, f)
    assert np.allclose(data.qfrc_passive, expected, rtol=1e-13, atol=1e-15)


# -- the cg solve of many spheres ----------------------------------------------------------------

def dissipation_error(M, y, y_exact, D=None):
    """|y - y*|_M / |y*|_M: the relative error of the force y in the norm of the power it
    dissipates, and the bound plugin.CG_TOLERANCE documents for it, sqrt(cond(D^-1/2 M D^-1/2))
    tol, D the weights of cg's residual, the isolated mobility (default: M's diagonal, which it
    is in free space)."""
    e = y - y_exact
    d = np.sqrt(np.diag(M) if D is None else D)
    K = M / np.outer(d, d)
    lam = np.linalg.eigvalsh(K)
    return math.sqrt(e @ M @ e / (y_exact @ M @ y_exact)), math.sqrt(lam[-1] / lam[0])


def spaced_spheres(rng, n, a, gap=1.0):
    """Centres of n spheres uniform in a cube, each pair at least ``gap`` times its radii sum
    apart at the surfaces (a cloud 4 radii apart for gap 1), the cube sized for a spacing of
    about twice that."""
    side = 2.0 * (2 + gap) * float(np.mean(a)) * n ** (1 / 3)
    x: list[np.ndarray] = []
    while len(x) < n:
        p = rng.uniform(0, side, 3)
        i = len(x)
        if all(np.linalg.norm(p - q) > (1 + gap) * (a[i] + a[k]) for k, q in enumerate(x)):
            x.append(p)
    return np.array(x)


def cg_against_exact(rng, mobility, x, a, shift_scale, translation):
    """One state of a cg instance against the exact solve: centres x, radii a, random velocities,
    the reference x shifted at random by ``shift_scale`` of the renewal distance (less the mean
    shift along ``translation``'s nonzero axes) and translated by ``translation``.  Where
    solver="cholesky" records an error at the state, cg records the same, to the bit; else its
    force is within the documented bound.  Returns the iterations (None where refused)."""
    n = len(x)
    model = hydro_model(x, a, mobility, timestep=1e-6)
    data = plugin.make_data(model)
    assert plugin.solver_state(model, data, 0) is not None  # auto: cg
    v = rng.normal(size=(n, 3))
    data.qvel[:] = v.ravel()
    shift = rng.normal(size=(n, 3))
    free = np.asarray(translation) != 0
    shift[:, free] -= shift[:, free].mean(axis=0)  # what the renewal rule measures
    shift *= shift_scale * plugin.CG_REFERENCE_SHIFT / (np.linalg.norm(shift, axis=1) / a).max()
    set_reference(model, data, x + shift + translation)
    mujoco.mj_forward(model, data)
    exact_model = hydro_model(x, a, mobility, timestep=1e-6, solver="cholesky")
    exact_data = plugin.make_data(exact_model)
    exact_data.qvel[:] = v.ravel()
    mujoco.mj_forward(exact_model, exact_data)
    record = plugin.state(exact_model, exact_data, 0)
    if record[0]:
        assert record[0] == plugin.code("INDEFINITE"), record
        assert np.array_equal(plugin.state(model, data, 0)[:5], record)
        return None
    assert plugin.first_error(model, data) is None
    M = hydro.mobility_3n(x, a, 1.0, mobility)
    D = np.repeat(1 / (6 * math.pi * a), 3)
    err, bound = dissipation_error(M, -data.qfrc_passive, np.linalg.solve(M, v.ravel()), D)
    assert err <= bound * plugin.CG_TOLERANCE + 1e-13, (err, bound)
    return int(plugin.solver_state(model, data, 0)["iterations"])


def set_reference(model, data, x_ref):
    """Give a cg instance (instance 0) the reference configuration x_ref (N, 3)."""
    st = plugin.solver_state(model, data, 0)
    st["x_ref"][:] = x_ref
    plugin.state(model, data, 0)[len(plugin.STATE_FIELDS)] = 1.0  # "reference"


def cg_over_random_configurations(seed, mobility, spacing, *, place=None,
                                  translation=lambda rng: rng.normal(size=3)):
    """cg_against_exact over 30 clouds of 20 to 48 spheres of unequal radii, near contact
    (random_spheres) or spaced (spaced_spheres), moved by ``place`` (rng, x, a, case) -> x, the
    reference shifted by 0.3 to 0.95 of the renewal distance and translated by ``translation``
    (rng) -> (3,).  Every case iterates (within CG_MAX_ITERATIONS) but an Oseen mobility's near
    contact, which iterates only on its certificate of definiteness: some cases refused, some
    solved without iterating."""
    rng = np.random.default_rng(seed)
    iterations = []
    for case in range(30):
        n = int(rng.integers(plugin.CG_MIN_SPHERES, 49))
        a = rng.uniform(0.03, 0.08, n)
        x = random_spheres(rng, n, a) if spacing == "near contact" else spaced_spheres(rng, n, a)
        if place is not None:
            x = place(rng, x, a, case)
        shift_scale = rng.uniform(0.3, 0.95)
        iterations.append(cg_against_exact(rng, mobility, x, a, shift_scale, translation(rng)))
    done = [k for k in iterations if k is not None]
    assert max(done) <= plugin.CG_MAX_ITERATIONS, iterations
    if not (mobility.startswith("oseen") and spacing == "near contact"):
        # every case iterated on its reference (incoherent shifts: the hardest kind)
        assert len(done) == len(iterations) and min(done) > 0, iterations
    else:
        assert None in iterations and 0 in done, iterations


@pytest.mark.parametrize("mobility, spacing", [("rpy", "near contact"), ("oseen", "spaced"),
                                              ("oseen", "near contact")])
def test_cg_force_is_the_exact_force_within_its_tolerance_over_random_configurations(mobility,
                                                                                     spacing):
    # Clouds of 20 to 48 spheres of unequal radii: near contact (half of them placed next to
    # another with a gap of 1e-6 to 0.1 of their radii) or spaced (surfaces at least a radii sum
    # apart); random velocities; the reference the configuration shifted at random by 0.3 to
    # 0.95 of the renewal distance, and translated (what cg meets before it renews).  The exact
    # force: numpy's solve of hydro.mobility_3n's mobility.  oseen iterates only on its
    # certificate of definiteness (plugin.CG_CERTIFIED): near contact, where a shift of half a
    # radius can take M across a loss of definiteness, it rarely has one, and where M is
    # indefinite it records what solver="cholesky" records.
    cg_over_random_configurations(7, mobility, spacing)


@pytest.mark.parametrize("mobility", ["rpy", "oseen"])
def test_cg_renews_its_reference_with_the_exact_solve_of_the_step(mobility):
    # Without a reference (a fresh or reset mjData) the step factorises M at its own centres:
    # the force of solver="cholesky" to the last bit, and that configuration becomes the reference.
    rng = np.random.default_rng(8)
    n = 30
    a = np.full(n, 0.05)
    x = random_spheres(rng, n, a) if mobility == "rpy" else spaced_spheres(rng, n, a)
    v = rng.normal(size=n * 3)
    out = {}
    for solver in ("cg", "cholesky"):
        model = hydro_model(x, a, mobility, solver=solver)
        data = plugin.make_data(model)
        data.qvel[:] = v
        mujoco.mj_forward(model, data)
        out[solver] = (model, data)
    (mc, dc), (_, dx) = out["cg"], out["cholesky"]
    assert np.array_equal(dc.qfrc_passive, dx.qfrc_passive)
    st = plugin.solver_state(mc, dc, 0)
    assert st["reference"] == 1 and st["iterations"] == 0 and np.array_equal(st["x_ref"], x)
    assert mc.plugin_statenum[0] == plugin.NSTATE[plugin.HYDRO] + 2 + 3 * n
    # the next evaluation iterates on that reference
    dc.qvel[:] = rng.normal(size=n * 3)
    mujoco.mj_forward(mc, dc)
    assert 1 <= plugin.solver_state(mc, dc, 0)["iterations"] <= 3


def stirred_chain(n, solver, *, a=0.05, spacing=0.175, push=0.6, timestep=1e-3, mobility="rpy",
                  height=None):
    """n spheres of radius a on three slide joints each, in a line along x `spacing` apart (at
    z = ``height``, for a wall mobility), the drag all explicit (no joint damping); sphere i
    pushed along y by push sin(2 pi t + i pi / 2): neighbours move about a radius apart every
    period, so the reference is renewed."""
    x = np.zeros((n, 3))
    x[:, 0] = spacing * np.arange(n)
    x[:, 2] = height or 0.0
    spec = sphere_spec(x, a, timestep=timestep, mass=0.05)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for g in range(4):
        plugin.add_instance(spec, plugin.SIGNAL, f"push{g}", plugin.signal_config(
            omega=2 * math.pi, harmonics=[(1, push * math.cos(g * math.pi / 2),
                                           push * math.sin(g * math.pi / 2))]))
    for i in range(n):
        plugin.add_actuator(spec, f"push{i % 4}", plugin.SIGNAL, f"u{i}", joint=f"s{i}y")
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
        [f"s{i}" for i in range(n)], a, mobility, solver=solver))
    return plugin.compile_spec(spec)


@pytest.mark.parametrize("mobility", ["rpy", "oseen", "rpy-wall", "oseen-wall"])
def test_cg_force_along_a_run_is_the_exact_force_within_its_tolerance(mobility):
    # Every step of a period of a stirred chain (above the wall, 4 radii up, for the wall
    # mobilities): the force the step used against the exact force at the state it started
    # from; the run itself against the same run factorising every step.  oseen's certificate
    # holds along it: its renewals are the renewal rule's, as rpy's.
    n = 24
    height = 0.2 if mobility in ("rpy-wall", "oseen-wall") else None
    model = stirred_chain(n, "auto", mobility=mobility, height=height)
    exact_model = stirred_chain(n, "cholesky", mobility=mobility, height=height)
    hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, "hydro")
    assert model.plugin_statenum[hid] > plugin.NSTATE[plugin.HYDRO]  # auto: cg
    data, exact = plugin.make_data(model), plugin.make_data(exact_model)
    base = model.body_pos[1:]  # the centres at qpos = 0 (three slides each)
    a = np.full(n, 0.05)
    D = np.repeat(1 / (6 * math.pi * a), 3)
    iterations = []
    for step in range(1000):
        x, v = base + data.qpos.reshape(n, 3), data.qvel.copy()
        mujoco.mj_step(model, data)
        mujoco.mj_step(exact_model, exact)
        iterations.append(int(plugin.solver_state(model, data, hid)["iterations"]))
        if step % 10 != 9:  # (the start is at rest)
            continue
        M = hydro.mobility_3n(x, a, 1.0, mobility)
        err, bound = dissipation_error(M, -data.qfrc_passive, np.linalg.solve(M, v), D)
        assert err <= bound * plugin.CG_TOLERANCE + 1e-13, (step, err, bound)
    assert plugin.first_error(model, data) is None
    renewals = iterations.count(0)
    assert 5 <= renewals <= 100 and max(iterations) <= plugin.CG_MAX_ITERATIONS, iterations
    # the two runs: the spheres moved about a radius, and agree to the tolerance's order
    moved = np.abs(data.xpos[1:, 1]).max()
    assert moved > 0.02 and np.abs(data.qpos - exact.qpos).max() <= 1e-9 * moved


@pytest.mark.parametrize("mobility", ["rpy", "oseen"])
def test_cg_runs_are_a_function_of_the_state_in_threads_and_rollout(mobility):
    # The reference lives in the plugin state; the factor in plugin_data (and oseen's
    # certificate, a function of the reference) is only a cache: a state set into an mjData that
    # ran something else, rollout's shared mjData and threads all give the serial bits.
    model = stirred_chain(24, "cg", mobility=mobility)
    data = plugin.make_data(model)
    mujoco.mj_step(model, data, nstep=150)
    starts = []
    for k in range(3):
        mujoco.mj_step(model, data, nstep=37)
        starts.append(np.empty(mujoco.mj_stateSize(model, FULL)))
        mujoco.mj_getState(model, data, starts[-1], FULL)
    starts = np.array(starts)
    nstep = 200
    reference = [serial(model, s, nstep) for s in starts]
    used = plugin.make_data(model)  # an mjData whose cached factor is of another reference
    mujoco.mj_step(model, used, nstep=90)
    mujoco.mj_setState(model, used, starts[1], FULL)
    again = np.empty((nstep, starts.shape[1]))
    for k in range(nstep):
        mujoco.mj_step(model, used)
        mujoco.mj_getState(model, used, again[k], FULL)
    assert np.array_equal(again, reference[1])
    rolled, _ = mujoco.rollout.rollout(model, [plugin.make_data(model) for _ in range(2)], starts,
                                       nstep=nstep)
    for k in range(3):
        assert np.array_equal(rolled[k], reference[k])
    datas = [plugin.make_data(model) for _ in range(2)]
    for d, s in zip(datas, starts):
        mujoco.mj_setState(model, d, s, FULL)
    threads = [threading.Thread(target=mujoco.mj_step, args=(model, d), kwargs={"nstep": nstep})
               for d in datas]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for d, ref in zip(datas, reference):
        got = np.empty(starts.shape[1])
        mujoco.mj_getState(model, d, got, FULL)
        assert np.array_equal(got, ref[-1])


def test_solver_choice_state_size_and_refusals(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo's default warning handler writes MUJOCO_LOG.TXT here
    rng = np.random.default_rng(9)
    n = plugin.CG_MIN_SPHERES
    for count, mobility, solver, cg in ((n, "rpy", "auto", True), (n - 1, "rpy", "auto", False),
                                        (n, "oseen", "auto", True), (n - 1, "oseen", "auto", False),
                                        (n, "rpy-wall", "auto", True),
                                        (n, "oseen-wall", "auto", True),
                                        (n, "stokes", "auto", False),
                                        (n, "rpy", "cholesky", False), (3, "rpy", "cg", True),
                                        (3, "oseen", "cg", True)):
        a = np.full(count, 0.05)
        x = random_spheres(rng, count, a) + [0, 0, 2]
        model = hydro_model(x, a, mobility, solver=solver)
        assert model.plugin_statenum[0] == plugin.NSTATE[plugin.HYDRO] + cg * (2 + 3 * count)
    with pytest.raises(ParameterError, match="solver='fast'"):
        plugin.hydro_config(["s0"], 0.1, "rpy", solver="fast")
    for mobility, value, message in (("stokes", "cg", "attribute 'solver'=\"cg\": the stokes "
                                                      "mobility is diagonal"),
                                     ("rpy", "fast", "attribute 'solver'=\"fast\": choose")):
        spec = sphere_spec([[0, 0, 0], [0.5, 0, 0]], 0.1)
        cfg = plugin.hydro_config(["s0", "s1"], 0.1, mobility)
        cfg["solver"] = value
        plugin.add_instance(spec, plugin.HYDRO, "hydro", cfg)
        with pytest.raises(ParameterError, match=message):
            plugin.compile_spec(spec)


def test_the_checks_of_many_spheres_report_as_for_few():
    # cg (rpy): an overlap is recorded before any solve; oseen at the same N (cg too) reports
    # the loss of definiteness of a dense chain near contact as solver="cholesky" does: the
    # same row and pivot.
    n = 24
    x = np.zeros((n, 3))
    x[:, 0] = 0.3 * np.arange(n)
    x[7, 0] = x[6, 0] + 0.15  # spheres 6 and 7 overlap (radii 0.1)
    model = hydro_model(x, 0.1, "rpy", timestep=1e-3)
    data = plugin.make_data(model)
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)[:5]
    assert (code, i, j) == (plugin.code("OVERLAP"), 6, 7) and value == pytest.approx(0.15)
    assert np.all(data.qfrc_passive == 0)
    x = np.zeros((n, 3))
    x[:, 0] = 0.2 * (1 + 1e-4) * np.arange(n)  # gaps of 1e-4 of the radii sum
    x[:, 1] = 1e-3 * np.sin(np.arange(n))      # off the axis: the 3D step
    records = []
    for solver in ("auto", "cholesky"):
        model = hydro_model(x, 0.1, "oseen", timestep=1e-3, solver=solver)
        assert (plugin.solver_state(model, plugin.make_data(model), 0) is None) == (
            solver == "cholesky")
        data = plugin.make_data(model)
        data.qvel[:] = 0.01
        mujoco.mj_forward(model, data)
        err = plugin.first_error(model, data)
        assert err is not None and err.code == plugin.code("INDEFINITE"), err
        records.append(plugin.state(model, data, 0)[:5].copy())
    assert np.array_equal(records[0], records[1])
    row = first_failing_pivot(hydro.mobility_3n(x, np.full(n, 0.1), 1.0, "oseen"))
    assert row is not None and records[0][3] == row


def closing_chain(gap):
    """24 spheres of radius 0.1 along x, surfaces ``gap`` of a diameter apart, in the plane
    z = 0 (a wiggle of 1e-3 in y: off the axis, the 3D step): oseen loses definiteness between
    gaps of 0.05 and 0.03 (lambda_min of D^-1/2 M D^-1/2: 0.013 at 0.05, -0.006 at 0.03), in
    modes within the plane."""
    x = np.zeros((24, 3))
    x[:, 0] = 0.2 * (1 + gap) * np.arange(24)
    x[:, 1] = 1e-3 * np.sin(np.arange(24))
    return x


def pcg(M, v, P, tol=plugin.CG_TOLERANCE, maxit=plugin.CG_MAX_ITERATIONS):
    """Conjugate gradients on M y = v preconditioned by P, as the plugin iterates (its residual
    weighted by M's diagonal, the isolated mobility); y, or None where it meets p^T M p <= 0."""
    d = np.diag(M)
    y, r = np.zeros_like(v), v.copy()
    z = np.linalg.solve(P, r)
    p, rz = z.copy(), r @ z
    for _ in range(maxit):
        q = M @ p
        if not p @ q > 0:
            return None
        alpha = rz / (p @ q)
        y, r = y + alpha * p, r - alpha * q
        if (r * r / d).sum() <= tol ** 2 * (v * v / d).sum():
            return y
        z = np.linalg.solve(P, r)
        p, rz = z + (r @ z) / rz * p, r @ z
    return None


def test_cg_alone_does_not_see_a_loss_of_definiteness():
    # Why oseen's cg carries a certificate (plugin.CG_CERTIFIED) rather than watching p^T M p:
    # past the loss of definiteness of a closing chain, preconditioned by M where it was still
    # definite, cg on the velocities normal to the chain's plane (which the modes that lose
    # definiteness do not touch) converges without meeting the negative curvature.
    a = np.full(24, 0.1)
    P = hydro.mobility_3n(closing_chain(0.05), a, 1.0, "oseen")
    M = hydro.mobility_3n(closing_chain(0.03), a, 1.0, "oseen")
    assert np.linalg.eigvalsh(M)[0] < 0 and first_failing_pivot(M) is not None
    y = pcg(M, np.tile([0.0, 0.0, 1.0], 24), P)
    assert y is not None and np.allclose(M @ y, np.tile([0.0, 0.0, 1.0], 24))
    assert pcg(M, np.random.default_rng(1).normal(size=72), P) is None  # a generic v does


@pytest.mark.parametrize("velocity", ["normal to the plane", "zero"])
def test_oseen_cg_reports_a_loss_of_definiteness_where_the_factorisation_does(velocity):
    # The chain closing through its loss of definiteness in steps of 1e-3 of a diameter, each
    # state set into the same mjData (the reference and its certificate carried over): cg (auto)
    # against solver="cholesky" at every state.  Where cholesky passes, cg's force is within its
    # tolerance (iterating on its certificate where it holds); at the first state where cholesky
    # fails, cg records the same error, to the bit, though cg alone would converge there
    # (test_cg_alone_does_not_see_a_loss_of_definiteness), and at v = 0 would have nothing to do.
    a = np.full(24, 0.1)
    gaps = np.arange(0.06, 0.0295, -0.001)
    models = [hydro_model(closing_chain(gaps[0]), a, "oseen", timestep=1e-3, solver=solver)
              for solver in ("auto", "cholesky")]
    datas = [plugin.make_data(m) for m in models]
    assert plugin.solver_state(models[0], datas[0], 0) is not None
    v = np.tile([0.0, 0.0, 1.0], 24) * (velocity != "zero")
    iterated = 0
    for k, gap in enumerate(gaps):
        for m, d in zip(models, datas):
            d.qpos[:] = (closing_chain(gap) - closing_chain(gaps[0])).ravel()
            d.qvel[:] = v
            d.time = k
            mujoco.mj_forward(m, d)
        cg, exact = (plugin.state(m, d, 0)[:5].copy() for m, d in zip(models, datas))
        if exact[0]:
            assert exact[0] == plugin.code("INDEFINITE") and np.array_equal(cg, exact), (gap, cg)
            break
        assert cg[0] == 0, (gap, cg)
        iterated += plugin.solver_state(models[0], datas[0], 0)["iterations"] > 0
        M = hydro.mobility_3n(closing_chain(gap), a, 1.0, "oseen")
        if velocity != "zero":
            err, bound = dissipation_error(M, -datas[0].qfrc_passive, -datas[1].qfrc_passive)
            assert err <= bound * plugin.CG_TOLERANCE + 1e-13, (gap, err, bound)
        else:
            assert np.all(datas[0].qfrc_passive == 0)
    else:
        raise AssertionError("the chain kept its definiteness")
    assert 0.03 < gap < 0.05 and first_failing_pivot(M) is None
    assert iterated >= 5 if velocity != "zero" else True, iterated


# -- error codes ---------------------------------------------------------------------------------

def test_each_error_code_is_recorded_once_and_stops_the_force():
    a = 0.1
    x = np.array([[0.0, 0, 0], [0.5, 0, 0], [1.0, 0.2, 0]])

    def fresh(**kw):
        model = hydro_model(x, a, "oseen", timestep=1e-3, **kw)
        data = plugin.make_data(model)
        return model, data

    # (1) non-finite: the qvel entry, its address, j = 1 for qvel
    model, data = fresh()
    data.qvel[4] = math.inf
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)
    assert (code, i, j, value) == (1, 4, 1, math.inf)
    data.qvel[4] = 0.0
    data.qpos[2] = math.nan
    mujoco.mj_forward(model, data)
    assert plugin.state(model, data, 0)[3] == 1  # the first error is kept
    mujoco.mj_resetData(model, data)
    assert np.all(plugin.state(model, data, 0) == 0)  # reset clears it
    data.qpos[2] = math.nan
    mujoco.mj_forward(model, data)
    assert tuple(plugin.state(model, data, 0)[[0, 2, 3]]) == (1, 2, 0)

    # (6) a sphere moving more than its radius in one step: value |v| dt
    model, data = fresh()
    data.qvel[3:6] = [120.0, 160.0, 0.0]
    data.time = 2.5
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)
    assert (code, t, i, j) == (6, 2.5, 1, -1) and value == pytest.approx(200.0 * 1e-3, rel=1e-15)
    err = plugin.first_error(model, data)
    assert isinstance(err.exception(), SimulationError) and "timestep" in err.message
    assert np.all(data.qfrc_passive == 0)  # no force once an error is recorded
    data.qvel[:] = 0.1
    mujoco.mj_step(model, data)
    assert np.all(data.qfrc_passive == 0) and plugin.state(model, data, 0)[1] == 2.5

    # (2) overlap: spheres i < j and their distance
    model, data = fresh()
    data.qpos[3] = -0.45  # sphere 1 to x = 0.05
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)
    assert (code, i, j) == (2, 0, 1) and value == pytest.approx(0.05, rel=1e-12)
    assert isinstance(plugin.first_error(model, data).exception(), HydroError)


def test_error_codes_of_the_one_dimensional_step():
    # three spheres sliding along z on the z axis: the line step's own checks (6) and (2)
    x = np.array([[0.1, 0.2, 0.0], [0.1, 0.2, 0.5], [0.1, 0.2, 1.0]])
    model = hydro_model(x, 0.1, "oseen", joint="line", axis=2, timestep=1e-3)
    data = plugin.make_data(model)
    data.qvel[:] = [0.0, -150.0, 0.0]
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)
    assert (code, i, j) == (6, 1, -1) and value == pytest.approx(0.15, rel=1e-15)
    mujoco.mj_resetData(model, data)
    data.qpos[:] = [0.0, 0.0, -0.35]  # sphere 2 at z = 0.65: 0.15 from sphere 1
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)
    assert (code, i, j) == (2, 1, 2) and value == pytest.approx(0.15, rel=1e-12)


@pytest.mark.parametrize("direction, joint", [("y axis", "line"), ("y axis", "slide"),
                                              ("diagonal", "slide")])
def test_oseen_loses_definiteness_for_eight_spheres_close_in_a_line(direction, joint):
    # tests/test_hydro.py: eight equal spheres in a line 1e-3 a from contact.  On the y axis the
    # plugin takes its along-the-line solve (its one-dimensional step with one slide joint per
    # sphere), on the diagonal the full 3N factorisation.  Each must report the row where the
    # textbook Cholesky of mobility_3n fails, and rpy must pass.
    a = 0.1
    e = AXES[1] if direction == "y axis" else np.ones(3) / math.sqrt(3)
    x = np.array([2 * a * (1 + 1e-3) * k * e for k in range(8)])
    row = first_failing_pivot(hydro.mobility_3n(x, a, 1.0, "oseen"))
    assert row is not None
    for mobility in ("oseen", "rpy"):
        model = hydro_model(x, a, mobility, joint=joint, axis=1)
        data = plugin.make_data(model)
        data.qvel[:] = 0.1 if joint == "line" else np.tile(e, 8) * 0.1
        mujoco.mj_forward(model, data)
        code, t, i, j, value = plugin.state(model, data, 0)
        if mobility == "rpy":
            assert code == 0
        else:
            assert (code, i, j) == (3, row // 3, row) and value <= 0
            assert "not positive definite" in plugin.first_error(model, data).message


def two_sphere_muscle(joint):
    """Spheres s0, s1 on x, a muscle node body on a slide joint 'ce' (its CE length) inside s0."""
    spec = sphere_spec([[0, 0, 0], [0.5, 0, 0]], 0.1, joint=joint)
    node = spec.body("s0").add_body(name="node", pos=[0, 0, 0])
    node.add_joint(name="ce", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    node.add_geom(size=[0.01, 0, 0], mass=0.1)
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
        ["s0", "s1"], 0.1, "rpy", nodes=[("ce", "s0", "s1")]))
    return plugin.compile_spec(spec)


@pytest.mark.parametrize("joint", ["line", "slide"])
def test_muscle_node_lengths_are_checked(joint):
    model = two_sphere_muscle(joint)
    data = plugin.make_data(model)
    ce, x1 = model.joint("ce").qposadr[0], model.joint("s1x").qposadr[0]
    data.qpos[ce] = 0.3  # CE 0.3, series spring 0.5 - 0.3
    mujoco.mj_forward(model, data)
    assert plugin.state(model, data, 0)[0] == 0
    data.qpos[ce] = -0.01  # (4) CE length <= 0
    mujoco.mj_forward(model, data)
    assert tuple(plugin.state(model, data, 0)[[0, 2, 4]]) == (4, 0, -0.01)
    mujoco.mj_resetData(model, data)
    data.qpos[ce], data.qpos[x1] = 0.45, -0.05  # (5) series spring 0.45 - 0.45 <= 0
    mujoco.mj_forward(model, data)
    code, t, i, j, value = plugin.state(model, data, 0)
    assert (code, i) == (5, 0) and abs(value) <= 1e-15


# -- config errors -------------------------------------------------------------------------------

@pytest.mark.parametrize("change, attribute", [
    ({"mobility": "osen"}, "mobility"),
    ({"radius": "0.1 0.1 0.1"}, "radius"),
    ({"radius": "-0.1"}, "radius"),
    ({"bodies": "s0 nobody"}, "bodies"),
    ({"viscosity": "1 2"}, "viscosity"),
    ({"damping": "abc"}, "damping"),
    ({"nodes": "s0x s0"}, "nodes"),
    ({"nodes": "notajoint s0 s1"}, "nodes"),
])
def test_malformed_hydro_config_fails_init_naming_the_attribute(change, attribute, monkeypatch,
                                                                 tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo's default warning handler writes MUJOCO_LOG.TXT here
    spec = sphere_spec([[0, 0, 0], [0.5, 0, 0]], 0.1, joint="line")
    cfg = plugin.hydro_config(["s0", "s1"], 0.1, "oseen")
    cfg.update(change)
    plugin.add_instance(spec, plugin.HYDRO, "hydro", cfg)
    with pytest.raises(ParameterError,
                       match=f"mjswim.hydro instance hydro: attribute '{attribute}'"):
        plugin.compile_spec(spec)


def test_malformed_actuator_config_fails_init(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    cases = [
        (plugin.HILL, {"K": "2", "B": "0.5", "s0": "0.2"}, "attribute 'c0' is required"),
        (plugin.HILL, {"K": "0", "B": "0.5", "s0": "0.2", "c0": "0.3"}, "attribute 'K'"),
        (plugin.SIGNAL, {"harmonics": "1 0.5"}, "triples"),
        (plugin.SIGNAL, {"harmonics": "0.5 1 0"}, "harmonic index"),
    ]
    for name, cfg, message in cases:
        spec = sphere_spec([[0, 0, 0], [0.5, 0, 0]], 0.1, joint="line")
        plugin.add_instance(spec, name, "p", cfg)
        plugin.add_actuator(spec, "p", name, "u", joint="s1x")
        with pytest.raises(ParameterError, match=message):
            plugin.compile_spec(spec)
    # a hill actuator without its activation
    spec = sphere_spec([[0, 0, 0], [0.5, 0, 0]], 0.1, joint="line")
    plugin.add_instance(spec, plugin.HILL, "p", plugin.hill_config(K=2, B=0.5, s0=0.2, c0=0.3))
    plugin.add_actuator(spec, "p", plugin.HILL, "u", joint="s1x").actdim = 0
    with pytest.raises(ParameterError, match='actdim="1"'):
        plugin.compile_spec(spec)
    with pytest.raises(ParameterError, match="no attribute 'stiffness'"):
        plugin.add_instance(mujoco.MjSpec(), plugin.HILL, "p", {"stiffness": "1"})
    # in MJCF, MuJoCo's compiler refuses a key the plugin does not declare
    xml = (f'<mujoco><extension><plugin plugin="{plugin.HYDRO}"><instance name="h">'
           '<config key="radius" value="0.1"/><config key="radious" value="0.1"/>'
           '</instance></plugin></extension></mujoco>')
    with pytest.raises(ValueError, match="unrecognized attribute 'plugin:radious'"):
        mujoco.MjModel.from_xml_string(xml)


# -- mjswim.signal and mjswim.hill ---------------------------------------------------------------

def test_signal_is_eps_sigma_tilde_at_any_time():
    # The plugin evaluates the same sum of sines and cosines at the same phases j t; libm and
    # numpy may differ by an ulp per term, so the tolerance is a few eps times the coefficient sum.
    forcing = Forcing(arm1=((1, 0.8, -0.3), (2, 0.25, 0.1), (5, -0.05, 0.02)),
                      arm2=((1, 0.3, 0.6), (3, 0.1, -0.2)))
    eps = 0.7
    spec = sphere_spec([[0, 0, 0], [0.5, 0, 0]], 0.1, joint="line")
    for arm, terms in enumerate(forcing.arms):
        plugin.add_instance(spec, plugin.SIGNAL, f"sigma{arm + 1}", plugin.signal_config(
            harmonics=[(j, eps * a, eps * b) for j, a, b in terms]))
        plugin.add_actuator(spec, f"sigma{arm + 1}", plugin.SIGNAL, f"muscle{arm + 1}",
                            joint=f"s{arm}x", gear=-1)
    model = plugin.compile_spec(spec)
    data = plugin.make_data(model)
    rng = np.random.default_rng(5)
    scale = eps * max(sum(abs(a) + abs(b) for _, a, b in terms) for terms in forcing.arms)
    for t in rng.uniform(-50, 50, 100):
        data.time = t
        mujoco.mj_forward(model, data)
        expected = eps * forcing.sigma_tilde(t)
        assert np.abs(data.actuator_force - expected).max() <= 8 * EPS * scale
        assert np.array_equal(data.qfrc_actuator, -data.actuator_force)  # gear -1 on joints 0, 1


def test_signal_constant_and_frequency():
    spec = sphere_spec([[0, 0, 0]], 0.1, joint="line")
    plugin.add_instance(spec, plugin.SIGNAL, "servo", plugin.signal_config(
        c0=3.0, omega=2.5, harmonics=[(1, 0.5, -1.5), (4, 0.25, 0.0)]))
    plugin.add_actuator(spec, "servo", plugin.SIGNAL, "u", joint="s0x")
    model = plugin.compile_spec(spec)
    data = plugin.make_data(model)
    for t in (0.0, 0.3, 7.1):
        data.time = t
        mujoco.mj_forward(model, data)
        w = 2.5 * t
        expected = 3.0 + 0.5 * math.sin(w) - 1.5 * math.cos(w) + 0.25 * math.sin(4 * w)
        assert data.actuator_force[0] == pytest.approx(expected, rel=4 * EPS, abs=8 * EPS)


def hill_swimmer(params, forcing, eps, s0, mobility="oseen"):
    """The paper's two-muscle swimmer with mjswim.hill arms on fixed tendons x_{i+1} - x_i and
    the hydro plugin (the full drag explicit: no joint damping)."""
    lam = params.lambdas
    spec = sphere_spec([[0, 0, 0], [lam[0], 0, 0], [1, 0, 0]], params.alpha, joint="line",
                       timestep=1e-4)
    for i in range(2):
        tendon = spec.add_tendon(name=f"arm{i + 1}")
        tendon.wrap_joint(f"s{i + 1}x", 1.0)
        tendon.wrap_joint(f"s{i}x", -1.0)
        K, Js, Jp = params.K[i], params.Js[i], params.Jp[i]
        B = K / Js
        plugin.add_instance(spec, plugin.HILL, f"hill{i + 1}", plugin.hill_config(
            K=K, B=B, kp=Jp * B, s0=s0[i], c0=lam[i] - s0[i],
            sigma_harmonics=[(j, eps * a, eps * b) for j, a, b in forcing.arms[i]]))
        plugin.add_actuator(spec, f"hill{i + 1}", plugin.HILL, f"muscle{i + 1}",
                            tendon=f"arm{i + 1}")
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
        ["s0", "s1", "s2"], params.alpha, mobility))
    return plugin.compile_spec(spec)


def test_hill_muscle_force_and_rate_are_the_formulas_and_the_papers_model():
    params = Params(Js=(4.0, 3.0), Jp=(3.0, 2.5), K=(2.0, 1.5), alpha=0.1, lambda1=0.45)
    forcing = Forcing(arm1=((1, 1.0, 0.2),), arm2=((1, 0.25, -0.1), (2, 0.1, 0.0)))
    eps, s0 = 0.7, (0.2, 0.25)
    model = hill_swimmer(params, forcing, eps, s0)
    data = plugin.make_data(model)
    reduced = ReducedModel(params, forcing, eps, "oseen")
    rng = np.random.default_rng(11)
    for _ in range(20):
        t = float(rng.uniform(0, 20))
        Lam = np.array(params.lambdas) + rng.uniform(-0.08, 0.08, 2)
        tau = rng.uniform(-0.3, 0.3, 2)
        # overdamped sphere velocities v = M E tau (mobility relations): then L' = G tau
        v = hydro.mobility_matrix(*Lam, params.alpha, 1.0, "oseen") @ hydro.E @ tau
        x = np.array([0.0, Lam[0], Lam[0] + Lam[1]])
        c = Lam - np.array(s0) - tau / np.array(params.K)
        mujoco.mj_resetData(model, data)
        data.time, data.qpos[:], data.qvel[:], data.act[:] = t, x, v, c
        mujoco.mj_forward(model, data)
        assert plugin.first_error(model, data) is None
        sigma = reduced.sigma(t)
        L = data.actuator_length
        for i in range(2):
            K, B = params.K[i], params.K[i] / params.Js[i]
            kp, c0 = params.Jp[i] * B, params.lambdas[i] - s0[i]
            tension = K * (L[i] - c[i] - s0[i])
            assert tension == pytest.approx(tau[i], rel=1e-12, abs=1e-15)
            assert data.actuator_force[i] == pytest.approx(-tension, rel=4 * EPS, abs=4 * EPS)
            assert data.act_dot[i] == pytest.approx((tension - sigma[i] - kp * (c[i] - c0)) / B,
                                                    rel=1e-14, abs=1e-14)
        # a positive tension pulls the spheres of its arm together
        assert data.qfrc_actuator == pytest.approx([tau[0], tau[1] - tau[0], -tau[1]], abs=1e-14)
        # the plugin's rates are the reduced model's (Lambda', tau'), eqs. ODEsystem1-5
        dy = reduced.rhs(t, np.concatenate([Lam, tau]))
        dtau = np.array(params.K) * (data.actuator_velocity - data.act_dot)
        assert data.actuator_velocity == pytest.approx(dy[:2], rel=1e-11, abs=1e-13)
        assert dtau == pytest.approx(dy[2:], rel=1e-11, abs=1e-12)
    # mj_step advances the CE length by act_dot dt
    act, act_dot = data.act.copy(), data.act_dot.copy()
    mujoco.mj_step(model, data)
    assert np.array_equal(data.act, act + act_dot * model.opt.timestep)


def test_hill_muscle_checks_its_element_lengths():
    params = Params()
    model = hill_swimmer(params, Forcing(), 0.0, (0.2, 0.2))
    data = plugin.make_data(model)
    data.qpos[:] = [0.0, 0.5, 1.0]
    mujoco.mj_forward(model, data)  # act starts at 0: the CE has no length
    errs = plugin.errors(model, data)
    assert [(e.plugin, e.code, e.i) for e in errs] == [(plugin.HILL, 4, 0), (plugin.HILL, 4, 1)]
    assert "keyframe" in errs[0].message
    mujoco.mj_resetData(model, data)
    data.qpos[:] = [0.0, 0.5, 1.0]
    data.act[:] = [0.3, 0.6]  # arm 2 is 0.5 long: series spring -0.1
    mujoco.mj_forward(model, data)
    assert [(e.code, e.i, round(e.value, 12)) for e in plugin.errors(model, data)] == [(5, 1, -0.1)]
    assert data.actuator_force[1] == 0 and data.act_dot[1] == 0


# -- per-mjData state: threads, rollout, other models --------------------------------------------

def swimmer_3d():
    return plugin.compile_spec(swimmer_3d_spec())


def swimmer_3d_spec():
    """Three spheres on free joints, two Hill arms on spatial tendons between their centres, a
    signal on the second arm, RPY interaction with the isolated drag as implicit joint damping."""
    a = 0.1
    x = [[0, 0, 0], [0.5, 0.1, 0], [0.95, 0.3, 0.1]]
    spec = sphere_spec(x, a, joint="free", mass=0.05)
    spec.option.timestep = 1e-3
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    b0 = 6 * math.pi * a
    for j in spec.joints:
        j.damping = [b0, 0, 0]  # free joint: all six dofs, the spin is not driven
    lengths = []
    for i in range(2):
        tendon = spec.add_tendon(name=f"arm{i + 1}")
        tendon.wrap_site(f"c{i}")
        tendon.wrap_site(f"c{i + 1}")
        L = float(np.linalg.norm(np.subtract(x[i + 1], x[i])))
        lengths.append(L)
        plugin.add_instance(spec, plugin.HILL, f"hill{i + 1}", plugin.hill_config(
            K=2.0, B=0.5, kp=1.5, s0=0.4 * L, c0=0.6 * L,
            sigma_harmonics=[(1, 0.7 - 0.5 * i, 0.1)]))
        plugin.add_actuator(spec, f"hill{i + 1}", plugin.HILL, f"muscle{i + 1}",
                            tendon=f"arm{i + 1}")
    plugin.add_instance(spec, plugin.SIGNAL, "push", plugin.signal_config(
        c0=0.01, harmonics=[(2, 0.02, 0.0)]))
    plugin.add_actuator(spec, "push", plugin.SIGNAL, "push", tendon="arm2")
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
        ["s0", "s1", "s2"], a, "rpy", damping=b0))
    key = spec.add_key(name="rest")
    model = plugin.compile_spec(spec)
    key.qpos = model.qpos0
    key.act = [0.6 * L for L in lengths]
    return spec


def initial_states(model, count, rng):
    data = plugin.make_data(model)
    states = []
    for k in range(count):
        mujoco.mj_resetDataKeyframe(model, data, 0)
        data.qvel.reshape(3, 6)[:, :3] = rng.normal(scale=0.05, size=(3, 3))
        if k == count - 1:  # sphere 0 thrown at sphere 1: an overlap mid-run
            e = data.qpos[7:10] - data.qpos[0:3]
            data.qvel[:3] = 60 * e / np.linalg.norm(e)
        state = np.empty(mujoco.mj_stateSize(model, FULL))
        mujoco.mj_getState(model, data, state, FULL)
        states.append(state)
    return np.array(states)


def serial(model, state, nstep):
    data = plugin.make_data(model)
    mujoco.mj_setState(model, data, state, FULL)
    out = np.empty((nstep, len(state)))
    for k in range(nstep):
        mujoco.mj_step(model, data)
        mujoco.mj_getState(model, data, out[k], FULL)
    return out


def test_two_threads_step_bit_identically_to_serial_and_leave_other_models_alone():
    model = swimmer_3d()
    states = initial_states(model, 2, np.random.default_rng(3))
    reference = [serial(model, s, 1500)[-1] for s in states]
    # a model without the plugins, stepped in this thread meanwhile
    plain = sphere_spec([[0, 0, 0], [0.3, 0, 0]], 0.1, damping=1.0).compile()
    plain_data = mujoco.MjData(plain)
    plain_data.qvel[:] = 0.2
    plain_ref = mujoco.MjData(plain)
    plain_ref.qvel[:] = 0.2
    mujoco.mj_step(plain, plain_ref, nstep=3000)

    datas = [plugin.make_data(model) for _ in states]
    for d, s in zip(datas, states):
        mujoco.mj_setState(model, d, s, FULL)
    threads = [threading.Thread(target=mujoco.mj_step, args=(model, d), kwargs={"nstep": 1500})
               for d in datas]
    for th in threads:
        th.start()
    mujoco.mj_step(plain, plain_data, nstep=3000)
    for th in threads:
        th.join()
    for d, ref in zip(datas, reference):
        got = np.empty_like(ref)
        mujoco.mj_getState(model, d, got, FULL)
        assert np.array_equal(got, ref)
    assert np.array_equal(plain_data.qpos, plain_ref.qpos)
    assert np.array_equal(plain_data.qfrc_passive, plain_data.qfrc_damper)  # no hydro force


def test_rollout_with_two_threads_matches_serial_stepping_to_the_last_bit():
    model = swimmer_3d()
    states = initial_states(model, 5, np.random.default_rng(4))
    nstep = 400
    datas = [plugin.make_data(model) for _ in range(2)]
    rolled, _ = mujoco.rollout.rollout(model, datas, states, nstep=nstep)
    S = mujoco.mjtState
    adr = mujoco.mj_stateSize(model, S.mjSTATE_TIME | S.mjSTATE_QPOS | S.mjSTATE_QVEL
                              | S.mjSTATE_ACT | S.mjSTATE_HISTORY)  # the plugin state follows
    hydro_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, "hydro")
    code = rolled[:, :, adr + model.plugin_stateadr[hydro_id]]
    assert np.all(code[:-1] == 0) and code[-1, -1] == 2  # the last run ends in an overlap
    for k, s in enumerate(states):
        assert np.array_equal(rolled[k], serial(model, s, nstep), equal_nan=True)


# -- build and load ------------------------------------------------------------------------------

def run_python(code, env=None, cwd=None):
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, env=full_env, cwd=cwd, timeout=300)


def test_a_fresh_process_loads_a_model_that_declares_the_plugins(tmp_path):
    # MuJoCo alone does not know the plugins; load_if_built (what a mujoco.plugins entry point
    # would run at `import mujoco`) registers a library only if the cache holds it, never
    # compiling; after registration the MJCF loads and steps.
    xml = tmp_path / "swimmer.xml"
    spec = swimmer_3d_spec()
    plugin.compile_spec(spec)
    xml.write_text(spec.to_xml())
    empty, built = tmp_path / "empty", tmp_path / "built"
    empty.mkdir()
    built.mkdir()
    library = built / plugin.library_path().name  # this process's build, as a cache holds it
    library.write_bytes(plugin.library_path().read_bytes())
    proc = run_python(f"""
        import os
        import mujoco
        try:
            mujoco.MjModel.from_xml_path({str(xml)!r})
        except ValueError as err:
            print("before load:", err)
        from mjswim.engine import plugin
        print("empty cache:", plugin.load_if_built(), os.listdir({str(empty)!r}))
        os.environ["MJSWIM_CACHE"] = {str(built)!r}
        print("built cache:", plugin.load_if_built(), plugin.load() == plugin.load_if_built())
        m = mujoco.MjModel.from_xml_path({str(xml)!r})
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        mujoco.mj_step(m, d, nstep=100)
        print("after load:", m.nplugin, d.time, plugin.first_error(m, d))
        """, env={"MJSWIM_CACHE": str(empty)}, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "before load:" in out and "mjswim" in out.split("empty cache")[0]
    assert "empty cache: None []" in out and f"built cache: {library} True" in out
    assert "after load: 4 0.1" in out and out.strip().endswith("None")


def test_failed_builds_say_why_in_one_line(tmp_path):
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\nif [ \"$1\" = --version ]; then echo fakecc 1.0; exit 0; fi\n"
                    "echo 'mjswim_plugin.c:1:1: error: deliberate failure' >&2\nexit 1\n")
    fake.chmod(0o755)
    proc = run_python(f"""
        import os, shutil
        from pathlib import Path
        from mjswim.engine import library, plugin
        from mjswim.errors import PluginUnavailable
        for cc in ("/nonexistent/cc", {str(fake)!r}):
            os.environ["CC"] = cc
            try:
                plugin.load()
            except PluginUnavailable as err:
                print("unavailable:", err)
            print("available:", plugin.available())
        # headers of another MuJoCo version: the library refuses to register, load says why
        del os.environ["CC"]
        inc = Path({str(tmp_path)!r}) / "include"
        shutil.copytree(plugin.include_dir(), inc)
        h = inc / "mujoco" / "mujoco.h"
        h.write_text(h.read_text().replace("#define mjVERSION_HEADER",
                                           "#define mjVERSION_HEADER 3999999 //"))
        library.include_dir = lambda: inc
        try:
            plugin.load()
        except PluginUnavailable as err:
            print("unavailable:", err)
        """, env={"MJSWIM_CACHE": str(tmp_path / "cache")}, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("unavailable:")]
    assert len(lines) == 3, proc.stdout
    assert "$CC='/nonexistent/cc' is not an executable C compiler" in lines[0]
    assert "compiling mjswim_plugin.c" in lines[1] and "error: deliberate failure" in lines[1]
    assert "MuJoCo headers 3999999" in lines[2] and str(mujoco.mj_version()) in lines[2]
    assert proc.stdout.count("available: False") == 2


def test_concurrent_builds_leave_one_complete_library(tmp_path, monkeypatch):
    # A stand-in compiler that takes its time writing its output: two builds at once each
    # write into their own directory and rename into place, so the cache never holds a
    # partial library and no temporary files are left.
    fake = tmp_path / "slowcc"
    fake.write_text("#!/bin/sh\nif [ \"$1\" = --version ]; then echo slowcc 1.0; exit 0; fi\n"
                    "while [ \"$1\" != -o ]; do shift; done\n"
                    "printf part > \"$2\"; sleep 0.3; printf ial-library >> \"$2\"\n")
    fake.chmod(0o755)
    cache = tmp_path / "cache"
    monkeypatch.setenv("MJSWIM_CACHE", str(cache))
    monkeypatch.setenv("CC", str(fake))
    paths = []
    threads = [threading.Thread(target=lambda: paths.append(plugin.build())) for _ in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(paths) == 2 and paths[0] == paths[1]
    assert [p.name for p in cache.iterdir()] == [paths[0].name]
    assert paths[0].read_text() == "partial-library"
    assert plugin.build() == paths[0]  # cached: no rebuild


def test_benchmark_script_reports_its_ratios_as_json():
    # a smoke test: the numbers are measured, not asserted (compare/bench_plugin.py has the
    # goals); each is a finite positive number under the keys the script documents
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    proc = subprocess.run([sys.executable, os.path.join(root, "compare", "bench_plugin.py"),
                           "--quick", "--json"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    order = ["3", "10", "30", "60", "100", "200", "200-chain",
             *(f"{m}-{n}" for m in ("oseen", "rpy-wall", "oseen-wall") for n in (3, 10, 30, 60, 200))]
    names = set(order)

    def spheres(name):  # "200-chain", "oseen-wall-30", "60"
        return int(name.split("-")[0] if name[0].isdigit() else name.rsplit("-", 1)[1])

    cg = {name for name in names if spheres(name) >= plugin.CG_MIN_SPHERES}
    assert set(result["ratios"]) == set(result["ms_per_step"]) == names
    assert set(result["exact_ratios"]) == set(result["exact_ms_per_step"]) == cg
    assert [r["name"] for r in result["rows"]] == order
    assert {r["name"] for r in result["rows"] if r["solver"] == "cg"} == cg
    assert set(result["exponents"]) == {"rpy", "oseen", "rpy-wall", "oseen-wall"}
    numbers = [*result["ratios"].values(), *result["exact_ratios"].values(),
               *result["exact_ms_per_step"].values(), *result["exponents"].values(),
               result["exponent"], result["exact_exponent"], result["max_force_difference"]]
    assert all(isinstance(x, float) and math.isfinite(x) and x > 0 for x in numbers), numbers
    # a share is the difference of two measured times: at N = 3 (a microsecond, the noise of a
    # loaded machine's quick run) it may come out at or below zero
    shares = result["ms_per_step"]
    assert all(isinstance(x, float) and math.isfinite(x) for x in shares.values()), shares
    assert all(shares[name] > 0 for name in cg), shares
    assert result["goals"] == {"3": 0.95, "10": 0.5}
    assert result["ms_goals"] == {"200": 2.0, "oseen-200": 2.0, "200-chain": 2.0}
    assert set(result["met"]) == {"3", "10", "200 ms", "oseen-200 ms", "200-chain ms"}


def test_importing_the_plugin_module_first_warns_of_nothing():
    # mujoco's import runs its plugin entry points, mjswim's among them; importing
    # mjswim.engine.plugin before mujoco once made that entry point find the module half made.
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", "from mjswim.engine import plugin"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "Failed to load mujoco plugin entry point" not in r.stderr, r.stderr

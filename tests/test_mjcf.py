"""The MJCF files: they compile as shipped, name every element, have a camera and visible arms,
take their parameters through MjSpec, and give identical runs twice."""

import math
from importlib import resources

import mujoco
import numpy as np
import pytest

from mjswim import multibody, native, simulate
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2

FILES = multibody.mjcf_names()


def test_every_variant_has_a_file_in_the_package():
    shipped = {p.name for p in resources.files("mjswim.mjcf").iterdir() if p.name.endswith(".xml")}
    assert set(FILES) <= shipped


@pytest.mark.parametrize("name", FILES)
def test_mjcf_compiles_as_shipped_with_named_elements_and_camera(name):
    # As MuJoCo's own tools would open it: straight from the XML, no MjSpec edits.
    xml = resources.files("mjswim.mjcf").joinpath(name).read_text()
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.ncam >= 1
    for obj, count in ((mujoco.mjtObj.mjOBJ_BODY, model.nbody), (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
                       (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom), (mujoco.mjtObj.mjOBJ_SITE, model.nsite),
                       (mujoco.mjtObj.mjOBJ_TENDON, model.ntendon), (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
                       (mujoco.mjtObj.mjOBJ_CAMERA, model.ncam), (mujoco.mjtObj.mjOBJ_NUMERIC, model.nnumeric)):
        start = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # the world body has no name
        for i in range(start, count):
            assert mujoco.mj_id2name(model, obj, i), f"{name}: unnamed {obj} {i}"
    # Three spheres on slide joints along x; arms drawn by spatial tendons with a width.
    for i in (1, 2, 3):
        j = model.joint(f"x{i}")
        assert j.type[0] == mujoco.mjtJoint.mjJNT_SLIDE and np.allclose(j.axis, [1, 0, 0])
        assert model.geom(f"sphere{i}").type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
    spatial = [i for i in range(model.ntendon) if model.tendon_num[i] >= 2 and model.wrap_type[model.tendon_adr[i]] == mujoco.mjtWrap.mjWRAP_SITE]
    assert spatial and all(model.tendon_width[i] > 0 for i in spatial)
    assert all(np.all(model.tendon_stiffness[i] == 0) and np.all(model.tendon_damping[i] == 0) for i in spatial)
    mujoco.mj_step(model, mujoco.MjData(model), nstep=10)


def test_mjspec_applies_the_parameters_of_table1():
    p = table1()
    St, dt = 2e-3, 2 * math.pi / 1000
    sw = multibody.build(p, table_forcing(p.variant), 0.7, stokes_number=St, timestep=dt,
                         implicit_drag=1.25)
    m = sw.model
    drag = 6 * math.pi * p.alpha
    B = p.K[0] / p.Js[0]
    assert m.opt.timestep == dt and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for i in (1, 2, 3):
        assert m.dof_damping[m.joint(f"x{i}").dofadr[0]] == pytest.approx(1.25 * drag)
        assert m.body(f"sphere{i}").mass[0] == pytest.approx(St * drag)
        assert m.geom(f"sphere{i}").size[0] == pytest.approx(p.alpha)
    for i in (1, 2):
        ce = m.joint(f"ce{i}")
        assert m.dof_damping[ce.dofadr[0]] == pytest.approx(B)
        assert m.jnt_stiffness[ce.id] == pytest.approx(p.Jp[0] * B)
        assert ce.qpos_spring[0] == pytest.approx(0.6 * 0.5)
        assert m.body(f"node{i}").mass[0] == pytest.approx(St * B)
        t = m.tendon(f"series{i}").id
        assert m.tendon_stiffness[t] == pytest.approx(p.K[0])
        assert m.tendon_lengthspring[t][0] == pytest.approx(0.4 * 0.5)
    # The model carries its own force-law description for the native callback.
    h = m.numeric("mjswim_hydro").data
    assert h[0] == 1 and h[1] == p.alpha and h[3] == multibody.MOBILITY_CODES["oseen"]
    assert h[4] == pytest.approx(1.25 * drag)  # the part the native force must not add again


def test_muscle_spring_uses_H_on_arm1():
    p = table2()
    sw = multibody.build(p, table_forcing(p.variant), 0.7)
    t = sw.model.tendon("spring1").id
    assert sw.model.tendon_stiffness[t] == pytest.approx(p.H)
    assert sw.model.tendon_lengthspring[t][0] == pytest.approx(p.lambda1)
    assert sw.ce_qpos[0] is None and sw.ce_qpos[1] is not None


@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring", "prescribed"])
def test_two_runs_are_identical(variant):
    if variant == "prescribed":
        sw = multibody.build(multibody.Stroke(), stokes_number=5e-3, timestep=2 * math.pi / 500)
        orbit = None
    else:
        from mjswim.reduced import periodic_orbit
        p = table1() if variant == "two-muscle" else table2()
        f = table_forcing(variant)
        orbit = periodic_orbit(p, f, 0.7)
        sw = multibody.build(p, f, 0.7, stokes_number=5e-3, timestep=2 * math.pi / 500)
    a = simulate.run(sw, 2, orbit=orbit)
    b = simulate.run(sw, 2, orbit=orbit)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.tau, b.tau) and a.delta_x == b.delta_x


@pytest.mark.skipif(not native.available(), reason="no C compiler")
def test_callbacks_leave_other_models_alone_and_are_restored():
    xml = """<mujoco><worldbody><body><joint type="slide" damping="1"/><geom size=".1"/>
             </body></worldbody><actuator><motor joint="0" name="m"/></actuator></mujoco>"""
    xml = xml.replace('joint="0"', 'joint="j"').replace('<joint type', '<joint name="j" type')
    m = mujoco.MjModel.from_xml_string(xml)
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    d1.qvel[0] = d2.qvel[0] = 1.0
    d1.ctrl[0] = d2.ctrl[0] = 0.3
    mujoco.mj_step(m, d1, nstep=50)
    before = (mujoco.get_mjcb_passive(), mujoco.get_mjcb_control())
    with native.callbacks():
        mujoco.mj_step(m, d2, nstep=50)
    assert (mujoco.get_mjcb_passive(), mujoco.get_mjcb_control()) == before
    assert np.array_equal(d1.qpos, d2.qpos) and np.array_equal(d1.qvel, d2.qvel)

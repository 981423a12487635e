"""The MJCF files and the one builder: the frame every model starts from, the shipped files are
to the letter what the builder writes for the paper's swimmers, they compile and name every
element, the builder applies the parameters through MjSpec, and two runs are identical."""

import math
from importlib import resources

import mujoco
import numpy as np
import pytest

from mjswim import cases, presets, simulate
from mjswim.engine import builder, plugin
from mjswim.forcing import table_forcing
from mjswim.models.orbit import rest_length_split
from mjswim.params import table1, table2
from mjswim.swimmers import load_swimmer

needs_plugin = pytest.mark.skipif(not plugin.available(), reason="no C compiler")
SHIPPED = tuple(presets.FILES)


def _text(name):
    return resources.files("mjswim.mjcf").joinpath(name).read_text()


def test_the_frame_and_every_shipped_file_are_in_the_package():
    shipped = {p.name for p in resources.files("mjswim.mjcf").iterdir() if p.name.endswith(".xml")}
    assert {"beads.xml", *SHIPPED} == shipped


@needs_plugin
@pytest.mark.parametrize("name", SHIPPED)
def test_each_shipped_file_is_the_model_the_package_runs(name):
    """The file is, to the letter, what the builder writes for its swimmer now (the first run of
    mjswim simulate at the default settings, keyframe 'start' the orbit's start): a change of the
    builder or of a default that is not written into mjcf/ fails here (python
    compare/make_mjcf.py rewrites them)."""
    assert _text(name) == presets.xml(name)


@needs_plugin
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_file_compiles_as_shipped_with_named_elements_and_camera(name):
    # As MuJoCo's own tools would open it: straight from the XML, once the plugin library is
    # registered.
    plugin.load()
    model = mujoco.MjModel.from_xml_string(_text(name))
    case = presets.case(name)
    assert model.nplugin == 1 + len(case.spec.arms) - (name == "muscle_spring.xml")
    assert model.ncam >= 1 and model.nkey == 1
    for obj, count in ((mujoco.mjtObj.mjOBJ_BODY, model.nbody), (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
                       (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom), (mujoco.mjtObj.mjOBJ_SITE, model.nsite),
                       (mujoco.mjtObj.mjOBJ_TENDON, model.ntendon), (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
                       (mujoco.mjtObj.mjOBJ_CAMERA, model.ncam), (mujoco.mjtObj.mjOBJ_PLUGIN, model.nplugin)):
        start = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # the world body has no name
        for i in range(start, count):
            assert mujoco.mj_id2name(model, obj, i), f"{name}: unnamed {obj} {i}"
    # Three spheres on slide joints along x (the line layout); arms drawn by spatial tendons.
    for i in range(3):
        j = model.joint(f"sphere{i}_x")
        assert j.type[0] == mujoco.mjtJoint.mjJNT_SLIDE and np.allclose(j.axis, [1, 0, 0])
        assert model.geom(f"sphere{i}").type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
    spatial = [i for i in range(model.ntendon) if model.tendon_num[i] >= 2
               and model.wrap_type[model.tendon_adr[i]] == mujoco.mjtWrap.mjWRAP_SITE]
    assert spatial and all(model.tendon_width[i] > 0 for i in spatial)
    assert all(np.all(model.tendon_stiffness[i] == 0) and np.all(model.tendon_damping[i] == 0)
               for i in spatial)
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_step(model, d, nstep=10)
    assert not d.plugin_state.any()


def plugin_config(model, instance: str) -> dict:
    """The config attributes of a plugin instance of a compiled model (key -> string)."""
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, instance)
    names = plugin.ATTRIBUTES[plugin.instance_plugin(model, k)]
    raw = bytes(model.plugin_attr[model.plugin_attradr[k]:]).split(b"\0")
    return {n: v.decode() for n, v in zip(names, raw)}


def test_mjspec_applies_the_parameters_of_table1():
    p = table1()
    case = cases.paper_case(p, table_forcing(p.variant), 0.7)
    St, dt = 2e-3, 2 * math.pi / 1000
    sw = builder.build(case.spec, 0.7, stokes_number=St, timestep=dt, implicit_drag=1.25)
    m = sw.model
    drag = 6 * math.pi * p.alpha
    B = p.K[0] / p.Js[0]
    assert sw.layout == "line" and sw.axis == 0
    assert m.opt.timestep == dt and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for i in range(3):
        assert m.dof_damping[m.joint(f"sphere{i}_x").dofadr[0]] == pytest.approx(1.25 * drag)
        assert m.body(f"sphere{i}").mass[0] == pytest.approx(St * drag)
        assert m.geom(f"sphere{i}").size[0] == pytest.approx(p.alpha)
    for k in range(2):
        ce = m.joint(f"ce{k}")
        assert m.dof_damping[ce.dofadr[0]] == pytest.approx(B)
        assert m.jnt_stiffness[ce.id] == pytest.approx(p.Jp[0] * B)
        assert ce.qpos_spring[0] == pytest.approx(0.6 * 0.5)
        assert m.body(f"node{k}").mass[0] == pytest.approx(St * B)
        t = m.tendon(f"series{k}").id
        assert m.tendon_stiffness[t] == pytest.approx(p.K[0])
        assert m.tendon_lengthspring[t][0] == pytest.approx(0.4 * 0.5)
    # The drives: sigma_i = eps sigma~_i on each muscle, from the same Fourier series.
    t = np.linspace(0.0, 7.0, 11)
    for sig, i in zip(sw.signals, (0, 1)):
        np.testing.assert_allclose(sig.value(t), 0.7 * table_forcing(p.variant).sigma_tilde(t)[i],
                                   rtol=1e-15, atol=1e-15)
    if sw.force_path == "plugin":
        # The model carries its own force-law description for the engine plugin.
        config = plugin_config(m, builder.HYDRO_INSTANCE)
        assert float(config["radius"].split()[0]) == p.alpha and config["mobility"] == "oseen"
        assert float(config["damping"].split()[0]) == pytest.approx(1.25 * drag)  # not added twice
        assert config["nodes"].split() == ["ce0", "sphere0", "sphere1", "ce1", "sphere1", "sphere2"]


def test_muscle_spring_uses_H_on_arm0():
    p = table2()
    sw = builder.build(cases.paper_case(p, table_forcing(p.variant), 0.7).spec, 0.7)
    t = sw.model.tendon("arm0").id
    assert sw.model.tendon_stiffness[t] == pytest.approx(p.H)
    assert sw.model.tendon_lengthspring[t][0] == pytest.approx(p.lambda1)
    assert [m.arm for m in sw.muscles] == [1] and sw.muscles[0].ce_qpos is not None


def test_a_swimmer_off_a_coordinate_line_gets_three_joints_per_sphere_and_hill_muscles():
    spec = load_swimmer("table1").moved(np.array([[0.6, -0.8, 0.0], [0.8, 0.6, 0.0], [0, 0, 1.0]]))
    sw = builder.build(spec, 0.7)
    assert sw.layout == "space" and sw.model.njnt == 9
    assert all(m.ce_act is not None for m in sw.muscles)


@pytest.mark.parametrize("name", ["table1", "table2", "najafi-golestanian"])
def test_two_runs_are_identical(name):
    spec = load_swimmer(name)
    eps = 0.7 if spec.muscles else None
    orbit = cases.file_case(spec, eps).reference_orbit()
    sw = builder.build(spec, eps, stokes_number=5e-3, timestep=2 * math.pi / 500,
                       ce_fraction=rest_length_split(spec, orbit) if spec.muscles else None)
    a = simulate.run(sw, 2, orbit)
    b = simulate.run(sw, 2, orbit)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.tensions, b.tensions)
    assert np.array_equal(a.displacement, b.displacement)


@needs_plugin
def test_a_fresh_process_opens_every_shipped_model_with_its_plugins(tmp_path):
    # The README's steps for MuJoCo's own tools: once mjswim has built its plugin library (any
    # MuJoCo command does; plugin.load() here), `import mujoco` registers it through the
    # mujoco.plugins entry point, so a plain MuJoCo script (or python -m mujoco.viewer) opens
    # the files as shipped and steps them with their hydrodynamics.
    import subprocess
    import sys

    plugin.load()
    paths = [str(resources.files("mjswim.mjcf").joinpath(name)) for name in SHIPPED]
    code = ("import sys, mujoco\n"
            "for path in sys.argv[1:]:\n"
            "    m = mujoco.MjModel.from_xml_path(path)\n"
            "    d = mujoco.MjData(m)\n"
            "    mujoco.mj_resetDataKeyframe(m, d, 0)\n"
            "    mujoco.mj_step(m, d, nstep=200)\n"
            "    assert m.nplugin >= 2 and not d.plugin_state.any(), path\n"
            "    print(m.nplugin)\n")
    r = subprocess.run([sys.executable, "-c", code, *paths], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(1 + len(presets.case(n).spec.arms) - (n == "muscle_spring.xml"))
                                for n in SHIPPED]

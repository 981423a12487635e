"""The MJCF files: they compile as shipped (with their engine plugins, and stripped of them for
the Python force path), name every element, have a camera and visible arms, take their
parameters through MjSpec, and give identical runs twice."""

import math
from importlib import resources

import mujoco
import numpy as np
import pytest

from mjswim.engine import multibody, plugin
from mjswim import simulate
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2

FILES = multibody.mjcf_names()


def test_every_variant_has_a_file_in_the_package():
    shipped = {p.name for p in resources.files("mjswim.mjcf").iterdir() if p.name.endswith(".xml")}
    assert set(FILES) <= shipped


@pytest.mark.parametrize("with_plugins", [True, False])
@pytest.mark.parametrize("name", FILES)
def test_mjcf_compiles_as_shipped_with_named_elements_and_camera(name, with_plugins):
    # As MuJoCo's own tools would open it: straight from the XML, no MjSpec edits (once the
    # plugin library is registered), or stripped of the plugins for the Python force path.
    xml = resources.files("mjswim.mjcf").joinpath(name).read_text()
    if with_plugins:
        if not plugin.available():
            pytest.skip("no C compiler")
        plugin.load()
    else:
        xml = multibody.strip_plugins(xml)
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.nplugin == (0 if not with_plugins else (3 if "prescribed" in name or "two" in name else 2))
    assert model.ncam >= 1
    for obj, count in ((mujoco.mjtObj.mjOBJ_BODY, model.nbody), (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
                       (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom), (mujoco.mjtObj.mjOBJ_SITE, model.nsite),
                       (mujoco.mjtObj.mjOBJ_TENDON, model.ntendon), (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
                       (mujoco.mjtObj.mjOBJ_CAMERA, model.ncam), (mujoco.mjtObj.mjOBJ_PLUGIN, model.nplugin)):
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
    # The drives: sigma_i = eps sigma~_i on each muscle, from the same Fourier series.
    t = np.linspace(0.0, 7.0, 11)
    for sig, i in zip(sw.signals, (0, 1)):
        np.testing.assert_allclose(sig.value(t), 0.7 * table_forcing(p.variant).sigma_tilde(t)[i],
                                   rtol=1e-15, atol=1e-15)
    if sw.force_path == "plugin":
        # The model carries its own force-law description for the engine plugin.
        config = plugin_config(m, multibody.HYDRO_INSTANCE)
        assert float(config["radius"]) == p.alpha and config["mobility"] == "oseen"
        assert float(config["damping"]) == pytest.approx(1.25 * drag)  # not to be added again
        assert config["nodes"].split() == ["ce1", "sphere1", "sphere2", "ce2", "sphere2", "sphere3"]


def plugin_config(model, instance: str) -> dict:
    """The config attributes of a plugin instance of a compiled model (key -> string)."""
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, instance)
    names = plugin.ATTRIBUTES[plugin.instance_plugin(model, k)]
    raw = bytes(model.plugin_attr[model.plugin_attradr[k]:]).split(b"\0")
    return {n: v.decode() for n, v in zip(names, raw)}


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
        from mjswim.models.reduced import periodic_orbit
        p = table1() if variant == "two-muscle" else table2()
        f = table_forcing(variant)
        orbit = periodic_orbit(p, f, 0.7)
        sw = multibody.build(p, f, 0.7, stokes_number=5e-3, timestep=2 * math.pi / 500)
    a = simulate.run(sw, 2, orbit=orbit)
    b = simulate.run(sw, 2, orbit=orbit)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.tau, b.tau) and a.delta_x == b.delta_x




@pytest.mark.skipif(not plugin.available(), reason="no C compiler")
def test_a_fresh_process_opens_every_shipped_model_with_its_plugins(tmp_path):
    # The README's steps for MuJoCo's own tools: once mjswim has built its plugin library (any
    # MuJoCo command does; plugin.load() here), `import mujoco` registers it through the
    # mujoco.plugins entry point, so a plain MuJoCo script (or python -m mujoco.viewer) opens
    # the files as shipped and steps them with their hydrodynamics.
    import subprocess
    import sys

    plugin.load()
    paths = [str(resources.files("mjswim.mjcf").joinpath(name)) for name in FILES]
    code = ("import sys, mujoco\n"
            "for path in sys.argv[1:]:\n"
            "    m = mujoco.MjModel.from_xml_path(path)\n"
            "    d = mujoco.MjData(m)\n"
            "    mujoco.mj_step(m, d, nstep=200)\n"
            "    assert m.nplugin >= 2 and not d.plugin_state.any(), path\n"
            "    print(m.nplugin)\n")
    r = subprocess.run([sys.executable, "-c", code, *paths], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["3", "2", "3"]

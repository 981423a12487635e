"""The C stepping loop (``mjswim_run`` in mjswim/engine/native/run.c, :func:`plugin.run_chunks`)
against the Python loop it replaces (:func:`mjswim.engine.runner.run` with a Recorder, and
``mj_step`` chunk by chunk): the same states to the last bit, the same stop where a check fails,
and threads that run at once and give the serial bits."""

import math
import threading
import time

import mujoco
import numpy as np
import pytest

from mjswim import presets, simulate
from mjswim.engine import builder, plugin, runner
from mjswim.engine.swimmer import start_state
from mjswim.errors import ParameterError, PluginUnavailable
from mjswim.swimmers import load_swimmer



def _compiler():
    try:
        return plugin.compiler()
    except PluginUnavailable:
        return None


# skipped without a C compiler only: with one, a library that does not build is a failure
# (tests/test_plugin.py says why)
pytestmark = pytest.mark.skipif(_compiler() is None,
                                reason=f"plugins unavailable: {plugin.unavailable_reason()}")

FULL = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)


def python_loop(model, data, chunks, spec):
    """The reference: ``mj_step(nstep=c)`` per chunk and ``mj_getState`` after each."""
    rows = [np.empty(mujoco.mj_stateSize(model, spec)) for _ in range(len(chunks) + 1)]
    sensors = [data.sensordata.copy()]
    mujoco.mj_getState(model, data, rows[0], spec)
    for k, c in enumerate(chunks):
        mujoco.mj_step(model, data, nstep=c)
        mujoco.mj_getState(model, data, rows[k + 1], spec)
        sensors.append(data.sensordata.copy())
    return np.array(rows), np.array(sensors)


def copy_data(model, data):
    other = plugin.make_data(model)
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_setState(model, other, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    return other


@pytest.fixture(scope="module")
def shipped():
    """The swimmers of mjcf/*.xml on the plugin route, each started as its runs start."""
    out = []
    for name in presets.FILES:
        case = presets.case(name)
        sw, orbit, _ = simulate.swimmer_model(case.spec, case.eps, orbit=case.reference_orbit(),
                                              force_path="plugin", timestep=2 * math.pi / 400)
        out.append((sw, orbit))
    return out


def test_the_c_loop_gives_the_runners_states_to_the_last_bit_on_the_shipped_models(shipped):
    assert len(shipped) == len(presets.FILES)
    for sw, orbit in shipped:
        m = sw.model
        chunks = runner.chunks(sw.steps_per_period, 40, 3)
        python = plugin.make_data(m)
        start_state(sw, python, orbit)
        native = copy_data(m, python)
        rec = runner.Recorder()
        list(runner.samples(sw, python, chunks, [rec]))      # the Python loop itself
        states, sensors, completed = plugin.run_chunks(m, native, chunks, runner.RUN_SPEC,
                                                       sw.error_states)
        assert completed == len(chunks) and states.shape == (len(chunks) + 1, rec._state.shape[1])
        assert np.array_equal(states, rec._state), sw.swimmer.name
        assert sensors.shape == (len(chunks) + 1, m.nsensordata)
        # the full physics state (plugin state included) of both ends too
        for d in (python, native):
            assert plugin.first_error(m, d) is None
        a, b = (np.empty(mujoco.mj_stateSize(m, FULL)) for _ in range(2))
        mujoco.mj_getState(m, python, a, FULL)
        mujoco.mj_getState(m, native, b, FULL)
        assert np.array_equal(a, b)


def test_the_c_loop_gives_the_python_loops_states_on_a_bead_model_with_sensors():
    sw = builder.build(load_swimmer("tetrahedron").with_mobility("rpy"), None, force_path="plugin")
    # the same swimmer with sensors: recorded rows of sensordata as well
    mspec = sw.spec.copy()
    mspec.add_sensor(name="x0", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                     objtype=mujoco.mjtObj.mjOBJ_BODY, objname=mspec.bodies[1].name)
    mspec.add_sensor(name="v", type=mujoco.mjtSensor.mjSENS_JOINTVEL,
                     objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=mspec.joints[0].name)
    for model in (sw.model, plugin.compile_spec(mspec)):
        python = plugin.make_data(model)
        python.qvel[:] = 1e-2 * np.sin(np.arange(model.nv))  # from rest, stirred
        native = copy_data(model, python)
        for d in (python, native):
            mujoco.mj_forward(model, d)  # the sensors of the start
        chunks = [7, 10, 0, 13] * 25
        ref, ref_sensors = python_loop(model, python, chunks, FULL)
        states, sensors, completed = plugin.run_chunks(model, native, chunks, FULL)
        assert completed == len(chunks)
        assert np.array_equal(states, ref) and np.array_equal(sensors, ref_sensors)
    assert model.nsensordata == 4 and np.ptp(sensors[:, 0]) > 0


def two_spheres(speed):
    """Two spheres of radius 0.1 on one slide joint each along x, 0.5 apart, sphere 0 thrown at
    sphere 1 (an overlap within a few hundred steps of 1e-3 at speed 2), Oseen."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.gravity = [0, 0, 0]
    for i, x in enumerate((0.0, 0.5)):
        body = spec.worldbody.add_body(name=f"s{i}", pos=[x, 0, 0])
        body.add_joint(name=f"x{i}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        body.add_geom(size=[0.1, 0, 0], mass=1.0)
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(["s0", "s1"], 0.1,
                                                                         "oseen"))
    model = plugin.compile_spec(spec)
    data = plugin.make_data(model)
    data.qvel[0] = speed
    return model, data


def test_the_c_loop_stops_at_the_chunk_where_an_error_is_recorded_with_the_record_intact():
    model, python = two_spheres(2.0)
    native = copy_data(model, python)
    chunks = [10] * 100
    # the Python loop chunk by chunk, stopping where the runner's Checks would raise
    states = [np.empty(mujoco.mj_stateSize(model, FULL))]
    mujoco.mj_getState(model, python, states[0], FULL)
    stop = None
    for k, c in enumerate(chunks):
        mujoco.mj_step(model, python, nstep=c)
        states.append(np.empty_like(states[0]))
        mujoco.mj_getState(model, python, states[-1], FULL)
        if plugin.first_error(model, python) is not None:
            stop = k
            break
    assert stop is not None and 0 < stop < len(chunks) - 1
    got, _, completed = plugin.run_chunks(model, native, chunks, FULL)
    assert completed == stop
    assert np.array_equal(got, np.array(states[:stop + 1]))
    err = plugin.first_error(model, native)
    assert err == plugin.first_error(model, python) and err.code == plugin.code("OVERLAP")
    assert np.array_equal(native.qpos, python.qpos) and native.time == python.time
    # a start that already holds an error takes no step
    again, _, completed = plugin.run_chunks(model, native, chunks, FULL)
    assert completed == 0 and len(again) == 1 and native.time == python.time
    # the records it watches are the caller's: with none, the run goes on to its end
    mujoco.mj_resetData(model, native)
    native.qvel[0] = 2.0
    _, _, completed = plugin.run_chunks(model, native, [10] * 5, FULL, error_adr=[])
    assert completed == 5


def test_the_c_loop_stops_on_mujocos_bad_state_warnings_and_a_time_that_is_not_finite(
        monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo's default warning handler writes MUJOCO_LOG.TXT here
    # a spring too stiff for its time step (omega dt = 2.2): the state grows by 2.4 a step until
    # MuJoCo counts a bad qacc (and resets the data, as it does); no plugin involved
    xml = """<mujoco><option timestep="0.1"/><worldbody><body><joint name="j" type="slide"
             stiffness="484"/><geom size=".1" mass="1"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    python, native = mujoco.MjData(model), mujoco.MjData(model)
    for d in (python, native):
        d.qpos[0] = 0.1
    bad = [mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
           mujoco.mjtWarning.mjWARN_BADQACC]
    stop = None
    for k in range(200):
        mujoco.mj_step(model, python, nstep=3)
        if any(python.warning[w].number for w in bad):
            stop = k
            break
    assert stop is not None and stop > 0
    _, _, completed = plugin.run_chunks(model, native, [3] * 200)
    assert completed == stop and native.time == python.time
    # counted since the start: a warning left from before does not stop a new run
    _, _, completed = plugin.run_chunks(model, native, [1] * 3)
    assert completed == 3
    native.time = math.inf
    _, _, completed = plugin.run_chunks(model, native, [1] * 3)
    assert completed == 0


def cloud(n=24, seed=5):
    """n spheres of radius 0.05 on free joints in a cube, RPY: the general 3D step."""
    rng = np.random.default_rng(seed)
    x = []
    while len(x) < n:
        p = rng.uniform(0, 0.3 * n ** (1 / 3), 3)
        if all(np.linalg.norm(p - q) > 3 * 0.05 for q in x):
            x.append(p)
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.gravity = [0, 0, 0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for i, p in enumerate(x):
        body = spec.worldbody.add_body(name=f"s{i}", pos=list(map(float, p)))
        body.add_freejoint(name=f"s{i}").damping = [6 * math.pi * 0.05, 0, 0]
        body.add_geom(size=[0.05, 0, 0], mass=0.05)
    plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
        [f"s{i}" for i in range(n)], 0.05, "rpy", damping=6 * math.pi * 0.05))
    model = plugin.compile_spec(spec)
    starts = []
    for k in range(2):
        d = plugin.make_data(model)
        d.qvel[:] = 1e-2 * np.cos(np.arange(model.nv) + k)
        starts.append(d)
    return model, starts


def in_two_threads(model, starts, run):
    """``run(model, data)`` on copies of the two starts, one thread each, started together:
    (results, wall time)."""
    datas = [copy_data(model, d) for d in starts]
    out = [None, None]
    barrier = threading.Barrier(3)

    def work(k):
        barrier.wait()
        out[k] = run(model, datas[k])

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for th in threads:
        th.start()
    barrier.wait()
    t0 = time.perf_counter()
    for th in threads:
        th.join()
    return out, time.perf_counter() - t0


def serially(model, starts, run):
    t0 = time.perf_counter()
    out = [run(model, copy_data(model, d)) for d in starts]
    return out, time.perf_counter() - t0


def test_two_threads_give_the_serial_bits_and_run_at_once():
    model, starts = cloud()
    chunks = [10] * 150

    def native(m, d):
        return plugin.run_chunks(m, d, chunks, FULL)

    def control_run(m, d):  # the bindings' mj_step, which releases the GIL
        mujoco.mj_step(m, d, nstep=sum(chunks))

    reference, _ = serially(model, starts, native)
    tries = []
    for _ in range(8):  # the machine may be shared: a few tries, each against its own control
        out, wall = in_two_threads(model, starts, native)
        for (s, _, cs), (t, _, ct) in zip(reference, out):
            assert cs == ct == len(chunks) and np.array_equal(s, t)
        ratio = wall / serially(model, starts, native)[1]
        control = in_two_threads(model, starts, control_run)[1] / serially(model, starts,
                                                                             control_run)[1]
        tries.append((ratio, control))
        # two runs at once take about the time of one (0.5 of serial with two free cores), not
        # of two (1.0); where the machine's other work leaves no second core, as much as
        # mj_step gains measured just after
        if ratio < max(0.75, control + 0.1):
            break
    else:
        raise AssertionError(f"no try ran the two threads at once: (ratio, mj_step's) {tries}")


def test_the_c_loop_releases_the_gil_for_the_whole_run():
    # Independent of the number of cores: while a run goes on in another thread, this thread
    # keeps running Python; a loop holding the GIL would stop it for the whole run.
    model, starts = cloud()
    d = starts[0]
    done = threading.Event()
    span = []

    def work():
        t0 = time.perf_counter()
        plugin.run_chunks(model, d, [10] * 200, FULL)
        span.extend([t0, time.perf_counter()])
        done.set()

    th = threading.Thread(target=work)
    ticks = []
    th.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
    th.join()
    t0, t1 = span
    inside = np.array([t0] + [t for t in ticks if t0 < t < t1] + [t1])
    assert t1 - t0 > 0.05 and np.diff(inside).max() < 0.25 * (t1 - t0)


def test_a_mujoco_error_inside_the_run_raises_and_the_process_goes_on():
    xml = "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    model.opt.integrator = 99  # mj_step: mju_error("invalid integrator")
    with pytest.raises(mujoco.FatalError, match="invalid integrator"):
        plugin.run_chunks(model, data, [2, 2])
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    mujoco.mj_resetData(model, data)
    assert plugin.run_chunks(model, data, [2, 2])[2] == 2


def test_run_chunks_refuses_what_it_cannot_run():
    model, data = two_spheres(0.0)
    other = mujoco.MjData(mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"))
    with pytest.raises(ParameterError, match="another model"):
        plugin.run_chunks(model, other, [1])
    with pytest.raises(ParameterError, match=">= 0"):
        plugin.run_chunks(model, data, [1, -1])
    with pytest.raises(ParameterError, match="error_adr"):
        plugin.run_chunks(model, data, [1], error_adr=[model.npluginstate])
    states, sensors, completed = plugin.run_chunks(model, data, [])
    assert completed == 0 and states.shape == (1, mujoco.mj_stateSize(model, plugin.RUN_SPEC))

"""The MuJoCo route is per model: runs in threads, `mujoco.rollout` and other models in the same
process see exactly what they would see alone (the engine plugins keep everything in the model
and its MjData; nothing is installed process-wide)."""

import math
import threading

import mujoco
import numpy as np
import pytest

from mjswim import cases, simulate
from mjswim.engine import builder, plugin, runner
from mjswim.engine.swimmer import start_state
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2

pytestmark = pytest.mark.skipif(not plugin.available(), reason="no C compiler")

FAST = dict(periods=2, levels=2, timestep=2 * math.pi / 250)


def _in_threads(*calls):
    """Run the calls at the same time, one thread each; return their results in order."""
    out, errors = [None] * len(calls), []
    barrier = threading.Barrier(len(calls))

    def work(k, fn):
        try:
            barrier.wait()
            out[k] = fn()
        except BaseException as err:  # reported below, in the test's thread
            errors.append(err)

    threads = [threading.Thread(target=work, args=(k, fn)) for k, fn in enumerate(calls)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return out


def test_two_swimmers_in_two_threads_match_serial_runs_bit_for_bit():
    # The reproduction of the bug this design removes: Table 1 and Table 2 at eps = 0.7 in two
    # threads (with process-global callbacks Table 1 came out -0.00909 instead of +0.00541).
    both = [cases.paper_case(table1(), table_forcing("two-muscle"), 0.7),
            cases.paper_case(table2(), table_forcing("muscle-spring"), 0.7)]
    orbits = [c.reference_orbit() for c in both]
    serial = [simulate.simulate(c.spec, 0.7, orbit=o, **FAST) for c, o in zip(both, orbits)]
    threaded = _in_threads(*[lambda c=c, o=o: simulate.simulate(c.spec, 0.7, orbit=o, **FAST)
                             for c, o in zip(both, orbits)])
    for a, b in zip(serial, threaded):
        assert a.force_path == b.force_path == "plugin"
        assert a.delta_x == b.delta_x and np.array_equal(a.lengths, b.lengths)
        assert np.array_equal(a.tensions, b.tensions)
    assert serial[0].delta_x > 0 > serial[1].delta_x


def test_a_model_without_the_plugin_is_unaffected_by_a_swimmer_in_another_thread():
    xml = """<mujoco><option gravity="0 0 -1"/><worldbody><body><joint name="j" type="slide"
             damping="1"/><geom size=".1"/></body></worldbody>
             <actuator><motor joint="j" name="m"/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)

    def plain():
        d = mujoco.MjData(m)
        d.qvel[0], d.ctrl[0] = 1.0, 0.3
        mujoco.mj_step(m, d, nstep=20_000)
        return d.qpos.copy(), d.qvel.copy(), d.qfrc_passive.copy()

    alone = plain()
    spec = cases.paper_case(table1(), table_forcing("two-muscle"), 0.7).spec
    beside, _ = _in_threads(plain, lambda: simulate.simulate(spec, 0.7, **FAST))
    for x, y in zip(alone, beside):
        assert np.array_equal(x, y)


def test_rollout_on_two_threads_matches_serial_stepping_to_the_last_bit():
    case = cases.paper_case(table1(), table_forcing("two-muscle"), 0.7)
    orbit = case.reference_orbit()
    sw, _, _ = simulate.swimmer_model(case.spec, 0.7, orbit=orbit, timestep=2 * math.pi / 500,
                                      force_path="plugin")
    m = sw.model
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    rng = np.random.default_rng(7)
    starts = []
    d = mujoco.MjData(m)
    for k in range(4):
        start_state(sw, d, orbit)
        d.time = k * 1.3
        d.qvel[:] += 1e-3 * rng.normal(size=m.nv)
        state = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, state, spec)
        starts.append(state)
    starts = np.array(starts)
    nstep = 300
    from mujoco import rollout

    states, _ = rollout.rollout(m, [mujoco.MjData(m) for _ in range(2)], starts, nstep=nstep)
    for k, start in enumerate(starts):
        mujoco.mj_setState(m, d, start, spec)
        for n in range(nstep):
            mujoco.mj_step(m, d)
            state = np.empty(mujoco.mj_stateSize(m, spec))
            mujoco.mj_getState(m, d, state, spec)
            assert np.array_equal(states[k, n], state), (k, n)
    # the plugin state (no error) travelled with every rollout
    assert np.all(d.plugin_state == 0)


def test_runner_samples_are_the_runs_samples():
    # The one loop: run() is samples() to the end, and the hooks see every sample.
    case = cases.paper_case(table1(), table_forcing("two-muscle"), 0.7)
    orbit = case.reference_orbit()
    sw = builder.build(case.spec, 0.7, timestep=2 * math.pi / 200, force_path="plugin")
    d = mujoco.MjData(sw.model)
    start_state(sw, d, orbit)
    rec = runner.Recorder()
    steps = runner.chunks(sw.steps_per_period, 10, 2)
    seen = list(runner.samples(sw, d, steps, [rec]))
    assert seen == list(np.cumsum([0] + steps)) and seen[-1] == 400
    r = simulate.run(sw, 2, orbit, samples_per_period=10)
    np.testing.assert_array_equal(sw.positions(rec.qpos), r.positions)


def _rows(path):
    from mjswim.studies.sweep import read_sweep

    return {r["omega"]: {k: v for k, v in r.items()} for r in read_sweep(path).rows}


def test_mujoco_sweep_on_threads_and_on_dask_with_two_threads_per_worker(tmp_path):
    """The sweep's mujoco route in threads (locally, and as tasks of a Dask worker running two
    threads) gives the serial rows exactly: the plugin state is per MjData."""
    distributed = pytest.importorskip("distributed")
    from mjswim.studies.sweep import Sweep, parse_axis, run_sweep

    sweep = Sweep("mujoco", "two-muscle", options={"periods": 2, "levels": 2,
                                                   "timestep": 2 * math.pi / 250})
    axes = [parse_axis("omega=0.5:1.0:4")]
    serial = run_sweep(sweep, axes, tmp_path / "serial.csv", workers=1)
    threads = run_sweep(sweep, axes, tmp_path / "threads.csv", workers=2)
    assert threads.backend == "threads x2" and serial.failed == threads.failed == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster:
        dask = run_sweep(sweep, axes, tmp_path / "dask.csv", scheduler=cluster.scheduler_address)
    assert dask.backend.startswith("dask") and dask.failed == 0
    assert _rows(tmp_path / "serial.csv") == _rows(tmp_path / "threads.csv") == _rows(tmp_path / "dask.csv")
    # The same file to the last bit, rows in the grid's order whichever finished first.
    serial_bytes = (tmp_path / "serial.csv").read_bytes()
    assert (tmp_path / "threads.csv").read_bytes() == (tmp_path / "dask.csv").read_bytes() == serial_bytes
    row = next(iter(_rows(tmp_path / "serial.csv").values()))
    assert row["delta_x"] != "" and row["delta_x_paper"] == "" and row["reference_delta_x"] != ""


def test_levels_share_their_sample_times_whatever_the_samples_per_period():
    """Richardson combines the levels sample by sample, so they must be sampled at the same
    times: also where the samples do not divide the steps (1000 steps, 300 samples), and where
    more samples are asked than the coarsest level has steps (60 steps, 100 samples)."""
    from mjswim.swimmers import load_swimmer

    spec = cases.paper_case(table1(), table_forcing("two-muscle"), 0.7).spec
    for dt, spp in ((2 * math.pi / 1000, 300), (2 * math.pi / 60, 100)):
        r = simulate.simulate(spec, 0.7, periods=1, timestep=dt, samples_per_period=spp, levels=3)
        assert all(np.array_equal(run.t, r.runs[0].t) for run in r.runs)
        assert r.samples_per_period == min(spp, r.runs[0].steps)
        b = simulate.simulate(load_swimmer("triangle"), periods=1, timestep=dt,
                              samples_per_period=spp, levels=2)
        assert all(np.array_equal(run.t, b.t) for run in b.runs)
        assert b.positions.shape == (len(b.t), 3, 3)
    assert runner.chunks(2000, 300, 1, coarse=1000) == [2 * c for c in runner.chunks(1000, 300, 1)]
    with pytest.raises(simulate.ParameterError, match="not a multiple of the coarsest"):
        runner.chunks(1500, 10, 1, coarse=1000)


class _Sees(runner.Hook):
    """A hook that must see MjData at every sample (as the video's frames): the Python loop."""

    def sample(self, sw, data, step):
        self.last = float(data.time)


@pytest.mark.parametrize("name", ["table1", "triangle"])
def test_a_run_in_c_is_the_python_loop_to_the_last_bit(name):
    """runner.run steps in one C call where every hook takes its samples afterwards: the same
    states as the Python loop (a hook that must see MjData forces it), with or without a
    progress bar (calls of a quarter second)."""
    from mjswim.progress import Progress
    from mjswim.swimmers import load_swimmer

    spec = load_swimmer(name)
    eps = 0.7 if spec.muscles else None
    orbit = cases.file_case(spec, eps).reference_orbit()
    sw, _, _ = simulate.swimmer_model(spec, eps, orbit=orbit, timestep=2 * math.pi / 300)
    steps = runner.chunks(sw.steps_per_period, 30, 3)
    records = []
    for extra in ([], [_Sees()], [runner.ProgressHook(Progress(sum(steps), enabled=False))]):
        rec = runner.Recorder()
        assert runner.in_c(sw, [rec, *extra]) == (not any(isinstance(h, _Sees) for h in extra))
        d = mujoco.MjData(sw.model)
        start_state(sw, d, orbit)
        assert runner.run(sw, d, steps, [rec, *extra]) == sum(steps)
        records.append(rec)
    for rec in records[1:]:
        assert np.array_equal(rec.t, records[0].t) and np.array_equal(rec.qpos, records[0].qpos)
        assert np.array_equal(rec.qvel, records[0].qvel) and np.array_equal(rec.act, records[0].act)
        assert np.array_equal(rec.steps, records[0].steps)


def test_a_run_in_c_stops_with_the_python_loops_error():
    """A contractile element that runs out of length: the C loop stops at the chunk where the
    plugin records it, and the runner raises what the Python loop raises."""
    from mjswim.errors import NodeCrossingError

    case = cases.paper_case(table1(), table_forcing("two-muscle"), 0.7)
    orbit = case.reference_orbit()
    sw = builder.build(case.spec, 0.7, ce_fraction=0.3, force_path="plugin")
    messages = []
    for extra in ([], [_Sees()]):
        d = mujoco.MjData(sw.model)
        start_state(sw, d, orbit)
        with pytest.raises(NodeCrossingError) as err:
            runner.run(sw, d, runner.chunks(sw.steps_per_period, 100, 2), [runner.Recorder(), *extra])
        messages.append(str(err.value))
    assert messages[0] == messages[1]

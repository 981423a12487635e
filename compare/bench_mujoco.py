"""Benchmark of the MuJoCo route: the engine plugins' cost, threads, and steps for 1e-4 accuracy.

Every figure is a ratio of rates measured in this run, the variants interleaved and repeated
(medians); stepping rates are in steps per second of the stepping thread's CPU time (time the
machine gives to other processes does not count), parallel runs in wall time.

1. ``plugin_over_bare``: ``mj_step(nstep)`` on the paper's two-muscle swimmer (Table 1, eps =
   0.7, as ``mjswim simulate`` builds it: the hydro plugin and the two muscles' signal plugins)
   over the same model without the hydro plugin (goal >= 0.95); ``plugins_over_stripped``: all
   its plugins over the same file stripped of them (the muscles' actuators plain motors with no
   control); ``runner_over_bare``: the one runner loop as ``simulate`` uses it (a whole run
   stepped in C with its samples, checks and recording; timed around ``runner.run``, without
   the run's set-up and analysis) over bare ``mj_step`` (goal >= 0.97);
   ``python_over_bare``: the pure-Python force path;
   ``python_slowdown``: the runner on the plugins over the runner on the Python path (the figure
   the fallback's warning quotes).
2. ``threads2_over_threads1``: ``mjswim sweep --route mujoco`` (4 points at its default run,
   threads) on 2 workers over 1 (goal >= 1.85); ``rollout_threads2_over_threads1``: ``mujoco.rollout`` of 8 states, 100
   periods each (20 in ``--quick``), on 2 threads over 1 (runs much shorter than a second
   measure the thread pool's start rather than the stepping).
3. ``force_cost_vs_n``: the hydro plugin's step rate over bare for N = 3, 10 and 30 spheres
   (``compare/bench_plugin.py``, which goes to N = 200; goal >= 0.5 at N = 10).
   With valgrind installed, the same ratios for item 1 are also given in instructions executed
   inside ``mj_step`` (callgrind), which do not depend on the machine's load.
4. Steps needed for 1e-4 relative agreement of delta_x with the reduced model over 20 periods
   for one, two and three levels (St and dt halved together; ``--no-accuracy`` skips it).

Prints a table for people; ``--json``: the last line is one JSON object.
Run: ``python compare/bench_mujoco.py [--quick] [--json] [--no-accuracy]``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_plugin  # noqa: E402  (the N-sphere models)

from mjswim import presets, simulate  # noqa: E402
from mjswim.engine import builder, plugin, runner  # noqa: E402
from mjswim.engine.swimmer import start_state  # noqa: E402
from mjswim.studies.sweep import Sweep, parse_axis, run_sweep  # noqa: E402

GOALS = {"plugin_over_bare": 0.95, "runner_over_bare": 0.97, "threads2_over_threads1": 1.85,
         "force_cost_at_10": 0.5}


def table1_case():
    """Table 1 at eps = 0.7 (the shipped mjcf/two_muscle.xml's case) and its reduced-model orbit."""
    case = presets.case("two_muscle.xml")
    return case, case.reference_orbit()


def _cpu_rate(model, data, start, nstep: int) -> float:
    start(model, data)
    t0 = time.thread_time()
    mujoco.mj_step(model, data, nstep=nstep)
    return nstep / (time.thread_time() - t0)


def _without_hydro(sw) -> mujoco.MjModel:
    # (Through its XML: MjSpec.copy() of mujoco 4.0.1 drops the passive plugin instance.)
    spec = mujoco.MjSpec.from_string(sw.spec.to_xml())
    spec.delete(next(q for q in spec.plugins if q.name == builder.HYDRO_INSTANCE))
    return plugin.compile_spec(spec)


def stepping(nstep: int, repeats: int) -> dict:
    """Rates of the Table 1 swimmer with its plugins, without hydro, stripped; runner; Python."""
    case, orbit = table1_case()
    sw, _, settings = simulate.swimmer_model(case.spec, case.eps, orbit=orbit, force_path="plugin")
    py, _, _ = simulate.swimmer_model(case.spec, case.eps, orbit=orbit, force_path="python")
    models = {"plugins": sw.model, "no_hydro": _without_hydro(sw), "stripped": py.model}

    def start(model, data):
        # The same state for every model: the orbit's start of the plugin swimmer.
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:], data.time = scratch.qpos, scratch.qvel, 0.0

    scratch = mujoco.MjData(sw.model)
    start_state(sw, scratch, orbit)
    datas = {k: plugin.make_data(m) for k, m in models.items()}
    rates = {k: [] for k in (*models, "runner", "python")}
    periods = max(1, nstep // sw.steps_per_period)

    def runner_rate(s, nperiods):
        # runner.run as simulate.run calls it (its chunks, 100 samples a period, the Recorder),
        # timed around the stepping alone: the run's set-up and its analysis are not the loop
        data = mujoco.MjData(s.model)
        start_state(s, data, orbit)
        steps = runner.chunks(s.steps_per_period, 100, nperiods)
        t0 = time.thread_time()
        done = runner.run(s, data, steps, [runner.Recorder()])
        return done / (time.thread_time() - t0)

    for _ in range(repeats):
        for k, m in models.items():
            rates[k].append(_cpu_rate(m, datas[k], start, nstep))
        rates["runner"].append(runner_rate(sw, periods))
    rates["python"].append(runner_rate(py, 1))
    med = {k: statistics.median(v) for k, v in rates.items()}
    return {"plugin_over_bare": med["plugins"] / med["no_hydro"],
            "plugins_over_stripped": med["plugins"] / med["stripped"],
            "runner_over_bare": med["runner"] / med["plugins"],
            "runner_in_c": runner.in_c(sw, [runner.Recorder()]),
            "python_over_bare": med["python"] / med["plugins"],
            "python_slowdown": med["runner"] / med["python"],
            "nv": int(sw.model.nv), "nstep": nstep, "repeats": repeats}


_COUNT = """
import sys, mujoco
sys.path.insert(0, sys.argv[3])
import bench_mujoco as b
from mjswim import simulate
from mjswim.engine.swimmer import start_state
case, orbit = b.table1_case()
sw, _, _ = simulate.swimmer_model(case.spec, case.eps, orbit=orbit, force_path="plugin")
if sys.argv[1] == "plugins":
    m = sw.model
elif sys.argv[1] == "stripped":
    m = simulate.swimmer_model(case.spec, case.eps, orbit=orbit, force_path="python")[0].model
else:
    m = b._without_hydro(sw)
start = mujoco.MjData(sw.model)
start_state(sw, start, orbit)
d = mujoco.MjData(m)
d.qpos[:], d.qvel[:] = start.qpos, start.qvel
mujoco.mj_step(m, d, nstep=int(sys.argv[2]))
"""


def instructions(nstep: int) -> dict | None:
    """Instructions executed inside ``mj_step`` (valgrind's callgrind, which counts instructions,
    not seconds: the same for the same binary and input whatever else the machine does) for the
    three models of :func:`stepping`; None without valgrind."""
    import re
    import shutil
    import subprocess

    if shutil.which("valgrind") is None:
        return None
    counts = {}
    with tempfile.TemporaryDirectory() as tmp:
        for which in ("plugins", "no_hydro", "stripped"):
            proc = subprocess.run(
                ["valgrind", "--tool=callgrind", "--toggle-collect=mj_step",
                 f"--callgrind-out-file={tmp}/cg.out", sys.executable, "-c", _COUNT, which,
                 str(nstep), str(Path(__file__).resolve().parent)], capture_output=True, text=True,
                timeout=1200)
            found = re.search(r"Collected : (\d+)", proc.stderr)
            if proc.returncode != 0 or not found:
                return None
            counts[which] = int(found.group(1)) / nstep
    return {"instructions_per_step": counts,
            "plugin_over_bare": counts["no_hydro"] / counts["plugins"],
            "plugins_over_stripped": counts["stripped"] / counts["plugins"]}


def threads(repeats: int, quick: bool) -> dict:
    """Wall-time ratios of 2 threads over 1: the sweep's mujoco route (its default run: 20
    periods, three levels; ``quick``: 2 periods, two levels), and mujoco.rollout."""
    sweep = Sweep("mujoco", "two-muscle", options={"periods": 2, "levels": 2} if quick else {})
    axes = [parse_axis("omega=0.5:1.0:4")]
    sweep_ratio = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            wall = {}
            for workers in ((1, 2) if k % 2 == 0 else (2, 1)):   # the order alternates
                t0 = time.perf_counter()
                res = run_sweep(sweep, axes, Path(tmp) / f"s{k}_{workers}.csv", workers=workers)
                wall[workers] = time.perf_counter() - t0
                if res.failed:
                    raise SystemExit(f"the benchmark sweep failed: {res.errors[0]}")
            sweep_ratio.append(wall[1] / wall[2])
    from mujoco import rollout

    case, orbit = table1_case()
    sw, _, _ = simulate.swimmer_model(case.spec, case.eps, orbit=orbit, force_path="plugin")
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(sw.model)
    starts = []
    rng = np.random.default_rng(7)
    for k in range(8):
        start_state(sw, d, orbit)
        d.time = 0.7 * k
        d.qvel[:] += 1e-3 * rng.normal(size=sw.model.nv)     # eight different states
        s = np.empty(mujoco.mj_stateSize(sw.model, spec))
        mujoco.mj_getState(sw.model, d, s, spec)
        starts.append(s)
    starts = np.array(starts)
    nstep = (20 if quick else 100) * sw.steps_per_period
    roll_ratio = []
    for k in range(repeats):
        wall = {}
        for n in ((1, 2) if k % 2 == 0 else (2, 1)):
            datas = [mujoco.MjData(sw.model) for _ in range(n)]
            t0 = time.perf_counter()
            rollout.rollout(sw.model, datas, starts, nstep=nstep)
            wall[n] = time.perf_counter() - t0
        roll_ratio.append(wall[1] / wall[2])
    return {"threads2_over_threads1": statistics.median(sweep_ratio),
            "rollout_threads2_over_threads1": statistics.median(roll_ratio)}


def steps_for_accuracy(target: float, ns) -> list[dict]:
    case, orbit = table1_case()
    ref = orbit.delta_x
    St_per_dt = 1e-2 / (2 * math.pi / 1000)     # the defaults' ratio
    rows = []
    for levels in (1, 2, 3):
        for n in ns:
            dt = 2 * math.pi / n
            res = simulate.simulate(case.spec, case.eps, periods=20, stokes_number=St_per_dt * dt,
                                    timestep=dt, extrapolation="none" if levels == 1 else "joint",
                                    levels=levels, orbit=orbit, samples_per_period=20)
            err = abs(res.delta_x - ref) / abs(ref)
            rows.append({"levels": levels, "steps_per_period": n, "steps": res.steps,
                         "relative_error": err})
            if err < target:
                break
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats (a smoke test)")
    ap.add_argument("--json", action="store_true", help="last line: one JSON object")
    ap.add_argument("--no-accuracy", action="store_true", help="skip the steps-for-accuracy table")
    args = ap.parse_args(argv)
    plugin.load()
    repeats = 3 if args.quick else 15
    step = stepping(4_000 if args.quick else 40_000, repeats)
    par = threads(1 if args.quick else 3, args.quick)
    forces = [bench_plugin.measure(name, 0.01 if args.quick else 0.2, repeats)
              for name in ("3", "10", "30")]
    counted = instructions(200 if args.quick else 2000)
    out = {**step, **par, "force_cost_vs_n": {str(r["n"]): r["ratio"] for r in forces},
           "instructions": counted, "goals": GOALS, "mujoco": mujoco.__version__,
           "quick": args.quick}
    print(f"MuJoCo route, Table 1 at eps = 0.7 ({step['nv']} dofs), medians of {repeats} "
          "interleaved runs, ratios of rates measured in this run:")
    for key, text in (("plugin_over_bare", "hydro plugin over the model without it"),
                      ("plugins_over_stripped", "all plugins over the file stripped of them"),
                      ("runner_over_bare", "runner (chunks, checks, recording) over bare mj_step"),
                      ("python_over_bare", "pure-Python force path over bare mj_step"),
                      ("python_slowdown", "runner on the plugins over runner on the Python path"),
                      ("threads2_over_threads1", "sweep --route mujoco, 2 threads over 1"),
                      ("rollout_threads2_over_threads1", "mujoco.rollout, 2 threads over 1")):
        goal = GOALS.get(key)
        mark = "" if goal is None else f"   goal >= {goal}: {'met' if out[key] >= goal else 'MISSED'}"
        print(f"  {text:58s} {out[key]:.3f}{mark}")
    if counted is not None:
        print(f"  by instructions inside mj_step (callgrind): hydro plugin over the model without "
              f"it {counted['plugin_over_bare']:.3f}, all plugins over stripped "
              f"{counted['plugins_over_stripped']:.3f}")
    print("  hydro plugin over bare, N spheres (compare/bench_plugin.py for more): " + ", ".join(
        f"N = {r['n']}: {r['ratio']:.3f}" for r in forces) + f"   goal >= 0.5 at N = 10: "
          f"{'met' if forces[1]['ratio'] >= 0.5 else 'MISSED'}")
    if not args.no_accuracy:
        ns = (125, 250, 500, 1000) if args.quick else (125, 250, 500, 1000, 2000, 4000, 8000)
        rows = steps_for_accuracy(1e-4, ns)
        out["steps_for_1e-4"] = rows
        print("\nsteps for 1e-4 relative agreement of delta_x over 20 periods (St/dt fixed at the "
              "defaults' ratio):")
        for r in rows:
            mark = "  <- meets it" if r["relative_error"] < 1e-4 else ""
            print(f"  {r['levels']} run(s), {r['steps_per_period']:5d} steps/period (coarsest): "
                  f"{r['steps']:8d} steps, relative error {r['relative_error']:.2e}{mark}")
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

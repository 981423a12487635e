"""Benchmark of ``mjswim trajectory``'s two routes, with the wall and without.

For the wall example (``najafi-golestanian-wall``, rpy-wall), the same file in free space (rpy,
the MuJoCo model in the same space layout, so that only the mobility differs) and the file of two
swimmers (oseen), each run from the file's state over the same periods:

* ``ode``: :func:`mjswim.models.trajectory.trajectory` (LSODA, rtol 1e-10): CPU seconds and
  right-hand-side evaluations per period;
* ``mujoco``: one level (St = 1e-2, dt = 2 pi / 1000, :func:`mjswim.simulate.run` on the model
  :func:`mjswim.engine.trajectory.mujoco_trajectory` builds), its steps per second over bare
  ``mj_step`` on the same compiled model (``runner_over_bare``: what the runner's loop, checks and
  recording cost; both in wall time of the stepping, best of three for bare) and CPU seconds per
  period of the whole run (with what :func:`~mjswim.simulate.run` computes from the samples:
  positions, arm lengths and tensions); and the whole extrapolated route (three levels), CPU
  seconds per period;
* ratios measured in this run: ``mujoco_over_ode`` (the extrapolated MuJoCo route's seconds per
  period over the overdamped route's), and per route ``wall_over_free`` (the wall example over
  the same swimmer in free space).

Other times are CPU time of this thread (``time.thread_time``: the stepping and the integration both
run in it), so that time the shared machine gives to other processes does not count; the absolute
seconds are this machine's and are printed beside the ratios only to size a run.

Prints a table; ``--json``: the last line is one JSON object.
Run: ``python compare/bench_trajectory.py [--quick | --periods N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time


from mjswim import simulate
from mjswim.engine import trajectory as mjtraj
from mjswim.files import json_ready
from mjswim.models.trajectory import trajectory
from mjswim.swimmers import load_swimmer

CASES = (("wall", "najafi-golestanian-wall", "rpy-wall"),
         ("free", "najafi-golestanian-wall", "rpy"),
         ("two-swimmers", "two-swimmers", None))


def _cpu(f):
    t0 = time.thread_time()
    out = f()
    return out, time.thread_time() - t0


def measure(name: str, mobility: str | None, periods: int) -> dict:
    spec = load_swimmer(name).with_mobility(mobility)
    ode, ode_s = _cpu(lambda: trajectory(spec, None, periods))
    layout = "space"                      # the wall's layout, for the free case too
    start = mjtraj.run_start(ode)
    sw, _, _ = simulate.swimmer_model(spec, None, orbit=start, layout=layout)
    one, one_s = _cpu(lambda: simulate.run(sw, periods, start))
    # the stepping alone (the run's own clock: its loop, checks and recording) against bare
    # mj_step, both in wall time of a C call that holds no Python
    runner_rate = one.steps_per_second
    bare = simulate.bare_steps_per_second(sw, one.steps)
    mj, mj_s = _cpu(lambda: mjtraj.mujoco_trajectory(spec, None, periods, reference=ode,
                                                     layout=layout))
    return {"swimmer": name, "mobility": spec.mobility, "periods": periods,
            "ode_seconds_per_period": ode_s / periods,
            "ode_rhs_per_period": ode.solver["rhs_evaluations"] / periods,
            "mujoco_one_level_seconds_per_period": one_s / periods,
            "mujoco_steps_per_period": one.steps / periods,
            "runner_steps_per_second": runner_rate, "bare_steps_per_second": bare,
            "runner_over_bare": runner_rate / bare,
            "mujoco_seconds_per_period": mj_s / periods, "mujoco_levels": len(mj.levels),
            "mujoco_over_ode": mj_s / ode_s}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="2 periods a case instead of 10")
    ap.add_argument("--periods", type=int, help="periods a case (overrides --quick)")
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    args = ap.parse_args()
    periods = args.periods or (2 if args.quick else 10)
    if periods < 1:
        ap.error(f"--periods {periods}: need at least 1")
    rows = {}
    for label, name, mobility in CASES:
        print(f"measuring {label} ({name}, {periods} periods) ...", file=sys.stderr, flush=True)
        rows[label] = measure(name, mobility, periods)
    w, f = rows["wall"], rows["free"]
    ratios = {"ode_wall_over_free": w["ode_seconds_per_period"] / f["ode_seconds_per_period"],
              "mujoco_wall_over_free": w["mujoco_seconds_per_period"] / f["mujoco_seconds_per_period"],
              "runner_over_bare_wall": w["runner_over_bare"],
              "runner_over_bare_free": f["runner_over_bare"],
              **{f"mujoco_over_ode_{k}": r["mujoco_over_ode"] for k, r in rows.items()}}
    print(f"{'case':<14}{'ode s/period':>13}{'rhs/period':>11}{'mj 1 level s/p':>15}"
          f"{'runner/bare':>12}{'mj 3 levels s/p':>16}{'mj/ode':>8}")
    for k, r in rows.items():
        print(f"{k:<14}{r['ode_seconds_per_period']:>13.3g}{r['ode_rhs_per_period']:>11.0f}"
              f"{r['mujoco_one_level_seconds_per_period']:>15.3g}{r['runner_over_bare']:>12.3f}"
              f"{r['mujoco_seconds_per_period']:>16.3g}{r['mujoco_over_ode']:>8.3g}")
    print(f"wall over free: ode {ratios['ode_wall_over_free']:.3g}, mujoco "
          f"{ratios['mujoco_wall_over_free']:.3g} (CPU time of this thread, one run)")
    if args.json:
        print(json.dumps(json_ready({"periods": periods, "cases": rows, "ratios": ratios}),
                         allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())

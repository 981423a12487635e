"""Sweep throughput on 2 cores over 1 core, measured in one run.

The same grid (Table 1, reduced-ODE route, eps x phase) is swept twice into fresh files: once
in this process (``workers=1``) and once over a pool of 2 processes (``workers=2``, pool start-up
included).  Prints points per second for each and their ratio (goal >= 1.8), and as a control the same
ratio for a pure CPU loop (what the two cores give at that moment: on a shared or
hyper-threaded machine it is below 2, and no sweep can beat it).  With
``--route theory`` the points are ~0.2 ms each and the ratio mostly measures the pool's start-up.
Last, whether the two files are the same bytes: a row depends on its point alone, not on how
the grid was cut into tasks (each orbit from its own start), and the rows are written in the
grid's order.

    python compare/bench_sweep.py [--route ode|theory|mujoco] [--points 64] [--repeat 1]
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

from mjswim.studies.sweep import Sweep, parse_axis, run_sweep


def _burn(n):
    s = 0
    for i in range(n):
        s += i * i
    return s


def machine_ratio(n=3_000_000):
    """Speed-up of a pure CPU loop on 2 processes over 1: what the cores give right now."""
    from concurrent.futures import ProcessPoolExecutor

    t = time.perf_counter()
    _burn(n), _burn(n)
    serial = time.perf_counter() - t
    with ProcessPoolExecutor(2) as pool:
        list(pool.map(_burn, [1000, 1000]))          # start the workers first
        t = time.perf_counter()
        list(pool.map(_burn, [n, n]))
        parallel = time.perf_counter() - t
    return serial / parallel


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--route", default="ode", choices=("theory", "ode", "mujoco"))
    ap.add_argument("--points", type=int, default=64, help="grid points (default %(default)s; fewer lets process start-up weigh on the ratio)")
    ap.add_argument("--repeat", type=int, default=1, help="alternate the two timings this many times")
    args = ap.parse_args()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if cores < 2:
        raise SystemExit(f"this machine offers {cores} core(s): the 2-core measurement needs 2")
    n_phase = 4
    n_eps = max(1, args.points // n_phase)
    axes = [parse_axis(f"eps=0.2:0.8:{n_eps}"), parse_axis(f"phase=0:3:{n_phase}")]
    options = {"periods": 4, "extrapolation": "none"} if args.route == "mujoco" else {}
    sweep = Sweep(args.route, "two-muscle", options=options)
    rates = {1: [], 2: []}
    control = []
    identical = True
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeat):
            for workers in (1, 2):
                res = run_sweep(sweep, axes, Path(tmp) / f"w{workers}-{rep}.csv", workers=workers)
                assert res.failed == 0, res.errors
                rates[workers].append(res.computed / res.wall_s)
            control.append(machine_ratio())
            files = [(Path(tmp) / f"w{w}-{rep}.csv").read_bytes() for w in (1, 2)]
            identical = identical and files[0] == files[1]
    best = {w: max(r) for w, r in rates.items()}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"sweep of {n_eps * n_phase} points, route {args.route}, {cores} cores available, "
          f"load average {load:.2f} (other work on the cores lowers the ratio)")
    print(f"  best of {args.repeat} alternated repeats")
    print(f"  1 worker  (in process): {best[1]:8.3f} points/s")
    print(f"  2 workers (processes):  {best[2]:8.3f} points/s")
    ratio = best[2] / best[1]
    print(f"ratio 2 cores / 1 core: {ratio:.2f}  (goal >= 1.8)")
    print(f"control: a pure CPU loop gets {max(control):.2f} from 2 processes on this machine now, "
          f"so the sweep's parallel efficiency is {ratio / max(control):.0%} of what the cores allow")
    print(f"the files of 1 and 2 workers are the same bytes: {'yes' if identical else 'NO'}")


if __name__ == "__main__":
    main()

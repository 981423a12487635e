"""Benchmark of the MuJoCo swimmer: cost of the hydrodynamic force, steps for 1e-4 accuracy.

1. Steps per second with the hydrodynamic force over bare ``mj_step`` on the same compiled
   model, measured in one run, interleaved, best of a few repeats: the native mjcb_passive
   (+ mjcb_control) inside one ``mj_step(nstep=N)``, the runner as used (chunks with checks and
   recording), and the pure-Python per-step loop.
2. Total MuJoCo steps needed for 1e-4 relative agreement of delta_x with the reduced model's
   exact mean over 20 periods (Table 1, eps = 0.7, oseen), for one run, two-run and three-run
   Richardson (St and dt halved together, St / dt fixed).

Prints ratios and step counts, never bare absolute times.  Run: ``python compare/bench_mujoco.py``
(``--quick`` for a shorter check).
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco

from mjswim import multibody, native, simulate
from mjswim.forcing import table_forcing
from mjswim.params import table1
from mjswim.reduced import periodic_orbit


def _rate(fn, steps):
    t0 = time.perf_counter()
    fn()
    return steps / (time.perf_counter() - t0)


def throughput(sw, orbit, steps: int, repeats: int) -> dict:
    m = sw.model
    d = mujoco.MjData(m)

    def reset():
        simulate.set_state(sw, d, *orbit.state_at(0.0))

    def bare():
        mujoco.mj_step(m, d, nstep=steps)

    def with_native():
        with native.callbacks():
            mujoco.mj_step(m, d, nstep=steps)

    best = {"bare": 0.0, "native": 0.0, "runner": 0.0, "python": 0.0}
    periods = max(1, steps // sw.steps_per_period)
    for _ in range(repeats):
        reset()
        best["bare"] = max(best["bare"], _rate(bare, steps))
        reset()
        best["native"] = max(best["native"], _rate(with_native, steps))
        r = simulate.run(sw, periods, orbit=orbit, use_native=True)
        best["runner"] = max(best["runner"], r.steps_per_second)
    r = simulate.run(sw, 1, orbit=orbit, use_native=False)
    best["python"] = r.steps_per_second
    return best


def steps_for_accuracy(p, f, orbit, target: float, St_per_dt: float, ns) -> list[tuple]:
    rows = []
    ref = orbit.delta_x_oseen
    for levels in (1, 2, 3):
        for n in ns:
            dt = 2 * math.pi / n
            res = simulate.simulate(p, f, 0.7, periods=20, stokes_number=St_per_dt * dt, timestep=dt,
                                    extrapolation="none" if levels == 1 else "joint",
                                    levels=levels, orbit=orbit, samples_per_period=20)
            err = abs(res.delta_x - ref) / abs(ref)
            rows.append((levels, n, res.stokes_number, res.steps, err, res.delta_x_error / abs(ref)))
            if err < target:
                break
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    p, f = table1(), table_forcing("two-muscle")
    orbit = periodic_orbit(p, f, 0.7)
    native.load()
    sw = multibody.build(p, f, 0.7, stokes_number=5e-3, timestep=2 * math.pi / 2000)
    steps = 40_000 if args.quick else 200_000
    best = throughput(sw, orbit, steps, 2 if args.quick else 5)
    print(f"Table 1, eps=0.7, oseen, St=5e-3, dt=2pi/2000, {steps} steps, {sw.model.nv} dofs")
    print("steps/s relative to bare mj_step on the same model (best of repeats, one process):")
    for key, label in (("native", "native mjcb_passive + mjcb_control, one mj_step(nstep=N)"),
                       ("runner", "runner (chunks of 20 steps, checks, recording)"),
                       ("python", "pure-Python force, one mj_step per Python iteration")):
        print(f"  {label:62s} {best[key] / best['bare']:.3f}")
    target = 1e-4
    ns = (125, 250, 500, 1000) if args.quick else (125, 250, 500, 1000, 2000, 4000, 8000, 16000)
    rows = steps_for_accuracy(p, f, orbit, target, 5e-3 / (2 * math.pi / 2000), ns)
    print(f"\nsteps for {target:g} relative agreement of delta_x over 20 periods "
          f"(reference {orbit.delta_x_oseen:.10e}; St/dt fixed at {5e-3 / (2 * math.pi / 2000):.3f}):")
    print("  runs  steps/period(coarsest)  St(coarsest)  total steps  relative error  estimate")
    for levels, n, St, total, err, est in rows:
        mark = "  <- meets target" if err < target else ""
        est_s = "-" if math.isnan(est) else f"{est:.2e}"
        print(f"  {levels:4d}  {n:22d}  {St:12.3g}  {total:11d}  {err:14.2e}  {est_s:>8s}{mark}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

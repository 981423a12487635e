"""The bead route at scale: a straight chain of N spheres, prescribed and spring arms alternating.

The swimmer is :func:`mjswim.models.beads.chain_spec` (N spheres of radius 0.05 on the x axis,
arms of rest length 0.5, prescribed arms of amplitude 0.05 a quarter period apart along the chain,
springs of stiffness 5; Oseen mobility), the one the tests use too.  For each N in --sizes and
each route in --routes, one row: the route's cost in this process (median of --repeats) and its
own figures, and the ratio of its cost to the smallest N's in the same run; per route the cost
exponent, the slope of log(cost) against log(N) fitted over N >= 20 (where the O(N^2) mobility
work and the O((N d)^2) arms' products dominate the per-point Python overhead) and over all N.
Costs are of this process's CPU (``cpu_seconds``; on a shared machine wall time swings by a
factor of two from one minute to the next), the ode route's wall clock beside them
(``seconds``); one untimed orbit first takes the imports and caches of the first.

Routes (``ROUTES``: a function of N giving the row; ``COST``: the row's entry its exponent is
fitted to):

* ``ode``: :func:`mjswim.models.beads.periodic_orbit` at its default settings (what
  ``mjswim ode --swimmer`` runs): seconds, Newton iterations, harmonics, GMRES iterations of the
  structured Newton solve (0 where the system is small enough to be solved dense), delta_x, W
  and the largest Floquet multiplier (targets: N = 60 in 20 s, N = 200 in 3 minutes);
* ``mujoco``: the chain's MuJoCo model as ``mjswim simulate`` builds its first level
  (:func:`mjswim.simulate.swimmer_model`: St and dt of the run settings' defaults, line layout,
  the engine plugins), started on the ode orbit: CPU time per step of the one stepping loop with
  its recorder (:func:`mjswim.engine.runner.run`, what :func:`mjswim.simulate.run` steps), of
  bare ``mj_step`` on the same model, and of the same swimmer built without its plugins
  (``force_path="python"``, nothing applied: the mechanics alone); ``over_bare`` (the loop over
  bare ``mj_step``) and ``plugins_ms_per_step``, bare ``mj_step`` less the mechanics (the hydro
  plugin and the prescribed arms' drives; target <= 2 ms at N = 200 on one core).  The cost
  fitted is the loop's per step; ``simulate_seconds``: that times the steps of a default
  ``mjswim simulate`` (20 periods at three levels, 140 000 steps), the MuJoCo route's time to
  a displacement per period.

``agreement``: the MuJoCo route against the ode route on the displacement per period of the
chain of --agreement-size spheres (default 20): ``mjswim simulate``'s run (extrapolated to St,
dt -> 0, :func:`mjswim.simulate.simulate` at its defaults, --agreement-periods periods) started
on the ode orbit, its delta_x against the orbit's, relative (``relative_error``, goal below
``AGREEMENT_GOAL`` = 1e-4), with the run's own error estimate and times.

``--quick``: N = 3 and 10, the agreement at N = 10 over 4 periods (a test runs it).

``--trajectory``: :func:`mjswim.models.beads.trajectory` of the triangle, the tetrahedron, Table
1's file (eps = 0.7) and the tetrahedron 1 above a wall (rpy-wall) over --trajectory-periods
periods at rtol 1e-10 by each integrator of ``trajectory.METHODS``: seconds, steps, rhs and
Jacobian evaluations, each over LSODA's (the measurement behind the default integrator).

``--solve``: for N in --solve-sizes, one Newton system of the chain's collocation (16
harmonics, at a perturbed start) solved as one dense matrix and by the structured solve
(:class:`mjswim.models.collocation.FourierPreconditioner`): the two times, their ratio, the
GMRES iterations and the relative difference of the corrections (the measurement behind
``collocation.DENSE_LIMIT``).

    python compare/bench_beads.py [--json] [--quick] [--sizes 3 10 20 60 200]
                                  [--routes ode mujoco] [--repeats 1]
                                  [--agreement-size 20] [--agreement-periods 20] [--no-agreement]
                                  [--solve [--solve-sizes 5 10 20 40 60]]
                                  [--trajectory [--trajectory-periods 5]]

With --json the last line of output is one JSON object with everything (compare/make_report.py
draws its section on the chain's cost from it).
"""

import argparse
import json
import math
import statistics
import sys
import time

import numpy as np

from mjswim.models import beads

SIZES = (3, 10, 20, 60, 200)
QUICK_SIZES = (3, 10)
FIT_FROM = 20
#: The largest relative difference of MuJoCo's delta_x from the ode orbit's the benchmark calls
#: agreement (the extrapolated run's own error is ~1e-9 at N = 20; what remains is the servo's
#: finite stiffness, ~2e-6).
AGREEMENT_GOAL = 1e-4
#: CPU seconds a MuJoCo row's stepping takes, about (its periods are chosen from a probe).
MUJOCO_SECONDS = 0.5
#: Steps of a default ``mjswim simulate`` (20 periods, levels of 1000, 2000, 4000 steps).
SIMULATE_STEPS = 20 * (1000 + 2000 + 4000)


def chain(N: int):
    """The benchmark's swimmer (:func:`mjswim.models.beads.chain_spec` with its defaults)."""
    return beads.chain_spec(N)


_ORBITS: dict[int, object] = {}


def orbit(N: int):
    """The chain's ode orbit, computed once per N in this process (the MuJoCo route starts
    from it)."""
    if N not in _ORBITS:
        _ORBITS[N] = beads.periodic_orbit(chain(N))
    return _ORBITS[N]


def ode_route(N: int) -> dict:
    """The chain's periodic orbit by the default solver, timed in this process."""
    spec = chain(N)
    c0, t0 = time.process_time(), time.perf_counter()
    orb = beads.periodic_orbit(spec)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    _ORBITS[N] = orb
    s = orb.solver
    mult = orb.floquet_multipliers
    return {"seconds": seconds, "cpu_seconds": cpu,
            "newton_iterations": s.newton_iterations, "modes": s.modes,
            "gmres_iterations": s.linear_iterations,
            "unknowns": orb.solution.field.n * (2 * s.modes + 1),
            "delta_x": orb.delta_x, "work": orb.work,
            "floquet_max": float(np.max(np.abs(mult))) if len(mult) else None}


def _per_step(step, steps: int) -> float:
    """This thread's CPU seconds per step of ``step(steps)``."""
    t0 = time.thread_time()
    step(steps)
    return (time.thread_time() - t0) / steps


def mujoco_route(N: int) -> dict:
    """The chain's MuJoCo model, per step: the stepping loop, bare ``mj_step``, the mechanics
    alone (module docstring)."""
    import mujoco

    from mjswim import simulate
    from mjswim.engine import builder, runner
    from mjswim.engine.swimmer import start_state

    spec, orb = chain(N), orbit(N)
    sw, _, settings = simulate.swimmer_model(spec, None, orbit=orb)
    bare_model = builder.build(spec, None, stokes_number=sw.stokes_number, timestep=sw.timestep,
                               integrator=sw.integrator, implicit_drag=sw.implicit_drag,
                               force_path="python").model
    n = sw.steps_per_period

    def looped(steps):
        data = mujoco.MjData(sw.model)
        start_state(sw, data, orb, "orbit")
        runner.run(sw, data, runner.chunks(n, settings.samples_per_period, steps // n),
                   [runner.Recorder()])

    def bare(model):
        data = mujoco.MjData(model)     # the mechanics alone: at the file's configuration
        if model is sw.model:
            start_state(sw, data, orb, "orbit")

        def step(steps):
            mujoco.mj_step(model, data, nstep=steps)
        return step

    probe = _per_step(bare(sw.model), 20)
    periods = int(min(20, max(1, math.ceil(MUJOCO_SECONDS / (probe * n)))))
    steps = periods * n
    loop = _per_step(looped, steps)
    plain = _per_step(bare(sw.model), steps)
    mechanics = _per_step(bare(bare_model), steps)
    return {"seconds_per_step": loop, "bare_seconds_per_step": plain,
            "mechanics_seconds_per_step": mechanics, "over_bare": loop / plain,
            "plugins_ms_per_step": 1e3 * (plain - mechanics), "steps": steps,
            "simulate_seconds": loop * SIMULATE_STEPS, "layout": sw.layout,
            "integrator": sw.integrator, "force_path": sw.force_path,
            "implicit_drag": sw.implicit_drag}


#: name -> function(N) -> row.
ROUTES = {"ode": ode_route, "mujoco": mujoco_route}
#: name -> the row's entry whose median is kept and whose exponent in N is fitted.
COST = {"ode": "cpu_seconds", "mujoco": "seconds_per_step"}


def fitted_exponent(sizes, seconds, least: int = 0) -> float | None:
    """Slope of log(seconds) against log(N) over the sizes >= ``least`` (None for fewer than 2)."""
    pts = [(math.log(n), math.log(s)) for n, s in zip(sizes, seconds) if n >= least and s > 0]
    if len(pts) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def route_study(name: str, sizes, repeats: int) -> dict:
    cost = COST[name]
    rows = {}
    for N in sizes:
        runs = [ROUTES[name](N) for _ in range(repeats)]
        row = dict(runs[-1])
        row[cost] = statistics.median(r[cost] for r in runs)
        rows[N] = row
        print(f"  {name} N = {N:4d}: {cost} {row[cost]:.4g}  " +
              "  ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
                        for k, v in row.items() if k != cost), file=sys.stderr, flush=True)
    base = rows[sizes[0]][cost]
    for row in rows.values():
        row["cost_over_smallest"] = row[cost] / base
    costs = [rows[N][cost] for N in sizes]
    return {"cost": cost, "sizes": list(sizes), "rows": {str(N): rows[N] for N in sizes},
            "exponent": fitted_exponent(sizes, costs, FIT_FROM),
            "exponent_all": fitted_exponent(sizes, costs)}


def agreement_study(N: int, periods: int) -> dict:
    """The MuJoCo route's delta_x against the ode orbit's for the chain of N (module
    docstring)."""
    from mjswim.agreement import agreement
    from mjswim.simulate import simulate

    orb = orbit(N)
    c0, t0 = time.process_time(), time.perf_counter()
    res = simulate(chain(N), orbit=orb, periods=periods)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    ag = agreement(res)
    out = {"N": N, "periods": periods, "delta_x": res.delta_x, "reference_delta_x": orb.delta_x,
           "relative_error": ag.relative_error, "error_estimate": res.delta_x_error,
           "loop_error": ag.loop_error, "goal": AGREEMENT_GOAL,
           "passed": bool(abs(ag.relative_error) < AGREEMENT_GOAL), "steps": res.steps,
           "seconds": seconds, "cpu_seconds": cpu}
    print(f"  agreement N = {N}: MuJoCo delta_x {res.delta_x:.10e} (error estimate "
          f"{res.delta_x_error:.2g}), ode {orb.delta_x:.10e}: relative {ag.relative_error:.2g} "
          f"(goal {AGREEMENT_GOAL:g}), {res.steps} steps", file=sys.stderr, flush=True)
    return out


def solve_study(sizes) -> list[dict]:
    """One Newton system per N, dense against structured (module docstring)."""
    from mjswim.models import collocation as C
    from mjswim.models.periodic import CoMoving, one_blas_thread, orbit_tangents

    out = []
    for N in sizes:
        f = beads.BeadField(beads.BeadModel(chain(N)))
        modes = 16
        t, D = C.nodes(modes), C.differentiation_matrix(modes)
        u = 0.01 * np.random.default_rng(0).normal(size=(f.n, len(t)))
        F, J = CoMoving(f, np.zeros(1)).linearise(t, u)
        res = u @ D.T - F
        Gm = orbit_tangents(f, f.reference[:, None] + u)
        with one_blas_thread():
            t0 = time.perf_counter()
            dense = C._dense_correction(D, J, res, Gm)
            t1 = time.perf_counter()
            counts = {}
            fast = C.FourierPreconditioner(D, J, Gm).solve(-res, counts)
            t2 = time.perf_counter()
        row = {"N": N, "unknowns": f.n * len(t), "dense_s": t1 - t0, "structured_s": t2 - t1,
               "dense_over_structured": (t1 - t0) / (t2 - t1), "gmres_iterations": counts["gmres"],
               "relative_difference": float(np.max(np.abs(dense[0] - fast[0]))
                                            / np.max(np.abs(dense[0])))}
        print(f"  solve N = {N:4d} ({row['unknowns']} unknowns): dense {row['dense_s']:.3f} s, "
              f"structured {row['structured_s']:.3f} s ({row['dense_over_structured']:.1f} x), "
              f"{row['gmres_iterations']} GMRES iterations, corrections differ by "
              f"{row['relative_difference']:.1e}", file=sys.stderr, flush=True)
        out.append(row)
    return out


def trajectory_study(periods: int) -> dict:
    """Each integrator on four swimmers (module docstring)."""
    from mjswim.models.trajectory import METHODS
    from mjswim.swimmers import load_swimmer

    cases = {"triangle": (load_swimmer("triangle"), None),
             "tetrahedron": (load_swimmer("tetrahedron"), None),
             "table1": (load_swimmer("table1"), 0.7),
             "tetrahedron above a wall": (load_swimmer("tetrahedron").with_mobility("rpy-wall")
                                          .moved(np.eye(3), (0.0, 0.0, 1.0)), None)}
    out = {}
    for name, (spec, eps) in cases.items():
        rows = {}
        for method in METHODS:
            t0 = time.perf_counter()
            tr = beads.trajectory(spec, eps, periods, method=method, samples_per_period=4)
            rows[method] = {"seconds": time.perf_counter() - t0, "steps": tr.solver["steps"],
                            "rhs_evaluations": tr.solver["rhs_evaluations"],
                            "jacobian_evaluations": tr.solver["jacobian_evaluations"]}
        for row in rows.values():
            row["evaluations_over_lsoda"] = row["rhs_evaluations"] / rows["LSODA"]["rhs_evaluations"]
            row["seconds_over_lsoda"] = row["seconds"] / rows["LSODA"]["seconds"]
        out[name] = rows
        print(f"  trajectory {name}: " + "; ".join(
            f"{m} {r['seconds']:.2f} s, {r['steps']} steps, {r['rhs_evaluations']} rhs, "
            f"{r['jacobian_evaluations']} Jacobians ({r['evaluations_over_lsoda']:.1f} x LSODA's)"
            for m, r in rows.items()), file=sys.stderr, flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    ap.add_argument("--quick", action="store_true",
                    help=f"N = {' and '.join(map(str, QUICK_SIZES))} only, the agreement at N = 10 "
                         "over 4 periods (seconds)")
    ap.add_argument("--sizes", type=int, nargs="+", default=None,
                    help=f"chain sizes (default {' '.join(map(str, SIZES))})")
    ap.add_argument("--routes", nargs="*", choices=sorted(ROUTES), default=["ode", "mujoco"],
                    help="routes to time (none: --routes with no name)")
    ap.add_argument("--agreement-size", type=int, default=None, help="the agreement's chain (default 20)")
    ap.add_argument("--agreement-periods", type=int, default=None,
                    help="the agreement run's periods (default: mjswim simulate's, 20)")
    ap.add_argument("--no-agreement", action="store_true", help="leave the agreement out")
    ap.add_argument("--repeats", type=int, default=1, help="runs per row (the median is kept)")
    ap.add_argument("--solve", action="store_true", help="also dense against structured Newton solves")
    ap.add_argument("--solve-sizes", type=int, nargs="+", default=[5, 10, 20, 40, 60])
    ap.add_argument("--trajectory", action="store_true", help="also the integrators of trajectory()")
    ap.add_argument("--trajectory-periods", type=int, default=5)
    args = ap.parse_args()
    sizes = sorted(set(args.sizes or (QUICK_SIZES if args.quick else SIZES)))
    if sizes[0] < 2:
        ap.error(f"--sizes: a chain needs at least 2 spheres, not {sizes[0]}")
    a_size = args.agreement_size or (10 if args.quick else 20)
    from mjswim.settings import RunSettings

    a_periods = args.agreement_periods or (4 if args.quick else RunSettings().periods)
    if a_size < 2 or a_periods < 1:
        ap.error("--agreement-size must be at least 2 and --agreement-periods at least 1")
    out = {"swimmer": "mjswim.models.beads.chain_spec(N)", "quick": args.quick, "fit_from": FIT_FROM,
           "routes": {}}
    if args.routes:
        beads.periodic_orbit(chain(3))      # the first orbit's imports and caches, not timed
    for name in args.routes:
        study = route_study(name, sizes, args.repeats)
        out["routes"][name] = study
        exp = study["exponent"]
        print(f"{name}: cost exponent {exp:.2f} over N >= {FIT_FROM} "
              f"({study['exponent_all']:.2f} over all N); time over N = {sizes[0]}: " +
              ", ".join(f"N {N}: {study['rows'][str(N)]['cost_over_smallest']:.1f}" for N in sizes)
              if exp is not None else f"{name}: too few sizes for an exponent")
    if "mujoco" in out["routes"]:
        print("mujoco: loop over bare mj_step " + ", ".join(
            f"N {N}: {r['over_bare']:.2f}" for N, r in out["routes"]["mujoco"]["rows"].items()))
    if not args.no_agreement:
        out["agreement"] = agreement_study(a_size, a_periods)
        ag = out["agreement"]
        print(f"agreement N = {a_size}: MuJoCo's delta_x over the ode orbit's - 1 = "
              f"{ag['relative_error']:.2g} ({'within' if ag['passed'] else 'NOT within'} "
              f"{AGREEMENT_GOAL:g})")
    if args.solve:
        out["solve"] = solve_study(args.solve_sizes)
    if args.trajectory:
        out["trajectory"] = trajectory_study(args.trajectory_periods)
    if args.json:
        print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()

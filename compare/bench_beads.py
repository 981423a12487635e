"""The bead route at scale: a straight chain of N spheres, prescribed and spring arms alternating.

The swimmer is :func:`mjswim.models.beads.chain_spec` (N spheres of radius 0.05 on the x axis,
arms of rest length 0.5, prescribed arms of amplitude 0.05 a quarter period apart along the chain,
springs of stiffness 5; Oseen mobility), the one the tests use too.  For each N in --sizes and
each route in --routes, one row: the route's time in this process (median of --repeats) and its
own figures, and the ratio of its time to the smallest N's in the same run; per route the cost
exponent, the slope of log(time) against log(N) fitted over N >= 20 (where the O(N^2) mobility
work and the O((N d)^2 arms) products dominate the per-point Python overhead) and over all N.

Routes (``ROUTES``: a function of N giving the row; another route, such as the MuJoCo model's,
is one more entry):

* ``ode``: :func:`mjswim.models.beads.periodic_orbit` at its default settings (what
  ``mjswim ode --swimmer`` runs): seconds, Newton iterations, harmonics, GMRES iterations of the
  structured Newton solve (0 where the system is small enough to be solved dense), delta_x, W
  and the largest Floquet multiplier.

``--trajectory``: :func:`mjswim.models.beads.trajectory` of the triangle, the tetrahedron, Table
1's file (eps = 0.7) and the tetrahedron 1 above a wall (rpy-wall) over --trajectory-periods
periods at rtol 1e-10 by each integrator of ``trajectory.METHODS``: seconds, steps, rhs and
Jacobian evaluations, each over LSODA's (the measurement behind the default integrator).

``--solve``: for N in --solve-sizes, one Newton system of the chain's collocation (16
harmonics, at a perturbed start) solved as one dense matrix and by the structured solve
(:class:`mjswim.models.collocation.FourierPreconditioner`): the two times, their ratio, the
GMRES iterations and the relative difference of the corrections (the measurement behind
``collocation.DENSE_LIMIT``).

    python compare/bench_beads.py [--json] [--sizes 3 10 20 60 200] [--routes ode]
                                  [--repeats 1] [--solve [--solve-sizes 5 10 20 40 60]]
                                  [--trajectory [--trajectory-periods 5]]

With --json the last line of output is one JSON object with everything.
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
FIT_FROM = 20


def chain(N: int):
    """The benchmark's swimmer (:func:`mjswim.models.beads.chain_spec` with its defaults)."""
    return beads.chain_spec(N)


def ode_route(N: int) -> dict:
    """The chain's periodic orbit by the default solver, timed in this process."""
    spec = chain(N)
    t0 = time.perf_counter()
    orb = beads.periodic_orbit(spec)
    seconds = time.perf_counter() - t0
    s = orb.solver
    mult = orb.floquet_multipliers
    return {"seconds": seconds, "newton_iterations": s.newton_iterations, "modes": s.modes,
            "gmres_iterations": s.linear_iterations,
            "unknowns": orb.solution.field.n * (2 * s.modes + 1),
            "delta_x": orb.delta_x, "work": orb.work,
            "floquet_max": float(np.max(np.abs(mult))) if len(mult) else None}


#: name -> function(N) -> row (a dict with at least "seconds").
ROUTES = {"ode": ode_route}


def fitted_exponent(sizes, seconds, least: int = 0) -> float | None:
    """Slope of log(seconds) against log(N) over the sizes >= ``least`` (None for fewer than 2)."""
    pts = [(math.log(n), math.log(s)) for n, s in zip(sizes, seconds) if n >= least and s > 0]
    if len(pts) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def route_study(name: str, sizes, repeats: int) -> dict:
    rows = {}
    for N in sizes:
        runs = [ROUTES[name](N) for _ in range(repeats)]
        row = dict(runs[-1])
        row["seconds"] = statistics.median(r["seconds"] for r in runs)
        rows[N] = row
        print(f"  {name} N = {N:4d}: {row['seconds']:8.2f} s  " +
              "  ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
                        for k, v in row.items() if k != "seconds"), file=sys.stderr, flush=True)
    base = rows[sizes[0]]["seconds"]
    for row in rows.values():
        row["seconds_over_smallest"] = row["seconds"] / base
    secs = [rows[N]["seconds"] for N in sizes]
    return {"sizes": list(sizes), "rows": {str(N): rows[N] for N in sizes},
            "exponent": fitted_exponent(sizes, secs, FIT_FROM),
            "exponent_all": fitted_exponent(sizes, secs)}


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
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--routes", nargs="*", choices=sorted(ROUTES), default=["ode"],
                    help="routes to time (none: --routes with no name)")
    ap.add_argument("--repeats", type=int, default=1, help="runs per row (the median is kept)")
    ap.add_argument("--solve", action="store_true", help="also dense against structured Newton solves")
    ap.add_argument("--solve-sizes", type=int, nargs="+", default=[5, 10, 20, 40, 60])
    ap.add_argument("--trajectory", action="store_true", help="also the integrators of trajectory()")
    ap.add_argument("--trajectory-periods", type=int, default=5)
    args = ap.parse_args()
    sizes = sorted(set(args.sizes))
    out = {"swimmer": "mjswim.models.beads.chain_spec(N)", "routes": {}}
    for name in args.routes:
        study = route_study(name, sizes, args.repeats)
        out["routes"][name] = study
        exp = study["exponent"]
        print(f"{name}: cost exponent {exp:.2f} over N >= {FIT_FROM} "
              f"({study['exponent_all']:.2f} over all N); time over N = {sizes[0]}: " +
              ", ".join(f"N {N}: {study['rows'][str(N)]['seconds_over_smallest']:.1f}" for N in sizes)
              if exp is not None else f"{name}: too few sizes for an exponent")
    if args.solve:
        out["solve"] = solve_study(args.solve_sizes)
    if args.trajectory:
        out["trajectory"] = trajectory_study(args.trajectory_periods)
    if args.json:
        print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()

"""Periodic orbits of Tables 1 and 2 at eps = 0.7 for omega = 1e-4 ... 1e4: accuracy and cost.

For each table and omega in {1e-4, 1e-2, 1, 1e2, 1e4} (the physical swimmer of the table, so
Js, Jp, K, H ~ 1/omega):

* accuracy: delta_x (the exact mean), delta_x_paper (the paper's formula), W and the Floquet
  multipliers from the Fourier collocation
  solver at its default settings (A) and at twice the harmonics with 256 Radau steps for the
  multipliers (B), their differences (the convergence study), the shooting solver's values
  where it is accurate and their differences, and the leading order (delta_x approaches it at
  high omega: the rest is the eps^4 term, ~1e-8 of it at omega = 1e4).  Shooting is not run
  at omega = 1e-4 (stiff: minutes of LSODA per period map) and its delta_x is not accurate to
  1e-8 at omega = 1e4 (multipliers 0.9997 amplify the period map's integration error in the
  orbit, and the drift, 1e-12, carries it) nor at omega = 1e-2 (stiff; the drift moves with
  LSODA's tolerances): see SHOOTING_INACCURATE;
* cost: right-hand-side and Jacobian evaluations (per time point) and in-process time per
  orbit, the median of --repeats solves interleaved over the omegas (shooting: at omega = 1
  only, the other omegas once); ``speedup_at_omega_1`` (shooting over collocation, the smaller
  of the two tables) and ``cost_ratio_max_over_min`` (collocation over the five omegas, the
  larger of the two tables).

``--sweep``: ``mjswim sweep --route ode`` in process over omega x Js x Jp x K at --sweep-count
values each (10: 10^4 points) on 2 worker processes, its points per second over this
process's single-orbit rate.  ``--crosscheck``: ``crosscheck.compare_swimmer`` (full settings,
both tables) with the orbit solver's default swapped to shooting and as it is, alternated
--crosscheck-repeats times: the time ratio, and whether the printed tables are the same.

    python compare/bench_orbit.py [--json] [--repeats 5] [--sweep [--sweep-count 10]]
                                  [--crosscheck [--crosscheck-repeats 1]]

With --json the last line of output is one JSON object with everything.
"""

import argparse
import contextlib
import functools
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np

from mjswim.models import orbit as orbits
from mjswim.forcing import table_forcing
from mjswim.params import preset
from mjswim.models.reduced import periodic_orbit
from mjswim.settings import OrbitSettings
from mjswim.models.theory import leading_order

SHOOTING = OrbitSettings(solver="shooting")

OMEGAS = (1e-4, 1e-2, 1.0, 1e2, 1e4)
EPS = 0.7
SHOOTING_OMEGAS = (1e-2, 1.0, 1e2, 1e4)
_STIFF_DRIFT = ("stiff (rates ~40-700): the drift (~2e-8 per period) moves with LSODA's tolerances, "
                "by up to 3e-8 (relative) at rtol 1e-11 and 2e-9 at rtol 1e-12 and 1e-13")
_NEAR_ONE = ("the multipliers are 0.9997: the period map's integration error (rtol 1e-11) is "
             "amplified 1/(1 - mu) ~ 4e3 times in the orbit Newton converges to, and the drift "
             "(~1e-12, second order in the arms' 4e-4 motion) carries it: 5e-8 to 1e-7 (relative), "
             "4e-9 at rtol 1e-12")
#: Quantities the shooting solver does not give to 1e-8, and why (measured by rerunning it with
#: rtol 1e-11, 1e-12, 1e-13 and Newton tolerances 1e-10, 1e-12).
SHOOTING_INACCURATE = {
    1e-2: {"delta_x": _STIFF_DRIFT, "delta_x_paper": _STIFF_DRIFT},
    1e4: {"delta_x": _NEAR_ONE, "delta_x_paper": _NEAR_ONE},
}
NOT_RUN = {1e-4: "stiff (rates ~1e4): LSODA needs minutes per period map"}
VALUES = ("delta_x", "delta_x_paper", "work")


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _rel(a, b):
    return abs(a - b) / abs(b)


def _multiplier_diff(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def _orbit_row(orb, seconds):
    s = orb.solver
    return {"delta_x": orb.delta_x, "delta_x_paper": orb.delta_x_paper, "work": orb.work,
            "floquet_multipliers_abs": [float(abs(m)) for m in orb.floquet_multipliers],
            "rhs_evaluations": s.rhs_evaluations, "jacobian_evaluations": s.jacobian_evaluations,
            "newton_iterations": s.newton_iterations, "modes": s.modes, "seconds": seconds}


def table_study(variant: str, repeats: int) -> dict:
    base, forcing = preset(variant), table_forcing(variant)
    params = {w: base.at_frequency(w) for w in OMEGAS}
    col_times = {w: [] for w in OMEGAS}
    sh_times = []
    col = {}
    # interleaved: each repeat visits every omega, and the shooting solve at omega = 1
    for r in range(repeats):
        for w in OMEGAS:
            col[w], dt = _timed(lambda: periodic_orbit(params[w], forcing, EPS))
            col_times[w].append(dt)
        sh1, dt = _timed(lambda: periodic_orbit(params[1.0], forcing, EPS, settings=SHOOTING))
        sh_times.append(dt)
    rows = {}
    for w in OMEGAS:
        a = col[w]
        fine = OrbitSettings(modes=2 * a.solver.modes, tail_tol=1e-13, floquet_steps=256)
        b = periodic_orbit(params[w], forcing, EPS, settings=fine)
        th = leading_order(params[w], forcing)
        # (the leading order's delta_x_paper_per_eps2 is the paper's formula, delta_x_per_eps2 the
        # exact mean)
        lo = {"delta_x": th.delta_x_per_eps2 * EPS**2, "delta_x_paper": th.delta_x_paper_per_eps2 * EPS**2,
              "work": th.work_per_eps2 * EPS**2}
        row = {"omega": w,
               "collocation": {**_orbit_row(a, statistics.median(col_times[w])), "seconds_all": col_times[w]},
               "collocation_fine": {**_orbit_row(b, None), "settings": fine.as_dict()},
               "convergence": {**{k: _rel(getattr(a, k), getattr(b, k)) for k in VALUES},
                               "floquet_abs": _multiplier_diff(a.floquet_multipliers, b.floquet_multipliers)},
               "leading_order": lo,
               "relative_to_leading_order": {k: getattr(a, k) / lo[k] - 1 for k in VALUES}}
        if w in SHOOTING_OMEGAS:
            if w == 1.0:
                sh, seconds = sh1, statistics.median(sh_times)
            else:
                sh, seconds = _timed(lambda: periodic_orbit(params[w], forcing, EPS, settings=SHOOTING))
            diff = {k: _rel(getattr(a, k), getattr(sh, k)) for k in VALUES}
            diff["floquet_abs"] = _multiplier_diff(a.floquet_multipliers, sh.floquet_multipliers)
            row["shooting"] = {**_orbit_row(sh, seconds), "differences": diff,
                               "inaccurate": SHOOTING_INACCURATE.get(w, {})}
            if w == 1.0:
                row["shooting"]["seconds_all"] = sh_times
        else:
            row["shooting"] = {"not_run": NOT_RUN[w]}
        rows[str(w)] = row
    col_med = [rows[str(w)]["collocation"]["seconds"] for w in OMEGAS]
    checks = {
        "convergence_max": max(max(r["convergence"][k] for k in VALUES) for r in rows.values()),
        "floquet_convergence_max": max(r["convergence"]["floquet_abs"] for r in rows.values()),
        "shooting_max": max(max(v for k, v in r["shooting"]["differences"].items()
                                if k not in r["shooting"]["inaccurate"])
                            for r in rows.values() if "differences" in r["shooting"]),
    }
    return {"variant": variant, "eps": EPS, "rows": rows, "checks": checks,
            "speedup_at_omega_1": statistics.median(sh_times) / rows["1.0"]["collocation"]["seconds"],
            "cost_ratio_max_over_min": max(col_med) / min(col_med),
            "evaluation_ratio_max_over_min": (
                max(rows[str(w)]["collocation"]["jacobian_evaluations"] for w in OMEGAS)
                / min(rows[str(w)]["collocation"]["jacobian_evaluations"] for w in OMEGAS))}


def print_table(study: dict) -> None:
    print(f"\n{study['variant']}, eps = {EPS}: collocation (A: default, B: 2x harmonics, 256 Radau "
          "steps), shooting where run")
    print(f"{'omega':>7} {'delta_x (A)':>16} {'|A-B| rel':>9} {'|A-sh| rel':>10} {'LO rel':>9} "
          f"{'W (A)':>12} {'|A-B| rel':>9} {'max|mult| (A)':>13} {'|A-B| mult':>10} {'|A-sh| mult':>11} "
          f"{'modes':>5} {'Jac ev':>6} {'ms (A)':>7} {'ms (sh)':>8}")
    for r in study["rows"].values():
        a, c, sh = r["collocation"], r["convergence"], r["shooting"]
        d = sh.get("differences", {})
        dx_sh = "n/a" if "delta_x" in sh.get("inaccurate", {}) or not d else f"{d['delta_x']:.1e}"
        print(f"{r['omega']:7g} {a['delta_x']:16.9e} {c['delta_x']:9.1e} {dx_sh:>10} "
              f"{r['relative_to_leading_order']['delta_x']:9.1e} {a['work']:12.6e} {c['work']:9.1e} "
              f"{max(a['floquet_multipliers_abs']):13.6g} {c['floquet_abs']:10.1e} "
              f"{(format(d['floquet_abs'], '.1e') if d else 'n/a'):>11} {a['modes']:5d} "
              f"{a['jacobian_evaluations']:6d} {1e3 * a['seconds']:7.2f} "
              f"{(format(1e3 * sh['seconds'], '.1f') if 'seconds' in sh else 'n/a'):>8}")
        for k, why in sh.get("inaccurate", {}).items():
            print(f"        shooting {k} at omega = {r['omega']:g} not accurate: {why}")
        if "not_run" in sh:
            print(f"        shooting not run at omega = {r['omega']:g}: {sh['not_run']}")
    print(f"  speed-up at omega = 1 (shooting / collocation, medians): {study['speedup_at_omega_1']:.1f}; "
          f"collocation cost max / min over omega: {study['cost_ratio_max_over_min']:.2f} "
          f"(evaluations: {study['evaluation_ratio_max_over_min']:.2f})")


def sweep_study(count: int, workers: int = 2) -> dict:
    from mjswim.studies.sweep import Sweep, parse_axis, run_sweep

    axes = [parse_axis(f"omega=0.1:10:{count}", ["omega"]), parse_axis(f"Js=2:8:{count}"),
            parse_axis(f"Jp=1.5:6:{count}"), parse_axis(f"K=1:4:{count}")]
    base, forcing = preset("two-muscle"), table_forcing("two-muscle")
    singles = [_timed(lambda: periodic_orbit(base, forcing, EPS))[1] for _ in range(7)]
    single = statistics.median(singles)
    with tempfile.TemporaryDirectory() as tmp:
        res = run_sweep(Sweep("ode", "two-muscle"), axes, Path(tmp) / "sweep.csv", workers=workers,
                        progress=True)
    rate = res.computed / res.wall_s
    return {"points": res.total, "workers": workers, "wall_s": res.wall_s, "failed": res.failed,
            "points_per_second": rate, "single_orbit_seconds": single,
            "single_orbit_rate": 1.0 / single, "rate_over_single_orbit_rate": rate * single,
            "grid": [a.as_dict() for a in axes]}


def crosscheck_study(repeats: int) -> dict:
    from mjswim.studies.crosscheck import Settings, compare_swimmer, table_swimmers
    from mjswim.outputs.report import budget_table, routes_table

    settings = Settings.make(False)
    # crosscheck has no solver switch: swap the default of every orbit it solves (periodic_orbit,
    # reduced.continuation, the MuJoCo runs' starts: all made in mjswim.models.orbit) for
    # shooting, which is what it ran before.
    shooting = functools.partial(OrbitSettings, solver="shooting")
    times = {"collocation": [], "shooting": []}
    tables = {}
    for r in range(repeats):
        for solver in ("collocation", "shooting"):
            patch = (mock.patch.object(orbits, "OrbitSettings", shooting) if solver == "shooting"
                     else contextlib.nullcontext())
            with patch:
                t = time.perf_counter()
                comps = [compare_swimmer(p, f, e, settings) for p, f, e in table_swimmers()]
                times[solver].append(time.perf_counter() - t)
            tables[solver] = [line for c in comps for line in routes_table(c) + budget_table(c)]
            print(f"  crosscheck ({solver} orbits): {times[solver][-1]:.1f} s", file=sys.stderr)
    same = tables["collocation"] == tables["shooting"]
    diff = [(a, b) for a, b in zip(tables["collocation"], tables["shooting"]) if a != b]
    return {"seconds": times, "ratio_shooting_over_collocation":
            statistics.median(times["shooting"]) / statistics.median(times["collocation"]),
            "same_printed_tables": same, "differing_lines": diff[:10]}


def beads_study() -> dict:
    """The general bead route and the passive arm: cost and accuracy of both solvers as the
    swimmer stiffens (in-process seconds per orbit, one solve each; shooting only where it
    finishes in seconds)."""
    import dataclasses

    from mjswim.engine.multibody import Stroke
    from mjswim.models import beads
    from mjswim.models.passive_arm import PassiveArmParams
    from mjswim.models.passive_arm import periodic_orbit as passive_orbit
    from mjswim.simulate import stroke_reference
    from mjswim.swimmers import load_swimmer, swimmer_from_dict

    shooting = SHOOTING

    def timed(fn, *a, **kw):
        t0 = time.perf_counter()
        r = fn(*a, **kw)
        return r, time.perf_counter() - t0

    def slowed(omega):
        data = load_swimmer("table1").as_dict()
        for arm in data["arms"]:
            for key in ("Js", "Jp", "K"):
                arm[key] /= omega
        return swimmer_from_dict(data)

    out = {"table1_file": [], "passive_arm": []}
    f = table_forcing("two-muscle")
    for omega in (1.0, 0.1, 1e-2, 1e-3, 1e-4):
        ref = periodic_orbit(preset("two-muscle").at_frequency(omega), f, EPS)
        orb, sec = timed(beads.periodic_orbit, slowed(omega), EPS)
        row = {"omega": omega, "collocation_s": sec, "rhs_evaluations": orb.solver.rhs_evaluations,
               "jacobian_evaluations": orb.solver.jacobian_evaluations, "delta_x": orb.delta_x,
               "relative_to_reduced": abs(orb.delta_x / ref.delta_x - 1),
               "absolute_to_reduced": abs(orb.delta_x - ref.delta_x),
               "work_relative_to_reduced": abs(orb.work / ref.work - 1)}
        if omega >= 0.1:       # shooting: seconds at 0.1, not finished after 300 s at 0.01
            sh, sec = timed(beads.periodic_orbit, slowed(omega), EPS, settings=shooting)
            row.update(shooting_s=sec, shooting_relative_to_reduced=abs(sh.delta_x / ref.delta_x - 1))
        out["table1_file"].append(row)
    ng = load_swimmer("najafi-golestanian")
    for mobility in ("oseen", "rpy"):
        orb = beads.periodic_orbit(ng, mobility=mobility)
        sh = beads.periodic_orbit(ng, mobility=mobility, settings=shooting)
        out[f"najafi_golestanian_{mobility}_relative_to_quadrature"] = abs(
            orb.delta_x / stroke_reference(Stroke(), mobility) - 1)
        out[f"najafi_golestanian_{mobility}_shooting_relative_to_quadrature"] = abs(
            sh.delta_x / stroke_reference(Stroke(), mobility) - 1)
    for H in (0.05, 1.592, 200.0, 2e4, 2e6):
        p = dataclasses.replace(PassiveArmParams(), H=H)
        orb, sec = timed(passive_orbit, p)
        fine = passive_orbit(p, settings=OrbitSettings(modes=64, floquet_steps=256, tail_tol=1e-13))
        row = {"H": H, "collocation_s": sec,
               "rhs_evaluations": orb.solver.rhs_evaluations + orb.solver.jacobian_evaluations,
               "convergence": abs(orb.delta_x / fine.delta_x - 1)}
        if H <= 200:
            sh, sec = timed(passive_orbit, p, settings=shooting)
            row.update(shooting_s=sec, shooting_relative=abs(sh.delta_x / orb.delta_x - 1))
        out["passive_arm"].append(row)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="end with one JSON line holding everything")
    ap.add_argument("--repeats", type=int, default=5, help="timed solves per omega (default %(default)s)")
    ap.add_argument("--sweep", action="store_true", help="also the 10^4-point sweep (~1 min)")
    ap.add_argument("--sweep-count", type=int, default=10, help="values per swept input (default %(default)s)")
    ap.add_argument("--crosscheck", action="store_true", help="also time the full crosscheck both ways (~1 min)")
    ap.add_argument("--crosscheck-repeats", type=int, default=1)
    ap.add_argument("--beads", action="store_true",
                    help="also the bead route (Table 1's file slowed to omega = 1 ... 1e-4) and the "
                         "passive arm (H = 0.05 ... 2e6), both solvers (~15 s)")
    args = ap.parse_args()
    out = {"eps": EPS, "omegas": list(OMEGAS), "orbit_settings": OrbitSettings().as_dict(),
           "tables": {}}
    for variant in ("two-muscle", "muscle-spring"):
        study = table_study(variant, args.repeats)
        out["tables"][variant] = study
        print_table(study)
    studies = out["tables"].values()
    out["speedup_at_omega_1"] = min(s["speedup_at_omega_1"] for s in studies)
    out["cost_ratio_max_over_min"] = max(s["cost_ratio_max_over_min"] for s in studies)
    out["accuracy"] = {k: max(s["checks"][k] for s in studies) for k in
                       ("convergence_max", "floquet_convergence_max", "shooting_max")}
    # the goal of the earlier benchmark, kept: omega = 100 costs at most twice omega = 1
    # (evaluation counts, deterministic), now for the collocation solver
    t1 = out["tables"]["two-muscle"]["rows"]
    ratio = t1["100.0"]["collocation"]["jacobian_evaluations"] / t1["1.0"]["collocation"]["jacobian_evaluations"]
    print(f"\nspeedup_at_omega_1 {out['speedup_at_omega_1']:.1f} (goal >= 15), cost_ratio_max_over_min "
          f"{out['cost_ratio_max_over_min']:.2f} (goal <= 3); largest relative difference A-B "
          f"{out['accuracy']['convergence_max']:.1e}, A-shooting {out['accuracy']['shooting_max']:.1e} "
          f"(goal 1e-8), multipliers A-B {out['accuracy']['floquet_convergence_max']:.1e}")
    print(f"ratio omega=100 / omega=1: {ratio:.2f}  (Jacobian evaluations of the collocation solver; goal <= 2)")
    if args.sweep:
        out["sweep"] = sweep_study(args.sweep_count)
        s = out["sweep"]
        print(f"sweep --route ode, {s['points']} points on {s['workers']} processes: {s['wall_s']:.1f} s, "
              f"{s['points_per_second']:.0f} points/s = {s['rate_over_single_orbit_rate']:.2f} x the "
              f"single-orbit rate ({s['single_orbit_rate']:.0f}/s); {s['failed']} failed")
    if args.crosscheck:
        out["crosscheck"] = crosscheck_study(args.crosscheck_repeats)
        c = out["crosscheck"]
        print(f"crosscheck: shooting / collocation {c['ratio_shooting_over_collocation']:.2f} "
              "(the orbit solver's share alone: the issue's 3x is against the previous release, "
              "whose MuJoCo route was also slower; compare/README.md), same printed tables: "
              f"{c['same_printed_tables']}")
    if args.beads:
        out["beads"] = b = beads_study()
        print("\nbead route, Table 1's file slowed to omega (Js, Jp, K / omega):")
        for r in b["table1_file"]:
            shoot = (f", shooting {r['shooting_s']:.2f} s ({r['shooting_relative_to_reduced']:.1e})"
                     if "shooting_s" in r else ", shooting not run (minutes)")
            print(f"  omega {r['omega']:g}: collocation {r['collocation_s']:.2f} s, delta_x vs the "
                  f"reduced model {r['relative_to_reduced']:.1e} ({r['absolute_to_reduced']:.1e} "
                  f"absolute), W {r['work_relative_to_reduced']:.1e}{shoot}")
        print(f"  Najafi-Golestanian file against the quadrature: oseen "
              f"{b['najafi_golestanian_oseen_relative_to_quadrature']:.1e}, rpy "
              f"{b['najafi_golestanian_rpy_relative_to_quadrature']:.1e} (shooting: oseen "
              f"{b['najafi_golestanian_oseen_shooting_relative_to_quadrature']:.1e}, rpy "
              f"{b['najafi_golestanian_rpy_shooting_relative_to_quadrature']:.1e})")
        print("passive arm:")
        for r in b["passive_arm"]:
            shoot = (f", shooting {r['shooting_s']:.2f} s (differs {r['shooting_relative']:.1e})"
                     if "shooting_s" in r else "")
            print(f"  H {r['H']:g}: collocation {r['collocation_s']:.3f} s, {r['rhs_evaluations']} "
                  f"evaluations, converged to {r['convergence']:.1e}{shoot}")
    if args.json:
        print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()

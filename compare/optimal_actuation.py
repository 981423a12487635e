"""Optimal first-harmonic actuation for both swimmers, checked with the reduced ODE and MuJoCo.

At leading order delta_x = eps^2 x^T D x and W = eps^2 x^T W x in x = (a~1, b~1, a~2, b~2)
(muscle-spring: (a~2, b~2)); see mjswim/studies/actuation.py.  For each table this prints D, W, and
the optima: unit norm (max |delta_x|, max eta), min zeta (any norm), and under the paper's
constraint |a~_j| + |b~_j| <= 1, next to the paper's forcing (raw, and scaled to unit norm).
Then every forcing is run through the reduced ODE (steady orbit) at eps = 0.1 and 0.7, and
through MuJoCo (mjswim.simulate.simulate, extrapolated to St -> 0) unless --no-mujoco.
Each forcing's gain over the paper's (|delta_x| and eta ratios) is given at two levels, labelled:
the leading order (ratios of the eps^2 coefficients, the eps -> 0 limit) and the reduced ODE at
that eps, both by the paper's velocity formula (D; the orbit's delta_x_paper, eta_paper); the
orbit's delta_x, the exact mean, is what MuJoCo's centroid is compared with.  Writes the table
as CSV (--out).

    python compare/optimal_actuation.py [--out compare/out/optimal_actuation.csv] [--no-mujoco]
"""

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from mjswim.studies.actuation import (coefficients_of, constrained_optimum, evaluate, forcing_of, gains,
                              max_displacement, max_efficiency, min_zeta, quadratic_forms)
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2
from mjswim.models.reduced import periodic_orbit

EPS = (0.1, 0.7)


def candidates(Q, variant):
    paper = coefficients_of(table_forcing(variant), variant)
    return [
        ("paper", evaluate(Q, paper, "paper (Table)")),
        ("paper_unit", evaluate(Q, paper / np.linalg.norm(paper), "paper scaled to |x| = 1")),
        ("max_dx_unit", max_displacement(Q)),
        ("max_eta_unit", max_efficiency(Q)),
        ("min_zeta_unit", min_zeta(Q)),
        ("max_dx_L1", constrained_optimum(Q, "delta_x")),
        ("max_eta_L1", constrained_optimum(Q, "eta")),
    ]


def ode(params, x, eps):
    try:
        orb = periodic_orbit(params, forcing_of(x, params.variant), eps)
        return orb, ""
    except Exception as err:   # a collision is a result here, not a failure of the study
        return None, f"{type(err).__name__}: {str(err)[:70]}"


def mujoco(params, x, eps, orbit):
    try:
        from mjswim.cases import paper_case
        from mjswim.simulate import simulate
    except ImportError as err:
        return math.nan, f"MuJoCo route unavailable: {err}"
    try:
        res = simulate(paper_case(params, forcing_of(x, params.variant), eps).spec, eps, orbit=orbit)
        return res.delta_x, ""
    except Exception as err:
        return math.nan, f"{type(err).__name__}: {str(err)[:70]}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="compare/out/optimal_actuation.csv")
    ap.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo runs")
    args = ap.parse_args()
    np.set_printoptions(precision=5, suppress=True, linewidth=120)
    rows = []
    for params in (table1(), table2()):
        v = params.variant
        Q = quadratic_forms(params)
        print(f"\n=== {v}: x = ({', '.join(Q.names)}) ===")
        print("D (delta_x / eps^2, paper's velocity formula):\n", Q.D)
        print("eigenvalues of D:", np.linalg.eigvalsh(Q.D))
        print("W (work / eps^2):\n", Q.W)
        print("eigenvalues of W:", np.linalg.eigvalsh(Q.W))
        cands = candidates(Q, v)
        paper_x = cands[0][1].x
        lo_gain = {name: gains(Q, opt.x, paper_x) for name, opt in cands}
        print(f"\n{'forcing':15s} {'x':>36s} {'|x|':>6s} {'dx/eps^2':>11s} {'W/eps^2':>9s} "
              f"{'eta/eps^2':>10s} {'zeta':>7s}  gain over the paper's, leading order (eps -> 0)")
        for name, opt in cands:
            xs = "(" + ", ".join(f"{c:+.4f}" for c in opt.x) + ")"
            g = lo_gain[name]
            print(f"{name:15s} {xs:>36s} {opt.norm:6.3f} {opt.delta_x_per_eps2:+11.4e} "
                  f"{opt.work_per_eps2:9.4f} {opt.eta_per_eps2:10.3e} {opt.zeta:7.2f}  "
                  f"x{g['delta_x']:5.2f} |dx|, x{g['eta']:5.2f} eta")
        for eps in EPS:
            print(f"\n  reduced ODE{'' if args.no_mujoco else ' and MuJoCo'} at eps = {eps}")
            ref_dx = ref_eta = None
            for name, opt in cands:
                orb, err = ode(params, opt.x, eps)
                row = {"variant": v, "forcing": name, "eps": eps,
                       **{f"x_{n}": c for n, c in zip(Q.names, opt.x)}, "norm": opt.norm,
                       "theory_delta_x": opt.delta_x_per_eps2 * eps**2,
                       "theory_eta": opt.eta_per_eps2 * eps**2,
                       "ode_delta_x_paper": math.nan, "ode_delta_x": math.nan, "ode_work": math.nan,
                       "ode_eta_paper": math.nan, "ode_zeta_paper": math.nan, "mujoco_delta_x": math.nan,
                       "gain_delta_x_leading_order": lo_gain[name]["delta_x"],
                       "gain_eta_leading_order": lo_gain[name]["eta"],
                       "gain_delta_x_ode": math.nan, "gain_eta_ode": math.nan, "error": err}
                if orb is not None:
                    # the paper's formula, as the leading order's D (theory_*): its gains
                    row.update(ode_delta_x_paper=orb.delta_x_paper, ode_delta_x=orb.delta_x,
                               ode_work=orb.work, ode_eta_paper=orb.eta_paper,
                               ode_zeta_paper=orb.zeta_paper)
                    if not args.no_mujoco:
                        row["mujoco_delta_x"], mj_err = mujoco(params, opt.x, eps, orb)
                        row["error"] = mj_err
                if name == "paper":
                    ref_dx, ref_eta = row["ode_delta_x_paper"], row["ode_eta_paper"]
                gain = ""
                if ref_dx:
                    row.update(gain_delta_x_ode=abs(row["ode_delta_x_paper"] / ref_dx),
                               gain_eta_ode=row["ode_eta_paper"] / ref_eta)
                    gain = (f"gain: ODE at eps = {eps} x{row['gain_delta_x_ode']:5.2f} |dx|, "
                            f"x{row['gain_eta_ode']:5.2f} eta; leading order x{lo_gain[name]['delta_x']:5.2f}, "
                            f"x{lo_gain[name]['eta']:5.2f}")
                print(f"  {name:15s} ode dx {row['ode_delta_x_paper']:+.5e} (theory {row['theory_delta_x']:+.5e}) "
                      f"eta {row['ode_eta_paper']:.3e} zeta {row['ode_zeta_paper']:7.2f}  "
                      f"mujoco dx {row['mujoco_delta_x']:+.5e} (ode exact mean {row['ode_delta_x']:+.5e})"
                      f"  {gain} {row['error']}")
                rows.append(row)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    names = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k)
                   if k in rows[0] else 99)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=names, restval="")
        w.writeheader()
        w.writerows(rows)
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()

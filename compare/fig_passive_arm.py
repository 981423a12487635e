"""The 2015 paper's main result: net displacement of the passive-arm swimmer against the spring
stiffness H (Montino & DeSimone, Eur. Phys. J. E 38, 42): its sign (which arm leads) and its
optimum.

For H on a log grid: the leading order in d2 (paper's velocity formula V_0 and the exact Oseen
mean), the one-state ODE's periodic orbit (both velocities, and the exact mean under RPY), and at
a few H the general bead model on the same swimmer as a cross-check.  The optimum H is found on
the ODE (bounded search in log H) and compared with the leading-order H_opt (kappa = 1).
Writes passive_arm.csv and passive_arm.png to --out.

    python compare/fig_passive_arm.py [--quick] [--d2 0.1] [--alpha 0.1] [--lambda1 0.5] [--out compare/out]
"""

import argparse
import csv
import math
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from mjswim.models import beads
from mjswim.models.passive_arm import PassiveArmParams, leading_order, periodic_orbit, swimmer_spec


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a coarse grid (a few seconds)")
    ap.add_argument("--d2", type=float, default=PassiveArmParams.d2)
    ap.add_argument("--alpha", type=float, default=PassiveArmParams.alpha)
    ap.add_argument("--lambda1", type=float, default=PassiveArmParams.lambda1)
    ap.add_argument("--out", default="compare/out")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = PassiveArmParams(alpha=args.alpha, lambda1=args.lambda1, d2=args.d2)

    Hs = np.geomspace(0.05, 200.0, 7 if args.quick else 41)
    check_at = {float(Hs[len(Hs) // 3])} if args.quick else {float(Hs[len(Hs) // 3]), float(Hs[2 * len(Hs) // 3])}
    rows = []
    for H in Hs:
        p = base.with_H(float(H))
        th = leading_order(p).at_d2()
        o, r = periodic_orbit(p, "oseen"), periodic_orbit(p, "rpy")
        bead = beads.periodic_orbit(swimmer_spec(p)).delta_x if float(H) in check_at else math.nan
        # (delta_x is the exact mean, delta_x_paper V_0, in the leading order and the orbit alike;
        # the columns keep their names: theory/ode_delta_x V_0, *_oseen the exact mean)
        rows.append({"H": float(H), "theory_delta_x": th["delta_x_paper"],
                     "theory_delta_x_oseen": th["delta_x"], "ode_delta_x": o.delta_x_paper,
                     "ode_delta_x_oseen": o.delta_x, "ode_delta_x_rpy": r.delta_x,
                     "beads_delta_x_oseen": bead, "work": o.work,
                     "floquet_multiplier": float(o.floquet_multipliers[0].real)})

    th0 = leading_order(base)
    best = minimize_scalar(lambda s: periodic_orbit(base.with_H(math.exp(s))).delta_x,
                           bounds=(math.log(Hs[0]), math.log(Hs[-1])), method="bounded",
                           options={"xatol": 1e-5})
    H_num = math.exp(best.x)
    path = out / "passive_arm.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    signs = {np.sign(row[k]) for row in rows for k in ("theory_delta_x", "theory_delta_x_oseen",
                                                       "ode_delta_x", "ode_delta_x_oseen",
                                                       "ode_delta_x_rpy")}
    cross = [abs(row["beads_delta_x_oseen"] / row["ode_delta_x_oseen"] - 1)
             for row in rows if not math.isnan(row["beads_delta_x_oseen"])]
    print(f"passive-arm swimmer, alpha = {base.alpha:g}, lambda1 = {base.lambda1:g}, d2 = {base.d2:g}")
    print(f"  leading order: H_opt = {th0.H_opt:.6g} (kappa = 1), delta_x there = "
          f"{th0.delta_x_opt_per_d2sq * base.d2**2:.6e} (exact Oseen mean), "
          f"{th0.delta_x_paper_opt_per_d2sq * base.d2**2:.6e} (paper's V_0)")
    print(f"  ODE at d2 = {base.d2:g}: H_opt = {H_num:.6g}, delta_x there = {best.fun:.6e} "
          f"(shift of the optimum {H_num / th0.H_opt - 1:+.2%})")
    if signs == {-1.0}:
        print(f"  delta_x < 0 at every H from {Hs[0]:g} to {Hs[-1]:g}, every route: the swimmer "
              "moves towards sphere 1, with the passive arm ahead")
    else:
        print(f"  signs of delta_x over the grid: {sorted(signs)}")
    print(f"  general bead model against the ODE at H = {sorted(check_at)}: largest relative "
          f"difference {max(cross):.1e}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    col = lambda k: np.array([-row[k] for row in rows])  # noqa: E731  (plotted as -delta_x > 0)
    ax.loglog(Hs, col("ode_delta_x_oseen"), "-", color="C0", label="ODE, exact Oseen mean")
    ax.loglog(Hs, col("ode_delta_x"), "-", color="C1", label="ODE, paper's velocity V_0")
    ax.loglog(Hs, col("ode_delta_x_rpy"), "-", color="C2", label="ODE, RPY")
    ax.loglog(Hs, col("theory_delta_x_oseen"), "--", color="C0", label="leading order, Oseen")
    ax.loglog(Hs, col("theory_delta_x"), "--", color="C1", label="leading order, V_0")
    beads_pts = [(row["H"], -row["beads_delta_x_oseen"]) for row in rows
                 if not math.isnan(row["beads_delta_x_oseen"])]
    ax.plot(*zip(*beads_pts), "ko", ms=5, label="bead model (general route)")
    ax.axvline(th0.H_opt, color="0.5", lw=0.8, ls=":")
    ax.annotate(f"H_opt = {th0.H_opt:.3g}", (th0.H_opt, ax.get_ylim()[0]), xytext=(4, 8),
                textcoords="offset points", fontsize=8, color="0.3")
    ax.set_xlabel("spring stiffness H = h / (mu omega l)")
    ax.set_ylabel("-delta_x per period (body lengths)")
    lead = "passive arm ahead at every H" if signs == {-1.0} else "sign of delta_x changes"
    ax.set_title(f"{lead} (d2 = {base.d2:g}, alpha = {base.alpha:g})", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    png = out / "passive_arm.png"
    fig.savefig(png, dpi=120)
    print(png, path)


if __name__ == "__main__":
    main()

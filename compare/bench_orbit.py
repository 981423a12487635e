"""Cost of the steady periodic orbit against the actuation frequency.

For omega in {0.1, 1, 10, 100} (Table 1's physical swimmer, Js, Jp, K ~ 1/omega), counts the
right-hand-side evaluations that Newton on the period map needs to reach the orbit to 1e-10,
and, for contrast, the periods that plain relaxation from rest would need (from the slowest
Floquet multiplier).  Goal: omega = 100 costs at most twice omega = 1.

    python compare/bench_orbit.py [--variant two-muscle|muscle-spring] [--eps 0.7]
"""

import argparse
import math

import numpy as np

from mjswim.forcing import table_forcing
from mjswim.params import preset
from mjswim.reduced import periodic_orbit


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", default="two-muscle", choices=("two-muscle", "muscle-spring"))
    ap.add_argument("--eps", type=float, default=0.7)
    args = ap.parse_args()
    base, forcing = preset(args.variant), table_forcing(args.variant)
    costs = {}
    print(f"{args.variant}, eps = {args.eps}, tolerance 1e-10 on the period map")
    print(f"{'omega':>7} {'Newton it':>10} {'RHS evals':>10} {'max|mult|':>10} {'relaxation periods':>19}")
    for omega in (0.1, 1.0, 10.0, 100.0):
        orb = periodic_orbit(base.at_frequency(omega), forcing, args.eps, tol=1e-10)
        rho = float(np.max(np.abs(orb.floquet_multipliers)))
        relax = math.log(1e-10) / math.log(rho) if 0 < rho < 1 else math.inf
        costs[omega] = orb.rhs_evaluations
        print(f"{omega:7g} {orb.newton_iterations:10d} {orb.rhs_evaluations:10d} {rho:10.4g} {relax:19.1f}")
    print(f"ratio omega=100 / omega=1: {costs[100.0] / costs[1.0]:.2f}  (goal <= 2)")


if __name__ == "__main__":
    main()

"""Where the paper's linear muscle is physically realisable, for both spans of the muscle.

The series spring and the contractile element of a muscle arm must both keep a positive length
on the steady orbit (mjswim.models.orbit.rest_length_split).  The muscle spans either the distance
between the sphere centres, L (``centres``, what the MuJoCo model's node spans and what the
figures shade), or only the gap between the sphere surfaces, L - 2 alpha (``surfaces``,
stricter).  For Table 1 and Table 2 this bisects

* the eps above which no rest-length split works (omega = 1), and
* at eps = 0.7, the frequencies omega (physical constants fixed, Params.at_frequency) where a
  split exists, scanning a log grid and bisecting every change of verdict,

to --tol (relative in omega, absolute in eps), and writes a CSV.  The numbers are quoted in
ERRATA.md and checked in tests/test_paper_formulas.py.

    python compare/realisability.py [--tol 1e-4] [--out compare/out/realisability.csv]
"""

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from mjswim.forcing import table_forcing
from mjswim.params import TABLE_EPS, table1, table2
from mjswim.models.reduced import periodic_orbit
from mjswim.settings import SPANS


def realisable(params, eps, span):
    return periodic_orbit(params, table_forcing(params.variant), eps).realisable_with(span)


def bisect(ok, good, bad, tol, log=False):
    """The boundary between ``good`` (ok is True) and ``bad`` (False), to ``tol``."""
    while (abs(math.log(bad / good)) if log else abs(bad - good)) > tol:
        mid = math.sqrt(good * bad) if log else 0.5 * (good + bad)
        good, bad = (mid, bad) if ok(mid) else (good, mid)
    return good, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--out", default="compare/out/realisability.csv")
    args = ap.parse_args()
    rows = []
    omegas = np.geomspace(0.05, 20.0, 25)
    for params in (table1(), table2()):
        v = params.variant
        for span in SPANS:
            lo, hi = bisect(lambda e: realisable(params, e, span), 0.1, 1.2, args.tol)
            print(f"{v:13s} span {span:8s}: realisable for eps <= {lo:.5f}, not above {hi:.5f} (omega = 1)")
            rows.append({"variant": v, "span": span, "quantity": "eps_max", "low": lo, "high": hi})
            verdict = [realisable(params.at_frequency(w), TABLE_EPS, span) for w in omegas]
            edges = []
            for k in range(len(omegas) - 1):
                if verdict[k] != verdict[k + 1]:
                    g, b = (omegas[k], omegas[k + 1]) if verdict[k] else (omegas[k + 1], omegas[k])
                    g, b = bisect(lambda w: realisable(params.at_frequency(w), TABLE_EPS, span), g, b,
                                  args.tol, log=True)
                    edges.append((g, b))
                    rows.append({"variant": v, "span": span, "quantity": f"omega_edge_{len(edges)}",
                                 "low": min(g, b), "high": max(g, b), "realisable_below": verdict[k]})
            where = "; ".join(f"edge at omega = {g:.5f} (realisable side) / {b:.5f}" for g, b in edges)
            print(f"{'':13s}      {'':8s}  eps = {TABLE_EPS}: realisable at omega = "
                  f"{omegas[0]:g} .. {omegas[-1]:g}: {['no', 'yes'][verdict[0]]} at the low end, "
                  f"{['no', 'yes'][verdict[-1]]} at the high end; {where or 'no change'}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["variant", "span", "quantity", "low", "high", "realisable_below"],
                           restval="")
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

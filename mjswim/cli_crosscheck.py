"""``mjswim crosscheck``: the three routes on the paper's two swimmers, with a report."""

from __future__ import annotations

import sys
import time
from pathlib import Path


def add_parser(subparsers, parents):
    p = subparsers.add_parser(
        "crosscheck", help="the main job: theory, reduced ODE and MuJoCo on Tables 1 and 2",
        description="Run the leading-order theory, the reduced ODE model and the MuJoCo model on "
                    "the paper's Table 1 and Table 2 at eps = 0.7; print a table per swimmer; write "
                    "DIR/report.md with the tables, the error budget, the errata, the figures (PNG) "
                    "and the data behind every figure (CSV, results.json). Exits non-zero if a route "
                    "fails or MuJoCo misses the agreement thresholds (1e-3).")
    p.add_argument("--quick", action="store_true", help="a run of about a minute (fewer points)")
    p.add_argument("--out", default="crosscheck-out", metavar="DIR",
                   help="output folder (default: %(default)s)")
    p.add_argument("--variant", choices=("two-muscle", "muscle-spring", "both"), default="both",
                   help="which swimmer(s) (default: both)")
    p.add_argument("--eps", type=float, help="forcing amplitude (default: the paper's 0.7)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from .crosscheck import Settings, compare_swimmer, errata_checks, table_swimmers
    from .report import routes_table, write

    settings = Settings.make(args.quick)
    start = time.monotonic()

    def progress(msg):
        print(f"[{time.monotonic() - start:6.1f}s] {msg}", file=sys.stderr, flush=True)

    comparisons = []
    for params, forcing, eps in table_swimmers():
        if args.variant not in ("both", params.variant):
            continue
        eps = args.eps if args.eps is not None else eps
        try:
            comparisons.append(compare_swimmer(params, forcing, eps, settings, progress))
        except (ValueError, RuntimeError) as err:
            print(f"mjswim crosscheck: {params.variant}: a route failed: {err}", file=sys.stderr)
            return 3
    progress("writing the report")
    report = write(comparisons, errata_checks(comparisons), settings, Path(args.out))
    failed = []
    for comp in comparisons:
        print(f"\n{comp.variant}, eps = {comp.eps:g}")
        for line in routes_table(comp):
            print("  " + line)
        ag = comp.agreement
        print(f"  MuJoCo - reduced ODE: delta_x {ag['delta_x_relative']:+.2e} (relative), loop "
              f"{ag['loop_error']:.2e}, tensions {ag['tension_error']:.2e}: "
              f"{'within' if ag['passed'] else 'OUTSIDE'} the 1e-3 thresholds")
        if not ag["passed"]:
            failed.append(comp.variant)
    print(f"\nreport: {report}")
    if failed:
        print(f"mjswim crosscheck: MuJoCo disagrees with the reduced model beyond 1e-3 for "
              f"{', '.join(failed)}; see {report}", file=sys.stderr)
        return 1
    return 0

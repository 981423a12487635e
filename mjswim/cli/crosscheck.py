"""``mjswim crosscheck``: the three routes on the paper's two swimmers, with a report."""

from __future__ import annotations

import sys
import time

from .common import add_eps_argument, emit, output_file


#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"crosscheck": "the main job: theory, reduced ODE and MuJoCo on Tables 1 and 2"}


def add_parser(subparsers, parents):
    from ..agreement import THRESHOLD             # numpy only
    from ..studies.crosscheck import RUN_TIME

    p = subparsers.add_parser(
        "crosscheck", parents=[parents.json],
        help=COMMANDS["crosscheck"],
        description="Run the leading-order theory, the reduced ODE model and the MuJoCo model on "
                    "the paper's Table 1 and Table 2 at eps = 0.7; print a table per swimmer; write "
                    "DIR/report.md with the tables, the error budget, the errata, the figures (PNG) "
                    "and the data behind every figure (CSV, results.json). Exits 3 if a route "
                    f"fails, 1 if MuJoCo misses the agreement thresholds ({THRESHOLD:g}). Takes "
                    f"{RUN_TIME['full']} on two cores ({RUN_TIME['quick']} with --quick).")
    p.add_argument("--quick", action="store_true",
                   help=f"a shorter run, {RUN_TIME['quick']} on two cores (fewer periods, levels "
                        "and frequencies)")
    p.add_argument("--out", default="crosscheck-out", metavar="DIR", type=output_file(folder=True),
                   help="output folder, made if missing (default: %(default)s)")
    p.add_argument("--variant", choices=("two-muscle", "muscle-spring", "both"), default="both",
                   help="which swimmer(s) (default: both)")
    add_eps_argument(p, help="forcing amplitude, > 0 (default: the paper's 0.7)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from ..studies.crosscheck import Settings, SwimmerFailed, compare_swimmers, errata_checks, table_swimmers
    from ..agreement import THRESHOLD
    from ..outputs.report import FigureDrawer, routes_table, write

    settings = Settings.make(args.quick)
    start = time.monotonic()

    def progress(msg):
        if not args.json:
            print(f"[{time.monotonic() - start:6.1f}s] {msg}", file=sys.stderr, flush=True)

    cases = [(params, forcing, args.eps if args.eps is not None else eps)
             for params, forcing, eps in table_swimmers() if args.variant in ("both", params.variant)]
    # the figures' processes start now and draw each figure while the swimmers compute the rest
    with FigureDrawer() as drawer:
        try:
            comparisons = compare_swimmers(cases, settings, progress, figure_ready=drawer.submit)
        except SwimmerFailed as err:
            print(f"mjswim crosscheck: {err}", file=sys.stderr)
            return 3
        progress("writing the report")
        report = write(comparisons, errata_checks(comparisons), settings, args.out, drawer)
    failed = [comp.variant for comp in comparisons if not comp.agreement["passed"]]
    lines = []
    for comp in comparisons:
        lines += ["", f"{comp.variant}, eps = {comp.eps:g}"]
        lines += ["  " + line for line in routes_table(comp)]
        ag = comp.agreement
        lines.append(f"  MuJoCo - reduced ODE: delta_x {ag['delta_x_relative']:+.2e} (relative), loop "
                     f"{ag['loop_error']:.2e}, tensions {ag['tension_error']:.2e}: "
                     f"{'within' if ag['passed'] else 'OUTSIDE'} the {ag['threshold']:g} thresholds")
    lines += ["", f"report: {report}"]
    out = {"report": str(report), "passed": not failed, "wall_s": time.monotonic() - start,
           "settings": settings.__dict__,
           "swimmers": [{"variant": c.variant, "eps": c.eps, "params": c.params.as_dict(),
                         "forcing": c.forcing.as_dict(), "routes": c.routes,
                         "agreement": c.agreement} for c in comparisons]}
    emit(out, args.json, lines)
    if failed:
        print(f"mjswim crosscheck: MuJoCo disagrees with the reduced model beyond "
              f"{THRESHOLD:g} for {', '.join(failed)}; see {report}", file=sys.stderr)
        return 1
    return 0

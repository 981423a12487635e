"""Shared command line of the compare/ scripts: --quick, --out, --variant."""

import argparse
import sys
import time
from pathlib import Path

from mjswim.studies.crosscheck import Settings, table_swimmers


def study_arguments(doc: str, out_default: str, quick_help: str, variant: bool = False):
    """(args, out folder, progress) of a compare/ study: ``--quick``, ``--out`` (made if
    missing), with ``variant`` also ``--variant``; ``progress(msg)`` prints the elapsed time and
    ``msg`` on stderr."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=quick_help)
    ap.add_argument("--out", default=out_default, help="output folder (default: %(default)s)")
    if variant:
        ap.add_argument("--variant", choices=("two-muscle", "muscle-spring", "both"), default="both")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()

    def progress(msg):
        print(f"[{time.monotonic() - t0:6.1f}s] {msg}", file=sys.stderr, flush=True)

    return args, out, progress


def save_figure(fig, png) -> None:
    """Lay ``fig`` out, write it to ``png`` (100 dpi), close it and print the path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
    print(png)


def setup(doc: str):
    args, out, progress = study_arguments(doc, "compare/out",
                                          "fewer points and periods (about a minute)", variant=True)
    swimmers = [s for s in table_swimmers() if args.variant in ("both", s[0].variant)]
    return Settings.make(args.quick), out, swimmers, progress


def figure_script(doc: str, figure: str, compute) -> None:
    """Run one figure for each swimmer: ``compute(params, forcing, eps, settings, progress)``
    gives the figure's data, which goes into a SwimmerComparison, a PNG and its CSV."""
    from mjswim.outputs import plots
    from mjswim.studies.crosscheck import SwimmerComparison
    from mjswim.outputs.report import figure_csv

    settings, out, swimmers, progress = setup(doc)
    for params, forcing, eps in swimmers:
        comp = SwimmerComparison(params.variant, params, forcing, eps)
        setattr(comp, figure, compute(params, forcing, eps, settings, progress))
        png = out / f"{figure}_{params.variant}.png"
        for problem in getattr(plots, figure)(comp, png):
            print(f"{png.name}: layout: {problem}", file=sys.stderr)
        print(png, figure_csv(comp, figure, out))

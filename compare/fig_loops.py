"""Shape loops (Lambda1, Lambda2) at eps = 0.1, 0.3, 0.5, 0.7 (two muscles) and 0.3, 0.5, 0.7, 0.9
(muscle + spring): reduced ODE, leading order and MuJoCo (the paper's figures loops_comparison
and loops_comparison_elastic).  Writes OUT/loops_<variant>.png and .csv.

    python compare/fig_loops.py [--quick] [--out compare/out]
"""

from _common import setup

from mjswim import plots
from mjswim.crosscheck import SwimmerComparison, loop_data
from mjswim.report import figure_csv

settings, out, swimmers, progress = setup(__doc__)
for params, forcing, eps in swimmers:
    comp = SwimmerComparison(params.variant, params, forcing, eps, {}, [], {}, {})
    comp.loops = loop_data(params, forcing, settings, progress)
    plots.loops(comp, out / f"loops_{params.variant}.png")
    figure_csv(comp, "loops", out)
    print(out / f"loops_{params.variant}.png")

"""xi(t) and tau1, tau2(t) from rest for both swimmers at eps = 0.7: reduced ODE (both velocity
formulas), MuJoCo, leading-order tensions (the paper's figures displacement, tensions and their
elastic versions).  Writes OUT/time_series_<variant>.png and .csv.

    python compare/fig_time_series.py [--quick] [--out compare/out]
"""

from _common import setup

from mjswim import plots
from mjswim.crosscheck import SwimmerComparison, time_series_data
from mjswim.report import figure_csv

settings, out, swimmers, progress = setup(__doc__)
for params, forcing, eps in swimmers:
    comp = SwimmerComparison(params.variant, params, forcing, eps, {}, [], {}, {})
    comp.time_series = time_series_data(params, forcing, eps, settings, progress)
    plots.time_series(comp, out / f"time_series_{params.variant}.png")
    figure_csv(comp, "time_series", out)
    print(out / f"time_series_{params.variant}.png")

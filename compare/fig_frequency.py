"""delta_x, zeta and eta against omega (physical constants fixed, eps fixed): reduced ODE with the
paper's velocity formula and with the exact Oseen mean, leading order, MuJoCo points, optimal
frequencies marked (the paper's figures optimality1-3 and their elastic versions).
Writes OUT/frequency_<variant>.png and .csv.

    python compare/fig_frequency.py [--quick] [--out compare/out]
"""

from _common import setup

from mjswim import plots
from mjswim.crosscheck import SwimmerComparison, frequency_data
from mjswim.report import figure_csv

settings, out, swimmers, progress = setup(__doc__)
for params, forcing, eps in swimmers:
    comp = SwimmerComparison(params.variant, params, forcing, eps, {}, [], {}, {})
    comp.frequency = frequency_data(params, forcing, eps, settings, progress)
    plots.frequency(comp, out / f"frequency_{params.variant}.png")
    figure_csv(comp, "frequency", out)
    print(out / f"frequency_{params.variant}.png", comp.frequency["optimum_ode"])

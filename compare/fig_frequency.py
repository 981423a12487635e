"""delta_x, zeta and eta against omega (physical constants fixed, eps fixed): reduced ODE with the
paper's velocity formula and with the exact Oseen mean, leading order, MuJoCo points, optimal
frequencies marked (the paper's figures optimality1-3 and their elastic versions).
Writes OUT/frequency_<variant>.png and .csv.

    python compare/fig_frequency.py [--quick] [--out compare/out]
"""

from _common import figure_script

from mjswim.studies.crosscheck import frequency_data

figure_script(__doc__, "frequency", frequency_data)

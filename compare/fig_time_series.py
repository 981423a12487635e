"""xi(t) and tau1, tau2(t) from rest for both swimmers at eps = 0.7: reduced ODE (both velocity
formulas), MuJoCo, leading-order tensions (the paper's figures displacement, tensions and their
elastic versions).  Writes OUT/time_series_<variant>.png and .csv.

    python compare/fig_time_series.py [--quick] [--out compare/out]
"""

from _common import figure_script

from mjswim.studies.crosscheck import time_series_data

figure_script(__doc__, "time_series", time_series_data)

"""Shape loops (Lambda1, Lambda2) at eps = 0.1, 0.3, 0.5, 0.7 (two muscles) and 0.3, 0.5, 0.7, 0.9
(muscle + spring): reduced ODE, leading order and MuJoCo (the paper's figures loops_comparison
and loops_comparison_elastic).  Writes OUT/loops_<variant>.png and .csv.

    python compare/fig_loops.py [--quick] [--out compare/out]
"""

from _common import figure_script

from mjswim.studies.crosscheck import loop_data

figure_script(__doc__, "loops", lambda p, f, e, s, pr: loop_data(p, f, s, pr))

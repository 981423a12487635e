"""The shape (Lambda1, Lambda2) relaxing from rest onto the closed loop at eps = 0.7, both
swimmers: the reduced ODE from rest coloured by time, the steady periodic orbit over it, MuJoCo
from rest; beside it the distance to the loop per period against the orbit's leading Floquet
multiplier (the paper's figures loop and loop_elastic).
Writes OUT/relaxation_<variant>.png and .csv.

    python compare/fig_relaxation.py [--quick] [--out compare/out]
"""

from _common import figure_script

from mjswim.studies.crosscheck import relaxation_data

figure_script(__doc__, "relaxation", relaxation_data)

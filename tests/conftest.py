import numpy as np
import pytest

from mjswim.outputs import video
from mjswim.errors import RenderUnavailable
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2

# MuJoCo picks its OpenGL backend when it is first imported (the test modules import it while
# being collected): choose an off-screen one first, as `mjswim render` does.
try:
    video.gl_backend()
except RenderUnavailable:
    pass  # the render tests then report what to install


@pytest.fixture(params=["two-muscle", "muscle-spring"])
def table(request):
    """(params, forcing) of the paper's Table 1 or Table 2."""
    p = table1() if request.param == "two-muscle" else table2()
    return p, table_forcing(p.variant)


def fitted_order(x, y):
    """Slope of log|y| against log x (least squares)."""
    return float(np.polyfit(np.log(x), np.log(np.abs(y)), 1)[0])

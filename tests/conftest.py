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


# A valid file with one arm of each kind: 0-1 prescribed (0.5 + 0.05 cos t*, so 0.55 at t* = 0),
# 1-2 spring, 2-3 muscle.
CHAIN_FILE = {
    "description": "test chain",
    "mobility": "oseen",
    "spheres": [{"radius": 0.05, "position": [0.0, 0.0, 0.0]},
                {"radius": 0.05, "position": [0.55, 0.0, 0.0]},
                {"radius": 0.05, "position": [1.05, 0.0, 0.0]},
                {"radius": 0.05, "position": [1.55, 0.0, 0.0]}],
    "arms": [
        {"spheres": [0, 1], "kind": "prescribed", "rest": 0.5, "amplitude": 0.05, "phase": 0.0},
        {"spheres": [1, 2], "kind": "spring", "rest": 0.5, "stiffness": 5.0, "damping": 0.0},
        {"spheres": [2, 3], "kind": "muscle", "rest": 0.5, "Js": 4, "Jp": 3, "K": 2,
         "forcing": [[1, 1.0, 0.0]]},
    ],
}

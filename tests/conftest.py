import shutil
import subprocess
import sys
from pathlib import Path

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


# -- the installed command, and sweeps -------------------------------------------------------------

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


def cli(*args, cwd=None):
    """``mjswim ARGS`` through the installed script (a CompletedProcess, text output)."""
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def data_lines(path):
    """A sweep file's non-comment lines: the header first, then the rows (none for no file)."""
    if not Path(path).exists():
        return []
    return [l for l in Path(path).read_text().splitlines() if l and not l.startswith("#")]


def interrupt_after(monkeypatch, points: int) -> None:
    """Make an in-process sweep (``workers=1``) stop as Ctrl-C stops it once ``points`` points
    are computed: the next point raises KeyboardInterrupt (``monkeypatch.undo()`` ends it)."""
    from mjswim.studies.sweep import routes

    real, calls = routes.evaluate_point, []

    def interrupted(sweep, point):
        calls.append(point)
        if len(calls) == points + 1:
            raise KeyboardInterrupt
        return real(sweep, point)

    monkeypatch.setattr(routes, "evaluate_point", interrupted)

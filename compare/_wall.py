"""Shared parts of the wall and pair studies (wall_far_field, wall_states, table1_wall,
ng_pair): the command line (--quick, --out compare/report), the study swimmers, and writing
the numbers as strict JSON."""

import math
from pathlib import Path

from _common import study_arguments
from mjswim import files
from mjswim.swimmers import BendSpec, SwimmerSpec, prescribed_three_sphere

REPORT = Path(__file__).resolve().parent / "report"


def setup(doc: str):
    """(args, out folder, progress) of a study: ``--quick`` and ``--out`` (default compare/report)."""
    return study_arguments(doc, str(REPORT), "a small version (seconds to a minute)")


def ng(amplitude: float = 0.05, mobility: str = "rpy-wall", bend: float | None = None,
       phase: float = math.pi / 2) -> SwimmerSpec:
    """The Najafi-Golestanian swimmer of the shipped file (spheres of radius 0.05, arms of rest
    0.5, arm 1 leading by ``phase``) with stroke ``amplitude`` on both arms, under ``mobility``,
    with a bend of stiffness ``bend`` at its middle sphere (None: none)."""
    s = prescribed_three_sphere(0.05, 0.5, (amplitude, amplitude), (phase, 0.0), name="ng")
    bends = () if bend is None else (BendSpec((0, 1, 2), bend),)
    return SwimmerSpec(s.spheres, s.arms, mobility, f"Najafi-Golestanian, amplitude {amplitude:g}",
                       "ng", bends)


def write_json(path: Path, data: dict) -> None:
    """Strict JSON of ``data`` to ``path``, atomically (:mod:`mjswim.files`)."""
    files.write_text(path, files.json_text(data, indent=1) + "\n")
    print(path)


def fit_slope(x, y) -> float:
    """Slope of log|y| against log x (least squares)."""
    import numpy as np

    return float(np.polyfit(np.log(x), np.log(np.abs(y)), 1)[0])

"""Per-period performance measures (paper, section "Optimization")."""

from __future__ import annotations

import math


def work_per_distance(work: float, delta_x: float) -> float:
    """zeta = W / |delta_x|: work per travelled body length (inf when the swimmer does not move)."""
    return math.inf if delta_x == 0.0 else work / abs(delta_x)


def efficiency(alpha: float, delta_x: float, work: float) -> float:
    """Lighthill's efficiency eta = 9 alpha delta_x^2 / W.

    The power to drag three spheres (drag 18 pi mu a) at the mean speed, over the mean power
    of the active elements; in the paper's units it reduces to 9 alpha delta_x^2 / W.
    """
    return math.nan if work == 0.0 else 9.0 * alpha * delta_x**2 / work

"""Stability of the steady periodic orbit at finite eps, by continuation in eps.

The paper proves a unique, stable periodic orbit for small eps only.  Here the orbit of the
reduced model is followed in eps (:func:`mjswim.models.reduced.continuation`: each orbit started from
its neighbour's, by default the secant through the last two collocation orbits), and at each
eps we record the Floquet multipliers (eigenvalues of
the monodromy matrix; the orbit is asymptotically stable while max |multiplier| < 1) and the
shortest arm over the period (the spheres touch when it reaches 2 alpha, where the mobility
relations stop holding: :class:`mjswim.hydro.HydroError`).

The continuation stops at the first eps where the orbit is lost: ``"unstable"`` (max |mult| >= 1),
``"collision"`` (HydroError: an arm shorter than 2 alpha) or ``"no-orbit"`` (Newton on the
periodic-orbit solver fails, :class:`mjswim.errors.OrbitError`).  :func:`bisect_threshold` then
narrows the interval between the last good eps and the first bad one.  ``settings``
(:class:`~mjswim.settings.OrbitSettings`) selects the solver throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import HydroError, MjswimError
from ..forcing import Forcing
from ..params import ParameterError, Params
from ..settings import OrbitSettings

STATUSES = ("stable", "unstable", "collision", "no-orbit")


@dataclass(frozen=True)
class Point:
    """The orbit at one eps, or why there is none.

    ``max_multiplier`` = max |Floquet multiplier|; ``min_arm`` the shortest arm length over the
    period (body lengths) and ``margin = min_arm - 2 alpha`` (0: the spheres touch); ``y0`` the
    model's state at t* = 0; ``orbit`` the :class:`~mjswim.models.orbit.Orbit` (the start for a
    neighbouring eps).
    """

    eps: float
    status: str
    multipliers: np.ndarray | None
    max_multiplier: float
    min_arm: float
    margin: float
    y0: np.ndarray | None
    newton_iterations: int
    error: str = ""
    orbit: object = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.status == "stable"

    @property
    def start(self):
        """What a neighbouring orbit starts from: the orbit itself, else y0."""
        return self.orbit if self.orbit is not None else self.y0


def _point(params: Params, eps: float, orb=None, err: MjswimError | None = None) -> Point:
    """Classify an orbit (or the error that stopped it)."""
    if orb is None:
        status = "collision" if isinstance(err, HydroError) else "no-orbit"
        return Point(eps, status, None, math.nan, math.nan, math.nan, None, 0, str(err))
    mult = np.asarray(orb.floquet_multipliers)
    rho = float(np.max(np.abs(mult)))
    min_arm = float(orb.lengths.min())
    return Point(eps, "stable" if rho < 1.0 else "unstable", mult, rho, min_arm,
                 min_arm - 2.0 * params.alpha, orb.solution.state(0.0), orb.solver.newton_iterations,
                 orbit=orb)


def _points(params: Params, forcing: Forcing, eps_values, mobility: str, start, settings):
    """Points along ``eps_values`` by :func:`mjswim.models.reduced.continuation` from ``start``."""
    from ..models.reduced import ReducedModel, continuation as follow

    def model(eps):
        return ReducedModel(params, forcing, eps, mobility)
    for step in follow(model, eps_values, settings, guess=start):
        if isinstance(step.error, ParameterError):
            raise step.error        # bad input, not a property of the orbit
        yield _point(params, step.value, step.solution, step.error)


def orbit_point(params: Params, forcing: Forcing, eps: float, mobility: str = "oseen", *,
                y0=None, guess=None, settings: OrbitSettings | None = None) -> Point:
    """The steady orbit at ``eps`` from ``guess`` (a neighbouring Point or Orbit) or the state
    ``y0`` (default: rest), classified."""
    if isinstance(guess, Point):
        guess = guess.start
    return next(_points(params, forcing, [eps], mobility, guess if guess is not None else y0, settings))


def continuation(params: Params, forcing: Forcing, eps_values, mobility: str = "oseen", *,
                 stop: bool = True, progress=None, y0=None, guess=None,
                 settings: OrbitSettings | None = None) -> list[Point]:
    """Orbits along increasing ``eps_values``, each started from its neighbour's.

    With ``stop`` (default) the list ends with the first point that is not stable.  ``guess``
    (a Point or Orbit) or ``y0``: the start for the first eps (default: rest).
    """
    eps_values = [float(e) for e in eps_values]
    if any(b <= a for a, b in zip(eps_values, eps_values[1:])) or not eps_values or eps_values[0] <= 0:
        raise ParameterError("eps_values must be positive and increasing")
    if isinstance(guess, Point):
        guess = guess.start
    out = []
    for pt in _points(params, forcing, eps_values, mobility, guess if guess is not None else y0, settings):
        out.append(pt)
        if progress is not None:
            progress(pt)
        if not pt.ok and stop:
            break
    return out


@dataclass(frozen=True)
class Threshold:
    """Where the orbit is lost: between ``low`` (last stable eps) and ``high`` (first lost).

    ``kind`` is the status at ``high`` (what happens first), or ``"none"`` when every eps in
    the range had a stable orbit.  ``margin_extrapolated``: the eps at which a straight line
    through the last two stable margins (min arm - 2 alpha) reaches zero, a check on a collision
    threshold that does not depend on where Newton failed.
    """

    kind: str
    low: Point
    high: Point | None
    bisections: int
    margin_extrapolated: float

    @property
    def eps(self) -> float:
        """Best estimate of the threshold: the middle of the final bracket."""
        return self.low.eps if self.high is None else 0.5 * (self.low.eps + self.high.eps)


def bisect_threshold(params: Params, forcing: Forcing, low: Point, high: Point,
                     mobility: str = "oseen", *, tol: float = 1e-4, max_bisections: int = 60,
                     max_restarts: int = 8, settings: OrbitSettings | None = None) -> Threshold:
    """Narrow [low.eps, high.eps] to ``tol``: low stays stable, high stays lost.

    Every trial starts from the nearest stable orbit.  A point found lost from a distant
    guess may only have been lost by Newton (an iterate that strayed into a collision), so the
    final ``high`` is recomputed from the final ``low``; if it then has a stable orbit the
    continuation goes on above it and the bisection starts again.
    """
    if not low.ok or high.ok:
        raise ParameterError("bisect_threshold needs a stable low point and a lost high point")
    prev = low
    n = 0
    for _ in range(max_restarts + 1):
        gap = high.eps - low.eps
        while high.eps - low.eps > tol and n < max_bisections:
            mid = orbit_point(params, forcing, 0.5 * (low.eps + high.eps), mobility, guess=low,
                              settings=settings)
            n += 1
            if mid.ok:
                prev, low = low, mid
            else:
                high = mid
        check = orbit_point(params, forcing, high.eps, mobility, guess=low, settings=settings)
        if not check.ok:
            high = check
            break
        # The branch goes on: continue from the verified point in small steps.
        prev, low = low, check
        pts = continuation(params, forcing, low.eps + gap / 8 * np.arange(1, 65), mobility,
                           guess=low, settings=settings)
        good = [p for p in pts if p.ok]
        if good:
            prev, low = (good[-2] if len(good) > 1 else low), good[-1]
        if pts[-1].ok:
            return Threshold(kind="none", low=low, high=None, bisections=n, margin_extrapolated=math.nan)
        high = pts[-1]
    slope = (low.margin - prev.margin) / (low.eps - prev.eps) if low.eps != prev.eps else math.nan
    extrap = low.eps - low.margin / slope if slope < 0 else math.nan
    return Threshold(kind=high.status, low=low, high=high, bisections=n, margin_extrapolated=extrap)


@dataclass(frozen=True)
class StabilityMap:
    """Floquet multipliers along eps and the threshold where the orbit is lost."""

    params: Params
    forcing: Forcing
    mobility: str
    points: tuple[Point, ...]
    threshold: Threshold


def stability_map(params: Params, forcing: Forcing, *, eps_max: float = 5.0, step: float = 0.05,
                  mobility: str = "oseen", tol: float = 1e-4, progress=None,
                  settings: OrbitSettings | None = None) -> StabilityMap:
    """Continue the orbit from eps = ``step`` to ``eps_max`` and bisect where it is lost."""
    if not (step > 0 and eps_max >= step):
        raise ParameterError(f"need 0 < step <= eps_max, got step={step!r}, eps_max={eps_max!r}")
    eps = np.arange(1, int(math.floor(eps_max / step + 1e-9)) + 1) * step
    pts = continuation(params, forcing, eps, mobility, progress=progress, settings=settings)
    if pts[-1].ok:
        thr = Threshold("none", pts[-1], None, 0, math.nan)
    elif len(pts) == 1:
        raise ParameterError(f"no stable orbit even at eps={pts[0].eps:g} ({pts[0].status}): "
                             "use a smaller step")
    else:
        thr = bisect_threshold(params, forcing, pts[-2], pts[-1], mobility, tol=tol, settings=settings)
    return StabilityMap(params=params, forcing=forcing, mobility=mobility, points=tuple(pts),
                        threshold=thr)


__all__ = ["Point", "Threshold", "StabilityMap", "orbit_point", "continuation",
           "bisect_threshold", "stability_map", "STATUSES"]

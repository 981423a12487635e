"""Optimal actuation frequency (paper, sections 2.4 and 3.4).

The swimmer and the fluid are fixed: the physical constants are such that at omega = 1 the
dimensionless numbers are ``params`` (so Js, Jp, K, H scale as 1/omega, see
:meth:`Params.at_frequency`).  Two conventions for the forcing amplitude:

* ``fixed-eps`` (the paper's): sigma = eps sigma~ with eps the same at every omega, i.e. the
  physical active tension S grows in proportion to omega;
* ``fixed-force``: the physical amplitude of S is fixed, so eps(omega) = eps / omega.

The objectives are |delta_x| (maximised), zeta = W/|delta_x| (minimised) and eta
(maximised), from the leading order or from the numerical periodic orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import minimize_scalar

from ..forcing import Forcing
from ..metrics import measures
from ..params import Params, ParameterError
from ..settings import CONVENTIONS, MOBILITIES, VELOCITIES, check_choice

MEASURES = ("delta_x", "zeta", "eta")


def eps_at(omega: float, eps: float, convention: str) -> float:
    """Forcing amplitude at frequency omega under ``convention``."""
    if convention == "fixed-eps":
        return eps
    if convention == "fixed-force":
        return eps / omega
    raise ParameterError(f"convention={convention!r}: choose one of {', '.join(CONVENTIONS)}")


def _check_choices(convention: str, mobility: str, velocity: str) -> None:
    """Raise now, where the metrics are made, for a misspelt choice (not at the first call)."""
    check_choice("convention", convention, CONVENTIONS)
    check_choice("mobility", mobility, MOBILITIES)
    check_choice("velocity", velocity, VELOCITIES)


def theory_metrics(params: Params, forcing: Forcing, eps: float, convention: str = "fixed-eps",
                   mobility: str = "oseen", velocity: str = "paper") -> Callable[[float], dict]:
    """omega -> {delta_x, work, zeta, eta} from the leading order."""
    from ..models.theory import leading_order

    _check_choices(convention, mobility, velocity)

    def at(omega: float) -> dict:
        th = leading_order(params.at_frequency(omega), forcing, mobility)
        e = eps_at(omega, eps, convention)
        dx = (th.delta_x_paper_per_eps2 if velocity == "paper" else th.delta_x_per_eps2) * e**2
        W = th.work_per_eps2 * e**2
        return measures(params.alpha, dx, W)
    return at


def orbit_metrics(params: Params, forcing: Forcing, eps: float, convention: str = "fixed-eps",
                  mobility: str = "oseen", velocity: str = "paper", *, settings=None,
                  orbits: dict | None = None) -> Callable[[float], dict]:
    """omega -> {delta_x, work, zeta, eta, realisable} from the numerical periodic orbit.

    Each orbit starts from the one already computed nearest in log omega (``orbits``:
    ``{omega: Orbit}`` known beforehand, e.g. a frequency curve's; every orbit solved here is
    added), so that a grid in increasing omega is a continuation and Brent's refinement steps
    start next to their answer; from rest if Newton fails from there.  ``settings``: the
    :class:`~mjswim.settings.OrbitSettings` of every orbit.
    """
    from ..errors import HydroError, OrbitError
    from ..models.reduced import periodic_orbit

    _check_choices(convention, mobility, velocity)
    known = dict(orbits or {})

    def at(omega: float) -> dict:
        p, e = params.at_frequency(omega), eps_at(omega, eps, convention)
        near = min(known, key=lambda w: abs(math.log(w / omega)), default=None)
        try:
            orb = periodic_orbit(p, forcing, e, mobility, settings=settings,
                                 guess=None if near is None else known[near])
        except (HydroError, OrbitError):
            if near is None:
                raise
            orb = periodic_orbit(p, forcing, e, mobility, settings=settings)
        known[omega] = orb
        dx = orb.delta_x_paper if velocity == "paper" else orb.delta_x
        return {**measures(params.alpha, dx, orb.work), "realisable": orb.realisable}
    return at


def _score(measure: str, m: dict) -> float:
    """A quantity to minimise."""
    if measure == "delta_x":
        return -abs(m["delta_x"])
    if measure == "zeta":
        return m["zeta"]
    return -m["eta"]


@dataclass(frozen=True)
class Optimum:
    omega: float
    value: float
    at_boundary: bool
    realisable: bool | None = None   # numerical route: muscle elements positive at the optimum


def optimal_frequencies(metrics: Callable[[float], dict], omega_range=(0.05, 50.0), grid: int = 25,
                        xtol: float = 1e-4, progress: Callable[[str], None] | None = None,
                        known: dict[float, dict] | None = None) -> dict:
    """Optimal omega for each measure: a log-spaced grid, then a bounded Brent search.

    ``known``: metrics already computed, ``{omega: metrics}``; when given, its frequencies are
    the grid (``omega_range`` and ``grid`` are then not used) and only the refinement calls
    ``metrics``.  Returns ``{measure: Optimum}``; ``at_boundary`` flags an optimum at the end of
    the range.
    """
    cache: dict[float, dict] = {}
    if known:
        for w, row in known.items():
            cache[round(math.log(w), 12)] = row
        logs = np.array(sorted(cache))
        grid = len(logs)
    else:
        lo, hi = omega_range
        if not 0 < lo < hi:
            raise ParameterError(f"omega range {omega_range!r} must satisfy 0 < low < high")
        logs = np.linspace(math.log(lo), math.log(hi), grid)

    def m(log_omega: float) -> dict:
        key = round(float(log_omega), 12)
        if key not in cache:
            cache[key] = metrics(math.exp(key))
            if progress:
                progress(f"omega = {math.exp(key):.4g} ({len(cache)} evaluations)")
        return cache[key]

    table = [m(x) for x in logs]
    out = {}
    for measure in MEASURES:
        scores = np.array([_score(measure, r) for r in table])
        k = int(np.argmin(scores))
        if k in (0, grid - 1):
            out[measure] = Optimum(math.exp(logs[k]), table[k][measure], True,
                                   table[k].get("realisable"))
            continue
        res = minimize_scalar(lambda x: _score(measure, m(x)), bounds=(logs[k - 1], logs[k + 1]),
                              method="bounded", options={"xatol": xtol})
        best = m(res.x)
        out[measure] = Optimum(math.exp(res.x), best[measure], False, best.get("realisable"))
    return out

"""Stability at finite eps: continuation against direct orbits, the bisected threshold."""

import math

import numpy as np
import pytest

from mjswim.studies import stability
from mjswim.forcing import table_forcing
from mjswim.params import ParameterError, table1, table2
from mjswim.models.reduced import periodic_orbit
from mjswim.settings import OrbitSettings
from mjswim.studies.stability import Point, bisect_threshold, continuation, orbit_point, stability_map

SHOOTING = OrbitSettings(solver="shooting")


@pytest.mark.parametrize("settings", [None, SHOOTING], ids=["collocation", "shooting"])
def test_continuation_agrees_with_direct_orbits(settings):
    p, f = table1(), table_forcing("two-muscle")
    pts = continuation(p, f, [0.3, 0.6, 0.9], settings=settings)
    assert [q.status for q in pts] == ["stable"] * 3
    for q in pts:
        orb = periodic_orbit(p, f, q.eps, settings=settings)          # from rest
        # both converge to round-off (collocation) or to the tolerance 1e-10 (shooting)
        assert np.allclose(q.y0, orb.solution.state(0.0), atol=1e-9)
        assert q.max_multiplier == pytest.approx(np.max(np.abs(orb.floquet_multipliers)), rel=1e-6)
        assert q.min_arm == pytest.approx(orb.Lambda.min(), abs=1e-8)
        assert q.margin == pytest.approx(orb.Lambda.min() - 2 * p.alpha, abs=1e-8)


@pytest.mark.parametrize("settings", [None, SHOOTING], ids=["collocation", "shooting"])
def test_small_eps_multipliers_match_the_linearisation(settings):
    # At small eps the monodromy matrix is exp(2 pi A) of the leading-order system.
    from scipy.linalg import expm

    from mjswim.models.theory import leading_order

    p, f = table2(), table_forcing("muscle-spring")
    q = orbit_point(p, f, 0.01, settings=settings)
    expected = np.abs(np.linalg.eigvals(expm(2 * math.pi * leading_order(p, f).A)))
    assert np.sort(np.abs(q.multipliers)) == pytest.approx(np.sort(expected), rel=1e-3, abs=1e-12)


def test_collision_threshold_is_bracketed():
    p, f = table2(), table_forcing("muscle-spring")
    # Newton on the period map strays into a collision at eps = 1.2 from rest, although the
    # orbit exists (collocation's Newton reaches it); the continuation in small steps does too.
    assert orbit_point(p, f, 1.2, settings=SHOOTING).status == "collision"
    assert orbit_point(p, f, 1.2).status == "stable"
    *_, low, high = continuation(p, f, [0.6, 0.9, 1.1, 1.2, 1.3])
    assert low.ok and high.status == "collision"
    thr = bisect_threshold(p, f, low, high, tol=2e-3)
    assert thr.kind == "collision"
    assert thr.low.ok and not thr.high.ok and thr.high.eps - thr.low.eps <= 2e-3
    assert 1.2 < thr.low.eps < thr.high.eps <= 1.3
    # The orbit just below the threshold nearly touches, and is still strongly stable:
    # the spheres collide long before the orbit loses stability.
    assert 0 < thr.low.margin < 0.01 and thr.low.max_multiplier < 0.2
    assert thr.margin_extrapolated == pytest.approx(thr.eps, abs=5e-3)


def _fake(threshold, kind, spurious=()):
    """Stand-in for the continuation behind orbit_point and continuation: stable below
    ``threshold``; points in ``spurious`` fail when started from a guess further than 0.05 away
    (as a Newton iterate that strays would).  Each point starts from the last stable one."""
    def points(params, forcing, eps_values, mobility, start, settings):
        for eps in eps_values:
            guess = 0.0 if start is None else float(start[0])
            far = abs(eps - guess) > 0.05
            if eps >= threshold or (far and any(abs(eps - s) < 1e-12 for s in spurious)):
                yield Point(eps, kind, None, math.nan, math.nan, math.nan, None, 0, "lost")
                continue
            rho = 0.5 + eps / (2 * threshold)
            start = np.array([eps])
            yield Point(eps, "stable", np.array([rho]), rho, 1 - eps, 1 - eps, start, 3)
    return points


def test_bisection_logic_on_a_known_instability(monkeypatch):
    monkeypatch.setattr(stability, "_points", _fake(0.437, "unstable"))
    m = stability_map(None, None, eps_max=1.0, step=0.1, tol=1e-6)
    assert m.threshold.kind == "unstable"
    assert m.threshold.low.eps < 0.437 <= m.threshold.high.eps
    assert m.threshold.high.eps - m.threshold.low.eps <= 1e-6
    assert [q.status for q in m.points] == ["stable"] * 4 + ["unstable"]


def test_a_failure_from_a_distant_guess_is_retried(monkeypatch):
    # eps = 0.5 fails from the guess at 0.4 (Newton strayed) but the branch goes on to 0.73.
    monkeypatch.setattr(stability, "_points", _fake(0.73, "collision", spurious=(0.5,)))
    m = stability_map(None, None, eps_max=1.0, step=0.1, tol=1e-6)
    assert m.points[-1].eps == pytest.approx(0.5)
    assert m.threshold.kind == "collision"
    assert m.threshold.low.eps < 0.73 <= m.threshold.high.eps
    assert m.threshold.high.eps - m.threshold.low.eps <= 1e-6


def test_bad_input():
    p, f = table1(), table_forcing("two-muscle")
    with pytest.raises(ParameterError, match="increasing"):
        continuation(p, f, [0.5, 0.2])
    with pytest.raises(ParameterError, match="step"):
        stability_map(p, f, eps_max=1.0, step=0.0)


@pytest.mark.slow
@pytest.mark.parametrize("variant, expected", [("two-muscle", 1.2536), ("muscle-spring", 1.2309)])
def test_tables_collide_before_losing_stability(variant, expected):
    p = table1() if variant == "two-muscle" else table2()
    m = stability_map(p, table_forcing(variant), eps_max=2.0, step=0.1, tol=1e-4)
    assert m.threshold.kind == "collision"
    assert m.threshold.eps == pytest.approx(expected, abs=5e-4)
    assert max(q.max_multiplier for q in m.points if q.ok) < 0.2

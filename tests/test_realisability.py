"""Where the linear muscle is realisable, for a muscle spanning the sphere centres (L) or only the
gap between their surfaces (L - 2 alpha): the thresholds of compare/realisability.py (ERRATA.md)."""

import pytest

from mjswim.errors import ParameterError
from mjswim.forcing import table_forcing
from mjswim.params import TABLE_EPS, table1, table2
from mjswim.models.orbit import UnrealisableMuscle, rest_length_split
from mjswim.models.reduced import periodic_orbit

# (variant, span) -> (eps threshold at omega = 1, omega threshold at eps = 0.7), from
# `python compare/realisability.py` (bisected to 1e-4); realisable below each, not above.
THRESHOLDS = {
    ("two-muscle", "centres"): (0.8363, 1.2391),
    ("two-muscle", "surfaces"): (0.5024, 0.6713),
    ("muscle-spring", "centres"): (0.8354, 1.2407),
    ("muscle-spring", "surfaces"): (0.5017, 0.6642),
}
# the bisection brackets are 7e-5 wide and the quoted values rounded to 1e-4: 3e-4 either side
# of each is on a definite side
MARGIN = 3e-4


def verdict(params, eps, span):
    return periodic_orbit(params, table_forcing(params.variant), eps).realisable_with(span)


@pytest.mark.parametrize("key", sorted(THRESHOLDS))
def test_realisability_thresholds(key):
    variant, span = key
    params = table1() if variant == "two-muscle" else table2()
    eps_max, omega_max = THRESHOLDS[key]
    assert verdict(params, eps_max - MARGIN, span) and not verdict(params, eps_max + MARGIN, span)
    assert verdict(params.at_frequency(omega_max * (1 - MARGIN)), TABLE_EPS, span)
    assert not verdict(params.at_frequency(omega_max * (1 + MARGIN)), TABLE_EPS, span)


@pytest.mark.parametrize("params", [table1(), table2()])
def test_the_surface_span_is_stricter_and_excludes_the_papers_tables(params):
    orb = periodic_orbit(params, table_forcing(params.variant), TABLE_EPS)
    assert orb.realisable and orb.realisable_with("centres") and not orb.realisable_with("surfaces")
    with pytest.raises(UnrealisableMuscle, match="gap between its spheres"):
        rest_length_split(orb.spec, orb, span="surfaces")
    # where both spans work, the surface span's feasible range of s0 lies inside the centres' one
    small = periodic_orbit(params, table_forcing(params.variant), 0.3)
    for span, inset in (("centres", 0.0), ("surfaces", 2 * params.alpha)):
        lo, hi = (rest_length_split(small.spec, small, m, span=span) for m in (0.0, 1.0))
        for i in params.muscle_arms:
            rest = params.lambdas[i] - inset
            for f in (lo + 1e-9, hi - 1e-9):            # the ends of the range: elements just positive
                s = (1 - f) * rest + small.tau[i] / params.K[i]    # series spring length
                assert s.min() > 0 and (small.Lambda[i] - inset - s).min() > 0
    s0_centres = [(1 - rest_length_split(small.spec, small, m)) * params.lambda2 for m in (1.0, 0.0)]
    s0_surfaces = [(1 - rest_length_split(small.spec, small, m, span="surfaces")) * (params.lambda2 - 2 * params.alpha)
                   for m in (1.0, 0.0)]
    # the shortest series rest length keeps the series spring positive, whatever the CE spans:
    # the same bound for both spans (to rounding); the longest is shorter for the surfaces
    assert s0_surfaces[0] == pytest.approx(s0_centres[0], rel=1e-12)
    assert s0_surfaces[0] < s0_surfaces[1] < s0_centres[1]


def test_span_is_checked():
    orb = periodic_orbit(table1(), table_forcing("two-muscle"), 0.3)
    with pytest.raises(ParameterError, match="choose one of centres, surfaces"):
        rest_length_split(orb.spec, orb, span="surface")

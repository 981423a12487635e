"""Evidence for ERRATA.md entries 6, 8 and 11, the constrained optimum's two vertices and the
slips of the text (section "Typos").

Entry 6: section 2.4's O-claims in omega, fitted from the leading order and classified as false,
true but not sharp, or sharp, with eps fixed (the paper's convention) and with the physical
force fixed (eps ~ 1/omega).  Entry 11: Table 2 gives no lambda1; mjswim's 1/2 is an assumption
and the numbers that depend on it are pinned here.  The text checks read the paper's LaTeX
source where it is available (shared/paper/ beside or above the checkout, or MJSWIM_PAPER).
"""

import dataclasses
import math
import os
import pathlib
import re

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from conftest import fitted_order
import mjswim.models.paper_formulas as pf
from mjswim.errors import HydroError
from mjswim.forcing import Forcing, table_forcing
from mjswim.models.reduced import periodic_orbit
from mjswim.models.theory import leading_order
from mjswim.params import PhysicalParams, table1, table2
from mjswim.studies.actuation import quadratic_forms, time_shift
from mjswim.studies.optimize import optimal_frequencies, theory_metrics

PAPER = "muscle-arms-three-sphere-swimmer.tex"


@pytest.fixture(scope="module")
def paper() -> str:
    """The paper's LaTeX source, or a skip that says where it was looked for."""
    env = os.environ.get("MJSWIM_PAPER")
    root = pathlib.Path(__file__).resolve().parents[1]
    places = ([pathlib.Path(env)] if env else []) + [d / "shared" / "paper" / PAPER
                                                     for d in (root, *root.parents)]
    for place in places:
        if place.is_file():
            return place.read_text(encoding="utf-8")
    pytest.skip(f"the paper's source {PAPER} is not in shared/paper/ beside or above the "
                "checkout; set MJSWIM_PAPER to its path")


def _section(text: str, start: str, end: str) -> str:
    i = text.index(start)
    return text[i:text.index(end, i)]


# --- Entry 11: Table 2 gives no lambda1 -----------------------------------------------------

def test_erratum_table2_gives_no_lambda1(paper):
    """Table 2's columns are Js, Jp, K, H, alpha, a~, b~, eps; section 2 fixes lambda1 = lambda2
    = 1/2 for two muscles, and nothing in section 3 fixes lambda1 for the muscle-spring swimmer."""
    table = _section(paper, r"\begin{tabular}{|llllllll|}", r"\end{tabular}")
    assert r"\label{parameters_elastic}" in paper[paper.index(table):paper.index(table) + 400]
    header = table.splitlines()[1]
    assert [c.strip() for c in header.rstrip("\\ ").split("&")] == [
        "$J_{s}$", "$J_p$", "$K$", "$H$", r"$\alpha$", r"$\tilde a$", r"$\tilde b$", r"$\epsilon$"]
    half = re.compile(r"\\lambda_1\s*=\s*(\\lambda_2\s*=\s*)?1/2")
    section2 = _section(paper, r"\section{TSS with two muscle-like arms}",
                        r"\section{TSS with one muscle-like arm and one passive elastic arm}")
    section3 = _section(paper, r"\section{TSS with one muscle-like arm and one passive elastic arm}",
                        r"\appendix")
    assert half.search(section2) and not half.search(section3)
    assert table2().lambda1 == 0.5   # mjswim's assumption, the value entry 11 is about


LAMBDA1 = (0.3, 0.4, 0.5, 0.6, 0.7)
# leading order per eps^2 (paper's velocity formula, exact Oseen mean, work) for Table 2 with
# lambda1 replaced; python: see ERRATA.md entry 11
LO = {0.3: (-1.30687e-2, -1.34966e-2, 0.672419), 0.4: (-8.48331e-3, -9.74296e-3, 0.647387),
      0.5: (-6.83904e-3, -8.14795e-3, 0.622845), 0.6: (-6.74643e-3, -7.74818e-3, 0.589962),
      0.7: (-7.36226e-3, -7.60327e-3, 0.529634)}
ORBIT = {0.3: (-6.41402e-3, True), 0.4: (-4.19976e-3, True), 0.5: (-3.41612e-3, True),
         0.6: (-3.30929e-3, False)}   # delta_x at eps = 0.7, realisable (muscle between centres)


def _table2_at(lambda1):
    return dataclasses.replace(table2(), lambda1=lambda1)


def test_erratum_table2_delta_x_depends_on_the_assumed_lambda1():
    f = table_forcing("muscle-spring")
    for lam in LAMBDA1:
        th = leading_order(_table2_at(lam), f)
        dx, dx_oseen, W = LO[lam]
        assert th.delta_x_per_eps2 == pytest.approx(dx, rel=1e-5), lam
        assert th.delta_x_oseen_per_eps2 == pytest.approx(dx_oseen, rel=1e-5), lam
        assert th.work_per_eps2 == pytest.approx(W, rel=1e-5), lam
        # eq. deltax_ab (7 pi alpha / 3 for the curl) with the true coefficients: right at 1/2
        # only, off by the factor 7 / (1/lambda1^2 + 1/lambda2^2 - 1) elsewhere (entry 8)
        Xs, Xc = th.harmonics[1]
        printed = pf.delta_x_ab(0.1, Xs[0], Xc[0], Xs[1], Xc[1])
        ratio = printed / th.delta_x_per_eps2
        assert ratio == pytest.approx(7 / (1 / lam**2 + 1 / (1 - lam) ** 2 - 1), rel=1e-12)
        assert (abs(ratio - 1) < 1e-12) == (lam == 0.5)
    # the sign holds for every lambda1 (passive arm ahead); the size does not: at lambda1 = 0.3
    # the swimmer goes 1.91 times as far as at 1/2, and 1/2 lies near the minimum of |delta_x|
    assert all(v[0] < 0 for v in LO.values())
    assert LO[0.3][0] / LO[0.5][0] == pytest.approx(1.911, abs=1e-3)
    best = minimize_scalar(lambda lam: abs(leading_order(_table2_at(lam), f).delta_x_per_eps2),
                           bounds=(0.3, 0.75), method="bounded", options={"xatol": 1e-6})
    assert best.x == pytest.approx(0.5558, abs=1e-3)
    assert abs(leading_order(_table2_at(best.x), f).delta_x_per_eps2) == pytest.approx(6.643e-3, rel=1e-3)


def test_erratum_table2_orbit_at_eps_07_depends_on_the_assumed_lambda1():
    f = table_forcing("muscle-spring")
    for lam, (dx, realisable) in ORBIT.items():
        orb = periodic_orbit(_table2_at(lam), f, 0.7)
        assert orb.delta_x == pytest.approx(dx, rel=1e-4), lam
        assert orb.realisable is realisable, lam
    # lambda1 = 0.7: the muscle arm (rest length 0.3) comes within 5e-4 of contact (2 alpha)
    # already at eps = 0.5; at 0.7 there is no orbit with the spheres apart
    near = periodic_orbit(_table2_at(0.7), f, 0.5)
    assert 0.2 < near.Lambda[1].min() < 0.2005
    with pytest.raises(HydroError, match="overlap"):
        periodic_orbit(_table2_at(0.7), f, 0.7)

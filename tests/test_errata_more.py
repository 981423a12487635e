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
        assert th.delta_x_paper_per_eps2 == pytest.approx(dx, rel=1e-5), lam
        assert th.delta_x_per_eps2 == pytest.approx(dx_oseen, rel=1e-5), lam
        assert th.work_per_eps2 == pytest.approx(W, rel=1e-5), lam
        # eq. deltax_ab (7 pi alpha / 3 for the curl) with the true coefficients: right at 1/2
        # only, off by the factor 7 / (1/lambda1^2 + 1/lambda2^2 - 1) elsewhere (entry 8)
        Xs, Xc = th.harmonics[1]
        printed = pf.delta_x_ab(0.1, Xs[0], Xc[0], Xs[1], Xc[1])
        ratio = printed / th.delta_x_paper_per_eps2
        assert ratio == pytest.approx(7 / (1 / lam**2 + 1 / (1 - lam) ** 2 - 1), rel=1e-12)
        assert (abs(ratio - 1) < 1e-12) == (lam == 0.5)
    # the sign holds for every lambda1 (passive arm ahead); the size does not: at lambda1 = 0.3
    # the swimmer goes 1.91 times as far as at 1/2, and 1/2 lies near the minimum of |delta_x|
    assert all(v[0] < 0 for v in LO.values())
    assert LO[0.3][0] / LO[0.5][0] == pytest.approx(1.911, abs=1e-3)
    best = minimize_scalar(lambda lam: abs(leading_order(_table2_at(lam), f).delta_x_paper_per_eps2),
                           bounds=(0.3, 0.75), method="bounded", options={"xatol": 1e-6})
    assert best.x == pytest.approx(0.5558, abs=1e-3)
    assert abs(leading_order(_table2_at(best.x), f).delta_x_paper_per_eps2) == pytest.approx(6.643e-3, rel=1e-3)


def test_erratum_table2_orbit_at_eps_07_depends_on_the_assumed_lambda1():
    f = table_forcing("muscle-spring")
    for lam, (dx, realisable) in ORBIT.items():
        orb = periodic_orbit(_table2_at(lam), f, 0.7)
        assert orb.delta_x_paper == pytest.approx(dx, rel=1e-4), lam     # ERRATA's table: V_0
        assert orb.realisable is realisable, lam
    # lambda1 = 0.7: the muscle arm (rest length 0.3) comes within 5e-4 of contact (2 alpha)
    # already at eps = 0.5; at 0.7 there is no orbit with the spheres apart
    near = periodic_orbit(_table2_at(0.7), f, 0.5)
    assert 0.2 < near.Lambda[1].min() < 0.2005
    with pytest.raises(HydroError, match="overlap"):
        periodic_orbit(_table2_at(0.7), f, 0.7)


# --- Section 1.4: the count of non-dimensional numbers ---------------------------------------

# (M, L, T) exponents of the physical constants
DIMENSIONS = {"mu": (1, -1, -1), "a": (0, 1, 0), "l1": (0, 1, 0), "l2": (0, 1, 0),
              "ks": (1, 0, -2), "kp": (1, 0, -2), "B": (1, 0, -1), "h": (1, 0, -2), "omega": (0, 0, -1)}


def _numbers(variant, values):
    """log of the dimensionless numbers that Params carries, from the physical constants."""
    v = dict(values)
    arm = lambda name: (v[name + "1"], v[name + "2"]) if name + "1" in v else (v[name + "2"],) * 2  # noqa: E731
    phys = PhysicalParams(variant=variant, mu=v["mu"], a=v["a"], l1=v["l1"], l2=v["l2"],
                          ks=arm("ks"), kp=arm("kp"), B=arm("B"), h=v.get("h"), omega=v["omega"])
    p, _ = phys.to_dimensionless()
    arms = (0, 1) if variant == "two-muscle" else (1,)
    out = [x[i] for x in (p.Js, p.Jp, p.K) for i in arms] + [p.alpha, p.lambda1]
    return np.log(out + ([p.H] if variant == "muscle-spring" else []))


@pytest.mark.parametrize("variant, count", [("two-muscle", 8), ("muscle-spring", 6)])
def test_erratum_count_of_non_dimensional_numbers(variant, count):
    """Section 1.4: "through 6 non-dimensional numbers".  Buckingham: 11 constants (mu, a, l1, l2,
    ks, kp, B of each arm, omega) in 3 dimensions give 8 groups, and Js,i, Jp,i, K_i, alpha,
    lambda1 are 8 independent ones; 6 is the count of the muscle-spring swimmer of section 1.5
    (Js,2, Jp,2, K_2, H, alpha, lambda1: 9 constants)."""
    base = {"mu": 1e-3, "a": 1e-4, "l1": 4e-4, "l2": 6e-4, "omega": 2.0}
    if variant == "two-muscle":
        base.update(ks1=2e-6, ks2=3e-6, kp1=1.5e-6, kp2=1e-6, B1=5e-7, B2=7e-7)
    else:
        base.update(ks2=2e-6, kp2=1.5e-6, B2=5e-7, h=5e-6)
    names = list(base)
    dims = np.array([DIMENSIONS[n if n in DIMENSIONS else n[:-1]] for n in names], float)
    assert len(names) - np.linalg.matrix_rank(dims) == count
    # d log(numbers) / d log(constants), by central differences
    step = 1e-6
    jac = []
    for n in names:
        up, down = dict(base), dict(base)
        up[n] *= math.exp(step)
        down[n] *= math.exp(-step)
        jac.append((_numbers(variant, up) - _numbers(variant, down)) / (2 * step))
    jac = np.array(jac).T
    assert jac.shape == (count, len(names))
    assert np.linalg.matrix_rank(jac, tol=1e-6) == count     # independent
    assert np.allclose(jac @ dims, 0.0, atol=1e-6)            # dimensionless


# --- Entry 6: section 2.4's exponents ------------------------------------------------------

CLAIMS = pf.ASYMPTOTIC_CLAIMS
OMEGAS = {"high": (1e3, 1e4), "low": (1e-4, 1e-3)}
OUT_OF_PHASE = (1.0, 0.0, 0.0, 1.0)    # the arms a quarter period apart: the forcing loop has area
# true exponents at leading order: {convention: {end: {quantity: exponent}}}
IN_PHASE_EXPONENTS = {       # Table 1 (in phase), Table 2 (one muscle, any forcing)
    "fixed-eps": {"high": {"delta_x": -3, "work": 0, "zeta": 3, "eta": -6},
                  "low": {"delta_x": 3, "work": 2, "zeta": -1, "eta": 4}},
    "fixed-force": {"high": {"delta_x": -5, "work": -2, "zeta": 3, "eta": -8},
                    "low": {"delta_x": 1, "work": 0, "zeta": -1, "eta": 2}}}
OUT_OF_PHASE_EXPONENTS = {
    "fixed-eps": {"high": {"delta_x": -2, "work": 0, "zeta": 2, "eta": -4},
                  "low": {"delta_x": 2, "work": 2, "zeta": 0, "eta": 2}},
    "fixed-force": {"high": {"delta_x": -4, "work": -2, "zeta": 2, "eta": -6},
                    "low": {"delta_x": 0, "work": 0, "zeta": 0, "eta": 0}}}
# the paper's six claims, in CLAIMS' order
VERDICTS = {
    ("in phase", "fixed-eps"): ("not sharp", "not sharp", "false", "sharp", "not sharp", "not sharp"),
    ("in phase", "fixed-force"): ("not sharp", "false", "false", "sharp", "not sharp", "false"),
    ("out of phase", "fixed-eps"): ("sharp", "sharp", "sharp", "not sharp", "sharp", "false"),
    ("out of phase", "fixed-force"): ("not sharp", "false", "sharp", "not sharp", "not sharp", "false")}


def test_printed_asymptotic_claims_are_transcribed(paper):
    """pf.ASYMPTOTIC_CLAIMS against the align block of section 2.4."""
    powers = {r"1/\omega^2": -2, r"\omega^2": 2, r"1/\omega": -1, r"1/\omega^4": -4, r"\omega^3": 3}
    names = {r"\Delta x": "delta_x", r"\zeta": "zeta", r"\eta": "eta"}
    found = re.findall(r"(\\Delta x|\\zeta|\\eta)\^\{\\text\{\(leading order\)\}\}\s*&=O\(([^)]*)\) "
                       r"\\text\{ for \} \\omega \\rightarrow (\+ \\infty|0)", paper)
    got = {(names[m], "high" if "infty" in end else "low"): powers[p] for m, p, end in found}
    assert len(found) == 6 and got == CLAIMS


def verdict(claimed: int, true: int, end: str) -> str:
    """f = O(omega^claimed) against f ~ omega^true: as omega -> infinity the bound holds iff
    true <= claimed, as omega -> 0 iff true >= claimed; sharp iff they are equal."""
    if true == claimed:
        return "sharp"
    holds = true <= claimed if end == "high" else true >= claimed
    return "not sharp" if holds else "false"


CASES = [("in phase", "Table 1", table1, table_forcing("two-muscle"), IN_PHASE_EXPONENTS),
         ("in phase", "Table 2", table2, table_forcing("muscle-spring"), IN_PHASE_EXPONENTS),
         ("in phase", "Table 2, b~ = 0.6", table2, Forcing(arm2=((1, 0.3, 0.6),)), IN_PHASE_EXPONENTS),
         ("out of phase", "Table 1, (1, 0, 0, 1)", table1, Forcing.first_harmonic(*OUT_OF_PHASE),
          OUT_OF_PHASE_EXPONENTS)]


@pytest.mark.parametrize("kind, name, params, forcing, exponents", CASES, ids=[c[1] for c in CASES])
@pytest.mark.parametrize("convention", ["fixed-eps", "fixed-force"])
def test_erratum_section_2_4_exponents_and_their_verdicts(kind, name, params, forcing, exponents, convention):
    """Every exponent fitted within 0.02 of its integer, and each printed O-claim classified."""
    at = theory_metrics(params(), forcing, 1.0, convention)
    fitted = {}
    for end, omegas in OMEGAS.items():
        rows = [at(w) for w in omegas]
        for quantity, order in exponents[convention][end].items():
            fitted[quantity, end] = fitted_order(omegas, [r[quantity] for r in rows])
            assert fitted[quantity, end] == pytest.approx(order, abs=0.02), (name, convention, end, quantity)
    got = tuple(verdict(claimed, round(fitted[key]), key[1]) for key, claimed in CLAIMS.items())
    assert got == VERDICTS[kind, convention], name



def test_section_2_4_coefficients_are_order_one_over_omega_and_omega_as_printed():
    """"the coefficients a_i, b_i, c_i, d_i are O(1/omega) ... and O(omega)": right and sharp; the
    displacement loses a power because its leading term cancels, not because they are wrong."""
    for params, forcing in ((table1(), table_forcing("two-muscle")), (table2(), table_forcing("muscle-spring"))):
        for (w1, w2), order in ((OMEGAS["high"], -1), (OMEGAS["low"], 1)):
            amp = []
            for w in (w1, w2):
                Xs, Xc = leading_order(params.at_frequency(w), forcing).harmonics[1]
                amp.append((np.abs(np.r_[Xs[:2], Xc[:2]]).max(), np.abs(np.r_[Xs[2:], Xc[2:]]).max()))
            for k in range(2):   # shapes (a, b) and tensions (c, d)
                assert fitted_order([w1, w2], [amp[0][k], amp[1][k]]) == pytest.approx(order, abs=0.01)


def _mode_formula(p, a1, b1, a2, b2):
    """delta_x / eps^2 from the decoupled modes (compare/derive_errata.py, section_2_4)."""
    Js, Jp, K = p.Js[0], p.Jp[0], p.K[0]
    Q, R = pf.QR(p.alpha)
    H = lambda q: -Js * q / (1 + Jp * K * q + 1j * (K * q - Js - Jp))  # noqa: E731
    h = np.conj(H(Q - R)) * H(Q + R)
    return 7 * math.pi * p.alpha / 3 * (h.real * (b1 * a2 - b2 * a1)
                                         + h.imag * (a2**2 + b2**2 - a1**2 - b1**2) / 2)


def test_section_2_4_why_the_paper_forcing_loses_a_power():
    """delta_x = (7 pi alpha/3)[Re h (b~1 a~2 - b~2 a~1) + Im h (|s2|^2 - |s1|^2)/2] with h of
    order omega^-2 (Re) and omega^-3 (Im) as omega -> infinity, omega^2 and omega^3 as omega -> 0.
    The first bracket is the area of the forcing loop: zero for the paper's in-phase arms, so
    their delta_x is one power smaller at both ends."""
    rng = np.random.default_rng(5)
    for w in (1e-3, 0.3, 1.0, 4.0, 1e3):
        p = table1().at_frequency(w)
        for x in [(1.0, 0.0, 0.25, 0.0), OUT_OF_PHASE, *rng.normal(size=(3, 4))]:
            th = leading_order(p, Forcing.first_harmonic(*x))
            assert _mode_formula(p, *x) == pytest.approx(th.delta_x_paper_per_eps2, rel=1e-9, abs=1e-22)
    # the leading terms (derive_errata.py): (7 pi alpha/3) Js^2 (Q^2 - R^2) and (7 pi alpha/3)
    # (Js/(Jp K))^2 times the area; Table 1: Js, Jp, K = 4, 3, 2 at omega = 1
    p = table1()
    Q, R = pf.QR(p.alpha)
    c = 7 * math.pi * p.alpha / 3
    area = 0.0 * 0.0 - 1.0 * 1.0           # b~1 a~2 - b~2 a~1 for (1, 0, 0, 1)
    f = Forcing.first_harmonic(*OUT_OF_PHASE)
    high = leading_order(p.at_frequency(1e4), f).delta_x_paper_per_eps2 * 1e4**2
    low = leading_order(p.at_frequency(1e-4), f).delta_x_paper_per_eps2 / 1e-4**2
    assert high == pytest.approx(c * 16 * (Q**2 - R**2) * area, rel=1e-3)
    assert low == pytest.approx(c * (4 / 6) ** 2 * area, rel=1e-3)


def test_section_2_4_conclusion_fails_for_an_out_of_phase_forcing():
    """The interior optima of section 2.4 need delta_x, eta -> 0 and zeta -> infinity at both ends.
    They exist for the paper's forcings (tests/test_optimize.py), not for (1, 0, 0, 1): with eps
    fixed zeta falls monotonically to its omega -> 0 limit (no omega_zeta), and with the force
    fixed none of the three optima is interior."""
    p, f = table1(), Forcing.first_harmonic(*OUT_OF_PHASE)
    at = theory_metrics(p, f, 0.5)
    # from omega = 1e-3 up (below it zeta - zeta(0) ~ omega^2 sinks under the round-off)
    omegas = np.geomspace(1e-3, 1e2, 51)
    zeta = np.array([at(w)["zeta"] for w in omegas])
    assert np.all(np.diff(zeta) > 0)
    assert zeta[0] == pytest.approx(17.9325, abs=1e-4)
    rise = zeta[:8] - 17.932452   # zeta(0+) to 1e-6 (the limit of the leading order)
    assert fitted_order(omegas[:8], rise) == pytest.approx(2.0, abs=0.05)
    fixed_eps = optimal_frequencies(at, omega_range=(1e-3, 1e2), grid=41)
    assert fixed_eps["zeta"].at_boundary and fixed_eps["zeta"].omega == pytest.approx(1e-3)
    assert not fixed_eps["delta_x"].at_boundary and not fixed_eps["eta"].at_boundary
    assert fixed_eps["delta_x"].omega == pytest.approx(2.24, abs=0.01)
    assert fixed_eps["eta"].omega == pytest.approx(1.25, abs=0.01)
    fixed_force = optimal_frequencies(theory_metrics(p, f, 0.5, "fixed-force"), omega_range=(1e-3, 1e2), grid=41)
    for m in ("delta_x", "zeta", "eta"):
        assert fixed_force[m].at_boundary and fixed_force[m].omega == pytest.approx(1e-3), m
    # the paper's forcing, same range: all interior under both conventions
    for conv in ("fixed-eps", "fixed-force"):
        paper = optimal_frequencies(theory_metrics(p, table_forcing("two-muscle"), 0.5, conv),
                                    omega_range=(1e-3, 1e2), grid=41)
        assert not any(o.at_boundary for o in paper.values()), conv


def _comparisons():
    """Comparisons as crosscheck.routes_and_budget makes them (only what errata_checks reads)."""
    from mjswim.studies.crosscheck import LO_PAPER, SwimmerComparison

    names = (LO_PAPER, "reduced ODE (exact Oseen mean)", "MuJoCo (St, dt -> 0)")
    out = []
    for p in (table1(), table2()):
        f = table_forcing(p.variant)
        dx = leading_order(p, f).delta_x_paper_per_eps2 * 0.49
        out.append(SwimmerComparison(p.variant, p, f, 0.7, routes={k: {"delta_x": dx} for k in names}))
    return out


def test_errata_rows_on_section_2_4_follow_the_classification():
    from mjswim.studies.crosscheck import errata_checks

    rows = {r["claim"]: r for r in errata_checks(_comparisons())}
    dx = rows["delta_x = O(1/omega^2) as omega -> infinity (section 2.4)"]
    zeta = rows["zeta = O(omega^2) as omega -> infinity (section 2.4)"]
    assert dx["holds"] is True and "holds, not sharp" in dx["routes"] and "-3.000" in dx["routes"]
    assert zeta["holds"] is False and "false" in zeta["routes"] and "3.000" in zeta["routes"]


# --- The constrained optimum: two vertices ---------------------------------------------------

def _mirror(x):
    """Swap the arms (sphere 1 <-> sphere 3, x -> -x): a symmetry of Table 1 (identical arms,
    lambda1 = 1/2) that reverses delta_x and keeps W."""
    x = np.asarray(x, float)
    return np.r_[x[2:], x[:2]]


def test_constrained_optimum_is_two_vertices_swimming_opposite_ways():
    """Under |a~_j| + |b~_j| <= 1, (1, 0, 0, 1) and (1, 0, 0, -1) tie: the second is the first's
    mirror image delayed a quarter period, so |delta_x|, W and eta agree and delta_x changes
    sign; with their quarter-period shifts (which keep the constraint) eight vertices tie."""
    p = table1()
    Q = quadratic_forms(p)
    plus, minus = np.array([1.0, 0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0, -1.0])
    assert np.allclose(time_shift(_mirror(plus), -math.pi / 2), minus, atol=1e-15)
    for x in np.random.default_rng(2).normal(size=(5, 4)):
        assert Q.delta_x(_mirror(x)) == pytest.approx(-Q.delta_x(x), rel=1e-10)
        assert Q.work(_mirror(x)) == pytest.approx(Q.work(x), rel=1e-10)
    # the 16 vertices: 8 tie at the maximum (4 each way), the other 8 (arms in phase or in
    # anti-phase, equal amplitude) do not swim at all
    arm = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]
    values = np.array([Q.delta_x(np.r_[u, v]) for u in arm for v in arm])
    works = np.array([Q.work(np.r_[u, v]) for u in arm for v in arm])
    best = np.abs(values).max()
    tied = np.isclose(np.abs(values), best, rtol=1e-12)
    assert tied.sum() == 8 and (values[tied] > 0).sum() == 4
    assert np.allclose(works[tied], works[tied][0], rtol=1e-12)
    assert np.all(np.abs(values[~tied]) < 1e-12 * best)
    # on a fine grid of both arms' boundaries the maximum is reached only at those vertices
    theta = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    dirs = np.stack([c, s], axis=1) / (np.abs(c) + np.abs(s))[:, None]
    X = np.concatenate([np.repeat(dirs, len(dirs), 0), np.tile(dirs, (len(dirs), 1))], axis=1)
    grid = np.abs(np.einsum("ki,ij,kj->k", X, Q.D, X))
    top = X[grid > best * (1 - 1e-9)]
    assert grid.max() <= best * (1 + 1e-12) and len(top) == 8
    assert np.allclose(np.abs(top), np.abs(top).round(), atol=1e-12)   # each one a vertex
    # the reduced ODE at the paper's eps: the mirror symmetry is exact, so the ODE's gains over
    # the paper's forcing (7.72, 28.6) hold for both; (1, 0, 0, -1) swims the paper's way
    paper = periodic_orbit(p, table_forcing("two-muscle"), 0.7)
    op, om = (periodic_orbit(p, Forcing.first_harmonic(*x), 0.7) for x in (plus, minus))
    assert om.delta_x == pytest.approx(-op.delta_x, rel=1e-9)
    assert om.delta_x_paper == pytest.approx(-op.delta_x_paper, rel=1e-9)
    assert om.work == pytest.approx(op.work, rel=1e-9) and om.eta == pytest.approx(op.eta, rel=1e-9)
    assert np.sign(om.delta_x) == np.sign(paper.delta_x) == -np.sign(op.delta_x)
    assert Q.delta_x(minus) > 0 > Q.delta_x(plus)
    # the gains as the paper measures them, by its velocity formula (as the leading order's D)
    assert round(abs(om.delta_x_paper / paper.delta_x_paper), 2) == 7.72
    assert round(om.eta_paper / paper.eta_paper, 1) == 28.6


# --- Slips of the text ----------------------------------------------------------------------

def test_typos_of_the_text_are_still_there(paper):
    """The slips listed under "Typos" that this file checks: if the source is corrected, the
    test says so and ERRATA.md must follow."""
    nondim = _section(paper, r"\subsection{Non-dimensionalization}", r"\subsection{TSS with one muscle")
    assert "through $6$ non-dimensional numbers" in nondim
    appendix = paper[paper.index(r"\appendix"):]
    a1 = _section(appendix, r"\subsection{TSS with two muscle-like arms}", r"\subsection{TSS with one")
    assert r"$c_{1,j}$, $c_2{j}$, $d_{1,j}$" in a1
    a2 = appendix[appendix.index(r"\subsection{TSS with one muscle-like arm"):]
    assert r"Let $X=(u_1^{(1)},u_2^{(2)},\tau_2^{(2)})^{tr}$ be the leading order term" in a2
    body = paper[:paper.index(r"\appendix")]
    sec34 = body[body.rindex(r"\subsection{Optimization}"):]
    assert r"\mu \omega l^3 W_2" in sec34 and r"W=\pi \Big[ \frac{1}{K} (\tilde b c_2" in sec34
    assert "W_2" not in sec34[sec34.index(r"W=\pi"):]       # the formula and what follows say W
    labels = re.findall(r"\\label\{([^}]*)\}", paper)
    twice = {name for name in labels if labels.count(name) > 1}
    assert twice == {"linear_problem_N"}
    first, second = [m.start() for m in re.finditer(r"\\label\{linear_problem_N\}", paper)]
    assert first < paper.index(r"\appendix") < second
    # section 3.2's reference to it therefore resolves to the appendix's N(j) equation
    assert paper.index(r"if and only if \eqref{linear_problem_N}") < paper.index(r"\appendix")

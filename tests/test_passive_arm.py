"""The passive-arm swimmer (Montino & DeSimone 2015): leading order in d2 against the one-state
ODE (fitted order), the optimal stiffness, the sign (which arm leads), the multiplier."""

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from mjswim.models import beads
from mjswim.errors import ParameterError
from mjswim.models.passive_arm import (PassiveArmModel, PassiveArmParams, leading_order, periodic_orbit,
                                swimmer_spec)
from mjswim.settings import OrbitSettings
from mjswim.swimmers import load_swimmer

from conftest import fitted_order

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("damping", [0.0, 0.4])
def test_leading_order_is_the_small_stroke_limit_of_the_ode(damping):
    """delta_x / d2^2, W / d2^2 of the orbit tend to the leading order, the difference falling
    as d2^2 (the next term of an even expansion).  Both routes are accurate to ~1e-11
    relative, far below the smallest difference (~3e-5 relative at d2 = 0.005)."""
    base = PassiveArmParams(H=2.0, damping=damping)
    th = leading_order(base)
    d2s = np.array([0.04, 0.02, 0.01, 0.005])
    # the orbit's name -> the leading order's (whose delta_x is still the paper's V_0)
    pairs = {"delta_x_paper": "delta_x_paper_per_d2sq", "delta_x": "delta_x_per_d2sq",
             "work": "work_per_d2sq"}
    errors = {name: [] for name in pairs}
    for d2 in d2s:
        p = PassiveArmParams(H=2.0, damping=damping, d2=float(d2))
        orb = periodic_orbit(p)
        for name, lo in pairs.items():
            errors[name].append(getattr(orb, name) / d2**2 - getattr(th, lo))
    for name, err in errors.items():
        assert fitted_order(d2s, err) == pytest.approx(2.0, abs=0.1), name
        assert abs(err[-1]) < 1e-3 * abs(getattr(th, pairs[name]))


def test_the_multiplier_tends_to_the_linear_relaxation():
    p = PassiveArmParams(H=0.5, d2=0.005)
    th = leading_order(p)
    multipliers = periodic_orbit(p).floquet_multipliers
    assert len(multipliers) == 1
    assert multipliers[0] == pytest.approx(math.exp(-2 * math.pi * th.kappa), rel=1e-4)


def test_the_analytic_jacobian_is_the_derivative():
    model = PassiveArmModel(PassiveArmParams(H=1.3, damping=0.2, d2=0.2))
    for t in (0.0, 1.0, 4.0):
        for L1 in (0.4, 0.5, 0.57):
            h = 1e-6
            fd = (model.rhs(t, [L1 + h])[0] - model.rhs(t, [L1 - h])[0]) / (2 * h)
            assert model.jacobian(t, [L1])[0, 0] == pytest.approx(fd, rel=1e-7)


@pytest.mark.parametrize("damping", [0.0, 0.5])
def test_the_optimal_stiffness(damping):
    """|delta_x| of the ODE at small d2, maximised over H numerically, peaks at the leading
    order's H_opt (kappa = 1: the passive arm relaxes at the actuation frequency).  At
    d2 = 0.01 the O(d2^2) shift of the optimum is ~1e-4 relative; 2e-3 leaves room for the
    optimiser's tolerance."""
    th = leading_order(PassiveArmParams(damping=damping))
    assert leading_order(PassiveArmParams(H=th.H_opt, damping=damping)).kappa == pytest.approx(1.0)

    def minus_distance(logH):
        return periodic_orbit(PassiveArmParams(H=math.exp(logH), damping=damping, d2=0.01)).delta_x

    # delta_x < 0 everywhere, so the largest |delta_x| is the minimum of delta_x.
    best = minimize_scalar(minus_distance, bounds=(math.log(0.1), math.log(20.0)), method="bounded",
                           options={"xatol": 1e-4})
    assert math.exp(best.x) == pytest.approx(th.H_opt, rel=2e-3)
    assert best.fun / 0.01**2 == pytest.approx(th.delta_x_opt_per_d2sq, rel=2e-3)
    # The optimum is interior: softer and stiffer springs both swim less.
    for H in (th.H_opt / 4, th.H_opt * 4):
        assert abs(leading_order(PassiveArmParams(H=H, damping=damping)).delta_x_per_d2sq) \
            < 0.7 * abs(th.delta_x_opt_per_d2sq)


@pytest.mark.parametrize("mobility", ["oseen", "rpy"])
def test_the_swimmer_moves_with_the_passive_arm_ahead(mobility):
    """The 2015 paper's main qualitative result: delta_x < 0 (towards sphere 1, the end of the
    passive arm 1) for every stiffness, geometry and stroke amplitude tried, up to strokes that
    bring the spheres within 10 % of contact; the paper's velocity formula V_0 agrees."""
    for lambda1 in (0.3, 0.5, 0.7):
        for H in (0.05, 1.0, 20.0):
            th = leading_order(PassiveArmParams(lambda1=lambda1, H=H), mobility)
            assert th.delta_x_per_d2sq < 0 and th.delta_x_paper_per_d2sq < 0
            d2 = 0.9 * ((1 - lambda1) - 0.2)
            try:
                orb = periodic_orbit(PassiveArmParams(lambda1=lambda1, H=H, d2=d2), mobility)
            except Exception as err:          # a soft spring lets arm 1 collapse at large strokes
                assert "overlap" in str(err)
                continue
            assert orb.delta_x < 0 and orb.delta_x_paper < 0


def test_no_stroke_no_motion_and_swapping_the_phase_changes_nothing():
    assert periodic_orbit(PassiveArmParams(d2=0.0)).delta_x == 0.0
    a = periodic_orbit(PassiveArmParams(phi2=0.0))
    b = periodic_orbit(PassiveArmParams(phi2=1.0))        # a shift in time: the same orbit
    assert b.delta_x == pytest.approx(a.delta_x, rel=1e-8)
    assert b.work == pytest.approx(a.work, rel=1e-8)


def test_the_example_file_is_the_default_swimmer_and_the_general_route_agrees():
    p = PassiveArmParams()
    assert load_swimmer("passive-arm") == swimmer_spec(p)
    ref = periodic_orbit(p, "rpy")
    orb = beads.periodic_orbit(load_swimmer("passive-arm"), mobility="rpy")
    assert ref.model == "passive-arm" and ref.spec == load_swimmer("passive-arm").with_mobility("rpy")
    # Both converge Newton to 1e-10: 1e-8 relative is a margin of 100.
    assert orb.delta_x == pytest.approx(ref.delta_x, rel=1e-8)
    assert orb.delta_x_paper == pytest.approx(ref.delta_x_paper, rel=1e-8)
    assert orb.work == pytest.approx(ref.work, rel=1e-8)


@pytest.mark.parametrize("fields, message", [
    ({"alpha": 0.0}, "alpha=0.0 must be > 0"),
    ({"lambda1": 1.0}, "lambda1=1.0 must lie in"),
    ({"H": -1.0}, "H=-1.0 must be > 0"),
    ({"damping": -0.1}, "damping=-0.1 must be >= 0"),
    ({"d2": 0.31}, "d2=0.31: arm 2 would shrink"),
    ({"alpha": 0.3}, "alpha=0.3 makes spheres 1 and 2 overlap"),
    ({"phi2": float("nan")}, "phi2=nan must be a finite number"),
    ({"H": "5"}, "H='5' must be a finite number"),
])
def test_bad_parameters_say_what_to_change(fields, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        PassiveArmParams(**fields)


def test_results_are_json_numbers():
    import json
    th = json.loads(json.dumps(leading_order(PassiveArmParams()).as_dict(), allow_nan=False))
    assert th["leading_arm"] == "passive (arm 1)" and th["H_opt"] > 0
    orb = json.loads(json.dumps(periodic_orbit(PassiveArmParams()).as_dict(), allow_nan=False))
    assert orb["delta_x"] < 0 and len(orb["floquet_multipliers"]) == 1
    assert orb["params"] == PassiveArmParams().as_dict() and orb["eps"] is None


def test_the_figure_script_runs(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "fig_passive_arm.py"), "--quick",
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (tmp_path / "passive_arm.png").read_bytes()[:4] == b"\x89PNG"
    assert len((tmp_path / "passive_arm.csv").read_text().splitlines()) == 1 + 7   # header, 7 H
    assert "passive arm ahead" in r.stdout


SOFTMOBILITY = ROOT / "compare" / "softmobility_passive_arm.py"


def test_the_softmobility_script_says_clearly_when_softmobility_is_missing():
    hide = ("import runpy, sys; sys.modules['softmobility'] = None; sys.argv = [sys.argv[1], '--quick']; "
            "runpy.run_path(sys.argv[0], run_name='__main__')")
    r = subprocess.run([sys.executable, "-c", hide, str(SOFTMOBILITY)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "SoftMobility is not installed" in r.stdout and "pip install softmobility" in r.stdout


@pytest.mark.slow
def test_softmobility_agrees_with_the_passive_arm_ode():
    """SoftMobility's RK4 (400 steps per period) against the ODE under RPY: its time-stepping
    error is ~dt^4 ~ 1e-9 relative; 1e-6 leaves a margin for its transient after 4 periods."""
    pytest.importorskip("softmobility")
    r = subprocess.run([sys.executable, str(SOFTMOBILITY), "--quick"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line.split() for line in r.stdout.splitlines() if line.strip() and line.split()[0][0].isdigit()]
    assert len(rows) == 2
    for row in rows:
        assert abs(float(row[3])) < 1e-6, row


# -- the two solvers -----------------------------------------------------------------------------

@pytest.mark.parametrize("H", [0.05, 1.592, 200.0])
def test_collocation_agrees_with_shooting_and_converges(H):
    p = dataclasses.replace(PassiveArmParams(), H=H)
    a = periodic_orbit(p)
    b = periodic_orbit(p, settings=OrbitSettings(solver="shooting"))
    fine = periodic_orbit(p, settings=OrbitSettings(modes=64, floquet_steps=256, tail_tol=1e-13))
    assert a.solver.name == "collocation" and b.solver.name == "shooting"
    for name in ("delta_x", "delta_x_paper", "work"):
        # the convergence study (default against four times the harmonics) ...
        assert getattr(a, name) == pytest.approx(getattr(fine, name), rel=1e-10)
        # ... and shooting, whose LSODA at rtol 1e-11 is the looser of the two (4e-9 at H = 200)
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-8)
    assert a.floquet_multipliers[0] == pytest.approx(b.floquet_multipliers[0], rel=1e-6, abs=1e-12)
    assert np.allclose(a.Lambda, b.Lambda, atol=1e-9)
    assert np.allclose(a.xi, b.xi, atol=1e-11) and np.allclose(a.xi_paper, b.xi_paper, atol=1e-11)


def test_the_cost_does_not_grow_with_the_stiffness_nor_the_error():
    """Evaluation counts from H = 0.05 to 2e6 (relaxation 1e6 times faster than the period), and
    delta_x converged in the harmonics at every H: the field holds Lambda1 - lambda1 itself, so
    the spring's H u keeps its digits (from Lambda1 the drift at H = 2e6, 2e-9, was only good to
    6e-4).  Measured: 2e-10 at H = 2e6, 4e-14 at H = 200."""
    costs = []
    for H in (0.05, 1.592, 200.0, 2e6):
        p = dataclasses.replace(PassiveArmParams(), H=H)
        orb = periodic_orbit(p)
        fine = periodic_orbit(p, settings=OrbitSettings(modes=128, tail_tol=1e-13))
        assert orb.delta_x == pytest.approx(fine.delta_x, rel=1e-9)
        assert orb.delta_x_paper == pytest.approx(fine.delta_x_paper, rel=1e-9)
        costs.append(orb.solver.rhs_evaluations + orb.solver.jacobian_evaluations)
    assert max(costs) / min(costs) < 3.0

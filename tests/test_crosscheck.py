"""`mjswim crosscheck --quick` end to end: agreement thresholds and every output file."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mjswim.metrics import sigma_dot, work_from_samples
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2
from mjswim.reduced import periodic_orbit

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("crosscheck")
    r = subprocess.run([SCRIPT, "crosscheck", "--quick", "--out", str(out)], capture_output=True,
                       text=True, timeout=900)
    return r, out


def test_quick_crosscheck_meets_the_mujoco_thresholds(quick_run):
    r, out = quick_run
    assert r.returncode == 0, r.stderr[-3000:]
    results = json.loads((out / "results.json").read_text())
    assert {s["variant"] for s in results["swimmers"]} == {"two-muscle", "muscle-spring"}
    for s in results["swimmers"]:
        ag = s["agreement"]
        assert abs(ag["delta_x_relative"]) < 1e-3
        assert ag["loop_error"] < 1e-3 and ag["tension_error"] < 1e-3
        # the budget telescopes: its chain rows add up to the total
        chain = [b["delta_x"] for b in s["budget"] if b["in_chain"]]
        assert sum(chain[:-1]) == pytest.approx(chain[-1], rel=1e-9)
    assert "versions" in results["meta"] and "mujoco" in results["meta"]["versions"]


def test_quick_crosscheck_writes_every_figure_and_table(quick_run):
    r, out = quick_run
    report = (out / "report.md").read_text()
    for variant in ("two-muscle", "muscle-spring"):
        for fig in ("loops", "time_series", "frequency"):
            png, data = out / f"{fig}_{variant}.png", out / f"{fig}_{variant}.csv"
            assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"
            assert len(data.read_text().splitlines()) > 10
            assert png.name in report and data.name in report
    assert "Error budget" in report and "Errata" in report
    assert "two-muscle" in r.stdout and "within the 1e-3 thresholds" in r.stdout


@pytest.mark.parametrize("p", [table1(), table2()])
def test_work_from_samples_matches_the_orbit_quadrature(p):
    # The independent route used for MuJoCo's W: integration by parts on samples.
    f = table_forcing(p.variant)
    orb = periodic_orbit(p, f, 0.5, samples=101)
    K = [p.K[i] if i in p.muscle_arms else None for i in range(2)]
    W = work_from_samples(orb.t, sigma_dot(f, 0.5, orb.t), orb.tau, orb.Lambda, K)
    assert W == pytest.approx(orb.work, rel=1e-8)


def test_safe_split_keeps_every_element_positive_or_says_why():
    from mjswim.reduced import UnrealisableMuscle, rest_length_split

    p = table1()
    orb = periodic_orbit(p, table_forcing("two-muscle"), 0.7)
    f = rest_length_split(p, orb)
    assert orb.realisable
    for i in (0, 1):
        s = (1 - f) * p.lambdas[i] + orb.tau[i] / p.K[i]      # series spring length
        assert s.min() > 0 and (orb.Lambda[i] - s).min() > 0  # and the CE's
    fast = p.at_frequency(3.0)   # soft series springs: the arm cannot hold their stretch
    orb_fast = periodic_orbit(fast, table_forcing("two-muscle"), 0.7)
    assert not orb_fast.realisable
    with pytest.raises(UnrealisableMuscle, match="not physically realisable"):
        rest_length_split(fast, orb_fast)


@pytest.mark.parametrize("p", [table1(), table2()])
def test_mujoco_work_agrees_with_the_reduced_model(p):
    from mjswim.simulate import simulate

    f = table_forcing(p.variant)
    orb = periodic_orbit(p, f, 0.7)
    res = simulate(p, f, 0.7, periods=2, levels=2, orbit=orb)
    # the tension error is ~1e-5 of max |tau| after extrapolation at these settings
    assert res.work == pytest.approx(orb.work, rel=1e-4)

"""The command line through the installed script."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


def run(*args):
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=300)


def _imported(*args):
    """Top-level packages the installed script imports for ``mjswim ARGS`` (-X importtime)."""
    r = subprocess.run([sys.executable, "-X", "importtime", SCRIPT, *args], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    names = {line.split("|")[-1].strip().split(".")[0] for line in r.stderr.splitlines()
             if line.startswith("import time:")}
    return r.stdout, names


def test_help_imports_no_heavy_module_and_lists_commands():
    out, names = _imported("--help")
    for cmd in ("theory", "ode", "optimize", "simulate", "render", "sweep", "sweep-plot", "crosscheck"):
        assert cmd in out
    assert "argparse" in names                     # the measurement sees imports at all
    assert not names & {"numpy", "scipy", "mujoco", "matplotlib"}, names


@pytest.mark.parametrize("command", ["theory", "ode", "optimize", "simulate", "render", "sweep",
                                     "sweep-plot", "crosscheck"])
def test_command_help_imports_neither_mujoco_nor_scipy(command):
    out, names = _imported(command, "--help")
    assert f"mjswim {command}" in out
    assert not names & {"scipy", "mujoco", "matplotlib"}, names


def test_theory_json_fields_and_echo():
    r = run("theory", "--variant", "muscle-spring", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("delta_x_per_eps2", "delta_x_paper_per_eps2", "work_per_eps2", "zeta", "eta_per_eps2",
                "zeta_paper", "eta_paper_per_eps2", "eigenvalues", "stable"):
        assert key in d
    assert d["params"]["H"] == 5.0 and d["forcing"]["arm2"] == [[1, 1.0, 0.0]]
    assert d["delta_x_paper_per_eps2"] < 0 and d["stable"] is True


def test_ode_json_agrees_with_library():
    from mjswim.forcing import Forcing
    from mjswim.params import table1
    from mjswim.models.reduced import periodic_orbit

    r = run("ode", "--eps", "0.3", "--a2", "0.5", "--b2", "0.2", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    orb = periodic_orbit(table1(), Forcing.first_harmonic(1.0, 0.0, 0.5, 0.2), 0.3)
    assert d["delta_x"] == pytest.approx(orb.delta_x, rel=1e-12)
    assert d["delta_x_paper"] == pytest.approx(orb.delta_x_paper, rel=1e-12)
    for key in ("work", "zeta", "eta", "zeta_paper", "eta_paper", "floquet_multipliers", "solver"):
        assert key in d


def test_forcing_file_and_omega(tmp_path):
    path = tmp_path / "f.json"
    path.write_text(json.dumps({"arm1": [[1, 1.0, 0.0]], "arm2": [[2, 0.0, 0.5]]}))
    r = run("theory", "--forcing", str(path), "--omega", "2", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["params"]["Js"] == [2.0, 2.0] and d["omega"] == 2.0
    assert d["forcing"]["arm2"] == [[2, 0.0, 0.5]]


def test_optimize_json():
    r = run("optimize", "--variant", "muscle-spring", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("omega_delta_x", "omega_zeta", "omega_eta"):
        assert 0.05 < d[key] < 50
    assert d["convention"] == "fixed-eps"


@pytest.mark.parametrize("args, message", [
    (("theory", "--alpha", "0.4"), "overlap"),
    (("theory", "--lambda1", "1.5"), "lambda1"),
    (("theory", "--Js", "-1"), "Js"),
    (("theory", "--variant", "muscle-spring", "--a1", "1"), "passive"),
    (("theory", "--H", "2"), "--H"),
    (("ode",), "--eps"),
    (("ode", "--eps", "-1"), "eps"),
    (("theory", "--forcing", "/nonexistent.json"), "cannot read"),
    (("optimize", "--numerical"), "--eps"),
    (("theory", "--a1", "0", "--a2", "0"), "zero"),
])
def test_bad_input_gives_a_clear_error(args, message):
    r = run(*args)
    assert r.returncode != 0
    assert message in r.stderr
    assert "Traceback" not in r.stderr


def test_ode_says_when_the_muscle_is_not_realisable():
    ok = json.loads(run("ode", "--variant", "muscle-spring", "--eps", "0.7", "--json").stdout)
    bad = run("ode", "--variant", "muscle-spring", "--eps", "0.9")
    assert ok["realisable"] is True
    assert bad.returncode == 0 and "realisable: false" in bad.stdout


def _strict_json(text):
    """json.loads that refuses NaN and Infinity (which Python's json writes by default)."""
    def refuse(name):
        raise ValueError(f"{name} is not JSON")
    return json.loads(text, parse_constant=refuse)


def _sweep_file(tmp_path):
    out = tmp_path / "s.csv"
    r = run("sweep", "--route", "theory", "--param", "eps=0.1:0.7:3", "--workers", "1", "--json",
            "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out, r.stdout


JSON_COMMANDS = [
    ("theory", ["theory", "--variant", "muscle-spring", "--json"]),
    ("ode", ["ode", "--eps", "0.3", "--mobility", "stokes", "--json"]),
    ("optimize", ["optimize", "--grid", "5", "--json"]),
    # The Stokes mobility does not swim: the relative error to a zero reference is undefined,
    # which Python's json would print as NaN.
    ("simulate", ["simulate", "--eps", "0.7", "--periods", "1", "--dt", "0.05", "--levels", "2",
                  "--mobility", "stokes", "--json"]),
    ("sweep", None),
    ("sweep-plot", None),
    ("theory-passive-arm", ["theory", "--variant", "passive-arm", "--json"]),
    ("ode-swimmer", ["ode", "--swimmer", "najafi-golestanian", "--json"]),
    # A collinear swimmer: its rotation is zero, so the angle's relative error is undefined.
    ("simulate-passive-arm", ["simulate", "--variant", "passive-arm", "--periods", "2", "--levels",
                              "2", "--json"]),
    pytest.param("render", ["render", "--variant", "prescribed", "--periods", "0.5",
                            "--frames-per-period", "2", "--width", "32", "--height", "32",
                            "--out", "OUT/frame.png", "--json"], marks=pytest.mark.render),
    pytest.param("crosscheck", ["crosscheck", "--quick", "--variant", "muscle-spring",
                                "--out", "OUT/cc", "--json"], marks=pytest.mark.slow),
]


@pytest.mark.parametrize("command, args", JSON_COMMANDS)
def test_every_command_prints_strict_json(tmp_path, command, args):
    if command == "sweep":
        out = _sweep_file(tmp_path)[1]
    elif command == "sweep-plot":
        path = _sweep_file(tmp_path)[0]
        r = run("sweep-plot", str(path), "--x", "eps", "--out", str(tmp_path / "f.png"), "--json")
        assert r.returncode == 0, r.stderr
        out = r.stdout
    else:
        r = run(*[a.replace("OUT", str(tmp_path)) for a in args])
        assert r.returncode == 0, r.stderr
        out = r.stdout
    d = _strict_json(out)
    assert isinstance(d, dict) and d
    CHECKS[command](d, tmp_path)


def _table(variant):
    from mjswim.studies.crosscheck import table_swimmers
    return next(t for t in table_swimmers() if t[0].variant == variant)


def _check_theory(d, _):
    # the command's numbers are the library's leading order for Table 2, key for key
    from mjswim.models.theory import leading_order
    p, f, _ = _table("muscle-spring")
    th = leading_order(p, f)
    assert d["variant"] == "muscle-spring" and d["mobility"] == "oseen"
    assert d["delta_x_per_eps2"] == pytest.approx(th.delta_x_per_eps2, rel=1e-12)
    assert d["delta_x_paper_per_eps2"] == pytest.approx(th.delta_x_paper_per_eps2, rel=1e-12)
    assert d["zeta"] == pytest.approx(th.zeta, rel=1e-12) and d["zeta"] > 0


def _check_ode(d, _):
    # Stokes' mobility (no interaction) does not swim: the exact mean is zero to the solver's
    # tolerance, the paper's formula (which assumes Oseen) is not offered, zeta is undefined
    assert d["orbit_settings"]["tol"] == 1e-10 and d["mobility"] == "stokes"
    assert abs(d["delta_x"]) < 1e-12 and d["delta_x_paper"] is None and d["zeta"] is None
    assert d["eps"] == 0.3 and d["periodic"] is True and d["stable"] is True
    assert d["solver"]["residual"] < d["orbit_settings"]["tol"]
    assert all(m[0] ** 2 + m[1] ** 2 < 1 for m in d["floquet_multipliers"])


def _check_optimize(d, _):
    # The reported optimum is the leading order's delta_x (per eps^2, the paper's formula, eps
    # fixed) at the reported frequency, and no frequency of the range does better.
    from mjswim.models.theory import leading_order
    p, f, _ = _table("two-muscle")
    assert d["route"] == "theory" and d["velocity"] == "paper" and d["convention"] == "fixed-eps"
    lo, hi = d["omega_range"]
    assert lo < d["omega_delta_x"] < hi and not d["omega_delta_x_at_boundary"]

    def dx(omega):
        return leading_order(p.at_frequency(omega), f).delta_x_paper_per_eps2

    assert d["delta_x_at_optimum"] == pytest.approx(dx(d["omega_delta_x"]), rel=1e-9)
    for omega in (lo, 0.5, 0.9, 1.1, 2.0, hi):
        assert abs(dx(omega)) <= abs(d["delta_x_at_optimum"]) * (1 + 1e-12), omega
    # zeta (the cost of transport) is minimised: no lower at the other optimum's frequency
    zeta_there = leading_order(p.at_frequency(d["omega_delta_x"]), f).zeta
    assert 0 < d["zeta_at_optimum"] <= zeta_there and lo < d["omega_zeta"] < hi


def _check_sweep(d, tmp_path):
    import csv
    assert (d["total"], d["computed"], d["skipped"], d["failed"]) == (3, 3, 0, 0)
    with open(tmp_path / "s.csv") as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.startswith("#"))]
    assert [float(r["eps"]) for r in rows] == pytest.approx([0.1, 0.4, 0.7])


def _check_sweep_plot(d, tmp_path):
    assert d["points"] == 3 and d["without_value"] == 0 and d["z"] == "delta_x"
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def _check_theory_passive_arm(d, _):
    from mjswim.models.passive_arm import PassiveArmParams, leading_order
    th = leading_order(PassiveArmParams()).as_dict()
    assert d["leading_arm"] == th["leading_arm"] == "passive (arm 1)"
    for key in ("delta_x_per_d2sq", "zeta", "H_opt", "delta_x", "eta"):
        assert d[key] == pytest.approx(th[key], rel=1e-12), key


def _check_ode_swimmer(d, _):
    # Nothing but prescribed arms: one period from the file, no shape multipliers.
    assert d["periodic"] is False and d["floquet_multipliers"] == [] and d["zeta"] > 0
    assert d["delta_x"] == pytest.approx(d["displacement"][0], rel=1e-12)


def _check_simulate(d, _):
    assert d["reference_delta_x"] == 0.0 and d["relative_error"] is None
    assert d["settings"]["mobility"] == "stokes" and d["settings"]["levels"] == 2


def _check_simulate_passive_arm(d, _):
    assert d["angle_relative_error"] is None and d["relative_error"] < 1e-3


def _check_render(d, tmp_path):
    assert (tmp_path / "frame.png").read_bytes()[:4] == b"\x89PNG"
    assert any(str(tmp_path / "frame.png") == str(v) for v in d.values()), d


def _check_crosscheck(d, tmp_path):
    assert (tmp_path / "cc" / "results.json").exists()


CHECKS = {"theory": _check_theory, "ode": _check_ode, "optimize": _check_optimize,
          "sweep": _check_sweep, "sweep-plot": _check_sweep_plot,
          "theory-passive-arm": _check_theory_passive_arm, "ode-swimmer": _check_ode_swimmer,
          "simulate": _check_simulate, "simulate-passive-arm": _check_simulate_passive_arm,
          "render": _check_render, "crosscheck": _check_crosscheck}


def test_eps_zero_is_refused_by_every_command_that_takes_eps(tmp_path):
    """One decision for all: eps = 0 is no active tension (no motion, zeta and eta undefined)."""
    for args in (["ode"], ["optimize", "--numerical"], ["simulate"], ["sweep", "--route", "theory",
                 "--param", "phase=0:1:2", "--out", str(tmp_path / "s.csv")],
                 ["render", "--out", str(tmp_path / "x.png")], ["crosscheck", "--quick"]):
        r = run(*args, "--eps", "0")
        assert r.returncode == 2 and "eps=0 is no active tension" in r.stderr, (args, r.stderr)
    r = run("sweep", "--route", "theory", "--param", "eps=0:0.7:3", "--out", str(tmp_path / "s.csv"))
    assert r.returncode == 2 and "every value must be > 0" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_crosscheck_run_time_is_said_once():
    """The README, the getting-started page and --help quote crosscheck.RUN_TIME (the one place
    the measured times live)."""
    from mjswim.studies.crosscheck import RUN_TIME

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    started = " ".join((root / "docs" / "getting-started.md").read_text().split())
    help_text = " ".join(run("crosscheck", "--help").stdout.split())
    assert f"about {RUN_TIME['full'].removeprefix('about ')} on two cores" in readme
    for text in (f"{RUN_TIME['full']} on two cores", f"`--quick`: {RUN_TIME['quick']}"):
        assert text in started, text
    assert f"{RUN_TIME['full']} on two cores ({RUN_TIME['quick']} with --quick)" in help_text

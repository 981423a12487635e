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


def test_help_is_instant_and_lists_commands():
    r = run("--help")
    assert r.returncode == 0
    for cmd in ("theory", "ode", "optimize"):
        assert cmd in r.stdout


def test_theory_json_fields_and_echo():
    r = run("theory", "--variant", "muscle-spring", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("delta_x_per_eps2", "work_per_eps2", "zeta", "eta_per_eps2", "eigenvalues", "stable"):
        assert key in d
    assert d["params"]["H"] == 5.0 and d["forcing"]["arm2"] == [[1, 1.0, 0.0]]
    assert d["delta_x_per_eps2"] < 0 and d["stable"] is True


def test_ode_json_agrees_with_library():
    from mjswim.forcing import Forcing
    from mjswim.params import table1
    from mjswim.reduced import periodic_orbit

    r = run("ode", "--eps", "0.3", "--a2", "0.5", "--b2", "0.2", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    orb = periodic_orbit(table1(), Forcing.first_harmonic(1.0, 0.0, 0.5, 0.2), 0.3)
    assert d["delta_x"] == pytest.approx(orb.delta_x, rel=1e-12)
    for key in ("delta_x_oseen", "work", "zeta", "eta", "floquet_multipliers"):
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

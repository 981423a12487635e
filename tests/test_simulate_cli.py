"""``mjswim simulate`` through the installed script."""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.engine import plugin

_LOCAL = Path(sys.executable).with_name("mjswim")
SCRIPT = str(_LOCAL) if _LOCAL.exists() else shutil.which("mjswim")


def run(*args):
    return subprocess.run([SCRIPT, "simulate", *args], capture_output=True, text=True, timeout=600)


def test_table1_json_fields_and_acceptance():
    r = run("--eps", "0.7", "--periods", "20", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("delta_x", "delta_x_raw", "stokes_number", "timestep", "steps", "loop_error",
                "tension_error", "steps_per_second", "bare_steps_per_second", "levels",
                "delta_x_error", "reference_delta_x", "params", "forcing"):
        assert key in d, key
    assert d["params"]["Js"] == [4.0, 4.0] and d["forcing"]["arm2"] == [[1, 0.25, 0.0]]
    assert abs(d["delta_x"] / d["reference_delta_x"] - 1) < 1e-3
    assert d["loop_error"] < 1e-3 and d["tension_error"] < 1e-3
    from mjswim.settings import RunSettings
    assert d["stokes_number"] == RunSettings().stokes_number == 1e-2   # the values --help names
    assert d["timestep"] == pytest.approx(RunSettings().timestep) == 2 * math.pi / 1000
    assert "work" in d and d["steps"] <= 200_000
    assert d["steps"] == sum(lv["steps"] for lv in d["levels"])


def test_muscle_spring_with_options_and_out_file(tmp_path):
    out = tmp_path / "new-folder" / "traj.npz"      # made when the file is written, as by every command
    r = run("--variant", "muscle-spring", "--eps", "0.3", "--periods", "4", "--omega", "2",
            "--stokes-number", "0.01", "--dt", "0.01", "--levels", "2", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["params"]["H"] == pytest.approx(2.5) and d["omega"] == 2.0
    assert d["timestep"] <= 0.01 and (2 * math.pi / d["timestep"]) == pytest.approx(round(2 * math.pi / d["timestep"]))
    assert len(d["levels"]) == 2 and d["delta_x"] < 0
    with np.load(out) as z:
        summary = json.loads(str(z["summary"]), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
        assert z["lengths"].shape[1] == 2 and z["positions"].shape[1:] == (3, 3)
        assert summary["delta_x"] == d["delta_x"]
    assert [p.name for p in out.parent.iterdir()] == ["traj.npz"]     # no temporary file left


def test_stokes_mobility_does_not_swim():
    r = run("--eps", "0.7", "--periods", "20", "--mobility", "stokes", "--levels", "2", "--json")
    assert r.returncode == 0, r.stderr
    assert abs(json.loads(r.stdout)["delta_x"]) < 1e-9


def test_prescribed_table_output():
    r = run("--variant", "prescribed", "--alpha", "0.05", "--periods", "2", "--levels", "2")
    assert r.returncode == 0, r.stderr
    assert "V / V0" in r.stdout and "discrete" in r.stdout


def test_errors_exit_2_with_advice():
    r = run("--periods", "2")
    assert r.returncode == 2 and "--eps is required" in r.stderr
    r = run("--variant", "prescribed", "--K", "3")
    assert r.returncode == 2 and "does not apply" in r.stderr
    r = run("--eps", "0.7", "--periods", "2", "--ce-fraction", "0.45")
    assert r.returncode == 2 and "contractile element of arms[0]" in r.stderr
    assert "Traceback" not in r.stderr


def test_without_a_c_compiler_falls_back_to_python_with_a_warning(tmp_path):
    import os
    env = dict(os.environ, CC=str(tmp_path / "no-such-cc"), MJSWIM_CACHE=str(tmp_path / "cache"))
    args = ["--eps", "0.7", "--periods", "1", "--dt", "0.05", "--levels", "2", "--json"]
    r = subprocess.run([SCRIPT, "simulate", *args], capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    # Once per process (the run has two levels, each a MuJoCo run), with the measured figure.
    assert r.stderr.count("engine plugin unavailable") == 1, r.stderr
    assert f"about {plugin.PYTHON_SLOWDOWN:g}x slower: compare/bench_mujoco.py" in r.stderr
    slow = json.loads(r.stdout)
    assert slow["force_path"] == "python"
    fast = json.loads(run(*args).stdout)
    assert fast["force_path"] == "plugin"
    assert slow["delta_x"] == pytest.approx(fast["delta_x"], rel=1e-9, abs=1e-15)

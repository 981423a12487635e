"""The states above a wall through the sweep (the trajectory route's state column, height and
tilt as swept names), and the wall and pair studies of compare/ by their core functions: the
wall's far-field exponents, a clearly trapped and a clearly escaping point, the pair's drift
odd in the phase difference."""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.studies.sweep import Sweep, parse_axis, read_sweep, run_sweep
from mjswim.swimmers import axis_tilt, load_swimmer

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "compare"))

import ng_pair  # noqa: E402
import wall_far_field  # noqa: E402
import wall_states  # noqa: E402

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


def cli(*args):
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=300)


# -- placing a swimmer above the wall -------------------------------------------------------------

def test_placed_sets_height_and_tilt_and_keeps_the_shape():
    spec = load_swimmer("najafi-golestanian").with_mobility("rpy-wall")
    for h, tilt in ((0.7, 0.3), (1.2, -0.5), (0.4, 0.0)):
        p = spec.placed(h, tilt)
        assert p.positions.mean(axis=0)[2] == pytest.approx(h, abs=1e-14)
        assert axis_tilt(p.positions) == pytest.approx(tilt, abs=1e-14)
        # a rigid move: the distances between the spheres are the file's
        d = lambda x: np.linalg.norm(x[:, None] - x[None], axis=-1)
        assert np.allclose(d(p.positions), d(spec.positions), atol=1e-14)
        # tilting again from there, or only moving up, keeps the other
        assert axis_tilt(p.placed(None, 0.1).positions) == pytest.approx(0.1, abs=1e-14)
        assert p.placed(2.0).positions.mean(axis=0)[2] == pytest.approx(2.0, abs=1e-14)
        assert axis_tilt(p.placed(2.0).positions) == pytest.approx(tilt, abs=1e-14)


# -- the sweep's state column ---------------------------------------------------------------------

def _state_sweep(tmp_path, points, workers, name, periods=3):
    """A trajectory-route sweep of the wall_states swimmer over explicit (height, tilt) pairs
    (one axis each: the points are the product)."""
    path = tmp_path / "ng.json"
    path.write_text(json.dumps(wall_states.swimmer().as_dict()))
    spec = load_swimmer(path)
    sweep = Sweep(route="trajectory", variant="swimmer", swimmer=spec.as_dict(), name=spec.name,
                  options={"periods": periods, "rtol": wall_states.RTOL})
    axes = [parse_axis(f"height={points[0]}", (), sweep.name_problem),
            parse_axis(f"tilt={points[1]}", (), sweep.name_problem)]
    out = tmp_path / name
    run_sweep(sweep, axes, out, workers=workers)
    return out


def test_the_state_column_on_clear_cases_and_rows_reproducible(tmp_path):
    """Pitched down by 0.6 rad with its centroid 0.45 above the wall the swimmer (0.047 body
    lengths a period) runs its leading sphere into the wall within a period: trapped, with the
    contact time; pitched up by 0.4 it climbs 0.018 a period, every period, the climb not
    slowing geometrically: escaping after 3 periods (the rules' least for a rise of 0.1 of
    the height, 0.045, at 0.018 a period).  The file is the same to the bit from two processes
    and from one."""
    two = _state_sweep(tmp_path, ("0.45", "-0.6,0.4"), 2, "two.csv")
    sf = read_sweep(two)
    rows = {(float(r["height"]), float(r["tilt"])): r for r in sf.rows}
    down, up = rows[(0.45, -0.6)], rows[(0.45, 0.4)]
    assert down["state"] == "trapped" and down["contact_time"] != ""
    assert float(down["periods_run"]) < 3 and float(down["height_rate"] or -1) < 0
    assert up["state"] == "escaping" and up["contact_time"] == ""
    assert float(up["periods_run"]) == 3 and float(up["height_rate"]) > 0.01
    assert float(up["final_height"]) > 0.45 + 2 * 0.01 and float(up["drift"]) > 0.02
    for r in sf.rows:
        assert r["error"] == "" and r["state"] != "nan"
    one = _state_sweep(tmp_path, ("0.45", "-0.6,0.4"), 1, "one.csv")
    assert one.read_bytes() == two.read_bytes()


def test_the_trajectory_route_refuses_bad_input_in_one_line(tmp_path):
    out = str(tmp_path / "s.csv")
    cases = [
        (("--swimmer", "najafi-golestanian", "--route", "trajectory", "--param", "height=0.5,1",
          "--out", out), "free space"),
        (("--swimmer", "najafi-golestanian", "--route", "ode", "--param", "tilt=0,0.1",
          "--out", out), "free space"),
        (("--swimmer", "najafi-golestanian", "--mobility", "rpy-wall", "--route", "trajectory",
          "--periods", "1", "--param", "height=0.5,1", "--out", out), "at least 2 periods"),
        (("--route", "trajectory", "--param", "eps=0.1,0.2", "--out", out), "swimmer file"),
    ]
    for args, words in cases:
        r = cli("sweep", *args)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr, r.stderr
        assert not Path(out).exists()


# -- the studies' core functions ------------------------------------------------------------------

def test_wall_far_field_exponents():
    """Parallel to the wall at h = 4 and 8 the wall's change of the angular velocity falls as
    h^-3.94 and of the velocity along the wall as h^-2.82 (measured): the far field's -4 and -3
    (the symmetric swimmer's image is a quadrupole's), approached from the near field.  The
    next order is smaller by the swimmer's length over h (1/4 to 1/8 here), so the local
    exponent is within 0.45 of the far field's; a dipole's image (-2, -3) or none would fail."""
    h = np.array([4.0, 8.0])
    par, perp, omega, free = wall_far_field.corrections(h, rtol=1e-10)
    slope = lambda y: math.log(abs(y[1] / y[0])) / math.log(2.0)
    assert -4.45 < slope(omega) < -3.55
    assert -3.45 < slope(par) < -2.55
    assert abs(par[1]) < 1e-3 * abs(free[0])
    # parallel at the start: the wall turns the swimmer, but lifts it far less than it slows it
    assert abs(perp[1]) < 0.1 * abs(par[1])


def test_ng_pair_drift_is_odd_in_the_phase_difference():
    """The mirror that swaps the swimmers maps the pair of phase difference dphi onto that of
    -dphi: the drift along the swimming direction is odd, the drift apart even, to the
    integration's 1e-10 (1e-6 of the drifts, 1e-7 body lengths, asserted)."""
    plus = ng_pair.relative_drift(math.pi / 2)
    minus = ng_pair.relative_drift(-math.pi / 2)
    scale = max(abs(plus[0]), abs(plus[1]))
    assert scale > 1e-8                          # there is a drift to compare
    assert abs(plus[0] + minus[0]) < 1e-6 * scale
    assert abs(plus[1] - minus[1]) < 1e-6 * scale
    assert abs(plus[0]) > 1e-3 * scale            # and dx is not zero for a phase difference


def test_ng_pair_mujoco_route_agrees_with_the_overdamped_drift():
    """The MuJoCo route (three Stokes numbers extrapolated to St -> 0) gives the pair's relative
    drift over a period at dphi = pi/2 within 5% of the overdamped route's, along and across
    (measured: 2% and 0.7%; the single levels are off by 60 times the drift, so the
    extrapolation is what is checked)."""
    from mjswim.engine.trajectory import mujoco_trajectory

    ode = ng_pair.relative_drift(math.pi / 2)
    mj, err = ng_pair.mujoco_drift(mujoco_trajectory, math.pi / 2)
    assert np.isfinite(err)
    assert abs(mj[0] - ode[0]) < 0.05 * abs(ode[0])
    assert abs(mj[1] - ode[1]) < 0.05 * abs(ode[1])


def test_the_field_benchmark_ends_with_one_json_line_of_shares():
    """compare/bench_field.py: each part's share of an evaluation is in (0, 1), the parts nest
    (the wall's images inside the pair blocks inside the mobility), and an evaluation of three
    spheres costs many small array operations (the premise of its docstring)."""
    bench = ROOT / "compare" / "bench_field.py"
    r = subprocess.run([sys.executable, str(bench), "--number", "20", "--periods", "1", "--json"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout.strip().splitlines()[-1])
    s = d["share_of_one_field_evaluation"]
    assert all(0 < v < 1 for v in s.values()), s
    assert s["wall_image_blocks"] < s["pair_blocks"] < s["mobility"]
    assert d["field_over_one_array_operation"] > 20
    assert 0 < d["integrator_share_of_a_trajectory"] < 1
    bad = subprocess.run([sys.executable, str(bench), "--number", "0"], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


# -- the studies' quick paths (slow: each runs its command) -----------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("script", ["wall_far_field", "wall_states", "table1_wall", "ng_pair"])
def test_study_quick_path_writes_its_figure_and_numbers(tmp_path, script):
    r = subprocess.run([sys.executable, str(ROOT / "compare" / f"{script}.py"), "--quick", "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / f"{script}_quick.json").read_text())
    assert (tmp_path / f"{script}_quick.png").stat().st_size > 1000
    if script == "wall_far_field":
        assert -4.6 < data["exponents"]["omega"] < -3.4
    if script == "ng_pair":
        assert data["dx_odd_residual"] < 1e-6 * data["largest_drift"]
        assert data["mujoco"]["largest_difference_over_largest_drift"] < 0.05
    if script == "wall_states":
        # agreement where MuJoCo gave a state, and it gave one somewhere (all() of none is True)
        assert data["mujoco_agree"] is True and any(c.get("mujoco_state") for c in data["mujoco"])
    if script == "table1_wall":
        assert all(run["state"] in ("trapped", "escaping", "gliding", "undetermined")
                   for run in data["runs"])

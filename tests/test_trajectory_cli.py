"""Trajectories on both routes: the MuJoCo route (``mjswim.engine.trajectory``) against the
overdamped bead model from the same state, above a wall and for two swimmers in one file, its
extrapolation's order, a sphere reaching the wall, and ``mjswim trajectory`` (``ode`` and
``simulate`` on a file of several swimmers) through the installed script."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import fitted_order
from mjswim import simulate
from mjswim.agreement import TRAJECTORY_THRESHOLD, trajectory_agreement
from mjswim.engine import trajectory as mjtraj
from mjswim.errors import HydroError, ParameterError
from mjswim.models.trajectory import trajectory
from mjswim.swimmers import load_swimmer

_LOCAL = Path(sys.executable).with_name("mjswim")
SCRIPT = str(_LOCAL) if _LOCAL.exists() else shutil.which("mjswim")
WALL, PAIR = "najafi-golestanian-wall", "two-swimmers"


def cli(*args, timeout=600):
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=timeout)


def _strict(text: str) -> dict:
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def runs():
    """(overdamped, MuJoCo) runs of the two examples over 2 periods (cached)."""
    cache = {}

    def get(name, periods=2):
        if (name, periods) not in cache:
            spec = load_swimmer(name)
            ode = trajectory(spec, None, periods)
            cache[name, periods] = ode, mjtraj.mujoco_trajectory(spec, None, periods, reference=ode)
        return cache[name, periods]
    return get


# Acceptance: MuJoCo (three levels from St = 1e-2, dt = 2 pi / 1000) agrees with the overdamped
# route per period on the centroids, heights and tilts to 1e-4 of the distance travelled
# (TRAJECTORY_THRESHOLD).  Measured over 2 periods: 1.4e-6 (wall: centroid, height; tilt 4e-7) and
# 1.9e-6 (each of the two swimmers); over 10 periods (the slow test) the same order.
@pytest.mark.parametrize("name", [WALL, PAIR])
def test_mujoco_agrees_with_the_overdamped_route_period_by_period(name, runs):
    ode, mj = runs(name)
    ag = trajectory_agreement(mj, ode)
    assert ag.periods == 2 and ag.passed, ag.worst
    assert ag.worst["centroid"] < TRAJECTORY_THRESHOLD
    assert mj.centroids.shape == ode.centroids.shape == (3, 3)
    assert mj.group_centroids.shape == ode.group_centroids.shape
    assert np.array_equal(mj.centroids[0], ode.centroids[0])        # the same start
    if name == WALL:
        assert mj.heights.shape == mj.tilts.shape == (1, 3)
        assert ag.worst["height"] < TRAJECTORY_THRESHOLD
        assert ag.worst["tilt_relative"] < TRAJECTORY_THRESHOLD
        # the wall does tilt it (else the tilt check would pass trivially)
        assert abs(ode.tilts[0, -1]) > 1e-4
    else:
        assert mj.heights is None and len(mj.group_centroids) == 2
        # the two swim opposite ways along x, as the file says
        assert np.sign(ode.group_displacements[0, 0, 0]) == -np.sign(ode.group_displacements[1, 0, 0])


@pytest.mark.parametrize("name", [WALL, PAIR])
def test_each_level_is_first_order_and_the_extrapolation_beats_the_finest(name, runs):
    """The levels' centroid errors (St and dt halved together) fall as St^1 (fitted slope within
    0.15 of 1: measured 0.96-1.0), and the extrapolation is far below the finest level (x 100)."""
    ode, mj = runs(name)
    D = trajectory_agreement(mj, ode).distance
    # each swimmer's centroid (the two swimmers' file centroid stays put by symmetry, to 1e-16)
    err = [np.max(np.abs(lv.group_centroids - ode.group_centroids)) / D for lv in mj.levels]
    St = [lv.stokes_number for lv in mj.levels]
    assert abs(fitted_order(St, err) - 1.0) < 0.15, err
    assert np.max(np.abs(mj.group_centroids - ode.group_centroids)) / D < err[-1] / 100


def test_a_collinear_swimmer_above_the_wall_turns_by_its_tilt_not_about_its_own_axis(runs):
    """Three centres on a line leave the turn about that line free; the fit takes the least
    rotation (beads.kabsch), so the rotation over the run is the tilt's change about y (measured
    to 1e-13; before, SVD's arbitrary basis reported turns of up to 90 degrees)."""
    from mjswim.models.beads import BeadModel

    ode, mj = runs(WALL)
    for run in (ode, mj):
        _, rot = BeadModel(run.spec).period_motion(run.positions[0], run.positions[-1])
        assert abs(rot[0]) < 1e-12 and abs(rot[2]) < 1e-12
        assert abs(-rot[1] - (run.tilts[0, -1] - run.tilts[0, 0])) < 1e-9


def test_the_record_is_strict_json_and_says_how_it_was_made(runs):
    ode, mj = runs(WALL)
    d = _strict(json.dumps(mj.as_dict(), allow_nan=False))
    assert d["route"] == "mujoco" and d["start"] == "file" and len(d["levels"]) == 3
    assert d["settings"]["implicit_drag"] >= 1 and d["layout"] == "space"
    assert np.allclose(d["heights"], mj.heights)


def test_a_sphere_reaching_the_wall_stops_the_run_naming_it():
    """A MuJoCo run of the wall example started with sphere 2 moving down fast (the hydro
    plugin's WALL record): one line naming the sphere and the wall, no numbers."""
    spec = load_swimmer(WALL)
    start = mjtraj.run_start(trajectory(spec, None, 1, samples_per_period=20))
    v = start.velocities.copy()
    # 7 body lengths per time unit down, for an inertial time St = 0.1: it coasts ~0.7 towards a
    # wall 0.25 below its surface, moving 0.04 (under its radius) a step
    v[0, 2, 2] = -7.0
    falling = mjtraj.RunStart(start.positions, v, start.lengths, start.tensions)
    sw, _, _ = simulate.swimmer_model(spec, None, orbit=falling, stokes_number=0.1)
    with pytest.raises(HydroError, match=r"^sphere 2 touched the wall at t\* = .*z = 0") as err:
        simulate.run(sw, 1, falling)
    assert "\n" not in str(err.value)


def test_bad_arguments_are_one_line_errors():
    spec = load_swimmer(WALL)
    with pytest.raises(ParameterError, match="periods=0 must be an integer >= 1"):
        mjtraj.mujoco_trajectory(spec, None, 0)
    with pytest.raises(ParameterError, match="start= is not a setting"):
        mjtraj.mujoco_trajectory(spec, None, 1, start="rest")
    other = trajectory(load_swimmer("najafi-golestanian-wall").with_mobility("rpy"), None, 1,
                       samples_per_period=4)
    with pytest.raises(ParameterError, match="another swimmer or mobility"):
        mjtraj.mujoco_trajectory(spec, None, 1, reference=other)
    with pytest.raises(ParameterError, match="reaches the wall after 1 whole periods"):
        short = trajectory(spec, None, 1, samples_per_period=4)
        mjtraj.mujoco_trajectory(spec, None, 2, reference=short)


# -- the command ---------------------------------------------------------------------------------

def test_the_command_reports_both_routes_as_strict_json_and_writes_the_npz(tmp_path):
    out = tmp_path / "traj.npz"
    r = cli("trajectory", "--swimmer", WALL, "--periods", "2", "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    d = _strict(r.stdout.strip().splitlines()[-1])
    for route in ("ode", "mujoco"):
        for key in ("centroids", "group_centroids", "heights", "tilts"):
            assert key in d[route], (route, key)
        assert len(d[route]["centroids"]) == 3
    ag = d["agreement"]
    assert ag["passed"] and ag["worst"]["centroid"] < TRAJECTORY_THRESHOLD
    with np.load(out) as z:
        assert np.allclose(z["ode_heights"], d["ode"]["heights"])
        assert np.allclose(z["mujoco_tilts"], d["mujoco"]["tilts"])
        assert json.loads(str(z["summary"]))["route"] == "both"
    assert "(" not in r.stdout.splitlines()[-1][:1]             # nothing but the JSON on stdout


def test_one_route_and_the_table():
    r = cli("trajectory", "--swimmer", PAIR, "--periods", "1", "--route", "ode")
    assert r.returncode == 0, r.stderr
    assert "2 swimmers" in r.stdout and "swimmer 1: centroid moved" in r.stdout
    assert "mujoco" not in r.stdout and "agreement" not in r.stdout


@pytest.mark.parametrize("args, files, message", [
    (["--swimmer", WALL, "--periods", "0"], {}, "argument --periods: 0 must be at least 1"),
    (["--swimmer", WALL, "--periods", "1", "--route", "fast"], {}, "invalid choice: 'fast'"),
    (["--periods", "1"], {}, "give --swimmer NAME|FILE"),
    (["--swimmer", WALL, "--periods", "1", "--from-rest"], {}, "--from-rest does not apply"),
    (["--swimmer", WALL, "--periods", "1", "--out", "f/t.npz"], {"f": "x"},
     "f is a file, not a folder"),
    (["--swimmer", WALL, "--periods", "1", "--out", "t.csv"], {}, "give a name ending in .npz"),
    (["--swimmer", "low.json", "--periods", "1"], {"low.json": "LOW"}, "sphere 1"),
])
def test_bad_input_is_one_line(tmp_path, args, files, message):
    for name, text in files.items():
        if text == "LOW":             # the wall example with its middle sphere in the wall
            data = load_swimmer(WALL).as_dict()
            for k, sphere in enumerate(data["spheres"]):
                sphere["position"][2] = 0.3 if k != 1 else 0.04
            data["bends"] = []
            data["arms"] = [{**arm, "kind": "spring", "stiffness": 1.0, "damping": 0.0,
                             "rest": 0.5} for arm in data["arms"]]
            for arm in data["arms"]:
                arm.pop("amplitude"), arm.pop("phase")
            text = json.dumps(data)
        (tmp_path / name).write_text(text)
    r = subprocess.run([SCRIPT, "trajectory", *args], capture_output=True, text=True, timeout=300,
                       cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    if message == "sphere 1":
        assert "wall" in r.stderr


@pytest.mark.parametrize("command", ["ode", "simulate"])
def test_a_file_of_several_swimmers_points_to_trajectory(command):
    """``ode`` has no periodic orbit of one rigid body to find; ``simulate`` starts on that orbit
    and reports the motion per period against it, so it refuses too, before any run (each
    swimmer's motion period by period is what ``mjswim trajectory`` reports)."""
    r = cli(command, "--swimmer", PAIR, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "2 swimmers" in r.stderr and "mjswim trajectory" in r.stderr


def test_the_benchmark_ends_with_one_json_line_of_ratios():
    bench = Path(__file__).resolve().parents[1] / "compare" / "bench_trajectory.py"
    r = subprocess.run([sys.executable, str(bench), "--periods", "1", "--json"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    d = _strict(r.stdout.strip().splitlines()[-1])
    assert set(d["cases"]) == {"wall", "free", "two-swimmers"}
    for name, value in d["ratios"].items():
        assert 0 < value < 1e3, (name, value)
    # the wall's mobility costs the overdamped route more per evaluation than free space's
    assert d["cases"]["wall"]["ode_seconds_per_period"] > d["cases"]["free"]["ode_seconds_per_period"]


# Measured over 10 periods: wall centroid 4.7e-7, height 2.6e-7, tilt 1.6e-9 rad (9e-8 relative);
# two swimmers 7.4e-7 (the two cases about 30 s together).
@pytest.mark.slow
@pytest.mark.parametrize("name", [WALL, PAIR])
def test_ten_periods_agree(name):
    """Acceptance over 10 periods: per period centroid, height and tilt within 1e-4 of the
    distance travelled."""
    spec = load_swimmer(name)
    ode = trajectory(spec, None, 10)
    mj = mjtraj.mujoco_trajectory(spec, None, 10, reference=ode)
    ag = trajectory_agreement(mj, ode)
    assert ag.periods == 10 and ag.passed, ag.worst


# -- the video of a trajectory -----------------------------------------------------------------

def _render(tmp_path, name, *args):
    out = tmp_path / f"{name}.png"
    r = cli("render", "--swimmer", WALL, "--periods", "4", "--every-periods", "2", "--out",
            str(out), "--width", "160", "--height", "120", "--no-text", "--json", *args)
    assert r.returncode == 0, r.stderr
    from PIL import Image

    return np.asarray(Image.open(out).convert("RGB"), float) / 255, _strict(r.stdout)


def _floor_share(img) -> float:
    """The share of pixels in the frame's lower third that are the wall's blue-grey checks
    (builder.WALL_COLOURS: rgb (0.55, 0.65, 0.78) and (0.47, 0.57, 0.70), lit): bluer than red by 0.1
    or more, and neither dark (the empty background) nor saturated (the PUSH colour)."""
    low = img[2 * len(img) // 3:]
    r, g, b = low[..., 0], low[..., 1], low[..., 2]
    floor = (b - r > 0.1) & (r > 0.25) & (g > r) & (b - g < 0.25)
    return float(floor.mean())


@pytest.mark.render
def test_a_wall_swimmer_renders_above_a_visible_floor(tmp_path):
    """The wall example (a frame every 2nd period, its own state: it has no periodic orbit)
    against the same file in free space: the floor fills the lower third of the wall's frame
    (measured: 1.0) and none of the free one (measured: 0; a dark background)."""
    wall, d = _render(tmp_path, "wall")
    free, _ = _render(tmp_path, "free", "--mobility", "rpy")
    assert d["wall"] and d["start"] == "file" and d["frames"] == 1
    assert d["video_settings"]["period_stride"] == 2
    assert _floor_share(wall) > 0.8, _floor_share(wall)
    assert _floor_share(free) < 0.01, _floor_share(free)
    # the swimmer is drawn over the floor (its orange spheres are there)
    orange = (wall[..., 0] > 0.6) & (wall[..., 0] - wall[..., 2] > 0.3)
    assert orange.sum() > 20


def test_a_stroboscopic_time_lapse_has_one_frame_every_k_periods():
    from mjswim.outputs.video import VideoSettings

    s = VideoSettings(frames_per_period=1, period_stride=5)
    assert s.frame_count(20) == 5 and s.frame_count(24.9) == 5
    with pytest.raises(ParameterError, match="frames_per_period must be 1"):
        VideoSettings(period_stride=5)
    r = cli("render", "--swimmer", WALL, "--periods", "4", "--every-periods", "1", "--out", "x.png")
    assert r.returncode == 2 and "--every-periods: 1 must be at least 2" in r.stderr

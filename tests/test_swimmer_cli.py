"""Swimmer files (``--swimmer``) and the passive-arm swimmer (``--variant passive-arm``) through
the installed script: every number against the library route that computes it, or against an
independent route (the bead model against the passive arm's own ODE, MuJoCo against the
overdamped orbit), and the videos checked for what they show."""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.models import beads
from mjswim.models.passive_arm import PassiveArmParams, leading_order
from mjswim.models.passive_arm import periodic_orbit as passive_orbit
from mjswim.swimmers import load_swimmer

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


def run(*args, cwd=None):
    r = subprocess.run([SCRIPT, *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd)
    assert r.returncode == 0, r.stderr
    return r


def strict_json(text):
    """json.loads refusing NaN and Infinity (which Python's json writes by default)."""
    def refuse(name):
        raise ValueError(f"{name} is not JSON")
    return json.loads(text, parse_constant=refuse)


def cli_json(*args, cwd=None):
    return strict_json(run(*args, "--json", cwd=cwd).stdout)


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def triangle_ode():
    """``mjswim ode --swimmer triangle --json`` (several tests compare with it)."""
    return cli_json("ode", "--swimmer", "triangle")


@pytest.fixture(scope="module")
def passive_ode():
    """``mjswim ode --variant passive-arm --json`` at the defaults."""
    return cli_json("ode", "--variant", "passive-arm")


# -- ode --swimmer ---------------------------------------------------------------------------------

def test_ode_swimmer_triangle_turns_in_its_plane_and_is_the_library_orbit(triangle_ode):
    d = triangle_ode
    orb = beads.periodic_orbit(load_swimmer("triangle"))
    # The same computation: equal to rounding.
    assert d["displacement"] == pytest.approx(orb.displacement.tolist(), rel=1e-12, abs=1e-15)
    assert d["rotation"] == pytest.approx(orb.rotation.tolist(), rel=1e-12, abs=1e-15)
    # A planar swimmer in the x-y plane: it turns about z only, and moves in its plane.
    assert abs(d["rotation"][2]) > 1e-3 and d["rotation"][:2] == [0.0, 0.0]
    assert d["displacement"][2] == 0.0 and d["distance"] > 1e-5
    assert d["angle"] == pytest.approx(abs(d["rotation"][2]), rel=1e-14)
    assert d["delta_x"] is None and d["name"] == "triangle" and d["dimension"] == 2
    assert d["swimmer"] == load_swimmer("triangle").as_dict()
    assert d["orbit_settings"]["solver"] == "collocation" and d["orbit_settings"]["tol"] == 1e-10
    assert d["periodic"] is True and len(d["floquet_multipliers"]) == d["internal_dof"] == 1


def test_ode_swimmer_mobility_only_when_given(tmp_path):
    """--mobility overrides the file's only when given: a file that says rpy stays rpy."""
    data = load_swimmer("passive-arm").as_dict()
    data["mobility"] = "rpy"
    path = tmp_path / "rpy.json"
    path.write_text(json.dumps(data))
    default = cli_json("ode", "--swimmer", path)
    given = cli_json("ode", "--swimmer", path, "--mobility", "oseen")
    assert default["mobility"] == "rpy" and given["mobility"] == "oseen"
    # The passive arm's own ODE under each mobility: an independent route to the same number.
    for d, mobility in ((default, "rpy"), (given, "oseen")):
        ref = passive_orbit(PassiveArmParams(), mobility).delta_x
        assert d["delta_x"] == pytest.approx(ref, rel=1e-8)
    assert abs(default["delta_x"] / given["delta_x"] - 1) > 1e-3   # the two models differ


def test_ode_swimmer_with_a_muscle_takes_eps():
    d = cli_json("ode", "--swimmer", "table2", "--eps", "0.7")
    paper = cli_json("ode", "--variant", "muscle-spring", "--eps", "0.7")
    # The bead model of the file is the paper's reduced model on a line (tests/test_beads.py):
    # the displacement is the reduced model's exact mean, to the orbits' tolerance.
    assert d["delta_x"] == pytest.approx(paper["delta_x"], rel=1e-8)
    assert d["delta_x_paper"] == pytest.approx(paper["delta_x_paper"], rel=1e-8)
    assert d["work"] == pytest.approx(paper["work"], rel=1e-8)
    for key in ("zeta", "eta", "zeta_paper", "eta_paper"):      # one meaning per name
        assert d[key] == pytest.approx(paper[key], rel=1e-8), key
    assert d["eps"] == 0.7


# -- the passive-arm swimmer ------------------------------------------------------------------------

def test_theory_passive_arm_is_the_leading_order_with_its_options():
    d = cli_json("theory", "--variant", "passive-arm", "--H", "2", "--damping", "0.1", "--d2", "0.05",
                 "--phi2", "0.3", "--alpha", "0.08", "--lambda1", "0.45", "--mobility", "rpy")
    p = PassiveArmParams(alpha=0.08, lambda1=0.45, H=2.0, damping=0.1, d2=0.05, phi2=0.3)
    th = leading_order(p, "rpy")
    assert d["params"] == p.as_dict() and d["variant"] == "passive-arm" and d["mobility"] == "rpy"
    for key in ("delta_x_paper_per_d2sq", "delta_x_per_d2sq", "work_per_d2sq", "kappa", "H_opt"):
        assert d[key] == pytest.approx(getattr(th, key), rel=1e-14)
    assert d["delta_x"] == pytest.approx(th.delta_x_per_d2sq * 0.05**2, rel=1e-14)
    assert d["delta_x_paper"] == pytest.approx(th.delta_x_paper_per_d2sq * 0.05**2, rel=1e-14)


def test_ode_passive_arm_orbit_agrees_with_the_bead_file_and_the_leading_order():
    d = cli_json("ode", "--variant", "passive-arm", "--d2", "0.02")
    assert d["params"] == PassiveArmParams(d2=0.02).as_dict()
    (m, im), = d["floquet_multipliers"]
    assert im == 0.0 and 0 < m < 1 and d["stable"] is True
    # Linearised, the multiplier is exp(-2 pi kappa); at d2 = 0.02 the orbit is near rest.
    th = cli_json("theory", "--variant", "passive-arm", "--d2", "0.02")
    assert math.log(m) == pytest.approx(-2 * math.pi * th["kappa"], rel=1e-3)
    # delta_x = O(d2^2) with an O(d2^4) correction: relative 1e-3 at d2 = 0.02 bounds it loosely.
    assert d["delta_x"] == pytest.approx(th["delta_x"], rel=1e-3)
    # The same swimmer as a bead file (passive_arm.swimmer_spec) through the general bead model:
    # two independent integrations, Newton to 1e-10; they agree to ~1e-10, asserted at 1e-8.
    spec = PassiveArmParams(d2=0.02)
    bead = beads.periodic_orbit(__import__("mjswim.models.passive_arm").models.passive_arm.swimmer_spec(spec))
    assert bead.delta_x == pytest.approx(d["delta_x"], rel=1e-8)
    assert th["leading_arm"] == "passive (arm 1)" and d["delta_x"] < 0


def test_sweep_passive_arm_over_H_finds_the_leading_order_optimum(tmp_path):
    """ode route over H at small d2: |delta_x| is largest at the grid point nearest H_opt."""
    th = cli_json("theory", "--variant", "passive-arm", "--d2", "0.02")
    grid = th["H_opt"] * np.array([0.25, 0.5, 1.0, 2.0, 4.0])
    out = tmp_path / "h.csv"
    d = cli_json("sweep", "--variant", "passive-arm", "--d2", "0.02", "--param",
                 "H=" + ",".join(repr(float(h)) for h in grid), "--workers", "1", "--out", out)
    assert d["computed"] == 5 and d["failed"] == 0
    from mjswim.studies.sweep import read_sweep

    sf = read_sweep(out)
    assert sf.columns[:8] == ["H", "delta_x", "delta_x_paper", "work", "zeta", "eta",
                              "zeta_paper", "eta_paper"]
    assert sf.meta["variant"] == "passive-arm" and sf.meta["eps"] is None
    H, dx = sf.column("H"), sf.column("delta_x")
    assert H[np.argmax(np.abs(dx))] == pytest.approx(th["H_opt"], rel=1e-12)
    # Each row is the passive arm's orbit at that H.
    orb = passive_orbit(PassiveArmParams(H=float(H[1]), d2=0.02))
    assert sf.column("delta_x")[1] == pytest.approx(orb.delta_x, rel=1e-12)
    assert sf.column("max_floquet")[1] == pytest.approx(abs(orb.floquet_multipliers[0]), rel=1e-12)


def test_sweep_passive_arm_theory_and_mujoco_routes(tmp_path):
    th = cli_json("sweep", "--variant", "passive-arm", "--route", "theory", "--param", "d2=0.05,0.1",
                  "--workers", "1", "--out", tmp_path / "t.csv")
    assert th["failed"] == 0
    from mjswim.studies.sweep import read_sweep

    rows = read_sweep(tmp_path / "t.csv").rows
    lo = leading_order(PassiveArmParams(d2=0.1))
    assert float(rows[1]["delta_x"]) == pytest.approx(lo.delta_x_per_d2sq * 0.01, rel=1e-14)
    assert float(rows[1]["delta_x_paper"]) == pytest.approx(lo.delta_x_paper_per_d2sq * 0.01, rel=1e-14)
    assert float(rows[1]["max_re_eigenvalue"]) == pytest.approx(-lo.kappa, rel=1e-14)
    # mujoco: one short point; the centroid is the exact mean (delta_x), and W from the
    # extrapolated tensions and lengths; no paper's velocity formula.
    # (The first period carries the start's transient, of order St: measure the second.)
    mj = cli_json("sweep", "--variant", "passive-arm", "--route", "mujoco", "--param", "H=5",
                  "--periods", "2", "--workers", "1", "--out", tmp_path / "m.csv")
    assert mj["failed"] == 0
    row, = read_sweep(tmp_path / "m.csv").rows
    assert row["delta_x_paper"] == row["zeta_paper"] == row["eta_paper"] == ""
    assert float(row["delta_x"]) < 0 and float(row["loop_error"]) < 1e-3
    # Three levels: the extrapolation reaches ~1e-6 here (the residual is third order in St).
    assert abs(float(row["relative_error"])) < 1e-4
    assert float(row["work"]) == pytest.approx(passive_orbit(PassiveArmParams()).work, rel=1e-4)
    assert float(row["reference_delta_x"]) == pytest.approx(passive_orbit(PassiveArmParams()).delta_x,
                                                           rel=1e-8)


def test_simulate_passive_arm_agrees_with_its_ode(passive_ode):
    d = cli_json("simulate", "--variant", "passive-arm", "--periods", "2", "--levels", "2")
    ode = passive_ode
    assert d["variant"] == "passive-arm" and d["params"] == ode["params"]
    assert d["reference_delta_x"] == pytest.approx(ode["delta_x"], rel=1e-8)
    # Two levels at St = 1e-2: the extrapolated error is second order, ~1e-5 (compare
    # tetrahedron below); 1e-4 leaves a margin of ten.
    assert d["relative_error"] < 1e-4 and rel(d["delta_x"], ode["delta_x"]) < 1e-4
    assert d["angle"] == 0.0 and d["angle_relative_error"] is None    # collinear: no turn


# -- simulate --swimmer -------------------------------------------------------------------------------

def test_simulate_swimmer_tetrahedron_agrees_with_ode(tmp_path):
    """MuJoCo (2 periods, St and dt halved once, Richardson) against the overdamped orbit.

    The raw run at St = 1e-2 is off by ~1.6e-2 (first order in St and dt); one Richardson step
    leaves the second-order residual, ~1e-5 on the angle and ~1e-6..1e-5 on the distance (at
    St = 4e-2, 2e-2, 1e-2 the angle's error is 1.8e-4, 4.5e-5, 1.1e-5: fourfold per halving).
    1e-4 is that with a margin of ten."""
    out = tmp_path / "run.npz"
    d = cli_json("simulate", "--swimmer", "tetrahedron", "--periods", "2", "--levels", "2",
                 "--out", out)
    ode = cli_json("ode", "--swimmer", "tetrahedron")
    assert rel(d["distance"], ode["distance"]) < 1e-4 and rel(d["angle"], ode["angle"]) < 1e-4
    assert d["distance_relative_error"] == pytest.approx(rel(d["distance"], ode["distance"]), rel=1e-6)
    assert d["reference_distance"] == pytest.approx(ode["distance"], rel=1e-12)
    # The vectors too: both are in the swimmer's frame at the start of a period.
    assert np.linalg.norm(np.subtract(d["rotation"], ode["rotation"])) < 1e-4 * ode["angle"]
    assert np.linalg.norm(np.subtract(d["displacement"], ode["displacement"])) < 1e-4 * ode["distance"]
    # The raw run is first order off: the extrapolation did something.
    assert rel(np.linalg.norm(d["displacement_raw"]), ode["distance"]) > 1e-3
    assert len(d["displacement"]) == len(d["rotation"]) == 3 and d["delta_x"] is None
    assert [lv["stokes_number"] for lv in d["levels"]] == [0.01, 0.005]
    assert d["settings"]["periods"] == 2 and d["settings"]["levels"] == 2
    with np.load(out) as f:
        assert f["positions"].shape == (len(f["t"]), 4, 3) and f["tensions"].shape == (len(f["t"]), 6)
        assert np.allclose(f["centroid"], f["positions"].mean(axis=1))
        assert strict_json(str(f["summary"]))["samples"] == "extrapolated"
    assert d["samples"] == "extrapolated"


# -- sweep --swimmer ------------------------------------------------------------------------------------

def test_sweep_over_an_arm_field_of_a_file(tmp_path, triangle_ode):
    out = tmp_path / "t.csv"
    d = cli_json("sweep", "--swimmer", "triangle", "--param", "arms[2].stiffness=0.5,2", "--workers", "1",
                 "--out", out)
    assert d["computed"] == 2 and d["failed"] == 0
    from mjswim.studies.sweep import read_sweep
    from mjswim.studies.sweep.columns import MEASURES, MOTION

    sf = read_sweep(out)
    assert sf.columns[:1 + len(MOTION) + len(MEASURES)] == ["arms[2].stiffness", *MOTION, *MEASURES]
    # the meta says what is swept: the swept field is null in the file it records
    assert sf.meta["name"] == "triangle" and sf.meta["swimmer"]["arms"][2]["stiffness"] is None
    assert sf.meta["swimmer"]["arms"][0] == load_swimmer("triangle").as_dict()["arms"][0]
    # The file's own stiffness is 0.5: that row is `ode --swimmer triangle`.
    ode = triangle_ode
    first, second = sf.rows
    assert float(first["angle"]) == pytest.approx(ode["angle"], rel=1e-12)
    assert [float(first[f"rotation_{c}"]) for c in "xyz"] == pytest.approx(ode["rotation"], rel=1e-12, abs=1e-15)
    assert float(first["work"]) == pytest.approx(ode["work"], rel=1e-12)
    # A stiffer spring holds the triangle's third side: it turns more (measured: 0.021 -> 0.029).
    assert float(second["angle"]) > 1.2 * float(first["angle"])
    # Resuming refuses the same file under another mobility, naming it.
    r = subprocess.run([SCRIPT, "sweep", "--swimmer", "triangle", "--mobility", "rpy", "--param",
                        "arms[2].stiffness=0.5,2", "--out", str(out)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "differs in: mobility (file: \"oseen\", now: \"rpy\")" in r.stderr
    # sweep-plot's default output for a swimmer file is the distance.
    p = cli_json("sweep-plot", out, "--x", "arms[2].stiffness", "--out", tmp_path / "t.png")
    assert p["z"] == "distance" and p["points"] == 2


def test_sweep_swimmer_mujoco_route_and_a_failing_field_value(tmp_path):
    out = tmp_path / "m.csv"
    # The second radius makes spheres 0 and 2 (0.4 apart) overlap: an error row naming it.
    d = cli_json("sweep", "--swimmer", "triangle", "--route", "mujoco", "--param",
                 "spheres[0].radius=0.05,0.36", "--periods", "2", "--workers", "1", "--out", out)
    assert d["computed"] == 2 and d["failed"] == 1
    assert "spheres[2].position: overlaps spheres[0]" in d["errors"][0]["error"]
    from mjswim.studies.sweep import read_sweep

    good, bad = read_sweep(out).rows
    assert float(good["work"]) > 0 and good["error"] == ""
    assert abs(float(good["angle_relative_error"])) < 1e-4
    assert abs(float(good["distance_relative_error"])) < 1e-4
    assert math.isnan(float(bad["distance"])) and math.isnan(float(bad["work"]))


# -- render --swimmer ------------------------------------------------------------------------------------

def _sphere_mask(img):
    """The spheres' (orange) pixels."""
    r, g, b = (img[..., k].astype(float) for k in range(3))
    return (r > 90) & (r > 1.25 * g) & (g > 1.3 * b)


def _orientation(mask) -> float:
    """Angle (degrees, mod 180) of the principal axis of a pixel mask."""
    rows, cols = np.nonzero(mask)
    X = np.stack([cols - cols.mean(), -(rows - rows.mean())])
    w, v = np.linalg.eigh(X @ X.T)
    return math.degrees(math.atan2(v[1, 1], v[0, 1])) % 180.0


@pytest.mark.render
def test_render_swimmer_triangle_png_and_gif(tmp_path, triangle_ode):
    from mjswim.outputs import video
    from PIL import Image

    d = cli_json("render", "--swimmer", "triangle", "--periods", "1", "--frames-per-period", "2",
                 "--width", "96", "--height", "72", "--out", tmp_path / "f.png")
    assert d["frames"] == 1 and (d["width"], d["height"]) == (96, 72) and d["name"] == "triangle"
    # The settings reported are those the run used (resolved), not the command line's.
    used = d["settings"]
    assert used["mobility"] == "oseen" and used["force_path"] in ("plugin", "python")
    assert used["implicit_drag"] is not None and used["ce_fraction"] is None   # no muscle arm
    with Image.open(tmp_path / "f.png") as im:
        assert im.size == (96, 72)
        assert _sphere_mask(np.asarray(im.convert("RGB"))).sum() > 20
    # 20 periods, a frame a period, camera fixed on the start: the triangle turns in the frame
    # by the angle MuJoCo reports (0.41 rad, 23.5 degrees: 20 times the orbit's 0.0205).
    gif = tmp_path / "c.gif"
    d = cli_json("render", "--swimmer", "triangle", "--periods", "20", "--frames-per-period", "1",
                 "--width", "160", "--height", "120", "--fixed-camera", "--no-text", "--out", gif)
    clip = video.decode(gif)
    assert d["frames"] == 21 and clip.shape == (21, 120, 160, 3)
    masks = [_sphere_mask(f) for f in clip]
    assert all(m.sum() > 60 for m in masks)                       # the spheres are there
    ode = triangle_ode
    assert d["angle_total"] == pytest.approx(20 * ode["angle"], rel=1e-2)   # one run at St = 1e-2
    turned = abs((_orientation(masks[-1]) - _orientation(masks[0]) + 90.0) % 180.0 - 90.0)
    assert turned == pytest.approx(math.degrees(d["angle_total"]), abs=3.0)
    assert d["displacement_total"][2] == 0.0 and d["distance_total"] > 0


@pytest.mark.render
def test_render_passive_arm_moves_along_x(tmp_path, passive_ode):
    d = cli_json("render", "--variant", "passive-arm", "--periods", "2", "--frames-per-period", "2",
                 "--mobility", "rpy", "--width", "64", "--height", "48", "--out", tmp_path / "p.gif")
    assert d["frames"] == 5 and d["variant"] == "passive-arm" and d["settings"]["mobility"] == "rpy"
    # It swims with the passive arm ahead (-x), about 1e-3 a period.
    rpy = cli_json("ode", "--variant", "passive-arm", "--mobility", "rpy")
    assert d["delta_x_total"] == pytest.approx(2 * rpy["delta_x"], rel=2e-2)
    assert d["displacement_total"][1:] == [0.0, 0.0] and d["angle_total"] == 0.0


# -- view --swimmer ----------------------------------------------------------------------------------------

def test_view_saves_a_swimmer_files_model_that_opens_anywhere(tmp_path):
    out = tmp_path / "t.xml"
    d = cli_json("view", "--swimmer", "tetrahedron", "--save-xml", out)
    assert d["out"] == str(out) and d["name"] == "tetrahedron" and d["settings"]["force_path"] == "plugin"
    # A fresh interpreter: mujoco's plugin entry point registers mjswim's plugins.
    code = ("import mujoco, sys; m = mujoco.MjModel.from_xml_path(sys.argv[1]); "
            "print(m.nbody, m.ntendon, m.nplugin, min(m.body_mass[1:]))")
    r = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    nbody, ntendon, nplugin, mass = r.stdout.split()
    assert (int(nbody), int(ntendon)) == (5, 6) and int(nplugin) >= 2
    assert float(mass) == pytest.approx(1e-2 * 6 * math.pi * 0.05, rel=1e-5)   # St 6 pi a

"""The orbit solver through the sweep (batches of independent points) and the CLI."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mjswim.studies.sweep import Sweep, batch_size, evaluate_batch, evaluate_point, grid_points, parse_axis

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


def run(*args):
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=300)


def test_a_batch_gives_the_rows_of_single_points_to_the_last_bit():
    """Every point starts from its own start (rest), never from its neighbour's orbit: a batch's
    rows are the single points' rows exactly, Newton iterations included, whatever the batch
    holds and in whichever order (with neighbour starts they differed by 6e-15; shooting:
    tests/test_sweep_repro.py)."""
    sweep = Sweep("ode", "two-muscle")
    axes = [parse_axis("eps=0.3,0.5"), parse_axis("a2=0.2:0.4:4")]
    points = grid_points(axes)
    batch = evaluate_batch(sweep, points)
    backwards = evaluate_batch(sweep, points[::-1])[::-1]
    for p, row, back in zip(points, batch, backwards):
        alone = evaluate_point(sweep, p)
        assert row["error"] == alone["error"] == ""
        assert row == alone == back


def test_batch_sizes():
    ode, theory, mujoco = Sweep("ode", "two-muscle"), Sweep("theory", "two-muscle"), Sweep("mujoco", "two-muscle")
    assert batch_size(mujoco, 1000, 2) == 1
    assert batch_size(ode, 10_000, 2) == 64
    assert batch_size(theory, 10_000, 2) == 1250
    assert batch_size(ode, 3, 2) == 1
    assert batch_size(theory, 100_000, 2) == 2048
    # An orbit that takes seconds is a task of its own.
    assert batch_size(Sweep("ode", "two-muscle", options={"solver": "shooting"}), 10_000, 2) == 1
    assert batch_size(Sweep("ode", "passive-arm"), 10_000, 2) == 1


def test_shooting_through_the_sweep_agrees(tmp_path):
    from mjswim.studies.sweep import read_sweep, run_sweep

    rows = {}
    for solver in ("collocation", "shooting"):
        out = tmp_path / f"{solver}.csv"
        res = run_sweep(Sweep("ode", "muscle-spring", options={"solver": solver}),
                        [parse_axis("eps=0.2,0.4")], out, workers=1)
        assert res.failed == 0
        rows[solver] = {float(r["eps"]): r for r in read_sweep(out).rows}
    for eps in (0.2, 0.4):
        for name in ("delta_x", "delta_x_paper", "work"):
            assert float(rows["shooting"][eps][name]) == pytest.approx(
                float(rows["collocation"][eps][name]), rel=1e-9)


def test_cli_solver_option(tmp_path):
    col = json.loads(run("ode", "--eps", "0.5", "--json").stdout)
    r = run("ode", "--eps", "0.5", "--solver", "shooting", "--json")
    assert r.returncode == 0 and r.stderr == ""            # quiet under --json
    sh = json.loads(r.stdout)
    assert col["solver"]["name"] == "collocation" and col["solver"]["modes"] >= 16
    assert sh["solver"]["name"] == "shooting"
    assert sh["delta_x"] == pytest.approx(col["delta_x"], rel=1e-9)
    assert run("ode", "--eps", "0.5", "--solver", "shoting").returncode == 2
    out = tmp_path / "s.csv"
    r = run("sweep", "--route", "ode", "--solver", "shooting", "--param", "eps=0.2",
            "--workers", "1", "--quiet", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert '"solver": "shooting"' in out.read_text().splitlines()[1]
    r = run("sweep", "--route", "theory", "--solver", "shooting", "--param", "eps=0.2,0.3",
            "--out", str(tmp_path / "t.csv"))
    assert r.returncode == 2 and "--route ode only" in r.stderr


def test_progress_line_only_for_a_slow_job(capsys):
    from mjswim.progress import SlowProgress

    for as_json, after, shown in ((False, 0.0, True), (False, 60.0, False), (True, 0.0, False)):
        with SlowProgress(as_json, after=after) as lines:
            lines.line(10, "job")
            for _ in range(10):
                lines.update(1, "note")
        err = capsys.readouterr().err
        # stderr is not a terminal here: plain lines, the last one the whole job's.
        assert ("job: 10/10 (100 %)" in err) == shown and (err == "") == (not shown)

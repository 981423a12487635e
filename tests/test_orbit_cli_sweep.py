"""The orbit solver through the sweep (batches that continue from neighbours) and the CLI."""

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mjswim.studies.sweep import Sweep, _batch_size, evaluate_batch, evaluate_point, grid_points, parse_axis

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))
METRICS = ("delta_x", "work", "zeta", "eta", "delta_x_oseen", "eta_oseen", "max_floquet", "min_arm")


def run(*args):
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=300)


def test_a_batch_gives_the_rows_of_single_points():
    sweep = Sweep("ode", "two-muscle")
    points = grid_points([parse_axis("eps=0.3,0.5"), parse_axis("a2=0.2:0.4:4")])
    batch = evaluate_batch(sweep, points)
    for p, row in zip(points, batch):
        alone = evaluate_point(sweep, p)
        assert row["error"] == alone["error"] == ""
        for name in METRICS:
            assert row[name] == pytest.approx(alone[name], rel=1e-12, abs=1e-300), name
    # along the last axis each orbit starts from the previous one's; the first of each row
    # (two inputs change) starts from rest like a single point
    its = [r["newton_iterations"] for r in batch]
    alone_its = [evaluate_point(sweep, p)["newton_iterations"] for p in points]
    assert its[0] == alone_its[0] and its[4] == alone_its[4]
    assert all(its[k] < alone_its[k] for k in (1, 2, 3, 5, 6, 7))


def test_batch_sizes():
    assert _batch_size("mujoco", 1000, 2) == 1
    assert _batch_size("ode", 10_000, 2) == 64
    assert _batch_size("theory", 10_000, 2) == 1250
    assert _batch_size("ode", 3, 2) == 1
    assert _batch_size("theory", 100_000, 2) == 2048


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
        for name in ("delta_x", "delta_x_oseen", "work"):
            assert float(rows["shooting"][eps][name]) == pytest.approx(
                float(rows["collocation"][eps][name]), rel=1e-9)


def test_cli_solver_option(tmp_path):
    col = json.loads(run("ode", "--eps", "0.5", "--json").stdout)
    r = run("ode", "--eps", "0.5", "--solver", "shooting", "--json")
    assert r.returncode == 0 and r.stderr == ""            # quiet under --json
    sh = json.loads(r.stdout)
    assert col["solver"] == "collocation" and col["modes"] >= 16 and sh["solver"] == "shooting"
    assert sh["delta_x"] == pytest.approx(col["delta_x"], rel=1e-9)
    assert run("ode", "--eps", "0.5", "--solver", "shoting").returncode == 2
    out = tmp_path / "s.csv"
    r = run("sweep", "--route", "ode", "--solver", "shooting", "--param", "eps=0.2,0.3",
            "--workers", "1", "--quiet", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert '"solver": "shooting"' in out.read_text().splitlines()[1]
    r = run("sweep", "--route", "theory", "--solver", "shooting", "--param", "eps=0.2,0.3",
            "--out", str(tmp_path / "t.csv"))
    assert r.returncode == 2 and "--route ode only" in r.stderr


def test_progress_line_only_for_a_slow_job(capsys):
    from mjswim.cli import _SlowProgress

    for as_json, after, shown in ((False, 0.0, True), (False, 60.0, False), (True, 0.0, False)):
        with _SlowProgress(argparse.Namespace(json=as_json), after=after) as lines:
            lines.line(10, "job")
            for _ in range(10):
                lines.update(1, "note")
        err = capsys.readouterr().err
        assert ("job [" in err) == shown and err.count("\n") == int(shown)

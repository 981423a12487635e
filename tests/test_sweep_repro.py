"""Sweeps are reproducible and mean one thing per column: the same command gives the same file
to the last bit whatever ran it, and the same swimmer named two ways the same columns."""

import math

import pytest

from mjswim.studies.sweep import Sweep, parse_axis, read_sweep, routes, run_sweep

from conftest import cli, interrupt_after


def test_the_same_command_gives_the_same_file_whatever_ran_it(tmp_path, monkeypatch):
    """One worker, two (the grid cut into other tasks), a Dask cluster, and a sweep interrupted
    after 7 points and resumed on two workers: the same bytes.  Each point's orbit starts from
    its own start and the rows are written in the grid's order (before, the rows differed by
    up to 6e-15 and came in the order they finished)."""
    distributed = pytest.importorskip("distributed")
    sweep = Sweep("ode", "two-muscle")
    axes = [parse_axis("eps=0.2:0.8:5"), parse_axis("phase=0:3:4")]
    run_sweep(sweep, axes, tmp_path / "one.csv", workers=1)
    assert run_sweep(sweep, axes, tmp_path / "two.csv", workers=2).backend == "processes x2"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster:
        run_sweep(sweep, axes, tmp_path / "dask.csv", scheduler=cluster.scheduler_address)
    interrupt_after(monkeypatch, 7)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, axes, tmp_path / "resumed.csv", workers=1)
    monkeypatch.undo()
    res = run_sweep(sweep, axes, tmp_path / "resumed.csv", workers=2)
    assert (res.skipped, res.computed) == (7, 13)
    one = (tmp_path / "one.csv").read_bytes()
    assert len(read_sweep(tmp_path / "one.csv").rows) == 20
    for name in ("two", "dask", "resumed"):
        assert (tmp_path / f"{name}.csv").read_bytes() == one, name


def test_shooting_rows_do_not_depend_on_the_batch():
    """Shooting (whose rows differed by 4e-9 with neighbour starts): a batch's rows are the
    single points' to the last bit (loose tolerances: what is tested is the independence)."""
    fast = {"solver": "shooting", "rtol": 1e-8, "atol": 1e-10, "final_rtol": 1e-9, "final_atol": 1e-11}
    sweep = Sweep("ode", "two-muscle", options=fast)
    points = [{"eps": 0.3}, {"eps": 0.4}]
    assert routes.evaluate_batch(sweep, points) == [routes.evaluate_point(sweep, p) for p in points]


@pytest.mark.parametrize("route, extra, rel", [
    ("ode", [], 1e-8),
    ("mujoco", ["--periods", "2", "--extrapolation", "none", "--dt", str(2 * math.pi / 250)], 1e-6),
])
def test_the_same_swimmer_named_two_ways_has_the_same_columns(tmp_path, route, extra, rel):
    """--variant two-muscle (the reduced model's orbit) and --swimmer table1 (the bead model's,
    the same swimmer file): the same delta_x, zeta, eta and W, on the ode and the mujoco
    route; delta_x is the exact mean in both, never the paper's formula in one of them."""
    grid = ["--param", "eps=0.6", "--workers", "1", "--quiet"]
    a, b = tmp_path / "variant.csv", tmp_path / "swimmer.csv"
    r = cli("sweep", "--route", route, "--variant", "two-muscle", *grid, *extra, "--out", str(a))
    assert r.returncode == 0, r.stderr
    r = cli("sweep", "--route", route, "--swimmer", "table1", *grid, *extra, "--out", str(b))
    assert r.returncode == 0, r.stderr
    rows_a = {r["eps"]: r for r in read_sweep(a).rows}
    rows_b = {r["eps"]: r for r in read_sweep(b).rows}
    assert set(rows_a) == set(rows_b) == {"0.6"}
    names = ["delta_x", "zeta", "eta", "work"] + (["delta_x_paper", "zeta_paper", "eta_paper"]
                                                  if route == "ode" else [])
    for eps, row in rows_a.items():
        assert row["error"] == rows_b[eps]["error"] == ""
        for name in names:
            assert float(rows_b[eps][name]) == pytest.approx(float(row[name]), rel=rel), (eps, name)
        assert float(rows_b[eps]["distance"]) == pytest.approx(abs(float(row["delta_x"])), rel=rel)
    if route == "mujoco":
        # MuJoCo has no counterpart of the paper's formula: empty in both.
        assert all(r["delta_x_paper"] == "" for r in [*rows_a.values(), *rows_b.values()])

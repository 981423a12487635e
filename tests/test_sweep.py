"""Sweeps: grid syntax, the CSV and its metadata, resuming, failures, processes, Dask, the CLI."""

import csv
import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.forcing import Forcing, table_forcing
from mjswim.params import ParameterError, table2
from mjswim.studies.sweep import (Sweep, SweepError, advance_arm2, evaluate_point, field_path,
                          field_problem, grid_points, parse_axis, read_sweep, run_sweep, with_field)
from mjswim.models.theory import leading_order

from conftest import SCRIPT, cli, data_lines, interrupt_after


# -- grid syntax -----------------------------------------------------------------------------

def test_parse_axis_ranges_lists_and_log():
    a = parse_axis("eps=0.1:0.7:4")
    assert np.allclose(a.grid(), [0.1, 0.3, 0.5, 0.7])
    assert np.allclose(parse_axis("omega=0.1:10:3", ["omega"]).grid(), [0.1, 1.0, 10.0])
    assert parse_axis("alpha=0.05,0.1").grid().tolist() == [0.05, 0.1]
    assert parse_axis("K=2:5:1").grid().tolist() == [2.0]


@pytest.mark.parametrize("text, message", [
    ("eps", "NAME=START:STOP:COUNT"),
    ("eps=0.1:0.7", "three fields"),
    ("eps=0.1:0.7:0", "COUNT=0 must be an integer >= 1"),
    ("eps=0.1:0.7:2.5", "COUNT='2.5'"),
    ("eps=a:0.7:3", "START and STOP must be numbers"),
    ("viscosity=1:2:3", "cannot sweep 'viscosity'"),
    ("eps=x,y", "comma-separated"),
])
def test_parse_axis_errors_say_what_to_write(text, message):
    with pytest.raises(SweepError, match=message):
        parse_axis(text)


def test_log_axis_needs_positive_bounds():
    with pytest.raises(SweepError, match="must be > 0"):
        parse_axis("omega=0:10:3", ["omega"])


def test_grid_is_a_product_with_the_last_axis_fastest():
    pts = grid_points([parse_axis("eps=0.1:0.2:2"), parse_axis("phase=0:1:3")])
    assert [(p["eps"], p["phase"]) for p in pts] == [
        (0.1, 0.0), (0.1, 0.5), (0.1, 1.0), (0.2, 0.0), (0.2, 0.5), (0.2, 1.0)]


def test_variant_specific_names_are_refused_up_front(tmp_path):
    with pytest.raises(SweepError, match="no passive spring"):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("H=1:2:2")], tmp_path / "a.csv")
    with pytest.raises(SweepError, match="arm 1 is the passive spring"):
        run_sweep(Sweep("theory", "muscle-spring"), [parse_axis("a1=0:1:2")], tmp_path / "b.csv")
    with pytest.raises(SweepError, match="given twice"):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0:1:2"), parse_axis("eps=0:1:3")],
                  tmp_path / "c.csv")
    assert not (tmp_path / "a.csv").exists()


# -- one point -------------------------------------------------------------------------------

def test_phase_is_a_time_shift_of_arm_2():
    f = Forcing(arm1=((1, 1.0, 0.0),), arm2=((1, 0.3, 0.2), (2, 0.1, -0.4)))
    g = advance_arm2(f, 0.7)
    t = np.linspace(0, 6, 50)
    assert np.allclose(g.sigma_tilde(t)[1], f.sigma_tilde(t + 0.7)[1], atol=1e-14)
    assert np.allclose(g.sigma_tilde(t)[0], f.sigma_tilde(t)[0])


def test_point_builds_params_and_forcing_like_the_cli():
    s = Sweep("theory", "two-muscle", eps=0.5, base={"K": 3.0})
    params, forcing, eps = s.build({"omega": 2.0, "a2": 0.5, "alpha": 0.05})
    assert params.K == (1.5, 1.5) and params.Js == (2.0, 2.0) and params.alpha == 0.05
    assert forcing.coefficients(1).tolist() == [[1.0, 0.0], [0.5, 0.0]] and eps == 0.5


def test_theory_row_matches_leading_order():
    """delta_x is the leading order of the exact mean, delta_x_paper of the paper's formula;
    zeta, eta from the first, zeta_paper, eta_paper from the second."""
    row = evaluate_point(Sweep("theory", "muscle-spring"), {"eps": 0.3, "H": 2.0})
    th = leading_order(dataclasses.replace(table2(), H=2.0), table_forcing("muscle-spring"))
    assert row["error"] == ""
    assert row["delta_x"] == pytest.approx(th.delta_x_per_eps2 * 0.09, rel=1e-14)
    assert row["delta_x_paper"] == pytest.approx(th.delta_x_paper_per_eps2 * 0.09, rel=1e-14)
    assert row["work"] == pytest.approx(th.work_per_eps2 * 0.09, rel=1e-14)
    assert row["zeta_paper"] == pytest.approx(th.zeta_paper, rel=1e-14)
    assert row["zeta"] == pytest.approx(th.zeta, rel=1e-14)
    assert row["zeta"] == pytest.approx(row["work"] / abs(row["delta_x"]), rel=1e-14)
    assert row["eta"] == pytest.approx(9 * 0.1 * row["delta_x"]**2 / row["work"], rel=1e-14)
    # The paper's formula holds for interacting spheres only: empty under stokes.
    stokes = evaluate_point(Sweep("theory", "muscle-spring", mobility="stokes"), {"eps": 0.3})
    assert stokes["delta_x_paper"] is stokes["zeta_paper"] is stokes["eta_paper"] is None


def test_a_failing_point_gives_nan_and_the_reason():
    row = evaluate_point(Sweep("theory", "two-muscle"), {"alpha": 0.3})
    assert "ParameterError" in row["error"] and "need alpha < 0.25" in row["error"]
    assert all(math.isnan(row[k]) for k in ("delta_x", "delta_x_paper", "work", "zeta", "eta"))


# -- the passive arm and swimmer files ------------------------------------------------------------

def test_passive_arm_rows_are_its_leading_order_and_its_orbit():
    from mjswim.models.passive_arm import PassiveArmParams, leading_order, periodic_orbit

    th = evaluate_point(Sweep("theory", "passive-arm", base={"d2": 0.05}), {"H": 2.0, "damping": 0.3})
    lo = leading_order(PassiveArmParams(H=2.0, damping=0.3, d2=0.05))
    assert th["error"] == "" and th["delta_x"] == pytest.approx(lo.delta_x_per_d2sq * 0.05**2, rel=1e-14)
    assert th["delta_x_paper"] == pytest.approx(lo.delta_x_paper_per_d2sq * 0.05**2, rel=1e-14)
    assert th["max_re_eigenvalue"] == pytest.approx(-lo.kappa, rel=1e-14)
    orb = periodic_orbit(PassiveArmParams(phi2=1.0))
    row = evaluate_point(Sweep("ode", "passive-arm"), {"phi2": 1.0})
    assert row["delta_x"] == orb.delta_x and row["delta_x_paper"] == orb.delta_x_paper
    assert row["eta"] == orb.eta and row["zeta_paper"] == orb.zeta_paper
    assert row["max_floquet"] == np.max(np.abs(orb.floquet_multipliers)) and row["continued"] == 0.0
    # The same names as the paper's swimmers; MuJoCo has no counterpart of the paper's formula.
    for route in ("theory", "ode", "mujoco"):
        assert Sweep(route, "passive-arm").outputs() == Sweep(route, "two-muscle").outputs()
    assert Sweep("mujoco", "passive-arm").never_filled() == ("delta_x_paper", "zeta_paper", "eta_paper")
    bad = evaluate_point(Sweep("theory", "passive-arm"), {"d2": 0.35})
    assert "d2=0.35: arm 2 would shrink" in bad["error"] and math.isnan(bad["delta_x"])


def test_passive_arm_sweeps_refuse_what_it_does_not_have():
    with pytest.raises(SweepError, match="the passive arm has no eps"):
        Sweep("ode", "passive-arm", eps=0.7)
    with pytest.raises(SweepError, match="cannot sweep 'Js' for the passive-arm swimmer"):
        Sweep("ode", "passive-arm").check_axes([parse_axis("Js=1:2:2")])
    with pytest.raises(SweepError, match="unknown base parameter"):
        Sweep("ode", "passive-arm", base={"K": 2.0})
    # Fixed values no grid point can use are refused with the grid, before anything runs ...
    with pytest.raises(ParameterError, match="H=-1.0 must be > 0"):
        Sweep("ode", "passive-arm", base={"H": -1.0}).check_axes([parse_axis("d2=0.05:0.1:2")])
    # ... but not where they clash only with the defaults of what is swept.
    Sweep("theory", "passive-arm", base={"lambda1": 0.15}).check_axes([parse_axis("alpha=0.02:0.05:2")])
    with pytest.raises(ParameterError, match="solver='colocation'"):
        Sweep("ode", "passive-arm", options={"solver": "colocation"})


def _file(name="triangle"):
    from mjswim.swimmers import load_swimmer

    return load_swimmer(name).as_dict()


@pytest.mark.parametrize("name, problem", [
    ("arms[2].stiffness", None), ("arms[2].damping", None), ("spheres[0].radius", None),
    ("spheres[1].position[2]", "sphere 1 is joined by the prescribed arms[0], whose length at t* = 0"),
    ("arms[2].stiffnes", "not a numeric field of arms[2], a spring arm (its fields to sweep: rest, "
                         "stiffness, damping)"),
    ("arms[0].phase", "a prescribed arm's rest, amplitude and phase fix its length"),
    ("arms[3].rest", "the swimmer has 3 arms (indices 0 to 2)"),
    ("spheres[0].position[3]", "a sphere's numeric fields are radius and position[0], [1], [2]"),
    ("spheres[0].position", "a sphere's numeric fields"),
    ("arms[2].spheres[0]", "not a numeric field of arms[2]"),
    ("arms.2.rest", "is not a field of a swimmer file: write spheres[I].FIELD or arms[K].FIELD"),
    ("K", "is not a field of a swimmer file"),
])
def test_swimmer_file_fields_are_named_by_path(name, problem):
    got = field_problem(_file(), name)
    assert got is None if problem is None else problem in got


def test_muscle_fields_and_setting_a_field():
    table1 = _file("table1")
    assert field_problem(table1, "arms[1].Js") is None and field_problem(table1, "arms[0].forcing[0][2]") is None
    assert field_problem(_file("passive-arm"), "spheres[0].position[1]") is None   # on the spring only
    assert "[h][0] is the index j" in field_problem(table1, "arms[0].forcing[0][0]")
    assert "h from 0 to 0" in field_problem(table1, "arms[0].forcing[1][1]")
    changed = with_field(table1, "arms[0].forcing[0][2]", 0.25)
    assert changed["arms"][0]["forcing"][0] == [1, 1.0, 0.25] and table1["arms"][0]["forcing"][0][2] == 0.0
    assert field_path("spheres[12].position[1]") == ("spheres", 12, "position", 1)


def test_swimmer_sweep_point_is_the_bead_orbit_and_the_reduced_model():
    """table2's file at eps = 0.5: the row is beads.periodic_orbit's, whose displacement is the
    reduced model's exact mean (collinear file; tests/test_beads.py asserts 1e-8)."""
    from mjswim.forcing import table_forcing
    from mjswim.models.reduced import periodic_orbit

    sweep = Sweep("ode", "swimmer", swimmer=_file("table2"))
    sweep.check_axes([parse_axis("eps=0.5", (), sweep.name_problem)])
    row = evaluate_point(sweep, {"eps": 0.5})
    ref = periodic_orbit(table2(), table_forcing("muscle-spring"), 0.5)
    assert row["error"] == "" and row["distance"] == pytest.approx(abs(ref.delta_x), rel=1e-8)
    assert row["displacement_x"] == row["delta_x"] == pytest.approx(ref.delta_x, rel=1e-8)
    assert row["delta_x_paper"] == pytest.approx(ref.delta_x_paper, rel=1e-8)
    assert row["angle"] == 0.0 and row["work"] == pytest.approx(ref.work, rel=1e-8)
    for name in ("zeta", "eta", "zeta_paper", "eta_paper"):
        assert row[name] == pytest.approx(getattr(ref, name), rel=1e-8), name


def test_swimmer_sweeps_refuse_what_they_cannot_run(tmp_path):
    with pytest.raises(SweepError, match="sweeps through --route ode or mujoco"):
        Sweep("theory", "swimmer", swimmer=_file())
    # eps is checked as by every command (cases.file_case), with the grid: it may be swept.
    with pytest.raises(ParameterError, match="it has no muscle arm .*; drop --eps"):
        Sweep("ode", "swimmer", swimmer=_file(), eps=0.7).check_axes(
            [parse_axis("arms[2].stiffness=1:2:2")])
    with pytest.raises(ParameterError, match=r"has muscle arms \(arms\[0\], arms\[1\]\): give --eps"):
        Sweep("ode", "swimmer", swimmer=_file("table1")).check_axes([parse_axis("arms[0].K=1:2:2")])
    with pytest.raises(SweepError, match="eps=0.0 must be > 0"):
        Sweep("ode", "swimmer", swimmer=_file("table1"), eps=0.0).check_axes(
            [parse_axis("arms[0].K=1:2:2")])
    with pytest.raises(SweepError, match="cannot sweep 'eps': this swimmer file has no muscle arm"):
        parse_axis("eps=0.1:0.2:2", (), Sweep("ode", "swimmer", swimmer=_file()).name_problem)
    with pytest.raises(ParameterError, match="spheres\\[0\\].radius"):
        Sweep("ode", "swimmer", swimmer={**_file(), "spheres": [{"radius": -1, "position": [0, 0, 0]}]})


def test_a_swimmer_sweep_resumes_only_onto_the_same_file(tmp_path, monkeypatch):
    from mjswim.studies.sweep import routes

    # The bead model is not what is tested here: a stand-in gives each point its value.
    monkeypatch.setitem(routes.ROWS, "ode", lambda sweep, case: {
        **dict.fromkeys(sweep.outputs()[:-1]), "distance": 1.0})
    out = tmp_path / "s.csv"
    axes = [parse_axis("arms[2].stiffness=1,2")]
    res = run_sweep(Sweep("ode", "swimmer", swimmer=_file(), name="triangle"), axes, out, workers=1)
    assert res.computed == 2
    sf = read_sweep(out)
    assert sf.inputs == ["arms[2].stiffness"] and sf.meta["name"] == "triangle"
    assert sf.rows[0]["distance"] == "1.0" and sf.rows[0]["work"] == ""
    other = _file()
    other["arms"][2]["damping"] = 0.1
    with pytest.raises(SweepError, match="differs in: swimmer"):
        run_sweep(Sweep("ode", "swimmer", swimmer=other), axes, out, workers=1)
    # Another description is the same swimmer: resumed, nothing recomputed.
    again = run_sweep(Sweep("ode", "swimmer", swimmer={**_file(), "description": "x"}), axes, out, workers=1)
    assert again.skipped == 2 and again.computed == 0
    # The meta line of a swimmer sweep is checked like any other.
    out.write_text(out.read_text().replace('"swimmer": {', '"swimer": {'))
    with pytest.raises(SweepError, match="field 'swimmer' must hold the swimmer file"):
        read_sweep(out)


# -- the file --------------------------------------------------------------------------------

def test_csv_header_metadata_and_rows(tmp_path):
    out = tmp_path / "s.csv"
    sweep = Sweep("theory", "two-muscle", eps=0.7)
    res = run_sweep(sweep, [parse_axis("eps=0.1:0.7:3"), parse_axis("phase=0:3:4")], out, workers=1)
    assert (res.total, res.computed, res.skipped, res.failed) == (12, 12, 0, 0)
    lines = data_lines(out)
    header = lines[0].split(",")
    assert header[:9] == ["eps", "phase", "delta_x", "delta_x_paper", "work", "zeta", "eta",
                          "zeta_paper", "eta_paper"]
    assert header[-1] == "error" and "max_re_eigenvalue" in header
    assert len(lines) == 13
    sf = read_sweep(out)
    assert sf.meta["route"] == "theory" and sf.meta["inputs"] == ["eps", "phase"]
    assert sf.meta["grid"][0] == {"name": "eps", "start": 0.1, "stop": 0.7, "count": 3, "log": False}
    # Every row is the point's own evaluation, to the last digit (repr round-trips floats).
    for r in sf.rows:
        ref = evaluate_point(sweep, {"eps": float(r["eps"]), "phase": float(r["phase"])})
        assert float(r["delta_x"]) == ref["delta_x"] and float(r["eta"]) == ref["eta"]
    # A plain CSV reader takes it once the comment lines are skipped.
    with open(out) as fh:
        plain = list(csv.DictReader(l for l in fh if not l.startswith("#")))
    assert len(plain) == 12 and float(plain[0]["eps"]) == 0.1


def test_resume_skips_points_already_in_the_file(tmp_path):
    out = tmp_path / "s.csv"
    sweep = Sweep("theory", "two-muscle")
    first = run_sweep(sweep, [parse_axis("eps=0.1,0.5")], out, workers=1)   # "interrupted"
    assert first.computed == 2
    again = run_sweep(sweep, [parse_axis("eps=0.1:0.7:4")], out, workers=1)
    assert (again.computed, again.skipped) == (2, 2)
    eps = sorted(float(r["eps"]) for r in read_sweep(out).rows)
    assert eps == pytest.approx([0.1, 0.3, 0.5, 0.7])
    assert run_sweep(sweep, [parse_axis("eps=0.1:0.7:4")], out, workers=1).computed == 0


def test_resume_after_a_row_cut_in_the_middle(tmp_path):
    out = tmp_path / "s.csv"
    sweep = Sweep("theory", "two-muscle")
    run_sweep(sweep, [parse_axis("eps=0.1,0.3")], out, workers=1)
    with open(out, "a") as fh:
        fh.write("0.5,0.00123")            # killed while writing the row of eps = 0.5
    res = run_sweep(sweep, [parse_axis("eps=0.1:0.7:4")], out, workers=1)
    assert (res.computed, res.skipped) == (2, 2)
    rows = read_sweep(out).rows
    assert len(rows) == 4 and all(r["error"] == "" for r in rows)


def test_resume_refuses_a_different_sweep(tmp_path):
    out = tmp_path / "s.csv"
    run_sweep(Sweep("theory", "two-muscle", eps=0.7), [parse_axis("phase=0:1:2")], out, workers=1)
    with pytest.raises(SweepError, match="differs in: eps"):
        run_sweep(Sweep("theory", "two-muscle", eps=0.5), [parse_axis("phase=0:1:2")], out, workers=1)
    with pytest.raises(SweepError, match="inputs"):
        run_sweep(Sweep("theory", "two-muscle", eps=0.7), [parse_axis("eps=0.1:1:2")], out, workers=1)


def test_failures_are_rows_and_counted(tmp_path):
    out = tmp_path / "s.csv"
    res = run_sweep(Sweep("theory", "two-muscle"), [parse_axis("alpha=0.1,0.3")], out, workers=1)
    assert res.failed == 1 and "alpha" in res.errors[0][0]
    rows = {float(r["alpha"]): r for r in read_sweep(out).rows}
    assert rows[0.1]["error"] == "" and "overlap" in rows[0.3]["error"]


def test_resume_with_another_grid_records_it_in_the_meta(tmp_path):
    out = tmp_path / "s.csv"
    sweep = Sweep("theory", "two-muscle")
    run_sweep(sweep, [parse_axis("omega=0.5:2:4")], out, workers=1)
    res = run_sweep(sweep, [parse_axis("omega=0.5:2:7")], out, workers=1)
    assert (res.computed, res.skipped) == (3, 4)          # 0.5, 1, 1.5, 2 are on both grids
    meta = read_sweep(out).meta
    assert meta["grid"][0]["count"] == 4 and [g[0]["count"] for g in meta["extended"]] == [7]
    run_sweep(sweep, [parse_axis("omega=0.5:2:7")], out, workers=1)   # the same grid again
    assert [g[0]["count"] for g in read_sweep(out).meta["extended"]] == [7]
    assert len(read_sweep(out).rows) == 7


def test_resume_refuses_other_log_axes_and_names_every_difference(tmp_path):
    out = tmp_path / "s.csv"
    run_sweep(Sweep("theory", "two-muscle"), [parse_axis("omega=0.5:2:4")], out, workers=1)
    before = out.read_bytes()
    with pytest.raises(SweepError, match=r"differs in: log axes \(file: \[\], now: \[\"omega\"\]\)"):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("omega=0.5:2:4", ["omega"])], out, workers=1)
    with pytest.raises(SweepError, match=r"differs in: variant .*; mobility"):
        run_sweep(Sweep("theory", "muscle-spring", mobility="rpy"), [parse_axis("omega=0.5:2:4")],
                  out, workers=1)
    assert out.read_bytes() == before


def _mark_failed(path, value):
    """Rewrite the row whose first input is ``value`` as a failure (a transient error)."""
    lines = Path(path).read_text().splitlines(keepends=True)
    header = next(l for l in lines if not l.startswith("#")).strip().split(",")
    for k, line in enumerate(lines):
        if not line.startswith("#") and line.split(",")[0] == value:
            cells = ["nan"] * len(header)
            cells[0] = value
            cells[-1] = "OrbitError: transient"
            lines[k] = ",".join(cells) + "\n"
    Path(path).write_text("".join(lines))


def test_retry_errors_replaces_the_error_row(tmp_path):
    out = tmp_path / "s.csv"
    sweep = Sweep("theory", "two-muscle")
    run_sweep(sweep, [parse_axis("eps=0.1:0.7:4")], out, workers=1)
    good = {r["eps"]: r for r in read_sweep(out).rows}
    _mark_failed(out, "0.3")
    assert run_sweep(sweep, [parse_axis("eps=0.1:0.7:4")], out, workers=1).computed == 0
    res = run_sweep(sweep, [parse_axis("eps=0.1:0.7:4")], out, workers=1, retry_errors=True)
    assert (res.computed, res.failed, res.failed_in_grid) == (1, 0, 0)
    rows = read_sweep(out).rows
    assert [r["eps"] for r in rows] == ["0.1", "0.3", "0.5", "0.7"]     # one row each, in place
    assert {r["eps"]: r for r in rows} == good
    # A point that fails again keeps one row, not one per pass.
    for _ in range(2):
        run_sweep(sweep, [parse_axis("alpha=0.3")], tmp_path / "f.csv", workers=1, retry_errors=True)
    assert len(read_sweep(tmp_path / "f.csv").rows) == 1


def test_an_interrupted_sweep_keeps_whole_rows_and_no_temporary_file(tmp_path, monkeypatch):
    interrupt_after(monkeypatch, 2)
    out = tmp_path / "s.csv"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0.1:0.7:4")], out, workers=1)
    assert [p.name for p in tmp_path.iterdir()] == ["s.csv"]
    assert [r["eps"] for r in read_sweep(out).rows] == ["0.1", "0.3"]
    assert out.read_text().endswith("\n")


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('"format": "mjswim-sweep", ', '"format": "mjswim-sweep" '),
     r"line 2: the '# meta:' line is not valid JSON \(Expecting ',' delimiter"),
    (lambda t: t.replace('"version": 3', '"version": 99'), "field 'version' is 99"),
    (lambda t: t.replace('"version": 3', '"version": 2'), "format version 2, whose delta_x column "
                                                          "is the paper's formula"),
    (lambda t: t.replace('"fixed": {', '"fixed": {"eps": 0.5, '), "field 'fixed'"),
    (lambda t: t.replace('"route": "theory"', '"route": "odd"'), "field 'route' is 'odd'"),
    (lambda t: t.replace('"mobility": "oseen"', '"mobility": 3'), "field 'mobility' is 3"),
    (lambda t: t.replace('"log": []', '"log": ["K"]'), "field 'log'"),
    (lambda t: t.replace('"count": 2', '"count": -2'), r"field 'grid\[0\]'"),
    (lambda t: t.replace("eps,delta_x", "eps,dx"), "line 3: the header"),
    (lambda t: t.rstrip("\n").rsplit("\n", 1)[0] + "\n0.7,1,2\n" + t.rstrip("\n").rsplit("\n", 1)[1] + "\n",
     "line 5: 3 fields"),
    (lambda t: t.replace("\n0.7,", "\nseven,"), "line 5: column eps is 'seven'"),
    (lambda t: "", "is empty, not an mjswim sweep file"),
    (lambda t: "eps,delta_x\n0.1,2\n", r"not an mjswim sweep file \(no '# meta:' line\)"),
])
def test_a_damaged_file_names_itself_the_line_and_the_field(tmp_path, edit, message):
    out = tmp_path / "s.csv"
    run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0.1:0.7:2")], out, workers=1)
    out.write_text(edit(out.read_text()))
    with pytest.raises(SweepError, match=message) as info:
        read_sweep(out)
    assert str(out) in str(info.value) and "--out" not in str(info.value)
    if not out.read_text():
        return                 # an empty file is a new sweep's to write
    # Resuming onto it says what to do with --out.
    with pytest.raises(SweepError, match="give another --out, or delete the file"):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0.1:0.7:2")], out, workers=1)


# -- where it runs ---------------------------------------------------------------------------

def _by_point(path):
    sf = read_sweep(path)
    return {tuple(r[n] for n in sf.inputs): r for r in sf.rows}


def test_processes_give_the_serial_rows(tmp_path):
    axes = [parse_axis("eps=0.1:0.7:3"), parse_axis("a2=-1:1:5")]
    sweep = Sweep("theory", "two-muscle")
    run_sweep(sweep, axes, tmp_path / "serial.csv", workers=1)
    res = run_sweep(sweep, axes, tmp_path / "pool.csv", workers=2)
    assert res.backend.startswith("processes")
    assert _by_point(tmp_path / "serial.csv") == _by_point(tmp_path / "pool.csv")


def test_ode_route_through_processes(tmp_path):
    from mjswim.models.reduced import periodic_orbit

    out = tmp_path / "ode.csv"
    res = run_sweep(Sweep("ode", "muscle-spring"), [parse_axis("eps=0.2,0.4")], out, workers=2)
    assert res.failed == 0
    rows = {float(r["eps"]): r for r in read_sweep(out).rows}
    orb = periodic_orbit(table2(), table_forcing("muscle-spring"), 0.4)
    # The row is the orbit 'mjswim ode' gives, to the last bit, whichever process computed it.
    assert float(rows[0.4]["delta_x"]) == orb.delta_x
    assert float(rows[0.4]["delta_x_paper"]) == orb.delta_x_paper
    assert float(rows[0.4]["max_floquet"]) == np.max(np.abs(orb.floquet_multipliers))


def test_dask_local_cluster_gives_the_serial_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    axes = [parse_axis("eps=0.1:0.7:3"), parse_axis("phase=0:3:3")]
    sweep = Sweep("theory", "two-muscle")
    run_sweep(sweep, axes, tmp_path / "serial.csv", workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster:
        res = run_sweep(sweep, axes, tmp_path / "dask.csv", scheduler=cluster.scheduler_address)
    assert res.backend.startswith("dask") and res.computed == 9
    assert _by_point(tmp_path / "serial.csv") == _by_point(tmp_path / "dask.csv")


def test_missing_dask_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)    # import distributed -> ImportError
    with pytest.raises(RuntimeError, match=r"pip install 'mjswim\[cluster\]'"):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0.1,0.2")], tmp_path / "s.csv",
                  scheduler="tcp://127.0.0.1:1")


def test_mujoco_route_one_short_point(tmp_path):
    from mjswim.metrics import efficiency
    from mjswim.params import table1
    from mjswim.models.reduced import periodic_orbit

    out = tmp_path / "mj.csv"
    sweep = Sweep("mujoco", "two-muscle", options={"periods": 4, "extrapolation": "none"})
    res = run_sweep(sweep, [parse_axis("eps=0.3")], out, workers=1)
    assert res.failed == 0, res.errors
    r = read_sweep(out).rows[0]
    # The centroid is the exact mean, delta_x; the columns of the paper's velocity formula
    # (delta_x_paper, zeta_paper, eta_paper) are left empty, not filled with it.
    assert r["delta_x_paper"] == r["zeta_paper"] == r["eta_paper"] == ""
    orb = periodic_orbit(table1(), table_forcing("two-muscle"), 0.3)
    assert float(r["reference_delta_x"]) == orb.delta_x     # the ode route's delta_x
    # One run at St = 1e-2: within a few percent of the reduced model (first order in St, dt).
    assert float(r["delta_x"]) == pytest.approx(orb.delta_x, rel=0.05)
    assert float(r["work"]) == pytest.approx(orb.work, rel=0.05)
    assert float(r["eta"]) == pytest.approx(
        efficiency(0.1, float(r["delta_x"]), float(r["work"])), rel=1e-12)
    assert float(r["relative_error"]) == pytest.approx(float(r["delta_x"]) / orb.delta_x - 1, rel=1e-9)


def test_every_route_names_its_outputs_as_the_orbit_record_does(tmp_path):
    """delta_x is the exact mean, delta_x_paper the paper's velocity formula, on every route
    (the names of mjswim.models.orbit.Orbit and of 'mjswim ode --json')."""
    from mjswim.models.reduced import periodic_orbit

    th = leading_order(table2(), table_forcing("muscle-spring"))
    orb = periodic_orbit(table2(), table_forcing("muscle-spring"), 0.4)
    rows = {route: evaluate_point(Sweep(route, "muscle-spring"), {"eps": 0.4})
            for route in ("theory", "ode")}
    assert rows["theory"]["delta_x_paper"] == pytest.approx(th.delta_x_paper_per_eps2 * 0.16, rel=1e-14)
    assert rows["theory"]["delta_x"] == pytest.approx(th.delta_x_per_eps2 * 0.16, rel=1e-14)
    for name in ("delta_x", "delta_x_paper", "work", "zeta", "eta", "zeta_paper", "eta_paper"):
        assert rows["ode"][name] == getattr(orb, name), name
    # The two velocities differ by ~20 % here: a mix-up would not hide in the tolerance.
    assert abs(orb.delta_x_paper / orb.delta_x - 1) > 0.1
    assert rows["theory"]["delta_x"] == pytest.approx(orb.delta_x, rel=0.05)
    for route in ("theory", "ode", "mujoco"):
        outputs = Sweep(route, "two-muscle").outputs()
        assert outputs[:7] == ("delta_x", "delta_x_paper", "work", "zeta", "eta", "zeta_paper",
                               "eta_paper")


def test_only_the_packages_own_errors_become_rows(tmp_path, monkeypatch):
    from mjswim.errors import OrbitError
    from mjswim.studies.sweep import routes

    def broken(sweep, case):
        if case.eps > 0.2:
            raise ZeroDivisionError("a bug")
        raise OrbitError("no orbit here")

    monkeypatch.setitem(routes.ROWS, "ode", broken)
    row = evaluate_point(Sweep("ode", "two-muscle"), {"eps": 0.1})
    assert row["error"].startswith("OrbitError: no orbit here")
    with pytest.raises(ZeroDivisionError):
        evaluate_point(Sweep("ode", "two-muscle"), {"eps": 0.3})
    with pytest.raises(ZeroDivisionError):
        run_sweep(Sweep("ode", "two-muscle"), [parse_axis("eps=0.1,0.3")], tmp_path / "s.csv",
                  workers=1)
    # The row computed before the bug is in the file, whole.
    assert [r["eps"] for r in read_sweep(tmp_path / "s.csv").rows] == ["0.1"]


@pytest.mark.parametrize("route, options, message", [
    ("mujoco", {"perods": 4}, "'perods' does not apply to the mujoco route"),
    ("theory", {"periods": 4}, "'periods' does not apply to the theory route"),
    ("ode", {"tol": -1.0}, "tol=-1.0 must be a positive"),
    ("mujoco", {"extrapolation": "joined"}, "extrapolation='joined': choose one of"),
    ("mujoco", {"layout": "diagonal"}, "layout='diagonal': choose one of"),
])
def test_route_options_are_checked_when_the_sweep_is_made(route, options, message):
    with pytest.raises(SweepError if "apply" in message else ParameterError, match=message):
        Sweep(route, "two-muscle", options=options)


def test_route_options_are_the_settings_fields_that_differ_from_their_defaults():
    """Every RunSettings field but the mobility and the force path is a mujoco option (a new
    field, layout, without a second list); defaults are not recorded, so one computation has
    one signature however it was asked for."""
    from mjswim.settings import RunSettings

    sweep = Sweep("mujoco", "two-muscle", options={"layout": "space", "periods": RunSettings().periods,
                                                   "extrapolation": "none"})
    assert sweep.options == {"layout": "space", "extrapolation": "none", "levels": 1}
    assert Sweep("ode", "two-muscle", options={"solver": "collocation"}).options == {}
    with pytest.raises(SweepError, match="'force_path' does not apply to the mujoco route"):
        Sweep("mujoco", "two-muscle", options={"force_path": "python"})


@pytest.mark.parametrize("option", [["--dt", "0.01"], ["--layout", "line"], ["--from-rest"]])
def test_cli_mujoco_options_are_refused_on_other_routes(tmp_path, option):
    r = cli("sweep", "--route", "ode", "--param", "eps=0.2", *option, "--out", str(tmp_path / "s.csv"))
    assert r.returncode == 2 and f"{option[0]} applies to --route mujoco only" in r.stderr


def test_eps_zero_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(SweepError, match="every value must be > 0"):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0:0.7:3")], tmp_path / "s.csv")
    with pytest.raises(SweepError, match="eps=0.0 must be > 0"):
        run_sweep(Sweep("theory", "two-muscle", eps=0.0), [parse_axis("phase=0:1:2")],
                  tmp_path / "s.csv")
    assert list(tmp_path.iterdir()) == []


# -- the command line ------------------------------------------------------------------------

def test_cli_sweep_resume_and_plots(tmp_path):
    out = tmp_path / "s.csv"
    args = ["sweep", "--route", "theory", "--variant", "muscle-spring", "--param", "eps=0.1:0.7:3",
            "--param", "H=1:10:4", "--log", "H", "--workers", "2", "--out", str(out)]
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    assert "12 points, 12 computed" in r.stdout
    r = cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert (d["computed"], d["skipped"], d["failed"]) == (0, 12, 0)
    assert read_sweep(out).meta["log"] == ["H"]
    curve, heat = tmp_path / "c.png", tmp_path / "h.png"
    r = cli("sweep-plot", str(out), "--x", "H", "--z", "eta", "--out", str(curve))
    assert r.returncode == 0, r.stderr
    r = cli("sweep-plot", str(out), "--x", "H", "--y", "eps", "--z", "delta_x", "--out", str(heat))
    assert r.returncode == 0, r.stderr
    for png in (curve, heat):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_failures_are_reported_at_the_end(tmp_path):
    r = cli("sweep", "--route", "theory", "--param", "alpha=0.1,0.3", "--workers", "1",
            "--out", str(tmp_path / "s.csv"))
    assert r.returncode == 0, r.stderr
    assert "1 point(s) failed" in r.stdout and "alpha=0.3" in r.stdout


def test_cli_a_sweep_whose_points_all_failed_exits_1(tmp_path):
    out = tmp_path / "s.csv"
    args = ["sweep", "--route", "theory", "--param", "alpha=0.3,0.4", "--workers", "1", "--out", str(out)]
    r = cli(*args)
    assert r.returncode == 1, r.stderr
    assert "every point of the grid failed" in r.stderr and "need alpha < 0.25" in r.stderr
    assert len(read_sweep(out).rows) == 2
    r = cli(*args, "--retry-errors", "--json")          # still all failed: one row each, exit 1
    assert r.returncode == 1 and json.loads(r.stdout)["failed_in_grid"] == 2
    assert len(read_sweep(out).rows) == 2


def test_cli_plot_of_the_mujoco_route_plots_the_exact_mean(tmp_path):
    out = tmp_path / "mj.csv"
    r = cli("sweep", "--route", "mujoco", "--param", "eps=0.2,0.3", "--periods", "2",
            "--extrapolation", "none", "--workers", "1", "--quiet", "--out", str(out))
    assert r.returncode == 0, r.stderr
    fig = tmp_path / "f.png"
    r = cli("sweep-plot", str(out), "--x", "eps", "--out", str(fig), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["z"] == "delta_x" and d["points"] == 2 and d["without_value"] == 0
    r = cli("sweep-plot", str(out), "--x", "eps", "--z", "delta_x_paper", "--out", str(fig))
    assert r.returncode == 2 and "the mujoco route leaves it empty" in r.stderr
    assert "delta_x, work" in r.stderr


@pytest.mark.parametrize("extra, message", [
    (["--param", "eps=0.1:0.7"], "three fields"),
    (["--param", "mu=1:2:3"], "cannot sweep 'mu'"),
    (["--param", "eps=0.1:0.7:0"], "COUNT=0"),
    (["--param", "eps=0.1:0.7:3", "--log", "alpha"], "--log alpha: not a swept input"),
    (["--param", "alpha=0.05:0.1:2", "--alpha", "0.1"], "both fixed"),
    ([], "nothing to sweep"),
])
def test_cli_bad_input_is_a_clear_error(tmp_path, extra, message):
    r = cli("sweep", "--route", "theory", *extra, "--out", str(tmp_path / "s.csv"))
    assert r.returncode == 2
    assert message in r.stderr


def test_cli_plot_errors(tmp_path):
    out = tmp_path / "s.csv"
    assert cli("sweep", "--route", "theory", "--param", "eps=0.1:0.7:2", "--param", "phase=0:1:2",
               "--param", "a2=0:1:2", "--workers", "1", "--out", str(out)).returncode == 0
    r = cli("sweep-plot", str(out), "--x", "K", "--out", str(tmp_path / "f.png"))
    assert r.returncode == 2 and "not a swept input" in r.stderr
    r = cli("sweep-plot", str(out), "--x", "eps", "--y", "phase", "--out", str(tmp_path / "f.png"))
    assert r.returncode == 2 and "--where a2=VALUE" in r.stderr
    r = cli("sweep-plot", str(out), "--x", "eps", "--y", "phase", "--where", "a2=1",
            "--out", str(tmp_path / "f.png"))
    assert r.returncode == 0, r.stderr


def test_cli_killed_sweep_keeps_its_rows_and_resumes(tmp_path):
    import signal
    import time

    out = tmp_path / "s.csv"
    # The passive arm's orbits (~0.5 s each): the paper's swimmers' take milliseconds, and the
    # sweep would be over (its process exiting, past the SIGTERM handler) before the signal.
    args = ["sweep", "--route", "ode", "--variant", "passive-arm", "--param", "H=1:8:8",
            "--workers", "2", "--quiet", "--out", str(out)]
    proc = subprocess.Popen([SCRIPT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not out.exists() or len(data_lines(out)) < 3):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    kept = len(data_lines(out)) - 1
    if proc.returncode == 0:
        pytest.skip("the sweep finished before it could be interrupted")
    assert proc.returncode == 130 and "rerun the same command" in err
    assert 2 <= kept < 8
    r = cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["skipped"] == kept and d["computed"] == 8 - kept
    assert sorted(float(r["H"]) for r in read_sweep(out).rows) == pytest.approx(np.linspace(1, 8, 8))


def test_cli_scheduler_address(tmp_path):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "s.csv"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=":0") as cluster:
        r = cli("sweep", "--route", "theory", "--param", "eps=0.1:0.7:4", "--scheduler",
                cluster.scheduler_address, "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["backend"].startswith("dask tcp://") and d["computed"] == 4 and d["failed"] == 0


def test_fixed_values_are_checked_with_the_grid_not_with_the_defaults(tmp_path):
    # lambda1 = 0.1 clashes with the default alpha = 0.1 (overlap at rest), not with any swept
    # alpha: the sweep runs.  alpha = 0.4 fixed clashes with every point: refused up front.
    res = run_sweep(Sweep("theory", "two-muscle", base={"lambda1": 0.1}),
                    [parse_axis("alpha=0.01:0.04:3")], tmp_path / "ok.csv", workers=1)
    assert (res.computed, res.failed) == (3, 0)
    with pytest.raises(ParameterError, match="alpha=0.4 makes the spheres overlap"):
        run_sweep(Sweep("theory", "two-muscle", base={"alpha": 0.4}), [parse_axis("eps=0.1:0.2:2")],
                  tmp_path / "bad.csv", workers=1)
    assert not (tmp_path / "bad.csv").exists()


def test_cli_swimmer_file_sweeps_check_eps_as_every_command_does(tmp_path):
    out = tmp_path / "s.csv"
    r = cli("sweep", "--swimmer", "table1", "--param", "arms[0].K=1,2", "--out", str(out))
    assert r.returncode == 2 and "has muscle arms" in r.stderr and "give --eps" in r.stderr
    r = cli("sweep", "--swimmer", "triangle", "--eps", "0.5", "--param", "arms[2].stiffness=1,2",
            "--out", str(out))
    assert r.returncode == 2 and "--eps does not apply" in r.stderr
    assert not out.exists()

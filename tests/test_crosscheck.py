"""`mjswim crosscheck --quick` end to end: agreement thresholds and every output file."""

import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.cases import paper_case
from mjswim.metrics import sigma_dot, work_from_samples
from mjswim.forcing import table_forcing
from mjswim.params import table1, table2
from mjswim.models.reduced import periodic_orbit
from mjswim.settings import OrbitSettings


def _simulate(p, f, eps, **kw):
    from mjswim.simulate import simulate

    return simulate(paper_case(p, f, eps).spec, eps, **kw)

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("crosscheck")
    r = subprocess.run([SCRIPT, "crosscheck", "--quick", "--out", str(out)], capture_output=True,
                       text=True, timeout=900)
    return r, out


def test_quick_crosscheck_meets_the_mujoco_thresholds(quick_run):
    r, out = quick_run
    assert r.returncode == 0, r.stderr[-3000:]
    # Strict JSON, as every --json output: an undefined value is null, never NaN or "nan".
    text = (out / "results.json").read_text()
    results = json.loads(text, parse_constant=lambda c: pytest.fail(f"results.json holds {c}"))
    assert '"nan"' not in text and '"inf"' not in text
    assert {s["variant"] for s in results["swimmers"]} == {"two-muscle", "muscle-spring"}
    for s in results["swimmers"]:
        ag = s["agreement"]
        assert abs(ag["delta_x_relative"]) < 1e-3
        assert ag["loop_error"] < 1e-3 and ag["tension_error"] < 1e-3
    assert "versions" in results["meta"] and "mujoco" in results["meta"]["versions"]


def _budget(swimmer) -> dict:
    """Budget rows by the name of the quantity (the label up to its parenthesis)."""
    return {b["source"].split(" (")[0].split(":")[0]: b for b in swimmer["budget"]}


@pytest.mark.parametrize("variant", ["two-muscle", "muscle-spring"])
def test_budget_rows_are_the_differences_they_name(quick_run, variant):
    # Each row recomputed here from its own runs, as its label defines it: a row that took the
    # wrong velocity formula, orbit, run or sign would not match.  Same code on the same inputs
    # (MuJoCo is deterministic), so to round-off.
    from mjswim.studies.crosscheck import SAMPLES, Settings, table_swimmers
    from mjswim.models.theory import leading_order

    _, out = quick_run
    sw = next(s for s in json.loads((out / "results.json").read_text())["swimmers"] if s["variant"] == variant)
    p, f, eps = next(t for t in table_swimmers() if t[0].variant == variant)
    st = Settings.make(quick=True)
    lo = leading_order(p, f).at_eps(eps)["delta_x_paper"]
    orb, orb_rpy = periodic_orbit(p, f, eps), periodic_orbit(p, f, eps, "rpy")
    run = dict(periods=st.periods, samples_per_period=SAMPLES, orbit=orb, stokes_number=st.stokes_number,
               timestep=st.timestep)
    extrapolated = _simulate(p, f, eps, levels=st.levels, **run).delta_x
    raw = _simulate(p, f, eps, extrapolation="none", **run).delta_x
    half_st = _simulate(p, f, eps, extrapolation="none", **{**run, "stokes_number": st.stokes_number / 2}).delta_x
    half_dt = _simulate(p, f, eps, extrapolation="none", **{**run, "timestep": st.timestep / 2}).delta_x
    expected = {
        "small-eps expansion": orb.delta_x_paper - lo,
        "paper's small-alpha velocity formula": orb.delta_x - orb.delta_x_paper,
        "integration residual": extrapolated - orb.delta_x,
        "inertia and time step together": raw - extrapolated,
        "total": raw - lo,
        "inertia alone, first order": 2 * (raw - half_st),
        "time step alone, first order": 2 * (raw - half_dt),
        "mobility model": orb_rpy.delta_x - orb.delta_x,
    }
    rows = _budget(sw)
    assert set(rows) == set(expected)
    for name, value in expected.items():
        assert rows[name]["delta_x"] == pytest.approx(value, rel=1e-9, abs=1e-15), name
        assert rows[name]["relative"] == pytest.approx(value / abs(lo), rel=1e-9, abs=1e-13), name
    # and the routes table holds the quantities the rows are differences of
    r = sw["routes"]
    assert r["leading order (paper's velocity)"]["delta_x"] == pytest.approx(lo, rel=1e-12)
    assert r["reduced ODE (exact Oseen mean)"]["delta_x"] == pytest.approx(orb.delta_x, rel=1e-12)
    assert r["MuJoCo raw (St, dt)"]["delta_x"] == pytest.approx(raw, rel=1e-9)


def test_inertia_and_time_step_parts_add_up_to_their_joint_part(quick_run):
    # D(St, dt) - D(0, 0) = a St + b dt + O(St^2, St dt, dt^2): the two first-order estimates
    # measured apart must add up to the part measured together up to the second-order terms,
    # relatively O(St, dt) ~ 1e-2 (measured: 0.1-0.3 % quick, 0.5-1 % full).  3 % fails if either
    # estimate were off by a factor or a sign.
    _, out = quick_run
    for sw in json.loads((out / "results.json").read_text())["swimmers"]:
        rows = _budget(sw)
        apart = rows["inertia alone, first order"]["delta_x"] + rows["time step alone, first order"]["delta_x"]
        assert apart == pytest.approx(rows["inertia and time step together"]["delta_x"], rel=3e-2)


def test_every_figure_is_laid_out_clear_of_its_curves(quick_run):
    # the layout check of mjswim.outputs.plots on the real figures: no legend or eps label on a curve,
    # none over another or cut off
    _, out = quick_run
    for sw in json.loads((out / "results.json").read_text())["swimmers"]:
        assert set(sw["layout_problems"]) == {"loops", "relaxation", "time_series", "frequency"}
        assert all(problems == [] for problems in sw["layout_problems"].values()), sw["layout_problems"]


def test_report_says_where_an_optimum_is_not_realisable(quick_run):
    _, out = quick_run
    report = (out / "report.md").read_text()
    table1, table2 = report.split("## one muscle, one passive spring")
    opt1 = next(line for line in table1.splitlines() if line.startswith("Optimal frequencies"))
    opt2 = next(line for line in table2.splitlines() if line.startswith("Optimal frequencies"))
    # Table 1's optima (omega < 1) lie where the muscle is realisable; Table 2's (omega ~ 1.7-3)
    # in the range shaded in its figure, for the ODE's optimum and the leading order's alike
    assert "realisable" not in opt1
    for k in ("delta_x", "zeta", "eta"):
        part = re.search(rf"(?:: |, ){k}: (.*?)(?=, (?:zeta|eta): |$)", opt2).group(1)
        assert part.count("not realisable") + part.count("edge of the realisable range") == 2, part
    assert "delta_x: ODE 3.0" in opt2 and "(muscle not realisable there), leading order 3.0" in opt2


def test_realisable_at_reads_the_sampled_orbits():
    from mjswim.outputs.report import realisable_at

    omega, ok = [0.5, 1.0, 2.0, 4.0], [True, True, False, False]
    assert realisable_at(omega, ok, 0.7) is True
    assert realisable_at(omega, ok, 3.0) is False
    assert realisable_at(omega, ok, 2.0) is False          # on a sample: its own flag
    assert realisable_at(omega, ok, 1.5) is None           # the boundary lies in between
    assert realisable_at(omega, ok, 8.0) is None           # outside the samples: unknown


def test_quick_crosscheck_writes_every_figure_and_table(quick_run):
    r, out = quick_run
    report = (out / "report.md").read_text()
    for variant in ("two-muscle", "muscle-spring"):
        for fig in ("loops", "relaxation", "time_series", "frequency"):
            png, data = out / f"{fig}_{variant}.png", out / f"{fig}_{variant}.csv"
            assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"
            assert len(data.read_text().splitlines()) > 10
            assert png.name in report and data.name in report
    assert "Error budget" in report and "Errata" in report
    assert "two-muscle" in r.stdout and "within the 0.001 thresholds" in r.stdout


@pytest.mark.parametrize("p", [table1(), table2()])
def test_work_from_samples_matches_the_orbit_quadrature(p):
    # The independent route used for MuJoCo's W: integration by parts on samples.
    f = table_forcing(p.variant)
    orb = periodic_orbit(p, f, 0.5, settings=OrbitSettings(samples=101))
    K = [p.K[i] if i in p.muscle_arms else None for i in range(2)]
    W = work_from_samples(orb.t, sigma_dot(f, 0.5, orb.t), orb.tau, orb.Lambda, K)
    assert W == pytest.approx(orb.work, rel=1e-8)


def test_safe_split_keeps_every_element_positive_or_says_why():
    from mjswim.models.orbit import UnrealisableMuscle, rest_length_split

    p = table1()
    orb = periodic_orbit(p, table_forcing("two-muscle"), 0.7)
    f = rest_length_split(orb.spec, orb)
    assert orb.realisable
    for i in (0, 1):
        s = (1 - f) * p.lambdas[i] + orb.tau[i] / p.K[i]      # series spring length
        assert s.min() > 0 and (orb.Lambda[i] - s).min() > 0  # and the CE's
    fast = p.at_frequency(3.0)   # soft series springs: the arm cannot hold their stretch
    orb_fast = periodic_orbit(fast, table_forcing("two-muscle"), 0.7)
    assert not orb_fast.realisable
    with pytest.raises(UnrealisableMuscle, match="not physically realisable"):
        rest_length_split(orb_fast.spec, orb_fast)


@pytest.mark.parametrize("p", [table1(), table2()])
def test_mujoco_work_agrees_with_the_reduced_model(p):
    f = table_forcing(p.variant)
    orb = periodic_orbit(p, f, 0.7)
    res = _simulate(p, f, 0.7, periods=2, levels=2, orbit=orb)
    # the tension error is ~1e-5 of max |tau| after extrapolation at these settings
    assert res.work == pytest.approx(orb.work, rel=1e-4)


@pytest.fixture(scope="module", params=["two-muscle", "muscle-spring"])
def relaxation(request):
    import dataclasses

    from mjswim.studies.crosscheck import Settings, relaxation_data

    p = table1() if request.param == "two-muscle" else table2()
    f = table_forcing(p.variant)
    orb = periodic_orbit(p, f, 0.7)
    settings = dataclasses.replace(Settings.make(quick=True), relax_periods=7)
    return p, f, orb, relaxation_data(p, f, 0.7, settings, orbit=orb)


def test_relaxation_from_rest_shrinks_at_the_leading_floquet_multiplier(relaxation):
    # Two routes to one number: the monodromy matrix of Newton's converged orbit, and the
    # reduced model integrated from rest.  Fitted over periods 4-7, where the next mode has
    # faded to (|mu2|/|mu1|)^3 < 1e-3 of the distance (Table 1; Table 2's mu2 ~ 1e-10).
    p, f, orb, rx = relaxation
    assert rx["floquet_multiplier"] == pytest.approx(np.max(np.abs(orb.floquet_multipliers)))
    assert rx["decay_per_period"] == pytest.approx(rx["floquet_multiplier"], rel=5e-3)
    d = rx["ode"]["distance_per_period"]
    assert len(d) == 7 and d[0] > 0.1 and np.all(np.diff(d) < 0)   # from rest (0.19 away) onto the loop
    assert np.allclose(rx["rest"], p.lambdas) and np.allclose(rx["ode"]["Lambda"][:, 0], p.lambdas)


def test_mujoco_from_rest_settles_where_mujoco_from_the_orbit_runs(relaxation):
    # At finite St and dt MuJoCo's own cycle is offset from the reduced model's loop; started from
    # rest it must reach the same offset as a run started on the orbit (its loop_error_raw,
    # same norm).  Transients left: 0.19 |mu1|^6 from rest, O(offset) |mu1|^5 from the orbit,
    # both below 1e-3 of the offset.
    from mjswim.agreement import agreement
    from mjswim.studies.crosscheck import SAMPLES

    p, f, orb, rx = relaxation
    on_orbit = _simulate(p, f, 0.7, periods=6, extrapolation="none", samples_per_period=SAMPLES, orbit=orb)
    raw = agreement(on_orbit).loop_error_raw
    assert rx["mujoco"]["distance_per_period"][-1] == pytest.approx(raw, rel=1e-3)
    assert raw > 100 * rx["ode"]["distance_per_period"][-1]


def _ellipses(eps_values, wide: bool):
    t = np.linspace(0, 2 * np.pi, 401)
    out = {}
    for e in eps_values:
        a, b = 0.3 * e, 0.05 * e
        L = np.array([0.5 + a * np.cos(t), 0.5 + b * np.sin(t)] if wide else
                     [0.5 + b * np.sin(t), 0.5 + a * np.cos(t)])
        out[e] = {"t": t, "ode": L, "leading_order": 1.02 * (L - 0.5) + 0.5, "realisable": True}
    return out


@pytest.mark.parametrize("wide", [True, False])
@pytest.mark.parametrize("eps_values", [(0.1, 0.3, 0.5, 0.7), (0.6, 0.65, 0.7, 0.75, 0.8)])
def test_loop_labels_and_legend_sit_off_the_loops(tmp_path, monkeypatch, wide, eps_values):
    # nested loops, long axis either way, and labels crowded by close eps values: the labels
    # must stand clear of every loop and of each other, each leader line ending on its loop's
    # far point
    import matplotlib.pyplot as plt

    from mjswim.outputs import plots
    from mjswim.studies.crosscheck import SwimmerComparison

    comp = SwimmerComparison("two-muscle", table1(), table_forcing("two-muscle"), 0.7)
    comp.loops = _ellipses(eps_values, wide)
    shown, save = [], plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, path: (shown.append(fig), save(fig, path))[1])
    assert plots.loops(comp, tmp_path / "loops.png") == []
    ax = shown[0].axes[0]
    labels = [t for t in ax.texts if t.get_text().startswith("$\\epsilon$")]
    assert len(labels) == len(eps_values)
    axis = 0 if wide else 1
    for t, (e, entry) in zip(labels, sorted(comp.loops.items())):
        far = entry["ode"][:, np.argmax(entry["ode"][axis])]
        assert np.allclose(t.xy, far) and f"={e:g}" in t.get_text()
    plt.close("all")


def test_crowded_finds_a_legend_on_a_curve_and_legend_finds_a_free_corner():
    import matplotlib.pyplot as plt

    from mjswim.outputs import plots

    fig, ax = plt.subplots()
    x = np.linspace(0, 1, 50)
    ax.plot(x, x, label="diagonal")          # passes through the lower-left and upper-right corners
    ax.legend(loc="upper right")
    assert plots.crowded(fig) == ["legend of axes 0 covers a curve"]
    bb = plots.legend(ax).get_window_extent()  # upper left is free of the diagonal
    assert bb.x1 < ax.bbox.x0 + ax.bbox.width / 2 and bb.y0 > ax.bbox.y0 + ax.bbox.height / 2
    assert plots.crowded(fig) == []
    ax.text(0.5, 0.5, "on the line")
    assert "text 'on the line' covers a curve" in plots.crowded(fig)
    plt.close(fig)


def test_legend_reads_an_undrawn_figure_as_it_will_be_drawn():
    # A line from the upper left to the lower right corner of its data: the legend must go to
    # the upper right.  Read before the pending autoscale, the axes would still show 0..1, the
    # line would lie outside them and the first corner (upper left, on the line) would do.
    import matplotlib.pyplot as plt

    from mjswim.outputs import plots

    fig, ax = plt.subplots()
    x = np.linspace(10.0, 20.0, 50)
    ax.plot(x, 30.0 - x, label="falling")
    bb = plots.legend(ax).get_window_extent()
    assert bb.x0 > ax.bbox.x0 + ax.bbox.width / 2 and bb.y0 > ax.bbox.y0 + ax.bbox.height / 2
    assert plots.crowded(fig) == []
    plt.close(fig)


def test_densified_lines_keep_every_vertex_and_leave_no_gap_wider_than_the_step():
    from mjswim.outputs.plots import _densify_many

    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 3.0], [10.0, 3.5]])
    segments = [np.array([[0.0, 5.0], [0.0, 12.0]]), np.array([[4.0, 4.0], [4.0, 4.0]])]
    single = np.array([[7.0, 7.0]])
    pts = _densify_many([line, *segments, single], step=2.0)
    for v in np.vstack([line, *segments, single]):
        assert np.any(np.all(pts == v, axis=1)), v
    on_line = pts[(pts[:, 1] == 0.0) & (pts[:, 0] <= 10.0)]
    assert np.max(np.diff(np.sort(on_line[:, 0]))) <= 2.0
    up = np.sort(pts[(pts[:, 0] == 0.0) & (pts[:, 1] >= 5.0), 1])
    assert up[0] == 5.0 and up[-1] == 12.0 and np.max(np.diff(up)) <= 2.0
    # the points of a line, no more: 5 on the first segment, 2 on the second, 1 on the third
    assert len(pts) == (5 + 2 + 1 + 1) + (4 + 1) + (1 + 1) + 1


def _loops_comparison():
    from mjswim.studies.crosscheck import SwimmerComparison

    comp = SwimmerComparison("two-muscle", table1(), table_forcing("two-muscle"), 0.7)
    comp.loops = _ellipses((0.1, 0.3, 0.5), True)
    return comp


def test_a_figure_drawn_by_a_worker_is_the_figure_drawn_here(monkeypatch):
    from mjswim.outputs import plots, report

    comp = _loops_comparison()
    here = report.draw(comp, "loops")
    assert here[0][:8] == b"\x89PNG\r\n\x1a\n" and here[1] == []
    with report.FigureDrawer(workers=2) as drawer:
        drawer.submit(comp, "loops")
        # the figure must come from the worker: drawing it here would now fail
        monkeypatch.setattr(plots, "loops", lambda comp, path: pytest.fail("drawn here"))
        assert drawer.get(comp, "loops") == here


def test_a_figure_whose_worker_died_or_never_was_is_drawn_here():
    import os

    from mjswim.outputs import report

    comp = _loops_comparison()
    here = report.draw(comp, "loops")
    with report.FigureDrawer(workers=2) as drawer:
        drawer._pool.submit(os._exit, 1)          # a worker dies: the pool is broken
        drawer.submit(comp, "loops")
        assert drawer.get(comp, "loops") == here
    with report.FigureDrawer(workers=1) as drawer:   # no worker at all
        drawer.submit(comp, "loops")
        assert drawer.get(comp, "loops") == here


def test_each_figure_is_handed_over_once_its_data_are_complete(monkeypatch):
    from mjswim.outputs.report import FIGURES
    from mjswim.studies import crosscheck as cc

    p, f = table1(), table_forcing("two-muscle")
    first = cc.SwimmerComparison("two-muscle", p, f, 0.7)
    monkeypatch.setattr(cc, "routes_and_budget", lambda *a, **k: (first, "orbit", "run"))
    stages = {"frequency_data": "frequency", "time_series_data": "time_series",
              "relaxation_data": "relaxation", "loop_data": "loops"}
    for stage, figure in stages.items():
        monkeypatch.setattr(cc, stage, lambda *a, _figure=figure, **k: {"data of": _figure})
    seen = []

    def ready(comp, figure):
        assert comp is first and getattr(comp, figure) == {"data of": figure}
        seen.append(figure)

    assert cc.compare_swimmer(p, f, 0.7, cc.Settings.make(True), figure_ready=ready) is first
    assert sorted(seen) == sorted(FIGURES)


def test_crowded_finds_a_legend_below_its_axes_on_their_labels():
    import matplotlib.pyplot as plt

    from mjswim.outputs import plots

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0], label="falling")
    ax.set_xlabel("a label the legend must not cover")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.02))      # on the tick labels
    assert "legend of axes 0 overlaps its own axes 0" in plots.crowded(fig)
    ax.legend(loc="upper right")                                     # inside, off the line
    assert plots.crowded(fig) == []
    plt.close(fig)


def test_a_legend_in_a_constrained_figure_is_placed_on_its_layout(monkeypatch):
    # The chain's cost (compare/report/bench_beads.json): its layout engine runs at each draw,
    # and read before it, the upper left corner would seem to cover the curves and the legend
    # would go below the axes, onto their label.
    import json

    import matplotlib.pyplot as plt

    from mjswim.outputs import plots

    bench = json.loads((Path(__file__).parents[1] / "compare" / "report" / "bench_beads.json").read_text())
    shown, save = [], plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, path: (shown.append(fig), save(fig, path))[1])
    assert plots.chain_cost(bench, io.BytesIO()) == []
    ax = shown[0].axes[0]
    assert plots._inside(ax.get_legend().get_window_extent(), ax.bbox)
    plt.close("all")

"""The MuJoCo route at scale: the implicit share of the drag sized from the mobility's blocks as
from its definition (the inverse's spectrum), and compare/bench_beads.py's quick path (its JSON
keys, the ode and MuJoCo columns, the agreement of the two routes on a chain)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim import hydro
from mjswim.engine import builder
from mjswim.errors import HydroError

ROOT = Path(__file__).resolve().parents[1]


def _by_definition(radii, mobility, positions) -> float:
    """The largest eigenvalue of B^-1/2 R B^-1/2 over the configurations, R = M^-1 inverted."""
    s = 1.0 / np.sqrt(np.repeat(6.0 * math.pi * np.asarray(radii, float), 3))
    return max(float(np.linalg.eigvalsh(s[:, None] * hydro.resistance_3n(x, radii, 1.0, mobility)
                                        * s[None, :])[-1]) for x in positions)


def _line(n, radius, spacing, samples, axis=0, seed=0):
    """Configurations of n spheres on a line parallel to ``axis``, moved along it at random."""
    rng = np.random.default_rng(seed)
    x = np.zeros((samples, n, 3))
    x[:, :, axis] = spacing * np.arange(n) + 0.1 * spacing * rng.uniform(-1, 1, (samples, n))
    x[:, :, (axis + 1) % 3] = 0.3       # off the origin: only the spread across the line counts
    return np.broadcast_to(np.asarray(radius, float), (n,)), x


def _cloud(n, samples, seed=0):
    rng = np.random.default_rng(seed)
    base = 0.35 * np.array([[i % 3, (i // 3) % 3, i // 9] for i in range(n)], float)
    return np.full(n, 0.1), base + 0.02 * rng.normal(size=(samples, n, 3))


CASES = [("line x, oseen", "oseen", *_line(7, 0.15, 0.4, 9)),
         ("line z, rpy, unequal radii", "rpy", *_line(6, [0.1, 0.2, 0.1, 0.15, 0.2, 0.1], 0.5, 9, axis=2)),
         ("line y, stokes", "stokes", *_line(5, 0.1, 0.5, 3, axis=1)),
         ("3D cloud, rpy", "rpy", *_cloud(12, 5)),
         ("3D cloud, oseen", "oseen", *_cloud(12, 5))]


@pytest.mark.parametrize("name, mobility, radii, positions", CASES, ids=[c[0] for c in CASES])
def test_the_implicit_drag_is_the_inverse_mobilitys_largest_eigenvalue(name, mobility, radii, positions):
    """The blocks of M (on a line) and M's smallest eigenvalue stand for the spectrum of its
    inverse: the same numbers to rounding (the matrices' condition numbers are below 10, so
    1e-12 leaves three orders of room over what was measured, ~1e-15)."""
    margin = 1e-6                       # far below any eigenvalue: kappa is never clamped at 1
    kappa = builder.implicit_drag_factor(radii, mobility, positions, margin=margin)
    assert kappa * margin == pytest.approx(_by_definition(radii, mobility, positions), rel=1e-12)


def test_close_spheres_on_a_line_need_more_than_the_drag():
    """Radii a third of the spacing: R reaches 3 times the drag, kappa (margin 1.5) about 2."""
    radii, x = _line(8, 0.16, 0.45, 4)
    kappa = builder.implicit_drag_factor(radii, "rpy", x)
    assert kappa > 1.9 and kappa == pytest.approx(_by_definition(radii, "rpy", x) / 1.5, rel=1e-12)


def test_one_configuration_off_the_line_takes_the_whole_mobility():
    radii, x = _line(6, 0.15, 0.4, 4)
    x = x.copy()
    x[2, 3, 1] += 0.05                  # one sphere of one sample leaves the line
    kappa = builder.implicit_drag_factor(radii, "oseen", x, margin=1e-6)
    assert kappa * 1e-6 == pytest.approx(_by_definition(radii, "oseen", x), rel=1e-12)


@pytest.mark.parametrize("axis", [0, None])
def test_an_overlap_in_any_configuration_is_named_in_one_line(axis):
    radii, x = _line(5, 0.1, 0.4, 3) if axis == 0 else _cloud(5, 3)
    x = x.copy()
    x[1, 2] = x[1, 3] + 0.05            # spheres 2 and 3 of the second sample overlap
    with pytest.raises(HydroError, match=r"^spheres 2 and 3 overlap[^\n]*$"):
        builder.implicit_drag_factor(radii, "rpy", x)


def test_bench_beads_quick_gives_both_routes_and_their_agreement():
    """The benchmark's quick path as a script (JSON on its last line): per N the ode orbit's
    time and Newton iterations, MuJoCo's cost per step over bare mj_step, each route's cost
    exponent, and MuJoCo's delta_x on the ode orbit's to its goal (1e-4 relative: measured
    3e-6 at N = 10 over 4 periods, the servo's finite stiffness)."""
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "bench_beads.py"), "--quick", "--json"],
                       capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["quick"] is True and set(out["routes"]) == {"ode", "mujoco"}
    ode, mj = out["routes"]["ode"], out["routes"]["mujoco"]
    assert ode["sizes"] == mj["sizes"] == [3, 10]
    for N in ("3", "10"):
        row = ode["rows"][N]
        assert row["seconds"] > 0 and row["cpu_seconds"] > 0 and row["newton_iterations"] >= 1
        m = mj["rows"][N]
        assert m["layout"] == "line" and m["force_path"] == "plugin"
        assert m["seconds_per_step"] > 0 and m["bare_seconds_per_step"] > 0
        assert m["over_bare"] == pytest.approx(m["seconds_per_step"] / m["bare_seconds_per_step"])
        assert math.isfinite(m["plugins_ms_per_step"])
    for study in (ode, mj):
        assert study["exponent"] is None             # fitted from N >= 20 only
        assert math.isfinite(study["exponent_all"])
    ag = out["agreement"]
    assert ag["N"] == 10 and ag["goal"] == 1e-4
    assert math.isfinite(ag["relative_error"]) and abs(ag["relative_error"]) < ag["goal"]
    assert ag["passed"] is True
    signed = (ag["delta_x"] - ag["reference_delta_x"]) / abs(ag["reference_delta_x"])
    assert ag["relative_error"] == pytest.approx(signed, rel=1e-6)


def _bench(exponent_ode=1.5, exponent_mj=2.0):
    """A bench_beads JSON of costs that grow exactly as N^p from N = 20 on."""
    sizes = [3, 10, 20, 60, 200]
    ode = {str(n): {"seconds": 2e-2 * n ** exponent_ode, "cpu_seconds": 1e-2 * n ** exponent_ode,
                    "newton_iterations": 4, "gmres_iterations": 0 if n < 20 else 23,
                    "unknowns": 33 * n} for n in sizes}
    mj = {str(n): {"seconds_per_step": 1e-7 * n ** exponent_mj, "over_bare": 1.01,
                   "plugins_ms_per_step": 1e-5 * n ** exponent_mj,
                   "simulate_seconds": 1.4e-2 * n ** exponent_mj} for n in sizes}
    return {"fit_from": 20, "routes": {
        "ode": {"sizes": sizes, "rows": ode, "exponent": exponent_ode, "exponent_all": exponent_ode},
        "mujoco": {"sizes": sizes, "rows": mj, "exponent": exponent_mj, "exponent_all": exponent_mj}},
        "agreement": {"N": 20, "periods": 20, "delta_x": -1.4055044e-3, "reference_delta_x": -1.4055074e-3,
                      "relative_error": 2.1e-6, "goal": 1e-4, "error_estimate": 1.9e-9}}


def test_the_reports_chain_section_quotes_the_bench():
    from mjswim.outputs.report import chain_cost_lines

    text = "\n".join(chain_cost_lines(_bench(), "report/chain_cost.png"))
    assert text.startswith("## The bead chain at scale") and "(report/chain_cost.png)" in text
    assert "N^1.50 over N >= 20" in text and "N^2.00 over N >= 20" in text
    assert "relative difference 2.1e-06 (goal 0.0001" in text
    assert text.count("\n| 200 | ") == 1


def test_the_chain_cost_figure_is_drawn_without_layout_problems(tmp_path):
    from mjswim.outputs import plots

    assert plots.chain_cost(_bench(), tmp_path / "chain_cost.png") == []
    assert (tmp_path / "chain_cost.png").stat().st_size > 5000

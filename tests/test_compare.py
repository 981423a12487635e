"""The compare/ studies run (short versions): every figure script writes its PNG and CSV."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("script", ["fig_loops.py", "fig_relaxation.py", "fig_time_series.py"])
def test_figure_script_writes_png_and_csv(script, tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "compare" / script), "--quick", "--variant",
                        "muscle-spring", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    figure = script[len("fig_"):-len(".py")]
    png, data = tmp_path / f"{figure}_muscle-spring.png", tmp_path / f"{figure}_muscle-spring.csv"
    assert png.read_bytes()[:4] == b"\x89PNG" and len(data.read_text().splitlines()) > 10
    assert "layout:" not in r.stderr, r.stderr   # mjswim.outputs.plots found no label or legend on a curve


def test_orbit_benchmark_meets_its_goal():
    # One timed solve per omega (--repeats 1): the goals checked here are counts and digits,
    # which do not depend on repeats; the timing figures are the benchmark's to print.
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "bench_orbit.py"), "--repeats", "1",
                        "--json"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    ratio = float(r.stdout.split("ratio omega=100 / omega=1:")[1].split()[0])
    assert ratio <= 2.0   # Jacobian-evaluation counts: deterministic, not a timing
    out = json.loads(r.stdout.strip().splitlines()[-1])
    # the collocation's own convergence (default against twice the harmonics) and its agreement
    # with shooting where shooting is accurate: the benchmark's goal of 1e-8 relative
    assert out["accuracy"]["convergence_max"] < 1e-8 and out["accuracy"]["shooting_max"] < 1e-8

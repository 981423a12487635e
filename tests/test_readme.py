"""Every number the README and the documentation's getting-started page quote comes from the
code, and the README says what a newcomer needs first.

The README keeps what it is, its two commands (install and run the main job; install and run
the tests), the picture, the versions tested and how to build the documentation; the rest moved
to the site (docs/getting-started.md and the pages beside it), whose Python examples run as
doctests (tests/test_docs.py).  compare/make_docs.py runs the quoted commands and records what
they reported in docs/numbers.json; here each quoted number is read out of the page that quotes
it and compared with that record, and the frame's net displacement also with a MuJoCo run of
the test's own (the same stepping as the render, without rendering).  After a change that moves
a number, rerun ``python compare/make_report.py`` and ``python compare/make_docs.py`` and copy
the phrases it prints into the README and docs/getting-started.md.
"""

import hashlib
import importlib.util
import json
import math
import re
import shlex
from fractions import Fraction
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
GETTING_STARTED = (ROOT / "docs" / "getting-started.md").read_text()
NUMBERS = json.loads((ROOT / "docs" / "numbers.json").read_text())


def _make_docs():
    spec = importlib.util.spec_from_file_location("make_docs", ROOT / "compare" / "make_docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)   # main() only runs as a script
    return module


DOCS = _make_docs()


def quoted(pattern: str, text: str = README, where: str = "README"):
    """The one match of ``pattern`` in ``text`` (its groups)."""
    hits = re.findall(pattern, text)
    assert len(hits) == 1, f"{where}: expected one match of {pattern!r}, found {hits}"
    return hits[0]


def in_docs(pattern: str):
    """The one match of ``pattern`` on the getting-started page."""
    return quoted(pattern, GETTING_STARTED, "docs/getting-started.md")


def test_the_record_is_of_the_commands_the_readme_quotes():
    for key, command in DOCS.COMMANDS.items():
        assert NUMBERS[key]["command"] == command, "docs/numbers.json is stale: rerun compare/make_docs.py"
    assert DOCS.COMMANDS["frame"] in GETTING_STARTED and DOCS.COMMANDS["video"] in GETTING_STARTED
    full = json.loads((ROOT / "compare" / "report" / "run.json").read_text())
    assert NUMBERS["full_crosscheck"] == full   # the full run's time as make_report recorded it


def test_frame_picture_is_the_recorded_render():
    png = (ROOT / "docs" / "frame.png").read_bytes()
    assert hashlib.sha256(png).hexdigest() == NUMBERS["frame"]["sha256"]
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")  # IHDR
    assert (width, height) == (NUMBERS["frame"]["width"], NUMBERS["frame"]["height"])
    periods = quoted(r"!\[Table 1 swimmer after ([\d.]+) periods\]\(docs/frame\.png\)")
    assert float(periods) == NUMBERS["frame"]["periods"]
    assert f"--periods {periods} " in DOCS.COMMANDS["frame"]


def test_frame_net_displacement_is_what_the_code_computes():
    from mjswim.cli import build_parser
    from mjswim.cli.common import case_from_args
    from mjswim.simulate import simulate

    stated = in_docs(r"net x = ([+-]\d+\.\d{4}) body lengths")
    assert stated == DOCS.net_x(NUMBERS["frame"]["delta_x_total"])
    # The render's MuJoCo run stepped by simulate: same model choices, start and time step, so
    # the centroid at the frame's time is the same to round-off (0.1034 needs 5e-5).
    args = build_parser().parse_args(shlex.split(DOCS.COMMANDS["frame"])[1:])
    case = case_from_args(args)
    periods = Fraction(args.periods).limit_denominator(1000)   # 20.25 = 81/4: sample every 1/4 period
    r = simulate(case.spec, case.eps, periods=math.ceil(periods), extrapolation="none",
                 samples_per_period=periods.denominator, stokes_number=args.stokes_number,
                 timestep=args.dt, ce_fraction=args.ce_fraction, orbit=case.reference_orbit(),
                 start="rest" if args.from_rest else "orbit")
    assert r.t[periods.numerator] == pytest.approx(float(periods) * 2 * math.pi, rel=1e-12)
    moved = r.xi[periods.numerator] - r.xi[0]
    assert DOCS.net_x(moved) == stated
    assert moved == pytest.approx(NUMBERS["frame"]["delta_x_total"], abs=1e-9)


def test_video_length_is_the_recorded_one():
    seconds = in_docs(r"--out swim\.mp4\s+# ([\d.]+) s time-lapse")
    assert seconds == f"{NUMBERS['video']['seconds']:.1f}"
    assert NUMBERS["video"]["seconds"] == pytest.approx(NUMBERS["video"]["frames"] / NUMBERS["video"]["fps"])


def test_run_times_are_the_recorded_ones():
    # The README quotes crosscheck.RUN_TIME (tests/test_cli.py), which must be the measured
    # run times as the scripts recorded them, rounded the README's way.
    from mjswim.studies.crosscheck import RUN_TIME

    python, main_job, cores = quoted(r"main job \(Python >= ([\d.]+); (about \d+ (?:s|min)) on (\w+ cores?)\)")
    full = NUMBERS["full_crosscheck"]
    assert main_job == DOCS.about(full["wall_s"]) == RUN_TIME["full"]
    assert cores == DOCS.cores(full["cpus"])
    assert in_docs(r"at eps = [\d.]+, (about \d+ (?:s|min)) on \w+ cores?") == main_job
    quick = in_docs(r"\(`--quick`: (about \d+ (?:s|min))\)")
    assert quick == DOCS.about(NUMBERS["crosscheck_quick"]["wall_s"]) == RUN_TIME["quick"]
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert f'requires-python = ">={python}"' in pyproject


def test_quoted_eps_and_thresholds_are_the_codes():
    from mjswim.params import TABLE_EPS

    eps = in_docs(r"on Table 1 and Table 2 at eps = (\d+(?:\.\d+)?)")
    threshold = in_docs(r"disagree beyond (\d(?:\.\d+)?e-?\d+)")
    assert float(eps) == TABLE_EPS
    results = json.loads((ROOT / "compare" / "report" / "results.json").read_text())
    for swimmer in results["swimmers"]:
        assert swimmer["agreement"]["threshold"] == float(threshold)


def test_about_rounds_run_times_as_the_readme_states_them():
    assert DOCS.about(17.8) == "about 20 s" and DOCS.about(4) == "about 10 s"
    assert DOCS.about(89) == "about 90 s" and DOCS.about(200) == "about 3 min"
    assert DOCS.cores(2) == "two cores" and DOCS.cores(1) == "one core"


def test_the_readme_has_its_two_commands_near_the_top_and_no_more():
    # A newcomer's two commands, in the form that works on a fresh machine, before the picture.
    install_run = ("python3 -m venv .venv && .venv/bin/pip install -e . && "
                   ".venv/bin/mjswim crosscheck")
    install_test = ("python3 -m venv .venv && .venv/bin/pip install -e '.[test]' && "
                    ".venv/bin/python -m pytest")
    picture = README.index("](docs/frame.png)")
    assert README.index(install_run) < picture and README.index(install_test) < picture
    assert install_run in GETTING_STARTED and install_test in GETTING_STARTED
    # The Python example moved to the API page, where it runs as a doctest (tests/test_docs.py).
    assert "```python" not in README
    api = (ROOT / "docs" / "api" / "index.rst").read_text()
    for call in ('periodic_orbit(table1(), table_forcing("two-muscle"), eps=0.7)',
                 "simulate(spec, 0.7, periods=20, orbit=orbit)", "leading_order(table1()"):
        assert call in api


def test_the_readme_says_how_to_build_the_docs_as_the_docs_do():
    command = "python -m sphinx -W --keep-going -b html docs docs/_build/html"
    assert command in README and command in GETTING_STARTED
    assert command in (ROOT / "docs" / "conf.py").read_text()
    assert "docs/_build/" in (ROOT / ".gitignore").read_text()


def test_the_versions_tested_include_the_full_runs():
    # The committed full run (compare/report/report.md) is one of the tested combinations.
    stated = quoted(r"Tested with (Python [\d.]+, mujoco [\d.]+ and [\d.]+, numpy [\d.]+, "
                    r"scipy [\d.]+, matplotlib [\d.]+)\.")
    run = quoted(r"Versions: mjswim [\d.]+, mujoco ([\d.]+), numpy ([\d.]+), scipy ([\d.]+), "
                 r"python (\d+\.\d+)", (ROOT / "compare" / "report" / "report.md").read_text(),
                 "compare/report/report.md")
    mujoco, numpy, scipy, python = run
    assert f"Python {python}," in stated and f"numpy {numpy}," in stated
    assert f"scipy {scipy}," in stated
    assert mujoco in re.search(r"mujoco ([\d.]+) and ([\d.]+)", stated).groups()


def test_the_python_force_paths_slowdown_is_the_one_the_warning_quotes():
    # the fallback's warning and the getting-started page quote one measured figure
    # (mjswim.engine.plugin.PYTHON_SLOWDOWN, from compare/bench_mujoco.py)
    from mjswim.engine import plugin
    assert f"(about {plugin.PYTHON_SLOWDOWN:g}x slower;" in " ".join(GETTING_STARTED.split())
    # and the figure is the benchmark's, as recorded (compare/report/bench_mujoco.json)
    bench = json.loads((ROOT / "compare" / "report" / "bench_mujoco.json").read_text())
    assert plugin.PYTHON_SLOWDOWN == 10 * round(bench["python_slowdown"] / 10)

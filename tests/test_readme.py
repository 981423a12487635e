"""Every number the README quotes comes from the code.

compare/make_docs.py runs the README's own commands and records what they reported in
docs/numbers.json; here each quoted number is read out of the README and compared with that
record, and the frame's net displacement also with a MuJoCo run of the test's own (the same
stepping as the render, without rendering).  After a change that moves a number, rerun
``python compare/make_report.py`` and ``python compare/make_docs.py`` and copy the phrases it
prints into the README.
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
NUMBERS = json.loads((ROOT / "docs" / "numbers.json").read_text())


def _make_docs():
    spec = importlib.util.spec_from_file_location("make_docs", ROOT / "compare" / "make_docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)   # main() only runs as a script
    return module


DOCS = _make_docs()


def quoted(pattern: str):
    """The one match of ``pattern`` in the README (its groups)."""
    hits = re.findall(pattern, README)
    assert len(hits) == 1, f"README: expected one match of {pattern!r}, found {hits}"
    return hits[0]


def test_the_record_is_of_the_commands_the_readme_quotes():
    for key, command in DOCS.COMMANDS.items():
        assert NUMBERS[key]["command"] == command, "docs/numbers.json is stale: rerun compare/make_docs.py"
    assert DOCS.COMMANDS["frame"] in README and DOCS.COMMANDS["video"] in README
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

    stated = quoted(r"net x = ([+-]\d+\.\d{4}) body lengths")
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
    seconds = quoted(r"--out swim\.mp4\s+# ([\d.]+) s time-lapse")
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
    quick = quoted(r"\(`--quick`: (about \d+ (?:s|min))\)")
    assert quick == DOCS.about(NUMBERS["crosscheck_quick"]["wall_s"]) == RUN_TIME["quick"]
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert f'requires-python = ">={python}"' in pyproject


def test_quoted_eps_and_thresholds_are_the_codes():
    from mjswim.params import TABLE_EPS

    eps = quoted(r"on Table 1 and Table 2 at eps = (\d+(?:\.\d+)?)")
    threshold = quoted(r"disagree beyond (\d(?:\.\d+)?e-?\d+)")
    assert float(eps) == TABLE_EPS
    results = json.loads((ROOT / "compare" / "report" / "results.json").read_text())
    for swimmer in results["swimmers"]:
        assert set(swimmer["agreement"]["thresholds"].values()) == {float(threshold)}


def test_about_rounds_run_times_as_the_readme_states_them():
    assert DOCS.about(17.8) == "about 20 s" and DOCS.about(4) == "about 10 s"
    assert DOCS.about(89) == "about 90 s" and DOCS.about(200) == "about 3 min"
    assert DOCS.cores(2) == "two cores" and DOCS.cores(1) == "one core"


def test_the_python_example_runs_and_says_what_it_claims():
    # The README's Python block, run as written; its comment claims MuJoCo's centroid
    # displacement is the orbit's exact mean to about 1e-7 (the report's +2.7e-07).
    blocks = re.findall(r"```python\n(.*?)```", README, re.S)
    assert len(blocks) == 1
    scope: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)
    orbit, r = scope["orbit"], scope["r"]
    assert r.force_path in ("plugin", "python")
    assert abs(r.delta_x / orbit.delta_x - 1) < 1e-6

"""The documentation site builds, offline, with warnings as errors, and its doctests pass.

The build fails on any warning: a broken cross-reference (nitpicky), a docstring that does not
read as reStructuredText, a command without its page, a study of the gallery that fails, and a
tutorial cell that raises (MyST-NB's nb_execution_raise_on_error).  It needs the docs extra
(``pip install -e '.[docs]'``, part of the test extra that .ci/run installs); without it the test is skipped, saying so.
"""

import argparse
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MISSING = [m for m in ("sphinx", "myst_nb", "sphinxarg", "furo", "ipykernel")
           if importlib.util.find_spec(m) is None]
pytestmark = pytest.mark.skipif(bool(MISSING), reason="the docs extra is not installed "
                                f"(missing {', '.join(MISSING)}): pip install -e '.[docs]'")


def sphinx(builder: str, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                           "-b", builder, str(ROOT / "docs"), str(out / builder),
                           "-d", str(out / f"doctrees-{builder}")],
                          cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})


def test_the_site_builds_without_a_warning(tmp_path):
    r = sphinx("html", tmp_path)
    assert r.returncode == 0, f"sphinx html failed:\n{r.stdout[-4000:]}\n{r.stderr[-8000:]}"
    html = tmp_path / "html"
    commands = ("crosscheck", "theory", "ode", "optimize", "simulate", "render", "sweep",
                "sweep-plot", "trajectory", "view")
    from mjswim.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name in commands:   # every command has its page, made from its parser: each option on it
        page = (html / "cli" / f"{name}.html").read_text()
        options = [o for a in sub.choices[name]._actions if not isinstance(a, argparse._HelpAction)
                   for o in a.option_strings if o.startswith("--")]
        assert options and all(o in page for o in options), (name, [o for o in options if o not in page])
    assert "--eps-max" not in (html / "cli" / "crosscheck.html").read_text()
    gallery = (html / "gallery.html").read_text()
    assert gallery.count("<img") >= 6
    tutorial = (html / "tutorials" / "paper-swimmer.html").read_text()
    assert "integration residual" in tutorial and "<img" in tutorial
    formats = (html / "swimmer-files.html").read_text()
    from mjswim.swimmer_keys import FILE_KEYS
    from mjswim.swimmers import example_names

    for keys in FILE_KEYS.values():
        for key in keys:
            assert f"<code class=\"docutils literal notranslate\"><span class=\"pre\">{key.name}</span>" in formats
    for name in example_names():
        assert f"{name}.png" in formats


def test_the_doctests_pass(tmp_path):
    r = sphinx("doctest", tmp_path)
    assert r.returncode == 0, f"sphinx doctest failed:\n{r.stdout[-6000:]}\n{r.stderr[-4000:]}"
    summary = (tmp_path / "doctest" / "output.txt").read_text()
    assert "0 failures in tests" in summary and " 0 tests" not in summary

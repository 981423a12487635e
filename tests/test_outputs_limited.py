"""Every output kind under a file-size limit (``ulimit -f``, RLIMIT_FSIZE in the child only):
the command fails with one line, exit status 2, and the previous file (or folder) is kept whole.

The limit, 512 bytes, is below every output these commands write (a sweep's CSV header alone is
longer) and above nothing the interpreter needs to write to start: the plugin library is built
first, so no command compiles under the limit.  Video files have their own test
(tests/test_video_files.py)."""

import os
import resource
import subprocess
from pathlib import Path

import pytest

from conftest import SCRIPT

LIMIT = 512
PREVIOUS = b"previous contents " * 64          # 1152 bytes: more than the limit, kept whole
MJSWIM = [SCRIPT]


@pytest.fixture(scope="module", autouse=True)
def _built():
    from mjswim.engine import plugin
    try:
        plugin.build()
    except Exception:
        pass          # no compiler: the commands take the Python force path, which writes nothing


def _limited():
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def _run(args):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(MJSWIM + args, capture_output=True, text=True, timeout=600,
                          preexec_fn=_limited, env=env)


def _check(r, kept: Path, previous: bytes = PREVIOUS):
    assert r.returncode == 2, r.stdout + r.stderr
    # one line says what failed (a long command's progress lines come before it)
    errors = [ln for ln in r.stderr.splitlines() if "error" in ln.lower()]
    assert len(errors) == 1 and r.stderr.strip().splitlines()[-1] == errors[0], r.stderr
    assert "File too large" in r.stderr or "file size limit" in r.stderr, r.stderr
    assert kept.read_bytes() == previous
    assert not [p.name for p in kept.parent.iterdir() if ".tmp" in p.name]


def test_a_sweep_csv(tmp_path):
    # The file the command rewrites: a sweep of one point, which the limited run extends.
    out = tmp_path / "s.csv"
    r = subprocess.run(MJSWIM + ["sweep", "--route", "theory", "--param", "eps=0.1", "--workers",
                                 "1", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    previous = out.read_bytes()
    assert len(previous) > LIMIT
    _check(_run(["sweep", "--route", "theory", "--param", "eps=0.1:0.7:3", "--workers", "1",
                 "--out", str(out)]), out, previous)
    # ... and a new file: none is left (not even a header cut at the limit).
    new = tmp_path / "new.csv"
    _check(_run(["sweep", "--route", "theory", "--param", "eps=0.1:0.7:3", "--workers", "1",
                 "--out", str(new)]), out, previous)
    assert not new.exists()


def test_a_sweep_plot(tmp_path):
    csv = tmp_path / "s.csv"
    r = subprocess.run(MJSWIM + ["sweep", "--route", "theory", "--param", "eps=0.1:0.7:3",
                                 "--workers", "1", "--out", str(csv)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "f.png"
    out.write_bytes(PREVIOUS)
    _check(_run(["sweep-plot", str(csv), "--x", "eps", "--out", str(out)]), out)


def test_a_simulate_npz(tmp_path):
    out = tmp_path / "run.npz"
    out.write_bytes(PREVIOUS)
    _check(_run(["simulate", "--eps", "0.7", "--periods", "1", "--dt", "0.05", "--levels", "2",
                 "--out", str(out)]), out)


def test_a_saved_model(tmp_path):
    out = tmp_path / "m.xml"
    out.write_bytes(PREVIOUS)
    _check(_run(["view", "--eps", "0.7", "--save-xml", str(out)]), out)


def test_a_crosscheck_report_keeps_the_previous_report(tmp_path):
    folder = tmp_path / "cc"
    folder.mkdir()
    kept = folder / "results.json"
    kept.write_bytes(PREVIOUS)
    _check(_run(["crosscheck", "--quick", "--variant", "muscle-spring", "--out", str(folder)]),
           kept)
    assert sorted(p.name for p in folder.iterdir()) == ["results.json"]

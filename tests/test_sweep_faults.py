"""Sweeps under faults: a second writer, a Dask scheduler that is lost, malformed or silent,
a sweep killed with SIGKILL, and a meta line that says what is swept and what is fixed."""

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mjswim.studies.sweep import (FileBusy, SchedulerError, Sweep, executors, parse_axis,
                                  read_sweep, run_sweep, store)

from conftest import SCRIPT, cli, data_lines


def one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    return lines[0]


# -- one writer at a time ----------------------------------------------------------------------

def test_a_second_sweep_onto_a_file_being_written_is_refused(tmp_path):
    out = tmp_path / "s.csv"
    sweep = Sweep("theory", "two-muscle")
    run_sweep(sweep, [parse_axis("eps=0.1,0.2")], out, workers=1)
    before = out.read_bytes()
    with store.locked(out):                        # another sweep is writing it
        with pytest.raises(FileBusy, match=r"being written by another mjswim sweep \(pid \d+"):
            run_sweep(sweep, [parse_axis("eps=0.3,0.4")], out, workers=1)
        r = cli("sweep", "--route", "theory", "--param", "eps=0.3,0.4", "--out", str(out))
        assert r.returncode == 2
        assert "is being written by another mjswim sweep" in one_line(r.stderr)
    assert out.read_bytes() == before
    # Once it is done, the same command adds its grid's points; the lock file is gone.
    assert run_sweep(sweep, [parse_axis("eps=0.3,0.4")], out, workers=1).computed == 2
    assert sorted(r["eps"] for r in read_sweep(out).rows) == ["0.1", "0.2", "0.3", "0.4"]
    assert [p.name for p in tmp_path.iterdir()] == ["s.csv"]


def test_two_sweeps_racing_onto_one_file_keep_both_grids_or_refuse_one(tmp_path):
    """Started together with different grids: each either has all its rows in the file, or was
    refused with the line saying why (before, both said '400 computed' and one grid was lost)."""
    out = tmp_path / "s.csv"
    grids = ["eps=0.1:0.7:400", "eps=0.8:1.4:400"]
    procs = [subprocess.Popen([SCRIPT, "sweep", "--route", "theory", "--param", g, "--workers", "1",
                               "--quiet", "--out", str(out)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for g in grids]
    results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    eps = {r["eps"] for r in read_sweep(out).rows}
    assert any(code == 0 for code, _ in results)
    for (code, err), grid in zip(results, grids):
        if code == 0:
            mine = {f"{float(v):.12g}" for v in parse_axis(grid).grid()}
            assert mine <= {f"{float(v):.12g}" for v in eps}
        else:
            assert code == 2 and "is being written by another mjswim sweep" in one_line(err)


# -- Dask ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("address, message", [
    ("nonsense", "--scheduler nonsense: expected tcp://HOST:PORT"),
    ("http://127.0.0.1:8787", "an http address is a web page (the Dask dashboard's)"),
    ("udp://127.0.0.1:8786", "unknown scheme 'udp'"),
])
def test_a_malformed_scheduler_address_is_one_line_at_once(tmp_path, monkeypatch, address, message):
    r = cli("sweep", "--route", "theory", "--param", "eps=0.1,0.2", "--scheduler", address,
            "--out", str(tmp_path / "s.csv"))
    assert r.returncode == 2 and message in one_line(r.stderr)
    assert list(tmp_path.iterdir()) == []
    # Refused from the address alone: no connection is tried.
    monkeypatch.setattr(executors, "Dask", lambda *a, **k: pytest.fail("a connection was tried"))
    with pytest.raises(SchedulerError, match=re.escape(message)):
        run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0.1,0.2")], tmp_path / "s.csv",
                  scheduler=address)
    assert list(tmp_path.iterdir()) == []


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_that_does_not_answer_leaves_no_file(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "s.csv"
    address = f"tcp://127.0.0.1:{_free_port()}"
    args = ["sweep", "--route", "theory", "--scheduler", address, "--out", str(out)]
    r = cli(*args, "--param", "eps=0.1,0.2")
    assert r.returncode == 2
    assert f"no Dask scheduler answers at {address} within 5 s" in one_line(r.stderr)
    assert list(tmp_path.iterdir()) == []                 # not even a header
    # A file being resumed stays as it was.
    run_sweep(Sweep("theory", "two-muscle"), [parse_axis("eps=0.1,0.2")], out, workers=1)
    before = out.read_bytes()
    r = cli(*args, "--param", "eps=0.1:0.4:4")
    assert r.returncode == 2 and out.read_bytes() == before


CLUSTER = """
import time
from distributed import LocalCluster
with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                  host="127.0.0.1", dashboard_address=":0") as cluster:
    print(cluster.scheduler_address, flush=True)
    time.sleep(300)
"""


def test_a_lost_scheduler_is_one_line_its_own_exit_status_and_the_rows_stay(tmp_path):
    """The scheduler killed midway: one line, exit 3 (1 is 'every point failed'), the rows
    computed until then in the file, and a rerun elsewhere computes the rest."""
    pytest.importorskip("distributed")
    out = tmp_path / "s.csv"
    (tmp_path / "cluster.py").write_text(CLUSTER)
    cluster = subprocess.Popen([sys.executable, str(tmp_path / "cluster.py")],
                               stdout=subprocess.PIPE, text=True)
    try:
        address = cluster.stdout.readline().strip()
        # The passive arm's orbits take ~0.5 s each: the scheduler goes while points remain.
        args = ["sweep", "--route", "ode", "--variant", "passive-arm", "--param", "H=1:8:8",
                "--quiet", "--out", str(out)]
        sweep = subprocess.Popen([SCRIPT, *args, "--scheduler", address], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(data_lines(out)) < 2 and sweep.poll() is None:
            time.sleep(0.05)
    finally:
        cluster.kill()
        cluster.wait()
        cluster.stdout.close()
    _, err = sweep.communicate(timeout=120)
    kept = len(data_lines(out)) - 1
    if sweep.returncode == 0:
        pytest.skip("the sweep finished before the scheduler went")
    assert sweep.returncode == 3, err
    line = one_line(err)
    assert f"lost the Dask scheduler at {address} after" in line and "rerun the same command" in line
    assert 1 <= kept < 8
    r = cli(*args, "--workers", "2", "--json")
    assert r.returncode == 0, r.stderr
    assert len(read_sweep(out).rows) == 8


# -- SIGKILL -----------------------------------------------------------------------------------

def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rpartition(")")[2].split()[1]) == pid:
                out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_sweep_killed_with_sigkill_leaves_no_worker_running(tmp_path):
    out = tmp_path / "s.csv"
    proc = subprocess.Popen([SCRIPT, "sweep", "--route", "ode", "--variant", "passive-arm",
                             "--param", "H=1:8:16", "--workers", "2", "--quiet", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(_children(proc.pid)) < 2:
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert len(workers) >= 2, "the pool did not start"
    time.sleep(0.3)                                  # the workers are computing
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.05)
    assert not [p for p in workers if _alive(p)]


# -- the meta line -------------------------------------------------------------------------------

def test_the_meta_line_says_what_is_swept_and_what_is_fixed(tmp_path):
    out = tmp_path / "s.csv"
    axes = [parse_axis("eps=0.1,0.2"), parse_axis("a2=0,1")]
    run_sweep(Sweep("theory", "two-muscle", eps=0.7, base={"K": 3.0}), axes, out, workers=1)
    meta = read_sweep(out).meta
    assert meta["inputs"] == ["eps", "a2"]
    assert meta["eps"] is None and "eps" not in meta["fixed"] and "a2" not in meta["fixed"]
    fixed = meta["fixed"]
    assert fixed["K"] == 3.0 and fixed["Js"] == 4.0 and fixed["omega"] == 1.0
    assert fixed["a1"] == 1.0 and fixed["b2"] == 0.0 and fixed["phase"] == 0.0
    # The eps a sweep was given does not matter where eps is swept: the same sweep, resumed.
    again = run_sweep(Sweep("theory", "two-muscle", eps=0.5, base={"K": 3.0}), axes, out, workers=1)
    assert again.skipped == 4 and again.computed == 0
    # A fixed eps is recorded, and another one is another sweep.
    run_sweep(Sweep("theory", "two-muscle", eps=0.5), [parse_axis("a2=0,1")], tmp_path / "f.csv",
              workers=1)
    meta = read_sweep(tmp_path / "f.csv").meta
    assert meta["eps"] == 0.5 == meta["fixed"]["eps"]
    # A swimmer file's swept field is null in the file's record of it.
    from mjswim.swimmers import load_swimmer

    sweep = Sweep("theory", "passive-arm")
    run_sweep(sweep, [parse_axis("H=1,2")], tmp_path / "p.csv", workers=1)
    assert "H" not in read_sweep(tmp_path / "p.csv").meta["fixed"]
    swimmer = Sweep("ode", "swimmer", swimmer=load_swimmer("triangle").as_dict())
    signature = swimmer.signature(["arms[2].stiffness"])
    assert signature["swimmer"]["arms"][2]["stiffness"] is None
    assert signature["swimmer"]["arms"][1] == load_swimmer("triangle").as_dict()["arms"][1]

"""Video files are written whole or not at all: an encoder failure (ffmpeg's exit status, a
signal, a file size limit, a file that does not read back) is a one-line error with exit
status 2 that keeps the previous file byte for byte; an interrupt removes the temporary file;
a temporary left by a process killed outright is removed by the next render to that path.

The command line runs in a subprocess, as a user runs it; the file size limit is set in the
child only (``RLIMIT_FSIZE``, as ``ulimit -f`` does; the encoder inherits it).
"""

import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mjswim import files
from mjswim.outputs import video

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))
#: A short render of a quick swimmer (a prescribed stroke: its orbit is found in no time).
RENDER = [SCRIPT, "render", "--swimmer", "najafi-golestanian", "--periods", "1",
          "--frames-per-period", "8", "--width", "192", "--height", "144", "--no-progress"]
#: The file size limit of the issue's ``ulimit -f 1`` (one 1024-byte block): below the size of
#: any file RENDER writes, above what the command writes besides (nothing: the plugin library
#: is built before, see the fixture).
LIMIT = 1024
PREVIOUS = b"the previous file, which must survive\n" * 300


@pytest.fixture(scope="module", autouse=True)
def plugin_built():
    """The engine plugin's library in its cache before a size-limited run, whose compiler could
    not write it."""
    from mjswim.engine import plugin

    try:
        plugin.build()
    except Exception:
        pass      # no compiler: the runs take the Python force path, which writes nothing


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp" in p.name)


def _limited(limit: int):
    def set_limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return set_limit


@pytest.mark.render
@pytest.mark.parametrize("suffix", [".mp4", ".gif", ".png"])
def test_a_size_limited_write_is_an_error_and_keeps_the_previous_file(tmp_path, suffix):
    out = tmp_path / f"x{suffix}"
    out.write_bytes(PREVIOUS)
    r = subprocess.run(RENDER + ["--out", str(out)], capture_output=True, text=True, timeout=300,
                       preexec_fn=_limited(LIMIT))
    assert r.returncode == 2, r.stdout + r.stderr
    assert len(r.stderr.splitlines()) == 1, r.stderr
    assert "wrote" not in r.stdout
    assert ("file size limit" in r.stderr or "File too large" in r.stderr), r.stderr
    assert out.read_bytes() == PREVIOUS
    assert _temporaries(tmp_path) == []


def test_an_encoder_failure_is_an_error_and_keeps_the_previous_file(tmp_path):
    out = tmp_path / "clip.mp4"
    out.write_bytes(PREVIOUS)
    odd = [np.zeros((15, 17, 3), np.uint8)] * 3      # H.264 in yuv420p needs even sizes
    with pytest.raises(video.EncoderError, match="ffmpeg exited with status"):
        video.write(odd, out, 10)
    assert out.read_bytes() == PREVIOUS and _temporaries(tmp_path) == []


def test_a_file_that_does_not_read_back_whole_is_not_kept(tmp_path, monkeypatch):
    """An encoder that exits 0 but wrote fewer frames than it was given (a short write)."""
    from mjswim.outputs.video import encoders

    out = tmp_path / "clip.gif"
    out.write_bytes(PREVIOUS)
    monkeypatch.setattr(encoders, "probe", lambda path: (2, (16, 16)))
    frames = [np.full((16, 16, 3), 60 * k, np.uint8) for k in range(3)]
    with pytest.raises(video.EncoderError, match="wrote 2 frames of 16x16 for 3"):
        video.write(frames, out, 10)
    assert out.read_bytes() == PREVIOUS and _temporaries(tmp_path) == []


def test_an_unwritable_output_is_refused_before_the_run(tmp_path):
    (tmp_path / "file").write_text("a file, not a folder")
    r = subprocess.run(RENDER + ["--out", str(tmp_path / "file" / "x.mp4")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "is a file, not a folder" in r.stderr
    assert list(tmp_path.iterdir()) == [tmp_path / "file"]


def test_stale_temporaries_of_dead_writers_are_removed(tmp_path):
    path = tmp_path / "x.mp4"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".x.mp4.{dead.pid}.abcdefgh.tmp.mp4"
    live = tmp_path / f".x.mp4.{os.getpid()}.abcdefgh.tmp.mp4"      # this process: running
    other = tmp_path / f".y.mp4.{dead.pid}.abcdefgh.tmp.mp4"        # another output's
    for p in (stale, live, other):
        p.write_bytes(b"partial")
    assert files.remove_stale_temporaries(path) == [stale]
    assert not stale.exists() and live.exists() and other.exists()
    with files.atomic_path(path) as tmp:
        assert tmp.name.startswith(f".x.mp4.{os.getpid()}.") and tmp.name.endswith(".tmp.mp4")
        tmp.write_bytes(b"new")
    assert path.read_bytes() == b"new"


def _start_long_render(out: Path) -> subprocess.Popen:
    """A render of a few hundred frames, returned once its encoder has written (mid-encode)."""
    cmd = RENDER[:4] + ["--periods", "60", "--frames-per-period", "8", "--width", "96",
                        "--height", "72", "--no-progress", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        tmps = [p for p in out.parent.iterdir() if ".tmp" in p.name]
        if tmps and tmps[0].stat().st_size > 0:
            return proc
        if proc.poll() is not None:
            raise AssertionError(f"the render ended before it was interrupted: {proc.stderr.read()}")
        time.sleep(0.05)
    proc.kill()
    raise AssertionError("the render wrote nothing in 240 s")


@pytest.mark.render
def test_a_terminated_render_removes_its_temporary_and_keeps_the_previous_file(tmp_path):
    out = tmp_path / "x.mp4"
    out.write_bytes(PREVIOUS)
    proc = _start_long_render(out)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert out.read_bytes() == PREVIOUS and _temporaries(tmp_path) == []


@pytest.mark.render
def test_a_killed_render_leaves_at_most_a_temporary_that_the_next_render_removes(tmp_path):
    out = tmp_path / "x.mp4"
    out.write_bytes(PREVIOUS)
    proc = _start_long_render(out)
    proc.kill()                       # SIGKILL: nothing of the process runs after it
    proc.communicate(timeout=60)
    assert out.read_bytes() == PREVIOUS
    left = _temporaries(tmp_path)
    assert len(left) <= 1 and all(name.startswith(f".x.mp4.{proc.pid}.") for name in left)
    r = subprocess.run(RENDER + ["--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert _temporaries(tmp_path) == []
    assert video.probe(out) == (9, (192, 144))

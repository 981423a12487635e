"""Output files: checked before any work, written atomically; strict JSON; JSON input errors."""

import json
import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from mjswim import files
from mjswim.errors import MjswimError, ParameterError
from mjswim.files import OutputError


def _strict(text):
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


# -- check_output ----------------------------------------------------------------------------

def test_a_missing_folder_is_fine_and_nothing_is_created(tmp_path):
    target = tmp_path / "a" / "b" / "out.npz"
    assert files.check_output(target, suffixes=(".npz",)) == target
    assert list(tmp_path.iterdir()) == []          # no folder, no probe file left behind
    assert files.check_output(tmp_path / "new-dir", folder=True) == tmp_path / "new-dir"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("make, kwargs, message", [
    (lambda d: (d / "f").write_text("x") and d / "f" / "out.csv", {}, "is a file, not a folder"),
    (lambda d: (d / "f").write_text("x") and d / "f" / "deeper" / "out.csv", {}, "is a file, not a folder"),
    (lambda d: d, {}, "is a folder: give a file name inside it"),
    (lambda d: (d / "f").write_text("x") and d / "f", {"folder": True}, "is a file, not a folder"),
    (lambda d: d / "clip.avi", {"suffixes": (".mp4", ".gif")}, "ending in .mp4 or .gif"),
    (lambda d: "", {}, "give a file name"),
])
def test_unwritable_outputs_are_refused_with_the_fix(tmp_path, make, kwargs, message):
    with pytest.raises(OutputError, match=message):
        files.check_output(make(tmp_path), option="--out", **kwargs)


def test_a_folder_that_refuses_files_is_found_by_the_probe(tmp_path, monkeypatch):
    # As root, chmod does not stop writes, so the check makes a file to find out; here the
    # file system refuses it (as a read-only mount would).
    def refuse(*args, **kwargs):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(files.tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError, match=r"cannot write in .* \(Read-only file system\)"):
        files.check_output(tmp_path / "out.csv")


def test_output_error_is_the_packages_and_an_oserror():
    assert issubclass(OutputError, MjswimError) and issubclass(OutputError, OSError)


# -- atomic writes ---------------------------------------------------------------------------

def test_atomic_write_replaces_only_when_complete(tmp_path):
    path = tmp_path / "sub" / "r.txt"
    files.write_text(path, "first\n")
    assert path.read_text() == "first\n"
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with files.atomic_write(path) as fh:
                fh.write("second, half")
                fh.flush()
                raise exc
        assert path.read_text() == "first\n"
        assert [p.name for p in path.parent.iterdir()] == ["r.txt"]   # no temporary file left
    with files.atomic_path(tmp_path / "new.png") as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp.name.startswith(".new.png.")
        tmp.write_bytes(b"png")
    assert (tmp_path / "new.png").read_bytes() == b"png"


def test_atomic_write_keeps_the_mode_of_the_file_it_replaces(tmp_path):
    path = tmp_path / "f.txt"
    old = os.umask(0o022)
    try:
        files.write_text(path, "a")
        assert path.stat().st_mode & 0o777 == 0o644        # as open() would make it
        path.chmod(0o600)
        files.write_text(path, "b")
        assert path.stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(old)


def test_a_failed_write_is_an_output_error_naming_the_file(tmp_path):
    path = tmp_path / "f.bin"
    with pytest.raises(OutputError, match=r"cannot write .*f\.bin \(No space left on device\)"):
        with files.atomic_write(path, "wb"):
            raise OSError(28, "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_sigterm_while_writing_leaves_the_previous_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("previous\n")
    code = ("import os, signal, sys, time\n"
            "from mjswim import files\n"
            "with files.terminate_as_interrupt():\n"
            "    with files.atomic_write(sys.argv[1]) as fh:\n"
            "        fh.write('half of the new file'); fh.flush()\n"
            "        os.kill(os.getpid(), signal.SIGTERM)\n"
            "        time.sleep(30)\n")
    r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode != 0 and "KeyboardInterrupt" in r.stderr
    assert path.read_text() == "previous\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL    # this process untouched


# -- JSON ------------------------------------------------------------------------------------

def test_json_text_is_strict():
    data = {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": np.float64(2.0), "d": np.int64(3),
            "e": np.array([1.0, np.nan]), "f": (np.bool_(True), None, "x")}
    out = _strict(files.json_text(data))
    assert out == {"a": None, "b": [None, None, 1.5], "c": 2.0, "d": 3, "e": [1.0, None],
                   "f": [True, None, "x"]}
    with pytest.raises(TypeError, match="complex"):
        files.json_text({"z": 1j})


def test_read_json_names_the_file_and_the_line(tmp_path):
    path = tmp_path / "f.json"
    path.write_text('{\n  "arm1": [[1, 1.0, 0.0]]\n  "arm2": []\n}\n')
    with pytest.raises(ParameterError, match=r"forcing file .*f\.json, line 3 column 3: not valid "
                                             r"JSON \(Expecting ',' delimiter\)"):
        files.read_json(path, "forcing file")
    path.write_bytes(b'{"arm1": "\xff"}')
    with pytest.raises(ParameterError, match="not UTF-8 text"):
        files.read_json(path, "forcing file")
    with pytest.raises(ParameterError, match="cannot read forcing file .*: No such file"):
        files.read_json(tmp_path / "missing.json", "forcing file")


# -- the write sites -----------------------------------------------------------------------------

def test_videos_and_frames_are_written_atomically(tmp_path):
    from mjswim.outputs import video
    from mjswim.errors import SimulationError

    frames = [np.full((16, 16, 3), 40 * k, np.uint8) for k in range(3)]

    def diverging():
        yield frames[0]
        yield frames[1]
        raise SimulationError("the run diverged")

    for suffix in (".mp4", ".gif"):
        path = tmp_path / "new" / f"clip{suffix}"
        assert video.write(iter(frames), path, 10) == 3
        assert video.decode(path).shape == (3, 16, 16, 3)
        before = path.read_bytes()
        with pytest.raises(SimulationError):
            video.write(diverging(), path, 10)          # the run fails while frames are made
        assert path.read_bytes() == before
    video.write_png(frames[2], tmp_path / "new" / "frame.png")
    assert (tmp_path / "new" / "frame.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["clip.gif", "clip.mp4", "frame.png"]


def test_the_report_is_written_through_atomic_files(tmp_path, monkeypatch):
    """Every file report.write makes goes through files (so none can be left half-written)."""
    from mjswim.outputs import report

    written = []
    real_path = files.atomic_path

    def spy(path):
        written.append(os.path.basename(path))
        return real_path(path)

    monkeypatch.setattr(files, "atomic_path", spy)
    rows = [[1, 2.0], [3, 4.0]]
    report._write_csv(tmp_path / "t.csv", ["a", "b"], rows)
    assert written == ["t.csv"] and (tmp_path / "t.csv").read_bytes() == b"a,b\r\n1,2.0\r\n3,4.0\r\n"


def test_an_output_that_is_a_symbolic_link_is_written_through_and_the_link_kept(tmp_path):
    target = tmp_path / "data" / "result.json"
    target.parent.mkdir()
    target.write_text("old")
    link = tmp_path / "result.json"
    link.symlink_to(target)
    files.write_text(link, "new")
    assert link.is_symlink() and link.read_text() == "new" and target.read_text() == "new"
    assert sorted(p.name for p in target.parent.iterdir()) == ["result.json"]   # no temporary left

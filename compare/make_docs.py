"""Regenerate docs/ (the README's picture) and the numbers the README quotes.

Runs each command the README quotes, exactly as quoted (``--json --no-progress`` appended to
read what it reports), the renders from the repository root so that docs/frame.png lands in
docs/, the others from a scratch folder:

    mjswim render --eps 0.7 --periods 20.25 --frames-per-period 8 --panel --out docs/frame.png
    mjswim render --eps 0.7 --periods 40 --frames-per-period 8 --out swim.mp4
    mjswim crosscheck --quick

and writes docs/numbers.json: each command, what it reported (the frame's net displacement, the
video's length), its wall time, the machine's core count, and the wall time of the full
``mjswim crosscheck`` that compare/make_report.py recorded in compare/report/run.json (run that
first).  tests/test_readme.py checks every number the README quotes against this file, and the
frame's net displacement against a MuJoCo run of its own.  Prints the README phrases these
numbers give.

    python compare/make_docs.py
"""

from __future__ import annotations

import hashlib
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NUMBERS = ROOT / "docs" / "numbers.json"
FULL_RUN = ROOT / "compare" / "report" / "run.json"
COMMANDS = {
    "frame": "mjswim render --eps 0.7 --periods 20.25 --frames-per-period 8 --panel --out docs/frame.png",
    "video": "mjswim render --eps 0.7 --periods 40 --frames-per-period 8 --out swim.mp4",
    "crosscheck_quick": "mjswim crosscheck --quick",
}
CORES = {1: "one", 2: "two", 4: "four", 8: "eight", 16: "sixteen"}


def about(seconds: float) -> str:
    """A run time as the README states it: to the nearest 10 s below 90 s, else in minutes."""
    if seconds < 90:
        return f"about {max(10, 10 * round(seconds / 10))} s"
    return f"about {round(seconds / 60)} min"


def cores(n: int) -> str:
    return f"{CORES.get(n, str(n))} core{'s' if n != 1 else ''}"


def net_x(delta_x: float) -> str:
    """The frame's net displacement as its overlay prints it (body lengths, 4 decimals)."""
    return f"{delta_x:+.4f}"


def run(command: str, cwd: Path, json_out: bool) -> tuple[dict, float]:
    argv = [sys.executable, "-m", "mjswim.cli", *shlex.split(command)[1:]]
    if json_out:
        argv += ["--json", "--no-progress"]
    print("running:", command, file=sys.stderr, flush=True)
    t0 = time.monotonic()
    r = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if r.returncode != 0:
        sys.exit(f"{command} failed (exit {r.returncode}):\n{r.stderr[-3000:]}")
    return (json.loads(r.stdout) if json_out else {}), wall


def main() -> None:
    if not FULL_RUN.exists():
        sys.exit(f"{FULL_RUN.relative_to(ROOT)} is missing: run compare/make_report.py first")
    numbers = {"cpus": os.cpu_count(), "full_crosscheck": json.loads(FULL_RUN.read_text())}
    frame, wall = run(COMMANDS["frame"], ROOT, json_out=True)
    png = ROOT / "docs" / "frame.png"
    numbers["frame"] = {"command": COMMANDS["frame"], "wall_s": wall, "periods": frame["periods"],
                        "delta_x_total": frame["delta_x_total"], "width": frame["width"],
                        "height": frame["height"], "gl_backend": frame["gl_backend"],
                        "sha256": hashlib.sha256(png.read_bytes()).hexdigest()}
    with tempfile.TemporaryDirectory() as scratch:
        video, wall = run(COMMANDS["video"], Path(scratch), json_out=True)
        numbers["video"] = {"command": COMMANDS["video"], "wall_s": wall, "frames": video["frames"],
                            "fps": video["fps"], "seconds": video["seconds"]}
        _, wall = run(COMMANDS["crosscheck_quick"], Path(scratch), json_out=False)
        numbers["crosscheck_quick"] = {"command": COMMANDS["crosscheck_quick"], "wall_s": wall}
    NUMBERS.write_text(json.dumps(numbers, indent=2) + "\n")
    print(NUMBERS)
    print("The README's phrases from these numbers:")
    print(f"  main job: ({about(numbers['full_crosscheck']['wall_s'])} on {cores(numbers['full_crosscheck']['cpus'])})")
    print(f"  crosscheck: (`--quick`: {about(numbers['crosscheck_quick']['wall_s'])})")
    print(f"  frame: net x = {net_x(numbers['frame']['delta_x_total'])} after {numbers['frame']['periods']:g} periods")
    print(f"  video: {numbers['video']['seconds']:.1f} s time-lapse")


if __name__ == "__main__":
    main()

"""Write the MJCF files shipped in ``mjcf/`` from the one builder (:mod:`mjswim.presets`).

``two_muscle.xml``, ``muscle_spring.xml`` and ``prescribed.xml`` are the models the package
runs for the paper's Table 1 and Table 2 swimmers and the Najafi-Golestanian stroke, with the
overdamped orbit's start as keyframe ``start``.  ``--check`` only compares (exit 1 if a file
differs from what the package builds now; ``tests/test_mjcf.py`` checks the same).

Run: ``python compare/make_mjcf.py [--check]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjswim import presets
from mjswim.files import write_text

FOLDER = Path(__file__).resolve().parent.parent / "mjcf"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only compare the shipped files")
    args = ap.parse_args(argv)
    stale = []
    for name in presets.FILES:
        text, path = presets.xml(name), FOLDER / name
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(name)
        else:
            write_text(path, text)
            print(f"wrote {path}")
    if stale:
        print(f"differs from what the package builds: {', '.join(stale)} "
              "(run python compare/make_mjcf.py)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

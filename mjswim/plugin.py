"""Placeholder of the engine-plugin module while its C source is written (replaced on merge)."""

from __future__ import annotations

import sys
from collections import namedtuple

from .errors import PluginUnavailable

Error = namedtuple("Error", "name meaning")
ERRORS = {1: Error("NONFINITE", "non-finite state"), 2: Error("OVERLAP", "spheres overlap"),
          3: Error("INDEFINITE", "mobility not positive definite"),
          4: Error("CE_LENGTH", "contractile element length <= 0"),
          5: Error("SERIES_LENGTH", "series spring length <= 0"),
          6: Error("UNSTABLE", "a sphere moved more than its radius in one step")}
STATE_FIELDS = ("code", "time", "i", "j", "value")


def load():
    raise PluginUnavailable("the engine plugin is not built yet")


_warned = False


def warn_fallback(reason: str) -> None:
    global _warned
    if not _warned:
        _warned = True
        print(f"mjswim: engine plugin unavailable ({reason}); using the pure-Python force",
              file=sys.stderr)


def available() -> bool:
    return False

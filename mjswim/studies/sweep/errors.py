"""The sweep's own errors: each a one-line message saying what to do (the command line prints
it; :mod:`mjswim.cli.sweep` gives :class:`SchedulerLost` its own exit status)."""

from __future__ import annotations

from ...errors import MjswimError, ParameterError


class SweepError(ParameterError):
    """A sweep that cannot run as specified (bad --param, unknown name, mismatched file)."""


class FileBusy(SweepError):
    """Another sweep is writing the same file now."""


class SchedulerError(MjswimError, RuntimeError):
    """The Dask scheduler cannot be used (not installed, a malformed address, not reachable)."""


class SchedulerLost(SchedulerError):
    """The Dask scheduler (or the connection to it) went away during the sweep; the rows computed
    until then are in the file."""


__all__ = ["SweepError", "FileBusy", "SchedulerError", "SchedulerLost"]

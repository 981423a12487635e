"""The package's own error types.

Every error mjswim raises on purpose derives from :class:`MjswimError`: bad input (a message
that says what to change) or a state where the numbers would be meaningless (spheres that
overlap, an orbit that does not converge, an integration that diverged).  The command line
turns these, and only these, into one-line messages with exit code 2; anything else is a bug
and keeps its traceback.

Each type also derives from the built-in exception it refines (ValueError for bad input,
RuntimeError for a computation that cannot go on), so ``except ValueError`` keeps working.
"""

from __future__ import annotations


class MjswimError(Exception):
    """Base of the errors mjswim raises on purpose."""


class ParameterError(MjswimError, ValueError):
    """An input that does not describe a valid swimmer, run or study."""


class HydroError(MjswimError, ValueError):
    """A geometry outside where the mobility model holds (overlap, loss of definiteness)."""


class OrbitError(MjswimError, RuntimeError):
    """The periodic orbit could not be found (no convergence, divergence, collision)."""


class SimulationError(MjswimError, RuntimeError):
    """The MuJoCo run stopped on a state where its numbers would be meaningless."""


class NodeCrossingError(SimulationError):
    """A muscle's internal node reached one of its spheres (CE or series spring length <= 0)."""


class DivergenceError(SimulationError):
    """The state became non-finite, a sphere jumped by more than its radius in one step, or
    MuJoCo reported a bad acceleration."""


class PluginUnavailable(MjswimError, RuntimeError):
    """The native engine plugin cannot be built or loaded here."""


class RenderUnavailable(MjswimError, RuntimeError):
    """No off-screen OpenGL context can be made here."""


__all__ = ["MjswimError", "ParameterError", "HydroError", "OrbitError", "SimulationError",
           "NodeCrossingError", "DivergenceError", "PluginUnavailable", "RenderUnavailable"]

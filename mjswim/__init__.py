"""mjswim: the three-sphere swimmer with Hill-type muscle arms, checked three ways.

Modules, in the order data flows: params -> forcing -> hydro (the one force law) -> reduced
(the paper's ODE model) and theory (leading order in eps) -> multibody (MuJoCo model) ->
simulate (MuJoCo runner) -> metrics -> crosscheck -> plots / video -> cli.
"""

__version__ = "0.1.0"

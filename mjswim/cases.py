"""What a command describes, as one swimmer: its swimmer file, eps, and its reference orbit.

Every MuJoCo run of the package is of a :class:`~mjswim.swimmers.SwimmerSpec` (one builder,
one runner, :mod:`mjswim.simulate`); what differs between the ways of naming a swimmer is only
which overdamped model gives the orbit it starts from and is compared with, and what a report
repeats of the input.  A :class:`Case` holds that:

* ``"muscle"``: the paper's Tables 1 and 2 (:class:`~mjswim.params.Params`,
  :class:`~mjswim.forcing.Forcing`, eps), the reference the paper's reduced ODE model
  (:mod:`mjswim.models.reduced`, a route independent of the bead model);
* ``"prescribed"``: the Najafi-Golestanian stroke (:class:`mjswim.models.stroke.Stroke`), the
  general bead model's orbit, beside the Golestanian-Ajdari leading order and the exact
  quadrature along the stroke;
* ``"passive-arm"``: the 2015 swimmer (:class:`mjswim.models.passive_arm.PassiveArmParams`),
  the reference its one-state ODE (:mod:`mjswim.models.passive_arm`);
* ``"file"``: a swimmer file, the general bead model's orbit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .swimmers import SwimmerSpec

KINDS = ("muscle", "prescribed", "passive-arm", "file")


@dataclass(frozen=True)
class Case:
    """One swimmer to run (module docstring).  ``spec`` carries the mobility; ``eps`` is None
    where the swimmer has no muscle."""

    kind: str
    spec: SwimmerSpec
    eps: float | None = None
    params: object = field(default=None, repr=False)
    forcing: object = field(default=None, repr=False)
    stroke: object = field(default=None, repr=False)
    passive: object = field(default=None, repr=False)
    omega: float = 1.0

    @property
    def mobility(self) -> str:
        return self.spec.mobility

    def with_mobility(self, mobility: str | None) -> "Case":
        from dataclasses import replace

        return replace(self, spec=self.spec.with_mobility(mobility))

    def reference_orbit(self, settings=None):
        """The case's own overdamped orbit (``mjswim ode``), the one the MuJoCo route starts
        from and is compared with (module docstring), under the spec's mobility; ``settings``:
        the orbit solver's (:class:`~mjswim.settings.OrbitSettings`)."""
        if self.kind == "muscle":
            from .models.reduced import periodic_orbit

            return periodic_orbit(self.params, self.forcing, self.eps, self.mobility, settings=settings)
        if self.kind == "passive-arm":
            from .models.passive_arm import periodic_orbit

            return periodic_orbit(self.passive, self.mobility, settings=settings)
        from .models.beads import periodic_orbit

        return periodic_orbit(self.spec, self.eps, settings=settings)

    def references(self) -> dict:
        """Further references a report quotes: for the prescribed stroke its Golestanian-Ajdari
        leading order and its exact displacement by quadrature (``V0_delta_x``,
        ``quadrature_delta_x``); nothing for the other kinds."""
        if self.kind != "prescribed":
            return {}
        from .models.stroke import exact_displacement

        return {"V0_delta_x": self.stroke.golestanian_ajdari(),
                "quadrature_delta_x": exact_displacement(self.stroke, self.mobility)}

    def echo(self) -> dict:
        """What a JSON output repeats of the input that produced it."""
        if self.kind == "muscle":
            return {"variant": self.params.variant, "omega": self.omega,
                    "params": self.params.as_dict(), "forcing": self.forcing.as_dict(),
                    "eps": self.eps, "mobility": self.mobility}
        if self.kind == "prescribed":
            return {"variant": "prescribed", "omega": self.omega, "stroke": self.stroke.as_dict(),
                    "mobility": self.mobility}
        if self.kind == "passive-arm":
            return {"variant": "passive-arm", "params": self.passive.as_dict(),
                    "mobility": self.mobility}
        return {"swimmer": self.spec.as_dict(), "name": self.spec.name, "eps": self.eps,
                "mobility": self.mobility}

    @property
    def label(self) -> str:
        """A short name for tables and videos."""
        if self.kind == "muscle":
            return self.params.variant
        if self.kind in ("prescribed", "passive-arm"):
            return self.kind
        return self.spec.name or "swimmer file"


def _free_space(mobility: str, what: str) -> str:
    from .errors import ParameterError
    from .settings import WALL_MOBILITIES

    if mobility in WALL_MOBILITIES:
        raise ParameterError(f"--mobility {mobility}: {what} is a free-space model (its spheres sit on "
                             "the x axis, in the wall); put a swimmer above the wall in a swimmer "
                             "file (--swimmer FILE with positions at z > radius) instead")
    return mobility


def paper_case(params, forcing, eps: float, mobility: str = "oseen", omega: float = 1.0) -> Case:
    """The paper's swimmer (Table 1 or 2, or any Params) as a case."""
    from .swimmers import from_params

    _free_space(mobility, "the paper's swimmer")
    spec = from_params(params, forcing, name=params.variant).with_mobility(mobility)
    return Case("muscle", spec, float(eps), params=params, forcing=forcing, omega=omega)


def stroke_case(stroke, mobility: str = "oseen", omega: float = 1.0) -> Case:
    """The Najafi-Golestanian stroke as a case."""
    _free_space(mobility, "the prescribed stroke")
    return Case("prescribed", stroke.spec().with_mobility(mobility), None, stroke=stroke, omega=omega)


def passive_arm_case(p, mobility: str = "oseen") -> Case:
    """The passive-arm swimmer as a case."""
    from .models.passive_arm import swimmer_spec

    _free_space(mobility, "the passive-arm swimmer")
    return Case("passive-arm", swimmer_spec(p).with_mobility(mobility), None, passive=p)


def file_case(spec: SwimmerSpec, eps: float | None = None) -> Case:
    """A swimmer file as a case (``eps``: required where the file has a muscle)."""
    from .errors import ParameterError

    if spec.muscles and eps is None:
        raise ParameterError(f"swimmer {spec.name!r} has muscle arms "
                             f"({', '.join(f'arms[{k}]' for k in spec.muscles)}): give --eps, "
                             "the amplitude that scales every muscle's forcing")
    if not spec.muscles and eps is not None:
        raise ParameterError(f"--eps does not apply to swimmer {spec.name!r}: it has no muscle arm "
                             "(its prescribed arms' amplitudes are in the file); drop --eps")
    return Case("file", spec, None if eps is None else float(eps))


__all__ = ["Case", "KINDS", "paper_case", "stroke_case", "passive_arm_case", "file_case"]

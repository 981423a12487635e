"""``mjswim ode``: the overdamped model's steady periodic orbit and its numbers per period.

The model is the one the swimmer's kind names (:meth:`mjswim.cases.Case.reference_orbit`): the
paper's reduced ODE for ``--variant two-muscle|muscle-spring``, the passive arm's one-state ODE
for ``--variant passive-arm``, the general bead model for ``--swimmer``; all give the one orbit
record (:class:`mjswim.models.orbit.Orbit`) and its one JSON form.  Thin: parse, call, print.
"""

from __future__ import annotations

from .common import add_eps_argument, emit

#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"ode": "overdamped model (the paper's reduced ODE, the passive arm's, or a swimmer "
                   "file's bead model): steady periodic orbit and its metrics"}


def add_solver_argument(parser) -> None:
    from ..settings import ORBIT_SOLVERS, OrbitSettings

    parser.add_argument("--solver", choices=ORBIT_SOLVERS, default=None,
                        help="periodic-orbit solver: Fourier collocation (cost independent of "
                             "omega and of the stiffnesses) or shooting (Newton on the period "
                             f"map, the independent check); default {OrbitSettings().solver}")


def add_parser(sub, parents):
    P = parents
    p = sub.add_parser(
        "ode", parents=[P.variant, P.params, P.forcing, P.passive, P.swimmer, P.mobility, P.json],
        help=COMMANDS["ode"],
        description="The steady periodic orbit of the overdamped model (Fourier collocation, or "
                    "shooting), its Floquet multipliers, and per period: displacement and rotation "
                    "(3 numbers each, the swimmer's frame at the start of the period), distance and "
                    "angle (their norms), delta_x (the displacement along x of a swimmer on the x "
                    "axis: the exact mean of the sphere velocities under the mobility), "
                    "delta_x_paper (the paper's small-radius velocity formula, eq. ODEsystem3, for "
                    "the three-sphere swimmers), W, zeta = W/distance, eta (Lighthill). Models: the "
                    "paper's reduced ODE (eqs. ODEsystem1-5) for the muscle variants; the passive "
                    "arm's one-state ODE; the general overdamped bead model of a swimmer file "
                    "(mjswim.models.beads; a file whose arms join its spheres into several "
                    "swimmers has no periodic orbit of one rigid body: see mjswim trajectory).")
    add_eps_argument(p, help="amplitude of the active tension sigma (> 0): required for the "
                             "muscle variants and for a swimmer file with a muscle arm")
    add_solver_argument(p)
    p.set_defaults(func=run)
    return p


def orbit_lines(case, orbit) -> list[str]:
    """The table of an orbit (:class:`mjswim.models.orbit.Orbit`)."""
    from .simulate import motion_lines

    d = orbit.as_dict()
    spec = case.spec
    eps = f", eps={case.eps:g}" if case.eps is not None else ""
    mult = ", ".join(f"{abs(m):.4g}" for m in orbit.floquet_multipliers) or \
        "none (every shape mode prescribed)"
    s = orbit.solver
    how = (f"Fourier collocation, {s.modes} harmonics" if s.name == "collocation" else "shooting")
    what = ("steady periodic orbit" if orbit.periodic else "one period from the file's configuration")
    lines = [f"{what} of the {orbit.model} model ({case.label}, {len(spec.spheres)} spheres, "
             f"{len(spec.arms)} arms{eps}, mobility {orbit.mobility})", *motion_lines(d)]
    if orbit.delta_x_paper is not None:
        lines.append(f"  delta_x_paper  {orbit.delta_x_paper: .10e}   (the paper's small-radius "
                     "velocity formula, eq. ODEsystem3)")
    lines += [f"  W              {orbit.work: .8e}   (active elements, mu omega l^3)",
              f"  zeta           {orbit.zeta: .8e}   (W / distance)",
              f"  eta            {orbit.eta: .8e}   (Lighthill)",
              f"  |Floquet mult.| {mult}",
              f"  {how}: {s.newton_iterations} Newton iterations, last correction {s.residual:.2g}, "
              f"{s.rhs_evaluations} right-hand-side and {s.jacobian_evaluations} Jacobian evaluations"]
    if case.kind == "muscle" and not orbit.realisable:
        lines.append("  note: no split of a muscle's rest length keeps its series spring and "
                     "contractile element at positive length on this orbit (realisable: false)")
    return lines


def run(args) -> int:
    from .common import case_from_args
    from ..settings import OrbitSettings

    case = case_from_args(args)
    settings = OrbitSettings(solver=args.solver or OrbitSettings().solver)
    orbit = case.reference_orbit(settings)
    out = {**case.echo(), **orbit.as_dict(), "orbit_settings": settings.as_dict()}
    if case.kind == "muscle":
        out["realisable"] = orbit.realisable
    emit(out, args.json, orbit_lines(case, orbit))
    return 0

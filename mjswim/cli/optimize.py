"""``mjswim optimize``: the actuation frequencies that maximise |delta_x| and eta and minimise zeta.

Thin: parse, call :func:`mjswim.studies.optimize.optimal_frequencies`, print a table or
``--json``.
"""

from __future__ import annotations

from .common import add_eps_argument, echo, emit, forcing_from_args, int_at_least, params_from_args
from ..settings import CONVENTIONS, VELOCITIES

#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"optimize": "optimal actuation frequencies for delta_x, zeta, eta"}


def add_parser(sub, parents):
    P = parents
    p = sub.add_parser("optimize", parents=[P.variant_muscle, P.params, P.forcing, P.mobility, P.json],
                       help=COMMANDS["optimize"],
                       description="Optimal frequencies omega for |delta_x| (max), zeta (min) and "
                                   "eta (max), with the physical constants fixed so that omega = 1 "
                                   "gives PARAMS.")
    p.add_argument("--numerical", action="store_true",
                   help="use the numerical periodic orbit (needs --eps) instead of the leading order")
    add_eps_argument(p, help="forcing amplitude (numerical route; leading-order optima do not "
                             "depend on it)")
    p.add_argument("--convention", choices=CONVENTIONS, default="fixed-eps",
                   help="fixed-eps (the paper's: eps the same at every omega) or fixed-force "
                        "(physical amplitude of S fixed, eps ~ 1/omega); default %(default)s")
    p.add_argument("--velocity", choices=VELOCITIES, default="paper",
                   help="delta_x from the paper's velocity formula or the exact mean velocity")
    p.add_argument("--omega-min", type=float, default=0.05, help="search range (default %(default)s)")
    p.add_argument("--omega-max", type=float, default=50.0, help="search range (default %(default)s)")
    p.add_argument("--grid", type=int_at_least(3), default=25,
                   help="log-spaced grid points before refining (at least 3; default %(default)s)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    # PARAMS hold at omega = 1: the optimisation varies omega itself.
    if args.omega != 1.0:
        from ..errors import ParameterError
        raise ParameterError("optimize varies omega: give PARAMS at the reference omega = 1 "
                             "and drop --omega")
    params, forcing = params_from_args(args), forcing_from_args(args)
    if args.numerical and args.eps is None:
        from ..errors import ParameterError
        raise ParameterError("--numerical needs --eps (the forcing amplitude of the orbits)")
    eps = 1.0 if args.eps is None else args.eps
    from ..progress import SlowProgress
    from ..studies.optimize import optimal_frequencies, orbit_metrics, theory_metrics  # scipy: now

    make = orbit_metrics if args.numerical else theory_metrics
    metrics = make(params, forcing, eps, args.convention, args.mobility, args.velocity)
    # One line for the grid, then Brent's refinement counted in the note; nothing for a job
    # under a second (the leading order, or collocation orbits).
    lines = SlowProgress(args.json)
    lines.line(args.grid, "optimize: grid")
    count = {"n": 0}

    def progress(msg: str) -> None:
        count["n"] += 1
        if count["n"] <= args.grid:
            lines.update(1, msg)
        else:
            lines.bar.label = "optimize: refining"
            lines.update(0, f"{msg}, {count['n'] - args.grid} beyond the grid")

    with lines:
        best = optimal_frequencies(metrics, (args.omega_min, args.omega_max), args.grid,
                                   progress=progress)
    route = f"numerical orbit at eps={eps}" if args.numerical else "leading order"
    out = echo(args, params, forcing, route="ode" if args.numerical else "theory",
               eps=args.eps, convention=args.convention, velocity=args.velocity,
               mobility=args.mobility, omega_range=[args.omega_min, args.omega_max])
    lines = [f"optimal frequencies ({params.variant}, {route}, convention {args.convention}, "
             f"velocity {args.velocity})"]
    for measure, opt in best.items():
        out[f"omega_{measure}"] = opt.omega
        out[f"{measure}_at_optimum"] = opt.value
        out[f"omega_{measure}_at_boundary"] = opt.at_boundary
        flag = "   (at the end of the range: widen --omega-min/--omega-max)" if opt.at_boundary else ""
        if opt.realisable is not None:
            out[f"omega_{measure}_realisable"] = opt.realisable
            if not opt.realisable:
                flag += "   (the muscle needs negative element lengths there)"
        lines.append(f"  omega_{measure:8s} {opt.omega:.6g}   {measure} there: {opt.value:.6g}{flag}")
    emit(out, args.json, lines)
    return 0

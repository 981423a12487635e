"""``mjswim``: the command line.  Thin: parse, call the library, print a table or JSON.

Adding a command: a module ``mjswim/cli/NAME.py`` listed in :data:`PLUGGED`, with ``COMMANDS`` (its
command names and one-line helps), ``add_parser(subparsers, parents)`` (each subparser built
from the shared parents of :func:`mjswim.cli.common.parents`, with ``help=COMMANDS[name]``;
``func`` set, else ``run`` is used) and ``run(args)``.  Adding an option several commands
share: put it in one parent parser in :mod:`mjswim.cli.common`.  Only the command being run has
its parser built in full (:func:`build_parser`), so a command's settings are read only when it
runs and ``mjswim --help`` imports nothing heavy.  :func:`main` turns the package's own errors
(:class:`mjswim.errors.MjswimError`) into one line on stderr and exit status 2; anything else
is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys

from .common import (Parser, add_eps_argument, echo, emit, forcing_from_args, int_at_least,
                         kind_of, params_from_args, parents)
from ..settings import CONVENTIONS, VELOCITIES, OrbitSettings

DESCRIPTION = """\
Three-sphere low-Reynolds-number swimmer with Hill-type muscle arms (Montino & DeSimone),
checked three ways: the leading-order theory in eps, the paper's reduced ODE model, and a
MuJoCo multibody model. Defaults are the paper's Table 1 (two-muscle) and Table 2
(muscle-spring); --variant passive-arm is the 2015 swimmer (a passive spring arm and a
prescribed one), and --swimmer NAME|FILE any bead swimmer described by a swimmer file (spheres
free in 3D, prescribed, spring and muscle arms). All quantities are dimensionless as in the
paper: lengths in body lengths l, time t* = omega t (period 2 pi), tensions in mu omega l^2,
work in mu omega l^3.
"""

#: Modules that provide further commands (COMMANDS, add_parser(subparsers, parents), run(args)).
PLUGGED = ("simulate", "crosscheck", "render", "sweep", "view")


class _SlowProgress:
    """Progress lines on stderr (:class:`~mjswim.progress.Progress`) that appear only once the job
    has run ``after`` seconds, so a short job prints nothing; never under ``--json``.
    :meth:`line` starts a new line (closing the previous one)."""

    def __init__(self, args, after: float = 1.0):
        import time

        self._quiet, self._after, self._t0 = args.json, after, time.monotonic()
        self.bar = None

    def line(self, total: int, label: str):
        from ..progress import Progress

        self.close()
        self.bar = Progress(total, label, enabled=self.shown())
        return self.bar

    def shown(self) -> bool:
        import time

        return not self._quiet and time.monotonic() - self._t0 > self._after

    def update(self, n: int = 1, note: str = "") -> None:
        if not self.bar.enabled and self.shown():
            self.bar.enabled = True
        self.bar.update(n, note)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()



def theory_passive_arm(args) -> int:
    """``theory --variant passive-arm``: leading order in d2 (:func:`mjswim.models.passive_arm.leading_order`)."""
    from .common import passive_from_args

    p = passive_from_args(args)
    from ..models.passive_arm import leading_order  # after the input is checked

    th = leading_order(p, args.mobility)
    out = {"variant": "passive-arm", **th.as_dict()}
    lines = [f"leading order in d2 (passive-arm: H={p.H:g}, damping={p.damping:g}, alpha={p.alpha:g}, "
             f"lambda1={p.lambda1:g}, d2={p.d2:g}, phi2={p.phi2:g}, mobility={args.mobility})",
             f"  delta_x / d2^2        {th.delta_x_per_d2sq: .6e}   (paper's velocity formula)",
             f"  delta_x_oseen / d2^2  {th.delta_x_oseen_per_d2sq: .6e}   (exact mean velocity)",
             f"  W / d2^2              {th.work_per_d2sq: .6e}",
             f"  zeta = W/|delta_x|    {th.zeta: .6e}",
             f"  eta / d2^2            {th.eta_per_d2sq: .6e}",
             f"  at d2 = {p.d2:g}: delta_x {out['delta_x']: .6e}, delta_x_oseen "
             f"{out['delta_x_oseen']: .6e}, W {out['work']: .6e}",
             f"  kappa                 {th.kappa:.6g}   (relaxation rate of the passive arm; "
             f"lag {th.lag:.4g} rad)",
             f"  H_opt                 {th.H_opt:.6g}   (kappa = 1: delta_x / d2^2 there "
             f"{th.delta_x_opt_per_d2sq: .6e}, exact mean {th.delta_x_oseen_opt_per_d2sq: .6e})",
             f"  leading arm           {out['leading_arm']}"]
    emit(out, args.json, lines)
    return 0


def cmd_theory(args) -> int:
    if kind_of(args) == "passive-arm":
        return theory_passive_arm(args)
    params, forcing = params_from_args(args), forcing_from_args(args)
    from ..models.theory import leading_order  # scipy: after the input is checked

    th = leading_order(params, forcing, args.mobility)
    out = echo(args, params, forcing, mobility=args.mobility,
               delta_x_per_eps2=th.delta_x_per_eps2, delta_x_oseen_per_eps2=th.delta_x_oseen_per_eps2,
               work_per_eps2=th.work_per_eps2, zeta=th.zeta, eta_per_eps2=th.eta_per_eps2,
               eigenvalues=[[float(e.real), float(e.imag)] for e in th.eigenvalues],
               characteristic_polynomial=[float(c) for c in th.characteristic_polynomial],
               routh_first_column=[float(c) for c in th.routh_first_column], stable=th.stable)
    lines = [f"leading order in eps ({params.variant}, omega={args.omega}, mobility={args.mobility})",
             f"  delta_x / eps^2        {th.delta_x_per_eps2: .6e}   (paper's velocity formula)",
             f"  delta_x_oseen / eps^2  {th.delta_x_oseen_per_eps2: .6e}   (exact mean velocity)",
             f"  W / eps^2              {th.work_per_eps2: .6e}",
             f"  zeta = W/|delta_x|     {th.zeta: .6e}",
             f"  eta / eps^2            {th.eta_per_eps2: .6e}",
             "  eigenvalues of A       " + ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in th.eigenvalues),
             f"  stable (Routh-Hurwitz) {th.stable}"]
    emit(out, args.json, lines)
    return 0


def _orbit_settings(args) -> OrbitSettings:
    """The orbit settings of ``--solver`` (default: the settings' own)."""
    return OrbitSettings(solver=args.solver or OrbitSettings().solver)


def ode_passive_arm(args) -> int:
    """``ode --variant passive-arm``: the one-state ODE's steady orbit and its Floquet multiplier."""
    from .common import passive_from_args

    p = passive_from_args(args)
    settings = _orbit_settings(args)
    from ..models.passive_arm import periodic_orbit  # scipy: after the input is checked

    orb = periodic_orbit(p, args.mobility, settings=settings)
    out = {"variant": "passive-arm", **orb.as_dict(), "orbit_settings": settings.as_dict()}
    lines = [f"steady periodic orbit of the passive arm (H={p.H:g}, damping={p.damping:g}, "
             f"alpha={p.alpha:g}, lambda1={p.lambda1:g}, d2={p.d2:g}, phi2={p.phi2:g}, "
             f"mobility={args.mobility})",
             f"  delta_x        {orb.delta_x: .8e}   body lengths per period (paper's velocity formula)",
             f"  delta_x_oseen  {orb.delta_x_oseen: .8e}   (exact mean of the sphere velocities)",
             f"  W              {orb.work: .8e}",
             f"  zeta           {orb.zeta: .8e}",
             f"  eta            {orb.eta: .8e}",
             f"  Floquet mult.  {orb.floquet_multiplier:.6g}   (one state: arm 1's length)",
             f"  leading arm    {out['leading_arm']}",
             f"  {orb.solver}: {orb.newton_iterations} Newton iterations, last correction "
             f"{orb.residual:.2g}, {orb.rhs_evaluations} right-hand-side evaluations"]
    emit(out, args.json, lines)
    return 0


def bead_motion_lines(d: dict) -> list[str]:
    """Table lines of a bead swimmer's displacement and rotation per period (an ``as_dict``)."""
    vec = ", ".join(f"{v:+.6e}" for v in d["displacement"])
    rot = ", ".join(f"{v:+.6e}" for v in d["rotation"])
    lines = [f"  displacement   ({vec})   body lengths per period, |d| = {d['distance']:.8e}",
             f"  rotation       ({rot})   radians per period, angle = {d['angle']:.8e}"]
    if d.get("delta_x") is not None:
        lines.append(f"  delta_x        {d['delta_x']: .8e}   (collinear along x)")
    return lines


def ode_swimmer_file(args) -> int:
    """``ode --swimmer``: the general overdamped route (:func:`mjswim.models.beads.periodic_orbit`)."""
    from .common import swimmer_file_from_args

    spec, eps = swimmer_file_from_args(args)
    settings = _orbit_settings(args)
    from ..models.beads import periodic_orbit  # scipy: after the input is checked

    orb = periodic_orbit(spec, eps, settings=settings)
    out = {**orb.as_dict(), "orbit_settings": settings.as_dict()}
    mult = ", ".join(f"{abs(m):.4g}" for m in orb.floquet_multipliers) or "none (every shape mode prescribed)"
    what = (f"steady periodic orbit ({settings.solver}), {orb.newton_iterations} Newton iterations, "
            f"last correction {orb.residual:.2g}" if orb.periodic
            else f"one period from the file's configuration ({settings.solver})")
    lines = [f"bead swimmer {spec.name} ({len(spec.spheres)} spheres, {len(spec.arms)} arms, "
             f"{orb.dimension}D, mobility {orb.mobility}" + (f", eps={eps:g}" if eps is not None else "") + ")",
             *bead_motion_lines(out),
             f"  W              {orb.work: .8e}   (active elements, mu omega l^3)",
             f"  zeta           {orb.zeta: .8e}",
             f"  eta            {orb.eta: .8e}",
             f"  |Floquet mult.| {mult}",
             f"  {what}, {orb.rhs_evaluations} right-hand-side evaluations"]
    emit(out, args.json, lines)
    return 0


def cmd_ode(args) -> int:
    kind = kind_of(args)
    if kind == "file":
        return ode_swimmer_file(args)
    if kind == "passive-arm":
        return ode_passive_arm(args)
    if args.eps is None:
        from ..errors import ParameterError
        raise ParameterError("--eps is required for the muscle swimmers (the paper's tables use 0.7)")
    params, forcing = params_from_args(args), forcing_from_args(args)
    from ..models.reduced import periodic_orbit  # scipy: after the input is checked

    settings = OrbitSettings(solver=args.solver or OrbitSettings().solver)
    # The shooting solver integrates one period per Newton iteration (a minute or more at low
    # omega): a line per period map, redrawn as the integration advances, once the job has
    # taken a second.  Collocation takes milliseconds and shows nothing.
    lines = _SlowProgress(args)
    current = {"map": 0}

    def progress(iteration: int, t: float, residual: float) -> None:
        if iteration != current["map"]:
            current["map"] = iteration
            lines.line(1000, f"ode (shooting): period map {iteration}")
        advance = int(1000 * t / (2 * math.pi)) - lines.bar.done
        if advance > 0:
            lines.update(advance, f"residual {residual:.2g}" if math.isfinite(residual) else "")

    with lines:
        orb = periodic_orbit(params, forcing, args.eps, args.mobility, settings=settings,
                             progress=progress if settings.solver == "shooting" else None)
    out = echo(args, params, forcing, eps=args.eps, mobility=args.mobility,
               orbit_settings=settings.as_dict(), delta_x=orb.delta_x, delta_x_oseen=orb.delta_x_oseen, work=orb.work, zeta=orb.zeta,
               eta=orb.eta, floquet_multipliers=[[float(m.real), float(m.imag)] for m in orb.floquet_multipliers],
               stable=orb.stable, realisable=orb.realisable, solver=orb.solver, modes=orb.modes,
               newton_iterations=orb.newton_iterations, residual=orb.residual,
               rhs_evaluations=orb.rhs_evaluations, jacobian_evaluations=orb.jacobian_evaluations,
               Lambda_min=orb.Lambda.min(axis=1).tolist(), Lambda_max=orb.Lambda.max(axis=1).tolist(),
               tau_max=abs(orb.tau).max(axis=1).tolist())
    how = (f"Fourier collocation, {orb.modes} harmonics: {orb.newton_iterations} Newton iterations, "
           f"last correction {orb.residual:.2g}" if orb.solver == "collocation" else
           f"shooting: {orb.newton_iterations} Newton iterations, residual {orb.residual:.2g}")
    lines = [f"steady periodic orbit of the reduced model ({params.variant}, eps={args.eps}, "
             f"omega={args.omega}, mobility={args.mobility})",
             f"  delta_x        {orb.delta_x: .8e}   body lengths per period (paper's velocity formula)",
             f"  delta_x_oseen  {orb.delta_x_oseen: .8e}   (exact mean of the sphere velocities)",
             f"  W              {orb.work: .8e}",
             f"  zeta           {orb.zeta: .8e}",
             f"  eta            {orb.eta: .8e}",
             "  |Floquet mult.| " + ", ".join(f"{abs(m):.4g}" for m in orb.floquet_multipliers),
             f"  {how}, {orb.rhs_evaluations} right-hand-side and {orb.jacobian_evaluations} "
             "Jacobian evaluations"]
    if not orb.realisable:
        lines.append("  note: no split of a muscle's rest length keeps its series spring and "
                     "contractile element at positive length on this orbit (realisable: false)")
    emit(out, args.json, lines)
    return 0


def cmd_optimize(args) -> int:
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
    from ..studies.optimize import optimal_frequencies, orbit_metrics, theory_metrics  # scipy: now

    make = orbit_metrics if args.numerical else theory_metrics
    metrics = make(params, forcing, eps, args.convention, args.mobility, args.velocity)
    # One line for the grid, then Brent's refinement counted in the note; nothing for a job
    # under a second (the leading order, or collocation orbits).
    lines = _SlowProgress(args)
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


def add_solver_argument(parser) -> None:
    from ..settings import ORBIT_SOLVERS

    parser.add_argument("--solver", choices=ORBIT_SOLVERS, default=None,
                        help="periodic-orbit solver: Fourier collocation (cost independent of "
                             "omega and of the stiffnesses) or shooting (Newton on the period "
                             f"map, the independent check); default {OrbitSettings().solver}")


#: The commands defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"theory": "leading-order theory: delta_x, W, zeta, eta per eps^2 (passive arm: "
                      "per d2^2, optimal H); stability",
            "ode": "reduced ODE model (or a swimmer file's bead model): steady periodic orbit "
                   "and its metrics",
            "optimize": "optimal actuation frequencies for delta_x, zeta, eta"}


def add_parser(sub, parents) -> None:
    """The parsers of theory, ode and optimize."""
    P = parents
    swimmers = [P.variant, P.params, P.forcing, P.passive]

    p = sub.add_parser("theory", parents=swimmers + [P.mobility, P.json],
                       help=COMMANDS["theory"],
                       description="Leading-order (small eps) theory: the linearised system solved "
                                   "harmonic by harmonic, delta_x and W at order eps^2, eigenvalues "
                                   "and the Routh-Hurwitz test. --variant passive-arm: leading "
                                   "order in the stroke amplitude d2 (delta_x, W per d2^2), the "
                                   "passive arm's relaxation rate kappa and the stiffness H_opt "
                                   "(kappa = 1) that maximises |delta_x|.")
    p.set_defaults(func=cmd_theory)

    p = sub.add_parser("ode", parents=swimmers + [P.swimmer, P.mobility, P.json],
                       help=COMMANDS["ode"],
                       description="The paper's reduced model (eqs. ODEsystem1-5): the steady "
                                   "periodic orbit (Fourier collocation, or shooting), its Floquet "
                                   "multipliers, delta_x (paper's velocity formula and exact mean), "
                                   "W, zeta, eta. --variant passive-arm: the passive arm's one-state "
                                   "ODE, its orbit and Floquet multiplier. --swimmer: the general "
                                   "overdamped bead model of a swimmer file (mjswim.models.beads): "
                                   "displacement and rotation per period (3 numbers each), their "
                                   "norms distance and angle, W, the shape's Floquet multipliers.")
    add_eps_argument(p, help="amplitude of the active tension sigma (> 0): required for the "
                             "muscle variants and for a swimmer file with a muscle arm")
    add_solver_argument(p)
    p.set_defaults(func=cmd_ode)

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
    p.set_defaults(func=cmd_optimize)


def _command_modules():
    """This module (theory, ode, optimize), then the PLUGGED ones that are installed."""
    yield sys.modules[__name__]
    for name in PLUGGED:
        try:
            yield importlib.import_module(f".{name}", __package__)
        except ModuleNotFoundError as err:
            if err.name != f"{__package__}.{name}":
                raise


def build_parser(command: str | None = None) -> Parser:
    """The ``mjswim`` parser.  ``command``: build only that command's parser in full (the
    others get their name and one-line help, all ``mjswim --help`` needs, so that starting a
    command reads no other command's settings); None: every parser in full."""
    parser = Parser(prog="mjswim", description=DESCRIPTION,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    P = None
    for module in _command_modules():
        if command is None or command in module.COMMANDS:
            P = P or parents()
            module.add_parser(sub, P)
            for name in module.COMMANDS:
                if sub.choices[name].get_default("func") is None:
                    sub.choices[name].set_defaults(func=module.run)
        else:
            for name, text in module.COMMANDS.items():
                sub.add_parser(name, help=text, add_help=False)
    parser.commands = sub.choices
    return parser


def _one_line(err: BaseException) -> str:
    return "; ".join(line.strip() for line in str(err).splitlines() if line.strip())


def _stdout_closed() -> bool:
    """True if stdout is a pipe whose reader has gone (``mjswim ... | head``)."""
    import select

    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))
    except (AttributeError, OSError, ValueError):
        return False


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(next((a for a in argv if not a.startswith("-")), ""))
    args, extra = parser.parse_known_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    if extra:
        parser.commands[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    from ..errors import MjswimError
    from ..files import terminate_as_interrupt

    try:
        with terminate_as_interrupt():
            return int(args.func(args) or 0)
    except MjswimError as err:
        print(f"mjswim {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\nmjswim {args.command}: interrupted (no file was left half-written)",
              file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _stdout_closed():
            raise
        # The reader of stdout went away: stop quietly (Python's recipe, docs of SIGPIPE).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())

"""Command-line options shared by every subcommand: PARAMS and FORCING.

Kept free of heavy imports so that ``mjswim --help`` stays instant.
"""

from __future__ import annotations

import argparse
import json
import math
import sys


def add_params_arguments(parser: argparse.ArgumentParser, *, variants=("two-muscle", "muscle-spring")) -> None:
    """Add ``--variant``, PARAMS and FORCING options (defaults: the variant's table)."""
    parser.add_argument("--variant", choices=variants, default="two-muscle",
                        help="swimmer: two muscle arms (Table 1) or muscle + passive spring on "
                             "arm 1 (Table 2); default: %(default)s")
    g = parser.add_argument_group("PARAMS (dimensionless, paper's notation; defaults: the variant's table)")
    g.add_argument("--Js", type=float, help="series stiffness k_s/(omega B) of each muscle (table: 4)")
    g.add_argument("--Jp", type=float, help="parallel stiffness k_p/(omega B) of each muscle (table: 3)")
    g.add_argument("--K", type=float, help="series stiffness k_s/(mu omega l) of each muscle (table: 2)")
    g.add_argument("--H", type=float, help="passive spring h/(mu omega l), muscle-spring only (table: 5)")
    g.add_argument("--alpha", type=float, help="sphere radius over body length a/l (table: 0.1)")
    g.add_argument("--lambda1", type=float, help="rest length of arm 1 over body length (table: 0.5)")
    g.add_argument("--omega", type=float, default=1.0,
                   help="actuation frequency relative to the reference at which Js, Jp, K, H are "
                        "given: those scale as 1/omega (default: 1)")
    f = parser.add_argument_group(
        "FORCING (sigma~_i = a_i sin t* + b_i cos t*; muscle-spring: the active arm is arm 2)")
    f.add_argument("--a1", type=float, help="sin coefficient on arm 1 (table 1: 1)")
    f.add_argument("--b1", type=float, help="cos coefficient on arm 1 (table 1: 0)")
    f.add_argument("--a2", type=float, help="sin coefficient on arm 2 (table 1: 0.25; table 2: 1)")
    f.add_argument("--b2", type=float, help="cos coefficient on arm 2 (table: 0)")
    f.add_argument("--forcing", metavar="FILE",
                   help='JSON {"arm1": [[j, a_j, b_j], ...], "arm2": [...]} (a_j multiplies '
                        "sin(j t*), b_j cos(j t*)); replaces --a1 ... --b2")
    parser.add_argument("--json", action="store_true", help="print JSON for scripts instead of a table")


#: Variants of the MuJoCo commands: the two muscle swimmers and the prescribed stroke.
MUJOCO_VARIANTS = ("two-muscle", "muscle-spring", "prescribed")


def add_mobility_argument(parser) -> None:
    parser.add_argument("--mobility", choices=("oseen", "rpy", "stokes"), default="oseen",
                        help="pair mobility of the force law (default: the paper's oseen)")


def add_mujoco_arguments(parser, *, extrapolated: bool) -> None:
    """Options of a MuJoCo run.  Defaults are None: :mod:`mjswim.simulate` owns the values."""
    run = "the coarsest run" if extrapolated else "the run"
    add_mobility_argument(parser)
    parser.add_argument("--stokes-number", type=float, default=None, dest="stokes_number",
                        help=f"St = m omega / (6 pi mu a) of {run} (default 1e-2)")
    parser.add_argument("--dt", type=float, default=None,
                        help=f"time step of {run}, rounded down to divide 2 pi (default 2 pi / 1000)")
    parser.add_argument("--from-rest", action="store_true",
                        help="start from rest instead of the reduced model's periodic orbit")
    parser.add_argument("--python", action="store_true",
                        help="use the pure-Python hydrodynamic force instead of the engine plugin (slow)")
    parser.add_argument("--ce-fraction", type=float, default=None, dest="ce_fraction",
                        help="contractile element's share of each muscle's rest length (default: "
                             "the middle of the range that keeps every element positive on the "
                             "reduced model's orbit)")


def add_stroke_arguments(parser: argparse.ArgumentParser) -> None:
    """The prescribed stroke L_i = lambda_i + d_i cos(t* + phi_i) (Najafi-Golestanian)."""
    g = parser.add_argument_group("STROKE (prescribed variant only; PARAMS used: --alpha (default 0.05), --lambda1)")
    g.add_argument("--d1", type=float, default=0.05, help="amplitude of arm 1 (body lengths; default %(default)s)")
    g.add_argument("--d2", type=float, default=0.05, help="amplitude of arm 2 (default %(default)s)")
    g.add_argument("--phi1", type=float, default=math.pi / 2, help="phase of arm 1 (default pi/2: arm 1 leads)")
    g.add_argument("--phi2", type=float, default=0.0, help="phase of arm 2 (default %(default)s)")


def stroke_from_args(args):
    from .multibody import Stroke
    from .params import ParameterError

    for name in ("Js", "Jp", "K", "H", "a1", "b1", "a2", "b2", "forcing", "eps"):
        if getattr(args, name, None) is not None:
            raise ParameterError(f"--{name} does not apply to the prescribed swimmer (its arm "
                                 "lengths are prescribed: use --d1 --d2 --phi1 --phi2)")
    return Stroke(alpha=0.05 if args.alpha is None else args.alpha,
                  lambda1=0.5 if args.lambda1 is None else args.lambda1,
                  d=(args.d1, args.d2), phi=(args.phi1, args.phi2))


def swimmer_from_args(args):
    """(params or Stroke, forcing, eps) of a MuJoCo command (``--variant prescribed``: the stroke)."""
    from .params import ParameterError

    if args.variant == "prescribed":
        return stroke_from_args(args), None, 0.0
    if args.eps is None:
        raise ParameterError("--eps is required for the muscle swimmers (the paper's tables use 0.7)")
    return params_from_args(args), forcing_from_args(args), args.eps


def params_from_args(args, variant: str | None = None):
    """The dimensionless parameters at ``args.omega`` (the table, overridden by options)."""
    from .params import Params, preset

    variant = variant or args.variant
    base = preset(variant)
    fields = base.as_dict()
    for name in ("Js", "Jp", "K"):
        value = getattr(args, name, None)
        if value is not None:
            fields[name] = (value, value)
    for name in ("H", "alpha", "lambda1"):
        value = getattr(args, name, None)
        if value is not None:
            fields[name] = value
    if variant == "two-muscle" and getattr(args, "H", None) is not None:
        from .params import ParameterError
        raise ParameterError("--H is the passive spring of the muscle-spring variant; the "
                             "two-muscle swimmer has none (drop --H or use --variant muscle-spring)")
    fields["variant"] = variant
    return Params(**fields).at_frequency(args.omega)


def forcing_from_args(args, variant: str | None = None):
    """The forcing: --forcing FILE, else the table's first harmonic overridden by --a1 ... --b2."""
    from .forcing import Forcing, table_forcing
    from .params import ParameterError

    variant = variant or args.variant
    coeffs = {k: getattr(args, k, None) for k in ("a1", "b1", "a2", "b2")}
    if args.forcing:
        if any(v is not None for v in coeffs.values()):
            raise ParameterError("give either --forcing FILE or --a1/--b1/--a2/--b2, not both")
        forcing = Forcing.from_json(args.forcing)
    else:
        table = table_forcing(variant)
        values = {}
        for arm, (a_name, b_name) in enumerate((("a1", "b1"), ("a2", "b2"))):
            a, b = table.coefficients(1)[arm]
            values[a_name] = coeffs[a_name] if coeffs[a_name] is not None else a
            values[b_name] = coeffs[b_name] if coeffs[b_name] is not None else b
        forcing = Forcing.first_harmonic(**values)
    if variant == "muscle-spring":
        forcing.check_active((1,))
    if not forcing.harmonics:
        raise ParameterError("the forcing is zero on both arms: the swimmer would not move "
                             "(give a non-zero --a1/--b1/--a2/--b2)")
    return forcing


def echo(args, params, forcing, **extra) -> dict:
    """What every JSON output repeats: the inputs that produced it."""
    out = {"variant": params.variant, "omega": args.omega, "params": params.as_dict(),
           "forcing": forcing.as_dict()}
    out.update(extra)
    return out


def emit(data: dict, as_json: bool, table_lines) -> None:
    """Print JSON (``--json``) or a human-readable table."""
    if as_json:
        json.dump(data, sys.stdout, indent=2, default=float)
        sys.stdout.write("\n")
    else:
        for line in table_lines:
            print(line)

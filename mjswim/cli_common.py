"""What every subcommand shares: the parser class, the parent parsers, reading the swimmer,
printing the result.

Parent parsers (:func:`parents`), one per block of options that several commands take:
``variant`` / ``variant_mujoco``, ``params`` (PARAMS), ``forcing`` (FORCING), ``mobility``,
``mujoco_run`` (St, dt, start, force path, ce fraction), ``extrapolation`` (extrapolation,
levels, integrator), ``stroke`` (the prescribed variant) and ``json``.  A command lists the
parents it takes; a new shared option goes into one parent and reaches every command that
lists it.  Defaults and their help texts are read from the settings objects
(:class:`mjswim.settings.RunSettings`, the paper's tables), never written here as literals.

Output paths (``--out``) are checked while the command line is parsed, before any work
(:func:`output_file`, through :func:`mjswim.files.check_output`).

Kept free of heavy imports (no mujoco, scipy or matplotlib) so that ``mjswim --help`` stays
instant.
"""

from __future__ import annotations

import argparse
import math
import sys
from types import SimpleNamespace

from .params import VARIANTS, table1, table2
from .settings import EXTRAPOLATIONS, INTEGRATORS, MOBILITIES, PERIOD, RunSettings

#: Variants of the MuJoCo commands: the two muscle swimmers and the prescribed stroke.
MUJOCO_VARIANTS = VARIANTS + ("prescribed",)

RUN = RunSettings()   # the defaults the help texts quote


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors, ``mjswim CMD: error: MESSAGE``, exit status 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# -- values of options, checked while parsing -----------------------------------------------------

def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def eps_value(text: str) -> float:
    """``--eps``: a finite amplitude > 0.  eps = 0 is refused: with no active tension the
    swimmer stays at rest, so delta_x = W = 0 and the ratios zeta, eta (and MuJoCo's relative
    errors) are undefined."""
    v = _number(text)
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"eps={text} must be a finite amplitude > 0 (the "
                                         "paper's tables use 0.7)")
    if v == 0:
        raise argparse.ArgumentTypeError("eps=0 is no active tension: the swimmer stays at rest "
                                         "and zeta, eta are undefined; give eps > 0")
    return v


def int_at_least(low: int):
    """An option's type: an integer >= ``low``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{v} must be at least {low}")
        return v
    parse.__name__ = f"integer >= {low}"
    return parse


def output_file(*suffixes: str, folder: bool = False):
    """An option's type: an output file (suffix one of ``suffixes``), or with ``folder`` an
    output folder, that can be written (:func:`mjswim.files.check_output`; nothing is made)."""
    def parse(text: str):
        from .files import OutputError, check_output
        try:
            return check_output(text, folder=folder, suffixes=suffixes or None, option="")
        except OutputError as err:
            raise argparse.ArgumentTypeError(str(err)) from None
    parse.__name__ = "output folder" if folder else "output file"
    return parse


# -- parent parsers -------------------------------------------------------------------------------

def _parent() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(add_help=False)


def _variant_parent(variants) -> argparse.ArgumentParser:
    p = _parent()
    extra = "; prescribed: the Najafi-Golestanian stroke" if "prescribed" in variants else ""
    p.add_argument("--variant", choices=variants, default="two-muscle",
                   help="swimmer: two muscle arms (Table 1) or muscle + passive spring on arm 1 "
                        f"(Table 2){extra}; default: %(default)s")
    return p


def _params_parent() -> argparse.ArgumentParser:
    t1, t2 = table1(), table2()
    p = _parent()
    g = p.add_argument_group("PARAMS (dimensionless, paper's notation; defaults: the variant's table)")
    g.add_argument("--Js", type=float,
                   help=f"series stiffness k_s/(omega B) of each muscle (table: {t1.Js[1]:g})")
    g.add_argument("--Jp", type=float,
                   help=f"parallel stiffness k_p/(omega B) of each muscle (table: {t1.Jp[1]:g})")
    g.add_argument("--K", type=float,
                   help=f"series stiffness k_s/(mu omega l) of each muscle (table: {t1.K[1]:g})")
    g.add_argument("--H", type=float,
                   help=f"passive spring h/(mu omega l), muscle-spring only (table: {t2.H:g})")
    g.add_argument("--alpha", type=float,
                   help=f"sphere radius over body length a/l (table: {t1.alpha:g})")
    g.add_argument("--lambda1", type=float,
                   help=f"rest length of arm 1 over body length (table: {t1.lambda1:g})")
    g.add_argument("--omega", type=float, default=1.0,
                   help="actuation frequency relative to the reference at which Js, Jp, K, H are "
                        "given: those scale as 1/omega (default: 1)")
    return p


def _forcing_parent() -> argparse.ArgumentParser:
    from .forcing import table_forcing   # light (numpy only)

    f1, f2 = table_forcing("two-muscle").coefficients(1), table_forcing("muscle-spring").coefficients(1)
    p = _parent()
    f = p.add_argument_group(
        "FORCING (sigma~_i = a_i sin t* + b_i cos t*; muscle-spring: the active arm is arm 2)")
    f.add_argument("--a1", type=float, help=f"sin coefficient on arm 1 (table 1: {f1[0, 0]:g})")
    f.add_argument("--b1", type=float, help=f"cos coefficient on arm 1 (table 1: {f1[0, 1]:g})")
    f.add_argument("--a2", type=float,
                   help=f"sin coefficient on arm 2 (table 1: {f1[1, 0]:g}; table 2: {f2[1, 0]:g})")
    f.add_argument("--b2", type=float, help=f"cos coefficient on arm 2 (table: {f1[1, 1]:g})")
    f.add_argument("--forcing", metavar="FILE",
                   help='JSON {"arm1": [[j, a_j, b_j], ...], "arm2": [...]} (a_j multiplies '
                        "sin(j t*), b_j cos(j t*)); replaces --a1 ... --b2")
    return p


def _mobility_parent() -> argparse.ArgumentParser:
    p = _parent()
    p.add_argument("--mobility", choices=MOBILITIES, default=RUN.mobility,
                   help="pair mobility of the force law (default: the paper's %(default)s)")
    return p


def _mujoco_run_parent() -> argparse.ArgumentParser:
    """Options of a MuJoCo run.  Defaults None: RunSettings owns the values (quoted here)."""
    p = _parent()
    g = p.add_argument_group("MUJOCO RUN")
    g.add_argument("--stokes-number", type=float, default=None, dest="stokes_number",
                   help=f"St = m omega / (6 pi mu a) of the run (the coarsest, when "
                        f"extrapolated; default {RUN.stokes_number:g})")
    g.add_argument("--dt", type=float, default=None,
                   help=f"time step of the run (the coarsest, when extrapolated), rounded down "
                        f"to divide 2 pi (default 2 pi / {round(PERIOD / RUN.timestep)})")
    g.add_argument("--from-rest", action="store_true",
                   help="start from rest instead of the reduced model's periodic orbit")
    g.add_argument("--python", action="store_true",
                   help="use the pure-Python hydrodynamic force instead of the engine plugin (slow)")
    g.add_argument("--ce-fraction", type=float, default=None, dest="ce_fraction",
                   help="contractile element's share of each muscle's rest length (default: "
                        "the middle of the range that keeps every element positive on the "
                        "reduced model's orbit)")
    return p


def _extrapolation_parent() -> argparse.ArgumentParser:
    p = _parent()
    g = p.add_argument_group("EXTRAPOLATION TO St -> 0")
    g.add_argument("--extrapolation", choices=EXTRAPOLATIONS, default=RUN.extrapolation,
                   help="joint: St and dt halved together (default); st: St halved at fixed dt; "
                        "none: one run")
    g.add_argument("--levels", type=int, choices=(2, 3), default=RUN.levels,
                   help="runs in the extrapolation (default %(default)s)")
    g.add_argument("--integrator", choices=INTEGRATORS,
                   help="MuJoCo integrator (default: implicitfast; discrete for prescribed)")
    return p


def _stroke_parent() -> argparse.ArgumentParser:
    """The prescribed stroke L_i = lambda_i + d_i cos(t* + phi_i) (Najafi-Golestanian)."""
    p = _parent()
    g = p.add_argument_group("STROKE (prescribed variant only; PARAMS used: --alpha (default 0.05), --lambda1)")
    g.add_argument("--d1", type=float, default=0.05, help="amplitude of arm 1 (body lengths; default %(default)s)")
    g.add_argument("--d2", type=float, default=0.05, help="amplitude of arm 2 (default %(default)s)")
    g.add_argument("--phi1", type=float, default=math.pi / 2, help="phase of arm 1 (default pi/2: arm 1 leads)")
    g.add_argument("--phi2", type=float, default=0.0, help="phase of arm 2 (default %(default)s)")
    return p


def _json_parent() -> argparse.ArgumentParser:
    p = _parent()
    p.add_argument("--json", action="store_true",
                   help="print JSON for scripts (strict: undefined values are null) instead of a table")
    return p


def parents() -> SimpleNamespace:
    """The shared parent parsers, by name (see the module docstring)."""
    return SimpleNamespace(variant=_variant_parent(VARIANTS),
                           variant_mujoco=_variant_parent(MUJOCO_VARIANTS),
                           params=_params_parent(), forcing=_forcing_parent(),
                           mobility=_mobility_parent(), mujoco_run=_mujoco_run_parent(),
                           extrapolation=_extrapolation_parent(), stroke=_stroke_parent(),
                           json=_json_parent())


def add_eps_argument(parser, *, required: bool = False, help: str) -> None:
    """``--eps``, the amplitude of the active tension: > 0 (see :func:`eps_value`)."""
    parser.add_argument("--eps", type=eps_value, required=required, help=help)


# -- reading the swimmer --------------------------------------------------------------------------

def run_settings(args, **fixed) -> RunSettings:
    """The :class:`RunSettings` of a MuJoCo command: its options over the defaults (checked now,
    before any work).  ``fixed``: values the command sets itself."""
    values = dict(stokes_number=args.stokes_number, timestep=args.dt, mobility=args.mobility,
                  ce_fraction=args.ce_fraction, force_path="python" if args.python else "auto",
                  start="rest" if args.from_rest else "orbit")
    for name in ("extrapolation", "levels", "integrator"):
        if hasattr(args, name):
            values[name] = getattr(args, name)
    values.update(fixed)
    return RUN.replace(**values)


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
    from .params import OVERRIDABLE, preset_with

    return preset_with(variant or args.variant, omega=args.omega,
                       **{name: getattr(args, name, None) for name in OVERRIDABLE})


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


# -- output ---------------------------------------------------------------------------------------

def echo(args, params, forcing, **extra) -> dict:
    """What every JSON output repeats: the inputs that produced it."""
    out = {"variant": params.variant, "omega": args.omega, "params": params.as_dict(),
           "forcing": forcing.as_dict()}
    out.update(extra)
    return out


def emit(data: dict, as_json: bool, table_lines) -> None:
    """Print strict JSON (``--json``: NaN and infinities as null) or a human-readable table."""
    if as_json:
        from .files import json_text
        sys.stdout.write(json_text(data) + "\n")
    else:
        for line in table_lines:
            print(line)

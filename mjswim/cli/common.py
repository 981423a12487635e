"""What every subcommand shares: the parser class, the parent parsers, reading the swimmer,
printing the result.

Parent parsers (:func:`parents`), one per block of options that several commands take:
``variant`` (the paper's swimmers and the passive arm: theory, ode, sweep), ``variant_muscle``
(the paper's two: optimize), ``variant_mujoco`` (also the prescribed stroke), ``params``
(PARAMS), ``forcing`` (FORCING), ``mobility``, ``mujoco_run`` (St, dt, start, force path, ce
fraction), ``extrapolation`` (extrapolation, levels, integrator), ``stroke`` (the prescribed
and passive-arm strokes, MuJoCo commands), ``passive`` (the passive arm's stroke and dashpot,
theory/ode/sweep), ``swimmer`` (``--swimmer NAME|FILE``) and ``json``.  A command lists the
parents it takes; a new shared option goes into one parent and reaches every command that
lists it.  Defaults and their help texts are read from the settings objects
(:class:`mjswim.settings.RunSettings`, the paper's tables,
:class:`mjswim.models.passive_arm.PassiveArmParams`), never written here as literals.

What a command describes (:func:`kind_of`): one of the paper's swimmers (``--variant
two-muscle|muscle-spring``), the prescribed stroke, the passive-arm swimmer (``--variant
passive-arm``) or a swimmer file (``--swimmer``).  Options that do not apply to it are refused
with a message that names what to use instead; options whose default is a value (``--variant``,
``--mobility``, ``--omega``) record that they were given (:func:`given`), so that ``--swimmer``
can refuse ``--variant`` and take the file's mobility unless ``--mobility`` is given.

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

from ..params import VARIANTS, table1, table2
from ..settings import EXTRAPOLATIONS, INTEGRATORS, LAYOUTS, MOBILITIES, PERIOD, RunSettings

#: The 2015 swimmer: arm 1 a passive spring, arm 2's length prescribed (mjswim.models.passive_arm).
PASSIVE_ARM = "passive-arm"
#: Variants of theory, ode and sweep: the paper's two muscle swimmers and the passive arm.
ORBIT_VARIANTS = VARIANTS + (PASSIVE_ARM,)
#: Variants of the MuJoCo commands: those and the prescribed stroke.
MUJOCO_VARIANTS = VARIANTS + ("prescribed", PASSIVE_ARM)

RUN = RunSettings()   # the defaults the help texts quote


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors, ``mjswim CMD: error: MESSAGE``, exit status 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Given(argparse.Action):
    """Store the value and note in ``namespace.given`` that the option was on the command line
    (for options whose default is a value, not None: see :func:`given`)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        namespace.given = set(getattr(namespace, "given", ())) | {self.dest}


def given(args, name: str) -> bool:
    """Whether option ``name`` (its dest) was given: by value for options whose default is None,
    else as recorded by :class:`_Given`."""
    if name in getattr(args, "given", ()):
        return True
    value = getattr(args, name, None)
    return value is not None and value is not False and name not in _VALUE_DEFAULTS


#: Options whose default is a value: only :class:`_Given` knows whether they were given.
_VALUE_DEFAULTS = ("variant", "mobility", "omega")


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
        from ..files import OutputError, check_output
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
    if PASSIVE_ARM in variants:
        extra += ("; passive-arm: the 2015 swimmer, arm 1 a passive spring (--H, --lambda1, "
                  "--damping), arm 2's length prescribed (--d2, --phi2)")
    p.add_argument("--variant", choices=variants, default="two-muscle", action=_Given,
                   help="swimmer: two muscle arms (Table 1) or muscle + passive spring on arm 1 "
                        f"(Table 2){extra}; default: %(default)s")
    return p


def _params_parent() -> argparse.ArgumentParser:
    from ..models.passive_arm import PassiveArmParams   # numpy only
    from ..models.stroke import Stroke

    t1, t2, pa, sd = table1(), table2(), PassiveArmParams(), Stroke()
    p = _parent()
    g = p.add_argument_group("PARAMS (dimensionless, paper's notation; defaults: the variant's table)")
    g.add_argument("--Js", type=float,
                   help=f"series stiffness k_s/(omega B) of each muscle (table: {t1.Js[1]:g})")
    g.add_argument("--Jp", type=float,
                   help=f"parallel stiffness k_p/(omega B) of each muscle (table: {t1.Jp[1]:g})")
    g.add_argument("--K", type=float,
                   help=f"series stiffness k_s/(mu omega l) of each muscle (table: {t1.K[1]:g})")
    g.add_argument("--H", type=float,
                   help=f"passive spring h/(mu omega l), muscle-spring and passive-arm only "
                        f"(table: {t2.H:g}; passive-arm: {pa.H:g})")
    g.add_argument("--alpha", type=float,
                   help=f"sphere radius over body length a/l (table: {t1.alpha:g}; passive-arm: "
                        f"{pa.alpha:g}; prescribed: {sd.alpha:g})")
    g.add_argument("--lambda1", type=float,
                   help=f"rest length of arm 1 over body length (table: {t1.lambda1:g}; "
                        f"passive-arm: {pa.lambda1:g}; prescribed: {sd.lambda1:g})")
    g.add_argument("--omega", type=float, default=1.0, action=_Given,
                   help="actuation frequency relative to the reference at which Js, Jp, K, H are "
                        "given: those scale as 1/omega (default: 1; not for passive-arm or --swimmer)")
    return p


def _forcing_parent() -> argparse.ArgumentParser:
    from ..forcing import table_forcing   # light (numpy only)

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
    p.add_argument("--mobility", choices=MOBILITIES, default=RUN.mobility, action=_Given,
                   help="pair mobility of the force law (default: the paper's %(default)s; "
                        "with --swimmer, the file's)")
    return p


def _mujoco_run_parent(start: bool = True) -> argparse.ArgumentParser:
    """Options of a MuJoCo run.  Defaults None: RunSettings owns the values (quoted here).
    ``start``: offer ``--from-rest`` (not where a command fixes the start)."""
    p = _parent()
    g = p.add_argument_group("MUJOCO RUN")
    g.add_argument("--stokes-number", type=float, default=None, dest="stokes_number",
                   help=f"St = m omega / (6 pi mu a) of the run (the coarsest, when "
                        f"extrapolated; default {RUN.stokes_number:g})")
    g.add_argument("--dt", type=float, default=None,
                   help=f"time step of the run (the coarsest, when extrapolated), rounded down "
                        f"to divide 2 pi (default 2 pi / {round(PERIOD / RUN.timestep)})")
    if start:
        g.add_argument("--from-rest", action="store_true",
                       help="start from rest (the swimmer's configuration, every spring at rest) "
                            "instead of the overdamped periodic orbit")
    g.add_argument("--python", action="store_true",
                   help="use the pure-Python hydrodynamic force instead of the engine plugin (slow)")
    g.add_argument("--ce-fraction", type=float, default=None, dest="ce_fraction",
                   help="contractile element's share of each muscle's rest length (default: "
                        "the middle of the range that keeps every element positive on the "
                        "overdamped orbit)")
    g.add_argument("--layout", choices=LAYOUTS, default=None,
                   help="joint layout of the model: line (one slide joint per sphere, for a "
                        "swimmer on a coordinate line in free space), space (three per sphere), "
                        f"auto (line where it holds; default {RUN.layout})")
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


def _stroke_parent(prescribed: bool = True) -> argparse.ArgumentParser:
    """The prescribed stroke L_i = lambda_i + d_i cos(t* + phi_i) (Najafi-Golestanian) and the
    passive arm's (arm 2 only, plus arm 1's dashpot); ``prescribed`` False: the passive arm's
    options only (theory, ode, sweep).  Defaults None: each variant has its own."""
    from ..models.passive_arm import PassiveArmParams   # numpy only
    from ..models.stroke import Stroke

    pa, st = PassiveArmParams(), Stroke()
    sd = dict(d1=st.d[0], d2=st.d[1], phi1=st.phi[0], phi2=st.phi[1])
    p = _parent()
    if prescribed:
        g = p.add_argument_group(
            "STROKE (prescribed: --d1 --d2 --phi1 --phi2, PARAMS used: --alpha, --lambda1; "
            "passive-arm: --d2 --phi2 --damping, with --H --alpha --lambda1)")
        g.add_argument("--d1", type=float, help=f"amplitude of arm 1 (body lengths; prescribed "
                                                f"only; default {sd['d1']:g})")
        both = " (prescribed: default {p:g}; passive-arm: {a:g})"
    else:
        g = p.add_argument_group("PASSIVE ARM (--variant passive-arm: arm 2's stroke, "
                                 "L2 = lambda2 + d2 cos(t* + phi2), and arm 1's dashpot)")
        both = " (default {a:g})"
    g.add_argument("--d2", type=float, help="amplitude of arm 2, body lengths"
                                            + both.format(p=sd["d2"], a=pa.d2))
    if prescribed:
        g.add_argument("--phi1", type=float, help="phase of arm 1 (prescribed only; default pi/2: "
                                                  "arm 1 leads)")
    g.add_argument("--phi2", type=float, help="phase of arm 2, radians"
                                              + both.format(p=sd["phi2"], a=pa.phi2))
    g.add_argument("--damping", type=float,
                   help=f"dashpot of the passive arm, b/(mu l): its tension is H (L1 - lambda1) + "
                        f"damping L1' (passive-arm only; default {pa.damping:g})")
    return p


def _swimmer_parent() -> argparse.ArgumentParser:
    from ..swimmers import example_names   # numpy only

    p = _parent()
    p.add_argument("--swimmer", metavar="NAME|FILE",
                   help="a bead swimmer file (JSON: spheres and prescribed, spring and muscle "
                        "arms; see mjswim.swimmers) or a shipped example: "
                        f"{', '.join(example_names())}; replaces --variant, PARAMS and FORCING "
                        "(--eps scales every muscle's forcing, needed only when the file has a "
                        "muscle; --mobility overrides the file's)")
    return p


def _json_parent() -> argparse.ArgumentParser:
    p = _parent()
    p.add_argument("--json", action="store_true",
                   help="print JSON for scripts (strict: undefined values are null) instead of a table")
    return p


def parents() -> SimpleNamespace:
    """The shared parent parsers, by name (see the module docstring)."""
    return SimpleNamespace(variant=_variant_parent(ORBIT_VARIANTS),
                           variant_muscle=_variant_parent(VARIANTS),
                           variant_mujoco=_variant_parent(MUJOCO_VARIANTS),
                           params=_params_parent(), forcing=_forcing_parent(),
                           mobility=_mobility_parent(), mujoco_run=_mujoco_run_parent(),
                           mujoco_run_from_file=_mujoco_run_parent(start=False),
                           extrapolation=_extrapolation_parent(), stroke=_stroke_parent(),
                           passive=_stroke_parent(prescribed=False), swimmer=_swimmer_parent(),
                           json=_json_parent())


def add_eps_argument(parser, *, required: bool = False, help: str) -> None:
    """``--eps``, the amplitude of the active tension: > 0 (see :func:`eps_value`)."""
    parser.add_argument("--eps", type=eps_value, required=required, help=help)


# -- reading the swimmer --------------------------------------------------------------------------

def run_settings(args, *, case=None, **fixed) -> RunSettings:
    """The :class:`RunSettings` of a MuJoCo command: its options over the defaults (checked now,
    before any work).  ``fixed``: values the command sets itself; ``case``: the swimmer, for the
    options that apply only to some (``--ce-fraction`` needs a muscle)."""
    from ..errors import ParameterError

    if case is not None and args.ce_fraction is not None and not case.spec.muscles:
        raise ParameterError("--ce-fraction does not apply: this swimmer has no muscle arm; "
                             "drop --ce-fraction")
    values = dict(stokes_number=args.stokes_number, timestep=args.dt,
                  mobility=args.mobility if given(args, "mobility") else None,
                  ce_fraction=args.ce_fraction, force_path="python" if args.python else "auto",
                  start="rest" if getattr(args, "from_rest", False) else "orbit", layout=getattr(args, "layout", None))
    for name in ("extrapolation", "levels", "integrator"):
        if hasattr(args, name):
            values[name] = getattr(args, name)
    values.update(fixed)
    return RUN.replace(**values)


def _refuse(args, names, why: str) -> None:
    """A one-line error for the first of ``names`` that was given: ``--NAME why``."""
    from ..errors import ParameterError

    for name in names:
        if given(args, name):
            raise ParameterError(f"--{name.replace('_', '-')} {why}")


_MUSCLE = ("Js", "Jp", "K", "a1", "b1", "a2", "b2", "forcing")
_PARAMS = ("Js", "Jp", "K", "H", "alpha", "lambda1", "omega")
_FORCING = ("a1", "b1", "a2", "b2", "forcing")
_STROKE = ("d1", "d2", "phi1", "phi2", "damping")


def kind_of(args) -> str:
    """What the command line describes: ``"file"`` (``--swimmer``), ``"passive-arm"``,
    ``"prescribed"`` or ``"muscle"`` (the paper's two swimmers), with the options that do not
    apply to it refused (one line naming what to use instead)."""
    from ..errors import ParameterError

    if getattr(args, "swimmer", None) is not None:
        if given(args, "variant"):
            raise ParameterError("give either --swimmer or --variant, not both: a swimmer file "
                                 "describes the whole swimmer")
        _refuse(args, _PARAMS, "does not apply to --swimmer: the file gives every sphere and arm "
                               "(edit it, or sweep one of its fields: mjswim sweep --swimmer FILE "
                               "--param 'arms[0].stiffness=1:9:5')")
        _refuse(args, _FORCING, "does not apply to --swimmer: each muscle's forcing is in the "
                                "file (--eps scales them all)")
        _refuse(args, _STROKE, "does not apply to --swimmer: each prescribed arm's amplitude and "
                               "phase, and each spring's damping, are in the file")
        return "file"
    variant = args.variant
    if variant == PASSIVE_ARM:
        _refuse(args, _MUSCLE, "does not apply to --variant passive-arm (arm 1 is a passive "
                               "spring, arm 2's length is prescribed: use --H, --lambda1, "
                               "--alpha, --damping, --d2, --phi2)")
        _refuse(args, ("eps",), "does not apply to --variant passive-arm: its stroke amplitude "
                                "is --d2 (there is no eps)")
        _refuse(args, ("d1", "phi1"), "does not apply to --variant passive-arm: arm 1 is the "
                                      "passive spring (arm 2's stroke: --d2, --phi2)")
        _refuse(args, ("omega",), "does not apply to --variant passive-arm: give --H at the "
                                  "frequency you mean (H = h/(mu omega l); damping = b/(mu l) "
                                  "does not depend on it)")
        return PASSIVE_ARM
    if variant == "prescribed":
        _refuse(args, _MUSCLE + ("H", "eps"), "does not apply to the prescribed swimmer (its arm "
                                              "lengths are prescribed: use --d1 --d2 --phi1 --phi2)")
        _refuse(args, ("damping",), "does not apply to the prescribed swimmer: it has no passive "
                                    "arm (--variant passive-arm has one)")
        return "prescribed"
    _refuse(args, ("d1", "d2", "phi1", "phi2"), "applies to --variant prescribed or passive-arm "
                                                "only (the muscle swimmers are driven by FORCING: "
                                                "--a1 ... --b2, or --forcing FILE)")
    _refuse(args, ("damping",), "applies to --variant passive-arm only (the muscle-spring "
                                "swimmer's spring has no dashpot)")
    return "muscle"


def stroke_from_args(args):
    """The prescribed stroke (``--variant prescribed``): its defaults, overridden by --alpha,
    --lambda1, --d1, --d2, --phi1, --phi2."""
    from ..models.stroke import Stroke

    sd = Stroke()

    def value(name, default):
        v = getattr(args, name, None)
        return default if v is None else v

    return Stroke(alpha=value("alpha", sd.alpha), lambda1=value("lambda1", sd.lambda1),
                  d=(value("d1", sd.d[0]), value("d2", sd.d[1])),
                  phi=(value("phi1", sd.phi[0]), value("phi2", sd.phi[1])))


def passive_from_args(args):
    """The passive-arm swimmer (:class:`mjswim.models.passive_arm.PassiveArmParams`): its defaults,
    overridden by --alpha, --lambda1, --H, --damping, --d2, --phi2."""
    from ..models.passive_arm import PassiveArmParams

    names = ("alpha", "lambda1", "H", "damping", "d2", "phi2")
    return PassiveArmParams(**{n: getattr(args, n) for n in names
                               if getattr(args, n, None) is not None})


def case_from_args(args, kind: str | None = None):
    """The swimmer the command line describes, as a :class:`mjswim.cases.Case` (its spec under
    ``--mobility`` where given, else the file's or the paper's Oseen; eps where it has a
    muscle), the options that do not apply refused first (:func:`kind_of`)."""
    from .. import cases
    from ..errors import ParameterError
    from ..swimmers import load_swimmer

    kind = kind or kind_of(args)
    mobility = args.mobility if given(args, "mobility") else None
    if kind == "file":
        spec = load_swimmer(args.swimmer)
        return cases.file_case(spec.with_mobility(mobility), getattr(args, "eps", None))
    if kind == PASSIVE_ARM:
        return cases.passive_arm_case(passive_from_args(args), mobility or "oseen")
    if kind == "prescribed":
        return cases.stroke_case(stroke_from_args(args), mobility or "oseen", args.omega)
    if args.eps is None:
        raise ParameterError("--eps is required for the muscle swimmers (the paper's tables use 0.7)")
    return cases.paper_case(params_from_args(args), forcing_from_args(args), args.eps,
                            mobility or "oseen", args.omega)


def params_from_args(args, variant: str | None = None):
    """The dimensionless parameters at ``args.omega`` (the table, overridden by options)."""
    from ..params import OVERRIDABLE, preset_with

    return preset_with(variant or args.variant, omega=args.omega,
                       **{name: getattr(args, name, None) for name in OVERRIDABLE})


def forcing_from_args(args, variant: str | None = None):
    """The forcing: --forcing FILE, else the table's first harmonic overridden by --a1 ... --b2."""
    from ..forcing import Forcing, table_forcing
    from ..params import ParameterError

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


def emit(data: dict, as_json: bool, table_lines, indent: int | None = 2) -> None:
    """Print strict JSON (``--json``: NaN and infinities as null; ``indent`` None: one line)
    or a human-readable table."""
    if as_json:
        from ..files import json_text
        sys.stdout.write(json_text(data, indent=indent) + "\n")
    else:
        for line in table_lines:
            print(line)

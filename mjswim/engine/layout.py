"""The one table that the C engine plugins of mjswim and Python agree on.

Plugin names, their config attributes, the layout of the plugin state, the error codes and
their messages, the mobility and solver codes, the cg solver's constants: defined here once.
:func:`layout_header` writes the table as the C header ``mjswim_layout.h`` that the build
(:mod:`mjswim.engine.library`) compiles in, and the library reports a digest of it, which
loading checks.  The plugins themselves, their configuration and the C loop are described in
:mod:`mjswim.engine.plugin`.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass

from ..errors import HydroError, MjswimError, SimulationError
from ..settings import MOBILITIES, WALL_MOBILITIES

# -- the table -----------------------------------------------------------------------------------

HYDRO = "mjswim.hydro"
SIGNAL = "mjswim.signal"
HILL = "mjswim.hill"
BEND = "mjswim.bend"
PLUGINS = (HYDRO, SIGNAL, HILL, BEND)

ATTRIBUTES: dict[str, tuple[str, ...]] = {
    # bodies: names of the N sphere bodies; radius, damping: one number or N; viscosity: mu;
    # mobility: one of MOBILITIES; nodes: triples "cejoint bodyA bodyB" of muscle nodes;
    # solver: one of SOLVERS (default auto).
    HYDRO: ("bodies", "radius", "viscosity", "mobility", "damping", "nodes", "solver"),
    # force = c0 + sum_j a_j sin(j omega t) + b_j cos(j omega t); harmonics: "j a_j b_j ...".
    SIGNAL: ("c0", "omega", "harmonics"),
    # tau = K (L - c - s0), act_dot = c' = (tau - sigma(t) - kp (c - c0)) / B, force = -tau;
    # sigma(t) = sigma0 + sum_j a_j sin(j omega t) + b_j cos(j omega t), "j a_j b_j ...".
    HILL: ("K", "kp", "B", "s0", "c0", "omega", "sigma0", "sigma_harmonics"),
    # bodies: names of the sphere bodies; bends: triples "i j k" of indices into bodies (the
    # bend at j, between the directions to i and k); stiffness: k_b, one number or one per bend.
    BEND: ("bodies", "bends", "stiffness"),
}

STATE_FIELDS = ("code", "time", "i", "j", "value")
"""Layout of the plugin state of ``mjswim.hydro`` and ``mjswim.hill``: the first error, if any
(``code`` 0: none).  ``mjswim.signal`` and ``mjswim.bend`` have no state."""
NSTATE = {HYDRO: len(STATE_FIELDS), SIGNAL: 0, HILL: len(STATE_FIELDS), BEND: 0}

MOBILITY_CODES = {name: k for k, name in enumerate(MOBILITIES)}
"""The mobility models by the code the C uses for them (the order of settings.MOBILITIES)."""

SOLVERS = ("auto", "cholesky", "cg")
"""How ``mjswim.hydro`` solves ``M y = v`` off the collinear path (which factorises its N x N
system every step; stokes, M diagonal, divides).  ``cholesky``: M factorised every step,
(3N)^3 / 6 multiply-adds, its pivots the definiteness check.  ``cg``: conjugate gradients on M,
(3N)^2 per iteration, preconditioned by the factor of M at a reference configuration kept in the
plugin state (:data:`HYDRO_CG_FIELDS`) and renewed, with an exact solve, where the spheres have
moved :data:`CG_REFERENCE_SHIFT` radii from it; to the residual :data:`CG_TOLERANCE`.  For the
mobilities of :data:`CG_DEFINITE`, positive definite wherever the spheres do not overlap (and,
above a wall, stay above it), which is checked every step; for the others (oseen, oseen-wall)
every step that iterates carries a certificate that M is positive definite there
(:data:`CG_CERTIFIED`), and a step without one renews: the pivots of its factorisation then
decide, as under ``cholesky``.  Not for stokes (which divides).  ``auto``: cg from
:data:`CG_MIN_SPHERES` spheres on, cholesky otherwise."""
SOLVER_CODES = {name: k for k, name in enumerate(SOLVERS)}

CG_MIN_SPHERES = 20
"""From this many spheres on, ``solver="auto"`` takes cg (every mobility but stokes).  Measured:
a whole mj_step with cg over one that factorises, on a chain whose spheres move a radius across
it every period (the reference renewed 20 times a period), rpy 1.07 at N = 10, 0.82 at 20, 0.68
at 30, 0.35 at 60, 0.22 at 120; oseen, whose certificate holds along that chain (the same
renewals), 1.14, 0.93, 0.75, 0.32, 0.19."""

CG_TOLERANCE = 1e-10
"""cg stops at ``|r|_D^-1 <= CG_TOLERANCE |v|_D^-1``: the residual ``r = v - M y`` weighted by
the isolated drag, ``|r|_D^-1 = sqrt(r^T D^-1 r)`` with ``D = diag(1 / (6 pi mu a_i))`` the
isolated mobility.  That bounds the relative error of the
hydrodynamic force ``f = M^-1 v`` in the norm of the power it dissipates, ``|f|_M = sqrt(f^T M f)
= sqrt(f . v)``, by ``sqrt(cond(D^-1 M)) CG_TOLERANCE`` (1.8e-10 for 200 spheres 10 radii apart
on a line, 5.3e-10 for 200 in a cloud 3 radii apart).

Why 1e-10, tied to the time step's own error: a step of a first-order integrator holds the force
of its start over the whole step, a relative error of about ``omega dt`` (1e-3 to 1e-2 in
mjswim's runs), and the runs' extrapolation in dt then leaves ~1e-6 of a result.  The solve's
error does not extrapolate away (its size jumps with the iteration count rather than varying
smoothly with dt), so it is held four orders of magnitude below what the extrapolation leaves;
and far above round-off (the exact solve errs by ~1e-14 cond), so that the recurrence's drift
from the true residual never decides the stop.  A decade costs at most about one iteration, and
a fraction of one near the reference (where each iteration gains five decades or more)."""

CG_REFERENCE_SHIFT = 0.5
"""The reference configuration is renewed (M factorised there, the step solved exactly) when a
sphere has moved this many of its radii from its reference position, less the spheres' mean
displacement (a translation leaves M as it is), or when cg does not reach the tolerance in
:data:`CG_MAX_ITERATIONS`.  Measured at 120 spheres moving a radius a period: 0.1 radii renews
82 times a period (cg 0.27 of a factorisation per step), 0.25: 35 (0.16), 0.5: 18 (0.18, 3.9
iterations a step), 1.0: 9 (0.22, 4.5 iterations); 0.5 because a renewal's cost grows as N^3
and an iteration's as N^2."""

CG_MAX_ITERATIONS = 30
"""Iterations after which cg gives up and the step renews the reference instead (2 to 5 are
needed in a run; 10 to 15 where spheres near contact have moved half a radius apart since the
reference, the worst the renewal rule allows)."""

CG_DEFINITE = ("rpy", "rpy-wall")
"""The mobilities that are positive definite in every configuration the checks admit: rpy for
separated spheres (Zuk et al., J. Fluid Mech. 741, R5, 2014), rpy-wall for separated spheres
above the wall (the average of Blake's tensor over both spheres' surfaces,
:func:`mjswim.hydro.wall_image_blocks`).  cg solves them without a certificate."""

CG_CERTIFIED = ("oseen", "oseen-wall")
"""The mobilities whose definiteness depends on the configuration; under cg a step iterates only
where a certificate shows M positive definite, and otherwise renews its reference, whose
factorisation reports INDEFINITE at the same row with the same pivot as ``solver="cholesky"``
would at that state.

The certificate, with ``D = diag(1 / (6 pi mu a_i))`` (the isolated mobility) and
``K = D^-1/2 M D^-1/2``: at each renewal, after the factorisation of ``M_ref`` (the step's exact
solve and the preconditioner), an estimate ``theta >= lambda_min(K_ref)`` by
:data:`CG_ESTIMATE_ITERATIONS` inverse iterations with that factor, and ``M_ref - sigma D``
factorised for ``sigma = theta`` times each of :data:`CG_MARGIN_FRACTIONS` in turn: the first
whose pivots all pass proves ``lambda_min(K_ref) > sigma`` (none: ``sigma = 0``).  At a later step
``E = M - M_ref``, and by Weyl's inequality and the row-sum bound ``||D^-1/2 E D^-1/2||_2 <=
max_r sum_c |E_rc| / sqrt(D_r D_c)``, ``lambda_min(K) > sigma - that sum``; the step iterates
only where the sum is below ``sigma`` less :data:`CG_ROUNDING` ``(3N)^2 eps``, an allowance for
the rounding of the sum and of the shifted factorisation (backward error about ``(3N)^2 eps`` in
K) that also covers Demmel's condition under which the factorisation of M itself succeeds
(``lambda_min > 3N gamma_3N+1``).  So a certified M is one whose factorisation passes.  A step
without a certificate factorises M at its own configuration: as a new reference where the old
one had a certificate to give (``sigma > 0``), else (near a loss of definiteness, where no
reference certifies much) as ``solver="cholesky"`` does, keeping the reference until
:data:`CG_REFERENCE_SHIFT` renews it.  Either way its pivots decide and report, so cg records
INDEFINITE exactly where ``cholesky`` does, with the same row and pivot.

Why not let cg find out (``p^T M p <= 0``, or no convergence): cg on an indefinite M can
converge without meeting the negative curvature, wherever v has little of the directions
concerned (a chain sedimenting as a whole is orthogonal to the modes that lose definiteness in
it), and at v = 0 it has nothing to meet; the factorisation would still refuse the state.

``M_ref`` is kept in single precision (half the bytes to read), its rounding allowed for: the
sum of ``|fl(M_ref) - M_ref|`` over a row is at most ``FLT_EPSILON / 2`` of that of ``|M_ref|``,
``rho`` (the largest, computed at the renewal in double), so the allowance grows by
``FLT_EPSILON rho`` (2e-6 in a cloud of 200 against sigma ~ 0.2).

The sum costs one pass over M and ``M_ref`` a step (about half a cg iteration); a renewal two
factorisations and four solves instead of one factorisation.  Measured: along a chain of 60 to
200 spheres 3.5 radii apart stirred by a radius, the sum stays below 0.12 within the renewal
distance while sigma is 0.22 (theta 0.44), so renewals are those of :data:`CG_REFERENCE_SHIFT`;
in clouds 3 radii apart the sum reaches sigma where the spheres have moved 0.05 (N = 200) to 0.4
(N = 30) radii apart incoherently."""

CG_MARGIN_FRACTIONS = (0.5, 1.0 / 8.0)
"""The shifts ``sigma / theta`` a renewal tries for the certificate (:data:`CG_CERTIFIED`), in
order: half the estimate leaves room for an estimate up to twice the smallest eigenvalue."""

CG_ESTIMATE_ITERATIONS = 4
"""Inverse iterations (each a solve with the reference factor, (3N)^2) for ``theta``, from a fixed
pseudo-random start (so that sigma is a function of ``x_ref`` alone).  Measured theta /
lambda_min after 4: 1.2 to 1.4 in clouds and chains of 20 to 200 spheres, 1.0 to 1.2 in
near-contact clouds; the first shift then passes."""

CG_ROUNDING = 8.0
"""The certificate's rounding allowance, in units of ``(3N)^2 eps`` (:data:`CG_CERTIFIED`)."""

HYDRO_CG_FIELDS = ("reference", "iterations")
"""The plugin state of an ``mjswim.hydro`` instance that solves by cg, after its error record
(:data:`STATE_FIELDS`): ``reference`` (1 if ``x_ref`` holds the configuration whose mobility
preconditions the solve, 0 after a reset), ``iterations`` (of the last solve; 0 where it
factorised, or where v = 0), then ``x_ref``, the N reference centres (3N).  The force is thus a
function of the state mj_getState returns, like every other force: a run restarted from a state
gives the same bits however its mjData was used before."""


@dataclass(frozen=True)
class ErrorCode:
    """One entry of the error table of the plugin state.

    ``template`` is formatted with the state's fields (``time``, ``i``, ``j``, ``value``) and,
    for code 1, ``vector`` (``qpos`` for j = 0, ``qvel`` for j = 1).  ``error`` is the exception
    type a runner should raise for it.
    """

    code: int
    name: str
    meaning: str
    template: str
    error: type[MjswimError]

    def message(self, time: float, i: int, j: int, value: float) -> str:
        vector = {0: "qpos", 1: "qvel"}.get(j, "state")
        return self.template.format(time=time, i=i, j=j, value=value, vector=vector)


ERRORS: dict[int, ErrorCode] = {e.code: e for e in (
    ErrorCode(0, "OK", "no error", "no error", MjswimError),
    ErrorCode(1, "NONFINITE", "qpos[i] (j = 0) or qvel[i] (j = 1) is not finite; value: it",
              "t={time:.6g}: {vector}[{i}] = {value} is not finite: the integration diverged; "
              "reduce the timestep", SimulationError),
    ErrorCode(2, "OVERLAP", "spheres i and j overlap, |x_j - x_i| <= a_i + a_j; value: their "
              "distance",
              "t={time:.6g}: spheres {i} and {j} overlap (centres {value:.6g} apart, less than the "
              "sum of their radii). The mobility relations hold only for separated spheres; "
              "reduce the stroke or forcing amplitude, or the radii", HydroError),
    ErrorCode(3, "INDEFINITE", "the mobility is not positive definite: Cholesky pivot of "
              "sphere i, row j of M; value: the pivot",
              "t={time:.6g}: the mobility matrix is not positive definite (Cholesky pivot "
              "{value:.3g} at sphere {i}): the spheres are too close for this mobility model; "
              "reduce the amplitude or the radii, or use mobility rpy", HydroError),
    ErrorCode(4, "CE_LENGTH", "the contractile element of muscle i (hydro: node i; hill: "
              "actuator i) has length <= 0; value: the length",
              "t={time:.6g}: the contractile element of muscle {i} has length {value:.6g} <= 0: "
              "reduce the forcing, or move the rest-length split towards the contractile "
              "element (an mjswim.hill actuator's act is its CE length and starts at 0: set it "
              "to c0, e.g. with a keyframe)", SimulationError),
    ErrorCode(5, "SERIES_LENGTH", "the series spring of muscle i (hydro: node i; hill: actuator "
              "i) has length <= 0; value: the length",
              "t={time:.6g}: the series spring of muscle {i} has length {value:.6g} <= 0: reduce "
              "the forcing, or move the rest-length split towards the series spring",
              SimulationError),
    ErrorCode(6, "UNSTABLE", "sphere i moves more than its radius in one step; value: |v_i| dt",
              "t={time:.6g}: sphere {i} moves {value:.3g} in one step, more than its radius: the "
              "integration is unstable (not physics); reduce the timestep", SimulationError),
    ErrorCode(7, "WALL", "sphere i touches or crosses the wall z = 0 of a wall mobility, "
              "z_i <= a_i; value: the height z_i of its centre",
              "t={time:.6g}: sphere {i} touched the wall (centre {value:.6g} above it, not more "
              "than its radius): the mobility above a wall holds only for spheres in the fluid "
              "z > 0; reduce the stroke or forcing amplitude, or start the spheres higher",
              HydroError),
)}


def code(name: str) -> int:
    """The error code called ``name`` in :data:`ERRORS` (e.g. ``code("OVERLAP")``)."""
    for c, entry in ERRORS.items():
        if entry.name == name:
            return c
    raise KeyError(f"no error code named {name!r}: the names are "
                   f"{', '.join(e.name for e in ERRORS.values())}")


def _macro(name: str) -> str:
    """``name`` as part of a C macro name: upper case, every character that cannot be in one
    ("." of a plugin name, "-" of a mobility such as ``rpy-wall``) an underscore."""
    return re.sub(r"[^0-9A-Za-z_]", "_", name).upper()


def _membership(macro: str, names) -> str:
    """A C macro ``macro(m)``: 1 where the mobility code m is one of ``names``."""
    terms = " || ".join(f"(m) == MJSWIM_MOBILITY_{_macro(n)}" for n in names) or "0"
    return f"#define {macro}(m) ({terms})"


def layout_header() -> str:
    """The C header ``mjswim_layout.h`` generated from the table above."""
    lines = ["/* mjswim_layout.h: generated by mjswim.engine.layout.layout_header() from the table in",
             " * mjswim/engine/layout.py; the build writes it, do not edit. */",
             "#ifndef MJSWIM_LAYOUT_H_", "#define MJSWIM_LAYOUT_H_", ""]
    for plugin in PLUGINS:
        key = _macro(plugin.split(".")[1])
        attrs = ATTRIBUTES[plugin]
        lines.append(f'#define MJSWIM_{key}_NAME "{plugin}"')
        lines.append(f"#define MJSWIM_{key}_NSTATE {NSTATE[plugin]}")
        lines.append(f"#define MJSWIM_{key}_NATTRIBUTE {len(attrs)}")
        lines.append(f"#define MJSWIM_{key}_ATTRIBUTES " + ", ".join(f'"{a}"' for a in attrs))
        lines += [f"#define MJSWIM_{key}_{_macro(a)} {k}" for k, a in enumerate(attrs)]
        lines.append("")
    lines += [f"#define MJSWIM_STATE_{_macro(f)} {k}" for k, f in enumerate(STATE_FIELDS)]
    lines += [f"#define MJSWIM_HYDRO_STATE_{_macro(f)} {len(STATE_FIELDS) + k}"
              for k, f in enumerate(HYDRO_CG_FIELDS)]
    lines.append(f"#define MJSWIM_HYDRO_STATE_XREF {len(STATE_FIELDS) + len(HYDRO_CG_FIELDS)}")
    lines.append(f"#define MJSWIM_HYDRO_NCG {len(HYDRO_CG_FIELDS)}")
    lines.append("")
    lines += [f"#define MJSWIM_ERR_{e.name} {e.code}  /* {e.meaning} */" for e in ERRORS.values()]
    lines.append("")
    lines += [f"#define MJSWIM_MOBILITY_{_macro(name)} {code}"
              for name, code in MOBILITY_CODES.items()]
    lines.append(f"#define MJSWIM_NMOBILITY {len(MOBILITY_CODES)}")
    lines.append("#define MJSWIM_MOBILITY_NAMES " + ", ".join(f'"{n}"' for n in MOBILITY_CODES))
    lines.append("")
    lines += [f"#define MJSWIM_SOLVER_{_macro(name)} {code}" for name, code in SOLVER_CODES.items()]
    lines.append(f"#define MJSWIM_NSOLVER {len(SOLVER_CODES)}")
    lines.append("#define MJSWIM_SOLVER_NAMES " + ", ".join(f'"{n}"' for n in SOLVER_CODES))
    lines.append(f"#define MJSWIM_CG_MIN_SPHERES {CG_MIN_SPHERES}")
    lines.append(f"#define MJSWIM_CG_TOLERANCE {CG_TOLERANCE!r}")
    lines.append(f"#define MJSWIM_CG_REFERENCE_SHIFT {CG_REFERENCE_SHIFT!r}")
    lines.append(f"#define MJSWIM_CG_MAX_ITERATIONS {CG_MAX_ITERATIONS}")
    lines.append(f"#define MJSWIM_CG_ESTIMATE_ITERATIONS {CG_ESTIMATE_ITERATIONS}")
    lines.append(f"#define MJSWIM_CG_ROUNDING {CG_ROUNDING!r}")
    lines.append(f"#define MJSWIM_CG_NMARGIN {len(CG_MARGIN_FRACTIONS)}")
    lines.append("#define MJSWIM_CG_MARGIN_FRACTIONS "
                 + ", ".join(repr(float(f)) for f in CG_MARGIN_FRACTIONS))
    lines.append(_membership("MJSWIM_IS_WALL", WALL_MOBILITIES))
    lines.append(_membership("MJSWIM_CG_DEFINITE", CG_DEFINITE))
    lines.append(_membership("MJSWIM_CG_CERTIFIED", CG_CERTIFIED))
    lines.append("")
    macros = [ln.split()[1] for ln in lines if ln.startswith("#define ")]
    twice = sorted({name for name in macros if macros.count(name) > 1})
    if twice:
        raise ValueError(f"two entries of the table give the C macro {twice[0]}: rename one")
    body = "\n".join(lines)
    digest = hashlib.sha256(body.encode()).hexdigest()[:16]
    return body + f'#define MJSWIM_LAYOUT_DIGEST "{digest}"\n\n#endif  /* MJSWIM_LAYOUT_H_ */\n'


def layout_digest() -> str:
    """The digest of the table that a library built from it reports."""
    return layout_header().split('MJSWIM_LAYOUT_DIGEST "')[1].split('"')[0]

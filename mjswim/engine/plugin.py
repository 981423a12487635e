"""The MuJoCo engine plugins of mjswim: their one table of names and numbers, build and load.

The C library in ``mjswim/engine/native/`` (laid out as MuJoCo's own ``plugin/`` folder: what the
plugins share in ``common.h`` / ``common.c``, one file per plugin, the registration in
``mjswim_plugin.c``) registers four plugins, each configured per instance in the MJCF and
keeping everything it computes in the ``mjData`` it is stepping (so two runs in two threads, or
many ``mjData`` of one model in ``mujoco.rollout``, never see each other):

* ``mjswim.hydro`` (passive force, ``hydro.c``): the hydrodynamic force on N spheres in 3D,
  :func:`mjswim.hydro.drag_forces` plus ``b0_i v_i`` (the part of the isolated drag the model
  carries as implicit joint damping), with the admissibility checks of :data:`ERRORS`;
* ``mjswim.signal`` (actuator, ``signal.c``): a Fourier series in time, the active tension
  ``sigma(t) = eps sigma~(t)`` of :class:`mjswim.forcing.Forcing` or a servo's feed-forward;
* ``mjswim.hill`` (actuator with one activation, the contractile-element length; ``hill.c``): the
  paper's Hill muscle on a tendon (eqs. ODE3-ODE4);
* ``mjswim.bend`` (passive force, ``bend.c``): bending springs at spheres, energy
  ``k_b (1 + cos theta)`` per triple of spheres, :meth:`mjswim.swimmers.BendSpec.forces`.

The library also exports ``mjswim_run`` (``run.c``), a whole run of ``mj_step`` with the runner's
checks in one C call, which :func:`run_chunks` wraps.

Everything the C code and Python must agree on (plugin names, config attributes, the layout of
the plugin state, error codes, mobility codes, the cg solver's constants) is defined here once;
:func:`layout_header` writes it as the C header ``mjswim_layout.h`` that the build compiles in,
and the library reports a digest of that table which :func:`load` checks.

The library is compiled at run time with the system C compiler against the headers of the
installed ``mujoco`` wheel and linked to that wheel's ``libmujoco`` (the ABI is exact-version:
a library built for another MuJoCo refuses to register its plugins), into a per-user cache keyed
by a hash of everything that goes into it.  :func:`load` registers it once per process with
``mujoco.mj_loadPluginLibrary``.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from ..errors import HydroError, MjswimError, ParameterError, PluginUnavailable, SimulationError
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
    lines = ["/* mjswim_layout.h: generated by mjswim.engine.plugin.layout_header() from the table in",
             " * mjswim/engine/plugin.py; the build writes it, do not edit. */",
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


# -- reading the plugin state --------------------------------------------------------------------

@dataclass(frozen=True)
class PluginError:
    """The first error recorded by one plugin instance (see :data:`ERRORS`)."""

    instance: int
    plugin: str
    code: int
    time: float
    i: int
    j: int
    value: float

    @property
    def entry(self) -> ErrorCode:
        return ERRORS[self.code]

    @property
    def message(self) -> str:
        if self.code not in ERRORS:
            return f"t={self.time:.6g}: unknown error code {self.code} from {self.plugin}"
        return f"{self.plugin}: " + self.entry.message(self.time, self.i, self.j, self.value)

    def exception(self) -> MjswimError:
        """The exception to raise for it (``raise err.exception()``)."""
        return (self.entry.error if self.code in ERRORS else SimulationError)(self.message)


def instance_plugin(model: mujoco.MjModel, instance: int) -> str | None:
    """The name of the plugin of ``instance`` if it is one of mjswim's, else None."""
    slot = int(model.plugin[instance])
    for name, registered in _slots().items():
        if registered == slot:
            return name
    return None


def state(model: mujoco.MjModel, data: mujoco.MjData, instance: int) -> np.ndarray:
    """The plugin state of ``instance`` (a view into ``data.plugin_state``)."""
    adr, num = int(model.plugin_stateadr[instance]), int(model.plugin_statenum[instance])
    return data.plugin_state[adr:adr + num]


def errors(model: mujoco.MjModel, data: mujoco.MjData) -> list[PluginError]:
    """The errors recorded by every mjswim instance of ``model`` in ``data``, earliest first."""
    out = []
    for k in range(model.nplugin):
        name = instance_plugin(model, k)
        if name is None or NSTATE[name] == 0:
            continue
        s = state(model, data, k)
        if s[0] != 0:
            out.append(PluginError(k, name, int(s[0]), float(s[1]), int(s[2]), int(s[3]),
                                   float(s[4])))
    return sorted(out, key=lambda e: e.time)


def solver_state(model: mujoco.MjModel, data: mujoco.MjData, instance: int) -> dict | None:
    """The cg solver's part of an ``mjswim.hydro`` instance's state (:data:`HYDRO_CG_FIELDS`:
    ``reference``, ``iterations``, ``x_ref`` (N, 3), views into ``data.plugin_state``), or None
    if the instance solves exactly."""
    s = state(model, data, instance)
    if instance_plugin(model, instance) != HYDRO or len(s) == NSTATE[HYDRO]:
        return None
    k = len(STATE_FIELDS)
    out = {name: s[k + i] for i, name in enumerate(HYDRO_CG_FIELDS)}
    out["x_ref"] = s[k + len(HYDRO_CG_FIELDS):].reshape(-1, 3)
    return out


def first_error(model: mujoco.MjModel, data: mujoco.MjData) -> PluginError | None:
    """The earliest error of :func:`errors`, or None."""
    errs = errors(model, data)
    return errs[0] if errs else None


# -- configuration -------------------------------------------------------------------------------

def _num(x) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise ParameterError(f"plugin config value {x!r} must be finite")
    return repr(x)  # round-trips: the C reads back the same double


def _nums(values) -> str:
    return " ".join(_num(v) for v in np.atleast_1d(np.asarray(values, float)))


def _harmonics(harmonics) -> str:
    out = []
    for term in harmonics:
        j, a, b = term
        if int(j) != j or j < 1:
            raise ParameterError(f"harmonic index j={j!r} must be an integer >= 1")
        out += [str(int(j)), _num(a), _num(b)]
    return " ".join(out)


def hydro_config(bodies, radius, mobility: str, *, viscosity: float = 1.0, damping=0.0,
                 nodes=(), solver: str = "auto") -> dict[str, str]:
    """Config of an ``mjswim.hydro`` instance.

    ``bodies``: names of the N sphere bodies; ``radius``, ``damping`` (b0): a number or N;
    ``nodes``: ``(cejoint, bodyA, bodyB)`` per muscle node; ``solver``: one of :data:`SOLVERS`.
    """
    if solver not in SOLVERS:
        raise ParameterError(f"solver={solver!r}: choose one of {', '.join(SOLVERS)}")
    cfg = {"bodies": " ".join(bodies), "radius": _nums(radius), "viscosity": _num(viscosity),
           "mobility": str(mobility), "damping": _nums(damping)}
    if nodes:
        cfg["nodes"] = " ".join(" ".join(map(str, triple)) for triple in nodes)
    if solver != "auto":
        cfg["solver"] = solver
    return cfg


def signal_config(*, c0: float = 0.0, omega: float = 1.0, harmonics=()) -> dict[str, str]:
    """Config of an ``mjswim.signal`` instance; ``harmonics``: ``(j, a_j, b_j)`` terms."""
    return {"c0": _num(c0), "omega": _num(omega), "harmonics": _harmonics(harmonics)}


def hill_config(*, K: float, B: float, s0: float, c0: float, kp: float = 0.0, omega: float = 1.0,
                sigma0: float = 0.0, sigma_harmonics=()) -> dict[str, str]:
    """Config of an ``mjswim.hill`` instance (series spring K and rest length s0, dashpot B,
    parallel spring kp, CE rest length c0, active tension sigma(t) as a Fourier series)."""
    return {"K": _num(K), "kp": _num(kp), "B": _num(B), "s0": _num(s0), "c0": _num(c0),
            "omega": _num(omega), "sigma0": _num(sigma0),
            "sigma_harmonics": _harmonics(sigma_harmonics)}


def bend_config(bodies, bends, stiffness) -> dict[str, str]:
    """Config of an ``mjswim.bend`` instance: ``bodies``, the names of the sphere bodies;
    ``bends``, triples ``(i, j, k)`` of indices into ``bodies`` (the bend at j, between the
    directions to i and k); ``stiffness``, k_b, one number or one per bend."""
    triples = []
    for triple in bends:
        if len(triple) != 3 or any(int(k) != k or not 0 <= k < len(bodies) for k in triple):
            raise ParameterError(f"bend {tuple(triple)!r}: must be three indices into the "
                                 f"{len(bodies)} bodies")
        triples.append(" ".join(str(int(k)) for k in triple))
    return {"bodies": " ".join(bodies), "bends": " ".join(triples), "stiffness": _nums(stiffness)}


def add_instance(spec: mujoco.MjSpec, plugin: str, name: str, config: dict[str, str]):
    """Declare an instance of ``plugin`` named ``name`` in ``spec`` (its ``<extension>``); the
    plugins are loaded first (:func:`load`)."""
    if plugin not in PLUGINS:
        raise ParameterError(f"plugin={plugin!r}: choose one of {', '.join(PLUGINS)}")
    unknown = set(config) - set(ATTRIBUTES[plugin])
    if unknown:
        raise ParameterError(f"{plugin} has no attribute {sorted(unknown)[0]!r}: its attributes "
                             f"are {', '.join(ATTRIBUTES[plugin])}")
    load()
    spec.activate_plugin(plugin)
    instance = spec.add_plugin(name=name, plugin_name=plugin, active=True)
    instance.config = dict(config)
    return instance


def add_actuator(spec: mujoco.MjSpec, instance: str, plugin: str, name: str, *,
                 joint: str | None = None, tendon: str | None = None, gear: float = 1.0):
    """An actuator driven by the instance ``instance`` of ``plugin`` (``mjswim.signal`` or
    ``mjswim.hill``) on ``joint`` or ``tendon``; the MJCF ``<actuator><plugin .../>`` element.
    ``mjswim.hill`` gets its one activation (``actdim="1"``), the CE length."""
    if plugin not in (SIGNAL, HILL):
        raise ParameterError(f"plugin={plugin!r}: actuators are {SIGNAL} or {HILL}")
    if (joint is None) == (tendon is None):
        raise ParameterError("give exactly one of joint= and tendon=")
    trn = mujoco.mjtTrn.mjTRN_JOINT if joint is not None else mujoco.mjtTrn.mjTRN_TENDON
    act = spec.add_actuator(name=name, trntype=trn, target=joint if joint is not None else tendon,
                            gear=[float(gear), 0, 0, 0, 0, 0], actdim=1 if plugin == HILL else 0)
    act.plugin.plugin_name = plugin
    act.plugin.name = instance
    act.plugin.active = True
    return act


# -- build ---------------------------------------------------------------------------------------

SOURCE = "mjswim_plugin.c"
"""The library's registration source (``mjPLUGIN_LIB_INIT``), compiled first."""
HEADER = "mjswim_layout.h"
CFLAGS = ("-O3", "-std=c99", "-fno-math-errno", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra")
LDFLAGS = ("-shared",)


def native_files() -> dict[str, str]:
    """Every source and header of the library (``native/*.c``, ``native/*.h``) by name: what the
    build compiles and the cache key covers."""
    folder = resources.files("mjswim.engine").joinpath("native")
    names = sorted(f.name for f in folder.iterdir() if f.name.endswith((".c", ".h")))
    return {name: folder.joinpath(name).read_text() for name in names if name != HEADER}


def sources() -> tuple[str, ...]:
    """The C files the build compiles, :data:`SOURCE` first (each its own object)."""
    names = [n for n in native_files() if n.endswith(".c")]
    return (SOURCE, *sorted(n for n in names if n != SOURCE))


def source_text(name: str = SOURCE) -> str:
    """The text of one of the library's files (default: its registration, :data:`SOURCE`)."""
    return resources.files("mjswim.engine").joinpath("native", name).read_text()


def include_dir() -> Path:
    """The MuJoCo headers shipped with the installed wheel."""
    return Path(mujoco.__file__).resolve().parent / "include"


def mujoco_library() -> Path:
    """The installed wheel's ``libmujoco`` (exact version: the plugin ABI is not stable)."""
    root = Path(mujoco.__file__).resolve().parent
    v = mujoco.__version__
    for name in (f"libmujoco.so.{v}", f"libmujoco.{v}.dylib", "libmujoco.so", "libmujoco.dylib"):
        if (root / name).exists():
            return root / name
    raise PluginUnavailable(f"no libmujoco in the mujoco package at {root} (a wheel for this "
                            "platform ships one; the plugin needs it to link against)")


def compiler() -> str:
    """The C compiler: ``$CC``, else the first of cc, gcc, clang on the PATH."""
    env = os.environ.get("CC")
    if env:
        path = shutil.which(env)
        if path is None:
            raise PluginUnavailable(f"$CC={env!r} is not an executable C compiler (unset CC to use "
                                    "cc, gcc or clang from the PATH)")
        return path
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    raise PluginUnavailable("no C compiler found (install cc, gcc or clang, or set $CC)")


def cache_dir() -> Path:
    """``$MJSWIM_CACHE``, else ``$XDG_CACHE_HOME/mjswim``, else ``~/.cache/mjswim``."""
    if os.environ.get("MJSWIM_CACHE"):
        return Path(os.environ["MJSWIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "mjswim"


def _compiler_identity(cc: str) -> str:
    try:
        proc = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
        return cc + "\n" + proc.stdout
    except (OSError, subprocess.TimeoutExpired) as err:
        raise PluginUnavailable(f"running {cc} --version failed: {err}") from None


def _key(cc: str, include: Path, header: str) -> str:
    h = hashlib.sha256()
    parts = (header, mujoco.__version__, _compiler_identity(cc), " ".join(CFLAGS),
             " ".join(LDFLAGS))
    for part in parts:
        h.update(part.encode())
        h.update(b"\0")
    for name, text in native_files().items():
        h.update(name.encode())
        h.update(b"\0")
        h.update(text.encode())
        h.update(b"\0")
    for path in sorted((include / "mujoco").glob("*.h")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _first_error_line(stderr: str) -> str:
    for line in stderr.splitlines():
        if "error" in line.lower():
            return line.strip()
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    return lines[0] if lines else "no output"


def library_path() -> Path:
    """Where the cache keeps (or will keep) the library for this source, table, MuJoCo and
    compiler."""
    return cache_dir() / f"mjswim_plugin-{_key(compiler(), include_dir(), layout_header())}.so"


def build() -> Path:
    """Compile the plugin library unless the cache holds it; return its path."""
    cc = compiler()
    include = include_dir()
    header = layout_header()
    lib = mujoco_library()
    out = cache_dir() / f"mjswim_plugin-{_key(cc, include, header)}.so"
    if out.exists():
        return out
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise PluginUnavailable(f"cannot create the plugin cache {out.parent}: {err.strerror} "
                                "(set $MJSWIM_CACHE to a writable directory)") from None
    # Built in a temporary directory inside the cache (same file system), then renamed into
    # place: concurrent processes may build the same library, and a rename is atomic.
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=".build-") as tmp:
        for name, text in native_files().items():
            (Path(tmp) / name).write_text(text)
        (Path(tmp) / HEADER).write_text(header)
        objects = [Path(tmp) / (name[:-2] + ".o") for name in sources()]
        # one compiler per source, all at once; the first failure in source order is reported
        jobs = [[cc, *CFLAGS, f"-I{tmp}", f"-I{include}", "-c", str(Path(tmp) / name), "-o",
                 str(obj)] for name, obj in zip(sources(), objects)]
        for name, proc in zip(sources(), _run_all(cc, jobs)):
            if proc.returncode != 0:
                raise PluginUnavailable(f"compiling {name} with {cc} failed: "
                                        f"{_first_error_line(proc.stderr)}")
        staged = Path(tmp) / out.name
        link = [cc, *LDFLAGS, *map(str, objects), "-o", str(staged), str(lib),
                f"-Wl,-rpath,{lib.parent}", "-lm"]
        (proc,) = _run_all(cc, [link])
        if proc.returncode != 0:
            raise PluginUnavailable(f"linking {out.name} with {cc} failed: "
                                    f"{_first_error_line(proc.stderr)}")
        os.replace(staged, out)
    return out


def _run_all(cc: str, commands: list[list[str]]) -> list[subprocess.CompletedProcess]:
    """Run the commands concurrently; their completed processes, in order."""
    procs = []
    try:
        for cmd in commands:
            procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                          text=True))
        done = []
        for cmd, proc in zip(commands, procs):
            stdout, stderr = proc.communicate(timeout=300)
            done.append(subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr))
        return done
    except (OSError, subprocess.TimeoutExpired) as err:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        raise PluginUnavailable(f"running {cc} failed: {err}") from None


# -- load ----------------------------------------------------------------------------------------

_lock = threading.Lock()
_loaded: tuple[Path, ctypes.CDLL] | None = None
_failed: dict[tuple, PluginUnavailable] = {}
_slot_cache: dict[str, int] = {}


def _environment() -> tuple:
    names = ("CC", "PATH", "MJSWIM_CACHE", "XDG_CACHE_HOME", "HOME")
    return tuple(os.environ.get(k) for k in names)


def _probe_xml() -> str:
    return f"""<mujoco>
  <extension>
    <plugin plugin="{HYDRO}"><instance name="hydro">
      <config key="bodies" value="b"/><config key="radius" value="0.1"/>
      <config key="mobility" value="oseen"/></instance></plugin>
    <plugin plugin="{SIGNAL}"><instance name="signal"/></plugin>
    <plugin plugin="{HILL}"><instance name="hill">
      <config key="K" value="1"/><config key="B" value="1"/><config key="s0" value="0.5"/>
      <config key="c0" value="0.5"/></instance></plugin>
    <plugin plugin="{BEND}"><instance name="bend">
      <config key="bodies" value="b c e"/><config key="bends" value="0 1 2"/>
      <config key="stiffness" value="1"/></instance></plugin>
  </extension>
  <worldbody>
    <body name="b"><joint name="x" type="slide"/><geom size="0.1"/></body>
    <body name="c" pos="1 0 0"><joint type="slide"/><geom size="0.1"/></body>
    <body name="e" pos="2 0 0"><joint type="slide"/><geom size="0.1"/></body>
  </worldbody>
  <tendon><fixed name="t"><joint joint="x" coef="1"/></fixed></tendon>
  <actuator>
    <plugin instance="signal" joint="x"/>
    <plugin instance="hill" tendon="t" actdim="1"/>
  </actuator>
</mujoco>"""


def _load(allow_build: bool) -> tuple[Path, ctypes.CDLL]:
    if allow_build:
        path = build()
    else:
        path = library_path()
        if not path.exists():
            raise PluginUnavailable(f"the plugin library is not built yet ({path}): "
                                    "mjswim.engine.plugin.load() builds it")
    mujoco.mj_loadPluginLibrary(str(path))
    # dlopen of the same file returns the handle mj_loadPluginLibrary opened: no second
    # registration, just access to the library's own report.
    lib = ctypes.CDLL(str(path))
    lib.mjswim_header_version.restype = ctypes.c_int
    lib.mjswim_layout_digest.restype = ctypes.c_char_p
    lib.mjswim_init_error.restype = ctypes.c_char_p
    lib.mjswim_clear_init_error.restype = None
    lib.mjswim_plugin_slot.restype = ctypes.c_int
    lib.mjswim_plugin_slot.argtypes = [ctypes.c_char_p]
    lib.mjswim_run.restype = ctypes.c_int
    lib.mjswim_run.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                               ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                               ctypes.c_int]
    lib.mjswim_run_error.restype = ctypes.c_char_p
    lib.mjswim_is_model_and_data.restype = ctypes.c_int
    lib.mjswim_is_model_and_data.argtypes = [ctypes.c_void_p] * 4
    built_for, running = lib.mjswim_header_version(), mujoco.mj_version()
    if built_for != running:
        raise PluginUnavailable(
            f"the plugin library {path.name} was compiled against MuJoCo headers {built_for} but "
            f"the loaded MuJoCo library is {running}; reinstall mujoco so that headers and "
            "library match, or delete the cache to rebuild")
    if lib.mjswim_layout_digest().decode() != layout_digest():
        raise PluginUnavailable(f"the plugin library {path} was built from another layout table "
                                "than this mjswim; delete it to rebuild")
    try:
        model = mujoco.MjModel.from_xml_string(_probe_xml())
        mujoco.MjData(model)
    except Exception as err:  # mujoco raises ValueError / FatalError here
        reason = lib.mjswim_init_error().decode() or str(err).strip().splitlines()[0]
        raise PluginUnavailable(f"the plugins of {path.name} do not work here: {reason}") from None
    return path, lib


def load(build: bool = True) -> Path:
    """Build if needed and register the plugins in this process (once); return the library path.

    Thread-safe and idempotent.  Raises :class:`PluginUnavailable` with a one-line reason.
    ``build=False``: only register a library the cache already holds.
    """
    global _loaded
    with _lock:
        if _loaded is not None:
            return _loaded[0]
        key = (_environment(), build)
        if key in _failed:
            raise _failed[key]
        try:
            _loaded = _load(build)
        except PluginUnavailable as err:
            _failed[key] = err
            raise
        return _loaded[0]


def load_if_built() -> Path | None:
    """Register the plugins if the cache already holds the library; never compiles or raises.

    Meant for a ``mujoco.plugins`` entry point (``mjswim = "mjswim.engine.plugin:load_if_built"``),
    which ``import mujoco`` calls: MJCF files that declare the plugins then load anywhere,
    e.g. in ``python -m mujoco.viewer``, once mjswim has built the library.
    """
    try:
        return load(build=False)
    except PluginUnavailable:
        return None


def available() -> bool:
    """True if the plugins can be built and registered here."""
    return unavailable_reason() is None


def unavailable_reason() -> str | None:
    """Why the plugins cannot be used here (one line), or None if they can."""
    try:
        load()
    except PluginUnavailable as err:
        return str(err)
    return None


def _slots() -> dict[str, int]:
    # The process-wide registry slot of each plugin (what model.plugin holds per instance).
    if not _slot_cache:
        load()
        assert _loaded is not None
        for name in PLUGINS:
            _slot_cache[name] = int(_loaded[1].mjswim_plugin_slot(name.encode()))
    return _slot_cache


def init_error() -> str:
    """Why the last plugin ``init`` in this thread failed ("" if none did since it was cleared)."""
    load()
    assert _loaded is not None
    return _loaded[1].mjswim_init_error().decode()


@contextlib.contextmanager
def init_errors():
    """Inside this block, a failed plugin init raises :class:`ParameterError` with the plugin's
    reason (the attribute to fix).  MuJoCo itself only says "plugin->init failed for plugin
    id k": compiling a model makes an mjData (a ``ValueError`` there), and so does
    ``mujoco.MjData`` (a ``mujoco.FatalError``)."""
    load()
    assert _loaded is not None
    _loaded[1].mjswim_clear_init_error()
    try:
        yield
    except (ValueError, mujoco.FatalError) as err:
        reason = init_error()
        if reason and "plugin->init failed" in str(err):
            raise ParameterError(reason) from err
        raise


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """``spec.compile()`` with :func:`init_errors`."""
    with init_errors():
        return spec.compile()


def make_data(model: mujoco.MjModel) -> mujoco.MjData:
    """``mujoco.MjData(model)`` with :func:`init_errors`."""
    with init_errors():
        return mujoco.MjData(model)


# -- a whole run in C ------------------------------------------------------------------------------

RUN_SPEC = int(mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS
               | mujoco.mjtState.mjSTATE_QVEL | mujoco.mjtState.mjSTATE_ACT)
"""The state :func:`run_chunks` records by default: time, qpos, qvel, act (the runner's
:class:`~mjswim.engine.runner.Recorder`)."""


def error_addresses(model: mujoco.MjModel) -> tuple[int, ...]:
    """Addresses in ``plugin_state`` of the error record of every mjswim instance of ``model``
    that keeps one (``mjswim.hydro``, ``mjswim.hill``; layout :data:`STATE_FIELDS`)."""
    out = []
    for k in range(model.nplugin):
        name = instance_plugin(model, k)
        if name is not None and NSTATE[name]:
            out.append(int(model.plugin_stateadr[k]))
    return tuple(out)


def run_chunks(model: mujoco.MjModel, data: mujoco.MjData, chunks, spec: int = RUN_SPEC,
               error_adr=None) -> tuple[np.ndarray, np.ndarray, int]:
    """Step ``data`` through ``chunks`` (steps per chunk) in one C call, ``mjswim_run`` (run.c).

    Returns ``(states, sensors, completed)``: ``states`` row 0 is ``mj_getState(model, data,
    spec)`` at the start and row k + 1 the state after chunk k, ``sensors`` the same rows of
    ``data.sensordata``, for the ``completed + 1`` samples that passed the checks.  After the
    start and after every chunk the run stops if an error record at ``error_adr`` (default:
    :func:`error_addresses`) is set, if MuJoCo counted a bad qpos, qvel or qacc since the start,
    or if the time is not finite: then ``completed < len(chunks)`` and ``data`` holds the state
    that failed (its record intact, :func:`errors` reads it).  The states are those of
    ``mujoco.mj_step(model, data, nstep=c)`` per chunk to the last bit.

    The GIL is released for the whole run: runs of different ``MjData`` in different threads
    proceed in parallel.  A MuJoCo error inside the run raises ``mujoco.FatalError``.
    """
    load()
    assert _loaded is not None
    lib = _loaded[1]
    m, d = model._address, data._address  # the raw mjModel* and mjData* of the bindings
    if not lib.mjswim_is_model_and_data(m, d, model.body_pos.ctypes.data, data.xpos.ctypes.data):
        raise MjswimError("run_chunks: model._address and data._address are not this MuJoCo's "
                          "mjModel* and mjData* (the bindings changed: update run_chunks)")
    sizes = {"qpos": model.nq, "qvel": model.nv, "act": model.na,
             "plugin_state": model.npluginstate, "sensordata": model.nsensordata}
    for field, size in sizes.items():
        if getattr(data, field).shape != (size,):
            raise ParameterError(f"run_chunks: data.{field} has shape "
                                 f"{getattr(data, field).shape}, not ({size},): data belongs to "
                                 "another model")
    steps = np.array(chunks, dtype=np.int32).reshape(-1)
    if np.any(steps < 0):
        raise ParameterError("run_chunks: every chunk must be a number of steps >= 0")
    spec = int(spec)
    width = mujoco.mj_stateSize(model, spec)  # raises for a spec that is not a state
    adr = np.array(error_addresses(model) if error_adr is None else error_adr, dtype=np.int32)
    if adr.size and (adr.min() < 0 or adr.max() >= model.npluginstate):
        raise ParameterError(f"run_chunks: error_adr {adr.tolist()} must lie in plugin_state "
                             f"(0 .. {model.npluginstate - 1})")
    n = len(steps)
    states = np.empty((n + 1, width))
    sensors = np.empty((n + 1, model.nsensordata))
    completed = lib.mjswim_run(m, d, n, steps.ctypes.data, spec, states.ctypes.data,
                               sensors.ctypes.data if model.nsensordata else None,
                               adr.ctypes.data, len(adr))
    if completed < 0:
        raise mujoco.FatalError(lib.mjswim_run_error().decode())
    return states[:completed + 1], sensors[:completed + 1], completed


# -- the fallback ----------------------------------------------------------------------------------

_warned = threading.Event()

#: Steps per second of ``simulate``'s runner on the engine plugins over the same runner on the
#: pure-Python force path, Table 1 swimmer: ``python_slowdown`` of ``python
#: compare/bench_mujoco.py`` (14.6 and 15.4 in two runs on two cores); the fallback's warning
#: quotes it.
PYTHON_SLOWDOWN = 15


def warn_fallback(reason: str) -> None:
    """Say once per process, on stderr, that the pure-Python force replaces the plugins."""
    if _warned.is_set():
        return
    _warned.set()
    print(f"mjswim: engine plugin unavailable ({reason}); using the pure-Python force through "
          f"qfrc_applied instead: same results, about {PYTHON_SLOWDOWN:g}x slower: "
          "compare/bench_mujoco.py", file=sys.stderr)


__all__ = ["HYDRO", "SIGNAL", "HILL", "BEND", "PLUGINS", "bend_config", "CG_DEFINITE",
           "CG_CERTIFIED", "CG_MARGIN_FRACTIONS", "CG_ESTIMATE_ITERATIONS", "CG_ROUNDING", "ATTRIBUTES", "STATE_FIELDS", "NSTATE",
           "MOBILITY_CODES", "ERRORS", "ErrorCode", "PluginError", "layout_header",
           "layout_digest", "state", "errors", "first_error", "instance_plugin", "hydro_config",
           "signal_config", "hill_config", "add_instance", "add_actuator", "build", "load",
           "load_if_built", "available", "unavailable_reason", "library_path", "init_error",
           "init_errors", "compile_spec", "make_data", "compiler", "cache_dir", "include_dir",
           "mujoco_library", "source_text", "native_files", "sources", "code", "warn_fallback",
           "RUN_SPEC", "error_addresses", "run_chunks", "SOLVERS", "SOLVER_CODES",
           "CG_MIN_SPHERES", "CG_TOLERANCE", "CG_REFERENCE_SHIFT", "CG_MAX_ITERATIONS",
           "HYDRO_CG_FIELDS", "solver_state"]


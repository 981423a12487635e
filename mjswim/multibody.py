"""The swimmer as a MuJoCo multibody model: load the MJCF, apply parameters with MjSpec.

Units are the paper's dimensionless ones (mu = omega = l = 1): lengths in body lengths, time
t* = omega t (period 2 pi), forces in mu omega l^2.  In these units a muscle arm has

* series spring ``k_s = K``,
* dashpot ``B = K / Js`` (since ``Js = k_s / (omega B)`` and ``K = k_s / (mu omega l)``),
* parallel spring ``k_p = Jp B = Jp K / Js``,
* active tension ``S = sigma``,

and the tension of the arm is the series-spring force ``tau = K (s - s0)``, which obeys
eq. ODEsystem4/ODEsystem5 (eq. ODE3/ODE4 in physical units) when the node between the series
spring and the contractile element (CE) is massless.  The passive spring of the muscle-spring
variant is a fixed tendon of stiffness ``H`` (eq. tau1_elastic).  Each sphere carries its
isolated Stokes drag ``6 pi alpha`` as joint damping, so that MuJoCo's implicitfast integrator
treats the stiff part of the drag implicitly; the hydrodynamic interaction (the rest of
``-R(q) v``) is added by the force in :mod:`mjswim.native` or :func:`interaction_force`.

Masses regularise the overdamped dynamics.  With the Stokes number ``St = m omega / (6 pi mu
a)``, a sphere has mass ``St * 6 pi alpha`` and a node mass ``St * B``: every inertial
relaxation time is ``St / omega``.

Rest-length split: the CE rest length is ``ce_fraction * lambda_i`` and the series spring the
rest, ``(1 - ce_fraction) * lambda_i``.  On Table 1's orbit at eps = 0.7 the CE of arm 1
shortens by 0.258 and the series spring by 0.160 body lengths (arm rest length 0.5); the
default ``ce_fraction = 0.6`` (CE 0.30, series spring 0.20) leaves both about 0.04 from zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources

import mujoco
import numpy as np

from . import hydro
from .forcing import Forcing
from .params import ParameterError, Params

VARIANTS = ("two-muscle", "muscle-spring", "prescribed")
MJCF_FILES = {"two-muscle": "two_muscle.xml", "muscle-spring": "muscle_spring.xml",
              "prescribed": "prescribed.xml"}
MOBILITY_CODES = {"stokes": 0, "oseen": 1, "rpy": 2}
INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
               "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
               "euler": mujoco.mjtIntegrator.mjINT_EULER}
LAYOUT_VERSION = 1.0
DEFAULT_CE_FRACTION = 0.6
# Servo of the prescribed swimmer, relative to the sphere drag 6 pi alpha: the arm follows its
# reference with a velocity error of order (tension) / k_v and a position time constant k_v/k_p.
SERVO_KV = 1e4
SERVO_RATE = 20.0


@dataclass(frozen=True)
class Stroke:
    """Prescribed arm lengths ``L_i(t*) = lambda_i + d_i cos(t* + phi_i)`` (Najafi-Golestanian).

    Dimensionless: ``d_i`` in body lengths, time t* = w t; ``alpha = a / l``.
    """

    alpha: float = 0.05
    lambda1: float = 0.5
    d: tuple[float, float] = (0.05, 0.05)
    phi: tuple[float, float] = (math.pi / 2, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", tuple(float(v) for v in self.d))
        object.__setattr__(self, "phi", tuple(float(v) for v in self.phi))
        if not (math.isfinite(self.alpha) and self.alpha > 0):
            raise ParameterError(f"alpha={self.alpha!r} must be positive (sphere radius / body length)")
        if not 0.0 < self.lambda1 < 1.0:
            raise ParameterError(f"lambda1={self.lambda1!r} must lie in (0, 1)")
        for i, (lam, d) in enumerate(zip(self.lambdas, self.d), start=1):
            if not (math.isfinite(d) and d >= 0):
                raise ParameterError(f"d{i}={d!r} must be a finite amplitude >= 0")
            if lam - d <= 2.0 * self.alpha:
                raise ParameterError(
                    f"arm {i} would shrink to {lam - d:.4g} <= 2 alpha = {2 * self.alpha:.4g}: the "
                    f"spheres would overlap; need d{i} < {lam - 2 * self.alpha:.4g} or a smaller alpha")

    @property
    def lambdas(self) -> tuple[float, float]:
        return (self.lambda1, 1.0 - self.lambda1)

    def lengths(self, t) -> np.ndarray:
        """L_1, L_2 at rescaled time ``t`` (shape (2,) + shape of t)."""
        t = np.asarray(t, float)
        return np.array([lam + d * np.cos(t + p) for lam, d, p in zip(self.lambdas, self.d, self.phi)])

    def rates(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        return np.array([-d * np.sin(t + p) for d, p in zip(self.d, self.phi)])

    def golestanian_ajdari(self) -> float:
        """V0 * 2 pi: leading-order net displacement per period in body lengths.

        V0 = (a/6) (1/l1^2 + 1/l2^2 - 1/(l1+l2)^2) d1 d2 w sin(phi1 - phi2)
        (Golestanian & Ajdari 2008), positive towards sphere 3 when arm 1 leads.
        """
        l1, l2 = self.lambdas
        V0 = (self.alpha / 6.0) * (1 / l1**2 + 1 / l2**2 - 1 / (l1 + l2) ** 2) \
            * self.d[0] * self.d[1] * math.sin(self.phi[0] - self.phi[1])
        return 2.0 * math.pi * V0

    def as_dict(self) -> dict:
        return {"alpha": self.alpha, "lambda1": self.lambda1, "d": list(self.d), "phi": list(self.phi)}


@dataclass(frozen=True)
class Swimmer:
    """A compiled MuJoCo swimmer and what the runner needs to read it.

    ``drag`` is the Stokes drag 6 pi alpha of one sphere; ``implicit_drag * drag`` of it is joint
    damping (0 when the drag is left explicit).
    ``sphere_qpos``/``sphere_dof``: addresses of x_1, x_2, x_3 (qpos is the x coordinate).
    ``ce_qpos[i]``: address of arm i's contractile-element joint (its value is the CE length),
    ``None`` for an arm without a muscle.  ``s0[i]``/``c0[i]``: rest lengths of arm i's series
    spring and CE.  ``ctrl_rows``: the Fourier table of the controls, one row per actuator,
    ``[actuator id, c0, a_1, b_1, ...]`` (the same numbers the native control reads).
    """

    model: mujoco.MjModel = field(repr=False, compare=False)
    variant: str
    mobility: str
    stokes_number: float
    timestep: float
    integrator: str
    alpha: float
    drag: float
    implicit_drag: float
    params: Params | None
    forcing: Forcing | None
    eps: float
    stroke: Stroke | None
    ce_fraction: float
    sphere_qpos: tuple[int, int, int]
    sphere_dof: tuple[int, int, int]
    ce_qpos: tuple[int | None, int | None]
    ce_dof: tuple[int | None, int | None]
    s0: tuple[float | None, float | None]
    c0: tuple[float | None, float | None]
    ctrl_omega: float
    ctrl_rows: np.ndarray = field(repr=False, compare=False)

    @property
    def steps_per_period(self) -> int:
        return int(round(2.0 * math.pi / self.timestep))

    def arm_lengths(self, qpos: np.ndarray) -> np.ndarray:
        x = qpos[list(self.sphere_qpos)]
        return np.array([x[1] - x[0], x[2] - x[1]])

    def centroid(self, qpos: np.ndarray) -> float:
        return float(np.mean(qpos[list(self.sphere_qpos)]))

    def tensions(self, data: mujoco.MjData) -> np.ndarray:
        """tau_1, tau_2 of the current state (see :meth:`tensions_of`)."""
        return self.tensions_of(data.qpos[:, None], data.actuator_force[:, None])[:, 0]

    def tensions_of(self, qpos: np.ndarray, actuator_force: np.ndarray) -> np.ndarray:
        """tau_1, tau_2 (2, n) from qpos (nq, n) and actuator forces (nu, n).

        Series-spring force ``K (s - s0)`` of a muscle arm, ``H (L1 - lambda1)`` of the spring
        arm, minus the servo force of a prescribed arm (positive: the arm pulls its spheres
        together, as the paper's T).
        """
        x = qpos[list(self.sphere_qpos)]
        L = np.array([x[1] - x[0], x[2] - x[1]])
        tau = np.zeros_like(L)
        for i in range(2):
            if self.ce_qpos[i] is not None:
                s = L[i] - qpos[self.ce_qpos[i]]
                tau[i] = self.params.K[i] * (s - self.s0[i])
            elif self.variant == "muscle-spring":
                tau[i] = self.params.H * (L[i] - self.params.lambda1)
            else:
                tau[i] = -actuator_force[i]
        return tau

    def controls(self, t: float) -> np.ndarray:
        """ctrl at time ``t``: the same Fourier series as the native mjcb_control."""
        u = np.zeros(self.model.nu)
        for row in self.ctrl_rows:
            value = row[1]
            for j in range(1, (len(row) - 2) // 2 + 1):
                phase = j * self.ctrl_omega * t
                value += row[2 * j] * math.sin(phase) + row[2 * j + 1] * math.cos(phase)
            u[int(row[0])] = value
        return u


def load_spec(variant: str) -> mujoco.MjSpec:
    """The one loader: the variant's MJCF from the installed package ``mjswim.mjcf``."""
    if variant not in MJCF_FILES:
        raise ParameterError(f"variant={variant!r}: choose one of {', '.join(VARIANTS)}")
    text = resources.files("mjswim.mjcf").joinpath(MJCF_FILES[variant]).read_text()
    return mujoco.MjSpec.from_string(text)


def mjcf_names() -> list[str]:
    return [MJCF_FILES[v] for v in VARIANTS]


def default_integrator(variant: str) -> str:
    """``implicitfast`` for the muscle swimmers, ``discrete`` for the prescribed one.

    The stiffness-free stiff terms of the muscle swimmers are all joint damping (sphere drag,
    dashpots), diagonal, which implicitfast integrates implicitly.  The prescribed swimmer's
    servo acts on fixed tendons joining different kinematic trees (each sphere is its own
    tree); implicitfast keeps only the sparsity pattern of the mass matrix in its damping
    matrix, so the servo's velocity gain would be explicit and, being far stiffer than m / dt,
    unstable.  The discrete integrator folds tendon and actuator couplings into its metric
    M + h D + h^2 K and is stable for any gain.
    """
    return "discrete" if variant == "prescribed" else "implicitfast"


def implicit_drag_factor(alpha: float, mobility: str, lengths: np.ndarray, margin: float = 1.5) -> float:
    """Joint damping of the spheres, in units of 6 pi alpha, that keeps the explicit part stable.

    The sphere joints carry ``kappa * 6 pi alpha`` as (implicit) damping and the force adds
    ``-(R - kappa 6 pi alpha I) v`` explicitly, with the velocity of the start of the step.  As
    m / dt -> 0 that lagged term is stable only if every eigenvalue r of R stays below
    ``2 kappa 6 pi alpha`` (the step maps the velocity error e to ``(1 - r / (kappa b)) e``).
    Close spheres make R large (r up to 9 * 6 pi alpha at contact), so kappa is
    ``max(1, r_max / (margin * 6 pi alpha))`` over the arm lengths ``lengths`` (2, n) the run
    will see: 1 for stokes, 1.33 on Table 1's orbit at eps = 0.7.
    """
    b = 6.0 * math.pi * alpha
    lengths = np.atleast_2d(np.asarray(lengths, float))
    r_max = max(float(np.linalg.eigvalsh(hydro.resistance_matrix(L1, L2, alpha, 1.0, mobility))[-1])
                for L1, L2 in lengths.T)
    return max(1.0, r_max / (margin * b))


def _set_inertia(body, mass: float) -> None:
    body.mass = mass
    body.inertia = [mass * 1e-2] * 3  # irrelevant for slide joints, positive for the compiler


def _check_settings(stokes_number: float, timestep: float, mobility: str, integrator: str) -> None:
    hydro.check_mobility(mobility)
    if not (math.isfinite(stokes_number) and stokes_number > 0):
        raise ParameterError(
            f"stokes_number={stokes_number!r} must be positive: the masses regularise the "
            "overdamped model and St -> 0 is reached by extrapolation, not by St = 0")
    if not (math.isfinite(timestep) and 0 < timestep <= 0.5):
        raise ParameterError(f"timestep={timestep!r} must lie in (0, 0.5] (dimensionless; the "
                             "period is 2 pi)")
    if integrator not in INTEGRATORS:
        raise ParameterError(f"integrator={integrator!r}: choose one of {', '.join(INTEGRATORS)}")


def build(params: Params | Stroke, forcing: Forcing | None = None, eps: float = 0.0, *,
          mobility: str = "oseen", stokes_number: float = 1e-3, timestep: float = 2 * math.pi / 2000,
          ce_fraction: float = DEFAULT_CE_FRACTION, integrator: str | None = None,
          native_drag: bool = True, implicit_drag: float | None = None) -> Swimmer:
    """Compile the swimmer for ``params`` (a muscle variant) or a :class:`Stroke` (prescribed).

    ``eps`` scales the forcing (sigma = eps * sigma~).  ``native_drag``: the isolated-sphere drag
    is joint damping (implicit); with False it is left to the explicit force, for comparison.
    ``integrator``: None picks :func:`default_integrator`.  ``implicit_drag``: the joint damping
    of a sphere in units of its Stokes drag 6 pi alpha (see :func:`implicit_drag_factor`; None:
    from the rest geometry).
    """
    if integrator is None:
        integrator = default_integrator("prescribed" if isinstance(params, Stroke) else params.variant)
    _check_settings(stokes_number, timestep, mobility, integrator)
    if isinstance(params, Stroke):
        variant, stroke, alpha, lambdas = "prescribed", params, params.alpha, params.lambdas
    else:
        variant, stroke, alpha, lambdas = params.variant, None, params.alpha, params.lambdas
        if forcing is None:
            raise ParameterError("a muscle swimmer needs a Forcing")
        forcing.check_active(params.muscle_arms)
        if not (math.isfinite(eps) and eps >= 0):
            raise ParameterError(f"eps={eps!r} must be a finite number >= 0")
    if not 0.0 < ce_fraction < 1.0:
        raise ParameterError(f"ce_fraction={ce_fraction!r} must lie in (0, 1): the CE and the "
                             "series spring share the arm's rest length")
    spec = load_spec(variant)
    spec.option.timestep = timestep
    spec.option.integrator = INTEGRATORS[integrator]
    drag = 6.0 * math.pi * alpha
    if implicit_drag is None:
        implicit_drag = implicit_drag_factor(alpha, mobility, np.array(lambdas)[:, None])
    if not (math.isfinite(implicit_drag) and implicit_drag >= 1.0):
        raise ParameterError(f"implicit_drag={implicit_drag!r} must be >= 1 (joint damping in units "
                             "of the Stokes drag 6 pi alpha)")
    b_joint = implicit_drag * drag if native_drag else 0.0
    m_sphere = stokes_number * drag
    x0 = np.array([0.0, lambdas[0], 1.0])
    x0 -= x0.mean()
    for i in range(3):
        body, joint = spec.body(f"sphere{i + 1}"), spec.joint(f"x{i + 1}")
        body.pos = [x0[i], 0.0, 0.0]
        joint.ref = x0[i]
        joint.damping = [b_joint, 0.0, 0.0]
        _set_inertia(body, m_sphere)
        spec.geom(f"sphere{i + 1}").size = [alpha, 0.0, 0.0]

    s0, c0 = [None, None], [None, None]
    rows = []
    if variant == "prescribed":
        kv = SERVO_KV * drag
        kp = SERVO_RATE * kv
        for i in range(2):
            act = spec.actuator(f"servo{i + 1}")
            act.gainprm[0] = 1.0
            act.biasprm[:3] = [0.0, -kp, -kv]
        omega = 1.0
    else:
        omega = 1.0
        muscles = params.muscle_arms
        for i in muscles:
            K, Js, Jp = params.K[i], params.Js[i], params.Jp[i]
            B = K / Js
            c0[i] = ce_fraction * lambdas[i]
            s0[i] = lambdas[i] - c0[i]
            node, joint = spec.body(f"node{i + 1}"), spec.joint(f"ce{i + 1}")
            node.pos = [c0[i], 0.0, 0.0]
            joint.ref = c0[i]
            joint.springref = c0[i]
            joint.damping = [B, 0.0, 0.0]
            joint.stiffness = [Jp * B, 0.0, 0.0]
            _set_inertia(node, stokes_number * B)
            tendon = spec.tendon(f"series{i + 1}")
            tendon.stiffness = [K, 0.0, 0.0]
            tendon.springlength = [s0[i], s0[i]]
        if variant == "muscle-spring":
            spring = spec.tendon("spring1")
            spring.stiffness = [params.H, 0.0, 0.0]
            spring.springlength = [lambdas[0], lambdas[0]]

    model = spec.compile()

    def jid(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    sphere_j = [jid(f"x{i + 1}") for i in range(3)]
    sphere_qpos = tuple(int(model.jnt_qposadr[j]) for j in sphere_j)
    sphere_dof = tuple(int(model.jnt_dofadr[j]) for j in sphere_j)
    ce_qpos, ce_dof = [None, None], [None, None]
    for i in range(2):
        j = jid(f"ce{i + 1}")
        if j >= 0:
            ce_qpos[i], ce_dof[i] = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])

    # Control table: sigma_i = eps * sum_j a_ij sin(j t) + b_ij cos(j t) on muscle i, or the
    # servo reference k_p L_ref + k_v L_ref' for a prescribed arm.
    if variant == "prescribed":
        J = 1
        for i in range(2):
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo{i + 1}")
            d, p, lam = stroke.d[i], stroke.phi[i], lambdas[i]
            # L = lam + d cos(t + p) = lam + d cos p cos t - d sin p sin t; L' = -d sin(t + p).
            sin_c = -kp * d * math.sin(p) - kv * d * math.cos(p)
            cos_c = kp * d * math.cos(p) - kv * d * math.sin(p)
            rows.append([aid, kp * lam, sin_c, cos_c])
    else:
        harmonics = forcing.harmonics
        J = max(harmonics) if harmonics else 0
        for i in params.muscle_arms:
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"muscle{i + 1}")
            row = [aid, 0.0] + [0.0] * (2 * J)
            for j in range(1, J + 1):
                a, b = forcing.coefficients(j)[i]
                row[2 * j], row[2 * j + 1] = eps * a, eps * b
            rows.append(row)
    ctrl = [LAYOUT_VERSION, omega, float(J), float(len(rows))] + [float(v) for r in rows for v in r]
    nodes = [(ce_qpos[i], i) for i in range(2) if ce_qpos[i] is not None]
    hyd = [LAYOUT_VERSION, alpha, 1.0, float(MOBILITY_CODES[mobility]),
           b_joint, *map(float, sphere_qpos), *map(float, sphere_dof),
           float(len(nodes))] + [float(v) for n in nodes for v in n]
    # Written into the spec and compiled again, so that the model (and spec.to_xml()) is
    # self-contained: the addresses come from the first compile and do not change.
    for name, data in (("mjswim_hydro", hyd), ("mjswim_ctrl", ctrl)):
        num = spec.numeric(name)
        num.data = data
        num.size = len(data)
    model = spec.compile()
    width = max(len(r) for r in rows) if rows else 2
    ctrl_rows = np.array([r + [0.0] * (width - len(r)) for r in rows], float).reshape(len(rows), width)
    return Swimmer(model=model, variant=variant, mobility=mobility, stokes_number=float(stokes_number),
                   timestep=float(timestep), integrator=integrator, alpha=float(alpha), drag=drag,
                   implicit_drag=float(implicit_drag) if native_drag else 0.0,
                   params=None if stroke else params, forcing=forcing, eps=float(eps), stroke=stroke,
                   ce_fraction=float(ce_fraction), sphere_qpos=sphere_qpos, sphere_dof=sphere_dof,
                   ce_qpos=tuple(ce_qpos), ce_dof=tuple(ce_dof), s0=tuple(s0), c0=tuple(c0),
                   ctrl_omega=omega, ctrl_rows=ctrl_rows)


def interaction_force(sw: Swimmer, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """Generalised force of the fluid beyond the joint damping, ``-(R(q) - b0 I) v`` (nv,).

    The pure-Python reference of the native mjcb_passive: ``R`` from :func:`hydro.resistance_matrix`
    (eqs. oseen1-oseen3), which raises :class:`hydro.HydroError` on overlap or loss of
    definiteness.
    """
    x = qpos[list(sw.sphere_qpos)]
    v = qvel[list(sw.sphere_dof)]
    R = hydro.resistance_matrix(x[1] - x[0], x[2] - x[1], sw.alpha, 1.0, sw.mobility)
    b0 = float(sw.model.dof_damping[sw.sphere_dof[0]])
    out = np.zeros(sw.model.nv)
    out[list(sw.sphere_dof)] = -(R @ v) + b0 * v
    return out

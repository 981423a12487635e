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
isolated Stokes drag ``6 pi alpha`` (times a factor kappa >= 1, :func:`implicit_drag_factor`) as
joint damping, so that MuJoCo's implicitfast integrator treats the stiff part of the drag
implicitly.

Everything else is declared in the MJCF as MuJoCo engine plugins (:mod:`mjswim.engine.plugin`, C
source in ``mjswim/engine/native/``), so a model is self-contained: ``mj_step``, ``mujoco.rollout``
and the viewer run it with its hydrodynamics, per model and thread-safe:

* ``mjswim.hydro`` (a passive force): the rest of the fluid force, ``-(R(q) - kappa 6 pi alpha
  I) v`` with ``R = M^-1`` the resistance of :mod:`mjswim.hydro`'s mobility, and the per-step
  checks (overlap, definiteness, a muscle node leaving its segment, divergence);
* ``mjswim.signal`` (an actuator): a Fourier series in time, the active tension sigma_i(t*) of
  each muscle, and the feed-forward ``k_p L_ref + k_v L_ref'`` of each prescribed arm (whose
  stiff ``-k_p L - k_v L'`` is a builtin affine bias, integrated implicitly).

Without a C compiler the plugins are stripped (:func:`strip_plugins`) and the same force and
signals are applied from Python, through ``qfrc_applied`` and ``ctrl`` (:func:`interaction_force`,
:meth:`Swimmer.controls`): slower, same numbers.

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

from .. import hydro
from . import plugin
from ..errors import DivergenceError, HydroError, NodeCrossingError, SimulationError
from ..forcing import Forcing, fourier
from ..params import ParameterError, Params
from ..settings import PERIOD, check_choice

VARIANTS = ("two-muscle", "muscle-spring", "prescribed")
MJCF_FILES = {"two-muscle": "two_muscle.xml", "muscle-spring": "muscle_spring.xml",
              "prescribed": "prescribed.xml"}
INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
               "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
               "euler": mujoco.mjtIntegrator.mjINT_EULER}
DEFAULT_CE_FRACTION = 0.6
# Servo of a prescribed arm, relative to the sphere drag 6 pi alpha: the arm follows its
# reference with a velocity error of order (tension) / k_v and a position time constant k_v/k_p.
SERVO_KV = 1e4
SERVO_RATE = 20.0
#: Names of the hydro plugin instance and of the drive instances in the MJCF files.
HYDRO_INSTANCE = "hydro"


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
class Signal:
    """A time signal driving one actuator: ``c0 + sum_j a_j sin(j omega t) + b_j cos(j omega t)``.

    The same numbers are the config of the actuator's ``mjswim.signal`` plugin instance
    (``instance``) and, on the Python force path, the control written each step.
    """

    actuator: int
    instance: str
    c0: float
    omega: float
    harmonics: tuple[tuple[int, float, float], ...]

    def value(self, t):
        return fourier(t, self.harmonics, self.c0, self.omega)

    def config(self) -> dict:
        """The plugin instance's config attributes."""
        return plugin.signal_config(c0=self.c0, omega=self.omega, harmonics=self.harmonics)


@dataclass(frozen=True)
class Swimmer:
    """A compiled MuJoCo swimmer and what a runner needs to read it.

    ``drag`` is the Stokes drag 6 pi alpha of one sphere; ``implicit_drag * drag`` of it is joint
    damping.  ``sphere_qpos``/``sphere_dof``: addresses of x_1, x_2, x_3 (qpos is the x
    coordinate).  ``ce_qpos[i]``: address of arm i's contractile-element joint (its value is the CE
    length), ``None`` for an arm without a muscle.  ``s0[i]``/``c0[i]``: rest lengths of arm i's
    series spring and CE.  ``signals``: the drives of the actuators (muscle tensions, servo
    feed-forward).  ``force_path``: ``"plugin"`` (the model carries the engine plugins) or
    ``"python"`` (stripped: the runner applies :func:`interaction_force` and :meth:`controls`).
    ``hydro_state``: address in ``plugin_state`` of the hydro plugin's error record (plugin path).
    ``spec``: the MjSpec it was compiled from (``spec.to_xml()`` is the swimmer as an MJCF file).
    """

    model: mujoco.MjModel = field(repr=False, compare=False)
    spec: mujoco.MjSpec = field(repr=False, compare=False)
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
    signals: tuple[Signal, ...]
    force_path: str
    hydro_state: int | None
    arm_actuators: tuple[tuple[int, ...], tuple[int, ...]]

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
        arm, minus the actuator forces along a prescribed arm (servo bias and feed-forward;
        positive: the arm pulls its spheres together, as the paper's T).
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
                tau[i] = -actuator_force[list(self.arm_actuators[i])].sum(axis=0)
        return tau

    def controls(self, t: float) -> np.ndarray:
        """ctrl at time ``t`` on the Python force path: each signal on its (motor) actuator."""
        u = np.zeros(self.model.nu)
        for sig in self.signals:
            u[sig.actuator] = sig.value(t)
        return u

    # -- the runner's protocol (mjswim.engine.runner) -------------------------------------------------
    @property
    def error_states(self) -> tuple[int, ...]:
        """Addresses in ``plugin_state`` of the error records of this model's plugin instances."""
        return () if self.hydro_state is None else (self.hydro_state,)

    def apply_python_forces(self, data: mujoco.MjData) -> None:
        """The Python force path's share of a step: the drives into ``ctrl``, the interaction
        force into ``qfrc_applied``."""
        data.ctrl[:] = self.controls(data.time)
        data.qfrc_applied[:] = interaction_force(self, data.qpos, data.qvel)

    def check_state(self, data: mujoco.MjData) -> None:
        """The plugin's per-step checks in Python: raise if the state is not admissible."""
        q, v = data.qpos, data.qvel
        t = float(data.time)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            self.raise_for(plugin.code("NONFINITE"), t, -1, -1, math.nan)
        vs = v[list(self.sphere_dof)]
        for i in range(3):
            if abs(vs[i]) * self.timestep > self.alpha:
                self.raise_for(plugin.code("UNSTABLE"), t, i, -1, vs[i])
        L = self.arm_lengths(q)
        for i in range(2):
            if L[i] <= 2.0 * self.alpha:
                self.raise_for(plugin.code("OVERLAP"), t, i, i + 1, L[i])
        node = 0
        for i in range(2):
            if self.ce_qpos[i] is not None:
                c = q[self.ce_qpos[i]]
                if not c > 0:
                    self.raise_for(plugin.code("CE_LENGTH"), t, node, -1, c)
                if not L[i] - c > 0:
                    self.raise_for(plugin.code("SERIES_LENGTH"), t, node, -1, L[i] - c)
                node += 1

    def raise_for(self, code: int, t: float, i: int, j: int, value: float):
        """Raise the exception for an error record ``(code, t, i, j, value)`` (layout and codes:
        :data:`mjswim.engine.plugin.ERRORS`), in this swimmer's words (arms, rest-length split)."""
        where = f"at t* = {t:.6g} (period {t / PERIOD:.3f})"
        name = plugin.ERRORS[code].name if code in plugin.ERRORS else "UNKNOWN"
        if name == "NONFINITE":
            raise DivergenceError(
                f"the state became non-finite {where}: the integration diverged; use a smaller --dt "
                "or a larger --stokes-number")
        if name == "UNSTABLE":
            raise DivergenceError(
                f"sphere {i + 1} moved more than its radius in one step {where} (speed {value:.3g}, "
                f"dt = {self.timestep:.3g}): the integration is unstable; use a smaller --dt or a "
                "larger --stokes-number")
        if name == "OVERLAP":
            arm = f"arm {min(i, j) + 1}" if abs(i - j) == 1 else f"spheres {i + 1} and {j + 1}"
            raise HydroError(
                f"spheres overlap {where}: {arm} has length {value:.6g} < 2a = {2 * self.alpha:.6g}. "
                "The mobility relations hold only for separated spheres; reduce the forcing "
                "amplitude eps or the radius alpha")
        if name == "INDEFINITE":
            raise HydroError(
                f"the {self.mobility} mobility matrix is not positive definite {where} (pivot "
                f"{value:.3g}): the spheres are too close for this mobility model; use a smaller "
                "eps or alpha, or --mobility rpy")
        if name in ("CE_LENGTH", "SERIES_LENGTH"):
            arms = [k for k in range(2) if self.ce_qpos[k] is not None]
            arm = arms[i] if 0 <= i < len(arms) else max(i, 0)
            part = "contractile element" if name == "CE_LENGTH" else "series spring"
            raise NodeCrossingError(
                f"the {part} of arm {arm + 1} reached length {value:.6g} <= 0 {where}: the internal "
                f"node left the segment between its spheres. Reduce eps, or move the rest-length "
                f"split (ce_fraction = {self.ce_fraction:g}, CE rest length {self.c0[arm]:.4g}, "
                f"series spring {self.s0[arm]:.4g}) towards the element that runs out of length")
        raise SimulationError(f"unknown error code {code} {where}")


def load_spec(variant: str, *, plugins: bool = True) -> mujoco.MjSpec:
    """The one loader: the variant's MJCF from the installed package ``mjswim.mjcf``.

    ``plugins``: keep the engine plugins the file declares (the library is built and
    registered first, :func:`mjswim.engine.plugin.load`), or strip them (:func:`strip_plugins`) for the
    pure-Python force path.
    """
    if variant not in MJCF_FILES:
        raise ParameterError(f"variant={variant!r}: choose one of {', '.join(VARIANTS)}")
    text = resources.files("mjswim.mjcf").joinpath(MJCF_FILES[variant]).read_text()
    if plugins:
        plugin.load()
        return mujoco.MjSpec.from_string(text)
    return mujoco.MjSpec.from_string(strip_plugins(text))


def strip_plugins(xml: str) -> str:
    """The same MJCF without mjswim's engine plugins, for the pure-Python force path.

    The ``<extension>`` block goes, and each actuator driven by an ``mjswim.signal`` instance
    becomes a motor on the same transmission (same name, joint or tendon, gear), whose control
    the Python path sets from the same Fourier series each step (:attr:`Swimmer.signals`).
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    for ext in root.findall("extension"):
        root.remove(ext)
    for block in root.findall("actuator"):
        for el in block:
            if el.tag == "plugin":
                el.tag = "motor"
                for key in ("plugin", "instance"):
                    el.attrib.pop(key, None)
    return ET.tostring(root, encoding="unicode")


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


def resolve_force_path(force_path: str) -> str:
    """``"plugin"`` or ``"python"``: ``"plugin"`` registers the engine plugins (or raises
    :class:`~mjswim.errors.PluginUnavailable` saying why not); ``"auto"`` is the plugin where it can
    be built here, else the Python force with one warning per process
    (:func:`mjswim.engine.plugin.warn_fallback`)."""
    check_choice("force_path", force_path, ("auto", "plugin", "python"))
    if force_path == "python":
        return force_path
    try:
        plugin.load()
    except plugin.PluginUnavailable as err:
        if force_path == "plugin":
            raise
        plugin.warn_fallback(str(err))
        return "python"
    return "plugin"


def _instance(spec: mujoco.MjSpec, name: str):
    for p in spec.plugins:
        if p.name == name:
            return p
    raise ParameterError(f"the MJCF declares no plugin instance {name!r}")


def build(params: Params | Stroke, forcing: Forcing | None = None, eps: float = 0.0, *,
          mobility: str = "oseen", stokes_number: float = 1e-3, timestep: float = 2 * math.pi / 2000,
          ce_fraction: float = DEFAULT_CE_FRACTION, integrator: str | None = None,
          implicit_drag: float | None = None, force_path: str = "auto") -> Swimmer:
    """Compile the swimmer for ``params`` (a muscle variant) or a :class:`Stroke` (prescribed).

    ``eps`` scales the forcing (sigma = eps * sigma~).  ``integrator``: None picks
    :func:`default_integrator`.  ``implicit_drag``: the joint damping of a sphere in units of its
    Stokes drag 6 pi alpha (see :func:`implicit_drag_factor`; None: from the rest geometry).
    ``force_path``: ``"plugin"``, ``"python"`` or ``"auto"`` (:func:`resolve_force_path`).
    """
    if integrator is None:
        integrator = default_integrator("prescribed" if isinstance(params, Stroke) else params.variant)
    hydro.check_mobility(mobility)
    check_choice("integrator", integrator, tuple(INTEGRATORS))
    if not (math.isfinite(stokes_number) and stokes_number > 0):
        raise ParameterError(
            f"stokes_number={stokes_number!r} must be positive: the masses regularise the "
            "overdamped model and St -> 0 is reached by extrapolation, not by St = 0")
    if not (math.isfinite(timestep) and 0 < timestep <= 0.5):
        raise ParameterError(f"timestep={timestep!r} must lie in (0, 0.5] (dimensionless; the "
                             "period is 2 pi)")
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
    force_path = resolve_force_path(force_path)
    spec = load_spec(variant, plugins=force_path == "plugin")
    spec.option.timestep = timestep
    spec.option.integrator = INTEGRATORS[integrator]
    drag = 6.0 * math.pi * alpha
    if implicit_drag is None:
        implicit_drag = implicit_drag_factor(alpha, mobility, np.array(lambdas)[:, None])
    if not (implicit_drag == 0.0 or (math.isfinite(implicit_drag) and implicit_drag >= 1.0)):
        raise ParameterError(f"implicit_drag={implicit_drag!r} must be >= 1 (joint damping in units "
                             "of the Stokes drag 6 pi alpha), or 0 to leave the whole drag explicit")
    b_joint = implicit_drag * drag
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
    drives = []          # (actuator name, instance name, c0, harmonics)
    nodes = []           # hydro plugin's node checks: CE joint, body A, body B
    if variant == "prescribed":
        kv = SERVO_KV * drag
        kp = SERVO_RATE * kv
        for i in range(2):
            spec.actuator(f"servo{i + 1}").biasprm[:3] = [0.0, -kp, -kv]
            # L = lam + d cos(t + p) = lam + d cos p cos t - d sin p sin t; L' = -d sin(t + p):
            # feed-forward kp L + kv L'.
            d, ph, lam = stroke.d[i], stroke.phi[i], lambdas[i]
            sin_c = -kp * d * math.sin(ph) - kv * d * math.cos(ph)
            cos_c = kp * d * math.cos(ph) - kv * d * math.sin(ph)
            drives.append((f"drive{i + 1}", f"drive{i + 1}", kp * lam, ((1, sin_c, cos_c),)))
    else:
        for i in params.muscle_arms:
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
            harmonics = tuple((j, eps * a, eps * b) for j, a, b in forcing.arms[i])
            drives.append((f"muscle{i + 1}", f"sigma{i + 1}", 0.0, harmonics))
            nodes.append((f"ce{i + 1}", f"sphere{i + 1}", f"sphere{i + 2}"))
        if variant == "muscle-spring":
            spring = spec.tendon("spring1")
            spring.stiffness = [params.H, 0.0, 0.0]
            spring.springlength = [lambdas[0], lambdas[0]]

    if force_path == "plugin":
        _instance(spec, HYDRO_INSTANCE).config = plugin.hydro_config(
            ["sphere1", "sphere2", "sphere3"], alpha, mobility, damping=b_joint, nodes=nodes)
        for _, inst, c, harm in drives:
            _instance(spec, inst).config = Signal(0, inst, c, 1.0, harm).config()
    # With the plugins, one that refuses its config says why (not MuJoCo's "init failed").
    model = plugin.compile_spec(spec) if force_path == "plugin" else spec.compile()

    def jid(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def aid(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)

    sphere_j = [jid(f"x{i + 1}") for i in range(3)]
    sphere_qpos = tuple(int(model.jnt_qposadr[j]) for j in sphere_j)
    sphere_dof = tuple(int(model.jnt_dofadr[j]) for j in sphere_j)
    ce_qpos, ce_dof = [None, None], [None, None]
    for i in range(2):
        j = jid(f"ce{i + 1}")
        if j >= 0:
            ce_qpos[i], ce_dof[i] = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
    signals = tuple(Signal(aid(act), inst, float(c), 1.0, harm) for act, inst, c, harm in drives)
    arm_actuators = tuple(tuple(a for a in (aid(f"servo{i + 1}"), aid(f"drive{i + 1}")) if a >= 0)
                          for i in range(2))
    hydro_state = None
    if force_path == "plugin":
        inst = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, HYDRO_INSTANCE)
        hydro_state = int(model.plugin_stateadr[inst])
    return Swimmer(model=model, spec=spec, variant=variant, mobility=mobility, stokes_number=float(stokes_number),
                   timestep=float(timestep), integrator=integrator, alpha=float(alpha), drag=drag,
                   implicit_drag=float(implicit_drag), params=None if stroke else params,
                   forcing=forcing, eps=float(eps), stroke=stroke, ce_fraction=float(ce_fraction),
                   sphere_qpos=sphere_qpos, sphere_dof=sphere_dof, ce_qpos=tuple(ce_qpos),
                   ce_dof=tuple(ce_dof), s0=tuple(s0), c0=tuple(c0), signals=signals,
                   force_path=force_path, hydro_state=hydro_state, arm_actuators=arm_actuators)


def interaction_force(sw: Swimmer, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """Generalised force of the fluid beyond the joint damping, ``-(R(q) - b0 I) v`` (nv,).

    The pure-Python reference of the ``mjswim.hydro`` plugin: ``R`` from :func:`hydro.resistance_matrix`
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

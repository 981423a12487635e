"""Bead swimmers (swimmer files, :mod:`mjswim.swimmers`) as MuJoCo multibody models, run and
extrapolated to the overdamped limit.

The frame of the model is ``mjcf/beads.xml``; :func:`build` adds through MjSpec, in the package's
dimensionless units (mu = omega = 1):

* each sphere i: a body at its file position on three slide joints (x, y, z; qpos are its
  absolute coordinates), free to move in 3D, mass ``St 6 pi a_i`` (every inertial relaxation
  time St), joint damping ``kappa 6 pi a_i`` (the isolated drag, implicit; kappa >= 1 sized over
  the orbit as for the paper's swimmers);
* each arm k: a spatial tendon between the two sphere centres (its length, the distance, stays
  above the sum of the radii, so it never passes through zero and its pull never reverses), and
  - a prescribed arm: a stiff servo, the builtin affine bias ``-k_p L - k_v L'`` (implicit in
    the discrete integrator) plus the feed-forward ``k_p L_ref(t) + k_v L_ref'(t)`` from
    ``mjswim.signal``;
  - a spring arm: the tendon's own stiffness, rest length and damping;
  - a muscle arm: an ``mjswim.hill`` actuator, the paper's Hill muscle with a massless node
    (its activation is the contractile element's length c; tension ``K (L - c - s0)``);
* the ``mjswim.hydro`` plugin over all spheres: ``-(R(x) - kappa B) v``.

On the Python force path the same model is built without plugins: the interaction force goes
through ``qfrc_applied`` (:func:`mjswim.hydro.drag_forces`), each feed-forward is a motor's
control, and each muscle a builtin ``general`` actuator with an integrator activation
(force ``K act + K s0 - K L``, the same law) whose control, the CE rate, is computed from the
same force balance in Python each step.

:func:`simulate_swimmer` starts on the general overdamped route's periodic orbit
(:func:`mjswim.models.beads.periodic_orbit`), runs ``levels`` Stokes numbers and time steps halved
together, and extrapolates the displacement and rotation per period (Richardson) to St, dt -> 0.
Both are measured as :meth:`mjswim.models.beads.BeadModel.period_motion` measures them, in the
swimmer's frame at the start of the last period.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from importlib import resources

import mujoco
import numpy as np

from .. import hydro
from . import plugin, runner
from ..models.beads import BeadModel, BeadOrbit
from ..errors import DivergenceError, HydroError, NodeCrossingError, ParameterError, SimulationError
from ..forcing import fourier
from .multibody import (DEFAULT_CE_FRACTION, INTEGRATORS, SERVO_KV, SERVO_RATE, Signal,
                        resolve_force_path)
from ..models.reduced import UnrealisableMuscle
from ..settings import PERIOD, RunSettings, check_choice
from ..swimmers import SwimmerSpec

DEFAULTS = RunSettings()


@dataclass(frozen=True)
class HillArm:
    """A muscle arm's Hill element in the model: actuator, activation address, constants."""

    arm: int
    actuator: int
    act: int
    K: float
    kp: float
    B: float
    s0: float
    c0: float
    harmonics: tuple

    def tension(self, L: float, c: float) -> float:
        return self.K * (L - c - self.s0)

    def rate(self, t: float, L: float, c: float) -> float:
        """dc/dt* from the CE force balance tau = sigma + B c' + kp (c - c0) (eqs. ODE3-ODE4)."""
        sigma = float(fourier(t, self.harmonics))
        return (self.tension(L, c) - sigma - self.kp * (c - self.c0)) / self.B


@dataclass(frozen=True)
class BeadSwimmer:
    """A compiled bead swimmer and what the runner needs to read it (see the module docstring).

    ``sphere_qpos``/``sphere_dof`` (N, 3): addresses of each sphere's x, y, z; ``hills``: the
    muscle arms' Hill elements; ``signals``: the servo feed-forwards.
    """

    model: mujoco.MjModel = field(repr=False, compare=False)
    spec: mujoco.MjSpec = field(repr=False, compare=False)
    swimmer: SwimmerSpec = field(repr=False)
    eps: float
    mobility: str
    stokes_number: float
    timestep: float
    integrator: str
    implicit_drag: float
    ce_fraction: float | None
    force_path: str
    radii: np.ndarray = field(repr=False)
    sphere_qpos: np.ndarray = field(repr=False)
    sphere_dof: np.ndarray = field(repr=False)
    hills: tuple[HillArm, ...]
    signals: tuple[Signal, ...]
    error_states: tuple[int, ...]

    @property
    def steps_per_period(self) -> int:
        return int(round(PERIOD / self.timestep))

    def positions(self, qpos) -> np.ndarray:
        """(N, 3) sphere centres of qpos (nq,), or (S, N, 3) of qpos (S, nq)."""
        return np.asarray(qpos)[..., self.sphere_qpos]

    def arm_lengths(self, x) -> np.ndarray:
        pairs = np.array([arm.spheres for arm in self.swimmer.arms])
        return np.linalg.norm(x[..., pairs[:, 1], :] - x[..., pairs[:, 0], :], axis=-1)

    def tensions_of(self, t: float, qpos, qvel, act) -> np.ndarray:
        """Arm tensions (positive: the arm pulls its spheres together) of the state at ``t``:
        a spring's ``stiffness (L - rest) + damping L'``, a muscle's ``K (L - c - s0)``, and the
        prescribed arms' from the force balance of the spheres, the arms' forces against the
        fluid's ``-R v`` (least squares; the spheres' inertia, O(St), is left to the
        extrapolation).  Not from the servo law: its velocity gain multiplies the O(dt) error of
        the tracking velocity by 1e4 times the drag."""
        x, v = self.positions(qpos), np.asarray(qvel)[self.sphere_dof]
        L = self.arm_lengths(x)
        arms = self.swimmer.arms
        T = np.zeros(len(arms))
        B = np.zeros((x.size, len(arms)))            # force on the spheres per unit tension
        for k, arm in enumerate(arms):
            i, j = arm.spheres
            e = (x[j] - x[i]) / L[k]
            B[3 * i:3 * i + 3, k], B[3 * j:3 * j + 3, k] = e, -e
            if arm.kind == "spring":
                T[k] = arm.stiffness * (L[k] - arm.rest) + arm.damping * float(e @ (v[j] - v[i]))
        for h in self.hills:
            T[h.arm] = h.tension(L[h.arm], act[h.act])
        prescribed = [k for k, arm in enumerate(arms) if arm.kind == "prescribed"]
        if prescribed:
            fluid = hydro.drag_forces(x, self.radii, v, 1.0, self.mobility).ravel()
            rest = -fluid - B @ T
            T[prescribed] = np.linalg.lstsq(B[:, prescribed], rest, rcond=None)[0]
        return T

    # -- the runner's protocol -----------------------------------------------------------------
    def apply_python_forces(self, data: mujoco.MjData) -> None:
        t = float(data.time)
        for sig in self.signals:
            data.ctrl[sig.actuator] = sig.value(t)
        x = self.positions(data.qpos)
        L = self.arm_lengths(x)
        for h in self.hills:
            data.ctrl[h.actuator] = h.rate(t, L[h.arm], data.act[h.act])
        v = data.qvel[self.sphere_dof]
        b0 = self.implicit_drag * 6.0 * math.pi * self.radii
        f = hydro.drag_forces(x, self.radii, v, 1.0, self.mobility) + b0[:, None] * v
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[self.sphere_dof.ravel()] = f.ravel()

    def check_state(self, data: mujoco.MjData) -> None:
        t = float(data.time)
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            self.raise_for(plugin.code("NONFINITE"), t, -1, -1, math.nan)
        v = data.qvel[self.sphere_dof]
        speed = np.linalg.norm(v, axis=1)
        for i in np.nonzero(speed * self.timestep > self.radii)[0]:
            self.raise_for(plugin.code("UNSTABLE"), t, int(i), -1, float(speed[i] * self.timestep))
        x = self.positions(data.qpos)
        n = len(x)
        for i in range(n):
            for j in range(i + 1, n):
                r = float(np.linalg.norm(x[j] - x[i]))
                if r <= self.radii[i] + self.radii[j]:
                    self.raise_for(plugin.code("OVERLAP"), t, i, j, r)
        L = self.arm_lengths(x)
        for h in self.hills:
            c = data.act[h.act]
            if not c > 0:
                self.raise_for(plugin.code("CE_LENGTH"), t, h.actuator, -1, c)
            if not L[h.arm] - c > 0:
                self.raise_for(plugin.code("SERIES_LENGTH"), t, h.actuator, -1, L[h.arm] - c)

    def raise_for(self, code: int, t: float, i: int, j: int, value: float):
        where = f"at t* = {t:.6g} (period {t / PERIOD:.3f})"
        name = plugin.ERRORS[code].name if code in plugin.ERRORS else "UNKNOWN"
        if name == "NONFINITE":
            raise DivergenceError(f"the state became non-finite {where}: the integration diverged; "
                                  "use a smaller --dt or a larger --stokes-number")
        if name == "UNSTABLE":
            raise DivergenceError(f"sphere {i} moved {value:.3g}, more than its radius, in one step "
                                  f"{where}: the integration is unstable; use a smaller --dt or a "
                                  "larger --stokes-number")
        if name == "OVERLAP":
            raise HydroError(f"spheres {i} and {j} overlap {where} (centres {value:.6g} apart): the "
                             "mobility relations hold only for separated spheres; reduce the "
                             "amplitudes or the radii")
        if name == "INDEFINITE":
            raise HydroError(f"the {self.mobility} mobility matrix is not positive definite {where} "
                             f"(pivot {value:.3g}): the spheres are too close for this mobility "
                             "model; reduce the amplitudes or the radii, or use --mobility rpy")
        if name in ("CE_LENGTH", "SERIES_LENGTH"):
            arm = next((h.arm for h in self.hills if h.actuator == i), i)
            part = "contractile element" if name == "CE_LENGTH" else "series spring"
            raise NodeCrossingError(
                f"the {part} of arms[{arm}] reached length {value:.6g} <= 0 {where}: reduce eps, "
                f"or move the rest-length split (ce_fraction = {self.ce_fraction}) towards the "
                "element that runs out of length")
        raise SimulationError(f"unknown error code {code} {where}")


def load_frame() -> mujoco.MjSpec:
    """The frame of every bead swimmer, ``mjcf/beads.xml``, from the installed package."""
    return mujoco.MjSpec.from_string(resources.files("mjswim.mjcf").joinpath("beads.xml").read_text())


def default_integrator(swimmer: SwimmerSpec) -> str:
    """``discrete`` where a servo or a damped spring couples spheres (tendons across kinematic
    trees, which only the discrete integrator treats implicitly), else ``implicitfast``."""
    stiff = any(a.kind == "prescribed" or (a.kind == "spring" and a.damping > 0) for a in swimmer.arms)
    return "discrete" if stiff else "implicitfast"


def implicit_drag_factor(radii, mobility: str, positions, margin: float = 1.5) -> float:
    """kappa >= 1 with every eigenvalue of ``(kappa B)^-1/2 R (kappa B)^-1/2`` below ``margin``
    over the configurations ``positions`` (S, N, 3): the lagged explicit part of the drag stays
    stable as m / dt -> 0 (see :func:`mjswim.engine.multibody.implicit_drag_factor`)."""
    b = np.repeat(6.0 * math.pi * np.asarray(radii, float), 3)
    s = 1.0 / np.sqrt(b)
    worst = 0.0
    for x in positions:
        R = hydro.resistance_3n(x, radii, 1.0, mobility)
        worst = max(worst, float(np.linalg.eigvalsh(s[:, None] * R * s[None, :])[-1]))
    return max(1.0, worst / margin)


def rest_length_split(swimmer: SwimmerSpec, orbit: BeadOrbit, margin: float = 0.5) -> float | None:
    """The CE share of each muscle's rest length that keeps every series spring and CE at positive
    length over the orbit (the middle of the feasible range), or None without muscles."""
    muscles = swimmer.muscles
    if not muscles:
        return None
    lo, hi = 0.0, 1.0
    for k in muscles:
        arm = swimmer.arms[k]
        stretch = orbit.tensions[:, k] / arm.K
        s0_min = max(0.0, -float(np.min(stretch)))
        s0_max = float(np.min(orbit.lengths[:, k] - stretch))
        lo, hi = max(lo, 1.0 - s0_max / arm.rest), min(hi, 1.0 - s0_min / arm.rest)
    if not lo < hi:
        raise UnrealisableMuscle(
            "no split of the muscle arms' rest length keeps both the series spring and the "
            "contractile element at positive length on this orbit: the linear muscle is not "
            "physically realisable here; reduce eps (or raise K)")
    return lo + margin * (hi - lo)


def build(swimmer: SwimmerSpec, eps: float | None = None, *, mobility: str | None = None,
          stokes_number: float = 1e-2, timestep: float = PERIOD / 1000,
          ce_fraction: float | None = None, integrator: str | None = None,
          implicit_drag: float = 1.0, force_path: str = "auto") -> BeadSwimmer:
    """Compile ``swimmer`` (see the module docstring).  ``ce_fraction``: the contractile
    element's share of each muscle's rest length (None: 0.6); ``eps`` scales every muscle's
    forcing (required when there are muscles)."""
    swimmer = swimmer.with_mobility(mobility)
    if swimmer.muscles and eps is None:
        raise ParameterError("this swimmer has muscle arms: give eps (--eps)")
    eps = 0.0 if eps is None else float(eps)
    integrator = default_integrator(swimmer) if integrator is None else integrator
    check_choice("integrator", integrator, tuple(INTEGRATORS))
    ce_fraction = DEFAULT_CE_FRACTION if ce_fraction is None and swimmer.muscles else ce_fraction
    force_path = resolve_force_path(force_path)
    use_plugins = force_path == "plugin"
    spec = load_frame()
    spec.option.timestep = timestep
    spec.option.integrator = INTEGRATORS[integrator]
    radii = swimmer.radii
    drag = 6.0 * math.pi * radii
    names = [f"sphere{i}" for i in range(len(radii))]
    for i, (sphere, name) in enumerate(zip(swimmer.spheres, names)):
        body = spec.worldbody.add_body(name=name, pos=list(sphere.position))
        m = stokes_number * drag[i]
        body.mass, body.inertia = m, [m * 1e-2] * 3
        for axis, label in enumerate("xyz"):
            direction = [0.0, 0.0, 0.0]
            direction[axis] = 1.0
            body.add_joint(name=f"{name}_{label}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=direction,
                           ref=float(sphere.position[axis]), damping=[implicit_drag * drag[i], 0, 0])
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[sphere.radius, 0, 0],
                      material="sphere")
        body.add_site(name=name)
    drives, hill_specs = [], []
    for k, arm in enumerate(swimmer.arms):
        i, j = arm.spheres
        tendon = spec.add_tendon(name=f"arm{k}")
        tendon.wrap_site(names[i])
        tendon.wrap_site(names[j])
        if arm.kind == "spring":
            tendon.stiffness = [arm.stiffness, 0.0, 0.0]
            tendon.springlength = [arm.rest, arm.rest]
            tendon.damping = [arm.damping, 0.0, 0.0]
        elif arm.kind == "prescribed":
            kv = SERVO_KV * 0.5 * (drag[i] + drag[j])
            kp = SERVO_RATE * kv
            spec.add_actuator(name=f"servo{k}", trntype=mujoco.mjtTrn.mjTRN_TENDON, target=f"arm{k}",
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[0.0] + [0.0] * 9,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                              biasprm=[0.0, -kp, -kv] + [0.0] * 7)
            # L = rest + d cos(t + p): feed-forward kp L + kv L' as one Fourier series.
            d, ph = arm.amplitude, arm.phase
            harm = ((1, -kp * d * math.sin(ph) - kv * d * math.cos(ph),
                     kp * d * math.cos(ph) - kv * d * math.sin(ph)),)
            drives.append((k, f"drive{k}", kp * arm.rest, harm))
        else:
            c0 = ce_fraction * arm.rest
            B = arm.K / arm.Js
            harm = tuple((jj, eps * a, eps * b) for jj, a, b in arm.forcing)
            hill_specs.append((k, f"muscle{k}", dict(K=arm.K, kp=arm.Jp * B, B=B, s0=arm.rest - c0,
                                                     c0=c0), harm))
    for k, name, c0, harm in drives:
        if use_plugins:
            plugin.add_instance(spec, plugin.SIGNAL, name, plugin.signal_config(c0=c0, harmonics=harm))
            plugin.add_actuator(spec, name, plugin.SIGNAL, name, tendon=f"arm{k}")
        else:
            spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_TENDON, target=f"arm{k}")
    for k, name, const, harm in hill_specs:
        if use_plugins:
            plugin.add_instance(spec, plugin.HILL, name, plugin.hill_config(sigma_harmonics=harm, **const))
            plugin.add_actuator(spec, name, plugin.HILL, name, tendon=f"arm{k}")
        else:
            K = const["K"]
            spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_TENDON, target=f"arm{k}",
                              dyntype=mujoco.mjtDyn.mjDYN_INTEGRATOR, actdim=1,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[K] + [0.0] * 9,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                              biasprm=[K * const["s0"], -K, 0.0] + [0.0] * 7)
    if use_plugins:
        plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
            names, radii, swimmer.mobility, damping=implicit_drag * drag))
        model = plugin.compile_spec(spec)
    else:
        model = spec.compile()

    def jnt(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def act(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)

    sphere_qpos = np.array([[model.jnt_qposadr[jnt(f"{n}_{c}")] for c in "xyz"] for n in names])
    sphere_dof = np.array([[model.jnt_dofadr[jnt(f"{n}_{c}")] for c in "xyz"] for n in names])
    hills = tuple(HillArm(k, act(name), int(model.actuator_actadr[act(name)]), c["K"], c["kp"],
                          c["B"], c["s0"], c["c0"], harm) for k, name, c, harm in hill_specs)
    signals = tuple(Signal(act(name), name, c0, 1.0, harm) for k, name, c0, harm in drives)
    states = ()
    if use_plugins:
        states = tuple(int(model.plugin_stateadr[p]) for p in range(model.nplugin)
                       if model.plugin_statenum[p] > 0)
    return BeadSwimmer(model=model, spec=spec, swimmer=swimmer, eps=eps, mobility=swimmer.mobility,
                       stokes_number=float(stokes_number), timestep=float(timestep),
                       integrator=integrator, implicit_drag=float(implicit_drag),
                       ce_fraction=ce_fraction, force_path=force_path, radii=radii,
                       sphere_qpos=sphere_qpos, sphere_dof=sphere_dof, hills=hills,
                       signals=signals, error_states=states)


def start_state(sw: BeadSwimmer, data: mujoco.MjData, orbit: BeadOrbit) -> None:
    """The overdamped orbit at t* = 0: positions, velocities and each muscle's CE length."""
    mujoco.mj_resetData(sw.model, data)
    data.qpos[sw.sphere_qpos] = orbit.positions[0]
    data.qvel[sw.sphere_dof] = orbit.velocities[0]
    for h in sw.hills:
        data.act[h.act] = orbit.lengths[0, h.arm] - h.s0 - orbit.tensions[0, h.arm] / h.K
    runner.forward(sw, data)
    sw.check_state(data)


# -- runs and extrapolation ------------------------------------------------------------------------

def work(swimmer: SwimmerSpec, eps: float, t: np.ndarray, lengths: np.ndarray,
         tensions: np.ndarray) -> float:
    """W of the active elements over one period from samples ``t`` (S,) spanning it, endpoints
    included, arm ``lengths`` and ``tensions`` (S, arms): a muscle delivers
    ``int sigma (tau'/K - L') dt = -int sigma' (tau/K - L) dt`` (by parts; the boundary term
    vanishes on a periodic orbit), a prescribed arm ``-int T L' dt`` with its exact rate L'; the
    trapezoidal rule on these periodic integrands is spectrally accurate."""
    total = 0.0
    for k, arm in enumerate(swimmer.arms):
        if arm.kind == "muscle":
            dsigma = eps * fourier(t, arm.forcing, derivative=1)
            total -= float(np.trapezoid(dsigma * (tensions[:, k] / arm.K - lengths[:, k]), t))
        elif arm.kind == "prescribed":
            total -= float(np.trapezoid(tensions[:, k] * arm.rate(t), t))
    return total


@dataclass(frozen=True)
class BeadRun:
    """One run at fixed St and dt: samples ``t``, ``positions`` (S, N, 3), arm ``lengths`` and
    ``tensions`` (S, arms); ``displacement``, ``rotation`` over the last period (swimmer's
    frame at its start)."""

    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    displacement: np.ndarray
    rotation: np.ndarray
    stokes_number: float
    timestep: float
    steps: int
    samples_per_period: int
    wall_s: float


def run(sw: BeadSwimmer, periods: int, orbit: BeadOrbit, *, samples_per_period: int = 100,
        hooks=(), coarse: int | None = None) -> BeadRun:
    """Advance ``sw`` from ``orbit``'s start for ``periods`` periods through the one runner loop
    (``coarse``: as :func:`mjswim.simulate.run`)."""
    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise ParameterError(f"periods={periods!r} must be a positive integer")
    n = sw.steps_per_period
    if abs(n * sw.timestep - PERIOD) > 1e-9 * PERIOD:
        raise ParameterError(f"timestep={sw.timestep!r} does not divide the period 2 pi")
    samples_per_period = max(1, min(int(samples_per_period), coarse or n))
    data = mujoco.MjData(sw.model)
    start_state(sw, data, orbit)
    rec = runner.Recorder()
    wall0 = time.perf_counter()
    steps = runner.run(sw, data, runner.chunks(n, samples_per_period, int(periods), coarse),
                       [rec, *hooks])
    wall = time.perf_counter() - wall0
    X = sw.positions(rec.qpos)
    T = np.array([sw.tensions_of(*s) for s in zip(rec.t, rec.qpos, rec.qvel, rec.act)])
    model = BeadModel(sw.swimmer, sw.eps if sw.swimmer.muscles else None)
    disp, rot = model.period_motion(X[-samples_per_period - 1], X[-1])
    return BeadRun(t=rec.steps * sw.timestep, positions=X, lengths=sw.arm_lengths(X), tensions=T,
                   displacement=disp,
                   rotation=rot, stokes_number=sw.stokes_number, timestep=sw.timestep, steps=steps,
                   samples_per_period=samples_per_period, wall_s=wall)


@dataclass(frozen=True)
class BeadResult:
    """The MuJoCo route on a swimmer file: ``displacement`` and ``rotation`` (3,) over the last
    period extrapolated to St, dt -> 0 (``*_raw``: the coarsest run; ``*_error``: the
    extrapolation's estimate, max over the components), ``work`` W of the active elements over
    the last period from the extrapolated lengths and tensions (:func:`work`), the ``orbit`` of
    the overdamped route it started from, the settings as used and each run.  ``t``,
    ``positions`` (S, N, 3), ``lengths`` and ``tensions`` (S, arms): the samples, every level's
    at the same times, extrapolated as the displacement is."""

    t: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    lengths: np.ndarray = field(repr=False)
    tensions: np.ndarray = field(repr=False)
    displacement: np.ndarray
    rotation: np.ndarray
    work: float
    displacement_raw: np.ndarray
    rotation_raw: np.ndarray
    displacement_error: float
    rotation_error: float
    steps: int
    force_path: str
    integrator: str
    settings: RunSettings
    orbit: BeadOrbit = field(repr=False)
    runs: tuple[BeadRun, ...] = field(repr=False)

    @property
    def distance(self) -> float:
        return float(np.linalg.norm(self.displacement))

    @property
    def angle(self) -> float:
        return float(np.linalg.norm(self.rotation))

    def as_dict(self) -> dict:
        """The JSON output (its agreement with the orbit: :func:`mjswim.studies.crosscheck.swimmer_agreement`)."""
        return {"displacement": self.displacement.tolist(), "rotation": self.rotation.tolist(),
                "distance": self.distance, "angle": self.angle,
                "displacement_raw": self.displacement_raw.tolist(),
                "rotation_raw": self.rotation_raw.tolist(),
                "displacement_error": self.displacement_error, "rotation_error": self.rotation_error,
                "work": self.work,
                "steps": self.steps, "force_path": self.force_path, "integrator": self.integrator,
                "settings": self.settings.as_dict(),
                "levels": [{"stokes_number": r.stokes_number, "timestep": r.timestep,
                            "steps": r.steps, "displacement": r.displacement.tolist(),
                            "rotation": r.rotation.tolist()} for r in self.runs]}


def swimmer_model(swimmer: SwimmerSpec, eps: float | None = None, *,
                  settings: RunSettings | None = None, orbit: BeadOrbit | None = None,
                  level: int = 0, **overrides) -> tuple[BeadSwimmer, BeadOrbit, RunSettings]:
    """The MuJoCo model of one run, as every run is made: ``(swimmer, orbit, settings)`` (the
    counterpart of :func:`mjswim.simulate.swimmer` for swimmer files).  The mobility is the
    file's unless the settings name one (``mobility=`` in ``overrides``)."""
    from ..models.beads import periodic_orbit

    settings = (settings or DEFAULTS).replace(**overrides)
    swimmer = swimmer.with_mobility(overrides.get("mobility") or swimmer.mobility)
    settings = settings.replace(mobility=swimmer.mobility)
    if orbit is None:
        orbit = periodic_orbit(swimmer, eps if swimmer.muscles else None)
    ce = settings.ce_fraction if settings.ce_fraction is not None else rest_length_split(swimmer, orbit)
    kappa = settings.implicit_drag
    if kappa is None:
        kappa = implicit_drag_factor(swimmer.radii, swimmer.mobility,
                                     np.concatenate([orbit.positions, [swimmer.positions]]))
    settings = settings.replace(ce_fraction=ce, implicit_drag=kappa,
                                force_path=resolve_force_path(settings.force_path))
    from ..simulate import timestep_for
    dt = timestep_for(settings.timestep)
    sw = build(swimmer, eps, stokes_number=settings.stokes_number / 2**level,
               timestep=dt / 2**level if settings.extrapolation == "joint" else dt,
               ce_fraction=ce, integrator=settings.integrator, implicit_drag=kappa,
               force_path=settings.force_path)
    return sw, orbit, settings


def simulate_swimmer(swimmer: SwimmerSpec, eps: float | None = None, *,
                     settings: RunSettings | None = None, orbit: BeadOrbit | None = None,
                     **overrides) -> BeadResult:
    """Run the swimmer file's MuJoCo model at ``settings.levels`` Stokes numbers (St and dt halved
    together for ``"joint"``) and extrapolate displacement and rotation per period to St -> 0."""
    from ..simulate import richardson

    first, orbit, settings = swimmer_model(swimmer, eps, settings=settings, orbit=orbit, **overrides)
    sws = [first] + [swimmer_model(swimmer, eps, settings=settings, orbit=orbit, level=k)[0]
                     for k in range(1, settings.levels)]
    runs = [run(sw, settings.periods, orbit, samples_per_period=settings.samples_per_period,
                coarse=first.steps_per_period) for sw in sws]
    disp, derr, _ = richardson([r.displacement for r in runs])
    rot, rerr, _ = richardson([r.rotation for r in runs])
    positions, _, _ = richardson([r.positions for r in runs])
    lengths, _, _ = richardson([r.lengths for r in runs])
    tensions, _, _ = richardson([r.tensions for r in runs])
    last = slice(len(runs[0].t) - runs[0].samples_per_period - 1, len(runs[0].t))
    W = work(first.swimmer, first.eps, runs[0].t[last], lengths[last], tensions[last])
    return BeadResult(t=runs[0].t, positions=positions, lengths=lengths, tensions=tensions,
                      displacement=np.asarray(disp), rotation=np.asarray(rot), work=W,
                      displacement_raw=runs[0].displacement, rotation_raw=runs[0].rotation,
                      displacement_error=float(np.nanmax(derr)), rotation_error=float(np.nanmax(rerr)),
                      steps=sum(r.steps for r in runs), force_path=first.force_path,
                      integrator=first.integrator, settings=settings, orbit=orbit, runs=tuple(runs))


__all__ = ["BeadSwimmer", "BeadRun", "BeadResult", "HillArm", "build", "run", "simulate_swimmer", "work",
           "swimmer_model", "start_state", "implicit_drag_factor", "rest_length_split", "load_frame"]

"""The one builder: any swimmer (:class:`~mjswim.swimmers.SwimmerSpec`) as a MuJoCo model.

The paper's swimmers are swimmer specs too (:func:`mjswim.swimmers.from_params`,
:func:`mjswim.swimmers.prescribed_three_sphere`, :func:`mjswim.models.passive_arm.swimmer_spec`),
so every MuJoCo run of the package is built here.  The frame is ``mjcf/beads.xml`` (options,
visuals, defaults, a light and the cameras); :func:`build` adds through MjSpec, in the package's
dimensionless units (mu = omega = 1):

* each sphere i: a body ``sphere{i}`` at its file position, mass ``St 6 pi a_i`` (every
  inertial relaxation time is St), joint damping ``kappa 6 pi a_i`` (the isolated drag,
  implicit; kappa >= 1 from :func:`implicit_drag_factor`), on slide joints whose qpos are the
  centre's absolute coordinates;
* each arm k, a tendon ``arm{k}`` whose length is the distance of the two centres, and

  - a spring arm: the tendon's own stiffness, rest length and damping;
  - a prescribed arm: a stiff servo, the builtin affine bias ``-k_p L - k_v L'`` (implicit in
    the discrete integrator) plus the feed-forward ``k_p L_ref(t) + k_v L_ref'(t)`` of an
    ``mjswim.signal`` actuator;
  - a muscle arm: the paper's Hill element (series spring K, dashpot B = K/Js, parallel spring
    Jp B, active tension eps sigma~(t*)), its tension ``K (L - c - s0)``;

* the ``mjswim.hydro`` plugin over all spheres: the rest of the fluid force,
  ``-(R(x) - kappa B) v`` with ``R = M^-1`` of :mod:`mjswim.hydro`'s mobility;
* the file's bends (:class:`~mjswim.swimmers.BendSpec`), in the space layout, an ``mjswim.bend``
  instance over the spheres (on a line every bend is straight and exerts no force);
* under a wall mobility, the wall z = 0 as a plane geom ``wall`` (drawn only: the model has no
  contacts, the plugin's mobility is the wall's hydrodynamics), so that a video or the viewer
  shows the swimmer above its floor.

The joint layout is the builder's choice (:func:`layout_for`), not a second model:

* ``"line"`` where every centre lies on one line parallel to a coordinate axis and the mobility
  is a free-space one (the dynamics then never leaves the line): one slide joint per sphere
  along that axis, the arms fixed tendons (linear and signed: no element can reverse its pull),
  and each muscle a node body on a slide joint between its spheres whose qpos is the contractile
  element's (CE) length ``c`` (damping B and stiffness k_p: implicit), mass ``St B``, with the
  series spring a fixed tendon ``L - c`` and sigma(t) on the node's joint (``mjswim.signal``).
  This is the paper's own multibody model (``mjcf/two_muscle.xml``, ``muscle_spring.xml`` and
  ``prescribed.xml`` are what this builder writes for Tables 1 and 2 and the
  Najafi-Golestanian stroke);
* ``"space"`` otherwise: three slide joints (x, y, z) per sphere, the arms spatial tendons
  between the centres (their length stays above the radii sum, so it never passes through zero
  and the pull never reverses), each muscle an ``mjswim.hill`` actuator on its tendon: the same
  Hill element with a massless node, whose activation is ``c``.

Without a C compiler the plugins are left out and the same force and drives are applied from
Python (``force_path="python"``, :meth:`mjswim.engine.swimmer.Swimmer.apply_python_forces`):
the interaction force through ``qfrc_applied``, each drive a motor's control, each massless
muscle a builtin actuator with an integrator activation whose control, the CE rate, comes from
the same force balance.
"""

from __future__ import annotations

import math
from importlib import resources

import mujoco
import numpy as np

from .. import hydro
from . import plugin
from .swimmer import Muscle, Signal, Swimmer
from ..errors import HydroError, ParameterError, PluginUnavailable
from ..settings import (FREE_SPACE_MOBILITIES, INTEGRATORS, LAYOUTS, PERIOD, WALL_MOBILITIES,
                        check_choice)
from ..swimmers import SwimmerSpec

MJ_INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                  "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                  "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
                  "euler": mujoco.mjtIntegrator.mjINT_EULER}
#: The CE's share of a muscle's rest length when nothing sizes it on an orbit.
DEFAULT_CE_FRACTION = 0.6
# Servo of a prescribed arm, relative to the mean drag 6 pi a of its spheres: the arm follows its
# reference with a velocity error of order (tension) / k_v and a position time constant k_v/k_p.
SERVO_KV = 1e4
SERVO_RATE = 20.0
#: The name of the hydro plugin instance in every model.
HYDRO_INSTANCE = "hydro"
#: The name of the bend plugin instance of a model with bends.
BEND_INSTANCE = "bends"
#: Radius of a muscle node's drawn sphere, relative to its spheres' (it has no hydrodynamics).
NODE_RADIUS = 0.2
#: Half-size of the drawn wall (body lengths) about the swimmer's start, and its grid spacing.
WALL_HALF_SIZE = 10.0
WALL_GRID = 0.25
#: The wall's checks: two blue-greys, a quarter body length across (texture repeats per body
#: length, two checks each), so that motion over it shows.
WALL_COLOURS = ((0.55, 0.65, 0.78), (0.47, 0.57, 0.70))
WALL_CHECKS = 2.0


def layout_for(spec: SwimmerSpec, layout: str = "auto") -> tuple[str, int | None]:
    """``(layout, axis)``: ``"line"`` and its axis where the spheres of ``spec`` lie on a line
    parallel to a coordinate axis and its mobility is a free-space one, else ``"space"``
    (``layout="auto"``); ``"line"`` asked for where it cannot hold is an error."""
    check_choice("layout", layout, LAYOUTS)
    axis = spec.axis if spec.mobility in FREE_SPACE_MOBILITIES else None
    if layout == "space":
        return "space", None
    if axis is None:
        if layout == "line":
            why = ("its spheres are not on one line parallel to a coordinate axis"
                   if spec.mobility in FREE_SPACE_MOBILITIES else
                   f"the {spec.mobility} mobility moves spheres off their line")
            raise ParameterError(f"layout='line' does not hold for this swimmer: {why}; use "
                                 "layout='space' or 'auto'")
        return "space", None
    return "line", axis


def default_integrator(spec: SwimmerSpec) -> str:
    """``discrete`` where a servo or a damped spring couples spheres (tendons across kinematic
    trees, which only the discrete integrator folds into its implicit step: implicitfast keeps
    the mass matrix's sparsity and would leave the servo's velocity gain, far stiffer than
    m / dt, explicit and unstable), else ``implicitfast`` (the stiff terms are then all joint
    damping: sphere drag, a node's dashpot)."""
    stiff = any(a.kind == "prescribed" or (a.kind == "spring" and a.damping > 0) for a in spec.arms)
    return "discrete" if stiff else "implicitfast"


def implicit_drag_factor(radii, mobility: str, positions, margin: float = 1.5) -> float:
    """Joint damping of the spheres, in units of their Stokes drag 6 pi a_i, that keeps the
    explicit part of the drag stable.

    The sphere joints carry ``kappa 6 pi a_i`` as (implicit) damping and the plugin adds
    ``-(R - kappa B) v`` explicitly, with the velocity of the start of the step.  As m / dt -> 0
    that lagged term is stable only if every eigenvalue of ``(kappa B)^-1/2 R (kappa B)^-1/2``
    stays below 2 (the step maps the velocity error e to ``(1 - r / kappa) e``).  Close spheres
    make R large (up to 9 times the drag at contact), so kappa is the largest such eigenvalue
    over the configurations ``positions`` (S, N, 3) the run will see, over ``margin``, and at
    least 1: 1 for stokes, 1.33 on Table 1's orbit at eps = 0.7.

    It is found from the mobility, not its inverse: the largest eigenvalue of ``B^-1/2 R B^-1/2``
    is ``1 / lambda_min(B^1/2 M B^1/2)`` (R = M^-1).  Where every configuration lies on one line
    parallel to a coordinate axis in free space, M splits exactly into an along-line block (self
    terms ``1 / (6 pi a_i)``, pairs ``A + B``) and two equal across-line blocks (pairs ``A``),
    whose N x N spectra are M's: (2/27) of the (3N)^3 work, and none of the 3N x 3N matrix
    built.  Every configuration counts (a sample left out could be the closest approach).
    The many small spectra run on one BLAS thread (threads would only wait on each other).
    """
    from ..models.periodic import one_blas_thread

    a = np.asarray(radii, float)
    with one_blas_thread():
        smallest = _smallest_scaled_eigenvalue(a, np.asarray(positions, float), mobility)
    if not smallest > 0:
        raise HydroError(f"the {mobility} mobility matrix of these {len(a)} spheres is not positive "
                         f"definite on the orbit (smallest eigenvalue {smallest:.3g} of the scaled "
                         "matrix): the spheres come too close for this mobility model; reduce the "
                         "amplitude or the radii, or use a Rotne-Prager mobility")
    return max(1.0, 1.0 / smallest / margin)


def _smallest_scaled_eigenvalue(a: np.ndarray, X: np.ndarray, mobility: str) -> float:
    """min over the configurations X (S, N, 3) of lambda_min(B^1/2 M B^1/2)
    (:func:`implicit_drag_factor`)."""
    axis = _line_axis(X) if mobility in FREE_SPACE_MOBILITIES else None
    scale = np.sqrt(6.0 * math.pi * a)
    smallest = math.inf
    if axis is not None:
        n = len(a)
        off = ~np.eye(n, dtype=bool)
        for chunk in np.array_split(X, max(1, len(X) * n * n // 2_000_000)):
            xl = chunk[..., axis]
            r = np.where(off, np.abs(xl[:, None, :] - xl[:, :, None]), 1.0)
            bad = ~np.isfinite(xl).all(axis=1) | (off & (r <= a[:, None] + a[None, :])).any(axis=(1, 2))
            if bad.any():
                hydro.check_spheres(chunk[np.argmax(bad)], a, mobility)    # raises, naming them
            A, B, _, _ = hydro.pair_coefficients(r, a[:, None], a[None, :], 1.0, mobility)
            for pair in (np.asarray(A + B), np.asarray(A)):
                M = np.where(off, np.broadcast_to(pair, r.shape), 0.0) + np.diag(1.0 / scale**2)
                M = scale[:, None] * M * scale[None, :]
                smallest = min(smallest, float(np.linalg.eigvalsh(M)[:, 0].min()))
    else:
        s3 = np.repeat(scale, 3)
        for x in X:
            hydro.check_spheres(x, a, mobility)
            M = hydro.mobility_3n(x, a, 1.0, mobility)
            smallest = min(smallest, float(np.linalg.eigvalsh(s3[:, None] * M * s3[None, :])[0]))
    return smallest


def _line_axis(X: np.ndarray) -> int | None:
    """The coordinate axis along which the spheres of every configuration ``X`` (S, N, 3) lie
    (the other two coordinates the same for all spheres, exactly, as
    :attr:`mjswim.swimmers.SwimmerSpec.axis`), or None."""
    for k in range(3):
        others = [c for c in range(3) if c != k]
        if np.all(X[:, :, others] == X[:, :1, others]):
            return k
    return None


def resolve_force_path(force_path: str) -> str:
    """``"plugin"`` or ``"python"``: ``"plugin"`` registers the engine plugins (or raises
    :class:`~mjswim.errors.PluginUnavailable` saying why not); ``"auto"`` is the plugin where it
    can be built here, else the Python force with one warning per process
    (:func:`mjswim.engine.plugin.warn_fallback`)."""
    check_choice("force_path", force_path, ("auto", "plugin", "python"))
    if force_path == "python":
        return force_path
    try:
        plugin.load()
    except PluginUnavailable as err:
        if force_path == "plugin":
            raise
        plugin.warn_fallback(str(err))
        return "python"
    return "plugin"


def load_frame() -> mujoco.MjSpec:
    """The frame of every swimmer, ``mjcf/beads.xml``, from the installed package (the one
    loader of the package's MJCF)."""
    return mujoco.MjSpec.from_string(resources.files("mjswim.mjcf").joinpath("beads.xml").read_text())


def _mass(body, m: float) -> None:
    body.mass = m
    body.inertia = [m * 1e-2] * 3     # irrelevant for slide joints, positive for the compiler


def _servo_drive(kp: float, kv: float, arm) -> tuple[float, tuple]:
    """The feed-forward ``kp L_ref + kv L_ref'`` of a prescribed arm as ``(c0, harmonics)``:
    ``L = rest + d cos(t + p) = rest + d cos p cos t - d sin p sin t``, ``L' = -d sin(t + p)``."""
    d, ph = arm.amplitude, arm.phase
    return kp * arm.rest, ((1, -kp * d * math.sin(ph) - kv * d * math.cos(ph),
                            kp * d * math.cos(ph) - kv * d * math.sin(ph)),)


def build(swimmer: SwimmerSpec, eps: float | None = None, *, stokes_number: float = 1e-2,
          timestep: float = PERIOD / 1000, ce_fraction: float | None = None,
          integrator: str | None = None, implicit_drag: float = 1.0, force_path: str = "auto",
          layout: str = "auto") -> Swimmer:
    """Compile ``swimmer`` (see the module docstring).

    ``eps`` scales every muscle's forcing (required when there are muscles); ``ce_fraction``:
    the CE's share of each muscle's rest length (None: :data:`DEFAULT_CE_FRACTION`);
    ``integrator`` None: :func:`default_integrator`; ``implicit_drag``: kappa (joint damping in
    units of the Stokes drag, >= 1, or 0 for all of it explicit); ``force_path``: ``"plugin"``,
    ``"python"`` or ``"auto"`` (:func:`resolve_force_path`); ``layout``: :func:`layout_for`.
    """
    if swimmer.muscles and eps is None:
        raise ParameterError("this swimmer has muscle arms: give eps (--eps)")
    eps = 0.0 if eps is None else float(eps)
    if not (math.isfinite(eps) and eps >= 0):
        raise ParameterError(f"eps={eps!r} must be a finite number >= 0")
    integrator = default_integrator(swimmer) if integrator is None else integrator
    check_choice("integrator", integrator, INTEGRATORS)
    if not (math.isfinite(stokes_number) and stokes_number > 0):
        raise ParameterError(f"stokes_number={stokes_number!r} must be positive: the masses "
                             "regularise the overdamped model and St -> 0 is reached by "
                             "extrapolation, not by St = 0")
    if not (math.isfinite(timestep) and 0 < timestep <= 0.5):
        raise ParameterError(f"timestep={timestep!r} must lie in (0, 0.5] (dimensionless; the "
                             "period is 2 pi)")
    if not (implicit_drag == 0.0 or (math.isfinite(implicit_drag) and implicit_drag >= 1.0)):
        raise ParameterError(f"implicit_drag={implicit_drag!r} must be >= 1 (joint damping in units "
                             "of the Stokes drag 6 pi a), or 0 to leave the whole drag explicit")
    if swimmer.muscles:
        ce_fraction = DEFAULT_CE_FRACTION if ce_fraction is None else float(ce_fraction)
        if not 0.0 < ce_fraction < 1.0:
            raise ParameterError(f"ce_fraction={ce_fraction!r} must lie in (0, 1): the contractile "
                                 "element and the series spring share the arm's rest length")
    else:
        ce_fraction = None
    layout, axis = layout_for(swimmer, layout)
    force_path = resolve_force_path(force_path)
    plugins = force_path == "plugin"

    spec = load_frame()
    if swimmer.name:
        spec.modelname = "mjswim_" + "".join(c if c.isalnum() else "_" for c in swimmer.name)
    spec.option.timestep = timestep
    spec.option.integrator = MJ_INTEGRATORS[integrator]
    x, radii = swimmer.positions, swimmer.radii
    drag = 6.0 * math.pi * radii
    names = [f"sphere{i}" for i in range(len(radii))]
    coords = "xyz"
    sphere_axes = [axis] if layout == "line" else [0, 1, 2]
    bodies = []
    for i, (sphere, name) in enumerate(zip(swimmer.spheres, names)):
        body = spec.worldbody.add_body(name=name, pos=list(sphere.position))
        _mass(body, stokes_number * drag[i])
        for c in sphere_axes:
            direction = [0.0, 0.0, 0.0]
            direction[c] = 1.0
            body.add_joint(name=f"{name}_{coords[c]}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                           axis=direction, ref=float(sphere.position[c]),
                           damping=[implicit_drag * drag[i], 0.0, 0.0])
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[sphere.radius, 0, 0],
                      material="sphere")
        body.add_site(name=name)
        bodies.append(body)

    if swimmer.mobility in WALL_MOBILITIES:
        # Drawn only (the frame's models in free space, and the shipped MJCF, have no wall).
        spec.add_texture(name="wall", type=mujoco.mjtTexture.mjTEXTURE_2D,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=list(WALL_COLOURS[0]),
                         rgb2=list(WALL_COLOURS[1]), width=64, height=64)
        material = spec.add_material(name="wall", texuniform=True,
                                     texrepeat=[WALL_CHECKS, WALL_CHECKS], specular=0.1)
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "wall"
        c = x.mean(axis=0)
        spec.worldbody.add_geom(name="wall", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                size=[WALL_HALF_SIZE, WALL_HALF_SIZE, WALL_GRID],
                                pos=[float(c[0]), float(c[1]), 0.0], material="wall")

    drives, hills, node_muscles, nodes = [], [], [], []
    for k, arm in enumerate(swimmer.arms):
        i, j = arm.spheres
        tendon = spec.add_tendon(name=f"arm{k}")
        if layout == "line":
            sign = 1.0 if x[j, axis] > x[i, axis] else -1.0
            tendon.wrap_joint(f"{names[j]}_{coords[axis]}", sign)
            tendon.wrap_joint(f"{names[i]}_{coords[axis]}", -sign)
            draw = spec.add_tendon(name=f"draw{k}")
            draw.wrap_site(names[i])
            draw.wrap_site(names[j])
        else:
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
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[0.0] * 10,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                              biasprm=[0.0, -kp, -kv] + [0.0] * 7)
            c0, harm = _servo_drive(kp, kv, arm)
            drives.append((f"drive{k}", f"drive{k}", c0, harm, dict(tendon=f"arm{k}")))
        else:
            c0 = ce_fraction * arm.rest
            B = arm.K / arm.Js
            harm = tuple((jj, eps * a, eps * b) for jj, a, b in arm.forcing)
            const = dict(K=arm.K, kp=arm.Jp * B, B=B, s0=arm.rest - c0, c0=c0)
            if layout == "line":
                sign = 1.0 if x[j, axis] > x[i, axis] else -1.0
                direction = [0.0, 0.0, 0.0]
                direction[axis] = sign
                node = bodies[i].add_body(name=f"node{k}", pos=[c0 * v for v in direction])
                _mass(node, stokes_number * B)
                node.add_joint(name=f"ce{k}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=direction,
                               ref=c0, springref=c0, damping=[B, 0.0, 0.0],
                               stiffness=[arm.Jp * B, 0.0, 0.0])
                node.add_geom(name=f"node{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                              size=[NODE_RADIUS * min(radii[i], radii[j]), 0, 0],
                              material="node")
                node.add_site(name=f"node{k}")
                series = spec.add_tendon(name=f"series{k}")
                series.wrap_joint(f"{names[j]}_{coords[axis]}", sign)
                series.wrap_joint(f"{names[i]}_{coords[axis]}", -sign)
                series.wrap_joint(f"ce{k}", -1.0)
                series.stiffness = [arm.K, 0.0, 0.0]
                series.springlength = [const["s0"], const["s0"]]
                drives.append((f"muscle{k}", f"sigma{k}", 0.0, harm, dict(joint=f"ce{k}", gear=-1.0)))
                node_muscles.append((k, const, harm))
                nodes.append((f"ce{k}", names[i], names[j]))
            else:
                hills.append((k, const, harm))

    for act_name, inst, c0, harm, target in drives:
        if plugins:
            plugin.add_instance(spec, plugin.SIGNAL, inst, plugin.signal_config(c0=c0, harmonics=harm))
            plugin.add_actuator(spec, inst, plugin.SIGNAL, act_name, **target)
        else:
            trn = mujoco.mjtTrn.mjTRN_JOINT if "joint" in target else mujoco.mjtTrn.mjTRN_TENDON
            gear = [target.get("gear", 1.0), 0, 0, 0, 0, 0]
            spec.add_actuator(name=act_name, trntype=trn,
                              target=target.get("joint") or target.get("tendon"), gear=gear)
    for k, const, harm in hills:
        name = f"muscle{k}"
        if plugins:
            plugin.add_instance(spec, plugin.HILL, name, plugin.hill_config(sigma_harmonics=harm, **const))
            plugin.add_actuator(spec, name, plugin.HILL, name, tendon=f"arm{k}")
        else:
            K = const["K"]
            spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_TENDON, target=f"arm{k}",
                              dyntype=mujoco.mjtDyn.mjDYN_INTEGRATOR, actdim=1,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[K] + [0.0] * 9,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                              biasprm=[K * const["s0"], -K, 0.0] + [0.0] * 7)
    bends = swimmer.bends if layout == "space" else ()
    if plugins:
        plugin.add_instance(spec, plugin.HYDRO, HYDRO_INSTANCE, plugin.hydro_config(
            names, radii, swimmer.mobility, damping=implicit_drag * drag, nodes=nodes))
        if bends:
            plugin.add_instance(spec, plugin.BEND, BEND_INSTANCE, plugin.bend_config(
                names, [b.spheres for b in bends], [b.stiffness for b in bends]))
        model = plugin.compile_spec(spec)
    else:
        model = spec.compile()

    def jnt(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def act(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)

    sphere_qpos = -np.ones((len(radii), 3), int)
    sphere_dof = -np.ones((len(radii), 3), int)
    for i, name in enumerate(names):
        for c in sphere_axes:
            jid = jnt(f"{name}_{coords[c]}")
            sphere_qpos[i, c], sphere_dof[i, c] = model.jnt_qposadr[jid], model.jnt_dofadr[jid]
    muscles = []
    for k, c, harm in node_muscles:
        jid = jnt(f"ce{k}")
        muscles.append(Muscle(k, act(f"muscle{k}"), c["K"], c["kp"], c["B"], c["s0"], c["c0"], harm,
                              ce_qpos=int(model.jnt_qposadr[jid]), ce_dof=int(model.jnt_dofadr[jid])))
    for k, c, harm in hills:
        a = act(f"muscle{k}")
        muscles.append(Muscle(k, a, c["K"], c["kp"], c["B"], c["s0"], c["c0"], harm,
                              ce_act=int(model.actuator_actadr[a])))
    muscles.sort(key=lambda m: m.arm)
    signals = tuple(Signal(act(a), inst, float(c0), harm) for a, inst, c0, harm, _ in drives)
    states = ()
    if plugins:
        states = tuple(int(model.plugin_stateadr[p]) for p in range(model.nplugin)
                       if model.plugin_statenum[p] > 0)
    return Swimmer(model=model, spec=spec, swimmer=swimmer, eps=eps, mobility=swimmer.mobility,
                   layout=layout, axis=axis, stokes_number=float(stokes_number),
                   timestep=float(timestep), integrator=integrator,
                   implicit_drag=float(implicit_drag), ce_fraction=ce_fraction,
                   force_path=force_path, radii=radii, drag=drag, fixed=x.copy(),
                   sphere_qpos=sphere_qpos, sphere_dof=sphere_dof, muscles=tuple(muscles),
                   signals=signals, error_states=states, bends=bends)


def with_keyframe(sw: Swimmer, data: mujoco.MjData, name: str = "start") -> str:
    """The swimmer as a self-contained MJCF text with the state of ``data`` (time, qpos, qvel,
    act) as its keyframe ``name``: the file opens in MuJoCo's viewer on that state (e.g. the
    orbit's start) instead of at rest.  MjSpec writes 6 significant digits."""
    # On the swimmer's own spec and taken away again (MjSpec.copy() of mujoco 4.0.1 drops the
    # passive plugin instance).
    key = sw.spec.add_key(name=name)
    try:
        key.time = float(data.time)
        key.qpos = data.qpos.tolist()
        key.qvel = data.qvel.tolist()
        if sw.model.na:
            key.act = data.act.tolist()
        return sw.spec.to_xml()
    finally:
        sw.spec.delete(key)


__all__ = ["build", "layout_for", "with_keyframe", "default_integrator", "implicit_drag_factor",
           "resolve_force_path", "load_frame", "DEFAULT_CE_FRACTION", "SERVO_KV", "SERVO_RATE",
           "HYDRO_INSTANCE", "BEND_INSTANCE", "MJ_INTEGRATORS", "WALL_HALF_SIZE", "WALL_GRID",
           "WALL_COLOURS", "WALL_CHECKS"]

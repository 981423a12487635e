"""``mjswim simulate``: the MuJoCo multibody swimmer, extrapolated to St -> 0.

Thin: parse, call :func:`mjswim.simulate.simulate`, print a table or ``--json``, write
``--out`` only when asked.  Heavy imports (mujoco, scipy) happen inside :func:`run`.
"""

from __future__ import annotations

import math

from .common import RUN, add_eps_argument, echo, emit, int_at_least, kind_of, output_file


#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"simulate": "MuJoCo multibody swimmer (or a swimmer file's) with Oseen hydrodynamics, "
                        "extrapolated to St -> 0"}


def add_parser(subparsers, parents):
    P = parents
    p = subparsers.add_parser(
        "simulate",
        parents=[P.variant_mujoco, P.params, P.forcing, P.stroke, P.swimmer, P.mobility,
                 P.mujoco_run, P.extrapolation, P.json],
        help=COMMANDS["simulate"],
        description="The swimmer as a MuJoCo multibody model (spheres on slide joints, Hill-type "
                    "arms from tendons, joint damping and motors, the hydrodynamic interaction as "
                    "engine plugins declared in the model), run from the reduced model's periodic orbit and "
                    "extrapolated to Stokes number St -> 0 (Richardson, St and dt halved "
                    "together by default). Reports St, dt and steps with every result and the "
                    "differences from the reduced model. --variant prescribed is the "
                    "Najafi-Golestanian swimmer with L_i = lambda_i + d_i cos(t* + phi_i), "
                    "compared with the Golestanian-Ajdari V0. --swimmer FILE (and --variant "
                    "passive-arm, as the same swimmer in a file): spheres free in 3D, arms as "
                    "spatial tendons (mjswim.engine.bead_multibody), started on the overdamped bead "
                    "model's orbit; displacement and rotation per period extrapolated to "
                    "St -> 0 and compared with that orbit.")
    add_eps_argument(p, help="amplitude of the active tension sigma, > 0 (muscle variants and "
                             "swimmer files with a muscle: required)")
    p.add_argument("--periods", type=int_at_least(1), default=RUN.periods,
                   help="periods to run (default %(default)s)")
    p.add_argument("--out", metavar="FILE.npz", type=output_file(".npz"),
                   help="write the trajectory (.npz; checked before the run, written atomically)")
    p.set_defaults(func=run)
    return p


def bead_settings(args, spec, **fixed):
    """The RunSettings of a swimmer-file run (checked now): the MuJoCo options, with those that
    the swimmer-file route does not take refused."""
    from .common import run_settings
    from ..errors import ParameterError

    if args.from_rest:
        raise ParameterError("--from-rest does not apply to a swimmer file or the passive arm: "
                             "the run starts on the overdamped bead model's orbit; drop --from-rest")
    if args.ce_fraction is not None and not spec.muscles:
        raise ParameterError("--ce-fraction does not apply: this swimmer has no muscle arm; "
                             "drop --ce-fraction")
    return run_settings(args, **fixed)


def _shown(relative: float) -> str:
    return f"{relative:.3g}" if math.isfinite(relative) else "undefined (the reference is 0)"


def run_beads(args, kind: str) -> int:
    """simulate a swimmer file (or the passive arm as one): :func:`mjswim.engine.bead_multibody.simulate_swimmer`."""
    from .common import bead_from_args

    spec, eps, echoed = bead_from_args(args, kind)
    settings = bead_settings(args, spec, periods=args.periods)   # checked before mujoco is imported
    from ..engine.bead_multibody import simulate_swimmer
    from ..studies.crosscheck import swimmer_agreement

    res = simulate_swimmer(spec, eps, settings=settings)
    ag = swimmer_agreement(res)
    out = {**echoed, **res.as_dict(), **ag, "periods": res.settings.periods}
    if args.out:
        import numpy as np

        from ..files import atomic_write, json_text

        # The samples extrapolated to St -> 0, as the paper's swimmers' are.
        out["samples"] = "extrapolated" if len(res.runs) > 1 else "one run"
        with atomic_write(args.out, "wb") as fh:
            np.savez(fh, t=res.t, positions=res.positions, tensions=res.tensions,
                     centroid=res.positions.mean(axis=1), summary=json_text(out))
    from . import bead_motion_lines

    s = res.settings
    name = spec.name
    lines = [f"MuJoCo bead swimmer ({name}, {len(spec.spheres)} spheres, {len(spec.arms)} arms"
             + (f", eps={eps:g}" if eps is not None else "") + f", mobility={spec.mobility}, "
             f"{s.periods} periods, integrator {res.integrator}, "
             f"{'engine plugin' if res.force_path == 'plugin' else 'Python'} force)",
             f"  extrapolated to St -> 0 ({s.extrapolation}, {s.levels} levels; error estimates "
             f"{res.displacement_error:.2g} on the displacement, {res.rotation_error:.2g} on the rotation):",
             *bead_motion_lines(out),
             f"  reference      |d| = {ag['reference_distance']:.8e}, angle = "
             f"{ag['reference_angle']:.8e}  (overdamped bead model's orbit)",
             f"  relative error distance {_shown(ag['distance_relative_error'])}, angle "
             f"{_shown(ag['angle_relative_error'])}, W {_shown(ag['work_relative_error'])}"
             + ("" if ag["relative_error"] is None else f", delta_x {_shown(ag['relative_error'])}")]
    for lv in res.runs:
        lines.append(f"    run  St={lv.stokes_number:<10.4g} dt={lv.timestep:<10.4g} "
                     f"steps={lv.steps:<9d} |d|={math.hypot(*lv.displacement):.10e} "
                     f"angle={math.hypot(*lv.rotation):.10e}")
    lines.append(f"  steps          {res.steps} in all")
    if args.out:
        lines.append(f"  wrote          {args.out} (t, positions, tensions, centroid, summary)")
    emit(out, args.json, lines)
    return 0


def run(args) -> int:
    from .common import run_settings, swimmer_from_args

    kind = kind_of(args)
    if kind in ("file", "passive-arm"):
        return run_beads(args, kind)
    prescribed = kind == "prescribed"
    params, forcing, eps = swimmer_from_args(args)
    settings = run_settings(args, periods=args.periods)     # checked before mujoco is imported
    from ..studies.crosscheck import agreement
    from ..simulate import simulate

    res = simulate(params, forcing, eps, settings=settings)
    ag = agreement(res)
    extra = dict(
        eps=res.eps, periods=res.periods, mobility=res.mobility, delta_x=res.delta_x,
        delta_x_raw=res.delta_x_raw, delta_x_error=res.delta_x_error, work=res.work,
        observed_order=res.observed_order, extrapolation=res.extrapolation,
        stokes_number=res.stokes_number, timestep=res.timestep, steps=res.steps,
        levels=[{"stokes_number": lv.stokes_number, "timestep": lv.timestep, "steps": lv.steps,
                 "delta_x": lv.delta_x} for lv in res.levels],
        reference_delta_x=ag.reference_delta_x, relative_error=ag.relative_error,
        loop_error=ag.loop_error, loop_error_raw=ag.loop_error_raw,
        tension_error=ag.tension_error, tension_error_raw=ag.tension_error_raw,
        steps_per_second=res.steps_per_second, bare_steps_per_second=res.bare_steps_per_second,
        native=res.force_path == "plugin", force_path=res.force_path, integrator=res.integrator,
        implicit_drag=res.implicit_drag, start=res.start, run_settings=res.settings.as_dict())
    if prescribed:
        # V0 = 0 for a stroke with d_i = 0 or phi1 = phi2: the ratio is undefined (null in JSON).
        ratio = res.delta_x / ag.V0_delta_x if ag.V0_delta_x != 0 else float("nan")
        out = {"variant": "prescribed", "omega": args.omega, "stroke": params.as_dict(), **extra,
               "V0_delta_x": ag.V0_delta_x, "V_over_V0": ratio}
        ref_name = "exact mean velocity along the stroke"
    else:
        out = echo(args, params, forcing, **extra)
        ref_name = "reduced model, exact mean velocity"
    if args.out:
        import numpy as np

        from ..files import atomic_write, json_text
        with atomic_write(args.out, "wb") as fh:
            np.savez(fh, t=res.t, Lambda=res.Lambda, tau=res.tau, xi=res.xi,
                     summary=json_text(out))
    lines = [f"MuJoCo swimmer ({res.variant}, eps={res.eps}, mobility={res.mobility}, "
             f"{res.periods} periods, integrator {res.integrator}, "
             f"{'engine plugin' if res.force_path == 'plugin' else 'Python'} force)",
             f"  delta_x        {res.delta_x: .10e}  body lengths, last period "
             f"({res.extrapolation} extrapolation to St -> 0; error estimate {res.delta_x_error:.2g})",
             f"  reference      {ag.reference_delta_x: .10e}  ({ref_name}); relative error "
             f"{ag.relative_error:.3g}",
             f"  delta_x_raw    {res.delta_x_raw: .10e}  at St={res.stokes_number:g}, dt={res.timestep:.6g}"]
    for lv in res.levels:
        lines.append(f"    run  St={lv.stokes_number:<10.4g} dt={lv.timestep:<10.4g} "
                     f"steps={lv.steps:<9d} delta_x={lv.delta_x: .10e}")
    lines.append(f"  loop error     {ag.loop_error:.3g} body lengths (raw {ag.loop_error_raw:.3g})")
    if ag.tension_error is not None:
        lines.append(f"  tension error  {ag.tension_error:.3g} of max|tau| (raw {ag.tension_error_raw:.3g})")
    if prescribed:
        lines.append(f"  V / V0         {ratio:.6g}  (Golestanian-Ajdari V0 * 2 pi = "
                     f"{ag.V0_delta_x:.6e})")
    lines.append(f"  steps          {res.steps} in all; {res.steps_per_second:.3g} steps/s, "
                 f"{res.steps_per_second / res.bare_steps_per_second:.2f} of bare mj_step")
    if args.out:
        lines.append(f"  wrote          {args.out} (t, Lambda, tau, xi, summary)")
    emit(out, args.json, lines)
    return 0

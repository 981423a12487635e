"""``mjswim simulate``: the MuJoCo multibody swimmer, extrapolated to St -> 0.

Thin: parse, call :func:`mjswim.simulate.simulate`, print a table or ``--json``, write
``--out`` only when asked.  Heavy imports (mujoco, scipy) happen inside :func:`run`.
"""

from __future__ import annotations

from .cli_common import (MUJOCO_VARIANTS, add_mujoco_arguments, add_params_arguments,
                         add_stroke_arguments, echo, emit)


def add_parser(subparsers, common_parents=()):
    p = subparsers.add_parser(
        "simulate", parents=list(common_parents),
        help="MuJoCo multibody swimmer with Oseen hydrodynamics, extrapolated to St -> 0",
        description="The swimmer as a MuJoCo multibody model (spheres on slide joints, Hill-type "
                    "arms from tendons, joint damping and motors, the hydrodynamic interaction as "
                    "engine plugins declared in the model), run from the reduced model's periodic orbit and "
                    "extrapolated to Stokes number St -> 0 (Richardson, St and dt halved "
                    "together by default). Reports St, dt and steps with every result and the "
                    "differences from the reduced model. --variant prescribed is the "
                    "Najafi-Golestanian swimmer with L_i = lambda_i + d_i cos(t* + phi_i), "
                    "compared with the Golestanian-Ajdari V0.")
    add_params_arguments(p, variants=MUJOCO_VARIANTS)
    add_stroke_arguments(p)
    p.add_argument("--eps", type=float, help="amplitude of the active tension sigma (muscle variants: required)")
    p.add_argument("--periods", type=int, default=20, help="periods to run (default %(default)s)")
    add_mujoco_arguments(p, extrapolated=True)
    p.add_argument("--extrapolation", choices=("joint", "st", "none"), default="joint",
                   help="joint: St and dt halved together (default); st: St halved at fixed dt; "
                        "none: one run")
    p.add_argument("--levels", type=int, choices=(2, 3), default=3,
                   help="runs in the extrapolation (default %(default)s)")
    p.add_argument("--integrator", choices=("implicitfast", "implicit", "discrete", "euler"),
                   help="MuJoCo integrator (default: implicitfast; discrete for prescribed)")
    p.add_argument("--out", metavar="FILE", help="write the trajectory (.npz)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from .cli_common import swimmer_from_args
    from .crosscheck import agreement
    from .simulate import simulate

    prescribed = args.variant == "prescribed"
    params, forcing, eps = swimmer_from_args(args)
    res = simulate(params, forcing, eps, periods=args.periods, mobility=args.mobility,
                   stokes_number=args.stokes_number, timestep=args.dt,
                   extrapolation=args.extrapolation, levels=args.levels,
                   start="rest" if args.from_rest else None,
                   ce_fraction=args.ce_fraction, integrator=args.integrator,
                   force_path="python" if args.python else None)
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
        implicit_drag=res.implicit_drag, start=res.start, settings=res.settings.as_dict())
    if prescribed:
        out = {"variant": "prescribed", "omega": args.omega, "stroke": params.as_dict(), **extra,
               "V0_delta_x": ag.V0_delta_x, "V_over_V0": res.delta_x / ag.V0_delta_x}
        ref_name = "exact mean velocity along the stroke"
    else:
        out = echo(args, params, forcing, **extra)
        ref_name = "reduced model, exact mean velocity"
    if args.out:
        import json

        import numpy as np
        np.savez(args.out, t=res.t, Lambda=res.Lambda, tau=res.tau, xi=res.xi,
                 summary=json.dumps(out, default=float))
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
        lines.append(f"  V / V0         {res.delta_x / ag.V0_delta_x:.6g}  (Golestanian-Ajdari V0 * 2 pi = "
                     f"{ag.V0_delta_x:.6e})")
    lines.append(f"  steps          {res.steps} in all; {res.steps_per_second:.3g} steps/s, "
                 f"{res.steps_per_second / res.bare_steps_per_second:.2f} of bare mj_step")
    emit(out, args.json, lines)
    return 0

"""``mjswim simulate``: the MuJoCo multibody swimmer, extrapolated to St -> 0.

Thin: parse, call :func:`mjswim.simulate.simulate` and :func:`mjswim.agreement.agreement`, print a
table or ``--json``, write ``--out`` only when asked.  Heavy imports (mujoco, scipy) happen inside
:func:`run`.
"""

from __future__ import annotations

import math

from .common import RUN, add_eps_argument, emit, int_at_least, output_file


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
        description="The swimmer as a MuJoCo multibody model (spheres on slide joints, arms as "
                    "tendons with springs, servos and Hill muscles, the hydrodynamic interaction "
                    "and the drives as engine plugins declared in the model; one builder, "
                    "mjswim.engine.builder, for every swimmer), run from the overdamped periodic "
                    "orbit and extrapolated to Stokes number St -> 0 (Richardson, St and dt halved "
                    "together by default). Reports St, dt and steps with every result and the "
                    "agreement with the overdamped orbit: the paper's reduced model for the muscle "
                    "variants, the general bead model otherwise. --variant prescribed is the "
                    "Najafi-Golestanian swimmer with L_i = lambda_i + d_i cos(t* + phi_i), also "
                    "compared with the Golestanian-Ajdari V0. --swimmer FILE: any swimmer file "
                    "(displacement and rotation per period, in the swimmer's frame). A file of several "
                    "swimmers, or a swimmer drifting above a wall, has no such orbit to start "
                    "from and compare with, and is refused in one line: mjswim trajectory "
                    "follows it from its own state, each swimmer's motion period by period.")
    add_eps_argument(p, help="amplitude of the active tension sigma, > 0 (muscle variants and "
                             "swimmer files with a muscle: required)")
    p.add_argument("--periods", type=int_at_least(1), default=RUN.periods,
                   help="periods to run (default %(default)s)")
    p.add_argument("--out", metavar="FILE.npz", type=output_file(".npz"),
                   help="write the samples (.npz: t, positions, lengths, tensions, centroid, "
                        "summary; checked before the run, written atomically)")
    p.set_defaults(func=run)
    return p


def _shown(relative) -> str:
    if relative is None:
        return "n/a"
    return f"{relative:.3g}" if math.isfinite(relative) else "undefined (the reference is 0)"


def motion_lines(d: dict) -> list[str]:
    """Table lines of a displacement and rotation per period (an ``as_dict`` of an orbit or a
    MuJoCo result)."""
    vec = ", ".join(f"{v:+.6e}" for v in d["displacement"])
    rot = ", ".join(f"{v:+.6e}" for v in d["rotation"])
    lines = [f"  displacement   ({vec})   body lengths per period, |d| = {d['distance']:.8e}",
             f"  rotation       ({rot})   radians per period, angle = {d['angle']:.8e}"]
    if d.get("delta_x") is not None:
        lines.append(f"  delta_x        {d['delta_x']: .10e}   (along x: the swimmer lies on the x axis)")
    return lines


def run(args) -> int:
    from .common import case_from_args, run_settings

    case = case_from_args(args)
    settings = run_settings(args, case=case, periods=args.periods)   # checked before mujoco is imported
    from ..agreement import agreement
    from ..simulate import simulate

    res = simulate(case.spec, case.eps, settings=settings,
                   orbit=case.reference_orbit())
    ag = agreement(res)
    refs = case.references()
    out = {**case.echo(), **res.as_dict(), **ag.as_dict(), **refs, "periods": res.periods,
           "stokes_number": res.stokes_number, "extrapolation": res.extrapolation,
           "implicit_drag": res.implicit_drag, "start": res.start,
           "steps_per_second": res.steps_per_second,
           "bare_steps_per_second": res.bare_steps_per_second}
    if "V0_delta_x" in refs:
        # V0 = 0 for a stroke with d_i = 0 or phi1 = phi2: the ratio is undefined (null in JSON).
        out["V_over_V0"] = res.delta_x / refs["V0_delta_x"] if refs["V0_delta_x"] != 0 else math.nan
    if args.out:
        import numpy as np

        from ..files import atomic_write, json_text

        out["samples"] = "extrapolated" if len(res.runs) > 1 else "one run"
        with atomic_write(args.out, "wb") as fh:
            np.savez(fh, t=res.t, positions=res.positions, lengths=res.lengths,
                     tensions=res.tensions, centroid=res.positions.mean(axis=1),
                     summary=json_text(out))
    s = res.settings
    spec = case.spec
    eps = f", eps={case.eps:g}" if case.eps is not None else ""
    reference = ("reduced model's orbit, exact mean velocity" if case.kind == "muscle"
                 else "overdamped bead model's orbit")
    lines = [f"MuJoCo swimmer ({case.label}, {len(spec.spheres)} spheres, {len(spec.arms)} arms{eps}, "
             f"mobility={spec.mobility}, {s.periods} periods, {res.layout} layout, integrator "
             f"{res.integrator}, {'engine plugin' if res.force_path == 'plugin' else 'Python'} force)",
             f"  extrapolated to St -> 0 ({s.extrapolation}, {s.levels} levels; error estimate "
             f"{res.displacement_error:.2g} on the displacement, {res.rotation_error:.2g} on the "
             "rotation):",
             *motion_lines(out),
             f"  reference      |d| = {ag.reference_distance:.10e}, angle = "
             f"{ag.reference_angle:.8e}  ({reference})",
             f"  relative error distance {_shown(ag.distance_relative_error)}, angle "
             f"{_shown(ag.angle_relative_error)}, W {_shown(ag.work_relative_error)}"
             + ("" if ag.relative_error is None else f", delta_x {_shown(ag.relative_error)}")]
    for lv in res.runs:
        lines.append(f"    run  St={lv.stokes_number:<10.4g} dt={lv.timestep:<10.4g} "
                     f"steps={lv.steps:<9d} |d|={math.hypot(*lv.displacement):.10e} "
                     f"angle={math.hypot(*lv.rotation):.10e}")
    lines.append(f"  loop error     {ag.loop_error:.3g} body lengths (raw {ag.loop_error_raw:.3g})")
    if ag.tension_error is not None:
        lines.append(f"  tension error  {ag.tension_error:.3g} of max|tau| (raw {ag.tension_error_raw:.3g})")
    if "V0_delta_x" in refs:
        lines.append(f"  V / V0         {out['V_over_V0']:.6g}  (Golestanian-Ajdari V0 * 2 pi = "
                     f"{refs['V0_delta_x']:.6e}; exact quadrature {refs['quadrature_delta_x']:.10e})")
    lines.append(f"  steps          {res.steps} in all; {res.steps_per_second:.3g} steps/s, "
                 f"{res.steps_per_second / res.bare_steps_per_second:.2f} of bare mj_step")
    if args.out:
        lines.append(f"  wrote          {args.out} (t, positions, lengths, tensions, centroid, summary)")
    emit(out, args.json, lines)
    return 0

"""``mjswim trajectory``: a swimmer file over whole periods from its own state, on both routes.

Thin: parse, call :func:`mjswim.models.trajectory.trajectory` (the overdamped bead model),
:func:`mjswim.engine.trajectory.mujoco_trajectory` (the MuJoCo route, extrapolated to St, dt ->
0) and :func:`mjswim.agreement.trajectory_agreement`, print a table or ``--json`` (the last line,
one strict JSON object), write ``--out`` only when asked.  Heavy imports happen inside
:func:`run`.
"""

from __future__ import annotations

import math

from .common import add_eps_argument, emit, int_at_least, output_file

#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"trajectory": "a swimmer file over whole periods from its own state (walls, several "
                          "swimmers): the overdamped model and MuJoCo, period by period"}
#: The routes: the overdamped bead model, the MuJoCo model, or both with their agreement.
ROUTES = ("ode", "mujoco", "both")


def add_parser(subparsers, parents):
    P = parents
    p = subparsers.add_parser(
        "trajectory", parents=[P.swimmer, P.mobility, P.mujoco_run_from_file, P.extrapolation, P.json],
        help=COMMANDS["trajectory"],
        description="Follow a swimmer file (--swimmer, required) for --periods whole periods "
                    "from its own state: the file's positions, every muscle at zero tension, "
                    "the spheres moving at their overdamped velocities. Works where mjswim ode "
                    "has no periodic orbit: several swimmers in one file (groups of spheres no "
                    "chain of arms joins; the fluid couples them) and a swimmer above a wall "
                    "(--mobility rpy-wall or oseen-wall, or the file's), whose height and tilt "
                    "drift. Per period (t* = 2 pi k) it reports the file's centroid, each "
                    "swimmer's centroid and, above a wall, each swimmer's height (its "
                    "centroid's z), lowest gap (z - a) and tilt (its axis's angle to the wall, "
                    "radians). Routes: ode (the overdamped bead model, LSODA at rtol 1e-10), "
                    "mujoco (the multibody model at St, St/2, St/4 with dt halved, extrapolated "
                    "to St, dt -> 0 as simulate does), both (the default), with their "
                    "agreement per period relative to the distance travelled. A run whose "
                    "sphere reaches the wall stops there, naming the sphere.")
    add_eps_argument(p, help="amplitude of the active tension sigma, > 0 (required where the "
                             "file has a muscle arm)")
    p.add_argument("--periods", type=int_at_least(1), required=True,
                   help="whole periods to follow (>= 1)")
    p.add_argument("--route", choices=ROUTES, default="both",
                   help="ode: the overdamped bead model; mujoco: the MuJoCo model (sized on the "
                        "overdamped run); both: the two and their agreement (default)")
    p.add_argument("--out", metavar="FILE.npz", type=output_file(".npz"),
                   help="write the per-period numbers and the samples (.npz: ROUTE_centroids, "
                        "ROUTE_group_centroids, ROUTE_heights, ROUTE_tilts, ROUTE_t, "
                        "ROUTE_positions for each route run, summary (JSON); checked before the "
                        "run, written atomically)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)
    return p


def _arrays(prefix: str, tr) -> dict:
    arrays = {f"{prefix}_centroids": tr.centroids, f"{prefix}_group_centroids": tr.group_centroids,
              f"{prefix}_t": tr.t, f"{prefix}_positions": tr.positions}
    if tr.heights is not None:
        arrays.update({f"{prefix}_heights": tr.heights, f"{prefix}_tilts": tr.tilts,
                       f"{prefix}_gaps": tr.gaps})
    return arrays


def _per_period(tr) -> dict:
    """What ``--json`` reports of a route."""
    from ..files import json_ready

    return json_ready({"periods": tr.periods, "centroids": tr.centroids,
                       "group_centroids": tr.group_centroids, "heights": tr.heights,
                       "gaps": tr.gaps, "tilts": tr.tilts})


def _shown(x) -> str:
    return "n/a" if x is None else (f"{x:.3g}" if math.isfinite(x) else "undefined (nothing moved)")


def _route_lines(name: str, tr) -> list[str]:
    lines = []
    for g, gc in enumerate(tr.group_centroids):
        moved = gc[-1] - gc[0]
        line = (f"  {name:<7} swimmer {g}: centroid moved ({', '.join(f'{v:+.6e}' for v in moved)})"
                f" over {tr.periods} periods")
        if tr.heights is not None:
            line += (f"; height {tr.heights[g, 0]:.6g} -> {tr.heights[g, -1]:.8g}, tilt "
                     f"{tr.tilts[g, 0]:+.4g} -> {tr.tilts[g, -1]:+.6e} rad")
        lines.append(line)
    return lines


def run(args) -> int:
    from .common import case_from_args, run_settings
    from ..errors import ParameterError
    from ..progress import Progress

    if args.swimmer is None:
        raise ParameterError("give --swimmer NAME|FILE: mjswim trajectory follows a swimmer file "
                             "(the paper's swimmers have periodic orbits: mjswim ode, simulate)")
    case = case_from_args(args)
    settings = run_settings(args, case=case)             # checked before mujoco is imported
    spec, eps, quiet = case.spec, case.eps, args.json or args.no_progress
    from ..models.trajectory import trajectory

    out = {**case.echo(), "route": args.route, "periods": args.periods,
           "groups": [list(g) for g in spec.groups]}
    arrays, lines = {}, []
    with Progress(1, "overdamped trajectory", enabled=not quiet) as bar:
        ode = trajectory(spec, eps, args.periods, samples_per_period=settings.samples_per_period)
        bar.update()
    head = (f"trajectory of {case.label} ({len(spec.spheres)} spheres, {len(spec.arms)} arms, "
            f"{len(spec.groups)} swimmer{'s' if len(spec.groups) > 1 else ''}"
            f"{f', eps={eps:g}' if eps is not None else ''}, mobility {spec.mobility}, "
            f"{args.periods} periods from the file's state)")
    lines.append(head)
    if ode.contact is not None:
        out["contact"] = ode.contact
        lines.append(f"  overdamped run stopped: {ode.contact}")
        if ode.periods == 0:
            raise ParameterError(f"the overdamped run reaches the wall within the first period "
                                 f"({ode.contact}): start the swimmer higher")
    if args.route in ("ode", "both"):
        out["ode"] = {**_per_period(ode), "contact": ode.contact, "solver": ode.solver,
                      "settings": ode.settings.as_dict()}
        arrays.update(_arrays("ode", ode))
        lines += _route_lines("ode", ode)
    if args.route in ("mujoco", "both"):
        from ..agreement import trajectory_agreement
        from ..engine.trajectory import mujoco_trajectory

        def progress(total):
            return Progress(total, "mujoco", enabled=not quiet)

        mj = mujoco_trajectory(spec, eps, ode.periods, settings=settings, reference=ode,
                               progress=progress)
        out["mujoco"] = mj.as_dict()
        arrays.update(_arrays("mujoco", mj))
        lines += _route_lines("mujoco", mj)
        s = mj.settings
        lines.append(f"  mujoco: {mj.layout} layout, integrator {mj.integrator}, "
                     f"{'engine plugin' if mj.force_path == 'plugin' else 'Python'} force, "
                     f"{s.levels} levels from St={s.stokes_number:g}, dt={mj.levels[0].timestep:.4g} "
                     f"({s.extrapolation}), {mj.steps} steps, {mj.steps_per_second:.3g} steps/s; "
                     f"error estimate {_shown(mj.centroid_error)} on the centroids")
        if args.route == "both":
            ag = trajectory_agreement(mj, ode)
            out["agreement"] = ag.as_dict()
            w = ag.worst
            lines.append(f"  agreement over {ag.periods} periods (largest difference per period "
                         f"over the distance travelled, {ag.distance:.6g}): centroid "
                         f"{_shown(w['centroid'])}"
                         + ("" if w["height"] is None else
                            f", height {_shown(w['height'])}, tilt {_shown(w['tilt_relative'])} "
                            f"({w['tilt']:.3g} rad)")
                         + f": {'agree' if ag.passed else 'DIFFER'} (threshold {ag.threshold:g})")
    if args.out:
        import numpy as np

        from ..files import atomic_write, json_text

        with atomic_write(args.out, "wb") as fh:
            np.savez(fh, summary=json_text(out), **arrays)
        lines.append(f"  wrote {args.out} ({', '.join(sorted(arrays))}, summary)")
    emit(out, args.json, lines, indent=None)     # a summary per period: one line of JSON
    return 0

"""``mjswim sweep`` and ``mjswim sweep-plot``: grids of parameters through any route, and plots.

Thin: parse, call :mod:`mjswim.studies.sweep`, print a summary.  matplotlib is imported only by
``sweep-plot``, Dask only when ``--scheduler`` is given.
"""

from __future__ import annotations

import math
import sys

from .common import (RUN, add_eps_argument, emit, forcing_from_args, given, int_at_least,
                         kind_of, output_file)
from ..settings import EXTRAPOLATIONS, ROUTES

SWEEP_DESCRIPTION = """\
Evaluate a grid of parameters and forcing coefficients through one route (theory: leading
order in eps; ode: the reduced model's steady orbit; mujoco: the multibody model), in parallel,
writing one CSV row per point to --out as points finish (the file is replaced atomically, so
it is always complete). Rerunning the same command skips the points already in the file, so
an interrupted sweep resumes where it stopped; a rerun with another grid adds its points (the
meta line records each grid); any other difference from the file's settings is refused.

Outputs are named as 'mjswim ode --json' names them: delta_x is the paper's velocity formula
(zeta, eta from it), delta_x_oseen the exact mean velocity (eta_oseen from it). The mujoco
route measures the centroid, the exact mean: it fills delta_x_oseen and leaves delta_x, zeta
and eta empty.

A point that fails (e.g. the spheres collide) gets NaN metrics and the reason in the 'error'
column; --retry-errors recomputes those points and replaces their rows. Exit status 1 if
every point of the grid failed, 2 for bad input.

Swept names: omega Js Jp K H alpha lambda1 eps a1 b1 a2 b2 phase (radians; arm 2's forcing
advanced by phase). Example:
  mjswim sweep --route ode --param eps=0.1:0.9:9 --param phase=0:3.1416:13 --out s.csv

--variant passive-arm (the 2015 swimmer): H damping d2 phi2 alpha lambda1, through theory
(leading order in d2), ode (its one-state orbit) or mujoco, with the same output columns
(the mujoco route also leaves work and eta_oseen empty). Example:
  mjswim sweep --variant passive-arm --param H=0.1:100:31 --log H --out h.csv

--swimmer NAME|FILE (a swimmer file, routes ode and mujoco): eps (files with a muscle) and any
numeric field of the file by its path: spheres[I].radius, spheres[I].position[K],
arms[K].rest|stiffness|damping (spring), arms[K].rest|Js|Jp|K|forcing[H][1]|forcing[H][2]
(muscle; a_j and b_j of harmonic H); not a prescribed arm's rest, amplitude or phase, nor
the position of a sphere it joins (they must agree at t* = 0). Outputs distance, angle,
displacement_x/y/z, rotation_x/y/z (radians), work (empty on the mujoco route), and the
route's extras. Quote a path in the shell. Example:
  mjswim sweep --swimmer triangle --param 'arms[2].stiffness=0.25:4:5' --log 'arms[2].stiffness' --out t.csv
"""

PLOT_DESCRIPTION = """\
Plot an output column of a sweep CSV over one swept input (a curve; one curve per value of any
other swept input) or two (a heat map; other swept inputs must be fixed with --where).
"""

#: Figure formats of sweep-plot (matplotlib's Agg, by the file name's suffix).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


#: The commands defined here, with the one-line helps ``mjswim --help`` lists.
COMMANDS = {"sweep": "grid of parameters/forcing through theory, ode or mujoco -> CSV",
            "sweep-plot": "curve or heat map of a sweep CSV"}


def add_parser(subparsers, parents):
    import argparse

    P = parents
    p = subparsers.add_parser("sweep", parents=[P.variant, P.params, P.forcing, P.passive, P.swimmer,
                                                P.mobility, P.json],
                              help=COMMANDS["sweep"],
                              description=SWEEP_DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--route", choices=ROUTES, default="ode",
                   help="leading order, reduced ODE orbit, or MuJoCo (default %(default)s)")
    add_eps_argument(p, help="amplitude of the active tension when not swept, > 0 (default: the "
                             "paper's 0.7)")
    g = p.add_argument_group("GRID")
    g.add_argument("--param", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                   help="a swept input (repeat for a grid; the last varies fastest); "
                        "NAME=V1,V2,... gives explicit values")
    g.add_argument("--log", action="append", default=[], metavar="NAME",
                   help="space this swept input logarithmically")
    r = p.add_argument_group("WHERE TO RUN")
    ex = r.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=int_at_least(1), default=None,
                    help="processes on this machine (default: all cores; 1: in this process)")
    ex.add_argument("--scheduler", metavar="ADDRESS",
                    help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                         "(needs pip install 'mjswim[cluster]')")
    r.add_argument("--out", required=True, metavar="FILE.csv", type=output_file(),
                   help="results (resumed if it exists; checked before the sweep runs)")
    r.add_argument("--retry-errors", action="store_true",
                   help="recompute the points whose row in --out has an error (the new row replaces it)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    o = p.add_argument_group("ODE ROUTE")
    from ..settings import ORBIT_SOLVERS, OrbitSettings
    o.add_argument("--solver", choices=ORBIT_SOLVERS, default=None,
                   help=f"periodic-orbit solver (default {OrbitSettings().solver})")
    m = p.add_argument_group("MUJOCO ROUTE")
    m.add_argument("--periods", type=int_at_least(1), default=None,
                   help=f"periods per run (default {RUN.periods})")
    m.add_argument("--stokes-number", type=float, default=None, dest="stokes_number",
                   help=f"Stokes number of the first run (default {RUN.stokes_number:g})")
    m.add_argument("--extrapolation", choices=EXTRAPOLATIONS, default=None,
                   help=f"Richardson extrapolation to St -> 0 (default {RUN.extrapolation})")
    p.set_defaults(func=run)

    q = subparsers.add_parser("sweep-plot", parents=[P.json],
                              help=COMMANDS["sweep-plot"], description=PLOT_DESCRIPTION)
    q.add_argument("file", metavar="FILE.csv", help="a sweep file written by mjswim sweep")
    q.add_argument("--x", required=True, metavar="NAME", help="swept input on the horizontal axis")
    q.add_argument("--y", metavar="NAME", help="second swept input: draw a heat map")
    q.add_argument("--z", default=None, metavar="OUTPUT",
                   help="output column to plot (default delta_x; distance for a swimmer file's sweep; delta_x_oseen for the mujoco "
                        "route, which leaves delta_x empty)")
    q.add_argument("--where", action="append", default=[], metavar="NAME=VALUE",
                   help="keep only rows with this swept input at VALUE (nearest grid value)")
    q.add_argument("--out", required=True, metavar="FIG.png", type=output_file(*FIGURE_SUFFIXES),
                   help="figure file (" + ", ".join(FIGURE_SUFFIXES) + ")")
    q.set_defaults(func=run_plot)
    return None


def _sweep_of(args, kind: str, options: dict):
    """The :class:`mjswim.studies.sweep.Sweep` the command line describes (its fixed values checked)."""
    from ..errors import ParameterError
    from ..params import TABLE_EPS
    from ..studies.sweep import PARAM_NAMES, PASSIVE_NAMES, Sweep

    if kind == "file":
        if args.route == "theory":
            raise ParameterError("--route theory is the leading order of the paper's swimmers and "
                                 "the passive arm: sweep a swimmer file through --route ode or mujoco")
        from .common import swimmer_file_from_args
        from ..swimmers import load_swimmer

        spec = load_swimmer(args.swimmer)
        spec = spec.with_mobility(args.mobility) if given(args, "mobility") else spec
        # eps: needed when the file has a muscle, unless it is swept (checked with the grid).
        swept_eps = any(text.partition("=")[0].strip() == "eps" for text in args.param)
        if not (swept_eps and spec.muscles):
            swimmer_file_from_args(args)
        return Sweep(route=args.route, variant="swimmer", eps=args.eps, swimmer=spec.as_dict(),
                     name=spec.name, mobility=spec.mobility, options=options)
    if kind == "passive-arm":
        # The fixed values are checked with the grid (Sweep.check_axes): with the defaults of the
        # swept names they may clash where no grid point does.
        return Sweep(route=args.route, variant="passive-arm",
                     base={n: getattr(args, n) for n in PASSIVE_NAMES
                           if getattr(args, n, None) is not None},
                     mobility=args.mobility, options=options)
    forcing = forcing_from_args(args)
    base = {n: getattr(args, n) for n in PARAM_NAMES if getattr(args, n, None) is not None}
    return Sweep(route=args.route, variant=args.variant,
                 eps=TABLE_EPS if args.eps is None else args.eps, base=base, forcing=forcing,
                 mobility=args.mobility, options=options)


def run(args) -> int:
    from ..errors import ParameterError
    from ..studies.sweep import parse_axis, run_sweep

    kind = kind_of(args)
    options = {}
    if args.route == "mujoco":
        options = {k: v for k, v in (("periods", args.periods), ("stokes_number", args.stokes_number),
                                     ("extrapolation", args.extrapolation)) if v is not None}
    elif any(v is not None for v in (args.periods, args.stokes_number, args.extrapolation)):
        raise ParameterError("--periods, --stokes-number and --extrapolation apply to --route mujoco only")
    if args.solver is not None:
        if args.route != "ode":
            raise ParameterError("--solver applies to --route ode only")
        options = {"solver": args.solver}
    sweep = _sweep_of(args, kind, options)
    axes = [parse_axis(text, args.log, sweep.name_problem) for text in args.param]
    names = [a.name for a in axes]
    stray = [n for n in args.log if n not in names]
    if stray:
        raise ParameterError(f"--log {' '.join(stray)}: not a swept input (give --param {stray[0]}=...)")
    for n in names:
        fixed = args.eps if n == "eps" else getattr(args, n, None)
        if n != "omega" and fixed is not None:
            raise ParameterError(f"{n} is both fixed (--{n}) and swept (--param {n}=...): drop one")
    if "omega" in names and given(args, "omega"):
        raise ParameterError("omega is both fixed (--omega) and swept (--param omega=...): drop one")
    show = not (args.quiet or args.json)
    try:
        res = run_sweep(sweep, axes, args.out, workers=args.workers, scheduler=args.scheduler,
                        progress=show, retry_errors=args.retry_errors)
    except KeyboardInterrupt:
        print(f"\nmjswim sweep: interrupted; the rows already computed are in {args.out}: rerun "
              "the same command to compute the rest", file=sys.stderr)
        return 130
    lines = [f"{res.path}: {res.total} points, {res.computed} computed ({res.backend}, "
             f"{res.wall_s:.1f} s), {res.skipped} already in the file"]
    if res.failed:
        lines.append(f"  {res.failed} point(s) failed (NaN metrics, reason in the 'error' column), e.g.:")
        for point, err in res.errors[:3]:
            where = ", ".join(f"{k}={v:.6g}" for k, v in point.items())
            lines.append(f"    {where}: {err[:160]}")
    emit({"out": str(res.path), "total": res.total, "computed": res.computed,
          "skipped": res.skipped, "failed": res.failed, "failed_in_grid": res.failed_in_grid,
          "backend": res.backend, "wall_s": res.wall_s,
          "errors": [{"point": p, "error": e} for p, e in res.errors]}, args.json, lines)
    if res.all_failed:
        example = f" (e.g. {res.errors[0][1][:160]})" if res.errors else ""
        print(f"mjswim sweep: every point of the grid failed{example}: see the 'error' column "
              f"of {res.path} and change the inputs", file=sys.stderr)
        return 1
    return 0


def _parse_where(items, inputs):
    from ..errors import ParameterError

    out = {}
    for text in items:
        name, sep, value = text.partition("=")
        if not sep or name not in inputs:
            raise ParameterError(f"--where {text!r}: expected NAME=VALUE with NAME one of the swept "
                                 f"inputs {', '.join(inputs)}")
        try:
            out[name] = float(value)
        except ValueError:
            raise ParameterError(f"--where {text!r}: VALUE must be a number")
    return out


def run_plot(args) -> int:
    import numpy as np

    from ..errors import ParameterError
    from ..studies.sweep import cell_value, latest_rows, read_sweep

    sf = read_sweep(args.file)
    inputs = sf.inputs
    for label, name in (("--x", args.x), ("--y", args.y)):
        if name is not None and name not in inputs:
            raise ParameterError(f"{label} {name}: not a swept input of {args.file} "
                                 f"(swept: {', '.join(inputs)})")
    if args.z:
        z = args.z
    elif "distance" in sf.columns:          # a swimmer file's sweep
        z = "distance"
    else:
        z = "delta_x_oseen" if "delta_x" in sf.absent else "delta_x"
    outputs = [c for c in sf.columns if c not in inputs and c != "error" and c not in sf.absent]
    if z in sf.absent:
        raise ParameterError(f"--z {z}: the {sf.meta['route']} route leaves it empty in "
                             f"{args.file}; choose one of {', '.join(outputs)}")
    if z not in sf.columns or z == "error" or z in inputs:
        raise ParameterError(f"--z {z}: choose an output of {args.file}: {', '.join(outputs)}")
    if args.y == args.x:
        raise ParameterError("--x and --y must be different swept inputs")
    rows = latest_rows(sf)
    if not rows:
        raise ParameterError(f"{args.file} has no rows yet: run (or resume) the sweep first")
    where = _parse_where(args.where, inputs)
    for name, value in where.items():
        vals = np.array(sorted({float(r[name]) for r in rows}))
        nearest = vals[np.argmin(np.abs(vals - value))]
        rows = [r for r in rows if float(r[name]) == nearest]
        where[name] = float(nearest)
    shown = [args.x] + ([args.y] if args.y else [])
    others = [n for n in inputs if n not in shown and n not in where
              and len({r[n] for r in rows}) > 1]
    if args.y and others:
        raise ParameterError(f"heat map of {args.x} x {args.y}: {', '.join(others)} also vary; fix "
                             f"them with --where {others[0]}=VALUE")
    if not rows:
        raise ParameterError("no rows left to plot (check --where)")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    logs = set(sf.meta.get("log", []))
    meta = sf.meta
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if args.y is None:
        groups = {}
        for r in rows:
            groups.setdefault(tuple((n, float(r[n])) for n in others), []).append(r)
        for key, grp in sorted(groups.items()):
            grp.sort(key=lambda r: float(r[args.x]))
            x = np.array([float(r[args.x]) for r in grp])
            zs = np.array([cell_value(r[z]) for r in grp])
            label = ", ".join(f"{n}={v:.4g}" for n, v in key) or None
            ax.plot(x, zs, marker="o", ms=3, label=label)
        if others:
            ax.legend(fontsize=7)
        ax.set_ylabel(z)
        if args.x in logs:
            ax.set_xscale("log")
    else:
        xs = np.array(sorted({float(r[args.x]) for r in rows}))
        ys = np.array(sorted({float(r[args.y]) for r in rows}))
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            Z[np.searchsorted(ys, float(r[args.y])), np.searchsorted(xs, float(r[args.x]))] = cell_value(r[z])
        style = {}
        finite = Z[np.isfinite(Z)]
        if finite.size and finite.min() < 0 < finite.max():
            # A signed output (delta_x): diverging colours centred on zero.
            lim = float(np.max(np.abs(finite)))
            style = {"cmap": "RdBu_r", "vmin": -lim, "vmax": lim}
        mesh = ax.pcolormesh(_edges(xs, args.x in logs), _edges(ys, args.y in logs),
                             np.ma.masked_invalid(Z), shading="flat", **style)
        fig.colorbar(mesh, ax=ax, label=z)
        ax.set_ylabel(args.y)
        if args.x in logs:
            ax.set_xscale("log")
        if args.y in logs:
            ax.set_yscale("log")
    ax.set_xlabel(args.x)
    fixed = ", ".join(f"{n}={v:.4g}" for n, v in where.items())
    swept = {g["name"] for g in meta.get("grid", [])}
    base_eps = "" if "eps" in swept or meta["eps"] is None else f", eps={meta['eps']:g}"
    what = meta.get("name") or "swimmer file" if meta["variant"] == "swimmer" else meta["variant"]
    ax.set_title(f"{meta['route']} route, {what}{base_eps}"
                 + (f", {fixed}" if fixed else ""), fontsize=9)
    fig.tight_layout()
    from ..files import atomic_write
    with atomic_write(args.out, "wb") as fh:
        fig.savefig(fh, format=args.out.suffix[1:].lower(), dpi=120)
    plt.close(fig)
    bad = sum(1 for r in rows if not math.isfinite(cell_value(r[z])))
    emit({"out": str(args.out), "file": str(args.file), "z": z, "points": len(rows),
          "without_value": bad, "where": where},
         args.json, [f"wrote {args.out} ({len(rows)} points" + (f", {bad} without a value" if bad else "") + ")"])
    return 0


def _edges(values, log: bool):
    """Cell edges around grid values (geometric midpoints on a log axis)."""
    import numpy as np

    v = np.log(values) if log else np.asarray(values, float)
    if len(v) == 1:
        e = np.array([v[0] - 0.5, v[0] + 0.5]) if not log else np.array([v[0] - 0.1, v[0] + 0.1])
    else:
        mid = (v[1:] + v[:-1]) / 2
        e = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
    return np.exp(e) if log else e

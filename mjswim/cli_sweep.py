"""``mjswim sweep`` and ``mjswim sweep-plot``: grids of parameters through any route, and plots.

Thin: parse, call :mod:`mjswim.sweep`, print a summary.  matplotlib is imported only by
``sweep-plot``, Dask only when ``--scheduler`` is given.
"""

from __future__ import annotations

import json
import math
import sys

from .cli_common import add_mobility_argument, add_params_arguments, forcing_from_args, params_from_args

SWEEP_DESCRIPTION = """\
Evaluate a grid of parameters and forcing coefficients through one route (theory: leading
order in eps; ode: the reduced model's steady orbit; mujoco: the multibody model), in parallel,
appending one CSV row per point to --out as it finishes. Rerunning the same command skips the
points already in the file, so an interrupted sweep resumes where it stopped. A point that
fails (e.g. the spheres collide) gets NaN metrics and the reason in the 'error' column.

Swept names: omega Js Jp K H alpha lambda1 eps a1 b1 a2 b2 phase (radians; arm 2's forcing
advanced by phase). Example:
  mjswim sweep --route ode --param eps=0.1:0.9:9 --param phase=0:3.1416:13 --out s.csv
"""

PLOT_DESCRIPTION = """\
Plot an output column of a sweep CSV over one swept input (a curve; one curve per value of any
other swept input) or two (a heat map; other swept inputs must be fixed with --where).
"""


def add_parser(subparsers, parents=()):
    p = subparsers.add_parser("sweep", parents=list(parents),
                              help="grid of parameters/forcing through theory, ode or mujoco -> CSV",
                              description=SWEEP_DESCRIPTION,
                              formatter_class=_raw_formatter())
    p.add_argument("--route", choices=("theory", "ode", "mujoco"), default="ode",
                   help="leading order, reduced ODE orbit, or MuJoCo (default %(default)s)")
    add_params_arguments(p)
    p.add_argument("--eps", type=float, default=None,
                   help="amplitude of the active tension when not swept (default: the paper's 0.7)")
    add_mobility_argument(p)
    g = p.add_argument_group("GRID")
    g.add_argument("--param", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                   help="a swept input (repeat for a grid; the last varies fastest); "
                        "NAME=V1,V2,... gives explicit values")
    g.add_argument("--log", action="append", default=[], metavar="NAME",
                   help="space this swept input logarithmically")
    r = p.add_argument_group("WHERE TO RUN")
    ex = r.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=int, default=None,
                    help="processes on this machine (default: all cores; 1: in this process)")
    ex.add_argument("--scheduler", metavar="ADDRESS",
                    help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                         "(needs pip install 'mjswim[cluster]')")
    r.add_argument("--out", required=True, metavar="FILE.csv", help="results (appended; resumed)")
    r.add_argument("--retry-errors", action="store_true",
                   help="recompute the points whose row in --out has an error")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    o = p.add_argument_group("ODE ROUTE")
    from .settings import ORBIT_SOLVERS, OrbitSettings
    o.add_argument("--solver", choices=ORBIT_SOLVERS, default=None,
                   help=f"periodic-orbit solver (default {OrbitSettings().solver})")
    m = p.add_argument_group("MUJOCO ROUTE")
    m.add_argument("--periods", type=int, default=None, help="periods per run (simulate's default)")
    m.add_argument("--stokes-number", type=float, default=None, dest="stokes_number",
                   help="Stokes number of the first run (simulate's default)")
    m.add_argument("--extrapolation", choices=("joint", "st", "none"), default=None,
                   help="Richardson extrapolation to St -> 0 (simulate's default)")
    p.set_defaults(func=run)

    q = subparsers.add_parser("sweep-plot", parents=list(parents),
                              help="curve or heat map of a sweep CSV", description=PLOT_DESCRIPTION)
    q.add_argument("file", metavar="FILE.csv")
    q.add_argument("--x", required=True, metavar="NAME", help="swept input on the horizontal axis")
    q.add_argument("--y", metavar="NAME", help="second swept input: draw a heat map")
    q.add_argument("--z", default="delta_x", metavar="OUTPUT",
                   help="output column to plot (default %(default)s)")
    q.add_argument("--where", action="append", default=[], metavar="NAME=VALUE",
                   help="keep only rows with this swept input at VALUE (nearest grid value)")
    q.add_argument("--out", required=True, metavar="FIG.png", help="figure file")
    q.set_defaults(func=run_plot)
    return None


def _raw_formatter():
    import argparse
    return argparse.RawDescriptionHelpFormatter


def run(args) -> int:
    from .params import TABLE_EPS, ParameterError
    from .sweep import PARAM_NAMES, Sweep, parse_axis, run_sweep

    axes = [parse_axis(text, args.log) for text in args.param]
    names = [a.name for a in axes]
    stray = [n for n in args.log if n not in names]
    if stray:
        raise ParameterError(f"--log {' '.join(stray)}: not a swept input (give --param {stray[0]}=...)")
    for n in names:
        fixed = args.eps if n == "eps" else getattr(args, n, None)
        if n != "omega" and fixed is not None:
            raise ParameterError(f"{n} is both fixed (--{n}) and swept (--param {n}=...): drop one")
    if "omega" in names and args.omega != 1.0:
        raise ParameterError("omega is both fixed (--omega) and swept (--param omega=...): drop one")
    params_from_args(args)                    # validates the fixed PARAMS now, not per point
    forcing = forcing_from_args(args)
    base = {n: getattr(args, n) for n in PARAM_NAMES if getattr(args, n, None) is not None}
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
    sweep = Sweep(route=args.route, variant=args.variant,
                  eps=TABLE_EPS if args.eps is None else args.eps, base=base, forcing=forcing,
                  mobility=args.mobility, options=options)
    show = not (args.quiet or args.json)
    try:
        res = run_sweep(sweep, axes, args.out, workers=args.workers, scheduler=args.scheduler,
                        progress=show, retry_errors=args.retry_errors)
    except KeyboardInterrupt:
        print(f"\nmjswim sweep: interrupted; the rows already in {args.out} are kept: rerun the "
              "same command to compute the rest", file=sys.stderr)
        return 130
    if args.json:
        json.dump({"out": str(res.path), "total": res.total, "computed": res.computed,
                   "skipped": res.skipped, "failed": res.failed, "backend": res.backend,
                   "wall_s": res.wall_s,
                   "errors": [{"point": p, "error": e} for p, e in res.errors]}, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(f"{res.path}: {res.total} points, {res.computed} computed ({res.backend}, "
              f"{res.wall_s:.1f} s), {res.skipped} already in the file")
        if res.failed:
            print(f"  {res.failed} point(s) failed (NaN metrics, reason in the 'error' column), e.g.:")
            for point, err in res.errors[:3]:
                where = ", ".join(f"{k}={v:.6g}" for k, v in point.items())
                print(f"    {where}: {err[:160]}")
    return 0


def _parse_where(items, inputs):
    from .params import ParameterError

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

    from .params import ParameterError
    from .sweep import latest_rows, read_sweep

    sf = read_sweep(args.file)
    inputs = sf.inputs
    for label, name in (("--x", args.x), ("--y", args.y)):
        if name is not None and name not in inputs:
            raise ParameterError(f"{label} {name}: not a swept input of {args.file} "
                                 f"(swept: {', '.join(inputs)})")
    if args.z not in sf.columns or args.z == "error" or args.z in inputs:
        outputs = [c for c in sf.columns if c not in inputs and c != "error"]
        raise ParameterError(f"--z {args.z}: choose an output of {args.file}: {', '.join(outputs)}")
    if args.y == args.x:
        raise ParameterError("--x and --y must be different swept inputs")
    rows = latest_rows(sf)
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
            z = np.array([float(r[args.z]) for r in grp])
            label = ", ".join(f"{n}={v:.4g}" for n, v in key) or None
            ax.plot(x, z, marker="o", ms=3, label=label)
        if others:
            ax.legend(fontsize=7)
        ax.set_ylabel(args.z)
        if args.x in logs:
            ax.set_xscale("log")
    else:
        xs = np.array(sorted({float(r[args.x]) for r in rows}))
        ys = np.array(sorted({float(r[args.y]) for r in rows}))
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            Z[np.searchsorted(ys, float(r[args.y])), np.searchsorted(xs, float(r[args.x]))] = float(r[args.z])
        style = {}
        finite = Z[np.isfinite(Z)]
        if finite.size and finite.min() < 0 < finite.max():
            # A signed output (delta_x): diverging colours centred on zero.
            lim = float(np.max(np.abs(finite)))
            style = {"cmap": "RdBu_r", "vmin": -lim, "vmax": lim}
        mesh = ax.pcolormesh(_edges(xs, args.x in logs), _edges(ys, args.y in logs),
                             np.ma.masked_invalid(Z), shading="flat", **style)
        fig.colorbar(mesh, ax=ax, label=args.z)
        ax.set_ylabel(args.y)
        if args.x in logs:
            ax.set_xscale("log")
        if args.y in logs:
            ax.set_yscale("log")
    ax.set_xlabel(args.x)
    fixed = ", ".join(f"{n}={v:.4g}" for n, v in where.items())
    swept = {g["name"] for g in meta.get("grid", [])}
    base_eps = "" if "eps" in swept else f", eps={meta['eps']:g}"
    ax.set_title(f"{meta['route']} route, {meta['variant']}{base_eps}"
                 + (f", {fixed}" if fixed else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    plt.close(fig)
    bad = sum(1 for r in rows if not math.isfinite(float(r[args.z])))
    print(f"wrote {args.out} ({len(rows)} points" + (f", {bad} without a value" if bad else "") + ")")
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

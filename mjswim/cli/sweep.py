"""``mjswim sweep`` and ``mjswim sweep-plot``: grids of parameters through any route, and plots.

Thin: parse, call :mod:`mjswim.studies.sweep` (the sweep, and what a plot shows:
:func:`mjswim.studies.sweep.select`), print a summary; draw the figure.  matplotlib is
imported only by ``sweep-plot``, Dask only when ``--scheduler`` is given.
"""

from __future__ import annotations

import sys

from .common import (RUN, add_eps_argument, emit, forcing_from_args, given, int_at_least,
                     kind_of, output_file)
from ..settings import ROUTES

#: Exit status of a sweep whose Dask scheduler went away midway (the rows computed are kept).
EXIT_SCHEDULER_LOST = 3

SWEEP_DESCRIPTION = """\
Evaluate a grid of parameters and forcing coefficients through one route (theory: leading
order in eps; ode: the swimmer's own overdamped periodic orbit, as 'mjswim ode' gives it;
mujoco: the multibody model from that orbit, as 'mjswim simulate' gives it), in parallel,
writing one CSV row per point to --out as points finish (the file is replaced atomically, so
it is always complete, and rows are in the grid's order, so the same command gives the same
file whatever ran it). Rerunning the same command skips the points already in the file, so an
interrupted sweep resumes where it stopped; a rerun with another grid adds its points (the
meta line records each grid); any other difference from the file's settings is refused. A
second sweep onto a file another sweep is writing is refused.

Columns (one meaning each, on every route; empty: does not apply there; nan: the point failed):
{columns}

A point that fails (e.g. the spheres collide) gets nan and the reason in the 'error' column;
--retry-errors recomputes those points and replaces their rows. Exit status 1 if every point
of the grid failed, 2 for bad input (or a file another sweep is writing, or a Dask scheduler
that does not answer within {timeout:g} s), 3 if the Dask scheduler went away midway (the rows
computed are in the file: rerun to compute the rest).

Swept names: omega Js Jp K H alpha lambda1 eps a1 b1 a2 b2 phase (radians; arm 2's forcing
advanced by phase). Example:
  mjswim sweep --route ode --param eps=0.1:0.9:9 --param phase=0:3.1416:13 --out s.csv

--variant passive-arm (the 2015 swimmer): H damping d2 phi2 alpha lambda1, through theory
(leading order in d2), ode (its one-state orbit) or mujoco, with the same columns. Example:
  mjswim sweep --variant passive-arm --param H=0.1:100:31 --log H --out h.csv

--swimmer NAME|FILE (a swimmer file, routes ode and mujoco): eps (files with a muscle) and any
numeric field of the file by its path: spheres[I].radius, spheres[I].position[K],
arms[K].rest|stiffness|damping (spring), arms[K].rest|Js|Jp|K|forcing[H][1]|forcing[H][2]
(muscle; a_j and b_j of harmonic H); not a prescribed arm's rest, amplitude or phase, nor
the position of a sphere it joins (they must agree at t* = 0). Its columns start with the
motion (distance, angle, displacement_x/y/z, rotation_x/y/z), then the same measures as
above. Quote a path in the shell. Example:
  mjswim sweep --swimmer triangle --param 'arms[2].stiffness=0.25:4:5' --log 'arms[2].stiffness' --out t.csv

The mujoco route takes the MUJOCO RUN and EXTRAPOLATION options of 'mjswim simulate'
(every RunSettings field but the mobility and the force path).

--route trajectory (a swimmer file above a wall, --mobility rpy-wall or oseen-wall): each point
is run from its configuration for --periods whole periods (default {state_periods}) and its
'state' column says what it ends in: trapped (a sphere reached the wall, or the height settled
with the lowest sphere within a radius of it), escaping (rising period after period, not
slowing geometrically), gliding (height and tilt settled above that) or undetermined (run more
periods), by the rules of mjswim.models.trajectory.classify_heights; final_height,
height_rate, final_tilt, tilt_rate, final_gap, drift, periods_run and contact_time back it. A
point's configuration: 'height' (its centroid above the wall z = 0) and 'tilt' (its axis' angle
to the wall, radians, > 0 rising from its first sphere to its last), swept names that move the
file's swimmer rigidly (the heading along the wall is the file's); either not swept keeps the
file's. Example:
  mjswim sweep --swimmer najafi-golestanian --mobility rpy-wall --route trajectory \
    --param height=0.3:1:8 --param tilt=-0.5:0.5:11 --periods 30 --out states.csv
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

    from ..models.trajectory import StateSettings
    from ..studies.sweep import CONNECT_TIMEOUT_S
    from ..studies.sweep.columns import help_text

    P = parents
    p = subparsers.add_parser("sweep", parents=[P.variant, P.params, P.forcing, P.passive, P.swimmer,
                                                P.mobility, P.mujoco_run, P.extrapolation, P.json],
                              help=COMMANDS["sweep"],
                              description=SWEEP_DESCRIPTION.format(
                                  columns=help_text(), timeout=CONNECT_TIMEOUT_S,
                                  state_periods=StateSettings().periods),
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--route", choices=ROUTES, default="ode",
                   help="leading order, the overdamped orbit, or MuJoCo (default %(default)s)")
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
                    help="processes on this machine, threads for the mujoco route (default: "
                         "all cores; 1: in this process)")
    ex.add_argument("--scheduler", metavar="ADDRESS",
                    help="address of a running Dask scheduler, e.g. tcp://host:8786 (checked at "
                         f"once; refused if it does not answer within {CONNECT_TIMEOUT_S:g} s; "
                         "needs pip install 'mjswim[cluster]')")
    r.add_argument("--out", required=True, metavar="FILE.csv", type=output_file(),
                   help="results (resumed if it exists; checked before the sweep runs)")
    r.add_argument("--retry-errors", action="store_true",
                   help="recompute the points whose row in --out has an error (the new row replaces it)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    o = p.add_argument_group("ODE ROUTE")
    from ..settings import ORBIT_SOLVERS, OrbitSettings
    o.add_argument("--solver", choices=ORBIT_SOLVERS, default=None,
                   help=f"periodic-orbit solver (default {OrbitSettings().solver})")
    m = p.add_argument_group("MUJOCO AND TRAJECTORY ROUTES")
    m.add_argument("--periods", type=int_at_least(1), default=None,
                   help=f"mujoco: periods per run (default {RUN.periods}); trajectory: periods run "
                        f"from each point, whose heights give its state (default "
                        f"{StateSettings().periods}, at least 2)")
    m.add_argument("--rtol", type=float, default=None,
                   help=f"trajectory: the integrator's relative tolerance (default "
                        f"{StateSettings().rtol:g})")
    p.set_defaults(func=run)

    q = subparsers.add_parser("sweep-plot", parents=[P.json],
                              help=COMMANDS["sweep-plot"], description=PLOT_DESCRIPTION)
    q.add_argument("file", metavar="FILE.csv", help="a sweep file written by mjswim sweep")
    q.add_argument("--x", required=True, metavar="NAME", help="swept input on the horizontal axis")
    q.add_argument("--y", metavar="NAME", help="second swept input: draw a heat map")
    q.add_argument("--z", default=None, metavar="OUTPUT",
                   help="output column to plot (default delta_x; distance for a swimmer off the "
                        "x axis)")
    q.add_argument("--where", action="append", default=[], metavar="NAME=VALUE",
                   help="keep only rows with this swept input at VALUE (nearest grid value)")
    q.add_argument("--out", required=True, metavar="FIG.png", type=output_file(*FIGURE_SUFFIXES),
                   help="figure file (" + ", ".join(FIGURE_SUFFIXES) + ")")
    q.set_defaults(func=run_plot)
    return None


def _route_options(args) -> dict:
    """The route's options the command line gives (the Sweep keeps those that differ from the
    defaults), those of another route refused."""
    from ..errors import ParameterError
    from ..studies.sweep import ROUTE_OPTIONS
    from .common import run_settings

    if args.python:
        raise ParameterError("--python does not apply to sweep: its mujoco route takes the "
                             "engine plugin where it can be built, as every MuJoCo command does")
    if args.rtol is not None and args.route != "trajectory":
        raise ParameterError("--rtol applies to --route trajectory only")
    # --periods is the trajectory route's own there, not a MuJoCo run's.
    periods = None if args.route == "trajectory" else args.periods
    run = run_settings(args, periods=periods).as_dict()
    # A MuJoCo option given is one that moves the run from the defaults.
    mujoco = {k: v for k, v in run.items() if k in ROUTE_OPTIONS["mujoco"] and v != getattr(RUN, k)}
    if args.route != "mujoco" and mujoco:
        name = sorted(mujoco)[0]
        flag = {"timestep": "dt", "start": "from-rest"}.get(name, name.replace("_", "-"))
        raise ParameterError(f"--{flag} applies to --route mujoco only")
    if args.route != "ode" and args.solver is not None:
        raise ParameterError("--solver applies to --route ode only")
    options = {"theory": {}, "ode": {"solver": args.solver}, "mujoco": mujoco,
               "trajectory": {"periods": args.periods, "rtol": args.rtol}}[args.route]
    return {k: v for k, v in options.items() if v is not None}


def _sweep_of(args, kind: str, options: dict):
    """The :class:`mjswim.studies.sweep.Sweep` the command line describes (its fixed values checked)."""
    from ..errors import ParameterError
    from ..params import TABLE_EPS
    from ..studies.sweep import PARAM_NAMES, PASSIVE_NAMES, Sweep

    if kind == "file":
        if args.route == "theory":
            raise ParameterError("--route theory is the leading order of the paper's swimmers and "
                                 "the passive arm: sweep a swimmer file through --route ode or mujoco")
        from ..swimmers import load_swimmer

        spec = load_swimmer(args.swimmer)
        spec = spec.with_mobility(args.mobility) if given(args, "mobility") else spec
        # eps is checked with the grid (Sweep.check_axes): it may be swept.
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
    from ..studies.sweep import SchedulerLost, parse_axis, run_sweep

    kind = kind_of(args)
    sweep = _sweep_of(args, kind, _route_options(args))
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
    except SchedulerLost as err:
        print(f"mjswim sweep: {err}; the rows computed until then are in {args.out}: rerun the "
              "same command once the scheduler is back to compute the rest", file=sys.stderr)
        return EXIT_SCHEDULER_LOST
    lines = [f"{res.path}: {res.total} points, {res.computed} computed ({res.backend}, "
             f"{res.wall_s:.1f} s), {res.skipped} already in the file"]
    if res.failed:
        lines.append(f"  {res.failed} point(s) failed (nan, reason in the 'error' column), e.g.:")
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


# -- sweep-plot ---------------------------------------------------------------------------------

#: The colours of the states (mjswim.models.trajectory.STATES: trapped, escaping, gliding,
#: undetermined) in a heat map of the state column.
STATE_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#bbbbbb")

#: At most this many labelled decades on a log axis (more are thinned).
LOG_LABELS = 6
#: On a crowded log axis the minor ticks' labels are thinned to every k-th, k from this list.
MINOR_EVERY = (2, 3, 4, 6)


def shown_tick_labels(axis):
    """The tick labels of ``axis`` that are drawn: with text, at a tick inside the view."""
    lo, hi = sorted(axis.get_view_interval())
    out = []
    for locs, labels in ((axis.get_majorticklocs(), axis.get_majorticklabels()),
                         (axis.get_minorticklocs(), axis.get_minorticklabels())):
        for loc, label in zip(locs, labels):
            if lo * (1 - 1e-9) <= loc <= hi * (1 + 1e-9) and label.get_visible() and label.get_text():
                out.append(label)
    return out


def _labels_overlap(fig, axis) -> bool:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [t.get_window_extent(renderer) for t in shown_tick_labels(axis)]
    return any(a.overlaps(b) for k, a in enumerate(boxes) for b in boxes[k + 1:])


def _every(inner, k: int):
    """``inner`` (matplotlib's minor log formatter) keeping every ``k``-th of its labels (none
    for ``k`` = 0)."""
    from matplotlib.ticker import Formatter

    class Every(Formatter):
        keep = frozenset()

        def set_locs(self, locs):
            inner.set_locs(locs)
            labelled = [x for x in locs if inner(x)] if k else []
            self.keep = frozenset(labelled[::k] if k else ())

        def __call__(self, x, pos=None):
            return inner(x, pos) if x in self.keep else ""

    return Every()


def _tidy_log_axis(fig, axis) -> None:
    """Tick labels of a log axis that do not overlap: at most :data:`LOG_LABELS` decades
    labelled (``LogLocator(numticks=...)``); where the labels matplotlib puts on minor ticks
    over a short range (2x10^0, 3x10^0, ...) collide, every second of them, every third, ...
    (:data:`MINOR_EVERY`), then none; then fewer decades until no two labels overlap."""
    from matplotlib.ticker import LogLocator

    axis.set_major_locator(LogLocator(base=10, numticks=LOG_LABELS))
    inner = axis.get_minor_formatter()
    for k in MINOR_EVERY + (0,):
        if not _labels_overlap(fig, axis):
            break
        axis.set_minor_formatter(_every(inner, k))
    numticks = LOG_LABELS
    while numticks > 2 and _labels_overlap(fig, axis):
        numticks -= 1
        axis.set_major_locator(LogLocator(base=10, numticks=numticks))


def figure(selection):
    """The matplotlib figure of a :class:`mjswim.studies.sweep.Selection`: curves of ``z``
    over ``x``, or a heat map over ``x`` and ``y``; log axes where the sweep spaced them so,
    their tick labels kept apart."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    s = selection
    logs = s.log
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if s.y is None:
        for label, x, z in s.curves():
            ax.plot(x, z, marker="o", ms=3, label=label)
        if s.others:
            ax.legend(fontsize=7)
        ax.set_ylabel(s.z)
    else:
        xs, ys, Z = s.grid()
        style = {}
        finite = Z[np.isfinite(Z)]
        if finite.size and finite.min() < 0 < finite.max():
            # A signed output (delta_x): diverging colours centred on zero.
            lim = float(np.max(np.abs(finite)))
            style = {"cmap": "RdBu_r", "vmin": -lim, "vmax": lim}
        if s.z == "state":
            # Categories, not a scale: one colour per state, the colour bar naming them.
            from matplotlib.colors import BoundaryNorm, ListedColormap

            from ..models.trajectory import STATES
            style = {"cmap": ListedColormap(STATE_COLOURS),
                     "norm": BoundaryNorm(np.arange(len(STATES) + 1) - 0.5, len(STATES))}
        mesh = ax.pcolormesh(_edges(xs, s.x in logs), _edges(ys, s.y in logs),
                             np.ma.masked_invalid(Z), shading="flat", **style)
        bar = fig.colorbar(mesh, ax=ax, label=s.z)
        if s.z == "state":
            bar.set_ticks(range(len(STATES)), labels=list(STATES))
        ax.set_ylabel(s.y)
        if s.y in logs:
            ax.set_yscale("log")
    if s.x in logs:
        ax.set_xscale("log")
    ax.set_xlabel(s.x)
    ax.set_title(s.title(), fontsize=9)
    fig.tight_layout()
    for name, axis in ((s.x, ax.xaxis), (s.y, ax.yaxis)):
        if name is not None and name in logs:
            _tidy_log_axis(fig, axis)
    fig.tight_layout()
    return fig


def run_plot(args) -> int:
    from ..files import atomic_write
    from ..studies.sweep import read_sweep, select

    sel = select(read_sweep(args.file), args.x, args.y, args.z, args.where)
    import matplotlib.pyplot as plt

    fig = figure(sel)
    with atomic_write(args.out, "wb") as fh:
        fig.savefig(fh, format=args.out.suffix[1:].lower(), dpi=120)
    plt.close(fig)
    bad = sel.without_value
    emit({"out": str(args.out), "file": str(args.file), "z": sel.z, "points": len(sel.rows),
          "without_value": bad, "where": sel.where},
         args.json, [f"wrote {args.out} ({len(sel.rows)} points" + (f", {bad} without a value" if bad else "") + ")"])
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

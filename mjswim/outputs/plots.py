"""Figures of the cross-check (matplotlib, off-screen).  Each takes a SwimmerComparison, but
:func:`chain_cost`, which takes compare/bench_beads.py's JSON.

Every figure function writes one PNG and returns the layout problems it finds in it
(:func:`crowded`: a legend or label over a curve, two labels over each other, text cut off by
the figure's edge), an empty list when there are none.  Legends go in a corner of the axes
that no curve or label passes through, chosen from the drawn data, else outside the axes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PathCollection  # noqa: E402
from matplotlib.layout_engine import PlaceHolderLayoutEngine  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from matplotlib.ticker import MaxNLocator, NullFormatter  # noqa: E402

from ..settings import PERIOD  # noqa: E402
from ..studies.crosscheck import TITLES  # noqa: E402

STYLE = {"ode": dict(color="tab:blue", lw=1.6, label="reduced ODE, paper's velocity"),
         "lo": dict(color="tab:red", lw=1.4, ls="--", label="leading order"),
         "mj": dict(color="k", marker="o", ms=3.5, ls="none", mfc="none", label="MuJoCo")}
DPI = 90
#: MuJoCo's markers where they lie on a curve they must not hide: below it, small, thin.
_UNDER = dict(ms=2.8, mew=0.7, zorder=2)
CORNERS = ("upper left", "upper right", "lower right", "lower left")
_PAD_PX = 2.0     # a text closer than this to a curve counts as touching it (half a marker)


# -- layout: where curves are, what covers them ----------------------------------------------------

def _densify_many(lines: list[np.ndarray], step: float = 2.0) -> np.ndarray:
    """Points along each polyline of ``lines`` ((k, 2) arrays, display pixels) at most ``step``
    apart, every vertex kept, all in one (n, 2) array (a point cloud: :func:`_covers` asks
    only whether a box holds one).  One array operation over every segment of every line (a
    line collection has a segment per sample)."""
    lines = [np.asarray(xy, float) for xy in lines]
    runs = [xy for xy in lines if len(xy) >= 2]
    ends = [xy[-1:] for xy in runs] + [xy for xy in lines if len(xy) < 2]
    if not runs:
        return np.vstack(ends) if ends else np.empty((0, 2))
    p0 = np.concatenate([xy[:-1] for xy in runs])
    d = np.concatenate([np.diff(xy, axis=0) for xy in runs])
    n = np.clip(np.ceil(np.hypot(d[:, 0], d[:, 1]) / step), 1, 4000).astype(int)
    k = np.repeat(np.arange(len(d)), n)
    first = np.repeat(np.cumsum(n) - n, n)                 # each segment's first point
    s = (np.arange(len(k)) - first) / n[k]                 # 0, 1/m, ..., (m-1)/m on each
    return np.vstack([p0[k] + d[k] * s[:, None], *ends])


def curve_points(ax) -> np.ndarray:
    """(n, 2) display coordinates of everything drawn as a curve or marker in ``ax``, lines
    filled in between their vertices, clipped to the axes (what a text must not cover)."""
    parts, lines = [], []
    for line in ax.get_lines():
        if not line.get_visible():
            continue
        xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
        xy = xy[np.isfinite(xy).all(axis=1)]
        (lines if line.get_linestyle() not in ("None", "none", "", " ") else parts).append(xy)
    for coll in ax.collections:
        if isinstance(coll, LineCollection):
            segs = [np.asarray(seg, float) for seg in coll.get_segments()]
            if segs:                          # one transform for all (a segment per sample)
                flat = coll.get_transform().transform(np.concatenate(segs))
                lines += np.split(flat, np.cumsum([len(seg) for seg in segs])[:-1])
        elif isinstance(coll, PathCollection):
            parts.append(coll.get_offset_transform().transform(np.asarray(coll.get_offsets(), float)))
    if lines:
        parts.append(_densify_many(lines))
    if not parts:
        return np.empty((0, 2))
    pts = np.vstack(parts)
    box = ax.bbox
    inside = ((pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1))
    return pts[inside]


def _covers(bbox, pts: np.ndarray, pad: float = _PAD_PX) -> bool:
    if not len(pts):
        return False
    return bool(np.any((pts[:, 0] > bbox.x0 - pad) & (pts[:, 0] < bbox.x1 + pad)
                       & (pts[:, 1] > bbox.y0 - pad) & (pts[:, 1] < bbox.y1 + pad)))


def _text_boxes(fig, renderer) -> list[tuple[str, object, int | None]]:
    """(name, display bbox, index of its axes or None) of every legend and free text (labels,
    notes; not titles or tick labels)."""
    boxes = []
    for i, ax in enumerate(fig.axes):
        if ax.get_legend() is not None:
            boxes.append((f"legend of axes {i}", ax.get_legend().get_window_extent(renderer), i))
        for t in ax.texts:
            if t.get_visible() and t.get_text():
                # the text alone: an annotation's extent would include its leader line
                boxes.append((f"text {t.get_text()!r}", Text.get_window_extent(t, renderer), i))
    boxes += [(f"figure legend {i}", leg.get_window_extent(renderer), None)
              for i, leg in enumerate(fig.legends)]
    return boxes


def crowded(fig) -> list[str]:
    """Layout problems of ``fig`` as drawn: each legend or free text that covers a curve or
    marker (of any axes), overlaps another text or an axes' frame (the axes with its ticks,
    tick labels, axis labels and title: another axes', or its own where it stands outside its
    axes), or is cut off by the figure's edge."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    pts = [curve_points(ax) for ax in fig.axes]
    pts = np.vstack(pts) if pts else np.empty((0, 2))
    frames = [ax.get_tightbbox(renderer, bbox_extra_artists=[]) for ax in fig.axes]
    boxes = _text_boxes(fig, renderer)
    problems = []
    fb = fig.bbox
    for k, (name, bb, owner) in enumerate(boxes):
        if _covers(bb, pts):
            problems.append(f"{name} covers a curve")
        for other, bb2, _ in boxes[k + 1:]:
            if bb.overlaps(bb2):
                problems.append(f"{name} overlaps {other}")
        for j, frame in enumerate(frames):
            if j == owner and _inside(bb, fig.axes[j].bbox):
                continue                   # in its own axes: the curves are what it must clear
            if bb.overlaps(frame):
                problems.append(f"{name} overlaps {'its own ' if j == owner else ''}axes {j}")
        if bb.x0 < fb.x0 - 1 or bb.y0 < fb.y0 - 1 or bb.x1 > fb.x1 + 1 or bb.y1 > fb.y1 + 1:
            problems.append(f"{name} is cut off by the figure's edge")
    return problems


def _inside(bb, box) -> bool:
    return bb.x0 >= box.x0 and bb.y0 >= box.y0 and bb.x1 <= box.x1 and bb.y1 <= box.y1


def legend(ax, corners=CORNERS, outside: str = "right", ncol_outside: int = 1, **kw):
    """A legend in the first corner of ``ax`` where it fits and covers no curve and no other
    text, else outside the axes (``outside``: "right", or "below" in ``ncol_outside`` columns;
    where the figure is laid out at each draw, a figure legend that layout keeps clear of the
    axes and their labels).  Call once everything else is drawn and laid out (``tight_layout``, a draw, or a layout
    engine that runs at draw, which is run here: the curves and texts are read where that
    layout put them), and lay the figure out again after it."""
    fig = ax.figure
    engine = fig.get_layout_engine()
    at_draw = engine is not None and not isinstance(engine, PlaceHolderLayoutEngine)
    if at_draw:
        fig.draw_without_rendering()    # a layout that runs at each draw (constrained): run it
    for a in fig.axes:
        a.get_xlim()              # applies a pending autoscale: the transforms are the drawn ones
    renderer = fig.canvas.get_renderer()
    pts = curve_points(ax)
    own = f"legend of axes {fig.axes.index(ax)}"
    others = [bb for name, bb, _ in _text_boxes(fig, renderer) if name != own]
    for loc in corners:
        leg = ax.legend(loc=loc, **kw)
        bb = leg.get_window_extent(renderer)
        if _inside(bb, ax.bbox) and not _covers(bb, pts) and not any(bb.overlaps(o) for o in others):
            return leg
    if at_draw:
        # the layout engine keeps a figure legend "outside" clear of the axes and their labels
        # (an anchor at a fraction of the axes lands wherever their label happens to be)
        ax.get_legend().remove()
        handles = kw.pop("handles", None) or ax.get_legend_handles_labels()[0]
        loc, ncol = ("outside lower center", ncol_outside) if outside == "below" else ("outside right upper", 1)
        return fig.legend(handles=handles, loc=loc, ncol=ncol, **kw)
    if outside == "below":
        return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), borderaxespad=0.0,
                         ncol=ncol_outside, **kw)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kw)


def _save(fig, path) -> list[str]:
    """Check the layout (:func:`crowded`, which draws the figure at DPI) and write the PNG from
    that drawing: a figure is rendered once more only if it was made at another resolution."""
    from PIL import Image

    fig.set_dpi(DPI)
    problems = crowded(fig)
    Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).save(path, format="png")
    plt.close(fig)
    return problems


def _px_per_unit(ax) -> np.ndarray:
    """Display pixels per data unit along x and along y, (2,)."""
    (x0, y0), (x1, y1) = ax.transData.transform([(0.0, 0.0), (1.0, 1.0)])
    return np.abs([x1 - x0, y1 - y0])


# -- figures ---------------------------------------------------------------------------------------

def _label_loops(ax, labelled: list[tuple[float, np.ndarray]], extent: np.ndarray, fontsize=7):
    """eps labels beyond the far end of the outermost loop, each joined by a leader line to the
    far point of its own loop, so that no label sits on a loop.

    The labels stand in a row across the loops' long axis, the outermost loop's level with its
    far point and the inner ones stepped to one side of it: the leader lines then never cross.
    ``extent``: (2, n) every point drawn, which the labels must clear.
    """
    if not labelled:
        return
    L_out = labelled[-1][1]
    axis = int(np.ptp(L_out[1]) > np.ptp(L_out[0]))  # the long axis of the loops
    other = 1 - axis
    far = [L[:, int(np.argmax(L[axis]))] for _, L in labelled]
    ha, va = ("left", "center") if axis == 0 else ("center", "bottom")
    anns = [ax.annotate(f"$\\epsilon$={e:g}", xy=p, xytext=p, textcoords="data", fontsize=fontsize,
                        ha=ha, va=va, annotation_clip=False,
                        arrowprops=dict(arrowstyle="-", color="0.45", lw=0.6, shrinkA=1.5, shrinkB=0.0))
            for (e, _), p in zip(labelled, far)]
    fig = ax.figure
    for _ in range(4):  # the labels move the data limits, the limits the pixels per unit
        ax.relim()
        ax.update_datalim(extent.T)
        ax.get_xlim()   # a pending autoscale applied (no draw needed: the axes do not move)
        r = fig.canvas.get_renderer()
        ppu = _px_per_unit(ax)
        sizes = np.array([[Text.get_window_extent(a, r).width, Text.get_window_extent(a, r).height]
                          for a in anns]) / ppu
        # step between neighbouring labels across the long axis, clearance beyond the far end
        step = 1.35 * sizes[:, other].max() if axis == 0 else 1.2 * sizes[:, other].max()
        clear = extent[axis].max() + 8.0 / ppu[axis]
        n = len(anns)
        corners = []
        for i, a in enumerate(anns):
            pos = np.empty(2)
            pos[axis] = clear
            pos[other] = far[-1][other] + (n - 1 - i) * step
            a.xyann = tuple(pos)
            w, h = sizes[i]
            if axis == 0:   # ha left, va center
                corners += [(pos[0], pos[1] - h / 2), (pos[0] + w, pos[1] + h / 2)]
            else:           # ha center, va bottom
                corners += [(pos[0] - w / 2, pos[1]), (pos[0] + w / 2, pos[1] + h)]
        ax.update_datalim(np.array(corners))
        ax.autoscale_view()


def loops(comp, path) -> list[str]:
    """Shape loops (Lambda1, Lambda2): numerical, leading order, MuJoCo (figs. loops_comparison)."""
    fig, ax = plt.subplots(figsize=(5.4, 4.8), dpi=DPI)
    first, first_mj, skipped, labelled, drawn = True, True, [], [], []
    for e, entry in sorted(comp.loops.items()):
        lab = (lambda k: STYLE[k]["label"]) if first else (lambda k: None)
        ax.plot(*entry["ode"], **{**STYLE["ode"], "label": "reduced ODE (numerical)" if first else None})
        ax.plot(*entry["leading_order"], **{**STYLE["lo"], "label": lab("lo")})
        drawn += [entry["ode"], entry["leading_order"]]
        if "mujoco" in entry:
            mj = entry["mujoco"][:, ::4]
            ax.plot(*mj, **{**STYLE["mj"], "label": "MuJoCo (St, dt -> 0)" if first_mj else None})
            first_mj = False
        labelled.append((e, entry["ode"]))
        if not entry.get("realisable", True):
            skipped.append(e)
        first = False
    title = f"shape loops, {TITLES[comp.variant]}"
    if skipped:
        title += ("\nno MuJoCo at $\\epsilon$ = " + ", ".join(f"{e:g}" for e in skipped)
                  + ": the muscle would need negative element lengths")
    ax.set_title(title, fontsize=8)
    ax.set_xlabel(r"$\Lambda_1 = L_1/l$")
    ax.set_ylabel(r"$\Lambda_2 = L_2/l$")
    # The axes are zoomed to the loops and their labels, a margin around them: the loops are
    # much longer along one arm than the other, so that at equal scales they would be a thin
    # band across an empty square.
    ax.margins(0.06)
    fig.tight_layout()
    _label_loops(ax, labelled, np.hstack(drawn))
    legend(ax, fontsize=7, outside="below", ncol_outside=3)
    fig.tight_layout()
    return _save(fig, path)


def relaxation(comp, path) -> list[str]:
    """(Lambda1, Lambda2) from rest onto the steady loop, and the distance to it per period
    (figs. loop and loop_elastic)."""
    rx = comp.relaxation
    ode, mj, orb = rx["ode"], rx["mujoco"], rx["orbit"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 4.4), dpi=DPI,
                                 gridspec_kw={"width_ratios": [1.25, 1.0]})
    periods = ode["t"] / PERIOD
    L = np.asarray(ode["Lambda"])
    seg = np.stack([L[:, :-1].T, L[:, 1:].T], axis=1)
    lc = LineCollection(seg, cmap="viridis", lw=1.3, array=0.5 * (periods[:-1] + periods[1:]))
    lc.set_clim(periods[0], periods[-1])
    a1.add_collection(lc)
    a1.plot([], [], color=matplotlib.colormaps["viridis"](0.6), lw=1.3,
            label="reduced ODE from rest (colour: time)")
    a1.plot(*orb["Lambda"], color="tab:red", lw=1.5, ls="--", label="steady periodic orbit (Newton)")
    a1.plot(*np.asarray(mj["Lambda"])[:, ::10], **{**STYLE["mj"], "ms": 3,
            "label": f"MuJoCo from rest (St = {rx['mujoco_settings']['stokes_number']:g})"})
    a1.plot(*rx["rest"], marker="x", color="k", ms=7, ls="none", label="rest")
    cb = fig.colorbar(lc, ax=a1, pad=0.02, fraction=0.05)
    cb.set_label(r"$t^*/2\pi$ (periods)", fontsize=8)
    a1.autoscale_view()
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_xlabel(r"$\Lambda_1 = L_1/l$")
    a1.set_ylabel(r"$\Lambda_2 = L_2/l$")
    a1.set_title("shape from rest onto the closed loop", fontsize=8)
    k = np.arange(1, len(ode["distance_per_period"]) + 1)
    a2.semilogy(k, ode["distance_per_period"], color="tab:blue", marker="o", ms=4, label="reduced ODE")
    a2.semilogy(np.arange(1, len(mj["distance_per_period"]) + 1), mj["distance_per_period"],
                **{**STYLE["mj"], "ms": 6, "label": "MuJoCo (finite St and dt)"})
    mu = rx["floquet_multiplier"]
    d = ode["distance_per_period"]
    if len(d) > 1:
        a2.semilogy(k[1:], d[1] * mu ** (k[1:] - 2), color="0.4", ls=":", lw=1.2,
                    label=f"$|\\mu_1|^k$, Floquet multiplier $|\\mu_1|$ = {mu:.4g}")
    a2.xaxis.set_major_locator(MaxNLocator(integer=True))
    a2.set_xlabel("period k")
    a2.set_ylabel(r"max over period k of $|\Lambda_i - \Lambda_i^{\rm orbit}|$")
    a2.set_title(f"distance to the loop: shrinks by {rx['decay_per_period']:.4g} a period", fontsize=8)
    fig.suptitle(f"relaxation from rest, $\\epsilon$ = {comp.eps:g}, {TITLES[comp.variant]}", fontsize=9)
    fig.tight_layout()
    legend(a1, fontsize=7, outside="below", ncol_outside=2)
    legend(a2, fontsize=7, outside="below")
    fig.tight_layout()
    return _save(fig, path)


def time_series(comp, path) -> list[str]:
    """xi(t) from rest and tau_1, tau_2(t) (figs. displacement and tensions)."""
    ts = comp.time_series
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.6, 5.6), dpi=DPI, sharex=True)
    ode, mj = ts["ode"], ts["mujoco"]
    # MuJoCo agrees with the exact-mean curve to the width of a line: its markers go under the
    # curves (zorder), small and hollow, so that the curve they sit on still shows through.
    a1.plot(ode["t"] / PERIOD, ode["xi_paper"], color="tab:blue", zorder=3,
            label="ODE, paper's velocity (ODEsystem3)")
    a1.plot(ode["t"] / PERIOD, ode["xi"], color="tab:green", zorder=3, label="ODE, exact Oseen mean")
    a1.plot(mj["t"][::5] / PERIOD, mj["xi"][::5], **{**STYLE["mj"], **_UNDER, "label": "MuJoCo (from rest)"})
    a1.set_ylabel(r"$\xi = x/l$")
    fig.suptitle(f"position and tensions from rest, $\\epsilon$={comp.eps:g}, {TITLES[comp.variant]}",
                 fontsize=9)
    lo = ts["leading_order_tau"]
    colours = ("tab:blue", "tab:orange")
    for i, c in enumerate(colours):
        a2.plot(ode["t"] / PERIOD, ode["tau"][i], color=c, zorder=3)
        a2.plot(lo["t"] / PERIOD, lo["tau"][i], color=c, ls="--", lw=1, zorder=3)
        a2.plot(mj["t"][::5] / PERIOD, mj["tau"][i][::5], **{**STYLE["mj"], **_UNDER, "mec": c})
    a2.set_xlabel(r"$t^*/2\pi$ (periods)")
    a2.set_ylabel(r"$\tau_i = T_i/(\mu\omega l^2)$")
    fig.tight_layout()
    legend(a1, fontsize=8)
    # colour says which arm, style which route: five entries instead of six
    handles = [Line2D([], [], color=c, lw=2, label=f"$\\tau_{i + 1}$") for i, c in enumerate(colours)]
    handles += [Line2D([], [], color="0.3", label="reduced ODE"),
                Line2D([], [], color="0.3", ls="--", lw=1, label="leading order (periodic)"),
                Line2D([], [], color="0.3", marker="o", ms=4, ls="none", mfc="none", label="MuJoCo")]
    legend(a2, handles=handles, fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def frequency(comp, path) -> list[str]:
    """delta_x, zeta, eta against omega (figs. optimality1-3 and their elastic versions)."""
    fr = comp.frequency
    w = np.asarray(fr["omega"])
    fig, axes = plt.subplots(1, 3, figsize=(11, 4.3), dpi=DPI, layout="constrained")
    labels = {"delta_x": r"$|\Delta x|$ (body lengths / period)", "zeta": r"$\zeta = W/|\Delta x|$",
              "eta": r"Lighthill $\eta = 9\alpha\Delta x^2/W$"}
    for ax, key in zip(axes, ("delta_x", "zeta", "eta")):
        ax.plot(w, [abs(m[key]) for m in fr["ode"]], **STYLE["ode"])
        ax.plot(w, [abs(m[key]) for m in fr["leading_order"]], **STYLE["lo"])
        ax.plot(w, [abs(m[key]) for m in fr["ode_oseen"]], color="tab:green", lw=1.2,
                label="reduced ODE, exact Oseen mean")
        if fr["mujoco"]:
            ax.plot([p["omega"] for p in fr["mujoco"]], [abs(p[key]) for p in fr["mujoco"]],
                    **{**STYLE["mj"], "ms": 6})
        bad = ~np.asarray(fr.get("realisable", [True] * len(w)), bool)
        if bad.any():
            ax.fill_between(w, 0, 1, where=bad, transform=ax.get_xaxis_transform(), color="0.85",
                            label="no positive muscle element lengths at this eps (not realisable)")
        for src, ls, who in (("optimum_ode", "-", "ODE"), ("optimum_leading_order", "--", "leading order")):
            ax.axvline(fr[src][key], color="0.5", ls=ls, lw=0.8, label=f"optimum, {who}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(r"$\omega$ (units of the reference frequency)")
        ax.set_ylabel(labels[key])
        ax.set_title(f"{key}: optimum $\\omega$ = {fr['optimum_ode'][key]:.3g} (ODE), "
                     f"{fr['optimum_leading_order'][key]:.3g} (LO)", fontsize=8)
    # one legend for the three panels, below them: it covers none of their curves
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=8)
    fig.suptitle(f"{TITLES[comp.variant]}, $\\epsilon$ = {comp.eps:g} (fixed), "
                 "physical constants fixed (Js, Jp, K, H ~ 1/omega)", fontsize=9)
    return _save(fig, path)


def chain_cost(bench: dict, path) -> list[str]:
    """The bead chain's cost against its number of spheres N (``compare/bench_beads.py --json``'s
    output, ``bench``): the ode orbit's CPU seconds, and the MuJoCo route's for the steps of a
    default ``mjswim simulate`` at the measured cost per step, with their cost exponents (the
    fitted slopes, drawn over the sizes they were fitted to)."""
    routes = bench["routes"]
    fig, ax = plt.subplots(figsize=(5.6, 4.0), dpi=DPI, layout="constrained")
    series = {"ode": ("cpu_seconds", "ode orbit (collocation)", dict(color="tab:blue", marker="o")),
              "mujoco": ("simulate_seconds", "MuJoCo, a default simulate's 140 000 steps",
                         dict(color="k", marker="s", mfc="none"))}
    for name, (key, label, style) in series.items():
        if name not in routes:
            continue
        study = routes[name]
        N = np.array(study["sizes"], float)
        y = np.array([study["rows"][str(int(n))][key] for n in N])
        exp = study.get("exponent")
        text = f"{label}: $N^{{{exp:.2f}}}$" if exp is not None else label
        ax.plot(N, y, lw=1.2, ms=4, label=text, **style)
        big = N >= bench.get("fit_from", 20)
        if exp is not None and big.sum() >= 2:
            # the fitted line through the points it was fitted to (the geometric mean)
            n0, y0 = np.exp(np.mean(np.log(N[big]))), np.exp(np.mean(np.log(y[big])))
            ax.plot(N[big], y0 * (N[big] / n0) ** exp, color=style["color"], lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("N (spheres in the chain)")
    ax.set_ylabel("CPU seconds")
    ax.set_title("a chain of N spheres (beads.chain_spec): cost against N", fontsize=9)
    legend(ax, corners=("upper left", "lower right"), outside="below")
    return _save(fig, path)

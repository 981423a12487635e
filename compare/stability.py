"""Floquet multipliers of the steady orbit against eps, for Table 1 and Table 2.

The orbit of the reduced model is continued in eps (each orbit started from its neighbours',
mjswim.models.reduced.continuation) until it is lost, by loss of stability (max |Floquet multiplier| >= 1) or by collision (an arm shorter than
2 alpha: the spheres touch); the threshold is bisected to --tol.  Prints which happens first and
where, and writes a CSV (one row per eps: |multipliers|, min arm length, margin to 2 alpha) and a
PNG (max |multiplier| and min arm - 2 alpha against eps, thresholds marked).

    python compare/stability.py [--eps-max 3] [--step 0.05] [--tol 1e-4] [--alpha A]
                                [--solver collocation|shooting] [--out-dir compare/out]
"""

import argparse
import csv
import dataclasses
from pathlib import Path

from mjswim.forcing import table_forcing
from mjswim.params import table1, table2
from mjswim.settings import ORBIT_SOLVERS, OrbitSettings
from mjswim.studies.stability import stability_map


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eps-max", type=float, default=3.0)
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--alpha", type=float, default=None, help="sphere radius (default: the tables' 0.1)")
    ap.add_argument("--mobility", default="oseen", choices=("oseen", "rpy"))
    ap.add_argument("--solver", default=OrbitSettings().solver, choices=ORBIT_SOLVERS,
                    help="periodic-orbit solver (default %(default)s)")
    ap.add_argument("--out-dir", default="compare/out")
    args = ap.parse_args()
    orbit_settings = OrbitSettings(solver=args.solver)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    suffix = "" if args.alpha is None else f"_alpha{args.alpha:g}"
    maps = {}
    for params in (table1(), table2()):
        if args.alpha is not None:
            params = dataclasses.replace(params, alpha=args.alpha)
        m = stability_map(params, table_forcing(params.variant), eps_max=args.eps_max, step=args.step,
                          mobility=args.mobility, tol=args.tol, settings=orbit_settings)
        maps[params.variant] = m
        t = m.threshold
        print(f"{params.variant} (alpha = {params.alpha:g}, {args.mobility}, {args.solver}): ", end="")
        if t.kind == "none":
            print(f"stable orbit up to eps = {t.low.eps:g} (max |mult| {t.low.max_multiplier:.4f})")
            continue
        print(f"orbit lost by {t.kind} at eps = {t.eps:.5f}  (bracket [{t.low.eps:.5f}, {t.high.eps:.5f}], "
              f"{t.bisections} bisections)")
        print(f"    just below: max |Floquet multiplier| = {t.low.max_multiplier:.4f}, "
              f"min arm = {t.low.min_arm:.5f} (2 alpha = {2 * params.alpha:g}, margin {t.low.margin:.2e}); "
              f"margin extrapolated to 0 at eps = {t.margin_extrapolated:.5f}")
        good = [p for p in m.points if p.ok] + [t.low]
        print(f"    max |mult| up to the threshold: {max(p.max_multiplier for p in good):.4f} "
              f"(eps = {good[0].eps:g}: {good[0].max_multiplier:.4f})")

    path = out / f"stability{suffix}.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["variant", "alpha", "eps", "status", "max_multiplier", "multipliers_abs",
                    "min_arm", "margin", "threshold_kind", "threshold_eps"])
        for v, m in maps.items():
            pts = list(m.points) + [m.threshold.low] + ([m.threshold.high] if m.threshold.high else [])
            for p in sorted({p.eps: p for p in pts}.values(), key=lambda p: p.eps):
                mults = "" if p.multipliers is None else " ".join(f"{abs(z):.6g}" for z in p.multipliers)
                w.writerow([v, m.params.alpha, repr(p.eps), p.status, p.max_multiplier, mults, p.min_arm,
                            p.margin, m.threshold.kind, m.threshold.eps])
    print(f"wrote {path}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    for (v, m), color in zip(maps.items(), ("C0", "C1")):
        good = sorted([p for p in m.points if p.ok] + [m.threshold.low], key=lambda p: p.eps)
        e = [p.eps for p in good]
        ax1.plot(e, [p.max_multiplier for p in good], color=color, label=f"{v}: max |mult|")
        nmult = len(good[0].multipliers)
        for k in range(1, nmult):
            ax1.plot(e, [sorted(abs(p.multipliers))[-1 - k] for p in good], color=color, ls=":", lw=0.8)
        ax2.plot(e, [p.margin for p in good], color=color, label=v)
        t = m.threshold
        if t.kind != "none":
            for ax in (ax1, ax2):
                ax.axvline(t.eps, color=color, ls="--", lw=0.8)
            ax2.annotate(f"{t.kind}\neps={t.eps:.4f}", (t.eps, 0), xytext=(-60, 20 + 25 * (color == "C1")),
                         textcoords="offset points", fontsize=8, color=color)
    ax1.axhline(1.0, color="k", lw=0.8)
    ax1.set_ylim(0.0, 1.05)   # the fast tension modes (|mult| ~ e^(-2 pi (Js + Jp))) sit at 0
    ax1.set_ylabel("|Floquet multipliers| (dotted: the others)")
    ax1.legend(fontsize=8)
    ax1.set_title("steady orbit of the reduced model, continued in eps (1 = loss of stability)", fontsize=9)
    ax2.axhline(0.0, color="k", lw=0.8)
    ax2.set_ylabel("min arm length - 2 alpha")
    ax2.set_xlabel("eps")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    png = out / f"stability{suffix}.png"
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()

"""Figures of the cross-check (matplotlib, off-screen).  Each takes a SwimmerComparison."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

TITLES = {"two-muscle": "two muscle-like arms (Table 1)",
          "muscle-spring": "one muscle, one passive spring (Table 2)"}
STYLE = {"ode": dict(color="tab:blue", lw=1.6, label="reduced ODE, paper's velocity"),
         "lo": dict(color="tab:red", lw=1.4, ls="--", label="leading order"),
         "mj": dict(color="k", marker="o", ms=3.5, ls="none", mfc="none", label="MuJoCo")}


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def loops(comp, path):
    """Shape loops (Lambda1, Lambda2): numerical, leading order, MuJoCo (figs. loops_comparison)."""
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    first, first_mj, skipped = True, True, []
    for e, entry in sorted(comp.loops.items()):
        lab = (lambda k: STYLE[k]["label"]) if first else (lambda k: None)
        ax.plot(*entry["ode"], **{**STYLE["ode"], "label": "reduced ODE (numerical)" if first else None})
        ax.plot(*entry["leading_order"], **{**STYLE["lo"], "label": lab("lo")})
        if "mujoco" in entry:
            mj = entry["mujoco"][:, ::4]
            ax.plot(*mj, **{**STYLE["mj"], "label": "MuJoCo (St, dt -> 0)" if first_mj else None})
            first_mj = False
        L = entry["ode"]
        axis = int(np.ptp(L[1]) > np.ptp(L[0]))   # label at the far end of the long axis
        i = int(np.argmax(L[axis]))
        ax.annotate(f"$\\epsilon$={e:g}", L[:, i], fontsize=7,
                    xytext=(3, 0) if axis == 0 else (0, 3), textcoords="offset points",
                    ha="left" if axis == 0 else "center", va="center" if axis == 0 else "bottom")
        if not entry.get("realisable", True):
            skipped.append(e)
        first = False
    if skipped:
        ax.text(0.02, 0.02, "no MuJoCo at $\\epsilon$ = " + ", ".join(f"{e:g}" for e in skipped)
                + ":\nthe muscle would need negative element lengths", transform=ax.transAxes,
                fontsize=7, va="bottom")
    ax.set_xlabel(r"$\Lambda_1 = L_1/l$")
    ax.set_ylabel(r"$\Lambda_2 = L_2/l$")
    ax.set_title(f"shape loops, {TITLES[comp.variant]}", fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="best")
    _save(fig, path)


def time_series(comp, path):
    """xi(t) from rest and tau_1, tau_2(t) (figs. displacement and tensions)."""
    ts = comp.time_series
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.0, 5.2), sharex=True)
    ode, mj = ts["ode"], ts["mujoco"]
    a1.plot(ode["t"] / (2 * math.pi), ode["xi"], color="tab:blue", label=r"ODE, paper's velocity (ODEsystem3)")
    a1.plot(ode["t"] / (2 * math.pi), ode["xi_oseen"], color="tab:green", label="ODE, exact Oseen mean")
    a1.plot(mj["t"][::5] / (2 * math.pi), mj["xi"][::5], **{**STYLE["mj"], "label": "MuJoCo (from rest)"})
    a1.set_ylabel(r"$\xi = x/l$")
    a1.legend(fontsize=7)
    fig.suptitle(f"position and tensions from rest, $\\epsilon$={comp.eps:g}, {TITLES[comp.variant]}",
                 fontsize=9)
    lo = ts["leading_order_tau"]
    for i, c in ((0, "tab:blue"), (1, "tab:orange")):
        a2.plot(ode["t"] / (2 * math.pi), ode["tau"][i], color=c, label=f"$\\tau_{i + 1}$ ODE")
        a2.plot(lo["t"] / (2 * math.pi), lo["tau"][i], color=c, ls="--", lw=1,
                label=f"$\\tau_{i + 1}$ leading order (periodic)")
        a2.plot(mj["t"][::5] / (2 * math.pi), mj["tau"][i][::5], color=c, marker="o", ms=3,
                ls="none", mfc="none", label=f"$\\tau_{i + 1}$ MuJoCo")
    a2.set_xlabel(r"$t^*/2\pi$ (periods)")
    a2.set_ylabel(r"$\tau_i = T_i/(\mu\omega l^2)$")
    a2.legend(fontsize=6, ncol=3, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    _save(fig, path)


def frequency(comp, path):
    """delta_x, zeta, eta against omega (figs. optimality1-3 and their elastic versions)."""
    fr = comp.frequency
    w = np.asarray(fr["omega"])
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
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
                            label="no positive muscle element lengths at this eps")
        for src, ls in (("optimum_ode", "-"), ("optimum_leading_order", "--")):
            ax.axvline(fr[src][key], color="0.5", ls=ls, lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(r"$\omega$ (units of the reference frequency)")
        ax.set_ylabel(labels[key])
        ax.set_title(f"{key}: optimum $\\omega$ = {fr['optimum_ode'][key]:.3g} (ODE), "
                     f"{fr['optimum_leading_order'][key]:.3g} (LO)", fontsize=8)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{TITLES[comp.variant]}, $\\epsilon$ = {comp.eps:g} (fixed), "
                 "physical constants fixed (Js, Jp, K, H ~ 1/omega)", fontsize=9)
    _save(fig, path)

"""The cross-check: leading order, reduced ODE and MuJoCo on the same inputs.

:func:`compare_swimmer` runs the three routes on one swimmer and measures the error budget by
switching one source at a time.  The budget telescopes, so its rows add up exactly to the total
difference between the leading order (paper's velocity formula) and the raw MuJoCo run:

    LO(eps)  --small-eps expansion-->  ODE, paper's velocity formula
             --paper's small-alpha velocity formula-->  ODE, exact Oseen mean
             --integration residual (MuJoCo extrapolated to St, dt -> 0 minus ODE)-->  MuJoCo(0, 0)
             --inertia St and time step dt-->  MuJoCo raw (St, dt)

The inertia and time-step parts of the last link are also measured apart (one extra run each
at St/2 and at dt/2, first-order estimates), and the mobility model (RPY against Oseen) is
reported beside the chain as the size of a modelling choice the paper does not make.

Nothing here imports matplotlib; :mod:`mjswim.plots` draws the figures from the data.
"""

from __future__ import annotations

import math
import platform
from dataclasses import dataclass, field

import numpy as np

from .forcing import Forcing, table_forcing
from .metrics import efficiency, work_per_distance
from .params import Params, TABLE_EPS, table1, table2
from .settings import RunSettings

LO_PAPER = "leading order (paper's velocity)"
LOOP_EPS = {"two-muscle": (0.1, 0.3, 0.5, 0.7), "muscle-spring": (0.3, 0.5, 0.7, 0.9)}


#: Wall-clock time of ``mjswim crosscheck`` (full and ``--quick``) on two cores, measured with
#: ``time mjswim crosscheck [--quick]`` (41 s and 16 s of CPU; the wall time grows with other
#: load on the machine); the README and ``--help`` quote these.
RUN_TIME = {"full": "about 45 s", "quick": "about 20 s"}

_RUN = RunSettings()


@dataclass(frozen=True)
class Settings:
    """How much to compute: a full run takes ``RUN_TIME["full"]``, ``quick`` (fewer periods,
    levels and frequencies) ``RUN_TIME["quick"]`` on two cores.  The MuJoCo defaults are
    :class:`mjswim.settings.RunSettings`'."""

    quick: bool = False
    periods: int = _RUN.periods
    stokes_number: float = _RUN.stokes_number
    timestep: float = _RUN.timestep
    levels: int = _RUN.levels
    omega_curve: tuple = tuple(np.geomspace(0.1, 10.0, 25))
    omega_mujoco: tuple = (0.3, 0.6, 1.0, 3.0)
    loop_mujoco: bool = True
    relax_periods: int = 8

    @classmethod
    def make(cls, quick: bool) -> "Settings":
        if not quick:
            return cls()
        return cls(quick=True, periods=3, levels=2, omega_curve=tuple(np.geomspace(0.25, 8.0, 7)),
                   omega_mujoco=(1.0,), loop_mujoco=False, relax_periods=4)


def versions() -> dict:
    import mujoco
    import scipy

    from . import __version__
    return {"mjswim": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


SAMPLES = 100   # samples per period of every run here (MuJoCo and the ODE's time series)


def mujoco_metrics(result, params: Params) -> dict:
    """delta_x (extrapolated), W, zeta, eta of a MuJoCo result over its last period."""
    dx, W = result.delta_x, result.work
    return {"delta_x": dx, "work": W, "zeta": work_per_distance(W, dx),
            "eta": efficiency(params.alpha, dx, W)}


@dataclass
class SwimmerComparison:
    variant: str
    params: Params
    forcing: Forcing
    eps: float
    routes: dict = field(default_factory=dict)      # route -> {delta_x, work, zeta, eta}
    budget: list = field(default_factory=list)      # rows {source, delta_x, relative}
    agreement: dict = field(default_factory=dict)   # MuJoCo against the reduced model
    mujoco: dict = field(default_factory=dict)      # St, dt, steps, extrapolation error, speeds
    loops: dict = field(default_factory=dict)
    time_series: dict = field(default_factory=dict)
    frequency: dict = field(default_factory=dict)


def _row(dx, W, alpha):
    return {"delta_x": dx, "work": W, "zeta": work_per_distance(W, dx), "eta": efficiency(alpha, dx, W)}


def _simulate(params, forcing, eps, settings: Settings, **kw):
    """A MuJoCo result at the settings' St, dt, periods and levels (keywords override)."""
    from .simulate import simulate

    args = dict(periods=settings.periods, stokes_number=settings.stokes_number,
                timestep=settings.timestep, levels=settings.levels, samples_per_period=SAMPLES)
    args.update(kw)
    return simulate(params, forcing, eps, **args)


def routes_and_budget(params: Params, forcing: Forcing, eps: float, settings: Settings,
                      progress=lambda s: None) -> tuple[SwimmerComparison, object, object]:
    """The metrics of every route, the error budget and MuJoCo's agreement with the ODE.

    Returns the comparison (figure data still empty), the reduced model's orbit and the MuJoCo
    result at ``eps`` so that the figures can reuse them.
    """
    from .reduced import periodic_orbit
    from .theory import leading_order

    v = params.variant
    progress(f"{v}: leading order and reduced model")
    th = leading_order(params, forcing)
    orb = periodic_orbit(params, forcing, eps)
    orb_rpy = periodic_orbit(params, forcing, eps, "rpy")
    lo = th.at_eps(eps)
    routes = {
        LO_PAPER: _row(lo["delta_x"], lo["work"], params.alpha),
        "leading order (exact Oseen mean)": _row(lo["delta_x_oseen"], lo["work"], params.alpha),
        "reduced ODE (paper's velocity)": _row(orb.delta_x, orb.work, params.alpha),
        "reduced ODE (exact Oseen mean)": _row(orb.delta_x_oseen, orb.work, params.alpha),
    }
    progress(f"{v}: MuJoCo, {settings.levels} levels of St and dt, {settings.periods} periods")
    mj = _simulate(params, forcing, eps, settings, orbit=orb)
    routes["MuJoCo (St, dt -> 0)"] = mujoco_metrics(mj, params)
    # the raw run's delta_x; W is that of the extrapolated samples (the raw tensions are not kept)
    routes["MuJoCo raw delta_x (St, dt)"] = _row(mj.delta_x_raw, routes["MuJoCo (St, dt -> 0)"]["work"], params.alpha)
    progress(f"{v}: MuJoCo at St/2 and at dt/2 (inertia and time step apart)")
    half_st = _simulate(params, forcing, eps, settings, extrapolation="none", orbit=orb,
                        stokes_number=settings.stokes_number / 2)
    half_dt = _simulate(params, forcing, eps, settings, extrapolation="none", orbit=orb,
                        timestep=settings.timestep / 2)
    raw = mj.delta_x_raw
    ref = orb.delta_x_oseen
    chain = [
        ("small-eps expansion (ODE - leading order, paper's velocity)", orb.delta_x - lo["delta_x"]),
        ("paper's small-alpha velocity formula (exact mean - eq. ODEsystem3)", orb.delta_x_oseen - orb.delta_x),
        ("integration residual (MuJoCo at St, dt -> 0 - reduced ODE)", mj.delta_x - ref),
        ("inertia and time step together (MuJoCo raw - extrapolated)", raw - mj.delta_x),
        ("total (MuJoCo raw - leading order)", raw - lo["delta_x"]),
    ]
    beside = [
        ("inertia alone, first order: 2 (D(St) - D(St/2))", 2 * (raw - half_st.delta_x_raw)),
        ("time step alone, first order: 2 (D(dt) - D(dt/2))", 2 * (raw - half_dt.delta_x_raw)),
        ("mobility model (RPY - Oseen, reduced ODE, exact mean)", orb_rpy.delta_x_oseen - ref),
    ]
    scale = abs(lo["delta_x"])
    budget = ([{"source": s, "delta_x": d, "relative": d / scale, "in_chain": True} for s, d in chain]
              + [{"source": s, "delta_x": d, "relative": d / scale, "in_chain": False} for s, d in beside])
    agreement = {"delta_x_relative": (mj.delta_x - ref) / abs(ref),
                 "delta_x_error_estimate": mj.delta_x_error,
                 "loop_error": mj.loop_error, "tension_error": mj.tension_error,
                 "thresholds": {"delta_x_relative": 1e-3, "loop_error": 1e-3, "tension_error": 1e-3}}
    agreement["passed"] = bool(abs(agreement["delta_x_relative"]) < 1e-3 and mj.loop_error < 1e-3
                               and mj.tension_error < 1e-3)
    mujoco_info = {"stokes_number": mj.stokes_number, "timestep": mj.timestep, "steps": mj.steps,
                   "periods": mj.periods, "levels": [lv.__dict__ for lv in mj.levels],
                   "extrapolation": mj.extrapolation, "delta_x_error": mj.delta_x_error,
                   "steps_per_second": mj.steps_per_second,
                   "bare_steps_per_second": mj.bare_steps_per_second, "native": mj.native}
    comp = SwimmerComparison(variant=v, params=params, forcing=forcing, eps=eps, routes=routes,
                             budget=budget, agreement=agreement, mujoco=mujoco_info)
    return comp, orb, mj


def loop_data(params: Params, forcing: Forcing, settings: Settings, progress=lambda s: None,
              known: dict | None = None) -> dict:
    """Shape loops at the paper's eps values: ODE, leading order, MuJoCo (figs. loops_comparison).

    ``known``: ``{eps: (orbit, mujoco result)}`` already computed.  MuJoCo runs at every eps
    unless ``settings.loop_mujoco`` is off (then only where known).
    """
    from .reduced import periodic_orbit
    from .theory import leading_order

    th = leading_order(params, forcing)
    known = known or {}
    out = {}
    for e in LOOP_EPS[params.variant]:
        progress(f"{params.variant}: shape loop at eps = {e}")
        orb, mj = known.get(e, (None, None))
        orb = orb or periodic_orbit(params, forcing, e)
        entry = {"t": orb.t, "ode": orb.Lambda, "leading_order": th.loop(e, orb.t)}
        entry["realisable"] = orb.realisable
        if mj is None and settings.loop_mujoco and entry["realisable"]:
            mj = _simulate(params, forcing, e, settings, orbit=orb)
        elif mj is None and settings.loop_mujoco:
            progress(f"{params.variant}: no MuJoCo loop at eps = {e}: no positive element lengths")
        if mj is not None:
            entry["mujoco"] = mj.Lambda[:, mj.last_period()]
        out[e] = entry
    return out


def time_series_data(params: Params, forcing: Forcing, eps: float, settings: Settings,
                     progress=lambda s: None) -> dict:
    """xi(t) and tau(t) from rest: ODE, MuJoCo, leading-order tensions (figs. displacement, tensions)."""
    from .reduced import integrate
    from .theory import leading_order

    progress(f"{params.variant}: relaxation from rest, {settings.relax_periods} periods")
    traj = integrate(params, forcing, eps, settings.relax_periods, samples_per_period=SAMPLES)
    rest = _simulate(params, forcing, eps, settings, periods=settings.relax_periods, start="rest",
                     extrapolation="none")
    th = leading_order(params, forcing)
    return {"ode": {"t": traj.t, "xi": traj.xi, "xi_oseen": traj.xi_oseen, "tau": traj.tau},
            "mujoco": {"t": rest.t, "xi": rest.xi - rest.xi[0], "tau": rest.tau},
            "leading_order_tau": {"t": traj.t, "tau": th.tensions(eps, traj.t)}}


def frequency_data(params: Params, forcing: Forcing, eps: float, settings: Settings,
                   progress=lambda s: None) -> dict:
    """delta_x, W, zeta, eta against omega, optimal frequencies (figs. optimality1-3)."""
    from .optimize import optimal_frequencies, orbit_metrics, theory_metrics
    from .reduced import periodic_orbit

    v = params.variant
    # the curves pass through the MuJoCo frequencies so the points can be read against them
    omegas = np.unique(np.concatenate([settings.omega_curve, settings.omega_mujoco]))
    progress(f"{v}: delta_x, zeta, eta against omega ({len(omegas)} orbits)")
    lo_at, ode_at = theory_metrics(params, forcing, eps), orbit_metrics(params, forcing, eps)
    curve_lo = [lo_at(w) for w in omegas]
    curve_ode, curve_ode_oseen, realisable = [], [], []
    for w in omegas:
        o = periodic_orbit(params.at_frequency(w), forcing, eps)
        curve_ode.append(_row(o.delta_x, o.work, params.alpha))
        curve_ode_oseen.append(_row(o.delta_x_oseen, o.work, params.alpha))
        realisable.append(o.realisable)
    best_lo = optimal_frequencies(lo_at, known=dict(zip(omegas, curve_lo)))
    # the curve's orbits are the grid; only Brent's refinement solves new ones
    best_ode = optimal_frequencies(
        ode_at, known={w: {**row, "realisable": ok} for w, row, ok in zip(omegas, curve_ode, realisable)},
        xtol=1e-2 if settings.quick else 1e-3)
    points, skipped = [], []
    for w in settings.omega_mujoco:
        p_w = params.at_frequency(w)
        o_w = periodic_orbit(p_w, forcing, eps)
        if not o_w.realisable:
            progress(f"{v}: no MuJoCo point at omega = {w}: no positive element lengths at eps = {eps}")
            skipped.append(w)
            continue
        progress(f"{v}: MuJoCo at omega = {w}")
        m = mujoco_metrics(_simulate(p_w, forcing, eps, settings, orbit=o_w), p_w)
        points.append({"omega": w, **m, "delta_x_ode_oseen": o_w.delta_x_oseen})
    return {"omega": omegas, "leading_order": curve_lo, "ode": curve_ode, "ode_oseen": curve_ode_oseen,
            "realisable": realisable, "mujoco": points, "mujoco_skipped": skipped,
            "optimum_leading_order": {k: o.omega for k, o in best_lo.items()},
            "optimum_ode": {k: o.omega for k, o in best_ode.items()}}


def compare_swimmer(params: Params, forcing: Forcing, eps: float, settings: Settings,
                    progress=lambda s: None) -> SwimmerComparison:
    """The three routes on one swimmer: metrics, error budget, agreement and all figure data."""
    comp, orb, mj = routes_and_budget(params, forcing, eps, settings, progress)
    comp.loops = loop_data(params, forcing, settings, progress, known={eps: (orb, mj)})
    comp.time_series = time_series_data(params, forcing, eps, settings, progress)
    comp.frequency = frequency_data(params, forcing, eps, settings, progress)
    return comp


def table_swimmers():
    """(params, forcing, eps) of Table 1 and Table 2 at the paper's eps."""
    return [(table1(), table_forcing("two-muscle"), TABLE_EPS),
            (table2(), table_forcing("muscle-spring"), TABLE_EPS)]


def errata_checks(comparisons: list[SwimmerComparison]) -> list[dict]:
    """Claims of the paper that the routes contradict, with the numbers (see ERRATA.md)."""
    from . import paper_formulas as pf
    from .theory import characteristic_polynomial, leading_order, linear_system

    by = {c.variant: c for c in comparisons}
    rows = []
    if "two-muscle" in by:
        c = by["two-muscle"]
        r = c.routes
        rows.append({"claim": "Table 1: net displacement per period is negative (caption of fig. displacement)",
                     "paper": "delta_x < 0",
                     "routes": (f"LO {r[LO_PAPER]['delta_x']:+.4g}, "
                                f"ODE {r['reduced ODE (exact Oseen mean)']['delta_x']:+.4g}, "
                                f"MuJoCo {r['MuJoCo (St, dt -> 0)']['delta_x']:+.4g}"),
                     "holds": r["MuJoCo (St, dt -> 0)"]["delta_x"] < 0})
        p = c.params
        Q, R = pf.QR(p.alpha)
        rows.append({"claim": "|Q| < R for small alpha (section 2.1)", "paper": "|Q| < R",
                     "routes": f"Q = {Q:.4f}, R = {R:.4f}", "holds": abs(Q) < R})
        a1 = characteristic_polynomial(linear_system(p)[0])[3]
        rows.append({"claim": "coefficient a1 of eq. characteristic_poly", "paper": f"{pf.char_poly_A(p)[3]:.4f}",
                     "routes": f"{a1:.4f} (Faddeev-LeVerrier on A)",
                     "holds": abs(pf.char_poly_A(p)[3] - a1) < 1e-9 * abs(a1)})
        th = leading_order(p, Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0))
        printed = pf.delta_x_synchronised(p, 1.0, 0.0, 0.25)
        rows.append({"claim": "synchronised arms, (a2, b2) = 0.25 (a1, b1): factor (eta - 1)",
                     "paper": f"{printed:.5g} eps^2", "routes": f"{th.delta_x_per_eps2:.5g} eps^2",
                     "holds": abs(printed - th.delta_x_per_eps2) < 1e-9})
        from .optimize import theory_metrics
        f = theory_metrics(p, c.forcing, 1.0)
        slope = math.log10(abs(f(1e4)["delta_x"] / f(1e3)["delta_x"]))
        rows.append({"claim": "delta_x = O(1/omega^2) as omega -> infinity (section 2.4)",
                     "paper": "exponent -2", "routes": f"fitted exponent {slope:.3f}",
                     "holds": abs(slope + 2) < 0.05})
    if "muscle-spring" in by:
        c = by["muscle-spring"]
        p = c.params
        _, F = linear_system(p)
        rows.append({"claim": "forcing of the muscle-spring system is Jp sigma~ (eq. g_elastic)",
                     "paper": "Jp", "routes": f"Js = {F[2, 1]:g} (ODEsystem5; orbit and MuJoCo agree with it)",
                     "holds": False})
        r = c.routes
        rows.append({"claim": "Table 2 swims with the passive arm ahead (delta_x < 0)",
                     "paper": "delta_x < 0", "routes": f"MuJoCo {r['MuJoCo (St, dt -> 0)']['delta_x']:+.4g}",
                     "holds": r["MuJoCo (St, dt -> 0)"]["delta_x"] < 0})
    return rows

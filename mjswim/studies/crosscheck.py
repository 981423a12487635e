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

Nothing here imports matplotlib; :mod:`mjswim.outputs.plots` draws the figures from the data.
"""

from __future__ import annotations

import math
import platform
from dataclasses import dataclass, field

import numpy as np

from ..agreement import agreement
from ..errors import MjswimError
from ..forcing import Forcing, table_forcing
from ..metrics import measures
from ..params import Params, TABLE_EPS, table1, table2
from ..settings import PERIOD, RunSettings

LO_PAPER = "leading order (paper's velocity)"
LOOP_EPS = {"two-muscle": (0.1, 0.3, 0.5, 0.7), "muscle-spring": (0.3, 0.5, 0.7, 0.9)}
#: Each swimmer's name in the report's headings and the figures' titles.
TITLES = {"two-muscle": "two muscle-like arms (Table 1)",
          "muscle-spring": "one muscle, one passive spring (Table 2)"}


#: Wall-clock time of ``mjswim crosscheck`` (full and ``--quick``) on two cores, as
#: ``compare/make_report.py`` and ``compare/make_docs.py`` record it (12.7 s and 6.4 s on a
#: quiet machine; it grows with other load); the README and ``--help`` quote these.
RUN_TIME = {"full": "about 10 s", "quick": "about 10 s"}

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

    from .. import __version__
    return {"mjswim": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


SAMPLES = 100   # samples per period of every run here (MuJoCo and the ODE's time series)


def mujoco_metrics(result, params: Params, raw: bool = False) -> dict:
    """delta_x, W, zeta, eta of a MuJoCo result over its last period: extrapolated to St,
    dt -> 0, or (``raw``) of the run at the requested St and dt, both from the same run's
    samples."""
    if raw:
        return measures(params.alpha, result.delta_x_raw, result.work_raw)
    return measures(params.alpha, result.delta_x, result.work)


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
    relaxation: dict = field(default_factory=dict)
    frequency: dict = field(default_factory=dict)


def _row(dx, W, alpha):
    return measures(alpha, dx, W)


def _simulate(params, forcing, eps, settings: Settings, orbit, **kw):
    """A MuJoCo result at the settings' St, dt, periods and levels (keywords override), started
    on (and sized over) the reduced model's ``orbit``."""
    from ..cases import paper_case
    from ..simulate import simulate

    args = dict(periods=settings.periods, stokes_number=settings.stokes_number,
                timestep=settings.timestep, levels=settings.levels, samples_per_period=SAMPLES)
    args.update(kw)
    return simulate(paper_case(params, forcing, eps).spec, eps, orbit=orbit, **args)


def routes_and_budget(params: Params, forcing: Forcing, eps: float, settings: Settings,
                      progress=lambda s: None) -> tuple[SwimmerComparison, object, object]:
    """The metrics of every route, the error budget and MuJoCo's agreement with the ODE.

    Returns the comparison (figure data still empty), the reduced model's orbit and the MuJoCo
    result at ``eps`` so that the figures can reuse them.
    """
    from ..models.reduced import periodic_orbit
    from ..models.theory import leading_order

    v = params.variant
    progress(f"{v}: the leading order")
    th = leading_order(params, forcing)
    progress(f"{v}: the reduced ODE's periodic orbit at eps = {eps:g} (Oseen and RPY)")
    orb = periodic_orbit(params, forcing, eps)
    orb_rpy = periodic_orbit(params, forcing, eps, "rpy")
    lo = th.at_eps(eps)
    routes = {
        LO_PAPER: _row(lo["delta_x_paper"], lo["work"], params.alpha),
        "leading order (exact Oseen mean)": _row(lo["delta_x"], lo["work"], params.alpha),
        "reduced ODE (paper's velocity)": _row(orb.delta_x_paper, orb.work, params.alpha),
        "reduced ODE (exact Oseen mean)": _row(orb.delta_x, orb.work, params.alpha),
    }
    progress(f"{v}: MuJoCo, {settings.levels} levels of St and dt, {settings.periods} periods")
    mj = _simulate(params, forcing, eps, settings, orbit=orb)
    routes["MuJoCo (St, dt -> 0)"] = mujoco_metrics(mj, params)
    routes["MuJoCo raw (St, dt)"] = mujoco_metrics(mj, params, raw=True)
    progress(f"{v}: MuJoCo at St/2 and at dt/2 (inertia and time step apart)")
    half_st = _simulate(params, forcing, eps, settings, extrapolation="none", orbit=orb,
                        stokes_number=settings.stokes_number / 2)
    half_dt = _simulate(params, forcing, eps, settings, extrapolation="none", orbit=orb,
                        timestep=settings.timestep / 2)
    raw = mj.delta_x_raw
    ref = orb.delta_x
    chain = [
        ("small-eps expansion (ODE - leading order, paper's velocity)", orb.delta_x_paper - lo["delta_x_paper"]),
        ("paper's small-alpha velocity formula (exact mean - eq. ODEsystem3)", orb.delta_x - orb.delta_x_paper),
        ("integration residual (MuJoCo at St, dt -> 0 - reduced ODE)", mj.delta_x - ref),
        ("inertia and time step together (MuJoCo raw - extrapolated)", raw - mj.delta_x),
        ("total (MuJoCo raw - leading order)", raw - lo["delta_x_paper"]),
    ]
    beside = [
        ("inertia alone, first order: 2 (D(St) - D(St/2))", 2 * (raw - half_st.delta_x_raw)),
        ("time step alone, first order: 2 (D(dt) - D(dt/2))", 2 * (raw - half_dt.delta_x_raw)),
        ("mobility model (RPY - Oseen, reduced ODE, exact mean)", orb_rpy.delta_x - ref),
    ]
    scale = abs(lo["delta_x_paper"])
    budget = ([{"source": s, "delta_x": d, "relative": d / scale, "in_chain": True} for s, d in chain]
              + [{"source": s, "delta_x": d, "relative": d / scale, "in_chain": False} for s, d in beside])
    ag = agreement(mj, orb)
    agreement_row = {"delta_x_relative": ag.relative_error,
                     "delta_x_error_estimate": mj.delta_x_error,
                     "loop_error": ag.loop_error, "tension_error": ag.tension_error,
                     "threshold": ag.threshold, "passed": ag.passed}
    mujoco_info = {"stokes_number": mj.stokes_number, "timestep": mj.timestep, "steps": mj.steps,
                   "periods": mj.periods, "levels": [lv.as_dict() for lv in mj.levels],
                   "extrapolation": mj.extrapolation, "delta_x_error": mj.delta_x_error,
                   "steps_per_second": mj.steps_per_second,
                   "bare_steps_per_second": mj.bare_steps_per_second, "force_path": mj.force_path,
                   "settings": mj.settings.as_dict()}
    comp = SwimmerComparison(variant=v, params=params, forcing=forcing, eps=eps, routes=routes,
                             budget=budget, agreement=agreement_row, mujoco=mujoco_info)
    return comp, orb, mj


def loop_data(params: Params, forcing: Forcing, settings: Settings, progress=lambda s: None,
              known: dict | None = None) -> dict:
    """Shape loops at the paper's eps values: ODE, leading order, MuJoCo (figs. loops_comparison).

    ``known``: ``{eps: (orbit, mujoco result)}`` already computed.  MuJoCo runs at every eps
    unless ``settings.loop_mujoco`` is off (then only where known).
    """
    from ..models.reduced import periodic_orbit
    from ..models.theory import leading_order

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
                     progress=lambda s: None, orbit=None) -> dict:
    """xi(t) and tau(t) from rest: ODE, MuJoCo, leading-order tensions (figs. displacement, tensions).

    ``orbit``: the reduced model's orbit at ``eps``, if already solved; the MuJoCo model sizes
    its rest-length split and implicit drag on it (the run itself starts from rest)."""
    from ..models.reduced import integrate
    from ..models.theory import leading_order

    progress(f"{params.variant}: relaxation from rest, {settings.relax_periods} periods")
    traj = integrate(params, forcing, eps, settings.relax_periods, samples_per_period=SAMPLES)
    rest = _simulate(params, forcing, eps, settings, periods=settings.relax_periods, start="rest",
                     extrapolation="none", orbit=orbit)
    th = leading_order(params, forcing)
    return {"ode": {"t": traj.t, "xi": traj.xi, "xi_paper": traj.xi_paper, "tau": traj.tau,
                    "Lambda": traj.Lambda},
            "mujoco": {"t": rest.t, "xi": rest.xi - rest.xi[0], "tau": rest.tau, "Lambda": rest.Lambda,
                       "stokes_number": rest.stokes_number, "timestep": rest.timestep},
            "leading_order_tau": {"t": traj.t, "tau": th.tensions(eps, traj.t)}}


# Below this distance the relaxation is lost in the error of the two integrations it is the
# difference of (the run from rest and the orbit's dense output, rtol 1e-12 each, accumulated
# over the periods): Table 2's ratio per period drifts from 0.0560 to 0.0570 between 1e-7 and 4e-10.
_DISTANCE_FLOOR = 1e-8


def distance_to_orbit(t: np.ndarray, Lambda: np.ndarray, orbit) -> np.ndarray:
    """max_i |Lambda_i(t) - Lambda_i of the orbit at t| in body lengths, at every sample.

    The norm of :class:`Agreement`'s ``loop_error``, so the two can be read against each other.
    """
    ref = orbit.lengths_at(np.asarray(t)).T
    return np.max(np.abs(np.asarray(Lambda) - ref), axis=0)


def _per_period_max(t: np.ndarray, d: np.ndarray) -> np.ndarray:
    """max of ``d`` over each period [k 2 pi, (k + 1) 2 pi] (the shared end samples in both)."""
    periods = int(math.ceil(t[-1] / PERIOD - 1e-9))
    phase = np.asarray(t) / PERIOD
    return np.array([d[(phase >= k - 1e-9) & (phase <= k + 1 + 1e-9)].max() for k in range(periods)])


def relaxation_data(params: Params, forcing: Forcing, eps: float, settings: Settings,
                    progress=lambda s: None, *, time_series: dict | None = None,
                    orbit=None) -> dict:
    """Shape (Lambda1, Lambda2) relaxing from rest onto the steady loop (figs. loop, loop_elastic).

    The reduced model's and MuJoCo's runs from rest are those of :func:`time_series_data`
    (``time_series``, computed if not given), ``orbit`` the steady periodic orbit at ``eps``.
    Returns the three curves, the distance of each run to the orbit (max over both arm lengths,
    body lengths) per period, the leading Floquet multiplier and the per-period factor by which
    the reduced model's distance shrinks (geometric fit over the second half of the periods,
    above the integration floor): the two agree when the relaxation is the orbit's slowest mode.
    """
    from ..models.reduced import periodic_orbit

    orbit = orbit or periodic_orbit(params, forcing, eps)
    ts = time_series or time_series_data(params, forcing, eps, settings, progress)
    progress(f"{params.variant}: distance to the steady loop from rest")
    runs = {}
    for route in ("ode", "mujoco"):
        t, L = ts[route]["t"], ts[route]["Lambda"]
        d = distance_to_orbit(t, L, orbit)
        runs[route] = {"t": t, "Lambda": L, "distance": d, "distance_per_period": _per_period_max(t, d)}
    per = runs["ode"]["distance_per_period"]
    k = np.arange(len(per))
    use = (k >= len(per) // 2) & (per > _DISTANCE_FLOOR)
    decay = float(np.exp(np.polyfit(k[use], np.log(per[use]), 1)[0])) if use.sum() >= 2 else math.nan
    return {**runs, "orbit": {"t": orbit.t, "Lambda": orbit.Lambda},
            "rest": runs["ode"]["Lambda"][:, 0].copy(),
            "floquet_multiplier": float(np.max(np.abs(orbit.floquet_multipliers))),
            "decay_per_period": decay,
            "mujoco_settings": {"stokes_number": ts["mujoco"]["stokes_number"],
                                "timestep": ts["mujoco"]["timestep"]}}


def frequency_data(params: Params, forcing: Forcing, eps: float, settings: Settings,
                   progress=lambda s: None, mujoco=None) -> dict:
    """delta_x, W, zeta, eta against omega, optimal frequencies (figs. optimality1-3).

    The ODE curve is one continuation in log omega (:func:`mjswim.models.reduced.continuation`); the
    optimum refinement starts from the curve's nearest orbit and the MuJoCo points start on the
    curve's orbits.  ``mujoco``: the MuJoCo result already run on ``params`` themselves (same
    eps and settings); the point at their own frequency reuses it instead of running it again.
    """
    from .optimize import optimal_frequencies, orbit_metrics, theory_metrics
    from ..models.reduced import ReducedModel, continuation

    v = params.variant
    # the curves pass through the MuJoCo frequencies so the points can be read against them
    omegas = np.unique(np.concatenate([settings.omega_curve, settings.omega_mujoco]))
    progress(f"{v}: delta_x, zeta, eta against omega ({len(omegas)} orbits)")
    lo_at = theory_metrics(params, forcing, eps)
    curve_lo = [lo_at(w) for w in omegas]
    orbits = {}
    steps = continuation(lambda log_w: ReducedModel(params.at_frequency(math.exp(log_w)), forcing, eps),
                         np.log(omegas))
    for w, step in zip(omegas, steps):
        if step.error is not None:
            raise step.error
        orbits[float(w)] = step.solution
    curve_ode = [_row(orbits[w].delta_x_paper, orbits[w].work, params.alpha) for w in orbits]
    curve_ode_oseen = [_row(orbits[w].delta_x, orbits[w].work, params.alpha) for w in orbits]
    realisable = [orbits[w].realisable for w in orbits]
    best_lo = optimal_frequencies(lo_at, known=dict(zip(omegas, curve_lo)))
    # the curve's orbits are the grid; only Brent's refinement solves new ones
    ode_at = orbit_metrics(params, forcing, eps, orbits=orbits)
    best_ode = optimal_frequencies(
        ode_at, known={w: {**row, "realisable": ok} for w, row, ok in zip(omegas, curve_ode, realisable)},
        xtol=1e-2 if settings.quick else 1e-3)
    points, skipped = [], []
    for w in settings.omega_mujoco:
        p_w = params.at_frequency(w)
        o_w = orbits[float(w)]
        if not o_w.realisable:
            progress(f"{v}: no MuJoCo point at omega = {w}: no positive element lengths at eps = {eps}")
            skipped.append(w)
            continue
        if mujoco is not None and p_w == params:
            m = mujoco_metrics(mujoco, p_w)
        else:
            progress(f"{v}: MuJoCo at omega = {w}")
            m = mujoco_metrics(_simulate(p_w, forcing, eps, settings, orbit=o_w), p_w)
        points.append({"omega": w, **m, "delta_x_ode_oseen": o_w.delta_x})
    return {"omega": omegas, "leading_order": curve_lo, "ode": curve_ode, "ode_oseen": curve_ode_oseen,
            "realisable": realisable, "mujoco": points, "mujoco_skipped": skipped,
            "optimum_leading_order": {k: o.omega for k, o in best_lo.items()},
            "optimum_ode": {k: o.omega for k, o in best_ode.items()}}


def compare_swimmer(params: Params, forcing: Forcing, eps: float, settings: Settings,
                    progress=lambda s: None, figure_ready=lambda comp, figure: None) -> SwimmerComparison:
    """The three routes on one swimmer: metrics, error budget, agreement and all figure data.

    ``figure_ready(comp, figure)`` is called as each figure's data are complete (the report's
    figures are drawn meanwhile: :class:`mjswim.outputs.report.FigureDrawer`)."""
    # The figure that takes longest to draw first, the quickest last: the last is drawn after
    # the swimmers are done (the stages are independent; their order changes no number).
    comp, orb, mj = routes_and_budget(params, forcing, eps, settings, progress)
    comp.frequency = frequency_data(params, forcing, eps, settings, progress, mujoco=mj)
    figure_ready(comp, "frequency")
    comp.time_series = time_series_data(params, forcing, eps, settings, progress, orbit=orb)
    figure_ready(comp, "time_series")
    comp.relaxation = relaxation_data(params, forcing, eps, settings, progress,
                                      time_series=comp.time_series, orbit=orb)
    figure_ready(comp, "relaxation")
    comp.loops = loop_data(params, forcing, settings, progress, known={eps: (orb, mj)})
    figure_ready(comp, "loops")
    return comp


class SwimmerFailed(MjswimError):
    """A route failed on one of the swimmers of :func:`compare_swimmers` (``variant``), at
    ``stage`` (what it was computing: the route and the point)."""

    def __init__(self, variant: str, error: MjswimError, stage: str = ""):
        what = f"{stage} failed" if stage else "a route failed"
        super().__init__(f"{variant}: {what}: {error}")
        self.variant, self.error, self.stage = variant, error, stage


def compare_swimmers(cases, settings: Settings, progress=lambda s: None, threads: int = 2,
                     figure_ready=lambda comp, figure: None) -> list[SwimmerComparison]:
    """:func:`compare_swimmer` on each ``(params, forcing, eps)`` of ``cases``, the swimmers in
    ``threads`` threads at once (MuJoCo and numpy's linear algebra step outside the GIL, and the
    engine plugins are per model, so concurrent runs give the numbers serial runs give).
    Results in the order of ``cases``; the first failure raises :class:`SwimmerFailed`, which
    names the stage (route and point) that failed.  ``figure_ready``: as in
    :func:`compare_swimmer`, called from the swimmers' threads."""
    from concurrent.futures import ThreadPoolExecutor

    cases = list(cases)

    def one(case):
        params, forcing, eps = case
        stage = {"now": ""}

        def tracked(msg):
            stage["now"] = msg.split(": ", 1)[-1]
            progress(msg)

        try:
            return compare_swimmer(params, forcing, eps, settings, tracked, figure_ready)
        except MjswimError as err:
            raise SwimmerFailed(params.variant, err, stage["now"]) from err

    if threads <= 1 or len(cases) <= 1:
        return [one(c) for c in cases]
    with ThreadPoolExecutor(max_workers=min(threads, len(cases))) as pool:
        return list(pool.map(one, cases))


def table_swimmers():
    """(params, forcing, eps) of Table 1 and Table 2 at the paper's eps."""
    return [(table1(), table_forcing("two-muscle"), TABLE_EPS),
            (table2(), table_forcing("muscle-spring"), TABLE_EPS)]


def errata_checks(comparisons: list[SwimmerComparison]) -> list[dict]:
    """Claims of the paper set against the routes, with the numbers (see ERRATA.md).

    Each row's ``holds`` is computed from its two sides: the paper's printed formula or claim
    (:mod:`mjswim.models.paper_formulas`) and an independent route (the Routh table of the matrix
    built from the force law, the linear solves, the reduced model, MuJoCo).
    """
    from ..models import paper_formulas as pf
    from ..models.reduced import ReducedModel
    from ..models.theory import characteristic_polynomial, leading_order, linear_system, routh_hurwitz

    def close(printed, true, rel=1e-9):
        return bool(abs(printed - true) <= rel * abs(true))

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
        lhs, rhs = pf.routh_step_inequality(p)
        rows.append({"claim": "|Q| < R for small alpha (section 2.1; the Routh step it is said to support)",
                     "paper": "|Q| < R",
                     "routes": (f"Q = {Q:.4f}, R = {R:.4f}; the step J~ - (KR)^2/(KQ) <= J~ - KQ "
                                f"({lhs:.4f} <= {rhs:.4f}) holds because Q^2 > R^2"),
                     "holds": abs(Q) < R})
        poly = characteristic_polynomial(linear_system(p)[0])
        stable, first = routh_hurwitz(poly)
        a1 = poly[3]
        rows.append({"claim": "coefficient a1 of eq. characteristic_poly", "paper": f"{pf.char_poly_A(p)[3]:.4f}",
                     "routes": f"{a1:.4f} (Faddeev-LeVerrier on A)", "holds": close(pf.char_poly_A(p)[3], a1)})
        line2, line3 = pf.routh_b3_steps(p)
        b3 = first[2]
        rows.append({"claim": "b3 = a2 + Jp K Q/2 + Jp K Q (J~ - (KR)^2/(KQ)) / (2 (J~ - KQ)) (section 2.1)",
                     "paper": f"{line3:.4f}", "routes": f"b3 = {b3:.4f} (Routh table of A)",
                     "holds": close(line3, b3)})
        actual = a1 * b3 - poly[1] * poly[4]
        bound = pf.routh_c2_lower_bound(p)
        rows.append({"claim": "a1 b3 - a3 b2 >= the printed expression (section 2.1, after eq. lower_bound_b3)",
                     "paper": f">= {bound:.2f}", "routes": f"a1 b3 - a3 b2 = {actual:.2f} (Routh table of A)",
                     "holds": bool(actual >= bound)})
        eig = np.linalg.eigvals(linear_system(p)[0])
        rows.append({"claim": "every eigenvalue of A has negative real part (section 2.1's conclusion)",
                     "paper": "yes", "routes": (f"Routh first column all positive: {stable}; max Re "
                                                f"eigenvalue {eig.real.max():.4f}"),
                     "holds": bool(stable and eig.real.max() < 0)})
        th = leading_order(p, Forcing.first_harmonic(1.0, 0.0, 0.25, 0.0))
        printed = pf.delta_x_synchronised(p, 1.0, 0.0, 0.25)
        rows.append({"claim": "synchronised arms, (a2, b2) = 0.25 (a1, b1): factor (eta - 1)",
                     "paper": f"{printed:.5g} eps^2", "routes": f"{th.delta_x_paper_per_eps2:.5g} eps^2",
                     "holds": close(printed, th.delta_x_paper_per_eps2)})
        from .optimize import theory_metrics

        def exponent(quantity, convention):
            f = theory_metrics(p, c.forcing, 1.0, convention)
            return math.log10(abs(f(1e4)[quantity] / f(1e3)[quantity]))

        def verdict(claimed, fitted):
            # O(omega^claimed) as omega -> infinity bounds omega^fitted iff fitted <= claimed
            if abs(fitted - claimed) < 0.05:
                return "holds, sharp"
            return "holds, not sharp" if fitted < claimed else "false"

        for text, quantity in (("delta_x = O(1/omega^2)", "delta_x"), ("zeta = O(omega^2)", "zeta")):
            claimed = pf.ASYMPTOTIC_CLAIMS[quantity, "high"]
            eps_fixed, force_fixed = exponent(quantity, "fixed-eps"), exponent(quantity, "fixed-force")
            v = verdict(claimed, eps_fixed)
            rows.append({"claim": f"{text} as omega -> infinity (section 2.4)",
                         "paper": f"exponent at most {claimed}",
                         "routes": (f"fitted exponent {eps_fixed:.3f} with eps fixed: {v}; "
                                    f"{force_fixed:.3f} with the physical force fixed: "
                                    f"{verdict(claimed, force_fixed)}"),
                         "holds": v != "false"})
    if "muscle-spring" in by:
        c = by["muscle-spring"]
        p = c.params
        # the forcing of tau_2' per unit sigma~_2, read off the reduced model's right-hand side
        # at rest (where every other term vanishes)
        t = math.pi / 2 if c.forcing.sigma_tilde(math.pi / 2)[1] else 0.0
        model = ReducedModel(p, c.forcing, 1.0)
        g = model.rhs(t, model.rest)[2] / c.forcing.sigma_tilde(t)[1]
        printed = pf.forcing_vector_elastic(p)[2]
        rows.append({"claim": "forcing of the muscle-spring system is Jp sigma~ (eq. g_elastic)",
                     "paper": f"Jp = {printed:g}",
                     "routes": (f"{g:g} (Js = {p.Js[1]:g}) from the reduced model's right-hand side, "
                                "eq. ODEsystem5; orbit and MuJoCo agree with it"),
                     "holds": close(printed, g)})
        P, Q, R = pf.PQR(p)
        rows.append({"claim": "|P| < R and |Q| < R for small alpha (section 3.1)", "paper": "|P|, |Q| < R",
                     "routes": f"P = {P:.4f}, Q = {Q:.4f}, R = {R:.4f}; a0 = Jp K H (PQ - R^2) > 0 needs PQ > R^2",
                     "holds": abs(P) < R and abs(Q) < R})
        cols = []
        for a, b in ((1.0, 0.0), (0.0, 1.0)):
            Xs, Xc = leading_order(p, Forcing(arm2=((2, a, b),))).harmonics[2]
            cols.append([Xs[2], Xc[2]])
        true_N = p.Js[1] * np.linalg.inv(np.array(cols).T)
        rel = float(np.max(np.abs(pf.matrix_N(p, 2) - true_N)) / np.max(np.abs(true_N)))
        rows.append({"claim": "appendix N(j) solves the harmonic-j problem (j = 2)", "paper": "printed N1(2), N2(2)",
                     "routes": f"relative difference {rel:.3g} from the linear solve", "holds": rel < 1e-9})
        r = c.routes
        rows.append({"claim": "Table 2 swims with the passive arm ahead (delta_x < 0)",
                     "paper": "delta_x < 0", "routes": f"MuJoCo {r['MuJoCo (St, dt -> 0)']['delta_x']:+.4g}",
                     "holds": r["MuJoCo (St, dt -> 0)"]["delta_x"] < 0})
    return rows

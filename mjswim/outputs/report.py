"""Write the cross-check's report: tables (markdown, JSON), figures (PNG) and their data (CSV)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from .. import files
from ..studies.crosscheck import TITLES, SwimmerComparison, versions

FIGURES = ("loops", "relaxation", "time_series", "frequency")


def _num(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.6g}" if isinstance(x, (float, np.floating)) else str(x)


def _write_csv(path: Path, header, rows):
    with files.atomic_write(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def _loops_rows(comp):
    rows = []
    for e, entry in sorted(comp.loops.items()):
        for src in ("ode", "leading_order", "mujoco"):
            if src in entry:
                L = entry[src]
                t = entry["t"] if L.shape[1] == len(entry["t"]) else np.linspace(0, 2 * math.pi, L.shape[1])
                rows += [[e, src, t[k], L[0, k], L[1, k]] for k in range(L.shape[1])]
    return ["eps", "route", "t_star", "Lambda1", "Lambda2"], rows


def _relaxation_rows(comp):
    rx = comp.relaxation
    rows = []
    for src in ("ode", "mujoco", "orbit"):
        d = rx[src]
        dist = d.get("distance", np.zeros(len(d["t"])))
        rows += [[src, d["t"][k], d["Lambda"][0][k], d["Lambda"][1][k], dist[k]] for k in range(len(d["t"]))]
    return ["route", "t_star", "Lambda1", "Lambda2", "distance_to_orbit"], rows


def _time_series_rows(comp):
    rows = []
    for src in ("ode", "mujoco"):
        d = comp.time_series[src]
        xi_paper = d.get("xi_paper", [math.nan] * len(d["t"]))
        rows += [[src, d["t"][k], d["xi"][k], xi_paper[k], d["tau"][0, k], d["tau"][1, k]]
                 for k in range(len(d["t"]))]
    return ["route", "t_star", "xi", "xi_paper", "tau1", "tau2"], rows


def _frequency_rows(comp):
    fr = comp.frequency
    rows = []
    for src in ("leading_order", "ode", "ode_oseen"):
        rows += [[src, w, m["delta_x"], m["work"], m["zeta"], m["eta"]] for w, m in zip(fr["omega"], fr[src])]
    rows += [["mujoco", p["omega"], p["delta_x"], p["work"], p["zeta"], p["eta"]] for p in fr["mujoco"]]
    return ["route", "omega", "delta_x", "work", "zeta", "eta"], rows


_ROWS = {"loops": _loops_rows, "relaxation": _relaxation_rows, "time_series": _time_series_rows,
         "frequency": _frequency_rows}


def figure_csv(comp: SwimmerComparison, figure: str, out: Path) -> Path:
    """Write the data behind one figure as OUT/<figure>_<variant>.csv."""
    path = out / f"{figure}_{comp.variant}.csv"
    _write_csv(path, *_ROWS[figure](comp))
    return path


def figures_of(comp: SwimmerComparison) -> list[str]:
    """The figures whose data ``comp`` holds, in the report's order."""
    return [fig for fig in FIGURES if getattr(comp, fig)]


def figure_data(comp: SwimmerComparison, out: Path) -> dict:
    """CSV behind each figure; returns {figure: csv path}."""
    return {fig: figure_csv(comp, fig, out) for fig in figures_of(comp)}


def realisable_at(omega, realisable, w: float) -> bool | None:
    """Whether the muscle is realisable at frequency ``w``, read from the curve's orbits.

    ``omega`` (increasing) and ``realisable`` are the sampled frequencies and their orbits'
    flags.  True or False when the samples on both sides of ``w`` (or one equal to it) agree,
    None when they differ (the boundary lies between them) or ``w`` is outside the samples.
    """
    omega = np.asarray(omega, float)
    flags = np.asarray(realisable, bool)
    exact = np.isclose(omega, w, rtol=1e-12, atol=0.0)
    if exact.any():
        return bool(flags[np.argmax(exact)])
    k = int(np.searchsorted(omega, w))
    if k == 0 or k == len(omega):
        return None
    return bool(flags[k - 1]) if flags[k - 1] == flags[k] else None


def _optimum_note(fr, w: float) -> str:
    ok = realisable_at(fr["omega"], fr.get("realisable", [True] * len(fr["omega"])), w)
    if ok is None and fr.get("realisable") is not None and not all(fr["realisable"]):
        om = np.asarray(fr["omega"])
        k = int(np.clip(np.searchsorted(om, w), 1, len(om) - 1))
        return (f" (at the edge of the realisable range: between omega = {om[k - 1]:.3g} and "
                f"{om[k]:.3g} the muscle stops being realisable)")
    return " (muscle not realisable there)" if ok is False else ""


def optima_lines(comp: SwimmerComparison) -> list[str]:
    """The optimal frequencies, each marked where the muscle is not realisable at it."""
    opt = comp.frequency
    text = "Optimal frequencies (omega, reference units): " + ", ".join(
        f"{k}: ODE {opt['optimum_ode'][k]:.4g}{_optimum_note(opt, opt['optimum_ode'][k])}, "
        f"leading order {opt['optimum_leading_order'][k]:.4g}"
        f"{_optimum_note(opt, opt['optimum_leading_order'][k])}"
        for k in ("delta_x", "zeta", "eta"))
    lines = [text, ""]
    marked = "not realisable" in text or "edge of the realisable" in text
    if marked:
        lines += [f"Where an optimum is marked not realisable, the orbits at the frequencies sampled on "
                  f"both sides of it have no split of the muscle's rest length with positive element "
                  f"lengths at eps = {comp.eps:g} (the shaded range of the frequency figure): it is the "
                  "optimum of the paper's linear model, not of a muscle that could be built.", ""]
    return lines


def relaxation_lines(comp: SwimmerComparison) -> list[str]:
    rx = comp.relaxation
    if not rx:
        return []
    ode, mj = rx["ode"]["distance_per_period"], rx["mujoco"]["distance_per_period"]
    ms = rx["mujoco_settings"]
    return [f"Relaxation from rest (figure relaxation, the paper's figures loop and loop_elastic): the "
            f"reduced model's distance to the steady loop falls from {ode[0]:.3g} (first period) to "
            f"{ode[-1]:.3g} body lengths (period {len(ode)}), by a factor {rx['decay_per_period']:.5g} "
            f"a period; the leading Floquet multiplier of the orbit is |mu1| = "
            f"{rx['floquet_multiplier']:.5g}. MuJoCo from rest (St = {ms['stokes_number']:g}, "
            f"dt = {ms['timestep']:.4g}, not extrapolated) settles at {mj[-1]:.3g} body lengths from "
            f"the loop, the offset of its finite St and dt.", ""]


def errata_table(errata: list[dict]) -> list[str]:
    lines = ["| claim | paper | routes | holds |", "|---|---|---|---|"]
    for row in errata:
        cells = [str(row[k]).replace("|", "\\|") for k in ("claim", "paper", "routes")]
        lines.append(f"| {' | '.join(cells)} | {'yes' if row['holds'] else 'no'} |")
    return lines


def routes_table(comp: SwimmerComparison) -> list[str]:
    ref = comp.routes["reduced ODE (exact Oseen mean)"]
    lines = ["| route | delta_x | W | zeta | eta | delta_x - ODE (exact mean) |",
             "|---|---|---|---|---|---|"]
    for name, m in comp.routes.items():
        lines.append(f"| {name} | {_num(m['delta_x'])} | {_num(m['work'])} | {_num(m['zeta'])} | "
                     f"{_num(m['eta'])} | {_num(m['delta_x'] - ref['delta_x'])} |")
    return lines


def budget_table(comp: SwimmerComparison) -> list[str]:
    lines = ["| source (switched one at a time) | contribution to delta_x | relative to leading order |",
             "|---|---|---|"]
    for row in comp.budget:
        tag = "" if row["in_chain"] else " (beside the chain)"
        lines.append(f"| {row['source']}{tag} | {_num(row['delta_x'])} | {100 * row['relative']:+.3g} % |")
    return lines


def draw(comp: SwimmerComparison, figure: str) -> tuple[bytes, list[str]]:
    """One figure of ``comp`` as PNG bytes, and its layout problems
    (:func:`mjswim.outputs.plots.crowded`)."""
    from . import plots          # matplotlib: imported where a figure is drawn, not before

    buf = io.BytesIO()
    layout = getattr(plots, figure)(comp, buf)
    return buf.getvalue(), layout


def _started() -> None:
    """A worker's first job: to be started, matplotlib imported, before the first figure comes."""
    from . import plots  # noqa: F401


class FigureDrawer:
    """The report's figures drawn in worker processes while the swimmers are still computed.

    :meth:`submit` hands a figure over as soon as its data exist (compare_swimmers'
    ``figure_ready``); :meth:`get` returns its PNG bytes and layout problems, drawn here if it
    was never submitted or its worker could not run it.  Nothing is written to disk: :func:`write`
    puts the figures in place with the rest of the report, so a run that fails later leaves no
    new figure beside an old report.  matplotlib draws holding the GIL and a figure takes a
    second, so the figures go to processes.  Where the platform has it, they are forked from a
    server process that imported matplotlib once (``forkserver``: safe while this process runs
    threads, and the workers need not import it each); else they start as the platform starts
    processes.  Either way a worker imports the main module again, as under ``spawn``: a script
    that makes a drawer outside ``if __name__ == "__main__":`` breaks its workers, and gets
    every figure drawn in its own process.  ``workers``: at most the machine's cores; 1 (or no
    worker process to be had) draws every figure in :meth:`get`.  The figures are the same bits
    either way: the same code on the same data."""

    def __init__(self, workers: int = 2):
        import concurrent.futures
        import multiprocessing
        import os

        self._pool, self._jobs = None, {}
        workers = min(workers, os.cpu_count() or 1)
        if workers <= 1:
            return
        if "forkserver" in multiprocessing.get_all_start_methods():
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(["mjswim.outputs.plots"])
        else:
            context = None
        try:
            self._pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=context)
            for _ in range(workers):      # the workers (and their server) start now
                self._pool.submit(_started)
        except OSError:
            self.close()

    def submit(self, comp: SwimmerComparison, figure: str) -> None:
        """Start drawing ``figure`` of ``comp`` (a copy of the data it draws goes to a worker)."""
        import dataclasses

        if self._pool is None:
            return
        part = dataclasses.replace(comp, **{f: {} for f in FIGURES if f != figure})
        try:
            self._jobs[comp.variant, figure] = self._pool.submit(draw, part, figure)
        except RuntimeError:         # the pool broke (a worker died): draw it in get
            pass

    def get(self, comp: SwimmerComparison, figure: str) -> tuple[bytes, list[str]]:
        """``figure`` of ``comp``: (PNG bytes, layout problems)."""
        import concurrent.futures

        job = self._jobs.pop((comp.variant, figure), None)
        if job is not None:
            try:
                return job.result()
            except concurrent.futures.process.BrokenProcessPool:
                pass                 # its worker died: draw it here
        return draw(comp, figure)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool, self._jobs = None, {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write(comparisons: list[SwimmerComparison], errata: list[dict], settings, out: Path,
          drawer: FigureDrawer | None = None) -> Path:
    """Write DIR/report.md, DIR/results.json, figures and their CSV.  Returns the report path.

    ``drawer``: the :class:`FigureDrawer` the figures were submitted to while the comparisons
    were computed; without one, a drawer is made here and given every figure at once."""
    if drawer is None:
        with FigureDrawer() as fresh:
            for comp in comparisons:
                for fig in figures_of(comp):
                    fresh.submit(comp, fig)
            return write(comparisons, errata, settings, out, fresh)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"versions": versions(), "settings": files.json_ready(settings.__dict__)}
    md = ["# mjswim cross-check", "",
          "Three routes on the paper's two swimmers: the leading order in eps, the reduced ODE model "
          "(steady periodic orbit), and the MuJoCo multibody model extrapolated to St, dt -> 0. "
          "Dimensionless units: delta_x in body lengths per period, W in mu omega l^3.", "",
          f"Versions: {', '.join(f'{k} {v}' for k, v in meta['versions'].items())}. "
          f"Settings: {'quick' if settings.quick else 'full'} run, {settings.periods} MuJoCo periods, "
          f"St = {settings.stokes_number:g}, dt = {settings.timestep:.4g}, {settings.levels} levels.", ""]
    results = {"meta": meta, "swimmers": [], "errata": errata}
    data = [figure_data(comp, out) for comp in comparisons]     # while the last figures draw
    for comp, csvs in zip(comparisons, data):
        v = comp.variant
        figures = figures_of(comp)
        pngs, layout = {}, {}
        for fig in figures:
            png, layout[fig] = drawer.get(comp, fig)
            pngs[fig] = files.write_bytes(out / f"{fig}_{v}.png", png)
        ag = comp.agreement
        md += [f"## {TITLES[v]}, eps = {comp.eps:g}", "",
               f"Parameters: {comp.params.as_dict()}; forcing {comp.forcing.as_dict()}.", "",
               *routes_table(comp), "",
               f"MuJoCo against the reduced model (same Oseen mobility): delta_x relative difference "
               f"{ag['delta_x_relative']:+.2e} (extrapolation error estimate {ag['delta_x_error_estimate']:.1e}), "
               f"loop error {ag['loop_error']:.2e} body lengths, tension error {ag['tension_error']:.2e} "
               f"of max |tau|; thresholds {ag['threshold']:g}: {'met' if ag['passed'] else 'NOT met'}. "
               f"MuJoCo: St = {comp.mujoco['stokes_number']:g}, dt = {comp.mujoco['timestep']:.4g}, "
               f"{comp.mujoco['steps']} steps, {comp.mujoco['steps_per_second']:.3g} steps/s "
               f"(bare mj_step {comp.mujoco['bare_steps_per_second']:.3g}/s, force path: {comp.mujoco['force_path']}).", "",
               "### Error budget (delta_x)", "", *budget_table(comp), "",
               "### Figures", ""]
        for fig in figures:
            md.append(f"![{fig} {v}]({pngs[fig].name})  data: [{csvs[fig].name}]({csvs[fig].name})")
            md.append("")
        md += relaxation_lines(comp)
        opt = comp.frequency
        bad_eps = [e for e, entry in sorted(comp.loops.items()) if not entry.get("realisable", True)]
        bad_w = [w for w, ok in zip(opt["omega"], opt.get("realisable", [])) if not ok]
        if bad_eps or bad_w:
            md += ["Where the paper's linear muscle is not physically realisable (no split of the "
                   "rest length keeps the series spring and the contractile element at positive "
                   "length on the orbit; MuJoCo is not run there): "
                   + (f"eps = {', '.join(f'{e:g}' for e in bad_eps)} at omega = 1; " if bad_eps else "")
                   + (f"omega >= {min(bad_w):.3g} at eps = {comp.eps:g} (of the frequencies sampled)."
                      if bad_w else ""), ""]
        md += optima_lines(comp)
        results["swimmers"].append(files.json_ready({
            "variant": v, "params": comp.params.as_dict(), "forcing": comp.forcing.as_dict(),
            "eps": comp.eps, "routes": comp.routes, "budget": comp.budget, "agreement": comp.agreement,
            "mujoco": comp.mujoco, "optima": {"ode": opt["optimum_ode"], "leading_order": opt["optimum_leading_order"]},
            "relaxation": {k: comp.relaxation[k] for k in ("floquet_multiplier", "decay_per_period")}
            if comp.relaxation else {},
            "figures": {k: p.name for k, p in pngs.items()}, "data": {k: p.name for k, p in csvs.items()},
            "layout_problems": layout}))
    md += ["## Errata: claims of the paper that the routes contradict", "", *errata_table(errata)]
    md += ["", "See ERRATA.md in the repository for the full list with the tests that show each."]
    files.write_text(out / "report.md", "\n".join(md) + "\n")
    files.write_text(out / "results.json", files.json_text(results))
    return out / "report.md"


def chain_cost_lines(bench: dict, figure: str) -> list[str]:
    """The report's section on the bead chain's cost against N, from ``compare/bench_beads.py
    --json``'s output ``bench``, with the figure ``figure`` (:func:`mjswim.outputs.plots.chain_cost`)."""
    routes = bench["routes"]
    fit = bench.get("fit_from", 20)
    md = ["## The bead chain at scale", "",
          "A straight chain of N spheres (`beads.chain_spec`: prescribed and spring arms "
          "alternating, Oseen), by each route, measured by `python compare/bench_beads.py "
          "--json` in one process (CPU seconds: the machine is shared, and its wall clock "
          "swings by a factor of two and more).", "",
          f"![cost of the chain against N]({figure})", ""]
    if "ode" in routes:
        ode = routes["ode"]
        md += ["| N | ode orbit, CPU s | wall s | Newton iterations | GMRES iterations | unknowns |"
               + (" MuJoCo loop, ms/step | over bare mj_step | plugins, ms/step | a simulate's steps, CPU s |"
                  if "mujoco" in routes else ""),
               "|---|---|---|---|---|---|" + ("---|---|---|---|" if "mujoco" in routes else "")]
        for n in ode["sizes"]:
            r = ode["rows"][str(n)]
            line = (f"| {n} | {r['cpu_seconds']:.3g} | {r['seconds']:.3g} | {r['newton_iterations']} | "
                    f"{r['gmres_iterations']} | {r['unknowns']} |")
            m = routes.get("mujoco", {}).get("rows", {}).get(str(n))
            if m is not None:
                line += (f" {1e3 * m['seconds_per_step']:.3g} | {m['over_bare']:.2f} | "
                         f"{m['plugins_ms_per_step']:.3g} | {m['simulate_seconds']:.3g} |")
            md.append(line)
        md.append("")
    for name, what in (("ode", "the orbit's CPU time"), ("mujoco", "the MuJoCo loop's cost per step")):
        if name in routes and routes[name].get("exponent") is not None:
            st = routes[name]
            md.append(f"- {name}: {what} grows as N^{st['exponent']:.2f} over N >= {fit} "
                      f"(N^{st['exponent_all']:.2f} over all N).")
    ag = bench.get("agreement")
    if ag:
        md.append(f"- Agreement at N = {ag['N']}: MuJoCo's delta_x (extrapolated to St, dt -> 0, "
                  f"{ag['periods']} periods) is {ag['delta_x']:.10e}, the ode orbit's "
                  f"{ag['reference_delta_x']:.10e}: relative difference {ag['relative_error']:.2g} "
                  f"(goal {ag['goal']:g}; the extrapolation's own error estimate "
                  f"{ag['error_estimate']:.2g}).")
    return md + [""]

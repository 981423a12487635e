"""Benchmark of the mjswim.hydro engine plugin: steps per second with it over bare ``mj_step``.

For each swimmer, the same model is compiled with and without the ``mjswim.hydro`` instance
(and, from ``plugin.CG_MIN_SPHERES`` spheres on, once more with ``solver="cholesky"``, the
factorisation every step that ``solver="auto"`` replaces there by conjugate gradients) and
stepped with ``mujoco.mj_step(model, data, nstep)`` (MuJoCo's own loop, no Python per step), the
variants interleaved in one run; ratios are of the median rates.  Rates are steps per second of
this thread's CPU time, so that time the machine gives to other processes does not count (on a
shared machine wall time swings by a factor of two between runs); every run starts from the same
state and takes one untimed step first (the first step of a cg run factorises, as a run does
once where its configuration stays near the reference, ``plugin.CG_REFERENCE_SHIFT``).

* N = 3: the paper's collinear two-muscle swimmer (Table 1 at eps = 0.7, as the one builder makes
  it: slide joints, muscle nodes, tendons, implicitfast), Oseen, the node lengths checked, with
  its plugins (hydro and the two muscles' signals) over the same model without them (the Python
  force path's) (goal >= 0.95);
* N = 10, 30, 60, 100, 200: spheres of radius 0.05 on free joints in a 3D cloud, centres at least
  3 radii apart, RPY, the isolated drag as implicit joint damping (goal >= 0.5 at N = 10);
* oseen-N, N = 3, 10, 30, 60, 200: the same clouds under Oseen (cg with its certificate of
  definiteness from 20 spheres on, ``plugin.CG_CERTIFIED``);
* rpy-wall-N and oseen-wall-N, N = 3, 10, 30, 60, 200: the same clouds above the wall z = 0 (the
  lowest sphere a radius from it);
* N = 200 chain: spheres of radius 0.05 spaced 0.5 apart on a line, each on three slide joints
  (x, y, z), RPY, the isolated drag as implicit joint damping.

Besides the ratios: the plugin's own share of a step in ms (the plugin's CPU time less bare
``mj_step``'s, per step; goal <= 2 ms at N = 200 for rpy and oseen), that of the factorisation
every step where it was replaced, the cost exponents fitted to the cg clouds of each mobility and
to the factorisation (``share ~ N^p``), and the largest difference of the plugin's force from the
exact one (the same state, ``solver="cholesky"``) over the largest force.

Prints ratios and fitted numbers; ``--json``: the last line is one JSON object.
Run: ``python compare/bench_plugin.py [--quick] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

import mujoco
import numpy as np

from mjswim.engine import builder, plugin
from mjswim.forcing import table_forcing
from mjswim.params import TABLE_EPS, table1
from mjswim.settings import WALL_MOBILITIES
from mjswim.swimmers import from_params

GOALS = {"3": 0.95, "10": 0.5}
MS_GOALS = {"200": 2.0, "oseen-200": 2.0, "200-chain": 2.0}
CLOUDS = (10, 30, 60, 100, 200)
MOBILITY_CLOUDS = (3, 10, 30, 60, 200)
FAMILIES = ("oseen", "rpy-wall", "oseen-wall")
"""The mobilities benchmarked on clouds besides rpy (rows ``{mobility}-{N}``, N of
MOBILITY_CLOUDS)."""
RADIUS = 0.05


def collinear_swimmer(with_plugin: bool) -> mujoco.MjModel:
    """The paper's two-muscle swimmer (Table 1 at eps = 0.7) as the one builder makes it (line
    layout: slide joints, muscle nodes, tendons, implicitfast), with its engine plugins (hydro
    and the muscles' signals), or the same model without them (the Python force path's: the
    muscles' actuators plain motors with no control)."""
    spec = from_params(table1(), table_forcing("two-muscle"))
    return builder.build(spec, TABLE_EPS, force_path="plugin" if with_plugin else "python").model


def _spheres(x: np.ndarray, joint: str, solver: str | None, mobility: str = "rpy") -> mujoco.MjModel:
    """Spheres of radius RADIUS at ``x`` on free joints (``joint="free"``) or three slide joints
    each (``"slide"``), the isolated drag as implicit joint damping; with an ``mjswim.hydro``
    instance of ``mobility`` and ``solver``, or none (None)."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.gravity = [0, 0, 0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    b0 = 6 * math.pi * RADIUS
    for i, p in enumerate(x):
        body = spec.worldbody.add_body(name=f"s{i}", pos=list(map(float, p)))
        if joint == "free":
            body.add_freejoint(name=f"s{i}").damping = [b0, 0, 0]
        else:
            for c, axis in zip("xyz", np.eye(3)):
                body.add_joint(name=f"s{i}{c}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                               axis=list(axis), damping=[b0, 0, 0])
        body.add_geom(size=[RADIUS, 0, 0], mass=0.05)
    if solver is not None:
        plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
            [f"s{i}" for i in range(len(x))], RADIUS, mobility, damping=b0, solver=solver))
    return plugin.compile_spec(spec)


def cloud_centres(n: int, seed: int = 1) -> np.ndarray:
    """n centres at least 3 radii apart, uniform in a cube of side 0.3 n^(1/3)."""
    rng = np.random.default_rng(seed)
    side = 0.3 * n ** (1 / 3)
    x: list[np.ndarray] = []
    while len(x) < n:
        p = rng.uniform(0, side, 3)
        if all(np.linalg.norm(p - q) > 3 * RADIUS for q in x):
            x.append(p)
    return np.array(x)


def cloud(n: int, with_plugin: bool, seed: int = 1, solver: str = "auto",
          mobility: str = "rpy") -> mujoco.MjModel:
    """n spheres of radius 0.05 on free joints, centres at least 3 radii apart in a cube; above
    the wall for a wall mobility, the lowest sphere a radius from it."""
    x = cloud_centres(n, seed)
    if mobility in WALL_MOBILITIES:
        x[:, 2] += 2 * RADIUS - x[:, 2].min()
    return _spheres(x, "free", solver if with_plugin else None, mobility)


def chain(n: int, with_plugin: bool, solver: str = "auto") -> mujoco.MjModel:
    """n spheres of radius 0.05 spaced 0.5 apart along x, each on three slide joints."""
    x = np.zeros((n, 3))
    x[:, 0] = 0.5 * np.arange(n)
    return _spheres(x, "slide", solver if with_plugin else None)


def parse(name: str) -> tuple[int, str, str]:
    """``(N, mobility, kind)`` of a row name: "3" (the paper's swimmer), "N" (an rpy cloud),
    "{mobility}-N" (a cloud), "N-chain"."""
    if name == "3":
        return 3, "oseen", "swimmer"
    if name.endswith("-chain"):
        return int(name.split("-")[0]), "rpy", "chain"
    mobility, _, n = name.rpartition("-")
    return int(n), mobility or "rpy", "cloud"


def start(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    mujoco.mj_resetData(model, data)
    data.qvel[:] = 1e-3 * np.cos(np.arange(model.nv))


def _models(name: str) -> list[mujoco.MjModel]:
    """bare, plugin (auto) and, where auto does not factorise, plugin with solver="cholesky"."""
    n, mobility, kind = parse(name)
    if kind == "swimmer":
        return [collinear_swimmer(False), collinear_swimmer(True)]
    make = (lambda w, s="auto": chain(n, w, s)) if kind == "chain" else (
        lambda w, s="auto": cloud(n, w, solver=s, mobility=mobility))
    models = [make(False), make(True)]
    hid = mujoco.mj_name2id(models[1], mujoco.mjtObj.mjOBJ_PLUGIN, "hydro")
    if models[1].plugin_statenum[hid] > plugin.NSTATE[plugin.HYDRO]:  # auto solves by cg
        models.append(make(True, "cholesky"))
    return models


def _force_difference(models, datas) -> float:
    """max |f - f_exact| / max |f_exact| at the plugin run's final state: its qfrc_passive
    against that of the same state under solver="cholesky"."""
    m, d = models[1], datas[1]
    me, de = models[2], datas[2]
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_PHYSICS))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_PHYSICS)
    mujoco.mj_setState(me, de, state, mujoco.mjtState.mjSTATE_PHYSICS)
    mujoco.mj_forward(m, d)
    mujoco.mj_forward(me, de)
    return float(np.abs(d.qfrc_passive - de.qfrc_passive).max()
                 / np.abs(de.qfrc_passive).max())


def _steps(model: mujoco.MjModel, data: mujoco.MjData, seconds: float) -> int:
    """Steps that take about ``seconds`` of this thread's time (after the untimed first)."""
    start(model, data)
    mujoco.mj_step(model, data)
    t0 = time.thread_time()
    mujoco.mj_step(model, data, nstep=3)
    return int(min(20000, max(5, seconds * 3 / max(time.thread_time() - t0, 1e-9))))


def measure(name: str, seconds: float, repeats: int) -> dict:
    models = _models(name)
    datas = [plugin.make_data(m) for m in models]
    nsteps = [_steps(m, d, seconds) for m, d in zip(models, datas)]
    seconds_per_step: list[list[float]] = [[] for _ in models]
    iterations = []
    for _ in range(repeats):
        for k, (m, d) in enumerate(zip(models, datas)):
            start(m, d)
            mujoco.mj_step(m, d)  # the first step of a cg run factorises: not timed
            t0 = time.thread_time()
            mujoco.mj_step(m, d, nstep=nsteps[k])
            seconds_per_step[k].append((time.thread_time() - t0) / nsteps[k])
            err = plugin.first_error(m, d)
            if err is not None:  # an instance that stopped adding its force would flatter it
                raise SystemExit(f"N={name}: the plugin recorded an error: {err.message}")
        if len(models) == 3:
            iterations.append(plugin.solver_state(models[1], datas[1], 0)["iterations"])
    seconds = seconds_per_step
    bare, hydro = (statistics.median(s) for s in seconds[:2])
    n, mobility, kind = parse(name)
    row = {"name": name, "n": n, "mobility": mobility, "kind": kind,
           "nv": int(models[1].nv), "solver": "cg" if len(models) == 3 else "cholesky",
           "ratio": bare / hydro, "ms": 1e3 * (hydro - bare), "goal": GOALS.get(name),
           "ms_goal": MS_GOALS.get(name),
           "spread_bare": (max(seconds[0]) - min(seconds[0])) / bare,
           "spread_plugin": (max(seconds[1]) - min(seconds[1])) / hydro}
    if len(models) == 3:
        exact = statistics.median(seconds[2])
        row.update(exact_ratio=bare / exact, exact_ms=1e3 * (exact - bare),
                   iterations=float(np.mean(iterations)),
                   force_difference=_force_difference(models, datas))
    return row


def fitted_exponent(rows: list[dict], key: str, mobility: str = "rpy") -> float:
    """p of ``share ~ N^p``: least squares of log share against log N over the cg clouds of
    ``mobility``."""
    pts = [(r["n"], r[key]) for r in rows if r["solver"] == "cg" and r["kind"] == "cloud"
           and r["mobility"] == mobility and r[key] > 0]
    return float(np.polyfit(np.log([n for n, _ in pts]), np.log([v for _, v in pts]), 1)[0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats (a smoke test)")
    ap.add_argument("--json", action="store_true", help="last line: one JSON object")
    args = ap.parse_args(argv)
    plugin.load()
    repeats = 3 if args.quick else 11
    names = ["3", *map(str, CLOUDS), "200-chain",
             *(f"{m}-{n}" for m in FAMILIES for n in MOBILITY_CLOUDS)]
    rows = [measure(name, 0.01 if args.quick else 0.2, repeats) for name in names]
    exponent = fitted_exponent(rows, "ms")
    exact_exponent = fitted_exponent(rows, "exact_ms")
    exponents = {m: fitted_exponent(rows, "ms", m) for m in ("rpy", *FAMILIES)}
    print(f"mjswim.hydro plugin: mj_step rate with the force over bare mj_step, and the plugin's "
          f"share of a step (CPU time), median of {repeats} interleaved runs "
          f"(MuJoCo {mujoco.__version__})")
    for r in rows:
        goal = "" if r["goal"] is None else (f"  goal >= {r['goal']}: "
                                             f"{'met' if r['ratio'] >= r['goal'] else 'MISSED'}")
        ms_goal = "" if r["ms_goal"] is None else (
            f"  goal <= {r['ms_goal']} ms: {'met' if r['ms'] <= r['ms_goal'] else 'MISSED'}")
        print(f"  N = {r['name']:>14} (nv = {r['nv']:4d}, {r['solver']:8}): ratio {r['ratio']:.3f}, "
              f"{r['ms']:.3f} ms{goal}{ms_goal}  (spread of the runs: {r['spread_bare']:.0%} "
              f"bare, {r['spread_plugin']:.0%} plugin)")
        if r["solver"] == "cg":
            print(f"  {'':18}factorising every step: ratio {r['exact_ratio']:.4f}, "
                  f"{r['exact_ms']:.3f} ms ({r['exact_ms'] / r['ms']:.1f}x cg's); "
                  f"{r['iterations']:.1f} iterations a step; force within "
                  f"{r['force_difference']:.1e} of the exact one")
    print(f"  cost exponent (share ~ N^p over the cg clouds): p = {exponent:.2f} with cg, "
          f"{exact_exponent:.2f} factorising every step (rpy); with cg "
          + ", ".join(f"{m} {p:.2f}" for m, p in exponents.items() if m != "rpy"))
    if args.json:
        print(json.dumps({"mujoco": mujoco.__version__, "repeats": repeats, "quick": args.quick,
                          "ratios": {r["name"]: r["ratio"] for r in rows},
                          "ms_per_step": {r["name"]: r["ms"] for r in rows},
                          "exact_ratios": {r["name"]: r["exact_ratio"] for r in rows
                                           if r["solver"] == "cg"},
                          "exact_ms_per_step": {r["name"]: r["exact_ms"] for r in rows
                                                if r["solver"] == "cg"},
                          "max_force_difference": max(r["force_difference"] for r in rows
                                                      if r["solver"] == "cg"),
                          "exponent": exponent, "exact_exponent": exact_exponent,
                          "exponents": exponents,
                          "goals": dict(GOALS), "ms_goals": dict(MS_GOALS),
                          "met": {**{n: next(r for r in rows if r["name"] == n)["ratio"] >= g
                                     for n, g in GOALS.items()},
                                  **{f"{n} ms": next(r for r in rows if r["name"] == n)["ms"] <= g
                                     for n, g in MS_GOALS.items()}},
                          "rows": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of the mjswim.hydro engine plugin: steps per second with it over bare ``mj_step``.

For each swimmer, the same model is compiled twice, with and without the ``mjswim.hydro``
instance, and stepped with ``mujoco.mj_step(model, data, nstep)`` (MuJoCo's own loop, no
Python per step), the two interleaved in one run; the ratio is of the median rates.  Rates are
steps per second of this thread's CPU time, so that time the machine gives to other processes
does not count (on a shared machine wall time swings by a factor of two between runs).

* N = 3: the paper's collinear two-muscle swimmer as shipped (``mjcf/two_muscle.xml``: slide
  joints, muscle nodes, tendons, implicitfast), Oseen, the node lengths checked, with its plugins
  (hydro and the two muscles' signals) over the same file stripped of them (goal >= 0.95);
* N = 10, 30: spheres on free joints in a 3D cloud, RPY, the isolated drag as implicit joint
  damping (goal >= 0.5 at N = 10; none at N = 30, where the dense (3N)^3 / 6 Cholesky rules).

Prints ratios, never bare absolute times; ``--json``: the last line is one JSON object.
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

from mjswim.engine import plugin
from mjswim.engine.multibody import load_spec

GOALS = {3: 0.95, 10: 0.5}


def collinear_swimmer(with_plugin: bool) -> mujoco.MjModel:
    """The paper's two-muscle swimmer as shipped (``mjcf/two_muscle.xml``, Table 1 at eps = 0.7),
    with its engine plugins (hydro and the muscles' signals), or stripped of them (the muscles'
    actuators then plain motors with no control)."""
    spec = load_spec("two-muscle", plugins=with_plugin)
    return plugin.compile_spec(spec) if with_plugin else spec.compile()


def cloud(n: int, with_plugin: bool, seed: int = 1) -> mujoco.MjModel:
    """n spheres of radius 0.05 on free joints, centres at least 3 radii apart in a cube."""
    rng = np.random.default_rng(seed)
    a, side = 0.05, 0.3 * n ** (1 / 3)
    x: list[np.ndarray] = []
    while len(x) < n:
        p = rng.uniform(0, side, 3)
        if all(np.linalg.norm(p - q) > 3 * a for q in x):
            x.append(p)
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.gravity = [0, 0, 0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    b0 = 6 * math.pi * a
    for i, p in enumerate(x):
        body = spec.worldbody.add_body(name=f"s{i}", pos=list(map(float, p)))
        body.add_freejoint(name=f"s{i}").damping = [b0, 0, 0]
        body.add_geom(size=[a, 0, 0], mass=0.05)
    if with_plugin:
        plugin.add_instance(spec, plugin.HYDRO, "hydro", plugin.hydro_config(
            [f"s{i}" for i in range(n)], a, "rpy", damping=b0))
    return plugin.compile_spec(spec)


def start(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    mujoco.mj_resetData(model, data)
    data.qvel[:] = 1e-3 * np.cos(np.arange(model.nv))


def ratio(n: int, nstep: int, repeats: int) -> dict:
    models = [collinear_swimmer(w) if n == 3 else cloud(n, w) for w in (False, True)]
    datas = [plugin.make_data(m) for m in models]
    rates: list[list[float]] = [[], []]
    for _ in range(repeats):
        for k in (0, 1):
            start(models[k], datas[k])
            t0 = time.thread_time()
            mujoco.mj_step(models[k], datas[k], nstep=nstep)
            rates[k].append(nstep / (time.thread_time() - t0))
            err = plugin.first_error(models[k], datas[k])
            if err is not None:  # an instance that stopped adding its force would flatter it
                raise SystemExit(f"N={n}: the plugin recorded an error: {err.message}")
    bare, hydro = statistics.median(rates[0]), statistics.median(rates[1])
    return {"n": n, "nv": int(models[1].nv), "ratio": hydro / bare, "goal": GOALS.get(n),
            "spread_bare": (max(rates[0]) - min(rates[0])) / bare,
            "spread_plugin": (max(rates[1]) - min(rates[1])) / hydro}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats (a smoke test)")
    ap.add_argument("--json", action="store_true", help="last line: one JSON object")
    args = ap.parse_args(argv)
    plugin.load()
    repeats = 5 if args.quick else 21
    rows = [ratio(n, (200 if args.quick else 4000) // (1 if n < 30 else 10), repeats)
            for n in (3, 10, 30)]
    print(f"mjswim.hydro plugin: mj_step rate with the force over bare mj_step, median of "
          f"{repeats} interleaved runs (MuJoCo {mujoco.__version__})")
    for r in rows:
        goal = "" if r["goal"] is None else (f"  goal >= {r['goal']}: "
                                             f"{'met' if r['ratio'] >= r['goal'] else 'MISSED'}")
        print(f"  N = {r['n']:2d} (nv = {r['nv']:3d}): {r['ratio']:.3f}{goal}  "
              f"(spread of the runs: {r['spread_bare']:.0%} bare, {r['spread_plugin']:.0%} plugin)")
    if args.json:
        print(json.dumps({"mujoco": mujoco.__version__, "repeats": repeats, "quick": args.quick,
                          "ratios": {str(r["n"]): r["ratio"] for r in rows},
                          "goals": {str(n): g for n, g in GOALS.items()},
                          "met": {str(r["n"]): r["ratio"] >= r["goal"] for r in rows if r["goal"]},
                          "rows": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

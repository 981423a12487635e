"""The states of a straight three-sphere swimmer above a wall: a state diagram over the initial
height and tilt, each point classified from its own trajectory by `mjswim sweep --route
trajectory`, and example trajectories of each state.

The swimmer: the Najafi-Golestanian swimmer (spheres of radius 0.05, arms of rest 0.5, arm 1 a
quarter period ahead) with a stroke amplitude of 0.3 on both arms (the shipped file's 0.05
moves 0.001 body lengths a period: the wall's effect on it would need thousands of periods; at
0.3 it moves 0.047), under rpy-wall, kept straight by a bend at its middle sphere of stiffness
BEND = 0.1 (mu omega l^3 per radian; its largest bend over the example runs is reported: 0.3
degree on the escaping and undetermined examples of the full run, 3.2 degrees on the trapped one
as its leading sphere meets the wall; a stiffer bend makes the field stiff and LSODA slower
for no visible change of the path).  A point is the file moved rigidly: its centroid at
`height` above the wall, its axis at `tilt` (radians, > 0 rising towards the leading sphere 2: it swims towards
+x, arm 1 leading).  A point whose lowest sphere would be in the wall fails (an empty cell).

MuJoCo points: one point per state found is run again on the MuJoCo route
(mjswim.engine.trajectory.mujoco_trajectory, three Stokes numbers extrapolated to St -> 0) and
classified by the same rules from its own per-period heights, tilts and gaps
(classify_heights); beside it the overdamped route over the same periods.  A trapped point
reached the wall on the overdamped route, which the MuJoCo route does not run into (it refuses a
run past the overdamped contact): both routes are then classified over the whole periods before
the contact (the trapped point with the most of them is taken), where the swimmer is still
falling.  On the diagram a MuJoCo point is a circle filled with the MuJoCo route's state's colour.

Writes wall_states.csv (the sweep), wall_states.png and wall_states.json (counts per state,
the grid, the examples, the MuJoCo points, the wall time) into --out.

    python compare/wall_states.py [--quick]
"""

import subprocess
import sys
import time

import numpy as np

from _common import save_figure
from _wall import ng, setup, write_json
from mjswim.errors import HydroError, ParameterError
from mjswim.models.trajectory import STATES, classify_heights, classify_wall_state, trajectory
from mjswim.studies.sweep import read_sweep

#: The bend's stiffness at the middle sphere (mu omega l^3 per radian).
BEND = 0.1
#: The stroke amplitude of both arms (rest 0.5).
AMPLITUDE = 0.3
#: The integrator's tolerance for the states: heights to 1e-5 of themselves (rtol 1e-4 and 1e-6
#: runs of this swimmer agree to 1e-5 over 5 periods), below the rules' SETTLED = 1e-4.
RTOL = 1e-5
#: The sweep's worker processes (recorded beside its cost).
WORKERS = 2
FULL = {"heights": (0.15, 1.05, 20), "tilts": (-0.6, 0.6, 20), "periods": 12}
QUICK = {"heights": (0.3, 0.9, 3), "tilts": (-0.4, 0.4, 3), "periods": 6}


def swimmer():
    return ng(AMPLITUDE, "rpy-wall", BEND)


def run_sweep(path_file, csv, grid, workers=WORKERS):
    """The state diagram through the command line; (wall seconds, CPU seconds of the sweep's
    processes, points computed by this call, the sweep file)."""
    import resource

    before = len(read_sweep(csv).rows) if csv.exists() else 0
    h, t = grid["heights"], grid["tilts"]
    cmd = [sys.executable, "-m", "mjswim.cli", "sweep", "--swimmer", str(path_file),
           "--route", "trajectory", "--param", f"height={h[0]}:{h[1]}:{h[2]}",
           "--param", f"tilt={t[0]}:{t[1]}:{t[2]}", "--periods", str(grid["periods"]),
           "--rtol", str(RTOL), "--workers", str(workers), "--out", str(csv), "--quiet"]
    t0 = time.monotonic()
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True)
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    sf = read_sweep(csv)
    return time.monotonic() - t0, cpu, len(sf.rows) - before, sf


def bend_angle(positions) -> float:
    """The largest bend (radians from straight) at the middle sphere over a run's samples."""
    u = positions[:, 0] - positions[:, 1]
    w = positions[:, 2] - positions[:, 1]
    c = np.einsum("ij,ij->i", u, w) / np.linalg.norm(u, axis=1) / np.linalg.norm(w, axis=1)
    return float(np.max(np.pi - np.arccos(np.clip(c, -1.0, 1.0))))


def representatives(sf, longest_trapped: bool = False):
    """``(state, row)``: one point per state found, the one nearest the grid's middle (height
    at the median, tilt 0); ``longest_trapped``: of the trapped points, the one whose run lasts
    longest before its contact (then nearest the middle)."""
    rows = [r for r in sf.rows if r["state"] in STATES]
    h_mid = np.median([float(r["height"]) for r in rows])

    def near(r):
        return abs(float(r["height"]) - h_mid) + abs(float(r["tilt"]))

    for state in STATES:
        mine = [r for r in rows if r["state"] == state]
        if mine:
            longest = longest_trapped and state == "trapped"
            yield state, min(mine, key=lambda r: (-float(r["periods_run"]), near(r)) if longest else near(r))


def examples(sf, periods):
    """One point per state found (:func:`representatives`), run again with samples."""
    out = []
    for state, r in representatives(sf):
        h, tilt = float(r["height"]), float(r["tilt"])
        run = trajectory(swimmer().placed(h, tilt), None, periods, rtol=RTOL, samples_per_period=8)
        again = classify_wall_state(run)
        out.append({"state": state, "height": h, "tilt": tilt, "run": run,
                    "state_again": again.state, "reason": again.reason,
                    "max_bend": bend_angle(run.positions)})
    return out


def mujoco_points(sf, periods, route):
    """One point per state found, on both routes over the same periods (module docstring):
    dicts of the point, the periods, each route's state and reason, the largest difference of
    the per-period heights and the MuJoCo route's error estimate."""
    out = []
    # a trapped point runs only the periods before its contact: take the longest such run
    for state, r in representatives(sf, longest_trapped=True):
        n = periods if r["contact_time"] in ("", None) or not np.isfinite(float(r["contact_time"])) \
            else int(float(r["periods_run"]))
        h, tilt = float(r["height"]), float(r["tilt"])
        point = {"state": state, "height": h, "tilt": tilt, "periods": n}
        if n < 2:
            out.append({**point, "mujoco_state": None,
                        "note": f"the overdamped run reached the wall after {n} whole periods: "
                                "too few to classify"})
            continue
        spec = swimmer().placed(h, tilt)
        ode = trajectory(spec, None, n, rtol=RTOL, samples_per_period=1)
        try:
            mj = route(spec, None, n)
        except (ParameterError, HydroError) as err:   # e.g. its own sizing run meets the wall
            out.append({**point, "mujoco_state": None, "note": f"no MuJoCo run: {err}"})
            continue
        radius = float(spec.radii.max())
        mstate = classify_heights(mj.heights[0], mj.tilts[0], mj.gaps[0], radius)
        ostate = classify_wall_state(ode)
        out.append({**point, "ode_state": ostate.state, "ode_reason": ostate.reason,
                    "mujoco_state": mstate.state, "mujoco_reason": mstate.reason,
                    "height_difference": float(np.max(np.abs(mj.heights[0] - ode.heights[0]))),
                    "mujoco_height_error": mj.height_error, "mujoco_steps": mj.steps})
    return out


def figure(sf, cases, png, mj_points=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from mjswim.cli.sweep import STATE_COLOURS

    hs = np.array(sorted({float(r["height"]) for r in sf.rows}))
    ts = np.array(sorted({float(r["tilt"]) for r in sf.rows}))
    Z = np.full((len(hs), len(ts)), np.nan)
    for r in sf.rows:
        if r["state"] in STATES:
            Z[np.searchsorted(hs, float(r["height"])), np.searchsorted(ts, float(r["tilt"]))] = \
                STATES.index(r["state"])
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    def edges(v):
        if len(v) == 1:
            return np.array([v[0] - 0.5, v[0] + 0.5])
        mid = (v[1:] + v[:-1]) / 2
        return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
    mesh = a.pcolormesh(edges(ts), edges(hs), np.ma.masked_invalid(Z),
                        cmap=ListedColormap(STATE_COLOURS),
                        norm=BoundaryNorm(np.arange(len(STATES) + 1) - 0.5, len(STATES)))
    bar = fig.colorbar(mesh, ax=a)
    bar.set_ticks(range(len(STATES)), labels=list(STATES))
    for c in mj_points:
        if c.get("mujoco_state") in STATES:
            a.plot(c["tilt"], c["height"], "o", ms=13, mfc=STATE_COLOURS[STATES.index(c["mujoco_state"])],
                   mec="k", mew=1.2)
    for c in cases:
        a.plot(c["tilt"], c["height"], "k*", ms=8)
    a.set_xlabel("initial tilt (rad)")
    a.set_ylabel("initial height h (body lengths)")
    a.set_title(f"state after {sf.meta['options'].get('periods')} periods (white: in the wall)\n"
                "stars: examples; circles: the MuJoCo route's state\n(on a trapped cell: over the "
                "periods before the contact)", fontsize=8)
    for c in cases:
        run = c["run"]
        gc = run.positions.mean(axis=1)
        colour = STATE_COLOURS[STATES.index(c["state"])]
        b.plot(gc[:, 0], gc[:, 2], color=colour,
               label=f"{c['state']} (h={c['height']:.2f}, tilt={c['tilt']:.2f})")
        b.plot(gc[0, 0], gc[0, 2], "o", color=colour)
    b.axhline(0.05, color="k", lw=0.8, ls=":")
    b.set_xlabel("x (body lengths)")
    b.set_ylabel("centroid height z")
    b.set_title("example trajectories (dotted: a sphere's radius above the wall)", fontsize=9)
    b.legend(fontsize=7)
    save_figure(fig, png)


def full_sweep(path, grid, wall, cpu, computed, points):
    """The cost of the sweep that computed every point: this call's where it did, else the one
    an earlier ``path`` (the same grid and tolerance) recorded, else None (a resumed sweep)."""
    import json

    if computed == points:
        return {"wall_s": wall, "cpu_s": cpu, "points": points, "workers": WORKERS}
    try:
        prev = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if prev.get("grid") != json.loads(json.dumps(grid)) or prev.get("rtol") != RTOL:
        return None
    return prev.get("full_sweep")


def main():
    args, out, progress = setup(__doc__)
    grid = QUICK if args.quick else FULL
    from mjswim.files import atomic_write
    import json
    path_file = out / "wall_states_swimmer.json"
    with atomic_write(path_file, "w") as fh:
        json.dump(swimmer().as_dict(), fh, indent=1)
    csv = out / ("wall_states_quick.csv" if args.quick else "wall_states.csv")
    # An existing file is resumed (the sweep skips its points, whose rows are the same to the
    # bit): the wall and CPU time reported are this call's, for the points it computed, and
    # those of the sweep that computed them all ("full_sweep", where known).
    progress(f"sweep of {grid['heights'][2] * grid['tilts'][2]} points, {grid['periods']} periods")
    wall, cpu, computed, sf = run_sweep(path_file, csv, grid)
    progress(f"sweep: {computed} points computed in {wall:.0f} s ({cpu:.0f} CPU s)")
    name = "wall_states_quick" if args.quick else "wall_states"
    full = full_sweep(out / f"{name}.json", grid, wall, cpu, computed, len(sf.rows))
    counts = {s: sum(r["state"] == s for r in sf.rows) for s in STATES}
    counts["failed"] = sum(r["error"] != "" for r in sf.rows)
    progress(f"counts {counts}")
    cases = examples(sf, grid["periods"])
    from mjswim.engine.trajectory import mujoco_trajectory

    progress("MuJoCo points")
    mj_points = mujoco_points(sf, grid["periods"], mujoco_trajectory)
    for c in mj_points:
        progress(f"  h={c['height']:.3f} tilt={c['tilt']:+.3f} ({c['periods']} periods): ode "
                 f"{c.get('ode_state')}, MuJoCo {c.get('mujoco_state')}")
    figure(sf, cases, out / f"{name}.png", mj_points)
    write_json(out / f"{name}.json", {
        "swimmer": {"amplitude": AMPLITUDE, "bend_stiffness": BEND, "radius": 0.05, "rest": 0.5,
                    "mobility": "rpy-wall"},
        "grid": grid, "rtol": RTOL, "points": len(sf.rows), "counts": counts,
        "sweep_wall_s": wall, "sweep_cpu_s": cpu, "points_computed": computed, "workers": WORKERS,
        "full_sweep": full,
        "examples": [{k: v for k, v in c.items() if k != "run"} for c in cases],
        "mujoco": mj_points,
        "mujoco_agree": all(c["mujoco_state"] == c["ode_state"] for c in mj_points
                            if c.get("mujoco_state")),
        "command": "python compare/wall_states.py" + (" --quick" if args.quick else "")})


if __name__ == "__main__":
    main()

"""The paper's muscle swimmer (Table 1, eps = 0.7) above a wall: which state it ends in.

The shipped `table1` file (two Hill muscle arms, Js = 4, Jp = 3, K = 2, spheres of radius 0.1,
arms of rest 0.5) under rpy-wall, its axis parallel to the wall with its centroid at height h,
started as the file gives it (muscles at zero tension: the first periods hold the transient
onto the stroke), run for PERIODS periods and classified by
`mjswim.models.trajectory.classify_wall_state`.  The file has no bend: as the brief of this
study asks, the file as shipped with a wall mobility and a height, so nothing holds its three
spheres on a line but the flow (in free space symmetry does); the largest bend reached is
reported beside the state.  No published result covers this swimmer above a wall.

Writes table1_wall.png and table1_wall.json into --out.

    python compare/table1_wall.py [--quick]
"""

import numpy as np

from _common import save_figure
from _wall import setup, write_json
from mjswim.models.trajectory import classify_wall_state, trajectory
from mjswim.swimmers import load_swimmer
from wall_states import bend_angle

EPS = 0.7
FULL = {"heights": (0.3, 0.6, 1.0), "periods": 30}
QUICK = {"heights": (0.5,), "periods": 4}
#: Tolerance of the runs: the classification reads height changes of 1e-4 of the height.
RTOL = 1e-7


def run_at(h: float, periods: int, rtol: float = RTOL):
    spec = load_swimmer("table1").with_mobility("rpy-wall").placed(h, 0.0)
    return trajectory(spec, EPS, periods, rtol=rtol, samples_per_period=8)


def figure(runs, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for h, run, state in runs:
        k = np.arange(run.periods + 1)
        a.plot(k, run.heights[0], "o-", ms=3, label=f"h0={h:g}: {state.state}")
        b.plot(k, run.tilts[0], "o-", ms=3, label=f"h0={h:g}")
    a.set_xlabel("period")
    a.set_ylabel("centroid height (body lengths)")
    b.set_xlabel("period")
    b.set_ylabel("tilt (rad)")
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    fig.suptitle(f"Table 1 swimmer, eps = {EPS}, rpy-wall", fontsize=9)
    save_figure(fig, png)


def main():
    args, out, progress = setup(__doc__)
    grid = QUICK if args.quick else FULL
    runs, rows = [], []
    for h in grid["heights"]:
        progress(f"h = {h}, {grid['periods']} periods")
        run = run_at(h, grid["periods"])
        state = classify_wall_state(run)
        runs.append((h, run, state))
        rows.append({"height": h, "state": state.state, "reason": state.reason,
                     "periods_run": run.periods, "contact": run.contact,
                     "heights": run.heights[0], "tilts": run.tilts[0],
                     "drift_x_per_period": run.group_displacements[0, :, 0],
                     "max_bend": bend_angle(run.positions)})
        progress(f"  {state.reason}")
    name = "table1_wall_quick" if args.quick else "table1_wall"
    figure(runs, out / f"{name}.png")
    write_json(out / f"{name}.json", {
        "eps": EPS, "mobility": "rpy-wall", "rtol": RTOL, "periods": grid["periods"],
        "runs": rows,
        "command": "python compare/table1_wall.py" + (" --quick" if args.quick else "")})


if __name__ == "__main__":
    main()

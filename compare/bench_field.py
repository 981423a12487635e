"""Where one evaluation of the bead model's field goes, for a small swimmer above a wall.

The swimmer of compare/wall_states.py (the Najafi-Golestanian swimmer at stroke amplitude 0.3
with a bend, rpy-wall; 3 spheres, 2 arms) at its state on the diagram's middle.  For three
spheres every array is a handful of numbers and the cost of an evaluation is the count of
NumPy operations, each some microseconds of Python and dispatch, not their size: the benchmark
gives each part's share of one evaluation of the field (``bead_jacobian.evaluate`` at one time
point, what LSODA calls), the evaluation over one small array operation (a product of two
(1, 3, 3) arrays: the "operations" an evaluation costs), the integrator's share of a
trajectory's time (LSODA, the wall-contact check and the dense output beside the field) and the
field evaluations a period.  CPU time of this process (``time.process_time``), the least of
repeats; ratios taken in one run, absolute times printed only to size a run.

    python compare/bench_field.py [--json] [--number 2000] [--periods 3]
"""

import argparse
import json
import sys
import time
import timeit

import numpy as np

from wall_states import RTOL, swimmer
from mjswim import hydro
from mjswim.files import json_ready
from mjswim.models import bead_jacobian as bj
from mjswim.models.beads import BeadModel
from mjswim.models.trajectory import trajectory

#: The state the parts are timed at (height, tilt: the diagram's middle).
POINT = (0.6, 0.2)


def cpu(fn, number: int, repeat: int = 5) -> float:
    """Least CPU seconds of one call of ``fn`` over ``repeat`` runs of ``number`` calls."""
    return min(timeit.Timer(fn, timer=time.process_time).repeat(number=number, repeat=repeat)) / number


def measure(number: int = 2000, periods: int = 3) -> dict:
    spec = swimmer().placed(*POINT)
    model = BeadModel(spec, None, None)
    t, Y = np.array([0.3]), model.start()[:, None]
    x = model.lab(model.positions(Y[:, 0]))[None]
    xs = model.positions(Y[:, 0])[None]
    i, j = model.iu
    a = model.radii
    small = np.ones((1, 3, 3))
    parts = {
        "field": lambda: bj.evaluate(model, t, Y),
        "mobility": lambda: bj.mobility(model, x),
        "pair_blocks": lambda: hydro.pair_blocks(x[:, i], x[:, j], a[i], a[j], 1.0, model.mobility),
        "wall_image_blocks": lambda: hydro.wall_image_blocks(x[:, i], x[:, j], a[i], a[j], 1.0,
                                                             model.mobility),
        "self_blocks": lambda: hydro.self_blocks(x, a, 1.0, model.mobility),
        "check_geometry": lambda: bj.check_geometry(model, x),
        "bend_forces": lambda: bj.bend_forces(model, xs),
        "one_array_operation": lambda: small * small,
    }
    seconds = {name: cpu(fn, number) for name, fn in parts.items()}
    trajectory(spec, None, 1, rtol=RTOL, samples_per_period=1)            # warm
    c0 = time.process_time()
    run = trajectory(spec, None, periods, rtol=RTOL, samples_per_period=1)
    traj_s = time.process_time() - c0
    evals = run.solver["rhs_evaluations"]
    field = seconds["field"]
    shares = {name: seconds[name] / field for name in parts if name not in ("field",
                                                                            "one_array_operation")}
    shares["the rest of the field (the arms' algebra, the tensions' solve)"] = (
        1.0 - shares["mobility"] - shares["check_geometry"] - shares["bend_forces"])
    return {
        "swimmer": spec.name, "point": POINT, "spheres": model.N, "arms": model.n_arms,
        "rtol": RTOL, "periods": periods,
        "share_of_one_field_evaluation": shares,
        "field_over_one_array_operation": field / seconds["one_array_operation"],
        "field_evaluations_per_period": evals / periods,
        "integrator_share_of_a_trajectory": 1.0 - evals * field / traj_s,
        "seconds_to_size_a_run": {"field_evaluation": field, "trajectory_per_period": traj_s / periods},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    ap.add_argument("--number", type=int, default=2000, help="calls per timing (default %(default)s)")
    ap.add_argument("--periods", type=int, default=3, help="periods of the trajectory timed "
                    "(default %(default)s)")
    args = ap.parse_args()
    if args.number < 1 or args.periods < 1:
        print("bench_field.py: --number and --periods must be at least 1", file=sys.stderr)
        raise SystemExit(2)
    r = measure(args.number, args.periods)
    print(f"{r['swimmer']} at height {POINT[0]}, tilt {POINT[1]} ({r['spheres']} spheres, "
          f"{r['arms']} arms, rtol {r['rtol']:g}): shares of one field evaluation")
    for name, share in r["share_of_one_field_evaluation"].items():
        print(f"  {name:62s} {share:6.1%}")
    print(f"one field evaluation = {r['field_over_one_array_operation']:.0f} small array operations; "
          f"{r['field_evaluations_per_period']:.0f} evaluations a period; the integrator's share of "
          f"a trajectory {r['integrator_share_of_a_trajectory']:.0%}")
    s = r["seconds_to_size_a_run"]
    print(f"(this machine: {s['field_evaluation'] * 1e3:.2f} ms an evaluation, "
          f"{s['trajectory_per_period']:.3f} s a period)")
    if args.json:
        print(json.dumps(json_ready(r), allow_nan=False))


if __name__ == "__main__":
    main()

"""Two Najafi-Golestanian swimmers side by side: their relative drift per period against their
phase difference (Pooley, Alexander & Yeomans, PRL 99, 228103 (2007)).

One swimmer file with two groups: swimmer A on the x axis, swimmer B the same swimmer moved by
D along y (side by side, both heading +x), its strokes dphi ahead of A's (A's arms' phases
pi/2 - dphi/2 and -dphi/2, B's pi/2 + dphi/2 and dphi/2), each kept straight by a bend of
stiffness 1 at its middle sphere, in free space (oseen, the file's mobility).  Over one period
from the file's configuration: B's centroid displacement less A's, along the swimming
direction (dx, > 0: B pulls ahead) and across (dy, > 0: they move apart).

Symmetry: the mirror y -> D - y swaps the swimmers and maps the file of dphi onto that of
-dphi, so dx is odd in dphi (and zero at dphi = 0) and dy even; the run checks both to the
integration's tolerance.

Both routes: the line is the overdamped bead model (mjswim.models.trajectory, every phase);
the markers the MuJoCo route (mjswim.engine.trajectory.mujoco_trajectory: the same file and
start, three Stokes numbers extrapolated to St -> 0) at MUJOCO_PHASES, with each marker's
difference from the line over the drift itself reported in the JSON.

Writes ng_pair.png and ng_pair.json into --out.

    python compare/ng_pair.py [--quick]
"""

import math

import numpy as np

from _common import save_figure
from _wall import ng, setup, write_json
from mjswim.models.trajectory import trajectory
from mjswim.swimmers import BendSpec, SphereSpec, SwimmerSpec, collinear_positions

#: The distance between the swimmers' axes (body lengths).
D = 1.0
AMPLITUDE = 0.05
RTOL = 1e-10
FULL = np.linspace(-math.pi, math.pi, 13)
QUICK = np.array([-math.pi / 2, 0.0, math.pi / 2])
#: The phases the MuJoCo route runs at (every other one of FULL; QUICK's one away from 0).
MUJOCO_PHASES = FULL[::2]
MUJOCO_QUICK = QUICK[2:]


def _swimmer(phase: float, y: float, first: int, mobility: str):
    """One swimmer's spheres and arms: its strokes advanced by ``phase``, its axis on the line
    y = ``y``, its centroid at x = 0 at t* = 0, its spheres numbered from ``first``."""
    base = ng(AMPLITUDE, mobility, 1.0)
    arms = tuple(type(arm)((arm.spheres[0] + first, arm.spheres[1] + first), arm.rest,
                           arm.amplitude, arm.phase + phase) for arm in base.arms)
    lengths = [float(arm.length(0.0)) for arm in arms]
    spheres = tuple(SphereSpec(0.05, (p[0], y, 0.0)) for p in collinear_positions(lengths))
    return spheres, arms


def pair(dphi: float, distance: float = D, mobility: str = "oseen") -> SwimmerSpec:
    """The two swimmers as one file (spheres 0-2 swimmer A, 3-5 swimmer B), B's strokes
    ``dphi`` ahead of A's: A's advanced by -dphi/2, B's by +dphi/2, so that the mirror that
    swaps them is the file of -dphi exactly (not only up to a shift of time, which would move
    their centroids' offset along x by the stroke's own oscillation)."""
    sa, aa = _swimmer(-dphi / 2, 0.0, 0, mobility)
    sb, ab = _swimmer(dphi / 2, distance, 3, mobility)
    return SwimmerSpec(sa + sb, aa + ab, mobility,
                       f"two Najafi-Golestanian swimmers {distance:g} apart, B {dphi:.4g} ahead",
                       "ng-pair", (BendSpec((0, 1, 2), 1.0), BendSpec((3, 4, 5), 1.0)))


def relative_drift(dphi: float, distance: float = D, rtol: float = RTOL) -> np.ndarray:
    """B's displacement over one period less A's (3,), the overdamped route."""
    run = trajectory(pair(dphi, distance), periods=1, samples_per_period=1, rtol=rtol)
    d = run.group_displacements[:, 0]
    return d[1] - d[0]


def mujoco_drift(route, dphi: float, distance: float = D) -> tuple[np.ndarray, float]:
    """B's displacement over one period less A's (3,) on the MuJoCo route ``route``
    (``mujoco_trajectory``), and the extrapolation's error estimate of the centroids."""
    run = route(pair(dphi, distance), None, 1)
    d = np.diff(run.group_centroids, axis=1)[:, 0]
    return d[1] - d[0], float(run.centroid_error)


def figure(phases, drifts, png, mj_phases=(), mj_drifts=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(phases, drifts[:, 0], "o-", ms=4, label="dx (B ahead of A)")
    ax.plot(phases, drifts[:, 1], "s-", ms=4, label="dy (apart)")
    if len(mj_phases):
        mj = np.asarray(mj_drifts)
        ax.plot(mj_phases, mj[:, 0], "kx", ms=8, mew=1.5, label="MuJoCo route dx")
        ax.plot(mj_phases, mj[:, 1], "k+", ms=9, mew=1.5, label="MuJoCo route dy")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("phase difference dphi (rad; B's strokes advanced)")
    ax.set_ylabel("relative drift per period (body lengths)")
    ax.set_title(f"two NG swimmers side by side, {D:g} apart (oseen)\nlines: overdamped bead "
                 "model; crosses: MuJoCo route", fontsize=9)
    ax.legend(fontsize=7)
    save_figure(fig, png)


def main():
    args, out, progress = setup(__doc__)
    phases = QUICK if args.quick else FULL
    drifts = []
    for p in phases:
        drifts.append(relative_drift(float(p)))
        progress(f"dphi = {p:+.3f}: dx {drifts[-1][0]:+.3e}, dy {drifts[-1][1]:+.3e}")
    drifts = np.array(drifts)
    # the symmetry: dx odd, dy even in dphi (phases symmetric about 0)
    odd = float(np.max(np.abs(drifts[:, 0] + drifts[::-1, 0])))
    even = float(np.max(np.abs(drifts[:, 1] - drifts[::-1, 1])))
    scale = float(np.max(np.abs(drifts[:, :2])))
    from mjswim.engine.trajectory import mujoco_trajectory as route

    mj_phases = MUJOCO_QUICK if args.quick else MUJOCO_PHASES
    mj, mj_err, mj_rel = [], [], []
    for p in mj_phases:
        d, err = mujoco_drift(route, float(p))
        ode = drifts[int(np.argmin(np.abs(phases - p)))]
        mj.append(d)
        mj_err.append(err)
        # the difference from the line relative to the largest drift of the pair (dx is 0 at 0)
        mj_rel.append(float(np.max(np.abs(d[:2] - ode[:2])) / scale))
        progress(f"MuJoCo dphi = {p:+.3f}: dx {d[0]:+.3e}, dy {d[1]:+.3e} (ode {ode[0]:+.3e}, "
                 f"{ode[1]:+.3e})")
    mj = np.array(mj).reshape(-1, 3)
    name = "ng_pair_quick" if args.quick else "ng_pair"
    figure(phases, drifts, out / f"{name}.png", mj_phases, mj)
    write_json(out / f"{name}.json", {
        "distance": D, "amplitude": AMPLITUDE, "mobility": "oseen", "bend_stiffness": 1.0,
        "rtol": RTOL, "phases": phases, "dx": drifts[:, 0], "dy": drifts[:, 1],
        "dz": drifts[:, 2], "dx_odd_residual": odd, "dy_even_residual": even,
        "largest_drift": scale,
        "mujoco": {
            "phases": mj_phases, "dx": mj[:, 0], "dy": mj[:, 1], "dz": mj[:, 2],
            "centroid_error": mj_err, "difference_over_largest_drift": mj_rel,
            "largest_difference_over_largest_drift": max(mj_rel) if mj_rel else None,
            "route": "mujoco_trajectory, default RunSettings (three Stokes numbers, extrapolated)"},
        "command": "python compare/ng_pair.py" + (" --quick" if args.quick else "")})


if __name__ == "__main__":
    main()

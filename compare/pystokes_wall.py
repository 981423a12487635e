"""PyStokes' wall-bounded mobility (optional peer) beside mjswim's ``rpy-wall``.

PyStokes (``pip install pystokes``; R. Singh and R. Adhikari's Cython package, not a dependency
of mjswim) has a translational mobility of equal spheres above a plane no-slip wall,
``pystokes.wallBounded.Rbm(radius, particles, viscosity).mobilityTT(v, r, F)``, which adds
``mu^TT F`` to ``v``.  mjswim's ``rpy-wall`` is Swan & Brady's Rotne-Prager tensor above a wall
(Faxen's operators on Blake's tensor, :func:`mjswim.hydro.wall_image_blocks`).  This script
builds PyStokes' matrix column by column (``F`` = unit vectors) and compares it with
:func:`mjswim.hydro.mobility_3n` on: one sphere at several heights, a pair parallel to the wall,
a pair normal to it, a random cloud.  It prints where and by how much they differ and writes
``out/pystokes_wall.csv``.

Conventions, PyStokes to mjswim:

* positions, forces, velocities: PyStokes takes flat arrays by component,
  ``[x_1..x_N, y_1..y_N, z_1..z_N]``; mjswim (N, 3) arrays, matrix index ``3 i + p``.  So
  ``r = x.T.ravel()`` and PyStokes' index ``p N + i`` is mjswim's ``3 i + p``.
* sign: PyStokes' ``F`` is the body force on a particle, which the particle passes to the fluid
  (no inertia); mjswim's ``f`` is the force a sphere exerts on the fluid.  Same sign, same
  ``v = M f``.
* units: ``viscosity`` is mjswim's ``mu``; both mobilities in 1 / (mu length) (isolated sphere
  ``1 / (6 pi mu a)``).  PyStokes' pi is 3.14159265359: a floor of 7e-14 relative.
* the wall: z = 0 with the fluid in z > 0 in both; PyStokes has one radius for all spheres.

What PyStokes computes (shown below on the cloud to round-off): the free-space Rotne-Prager tensor
plus ``(1 + a^2/3 lap_j)`` applied to Blake's image, the Laplacian on the forcing sphere only,
where Swan & Brady apply ``(1 + a^2/6 lap_i)(1 + a^2/6 lap_j)`` (one Laplacian on each sphere, and
their product, the (a/R)^5 terms).  Its self-mobility is Swan & Brady's.  So the two agree on a
single sphere, differ for pairs by O(a^2 / R^3) in the wall's terms, and PyStokes' matrix is not
symmetric (``M_ji != M_ij^T``; the Laplacians on the two spheres differ above a wall).

    python compare/pystokes_wall.py [--radius 1] [--viscosity 1] [--out compare/out]
"""

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from mjswim import hydro


def pystokes_mobility(x: np.ndarray, a: float, mu: float) -> np.ndarray:
    """PyStokes' wall-bounded translational mobility of spheres at ``x`` (N, 3), in mjswim's
    (3N, 3N) layout (sphere i's velocity in rows 3i..3i+2)."""
    from pystokes.wallBounded import Rbm

    n = len(x)
    rbm = Rbm(radius=a, particles=n, viscosity=mu)
    r = np.ascontiguousarray(x.T.ravel(), dtype=float)
    M = np.zeros((3 * n, 3 * n))
    for k in range(3 * n):
        F, v = np.zeros(3 * n), np.zeros(3 * n)
        F[k] = 1.0
        rbm.mobilityTT(v, r, F)
        M[:, k] = v
    ours = [p * n + i for i in range(n) for p in range(3)]   # PyStokes' index of mjswim's 3i + p
    return M[np.ix_(ours, ours)]


def rel(d, ref) -> float:
    return float(np.max(np.abs(d)) / np.max(np.abs(ref)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--radius", type=float, default=1.0, help="sphere radius a (default: %(default)s)")
    ap.add_argument("--viscosity", type=float, default=1.0, help="mu (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=1, help="random cloud (default: %(default)s)")
    ap.add_argument("--out", default="compare/out", help="output folder (default: %(default)s)")
    args = ap.parse_args()
    try:
        import pystokes  # noqa: F401
    except ImportError as err:
        print(f"PyStokes is not installed ({err}); install it with `pip install pystokes` to run "
              "this comparison. Nothing to compare; exiting.")
        return 1
    a, mu = args.radius, args.viscosity
    rows = []

    def compare(case, x, block=None):
        ours = hydro.mobility_3n(x, a, mu, "rpy-wall")
        theirs = pystokes_mobility(x, a, mu)
        if block is not None:
            i, j = block
            ours, theirs = ours[3 * i:3 * i + 3, 3 * j:3 * j + 3], theirs[3 * i:3 * i + 3, 3 * j:3 * j + 3]
        return ours, theirs

    # units of the printed entries: the isolated sphere's mobility 1 / (6 pi mu a)
    unit = 1.0 / (6.0 * math.pi * mu * a)
    print(f"mjswim rpy-wall against PyStokes wallBounded, a = {a:g}, mu = {mu:g}; "
          "entries in units of 1/(6 pi mu a)\n")

    print("one sphere at height h: self-mobility parallel (xx) and normal (zz) to the wall")
    print(f"  {'h/a':>6} {'xx mjswim':>11} {'zz mjswim':>11} {'max |diff| / |M|':>17}")
    for h in (1.01, 1.1, 1.5, 2.0, 5.0, 10.0, 100.0):
        ours, theirs = compare(f"one sphere h/a={h}", np.array([[0.0, 0.0, h * a]]))
        d = rel(theirs - ours, ours)
        print(f"  {h:6.2f} {ours[0, 0] / unit:11.6f} {ours[2, 2] / unit:11.6f} {d:17.2e}")
        rows += [("one sphere", h, "", c, ours[k, k] / unit, theirs[k, k] / unit, d)
                 for k, c in ((0, "xx"), (2, "zz"))]

    for title, geometry in (("parallel to the wall (x_1 = x_0 + r e_x)", "parallel"),
                            ("normal to the wall (x_1 = x_0 + r e_z)", "normal")):
        print(f"\npair {title}, both spheres' block M_01 (velocity of 0, force on 1)")
        print(f"  {'h0/a':>5} {'r/a':>5}  {'entry':>5} {'mjswim':>10} {'PyStokes':>10} "
              f"{'diff':>10}   {'max |diff| / |M_01|':>19}")
        for h in (1.5, 3.0, 10.0):
            for r in (2.5, 4.0, 10.0):
                step = [r * a, 0, 0] if geometry == "parallel" else [0, 0, r * a]
                x = np.array([[0.0, 0.0, h * a], np.add([0.0, 0.0, h * a], step)])
                ours, theirs = compare(f"pair {geometry}", x, block=(0, 1))
                d = rel(theirs - ours, ours)
                entries = ((0, 0, "xx"), (1, 1, "yy"), (2, 2, "zz"), (0, 2, "xz"), (2, 0, "zx"))
                for n, (p, q, c) in enumerate(entries):
                    if geometry == "normal" and p != q:
                        continue                    # zero in both by symmetry
                    first = (f"{h:5g} {r:5g}", f"{d:19.2e}") if n == 0 else (f"{'':11}", "")
                    print(f"  {first[0]}  {c:>5} {ours[p, q] / unit:10.5f} "
                          f"{theirs[p, q] / unit:10.5f} {(theirs[p, q] - ours[p, q]) / unit:10.2e}"
                          f"   {first[1]}")
                    rows.append((f"pair {geometry}", h, r, c, ours[p, q] / unit, theirs[p, q] / unit, d))

    rng = np.random.default_rng(args.seed)
    x = np.zeros((0, 3))
    while len(x) < 10:              # ten separated spheres above the wall, heights a ... 6a
        p = np.array([*rng.uniform(-5 * a, 5 * a, 2), rng.uniform(a * 1.05, 6 * a)])
        if np.all(np.linalg.norm(x - p, axis=1) > 2 * a * 1.05):
            x = np.vstack([x, p])
    ours, theirs = compare("cloud", x)
    k = np.unravel_index(np.argmax(np.abs(theirs - ours)), ours.shape)
    print(f"\nrandom cloud of 10 spheres (seed {args.seed}), heights {x[:, 2].min() / a:.2f} a to "
          f"{x[:, 2].max() / a:.2f} a, gaps >= 0.1 a")
    print(f"  max |diff| / max |M|          {rel(theirs - ours, ours):9.2e}  at sphere {k[0] // 3} "
          f"component {'xyz'[k[0] % 3]}, force on sphere {k[1] // 3} component {'xyz'[k[1] % 3]} "
          f"(heights {x[k[0] // 3, 2] / a:.2f} a, {x[k[1] // 3, 2] / a:.2f} a)")
    print(f"  max |M - M^T| / max |M|       mjswim {rel(ours - ours.T, ours):9.2e}   "
          f"PyStokes {rel(theirs - theirs.T, theirs):9.2e}")
    lam_ours, lam_theirs = np.linalg.eigvalsh(ours), np.linalg.eigvalsh((theirs + theirs.T) / 2)
    print(f"  smallest eigenvalue / largest mjswim {lam_ours[0] / lam_ours[-1]:9.3f}   "
          f"PyStokes (of its symmetric part) {lam_theirs[0] / lam_theirs[-1]:9.3f}")
    # PyStokes' tensor: free-space RPY + (1 + a^2/3 lap_j) Blake's image; wall_image_blocks with
    # radii (0, sqrt(2) a) is (1 + 0 lap_i)(1 + (2 a^2/6) lap_j) Blake's image
    n = len(x)
    model = np.zeros_like(ours)
    for i in range(n):
        for j in range(n):
            if i == j:
                blk = hydro.self_blocks(x[i:i + 1], a, mu, "rpy-wall")[0]
            else:
                blk = hydro.pair_blocks(x[i], x[j], a, a, mu, "rpy") + hydro.wall_image_blocks(
                    x[i], x[j], 0.0, math.sqrt(2.0) * a, mu, "rpy-wall")
            model[3 * i:3 * i + 3, 3 * j:3 * j + 3] = blk
    print(f"  PyStokes against RPY + (1 + a^2/3 lap_j) Blake: max |diff| / max |M| "
          f"{rel(theirs - model, theirs):9.2e}  (its pi has 12 digits)")
    rows.append(("cloud", "", "", "max", "", "", rel(theirs - ours, ours)))

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "pystokes_wall.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "h_over_a", "r_over_a", "entry", "mjswim", "pystokes", "max_rel_diff"])
        w.writerows(rows)
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

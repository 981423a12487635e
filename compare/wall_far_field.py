"""The wall's far field on a swimmer parallel to it: the change of the mean velocity and of the
mean angular velocity over a period against the height h, with fitted exponents.

The swimmer: the shipped Najafi-Golestanian file (spheres of radius 0.05, arms 0.5 + 0.05
cos(t* + phi_i), arm 1 a quarter period ahead) under rpy-wall (Swan & Brady), its axis parallel
to the wall at height h, with a bend of stiffness 1 at its middle sphere (above a wall its two
arms alone leave it free to bend; a straight chain feels no bend).  Over one period from the
file's configuration: the centroid's displacement less free space's (rpy, the wall mobility's
own free part), along the wall (dv_par) and normal to it (dv_perp), and the rotation about the
axis normal to the swimming plane (the tilt's change; zero in free space by symmetry).
Daddi-Moussa-Ider, Lisicki, Hoell & Lowen, J. Chem. Phys. 148, 134904 (2018) find that the
wall-induced corrections fall as h^-3 (velocity) and h^-4 (angular velocity): the swimmer
is symmetric (equal spheres, equal arms), so its mean force dipole vanishes and its leading far
field is a quadrupole.  The exponents are fitted over the FIT largest heights.

Writes wall_far_field.png and wall_far_field.json into --out.

    python compare/wall_far_field.py [--quick]
"""

import numpy as np

from _common import save_figure
from _wall import fit_slope, ng, setup, write_json
from mjswim.models.trajectory import trajectory

FULL = np.geomspace(1.0, 16.0, 9)
QUICK = np.array([2.0, 4.0, 8.0])
#: The heights the exponents are fitted over: the largest (far field) of the grid.
FIT = 4
#: The integrator's tolerance: the corrections at h = 16 are 1e-7 of the displacement (0.001).
RTOL = 1e-11


def corrections(heights, rtol=RTOL):
    """(dv_par, dv_perp, omega) per period at each height: displacement along the wall and normal
    to it less free space's, and the rotation (radians) about the normal of the swimming plane."""
    free = trajectory(ng(0.05, "rpy", 1.0), periods=1, samples_per_period=1, rtol=rtol)
    d0 = free.displacements[0]
    par, perp, omega = [], [], []
    for h in heights:
        run = trajectory(ng(0.05, "rpy-wall", 1.0).placed(h, 0.0), periods=1,
                         samples_per_period=1, rtol=rtol)
        d = run.displacements[0] - d0
        par.append(d[0])
        perp.append(d[2])
        omega.append(run.tilts[0, 1] - run.tilts[0, 0])
    return np.array(par), np.array(perp), np.array(omega), d0


def exponents(heights, par, perp, omega, fit=FIT):
    k = slice(-min(fit, len(heights)), None)
    return {"dv_par": fit_slope(heights[k], par[k]), "dv_perp": fit_slope(heights[k], perp[k]),
            "dv": fit_slope(heights[k], np.hypot(par[k], perp[k])),
            "omega": fit_slope(heights[k], omega[k])}


def figure(heights, par, perp, omega, slopes, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for y, label, m in ((par, "|dv_par| (along the wall)", "o"), (perp, "|dv_perp| (normal)", "s"),
                        (omega, "|omega| (rad per period)", "^")):
        ax.loglog(heights, np.abs(y), m + "-", ms=4, label=label)
    ref = heights[-1]
    for y, p, style in ((np.abs(par), -3, "k--"), (np.abs(omega), -4, "k:")):
        ax.loglog(heights, y[-1] * (heights / ref) ** p, style, lw=0.8, label=f"h^{p}")
    ax.set_xlabel("height h of the centroid (body lengths)")
    ax.set_ylabel("wall-induced change per period")
    ax.set_title("fitted: " + ", ".join(f"{k} {v:.2f}" for k, v in slopes.items()), fontsize=8)
    ax.legend(fontsize=7)
    save_figure(fig, png)


def main():
    args, out, progress = setup(__doc__)
    heights = QUICK if args.quick else FULL
    progress(f"{len(heights)} heights, one period each")
    par, perp, omega, d0 = corrections(heights)
    slopes = exponents(heights, par, perp, omega)
    progress(f"exponents {slopes}")
    name = "wall_far_field_quick" if args.quick else "wall_far_field"
    figure(heights, par, perp, omega, slopes, out / f"{name}.png")
    write_json(out / f"{name}.json", {
        "heights": heights, "dv_par": par, "dv_perp": perp, "omega": omega,
        "free_displacement": d0, "exponents": slopes, "fitted_over": heights[-FIT:],
        "expected": {"dv": -3, "omega": -4}, "rtol": RTOL, "bend_stiffness": 1.0,
        "command": "python compare/wall_far_field.py" + (" --quick" if args.quick else "")})


if __name__ == "__main__":
    main()

"""The passive-arm swimmer in SoftMobility (optional) and in mjswim, side by side.

SoftMobility (``pip install softmobility``; a JAX package by C. Eloy, not a dependency of
mjswim) builds a bead swimmer from a YAML description and integrates it in time with the
Rotne-Prager-Yamakawa mobility of its spheres (translations and rotations).  The same swimmer
is described to it here: a body frame on the middle sphere (sphere 1), sphere 0 at
x = -(lambda1 + q) with q the one degree of freedom (arm 1's extension), sphere 2 at
x = lambda2 + d2 cos(time + phi2) (the prescribed arm: a time-dependent body position), and the
spring as internal forces +H q on sphere 0 and -H q on sphere 1.  SoftMobility's forces cannot
depend on rates, so the comparison is without dashpot.

Units.  SoftMobility has mu = 1 (flow viscosity 1, isolated-sphere mobility 1/(6 pi a)) and
whatever length and time units its numbers are given in.  Give it mjswim's dimensionless numbers
and the units are mjswim's: length unit the body length l, time unit 1/omega (so the stroke
has angular frequency 1 and period 2 pi), viscosity mu; hence force unit mu omega l^2 and
spring-constant unit mu omega l.  In those units SoftMobility's radius is alpha = a/l, its
spring constant is H = h/(mu omega l), its arm lengths are lambda1, lambda2 and d2, and its
displacement per period (in units of l) is mjswim's delta_x.  For a swimmer of given physical
constants (a, l1, l2, d2, h, mu, omega) multiply lengths by l, times by 1/omega.

mjswim's side is the passive arm's ODE (:func:`mjswim.models.passive_arm.periodic_orbit`) under
``rpy``: translational RPY pair mobility of Zuk et al., which is SoftMobility's far-field
translation block.  With forces along the line of centres the translation-rotation coupling
of the spheres vanishes, so the two models are the same; the difference measures the time
stepping (SoftMobility: explicit RK4 at fixed dt, run for several periods from rest).

    python compare/softmobility_passive_arm.py [--quick] [--H 5 ...] [--periods 6] [--steps 400]
"""

import argparse
import math
import sys
import tempfile
from pathlib import Path

from mjswim.models.passive_arm import PassiveArmParams, periodic_orbit


def softmobility_delta_x(p: PassiveArmParams, periods: int, steps: int) -> float:
    """SoftMobility's centroid displacement over the last of ``periods`` periods from rest."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import numpy as np
    from softmobility import FlowBodyRollout, SoftBody, no_flow

    yaml = f"""
dof_names: [q]
defaults:
  q0: 0.0
  H: {p.H!r}
  a: {p.alpha!r}
  l1: {p.lambda1!r}
  l2: {p.lambda2!r}
  d2: {p.d2!r}
  phi2: {p.phi2!r}
spheres:
  - radius: a
    position: ["-(l1 + q0)", 0, 0]
    force: ["H * q0", 0, 0]
  - radius: a
    position: [0, 0, 0]
    force: ["-H * q0", 0, 0]
  - radius: a
    position: ["l2 + d2 * cos(time + phi2)", 0, 0]
"""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "passive_arm.yaml"
        path.write_text(yaml)
        body = SoftBody(str(path), verbose=False)
    rollout = FlowBodyRollout(soft_body=body, flow=no_flow(), input_map={})
    dt = 2 * math.pi / steps
    positions, orientations, dofs = rollout.rollout(dt=dt, n_steps=periods * steps,
                                                    init_dofs=[0.0])
    positions, orientations, dofs = (np.asarray(a) for a in (positions, orientations, dofs))

    # rollout returns the states after each step: index k is time (k + 1) dt.
    def centroid(k):
        t = (k + 1) * dt
        q = float(dofs[k][0])
        body_x = (-(p.lambda1 + q) + 0.0 + p.lambda2 + p.d2 * math.cos(t + p.phi2)) / 3.0
        assert np.max(np.abs(orientations[k])) < 1e-12     # a collinear swimmer does not turn
        return float(positions[k][0]) + body_x

    end = periods * steps - 1                               # t* = 2 pi periods
    return centroid(end) - centroid(end - steps)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="two stiffnesses, 4 periods")
    ap.add_argument("--H", type=float, nargs="+", default=None,
                    help="spring stiffnesses (default: 0.5, the leading-order optimum 1.59, 5, 20)")
    ap.add_argument("--periods", type=int, default=6, help="periods from rest (the last one is compared)")
    ap.add_argument("--steps", type=int, default=400, help="RK4 steps per period")
    args = ap.parse_args()
    try:
        import softmobility  # noqa: F401
    except ImportError as err:
        print(f"SoftMobility is not installed ({err}); install it with `pip install softmobility` "
              "to run this comparison. Nothing to compare; exiting.")
        return 0
    Hs = args.H or ([1.59, 5.0] if args.quick else [0.5, 1.59, 5.0, 20.0])
    periods = 4 if args.quick else args.periods
    print("passive-arm swimmer, alpha = 0.1, lambda1 = 0.5, d2 = 0.1, phi2 = 0, RPY mobility; "
          "lengths in l, time in 1/omega, mu = 1")
    print(f"{'H':>8} {'mjswim delta_x':>16} {'SoftMobility':>16} {'relative difference':>20}")
    for H in Hs:
        p = PassiveArmParams(H=H)
        ours = periodic_orbit(p, "rpy").delta_x
        try:
            theirs = softmobility_delta_x(p, periods, args.steps)
        except Exception as err:                         # report, do not hide, a failure to run
            print(f"{H:8.4g} {ours:16.8e}   SoftMobility failed: {type(err).__name__}: {err}")
            continue
        print(f"{H:8.4g} {ours:16.8e} {theirs:16.8e} {theirs / ours - 1:20.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

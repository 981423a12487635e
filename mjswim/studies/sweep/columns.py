"""The output columns of a sweep and what each means: one meaning per name, on every route.

A column holds the same quantity wherever it appears; a route or a swimmer that does not have it
leaves the cell empty, and a point that failed has ``nan`` in every column it would have filled.

* The per-period measures (:data:`MEASURES`), named as :class:`mjswim.models.orbit.Orbit` names
  them: ``delta_x`` is the exact mean displacement along x (every route: the leading order of
  the exact mean, the orbit's, MuJoCo's centroid), ``delta_x_paper`` the paper's small-radius
  formula (theory and ode only, where it applies), ``zeta`` and ``eta`` built from ``delta_x``,
  ``zeta_paper`` and ``eta_paper`` from ``delta_x_paper``.
* A swimmer file's motion (:data:`MOTION`): the displacement and rotation per period in its
  frame, whatever its shape.
* Each route's own extras (:data:`EXTRAS`).
* The trajectory route's columns (:data:`TRAJECTORY`, a swimmer file above a wall): the
  ``state`` the run ends in (:func:`mjswim.models.trajectory.classify_wall_state`) and the
  numbers it was read from.  ``state`` and ``error`` are text (:data:`TEXT_COLUMNS`).
"""

from __future__ import annotations

from ...settings import PAPER_FORMULA_MOBILITIES
from .grid import SWIMMER

#: The per-period measures, on every route and swimmer.
MEASURES = ("delta_x", "delta_x_paper", "work", "zeta", "eta", "zeta_paper", "eta_paper")
#: The paper's formula and what is built from it.
PAPER_COLUMNS = ("delta_x_paper", "zeta_paper", "eta_paper")
#: A swimmer file's displacement and rotation per period (before the measures).
MOTION = ("distance", "angle", "displacement_x", "displacement_y", "displacement_z",
          "rotation_x", "rotation_y", "rotation_z")
#: Each route's columns after the measures.
EXTRAS = {
    "theory": ("max_re_eigenvalue",),
    "ode": ("max_floquet", "min_arm", "newton_iterations", "continued"),
    "trajectory": (),
    "mujoco": ("delta_x_raw", "displacement_error", "reference_delta_x", "relative_error",
               "reference_distance", "distance_relative_error", "work_relative_error",
               "loop_error", "tension_error", "steps"),
}
#: The trajectory route's columns (its only ones: a run above a wall has no periodic orbit,
#: so none of the per-period measures).
TRAJECTORY = ("state", "final_height", "height_rate", "final_tilt", "tilt_rate", "final_gap",
              "drift", "periods_run", "contact_time")
#: Columns whose cells are text, not numbers.
TEXT_COLUMNS = ("state", "error")

#: The mujoco route's further columns for a swimmer file (rotations: the paper's swimmers and
#: the passive arm stay on the x axis and do not turn).
ROTATION_EXTRAS = ("rotation_error", "reference_angle", "angle_relative_error")

#: What each column means (``mjswim sweep --help`` and the package docstring quote it).
MEANINGS = {
    "delta_x": "mean displacement per period along x, body lengths: the exact mean of the "
               "mobility (theory: its leading order; ode: the periodic orbit's; mujoco: the "
               "centroid's, extrapolated to St -> 0); empty for a swimmer off the x axis",
    "delta_x_paper": "the paper's small-radius velocity formula (eq. ODEsystem3) per period "
                     "(theory, ode); empty on the mujoco route and where the formula does not "
                     "apply (mobility stokes or above a wall; a file that is not three equal "
                     "spheres on the x axis)",
    "work": "W of the active elements per period (mu omega l^3)",
    "zeta": "W / |delta_x| (W / distance off the x axis): work per body length travelled",
    "eta": "Lighthill's efficiency 9 alpha delta_x^2 / W (3 sum(a_i) distance^2 / W)",
    "zeta_paper": "zeta from delta_x_paper",
    "eta_paper": "eta from delta_x_paper",
    "distance": "|displacement| per period (body lengths)",
    "angle": "|rotation| per period (radians)",
    "displacement_x": "the centroid's displacement per period, in the swimmer's frame (also _y, _z)",
    "rotation_x": "the rotation vector per period, radians (also _y, _z)",
    "max_re_eigenvalue": "theory: largest real part of the linearised model's eigenvalues "
                         "(< 0: rest is stable)",
    "max_floquet": "ode: largest |Floquet multiplier| of the orbit (< 1: stable)",
    "min_arm": "ode: shortest arm length over the orbit (body lengths)",
    "newton_iterations": "ode: Newton iterations of the orbit solver from the point's own start",
    "continued": "ode: 1 where Newton from rest failed and the orbit was reached by "
                 "continuation in eps from rest (the paper's swimmers), else 0",
    "delta_x_raw": "mujoco: delta_x of the run at the requested St and dt (not extrapolated)",
    "displacement_error": "mujoco: the extrapolation's error estimate of the displacement "
                          "(max over its components)",
    "reference_delta_x": "mujoco: delta_x of the overdamped orbit the runs start from (the ode "
                         "route's delta_x)",
    "relative_error": "mujoco: (delta_x - reference_delta_x) / |reference_delta_x|",
    "reference_distance": "mujoco: the overdamped orbit's distance",
    "distance_relative_error": "mujoco: (distance - reference_distance) / reference_distance",
    "work_relative_error": "mujoco: W against the overdamped orbit's",
    "loop_error": "mujoco: largest difference of an arm length from the orbit's over the last "
                  "period (body lengths)",
    "tension_error": "mujoco: largest difference of a spring's or muscle's tension from the "
                     "orbit's over the last period, over its largest |tension| (empty where "
                     "every arm is prescribed)",
    "steps": "mujoco: MuJoCo steps of all runs",
    "rotation_error": "mujoco: the extrapolation's error estimate of the rotation",
    "reference_angle": "mujoco: the overdamped orbit's angle",
    "angle_relative_error": "mujoco: (angle - reference_angle) / reference_angle",
    "state": "trajectory: the state above the wall the run ends in (trapped, escaping, gliding, "
             "undetermined: classify_wall_state's rules over the last periods; nan: the point "
             "failed)",
    "final_height": "trajectory: the swimmer's centroid height above the wall after the last "
                    "whole period (body lengths)",
    "height_rate": "trajectory: the height's change over the last period (body lengths per "
                   "period; > 0 rising)",
    "final_tilt": "trajectory: the angle of the swimmer's axis to the wall after the last period "
                  "(radians, > 0 where it rises from its first sphere to its last)",
    "tilt_rate": "trajectory: the tilt's change over the last period (radians per period)",
    "final_gap": "trajectory: the lowest sphere's gap to the wall (z - a) after the last period",
    "drift": "trajectory: the centroid's distance along the wall over the last period (body "
             "lengths per period)",
    "periods_run": "trajectory: whole periods run (fewer than asked where a sphere reached the "
                   "wall, which ends the run)",
    "contact_time": "trajectory: t* where a sphere reached the wall (empty where none did)",
    "error": "why the point failed (empty where it did not)",
}


def outputs(route: str, variant: str) -> tuple[str, ...]:
    """The output columns of a sweep, in the file's order (``error`` last)."""
    if route == "trajectory":
        return TRAJECTORY + ("error",)
    if variant == SWIMMER:
        extra = EXTRAS[route] + (ROTATION_EXTRAS if route == "mujoco" else ())
        return MOTION + MEASURES + extra + ("error",)
    return MEASURES + EXTRAS[route] + ("error",)


def never_filled(route: str, mobility: str) -> tuple[str, ...]:
    """The columns a sweep's route leaves empty at every point: the paper's formula on the
    mujoco route (MuJoCo measures the centroid) and under a mobility it does not hold for."""
    if route == "trajectory":
        return ()
    if route == "mujoco" or mobility not in PAPER_FORMULA_MOBILITIES:
        return PAPER_COLUMNS
    return ()


def help_text(width: int = 88) -> str:
    """The column meanings as lines for ``mjswim sweep --help``."""
    import textwrap

    lines = []
    for name, meaning in MEANINGS.items():
        lines += textwrap.wrap(f"{name}: {meaning}", width, initial_indent="  ",
                               subsequent_indent="      ")
    return "\n".join(lines)


__all__ = ["MEASURES", "PAPER_COLUMNS", "MOTION", "EXTRAS", "ROTATION_EXTRAS", "MEANINGS",
           "TRAJECTORY", "TEXT_COLUMNS",
           "outputs", "never_filled", "help_text"]

"""One grid point through one route: a row of the sweep's file.

Each point becomes a :class:`mjswim.cases.Case` (:meth:`Sweep.case`) and goes through

* ``theory``: the leading order (:func:`mjswim.models.theory.leading_order` in eps,
  :func:`mjswim.models.passive_arm.leading_order` in d2);
* ``ode``: the case's own overdamped orbit, :meth:`~mjswim.cases.Case.reference_orbit` (what
  ``mjswim ode`` gives), read from the one :class:`~mjswim.models.orbit.Orbit` record;
* ``mujoco``: :func:`mjswim.simulate.simulate` started from that orbit, compared with it by
  :func:`mjswim.agreement.agreement` (what ``mjswim simulate`` gives);
* ``trajectory`` (a swimmer file above a wall): :func:`mjswim.models.trajectory.trajectory` from
  the point's configuration over the periods of
  :class:`~mjswim.models.trajectory.StateSettings`, and the state it ends in
  (:func:`~mjswim.models.trajectory.classify_wall_state`) with the numbers behind it.

A row is a pure function of the sweep and the point: every orbit starts from the case's own
start (rest; on failure, continuation in eps from rest), never from another point's orbit, so
that a row does not depend on how the grid was cut into tasks nor on what ran before it.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import HydroError, MjswimError, OrbitError
from ...metrics import measures
from ...settings import OrbitSettings

#: Steps of the continuation in eps that a paper swimmer's orbit falls back on.
CONTINUATION_STEPS = 7


def _motion(rec) -> dict:
    """The motion per period of an orbit or a MuJoCo result: its distance and angle
    (:class:`~mjswim.models.orbit.PaperNames`), the displacement's and rotation's components."""
    out = {"distance": rec.distance, "angle": rec.angle}
    out.update({f"displacement_{c}": float(v) for c, v in zip("xyz", rec.displacement)})
    out.update({f"rotation_{c}": float(v) for c, v in zip("xyz", rec.rotation)})
    return out


def _measures(radius: float, delta_x, delta_x_paper, distance: float, work: float) -> dict:
    """The per-period measures from the displacements and W, as the Orbit record builds them:
    zeta and eta from ``distance`` (= |delta_x| on the x axis), the paper's from its formula."""
    exact = measures(radius, distance, work)
    out = {"delta_x": delta_x, "delta_x_paper": delta_x_paper, "work": work,
           "zeta": exact["zeta"], "eta": exact["eta"], "zeta_paper": None, "eta_paper": None}
    if delta_x_paper is not None:
        paper = measures(radius, delta_x_paper, work)
        out.update(zeta_paper=paper["zeta"], eta_paper=paper["eta"])
    return out


def theory_row(sweep, case) -> dict:
    """The leading order (:meth:`~mjswim.models.theory.Theory.at_eps`,
    :meth:`~mjswim.models.passive_arm.PassiveArmTheory.at_d2`): ``delta_x`` of the exact mean
    velocity, ``delta_x_paper`` of the paper's formula (None where the mobility is not one it
    holds for), W.  zeta and eta are those of these numbers (:func:`_measures`, as on every
    route), not the leading order's ratios, which stay finite where nothing moves (d2 = 0)."""
    if case.kind == "passive-arm":
        from ...models.passive_arm import leading_order

        th = leading_order(case.passive, case.mobility)
        at, radius = th.at_d2(case.passive.d2), case.passive.alpha
        eig = -th.kappa     # the linearised arm: u1' = -kappa u1 + ...
    else:
        from ...models.theory import leading_order

        th = leading_order(case.params, case.forcing, case.mobility)
        at, radius = th.at_eps(case.eps), case.params.alpha
        eig = float(np.max(th.eigenvalues.real))
    dx = at["delta_x"]
    return {**_measures(radius, dx, at["delta_x_paper"], abs(dx), at["work"]),
            "max_re_eigenvalue": eig}


def orbit(case, settings: OrbitSettings | None = None):
    """(orbit, continued): the case's own orbit (:meth:`~mjswim.cases.Case.reference_orbit`);
    for the paper's swimmers, where Newton fails from rest (near a collision an iterate can
    stray into one although the orbit exists), by continuation in eps from rest
    (:func:`mjswim.models.reduced.continuation`) through eps (1 - 2^-k), k < CONTINUATION_STEPS,
    steps that shrink as the orbit nears the collision, then eps.  Either way from a start
    fixed by the point alone."""
    try:
        return case.reference_orbit(settings), False
    except (HydroError, OrbitError) as err:
        if case.kind != "muscle":
            raise
        first = err
    from ...models.reduced import ReducedModel, continuation

    eps = case.eps
    values = [eps * (1 - 0.5**k) for k in range(1, CONTINUATION_STEPS)] + [eps]
    step = None
    for step in continuation(lambda e: ReducedModel(case.params, case.forcing, e, case.mobility),
                             values, settings):
        if step.error is not None:
            raise first from None
    return step.solution, True


def ode_row(sweep, case) -> dict:
    """The orbit's record: its measures, Floquet multipliers, shortest arm, Newton count."""
    orb, continued = orbit(case, OrbitSettings(**sweep.options))
    m = np.abs(orb.floquet_multipliers)
    return {**_motion(orb),
            "delta_x": orb.delta_x, "delta_x_paper": orb.delta_x_paper, "work": orb.work,
            "zeta": orb.zeta, "eta": orb.eta, "zeta_paper": orb.zeta_paper,
            "eta_paper": orb.eta_paper, "max_floquet": float(m.max()) if m.size else math.nan,
            "min_arm": float(orb.lengths.min()), "newton_iterations": orb.solver.newton_iterations,
            "continued": float(continued)}


def mujoco_row(sweep, case) -> dict:
    """The MuJoCo route started from the case's orbit, and its agreement with that orbit."""
    from ...agreement import agreement
    from ...simulate import simulate

    reference, _ = orbit(case)
    res = simulate(case.spec, case.eps, orbit=reference, **sweep.options)
    ag = agreement(res)
    radius = float(np.sum(case.spec.radii)) / 3.0
    return {**_motion(res),
            **_measures(radius, res.delta_x, None, res.distance, res.work),
            "delta_x_raw": res.delta_x_raw, "displacement_error": res.displacement_error,
            "rotation_error": res.rotation_error, "reference_delta_x": ag.reference_delta_x,
            "relative_error": ag.relative_error, "reference_distance": ag.reference_distance,
            "distance_relative_error": ag.distance_relative_error,
            "reference_angle": ag.reference_angle, "angle_relative_error": ag.angle_relative_error,
            "work_relative_error": ag.work_relative_error, "loop_error": ag.loop_error,
            "tension_error": ag.tension_error, "steps": res.steps}


def trajectory_row(sweep, case) -> dict:
    """The state above the wall of a run from the point's configuration, and what backs it:
    the last per-period height, tilt and gap, their last changes, the drift along the wall over
    the last period, the periods run and the contact time (None where no sphere reached the
    wall; the changes None where the run ended within its first period)."""
    from ...models.trajectory import StateSettings, classify_wall_state, trajectory

    s = StateSettings(**sweep.options)
    run = trajectory(case.spec, case.eps, s.periods, rtol=s.rtol, method=s.method,
                     samples_per_period=1)
    state = classify_wall_state(run)
    h, tilt, gc = run.heights[0], run.tilts[0], run.group_centroids[0]
    whole = run.periods >= 1
    step = gc[-1] - gc[-2] if whole else None
    return {"state": state.state, "final_height": h[-1],
            "height_rate": h[-1] - h[-2] if whole else None, "final_tilt": tilt[-1],
            "tilt_rate": tilt[-1] - tilt[-2] if whole else None, "final_gap": run.gaps[0, -1],
            "drift": math.hypot(step[0], step[1]) if whole else None,
            "periods_run": run.periods, "contact_time": run.contact_time}


ROWS = {"theory": theory_row, "ode": ode_row, "mujoco": mujoco_row, "trajectory": trajectory_row}


def _clean_message(err: BaseException) -> str:
    # One line, no '#' (readers that skip comments would cut the row there).
    text = f"{type(err).__name__}: {err}"
    return " ".join(text.replace("#", "no.").split())


def _number(value) -> float | None:
    return None if value is None else float(value)


def evaluate_point(sweep, point: dict) -> dict:
    """One row (a dict: the point's inputs, every output, ``error``) for ``point``.

    A failure with one of the package's own errors (:class:`~mjswim.errors.MjswimError`: an
    invalid point, spheres that collide, no periodic orbit) gives ``nan`` outputs and the
    reason in ``error``; any other exception propagates (a bug: it stops the sweep with its
    traceback).  A column that does not apply (the sweep's :meth:`never_filled`, or None from
    the route: delta_x off the x axis) is None, an empty cell.
    """
    row = dict(point)
    try:
        values = ROWS[sweep.route](sweep, sweep.case(point))
        error = ""
    except MjswimError as err:  # a failing point must not stop the sweep: record why
        values, error = None, _clean_message(err)
    empty = set(sweep.never_filled())
    for name in sweep.outputs()[:-1]:
        if name in empty:
            row[name] = None
        elif values is None:
            row[name] = math.nan
        elif isinstance(values[name], str):
            row[name] = values[name]          # a text column (state)
        else:
            row[name] = _number(values[name])
    row["error"] = error
    return row


def evaluate_batch(sweep, points: list[dict]) -> list[dict]:
    """:func:`evaluate_point` over a list (one task for a worker), each point on its own."""
    return [evaluate_point(sweep, p) for p in points]


__all__ = ["evaluate_point", "evaluate_batch", "orbit", "theory_row", "ode_row", "mujoco_row",
           "trajectory_row",
           "ROWS", "CONTINUATION_STEPS"]

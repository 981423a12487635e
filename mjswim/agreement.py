"""How a MuJoCo result agrees with an overdamped orbit: the one comparison of the two routes.

:func:`agreement` is what ``mjswim simulate`` reports, what a sweep's mujoco route writes beside
its numbers, and what the cross-check's verdict is made of, for any swimmer: the paper's (against
the reduced model's orbit, an independent route) and any swimmer file (against the general bead
model's).  Relative errors are signed, ``(mujoco - reference) / |reference|``, and undefined
(NaN, ``null`` in JSON) where the reference is 0: there the MuJoCo value itself should vanish.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

#: The largest relative difference (delta_x or distance, loop, tension) at which the MuJoCo
#: route is said to agree with the overdamped one (the cross-check's exit status, its report).
THRESHOLD = 1e-3


def _rel(value, ref) -> float:
    return (value - ref) / abs(ref) if ref != 0 else math.nan


@dataclass(frozen=True)
class Agreement:
    """A MuJoCo result against an overdamped orbit of the same swimmer and mobility.

    ``reference_*``: the orbit's displacement and rotation per period (3 numbers each, the
    swimmer's frame at the start of a period), their norms and W; ``*_relative_error``: of the
    distance, the angle and W; ``*_relative_difference``: ``|mujoco - reference| / |reference|``
    of the vectors; ``delta_x``, ``reference_delta_x``, ``relative_error``: the same along x for
    a swimmer on the x axis (None otherwise).  ``loop_error``: the largest difference of an arm
    length over the last period (body lengths), of the extrapolated samples and (``_raw``) of
    the run at the requested St and dt; ``tension_error``: the largest difference of a
    spring's or muscle's tension over that period in units of their largest |tension| in the
    orbit (None where every arm is prescribed: their tensions are what the stroke takes).
    ``passed``: every defined measure within :data:`THRESHOLD`.
    """

    reference_displacement: list
    reference_rotation: list
    reference_distance: float
    reference_angle: float
    reference_work: float
    distance_relative_error: float
    angle_relative_error: float
    work_relative_error: float
    displacement_relative_difference: float
    rotation_relative_difference: float
    delta_x: float | None
    reference_delta_x: float | None
    relative_error: float | None
    loop_error: float
    loop_error_raw: float
    tension_error: float | None
    tension_error_raw: float | None
    threshold: float = THRESHOLD

    @property
    def passed(self) -> bool:
        main = self.relative_error if self.relative_error is not None else self.distance_relative_error
        measures = [main, self.loop_error, self.tension_error]
        return all(abs(m) < self.threshold for m in measures if m is not None and math.isfinite(m))

    def as_dict(self) -> dict:
        return {**asdict(self), "passed": self.passed}


def agreement(result, reference=None) -> Agreement:
    """How a :class:`mjswim.simulate.Result` agrees with ``reference`` (an
    :class:`mjswim.models.orbit.Orbit`; default: the orbit the result started from)."""
    orbit = result.orbit if reference is None else reference
    d_ref, r_ref = np.asarray(orbit.displacement, float), np.asarray(orbit.rotation, float)
    dist, angle = float(np.linalg.norm(d_ref)), float(np.linalg.norm(r_ref))
    r0 = result.runs[0]
    last = r0.last_period()
    times = r0.t[last]
    L_ref = orbit.lengths_at(times)
    T_ref = orbit.tensions_at(times)
    passive = [k for k, arm in enumerate(result.spec.arms) if arm.kind != "prescribed"]

    def loop(lengths):
        return float(np.max(np.abs(np.asarray(lengths)[last] - L_ref)))

    def tension(tensions):
        if not passive:
            return None
        scale = float(np.max(np.abs(T_ref[:, passive])))
        return float(np.max(np.abs(np.asarray(tensions)[last][:, passive] - T_ref[:, passive]))) / scale

    dx = result.delta_x
    ref_dx = float(d_ref[0]) if dx is not None else None
    return Agreement(
        reference_displacement=d_ref.tolist(), reference_rotation=r_ref.tolist(),
        reference_distance=dist, reference_angle=angle, reference_work=float(orbit.work),
        distance_relative_error=_rel(result.distance, dist),
        angle_relative_error=_rel(result.angle, angle),
        work_relative_error=_rel(result.work, float(orbit.work)),
        displacement_relative_difference=(float(np.linalg.norm(result.displacement - d_ref)) / dist
                                          if dist else math.nan),
        rotation_relative_difference=(float(np.linalg.norm(result.rotation - r_ref)) / angle
                                      if angle else math.nan),
        delta_x=dx, reference_delta_x=ref_dx,
        relative_error=None if dx is None else _rel(dx, ref_dx),
        loop_error=loop(result.lengths), loop_error_raw=loop(r0.lengths),
        tension_error=tension(result.tensions), tension_error_raw=tension(r0.tensions))


__all__ = ["Agreement", "agreement", "THRESHOLD"]

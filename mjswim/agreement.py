"""How a MuJoCo result agrees with the overdamped route: the one comparison of the two routes.

:func:`agreement` is what ``mjswim simulate`` reports, what a sweep's mujoco route writes beside
its numbers, and what the cross-check's verdict is made of, for any swimmer: the paper's (against
the reduced model's orbit, an independent route) and any swimmer file (against the general bead
model's).  Relative errors are signed, ``(mujoco - reference) / |reference|``, and undefined
(NaN, ``null`` in JSON) where the reference is 0: there the MuJoCo value itself should vanish.

:func:`trajectory_agreement` compares two runs over whole periods from the same state (the
overdamped :class:`mjswim.models.trajectory.Trajectory`, the MuJoCo
:class:`mjswim.engine.trajectory.MujocoTrajectory`), period by period.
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
    _, _, L_ref, T_ref = orbit.samples_at(times)       # one evaluation of the orbit for both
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


#: The largest difference per period of a trajectory's centroid, height or tilt, relative to the
#: distance travelled, at which the two routes are said to agree (``mjswim trajectory``).
TRAJECTORY_THRESHOLD = 1e-4


def _path_length(c: np.ndarray) -> float:
    """The length of the polyline of per-period centroids ``c`` (K, 3): the distance travelled."""
    return float(np.sum(np.linalg.norm(np.diff(c, axis=0), axis=-1)))


def _over(diff, scale):
    return np.asarray(diff, float) / scale if scale > 0 else np.full(np.shape(diff), math.nan)


def _largest(a) -> float:
    a = np.asarray(a, float)
    return float(np.max(a)) if a.size and np.isfinite(a).all() else math.nan


@dataclass(frozen=True)
class TrajectoryAgreement:
    """Two runs over ``periods`` periods from the same state, period by period (t* = 2 pi k, k = 0
    .. periods), MuJoCo against the overdamped reference.

    ``group_distances``: each swimmer's distance travelled in the reference (the length of the
    path of its per-period centroids), ``distance`` the largest of those and the file's
    centroid's (two swimmers that swim apart can leave the file's centroid where it was);
    ``centroid`` (periods + 1,): ``|c_mujoco - c_ode|`` of the file's centroid over
    ``distance``; ``group_centroid`` (groups, periods + 1) each swimmer's over its own distance; above a wall (else None)
    ``height`` (groups, periods + 1) the difference of each swimmer's height over its distance,
    ``tilt`` the difference of its tilt in radians and ``tilt_relative`` that times the
    swimmer's half-length (half the largest distance between its centres in the file: how far
    the tilt difference moves its ends) over its distance.  ``worst``: the largest of each;
    ``passed``: the centroids, heights and tilts all within ``threshold``
    (:data:`TRAJECTORY_THRESHOLD`).  Relative numbers are NaN (null in JSON) where nothing
    moved, and a NaN measure is left out of ``passed``, as :class:`Agreement` leaves it."""

    periods: int
    distance: float
    group_distances: list
    centroid: list
    group_centroid: list
    height: list | None
    tilt: list | None
    tilt_relative: list | None
    threshold: float = TRAJECTORY_THRESHOLD

    @property
    def worst(self) -> dict:
        out = {"centroid": max(_largest(self.centroid), _largest(self.group_centroid))}
        for name in ("height", "tilt", "tilt_relative"):
            value = getattr(self, name)
            out[name] = None if value is None else _largest(value)
        return out

    @property
    def passed(self) -> bool:
        w = self.worst
        measures = [w["centroid"], w["height"], w["tilt_relative"]]
        return all(m < self.threshold for m in measures if m is not None and math.isfinite(m))

    def as_dict(self) -> dict:
        from .files import json_ready

        return json_ready({**asdict(self), "worst": self.worst, "passed": self.passed})


def trajectory_agreement(mujoco, reference) -> TrajectoryAgreement:
    """How a :class:`mjswim.engine.trajectory.MujocoTrajectory` agrees period by period with the
    overdamped :class:`mjswim.models.trajectory.Trajectory` of the same swimmer and start, over
    the periods both ran."""
    from .errors import ParameterError

    if mujoco.spec.groups != reference.spec.groups or mujoco.mobility != reference.mobility:
        raise ParameterError("trajectory_agreement: the two runs are of different swimmers or "
                             "mobilities")
    K = min(mujoco.periods, reference.periods) + 1
    gm, gr = mujoco.group_centroids[:, :K], reference.group_centroids[:, :K]
    Dg = [_path_length(g) for g in gr]
    D = max([_path_length(reference.centroids[:K])] + Dg)
    centroid = _over(np.linalg.norm(mujoco.centroids[:K] - reference.centroids[:K], axis=-1), D)
    group = np.array([_over(np.linalg.norm(a - b, axis=-1), d) for a, b, d in zip(gm, gr, Dg)])
    height = tilt = tilt_rel = None
    if reference.heights is not None:
        x = reference.spec.positions
        half = [0.5 * max(float(np.linalg.norm(x[i] - x[j])) for i in g for j in g)
                for g in reference.spec.groups]
        dh = np.abs(mujoco.heights[:, :K] - reference.heights[:, :K])
        height = np.array([_over(h, d) for h, d in zip(dh, Dg)])
        tilt = np.abs(mujoco.tilts[:, :K] - reference.tilts[:, :K])
        tilt_rel = np.array([_over(t * s, d) for t, s, d in zip(tilt, half, Dg)])
    listed = lambda a: None if a is None else np.asarray(a).tolist()
    return TrajectoryAgreement(periods=K - 1, distance=D, group_distances=Dg,
                               centroid=listed(centroid), group_centroid=listed(group),
                               height=listed(height), tilt=listed(tilt),
                               tilt_relative=listed(tilt_rel))


__all__ = ["Agreement", "agreement", "THRESHOLD", "TrajectoryAgreement", "trajectory_agreement",
           "TRAJECTORY_THRESHOLD"]

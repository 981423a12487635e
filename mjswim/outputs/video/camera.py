"""The camera: which way a swimmer is seen, and MuJoCo's free camera pointed that way.

A swimmer is seen along the normal of the best-fit plane of its sphere centres
(:func:`view_direction`), from above (a vertical plane: along +y, then +x); a swimmer on a
line from the side, the perpendicular nearest +y (the paper's side view of a swimmer on the
x axis: +x to the right, z up); above a wall, from at least :data:`WALL_ELEVATION` degrees above, so
that the wall is a floor under it.  :class:`Camera` holds that view as MuJoCo's free-camera
angles and its (forward, up, right) frame.  numpy only: mujoco's camera object is passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def camera_angles(forward: np.ndarray, right: np.ndarray | None = None) -> tuple[float, float]:
    """(azimuth, elevation) in degrees of MuJoCo's free camera looking along ``forward``.

    MuJoCo's free camera has forward ``(cos el cos az, cos el sin az, sin el)`` and up
    ``(-sin el cos az, -sin el sin az, cos el)`` (``mjv_updateCamera``).  Looking straight up or
    down the azimuth only turns the picture: it is chosen so that ``right`` (if given) points
    right in the frame."""
    f = np.asarray(forward, float)
    el = math.asin(float(np.clip(f[2], -1.0, 1.0)))
    if math.cos(el) > 1e-9:
        return math.degrees(math.atan2(f[1], f[0])), math.degrees(el)
    # Vertical (up or down alike): right = forward x up = (sin az, -cos az, 0), solved for az.
    r = np.array([1.0, 0.0, 0.0]) if right is None else np.asarray(right, float)
    return math.degrees(math.atan2(r[0], -r[1])), math.degrees(el)


def camera_frame(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, up, right) unit vectors of MuJoCo's free camera at these angles (degrees)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    f = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    u = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    return f, u, np.cross(f, u)


def view_direction(positions) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(forward, right, line) for a swimmer's camera from its sphere centres (N, 3).

    The normal of the best-fit plane of the centred positions (the least-variance direction,
    by SVD) is the camera's forward, oriented to look down (or, for a vertical plane, along +y,
    then +x, as the paper's side view); ``right``, the principal axis, is to point right in the
    frame, oriented along its largest component (so +x for a swimmer along x).  For positions
    on a line (``line``: its unit direction, the same as ``right``; else None) the forward is
    the perpendicular to the line nearest +y (the paper's side view for a swimmer along x)."""
    x = np.asarray(positions, float)
    X = x - x.mean(axis=0)
    _, s, Vt = np.linalg.svd(X)
    scale = max(float(s[0]), 1e-300)
    rank = int(np.sum(s > 1e-9 * scale))
    e = Vt[0] * (1.0 if Vt[0][np.argmax(np.abs(Vt[0]))] > 0 else -1.0)
    if rank <= 1:
        for guess in (np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0])):
            f = guess - (guess @ e) * e
            if np.linalg.norm(f) > 1e-6:
                break
        return f / np.linalg.norm(f), e, e
    f = Vt[2].copy()
    for k in (2, 1, 0):       # look down; a vertical plane: along +y, then +x
        if abs(f[k]) > 1e-9:
            if (k == 2 and f[k] > 0) or (k != 2 and f[k] < 0):
                f = -f
            break
    return f, e, None


#: Above a wall the camera looks down at least this many degrees below the horizontal.
WALL_ELEVATION = 30.0


@dataclass(frozen=True)
class Camera:
    """The view of a swimmer (:func:`view_direction` of its positions): MuJoCo's free-camera
    ``azimuth`` and ``elevation`` (degrees), its ``forward``, ``up`` and ``right`` unit vectors,
    and for a collinear swimmer its ``line`` (a point of it, its unit direction), else None."""

    azimuth: float
    elevation: float
    forward: np.ndarray
    up: np.ndarray
    right: np.ndarray
    line: tuple[np.ndarray, np.ndarray] | None

    @classmethod
    def for_positions(cls, positions, wall: bool = False) -> "Camera":
        """The view of a swimmer at ``positions`` (N, 3); ``wall``: above the wall z = 0, seen
        from at least :data:`WALL_ELEVATION` degrees above the horizontal, so that the wall shows
        as a floor under it rather than edge-on (and with no space-time trace: ``line`` None,
        the centroid's path is drawn instead)."""
        x = np.asarray(positions, float)
        forward, right, line = view_direction(x)
        if wall:
            line = None
            down = math.sin(math.radians(WALL_ELEVATION))
            if forward[2] > -down:
                h = np.array([forward[0], forward[1], 0.0])
                h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-9 else np.array([0.0, 1.0, 0.0])
                forward = math.sqrt(1.0 - down * down) * h - np.array([0.0, 0.0, down])
        az, el = camera_angles(forward, right)
        f, u, r = camera_frame(az, el)
        if line is not None:
            c0 = x.mean(axis=0)
            line = (c0 - (c0 @ line) * line, line)   # the line's point nearest the origin
        return cls(az, el, f, u, r, line)

    def aim(self, cam, centre: np.ndarray, distance: float, lift: float = 0.0) -> None:
        """Point MuJoCo's free camera ``cam`` (an ``MjvCamera``) at ``centre``, ``distance``
        away; ``lift``: how far up in the frame to look (the space-time trace of a collinear
        swimmer hangs below it: the camera looks between the two)."""
        cam.azimuth, cam.elevation, cam.distance = self.azimuth, self.elevation, distance
        cam.lookat[:] = np.asarray(centre, float) + lift * self.up


__all__ = ["camera_angles", "camera_frame", "view_direction", "Camera", "WALL_ELEVATION"]

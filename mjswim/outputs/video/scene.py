"""What is drawn of a swimmer in the 3D scene, besides its spheres: the decorations added to
MuJoCo's ``MjvScene`` each frame.

* every arm between its sphere centres, by kind, coloured by its tension
  (:func:`~mjswim.outputs.video.draw.tension_colour`): a prescribed arm as a bar, a spring as a
  zigzag, a muscle as its contractile element, a bar from the arm's first sphere to its node
  (at the CE length c, :meth:`mjswim.engine.swimmer.Muscle.length`), then its series spring
  as a zigzag to the other sphere, the node a dark dot;
* a collinear swimmer (seen from the side): a post at the centroid's start, a ruler every
  0.05 body lengths, and the centroid's space-time trace running down from the post in time,
  whose slope is the net motion;
* otherwise: dark dots where the sphere centres started, a marker at the centroid's start and
  the centroid's path, all just in front of the spheres, so that a turn shows.

Sizes are relative to the largest sphere radius.  mujoco is imported inside the methods (after
the GL backend is chosen).
"""

from __future__ import annotations

import math

import numpy as np

from .camera import Camera
from .draw import MARK, TRACE, tension_colour, zigzag

# What mjv_initGeom is given for every decoration (size, position, orientation), made once: the
# trace alone adds hundreds of geoms a frame.
_ZERO3 = np.zeros(3)
_EYE3 = np.eye(3).ravel()


class Scene:
    """The decorations of one swimmer ``sw`` (:class:`mjswim.engine.swimmer.Swimmer`) seen by
    ``camera``: ``start`` (N, 3) the sphere centres at the start, ``total_time`` the run's
    duration (the space-time trace reaches its bottom then), ``tension_scale`` the |tension|
    drawn at full colour, ``line_px`` the width in pixels of a line, ``start_label`` the text
    beside the start marker ("" for none), ``trace_segments`` the most segments drawn of the
    trace (a few a pixel of its height is all the eye can see)."""

    def __init__(self, sw, camera: Camera, start: np.ndarray, total_time: float,
                 tension_scale: float, *, line_px: float = 1.5, start_label: str = "start",
                 trace_segments: int = 1000):
        a = float(np.max(sw.radii))
        self.sw, self.camera, self.size = sw, camera, a
        self.start = np.asarray(start, float).copy()
        self.start_centroid = self.start.mean(axis=0)
        self.total_time = total_time
        self.tension_scale = tension_scale
        self.line_px, self.start_label, self.trace_segments = line_px, start_label, trace_segments
        self.z_top = -(1.6 * a + 0.06)              # the space-time trace: from z_top ...
        self.z_bottom = self.z_top - 0.32            # ... down to z_bottom at the last frame
        self.bar = 0.28 * a          # half-width of a contractile element / prescribed arm
        self.coil = 0.45 * a         # amplitude of a spring's zigzag

    @property
    def lift(self) -> float:
        """How far up the camera looks from the centroid (:meth:`Camera.aim`): between a
        collinear swimmer and its space-time trace, else at the centroid."""
        return 0.5 * self.z_bottom + 0.12 if self.camera.line is not None else 0.0

    def geoms_needed(self) -> int:
        """An upper bound of the decoration geoms of a frame (the renderer's ``max_geom``,
        beside the model's own): independent of the length of the video."""
        arms = len(self.sw.swimmer.arms)
        return 16 * arms + 2 * self.sw.n_spheres + 2 * 41 + 16 + self.trace_segments

    # -- geoms -------------------------------------------------------------------------------
    def _geom(self, scene, gtype, rgba):
        import mujoco

        if scene.ngeom >= scene.maxgeom:
            return None
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, gtype, _ZERO3, _ZERO3, _EYE3, np.asarray(rgba, np.float32))
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        g.castshadow = 0  # a shadow pass per geom costs more than the geom under llvmpipe
        scene.ngeom += 1
        return g

    def _capsule(self, scene, p, q, half_width, rgba):
        import mujoco

        if np.linalg.norm(q - p) < 1e-9:
            return
        g = self._geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, rgba)
        if g is not None:
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, half_width, p, q)

    def _line(self, scene, p, q, rgba, width_px=None):
        """A segment of fixed pixel width: far fewer vertices than a capsule, which matters
        for software rendering (the trace has thousands of segments)."""
        import mujoco

        g = self._geom(scene, mujoco.mjtGeom.mjGEOM_LINE, rgba)
        if g is not None:
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, self.line_px if width_px is None
                                 else width_px, p, q)

    def _polyline(self, scene, pts, rgba, width_px):
        rgba = np.asarray(rgba, np.float32)
        for p, q in zip(pts[:-1], pts[1:]):
            self._line(scene, p, q, rgba, width_px)

    def _dot(self, scene, pos, radius, rgba, label: str = ""):
        import mujoco

        g = self._geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, rgba)
        if g is not None:
            g.size[:] = radius
            g.pos[:] = pos
            if label:
                g.label = label

    def _budget(self, scene) -> int:
        return max(2, min(scene.maxgeom - scene.ngeom - 8, self.trace_segments))

    # -- the swimmer ------------------------------------------------------------------------
    def arms(self, scene, data) -> None:
        """Every arm by kind, coloured by its tension (module docstring)."""
        sw = self.sw
        x = sw.positions(data.qpos)
        tau = sw.tensions_of(data.time, data.qpos, data.qvel, data.act)
        f, up = self.camera.forward, self.camera.up
        muscles = {m.arm: m for m in sw.muscles}
        for k, arm in enumerate(sw.swimmer.arms):
            i, j = arm.spheres
            p, q = x[i], x[j]
            c = tension_colour(tau[k], self.tension_scale)
            e = (q - p) / max(float(np.linalg.norm(q - p)), 1e-300)
            across = np.cross(f, e)                  # the zigzag's teeth, across the line of sight
            n = float(np.linalg.norm(across))
            across = across / n if n > 1e-9 else up  # an arm along the line of sight
            if arm.kind == "prescribed":
                self._capsule(scene, p, q, self.bar, c)
            elif arm.kind == "spring":
                self._polyline(scene, zigzag(p, q, self.coil, 5, across), c, 2.0 * self.line_px)
            else:
                node = p + muscles[k].length(data.qpos, data.act) * e
                self._capsule(scene, p, node, self.bar, c)
                self._polyline(scene, zigzag(node, q, self.coil, 5, across), c, 2.0 * self.line_px)
                self._dot(scene, node, 1.4 * self.bar, MARK)

    def add(self, scene, data, t: np.ndarray, centroids: np.ndarray) -> None:
        """The decorations of the state ``data`` into ``scene`` (an ``MjvScene`` after
        ``update_scene``): the arms, then the start marker and the trace of the centroid
        (``centroids`` (n, 3) at the times ``t`` (n,) sampled so far)."""
        self.arms(scene, data)
        centre = self.sw.centroid(data.qpos)
        if self.camera.line is not None:
            self._space_time(scene, centre, t, centroids)
        else:
            self._path(scene, centre, centroids)

    def _space_time(self, scene, centre, t, centroids) -> None:
        """The start post, the ruler and the centroid's space-time trace along the line
        ``o + s e``: a point ``(s, d, h)`` is ``o + s e + d f + h u`` (``f`` the camera's
        forward, ``u`` its up): ``s`` along the line, ``d`` towards (negative) or away from
        the camera, ``h`` up; time runs down from ``z_top`` to ``z_bottom``."""
        o, e = self.camera.line
        f, u = self.camera.forward, self.camera.up
        a = self.size
        s_start, s_now = float(self.start_centroid @ e), float(centre @ e)

        def at(s, d, h):
            return o + s * e + d * f + h * u

        d = -1.5 * a  # in front of the spheres, towards the camera
        # Start marker: a post at the centroid's start, from the axis down to the trace's end.
        self._capsule(scene, at(s_start, d, 0.6 * self.z_top), at(s_start, d, self.z_bottom),
                      0.06 * a, MARK)
        self._dot(scene, at(s_start, d, 0.6 * self.z_top), 0.25 * a, MARK, self.start_label)
        # Ruler every 0.05 body lengths (longer ticks every 0.25), fixed in the world.
        h_r = 0.6 * self.z_top
        for k in range(int(math.floor((s_now - 1.0) / 0.05)), int(math.ceil((s_now + 1.0) / 0.05)) + 1):
            s = k * 0.05
            self._line(scene, at(s, d, h_r), at(s, d, h_r - (0.5 if k % 5 == 0 else 0.25) * a), MARK)
        self._line(scene, at(s_now - 1.0, d, h_r), at(s_now + 1.0, d, h_r), MARK)
        # Centroid trace: along the line, time running down from the marker, in front of it.
        h_now = self.z_top
        if len(t) >= 2:
            keep = _thin(len(t), self._budget(scene))
            h = self.z_top + (self.z_bottom - self.z_top) * np.asarray(t)[keep] / self.total_time
            s = np.asarray(centroids)[keep] @ e
            pts = o + s[:, None] * e + (d - 0.5 * a) * f + h[:, None] * u
            self._polyline(scene, pts, TRACE, 2.0 * self.line_px)
            h_now = float(h[-1])
        # Current centroid: on the axis and at the tip of the trace.
        self._dot(scene, at(s_now, -1.2 * a, 0.0), 0.2 * a, TRACE)
        self._dot(scene, at(s_now, d, h_now), 0.2 * a, TRACE)

    def _path(self, scene, centre, centroids) -> None:
        """Dots where the sphere centres started, the start of the centroid, its path so far and
        where it is now, just in front of the spheres."""
        a = self.size
        front = -1.5 * a * self.camera.forward       # towards the camera
        for p in self.start:
            self._dot(scene, p + front, 0.3 * a, MARK)
        self._dot(scene, self.start_centroid + front, 0.25 * a, MARK, self.start_label)
        path = np.asarray(centroids)
        if len(path) >= 2:
            self._polyline(scene, path[_thin(len(path), self._budget(scene))] + front, TRACE,
                           2.0 * self.line_px)
        self._dot(scene, centre + front, 0.2 * a, TRACE)


def _thin(n: int, budget: int) -> np.ndarray:
    """Indices of at most ``budget + 1`` of ``n`` samples, evenly spread, first and last kept."""
    if n <= budget + 1:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, budget + 1).astype(int))


__all__ = ["Scene"]

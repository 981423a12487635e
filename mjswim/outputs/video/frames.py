"""The frame loop: one runner hook that records the centroid and renders a frame when one is due.

A swimmer (:class:`mjswim.engine.swimmer.Swimmer`, any layout) is started on its overdamped
orbit or at rest (:func:`mjswim.engine.swimmer.start_state`) and stepped by the one runner
loop (:func:`mjswim.engine.runner.samples`: the same force path and checks as
:func:`mjswim.simulate.run`); :class:`FrameHook` subscribes to it, records the centroid and the
arm lengths at every sample (:class:`Trace`) and renders a frame with ``mujoco.Renderer``
every ``1 / frames_per_period`` of a period, so that a time-lapse of many periods fits in a few
seconds of video.  Each frame shows the spheres, the decorations of :mod:`.scene`, seen by the
camera of :mod:`.camera` following the centroid, the text overlay of :func:`overlay_texts` and,
optionally, the shape-loop panel (:class:`~mjswim.outputs.video.draw.ShapePanel`).

:func:`frames` is a generator: each frame goes to its consumer (an encoder) before the next is
made, and what the hook keeps does not grow with the number of frames beyond the centroid's
samples (a few numbers each), so that a long video costs no more memory than a short one.
"""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from .backend import renderer
from .camera import Camera
from .draw import ShapePanel, draw_texts
from .scene import Scene
from .settings import VideoSettings
from ...errors import ParameterError
from ...settings import PERIOD, WALL_MOBILITIES

#: Samples of the centroid a period, at least: enough for its wiggle to be drawn smoothly.
TRACE_SAMPLES = 64
#: Most lines of per-arm text (sigma, L) in a corner.
_ARM_LINES = 4


class Trace:
    """The centroid and the arm lengths at every sample of a run: ``t`` (n,), ``centroids``
    (n, 3), ``lengths`` (n, arms), filled in place up to ``n``; the sphere centres of the
    ``first`` and ``last`` sample."""

    def __init__(self):
        self.n = 0
        self.first = self.last = None

    def start(self, sw, nsamples: int) -> None:
        self.n = 0
        self._t = np.empty(nsamples)
        self._c = np.empty((nsamples, 3))
        self._L = np.empty((nsamples, len(sw.swimmer.arms)))
        self.first = self.last = None

    def record(self, sw, data) -> None:
        x = sw.positions(data.qpos)
        k = self.n
        self._t[k] = data.time
        self._c[k] = x.mean(axis=0)
        self._L[k] = sw.arm_lengths(x)
        self.n = k + 1
        self.last = x
        if self.first is None:
            self.first = x

    @property
    def t(self) -> np.ndarray:
        return self._t[:self.n]

    @property
    def centroids(self) -> np.ndarray:
        return self._c[:self.n]

    @property
    def lengths(self) -> np.ndarray:
        return self._L[:self.n]


def tension_scale(orbit) -> float:
    """The |tension| drawn at full colour: the largest of the orbit's (0.1 if it has none)."""
    T = np.abs(np.asarray(orbit.tensions))
    return float(T.max()) if T.size and T.max() > 0 else 0.1


def turner(sw):
    """``turned(first, last)``: the angle (radians) of the best rigid motion of ``sw``'s sphere
    centres from ``first`` to ``last`` (N, 3), as the orbit's rotation is measured
    (:meth:`mjswim.models.beads.BeadModel.period_motion`)."""
    from ...models.beads import BeadModel

    spec = sw.swimmer
    model = BeadModel(spec, sw.eps if spec.muscles else None)
    return lambda first, last: float(np.linalg.norm(model.period_motion(first, last)[1]))


def overlay_texts(sw, data, trace: Trace, camera: Camera, settings: VideoSettings, turned=None) -> dict:
    """The text blocks of a frame by corner: t* and the period; each muscle's active tension
    sigma (a swimmer without one: each prescribed arm's length), paper numbering (arm k of
    the file is arm k + 1); the swimmer's name, eps, and the net motion so far ("net x" along
    the line of a collinear swimmer, else |d| and the angle turned, ``turned(first, last)`` in
    radians); a legend of the colours.  None on a frame too small for text."""
    if settings.height < 180:  # even the smallest text would cover the swimmer
        return {}
    t = float(data.time)
    spec = sw.swimmer
    left = [f"t* = {t:.2f}", f"period {t / PERIOD:.2f}"]
    if sw.muscles:
        for m in sw.muscles[:_ARM_LINES]:
            sigma = m.sigma(t)
            left.append(f"sigma{m.arm + 1} = {0.0 if abs(sigma) < 5e-4 else sigma:+.3f}")
    else:
        L = trace.lengths[-1]
        left += [f"L{k + 1} = {L[k]:.3f}" for k in spec.prescribed[:_ARM_LINES]]
    name = spec.name or "swimmer"
    eps = f", eps = {sw.eps:g}" if sw.muscles else ""
    net = trace.centroids[-1] - trace.centroids[0]
    if camera.line is not None:
        e = camera.line[1]
        axis = spec.axis
        along = f"net {'xyz'[axis]}" if axis is not None else "net along the line"
        motion = f"{along} = {float(net @ e):+.4f} body lengths"
    else:
        angle = math.degrees(turned(trace.first, trace.last)) if turned is not None else 0.0
        motion = f"net |d| = {float(np.linalg.norm(net)):.4f} body lengths\nturned {angle:.2f} deg"
    out = {"top-left": "\n".join(left), "top-right": f"{name}{eps}\n{motion}"}
    if settings.height >= 360:
        note = ("green: centroid trace (time runs down)" if camera.line is not None else
                "green: centroid path; dots: start positions")
        out["bottom-left"] = f"arms: red pulls, blue pushes\n{note}"
    return out


class FrameHook:
    """The video's runner hook (:class:`mjswim.engine.runner.Hook`): records every sample into
    ``trace`` and, at every ``every``-th sample (the last only with ``last_only``), renders a
    frame into :attr:`frame` for :func:`frames` to hand on.  ``progress.update()`` once per
    frame due (rendered or not)."""

    def __init__(self, sw, orbit, settings: VideoSettings, *, every: int, total_time: float,
                 trace: Trace, progress=None, last_only: bool = False):
        self.sw, self.settings, self.every, self.total_time = sw, settings, every, total_time
        self.trace, self.progress, self.last_only = trace, progress, last_only
        self.camera = Camera.for_positions(sw.swimmer.positions, wall=sw.mobility in WALL_MOBILITIES)
        self.tension_scale = tension_scale(orbit)
        self.panel = None
        if settings.panel:
            lengths = np.asarray(orbit.lengths)
            if lengths.ndim != 2 or lengths.shape[1] < 2:
                raise ParameterError("panel=True draws the loop of the lengths of arms[0] and "
                                     "arms[1]: this swimmer has one arm")
            self.panel = ShapePanel(settings.height, lengths[:, :2].T, "overdamped orbit")
        self.frame = None
        self._gl = None
        self._drawn = 0

    # -- the hook --------------------------------------------------------------------------
    def start(self, sw, data, nsamples: int) -> None:
        import mujoco

        self.trace.start(sw, nsamples)
        self._last = nsamples - 1
        s = self.settings
        self.scene = Scene(sw, self.camera, sw.positions(data.qpos), self.total_time,
                           self.tension_scale, line_px=max(1.0, s.height / 320),
                           start_label="start" if s.text and s.height >= 180 else "",
                           trace_segments=2 * s.height)
        self._gl = renderer(sw.model, s.width, s.height, sw.model.ngeom + self.scene.geoms_needed())
        self._opt = mujoco.MjvOption()
        self._opt.flags[mujoco.mjtVisFlag.mjVIS_TENDON] = False
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._c_start = sw.centroid(data.qpos)
        self._turned = None if self.camera.line is not None else turner(sw)

    def sample(self, sw, data, step: int) -> None:
        k = self.trace.n
        self.trace.record(sw, data)
        if k % self.every:
            return
        if not self.last_only or k == self._last:
            self.frame = self._render(data)
        if self.progress is not None:
            self.progress.update()

    def finish(self, sw, data) -> None:
        pass

    def close(self) -> None:
        if self._gl is not None:
            self._gl.close()
            self._gl = None

    # -- one frame -------------------------------------------------------------------------
    def _render(self, data) -> np.ndarray:
        s, trace = self.settings, self.trace
        centre = self.sw.centroid(data.qpos) if s.follow else self._c_start
        self.camera.aim(self._cam, centre, s.distance, self.scene.lift)
        self._gl.update_scene(data, camera=self._cam, scene_option=self._opt)
        self.scene.add(self._gl.scene, data, trace.t, trace.centroids)
        img = self._gl.render()
        if s.text:
            img = draw_texts(img, overlay_texts(self.sw, data, trace, self.camera, s, self._turned),
                             s.height)
        if self.panel is not None:
            self.panel.extend(trace.lengths[self._drawn:, :2])
            self._drawn = trace.n
            img = np.concatenate([img, self.panel.image()], axis=1)
        return img


def frames(sw, periods: float, *, orbit, start: str = "orbit",
           settings: VideoSettings = VideoSettings(), progress=None, trace: Trace | None = None,
           last_only: bool = False) -> Iterator[np.ndarray]:
    """Frames (h, w, 3) uint8 of ``sw`` over ``periods`` periods: ``round(periods *
    frames_per_period) + 1`` of them (``settings.frame_count``), the first at t* = 0 and one every
    2 pi / frames_per_period after it (with ``settings.period_stride`` k, one every k periods).
    ``periods`` may be fractional (end mid-stroke).

    ``sw``: a :class:`mjswim.engine.swimmer.Swimmer` (:func:`mjswim.simulate.swimmer_model`);
    ``orbit``: its overdamped orbit (``positions``, ``velocities``, ``lengths``, ``tensions``
    sampled over a period): what ``start="orbit"`` starts on, the tension scale and the panel's
    reference loop; ``start``: ``"orbit"`` or ``"rest"``.  ``progress``: an object with
    ``update()`` called once per frame.  ``trace``: a :class:`Trace` to fill (the centroid at
    every sample).  A generator: frames are made as they are consumed.  ``last_only``: step
    through but render (and yield) only the last frame.
    """
    import mujoco

    from ...engine import runner
    from ...engine.swimmer import start_state

    if orbit is None:
        raise ParameterError("a video needs the swimmer's overdamped orbit (its tension scale "
                             "and reference loop): give orbit (simulate.swimmer_model returns it)")
    if not (math.isfinite(periods) and periods > 0):
        raise ParameterError(f"periods={periods!r} must be a positive number")
    n = sw.steps_per_period
    if abs(n * sw.timestep - PERIOD) > 1e-9 * PERIOD:
        raise ParameterError(f"timestep={sw.timestep!r} does not divide the period 2 pi; use "
                             "simulate.timestep_for() to pick one that does")
    fpp = settings.frames_per_period
    if fpp > n:
        raise ParameterError(f"frames_per_period={fpp} is more than the {n} time steps of a period: "
                             "use fewer frames per period or a smaller time step")
    nframes = settings.frame_count(periods)
    if nframes < 2:
        every = (f"a frame every {settings.period_stride} periods" if settings.period_stride > 1
                 else f"{fpp} frames a period")
        raise ParameterError(f"periods={periods!r} at {every} is not one frame step: give more "
                             "periods or more frames")
    stride = settings.period_stride
    sub = max(1, min(int(math.ceil(TRACE_SAMPLES / fpp)), n // fpp))   # samples a frame step
    steps = runner.chunks(n, fpp * sub, int(math.ceil(periods)))[:(nframes - 1) * sub * stride]
    hook = FrameHook(sw, orbit, settings, every=sub * stride,
                     total_time=(nframes - 1) * stride * PERIOD / fpp,
                     trace=Trace() if trace is None else trace, progress=progress,
                     last_only=last_only)
    data = mujoco.MjData(sw.model)
    start_state(sw, data, orbit, start)
    try:
        for _ in runner.samples(sw, data, steps, [hook]):
            if hook.frame is not None:
                img, hook.frame = hook.frame, None
                yield img
    finally:
        hook.close()


def render(sw, periods: float, **kwargs) -> np.ndarray:
    """All frames of :func:`frames` as one array (n, h, w, 3) uint8 (for short clips)."""
    return np.stack(list(frames(sw, periods, **kwargs)))


__all__ = ["Trace", "FrameHook", "frames", "render", "overlay_texts", "tension_scale", "turner"]

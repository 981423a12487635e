"""Off-screen videos of the MuJoCo swimmer: frames, overlays, writer.

Two kinds of swimmer are drawn, each by its own view object (:class:`_PaperView`,
:class:`_BeadView`: start state, centroid, arm lengths, camera, decorations, text) around the one
frame loop of :func:`frames`: the paper's three-sphere swimmer (:mod:`mjswim.engine.multibody`,
described below) and the bead swimmers of swimmer files (:mod:`mjswim.engine.bead_multibody`; the
passive-arm swimmer is one): spheres, every arm between its sphere centres as a bar
(prescribed), a zigzag (spring) or a contractile-element bar and a series-spring zigzag
(muscle), coloured by tension; the camera follows the centroid and looks along the normal of the
best-fit plane of the file's positions (for a collinear swimmer: from the side, the centroid's
trace running down in time as for the paper's swimmer; otherwise the trace is the centroid's
path and dark dots mark where the sphere centres started, so that a turn shows).

The swimmer of :mod:`mjswim.engine.multibody` is stepped by the one runner loop
(:func:`mjswim.engine.runner.samples`, as :func:`mjswim.simulate.run` steps it: engine plugins or the
pure-Python force, the same checks) and a frame is rendered with ``mujoco.Renderer`` every
``1 / frames_per_period`` of a period, so that a time-lapse of many
periods fits in a few seconds of video.  Each frame shows

* the three spheres, seen from the side by a camera that follows the centroid;
* the arms: a muscle's contractile element as a thick bar and its series spring as a zigzag,
  the passive spring (muscle-spring variant) as a zigzag, a prescribed arm as a bar, each
  coloured by its tension tau_i (red: pulling the spheres together, blue: pushing them apart,
  grey: slack; the scale is the largest |tau| of the reduced model's orbit);
* a fixed marker at the start position of the centroid and a ruler every 0.05 body lengths;
* the trace of the centroid as a space-time curve (x = centroid, time running downwards from
  the start marker), whose slope is the net motion, a fraction of a body length per period;
* text: t*, periods, sigma_1, sigma_2 (prescribed: L_1, L_2), net displacement so far;
* optionally (``panel=True``) the shape loop (Lambda_1, Lambda_2) being traced, beside it.

Rendering is headless.  The OpenGL backend is picked once per process (:func:`gl_backend`):
``$MUJOCO_GL`` if the user set it, else EGL, else OSMesa, each probed in a subprocess because
PyOpenGL fixes its platform at first import and cannot switch afterwards.  ``mujoco.Renderer``
uses the backend that ``import mujoco`` chose from ``$MUJOCO_GL``, so :func:`gl_backend` sets it
before mujoco is first imported (``mjswim render`` does); if mujoco was imported with another
backend, :func:`renderer` says so instead of failing inside OpenGL.  Text is drawn with Pillow.

mujoco and the simulation modules are imported inside the functions, for the same reason.

Units are the paper's dimensionless ones: lengths in body lengths, t* = omega t (period 2 pi).
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from ..params import ParameterError
from ..settings import PERIOD
from ..errors import RenderUnavailable

GL_BACKENDS = ("egl", "osmesa")
INSTALL_HINT = ("install an off-screen OpenGL: EGL (Debian/Ubuntu: apt-get install libegl1 "
                "libgl1-mesa-dri) or OSMesa (apt-get install libosmesa6), or set MUJOCO_GL to a "
                "backend that works here")
VIDEO_SUFFIXES = (".mp4", ".gif")

# Colours (RGBA, 0..1).
_SLACK = np.array([0.62, 0.62, 0.62, 1.0])
_PULL = np.array([0.85, 0.08, 0.08, 1.0])
_PUSH = np.array([0.10, 0.30, 0.90, 1.0])
_MARK = np.array([0.15, 0.15, 0.15, 1.0])
_TRACE = np.array([0.05, 0.55, 0.25, 1.0])


# -- OpenGL backend --------------------------------------------------------------------------------

_PROBE = """
import mujoco, sys
backend = sys.argv[1]
if backend == "egl":
    from mujoco.egl import GLContext
elif backend == "osmesa":
    from mujoco.osmesa import GLContext
else:
    from mujoco.glfw import GLContext
ctx = GLContext(16, 16)
ctx.make_current()
m = mujoco.MjModel.from_xml_string("<mujoco/>")
con = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100)
con.free()
ctx.free()
"""


def _probe(backend: str) -> str | None:
    """None if ``backend`` makes a GL context in a fresh interpreter, else the error's last line."""
    env = dict(os.environ, MUJOCO_GL=backend)
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE, backend], env=env, capture_output=True,
                              text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as err:
        return str(err)
    if proc.returncode == 0:
        return None
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def install_hint(backend: str | None = None) -> str:
    """What to install for ``backend`` (None: any off-screen backend)."""
    if backend == "egl":
        return "install EGL (Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri)"
    if backend == "osmesa":
        return "install OSMesa (Debian/Ubuntu: apt-get install libosmesa6)"
    return INSTALL_HINT


@functools.lru_cache(maxsize=1)
def gl_backend() -> str:
    """The off-screen OpenGL backend of this process: ``$MUJOCO_GL``, else egl, else osmesa.

    Each candidate is probed in a subprocess (``import mujoco`` itself fails when MUJOCO_GL names
    a backend whose library is missing).  Sets ``MUJOCO_GL`` (if unset) so that a later
    ``import mujoco`` agrees.  Raises :class:`RenderUnavailable` naming what to install.
    """
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user:
        err = _probe(user)
        if err is not None:
            raise RenderUnavailable(f"MUJOCO_GL={user} cannot make an OpenGL context here ({err}): "
                                    f"{install_hint(user)}, or unset MUJOCO_GL to try egl, then osmesa")
        return user
    errors = []
    for backend in GL_BACKENDS:
        err = _probe(backend)
        if err is None:
            os.environ["MUJOCO_GL"] = backend
            return backend
        errors.append(f"{backend}: {err}")
    raise RenderUnavailable("no off-screen OpenGL context could be made (" + "; ".join(errors)
                            + "): " + INSTALL_HINT)


# -- settings and result ---------------------------------------------------------------------------

@dataclass(frozen=True)
class VideoSettings:
    """What a video looks like.  ``frames_per_period``: the time-lapse (a frame every
    2 pi / frames_per_period of rescaled time); ``panel``: add the shape loop beside the frame,
    ``height`` pixels square.  ``distance``: camera distance in body lengths.  ``follow``: the
    camera follows the centroid (else it stays on the start position)."""

    width: int = 640
    height: int = 480
    fps: int = 30
    frames_per_period: int = 48
    panel: bool = False
    distance: float = 1.45
    text: bool = True
    follow: bool = True

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if int(v) != v or v < 16 or v % 2:
                raise ParameterError(f"{name}={v!r} must be an even number of pixels >= 16 "
                                     "(MP4's yuv420p needs even sizes)")
        if int(self.fps) != self.fps or self.fps < 1:
            raise ParameterError(f"fps={self.fps!r} must be a positive integer")
        if int(self.frames_per_period) != self.frames_per_period or self.frames_per_period < 1:
            raise ParameterError(f"frames_per_period={self.frames_per_period!r} must be a positive "
                                 "integer")
        if not (math.isfinite(self.distance) and self.distance > 0):
            raise ParameterError(f"distance={self.distance!r} must be positive (body lengths)")

    @property
    def frame_size(self) -> tuple[int, int]:
        """(width, height) of the output frames, the panel included."""
        return (self.width + (self.height if self.panel else 0), self.height)

    def frame_count(self, periods: float) -> int:
        """Frames of a video over ``periods`` periods, the one at t* = 0 included."""
        return int(round(periods * self.frames_per_period)) + 1

    def seconds(self, periods: float) -> float:
        return self.frame_count(periods) / self.fps

    @staticmethod
    def frames_per_period_for(duration_s: float, periods: float, fps: int) -> int:
        """The time-lapse that makes ``periods`` periods last about ``duration_s`` seconds."""
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ParameterError(f"duration={duration_s!r} must be a positive number of seconds")
        return max(1, int(round(duration_s * fps / periods)))


@dataclass(frozen=True)
class VideoInfo:
    """A written video: where, how many frames of which size, and what the swimmer did:
    ``displacement_total`` of the centroid from the first frame to the last (lab frame, body
    lengths), ``delta_x_total`` its x component, ``angle_total`` the angle (radians) of the best
    rigid motion from the first configuration to the last (bead swimmers; None for the paper's,
    which stays on its axis)."""

    path: Path
    frames: int
    width: int
    height: int
    fps: int
    seconds: float
    periods: float
    frames_per_period: int
    delta_x_total: float
    backend: str
    force_path: str
    wall_s: float
    displacement_total: tuple[float, float, float] = (math.nan,) * 3
    angle_total: float | None = None


# -- drawing helpers -------------------------------------------------------------------------------

def tension_colour(tau: float, scale: float) -> np.ndarray:
    """RGBA for tension ``tau``: grey at 0, red when pulling (tau > 0), blue when pushing."""
    s = float(np.clip(tau / scale, -1.0, 1.0)) if scale > 0 else 0.0
    end = _PULL if s > 0 else _PUSH
    return (1.0 - abs(s)) * _SLACK + abs(s) * end


def _zigzag(p: np.ndarray, q: np.ndarray, amplitude: float, coils: int,
            across=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Points of a zigzag spring from p to q, its teeth along the unit vector ``across``
    (default z: the x-z plane of the paper's swimmer), (2 coils + 1, 3)."""
    n = 2 * coils
    s = np.linspace(0.0, 1.0, n + 1)
    pts = p[None, :] + s[:, None] * (q - p)[None, :]
    off = np.zeros(n + 1)
    off[1:-1:2], off[2:-1:2] = amplitude, -amplitude
    pts += off[:, None] * np.asarray(across, float)[None, :]
    return pts


def draw_polyline(img: np.ndarray, xy: np.ndarray, colour, radius: float) -> None:
    """Draw a polyline in pixel coordinates (column, row) into ``img`` (h, w, 3) in place."""
    xy = np.asarray(xy, float)
    if len(xy) == 0:
        return
    if len(xy) == 1:
        pts = xy
    else:
        seg = np.diff(xy, axis=0)
        lens = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) * 2).astype(int), 1)
        pts = np.concatenate([xy[k] + np.linspace(0, 1, n, endpoint=False)[:, None] * seg[k]
                              for k, n in enumerate(lens)] + [xy[-1:]])
    h, w = img.shape[:2]
    r = max(radius, 0.5)
    ri = int(math.ceil(r))
    dy, dx = np.mgrid[-ri:ri + 1, -ri:ri + 1]
    disc = (dx**2 + dy**2) <= r * r + 0.25
    dx, dy = dx[disc], dy[disc]
    cols = np.rint(pts[:, 0]).astype(int)[:, None] + dx[None, :]
    rows = np.rint(pts[:, 1]).astype(int)[:, None] + dy[None, :]
    ok = (cols >= 0) & (cols < w) & (rows >= 0) & (rows < h)
    img[rows[ok], cols[ok]] = np.asarray(colour, np.uint8)[:3]


class _ShapePanel:
    """The (Lambda_1, Lambda_2) plane: the reference loop drawn once with matplotlib, the traced
    loop and the current point drawn per frame with numpy."""

    TRACED = (20, 140, 60)

    def __init__(self, size: int, loop: np.ndarray, label: str,
                 axes: tuple[str, str] = (r"$\Lambda_1$", r"$\Lambda_2$")):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 100.0
        fig = Figure(figsize=(size / dpi, size / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        small = size < 200
        ax = fig.add_axes((0.2, 0.17, 0.75, 0.73) if not small else (0.02, 0.02, 0.96, 0.96))
        ax.plot(loop[0], loop[1], color="0.75", lw=2.5 if not small else 1.0, label=label)
        # The traced loop is drawn per frame with numpy in this colour; an empty line of the same
        # colour gives it its legend entry.
        ax.plot([], [], color=np.array(self.TRACED) / 255, lw=1.5, label="MuJoCo, traced so far")
        pad = 0.15 * max(np.ptp(loop[0]), np.ptp(loop[1]), 1e-3)
        ax.set_xlim(loop[0].min() - pad, loop[0].max() + pad)
        ax.set_ylim(loop[1].min() - pad, loop[1].max() + pad)
        if small:
            ax.set_xticks([])
            ax.set_yticks([])
        else:
            fs = max(6.0, size / 48)
            ax.set_xlabel(axes[0], fontsize=fs)
            ax.set_ylabel(axes[1], fontsize=fs)
            ax.tick_params(labelsize=0.8 * fs)
            ax.set_title("shape loop", fontsize=fs)
            ax.legend(loc="upper right", fontsize=0.7 * fs, frameon=False)
        canvas.draw()
        self.background = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
        self._transform = ax.transData
        self._height = self.background.shape[0]
        self.radius = max(1.0, size / 160)
        self._drawn = None
        self._layer = None

    def pixels(self, Lambda: np.ndarray) -> np.ndarray:
        xy = self._transform.transform(np.asarray(Lambda, float).reshape(-1, 2))
        xy[:, 1] = self._height - xy[:, 1]
        return xy

    def frame(self, Lambda_history: np.ndarray) -> np.ndarray:
        """The panel with the loop traced so far; draws only the segments added since the last
        call onto a kept layer, so a long video costs the same per frame."""
        xy = self.pixels(Lambda_history)
        if self._drawn is None:
            self._drawn = 0
            self._layer = self.background.copy()
        start = max(self._drawn - 1, 0)
        draw_polyline(self._layer, xy[start:], self.TRACED, self.radius)
        self._drawn = len(xy)
        img = self._layer.copy()
        draw_polyline(img, xy[-1:], (200, 20, 20), 3 * self.radius)
        return img


# -- the renderer ----------------------------------------------------------------------------------

def _font_scale(height: int):
    import mujoco

    fs = mujoco.mjtFontScale
    if height < 300:
        return fs.mjFONTSCALE_50
    if height < 700:
        return fs.mjFONTSCALE_100
    if height < 1100:
        return fs.mjFONTSCALE_150
    return fs.mjFONTSCALE_200


def renderer(model, width: int, height: int, maxgeom: int):
    """A ``mujoco.Renderer`` for ``model`` at ``width`` x ``height``, or RenderUnavailable.

    The off-screen buffer is sized by ``<visual><global offwidth offheight>``, a visual-only
    setting, raised here when the requested frame is larger.  MuJoCo picks its OpenGL backend
    when it is first imported (from ``$MUJOCO_GL``): :func:`gl_backend` must run before that.
    """
    backend = gl_backend()
    import mujoco
    from mujoco.rendering.classic import gl_context

    chosen = getattr(gl_context, "_MUJOCO_GL", backend) or "glfw"
    if chosen != backend:
        raise RenderUnavailable(
            f"mujoco was imported with MUJOCO_GL={chosen!r} before an off-screen backend was "
            f"chosen; set MUJOCO_GL={backend} in the environment before importing mujoco "
            "(mjswim render does this itself)")
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    try:
        r = mujoco.Renderer(model, height=height, width=width, max_geom=maxgeom,
                            font_scale=_font_scale(height))
    except Exception as err:  # the GL backends raise assorted errors on failure
        raise RenderUnavailable(f"making a {backend} OpenGL context failed ({err}); "
                                f"{INSTALL_HINT}") from err
    # No shadow map (4096^2 by default): it is most of the cost of a frame under software
    # rendering, and a side view of spheres in a fluid has nothing to cast a shadow on.
    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    return r


class _Decor:
    """What both scenes draw with: decoration geoms added to an MjvScene, sized by ``size`` (a
    sphere radius), and the centroid's space-time trace of a swimmer on a line."""

    def __init__(self, size: float, total_time: float, tension_scale: float):
        a = size
        self.size = a
        self.z_top = -(1.6 * a + 0.06)              # the space-time trace: from z_top ...
        self.z_bottom = self.z_top - 0.32            # ... down to z_bottom at the last frame
        self.total_time = total_time
        self.tension_scale = tension_scale
        self.bar = 0.28 * a          # half-width of a contractile element / prescribed arm
        self.wire = 0.07 * a         # half-width of a spring's wire
        self.coil = 0.45 * a         # amplitude of a spring's zigzag
        self.line_px = 1.5           # set per renderer from the frame height
        self.start_label = "start"   # drawn beside the start marker ("" for none)
        self.trace_segments = 1000   # most segments drawn of the trace

    def _geom(self, scene, gtype, rgba):
        import mujoco

        if scene.ngeom >= scene.maxgeom:
            return None
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, gtype, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                            np.asarray(rgba, np.float32))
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

    def _spring(self, scene, p, q, rgba, across=(0.0, 0.0, 1.0)):
        pts = _zigzag(p, q, self.coil, 5, across)
        for a, b in zip(pts[:-1], pts[1:]):
            self._line(scene, a, b, rgba, 2.0 * self.line_px)

    def _dot(self, scene, pos, radius, rgba, label: str = ""):
        import mujoco

        g = self._geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, rgba)
        if g is not None:
            g.size[:] = radius
            g.pos[:] = pos
            if label:
                g.label = label

    def _muscle(self, scene, p, node, q, rgba, across=(0.0, 0.0, 1.0)):
        """A muscle arm: its contractile element as a bar from p to its node, the series spring
        as a zigzag from the node to q, the node as a dark dot."""
        self._capsule(scene, p, node, self.bar, rgba)
        self._spring(scene, node, q, rgba, across)
        self._dot(scene, node, 1.4 * self.bar, _MARK)

    def space_time(self, scene, frame, s_start: float, s_now: float, trace) -> None:
        """The start post, the ruler and the centroid's space-time trace of a swimmer along the
        line of unit vector ``e`` through ``o``: ``frame = (o, e, f, u)``, with ``f`` the camera's
        forward and ``u`` its up direction.  A point ``(s, d, h)`` is ``o + s e + d f + h u``:
        ``s`` the position along the line, ``d`` towards (negative) or away from the camera,
        ``h`` up; time runs down from ``z_top`` to ``z_bottom``.  ``trace``: the sampled times
        ``t`` and line positions ``s`` of the centroid so far."""
        o, e, f, u = frame
        a = self.size

        def at(s, d, h):
            return o + s * e + d * f + h * u

        d = -1.5 * a  # in front of the spheres, towards the camera
        # Start marker: a post at the centroid's start, from the axis down to the trace's end.
        self._capsule(scene, at(s_start, d, 0.6 * self.z_top), at(s_start, d, self.z_bottom),
                      0.06 * a, _MARK)
        self._dot(scene, at(s_start, d, 0.6 * self.z_top), 0.25 * a, _MARK, self.start_label)
        # Ruler every 0.05 body lengths (longer ticks every 0.25), fixed in the world.
        h_r = 0.6 * self.z_top
        for k in range(int(math.floor((s_now - 1.0) / 0.05)), int(math.ceil((s_now + 1.0) / 0.05)) + 1):
            s = k * 0.05
            big = k % 5 == 0
            self._line(scene, at(s, d, h_r), at(s, d, h_r - (0.5 if big else 0.25) * a), _MARK)
        self._line(scene, at(s_now - 1.0, d, h_r), at(s_now + 1.0, d, h_r), _MARK)
        # Centroid trace: along the line, time running down from the marker.
        t = np.asarray(trace[0])
        if len(t) >= 2:
            h = self.z_top + (self.z_bottom - self.z_top) * t / self.total_time
            # A few segments a pixel of the trace's height is all the eye can see; more only
            # costs Python time per frame.
            budget = max(2, min(scene.maxgeom - scene.ngeom - 8, self.trace_segments))
            keep = np.arange(len(t))
            if len(t) > budget:
                keep = np.unique(np.linspace(0, len(t) - 1, budget).astype(int))
            s_k, h_k = np.asarray(trace[1])[keep], h[keep]
            pts = [at(s, d - 0.5 * a, hh) for s, hh in zip(s_k, h_k)]   # in front of the marker
            for p, q in zip(pts[:-1], pts[1:]):
                self._line(scene, p, q, _TRACE, 2.0 * self.line_px)
        # Current centroid: on the axis and at the tip of the trace.
        for hh in (0.0, h[-1] if len(t) >= 2 else self.z_top):
            self._dot(scene, at(s_now, d if hh else -1.2 * a, hh), 0.2 * a, _TRACE)


class _Scene(_Decor):
    """The paper's swimmer: its arms (a muscle's node from the model's node body), the start
    marker, the ruler and the centroid trace."""

    FRAME = (np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]),
             np.array([0.0, 0.0, 1.0]))   # the x axis, seen from -y with z up

    def __init__(self, sw, x_start: float, total_time: float, tension_scale: float):
        import mujoco

        super().__init__(sw.alpha, total_time, tension_scale)
        self.sw = sw
        m = sw.model

        def body(name):
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)

        self.spheres = [body(f"sphere{i + 1}") for i in range(3)]
        self.nodes = [body(f"node{i + 1}") for i in range(2)]
        self.x_start = x_start

    def add(self, scene, data, trace: "TraceHook") -> None:
        sw = self.sw
        xs = [data.xpos[b].copy() for b in self.spheres]
        tau = sw.tensions(data)
        for i in range(2):
            p, q = xs[i], xs[i + 1]
            c = tension_colour(tau[i], self.tension_scale)
            if sw.ce_qpos[i] is not None:           # muscle: CE bar, then the series spring
                self._muscle(scene, p, data.xpos[self.nodes[i]].copy(), q, c)
            elif sw.variant == "muscle-spring":     # passive spring arm
                self._spring(scene, p, q, c)
            else:                                    # prescribed arm
                self._capsule(scene, p, q, self.bar, c)
        xc = float(np.mean([p[0] for p in xs]))
        self.space_time(scene, self.FRAME, self.x_start, xc, (trace.t, trace.xi))


class _BeadScene(_Decor):
    """A swimmer file's bead swimmer: every arm between its sphere centres (prescribed: a bar;
    spring: a zigzag; muscle: the contractile element as a bar from the arm's first sphere to
    its node, at the CE length, then the series spring), coloured by tension; on a line, the
    space-time trace of :class:`_Decor`; otherwise the centroid's path, a marker where it
    started and dark dots where the sphere centres started, all drawn just in front of the
    spheres."""

    def __init__(self, view: "_BeadView", total_time: float):
        super().__init__(view.size, total_time, view.tension_scale)
        self.view = view

    def add(self, scene, data, trace: "TraceHook") -> None:
        view, sw = self.view, self.view.sw
        x = sw.positions(data.qpos)
        tau = view.tensions(data)
        f = view.forward
        hills = {h.arm: h for h in sw.hills}
        for k, arm in enumerate(sw.swimmer.arms):
            i, j = arm.spheres
            p, q = x[i], x[j]
            c = tension_colour(tau[k], self.tension_scale)
            e = (q - p) / max(float(np.linalg.norm(q - p)), 1e-300)
            across = np.cross(f, e)
            n = float(np.linalg.norm(across))
            across = across / n if n > 1e-9 else view.up    # an arm along the line of sight
            if arm.kind == "prescribed":
                self._capsule(scene, p, q, self.bar, c)
            elif arm.kind == "spring":
                self._spring(scene, p, q, c, across)
            else:
                self._muscle(scene, p, p + float(data.act[hills[k].act]) * e, q, c, across)
        centre = x.mean(axis=0)
        a = self.size
        if view.line is not None:
            o, e = view.line
            self.space_time(scene, (o, e, f, view.up), float(view.start_centroid @ e),
                            float(centre @ e), (trace.t, [float(c @ e) for c in trace.c]))
            return
        front = -1.5 * a * f       # towards the camera
        for p in view.start_positions:
            self._dot(scene, p + front, 0.3 * a, _MARK)
        self._dot(scene, view.start_centroid + front, 0.25 * a, _MARK, self.start_label)
        path = np.asarray(trace.c)
        if len(path) >= 2:
            budget = max(2, min(scene.maxgeom - scene.ngeom - 8, self.trace_segments))
            if len(path) > budget:
                path = path[np.unique(np.linspace(0, len(path) - 1, budget).astype(int))]
            for p, q in zip(path[:-1], path[1:]):
                self._line(scene, p + front, q + front, _TRACE, 2.0 * self.line_px)
        self._dot(scene, centre + front, 0.2 * a, _TRACE)


# -- frames ----------------------------------------------------------------------------------------

_FONT_CACHE: dict = {}


def _font(px: int):
    """DejaVu Sans (shipped with matplotlib) at ``px`` pixels, for the text drawn on a frame."""
    if px not in _FONT_CACHE:
        from matplotlib import font_manager
        from PIL import ImageFont

        path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"))
        _FONT_CACHE[px] = ImageFont.truetype(path, px)
    return _FONT_CACHE[px]


def _texts(sw, t: float, net: float, settings: VideoSettings, Lambda: np.ndarray) -> dict:
    """Text blocks by corner: ``{"top-left": ..., "top-right": ..., "bottom-left": ...}``."""
    if settings.height < 180:  # even the smallest text would cover the swimmer
        return {}
    left = f"t* = {t:.2f}\nperiod {t / PERIOD:.2f}"
    if sw.params is not None:
        sigma = sw.eps * sw.forcing.sigma_tilde(t) + 0.0  # + 0.0: no "-0.000"
        sigma[np.abs(sigma) < 5e-4] = 0.0
        left += f"\nsigma1 = {sigma[0]:+.3f}\nsigma2 = {sigma[1]:+.3f}"
    else:
        left += f"\nL1 = {Lambda[0]:.3f}\nL2 = {Lambda[1]:.3f}"
    eps = f", eps = {sw.eps:g}" if sw.params is not None else ""
    out = {"top-left": left,
           "top-right": f"{sw.variant}{eps}\nnet x = {net:+.4f} body lengths"}
    if settings.height >= 360:
        out["bottom-left"] = "arms: red pulls, blue pushes\ngreen: centroid trace (time runs down)"
    return out


def _draw_texts(img: np.ndarray, texts: dict, height: int) -> np.ndarray:
    """``img`` with the text blocks drawn in its corners (Pillow, light on the dark background)."""
    if not texts:
        return img
    from PIL import Image, ImageDraw

    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    font = _font(max(9, int(round(height / 36))))
    pad = max(4, height // 60)
    w, h = pil.size
    for corner, text in texts.items():
        box = draw.multiline_textbbox((0, 0), text, font=font, spacing=3)
        tw, th = box[2] - box[0], box[3] - box[1]
        x = pad if corner.endswith("left") else w - pad - tw
        y = pad if corner.startswith("top") else h - pad - th
        draw.multiline_text((x - box[0], y - box[1]), text, fill=(235, 235, 235), font=font, spacing=3,
                            align="left" if corner.endswith("left") else "right")
    return np.asarray(pil)


def _reference_loop(sw, orbit) -> tuple[np.ndarray, str]:
    if sw.stroke is not None:
        t = np.linspace(0.0, PERIOD, 401)
        return sw.stroke.lengths(t), "prescribed stroke"
    if orbit is not None:
        return np.asarray(orbit.Lambda), "reduced model, steady orbit"
    lam = np.array(sw.params.lambdas)
    return np.stack([lam[0] + 0.05 * np.cos(np.linspace(0, PERIOD, 101)),
                     lam[1] + 0.05 * np.sin(np.linspace(0, PERIOD, 101))]), "rest"


def _tension_scale(sw, orbit) -> float:
    if orbit is not None and sw.params is not None:
        return float(np.max(np.abs(orbit.tau)))
    if sw.stroke is not None:
        # The drag of a sphere moving at the stroke's speed amplitude d omega (omega = 1).
        return 6.0 * math.pi * sw.alpha * max(max(sw.stroke.d), 1e-3) * 2.0
    return 0.1


def _camera_angles(forward: np.ndarray, right: np.ndarray | None = None) -> tuple[float, float]:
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
    """(forward, right, line) for a bead swimmer's camera from the file's positions (N, 3).

    The normal of the best-fit plane of the centred positions (the least-variance direction,
    by SVD) is the camera's forward, oriented to look down (or, for a vertical plane, along +y,
    then +x, as the paper's side view); ``right``, the principal axis, is to point right in the
    frame.  For positions on a line (``line``: its unit direction, else None) the forward is the
    perpendicular to the line nearest +y (the paper's side view for a swimmer along x)."""
    x = np.asarray(positions, float)
    X = x - x.mean(axis=0)
    _, s, Vt = np.linalg.svd(X)
    scale = max(float(s[0]), 1e-300)
    rank = int(np.sum(s > 1e-9 * scale))
    e = Vt[0]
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


class _PaperView:
    """The paper's three-sphere swimmer (:class:`mjswim.engine.multibody.Swimmer`) in a video: seen from
    the side, the centroid's x and the two arm lengths recorded, its text as before."""

    def __init__(self, sw, orbit, start: str):
        self.sw, self.orbit, self.start = sw, orbit, start
        self.size = sw.alpha
        self.tension_scale = _tension_scale(sw, orbit)

    def start_state(self, data) -> None:
        from .. import simulate

        simulate.start_state(self.sw, data, self.start, self.orbit)

    def centroid(self, data) -> np.ndarray:
        return np.array([self.sw.centroid(data.qpos), 0.0, 0.0])

    def lengths(self, data) -> np.ndarray:
        return self.sw.arm_lengths(data.qpos)

    def positions(self, data) -> np.ndarray:
        return np.array([[v, 0.0, 0.0] for v in data.qpos[list(self.sw.sphere_qpos)]])

    def scene(self, start_centroid: np.ndarray, total_time: float) -> _Scene:
        return _Scene(self.sw, float(start_centroid[0]), total_time, self.tension_scale)

    def aim(self, cam, centre: np.ndarray, z_look: float) -> None:
        cam.azimuth, cam.elevation = 90.0, 0.0
        cam.lookat[:] = [centre[0], 0.0, z_look]

    def texts(self, data, trace, settings) -> dict:
        return _texts(self.sw, data.time, trace.xi[-1] - trace.xi[0], settings, trace.Lambda[-1])

    def loop(self):
        loop, label = _reference_loop(self.sw, self.orbit)
        return loop, label, (r"$\Lambda_1$", r"$\Lambda_2$")

    def turned(self, first, last) -> float | None:
        return None


class _BeadView:
    """A swimmer file's bead swimmer (:class:`mjswim.engine.bead_multibody.BeadSwimmer`) in a video:
    started on the overdamped orbit (:func:`mjswim.engine.bead_multibody.start_state`), seen along the
    normal of the best-fit plane of the file's positions (:func:`view_direction`), the tension
    scale the largest |tension| of the orbit."""

    def __init__(self, sw, orbit, start: str):
        from ..models.beads import BeadModel

        if orbit is None:
            raise ParameterError("a bead swimmer's video starts on its overdamped orbit: give "
                                 "orbit (video.bead_swimmer returns it)")
        if start != "orbit":
            raise ParameterError(f"start={start!r}: a bead swimmer starts on its overdamped "
                                 "orbit (start='orbit')")
        self.sw, self.orbit = sw, orbit
        spec = sw.swimmer
        self.model = BeadModel(spec, sw.eps if spec.muscles else None)
        self.size = float(np.max(spec.radii))
        T = np.abs(np.asarray(orbit.tensions))
        self.tension_scale = float(T.max()) if T.size and T.max() > 0 else 0.1
        forward, right, line = view_direction(spec.positions)
        self.azimuth, self.elevation = _camera_angles(forward, right)
        self.forward, self.up, self.right = camera_frame(self.azimuth, self.elevation)
        # A collinear swimmer's line: (its point nearest the origin, its direction).
        c0 = spec.positions.mean(axis=0)
        self.line = None if line is None else (c0 - (c0 @ line) * line, line)
        self.start_positions = np.asarray(orbit.positions[0])
        self.start_centroid = self.start_positions.mean(axis=0)

    def start_state(self, data) -> None:
        from ..engine.bead_multibody import start_state

        start_state(self.sw, data, self.orbit)
        self.start_positions = self.sw.positions(data.qpos).copy()
        self.start_centroid = self.start_positions.mean(axis=0)

    def centroid(self, data) -> np.ndarray:
        return self.sw.positions(data.qpos).mean(axis=0)

    def positions(self, data) -> np.ndarray:
        return self.sw.positions(data.qpos).copy()

    def lengths(self, data) -> np.ndarray:
        return self.sw.arm_lengths(self.sw.positions(data.qpos))

    def tensions(self, data) -> np.ndarray:
        return self.sw.tensions_of(data.time, data.qpos, data.qvel, data.act)

    def scene(self, start_centroid: np.ndarray, total_time: float) -> _BeadScene:
        return _BeadScene(self, total_time)

    def aim(self, cam, centre: np.ndarray, z_look: float) -> None:
        cam.azimuth, cam.elevation = self.azimuth, self.elevation
        # On a line the space-time trace hangs below the swimmer: look between the two.
        cam.lookat[:] = centre + (z_look * self.up if self.line is not None else 0.0)

    def turned(self, first, last) -> float:
        """The angle (radians) of the best rigid motion from ``first`` to ``last`` (N, 3)."""
        return float(np.linalg.norm(self.model.period_motion(first, last)[1]))

    def texts(self, data, trace, settings) -> dict:
        if settings.height < 180:  # even the smallest text would cover the swimmer
            return {}
        t = float(data.time)
        spec = self.sw.swimmer
        name = spec.name or "bead swimmer"
        eps = f", eps = {self.sw.eps:g}" if spec.muscles else ""
        net = np.asarray(trace.c[-1]) - np.asarray(trace.c[0])
        if self.line is not None:
            motion = f"net x = {float(net @ self.line[1]):+.4f} body lengths"
        else:
            angle = math.degrees(self.turned(trace.first, trace.last))
            motion = f"net |d| = {float(np.linalg.norm(net)):.4f} body lengths\nturned {angle:.2f} deg"
        out = {"top-left": f"t* = {t:.2f}\nperiod {t / PERIOD:.2f}",
               "top-right": f"{name}{eps}\n{motion}"}
        if settings.height >= 360:
            trace_note = ("green: centroid trace (time runs down)" if self.line is not None else
                          "green: centroid path; dots: start positions")
            out["bottom-left"] = f"arms: red pulls, blue pushes\n{trace_note}"
        return out

    def loop(self):
        lengths = np.asarray(self.orbit.lengths)
        if lengths.shape[1] < 2:
            raise ParameterError("panel=True draws the loop of two arm lengths: this swimmer has "
                                 "one arm")
        return lengths[:, :2].T, "bead model, orbit", ("arm 0 length", "arm 1 length")


def _view(sw, orbit, start: str):
    """The view object of ``sw``'s kind (:class:`_PaperView` or :class:`_BeadView`)."""
    from ..engine.bead_multibody import BeadSwimmer

    return (_BeadView if isinstance(sw, BeadSwimmer) else _PaperView)(sw, orbit, start)


class TraceHook:
    """Records the centroid and the arm lengths at every sample of a run (a runner hook):
    ``t``, ``c`` (the centroid, 3 numbers), ``xi`` (its x), ``Lambda`` (the arm lengths), and the
    sphere positions of the ``first`` and ``last`` sample.  ``view``: the swimmer's view object
    (set by :func:`frames`)."""

    def __init__(self, view=None):
        self.view = view
        self.t, self.c, self.xi, self.Lambda = [], [], [], []
        self.first = self.last = None

    def start(self, sw, data, nsamples):
        pass

    def sample(self, sw, data, step):
        c = self.view.centroid(data)
        self.t.append(float(data.time))
        self.c.append(c)
        self.xi.append(float(c[0]))
        self.Lambda.append(self.view.lengths(data))
        self.last = self.view.positions(data)
        if self.first is None:
            self.first = self.last

    def finish(self, sw, data):
        pass


def frames(sw, periods: float, *, orbit=None, start: str = "orbit",
           settings: VideoSettings = VideoSettings(), progress=None, trace: TraceHook | None = None,
           last_only: bool = False) -> Iterator[np.ndarray]:
    """Frames (h, w, 3) uint8 of ``sw`` over ``periods`` periods: ``round(periods *
    frames_per_period) + 1`` of them (``settings.frame_count``), the first at t* = 0 and one every
    2 pi / frames_per_period after it.  ``periods`` may be fractional (end mid-stroke).

    ``sw``: the paper's swimmer (:mod:`mjswim.engine.multibody`) or a swimmer file's
    (:mod:`mjswim.engine.bead_multibody`); each kind has its view object (start, camera, decorations,
    text).  The swimmer is stepped by the one runner loop (:func:`mjswim.engine.runner.samples`: the
    same force path and checks as :func:`mjswim.simulate.run`), and a frame rendered with
    ``mujoco.Renderer`` when one is due.  ``orbit``: the periodic orbit the run starts on (the
    reduced model's for the muscle variants with ``start="orbit"``; the bead model's, required,
    for a swimmer file) and the tension scale.  ``progress``: an object with
    ``update()`` called once per frame.  A generator: frames are made as they are consumed, so a
    long video is never held in memory.  ``last_only``: step through but render (and yield) only
    the last frame.
    """
    import mujoco

    from ..engine import runner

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
        raise ParameterError(f"periods={periods!r} at {fpp} frames a period is not one frame "
                             "step: give more periods or more frames per period")
    view = _view(sw, orbit, start)
    panel = None
    if settings.panel:
        loop, label, axes = view.loop()
        panel = _ShapePanel(settings.height, loop, label, axes)
    # Trace samples: at least ~64 a period so the centroid's wiggle is drawn smoothly.
    sub = max(1, min(int(math.ceil(64 / fpp)), n // fpp))
    steps = runner.chunks(n, fpp * sub, int(math.ceil(periods)))[:(nframes - 1) * sub]
    data = mujoco.MjData(sw.model)
    view.start_state(data)
    trace = TraceHook() if trace is None else trace
    trace.view = view
    c_start = view.centroid(data)
    decor = view.scene(c_start, (nframes - 1) * PERIOD / fpp)
    decor.line_px = max(1.0, settings.height / 320)
    decor.start_label = "start" if settings.text and settings.height >= 180 else ""
    decor.trace_segments = 2 * settings.height
    maxgeom = min(1000 + 2 * nframes * sub, 20000)
    gl = renderer(sw.model, settings.width, settings.height, maxgeom)
    opt = mujoco.MjvOption()
    opt.flags[mujoco.mjtVisFlag.mjVIS_TENDON] = False
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance = settings.distance
    z_look = 0.5 * (decor.z_bottom) + 0.12

    def render() -> np.ndarray:
        view.aim(cam, view.centroid(data) if settings.follow else c_start, z_look)
        gl.update_scene(data, camera=cam, scene_option=opt)
        decor.add(gl.scene, data, trace)
        img = gl.render()
        if settings.text:
            img = _draw_texts(img, view.texts(data, trace, settings), settings.height)
        if panel is not None:
            img = np.concatenate([img, panel.frame(np.array(trace.Lambda)[:, :2])], axis=1)
        if progress is not None:
            progress.update()
        return img

    try:
        for k, _ in enumerate(runner.samples(sw, data, steps, [trace])):
            if k % sub:
                continue
            last = k == len(steps)
            if last_only and not last:
                if progress is not None:
                    progress.update()
                continue
            yield render()
    finally:
        gl.close()


def render(sw, periods: float, **kwargs) -> np.ndarray:
    """All frames of :func:`frames` as one array (n, h, w, 3) uint8 (for short clips)."""
    return np.stack(list(frames(sw, periods, **kwargs)))


# -- files -----------------------------------------------------------------------------------------

def write(frames_iter: Iterable[np.ndarray], path, fps: int) -> int:
    """Write frames to ``path`` (.mp4: H.264 by imageio-ffmpeg; .gif: Pillow); return the count.

    Atomic (:func:`mjswim.files.atomic_path`): the video appears under ``path`` only once it is
    complete; an error or an interrupt while the frames are made leaves the previous file or none.
    """
    import imageio.v2 as imageio

    from ..files import atomic_path

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".mp4":
        options = dict(format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
                       macro_block_size=1, quality=8, ffmpeg_log_level="error")
    elif suffix == ".gif":
        options = dict(format="GIF", mode="I", duration=1000.0 / fps, loop=0)
    else:
        raise ParameterError(f"{path.name}: write .mp4 or .gif (or .png for a single frame)")
    count = 0
    with atomic_path(path) as tmp:
        writer = imageio.get_writer(tmp, **options)
        try:
            for img in frames_iter:
                writer.append_data(img)
                count += 1
        except BaseException:
            # imageio leaves its writer open when the block fails: stop ffmpeg now, or it writes
            # the file after the temporary name is gone.
            with contextlib.suppress(Exception):
                writer.close()
            raise
        writer.close()
    return count


def write_png(img: np.ndarray, path) -> Path:
    """One frame as a PNG (Pillow, optimised), written atomically."""
    from PIL import Image

    from ..files import atomic_write

    path = Path(path)
    with atomic_write(path, "wb") as fh:
        Image.fromarray(img).save(fh, format="PNG", optimize=True)
    return path


def decode(path) -> np.ndarray:
    """Read a video written by :func:`write` back as (n, h, w, 3) uint8.

    MP4 through the ffmpeg binary that imageio-ffmpeg ships (a plain subprocess, so no reader
    object is left open); GIF through Pillow.
    """
    path = Path(path)
    if path.suffix.lower() == ".gif":
        from PIL import Image, ImageSequence

        with Image.open(path) as im:
            return np.stack([np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)])
    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    proc = subprocess.run([exe, "-hide_banner", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24",
                           "-"], capture_output=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"ffmpeg could not decode {path}: {proc.stderr.decode(errors='replace')[-400:]}")
    m = re.search(rb"Video: .*?(\d{2,5})x(\d{2,5})", proc.stderr)
    if m is None:
        raise RuntimeError(f"ffmpeg did not report the frame size of {path}")
    w, h = int(m.group(1)), int(m.group(2))
    return np.frombuffer(proc.stdout, np.uint8).reshape(-1, h, w, 3)


def render_to_file(sw, periods: float, path, *, orbit=None, start: str = "orbit",
                   settings: VideoSettings = VideoSettings(), progress=None) -> VideoInfo:
    """Render ``sw`` over ``periods`` periods into ``path`` (.mp4, .gif, or .png: the last frame)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES + (".png",):
        raise ParameterError(f"--out {path.name}: choose a .mp4, .gif or .png file")
    trace = TraceHook()
    wall0 = time.perf_counter()
    gen = frames(sw, periods, orbit=orbit, start=start, settings=settings, progress=progress,
                 trace=trace, last_only=suffix == ".png")
    if suffix == ".png":
        last = None
        for last in gen:
            pass
        write_png(last, path)
        count = 1
    else:
        count = write(gen, path, settings.fps)
    w, h = settings.frame_size
    moved = np.asarray(trace.c[-1]) - np.asarray(trace.c[0])
    return VideoInfo(path=path, frames=count, width=w, height=h, fps=settings.fps,
                     seconds=count / settings.fps, periods=float(periods),
                     frames_per_period=settings.frames_per_period,
                     delta_x_total=trace.xi[-1] - trace.xi[0], backend=gl_backend(),
                     force_path=sw.force_path, wall_s=time.perf_counter() - wall0,
                     displacement_total=tuple(float(v) for v in moved),
                     angle_total=trace.view.turned(trace.first, trace.last))


def swimmer(params, forcing=None, eps: float = 0.0, *, settings=None, **overrides):
    """(Swimmer, orbit, settings) ready for :func:`frames`: the model of the first run of
    :func:`mjswim.simulate.simulate` with the same settings (:func:`mjswim.simulate.swimmer`:
    rest-length split and implicit drag from the orbit, St and dt, force path), for a muscle
    variant the reduced model's periodic orbit it starts on (None for the prescribed swimmer),
    and the settings as used (the split, drag factor and force path resolved).
    ``overrides``: fields of :class:`mjswim.settings.RunSettings`."""
    gl_backend()  # before mujoco is imported, so that MUJOCO_GL takes effect
    from .. import simulate

    return simulate.swimmer(params, forcing, eps, settings=settings, **overrides)


def bead_swimmer(spec, eps: float | None = None, *, settings=None, **overrides):
    """(BeadSwimmer, orbit, settings) of a swimmer file (:class:`mjswim.swimmers.SwimmerSpec`)
    ready for :func:`frames`: the model of the first run of
    :func:`mjswim.engine.bead_multibody.simulate_swimmer` with the same settings
    (:func:`mjswim.engine.bead_multibody.swimmer_model`), the overdamped orbit it starts on
    (:func:`mjswim.models.beads.periodic_orbit`) and the settings as used (the file's mobility,
    split, drag factor and force path)."""
    gl_backend()  # before mujoco is imported, so that MUJOCO_GL takes effect
    from ..engine import bead_multibody

    return bead_multibody.swimmer_model(spec, eps, settings=settings, **overrides)


__all__ = ["VideoSettings", "VideoInfo", "RenderUnavailable", "TraceHook", "gl_backend", "frames",
           "render", "write", "write_png", "decode", "render_to_file", "swimmer", "bead_swimmer",
           "tension_colour", "draw_polyline", "renderer", "view_direction", "camera_frame"]

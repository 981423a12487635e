"""One video (or picture) file of a swimmer: its frames (:mod:`.frames`) into an encoder
(:mod:`.encoders`), and what was written and what the swimmer did (:class:`VideoInfo`)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .backend import gl_backend
from .encoders import VIDEO_SUFFIXES, write, write_png
from .frames import Trace, frames, turner
from .settings import VideoInfo, VideoSettings
from ...errors import ParameterError


def render_to_file(sw, periods: float, path, *, orbit, start: str = "orbit",
                   settings: VideoSettings = VideoSettings(), progress=None) -> VideoInfo:
    """Render ``sw`` over ``periods`` periods into ``path``: a video (.mp4, .gif; frames
    streamed to the encoder), or the last frame (.png).  Written whole or not at all
    (:mod:`mjswim.outputs.video.encoders`).  ``orbit``, ``start``, ``settings``, ``progress``:
    as for :func:`~mjswim.outputs.video.frames.frames`."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES + (".png",):
        raise ParameterError(f"--out {path.name}: choose a .mp4, .gif or .png file")
    backend = gl_backend()
    trace = Trace()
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
    moved = trace.centroids[-1] - trace.centroids[0]
    return VideoInfo(path=path, frames=count, width=w, height=h, fps=settings.fps,
                     seconds=count / settings.fps, periods=float(periods),
                     frames_per_period=settings.frames_per_period,
                     displacement_total=tuple(float(v) for v in moved),
                     distance_total=float(np.linalg.norm(moved)),
                     angle_total=turner(sw)(trace.first, trace.last),
                     delta_x_total=float(moved[0]) if sw.swimmer.collinear_x else None,
                     force_path=sw.force_path, wall_s=time.perf_counter() - wall0, backend=backend)


__all__ = ["render_to_file"]

"""What a video looks like (:class:`VideoSettings`) and what a written one holds (:class:`VideoInfo`).

numpy-free and mujoco-free: the command line reads its defaults from here before a backend is
chosen.  Lengths in body lengths, time t* = omega t (a period is 2 pi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ...errors import ParameterError


@dataclass(frozen=True)
class VideoSettings:
    """What a video looks like.  ``frames_per_period``: the time-lapse (a frame every
    2 pi / frames_per_period of rescaled time); ``period_stride``: for long runs, a frame only
    every ``period_stride``-th period, at t* = 2 pi k period_stride (a stroboscopic time-lapse: the
    stroke's phase is the same in every frame, so only the net motion shows; needs
    ``frames_per_period`` 1); ``periods``: how many periods ``mjswim render``
    shows unless told; ``panel``: add the shape loop beside the frame, ``height`` pixels square;
    ``distance``: camera distance in body lengths; ``text``: the text overlay; ``follow``: the
    camera follows the centroid (else it stays on the start position)."""

    width: int = 640
    height: int = 480
    fps: int = 30
    frames_per_period: int = 48
    period_stride: int = 1
    periods: float = 6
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
        if int(self.period_stride) != self.period_stride or self.period_stride < 1:
            raise ParameterError(f"period_stride={self.period_stride!r} must be a positive integer")
        if self.period_stride > 1 and self.frames_per_period != 1:
            raise ParameterError(f"period_stride={self.period_stride} takes one frame every "
                                 f"{self.period_stride} periods: frames_per_period must be 1, not "
                                 f"{self.frames_per_period}")
        if not (math.isfinite(self.periods) and self.periods > 0):
            raise ParameterError(f"periods={self.periods!r} must be a positive number of periods")
        if not (math.isfinite(self.distance) and self.distance > 0):
            raise ParameterError(f"distance={self.distance!r} must be positive (body lengths)")

    @property
    def frame_size(self) -> tuple[int, int]:
        """(width, height) of the output frames, the panel included."""
        return (self.width + (self.height if self.panel else 0), self.height)

    def frame_count(self, periods: float) -> int:
        """Frames of a video over ``periods`` periods, the one at t* = 0 included (with a
        ``period_stride``, one every that many whole periods)."""
        if self.period_stride > 1:
            return int(math.floor(periods / self.period_stride + 1e-9)) + 1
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
    """A written video (or picture): where, how many frames of which size, how it was made,
    and what the swimmer did from the first frame to the last (lab frame, body lengths):
    ``displacement_total`` (3,) of the centroid, ``distance_total`` its length,
    ``angle_total`` the angle (radians) of the best rigid motion of the sphere centres
    (:meth:`mjswim.models.beads.BeadModel.period_motion`), ``delta_x_total`` the x component
    of the displacement where the swimmer lies on the x axis in free space
    (:attr:`mjswim.swimmers.SwimmerSpec.collinear_x`), else None."""

    path: Path
    frames: int
    width: int
    height: int
    fps: int
    seconds: float
    periods: float
    frames_per_period: int
    displacement_total: tuple[float, float, float]
    distance_total: float
    angle_total: float
    delta_x_total: float | None
    force_path: str
    wall_s: float
    backend: str


__all__ = ["VideoSettings", "VideoInfo"]

"""Off-screen videos of a MuJoCo swimmer: frames, overlays, encoders.

Every swimmer (the paper's three-sphere swimmers, a swimmer file's) is one
:class:`mjswim.engine.swimmer.Swimmer` (:func:`mjswim.simulate.swimmer_model`), drawn by one
view: the spheres; every arm between its sphere centres by kind (bar: prescribed; zigzag:
spring; muscle: a bar for its contractile element to its node, then a zigzag for its series
spring), coloured by tension (red pulls the spheres together, blue pushes them apart, grey:
slack; full colour at the largest |tension| of the overdamped orbit); the camera follows the
centroid along the normal of the best-fit plane of the swimmer's positions.  A collinear
swimmer is seen from the side, with a post at the start, a ruler every 0.05 body lengths and
the centroid's space-time trace running down from the post in time (its slope is the net
motion); any other shows the centroid's path and dots where the sphere centres started, so
that a turn shows.  Text: t*, the period, each muscle's sigma, eps, the net motion so far
("net x" on a line, else |d| and the angle turned).  Optionally (``panel=True``) the shape
loop of the lengths of arms[0] and arms[1] beside the frame, the orbit's loop over the traced
one.  Units are the paper's dimensionless ones: body lengths, t* = omega t (period 2 pi).

The package, a module per job:

* :mod:`.backend`: the OpenGL backend (probed in subprocesses; ``MUJOCO_GL``) and a renderer;
* :mod:`.settings`: :class:`VideoSettings` (with its defaults) and :class:`VideoInfo`;
* :mod:`.draw`: tension colours, zigzags, pixel polylines, the shape-loop panel, the text;
* :mod:`.camera`: the view direction and MuJoCo's free-camera frame;
* :mod:`.scene`: the decorations of the 3D scene (arms, start marker, trace);
* :mod:`.frames`: the frame loop, one runner hook, and what the text says;
* :mod:`.encoders`: MP4 and GIF streamed through ffmpeg, PNG, each checked before it
  replaces the previous file;
* :mod:`.output`: :func:`render_to_file`, the frames into a file.

Importing the package imports numpy only: mujoco is imported once a backend is chosen
(:func:`gl_backend`; the command line sets ``MUJOCO_GL`` first).
"""

from __future__ import annotations

from .backend import GL_BACKENDS, INSTALL_HINT, gl_backend, install_hint, renderer
from .camera import Camera, camera_angles, camera_frame, view_direction
from .draw import ShapePanel, draw_polyline, tension_colour, zigzag
from .encoders import VIDEO_SUFFIXES, EncoderError, decode, probe, write, write_png
from .frames import FrameHook, Trace, frames, render
from .output import render_to_file
from .settings import VideoInfo, VideoSettings
from ...errors import RenderUnavailable

__all__ = ["VideoSettings", "VideoInfo", "RenderUnavailable", "EncoderError", "gl_backend",
           "install_hint", "renderer", "frames", "render", "write", "write_png", "decode", "probe",
           "render_to_file", "Trace", "FrameHook", "tension_colour", "draw_polyline", "zigzag",
           "ShapePanel", "Camera", "view_direction", "camera_frame", "camera_angles",
           "GL_BACKENDS", "INSTALL_HINT", "VIDEO_SUFFIXES"]

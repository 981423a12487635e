"""``mjswim render``: an off-screen video (or one frame) of the MuJoCo swimmer.

Thin: parse, call :mod:`mjswim.outputs.video`, print a summary or ``--json``.  The OpenGL backend is
chosen before mujoco is imported (``MUJOCO_GL=egl`` unless the user set it, else OSMesa).
"""

from __future__ import annotations

import dataclasses
import math

from .common import add_eps_argument, echo, emit, kind_of, output_file

#: What render writes: a video, or the last frame as a picture.
SUFFIXES = (".mp4", ".gif", ".png")


#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"render": "off-screen video (.mp4, .gif) or one frame (.png) of the MuJoCo swimmer "
                      "(or a swimmer file's)"}


def add_parser(subparsers, parents):
    from ..outputs.video import VideoSettings   # numpy only: mujoco is imported once the backend is chosen

    P = parents
    V = VideoSettings()
    p = subparsers.add_parser(
        "render",
        parents=[P.variant_mujoco, P.params, P.forcing, P.stroke, P.swimmer, P.mobility,
                 P.mujoco_run, P.json],
        help=COMMANDS["render"],
        description="Render the MuJoCo multibody swimmer headless (EGL, else OSMesa; MUJOCO_GL "
                    "overrides) to an MP4 or GIF, or its last frame to a PNG. The camera follows "
                    "the centroid; arms are coloured by tension (red pulls, blue pushes); a post "
                    "marks the start, and the centroid's trace runs down from it in time, so its "
                    "slope is the net motion. A time-lapse of --frames-per-period frames a period "
                    "fits many periods in a few seconds. Starts on the reduced model's periodic "
                    "orbit, as simulate does. --swimmer FILE (and --variant passive-arm): the "
                    "bead swimmer, every arm between its sphere centres (bar: prescribed; "
                    "zigzag: spring; bar then zigzag: muscle), seen along the normal of the "
                    "best-fit plane of the file's positions (a collinear swimmer from the side, "
                    "with the trace in time below it; otherwise the centroid's path and dots "
                    "where the sphere centres started), started on the overdamped orbit.")
    add_eps_argument(p, help="amplitude of the active tension sigma, > 0 (muscle variants and "
                             "swimmer files with a muscle: required)")
    p.add_argument("--periods", type=float, default=6,
                   help="periods to show (default %(default)s; may be fractional, e.g. 20.25 to "
                        "end a quarter into a stroke)")
    p.add_argument("--out", required=True, metavar="FILE", type=output_file(*SUFFIXES),
                   help="output: .mp4 (H.264), .gif, or .png (the last frame only); checked "
                        "before the run, written atomically")
    v = p.add_argument_group("VIDEO")
    v.add_argument("--width", type=int, default=V.width,
                   help="frame width in pixels, even (default %(default)s)")
    v.add_argument("--height", type=int, default=V.height,
                   help="frame height in pixels, even (default %(default)s)")
    v.add_argument("--fps", type=int, default=V.fps, help="frames per second of video (default %(default)s)")
    tl = v.add_mutually_exclusive_group()
    tl.add_argument("--frames-per-period", type=int, dest="frames_per_period",
                    help=f"time-lapse: frames per period of the stroke (default "
                         f"{V.frames_per_period}, i.e. {V.frames_per_period / V.fps:.2g} s a "
                         f"period at {V.fps} fps)")
    tl.add_argument("--duration", type=float, metavar="SECONDS",
                    help="make the whole video last about this long (sets --frames-per-period)")
    v.add_argument("--panel", action="store_true",
                   help="show the shape loop (Lambda1, Lambda2; a swimmer file: the lengths of "
                        "arms[0] and arms[1]) being traced beside the frame")
    v.add_argument("--distance", type=float, default=V.distance,
                   help="camera distance in body lengths (default %(default)s)")
    v.add_argument("--fixed-camera", action="store_true",
                   help="keep the camera on the start position instead of following the centroid")
    v.add_argument("--no-text", action="store_true", help="no text overlay")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from ..outputs import video  # light: mujoco is imported after the GL backend is chosen
    from .common import run_settings, swimmer_from_args
    from ..errors import ParameterError
    from ..progress import Progress

    kind = kind_of(args)
    bead = kind in ("file", "passive-arm")
    prescribed = kind == "prescribed"
    if bead:
        from .common import bead_from_args
        from .simulate import bead_settings

        spec, eps, echoed = bead_from_args(args, kind)
    else:
        params, forcing, eps = swimmer_from_args(args)
    if not (math.isfinite(args.periods) and args.periods > 0):
        raise ParameterError(f"--periods {args.periods}: need a positive number of periods")
    fpp = args.frames_per_period
    if args.duration is not None:
        fpp = video.VideoSettings.frames_per_period_for(args.duration, args.periods, args.fps)
    settings = video.VideoSettings(
        width=args.width, height=args.height, fps=args.fps,
        frames_per_period=video.VideoSettings.frames_per_period if fpp is None else fpp,
        panel=args.panel, distance=args.distance, text=not args.no_text,
        follow=not args.fixed_camera)
    if bead:
        sim = bead_settings(args, spec, extrapolation="none")   # one run at finite St, checked now
        if settings.panel and len(spec.arms) < 2:
            raise ParameterError("--panel draws the loop of the lengths of arms[0] and arms[1]: "
                                 "this swimmer has one arm; drop --panel")
    else:
        sim = run_settings(args, extrapolation="none")
    backend = video.gl_backend()
    # The settings as the run uses them (mobility of the file, rest-length split, drag factor,
    # force path resolved) are what the output reports.
    if bead:
        sw, orbit, sim = video.bead_swimmer(spec, eps, settings=sim)
    else:
        sw, orbit, sim = video.swimmer(params, forcing, eps, settings=sim)
    nframes = settings.frame_count(args.periods)
    with Progress(nframes, "render", enabled=not (args.json or args.no_progress)) as bar:
        info = video.render_to_file(sw, args.periods, args.out, orbit=orbit, start=sim.start,
                                    settings=settings, progress=bar)
    if bead:
        return _bead_report(args, info, sw, spec, eps, echoed, sim, settings, backend)
    extra = dict(out=str(info.path), frames=info.frames, width=info.width, height=info.height,
                 fps=info.fps, seconds=info.seconds, periods=info.periods,
                 frames_per_period=info.frames_per_period, delta_x_total=info.delta_x_total,
                 delta_x_per_period=info.delta_x_total / info.periods, eps=eps,
                 mobility=sim.mobility, stokes_number=sw.stokes_number, timestep=sw.timestep,
                 gl_backend=backend, native=info.force_path == "plugin",
                 force_path=info.force_path, wall_s=info.wall_s,
                 run_settings=sim.as_dict(), video_settings=dataclasses.asdict(settings))
    if prescribed:
        out = {"variant": "prescribed", "omega": args.omega, "stroke": params.as_dict(), **extra}
    else:
        out = echo(args, params, forcing, **extra)
    what = "frame" if info.frames == 1 else f"{info.frames} frames, {info.seconds:.1f} s at {info.fps} fps"
    lines = [f"wrote {info.path} ({what}, {info.width}x{info.height})",
             f"  {sw.variant}, {info.periods:g} periods at {info.frames_per_period} frames a period, "
             f"eps={eps:g}, St={sw.stokes_number:g}, dt={sw.timestep:.4g}, "
             f"{'engine plugin' if info.force_path == 'plugin' else 'Python'} force, {backend} rendering, {info.wall_s:.1f} s",
             f"  centroid moved {info.delta_x_total:+.5f} body lengths "
             f"({info.delta_x_total / info.periods:+.3e} a period, one run at finite St)"]
    emit(out, args.json, lines)
    return 0


def _bead_report(args, info, sw, spec, eps, echoed, sim, settings, backend) -> int:
    """What render prints for a bead swimmer: the file, the video and how far it moved."""
    import numpy as np

    moved = np.asarray(info.displacement_total)
    distance = float(np.linalg.norm(moved))
    out = {**echoed, "out": str(info.path), "frames": info.frames, "width": info.width,
           "height": info.height, "fps": info.fps, "seconds": info.seconds,
           "periods": info.periods, "frames_per_period": info.frames_per_period,
           "displacement_total": list(info.displacement_total), "distance_total": distance,
           "angle_total": info.angle_total, "delta_x_total": info.delta_x_total,
           "distance_per_period": distance / info.periods,
           "stokes_number": sw.stokes_number, "timestep": sw.timestep, "gl_backend": backend,
           "force_path": info.force_path, "integrator": sw.integrator, "wall_s": info.wall_s,
           "run_settings": sim.as_dict(), "video_settings": dataclasses.asdict(settings)}
    what = "frame" if info.frames == 1 else f"{info.frames} frames, {info.seconds:.1f} s at {info.fps} fps"
    name = spec.name
    lines = [f"wrote {info.path} ({what}, {info.width}x{info.height})",
             f"  {name}, {info.periods:g} periods at {info.frames_per_period} frames a period"
             + (f", eps={eps:g}" if eps is not None else "") + f", St={sw.stokes_number:g}, "
             f"dt={sw.timestep:.4g}, {'engine plugin' if info.force_path == 'plugin' else 'Python'} "
             f"force, {backend} rendering, {info.wall_s:.1f} s",
             f"  centroid moved ({', '.join(f'{v:+.5f}' for v in moved)}) body lengths, "
             f"|d| = {distance:.5f}; turned {math.degrees(info.angle_total):.3f} degrees "
             "(one run at finite St)"]
    emit(out, args.json, lines)
    return 0

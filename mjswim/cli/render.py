"""``mjswim render``: an off-screen video (or one frame) of the MuJoCo swimmer.

Thin: parse, call :mod:`mjswim.outputs.video`, print a summary or ``--json``.  The OpenGL backend is
chosen before mujoco is imported (``MUJOCO_GL=egl`` unless the user set it, else OSMesa).
"""

from __future__ import annotations

import dataclasses
import math

from .common import add_eps_argument, emit, int_at_least, output_file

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
                    "fits many periods in a few seconds (--every-periods K: a frame every K-th "
                    "period, for long runs). Starts on the overdamped periodic orbit, as simulate "
                    "does, or (--trajectory; always for a file of several swimmers or above a "
                    "wall) from the file's own state, as trajectory does; above a wall the wall "
                    "z = 0 is drawn as a floor and the camera looks down on it. Every arm is "
                    "drawn between its sphere centres (bar: prescribed; zigzag: spring; bar then zigzag: muscle); the swimmer is seen "
                    "along the normal of the best-fit plane of its positions (a collinear swimmer "
                    "from the side, with the trace in time below it; otherwise the centroid's "
                    "path and dots where the sphere centres started).")
    add_eps_argument(p, help="amplitude of the active tension sigma, > 0 (muscle variants and "
                             "swimmer files with a muscle: required)")
    p.add_argument("--periods", type=float, default=V.periods,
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
    tl.add_argument("--every-periods", type=int_at_least(2), metavar="K", dest="every_periods",
                    help="a long run's time-lapse: one frame every K-th period, at the same phase "
                         "of the stroke (t* = 2 pi k K), so that only the net motion shows")
    p.add_argument("--trajectory", action="store_true",
                   help="start from the file's own state (its positions, muscles at zero "
                        "tension), as mjswim trajectory does, instead of the periodic orbit: the "
                        "only start for a file of several swimmers or a swimmer above a wall, "
                        "which have no periodic orbit (taken there without asking)")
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
    from .common import case_from_args, run_settings
    from ..errors import ParameterError
    from ..progress import Progress

    case = case_from_args(args)
    if not (math.isfinite(args.periods) and args.periods > 0):
        raise ParameterError(f"--periods {args.periods}: need a positive number of periods")
    fpp = args.frames_per_period
    if args.duration is not None:
        fpp = video.VideoSettings.frames_per_period_for(args.duration, args.periods, args.fps)
    if args.every_periods is not None:
        fpp = 1
    settings = video.VideoSettings(
        width=args.width, height=args.height, fps=args.fps,
        frames_per_period=video.VideoSettings.frames_per_period if fpp is None else fpp,
        period_stride=args.every_periods or 1,
        panel=args.panel, distance=args.distance, text=not args.no_text,
        follow=not args.fixed_camera)
    if settings.panel and len(case.spec.arms) < 2:
        raise ParameterError("--panel draws the loop of the lengths of arms[0] and arms[1]: "
                             "this swimmer has one arm; drop --panel")
    from ..settings import WALL_MOBILITIES

    spec = case.spec
    no_orbit = spec.mobility in WALL_MOBILITIES or len(spec.groups) > 1
    from_file = args.trajectory or no_orbit
    if from_file and args.from_rest:
        raise ParameterError("give --from-rest or --trajectory, not both" if args.trajectory else
                             "--from-rest: this file has no periodic orbit (several swimmers or a "
                             "wall); it starts from its own state, as mjswim trajectory does")
    sim = run_settings(args, case=case, extrapolation="none")   # one run at finite St, checked now
    backend = video.gl_backend()
    from ..simulate import swimmer_model

    if from_file:
        # the overdamped run from the file's state: where the run starts and what it is sized on
        from ..engine.trajectory import file_start

        _, reference_orbit = file_start(spec, case.eps, int(math.ceil(args.periods)))
    else:
        reference_orbit = case.reference_orbit()
    # The settings as the run uses them (mobility, rest-length split, drag factor, force path
    # resolved) are what the output reports.
    sw, orbit, sim = swimmer_model(spec, case.eps, settings=sim, orbit=reference_orbit)
    nframes = settings.frame_count(args.periods)
    with Progress(nframes, "render", enabled=not (args.json or args.no_progress)) as bar:
        info = video.render_to_file(sw, args.periods, args.out, orbit=orbit, start=sim.start,
                                    settings=settings, progress=bar)
    import numpy as np

    moved = np.asarray(info.displacement_total, float)
    distance = float(np.linalg.norm(moved))
    out = {**case.echo(), "out": str(info.path), "frames": info.frames, "width": info.width,
           "height": info.height, "fps": info.fps, "seconds": info.seconds,
           "periods": info.periods, "frames_per_period": info.frames_per_period,
           "displacement_total": moved.tolist(), "distance_total": distance,
           "angle_total": info.angle_total, "delta_x_total": info.delta_x_total,
           "distance_per_period": distance / info.periods,
           "delta_x_per_period": (None if info.delta_x_total is None
                                  else info.delta_x_total / info.periods),
           "stokes_number": sw.stokes_number, "timestep": sw.timestep, "layout": sw.layout,
           "integrator": sw.integrator, "gl_backend": backend, "force_path": info.force_path,
           "wall_s": info.wall_s, "settings": sim.as_dict(),
           "video_settings": dataclasses.asdict(settings),
           "start": "file" if from_file else sim.start,
           "wall": spec.mobility in WALL_MOBILITIES}
    what = "frame" if info.frames == 1 else f"{info.frames} frames, {info.seconds:.1f} s at {info.fps} fps"
    eps = f", eps={case.eps:g}" if case.eps is not None else ""
    if info.delta_x_total is not None:
        motion = (f"  centroid moved {info.delta_x_total:+.5f} body lengths along x "
                  f"({info.delta_x_total / info.periods:+.3e} a period, one run at finite St)")
    else:
        motion = (f"  centroid moved ({', '.join(f'{v:+.5f}' for v in moved)}) body lengths, "
                  f"|d| = {distance:.5f}; turned {math.degrees(info.angle_total):.3f} degrees "
                  "(one run at finite St)")
    rate = (f"a frame every {settings.period_stride} periods" if settings.period_stride > 1
            else f"{info.frames_per_period} frames a period")
    lines = [f"wrote {info.path} ({what}, {info.width}x{info.height})",
             f"  {case.label}, {info.periods:g} periods at {rate}"
             f"{eps}, St={sw.stokes_number:g}, dt={sw.timestep:.4g}, "
             f"{'engine plugin' if info.force_path == 'plugin' else 'Python'} force, {backend} "
             f"rendering, {info.wall_s:.1f} s",
             motion]
    emit(out, args.json, lines)
    return 0

"""``mjswim render``: an off-screen video (or one frame) of the MuJoCo swimmer.

Thin: parse, call :mod:`mjswim.video`, print a summary or ``--json``.  The OpenGL backend is
chosen before mujoco is imported (``MUJOCO_GL=egl`` unless the user set it, else OSMesa).
"""

from __future__ import annotations

from .cli_common import (MUJOCO_VARIANTS, add_mujoco_arguments, add_params_arguments,
                         add_stroke_arguments, echo, emit)


def add_parser(subparsers, common_parents=()):
    p = subparsers.add_parser(
        "render", parents=list(common_parents),
        help="off-screen video (.mp4, .gif) or one frame (.png) of the MuJoCo swimmer",
        description="Render the MuJoCo multibody swimmer headless (EGL, else OSMesa; MUJOCO_GL "
                    "overrides) to an MP4 or GIF, or its last frame to a PNG. The camera follows "
                    "the centroid; arms are coloured by tension (red pulls, blue pushes); a post "
                    "marks the start, and the centroid's trace runs down from it in time, so its "
                    "slope is the net motion. A time-lapse of --frames-per-period frames a period "
                    "fits many periods in a few seconds. Starts on the reduced model's periodic "
                    "orbit, as simulate does.")
    add_params_arguments(p, variants=MUJOCO_VARIANTS)
    add_stroke_arguments(p)
    p.add_argument("--eps", type=float, help="amplitude of the active tension sigma (muscle variants: required)")
    p.add_argument("--periods", type=float, default=6,
                   help="periods to show (default %(default)s; may be fractional, e.g. 20.25 to "
                        "end a quarter into a stroke)")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="output: .mp4 (H.264), .gif, or .png (the last frame only)")
    v = p.add_argument_group("VIDEO")
    v.add_argument("--width", type=int, default=640, help="frame width in pixels, even (default %(default)s)")
    v.add_argument("--height", type=int, default=480, help="frame height in pixels, even (default %(default)s)")
    v.add_argument("--fps", type=int, default=30, help="frames per second of video (default %(default)s)")
    tl = v.add_mutually_exclusive_group()
    tl.add_argument("--frames-per-period", type=int, dest="frames_per_period",
                    help="time-lapse: frames per period of the stroke (default 48, i.e. 1.6 s a "
                         "period at 30 fps)")
    tl.add_argument("--duration", type=float, metavar="SECONDS",
                    help="make the whole video last about this long (sets --frames-per-period)")
    v.add_argument("--panel", action="store_true",
                   help="show the shape loop (Lambda1, Lambda2) being traced beside the frame")
    v.add_argument("--distance", type=float, default=1.45,
                   help="camera distance in body lengths (default %(default)s)")
    v.add_argument("--fixed-camera", action="store_true",
                   help="keep the camera on the start position instead of following the centroid")
    v.add_argument("--no-text", action="store_true", help="no text overlay")
    s = p.add_argument_group("SIMULATION")
    add_mujoco_arguments(s, extrapolated=False)
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from . import video  # light: mujoco is imported after the GL backend is chosen

    backend = video.gl_backend()
    from .cli_common import swimmer_from_args
    from .params import ParameterError
    from .progress import Progress

    prescribed = args.variant == "prescribed"
    params, forcing, eps = swimmer_from_args(args)
    if not args.periods > 0:
        raise ParameterError(f"--periods {args.periods}: need a positive number of periods")
    fpp = args.frames_per_period
    if args.duration is not None:
        fpp = video.VideoSettings.frames_per_period_for(args.duration, args.periods, args.fps)
    settings = video.VideoSettings(width=args.width, height=args.height, fps=args.fps,
                                   frames_per_period=48 if fpp is None else fpp, panel=args.panel,
                                   distance=args.distance, text=not args.no_text,
                                   follow=not args.fixed_camera)
    sw, orbit = video.swimmer(params, forcing, eps, mobility=args.mobility,
                              stokes_number=args.stokes_number, timestep=args.dt,
                              ce_fraction=args.ce_fraction,
                              force_path="python" if args.python else None)
    nframes = settings.frame_count(args.periods)
    with Progress(nframes, "render", enabled=not (args.json or args.no_progress)) as bar:
        info = video.render_to_file(sw, args.periods, args.out, orbit=orbit,
                                    start="rest" if args.from_rest else "orbit", settings=settings,
                                    progress=bar)
    extra = dict(out=str(info.path), frames=info.frames, width=info.width, height=info.height,
                 fps=info.fps, seconds=info.seconds, periods=info.periods,
                 frames_per_period=info.frames_per_period, delta_x_total=info.delta_x_total,
                 delta_x_per_period=info.delta_x_total / info.periods, eps=eps,
                 mobility=args.mobility, stokes_number=sw.stokes_number, timestep=sw.timestep,
                 gl_backend=backend, native=info.force_path == "plugin",
                 force_path=info.force_path, wall_s=info.wall_s)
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

"""``mjswim view``: the MuJoCo swimmer in MuJoCo's interactive viewer, or as an MJCF file.

The swimmer is built as the first run of ``mjswim simulate`` builds it (parameters, rest-length
split, implicit drag, engine plugins configured for it) and opened in ``mujoco.viewer`` on the
overdamped periodic orbit (the reduced model's for the paper's muscle swimmers, the bead
model's otherwise); ``--save-xml`` writes it as a self-contained MJCF file instead, with that
start state as its keyframe ``start``, which ``python -m mujoco.viewer --mjcf FILE`` opens with
its hydrodynamics (mjswim registers its plugin library with MuJoCo whenever mujoco is imported
where mjswim is installed).
"""

from __future__ import annotations

from .common import add_eps_argument, emit, output_file

#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"view": "open the MuJoCo swimmer in MuJoCo's viewer (needs a display), or --save-xml it"}


def add_parser(subparsers, parents):
    P = parents
    p = subparsers.add_parser(
        "view", parents=[P.variant_mujoco, P.params, P.forcing, P.stroke, P.swimmer, P.mobility,
                         P.mujoco_run, P.json],
        help=COMMANDS["view"], description=__doc__.split("\n\n", 1)[1].replace("``", ""))
    add_eps_argument(p, help="amplitude of the active tension sigma, > 0 (muscle variants and "
                             "swimmer files with a muscle: required)")
    p.add_argument("--save-xml", metavar="FILE.xml", dest="save_xml", type=output_file(".xml"),
                   help="write the swimmer as an MJCF file instead of opening the viewer")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    import os

    from .common import case_from_args, run_settings
    from ..errors import ParameterError

    if args.python:
        raise ParameterError("--python does not apply to view: the viewer runs the model's engine "
                             "plugins (the pure-Python force needs mjswim's own stepping loop)")
    if not args.save_xml and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ParameterError("mjswim view needs a display (DISPLAY is not set); use --save-xml FILE "
                             "and open it where there is one with: python -m mujoco.viewer --mjcf FILE")
    case = case_from_args(args)
    settings = run_settings(args, force_path="plugin", case=case)
    from ..engine.swimmer import start_state
    from ..simulate import swimmer_model

    sw, orbit, settings = swimmer_model(case.spec, case.eps, settings=settings,
                                        orbit=case.reference_orbit())
    import mujoco

    data = mujoco.MjData(sw.model)
    start_state(sw, data, orbit, settings.start)
    if args.save_xml:
        from pathlib import Path

        from ..engine.builder import with_keyframe
        from ..files import write_text

        path = Path(args.save_xml)
        write_text(path, with_keyframe(sw, data, "start"))
        emit({"out": str(path), **case.echo(), "keyframe": "start",
              "settings": settings.as_dict()}, args.json,
             [f"wrote {path} (keyframe 'start': the state the viewer opens on): open it with  "
              f"python -m mujoco.viewer --mjcf {path}"])
        return 0
    import mujoco.viewer

    mujoco.viewer.launch(sw.model, data)
    return 0

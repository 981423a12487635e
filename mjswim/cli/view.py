"""``mjswim view``: the MuJoCo swimmer in MuJoCo's interactive viewer, or as an MJCF file.

The swimmer is built as the first run of ``mjswim simulate`` builds it (parameters, rest-length
split, implicit drag, engine plugins configured for it) and opened in ``mujoco.viewer`` on the
reduced model's periodic orbit; ``--save-xml`` writes it as a self-contained MJCF file instead,
which ``python -m mujoco.viewer --mjcf FILE`` opens with its hydrodynamics (mjswim registers
its plugin library with MuJoCo whenever mujoco is imported where mjswim is installed).
``--swimmer FILE`` (and ``--variant passive-arm``) builds the bead swimmer of a swimmer file as
``mjswim simulate --swimmer`` builds its first run, on the overdamped orbit.
"""

from __future__ import annotations

from .common import add_eps_argument, emit, kind_of, output_file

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

    from .. import simulate
    from .common import run_settings, swimmer_from_args
    from ..errors import ParameterError

    if args.python:
        raise ParameterError("--python does not apply to view: the viewer runs the model's engine "
                             "plugins (the pure-Python force needs mjswim's own stepping loop)")
    if not args.save_xml and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ParameterError("mjswim view needs a display (DISPLAY is not set); use --save-xml FILE "
                             "and open it where there is one with: python -m mujoco.viewer --mjcf FILE")
    kind = kind_of(args)
    bead = kind in ("file", "passive-arm")
    if bead:
        from .common import bead_from_args
        from .simulate import bead_settings

        spec, eps, echoed = bead_from_args(args, kind)
        from ..engine import bead_multibody

        sw, orbit, settings = bead_multibody.swimmer_model(
            spec, eps, settings=bead_settings(args, spec, force_path="plugin"))
        what = {**echoed, "variant": echoed.get("variant", "swimmer")}
    else:
        params, forcing, eps = swimmer_from_args(args)
        sw, orbit, settings = simulate.swimmer(params, forcing, eps,
                                               settings=run_settings(args, force_path="plugin"))
        what = {"variant": sw.variant}
    if args.save_xml:
        from pathlib import Path

        from ..files import write_text

        path = Path(args.save_xml)
        write_text(path, sw.spec.to_xml())
        emit({"out": str(path), **what, "settings": settings.as_dict()}, args.json,
             [f"wrote {path}: open it with  python -m mujoco.viewer --mjcf {path}"])
        return 0
    import mujoco
    import mujoco.viewer

    data = mujoco.MjData(sw.model)
    if bead:
        bead_multibody.start_state(sw, data, orbit)
    else:
        simulate.start_state(sw, data, settings.start, orbit)
    mujoco.viewer.launch(sw.model, data)
    return 0

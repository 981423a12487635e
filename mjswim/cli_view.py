"""``mjswim view``: the MuJoCo swimmer in MuJoCo's interactive viewer, or as an MJCF file.

The swimmer is built as the first run of ``mjswim simulate`` builds it (parameters, rest-length
split, implicit drag, engine plugins configured for it) and opened in ``mujoco.viewer`` on the
reduced model's periodic orbit; ``--save-xml`` writes it as a self-contained MJCF file instead,
which ``python -m mujoco.viewer --mjcf FILE`` opens with its hydrodynamics (mjswim registers
its plugin library with MuJoCo whenever mujoco is imported where mjswim is installed).
"""

from __future__ import annotations

from .cli_common import (MUJOCO_VARIANTS, add_mujoco_arguments, add_params_arguments,
                         add_stroke_arguments, emit)


def add_parser(subparsers, common_parents=()):
    p = subparsers.add_parser(
        "view", parents=list(common_parents),
        help="open the MuJoCo swimmer in MuJoCo's viewer (needs a display), or --save-xml it",
        description=__doc__.split("\n\n", 1)[1].replace("``", ""))
    add_params_arguments(p, variants=MUJOCO_VARIANTS)
    add_stroke_arguments(p)
    p.add_argument("--eps", type=float, help="amplitude of the active tension sigma (muscle variants: required)")
    add_mujoco_arguments(p, extrapolated=False)
    p.add_argument("--save-xml", metavar="FILE.xml", dest="save_xml",
                   help="write the swimmer as an MJCF file instead of opening the viewer")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    import os

    from . import simulate
    from .cli_common import swimmer_from_args
    from .params import ParameterError

    if args.python:
        raise ParameterError("--python does not apply to view: the viewer runs the model's engine "
                             "plugins (the pure-Python force needs mjswim's own stepping loop)")
    if not args.save_xml and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ParameterError("mjswim view needs a display (DISPLAY is not set); use --save-xml FILE "
                             "and open it where there is one with: python -m mujoco.viewer --mjcf FILE")
    params, forcing, eps = swimmer_from_args(args)
    sw, orbit, settings = simulate.swimmer(
        params, forcing, eps, mobility=args.mobility, stokes_number=args.stokes_number,
        timestep=args.dt, ce_fraction=args.ce_fraction, force_path="plugin")
    if args.save_xml:
        from pathlib import Path

        path = Path(args.save_xml)
        path.write_text(sw.spec.to_xml())
        emit({"out": str(path), "variant": sw.variant, "settings": settings.as_dict()}, args.json,
             [f"wrote {path}: open it with  python -m mujoco.viewer --mjcf {path}"])
        return 0
    import mujoco
    import mujoco.viewer

    data = mujoco.MjData(sw.model)
    simulate.start_state(sw, data, "rest" if args.from_rest else settings.start, orbit)
    mujoco.viewer.launch(sw.model, data)
    return 0

"""``mjswim``: the command line.  Thin: parse, call the library, print a table or JSON.

Adding a command: a module ``mjswim/cli/NAME.py`` listed in :data:`PLUGGED`, with ``COMMANDS`` (its
command names and one-line helps), ``add_parser(subparsers, parents)`` (each subparser built
from the shared parents of :func:`mjswim.cli.common.parents`, with ``help=COMMANDS[name]``;
``func`` set, else ``run`` is used) and ``run(args)``.  Adding an option several commands
share: put it in one parent parser in :mod:`mjswim.cli.common`.  Only the command being run has
its parser built in full (:func:`build_parser`), so a command's settings are read only when it
runs and ``mjswim --help`` imports nothing heavy.  :func:`main` turns the package's own errors
(:class:`mjswim.errors.MjswimError`) into one line on stderr and exit status 2; anything else
is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .common import Parser, parents

DESCRIPTION = """\
Three-sphere low-Reynolds-number swimmer with Hill-type muscle arms (Montino & DeSimone),
checked three ways: the leading-order theory in eps, the paper's reduced ODE model, and a
MuJoCo multibody model. Defaults are the paper's Table 1 (two-muscle) and Table 2
(muscle-spring); --variant passive-arm is the 2015 swimmer (a passive spring arm and a
prescribed one), and --swimmer NAME|FILE any bead swimmer described by a swimmer file (spheres
free in 3D, prescribed, spring and muscle arms). All quantities are dimensionless as in the
paper: lengths in body lengths l, time t* = omega t (period 2 pi), tensions in mu omega l^2,
work in mu omega l^3.
"""

#: The modules of the commands (COMMANDS, add_parser(subparsers, parents), run(args)), in the
#: order ``mjswim --help`` lists them.
PLUGGED = ("crosscheck", "theory", "ode", "optimize", "simulate", "trajectory", "render", "sweep",
           "view")


def _command_modules():
    """The PLUGGED command modules that are installed."""
    for name in PLUGGED:
        try:
            yield importlib.import_module(f".{name}", __package__)
        except ModuleNotFoundError as err:
            if err.name != f"{__package__}.{name}":
                raise


def build_parser(command: str | None = None) -> Parser:
    """The ``mjswim`` parser.  ``command``: build only that command's parser in full (the
    others get their name and one-line help, all ``mjswim --help`` needs, so that starting a
    command reads no other command's settings); None: every parser in full."""
    parser = Parser(prog="mjswim", description=DESCRIPTION,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    P = None
    for module in _command_modules():
        if command is None or command in module.COMMANDS:
            P = P or parents()
            module.add_parser(sub, P)
            for name in module.COMMANDS:
                if sub.choices[name].get_default("func") is None:
                    sub.choices[name].set_defaults(func=module.run)
        else:
            for name, text in module.COMMANDS.items():
                sub.add_parser(name, help=text, add_help=False)
    parser.commands = sub.choices
    return parser


def _one_line(err: BaseException) -> str:
    return "; ".join(line.strip() for line in str(err).splitlines() if line.strip())


def _stdout_closed() -> bool:
    """True if stdout is a pipe whose reader has gone (``mjswim ... | head``)."""
    import select

    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))
    except (AttributeError, OSError, ValueError):
        return False


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(next((a for a in argv if not a.startswith("-")), ""))
    args, extra = parser.parse_known_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    if extra:
        parser.commands[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    from ..errors import MjswimError
    from ..files import terminate_as_interrupt

    try:
        with terminate_as_interrupt():
            return int(args.func(args) or 0)
    except MjswimError as err:
        print(f"mjswim {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\nmjswim {args.command}: interrupted (no file was left half-written)",
              file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _stdout_closed():
            raise
        # The reader of stdout went away: stop quietly (Python's recipe, docs of SIGPIPE).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())

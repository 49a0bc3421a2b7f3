"""The ``homing`` command line: a table from command to handler module, one error type caught once.

Each handler module defines ``add_arguments(parser)`` and ``run(args) -> int`` and keeps its heavy
imports inside ``run`` so that ``homing --help`` stays fast. Results go to stdout; progress and
chatter to stderr. Errors are ``homing: message`` with exit status 2 (bad input) or 1 (device/link).
"""

import argparse
import importlib
import os
import sys

from omnihoming import __version__
from omnihoming.errors import EXIT_BAD_INPUT, HomingError

# command -> (handler module, one-line help). Order is the order of `homing --help`.
COMMANDS = {
    "board": ("omnihoming.commands.board", "start a virtual board; print its device path"),
    "flash": ("omnihoming.commands.flash", "compile and copy the firmware to the board"),
    "info": ("omnihoming.commands.info", "firmware/protocol version, board geometry, status"),
    "scan": ("omnihoming.commands.scan", "one 360-degree scan into an omniscan/1 file"),
    "solve": ("omnihoming.commands.solve", "homing vector between two scan files"),
    "record": ("omnihoming.commands.record", "scan and store the current place under NAME"),
    "where": ("omnihoming.commands.where", "scan and report the vector to place NAME"),
    "go": ("omnihoming.commands.go", "scan, solve and move until at place NAME"),
    "route": ("omnihoming.commands.route", "home through a chain of places"),
    "locate": ("omnihoming.commands.locate", "which recorded place is near here, at any heading"),
    "places": ("omnihoming.commands.places", "list or delete stored places"),
    "pose": ("omnihoming.commands.pose", "read or set the virtual robot's position"),
    "decode": ("omnihoming.commands.decode", "decode a raw byte capture of the link"),
    "bench": ("omnihoming.commands.bench", "performance and accuracy figures, peers in the same run"),
    "demo": ("omnihoming.commands.demo", "the whole job on a virtual board, with pictures"),
}


def _load(command):
    module_name = COMMANDS[command][0]
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise
        raise HomingError("'%s' is not part of this build yet" % command, EXIT_BAD_INPUT) from None


def build_parser(command=None):
    parser = argparse.ArgumentParser(
        prog="homing",
        description="Local homing with an omnidirectional scanner (sonar + line sensor) and fuzzy fusion.",
        epilog="Run 'homing COMMAND --help' for a command's options.",
    )
    parser.add_argument("--version", action="version", version="omnihoming %s" % __version__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            _load(name).add_arguments(p)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    try:
        if command not in COMMANDS:
            command = None
        parser = build_parser(command)
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        handler = _load(args.command)
        return int(handler.run(args) or 0)
    except HomingError as exc:
        print("homing: %s" % exc, file=sys.stderr)
        return exc.status
    except KeyboardInterrupt:
        print("homing: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug: say so plainly, keep the traceback for HOMING_DEBUG=1
        if os.environ.get("HOMING_DEBUG"):
            raise
        print("homing: internal error: %s: %s (set HOMING_DEBUG=1 for details)"
              % (type(exc).__name__, exc), file=sys.stderr)
        return 70


if __name__ == "__main__":
    raise SystemExit(main())

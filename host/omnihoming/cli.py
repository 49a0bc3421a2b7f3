"""The ``homing`` command line: a table from command to handler module, one error type caught once.

Each handler module defines ``add_arguments(parser)`` and ``run(args) -> int`` and keeps its heavy
imports inside ``run`` so that ``homing --help`` stays fast. Results go to stdout; progress and
chatter to stderr. Errors are ``homing: message`` with one of the statuses of
``errors.EXIT_STATUSES``; :func:`main` is the one guard that turns every failure a user can cause
(an OSError, a place-library error, an output that cannot be written, a signal) into one of them
with the real cause named. Only a bug ends in "internal error" (status 70).
"""

import argparse
import importlib
import os
import signal
import sys

from omnihoming import __version__
from omnihoming.errors import (EXIT_BAD_INPUT, EXIT_INTERRUPTED, HomingError, OutputError,
                               describe_os_error, error_for_os_error, exit_status_text)

# command -> (handler module, one-line help). Order is the order of `homing --help`.
COMMANDS = {
    "board": ("omnihoming.commands.board", "start a virtual board; print its device path"),
    "flash": ("omnihoming.commands.flash", "compile and copy the firmware to the board"),
    "info": ("omnihoming.commands.info", "firmware/protocol version, board geometry, status"),
    "selftest": ("omnihoming.commands.selftest", "the board checks itself without a rig: a report to paste"),
    "scan": ("omnihoming.commands.scan", "one 360-degree scan into an omniscan/1 file"),
    "solve": ("omnihoming.commands.solve", "homing vector between two scan files"),
    "record": ("omnihoming.commands.record", "scan and store the current place under NAME"),
    "where": ("omnihoming.commands.where", "scan and report the vector to place NAME"),
    "go": ("omnihoming.commands.go", "scan, solve and move until at place NAME"),
    "route": ("omnihoming.commands.route", "home through a chain of places"),
    "locate": ("omnihoming.commands.locate", "which recorded place is near here, at any heading"),
    "places": ("omnihoming.commands.places", "list or delete stored places"),
    "pose": ("omnihoming.commands.pose", "read or set the virtual robot's position"),
    "world": ("omnihoming.commands.world", "write a changed copy of a virtual world (people, furniture, light)"),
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
        epilog="Run 'homing COMMAND --help' for a command's options.\n\nexit status:\n"
               + exit_status_text(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version="omnihoming %s" % __version__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            _load(name).add_arguments(p)
    return parser


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP, handled as Ctrl-C is: every ``finally`` runs (a scan is stopped on the
    board, a temporary virtual board is removed), then exit status 130."""

    def __init__(self, signame):
        super().__init__(signame)
        self.signame = signame


def _raise_interrupted(signum, _frame):
    raise Interrupted(signal.Signals(signum).name)


class _CheckedStdout:
    """sys.stdout whose write errors (a closed pipe, a full disk, /dev/full) are OutputError naming
    standard output, wherever in a command they happen."""

    def __init__(self, stream):
        self._stream = stream

    def _guard(self, method, *args):
        try:
            return method(*args)
        except OSError as exc:
            raise OutputError("cannot write standard output: %s" % describe_os_error(exc)) from None

    def write(self, text):
        return self._guard(self._stream.write, text)

    def writelines(self, lines):
        return self._guard(self._stream.writelines, lines)

    def flush(self):
        return self._guard(self._stream.flush)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _silence_stdout():
    """After an output error: point fd 1 at /dev/null so that the interpreter's last flush of what
    is still buffered cannot fail a second time (and print a traceback)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.__stdout__.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _report(message):
    try:
        print("homing: %s" % message, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr itself is gone: the status still says it
        pass


def main(argv=None):
    """Run one ``homing`` command; its exit status (one of ``errors.EXIT_STATUSES``, or 70 for a
    bug)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    previous = {}
    stdout = sys.stdout
    if sys.stdout is not None and not isinstance(sys.stdout, _CheckedStdout):
        sys.stdout = _CheckedStdout(sys.stdout)
    try:
        for sig in (signal.SIGTERM, signal.SIGHUP):
            try:
                previous[sig] = signal.signal(sig, _raise_interrupted)
            except ValueError:  # not the main thread (an embedding caller): leave signals alone
                pass
        try:
            if command not in COMMANDS:
                command = None
            parser = build_parser(command)
            args = parser.parse_args(argv)
            if args.command is None:
                parser.print_help(sys.stderr)
                return EXIT_BAD_INPUT
            handler = _load(args.command)
            status = int(handler.run(args) or 0)
            sys.stdout.flush()  # a result that cannot be written is an error, not a success
            return status
        except OSError as exc:
            raise error_for_os_error(exc) from None
        except Exception as exc:
            if type(exc).__module__ == "sqlite3":
                raise HomingError("the place library failed: %s" % exc, EXIT_BAD_INPUT) from None
            raise
    except HomingError as exc:
        if isinstance(exc, OutputError):
            _silence_stdout()
        _report(exc)
        return exc.status
    except KeyboardInterrupt as exc:
        _report("interrupted" + (" (%s)" % exc.signame if isinstance(exc, Interrupted) else ""))
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: say so plainly, keep the traceback for HOMING_DEBUG=1
        if os.environ.get("HOMING_DEBUG"):
            raise
        _report("internal error: %s: %s (set HOMING_DEBUG=1 for details)" % (type(exc).__name__, exc))
        return 70
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        sys.stdout = stdout


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``homing`` command line: a table from command to handler module, one error type caught once.

Each handler module defines ``add_arguments(parser)`` and ``run(args) -> int`` and imports the
project's modules at its top, like every module (docs/ARCHITECTURE.md; a slow third-party library,
matplotlib, is imported where it is used). ``homing --help`` stays fast because this table names
modules and :func:`main` imports only the one whose command runs. Results go to stdout; progress and
chatter to stderr. Errors are ``homing: message`` with one of the statuses of
``errors.EXIT_STATUSES``; :func:`main` is the one guard that turns every failure a user can cause
(an OSError, a place-library error, an output that cannot be written, a signal) into one of them
with the real cause named. Only a bug ends in "internal error" (status 70).
"""

import argparse
import importlib
import os
import re
import signal
import sys

from omnihoming import __version__, progress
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

#: command -> examples shown at the end of its ``--help`` (a test parses every one).
EXAMPLES = {
    "board": ["homing board", "homing board --pose 2306,2098,90 --dir ~/.cache/homing-board"],
    "flash": ["homing flash --port /dev/ttyACM0", "homing flash --port virtual --json"],
    "info": ["homing info --json", "homing info --port /dev/ttyACM0"],
    "selftest": ["homing selftest --port /dev/ttyACM0", "homing selftest --port virtual --json"],
    "scan": ["homing scan -o here.json --raw", "homing scan -o here.json --pose 2306,2098,-45"],
    "solve": ["homing solve there.json here.json --table",
              "homing solve there.json here.json --rotation 0 --json"],
    "record": ["homing record dock", "homing record --scan hall.json desk.json"],
    "where": ["homing where dock", "homing where dock --rotation 0 --json"],
    "go": ["homing go dock", "homing go dock --tolerance 30 --drive 'robot-move {turn_deg} "
                             "{distance_mm}'"],
    "route": ["homing route hall desk dock --max-steps 12"],
    "locate": ["homing locate", "homing locate --scan here.json --top 5 --json"],
    "places": ["homing places", "homing places --delete dock --json"],
    "pose": ["homing pose --set 2306,2098", "homing pose --set -500,1200,-90 --json"],
    "world": ["homing world sparse --change people --out sparse-people.json",
              "homing world my-room.json --change all --seed 7 --json"],
    "decode": ["homing decode capture.bin --json"],
    "bench": ["homing bench --quick", "homing bench --only core,locate --json"],
    "demo": ["homing demo", "homing demo -o pictures --json"],
}


def _load(command):
    module_name = COMMANDS[command][0]
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise
        raise HomingError("'%s' is not part of this build yet" % command, EXIT_BAD_INPUT) from None


class Parser(argparse.ArgumentParser):
    """argparse, with option values that begin with a minus sign taken as values: a negative
    number or list of numbers (``--set -5,-5``, ``--pose -5,-5,-90``, ``--rotation -1e1``,
    ``-inf`` to be refused as not finite) is not an option (no option of ``homing`` looks like
    one). An option still left without its value is told to use ``=``. An error is one line
    naming the option and the cause, and where the options are listed (not the whole usage)."""

    #: A minus sign, then a number (digits, a point, an exponent), or a comma-separated list of
    #: them, or inf/nan: a value, not an option.
    NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d)[\d.eE+\-,]*$|^-(inf|infinity|nan)(,.*)?$", re.I)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = self.NEGATIVE_VALUE

    def error(self, message):
        match = re.match(r"argument ([^:/ ]+)(?:/\S+)?: expected one argument$", message)
        if match:
            message += (" (a value that begins with '-' goes after '=': %s=VALUE)"
                        % match.group(1))
        self.exit(2, "%s: error: %s (see '%s --help')\n" % (self.prog, message, self.prog))

    def parse_args(self, args=None, namespace=None):
        # argparse reports an option no parser knows from the top, as "homing: error: …
        # (see 'homing --help')"; the command's own parser names the command and its help.
        parsed, extra = self.parse_known_args(args, namespace)
        if extra:
            command_parser = getattr(self, "command_parsers", {}).get(getattr(parsed, "command", None))
            (command_parser or self).error("unrecognized arguments: %s" % " ".join(extra))
        return parsed


def build_parser(command=None):
    parser = Parser(
        prog="homing",
        description="Local homing with an omnidirectional scanner (sonar + line sensor) and fuzzy fusion.",
        epilog="Run 'homing COMMAND --help' for a command's options.\n\nexit status:\n"
               + exit_status_text(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version="omnihoming %s" % __version__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    parser.command_parsers = {}
    for name, (_module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text,
                           epilog="example%s:\n%s" % ("s" if len(EXAMPLES[name]) > 1 else "",
                                                       "\n".join("  $ " + e for e in EXAMPLES[name])),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        parser.command_parsers[name] = p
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
            progress.events(getattr(args, "json", False))  # --json: progress as JSON events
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

"""The one error type the CLI catches: a message for the user and the exit status it implies.

``EXIT_STATUSES`` is the one table of the statuses a ``homing`` command can end with; the CLI's
``--help`` prints it and the README carries the same table (a test compares the two).
"""

import errno

EXIT_OK = 0
EXIT_DEVICE = 1  # the board or the link failed: vanished, silent, mismatched, bad line
EXIT_BAD_INPUT = 2  # the user's input is wrong: a malformed file, an unknown place, a bad option
EXIT_NOT_ARRIVED = 3  # go / route stopped without arriving (step limit, no answer, lost, blocked, not near)
EXIT_OUTPUT = 4  # a result could not be written: stdout or a file (disk full, read-only, closed pipe)
EXIT_DRIVE = 5  # the --drive command failed, could not run, or timed out
EXIT_INTERRUPTED = 130  # Ctrl-C, SIGTERM or SIGHUP: cleaned up, a scan stopped on the board

#: (status, meaning) in the order ``homing --help`` and the README list them.
EXIT_STATUSES = (
    (EXIT_OK, "success"),
    (EXIT_DEVICE, "the board or the link failed (vanished, silent, at the REPL, mismatched "
                  "firmware, a bad line)"),
    (EXIT_BAD_INPUT, "bad input (a bad option or number, a malformed or missing file, an unknown "
                     "place, a place library that is corrupt, busy or not writable, a virtual "
                     "board's world, heap or firmware that it cannot start with)"),
    (EXIT_NOT_ARRIVED, "go/route stopped without arriving (the step limit, no answer, lost: a "
                       "scan whose match does not support its answer, or blocked: an obstacle "
                       "in the way home; after at most `--explore N` exploratory moves), or "
                       "refused because another place is near and the one asked for is not"),
    (EXIT_OUTPUT, "a result could not be written (stdout or an output file: disk full, "
                  "read-only, a closed pipe)"),
    (EXIT_DRIVE, "the go/route --drive command failed, could not run or did not finish within "
                 "--drive-timeout"),
    (EXIT_INTERRUPTED, "interrupted by Ctrl-C, SIGTERM or SIGHUP (a scan is stopped on the board, "
                       "a temporary virtual board removed)"),
)


def exit_status_text(indent="  ", width=79):
    """The status table as plain text lines (the epilog of ``homing --help``)."""
    import textwrap

    lead = indent + "000  "
    return "\n".join(textwrap.fill(meaning, width, initial_indent="%s%3d  " % (indent, status),
                                   subsequent_indent=" " * len(lead))
                     for status, meaning in EXIT_STATUSES)


class HomingError(Exception):
    """An error to report as ``homing: <message>`` with exit status ``status``; never a traceback."""

    status = EXIT_BAD_INPUT

    def __init__(self, message, status=None):
        super().__init__(message)
        if status is not None:
            self.status = status


class BadInput(HomingError):
    """The input (a file, a name, an option) cannot be used; exit status 2."""

    status = EXIT_BAD_INPUT


class DeviceError(HomingError):
    """The board or the link failed; exit status 1."""

    status = EXIT_DEVICE


class DriveError(HomingError):
    """The robot's drive command failed, could not be run or timed out; exit status 5."""

    status = EXIT_DRIVE


class OutputError(HomingError):
    """A result could not be written (stdout, an output file); exit status 4."""

    status = EXIT_OUTPUT


#: errno values that mean "the output medium refused the bytes", not "the path is wrong".
OUTPUT_ERRNOS = frozenset(getattr(errno, name) for name in
                          ("EPIPE", "ENOSPC", "EDQUOT", "EFBIG", "EROFS", "EIO")
                          if hasattr(errno, name))


def describe_os_error(exc):
    """``"<file>: <reason>"`` for an OSError, the reason in words (never a Python repr)."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename is not None:
        return "%s: %s" % (exc.filename, reason)
    return reason


def error_for_os_error(exc, what=None):
    """The HomingError an OSError stands for: an output medium that refused the bytes is an
    ``OutputError``, anything else (a path that does not exist, is not allowed, is a directory)
    is ``BadInput``. ``what`` names the file's role, e.g. "output file"."""
    text = describe_os_error(exc)
    if what:
        text = "%s %s" % (what, text)
    cls = OutputError if exc.errno in OUTPUT_ERRNOS else BadInput
    return cls(text)

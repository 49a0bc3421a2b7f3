"""Finding a board: MicroPython boards on USB by VID/PID, the port a command uses by default, and
the first contact with a board that is still booting."""

import errno
import os
import stat
import time

from serial.tools import list_ports

from omnihoming.errors import BadInput, DeviceError
from omnihoming.link.session import ACK_TIMEOUT_S, RETRIES, Device

#: USB (VID, PID) of MicroPython's own USB CDC: the Raspberry Pi RP2040 port, and the generic
#: MicroPython ID (pyboard and ports without a vendor ID of their own).
MICROPYTHON_USB_IDS = {(0x2E8A, 0x0005), (0xF055, 0x9800), (0xF055, 0x9802)}


def find_boards():
    """Serial devices that are MicroPython boards, by USB VID/PID (``serial.tools.list_ports``)."""
    return sorted(p.device for p in list_ports.comports()
                  if p.vid is not None and (p.vid, p.pid) in MICROPYTHON_USB_IDS)


def chosen_port(port=None, plugged=True):
    """``(device or None, what named it)``: the board a command means. ``port`` (``--port``) first,
    then ``$HOMING_PORT``, then (with ``plugged``) the one MicroPython board plugged in; None means a
    fresh virtual board, which ``virtual`` in either place forces. What named it is one of
    ``"--port"``, ``"$HOMING_PORT"``, ``"plugged in"``, ``None`` (nothing did)."""
    for value, source in ((port, "--port"), (os.environ.get("HOMING_PORT") or None, "$HOMING_PORT")):
        if value is not None:
            return (None if value == "virtual" else value), source
    if not plugged:
        return None, None
    found = find_boards()
    if len(found) > 1:
        raise DeviceError("several MicroPython boards are plugged in (%s): choose one with --port "
                          "or HOMING_PORT" % ", ".join(found))
    return (found[0], "plugged in") if found else (None, None)


def default_port():
    """The board a command uses when ``--port`` is not given: ``$HOMING_PORT``, else the one
    MicroPython board plugged in, else None (a fresh virtual board). ``virtual`` forces the latter.
    """
    return chosen_port(None)[0]


#: What to try instead of a path that is no board's.
_TRY = "try `homing board` (it prints a virtual board's device path) or `--port virtual`"


def port_error(port, exc=None, source="--port"):
    """The error for a board's device path that cannot be opened, in the product's words: what
    the path is (nothing, missing, a file, a device that is not a serial line, not allowed) and
    what to try. ``exc`` is the OSError or pyserial error the opening raised, if any; ``source``
    names where the path came from (``--port``, ``$HOMING_PORT``). A path that names no serial
    device is bad input (exit 2); a device that is gone or busy is the board's failure (exit 1)."""
    shown = "%s %s" % (source, "''" if port == "" else port)
    if not port:
        return BadInput("%s: not a serial device (an empty name); %s" % (shown, _TRY))
    try:
        st = os.stat(port)
    except FileNotFoundError:
        return DeviceError("%s: no such device (unplugged, or a virtual board that has stopped?); "
                           "%s" % (shown, _TRY))
    except OSError as err:
        return DeviceError("%s: cannot be reached: %s" % (shown, err.strerror or err))
    if not stat.S_ISCHR(st.st_mode):
        what = "a directory" if stat.S_ISDIR(st.st_mode) else "a file"
        return BadInput("%s: not a serial device (it is %s); %s" % (shown, what, _TRY))
    code = _errno_of(exc)
    if code in (errno.EACCES, errno.EPERM):
        return DeviceError("%s: permission denied (on Linux: add yourself to the group that owns "
                           "it, often dialout, and log in again)" % shown)
    if code == errno.EBUSY or (exc is not None and "lock" in str(exc).lower()):
        return DeviceError("%s: busy: another program (a terminal, mpremote, another homing "
                           "command) has it open" % shown)
    if code == errno.ENOTTY or exc is None:
        return BadInput("%s: not a serial device; %s" % (shown, _TRY))
    return DeviceError("%s: cannot be opened: %s" % (shown, _reason(exc)))


def check_port(port, source="--port"):
    """Refuse (``port_error``) a device path that cannot be a board's serial line, before any
    session, flash or REPL tries it: nothing, a missing path, a file, a directory, or a device
    that is not a terminal (``/dev/null``). Opening the device briefly (non-blocking, not as the
    controlling terminal) is what tells a serial line from another character device."""
    if not port:
        raise port_error(port, source=source)
    try:
        st = os.stat(port)
    except OSError as exc:
        raise port_error(port, exc, source) from None
    if not stat.S_ISCHR(st.st_mode):
        raise port_error(port, source=source)
    try:
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as exc:
        raise port_error(port, exc, source) from None
    try:
        if not os.isatty(fd):
            raise port_error(port, OSError(errno.ENOTTY, os.strerror(errno.ENOTTY)), source)
    finally:
        os.close(fd)


def _errno_of(exc):
    """The errno behind an OSError or a pyserial SerialException (which carries it as
    ``errno`` or as the first of its args, "Could not configure port: (25, ...)")."""
    if exc is None:
        return None
    if getattr(exc, "errno", None):
        return exc.errno
    for arg in getattr(exc, "args", ()):
        if isinstance(arg, int):
            return arg
        if isinstance(arg, str) and "(" in arg:
            head = arg.rsplit("(", 1)[1].split(",", 1)[0]
            if head.strip().isdigit():
                return int(head)
    return None


def _reason(exc):
    code = _errno_of(exc)
    return os.strerror(code) if code else str(exc)


def first_contact(port, boot_s=10.0, failed=None):
    """A freshly started board needs a moment to boot; keep asking until it answers.

    ``failed()`` (a virtual board's ``startup_failure``) is asked before every try: a reason it
    gives ends the wait at once as ``BadInput`` (the board's inputs cannot start it).

    A board slow to boot answers every INFO_REQ the tries left in its input, after the session
    has taken the first INFO: the session returned has let them pass (``Device.sync``), so that
    they are taken neither for the answer to a later INFO_REQ nor counted in its first scan.
    """
    deadline = time.monotonic() + boot_s
    damaged = None
    while True:
        why = failed() if failed is not None else None
        if why:
            raise BadInput(why)
        try:
            # one quick try per round while it boots, then the session's usual patience
            dev = Device(port, ack_timeout_s=0.5, retries=1)
            dev.ack_timeout_s, dev.retries = ACK_TIMEOUT_S, RETRIES
            try:
                dev.sync()
            except BaseException:
                dev.close()
                raise
            return dev
        except DeviceError as exc:
            if getattr(exc, "damaged", False):
                damaged = exc  # a damaged answer says more than a later silence
            if time.monotonic() >= deadline:
                raise damaged or exc

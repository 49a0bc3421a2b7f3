"""The board a command means, opened in one place: the port it names, else ``$HOMING_PORT``, else
the MicroPython board plugged in, else a fresh virtual board started here and stopped afterwards
(the one place where the link meets the virtual rig).

Every command opens its board with :func:`board`::

    with board(args.port) as b:        # b.device: the link session, b.port: the device path
        scan = take_scan(b.device)

A board that does not serve the link yet (``homing flash``, ``homing selftest``: they reach its
REPL through mpremote) is opened with ``session=False``: ``b.port`` is checked as a serial device
(or a fresh virtual board booted), and no session holds it.
"""

from contextlib import contextmanager

from omnihoming.errors import BadInput, DeviceError
from omnihoming.link.ports import check_port, chosen_port, first_contact, port_error
from omnihoming.link.session import CannotOpen, Device
from omnihoming.rig.virtual import VirtualBoard


class Board:
    """What :func:`board` opened: ``port`` (the device path), ``device`` (the link session, or None
    with ``session=False``), ``virtual`` (the ``VirtualBoard`` started here, else None) and
    ``named_by`` (``"--port"``, ``"$HOMING_PORT"``, ``"plugged in"``, or None: a fresh virtual
    board because nothing named one)."""

    def __init__(self, port, device, virtual, named_by):
        self.port = port
        self.device = device
        self.virtual = virtual
        self.named_by = named_by

    def connect(self):
        """The link session on this board (opened now if ``session=False`` left it closed); it is
        closed when the ``with`` block ends."""
        if self.device is None:
            self.device = _session(self.port, self.virtual, 10.0, self.named_by)
        return self.device


def _fresh_reason(port_source, plugged):
    return {"--port": "--port virtual", "$HOMING_PORT": "$HOMING_PORT=virtual",
            None: "no --port, no $HOMING_PORT%s" % (", no board plugged in" if plugged else "")
            }[port_source]


@contextmanager
def board(port=None, world=None, pose_mm=None, session=True, boot_s=10.0, say=None, **board_kw):
    """Open the board a command means; yields a :class:`Board`, closes its session and stops a
    virtual board started here when the block ends (an error or Ctrl-C included).

    ``port``: ``--port`` (``"virtual"`` forces a fresh virtual board). ``world``, ``pose_mm`` and
    ``board_kw`` (``heap``, ``seed``, ``board_dir``… of ``VirtualBoard``) describe a fresh virtual
    board: given, they are refused when ``--port`` or ``$HOMING_PORT`` names a board (the named
    board is used as it is). ``say(text)`` is told when a fresh virtual board is started.
    """
    fresh_kw = dict(board_kw)
    if world:
        fresh_kw["world"] = world
    if pose_mm:
        fresh_kw["pose_mm"] = pose_mm
    path, named_by = chosen_port(port, plugged=not fresh_kw)
    if fresh_kw and path is not None:
        given = " and ".join(o for o, k in (("--world", "world"), ("--pose", "pose_mm"))
                             if k in fresh_kw) or "the virtual board's options"
        raise BadInput("%s start a fresh virtual board, but %s names %s: move that board with "
                       "'homing pose --set X,Y', or give --port virtual" % (given, named_by, path))
    virtual = None
    if path is None:
        virtual = VirtualBoard(**fresh_kw)
        try:
            path = virtual.start()
        except BaseException:
            virtual.stop()
            raise
    try:
        if virtual is None:
            check_port(path, named_by)
        elif say is not None:
            say("a fresh virtual board on %s (%s); it stops when the command ends"
                % (path, _fresh_reason(named_by, not fresh_kw)))
        opened = Board(path, None, virtual, named_by)
        if session or virtual is not None:
            # a fresh board is waited for while it boots (its firmware's own words if it fails)
            opened.device = _session(path, virtual, boot_s, named_by)
            if not session:
                opened.device.close()
                opened.device = None
        try:
            yield opened
        finally:
            if opened.device is not None:
                opened.device.close()
    finally:
        if virtual is not None:
            virtual.stop()


def _session(port, virtual, boot_s, named_by):
    """A link session on ``port``: the board's first answer waited for while a fresh virtual
    board boots (a board that cannot start says why: its inputs, or its firmware's words)."""
    if virtual is None:
        try:
            return Device(port)
        except CannotOpen as exc:  # it was a serial device a moment ago: say what it is now
            raise _reworded(port, exc, named_by) from None
    try:
        return first_contact(port, boot_s, failed=virtual.startup_failure)
    except DeviceError as exc:
        text = virtual.boot_text()
        if text:
            # what it printed before the REPL took over (after that: our frames as "code")
            lines = text.split("\nMicroPython ", 1)[0].strip().splitlines()
            errors = [ln for ln in lines if "Error" in ln]
            said = (errors or lines or ["(nothing)"])[-1].strip()
            raise DeviceError("%s; the virtual board's firmware said: %s" % (exc, said)) from None
        raise


def _reworded(port, exc, named_by):
    cause = exc.__cause__ or exc.__context__
    return port_error(port, cause if cause is not None else exc, named_by or "--port")

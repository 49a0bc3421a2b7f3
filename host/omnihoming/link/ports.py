"""Finding a board: MicroPython boards on USB by VID/PID, the port a command uses by default, and
the first contact with a board that is still booting."""

import os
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


def default_port():
    """The board a command uses when ``--port`` is not given: ``$HOMING_PORT``, else the one
    MicroPython board plugged in, else None (a fresh virtual board). ``virtual`` forces the latter.
    """
    env = os.environ.get("HOMING_PORT")
    if env:
        return None if env == "virtual" else env
    found = find_boards()
    if len(found) > 1:
        raise DeviceError("several MicroPython boards are plugged in (%s): choose one with --port "
                          "or HOMING_PORT" % ", ".join(found))
    return found[0] if found else None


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

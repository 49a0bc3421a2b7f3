"""The board a command talks to: the port it names, else the MicroPython board plugged in, else a
fresh virtual board started here (the one place where the link meets the virtual rig)."""

from omnihoming.errors import BadInput, DeviceError
from omnihoming.link.ports import default_port, first_contact
from omnihoming.link.session import Device
from omnihoming.rig.virtual import VirtualBoard


def open_device(port=None, boot_s=10.0, **board_kw):
    """``(device, board)``: the board on ``port``; without one the board ``default_port()`` finds,
    else a fresh virtual board (``port="virtual"`` forces that).

    Call ``close_device(device, board)`` afterwards (it stops a board started here).
    """
    board = None
    if port is None and not board_kw:
        port = default_port()
    if port == "virtual":
        port = None
    if port is None:
        board = VirtualBoard(**board_kw)
        port = board.start()
        try:
            return first_contact(port, boot_s, failed=board.startup_failure), board
        except BadInput:
            board.stop()
            raise
        except DeviceError as exc:
            text = board.boot_text()
            board.stop()
            if text:
                # what it printed before the REPL took over (after that: our frames as "code")
                lines = text.split("\nMicroPython ", 1)[0].strip().splitlines()
                errors = [ln for ln in lines if "Error" in ln]
                said = (errors or lines or ["(nothing)"])[-1].strip()
                raise DeviceError("%s; the virtual board's firmware said: %s" % (exc, said)) from None
            raise
        except BaseException:
            board.stop()
            raise
    return Device(port), None


def close_device(device, board):
    """End the session ``open_device`` opened and stop the virtual board it started, if any."""
    if device is not None:
        device.close()
    if board is not None:
        board.stop()

"""Which board a command uses without --port: HOMING_PORT, else the MicroPython board plugged in."""

import pytest
from serial.tools import list_ports_common

from omnihoming.errors import DeviceError
from omnihoming.link import ports


def _port(path, vid, pid):
    info = list_ports_common.ListPortInfo(path, skip_link_detection=True)
    info.vid, info.pid = vid, pid
    return info


@pytest.fixture
def plugged(monkeypatch):
    """Replace USB enumeration (the hardware edge) with a given list of ports."""
    found = []
    monkeypatch.setattr("serial.tools.list_ports.comports", lambda: list(found))
    monkeypatch.delenv("HOMING_PORT", raising=False)
    return found


def test_nothing_plugged_means_a_virtual_board(plugged):
    plugged.append(_port("/dev/ttyUSB0", 0x0403, 0x6001))  # an FTDI adapter is not a board
    assert ports.default_port() is None


def test_the_one_micropython_board_is_used(plugged):
    # 2E8A:0005 is MicroPython's own USB CDC on the RP2040 (Raspberry Pi's VID)
    plugged.extend([_port("/dev/ttyUSB0", 0x0403, 0x6001), _port("/dev/ttyACM0", 0x2E8A, 0x0005)])
    assert ports.default_port() == "/dev/ttyACM0"


def test_two_boards_must_be_chosen_between(plugged):
    plugged.extend([_port("/dev/ttyACM0", 0x2E8A, 0x0005), _port("/dev/ttyACM1", 0xF055, 0x9800)])
    with pytest.raises(DeviceError, match="several MicroPython boards.*ttyACM0, /dev/ttyACM1"):
        ports.default_port()


def test_homing_port_wins_and_virtual_forces_a_virtual_board(plugged, monkeypatch):
    plugged.append(_port("/dev/ttyACM0", 0x2E8A, 0x0005))
    monkeypatch.setenv("HOMING_PORT", "/dev/ttyS3")
    assert ports.default_port() == "/dev/ttyS3"
    monkeypatch.setenv("HOMING_PORT", "virtual")
    assert ports.default_port() is None

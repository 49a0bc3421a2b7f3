"""The board a command means, one way for every command (``rig.connect.board``): ``--port DEV``,
``$HOMING_PORT``, the board plugged in, else a fresh virtual board; ``virtual`` forces the fresh
board; a path that is no serial device is named as such, in the product's words."""

import json

import pytest
from serial.tools import list_ports_common

from conftest import run_homing

from omnihoming.errors import BadInput, DeviceError
from omnihoming.link import ports
from omnihoming.rig import connect

NOT_SERIAL = "not a serial device"


@pytest.fixture
def served(start_board):
    """A `homing board` process, as a user keeps one running; its device path."""
    return start_board()[1]


def _clean_env(monkeypatch):
    monkeypatch.delenv("HOMING_PORT", raising=False)


@pytest.mark.slow
def test_selftest_honours_homing_port(served):
    out = run_homing("selftest", "--json", env={"HOMING_PORT": served})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["port"] == served  # that board's report, not a fresh one's
    assert "fresh virtual board" not in out.stderr


@pytest.mark.slow
def test_selftest_and_flash_take_port_virtual(tmp_path):
    out = run_homing("selftest", "--port", "virtual", "--json", env={"HOMING_PORT": ""})
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["board"] == "virtual" and report["port"].startswith("/dev/")
    assert "fresh virtual board" in out.stderr and "(--port virtual)" in out.stderr
    out = run_homing("flash", "--port", "virtual", "--json", env={"HOMING_PORT": ""})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["verified"]
    assert "no --port" not in out.stderr and "(--port virtual)" in out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("command", [["info"], ["scan", "-o", "x.json"], ["flash"], ["selftest"],
                                     ["pose"]])
def test_a_path_that_is_no_serial_device_is_named_so(command, tmp_path):
    regular = tmp_path / "regular.txt"
    regular.write_text("not a board")
    for port in (str(regular), "/dev/null", ""):
        out = run_homing(*command, "--port", port, env={"HOMING_PORT": ""})
        said = out.stderr.strip().splitlines()[-1]
        assert out.returncode == 2, (port, out.stderr)
        assert said.startswith("homing: --port %s: %s" % (port or "''", NOT_SERIAL)), said
        assert "homing board" in said and "--port virtual" in said
        assert "ioctl" not in out.stderr and "Errno" not in out.stderr


@pytest.mark.slow
def test_homing_port_that_is_no_serial_device_names_the_variable():
    out = run_homing("info", env={"HOMING_PORT": "/dev/null"})
    assert out.returncode == 2
    assert "homing: $HOMING_PORT /dev/null: %s" % NOT_SERIAL in out.stderr


def test_port_error_maps_pyserial_words(tmp_path):
    # pyserial's "Could not configure port: (25, 'Inappropriate ioctl for device')" on /dev/null
    import serial

    exc = serial.SerialException(25, "Could not configure port: (25, 'Inappropriate ioctl for device')")
    err = ports.port_error("/dev/null", exc)
    assert isinstance(err, BadInput) and NOT_SERIAL in str(err)
    gone = ports.port_error(str(tmp_path / "ttyGone"))
    assert isinstance(gone, DeviceError) and "no such device" in str(gone)
    busy = ports.port_error("/dev/null", serial.SerialException("Could not exclusively lock port"))
    assert isinstance(busy, DeviceError) and "busy" in str(busy)


def test_the_board_plugged_in_is_the_one_meant(monkeypatch):
    _clean_env(monkeypatch)
    info = list_ports_common.ListPortInfo("/dev/ttyACM97", skip_link_detection=True)
    info.vid, info.pid = 0x2E8A, 0x0005  # MicroPython's USB CDC on the RP2040
    monkeypatch.setattr("serial.tools.list_ports.comports", lambda: [info])
    # the plugged board is chosen (it is not there: no fresh virtual board is started instead)
    with pytest.raises(DeviceError, match="plugged in /dev/ttyACM97: no such device"):
        with connect.board():
            pass
    # --world/--pose mean a fresh virtual board: the plugged board is not asked for
    assert ports.chosen_port(None, plugged=False) == (None, None)


def test_world_and_pose_are_refused_when_a_board_is_named(monkeypatch):
    monkeypatch.setenv("HOMING_PORT", "/dev/ttyACM96")
    with pytest.raises(BadInput, match=r"--pose start a fresh virtual board, but \$HOMING_PORT "
                                       "names /dev/ttyACM96.*--port virtual"):
        with connect.board(pose_mm=(1000, 1000, None)):
            pass
    with pytest.raises(BadInput, match="--world start a fresh virtual board, but --port names x"):
        with connect.board("x", world="w.json"):
            pass


def test_a_fresh_board_is_stopped_however_the_block_ends(monkeypatch):
    _clean_env(monkeypatch)
    said = []
    with pytest.raises(RuntimeError):
        with connect.board("virtual", say=said.append) as b:
            assert b.device.info["board"] == "virtual" and b.virtual.running
            virtual = b.virtual
            raise RuntimeError("the command failed")
    assert not virtual.running and b.device.pipe is None  # stopped, session closed
    assert len(said) == 1 and b.port in said[0]


@pytest.mark.slow
@pytest.mark.parametrize("command", [["info", "--json"], ["pose", "--json"],
                                     ["scan", "--json", "-o", "{tmp}/s.json"],
                                     ["selftest", "--json"], ["flash", "--json"]])
def test_world_and_pose_start_the_fresh_board_of_every_command(command, tmp_path):
    argv = [a.format(tmp=tmp_path) for a in command]
    out = run_homing(*argv, "--pose", "1500,1800,30", env={"HOMING_PORT": ""})
    assert out.returncode == 0, out.stderr
    if command[0] == "pose":
        assert json.loads(out.stdout) == {"x_mm": 1500, "y_mm": 1800, "heading_deg": 30.0}
    if command[0] == "scan":
        meta = json.loads((tmp_path / "s.json").read_text())["meta"]
        assert meta["pose"] == {"x_mm": 1500, "y_mm": 1800, "heading_deg": 30.0}

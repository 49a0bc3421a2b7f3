"""Interrupting and losing a board mid-scan: a clean message, a defined exit, a board ready again.

The board runs with ``--realtime`` so a scan takes real seconds (the default simulated clock makes a
whole revolution take milliseconds of wall time, too fast to interrupt).
"""

import fcntl
import json
import os
import pty
import signal
import struct
import subprocess
import termios
import time

import pytest

from conftest import HOMING, run_homing, slowness

from omnihoming.link import StreamDecoder
from omnihoming.link.transport import TO_HOST, read_capture

#: every test here takes seconds: left out of `make test-fast` (README, under "Layout")
pytestmark = pytest.mark.slow


def _interruptible():
    # A shell that starts jobs in the background (as CI may start this suite) hands them SIGINT
    # ignored, and Python then installs no KeyboardInterrupt handler: give the command the
    # default disposition a terminal user's Ctrl-C meets.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _scan_process(device, out, **kw):
    kw.setdefault("stdout", subprocess.PIPE)
    kw.setdefault("stderr", subprocess.PIPE)
    return subprocess.Popen(HOMING + ["scan", "--port", device, "-o", str(out), "--capture",
                                      str(out) + ".cap"],
                            text=True, preexec_fn=_interruptible, **kw)


def _under_way(out, scan):
    """Wait until the scan's capture shows the board turning (a PROGRESS of its scan): on a loaded
    machine the command may take seconds to start, and a signal sent before it scans tests
    nothing. Fails if the command ends first, or after a minute (scaled to the machine's speed)."""
    cap = str(out) + ".cap"
    deadline = time.monotonic() + 60.0 * slowness()
    while time.monotonic() < deadline:
        assert scan.poll() is None, "the scan ended before it was under way"
        try:
            with open(cap, "rb") as f:
                records = read_capture(f.read())
        except (OSError, ValueError):
            records = []
        board = b"".join(b for d, _, b in records if d == TO_HOST)
        if any(p.type == "PROGRESS" for p in StreamDecoder().feed(board)):
            return
        time.sleep(0.05)
    pytest.fail("no PROGRESS from the board within %.0f s" % (60.0 * slowness()))


@pytest.fixture
def realtime_board(start_board):
    return start_board("--realtime")


def test_ctrl_c_mid_scan_sends_stop_and_the_next_scan_works(realtime_board, tmp_path):
    _, device = realtime_board
    scan = _scan_process(device, tmp_path / "never.json")
    _under_way(tmp_path / "never.json", scan)  # a realtime revolution takes about 22 s
    scan.send_signal(signal.SIGINT)
    _out, err = scan.communicate(timeout=20)
    assert scan.returncode == 130
    assert "scan stopped" in err and "Traceback" not in err
    assert not (tmp_path / "never.json").exists()  # no partial file

    info = json.loads(run_homing("info", "--port", device, "--json").stdout)
    assert info["scanning"] is False  # the board took the STOP
    said = run_homing("info", "--port", device).stdout
    assert "holds no finished scan" in said and "the last one was stopped" in said

    # SIGTERM (and SIGHUP) end a command as Ctrl-C does: the scan stopped on the board, exit 130.
    # On a terminal the progress bar is cleared before the messages, not left under them.
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))  # a terminal's size
    scan = _scan_process(device, tmp_path / "never2.json", stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    _under_way(tmp_path / "never2.json", scan)
    scan.send_signal(signal.SIGTERM)
    assert scan.wait(timeout=20) == 130
    said = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the command's end of the terminal is closed
            break
        if not chunk:
            break
        said += chunk
    os.close(master)
    text = said.decode(errors="replace")
    assert "interrupted (SIGTERM)" in text and "scan stopped" in text
    before = text[:text.index("homing: scan stopped")]
    assert "scan:" in before and before.endswith("\r"), repr(text)  # the bar drawn, then cleared
    # 10-degree sonar steps: 36 pings, a few seconds in real time
    done = run_homing("scan", "--port", device, "-o", tmp_path / "next.json", "--sonar-step", "10",
                   "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["features"] > 0
    assert json.loads((tmp_path / "next.json").read_text())["format"] == "omniscan/1"


def test_board_killed_mid_scan_is_exit_1_with_a_message(realtime_board, tmp_path):
    proc, device = realtime_board
    scan = _scan_process(device, tmp_path / "never.json")
    _under_way(tmp_path / "never.json", scan)
    t0 = time.monotonic()
    proc.kill()
    _out, err = scan.communicate(timeout=30)
    assert scan.returncode == 1
    assert err.strip().splitlines()[-1].startswith("homing: ") and "Traceback" not in err
    assert time.monotonic() - t0 < 15.0  # "within a few seconds": the session's silence limit
    assert not (tmp_path / "never.json").exists()

"""The session over a damaged line: complete and identical scans, or a plain "the link is bad".

Real parts: the firmware on the unix port behind the launcher's pty, the fault-injecting relay
(host/omnihoming/faultline.py) between it and pyserial.
"""

import threading
import time

import pytest

from omnihoming.board import VirtualBoard
from omnihoming.device import _first_contact
from omnihoming.errors import DeviceError
from omnihoming.faultline import FaultLine, Faults


def _scans(device, n):
    dev = _first_contact(device)
    dev.progress = False
    try:
        return [dev.scan() for _ in range(n)]
    finally:
        dev.close()


@pytest.fixture(scope="module")
def clean_scans():
    # The virtual board's noise is seeded: boards started alike give the same k-th scan, so a
    # clean board's scans are what a damaged line must deliver, bit for bit.
    with VirtualBoard() as board:
        return [s["records"] for s in _scans(board.device, 2)]


def test_one_percent_flips_and_half_percent_drops_both_ways_lose_nothing(clean_scans):
    with VirtualBoard() as board:
        with FaultLine(board.device, Faults(flip=0.01, drop=0.005, seed=1),
                       Faults(flip=0.01, drop=0.005, seed=2)) as line:
            got = _scans(line.device, 2)
            damage = line.counters()
    assert [s["records"] for s in got] == clean_scans
    # the line really was damaged, and the session says what it had to repair
    assert damage["to_host"]["flipped"] > 10 and damage["to_device"]["dropped"] > 0
    link = got[-1]["link"]
    assert link["resend_requests"] > 0 and link["crc"] + link["truncated"] > 0


def test_a_line_that_lets_nothing_through_fails_saying_the_link_is_bad():
    with VirtualBoard() as board:
        with FaultLine(board.device, Faults(flip=0.1, seed=1), Faults(flip=0.1, seed=2)) as line:
            t0 = time.monotonic()
            with pytest.raises(DeviceError, match="the link is bad"):
                _scans(line.device, 1)
            assert time.monotonic() - t0 < 30.0


def test_a_board_restarting_mid_scan_is_detected_and_scanned_again():
    # 10-degree sonar steps in real time: a scan of about 2-3 s, long enough to kill mid-way.
    with VirtualBoard(realtime=True) as board:
        dev = _first_contact(board.device)
        dev.progress = False
        fresh = dev.scan(sonar_step_ddeg=100)["records"]
        dev.close()
    with VirtualBoard(realtime=True) as board:
        dev = _first_contact(board.device)
        dev.progress = False
        killer = threading.Timer(1.0, board._proc.kill)  # the launcher restarts it, as a reset
        killer.start()
        try:
            got = dev.scan(sonar_step_ddeg=100)
        finally:
            killer.cancel()
            dev.close()
        assert board.restarts >= 1
    assert got["link"]["board_restarts"] == 1
    # the rescan is the restarted board's first scan: the same as a fresh board's first scan
    assert got["records"] == fresh

"""The fault-injecting line (host/omnihoming/rig/faultline.py, tools/faultline.py): what it does to
bytes, its counters, and the relay over real pseudo-terminals."""

import json
import os
import pty
import select
import signal
import subprocess
import sys
import time
import tty

import pytest

from conftest import REPO

from omnihoming.errors import BadInput
from omnihoming.rig.faultline import Faults, FaultLine, symmetric

DATA = bytes(range(256)) * 800  # 204800 bytes, every value


def test_a_clean_line_passes_everything_and_counts_it():
    f = Faults()
    assert f.apply(DATA) == DATA
    assert f.counters["bytes_in"] == f.counters["bytes_out"] == len(DATA)


@pytest.mark.slow
def test_a_flip_changes_exactly_one_bit_of_the_byte():
    out = Faults(flip=1.0, seed=3).apply(DATA)
    assert len(out) == len(DATA)
    # popcount of (in xor out) is 1 for every byte: one bit inverted, never zero or two
    assert all(bin(a ^ b).count("1") == 1 for a, b in zip(DATA, out))


def test_drop_and_dup_at_rate_one():
    assert Faults(drop=1.0).apply(DATA[:1000]) == b""
    assert Faults(dup=1.0).apply(b"abc") == b"aabbcc"


def test_rates_are_per_byte():
    # 204800 bytes at 1 % flips and 0.5 % drops: binomial means 2048 and 1024, sd ~45 and ~32;
    # a seeded run must land within 5 sd
    f = Faults(flip=0.01, drop=0.005, seed=11)
    out = f.apply(DATA)
    c = f.counters
    assert abs(c["flipped"] - 2048) < 5 * 45
    assert abs(c["dropped"] - 1024) < 5 * 32
    assert len(out) == len(DATA) - c["dropped"] == c["bytes_out"]


def test_same_seed_same_damage_whatever_the_chunking():
    data = DATA[:20000]
    whole = Faults(flip=0.02, drop=0.01, dup=0.01, seed=5).apply(data)
    f = Faults(flip=0.02, drop=0.01, dup=0.01, seed=5)
    pieces = b"".join(f.apply(data[i:i + 37]) for i in range(0, len(data), 37))
    assert pieces == whole
    assert Faults(flip=0.02, drop=0.01, dup=0.01, seed=6).apply(data) != whole


def test_a_cut_loses_everything_while_it_lasts():
    f = Faults(cut=1.0, cut_ms=60000)
    assert f.apply(DATA[:500], now_s=100.0) == b""
    assert f.counters["cuts"] == 1 and f.counters["cut_bytes"] == 500
    # after the cut (60 s later) the next byte starts a new one (rate 1): still nothing through
    assert f.apply(b"x", now_s=161.0) == b"" and f.counters["cuts"] == 2


def test_a_stall_holds_delivery_without_losing_bytes():
    f = Faults(stall=1.0, stall_ms=250)
    assert f.apply(b"hello", now_s=10.0) == b"hello"
    assert f.hold_until == pytest.approx(10.25)
    assert f.counters["stalls"] == 5


def test_rates_outside_zero_to_one_are_bad_input():
    with pytest.raises(BadInput):
        Faults(flip=1.5)
    with pytest.raises(BadInput):
        Faults(drop=-0.1)


def test_symmetric_seeds_the_two_directions_apart():
    a, b = symmetric(seed=4, flip=0.5)
    assert a.apply(DATA[:2000]) != b.apply(DATA[:2000])


class PtyDevice:
    """A stand-in board: a pty pair whose slave path is the device, its master our end."""

    def __init__(self):
        self.master, self.slave = pty.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def close(self):
        os.close(self.master)
        os.close(self.slave)


def _read_all(fd, n, limit_s=10.0):
    out = b""
    deadline = time.monotonic() + limit_s
    while len(out) < n and time.monotonic() < deadline:
        if select.select([fd], [], [], 0.05)[0]:
            out += os.read(fd, 65536)
    return out


def _open_host(path):
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    return fd


def test_relay_carries_both_directions_and_counts():
    dev = PtyDevice()
    try:
        with FaultLine(dev.path) as line:
            host = _open_host(line.device)
            try:
                os.write(host, b"to the board\x00")
                assert _read_all(dev.master, 13) == b"to the board\x00"
                os.write(dev.master, b"to the host")
                assert _read_all(host, 11) == b"to the host"
            finally:
                os.close(host)
            c = line.counters()
        assert c["to_device"]["bytes_in"] == 13 and c["to_host"]["bytes_out"] == 11
    finally:
        dev.close()


def test_relay_damages_one_direction_only_when_asked():
    dev = PtyDevice()
    try:
        with FaultLine(dev.path, to_device=Faults(drop=1.0)) as line:
            host = _open_host(line.device)
            try:
                os.write(host, b"lost" * 100)
                os.write(dev.master, b"kept")
                assert _read_all(host, 4) == b"kept"
                assert _read_all(dev.master, 1, limit_s=0.3) == b""
            finally:
                os.close(host)
            assert line.counters()["to_device"]["dropped"] == 400
    finally:
        dev.close()


def test_stalled_bytes_all_arrive_in_order():
    dev = PtyDevice()
    try:
        with FaultLine(dev.path, to_host=Faults(stall=0.05, stall_ms=20, seed=2)) as line:
            host = _open_host(line.device)
            try:
                os.write(dev.master, DATA[:3000])
                assert _read_all(host, 3000) == DATA[:3000]
            finally:
                os.close(host)
            assert line.counters()["to_host"]["stalls"] > 0
    finally:
        dev.close()


def test_cli_prints_its_device_first_and_its_counters_on_interrupt():
    dev = PtyDevice()
    proc = subprocess.Popen([sys.executable, str(REPO / "tools" / "faultline.py"), "--device",
                             dev.path, "--flip", "1", "--seed", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/") and os.path.exists(path)
        host = _open_host(path)
        try:
            os.write(host, b"\x00" * 50)
            got = _read_all(dev.master, 50)
        finally:
            os.close(host)
        # --flip 1: every byte has one bit inverted, so none of the zeros is still zero
        assert len(got) == 50 and all(bin(b).count("1") == 1 for b in got)
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=10)
        assert proc.returncode == 0
        counters = json.loads(err.strip().splitlines()[-1])
        assert counters["to_device"]["flipped"] == 50
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        dev.close()


@pytest.mark.parametrize("argv,status,words", [
    (["--device", "/dev/no-such-board"], 1, "cannot open"),
    (["--device", "/dev/null", "--drop", "2"], 2, "between 0 and 1"),
])
def test_cli_refuses_bad_arguments_with_a_message(argv, status, words):
    proc = subprocess.run([sys.executable, str(REPO / "tools" / "faultline.py")] + argv,
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == status
    assert words in proc.stderr and "Traceback" not in proc.stderr

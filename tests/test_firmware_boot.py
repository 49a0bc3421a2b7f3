"""The boot cannot be stopped by a stray 0x03 (firmware/main.py, first lines).

On a board, MicroPython's USB console takes a 0x03 for Ctrl-C whenever the interrupt character is
on, and host frames are binary: a sequence number or a CRC byte may be 0x03. The unix port here
takes Ctrl-C only as SIGINT (its handler installed while the interrupt character is on, SIG_DFL
while it is off), so the test plays the board's console: each 0x03 it writes to the firmware's
stdin is also a SIGINT if, and only if, the process has its SIGINT handler installed at that moment
(/proc/PID/status, SigCgt) — exactly when the board's console would raise KeyboardInterrupt.

The firmware is the virtual board's factory image (.mpy, main.py as source) in its board directory,
run as a board runs main.py (as ``__main__``) by a prelude that first says it runs
(tests/mpy_lib/boot_as_board.py): the unix port here lives inside a CPython process, whose own
SIGINT handler is in place while it starts.
What the unix port cannot show is the few milliseconds while MicroPython compiles main.py before its
first line: its Ctrl-C is asynchronous (it raises even inside the compiler), where a board's stays
pending until the first jump of the code, which main.py's first lines take and drop (main.py). So
the bytes begin once MicroPython has turned Ctrl-C off, or 0.3 s after the prelude said it runs,
whichever comes first; the control sends them from the moment the prelude runs, and the firmware
that turns Ctrl-C off only in its link service is stopped by them.
"""

import os
import signal
import subprocess
import threading
import time

import pytest

from conftest import MPY_TEST_LIB
from omnihoming.link import StreamDecoder, encode_frame
from omnihoming.rig.virtual import VirtualBoard, micropython_exe

_SIGINT_BIT = 1 << (signal.SIGINT - 1)

#: says it runs, then runs the board directory's main.py as __main__ (the board's own path)
_PRELUDE = MPY_TEST_LIB / "boot_as_board.py"


def _catches_sigint(pid):
    """True when the process has a SIGINT handler (the unix port's interrupt character is on)."""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("SigCgt:"):
                    return bool(int(line.split()[1], 16) & _SIGINT_BIT)
    except OSError:
        pass
    return False


@pytest.fixture
def board_dir(tmp_path):
    """A virtual board's directory: its factory image and rig file (the board started once)."""
    with VirtualBoard(board_dir=tmp_path / "board"):
        pass
    return tmp_path / "board"


def _boot_with_ctrl_c(board_dir, main_py=None, wait_off_s=0.3):
    """Start the firmware; 0x03 bytes as a board's console sees them through its first second
    (every 20 ms from when main.py has turned Ctrl-C off, or 0.3 s after it began); then INFO_REQ. → (INFO frames
    decoded within 20 s, 0x03 bytes that were a Ctrl-C, the process's exit status or None)."""
    if main_py is not None:
        (board_dir / "main.py").write_text(main_py)
    env = dict(os.environ, MICROPYPATH=":.frozen:lib")
    proc = subprocess.Popen([micropython_exe(), str(_PRELUDE)],
                            cwd=str(board_dir), env=env,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    interrupts = [0]
    got = []

    ready = threading.Event()

    def reader():
        dec = StreamDecoder()
        if proc.stdout.read(1) == b"R":
            ready.set()
        while True:
            data = proc.stdout.read1(4096)
            if not data:
                return
            for pkt in dec.feed(data):
                if getattr(pkt, "type", None) == "INFO":
                    got.append(pkt)

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    try:
        def ctrl_c():
            proc.stdin.write(b"\x03")
            proc.stdin.flush()
            if _catches_sigint(proc.pid):
                os.kill(proc.pid, signal.SIGINT)
                interrupts[0] += 1

        ready.wait(60)
        t_ready = time.monotonic()
        while _catches_sigint(proc.pid) and time.monotonic() - t_ready < wait_off_s:
            time.sleep(0.0005)

        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0 and proc.poll() is None:
            ctrl_c()
            time.sleep(0.02)
        if proc.poll() is None:
            proc.stdin.write(b"\x00" + encode_frame("INFO_REQ", 7))
            proc.stdin.flush()
            deadline = time.monotonic() + 20
            while not got and time.monotonic() < deadline and proc.poll() is None:
                time.sleep(0.05)
        return got, interrupts[0], proc.poll()
    finally:
        proc.kill()
        proc.wait()
        t.join(5)


def test_ctrl_c_bytes_in_the_boots_first_second_do_not_stop_it(board_dir):
    got, interrupts, status = _boot_with_ctrl_c(board_dir)
    assert status is None, "the firmware exited (status %s)" % status
    assert got and got[0].fields["board_kind"] == 0  # the virtual board


def test_the_same_bytes_stop_a_boot_that_turns_ctrl_c_off_only_in_the_service(board_dir):
    # the control: main.py without its first lines (Ctrl-C off only once the service runs, as
    # before) is stopped by the same bytes from the moment it runs, so the test above could fail
    src = (board_dir / "main.py").read_text()
    head = src.index("try:  # first of all")
    body = src.index("import sys  # noqa: E402")
    got, interrupts, status = _boot_with_ctrl_c(board_dir, src[:head] + src[body:], wait_off_s=0)
    assert interrupts >= 1
    assert not got and status is not None and status != 0  # KeyboardInterrupt in the boot

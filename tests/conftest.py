"""Shared test helpers: running code under the real MicroPython unix port."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from omnihoming.errors import DeviceError
from omnihoming.rig.virtual import micropython_exe as product_exe

REPO = Path(__file__).resolve().parents[1]
FIRMWARE_DIR = REPO / "firmware"
VECTORS_DIR = REPO / "protocol" / "vectors"
# Test-only MicroPython modules (pin fakes, shims) live here, never in the flashed tree.
MPY_TEST_LIB = REPO / "tests" / "mpy_lib"


def micropython_exe():
    """The unix-port ``micropython`` the product runs (the venv's, or one on PATH)."""
    try:
        return product_exe()
    except DeviceError as exc:
        pytest.fail(str(exc))


def run_micropython(code, path=(), heap=None, stdin=None, timeout=120, check=True):
    """Run ``code`` under the unix port with ``MICROPYPATH`` = firmware + test lib + ``path``.

    Returns the CompletedProcess (stdout/stderr as bytes). With ``check`` a non-zero exit fails the
    test showing MicroPython's stderr.
    """
    dirs = [str(p) for p in path] + [str(FIRMWARE_DIR), str(MPY_TEST_LIB)]
    env = dict(os.environ, MICROPYPATH=":".join(dirs + [".frozen"]))
    cmd = [micropython_exe()]
    if heap:
        cmd += ["-X", "heapsize=%s" % heap]
    cmd += ["-c", code]
    proc = subprocess.run(cmd, input=stdin, capture_output=True, env=env, timeout=timeout)
    if check and proc.returncode != 0:
        pytest.fail("micropython exited %d\n--- stdout\n%s\n--- stderr\n%s" % (
            proc.returncode, proc.stdout.decode(errors="replace"), proc.stderr.decode(errors="replace")))
    return proc


@pytest.fixture
def mpy():
    """``mpy(code, **kw)``: run code under the real MicroPython unix port (see run_micropython)."""
    return run_micropython


@pytest.fixture
def start_board(tmp_path):
    """``start_board(*options) -> (process, device)``: a ``homing board`` process in its own board
    directory, as a user starts one. Every board started is interrupted (Ctrl-C) at teardown."""
    started = []

    def start(*options):
        proc = subprocess.Popen([sys.executable, "-m", "omnihoming", "board", "--dir",
                                 str(tmp_path / ("board%d" % len(started))), *options],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        started.append(proc)
        device = proc.stdout.readline().strip()
        assert device.startswith("/dev/"), proc.stderr.read()
        return proc, device

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()

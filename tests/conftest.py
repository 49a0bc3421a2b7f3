"""Shared test helpers: the golden link vectors, the ``homing`` command as a user runs it, code
under the real MicroPython unix port, a ``homing board`` process."""

import json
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


def load_vectors(*names):
    """The golden vectors (``protocol/vectors/<name>.json``: dicts with ``name``, ``frame_hex``,
    ``packet``), the files' lists joined in the order given."""
    out = []
    for name in names:
        out += json.loads((VECTORS_DIR / ("%s.json" % name)).read_text())
    return out


def good_vectors():
    """Every vector of a valid packet: the host's commands, then the board's answers and data."""
    return load_vectors("commands", "board")


#: The ``homing`` command line in a fresh process of this interpreter (for Popen).
HOMING = [sys.executable, "-m", "omnihoming"]


def run_homing(*args, stdin=None, env=None, text=True, timeout=120):
    """``homing ARGS…`` in a fresh process of this interpreter (``python -m omnihoming``), as a user
    runs it: the CompletedProcess with its exit status, stdout and stderr (str, or bytes when
    ``text`` is false). ``env`` adds to the environment."""
    return subprocess.run(HOMING + [str(a) for a in args], input=stdin,
                          capture_output=True, text=text, timeout=timeout,
                          env=None if env is None else dict(os.environ, **env))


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
        proc = subprocess.Popen(HOMING + ["board", "--dir", str(tmp_path / ("board%d" % len(started))),
                                          *options],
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

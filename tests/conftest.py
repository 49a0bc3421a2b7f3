"""Shared test helpers: the golden link vectors, the ``homing`` command as a user runs it, code
under the real MicroPython unix port, a ``homing board`` process, and the method's geometric
stand-in world (point landmarks seen exactly from two places, so eq. 2.1 holds exactly and the
crisp answer is the truth)."""

import functools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from omnihoming.errors import DeviceError
from omnihoming.homing import Moved
from omnihoming.method.geometry import wrap180
from omnihoming.rig.virtual import micropython_exe as product_exe
from omnihoming.scanfile import Feature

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


class RecordingMover:
    """The robot's base in the go loop's branch tests: records each move (heading, distance) and
    reports it driven the whole way, no bump; the first one only ``first_share`` of the way (a
    drive cut short) when that is less than 1."""

    turns = True

    def __init__(self, first_share=1.0):
        self.moves, self.first_share = [], first_share

    def move(self, heading_deg, distance_mm):
        self.moves.append((heading_deg, distance_mm))
        return Moved(self.first_share * distance_mm if len(self.moves) == 1 else distance_mm)


@functools.lru_cache(maxsize=None)
def slowness():
    """How many times slower than its own CPU time this machine runs a fixed piece of Python now
    (>= 1): the wall time of a short pure-Python loop over the CPU time it used, the median of
    five, measured once per test process. On an idle machine 1; beside busy loops sharing the
    cores, about (runnable processes) / (cores). Safety timeouts that must exist in the tests
    (a command that might hang) are multiplied by it, so a loaded machine is not a failure."""
    ratios = []
    for _ in range(5):
        w0, c0 = time.perf_counter(), time.process_time()
        x = 0
        for i in range(100000):
            x += i & 7
        cpu = max(time.process_time() - c0, 1e-3)
        ratios.append((time.perf_counter() - w0) / cpu)
    return max(1.0, sorted(ratios)[2])


def run_homing(*args, stdin=None, env=None, text=True, timeout=120):
    """``homing ARGS…`` in a fresh process of this interpreter (``python -m omnihoming``), as a user
    runs it: the CompletedProcess with its exit status, stdout and stderr (str, or bytes when
    ``text`` is false). ``env`` adds to the environment. ``timeout`` (a hang guard, seconds) is
    scaled by the machine's ``slowness()``."""
    return subprocess.run(HOMING + [str(a) for a in args], input=stdin,
                          capture_output=True, text=text, timeout=timeout * slowness(),
                          env=None if env is None else dict(os.environ, **env))


#: What building each wheel printed through pip's --quiet, by the wheel's path (``wheel_venv``).
WHEEL_BUILD_OUTPUT = {}


def wheel_venv(src, work, env_dir):
    """A fresh venv at ``env_dir`` holding the package as a user's wheel: built from the source tree
    ``src`` (into ``work/dist``), installed alone (``--no-deps``), with this venv's installed
    dependencies borrowed through a ``.pth`` line after its own packages (so it takes seconds, with
    no download) and the console tools the product runs beside its python (micropython,
    mpy-cross) linked in. → (the wheel, the venv's site-packages)."""
    import sysconfig
    import venv

    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                            "--wheel-dir", str(work / "dist"), str(src)],
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr
    (wheel,) = (work / "dist").glob("omnihoming-*.whl")
    WHEEL_BUILD_OUTPUT[str(wheel)] = build.stderr + build.stdout
    venv.create(env_dir, with_pip=False)
    python = env_dir / "bin" / "python"
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                              "--quiet", "--no-deps", str(wheel)], capture_output=True, text=True,
                             timeout=600)
    assert install.returncode == 0, install.stderr
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # never this venv's editable omnihoming: only its dependencies (numpy, pyserial, mpremote, …)
    (site / "zz_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    for exe in ("micropython", "mpy-cross"):
        found = Path(sys.executable).with_name(exe)
        if found.exists():
            os.symlink(found, env_dir / "bin" / exe)
    return wheel, site


@pytest.fixture
def busy_cores():
    """Every core kept busy while the test runs (one ``while True: pass`` process per core, at the
    test's own priority): the test holds on a machine whose other work takes the CPU."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
            for _ in range(os.cpu_count() or 2)]
    try:
        yield len(hogs)
    finally:
        for h in hogs:
            h.kill()
        for h in hogs:
            h.wait()


def micropython_exe():
    """The unix-port ``micropython`` the product runs (the venv's, or one on PATH)."""
    try:
        return product_exe()
    except DeviceError as exc:
        pytest.fail(str(exc))


def micropython_command(probe, heap=None, args=()):
    """(command, environment) running the probe ``probe`` of tests/mpy_lib — a module name, run as
    ``micropython -m PROBE ARGS`` — under the unix port with ``MICROPYPATH`` = firmware + test lib.
    A program is always a file there: anything but the name of one is refused."""
    if not isinstance(probe, str) or not (MPY_TEST_LIB / (probe + ".py")).is_file():
        pytest.fail("%r is no probe of tests/mpy_lib: a MicroPython program lives in a .py file "
                    "there, run by its module name" % (probe,))
    env = dict(os.environ, MICROPYPATH=":".join([str(FIRMWARE_DIR), str(MPY_TEST_LIB), ".frozen"]))
    cmd = [micropython_exe()] + (["-X", "heapsize=%s" % heap] if heap else [])
    return cmd + ["-m", probe] + [str(a) for a in args], env


def run_micropython(probe, heap=None, stdin=None, timeout=120, check=True, args=()):
    """Run the probe ``probe`` of tests/mpy_lib (its module name) with ``args`` under the unix port
    (micropython_command). Returns the CompletedProcess (stdout/stderr as bytes). With ``check`` a
    non-zero exit fails the test showing MicroPython's stderr.
    """
    cmd, env = micropython_command(probe, heap, args)
    proc = subprocess.run(cmd, input=stdin, capture_output=True, env=env, timeout=timeout)
    if check and proc.returncode != 0:
        pytest.fail("micropython exited %d\n--- stdout\n%s\n--- stderr\n%s" % (
            proc.returncode, proc.stdout.decode(errors="replace"), proc.stderr.decode(errors="replace")))
    return proc


#: The longest argument the unix port takes: a longer one stops it before the program runs
#: ("FATAL: uncaught NLR", measured: 255 bytes pass, 256 do not).
MAX_ARGUMENT = 255


def run_case(probe, case, heap=None, stdin=None, timeout=120, **params):
    """One case of a probe of tests/mpy_lib (``cases.main``): the function ``case`` of module
    ``probe`` called with ``params`` under the unix port; what it returned (from JSON). The
    parameters go on stdin (read to its end: a case finds stdin closed), or, when the case is
    given its own ``stdin``, on the command line (at most MAX_ARGUMENT bytes)."""
    text = json.dumps(params)
    if stdin is None:
        stdin, text = text.encode(), "-"
    elif len(text.encode()) > MAX_ARGUMENT:
        pytest.fail("%s.%s: %d bytes of parameters beside its own stdin; the unix port takes "
                    "arguments of at most %d" % (probe, case, len(text.encode()), MAX_ARGUMENT))
    proc = run_micropython(probe, heap=heap, stdin=stdin, timeout=timeout, args=(case, text))
    return json.loads(proc.stdout.decode().strip().splitlines()[-1])


def solved_off_and_on(sp, off_cfg):
    """A changed-world pair (``evaluation.changed``) solved robust with a check off (``off_cfg``,
    the method's configuration with it disabled) and as the method stands: ``((before, its error,
    its σ_v), (after, its error, its σ_v))``, the error and σ_v None where that solve gave no
    answer."""
    from omnihoming.evaluation.evaluate import error_and_sigma
    from omnihoming.method.solve import solve

    def scored(sol):
        return (sol, *error_and_sigma(sol, sp)) if sol.answerable else (sol, None, None)
    return (scored(solve(sp.target, sp.current, "robust", cfg=off_cfg)),
            scored(solve(sp.target, sp.current, "robust")))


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


# --- the geometric stand-in world of the method tests ----------------------------------------------

# Landmarks: (x_mm, y_mm, g, i_l, i_r); gradients and intensities distinct enough to match.
LANDMARKS = [
    (3000, 500, 1.5, -0.8, 0.9), (2500, 2600, -1.2, 0.7, -0.6), (-400, 3100, 2.0, -1.1, 1.3),
    (-2800, 1500, -1.8, 1.0, -1.2), (-3000, -1200, 1.1, -0.2, 0.8), (-900, -2900, -1.4, 0.9, -0.4),
    (1600, -2700, 1.7, -1.3, 0.2), (3300, -1400, -1.0, 0.3, -0.9),
]


def view(pos_mm, landmarks=LANDMARKS, rotate_deg=0.0, scale=1.0):
    """Features of the landmarks seen from pos_mm (exact geometry), sorted by bearing.

    Exact ranges: no nearest-echo shortfall, so the constant-range region is the whole turn
    (w_c = 360°), which makes the fuzzification's expected range bias negligible.
    """
    x0, y0 = pos_mm
    raw = []
    for x, y, g, il, ir in landmarks:
        dx, dy = x * scale - x0 * scale, y * scale - y0 * scale
        raw.append(((math.degrees(math.atan2(dy, dx)) + rotate_deg) % 360.0, math.hypot(dx, dy), g, il, ir))
    raw.sort()
    out = []
    for k, (th, r, g, il, ir) in enumerate(raw):
        prev = raw[k - 1][0]
        nxt = raw[(k + 1) % len(raw)][0]
        out.append(Feature(theta_deg=th, r_mm=r, g=g, i_l=il, i_r=ir, wc_deg=360.0, wm_deg=0.0,
                           wsl_deg=(th - prev) % 360.0, wsr_deg=(nxt - th) % 360.0))
    return out


def truth(t, c):
    dx, dy = c[0] - t[0], c[1] - t[1]
    return math.hypot(dx, dy), math.degrees(math.atan2(dy, dx)) % 360.0


def dang(a, b):
    return wrap180(a - b)


T0, C0 = (0.0, 0.0), (-290.0, -600.0)  # |C − T| = 666.4 mm, α = 244.2° (the paper's 67 cm, 244°)


def noisy(features, seed, r_sd_mm=15.0, t_sd_deg=0.1):
    """Features with range and bearing noise (so pairs disagree and modes differ)."""
    rng = np.random.default_rng(seed)
    out = []
    for f in features:
        out.append(Feature(**dict(f.__dict__, r_mm=f.r_mm + rng.normal(0, r_sd_mm),
                                  theta_deg=(f.theta_deg + rng.normal(0, t_sd_deg)) % 360.0,
                                  wm_deg=rng.uniform(-8, 8))))
    return out

#!/usr/bin/env python3
"""The product's flows run again and again on a loaded machine: does the link hold?

    python tools/load_trials.py [--hogs 4] [--load-clone DIR] [--only flow,demo,pose,test]
                                [--flow N] [--demo N] [--pose N] [--test N] [--json FILE]

Starts ``--hogs`` busy loops (``python3 -c "while True: pass"``) and, with ``--load-clone DIR``,
``make test`` over and over in that other clone of the project (another user's test suite with its
own virtual boards); then runs, from this checkout's ``.venv``:

* ``flow``: the virtual-board flow a user follows — ``homing board``, then flash, info, scan,
  record, where, go against it (as tests/test_product_e2e.py does); a run passes when every
  command exits 0 and go arrives;
* ``demo``: ``make demo`` in this checkout;
* ``pose``: on one board, ``homing pose --set`` to a place and at once ``homing scan`` there;
* ``test``: ``make test`` in this checkout.

Every run's exit status, wall time, the load average and, for a failure, the tail of its stderr
are printed (and written to ``--json``). Everything started is stopped at the end, Ctrl-C
included. Slow: on the 2-core machine of the project's notes, with four hogs and a second
``make test``, a flow run takes about a minute and ``make test`` about ten.
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
VENV_BIN = REPO / ".venv" / "bin"
HOMING = [str(VENV_BIN / "homing")]
WORLD = json.loads((REPO / "firmware" / "boards" / "virtual" / "worlds" / "default.json").read_text())
TARGET = WORLD["places"]["target"]
# the paper's experiment: the current place 67 cm from the target at 244 degrees
CURRENT = (round(TARGET[0] + 670.0 * math.cos(math.radians(244.0))),
           round(TARGET[1] + 670.0 * math.sin(math.radians(244.0))))
# places of the default world the pose trial cycles through (free for the robot's footprint)
POSES = [(TARGET[0], TARGET[1], 0), CURRENT + (90,), (3000, 2200, 45), (2306, 2098, 180),
         (3748, 2343, 98.1)]
COMMAND_TIMEOUT_S = 600
OUTPUT_KEPT = 60000  # characters of a failed run's output kept in --json (pytest's failure report)
MAKE_TEST_TIMEOUT_S = 5400  # make test on a 2-core machine at load 30: more than 40 min


def load_average():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


class Load:
    """The busy loops and the other clone's ``make test`` loop; ``stop()`` ends them all."""

    def __init__(self, hogs, clone):
        self.procs = []
        self.clone = clone
        self.clone_runs = []
        for _ in range(hogs):
            self.procs.append(subprocess.Popen([sys.executable, "-c", "while True: pass"],
                                               start_new_session=True))
        self._clone_proc = None
        self._clone_started = None
        self.poll()

    def poll(self):
        """Start the other clone's next ``make test`` when the last one ended."""
        if self.clone is None:
            return
        p = self._clone_proc
        if p is not None and p.poll() is None:
            return
        if p is not None:
            self.clone_runs.append({"rc": p.returncode,
                                    "s": round(time.monotonic() - self._clone_started, 1)})
        self._clone_proc = subprocess.Popen(["make", "-s", "test"], cwd=self.clone,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                            start_new_session=True)
        self._clone_started = time.monotonic()

    def stop(self):
        for p in self.procs + ([self._clone_proc] if self._clone_proc else []):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except OSError:
                    pass
        for p in self.procs + ([self._clone_proc] if self._clone_proc else []):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def run(cmd, env=None, cwd=None, timeout=COMMAND_TIMEOUT_S):
    """(returncode, stdout, stderr, seconds) of one command, in its own process group: a timeout,
    Ctrl-C or a signal to this script stops the command's whole tree (``make test``'s pytest and
    its boards too, not only ``make``)."""
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         cwd=cwd, start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
        return p.returncode, out, err, time.monotonic() - t0
    except subprocess.TimeoutExpired:
        _kill_tree(p)
        out, _ = p.communicate()
        return -9, out or "", "timed out after %d s" % timeout, time.monotonic() - t0
    except BaseException:
        _kill_tree(p)
        p.wait()
        raise


def _kill_tree(p):
    """SIGKILL to ``p``'s process group (it leads its own session)."""
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


class Board:
    """A ``homing board`` process in its own directory (Ctrl-C at the end)."""

    def __init__(self, directory):
        self.proc = subprocess.Popen(HOMING + ["board", "--dir", str(directory)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True)
        self.device = self.proc.stdout.readline().strip()
        if not self.device.startswith("/dev/"):
            raise RuntimeError("homing board did not start: %s" % self.proc.stderr.read())

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def flow_run(work):
    """flash, info, scan, record, where, go against a fresh ``homing board``: (ok, what failed)."""
    board = Board(work / "board")
    env = dict(os.environ, HOMING_DB=str(work / "places.sqlite"))
    dev = board.device
    steps = [
        ("flash", ["flash", "--port", dev, "--json"]),
        ("info", ["info", "--port", dev, "--json"]),
        ("scan", ["scan", "--port", dev, "-o", str(work / "here.json")]),
        ("pose target", ["pose", "--port", dev, "--set", "%d,%d" % tuple(TARGET)]),
        ("record", ["record", "target", "--port", dev]),
        ("pose current", ["pose", "--port", dev, "--set", "%d,%d" % CURRENT]),
        ("where", ["where", "target", "--port", dev, "--json"]),
        ("go", ["go", "target", "--port", dev, "--json"]),
    ]
    try:
        for name, args in steps:
            rc, out, err, _ = run(HOMING + args, env=env)
            if rc != 0:
                return False, "%s exit %d: %s" % (name, rc, err.strip()[-400:])
            if name == "go" and not json.loads(out).get("arrived"):
                return False, "go did not arrive: %s" % out.strip()[-400:]
        return True, ""
    finally:
        board.stop()


def pose_runs(n, work, record):
    """``pose --set`` then at once ``scan``, ``n`` times on one board."""
    board = Board(work / "board")
    try:
        for i in range(n):
            x, y, h = POSES[i % len(POSES)]
            t0 = time.monotonic()
            rc, _, err, _ = run(HOMING + ["pose", "--port", board.device, "--set=%d,%d,%g" % (x, y, h)])
            what = "pose"
            if rc == 0:
                what = "scan"
                rc, _, err, _ = run(HOMING + ["scan", "--port", board.device, "-o",
                                              str(work / "s.json")])
            record("pose", rc == 0, time.monotonic() - t0,
                   "" if rc == 0 else "%s exit %d: %s" % (what, rc, err.strip()[-400:]))
    finally:
        board.stop()


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hogs", type=int, default=4, help="busy loops to start (default 4)")
    ap.add_argument("--load-clone", metavar="DIR",
                    help="another clone of the project, installed: its make test runs in a loop")
    ap.add_argument("--only", default="flow,demo,pose,test",
                    help="trials to run, comma-separated (default: flow,demo,pose,test)")
    ap.add_argument("--flow", type=int, default=20, help="runs of the board flow (default 20)")
    ap.add_argument("--demo", type=int, default=10, help="runs of make demo (default 10)")
    ap.add_argument("--pose", type=int, default=20, help="pose --set + scan pairs (default 20)")
    ap.add_argument("--test", type=int, default=3, help="runs of make test (default 3)")
    ap.add_argument("--json", metavar="FILE", help="write every run's result here")
    args = ap.parse_args(argv)
    # a SIGTERM (kill, pkill) ends the trials as Ctrl-C does: the running command's tree and the
    # load are stopped on the way out
    signal.signal(signal.SIGTERM, _interrupt)
    only = [t for t in args.only.split(",") if t]
    results = []
    started = time.strftime("%Y-%m-%d %H:%M:%S")

    def record(trial, ok, seconds, why="", output=None):
        r = {"trial": trial, "ok": ok, "s": round(seconds, 1), "load": round(load_average(), 1)}
        if why:
            r["why"] = why
        if output and not ok:  # a failed suite's summary and tracebacks, for the --json file
            r["output"] = output[-OUTPUT_KEPT:]
        results.append(r)
        print("%-5s %-4s %6.1f s  load %4.1f  %s" % (trial, "ok" if ok else "FAIL", seconds,
                                                   r["load"], why), flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps({"started": started, "hogs": args.hogs,
                                                   "load_clone": args.load_clone,
                                                   "runs": results}, indent=1) + "\n")
        load.poll()

    load = Load(args.hogs, args.load_clone)
    interrupted = False
    try:
        time.sleep(2.0)  # the hogs get going
        with tempfile.TemporaryDirectory(prefix="load-trials-") as tmp:
            tmp = Path(tmp)
            for trial in only:
                if trial == "flow":
                    for i in range(args.flow):
                        work = tmp / ("flow%d" % i)
                        work.mkdir()
                        t0 = time.monotonic()
                        ok, why = flow_run(work)
                        record("flow", ok, time.monotonic() - t0, why)
                elif trial == "demo":
                    for i in range(args.demo):
                        rc, _, err, s = run(["make", "-s", "demo"], cwd=REPO)
                        record("demo", rc == 0, s, "" if rc == 0 else err.strip()[-400:])
                elif trial == "pose":
                    work = tmp / "pose"
                    work.mkdir()
                    pose_runs(args.pose, work, record)
                elif trial == "test":
                    for i in range(args.test):
                        rc, out, err, s = run(["make", "-s", "test"], cwd=REPO,
                                              timeout=MAKE_TEST_TIMEOUT_S)
                        tail = (out.strip().splitlines() or [""])[-1]
                        record("test", rc == 0, s, tail if rc == 0 else
                               (out + err).strip()[-600:], output=out + err)
                else:
                    ap.error("unknown trial %r" % trial)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        load.stop()
    summary = {}
    for r in results:
        s = summary.setdefault(r["trial"], [0, 0])
        s[0] += r["ok"]
        s[1] += 1
    print("summary: " + ", ".join("%s %d of %d" % (t, ok, n) for t, (ok, n) in summary.items())
          + ("; the other clone's make test: %s" % load.clone_runs if args.load_clone else ""))
    return 130 if interrupted else (0 if all(r["ok"] for r in results) else 1)


if __name__ == "__main__":
    sys.exit(main())

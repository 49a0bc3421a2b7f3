"""A stopped ``homing bench`` ends at once with its workers: SIGTERM (as ``timeout`` sends it) in
the middle of the untimed work, the pool's workers stopped, their ``finally`` blocks run, no
traceback, no process left behind."""

import os
import sys
import signal
import subprocess
import threading
import time

import multiprocessing
import multiprocessing.popen_fork as popen_fork

from conftest import HOMING

from omnihoming import bench
from omnihoming.bench import Pool


def _sleep_then_mark(args):
    seconds, mark = args
    with open(str(mark) + ".started", "w") as fh:
        fh.write("under way")
    try:
        time.sleep(seconds)
    finally:  # what a worker's virtual board relies on: stopped when the worker is
        with open(mark, "w") as fh:
            fh.write("finally ran")


def test_leaving_a_pool_by_an_exception_stops_its_workers_and_runs_their_finally(tmp_path):
    _stop_two_sleeping_calls(tmp_path)


def test_a_stopped_pool_knows_its_workers_ended_when_the_executors_thread_reaped_them(
        tmp_path, monkeypatch):
    """The executor's thread also waits for its workers; two waits for one child race, and the
    loser learns no exit status. Here the race's worst order is made certain: this thread's
    blocking waits start late, and the executor's thread, having reaped a worker, takes 2 s to
    record its status (as a thread descheduled on a busy host would). ``stop`` still returns
    with every worker known ended, by its own signal."""
    poll = popen_fork.Popen.poll

    def late_poll(self, flag=os.WNOHANG):
        if threading.current_thread() is threading.main_thread():
            if flag == 0:
                time.sleep(0.3)  # this thread's blocking wait comes after the other's
            return poll(self, flag)
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, flag)
            except ChildProcessError:
                return None
            if pid == self.pid:
                time.sleep(2.0)  # reaped, not yet recorded
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    monkeypatch.setattr(popen_fork.Popen, "poll", late_poll)
    _stop_two_sleeping_calls(tmp_path)


def _stopped_twice(mark):
    """A pool worker's call told to stop, then told again while its ``finally`` runs — what the
    executor's thread does (``terminate_broken``: every worker it still sees, once one has ended),
    which under a busy host lands in the other worker's ``finally`` (it cut one short there). The
    signals are sent by the worker to itself, so their order is certain."""
    bench._worker_started()
    try:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(60)  # (the handler raises before this ends)
        finally:
            os.kill(os.getpid(), signal.SIGTERM)
            with open(mark, "w") as fh:
                fh.write("finally ran")
    except bench._Stopped as exc:
        os._exit(exc.code)
    os._exit(0)


def test_a_second_stop_signal_does_not_cut_a_workers_finally_short(tmp_path):
    mark = tmp_path / "twice"
    proc = multiprocessing.get_context("fork").Process(target=_stopped_twice, args=(str(mark),))
    proc.start()
    proc.join(60)
    assert proc.exitcode == 128 + signal.SIGTERM  # ended by the first signal, as a stopped call
    assert mark.read_text() == "finally ran"


def _stop_two_sleeping_calls(tmp_path):
    marks = [tmp_path / "a", tmp_path / "b"]
    t0 = time.monotonic()
    try:
        with Pool(2) as pool:
            for m in marks:
                pool.submit(_sleep_then_mark, (600, m))
            procs = list(pool._ex._processes.values())
            while not all(p.is_alive() for p in procs) or len(procs) < 2:
                time.sleep(0.05)
                procs = list(pool._ex._processes.values())
            deadline = time.monotonic() + 60.0
            while not all((tmp_path / (m.name + ".started")).exists() for m in marks):
                assert time.monotonic() < deadline, "the calls never started"
                time.sleep(0.05)  # both calls under way (seconds on a loaded machine)
            raise KeyboardInterrupt  # as Ctrl-C or the CLI's SIGTERM handler raises it
    except KeyboardInterrupt:
        pass
    # the calls would sleep 10 minutes: the workers were stopped, not waited for
    assert time.monotonic() - t0 < 120
    assert all(not p.is_alive() for p in procs)
    assert [p.exitcode for p in procs] == [128 + signal.SIGTERM] * 2  # ended by their own stop
    assert all(m.read_text() == "finally ran" for m in marks)
    # (a future's own state after its worker was killed is the executor's business: not asserted)


def _children(pid):
    out = set()
    for task in os.listdir("/proc/%d/task" % pid):
        with open("/proc/%d/task/%s/children" % (pid, task)) as fh:
            out |= {int(c) for c in fh.read().split()}
    return out


def _alive(pid):
    try:
        with open("/proc/%d/stat" % pid) as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_homing_bench_stopped_by_sigterm_ends_with_its_workers_and_no_traceback():
    proc = subprocess.Popen(HOMING + ["bench", "--json", "--only", "core", "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()
        assert "untimed work" in line, line
        deadline = time.monotonic() + 120
        while len(_children(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = _children(proc.pid)
        assert len(workers) >= 2  # the pool is running
        time.sleep(1.0)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)  # it waited 12 minutes and more before
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "homing: interrupted (SIGTERM)" in err and "Traceback" not in err
    assert out == ""
    assert not [w for w in workers if _alive(w)]


_STOP_IN_A_CALLBACK = r"""
import os, signal, weakref
from omnihoming import bench
bench._worker_started()
class Thing: pass
def callback(_ref):
    os.kill(os.getpid(), signal.SIGTERM)  # the stop arrives while a weakref's callback runs
    for _ in range(1000): pass
thing = Thing(); ref = weakref.ref(thing, callback)
try:
    del thing
    for _ in range(10 ** 8): pass
    print("not stopped")
except bench._Stopped as exc:
    print("stopped", exc.code)
    os._exit(exc.code)
"""


def test_a_stop_that_lands_in_a_callback_still_ends_the_worker_and_prints_no_traceback():
    # A callback (a weakref's, the garbage collector's) cannot raise: Python prints the stop as
    # "Exception ignored in …" with a traceback and carries on. A worker's hook swallows it and
    # sends the stop again a moment later, so the call outside the callback ends: exit 143
    # (128 + SIGTERM), nothing on stderr. (Found in a fresh clone's CI: the bench stopped by
    # SIGTERM showed a traceback from importlib's module lock callback.)
    got = subprocess.run([sys.executable, "-c", _STOP_IN_A_CALLBACK], capture_output=True,
                         text=True, timeout=120)
    assert got.returncode == 128 + signal.SIGTERM, (got.stdout, got.stderr)
    assert got.stdout.strip() == "stopped %d" % (128 + signal.SIGTERM)
    assert "Traceback" not in got.stderr and got.stderr == ""

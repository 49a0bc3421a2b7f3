"""``homing bench``: the project's own figures, each beside its peer measured in the same run.

Every module in this package that defines ``SECTION`` (a name) and ``run(quick) -> dict`` is one
section of the report. ``quick`` asks for a shorter run (fewer repeats, smaller sets) for tests; the
figures the README quotes come from a full run. Timings are medians over repeats; ratios are taken
between figures measured in the same process.

A section may also define ``prepare(quick, full)`` — its CPU-bound, untimed work (generated scenes,
accuracy sets), returning a picklable value — and take it as ``run(..., prepared=value)``.
``homing bench`` runs every section's ``prepare`` first, in one ``Pool`` of worker processes (one
per core; ``--workers N``), and only then the sections' ``run`` one after the other, so no timing
shares the machine with that work. A ``prepare(quick, full, pool)`` spreads its own calls over the
pool (the core section's accuracy sets, the firmware section's probes); one without ``pool`` is one
call in a worker. A section's ``PREPARE_ORDER`` (default 0) says when its ``prepare`` is called
among the others': the pool takes calls first come, first served, so the longest are queued first.

Rendered scenes are kept between runs (``cached``): a scene is a function of its seeds and of the
code that renders it, so the cache is keyed by both (a digest of the renderer's source: the firmware
tree with its worlds, ``evaluation``, ``method``, the scan file, numpy's and Python's versions); a
change to any of them renders afresh. The same holds for the firmware section's RP2040 counts (a
function of the firmware, the pin-level fakes and the probes: ``cached(sources=...)``). ``homing
bench --fresh`` (or ``HOMING_BENCH_CACHE=off``) renders everything again; the figures are the same
either way.
"""

import hashlib
import importlib
import multiprocessing
import multiprocessing.connection
import os
import pickle
import pkgutil
import signal
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from concurrent.futures import ProcessPoolExecutor, as_completed

from omnihoming import progress
from omnihoming.fw import FIRMWARE_DIR


def sections():
    """The bench sections, as (name, module), in name order."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module("%s.%s" % (__name__, info.name))
        if hasattr(module, "SECTION") and hasattr(module, "run"):
            found.append((module.SECTION, module))
    return sorted(found, key=lambda item: item[0])


#: The code a rendered scene depends on (below the host package and the firmware tree).
_RENDER_SOURCES = ("evaluation", "method", "scanfile.py", "units.py", "fw.py")


def cache_dir():
    """Where rendered scenes are kept: ``$HOMING_BENCH_CACHE`` (``off``: nowhere), else
    ``$XDG_CACHE_HOME/omnihoming/bench``, else ``~/.cache/omnihoming/bench``; None when off."""
    env = os.environ.get("HOMING_BENCH_CACHE")
    if env:
        return None if env.lower() in ("off", "0", "no", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "omnihoming" / "bench"


_digest = []


def render_digest():
    """A digest of everything a rendered scene depends on but its seeds (see the module's doc)."""
    if not _digest:
        import numpy

        host = Path(__file__).resolve().parents[1]
        files = sorted(Path(FIRMWARE_DIR).rglob("*.py")) + sorted(Path(FIRMWARE_DIR).rglob("*.json"))
        for name in _RENDER_SOURCES:
            p = host / name
            files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
        h = hashlib.sha256(("%s %s" % (sys.version, numpy.__version__)).encode())
        for f in files:
            if "__pycache__" in f.parts:
                continue
            h.update(f.name.encode())
            h.update(f.read_bytes())
        _digest.append(h.hexdigest()[:20])
    return _digest[0]


def source_digest(paths):
    """A digest of the files at ``paths`` (a directory: its ``*.py`` and ``*.json`` files, below it
    too), for a kept value that depends on code beside the renderer's (``cached(sources=...)``)."""
    h = hashlib.sha256()
    for p in paths:
        p = Path(p)
        files = sorted(list(p.rglob("*.py")) + list(p.rglob("*.json"))) if p.is_dir() else [p]
        for f in files:
            if "__pycache__" in f.parts:
                continue
            h.update(str(f.relative_to(p) if p.is_dir() else f.name).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:20]


def _kept_path(kind, key, sources):
    """(the cache file of (``kind``, ``key``), the key as stored), or (None, key) when the cache
    is off."""
    folder = cache_dir()
    if folder is None:
        return None, key
    if sources:
        key = (key, source_digest(sources))
    ident = hashlib.sha256(repr((kind, key)).encode()).hexdigest()[:24]
    return folder / render_digest() / ("%s-%s.pickle" % (kind, ident)), key


def kept(kind, key, sources=()):
    """(True, the value kept under (``kind``, ``key``)) when an earlier run kept one (see
    ``cached``), else (False, None)."""
    path, key = _kept_path(kind, key, sources)
    if path is None:
        return False, None
    try:
        with open(path, "rb") as fh:
            stored_key, value = pickle.load(fh)
        if stored_key == (kind, key):
            return True, value
    except Exception:  # missing, half-written by a killed run, another layout: render again
        pass
    return False, None


def keep(kind, key, value, sources=()):
    """Keep ``value`` under (``kind``, ``key``) for the next run (see ``cached``); a cache that
    cannot be written is passed by."""
    path, key = _kept_path(kind, key, sources)
    if path is None:
        return
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(((kind, key), value), fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)  # whole or not at all, whoever else writes it at the same time
        tmp = None
    except (OSError, pickle.PicklingError):
        pass
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def cached(kind, key, make, sources=()):
    """``make()``, kept in the cache under (``kind``, ``key``: a tuple of seeds and sizes) and the
    renderer's digest (and ``source_digest(sources)``: any other code the value depends on); read
    back on the next run. A cache that cannot be read or written is passed by (``make()`` runs),
    never an error. (``kept`` and ``keep``: the two halves, for a value made elsewhere.)"""
    found, value = kept(kind, key, sources)
    if found:
        return value
    value = make()
    keep(kind, key, value, sources)
    return value


def median_time_s(fn, repeats=7, min_time_s=0.05, clock=time.perf_counter):
    """Median wall time of one call of ``fn()``, in seconds (``clock=time.process_time``: the
    process's CPU time instead, which other work on a shared machine does not inflate).

    Each repeat runs ``fn`` as many times as it takes to fill ``min_time_s`` (so short calls are not
    lost in timer resolution) and records the mean per call; the median over repeats is returned.
    """
    per_call = []
    for _ in range(repeats):
        n = 0
        t0 = clock()
        while True:
            fn()
            n += 1
            elapsed = clock() - t0
            if elapsed >= min_time_s:
                break
        per_call.append(elapsed / n)
    return statistics.median(per_call)


def interleaved_times(fns, rounds=15, min_time_s=0.05):
    """Wall and CPU time of one call of each of ``fns`` (a dict: name → callable), taken side by
    side: ``rounds`` rounds, each running every one in turn (the order rotated from round to
    round, so that none always runs first or after the same one) as many times as it takes to fill
    ``min_time_s`` of wall time. → {name: (wall s per call, CPU s per call)}, one of each per
    round: a round's figures were taken within a fraction of a second of each other, so load that
    comes and goes falls on all of them alike (``interleaved_ratio``)."""
    names = list(fns)
    out = {k: ([], []) for k in names}
    for r in range(rounds):
        for k in names[r % len(names):] + names[:r % len(names)]:
            fn, n = fns[k], 0
            w0, c0 = time.perf_counter(), time.process_time()
            while True:
                fn()
                n += 1
                wall = time.perf_counter() - w0
                if wall >= min_time_s:
                    break
            out[k][0].append(wall / n)
            out[k][1].append((time.process_time() - c0) / n)
    return out


def interleaved_ratio(num, den):
    """The median over rounds of ``num[r] / den[r]`` (two of ``interleaved_times``' lists), and
    the rounds' quartiles [25 %, 75 %] of it: each round's two figures share that moment's load,
    which their ratio cancels, and the median sets aside the rounds where the load changed between
    them. (None, None) when no round has a figure above 0 to divide by."""
    ratios = [a / b for a, b in zip(num, den) if b > 0]
    if not ratios:
        return None, None
    if len(ratios) == 1:
        return ratios[0], [ratios[0], ratios[0]]
    q1, mid, q3 = statistics.quantiles(ratios, n=4, method="inclusive")
    return mid, [q1, q3]


def default_workers():
    """Worker processes for the bench's CPU-bound work: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class _Done:
    """A call run in this process when its result is asked for (``Pool`` with one worker)."""

    def __init__(self, fn, args, record):
        self._call, self._record = (fn, args), record

    def result(self):
        if self._call is not None:
            fn, args = self._call
            self._call = None
            self._value, busy = _call(fn, args)
            self._record(busy)
        return self._value


class _Handle:
    """A call submitted to the pool's workers: ``result()`` is its value (what the worker's
    ``_call`` returned less its busy time, which the pool keeps)."""

    def __init__(self, future, record):
        self._future = future
        self.future = future  # (for waiting on many: ``Pool.wait``)
        future.add_done_callback(lambda f: record(f.result()[1])
                                 if not f.cancelled() and f.exception() is None else None)

    def result(self):
        return self._future.result()[0]

    def done(self):
        return self._future.done()


def _worker_started():
    """A pool worker's signals: Ctrl-C is the parent's to handle (it stops the workers), and a
    SIGTERM or SIGHUP ends the worker quietly — inside a call as an exception, so that its
    ``finally`` blocks run (a virtual board it started is stopped), idle as a plain exit; never
    with a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _worker_stop)
    sys.unraisablehook = _worker_unraisable


class _Stopped(SystemExit):
    """A worker told to stop (SIGTERM, SIGHUP)."""


def _worker_unraisable(unraisable):
    """A stop that landed in a callback Python cannot raise from (a weakref's, the garbage
    collector's: "Exception ignored in …", with a traceback) is not printed: the stop signal is
    armed again and sent once more a moment later, from another thread, so that it reaches the
    call outside the callback and ends it there. Anything else goes to Python's own hook."""
    if isinstance(unraisable.exc_value, _Stopped):
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, _worker_stop)
        again = threading.Timer(RESTOP_S, os.kill, (os.getpid(), unraisable.exc_value.code - 128))
        again.daemon = True
        again.start()
        return
    sys.__unraisablehook__(unraisable)


def _worker_stop(signum, _frame):
    # once told to stop, a worker ignores the next stop signals, so that they cannot cut its
    # ``finally`` blocks short: once one worker has ended, the executor's own thread terminates
    # every worker it still sees (``terminate_broken``), a second SIGTERM to one already running
    # its ``finally``; SIGKILL after ``STOP_WAIT_S`` still bounds them
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)
    raise _Stopped(128 + signum)


def _call(fn, args):
    """(``fn(*args)``, its busy time: (the function's name, this process's id, start and end on
    the wall clock, CPU seconds)) in a worker; stopped in the middle, the worker ends once the
    call's ``finally`` blocks have run (not back to wait for the next call)."""
    t0, c0 = time.time(), time.process_time()
    try:
        value = fn(*args)
    except _Stopped as exc:
        os._exit(exc.code)
    name = "%s.%s" % (getattr(fn, "__module__", "?").rsplit(".", 1)[-1],
                      getattr(fn, "__qualname__", "?"))
    return value, (name, os.getpid(), t0, time.time(), time.process_time() - c0)


#: How long after a stop swallowed by a callback it is sent again (s, ``_worker_unraisable``).
RESTOP_S = 0.05
#: How long stopped workers get to end (their ``finally`` blocks) before they are killed (s).
STOP_WAIT_S = 2.0
#: How long a killed worker, and then the executor's own thread, get to be gone (s): a bound that
#: only a process the kernel cannot end (stuck in a device) would reach; ``stop`` never hangs.
GONE_WAIT_S = 10.0


def _ended(procs, timeout):
    """Wait up to ``timeout`` s until every process in ``procs`` has exited, seen through its
    sentinel (the pipe end the child held, closed when it exits), without reaping it; the
    processes still running."""
    deadline = time.monotonic() + timeout
    left = [p for p in procs if p.exitcode is None]
    while left:
        ready = multiprocessing.connection.wait([p.sentinel for p in left],
                                                max(0.0, deadline - time.monotonic()))
        left = [p for p in left if p.sentinel not in ready]
        if time.monotonic() >= deadline:
            break
    return left


class Pool:
    """Independent calls of module-level functions in ``workers`` processes, or in this process
    when ``workers`` is 1. Results come back per call and in call order, so a computation whose calls
    are deterministic gives the same figures with any number of workers (the test suite checks
    the core section's). Leaving the ``with`` block waits for every worker to end; leaving it by
    an exception (Ctrl-C, SIGTERM in the parent) drops the calls not started and stops the
    workers at once (``stop``)."""

    def __init__(self, workers):
        self.workers = max(1, int(workers))
        self._ex = None
        #: every finished call's busy time: (name, process id, start, end, CPU seconds) (``busy``)
        self.calls = []
        self._lock = threading.Lock()
        self._handles = []
        if self.workers > 1:
            methods = multiprocessing.get_all_start_methods()
            ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
            self._ex = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                           initializer=_worker_started)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if self._ex is not None:
            if exc_type is None:
                self._ex.shutdown(wait=True)
            else:
                self.stop()
        return False

    def stop(self):
        """Drop the calls not started, end every worker (SIGTERM, then SIGKILL after
        ``STOP_WAIT_S``) and return once each is gone and reaped.

        The executor's own thread reaps its workers too, as it sees them die. Two threads waiting
        for one child race: the loser's wait finds no child and learns no exit status, so a
        worker could still read as alive here for a moment after it was reaped. So the workers'
        ends are seen through their sentinels (which reap nothing), and the executor's thread is
        joined before the workers are: after that every exit status is known."""
        ex, self._ex = self._ex, None
        if ex is None:
            return
        # the executor's own worker processes and thread (no public names for either)
        procs = list((getattr(ex, "_processes", None) or {}).values())
        manager = getattr(ex, "_executor_manager_thread", None)
        ex.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in _ended(procs, STOP_WAIT_S):
            proc.kill()
        _ended(procs, GONE_WAIT_S)
        if manager is not None:
            manager.join(GONE_WAIT_S)
        for proc in procs:
            proc.join(GONE_WAIT_S)

    def submit(self, fn, *args):
        """A handle whose ``result()`` is ``fn(*args)``."""
        if self._ex is None:
            handle = _Done(fn, args, self._record)
        else:
            handle = _Handle(self._ex.submit(_call, fn, args), self._record)
        self._handles.append(handle)
        return handle

    def wait(self, name):
        """Wait for every call submitted and not yet finished, counting them as they finish (the
        progress task ``name``; calls run here, one after the other, with one worker)."""
        if self._ex is None:
            pending = [h for h in self._handles if h._call is not None]
            with progress.task(name, total=len(pending), unit="call") as t:
                for h in pending:
                    h.result()
                    t.update()
            self._handles = []
            return
        pending = [h.future for h in self._handles if not h.future.done()]
        with progress.task(name, total=len(pending), unit="call") as t:
            for _f in as_completed(pending):
                t.update()
        self._handles = []

    def _record(self, busy):
        with self._lock:  # (called from the executor's thread as calls finish)
            self.calls.append(busy)

    def busy(self):
        """[(process id, seconds busy in calls, CPU seconds, calls)] per process, busiest first:
        how evenly the work was spread (the CPU of the boards a call starts is not counted)."""
        per = {}
        with self._lock:
            for _name, pid, t0, t1, cpu in self.calls:
                wall, c, n = per.get(pid, (0.0, 0.0, 0))
                per[pid] = (wall + t1 - t0, c + cpu, n + 1)
        return sorted(((pid,) + v for pid, v in per.items()), key=lambda r: -r[1])

    def map(self, fn, items, name=None):
        """``[fn(x) for x in items]``, the calls spread over the workers; ``name``: the progress
        task that counts them as they finish (``omnihoming.progress``)."""
        futures = [self.submit(fn, x) for x in items]
        if name is None:
            out = [f.result() for f in futures]
        else:
            out = []
            with progress.task(name, total=len(futures), unit="call") as t:
                for f in futures:
                    out.append(f.result())
                    t.update()
        mine = set(map(id, futures))  # collected: nothing left for ``wait`` (nor held for it)
        self._handles = [h for h in self._handles if id(h) not in mine]
        return out

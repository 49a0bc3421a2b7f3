"""Bench section ``faults``: scans through a damaging line (host/omnihoming/rig/faultline.py).

At each damage level - a flip rate f and a drop rate f/2 per byte, both directions (1 % flips +
0.5 % drops at f = 1 %) - every scan is taken by the device session on a *fresh* virtual board
(same arguments, so its first scan is bit-identical to the clean one) behind the fault line:

* ``completed`` of ``scans``, and ``wrong_features``: records that differ from the clean scan
  (index by index, plus any count difference) summed over the completed scans - the promise is 0;
* ``complete_without_repair``, the peer: how many scans the first pass alone (the board's stream,
  no RESEND, no retry) delivered whole, counted from the same scans;
* the session's wall time (handshake + scan) and the bytes both ends put on the line, median,
  and what recovery cost on top of the clean level (``extra_s``, ``extra_line_bytes``);
* the repair work, median: RESEND requests (each names every missing record), the RESEND frames
  written (a request goes out in several copies on a bad line), command retries;
* failures: how many, the slowest one's time (a clear failure must come within a minute), and
  the first one's message.

The clean level is measured in the same run, its sessions one at a time with nothing beside them;
the damaged-line sessions run ``SESSIONS_AT_ONCE`` side by side, the most damaged first (a session
mostly waits on the line: ``cpu_s`` against ``wall_s`` says how little of the machine they used).
A plain run takes 3 scans per level and one at 10 % with 10 s of patience (``--full``: 5 everywhere,
all with the session's own 20 s); quick mode one scan per level up to 2 % (``QUICK_LEVELS``: the
lines that lose most frames take seconds of patience each, and a quick run is a check, not the
quoted figures). Each level reports the patience its sessions had.
"""

import resource
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

from omnihoming.errors import DeviceError
from omnihoming.link.ports import first_contact
from omnihoming.link.session import Device
from omnihoming.rig.faultline import FaultLine, symmetric
from omnihoming.rig.virtual import VirtualBoard

SECTION = "faults"

LEVELS = (0.0, 0.001, 0.01, 0.02, 0.05, 0.10)
#: ... of a quick run (one scan each): the clean line and the damaged ones that recover in about a
#: second (at 5 % a scan takes several seconds, at 10 % it mostly runs out of patience).
QUICK_LEVELS = (0.0, 0.001, 0.01, 0.02)
PATIENCE_S = 20.0  # the session's own default: nothing new for this long is a failure
#: ... but the plain run's one session on the 10 % line, where next to nothing gets through, gives
#: up after this long (what it shows is a clear failure; ``--full`` gives its five the default).
TEN_PERCENT_PATIENCE_S = 10.0
#: Damaged-line sessions run side by side: each mostly waits for the line (a session uses a few
#: per cent of a core: the ``cpu_s`` of a run against its ``wall_s``), so four share the
#: machine without slowing each other.
SESSIONS_AT_ONCE = 4


def _label(flip):
    return "%g%%" % (100 * flip)


def _one(flip, seed, patience_s):
    """One session on a fresh board behind the line: (result or None, error, seconds, counters)."""
    with VirtualBoard() as board:
        first_contact(board.device).close()  # booted; the line starts clean for the session
        to_dev, to_host = symmetric(seed=seed, flip=flip, drop=flip / 2)
        with FaultLine(board.device, to_dev, to_host) as line:
            t0 = time.perf_counter()
            result, error = None, None
            try:
                dev = Device(line.device, progress=False, repair_s=patience_s)
                try:
                    result = dev.scan()
                finally:
                    dev.close()
            except DeviceError as exc:
                error = str(exc)
            elapsed_s = time.perf_counter() - t0
            counters = line.counters()
    return result, error, elapsed_s, counters


def _wrong(records, reference):
    n = abs(len(records) - len(reference))
    return n + sum(1 for a, b in zip(records, reference) if a != b)


def _median(values):
    return statistics.median(values) if values else None


def _cpu_s():
    """CPU seconds of this process and its ended children (the boards) so far."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    boards = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + boards.ru_utime + boards.ru_stime


def _sessions(scans, quick, full):
    """Every session of a run: [(flip, seed, patience_s)], level by level."""
    out = []
    for flip in QUICK_LEVELS if quick and not full else LEVELS:
        n_scans = scans if full or flip < 0.10 else 1
        if flip >= 0.10 and not full:
            patience_s = TEN_PERCENT_PATIENCE_S
        else:
            patience_s = PATIENCE_S
        out.extend((flip, 1 + k, patience_s) for k in range(n_scans))
    return out


def _run_sessions(sessions, at_once):
    """{session: _one(*session)}: the clean ones first, one at a time, then the damaged ones
    ``at_once`` at a time, the most damaged first (they wait longest)."""
    results = {s: _one(*s) for s in sessions if s[0] == 0.0}
    damaged = sorted((s for s in sessions if s[0] > 0.0), key=lambda s: -s[0])
    with ThreadPoolExecutor(max_workers=max(1, at_once)) as ex:
        for s, r in zip(damaged, ex.map(lambda s: _one(*s), damaged)):
            results[s] = r
    return results


def run(quick=False, scans=None, full=False, at_once=SESSIONS_AT_ONCE):
    """``scans`` per level (default 3, the count the promise is checked with; 5 with ``full``, 1
    with ``quick``); the 10 % level, which mostly fails after its patience, gets one scan unless
    ``full`` (a clear failure or a complete scan is what it shows). ``at_once``: damaged-line
    sessions run side by side (1: one after the other)."""
    if scans is None:
        scans = 1 if quick else (5 if full else 3)
    sessions = _sessions(scans, quick, full)
    cpu0, t0 = _cpu_s(), time.perf_counter()
    results = _run_sessions(sessions, at_once)
    wall_s, cpu_s = time.perf_counter() - t0, _cpu_s() - cpu0
    reference = None
    clean_s = clean_bytes = None
    levels = {}
    for flip in (f for f in LEVELS if any(s[0] == f for s in sessions)):
        mine = [s for s in sessions if s[0] == flip]
        n_scans = len(mine)
        times, line_bytes, resends, resend_frames, retries = [], [], [], [], []
        failure_s = []
        completed = wrong = wrong_scans = whole_first_pass = 0
        first_error = None
        for s in mine:
            result, error, elapsed_s, c = results[s]
            if result is None:
                first_error = first_error or error
                failure_s.append(elapsed_s)
                continue
            if reference is None:  # the first clean scan: what every fresh board sees first
                reference = result["records"]
            completed += 1
            bad = _wrong(result["records"], reference)
            wrong += bad
            wrong_scans += 1 if bad else 0
            link = result.get("link")
            if link is None:  # a session without repair counters: cannot tell
                whole_first_pass = None
                link = {}
            elif whole_first_pass is not None and not link.get("resend_requests") \
                    and not link.get("set_crc_mismatches"):
                whole_first_pass += 1
            times.append(elapsed_s)
            line_bytes.append(c["to_host"]["bytes_in"] + c["to_device"]["bytes_in"])
            resends.append(link.get("resend_requests", 0))
            resend_frames.append(link.get("resend_frames", 0))
            retries.append(link.get("retries", 0))
        med_s, med_bytes = _median(times), _median(line_bytes)
        if flip == 0.0:
            clean_s, clean_bytes = med_s, med_bytes
        levels[_label(flip)] = {
            "flip_rate": flip, "drop_rate": flip / 2, "scans": n_scans, "completed": completed,
            "patience_s": mine[0][2] if mine else None,
            "wrong_features": wrong, "wrong_scans": wrong_scans,
            "complete_without_repair": whole_first_pass,
            "median_s": round(med_s, 3) if med_s is not None else None,
            "max_s": round(max(times), 3) if times else None,
            "extra_s": round(med_s - clean_s, 3) if None not in (med_s, clean_s) else None,
            "median_line_bytes": med_bytes,
            "extra_line_bytes": (med_bytes - clean_bytes) if None not in (med_bytes, clean_bytes)
            else None,
            "median_resend_requests": _median(resends),
            "median_resend_frames": _median(resend_frames),
            "median_retries": _median(retries),
            "failures": n_scans - completed,
            "slowest_failure_s": round(max(failure_s), 3) if failure_s else None,
            "first_failure": first_error,
        }
    return {"damage": "flip rate f and drop rate f/2 per byte, both directions; fresh board per "
                      "scan, compared with the clean first scan",
            "patience_s": PATIENCE_S,
            "sessions_at_once": max(1, at_once),
            "sessions": len(sessions),
            "wall_s": round(wall_s, 2),
            "cpu_s": round(cpu_s, 2),
            "reference_features": len(reference) if reference is not None else None,
            "levels": levels}

"""A fault-injecting serial line: a pseudo-terminal relay that damages bytes on purpose.

It sits between a host and a board's device path, like a bad USB cable or a noisy UART::

    host  <->  /dev/pts/M (ours)  <->  relay with faults  <->  /dev/pts/N (the board's)

Both directions pass through their own ``Faults`` injector, seeded, with per-byte rates of

* ``flip``  - one random bit of the byte is inverted (the byte always changes);
* ``drop``  - the byte is lost;
* ``dup``   - the byte is delivered twice;
* ``stall`` - delivery in that direction pauses for ``stall_ms`` (nothing is lost: a busy hub);
* ``cut``   - the line goes dead in that direction for ``cut_ms``: every byte is lost meanwhile
  (a loose plug).

Each injector counts what it did (``counters``). The per-byte decisions are drawn from the
injector's own ``random.Random(seed)`` in a fixed number of draws per byte, so the same bytes in
the same order meet the same flips, drops and duplicates whatever the chunking (stalls and cuts
depend on the clock as well).

Use it from code (tests, ``homing bench``)::

    with FaultLine(board.device, Faults(flip=0.01, drop=0.005, seed=1),
                   Faults(flip=0.01, drop=0.005, seed=2)) as line:
        dev = Device(line.device)

or from a shell as an outside relay (``tools/faultline.py``, the same ``main()``)::

    python tools/faultline.py --device /dev/pts/N --flip 0.01 --drop 0.005 --seed 1

which prints its own device path as the first line of stdout and relays until interrupted, then
prints its counters as one JSON line on stderr.
"""

import json
import os
import pty
import random
import select
import sys
import threading
import time
import tty

from omnihoming.errors import BadInput, DeviceError

_RATES = ("flip", "drop", "dup", "stall", "cut")
# Bytes waiting for a side that does not read are dropped beyond this, as board.py's relay does.
_MAX_PENDING_BYTES = 65536
_REOPEN_S = 0.2  # a vanished device path is tried again this often


class Faults:
    """One direction's damage: ``apply(data, now_s)`` returns what gets through."""

    def __init__(self, flip=0.0, drop=0.0, dup=0.0, stall=0.0, cut=0.0, stall_ms=50.0,
                 cut_ms=100.0, seed=1):
        rates = {"flip": flip, "drop": drop, "dup": dup, "stall": stall, "cut": cut}
        for name, value in rates.items():
            if not 0.0 <= float(value) <= 1.0:
                raise BadInput("--%s %r: a rate per byte must be between 0 and 1" % (name, value))
        if float(stall_ms) < 0 or float(cut_ms) < 0:
            raise BadInput("stall and cut durations must not be negative")
        self.flip = float(flip)
        self.drop = float(drop)
        self.dup = float(dup)
        self.stall = float(stall)
        self.cut = float(cut)
        self.stall_s = float(stall_ms) / 1000.0
        self.cut_s = float(cut_ms) / 1000.0
        self.seed = seed
        self._rng = random.Random(seed)
        self.hold_until = 0.0  # a stall: nothing is delivered before this (monotonic s)
        self.dead_until = 0.0  # a cut: every byte before this is lost
        self.counters = dict.fromkeys(("bytes_in", "bytes_out", "flipped", "dropped",
                                       "duplicated", "stalls", "cuts", "cut_bytes"), 0)

    @property
    def clean(self):
        return not (self.flip or self.drop or self.dup or self.stall or self.cut)

    def apply(self, data, now_s=None):
        """The bytes of ``data`` that get through (damaged); updates the counters."""
        c = self.counters
        c["bytes_in"] += len(data)
        if self.clean:
            c["bytes_out"] += len(data)
            return bytes(data)
        if now_s is None:
            now_s = time.monotonic()
        rnd = self._rng.random
        flip, drop, dup, stall, cut = self.flip, self.drop, self.dup, self.stall, self.cut
        p_drop = flip + drop
        p_dup = p_drop + dup
        out = bytearray()
        for b in data:
            # fixed draws per byte: which fault, which bit, stall, cut (reproducible per byte)
            u = rnd()
            bit = rnd()
            u_stall = rnd()
            u_cut = rnd()
            if u_cut < cut and now_s >= self.dead_until:
                self.dead_until = now_s + self.cut_s
                c["cuts"] += 1
            if now_s < self.dead_until:
                c["cut_bytes"] += 1
                continue
            if u_stall < stall:
                self.hold_until = now_s + self.stall_s
                c["stalls"] += 1
            if u < flip:
                out.append(b ^ (1 << int(bit * 8)))
                c["flipped"] += 1
            elif u < p_drop:
                c["dropped"] += 1
            elif u < p_dup:
                out.append(b)
                out.append(b)
                c["duplicated"] += 1
            else:
                out.append(b)
        c["bytes_out"] += len(out)
        return bytes(out)


def _open_raw(path):
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        if os.isatty(fd):
            tty.setraw(fd)  # binary-clean: no echo, no CR/LF translation, no signals on 0x03
    except OSError:
        pass
    return fd


class FaultLine:
    """The relay: ``start()`` opens the device and a new pty, returns our device path."""

    def __init__(self, device, to_device=None, to_host=None):
        self.target = device
        self.to_device = to_device or Faults()
        self.to_host = to_host or Faults()
        self.device = None
        self.device_reopens = 0
        self._fd_dev = None
        self._master = self._slave = None
        self._thread = None
        self._stopping = threading.Event()

    def start(self):
        try:
            self._fd_dev = _open_raw(self.target)
        except OSError as exc:
            raise DeviceError("faultline: cannot open %s: %s" % (self.target, exc)) from None
        self._master, self._slave = pty.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.device = os.ttyname(self._slave)
        self._thread = threading.Thread(target=self._relay, name="faultline", daemon=True)
        self._thread.start()
        return self.device

    def counters(self):
        return {"to_device": dict(self.to_device.counters), "to_host": dict(self.to_host.counters),
                "device_reopens": self.device_reopens}

    def _relay(self):
        # q[0]: bytes for the device (from the host), q[1]: bytes for the host (from the device)
        q = [bytearray(), bytearray()]
        faults = (self.to_device, self.to_host)
        next_reopen = 0.0
        while not self._stopping.is_set():
            m, d = self._master, self._fd_dev
            now = time.monotonic()
            if d is None and now >= next_reopen:
                try:
                    d = self._fd_dev = _open_raw(self.target)
                    self.device_reopens += 1
                except OSError:
                    next_reopen = now + _REOPEN_S
            rlist = [m] + ([d] if d is not None else [])
            wlist = []
            if q[1] and now >= self.to_host.hold_until:
                wlist.append(m)
            if q[0] and d is not None and now >= self.to_device.hold_until:
                wlist.append(d)
            hold = [f.hold_until - now for f, qq in zip(faults, q) if qq and f.hold_until > now]
            try:
                readable, writable, _ = select.select(rlist, wlist, [], min([0.05] + hold))
            except (OSError, ValueError):
                break
            now = time.monotonic()
            for fd in readable:
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    data = b""
                if not data:
                    if fd == d:  # the board's device went away: try it again shortly
                        self._close_dev()
                        next_reopen = now + _REOPEN_S
                    else:
                        time.sleep(0.005)  # no host has our pty open: EIO until one does
                    continue
                k = 0 if fd == m else 1
                queue = q[k]
                queue += faults[k].apply(data, now)
                if len(queue) > _MAX_PENDING_BYTES:
                    del queue[:len(queue) - _MAX_PENDING_BYTES]
            for fd in writable:
                k = 1 if fd == m else 0
                try:
                    n = os.write(fd, q[k])
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    n = len(q[k])  # nobody to deliver to: lost, as on a real line
                del q[k][:n]

    def _close_dev(self):
        fd, self._fd_dev = self._fd_dev, None
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass

    def stop(self):
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
            self._thread = None
        self._close_dev()
        for fd in (self._master, self._slave):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = None

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


def symmetric(seed=1, **rates):
    """``(to_device, to_host)`` injectors with the same rates, seeded apart."""
    return Faults(seed=2 * seed, **rates), Faults(seed=2 * seed + 1, **rates)


def build_parser():
    import argparse

    ap = argparse.ArgumentParser(
        prog="faultline",
        description="Relay a serial device through a new pseudo-terminal, damaging bytes on "
                    "purpose. Prints its own device path first, relays until interrupted, then "
                    "prints its counters (JSON) on stderr.")
    ap.add_argument("--device", required=True, metavar="DEV", help="the board's device path")
    for name, what in (("flip", "one bit of a byte inverted"), ("drop", "a byte lost"),
                       ("dup", "a byte delivered twice"),
                       ("stall", "delivery pauses for --stall-ms"),
                       ("cut", "the line goes dead for --cut-ms")):
        ap.add_argument("--" + name, type=float, default=0.0, metavar="RATE",
                        help="per byte: %s (default 0)" % what)
    ap.add_argument("--stall-ms", type=float, default=50.0, help="length of a stall (default 50)")
    ap.add_argument("--cut-ms", type=float, default=100.0, help="length of a cut (default 100)")
    ap.add_argument("--direction", choices=("both", "to-host", "to-device"), default="both",
                    help="which way the faults apply (default both)")
    ap.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    ap.add_argument("--stats", metavar="FILE",
                    help="also keep the counters (JSON) in FILE, rewritten every second")
    return ap


def _write_stats(path, line):
    tmp = "%s.tmp" % path
    with open(tmp, "w") as f:
        json.dump(line.counters(), f, sort_keys=True)
    os.replace(tmp, path)


def main(argv=None):
    import signal

    args = build_parser().parse_args(argv)
    rates = {k: getattr(args, k) for k in _RATES}
    try:
        to_device, to_host = symmetric(args.seed, stall_ms=args.stall_ms, cut_ms=args.cut_ms,
                                       **rates)
        if args.direction == "to-host":
            to_device = Faults(seed=2 * args.seed)
        elif args.direction == "to-device":
            to_host = Faults(seed=2 * args.seed + 1)
        line = FaultLine(args.device, to_device, to_host)
        line.start()
    except (BadInput, DeviceError) as exc:
        print("faultline: %s" % exc, file=sys.stderr)
        return exc.status
    stop = threading.Event()

    def on_signal(_sig, _frame):
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    print(line.device, flush=True)
    try:
        while not stop.wait(1.0):
            if args.stats:
                _write_stats(args.stats, line)
    finally:
        line.stop()
        if args.stats:
            _write_stats(args.stats, line)
        print(json.dumps(line.counters(), sort_keys=True), file=sys.stderr, flush=True)
    return 0

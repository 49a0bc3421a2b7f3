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
import random
import sys
import threading
import time

from omnihoming.errors import BadInput, DeviceError
from omnihoming.rig.relay import BOARD, HOST, Relay, open_pty, open_raw

_RATES = ("flip", "drop", "dup", "stall", "cut")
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


class FaultLine(Relay):
    """The relay (rig/relay.py: our pty is HOST, the board's device BOARD): ``start()`` opens the
    device and a new pty, returns our device path."""

    thread_name = "faultline"

    def __init__(self, device, to_device=None, to_host=None):
        Relay.__init__(self)
        self.target = device
        self.to_device = to_device or Faults()
        self.to_host = to_host or Faults()
        self.device = None
        self.device_reopens = 0
        self._fd_dev = None
        self._master = self._slave = None
        self._next_reopen = 0.0

    def start(self):
        try:
            self._fd_dev = open_raw(self.target)
        except OSError as exc:
            raise DeviceError("faultline: cannot open %s: %s" % (self.target, exc)) from None
        self._master, self._slave, self.device = open_pty()
        self.start_relay()
        return self.device

    def counters(self):
        return {"to_device": dict(self.to_device.counters), "to_host": dict(self.to_host.counters),
                "device_reopens": self.device_reopens}

    # -- relay hooks ----------------------------------------------------------------------------
    def fd(self, side):
        return self._master if side == HOST else self._fd_dev

    def received(self, side, data, now):
        # bytes from the host go to the device through to_device's faults, and the other way
        return (self.to_device if side == HOST else self.to_host).apply(data, now)

    def hold_until(self, side):
        return (self.to_host if side == HOST else self.to_device).hold_until

    def closed(self, side, now):
        if side == BOARD:  # the board's device went away: try it again shortly
            self._close_dev()
            self._next_reopen = now + _REOPEN_S
        else:
            time.sleep(0.005)  # no host has our pty open: EIO until one does

    def tick(self, now):
        if self._fd_dev is None and now >= self._next_reopen:
            try:
                self._fd_dev = open_raw(self.target)
                self.device_reopens += 1
            except OSError:
                self._next_reopen = now + _REOPEN_S

    def _close_dev(self):
        fd, self._fd_dev = self._fd_dev, None
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass

    def stop(self):
        self.stop_relay()
        self._close_dev()
        for fd in (self._master, self._slave):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = None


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

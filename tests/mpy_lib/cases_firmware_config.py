"""Cases of the board's configuration surface (tests/test_firmware_config.py): a small fake board
(360 samples of 1°, a bright panel over samples 90..179, the index at sample 5) scanned by the
Scanner that ``main.make_service`` builds, once with config's defaults and once with a FW_CONFIG."""

import sys

import cases
import config
import main
import scanner
from fakehw import FakeClock


class TT:
    def __init__(self, clock, late=0, index=True):
        self.clock, self.pos, self.late, self.index = clock, 0, late, index
        self.samples_per_rev = 360
        self.motor_steps_per_rev = 360
        self.step_period_us = 100

    def advance(self):
        self.pos += 1
        self.clock.advance(100)

    def at_index(self):
        # the mark at sample 5, then (a motor losing steps) `late` samples after each revolution
        p = self.pos - 5
        return self.index and (p == 0 or (p >= 360 and (p - self.late) % 360 == 0))


class Line:
    def __init__(self, tt):
        self.tt = tt

    def read(self):
        p = (self.tt.pos - 5) % 360
        return 3000 if 90 <= p < 180 else 1000


class Sonar:
    def __init__(self):
        self.max_seen = 0

    def cycle_us(self, max_mm):
        return 0

    def fire(self, max_mm):
        self.max_seen = max_mm

    def echo_mm(self):
        return 1000


class Board:
    pass


def board(fw, late=0, index=True):
    b = Board()
    b.clock = FakeClock()
    b.turntable = TT(b.clock, late, index)
    b.line = Line(b.turntable)
    b.sonar = Sonar()
    b.pose = None
    b.BOARD_KIND = 1
    b.FW_CONFIG = fw
    return b


def scan(fw, args=(0, 0, 0, 0), late=0, index=True):
    """One scan of the fake board with FW_CONFIG ``fw``; the host's line is stdin, which the
    parameters were read from to its end (cases.main): a line that stays quiet."""
    b = board(fw, late, index)
    svc = main.make_service(b, sys.stdin.buffer, cases.Nowhere())
    sc = svc.scanner
    progress_frames = [0]
    send_progress = svc.tx.progress

    def progress(*a):
        progress_frames[0] += 1
        return send_progress(*a)

    svc.tx.progress = progress  # before prepare(), which binds it for the revolution
    out = {"check": sc.check(*args)}
    if out["check"]:
        return out
    try:
        sc.prepare(1)
        sc.acquire()
        sc.process()
        out["fault"] = None
    except scanner.ScanFault as e:
        out["fault"] = [e.code, e.detail]
    det = sc.detector
    fig = sc.figures()
    out.update({"pings": fig["pings"], "tof_limit_ms": fig["tof_limit_ms"],
                "lost": fig["lost_steps"], "progress": progress_frames[0],
                "max_mm": b.sonar.max_seen, "features": sc.n_features,
                "max_features": fig["max_features"],
                "viper": det.use_viper if det else None})
    return out


def runs(cases):
    """config.SETTINGS, and for each case ``[FW_CONFIG, what changes, scan args...]`` the scan
    with the defaults and the scan with FW_CONFIG (the same args)."""
    return {"settings": list(config.SETTINGS),
            "runs": [[scan({}, *c[2:]), scan(c[0], *c[2:])] for c in cases]}


def refusals(configs):
    """config.resolve's answer to each FW_CONFIG: "accepted", or its ValueError's message."""
    out = []
    for fw in configs:
        try:
            config.resolve(fw)
            out.append("accepted")
        except ValueError as e:
            out.append(str(e))
    return out


if __name__ == "__main__":
    cases.main(globals())

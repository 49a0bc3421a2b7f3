"""Cases of the board's runtime (scanner.py, service.py, main.py, selftest.py) under the unix
port: tests/test_firmware_runtime.py. Every Scanner is the one ``main.make_service`` builds; its
host line is stdin, read to its end for the parameters (cases.main): a line that stays quiet."""

import sys

import cases
import config
import main
import scanner
from fakehw import FakeClock


def acquire_locked():
    """The virtual board's revolution (PROGRESS every 10 ddeg) with the heap locked: [the SCAN
    check's code, 'no-alloc' or 'alloc', samples done, pings, frames sent]."""
    from boards.virtual import hw

    svc = main.make_service(hw, sys.stdin.buffer, cases.Nowhere())
    sc = svc.scanner
    check = sc.check(0, 0, 0, 10)
    sc.prepare(1)
    r = cases.locked_acquire(sc)
    return [check, r, sc.figures()["done"], sc.figures()["pings"], svc.tx.frames_sent]


def largest_tof():
    """[the flight time (µs) to 65535 mm at config's air temperature, the most pings a revolution
    takes (SONAR_MIN_STEP_DDEG)]."""
    return [scanner.tof_us(65535, config.sound_mm_per_s(config.AIR_TEMP_C)),
            config.DDEG_PER_REV // config.SONAR_MIN_STEP_DDEG]


class Table:
    # a table that trails the steps queued: right after advance() it is one sample behind, once the
    # step's time has passed (a sleep) it is there — as the RP2040's stepper with its backlog
    samples_per_rev = 360
    motor_steps_per_rev = 360
    step_period_us = 100

    def __init__(self):
        self.pos = 0
        self.fresh = False

    def advance(self):
        self.pos += 1
        self.fresh = True

    def at_index(self):
        real = self.pos - (1 if self.fresh else 0)
        return real >= 7 and (real - 7) % 360 == 0     # the mark at sample 7


class Clock(FakeClock):
    """The fake clock; a sleep lets the table catch up with its steps."""

    def __init__(self, table):
        FakeClock.__init__(self)
        self.table = table

    def sleep_us(self, n):
        if n > 0:
            self.table.fresh = False
        FakeClock.sleep_us(self, n)


class Line:
    def read(self):
        return 1000


class Sonar:
    def cycle_us(self, max_mm):
        return 0

    def fire(self, max_mm):
        pass

    def echo_mm(self):
        return 1000


class Board:
    pass


def lagging_table():
    """A board whose table trails its steps, homed and turned once: {lost steps, the table's
    position after the revolution}. acquire() raising fails the case."""
    b = Board()
    b.turntable = Table()
    b.line, b.sonar, b.clock = Line(), Sonar(), Clock(b.turntable)
    b.pose, b.BOARD_KIND, b.FW_CONFIG = None, 1, {}
    svc = main.make_service(b, sys.stdin.buffer, cases.Nowhere())
    sc = svc.scanner
    sc.check(0, 0, 0, 0)
    sc.prepare(1)
    sc.acquire()
    return {"lost": sc.figures()["lost_steps"], "homed_at": b.turntable.pos}


def selftest_timing(period_us, read_us=0):
    """selftest.checks of the virtual board with its step period set to ``period_us`` and, with
    ``read_us``, each line read made that many real microseconds longer (a sleep on the unix port's
    own clock, which the timing check reads: the work a step does, whatever the machine's speed)."""
    import time

    import selftest
    from boards.virtual import hw

    hw.turntable.step_period_us = period_us
    if read_us:
        fast = hw.line.read

        def slow_read():
            time.sleep_us(read_us)
            return fast()

        hw.line.read = slow_read
    return selftest.checks(hw)


if __name__ == "__main__":
    cases.main(globals())

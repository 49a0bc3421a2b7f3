"""The RP2040 board on the pin-level fakes under CPython, as the probes that count and charge its
Python work run it (probe_rp2040_ops.py, probe_rp2040_scan.py). Test and bench only.

``start(firmware_dir)``: the firmware and this folder on ``sys.path``, CPython's ``time`` given the
board's ticks from a ``FakeClock`` (returned), the PIO/DMA simulator on that clock, and
``select.poll`` with MicroPython's ``ipoll`` (``fakehw.Poll``). ``Rig(clock, ...)``: the board built
by its own builder from the shipped board.json, the chip models on its pins (the index mark
``mark_at`` motor steps from the start, every ``lose_every``-th step lost), and the link service
``main.make_service`` makes on a quiet line (the host writes nothing), its frames written nowhere.
"""

import os
import sys
import time

LIB = os.path.dirname(os.path.abspath(__file__))


def start(firmware_dir):
    sys.path[:0] = [os.path.abspath(firmware_dir), LIB]
    import fakehw
    import rp2
    import select

    clock = fakehw.FakeClock()
    for name in ("ticks_us", "ticks_diff", "ticks_add", "sleep_us"):
        setattr(time, name, getattr(clock, name))  # CPython's time has no ticks: the board's clock
    rp2.attach_clock(clock)
    select._cpython_poll = select.poll
    select.poll = fakehw.Poll  # the service's ipoll
    return clock


class Board:
    """The wiring interface, as boards/rp2040/hw.py exports it (on the fake clock)."""


class Null:
    def write(self, buf):
        return len(buf)


class Rig:
    def __init__(self, clock, samples=None, mark_at=50, lose_every=0):
        import fakehw
        import machine
        import main
        from boards.rp2040 import builder

        cfg = builder.load_config()
        if samples:
            cfg["turntable"]["samples_per_rev"] = samples
        self.cfg = cfg
        tt, line, sonar, fw = builder.build(cfg, clock=clock)
        pins = cfg["pins"]
        M = tt.motor_steps_per_rev
        self.magnet = fakehw.IndexMagnet(machine.PINS[pins["step"]], machine.PINS[pins["index"]], M,
                                         width=20, at=mark_at, lose_every=lose_every)
        self.echo = fakehw.HCSR04(machine.PINS[pins["sonar_trigger"]],
                                  machine.PINS[pins["sonar_echo"]], clock)
        self.chip = fakehw.TSL1401(machine.PINS[pins["line_si"]], machine.PINS[pins["line_clk"]],
                                   machine.ADCS[pins["line_ao"]])
        b = Board()
        b.turntable, b.line, b.sonar, b.clock, b.pose, b.BOARD_KIND, b.FW_CONFIG = \
            tt, line, sonar, clock, None, 1, fw
        self.board, self.turntable, self.line = b, tt, line
        quiet, self._host = os.pipe()  # a quiet line: the host writes nothing
        self.svc = main.make_service(b, os.fdopen(quiet, "rb", buffering=0), Null())

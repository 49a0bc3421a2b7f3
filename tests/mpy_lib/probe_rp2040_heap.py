"""Heap of the RP2040 firmware on the unix port (x64 ``.mpy``), import by import, with the pin-level
fakes loaded first and measured apart. Test and bench only (``homing bench``, section firmware).

``micropython probe_rp2040_heap.py`` (run in an RP2040 image's directory, which is on MICROPYPATH
after this one, with boards/rp2040/board.json beside it) prints one JSON line: ``breakdown``, a
list of [step, bytes added since the last step, after a collection]; ``peak``, the scanner's heap
peak (``figures()["heap_peak"]``); ``modules``, the firmware modules a scanning board holds (the
``.mpy`` ones in ``sys.modules``: not the fakes, not the unloaded builder).

The steps: the fakes; the same fake objects the wiring will construct (pins, ADC, two state
machines, two DMA channels: native and static on the chip, Python objects here, so the bench takes
their cost off the wiring's figure); the reserved buffers; each module; the wiring (the board built
at import); the rig's chip models (fakes again); the service, scanner and detector made by
``main.make_service``; a scan's processing. The revolution allocates nothing (tests/test_rp2040_hw.py
runs it under ``heap_lock``), so the peak is after ``prepare`` or after processing, on any profile.
"""

# (the names bound here, and their order, set when the probe's own globals dictionary grows,
# which lands among the firmware's objects: the figures compare across changes only unchanged)
import gc
import json
import sys

import micropython  # noqa: F401
import machine
import rp2
import fakehw
from fakehw import FakeClock

rp2.LOG_SIZE = 8
clock = FakeClock()
rp2.attach_clock(clock)
out = []
last = [0]


def m(tag):
    """Record the heap in use after a collection against the step just taken."""
    gc.collect()
    a = gc.mem_alloc()
    out.append((tag, a - last[0]))
    last[0] = a


m("fakes")


@rp2.asm_pio(sideset_init=rp2.PIO.OUT_LOW)
def _p():
    pull(block)  # noqa: F821  (the PIO assembler's names)


shadow = [machine.Pin(40 + k, machine.Pin.OUT) for k in range(9)]
shadow.append(machine.ADC(shadow[0]))
shadow += [rp2.StateMachine(0, _p, freq=2000000, sideset_base=shadow[1]),
           rp2.StateMachine(4, _p, freq=5000000, sideset_base=shadow[2]), rp2.DMA(), rp2.DMA()]
gc.collect()
m("fake objects like the wiring's")
import main  # noqa: E402

main.reserve()
m("reserved buffers")
import wire  # noqa: E402,F401

m("wire")
import edges  # noqa: E402,F401

m("edges")
import config  # noqa: E402

m("config")
del config  # main.settings unloads it: hold no reference here
import scanner  # noqa: E402,F401
import service  # noqa: E402,F401

m("scanner+service")
from boards.rp2040 import stepper, turntable, index, sonar, tsl1401  # noqa: E402,F401

m("rp2040 drivers")
from boards.rp2040 import hw  # noqa: E402

m("rp2040 wiring (hw.py + the board built at import)")
P = json.load(open("boards/rp2040/board.json"))["pins"]
M = hw.turntable.motor_steps_per_rev
magnet = fakehw.IndexMagnet(machine.PINS[P["step"]], machine.PINS[P["index"]], M, width=20, at=50)
echo = fakehw.HCSR04(machine.PINS[P["sonar_trigger"]], machine.PINS[P["sonar_echo"]], clock)
chip = fakehw.TSL1401(machine.PINS[P["line_si"]], machine.PINS[P["line_clk"]],
                      machine.ADCS[P["line_ao"]])
m("fakes")
hw.clock = clock
for d in (hw.turntable._stepper, hw.sonar):
    d._clock = clock
hw.sonar._ticks_us = clock.ticks_us


class Null:
    def write(self, b):
        return len(b)


svc = main.make_service(hw, sys.stdin.buffer, Null())
m("service, scanner, detector (config unloaded)")
sc = svc.scanner
sc.check(0, 0, 0, 0)
sc.prepare(1)
sc.process()
m("after a scan")
mods = sorted(k for k, v in sys.modules.items() if getattr(v, "__file__", "").endswith(".mpy"))
print(json.dumps({"breakdown": out, "peak": sc.figures()["heap_peak"], "modules": mods}))

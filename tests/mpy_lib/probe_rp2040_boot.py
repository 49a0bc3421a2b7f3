"""Boot and a full scan of the RP2040 firmware on the fakes in the board's boot order
(``main.boot``: the buffers reserved, the board wired, the service made), served over stdin/stdout
as on a board: one SCAN frame in, its frames out. Test and bench only (``homing bench --full``,
the smallest heap).

The bench compiles this probe and the fakes to ``.mpy`` for x64 (as the firmware is), so that no
parser debris of theirs is left in the heap, and imports it in an RP2040 image's directory under
``-X heapsize``. The rig's chip models are made before the boot on stand-in pins (GPIO 100+) and
moved onto the board's pins after it, so that their objects lie below the firmware's (nothing of
theirs is on a chip). On stderr, one line ``RESULT {json}``: the scan's outcome, the heap held
before the boot (``base``: the fakes, the models, this probe, the interpreter's own), the scan's
peak in use and the usable heap. ``micropython.qstr_info()`` on stdout before the first frame and
after the last (the host skips it; the bench reads the interned names' pools from it).
"""

import gc
import json
import sys

import fakehw
import machine
import micropython
import rp2

rp2.LOG_SIZE = 8
clock = fakehw.FakeClock()
rp2.attach_clock(clock)
P = json.load(open("boards/rp2040/board.json"))["pins"]
M = 12000


def stand_in(k):
    return machine.Pin(100 + k)


magnet = fakehw.IndexMagnet(stand_in(0), stand_in(1), M, width=20, at=50)
echo = fakehw.HCSR04(stand_in(2), stand_in(3), clock)


class Scene(fakehw.TSL1401):  # the line sensor's scene: a bright quarter of the turn
    def adc_raw(self, adc):
        p = (magnet.position - magnet.at) % M
        return 3000 if M // 4 <= p < M // 2 else 1000


chip = Scene(stand_in(4), stand_in(5), machine.ADC(stand_in(6)))
micropython.qstr_info()           # on stdout before the first frame (the host skips it)
# every global of this probe bound now, so that its own dictionary does not grow among the
# firmware's objects
main = svc = hw = PINS = d = sc = fig = base = None
gc.collect()
base = gc.mem_alloc()
import main  # noqa: E402,F811

svc = main.boot("rp2040")
hw = main.wiring("rp2040")
PINS = machine.PINS
PINS[P["step"]].device = magnet
magnet.index = PINS[P["index"]]
magnet._update()  # the hall pin's level at the magnet's position
echo.trig = PINS[P["sonar_trigger"]]
echo.echo = PINS[P["sonar_echo"]]
echo.trig.device = echo.echo.device = echo
chip.si = PINS[P["line_si"]]
chip.clk = PINS[P["line_clk"]]
chip.adc = machine.ADCS[P["line_ao"]]
chip.si.device = chip.clk.device = chip.adc.device = chip
hw.clock = clock
for d in (hw.turntable._stepper, hw.sonar):
    d._clock = clock
hw.sonar._ticks_us = clock.ticks_us
svc.run()
sc = svc.scanner
fig = sc.figures()
sys.stderr.write("RESULT " + json.dumps({
    "scanned": sc.has_scan, "features": sc.n_features, "peak": fig["heap_peak"], "base": base,
    "usable": gc.mem_alloc() + gc.mem_free(), "lost": fig["lost_steps"],
    "violations": chip.violations}) + "\n")
micropython.qstr_info()           # after the last frame

"""Operations per 0.1° step of the RP2040 firmware on the pin-level fakes, under CPython: the
firmware's Python bytecodes (CPython's opcode trace of the same source, by module) and its calls
into the hardware (machine, rp2, the fakes' clock), in a window of 360 steps of a real scan (36
pings). Test and bench only (``homing bench``, section firmware).

``python probe_rp2040_ops.py FIRMWARE_DIR '{json}'`` prints one JSON line. Parameters (all
optional): ``full`` (run the whole revolution, for its scan figures, true; else the scan is
stopped after the window), ``start`` (the first counted step, 100), ``steps`` (the window, 360).

The board is built by the board's own builder from the shipped board.json and the Scanner is the
one ``main.make_service`` makes, polling an idle line (its ``ipoll`` answers nothing, at no
charge: the poll is native on the board). The viper code of the board (the line sensor's sum, the
link's CRC, COBS and copy loops, whose plain-Python references CPython runs) is counted as one
call each, not as bytecodes.
"""

import json
import os
import sys
import time

FW = os.path.abspath(sys.argv[1])
LIB = os.path.dirname(os.path.abspath(__file__))
P = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
sys.path[:0] = [FW, LIB]

from fakehw import FakeClock  # noqa: E402

clock = FakeClock()
for _name in ("ticks_us", "ticks_diff", "ticks_add", "sleep_us"):
    setattr(time, _name, getattr(clock, _name))  # CPython's time has no ticks: the board's clock

import fakehw  # noqa: E402
import machine  # noqa: E402
import rp2  # noqa: E402

rp2.attach_clock(clock)
import select  # noqa: E402

select._cpython_poll = select.poll
select.poll = fakehw.Poll  # the service's ipoll

from boards.rp2040 import builder  # noqa: E402
import main  # noqa: E402
import scanner  # noqa: E402
import wire  # noqa: E402

FULL = P.get("full", True)
START = P.get("start", 100)
N = P.get("steps", 360)
THIS = os.path.abspath(__file__)

cfg = builder.load_config()
tt, line, sonar, fw = builder.build(cfg, clock=clock)
pins = cfg["pins"]
M = tt.motor_steps_per_rev
magnet = fakehw.IndexMagnet(machine.PINS[pins["step"]], machine.PINS[pins["index"]], M, width=20,
                            at=50)
echo = fakehw.HCSR04(machine.PINS[pins["sonar_trigger"]], machine.PINS[pins["sonar_echo"]], clock)
chip = fakehw.TSL1401(machine.PINS[pins["line_si"]], machine.PINS[pins["line_clk"]],
                      machine.ADCS[pins["line_ao"]])


class Board:
    """The wiring interface, as boards/rp2040/hw.py exports it (on the fake clock)."""


b = Board()
b.turntable, b.line, b.sonar, b.clock, b.pose, b.BOARD_KIND, b.FW_CONFIG = \
    tt, line, sonar, clock, None, 1, fw


class Null:
    def write(self, buf):
        return len(buf)


quiet, _host = os.pipe()  # a quiet line: the host writes nothing
svc = main.make_service(b, os.fdopen(quiet, "rb", buffering=0), Null())
svc._ipoll = lambda timeout_ms: ()  # nothing came (the board's ipoll is native: not charged)
sc = svc.scanner

# a STOP frame as the host sends it, to end the scan after the window (not ``full``)
_stop = []
wire.Sender(lambda buf, n: _stop.append(bytes(buf[:n])))._send(wire.T_STOP, 0)
STOP = _stop[0]

ops = {}
calls = {}
steps = [-(1 << 30)]  # counting starts with the revolution


def local(frame, event, arg):
    if event == "opcode":
        k = frame.f_code.co_filename[len(FW) + 1:]
        ops[k] = ops.get(k, 0) + 1
    return local


def tracer(frame, event, arg):
    fn = frame.f_code.co_filename
    caller = frame.f_back.f_code.co_filename if frame.f_back else ""
    if fn.startswith(FW):
        if frame.f_code.co_name == "_sum16_ref":  # its viper twin on the board: one native call
            calls["tsl1401._sum16 (viper)"] = calls.get("tsl1401._sum16 (viper)", 0) + 1
            return None
        if fn.endswith("/wire_ref.py"):  # the CRC, COBS and copy loops: viper on the board
            k = "wire." + frame.f_code.co_name + " (viper)"
            calls[k] = calls.get(k, 0) + 1
            return None
        frame.f_trace_opcodes = True
        return local
    if event == "call" and caller.startswith(FW) and fn.startswith(LIB) and fn != THIS:
        k = fn[len(LIB) + 1:-3] + "." + frame.f_code.co_qualname
        calls[k] = calls.get(k, 0) + 1
    return None


def _trace_stack(on):
    f = sys._getframe(2)
    while f is not None:
        if f.f_code.co_filename.startswith(FW):
            f.f_trace = local if on else None
            f.f_trace_opcodes = on
        f = f.f_back


_read_byte = type(svc)._read_byte


def read_byte(timeout_ms):
    """The service's per-step read (once a step, from its poll): the window's start and end."""
    steps[0] += 1
    if steps[0] == START:
        sys.settrace(tracer)
        _trace_stack(True)
    elif steps[0] == START + N:
        sys.settrace(None)
        _trace_stack(False)
        if not FULL:  # the window is all we count: the host's STOP arrives
            svc.rx.feed(STOP, 0, len(STOP))
            return svc.rx.status >= 0
    return _read_byte(svc, timeout_ms)


svc._read_byte = read_byte
sc.check(0, 0, 0, 450)
sc.prepare(1)
steps[0] = 0  # count the revolution's steps, not homing's
try:
    sc.acquire()
except scanner.ScanFault:
    pass
fig = sc.figures()
print(json.dumps({"full": FULL, "ops": ops, "calls": calls, "steps": N,
                  "step_period_us": tt.step_period_us, "scan_us": fig["scan_us"],
                  "tof_limit_ms": fig["tof_limit_ms"], "lost": fig["lost_steps"],
                  "gaps": tt._stepper.gaps, "pings": fig["pings"], "line_waits": line.waits,
                  "frame_us": line.frame_us(), "violations": chip.violations}))

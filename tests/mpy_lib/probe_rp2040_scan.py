"""One revolution of the RP2040 board on the pin-level fakes, under CPython, with the chip's cost
of the firmware's Python work charged to the fake clock (``chipcost.py``). Test and bench only.

``python probe_rp2040_scan.py FIRMWARE_DIR '{json}'`` prints one JSON line. Parameters (all
optional): ``samples`` (samples per revolution, 3600), ``loop`` ("scanner": the firmware's
``Scanner.acquire``; "relative": the previous loop, ``relative_loop.py``), ``cost`` (charge the
work, true), ``lose_every`` (the motor loses every n-th pulse, 0), ``progress_ddeg`` (450: the
host's default), ``mark_at`` (motor steps from the start to the index mark, 50).

The board is built by the board's own builder from the shipped board.json; the service is the
firmware's (its per-step poll on an idle line, frames written nowhere) and the scanner is the one
``main.make_service`` makes. The probe counts, from the step pin's edge log, the motor's step
intervals over the revolution: how many are longer than the cruise period plus 5 µs, the longest,
and how many moves found the queue run dry (the stepper's ``gaps``: each is a ramp back up).
"""

import json
import os
import sys

FW = os.path.abspath(sys.argv[1])
LIB = os.path.dirname(os.path.abspath(__file__))
P = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
sys.path.insert(0, LIB)
import cpython_board  # noqa: E402

clock = cpython_board.start(FW)
import chipcost  # noqa: E402
import fakehw  # noqa: E402
import machine  # noqa: E402
import rp2  # noqa: E402

rp2.LOG_SIZE = 1 << 16  # every step edge of a revolution (12000 steps, and homing's)
import scanner  # noqa: E402

rig = cpython_board.Rig(clock, samples=P.get("samples", 3600), mark_at=P.get("mark_at", 50),
                        lose_every=P.get("lose_every", 0))
cfg, tt, line, chip, svc = rig.cfg, rig.turntable, rig.line, rig.chip, rig.svc
sc = svc.scanner
loop = P.get("loop", "scanner")
if loop == "relative":
    import relative_loop

    acquire = relative_loop.acquire
    charged = (FW, relative_loop.__file__)
else:
    acquire = type(sc).acquire
    charged = (FW,)
cost = chipcost.ChipCost(clock, charged, (machine.__file__, rp2.__file__, fakehw.__file__),
                         P.get("us_per_hw_call"), P.get("scale", 1.0))

sc.check(0, 0, 0, P.get("progress_ddeg", 450))
st = tt._stepper
sm = st._sm
fault = None
if P.get("cost", True):
    cost.start()  # homing too: its lag at the mark is the reference of the lost-step check
try:
    sc.prepare(1)
    gaps0 = st.gaps
    first = sm.n_rises
    t0 = clock.elapsed_us
    acquire(sc)
except scanner.ScanFault as e:
    fault = [e.code, e.detail]
finally:
    cost.stop()
elapsed = clock.elapsed_us - t0
fig = sc.figures()
log = sm.rises
n = min(sm.n_rises, len(log))
periods = [log[k + 1] - log[k] for k in range(first, n - 1)]
cruise = st.cruise_cycles
freq = st.freq_hz
late = [p for p in periods[50:] if p > cruise + freq // 200_000]  # > cruise + 5 µs
spr = fig["done"] or 1
print(json.dumps({
    "loop": loop, "cost": bool(P.get("cost", True)), "samples": cfg["turntable"]["samples_per_rev"],
    "fault": fault, "scan_us": fig["scan_us"], "elapsed_us": elapsed,
    "tof_limit_ms": fig["tof_limit_ms"], "lost_steps": fig["lost_steps"], "pings": fig["pings"],
    "pings_no_echo": fig["pings_no_echo"], "gaps": st.gaps - gaps0,
    "step_period_us": tt.step_period_us, "cruise_us": cruise * 1_000_000 // freq,
    "steps_logged": len(periods) + 1, "late_intervals": len(late),
    "longest_interval_us": max(periods[50:] or [0]) * 1_000_000 // freq,
    "late_us": sum(p - cruise for p in late) * 1_000_000 // freq,
    "bytecodes_per_sample": round(cost.bytecodes / spr, 1),
    "hw_calls_per_sample": round(cost.hw_calls / spr, 2),
    "charged_us_per_sample": round(cost.charged_us / spr, 1),
    "line_waits": line.waits, "violations": chip.violations,
    "us_per_bytecode": round(cost.us_per_bytecode, 3), "us_per_hw_call": cost.us_per_hw_call,
}))

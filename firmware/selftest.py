"""Board self-test without a rig: what the board can check about itself, as one report.

Run from the REPL (``homing selftest`` does it through mpremote, the way ``homing flash`` copies
files): ``import selftest; selftest.run()`` prints one line ``SELFTEST {json}``. It uses the board's
own wiring (``main.wiring()``, already built if the link service ran) and checks, in order:

* heap: free and used after a collection;
* pio (RP2040): the stepper's and the line sensor's state machines are running;
* adc: one direct conversion on the line sensor's AO pin (RP2040), or the virtual sensor's reading;
* line: 16 reads through the driver (PIO + DMA on the RP2040), their spread and time per read; a
  frame that never completes is a failure;
* index: the hall input's level at rest;
* motor: 36 sample steps (3.6°) with the driver disabled on the RP2040 (EN high: the motor does not
  turn), the steps queued, whether the step generator kept up (no gap), the time they took;
* sonar: one ping (0 = no echo is fine without a target; a sensor that never answers is a warning);
* timing: the per-step work (line read + motor step + index), in CPU µs, against the step period.

Each check is ``[name, status, detail]`` with status ``ok``, ``warn`` or ``fail``. The board is left
as it was except for the 36 steps (the table turned 3.6° on the virtual board; on the RP2040 the
motor stays disabled until the board restarts).
"""

import gc
import json
import sys
import time

import config
import main

_LINE_READS = 16
_MOVE_STEPS = 36
_TIMING_STEPS = 36


def _check(out, name, ok, detail, warn=False):
    out.append([name, "ok" if ok else ("warn" if warn else "fail"), detail])


def checks(hw):
    """The report for the board ``hw`` (a wiring module or an object with the same names)."""
    out = []
    figures = {}
    kind = getattr(hw, "BOARD_KIND", 0)
    rp2040 = kind == 1
    gc.collect()
    free = gc.mem_free()
    used = gc.mem_alloc()
    figures["heap_free"] = free
    figures["heap_used"] = used
    _check(out, "heap", free > 16384, "%d bytes free, %d used (after a collection)" % (free, used))

    tt = hw.turntable
    line = hw.line
    stepper = getattr(tt, "_stepper", None)
    if rp2040:
        running = stepper._sm.active() and line._sm.active()
        _check(out, "pio", bool(running), "stepper and line state machines %s"
               % ("running" if running else "not running"))
        from machine import ADC

        raw = ADC(line.adc_gpio).read_u16() >> 4
        figures["adc_raw"] = raw
        _check(out, "adc", 0 <= raw <= 4095, "GPIO %d reads %d of 4095" % (line.adc_gpio, raw))
    else:
        v = line.read()
        figures["adc_raw"] = v
        _check(out, "adc", 0 <= v <= 4095, "virtual sensor reads %d of 4095" % v)

    t0 = time.ticks_us()
    values = [line.read() for _ in range(_LINE_READS)]
    read_us = time.ticks_diff(time.ticks_us(), t0) // _LINE_READS
    timeouts = getattr(line, "timeouts", 0)
    figures["line_min"] = min(values)
    figures["line_max"] = max(values)
    figures["line_read_us"] = read_us
    _check(out, "line", timeouts == 0 and all(0 <= v <= 4095 for v in values),
           "%d reads: %d..%d, %d us each%s" % (_LINE_READS, min(values), max(values), read_us,
                                               ", %d frames never completed" % timeouts
                                               if timeouts else ""))

    at = tt.at_index()
    figures["index_at_rest"] = bool(at)
    _check(out, "index", True, "hall input %s at rest" % ("on the mark" if at else "off the mark"))

    if stepper is not None:
        stepper.enable(False)                    # EN high: the driver's outputs are off
    clock = hw.clock
    step_us = tt.step_period_us
    before = stepper.position if stepper is not None else 0
    gaps = stepper.gaps if stepper is not None else 0
    marks = 0
    prev = at
    t0 = clock.ticks_us()
    for _ in range(_MOVE_STEPS):
        t_step = clock.ticks_us()
        tt.advance()
        wait = step_us - clock.ticks_diff(clock.ticks_us(), t_step)
        if wait > 0:
            clock.sleep_us(wait)
        now = tt.at_index()
        if now and not prev:
            marks += 1
        prev = now
    if stepper is not None:
        tt.stop()
    move_us = clock.ticks_diff(clock.ticks_us(), t0)
    figures["move_us"] = move_us
    if stepper is not None:
        queued = (stepper.position - before) & 0x3FFFFFFF
        new_gaps = stepper.gaps - gaps
        figures["motor_steps"] = queued
        figures["motor_gaps"] = new_gaps
        expected = tt.motor_steps_per_rev * _MOVE_STEPS // tt.samples_per_rev
        ramp = stepper._n_ramp             # the stop runs the ramp down: at most that many more
        _check(out, "motor", new_gaps == 0 and expected <= queued <= expected + ramp,
               "motor disabled; %d sample steps = %d motor steps queued (with the stop ramp), "
               "%d gaps, %d us (%d expected), %d index marks"
               % (_MOVE_STEPS, queued, new_gaps, move_us, _MOVE_STEPS * step_us, marks))
    else:
        _check(out, "motor", move_us >= _MOVE_STEPS * step_us,
               "%d sample steps in %d us (%d expected), %d index marks"
               % (_MOVE_STEPS, move_us, _MOVE_STEPS * step_us, marks))

    max_mm = main.settings(hw).SONAR_MAX_MM
    mm = hw.sonar.ping_mm(max_mm)
    figures["sonar_mm"] = mm
    _check(out, "sonar", mm >= 0, "no sensor answered (is it wired and powered?)" if mm < 0 else
           ("no echo within %d mm" % max_mm if mm == 0 else "echo at %d mm" % mm), warn=True)

    # CPU time: the board's clock on the RP2040 (it is the time module there), the time module on
    # the virtual board (whose clock is simulated)
    cpu = clock if rp2040 else time
    t0 = cpu.ticks_us()
    for _ in range(_TIMING_STEPS):
        line.read()
        tt.advance()
        tt.at_index()
    if stepper is not None:
        tt.stop()
    work_us = cpu.ticks_diff(cpu.ticks_us(), t0) // _TIMING_STEPS
    figures["step_work_us"] = work_us
    figures["step_period_us"] = step_us
    # the RP2040's advance() waits for the motor (it cannot outrun it), so there a step takes about
    # the period (the first few longer: the ramp from rest); much more means the Python side is
    # slower than the motor. The virtual board's advance moves a simulated clock and returns at once.
    _check(out, "timing", work_us < (2 * step_us if rp2040 else step_us),
           "read + step + index: %d us per step (CPU), step period %d us" % (work_us, step_us))
    return {"board": {0: "virtual", 1: "rp2040"}.get(kind, str(kind)),
            "firmware": "%d.%d.%d" % (config.FW_MAJOR, config.FW_MINOR, config.FW_PATCH),
            "micropython": "%d.%d.%d" % sys.implementation.version[:3],
            "platform": sys.platform, "checks": out, "figures": figures}


def run():
    """Print the report of this board as one ``SELFTEST {json}`` line."""
    print("SELFTEST " + json.dumps(checks(main.wiring())))

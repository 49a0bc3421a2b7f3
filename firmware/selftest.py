"""Board self-test without a rig: what the board can check about itself, as one report.

Run from the REPL (``homing selftest`` does it through mpremote, the way ``homing flash`` copies
files): ``import selftest; selftest.run()`` prints one line ``SELFTEST {json}``. It uses the board's
own wiring (``main.wiring()``, already built if the link service ran) and runs these checks, in
order, each against its threshold (a check that misses it says ``fail``, one near it ``warn``):

* heap: free bytes after a collection against what a scan needs beyond the boot (``HEAP_NEED``:
  fail below it, warn below twice it);
* pio (RP2040): the stepper's and the line sensor's state machines are running (fail if not);
* adc: one direct conversion on the line sensor's AO pin (RP2040), or the virtual sensor's reading:
  fail outside 0..4095;
* line: 16 reads through the driver (PIO + DMA on the RP2040), their spread and time per read: fail
  when a frame never completes or a read is outside 0..4095, warn when every read is 0 (dark, or AO
  not wired) or 4095 (saturated);
* index: the hall input's level at rest (information: either is fine);
* motor: 36 sample steps (3.6°) with the driver disabled on the RP2040 (EN high: the motor does not
  turn): fail when the step generator ran dry (a gap) or the steps queued are not the 36 samples'
  (plus at most the stop ramp's); warn when they took over 1.5 × their time;
* sonar: one ping against the range: fail for a range beyond max_mm, warn when no sensor answered
  or the echo is closer than ``SONAR_MIN_MM`` (a blocked or touching sensor); 0 = no echo is fine
  without a target;
* timing: the per-step work of the scan loop's calls (line read with its frame ready, one sample
  step queued while the queue has room, the index), in CPU µs, against the step period: fail when
  it is the period or more (the schedule cannot keep up), warn above ``TIMING_WARN_PCT`` % of it
  (the ping, the host's poll and the progress need the rest).

Each check is ``[name, status, detail]`` with status ``ok``, ``warn`` or ``fail``; the detail says
the figure and its threshold. The board is left as it was except for the steps (the table turned on
the virtual board; on the RP2040 the motor stays disabled until the board restarts).
"""

import gc
import json
import sys
import time

import config
import main

_LINE_READS = 16
_MOVE_STEPS = 36
_WARMUP_STEPS = 12  # the motor up its ramp (about 9 motor steps at the shipped rates) and past it
_TIMING_STEPS = 20
# what a scan allocates beyond the boot, at most, with room for the REPL's own objects: the
# detector's pass and a frame's packing take under 2 KB on x64 (homing bench, heap figures)
HEAP_NEED = 8192
SONAR_MIN_MM = 20  # HC-SR04 and LV-EZ report nothing closer than about this
TIMING_WARN_PCT = 60


def _rp2040(hw):
    return getattr(hw, "BOARD_KIND", 0) == 1


def _status(fail, warn=False):
    return "fail" if fail else ("warn" if warn else "ok")


def check_heap(hw, figures):
    gc.collect()
    free = gc.mem_free()
    used = gc.mem_alloc()
    figures["heap_free"] = free
    figures["heap_used"] = used
    return (_status(free < HEAP_NEED, free < 2 * HEAP_NEED),
            "%d bytes free, %d used (after a collection); a scan needs %d: fail below it, warn "
            "below %d" % (free, used, HEAP_NEED, 2 * HEAP_NEED))


def check_pio(hw, figures):
    stepper = hw.turntable.stepper
    running = stepper.running() and hw.line.running()
    return (_status(not running),
            "stepper and line state machines %s" % ("running" if running else "not running"))


def check_adc(hw, figures):
    line = hw.line
    if _rp2040(hw):
        from machine import ADC

        raw = ADC(line.adc_gpio).read_u16() >> 4
        where = "GPIO %d" % line.adc_gpio
    else:
        raw = line.read()
        where = "virtual sensor"
    figures["adc_raw"] = raw
    return (_status(not 0 <= raw <= 4095), "%s reads %d of 0..4095" % (where, raw))


def check_line(hw, figures):
    line = hw.line
    t0 = time.ticks_us()
    values = [line.read() for _ in range(_LINE_READS)]
    read_us = time.ticks_diff(time.ticks_us(), t0) // _LINE_READS
    timeouts = getattr(line, "timeouts", 0)
    lo, hi = min(values), max(values)
    figures["line_min"] = lo
    figures["line_max"] = hi
    figures["line_read_us"] = read_us
    bad = timeouts or not all(0 <= v <= 4095 for v in values)
    flat = hi == 0 or lo >= 4095
    return (_status(bad, flat),
            "%d reads: %d..%d of 0..4095, %d us each%s%s"
            % (_LINE_READS, lo, hi, read_us,
               ", %d frames never completed" % timeouts if timeouts else "",
               (", all dark (is AO wired? is there light?)" if hi == 0 else ", all saturated")
               if flat else ""))


def check_index(hw, figures):
    at = hw.turntable.at_index()
    figures["index_at_rest"] = bool(at)
    return "ok", "hall input %s at rest" % ("on the mark" if at else "off the mark")


def check_motor(hw, figures):
    tt = hw.turntable
    stepper = getattr(tt, "stepper", None)
    if stepper is not None:
        stepper.enable(False)                    # EN high: the driver's outputs are off
    clock = hw.clock
    step_us = tt.step_period_us
    before = stepper.position if stepper is not None else 0
    gaps = stepper.gaps if stepper is not None else 0
    marks = 0
    prev = tt.at_index()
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
    expected_us = _MOVE_STEPS * step_us
    slow = move_us > expected_us * 3 // 2
    if stepper is None:
        return (_status(move_us < expected_us, slow),
                "%d sample steps in %d us (%d expected: fail below, warn above 1.5 x), %d index "
                "marks" % (_MOVE_STEPS, move_us, expected_us, marks))
    queued = (stepper.position - before) & 0x3FFFFFFF
    new_gaps = stepper.gaps - gaps
    figures["motor_steps"] = queued
    figures["motor_gaps"] = new_gaps
    expected = tt.motor_steps_per_rev * _MOVE_STEPS // tt.samples_per_rev
    ramp = stepper.ramp_steps                    # the stop runs the ramp down: at most that many
    return (_status(new_gaps or not expected <= queued <= expected + ramp, slow),
            "motor disabled; %d sample steps = %d motor steps queued (%d..%d with the stop ramp), "
            "%d gaps (fail above 0), %d us (%d expected, warn above 1.5 x), %d index marks"
            % (_MOVE_STEPS, queued, expected, expected + ramp, new_gaps, move_us, expected_us,
               marks))


def check_sonar(hw, figures):
    max_mm = main.settings(hw).SONAR_MAX_MM
    mm = hw.sonar.ping_mm(max_mm)
    figures["sonar_mm"] = mm
    if mm < 0:
        return "warn", "no sensor answered (is it wired and powered?)"
    if mm == 0:
        return "ok", "no echo within %d mm" % max_mm
    return (_status(mm > max_mm, mm < SONAR_MIN_MM),
            "echo at %d mm (range %d..%d mm: fail beyond, warn closer)" % (mm, SONAR_MIN_MM, max_mm))


def check_timing(hw, figures):
    """The work of the scan loop's calls in a step, without the waits. The motor first runs up its
    ramp, the loop held back by its queue; then the steps come 5 % slower than the motor takes
    them, so that each finds its frame ready and the queue with room (neither call waits; the queue
    of 4 + 4 words lasts the 20 timed steps), and only the calls are timed."""
    tt = hw.turntable
    line = hw.line
    clock = hw.clock
    step_us = tt.step_period_us
    # CPU time: the board's clock on the RP2040 (it is the time module there), the time module on
    # the virtual board (whose clock is simulated)
    cpu = clock if _rp2040(hw) else time
    for _ in range(_WARMUP_STEPS):
        line.read()
        tt.advance()
        tt.at_index()
    work = 0
    t_start = clock.ticks_us()
    due = 0
    for _ in range(_TIMING_STEPS):
        due += step_us + step_us // 20
        wait = due - clock.ticks_diff(clock.ticks_us(), t_start)
        if wait > 0:
            clock.sleep_us(wait)
        t0 = cpu.ticks_us()
        line.read()
        tt.advance()
        tt.at_index()
        work += cpu.ticks_diff(cpu.ticks_us(), t0)
    if getattr(tt, "stepper", None) is not None:
        tt.stop()
    work_us = work // _TIMING_STEPS
    figures["step_work_us"] = work_us
    figures["step_period_us"] = step_us
    pct = 100 * work_us // step_us
    return (_status(work_us >= step_us, pct >= TIMING_WARN_PCT),
            "read + step + index: %d us per step (CPU), %d %% of the %d us step period (fail at "
            "100 %%, warn above %d %%)" % (work_us, pct, step_us, TIMING_WARN_PCT))


CHECKS = (("heap", check_heap), ("pio", check_pio), ("adc", check_adc), ("line", check_line),
          ("index", check_index), ("motor", check_motor), ("sonar", check_sonar),
          ("timing", check_timing))


def checks(hw):
    """The report for the board ``hw`` (a wiring module or an object with the same names)."""
    out = []
    figures = {}
    kind = getattr(hw, "BOARD_KIND", 0)
    for name, check in CHECKS:
        if name == "pio" and not _rp2040(hw):
            continue  # state machines only on the RP2040
        status, detail = check(hw, figures)
        out.append([name, status, detail])
    return {"board": {0: "virtual", 1: "rp2040"}.get(kind, str(kind)),
            "firmware": "%d.%d.%d" % (config.FW_MAJOR, config.FW_MINOR, config.FW_PATCH),
            "micropython": "%d.%d.%d" % sys.implementation.version[:3],
            "platform": sys.platform, "checks": out, "figures": figures}


def run():
    """Print the report of this board as one ``SELFTEST {json}`` line."""
    print("SELFTEST " + json.dumps(checks(main.wiring())))

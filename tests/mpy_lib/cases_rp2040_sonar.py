"""The cases of tests/test_rp2040_sonar.py: the HC-SR04 and MaxBotix LV-EZ drivers against the
pin-level chip models (``fakehw``) on the fake clock. Each case returns what the test checks."""

import micropython
from machine import Pin

import cases
import fakehw
from fakehw import FakeClock
from boards.rp2040.maxbotix import MaxBotixPW
from boards.rp2040.sonar import HCSR04


def _width(v):
    """An echo or pulse width in µs, or the name of one of the chip model's special pulses."""
    return getattr(fakehw, v) if isinstance(v, str) else v


def hc(cycle_us=60000):
    clock = FakeClock()
    trig, echo = Pin(6, Pin.OUT), Pin(7, Pin.IN)
    chip = fakehw.HCSR04(trig, echo, clock)
    return chip, HCSR04(trig, echo, clock=clock, cycle_us=cycle_us), clock


def ez(rx=True):
    clock = FakeClock()
    pw = Pin(8, Pin.IN)
    rxp = Pin(9, Pin.OUT) if rx else None
    chip = fakehw.MaxBotixPW(pw, clock, rxp)
    return chip, MaxBotixPW(pw, rxp, clock=clock), clock


def hcsr04_range(echo_us, max_mm):
    chip, s, clock = hc()
    chip.echo_us = _width(echo_us)
    mm = s.ping_mm(max_mm)
    return {"mm": mm, "trig_us": chip.last_trigger_us, "triggers": chip.triggers,
            "faults": s.faults}


def hcsr04_cycle():
    chip, s, clock = hc()
    for k in range(5):
        s.ping_mm(4000)
    return {"min_spacing": chip.min_spacing_us, "triggers": chip.triggers,
            "cycle": s.cycle_us(4000), "cycle10m": s.cycle_us(10000)}


def hcsr04_after_idle(idle_us):
    chip, s, clock = hc()
    chip.echo_us = 5800
    s.ping_mm(4000)
    clock.sleep_us(idle_us)
    t0 = clock.elapsed_us
    mm = s.ping_mm(4000)
    return {"mm": mm, "us": clock.elapsed_us - t0}


def hcsr04_background():
    chip, s, clock = hc(24000)
    t0 = clock.elapsed_us
    s.fire(4000)
    t1 = clock.elapsed_us
    clock.sleep_us(24000)
    t2 = clock.elapsed_us
    mm = s.echo_mm()
    return {"fire_us": t1 - t0, "echo_wait": clock.elapsed_us - t2, "mm": mm,
            "irqs": s.irqs, "cycle": s.cycle_us(4000)}


def hcsr04_still_reporting():
    chip, s, clock = hc(24000)
    chip.echo_us = fakehw.NO_TARGET
    a = s.ping_mm(4000)     # waits out its 24.3 ms limit: 0; the echo stays high until 38.5 ms
    b = s.ping_mm(4000)     # fired at 24.3 ms
    chip.echo_us = 5800
    clock.sleep_us(40000)
    c = s.ping_mm(4000)
    return {"mm": [a, b, c], "busy": s.busy, "faults": s.faults, "ignored": chip.ignored,
            "triggers": chip.triggers}


def maxbotix_range(pw_us, rx):
    chip, s, clock = ez(rx)
    chip.pw_us = _width(pw_us)
    mm = s.ping_mm(6000)
    return {"mm": mm, "commands": chip.commands}


def maxbotix_mid_pulse():
    chip, s, clock = ez(False)
    chip.pw_us = 14700
    clock.advance(fakehw.MaxBotixPW.START_US + 5000)
    return {"mm": s.ping_mm(6000), "cycle": s.cycle_us(6000)}


def maxbotix_beyond_range():
    chip, s, clock = ez(True)
    chip.pw_us = 147 * 200          # 200 in = 5080 mm
    return {"mm": s.ping_mm(4000)}


def pings_without_allocation():
    chip, s, clock = hc()
    chip2, s2, clock2 = ez(True)

    def pings():
        t = 0
        for k in range(20):
            t += s.ping_mm(4000) + s2.ping_mm(4000) + s.cycle_us(4000)
        return t

    pings()
    micropython.heap_lock()
    try:
        pings()
        ok = True
    except MemoryError:
        ok = False
    micropython.heap_unlock()
    return {"ok": ok}


def bad_max_range(max_mm):
    chip, s, clock = hc()
    try:
        s.ping_mm(max_mm)
        return {"err": None}
    except ValueError as e:
        return {"err": str(e)}


if __name__ == "__main__":
    cases.main(globals())

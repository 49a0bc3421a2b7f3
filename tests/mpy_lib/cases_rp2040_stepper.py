"""The cases of tests/test_rp2040_stepper.py: the stepper and the turntable on the PIO simulator
(``rp2.py``) and the fake clock. Each case returns what the test checks."""

import micropython
from machine import Pin
from rp2 import StateMachine

import cases
from fakehw import FakeClock
from boards.rp2040.stepper import STEP_PULSES, Stepper
from boards.rp2040.turntable import Turntable


class NoIndex:
    def at_index(self):
        return False


def make(freq_hz=2000000, rate_hz=4000, accel=20000, clock=None):
    sm = StateMachine(0, STEP_PULSES, freq=freq_hz, sideset_base=Pin(2, Pin.OUT))
    d = Pin(3, Pin.OUT)
    st = Stepper(sm, d, freq_hz=freq_hz, rate_hz=rate_hz, accel=accel, clock=clock or FakeClock())
    return sm, d, st


def periods(sm):
    return [sm.rises[k + 1] - sm.rises[k] for k in range(sm.n_rises - 1)]


def program():
    return {"words": list(STEP_PULSES[0]), "execctrl": STEP_PULSES[3]}


def word_times():
    sm = StateMachine(0, STEP_PULSES, freq=2000000, sideset_base=Pin(2, Pin.OUT))
    sm.active(1)
    for w in (0, 1, 10, 1000, 0):
        sm.put(w)
    sm.drain()
    highs = [sm.falls[k] - sm.rises[k] for k in range(4)]
    return {"periods": periods(sm), "highs": highs, "level": sm.side_level}


def move():
    sm, d, st = make()
    for k in range(400):
        st.step(3)
    st.stop()
    sm.drain()
    return {"periods": periods(sm), "n": sm.n_rises, "pos": st.position, "dir": d.value(),
            "gaps": st.gaps}


def pause(pause_us):
    clock = FakeClock()
    sm, d, st = make(clock=clock)
    for k in range(200):
        st.step(3)
    sm.drain()
    mark = sm.n_rises
    clock.sleep_us(pause_us)  # the motor has long stopped (and the 30-bit ticks wrapped)
    for k in range(10):
        st.step(3)
    sm.drain()
    p = periods(sm)
    return {"after": p[mark:mark + 29], "gaps": st.gaps}


def revolutions(steps, micro, num, den, revs):
    sm, d, st = make(rate_hz=2000, accel=200000)
    tt = Turntable(st, NoIndex(), steps_per_rev=steps, microsteps=micro, gear_num=num, gear_den=den)
    per_sample = set()
    counts = []
    for rev in range(revs):
        for i in range(3600):
            before = st.position
            tt.advance()
            per_sample.add(st.position - before)
        counts.append(st.position)
    sm.drain()
    return {"counts": counts, "pulses": sm.n_rises, "per_sample": sorted(per_sample),
            "msr": tt.motor_steps_per_rev}


def step_period():
    sm, d, st = make(rate_hz=1000, accel=100000)
    tt = Turntable(st, NoIndex(), steps_per_rev=200, microsteps=16, gear_num=60, gear_den=16)
    return {"us": tt.step_period_us, "spr": tt.samples_per_rev}


def advance_without_allocation():
    sm, d, st = make(rate_hz=1000, accel=4000)
    tt = Turntable(st, NoIndex(), steps_per_rev=200, microsteps=16, gear_num=60, gear_den=16)

    def revolution():
        for i in range(3600):
            tt.advance()
        tt.stop()

    tt.advance()
    micropython.heap_lock()
    try:
        revolution()
        ok = True
    except MemoryError:
        ok = False
    micropython.heap_unlock()
    return {"ok": ok, "pos": st.position}


def bad_settings(kw):
    try:
        make(**kw)
        return {"err": None}
    except ValueError as e:
        return {"err": str(e)}


def position_wrap():
    sm, d, st = make()
    st.position = (1 << 30) - 2
    st.step(5)
    return {"pos": st.position}


if __name__ == "__main__":
    cases.main(globals())

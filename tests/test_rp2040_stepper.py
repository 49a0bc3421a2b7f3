"""RP2040 stepper + turntable under the unix port, against the PIO simulator in tests/mpy_lib/rp2.py.

The PIO program's timing is derived in firmware/boards/rp2040/stepper.py: a word n gives a pulse
high for n+2 cycles and low for n+3, so a period of p cycles is realised as 2·((p−5)>>1)+5, i.e.
p or p−1. Ramp values come from ramp.py run under CPython (its own tests check it against the
closed forms of constant acceleration).
"""

import pytest

from omnihoming.fw import ramp
from conftest import run_case

PROBE = "cases_rp2040_stepper"  # tests/mpy_lib/cases_rp2040_stepper.py: the drivers on the simulator


def mpy_json(case, **params):
    return run_case(PROBE, case, **params)


def realised(p):
    return 2 * ((p - 5) >> 1) + 5


def test_pio_program_encodes_as_the_datasheet_says():
    # RP2040 datasheet §3.4, one side-set bit (not optional) in bit 12:
    # PULL block = 100 0 0000 1 0 1 00000 = 0x80A0; MOV x, osr = 101 s 0000 001 00 111 = 0xA027 (+
    # side 1: 0xB027); JMP x--, addr = 000 s 0000 010 aaaaa = 0x0040 | addr (+ side 1: 0x1040)
    r = mpy_json("program")
    assert r["words"] == [0x80A0, 0xB027, 0x1042, 0xA027, 0x0044]
    # wrap_top (bits 12-16) = 4, wrap_bottom (bits 7-11) = 0: the loop wraps to the pull
    assert (r["execctrl"] >> 12) & 31 == 4 and (r["execctrl"] >> 7) & 31 == 0


def test_pio_word_gives_derived_high_and_low_times():
    r = mpy_json("word_times")
    words = [0, 1, 10, 1000]
    assert r["periods"] == [2 * n + 5 for n in words]
    assert r["highs"] == [n + 2 for n in words]
    assert r["level"] == 0  # an empty FIFO leaves the step pin low


def test_move_accelerates_along_ramp_cruises_and_decelerates():
    table = list(ramp.ramp_periods(2_000_000, 4000, 20000))
    r = mpy_json("move")
    n_ramp = len(table)                       # 399 steps: v²/2a = 4000²/(2·20000) = 400
    p = r["periods"]
    assert r["n"] == r["pos"] == 1200 + n_ramp - 1
    assert p[:n_ramp] == [realised(c) for c in table]
    cruise = realised(table[-1])
    assert p[n_ramp:1200] == [cruise] * (1200 - n_ramp)
    # the decel steps retrace the ramp; the last pulse's period is not observable (no next rise)
    assert p[1200:] == [realised(c) for c in reversed(table[:-1])][:len(p) - 1200]
    assert r["dir"] == 1 and r["gaps"] == 0


@pytest.mark.parametrize("pause_us", [
    500_000,
    # idles of 10 and 15 minutes: the 30-bit ticks (17.9 min) wrap so that the time since the last
    # move comes out negative (600 s and 900 s are past half the period), as if still stepping
    600_000_000, 900_000_000])
def test_caller_pausing_restarts_the_ramp_from_rest(pause_us):
    table = list(ramp.ramp_periods(2_000_000, 4000, 20000))
    r = mpy_json("pause", pause_us=pause_us)
    assert r["gaps"] == 1
    # periods from the first pulse after the gap on (the simulator counts no cycles while stalled)
    assert r["after"] == [realised(c) for c in table[:29]]


@pytest.mark.slow
@pytest.mark.parametrize("steps,micro,num,den,revs,expected", [
    # 200 × 16 × 60/16 = 12000 motor steps per revolution (a 16T pulley on a 60T ring)
    (200, 16, 60, 16, 1, [12000]),
    # 200 × 1 × 7/3 = 466.67 per revolution: floor(k·1400/3) after k revolutions, exact after 3
    (200, 1, 7, 3, 3, [466, 933, 1400]),
])
def test_revolutions_are_exact_in_motor_steps(steps, micro, num, den, revs, expected):
    r = mpy_json("revolutions", steps=steps, micro=micro, num=num, den=den, revs=revs)
    assert r["counts"] == expected
    assert r["pulses"] == expected[-1]
    total = steps * micro * num / den
    assert r["msr"] == int(total)
    # Bresenham: every sample moves floor or ceil of the mean motor steps per sample
    mean = total / 3600
    assert set(r["per_sample"]) <= {int(mean), int(mean) + 1}


def test_step_period_us_is_one_sample_at_cruise():
    r = mpy_json("step_period")
    # 12000/3600 motor steps per sample at 1000 steps/s: 3333.3 µs
    assert r == {"us": 3333, "spr": 3600}


@pytest.mark.slow
def test_advance_allocates_nothing():
    r = mpy_json("advance_without_allocation")
    assert r["ok"]
    # 3601 samples: one revolution (12000) + the first sample of the next (floor(3.33) = 3),
    # then stop() retraces the ramp but for its cruise entry
    assert r["pos"] == 12000 + 3 + len(ramp.ramp_periods(2_000_000, 1000, 4000)) - 1


@pytest.mark.parametrize("kw,message", [
    ({"rate_hz": 0}, "invalid step rate: 0"),
    ({"accel": 5}, "invalid acceleration: 5"),
    ({"freq_hz": 2000500}, "invalid step clock: 2000500"),
])
def test_bad_stepper_settings_name_the_value(kw, message):
    r = mpy_json("bad_settings", kw=kw)
    assert r["err"] is not None and r["err"].startswith(message)


def test_position_wraps_inside_30_bits():
    # a 32-bit board keeps ints below 2**30 unboxed: the step count wraps there instead of growing
    r = mpy_json("position_wrap")
    assert r["pos"] == 3          # (2**30 - 2 + 5) mod 2**30

"""The stepper ramp table (firmware/boards/rp2040/ramp.py) against constant-acceleration kinematics.

Closed forms, for acceleration a from rest: the n-th step happens at t_n = sqrt(2n/a), so the period
of step n is sqrt(2(n+1)/a) − sqrt(2n/a); the cruise rate v is reached after v²/(2a) steps and v/a
seconds. Austin's recurrence approximates these (his paper quotes < 1 % period error after the first
few steps with the 0.676 first-step factor).
"""

import math

import pytest
from hypothesis import given, settings, strategies as st

from omnihoming.fw import ramp
from conftest import run_case

CASES = [  # (PIO clock Hz, cruise steps/s, steps/s²)
    (2_000_000, 1000, 4000),      # board.json-like, slow acceleration
    (2_000_000, 4000, 20000),
    (2_000_000, 100, 100),        # the slowest allowed acceleration
    (1_000_000, 10000, 100000),
]


def exact_period_cycles(f, a, n):
    return f * (math.sqrt(2 * (n + 1) / a) - math.sqrt(2 * n / a))


@pytest.mark.parametrize("f,v,a", CASES)
def test_periods_track_constant_acceleration(f, v, a):
    t = list(ramp.ramp_periods(f, v, a))
    cruise = f // v
    assert t[-1] == cruise and min(t[:-1]) > cruise           # ends exactly at the cruise period
    assert all(x >= y for x, y in zip(t, t[1:]))              # never slows down
    # c0 = 0.676·f·sqrt(2/a) (Austin eq. 15)
    assert t[0] == pytest.approx(0.676 * f * math.sqrt(2 / a), rel=1e-3)
    # after the first steps, each period within 1 % of the exact one (integer rounding included)
    for n in range(10, len(t) - 1):
        assert t[n] == pytest.approx(exact_period_cycles(f, a, n), rel=0.01), n
    # v²/(2a) steps to reach v (within 3 %: the table stops at the first period <= cruise)
    assert len(t) == pytest.approx(v * v / (2 * a), rel=0.03, abs=2)


@pytest.mark.parametrize("f,v,a", CASES)
def test_speed_stays_inside_the_constant_acceleration_envelope(f, v, a):
    t = ramp.ramp_periods(f, v, a)
    # from rest at acceleration a, the speed after n+1 steps is sqrt(2a(n+1)): never faster (1 %
    # for cycle rounding), and not much slower either once past the first steps
    for n, c in enumerate(t):
        speed = f / c
        assert speed <= 1.01 * math.sqrt(2 * a * (n + 1)), n
        if n >= 5:
            assert speed >= 0.95 * math.sqrt(2 * a * (n + 1)), n


def test_time_to_cruise_is_v_over_a():
    f, v, a = 2_000_000, 4000, 20000
    t = ramp.ramp_periods(f, v, a)
    # v/a = 0.2 s; the recurrence runs ~2 % short (its cumulative time lags the exact √ law)
    assert sum(t) / f == pytest.approx(v / a, rel=0.03)


@pytest.mark.slow
@given(st.integers(1, (1 << 31) - 1))
@settings(max_examples=300, deadline=None)
def test_isqrt_is_floor_sqrt(n):
    r = ramp.isqrt(n)
    assert r * r <= n < (r + 1) * (r + 1)


@pytest.mark.parametrize("args,message", [
    ((2_000_000, 0, 1000), "invalid step rate: 0"),
    ((2_000_000, 1000, 50), "invalid acceleration: 50"),
    ((123_456, 1000, 1000), "invalid step clock: 123456"),
    ((10_000_000, 100_000, 1_000_000), "ramp of "),   # 5000 steps > 2000: refused, not truncated
])
def test_bad_settings_name_the_value(args, message):
    with pytest.raises(ValueError, match=message):
        ramp.ramp_periods(*args)


def test_micropython_builds_the_same_table():
    # the board's ints are 31-bit: the table must not depend on the host's wider ints
    # (tests/mpy_lib/cases_rp2040_ramp.py periods: the table for each case)
    tables = run_case("cases_rp2040_ramp", "periods", settings=[list(c) for c in CASES])
    assert len(tables) == len(CASES)
    for table, c in zip(tables, CASES):
        assert table == list(ramp.ramp_periods(*c))


def test_intermediates_fit_31_bits():
    # largest c0 allowed: 10 MHz clock, 100 steps/s²; it and its 24.8 fixed point stay < 2**31
    c0 = ramp.first_period(10_000_000, 100)
    assert c0 == pytest.approx(0.676 * 10_000_000 * math.sqrt(2 / 100), rel=1e-3)
    assert c0 << 8 < 2 ** 31

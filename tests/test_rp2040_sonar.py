"""HC-SR04 and MaxBotix LV-EZ (PW) drivers under the unix port, against the pin-level chip models
in tests/mpy_lib/fakehw.py (datasheet behaviour: echo widths, no-target pulses, dead lines).

The HC-SR04 model changes its echo pin on the simulated clock, so the driver's echo IRQ stamps the
edges as time passes: ``fire`` returns after the 12 µs trigger and the echo is timed meanwhile.

Expected ranges: HC-SR04 half the round trip at the board's speed of sound, 343.0 m/s at the
default 20 °C (firmware/config.py), so 5800 µs → 5800 × 0.343 / 2 = 994.7 → 995 mm (the datasheet's
µs/58 = cm, 1000 mm, is 344.8 m/s); LV-EZ 147 µs per
inch, so 100 in = 14700 µs → 2540 mm. FakeClock wraps at 2**30 like the board's ticks and starts
5 ms before a wrap, so the cycle guard's ticks_diff is exercised across it.
"""

import pytest

from conftest import run_case

PROBE = "cases_rp2040_sonar"  # tests/mpy_lib/cases_rp2040_sonar.py: the drivers on the chip models


def mpy_json(case, **params):
    return run_case(PROBE, case, **params)


@pytest.mark.parametrize("echo_us,max_mm,expected_mm", [
    (5800, 4000, 995),         # 5800 × 0.343 / 2 = 994.7 mm
    (1160, 4000, 199),         # 198.9 mm
    (17400, 4000, 2984),       # 2984.1 mm
    (23200, 3000, 0),          # 3979 mm is beyond max_mm 3000: no echo (timeout cuts the pulse)
    ("NO_TARGET", 4000, 0),    # the chip's own ~38 ms "nothing" pulse: no echo
    ("DEAD", 4000, -1),        # echo never rises: sensor fault
])
def test_hcsr04_echo_width_to_range(echo_us, max_mm, expected_mm):
    r = mpy_json("hcsr04_range", echo_us=echo_us, max_mm=max_mm)
    assert r["mm"] == expected_mm
    assert r["trig_us"] >= 10 and r["triggers"] == 1      # datasheet: trigger >= 10 µs
    assert r["faults"] == (1 if expected_mm < 0 else 0)


def test_hcsr04_never_pings_inside_its_60ms_cycle():
    r = mpy_json("hcsr04_cycle")
    assert r["triggers"] == 5
    assert r["min_spacing"] >= 60000
    assert r["cycle"] == 60000
    # 10 m: round trip 2 × 10 m / 343 m/s = 58309 µs, plus 1000 µs for the echo to rise
    assert r["cycle10m"] == 60000 and r["cycle10m"] >= 58309 + 1000
    

@pytest.mark.parametrize("idle_us", [1_000_000, 600_000_000, 900_000_000])
def test_hcsr04_after_a_long_idle_pings_at_once(idle_us):
    # After an idle longer than the 60 ms cycle a ping needs no wait: trigger, echo rise (460 µs)
    # and a 5.8 ms echo, about 6.3 ms. At 10 and 15 minutes the 30-bit ticks (17.9 min) wrap so
    # that the time since the last ping comes out negative: no cycle is still to come.
    r = mpy_json("hcsr04_after_idle", idle_us=idle_us)
    assert r["mm"] == 995 and r["us"] < 10_000


def test_hcsr04_echo_is_timed_in_the_background():
    # fire returns after the trigger (12 µs); the caller works for 24 ms; echo_mm then has the
    # range without waiting: the IRQ stamped the rise (460 µs) and the fall (460 + 5800 µs)
    r = mpy_json("hcsr04_background")
    assert r == {"fire_us": 12, "echo_wait": 0, "mm": 995, "irqs": 2,
                 # board.json's 24 ms cycle is below the round trip to 4 m at 343 m/s
                 # (round(8e6 / 343) = 23324 µs) + 1 ms rise
                 "cycle": 24324}


def test_hcsr04_still_reporting_nothing_skips_the_next_ping():
    # the module's own 38 ms "nothing in range" pulse outlasts a 24.3 ms cycle: the next trigger
    # would be ignored by the chip, so the driver sends none and reads no echo (not a fault)
    r = mpy_json("hcsr04_still_reporting")
    assert r == {"mm": [0, 0, 995], "busy": 1, "faults": 0, "ignored": 0, "triggers": 2}


@pytest.mark.parametrize("pw_us,rx,expected_mm", [
    (14700, True, 2540),       # 100 in
    (882, True, 152),          # 6 in, the sensor's shortest report: 152.4 mm
    (14700, False, 2540),      # free-running: the driver times a whole pulse
    ("NO_TARGET", True, 0),    # 37.5 ms: nothing in range
    ("DEAD", True, -1),        # no pulse in a whole cycle
    ("STUCK_HIGH", False, -1),
])
def test_maxbotix_pulse_width_to_range(pw_us, rx, expected_mm):
    r = mpy_json("maxbotix_range", pw_us=pw_us, rx=rx)
    assert r["mm"] == expected_mm
    if rx and pw_us != "DEAD":
        assert r["commands"] == 1


def test_maxbotix_free_running_mid_pulse_is_not_cut_short():
    # start looking 5 ms into a 14.7 ms pulse: timing from there would give 9.7 ms = 1676 mm
    r = mpy_json("maxbotix_mid_pulse")
    assert r == {"mm": 2540, "cycle": 49000}


def test_maxbotix_beyond_max_range_is_no_echo():
    r = mpy_json("maxbotix_beyond_range")
    assert r["mm"] == 0


def test_pings_allocate_nothing():
    r = mpy_json("pings_without_allocation")
    assert r["ok"]


@pytest.mark.parametrize("max_mm", [0, -5, 10001])
def test_bad_max_range_names_the_value(max_mm):
    r = mpy_json("bad_max_range", max_mm=max_mm)
    assert r["err"] == "invalid max range: %d mm" % max_mm

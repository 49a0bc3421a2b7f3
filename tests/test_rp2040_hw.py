"""The RP2040 wiring module (firmware/boards/rp2040/hw.py) built from board.json with the pin-level
fakes, and the project's own scan sequencer (firmware/scanner.py) running unchanged on it.

Geometry of the shipped board.json: 200 steps/rev × 16 microsteps × 60/16 gear = 12000 motor steps
per revolution; at 1350 steps/s (the PIO at 2 MHz: 2e6 // 1350 = 1481 cycles, 740.5 µs a step) one
0.1° sample (3.33 steps) takes 2466 µs, ten of them 24.7 ms: a little more than the HC-SR04's cycle
at 4 m (round trip 23.3 ms at 343 m/s + 1 ms), so the motor never waits for the sonar and a revolution takes
12000 × 740.5 µs = 8.886 s against the time-of-flight limit of 360 × 23.323 ms = 8.396 s (1.06 ×).

The scan tests run the sequencer over 360 samples of 1° (33.3 motor steps each, one ping per
sample): the same motion, pings and timing per degree as 3600 samples, a tenth of the simulation.
"""

import pytest

from omnihoming.fw import ramp
from conftest import run_case


PROBE = "cases_rp2040_hw"  # tests/mpy_lib/cases_rp2040_hw.py: the wiring on the pin-level fakes


def mpy_json(case, **params):
    return run_case(PROBE, case, stdin=b"", **params)  # stdin: a closed line


def test_exports_the_board_wiring_interface():
    r = mpy_json("interface")
    assert r["kind"] == 1 and r["pose"] is None
    assert r["fw"] == {"SONAR_MAX_MM": 4000, "SONAR_STEP_DDEG": 10, "AIR_TEMP_C": 20}
    assert r["max_mm"] == 4000
    assert (r["spr"], r["msr"], r["step_us"]) == (3600, 12000, 2466)
    assert r["index"] is False          # pull-up, no magnet: active-low sensor idle
    assert r["line"] == 0               # ADC with nothing attached reads 0
    # board.json's 24 ms cycle, raised to the round trip to 4 m at 343 m/s (23324 µs) + 1 ms for
    # the rise
    assert r["cycle"] == 24324 and r["dt"]
    assert (r["sonar"], r["line_kind"]) == ("HCSR04", "TSL1401")


def test_boot_wires_the_rp2040_board_around_the_buffers_it_reserved_first():
    # main.boot is run()'s bring-up (the bench's smallest-heap measurement boots through it): the
    # scanner takes the profiles reserved before the wiring was imported, not arrays of its own
    r = mpy_json("boot")
    assert r == {"reserved": True, "sizes": [3600, 360], "same_board": True, "kind": 1,
                 "detector": True}


def test_maxbotix_board_is_built_from_its_kind():
    r = mpy_json("maxbotix")
    # 40 in = 1016 mm
    assert r == {"kind": "MaxBotixPW", "mm": 1016, "cycle": 49000}


@pytest.mark.slow
@pytest.mark.parametrize("edit,message", [
    (["pins", "step"], "board.json: pins.step is missing"),
    (["turntable", "microsteps", 0], "board.json: turntable.microsteps = 0 is not an integer in 1..256"),
    (["turntable", "microsteps", 12], "board.json: invalid microstepping: 12"),
    (["turntable", "gear", 3.75], "board.json: turntable.gear = 3.75 is not [driven, driving] teeth"),
    (["sonar", "kind", "lidar"], "board.json: sonar.kind = 'lidar' is not hcsr04 or maxbotix_pw"),
    (["pins", "index", 40], "board.json: pins.index = 40 is not an integer in 0..29"),
    (["turntable", "step_rate_hz", 50000], "board.json: ramp of "),
    (["pins", "line_clk", 12], "board.json: pins.line_clk = 12 must be pins.line_si + 1"),
    (["line", "pio_sm", 0], "board.json: line.pio_sm and turntable.pio_sm are the same"),
    (["line", "exposure_us", 20], "board.json: line.exposure_us = 20 is not an integer in 53.."),
    (["sonar", "air_temp_c", 61], "board.json: sonar.air_temp_c = 61 is not an integer in -40..60"),
])
def test_bad_board_json_names_key_and_value(edit, message):
    r = mpy_json("bad_board_json", edit=edit)
    assert r["err"] is not None and r["err"].startswith(message), r["err"]


def test_index_irq_latches_a_mark_narrower_than_a_sample():
    r = mpy_json("index_irq")
    assert r["seen"] is True and r["again"] is False and r["edges"] == 1
    assert r["pos"] == 23                      # floor(7 × 12000 / 3600) = 23 steps queued
    # the steps taken at the edge, not those queued: the queued less the words still in the
    # state machine's FIFO (joined TX: 8 deep), at least one of which is there still
    assert 23 - 8 <= r["edge_pos"] < 23
    assert r["hard"] is True


@pytest.mark.slow
def test_scan_sequencer_runs_unchanged_on_the_rp2040_wiring():
    r = mpy_json("scan", lose=0, lock=True, temp=20)
    assert r["allocated"] is False
    assert r["check"] == 0 and r["fault"] is None and r["lost"] == 0
    # 5800 µs at 343.0 m/s (20 °C, board.json's air temperature): 994.7 mm
    assert r["pings"] == 360 and r["no_echo"] == 0 and r["ranges"] == [995]
    assert r["busy"] == 0 and r["ignored"] == 0
    # the panel spans motor positions M/4..M/2 after the mark: exactly 90 samples; the profile
    # trails the table by under two samples (the stepper's 4-word backlog, and each sample is the
    # frame exposed during the turn from the one before)
    first, last = r["edges"]
    assert last - first == 90 and 90 <= first <= 92
    assert r["levels"] == [1000, 3000] and r["violations"] == 0
    # the queue never runs dry: no gap, and every step after the ramp at the cruise period
    # (realised as 2·((1481 − 5) >> 1) + 5 = 1481 cycles; the ramp's first steps are longer)
    assert r["gaps"] == 0
    assert r["cruise"] == 1481
    cruise = [p for p in r["periods"] if p <= 1481]
    assert set(cruise) == {1481} and max(r["periods"][len(r["periods"]) // 10:]) == 1481
    # only the first read waited for its frame (the rest were done while the table turned)
    assert r["line_waits"] == 1
    # motor-bound: 12000 steps × 740.5 µs = 8.886 s, plus the ramp from rest; within 1.2 × the
    # time-of-flight limit (360 × 23.323 ms = 8396 ms); pings never closer than the 24.3 ms cycle
    assert r["tof_limit_ms"] == 8396
    assert 8_886_000 <= r["scan_us"] <= 1.2 * 8_396_280
    assert r["min_ping_spacing"] >= 24324


@pytest.mark.slow
def test_lost_motor_steps_show_as_a_late_index():
    # every 100th pulse lost: 120 steps per revolution = 3.6 samples of 33.3 steps
    # (not under heap_lock: raising the fault allocates the exception, by the sequencer's design)
    r = mpy_json("scan", lose=100, lock=False, temp=20)
    assert r["fault"] is not None and r["fault"][0] == 3      # wire.ERR_LOST_STEPS
    assert r["lost"] in (3, 4)


@pytest.mark.slow
def test_the_air_temperature_in_board_json_sets_the_sonars_speed_of_sound():
    # 40 °C: 343 + 0.6 × 20 = 355 m/s (config.sound_mm_per_s), so the same 5800 µs echo is
    # 5800 × 0.355 / 2 = 1029.5 → 1030 mm (995 at 20 °C), and the time-of-flight limit shorter:
    # 360 pings × round(2 × 4000 mm / 355 m/s) = 360 × 22535 µs = 8112 ms (8396 at 20 °C)
    r = mpy_json("scan", lose=0, lock=True, temp=40)
    assert r["fault"] is None and r["ranges"] == [1030]
    assert r["tof_limit_ms"] == 360 * 22535 // 1000


@pytest.mark.slow
def test_selftest_checks_the_rp2040_drivers_with_the_motor_disabled():
    r = mpy_json("selftest_checks", echo_us=5800)
    checks = {c[0]: c for c in r["checks"]}
    assert list(checks) == ["heap", "pio", "adc", "line", "index", "motor", "sonar", "timing"]
    assert all(c[1] == "ok" for c in r["checks"]), r["checks"]
    f = r["figures"]
    # the PIO/DMA frames read the chip model's 1234 counts; the direct conversion between frames
    # finds no pixel on AO (the model reads 0 then)
    assert f["line_min"] == f["line_max"] == 1234 and f["adc_raw"] == 0
    # the motor stays disabled (EN is active low: high = outputs off) while its 36 samples are
    # stepped: 36 × 12000 / 3600 = 120 steps, plus at most the ramp's length on the way down
    n_ramp = len(ramp.ramp_periods(2_000_000, 1350, 100_000))      # board.json's turntable
    assert r["enable_level"] == 1
    assert 120 <= f["motor_steps"] <= 120 + n_ramp and f["motor_gaps"] == 0
    assert r["pulses"] >= f["motor_steps"]           # every queued step was pulsed
    assert f["sonar_mm"] == 995                      # the model's 5800 µs echo at 343 m/s
    assert r["board"] == "rp2040"
    # the timed steps wait for nothing (their frame ready, the motor's queue with room): on the
    # fakes' clock, which moves only while a call waits, they take no time at all — a step that
    # waited for the motor would take its 740 µs a motor step
    assert f["step_work_us"] < 100 and f["step_period_us"] == 2466


@pytest.mark.slow
def test_selftest_warns_of_an_echo_closer_than_the_sensor_can_range():
    r = mpy_json("selftest_checks", echo_us=58)   # 58 µs: 10 mm
    sonar = [c for c in r["checks"] if c[0] == "sonar"][0]
    assert sonar[1] == "warn" and "echo at 10 mm" in sonar[2] and "20..4000 mm" in sonar[2]


@pytest.mark.slow
def test_selftest_warns_when_no_sonar_answers():
    r = mpy_json("selftest_checks", echo_us=None)
    sonar = [c for c in r["checks"] if c[0] == "sonar"][0]
    assert sonar[1] == "warn" and "no sensor answered" in sonar[2]

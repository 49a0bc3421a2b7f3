"""The scan's timing on the RP2040 board with the chip's cost of the firmware's Python work charged
to the fakes' clock (tests/mpy_lib/chipcost.py: the figures and where they come from).

One revolution at the shipped geometry (3600 samples of 3.33 motor steps, 2466 µs a sample; the
time-of-flight limit 360 pings × 23.323 ms = 8396 ms) through tests/mpy_lib/probe_rp2040_scan.py,
under CPython (the only interpreter here that counts bytecodes). Run on the fakes with zero-time
Python (tests/test_rp2040_hw.py), both loops look perfect; with the cost model the previous loop
slips as it did on an emulated RP2040 (9.92 s a revolution, 1.18 × the limit, 4,907 step intervals
longer than 745 µs, 1.04 s lost in them) and the sequencer's loop keeps time.
"""

import json
import subprocess
import sys

import pytest

from omnihoming.fw import FIRMWARE_DIR
from conftest import MPY_TEST_LIB

TOF_LIMIT_MS = 8396  # 360 pings × round(2 × 4000 mm / 343 m/s) = 360 × 23,323 µs
STEP_US = 2466       # 3.33 motor steps × 740.5 µs (2e6 // 1350 = 1481 PIO cycles at 2 MHz)


def probe(**params):
    proc = subprocess.run([sys.executable, str(MPY_TEST_LIB / "probe_rp2040_scan.py"),
                           str(FIRMWARE_DIR), json.dumps(params)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_the_previous_loop_slips_by_its_work_every_sample():
    r = probe(loop="relative")
    # each sample lasts the step period plus the loop's work: the revolution is longer than the
    # motor's 12000 × 740.5 µs = 8.886 s by most of a second, as on the emulated chip (9.92 s)
    assert r["scan_us"] / 3600 - STEP_US > 150
    assert 0.95 * 9_920_000 <= r["scan_us"] <= 1.05 * 9_920_000
    assert r["scan_us"] / 1000 / r["tof_limit_ms"] > 1.1
    # the stepper's queue runs dry again and again, and each time the motor is taken back down
    # its ramp (moves that found it dry), and thousands of intervals are longer than the cruise
    assert r["gaps"] > 100
    assert r["late_intervals"] > 3000 and r["late_us"] > 500_000
    # its lost-step count, blind to the queue's lag, calls a clean revolution short (the motor
    # loses nothing here): homing saw the mark with a full queue behind the table, the revolution
    # with a drained one, so the mark seems to come early
    assert r["lost_steps"] < 0


@pytest.mark.slow
def test_the_sequencer_keeps_time_with_the_chips_cost():
    r = probe()
    assert r["fault"] is None and r["lost_steps"] == 0
    assert r["tof_limit_ms"] == TOF_LIMIT_MS and r["pings"] == 360
    assert r["scan_us"] / 1000 <= 1.1 * r["tof_limit_ms"]
    # the motor never falls back to its ramp mid-scan: no move found the queue dry, and every
    # interval after the first 50 steps is the cruise period
    assert r["gaps"] == 0 and r["late_intervals"] == 0
    assert r["longest_interval_us"] == r["cruise_us"] == 740
    # the work was charged (the model is on): hundreds of bytecodes a sample
    assert r["bytecodes_per_sample"] > 200 and r["charged_us_per_sample"] > 300


@pytest.mark.slow
def test_the_sequencer_keeps_time_when_the_work_costs_twice_as_much():
    # a fuller heap, a slower build: the loop's work at 2 × the model still fits in the step
    r = probe(scale=2.0)
    assert r["fault"] is None and r["lost_steps"] == 0 and r["gaps"] == 0
    assert r["scan_us"] / 1000 <= 1.1 * r["tof_limit_ms"]


@pytest.mark.slow
def test_lost_steps_are_still_seen_through_the_queues_lag():
    # every 1000th pulse moves nothing: 12 of 12000 steps a revolution = 3.6 samples of 3.33
    r = probe(lose_every=1000)
    assert r["fault"] is not None and r["fault"][0] == 3     # wire.ERR_LOST_STEPS
    assert r["lost_steps"] in (3, 4)

"""The RP2040 wiring module (firmware/boards/rp2040/hw.py) built from board.json with the pin-level
fakes, and the project's own scan sequencer (firmware/scanner.py) running unchanged on it.

Geometry of the shipped board.json: 200 steps/rev × 16 microsteps × 60/16 gear = 12000 motor steps
per revolution; at 1000 steps/s one 0.1° sample (3.33 steps) takes 3333 µs. The HC-SR04's 60 ms
cycle then bounds a 1° sonar scan at 360 × 60 ms = 21.6 s.
"""

import json

import pytest

from conftest import run_micropython


def mpy_json(body, **kw):
    out = run_micropython(body, **kw).stdout.decode()
    return json.loads(out.strip().splitlines()[-1])


def test_exports_the_board_wiring_interface():
    r = mpy_json("""
import json
from boards.rp2040 import hw
import config
config.apply(hw.FW_CONFIG)          # every override is a name config.py knows
tt = hw.turntable
c = hw.clock
t = c.ticks_us()
c.sleep_us(10)
print(json.dumps({
    "kind": hw.BOARD_KIND, "pose": hw.pose, "fw": hw.FW_CONFIG,
    "spr": tt.samples_per_rev, "msr": tt.motor_steps_per_rev, "step_us": tt.step_period_us,
    "index": tt.at_index(), "line": hw.line.read(), "cycle": hw.sonar.cycle_us(4000),
    "dt": c.ticks_diff(c.ticks_us(), t) >= 10,
    "sonar": type(hw.sonar).__name__, "line_kind": type(hw.line).__name__,
    "max_mm": config.get("SONAR_MAX_MM")}))
""")
    assert r["kind"] == 1 and r["pose"] is None
    assert r["fw"] == {"SONAR_MAX_MM": 4000, "SONAR_STEP_DDEG": 10} and r["max_mm"] == 4000
    assert (r["spr"], r["msr"], r["step_us"]) == (3600, 12000, 3333)
    assert r["index"] is False          # pull-up, no magnet: active-low sensor idle
    assert r["line"] == 0               # ADC with nothing attached reads 0
    assert r["cycle"] == 60000 and r["dt"]
    assert (r["sonar"], r["line_kind"]) == ("HCSR04", "TSL1401")


def test_maxbotix_board_is_built_from_its_kind():
    r = mpy_json("""
import json, machine, fakehw
from fakehw import FakeClock
from boards.rp2040 import hw
cfg = hw.load_config()
cfg["sonar"]["kind"] = "maxbotix_pw"
clock = FakeClock()
tt, line, sonar, fw = hw.build(cfg, clock=clock)
chip = fakehw.MaxBotixPW(machine.PINS[cfg["pins"]["sonar_pw"]], clock, machine.PINS[cfg["pins"]["sonar_rx"]])
chip.pw_us = 147 * 40
print(json.dumps({"kind": type(sonar).__name__, "mm": sonar.ping_mm(4000), "cycle": sonar.cycle_us(4000)}))
""")
    # 40 in = 1016 mm
    assert r == {"kind": "MaxBotixPW", "mm": 1016, "cycle": 49000}


@pytest.mark.parametrize("edit,message", [
    ('del cfg["pins"]["step"]', "board.json: pins.step is missing"),
    ('cfg["turntable"]["microsteps"] = 0', "board.json: turntable.microsteps = 0 is not an integer in 1..256"),
    ('cfg["turntable"]["microsteps"] = 12', "board.json: invalid microstepping: 12"),
    ('cfg["turntable"]["gear"] = 3.75', "board.json: turntable.gear = 3.75 is not [driven, driving] teeth"),
    ('cfg["sonar"]["kind"] = "lidar"', "board.json: sonar.kind = 'lidar' is not hcsr04 or maxbotix_pw"),
    ('cfg["pins"]["index"] = 40', "board.json: pins.index = 40 is not an integer in 0..29"),
    ('cfg["turntable"]["step_rate_hz"] = 50000', "board.json: ramp of "),
])
def test_bad_board_json_names_key_and_value(edit, message):
    r = mpy_json("""
import json
from boards.rp2040 import hw
cfg = hw.load_config()
%s
try:
    hw.build(cfg)
    print(json.dumps({"err": None}))
except hw.BoardConfigError as e:
    print(json.dumps({"err": str(e)}))
""" % edit)
    assert r["err"] is not None and r["err"].startswith(message), r["err"]


def test_index_irq_latches_a_mark_narrower_than_a_sample():
    r = mpy_json("""
import json, machine
from boards.rp2040 import hw
tt = hw.turntable
pin = machine.PINS[hw.load_config()["pins"]["index"]]
for i in range(7):
    tt.advance()
pin.drive(0)                     # the magnet passes between two samples ...
pin.drive(1)
seen = tt.at_index()             # ... and is still reported once
again = tt.at_index()
idx = tt._index
print(json.dumps({"seen": seen, "again": again, "edges": idx.edges,
                  "edge_pos": idx.edge_position, "pos": tt._stepper.position, "hard": pin.hard}))
""")
    assert r["seen"] is True and r["again"] is False and r["edges"] == 1
    assert r["edge_pos"] == r["pos"] == 23     # floor(7 × 12000 / 3600) = 23 steps queued
    assert r["hard"] is True


SCAN = """
import json, machine, fakehw
from fakehw import FakeClock
from boards.rp2040 import hw
import config, scanner, main

cfg = hw.load_config()
clock = FakeClock()
tt, line, sonar, fw = hw.build(cfg, clock=clock)
P = cfg["pins"]
M = tt.motor_steps_per_rev
# the mark sits 50 motor steps ahead, so homing is short; every LOSE-th pulse moves nothing
magnet = fakehw.IndexMagnet(machine.PINS[P["step"]], machine.PINS[P["index"]], M, width=20,
                            at=M - 50, lose_every=LOSE)
echo = fakehw.HCSR04(machine.PINS[P["sonar_trigger"]], machine.PINS[P["sonar_echo"]], clock)
echo.echo_us = 5800

class Scene(fakehw.TSL1401):
    # a bright panel over the second quarter turn after the mark (where the motor really is)
    def adc_raw(self, adc):
        p = (magnet.position - magnet.at) % M
        return 3000 if M // 4 <= p < M // 2 else 1000

chip = Scene(machine.PINS[P["line_si"]], machine.PINS[P["line_clk"]], machine.ADCS[P["line_ao"]])
config.apply(fw)

class Board:
    pass

b = Board()
b.turntable, b.line, b.sonar, b.clock, b.pose, b.BOARD_KIND = tt, line, sonar, clock, None, 1

class Tx:
    def progress(self, *a):
        pass

s = scanner.Scanner(b, Tx(), lambda: False, main.detector_factory())
out = {"check": s.check(0, 0, 0, 0)}
s.prepare(1)
import micropython
fault = None
allocated = False
if LOCK:
    micropython.heap_lock()      # the per-step loop, drivers and pin fakes included, allocates nothing
try:
    s.acquire()
except scanner.ScanFault as e:
    fault = e
except MemoryError:
    allocated = True
if LOCK:
    micropython.heap_unlock()
out["fault"] = None if fault is None else [fault.code, fault.detail]
out["allocated"] = allocated
inten = s.intensity
out.update({"lost": s.lost_steps, "pings": s.pings, "no_echo": s.pings_no_echo,
            "scan_us": s.scan_us, "ranges": sorted(set(s.ranges)),
            "edges": [i for i in range(1, s.samples_per_rev) if inten[i] != inten[i - 1]],
            "levels": sorted(set(inten)), "violations": chip.violations})
print(json.dumps(out))
"""


def test_scan_sequencer_runs_unchanged_on_the_rp2040_wiring():
    r = mpy_json(SCAN.replace("LOSE", "0").replace("LOCK", "True"))
    assert r["allocated"] is False
    assert r["check"] == 0 and r["fault"] is None and r["lost"] == 0
    assert r["pings"] == 360 and r["no_echo"] == 0 and r["ranges"] == [1000]   # 5800 µs / 5.8
    # the panel spans motor positions M/4..M/2 after the mark: samples 900..1799 exactly, so
    # every sample is read where the table really is
    assert r["edges"] == [900, 1800]
    assert r["levels"] == [1000, 3000] and r["violations"] == 0
    # sonar-bound: 360 pings × 60 ms (HC-SR04 cycle), plus under one sample of slack
    assert 21_600_000 <= r["scan_us"] <= 21_600_000 + 60_000


def test_lost_motor_steps_show_as_a_late_index():
    # every 1000th pulse lost: 12 steps per revolution = 3.6 samples of 3.33 steps
    # (not under heap_lock: raising the fault allocates the exception, by the sequencer's design)
    r = mpy_json(SCAN.replace("LOSE", "1000").replace("LOCK", "False"))
    assert r["fault"] is not None and r["fault"][0] == 3      # wire.ERR_LOST_STEPS
    assert r["lost"] in (3, 4)

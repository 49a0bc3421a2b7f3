"""TSL1401 line-sensor driver under the unix port, against the pin-level model in fakehw.py.

The model follows the datasheet: SI high at a CLK rising edge starts a readout, pixel k is on AO
after the (k+1)-th rising edge, the 129th clock ends it, and the first frame after power-up is junk
(the model returns 4095 for all of it). Expected means are computed here from the pixel values.
"""

import json

import pytest

from conftest import run_micropython

PRELUDE = """
import json, micropython
from machine import ADC, Pin
import fakehw
from fakehw import FakeClock
from boards.rp2040.tsl1401 import TSL1401

def make(n=16, exposure_us=2000):
    clock = FakeClock()
    si, clk = Pin(10, Pin.OUT), Pin(11, Pin.OUT)
    adc = ADC(Pin(26))
    chip = fakehw.TSL1401(si, clk, adc)
    return chip, TSL1401(si, clk, adc, pixels_averaged=n, exposure_us=exposure_us, clock=clock), clock

def report(chip, s, values, clock=None):
    return {"values": values, "frames": chip.frames, "violations": chip.violations,
            "floating": chip.floating_reads, "reads": list(chip.reads_per_pixel),
            "spikes": s.spikes, "slept": clock.slept_us if clock else 0}
"""


def mpy_json(body):
    out = run_micropython(PRELUDE + body).stdout.decode()
    return json.loads(out.strip().splitlines()[-1])


def test_first_frame_discarded_and_central_pixels_averaged():
    r = mpy_json("""
chip, s, clock = make(16)
for i in range(128):
    chip.pixels[i] = 16 * i + 3     # distinct per pixel: the mean tells which were averaged
v = s.read()
print(json.dumps(report(chip, s, [v], clock)))
""")
    # pixels 56..71 (centre 16 of 128): mean of 16i+3 = 16·63.5 + 3 = 1019
    assert r["values"] == [1019]
    assert r["frames"] == 2                       # the junk frame was read out and thrown away
    assert r["violations"] == 0 and r["floating"] == 0   # >= 129 clocks between SI, AO always valid
    # the ADC is read only for the window and one neighbour each side (55..72), once
    assert [i for i, n in enumerate(r["reads"]) if n] == list(range(55, 73))
    assert set(n for n in r["reads"] if n) == {1}
    assert r["slept"] == 2000                     # exposure between the flush and the kept frame


def test_every_read_has_the_same_exposure():
    # pixels integrate from one readout to the next: reading after a long pause must not give a
    # brighter sample, so each read flushes and exposes for exposure_us
    r = mpy_json("""
chip, s, clock = make(16, exposure_us=1500)
a = s.read()
clock.sleep_us(60000)          # a sonar ping between two samples
b = s.read()
print(json.dumps(report(chip, s, [a, b], clock)))
""")
    assert r["frames"] == 4 and r["violations"] == 0
    assert r["slept"] == 60000 + 2 * 1500


@pytest.mark.parametrize("n,first", [(1, 63), (8, 60), (126, 1)])
def test_window_is_centred(n, first):
    r = mpy_json("""
chip, s, clock = make(%d)
for i in range(128):
    chip.pixels[i] = 10 * i
print(json.dumps({"v": s.read(), "first": s.first_pixel}))
""" % n)
    assert r["first"] == first
    # mean of 10i over first..first+n-1, rounded half up
    assert r["v"] == (sum(10 * i for i in range(first, first + n)) + n // 2) // n


def test_isolated_e11_code_is_interpolated():
    r = mpy_json("""
chip, s, clock = make(16)
for i in range(128):
    chip.pixels[i] = 1500
chip.pixels[60] = 1536          # an E11 code among ordinary ones
chip.pixels[61] = 1502
chip.pixels[59] = 1498
v = s.read()
print(json.dumps(report(chip, s, [v])))
""")
    # pixel 60 becomes (1498 + 1502) / 2 = 1500: all 16 average to 1500, the 1536 is gone
    assert r["values"] == [1500] and r["spikes"] == 1


@pytest.mark.parametrize("code", [512, 1536, 2560, 3584])
def test_run_of_e11_codes_is_kept(code):
    r = mpy_json("""
chip, s, clock = make(16)
for i in range(128):
    chip.pixels[i] = %d
v = s.read()
print(json.dumps(report(chip, s, [v])))
""" % code)
    # a uniform field at the code: the light really is there, nothing is replaced
    assert r["values"] == [code] and r["spikes"] == 0


def test_codes_near_but_not_at_e11_are_untouched():
    r = mpy_json("""
chip, s, clock = make(16)
for i in range(128):
    chip.pixels[i] = 1000
chip.pixels[64] = 513            # low 10 bits 0x201: not an E11 code
chip.pixels[65] = 1024           # 0x400: not one either
v = s.read()
print(json.dumps(report(chip, s, [v])))
""")
    assert r["values"] == [(14 * 1000 + 513 + 1024 + 8) // 16] and r["spikes"] == 0


def test_read_allocates_nothing():
    r = mpy_json("""
chip, s, clock = make(16)
chip.pixels[64] = 2560
def reads():
    t = 0
    for k in range(10):
        t += s.read()
    return t
reads()
micropython.heap_lock()
try:
    reads()
    ok = True
except MemoryError:
    ok = False
micropython.heap_unlock()
print(json.dumps({"ok": ok, "violations": chip.violations}))
""")
    assert r == {"ok": True, "violations": 0}


@pytest.mark.parametrize("n", [0, 127, 200])
def test_bad_pixel_count_names_the_value(n):
    r = mpy_json("""
try:
    make(%d)
    print(json.dumps({"err": None}))
except ValueError as e:
    print(json.dumps({"err": str(e)}))
""" % n)
    assert r["err"] == "invalid pixels averaged: %d" % n

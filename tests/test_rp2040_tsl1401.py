"""TSL1401 line-sensor driver under the unix port, against the pin-level model in fakehw.py.

The model follows the datasheet: SI high at a CLK rising edge starts a readout, pixel k is on AO
after the (k+1)-th rising edge, the 129th clock ends it, and the first frame after power-up is junk
(the model returns 4095 for all of it). Expected means are computed here from the pixel values.
"""

import json

import numpy as np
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
            "slept": clock.slept_us if clock else 0}
"""


def mpy_json(body, setup=False):
    if setup:
        body = "chip, s, clock = make(16)\n" + body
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
    # the ADC is read only for the window (56..71), once each
    assert [i for i, n in enumerate(r["reads"]) if n] == list(range(56, 72))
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


@pytest.mark.parametrize("n,first", [(1, 63), (8, 60), (128, 0)])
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


# -- RP2040-E11 ------------------------------------------------------------------------------
# Two models of the erratum, both monotone transfer functions with one wide code per boundary:
# the virtual board's (firmware/boards/virtual/sensors.py: readings within 2 of 512+1024k snap to
# it) and one fitted to published measurements of five boards (github.com/kitanokitsune/
# rp2040adc_correction: the code just below each boundary spans ~11 input LSB, codes above it read
# ~10 lower). The driver's claim: averaging as read keeps the profile monotone with no false step.

E11_BOUNDARIES = (512, 1536, 2560, 3584)


def e11_virtual(u):
    c = np.clip(np.round(u).astype(int), 0, 4095)
    code = (c & ~0x3FF) | 0x200
    return np.where(np.abs(c - code) <= 2, code, c)


def e11_measured(u, width=11):
    c = np.round(u).astype(int)
    for b in E11_BOUNDARIES:
        lo = b - 1.5                       # where the wide code b-1 starts
        c = np.where((u >= lo) & (u < lo + width), b - 1, c)
        c = np.where(u >= lo + width, np.round(u - (width - 1)).astype(int), c)
        u = np.where(u >= lo + width, u - (width - 1), u)
    return c


def test_e11_codes_are_averaged_as_read_and_a_ramp_stays_monotone():
    # a column with fixed texture, the light ramping across 512 and 1536 in 0.25-LSB steps
    texture = np.array([(7 * k) % 11 - 5 for k in range(16)])
    inputs = np.concatenate([np.arange(495, 530, 0.25), np.arange(1520, 1550, 0.25)])
    frames = [e11_virtual(u + texture).tolist() for u in inputs]
    r = mpy_json("""
frames = %s
out = []
for f in frames:
    for k in range(16):
        chip.pixels[56 + k] = f[k]
    out.append(s.read())
print(json.dumps({"values": out}))
""" % frames, setup=True)
    expected = [(sum(f) + 8) // 16 for f in frames]        # rounded mean of the codes as read
    assert r["values"] == expected
    ramp1 = r["values"][:len(np.arange(495, 530, 0.25))]
    assert all(b >= a for a, b in zip(ramp1, ramp1[1:]))   # monotone: no reversal, no false edge


def _expected_response(adc, estimator, inputs, sigma, texture, trials=200, seed=7):
    rng = np.random.default_rng(seed)
    x = inputs[:, None, None] + texture[None, None, :] + rng.normal(0, sigma, (len(inputs), trials, 16))
    return estimator(adc(x)).mean(axis=1)


def plain(c):
    return c.mean(axis=-1)


def _wide(c):
    return np.isin(c, [b - 1 for b in E11_BOUNDARIES])


def reject(c):
    wide = _wide(c)
    n = (~wide).sum(axis=-1)
    return np.where(n > 0, np.where(wide, 0, c).sum(axis=-1) / np.maximum(n, 1), c.mean(axis=-1))


def interpolate(c):
    left, right = np.roll(c, 1, axis=-1), np.roll(c, -1, axis=-1)
    use = _wide(c) & ~_wide(left) & ~_wide(right)
    return np.where(use, (left + right) / 2, c).mean(axis=-1)


def linearised(c):
    y = c.astype(float)
    for b in E11_BOUNDARIES:
        y = np.where(c >= b, y + 10, np.where(c == b - 1, y + 5, y))
    return y.mean(axis=-1)


def _slopes(estimator, sigma, texture_lsb):
    # expected response (noise averaged) to a ramp of light across code 512, per LSB of light
    inputs = np.arange(490, 535, 0.25)
    texture = np.random.default_rng(3).normal(0, texture_lsb, 16) if texture_lsb else np.zeros(16)
    m = _expected_response(e11_measured, estimator, inputs, sigma, texture)
    d = np.diff(m) / 0.25
    return d.min(), d.max()


@pytest.mark.parametrize("sigma,texture_lsb", [(0.5, 0), (1.0, 0), (2.0, 0), (1.0, 5), (1.0, 30)])
def test_plain_mean_is_monotone_and_never_much_steeper_than_the_light(sigma, texture_lsb):
    lo, hi = _slopes(plain, sigma, texture_lsb)
    assert lo >= -0.05 and hi <= 1.5


def test_why_not_alter_pixels_at_the_wide_codes():
    # the alternatives the design rejected, on the same model: in a textured column rejecting or
    # interpolating wide-code pixels makes the profile run backwards (slope < 0: a false edge
    # pair); in a quiet even column linearising the codes steepens it several-fold
    assert _slopes(reject, 1.0, 5)[0] < -0.3
    assert _slopes(interpolate, 1.0, 30)[0] < -1.0
    assert _slopes(linearised, 0.5, 0)[1] > 3.0


def test_read_allocates_nothing():
    r = mpy_json("""
chip, s, clock = make(16)
chip.pixels[64] = 2559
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


@pytest.mark.parametrize("n", [0, 129, 200])
def test_bad_pixel_count_names_the_value(n):
    r = mpy_json("""
try:
    make(%d)
    print(json.dumps({"err": None}))
except ValueError as e:
    print(json.dumps({"err": str(e)}))
""" % n)
    assert r["err"] == "invalid pixels averaged: %d" % n

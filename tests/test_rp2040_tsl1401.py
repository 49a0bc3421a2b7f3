"""TSL1401 line-sensor driver under the unix port, against the pin-level model in fakehw.py and
the PIO/DMA/ADC simulator in tests/mpy_lib/rp2.py (one simulated clock for all of them).

The model follows the datasheet: SI high at a CLK rising edge starts a readout, pixel k is on AO
after the (k+1)-th rising edge, the 129th clock ends it, and the first frame after power-up is junk
(the model returns 4095 for all of it). Expected means are computed here from the pixel values;
expected timings from the PIO program (firmware/boards/rp2040/tsl1401.py, 5 MHz: 0.2 µs a cycle).
"""

import numpy as np
import pytest

from conftest import run_case

PROBE = "cases_rp2040_tsl1401"  # tests/mpy_lib/cases_rp2040_tsl1401.py: the driver on the model


def mpy_json(case, **params):
    return run_case(PROBE, case, **params)


def test_first_frame_discarded_and_central_pixels_averaged():
    r = mpy_json("first_frame")
    # pixels 56..71 (centre 16 of 128): mean of 16i+3 = 16·63.5 + 3 = 1019
    assert r["values"] == [1019]
    # the flush (the junk frame) and the kept frame; the next frame's flush has started
    assert r["frames"] == 3
    assert r["violations"] == 0 and r["floating"] == 0   # >= 129 clocks between SI, AO always valid
    # the ADC converts only the window (56..71), once each
    assert [i for i, n in enumerate(r["reads"]) if n] == list(range(56, 72))
    assert set(n for n in r["reads"] if n) == {1}
    # flush SI to readout SI: exactly the exposure, 2000 µs = 10000 cycles
    assert r["si_gaps"][0] == 10000
    # the first read waits for a whole frame: 5·2000 + 263 + 17·16 = 10535 cycles = 2107 µs,
    # polled every 8 µs (the simulator's DMA poll)
    assert r["frame_us"] == 2107 and 2107 <= r["first_read_us"] <= 2107 + 8


def test_every_read_has_the_same_exposure():
    # pixels integrate from one readout to the next: reading after a long pause must not give a
    # brighter sample, so every frame flushes and exposes for exposure_us, timed by the PIO
    r = mpy_json("same_exposure")
    assert r["violations"] == 0
    # SI edges: flush, readout, flush, readout, ...: every flush→readout gap is 1500 µs (7500
    # cycles), whatever came between the frames
    assert r["si_gaps"][0::2] == [7500] * 3         # three frames read, the fourth started
    assert r["waits"] == 1                      # only the first read waited for its frame


def test_pixel_clock_and_sample_instants_match_the_datasheets():
    r = mpy_json("timing")
    clk, pushes = r["clk"], r["pushes"]
    # two whole readouts (flush + kept), then the next frame has begun
    assert len(clk) >= 2 * 129
    kept = clk[129:258]
    # SI is high one cycle (0.2 µs) before the CLK edge that clocks it in (setup >= 20 ns) and
    # falls after it (hold >= 0)
    assert r["si_hi"][1] == kept[0] - 1 and r["si_lo"][1] > kept[0]
    # plain pixels at 2.5 MHz (2 cycles: 0.4 µs), CLK high 1 cycle (0.2 µs >= 50 ns): <= 8 MHz
    periods = [b - a for a, b in zip(kept, kept[1:])]
    assert min(periods) == 2
    highs = [lo - hi for hi, lo in zip(clk, r["clk_low"])]
    assert min(highs) >= 1
    # one conversion per central pixel, started 1.0 µs (5 cycles) after the edge that put the
    # pixel on AO (the first: 1.4 µs, the pull of the window's count comes between) and held
    # 2.8 µs (14 cycles) before the next edge: a conversion takes 2 µs
    assert len(pushes) == 16 and r["conversions"] == 16
    for k, t in enumerate(pushes):
        edge = kept[56 + k]                     # edge 0 puts pixel 0 on AO: edge 56 → pixel 56
        assert t - edge == (7 if k == 0 else 5) and kept[57 + k] - t == 14


@pytest.mark.parametrize("n,first", [(1, 63), (8, 60), (126, 1)])
def test_window_is_centred(n, first):
    r = mpy_json("window", n=n)
    assert r["first"] == first and r["violations"] == 0
    assert [i for i, c in enumerate(r["reads"]) if c] == list(range(first, first + n))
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


@pytest.mark.slow
def test_e11_codes_are_averaged_as_read_and_a_ramp_stays_monotone():
    # a column with fixed texture, the light ramping across 512 and 1536 in 0.5-LSB steps
    texture = np.array([(7 * k) % 11 - 5 for k in range(16)])
    inputs = np.concatenate([np.arange(495, 530, 0.5), np.arange(1520, 1550, 0.5)])
    frames = [e11_virtual(u + texture).tolist() for u in inputs]
    r = mpy_json("frames_read", frames=frames)
    expected = [(sum(f) + 8) // 16 for f in frames]        # rounded mean of the codes as read
    assert r["values"] == expected
    ramp1 = r["values"][:len(np.arange(495, 530, 0.5))]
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


@pytest.mark.slow
def test_why_not_alter_pixels_at_the_wide_codes():
    # the alternatives the design rejected, on the same model: in a textured column rejecting or
    # interpolating wide-code pixels makes the profile run backwards (slope < 0: a false edge
    # pair); in a quiet even column linearising the codes steepens it several-fold
    assert _slopes(reject, 1.0, 5)[0] < -0.3
    assert _slopes(interpolate, 1.0, 30)[0] < -1.0
    assert _slopes(linearised, 0.5, 0)[1] > 3.0


def test_read_allocates_nothing():
    r = mpy_json("read_without_allocation")
    assert r == {"ok": True, "violations": 0}


def test_the_viper_sum_is_the_plain_sum():
    # the mean's sum runs as viper on the board (no bytecode twin is loaded there) and gives the
    # plain sum, for the full 12-bit range and the largest window (126 × 4095 = 515970: a small int
    # on a 32-bit board) and part of a buffer
    r = mpy_json("viper_sum")
    assert r["twin"] is False
    assert r["sums"] == [126 * 4095, 120, 0, sum(2048 + (k * 37) % 2000 for k in range(100)), 28]


@pytest.mark.parametrize("n", [0, 127, 200])
def test_bad_pixel_count_names_the_value(n):
    r = mpy_json("bad_pixels", n=n)
    assert r["err"] == "invalid pixels averaged: %d" % n


def test_a_stuck_frame_is_restarted_without_allocating():
    # A frame that never completes (the state machine stopped mid-frame, words still queued):
    # read() gives up after 4 frame times, reads 0, counts a timeout and restarts the machine,
    # dropping the stale words, and the next reads see the light again. It runs in the per-step
    # loop, so it executes instructions encoded at set-up, never text (which the port assembles
    # at every exec, allocating; the simulator's exec allocates either way, so no heap_lock here).
    r = mpy_json("stuck_frame")
    assert r["v"] == [0, 1000, 1000] and r["timeouts"] == 1 and r["texts"] == 0
    # pull block = 0x80a0, mov y, osr = 0xa047, pull noblock = 0x8080 (RP2040 datasheet 3.4.7,
    # 3.4.8), side-set 0
    assert r["words"] == r["encoded"] == [0x80A0, 0xA047, 0x8080]

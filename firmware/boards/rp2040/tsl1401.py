"""TSL1401 128-pixel linear image sensor (SI, CLK, analogue out on an RP2040 ADC input).

``read()`` returns the mean raw 12-bit count of the central pixels (the paper's vertical average).
Every read flushes the array, waits a fixed exposure, then reads the frame: pixels integrate light
from one readout to the next, so without the flush a sample taken after a sonar ping (tens of ms)
would be many times brighter than its neighbours — and the first frame after power-up, which is
junk, is never used. Each readout is one SI clock plus 128 clocks: the 129 the datasheet requires.

RP2040-E11: the ADC code next to 512, 1536, 2560 and 3584 is about ten LSB wide, so readings pile
up there. No per-pixel rule recovers what that wide bin loses, and the rules that alter pixels make
false edges. On a model fitted to published measurements of five boards (an ~11-LSB code below each
boundary), with the light ramping across it: rejecting or interpolating the wide-code pixels makes
the mean of a textured column run backwards for a while (a false edge pair), and linearising the
codes with a correction table, though it removes the ~10-LSB level error, turns the bin's plateau
into two half-steps up to 5× steeper than the light in a quiet, even column. The plain mean stays
monotone and at most ~1.5× as steep as the light, so it never makes an edge the scene lacks; its
cost, a level error of <= 10 LSB above each boundary (0.25 % of full scale), vanishes in the
normalisation. So the central pixels are averaged as read. tests/test_rp2040_tsl1401.py checks
these numbers and that the driver does exactly this.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x

import time
from array import array

_PIXELS = const(128)


class TSL1401:
    def __init__(self, si, clk, adc, *, pixels_averaged=16, exposure_us=2000, clock=time):
        """``si``, ``clk``: output Pins; ``adc``: ADC on the AO pin."""
        if not 1 <= pixels_averaged <= _PIXELS:
            raise ValueError("invalid pixels averaged: %d" % pixels_averaged)
        if not 0 <= exposure_us <= 1_000_000:
            raise ValueError("invalid exposure: %d us" % exposure_us)
        self._si = si
        self._clk = clk
        self._adc = adc
        self._clock = clock
        self._n = pixels_averaged
        self._exposure_us = exposure_us
        self.first_pixel = (_PIXELS - pixels_averaged) // 2
        self._lo = self.first_pixel
        self._hi = self.first_pixel + pixels_averaged - 1      # inclusive
        self._buf = array("H", bytes(2 * pixels_averaged))
        si.value(0)
        clk.value(0)

    def _readout(self, keep):
        si = self._si
        clk = self._clk
        si.value(1)
        clk.value(1)            # SI high at this edge starts the readout: pixel 0 is on AO
        si.value(0)
        clk.value(0)
        lo = self._lo
        hi = self._hi
        for i in range(_PIXELS):
            if keep and lo <= i <= hi:
                self._buf[i - lo] = self._adc.read_u16() >> 4   # the rp2 port scales 12 → 16 bit
            clk.value(1)        # the 129th of these edges ends the readout
            clk.value(0)

    def read(self):
        self._readout(False)
        self._clock.sleep_us(self._exposure_us)
        self._readout(True)
        buf = self._buf
        total = 0
        for k in range(self._n):
            total += buf[k]
        return (total + (self._n >> 1)) // self._n

"""TSL1401 128-pixel linear image sensor (SI, CLK, analogue out on an RP2040 ADC input).

``read()`` returns the mean raw 12-bit count of the central pixels (the paper's vertical average).
Every read flushes the array, waits a fixed exposure, then reads the frame: pixels integrate light
from one readout to the next, so without the flush a sample taken after a sonar ping (tens of ms)
would be many times brighter than its neighbours — and the first frame after power-up, which is
junk, is never used. Each readout is one SI clock plus 128 clocks: the 129 the datasheet requires.

RP2040-E11: the ADC's bins at codes 512, 1536, 2560 and 3584 are several LSB wide, so readings pile
up on exactly those codes. A central pixel reading one of them while both its neighbours along the
array read ordinary codes is replaced by their mean: there the wide bin is an artefact, the
neighbours (nearly the same scene column) are the better estimate, and the mean keeps its fixed
denominator. A run of such codes is kept: the light really is there. ``spikes`` counts replacements.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x

import time
from array import array

_PIXELS = const(128)
_SPIKE_MASK = const(0x3FF)
_SPIKE_CODE = const(0x200)     # low 10 bits of 512, 1536, 2560, 3584


class TSL1401:
    def __init__(self, si, clk, adc, *, pixels_averaged=16, exposure_us=2000, clock=time):
        """``si``, ``clk``: output Pins; ``adc``: ADC on the AO pin."""
        if not 1 <= pixels_averaged <= _PIXELS - 2:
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
        # the window plus one neighbour each side, for the E11 interpolation
        self._lo = self.first_pixel - 1
        self._hi = self.first_pixel + pixels_averaged
        self._buf = array("H", bytes(2 * (pixels_averaged + 2)))
        self.spikes = 0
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
        for k in range(1, self._n + 1):
            v = buf[k]
            if (v & _SPIKE_MASK) == _SPIKE_CODE:
                a = buf[k - 1]
                b = buf[k + 1]
                if (a & _SPIKE_MASK) != _SPIKE_CODE and (b & _SPIKE_MASK) != _SPIKE_CODE:
                    v = (a + b) >> 1
                    self.spikes += 1
            total += v
        return (total + (self._n >> 1)) // self._n

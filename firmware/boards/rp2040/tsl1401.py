"""TSL1401 128-pixel linear image sensor: SI/CLK from a PIO state machine, the ADC started by DMA.

``read()`` returns the mean raw 12-bit count of the central pixels (the paper's vertical average).
Python does no per-pixel work: one PIO program (``FRAME``) clocks a whole frame — a flush readout,
a fixed exposure, the readout that is kept — and at each central pixel pushes the ADC's start word
into its RX FIFO; one DMA channel (paced by that FIFO) writes the word to the ADC's CS register, so
the conversion starts at an instant the PIO chose; a second DMA channel (paced by the ADC FIFO)
moves each result into a buffer. ``read()`` collects the frame started by the previous ``read()``
(long finished: a frame takes exposure + 160 µs, a sample step longer) and starts the next, so the
exposure runs while the table turns and the rest of the step's work is done: sample i is the light
integrated during the turn from sample i−1 to i. The first ``read()`` has no frame in hand and waits
for one. Every frame flushes the array first, so the exposure is the same whatever the time since
the last read (a stall, a sonar fault), and the first frame after power-up, which is junk, is never
used. Each readout is one SI clock plus 128 clocks: the 129 the datasheet requires.

Timing (PIO at 5 MHz, 0.2 µs per cycle; TSL1401 datasheet: clock ≤ 8 MHz, SI setup ≥ 20 ns, output
settling ≤ 120 ns; RP2040 datasheet §4.9: a conversion takes 96 cycles of the 48 MHz ADC clock,
2 µs): plain pixels are clocked at 2.5 MHz (high 0.2 µs, low 0.2 µs); a central pixel is on AO for
1.0 µs before its conversion starts and 2.8 µs after, then the next edge. From the flush's SI edge
to the readout's SI edge is exactly ``exposure_us`` (≥ 53 µs: the flush's 129 clocks).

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

import sys

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731

_MPY = sys.implementation.name == "micropython"
if _MPY:
    import micropython

import rp2

PIXELS = const(128)
PIO_FREQ_HZ = const(5_000_000)
CYCLES_PER_US = const(5)
# the ADC, the DMA channels and the state machine are set up by builder.setup_tsl1401 (registers,
# DREQ numbers: there)


# Side-set bit 0 = SI, bit 1 = CLK (adjacent pins, SI first). Words per frame, from ``read()``:
# 127 (flush clocks), exposure loop count, lo - 1, n - 1, 127 - lo - n; y holds the ADC start word.
@rp2.asm_pio(sideset_init=(rp2.PIO.OUT_LOW, rp2.PIO.OUT_LOW))
def FRAME():
    pull(block).side(0)
    mov(x, osr).side(1)              # SI high ...
    nop().side(3)                    # ... at a CLK rising edge: the flush readout starts
    label("flush")
    nop().side(0)
    jmp(x_dec, "flush").side(2)      # 128 more edges: 129 in all
    pull(block).side(0)
    mov(x, osr).side(0)
    label("expose")
    jmp(x_dec, "expose").side(0)     # the exposure: x + 1 cycles
    pull(block).side(0)
    mov(x, osr).side(1)              # SI high ...
    nop().side(3)                    # ... the kept readout starts: pixel 0 on AO
    label("head")
    nop().side(0)
    jmp(x_dec, "head").side(2)       # lo edges: pixel lo on AO
    pull(block).side(0)
    mov(x, osr).side(0)
    label("sample")
    mov(isr, y).side(0)[3]           # the pixel has been on AO for 1.0 µs
    push(noblock).side(0)[7]         # DMA writes the word to ADC CS: the conversion starts
    nop().side(0)[5]                 # hold the pixel 2.8 µs (the conversion takes 2 µs)
    jmp(x_dec, "sample").side(2)     # next pixel (after the last: the first tail edge)
    pull(block).side(0)
    mov(x, osr).side(0)
    label("tail")
    nop().side(0)
    jmp(x_dec, "tail").side(2)       # the rest of the 129 edges


if _MPY:
    @micropython.viper
    def _sum16(buf, n: int) -> int:
        """Sum of buf[0:n] (native code on the board)."""
        p = ptr16(buf)  # noqa: F821 - viper built-in
        t = 0
        for k in range(n):
            t += p[k]
        return t
else:
    def _sum16_ref(buf, n):
        """Sum of buf[0:n]: the viper sum's bytecode twin, for CPython (the bench's op count)."""
        t = 0
        for k in range(n):
            t += buf[k]
        return t

    _sum16 = _sum16_ref


class TSL1401:
    def __init__(self, *args, **kw):
        """``TSL1401(sm_id, si, adc_gpio, *, pixels_averaged=16, exposure_us=2000, clock=time)``:
        the set-up is ``builder.setup_tsl1401`` (its code is unloaded once the board is built)."""
        from boards.rp2040 import builder

        builder.setup_tsl1401(self, *args, **kw)

    def _start(self):
        self._out.config(write=self._buf, count=self._n, trigger=True)
        self._sm.put(self._words)
        self._pending = True
        self.frames += 1

    def _collect(self):
        out = self._out
        if out.active():
            self.waits += 1
            clock = self._clock
            t0 = clock.ticks_us()
            limit = 4 * self.frame_us()
            while out.active():
                if clock.ticks_diff(clock.ticks_us(), t0) > limit:
                    self.timeouts += 1   # no frame: restart the machine and say so (reads 0)
                    self._restart()
                    return 0
        n = self._n
        return (_sum16(self._buf, n) + (n >> 1)) // n

    def read(self):
        """The mean of the central pixels over the last frame; starts the next one."""
        if not self._pending:
            self._start()
        v = self._collect()
        self._start()
        return v

    def running(self):
        """True while the frame state machine runs (the self-test asks)."""
        return bool(self._sm.active())

    def frame_us(self):
        """A frame's length in µs, rounded up: 5·exposure + 263 + 17·n cycles (counted in FRAME)."""
        return (CYCLES_PER_US * self.exposure_us + 263 + 17 * self._n + CYCLES_PER_US - 1) \
            // CYCLES_PER_US

    def _restart(self):
        sm = self._sm
        sm.active(0)
        sm.restart()
        drop = self._load_y[2]
        for _ in range(4):       # the TX FIFO's depth: the words a stuck frame left are dropped
            sm.exec(drop)
        sm.put(self._start_word)
        sm.exec(self._load_y[0])
        sm.exec(self._load_y[1])
        sm.active(1)
        self._out.active(0)
        self._pending = False

    def close(self):
        self._sm.active(0)
        self._trig.close()
        self._out.close()

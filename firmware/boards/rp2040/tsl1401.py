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
# TSL1401 set-up: RP2040 datasheet §4.9.6 (ADC registers) and §2.5.3.1 (DREQ numbers), §3.7 (PIO
# registers)
_ADC_CS = const(0x4004C000)
_ADC_FCS = const(0x4004C008)
_ADC_FIFO = const(0x4004C00C)
_CS_EN = const(1)
_CS_START_ONCE = const(1 << 2)
_FCS_EN = const(1)
_FCS_DREQ_EN = const(1 << 3)
_FCS_THRESH_1 = const(1 << 24)
_DREQ_ADC = const(36)
_PIO0_BASE = const(0x50200000)  # PIO1 0x50300000: one stride on
_PIO_STRIDE = const(0x100000)
_RXF0 = const(0x20)
_DREQ_PIO0_RX0 = const(4)  # PIO1's RX0: 12
_DREQ_PIO_STRIDE = const(8)
_DMA_SIZE_16 = const(1)
_DMA_SIZE_32 = const(2)
_FOREVER = const(0x3FFFFFFF)  # transfers: the trigger channel runs for the board's lifetime
# cycles from the flush's SI edge to the readout's SI edge besides the exposure loop (see FRAME)
_FLUSH_CYCLES = const(262)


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
    def __init__(self, sm_id, si, adc_gpio, *, pixels_averaged=16, exposure_us=2000, clock=None):
        """``sm_id``: a free state machine (0..7); ``si``: the SI Pin, with CLK on the next GPIO
        (one side-set pair, which the state machine drives); ``adc_gpio``: AO's GPIO (26..29);
        ``clock``: the ticks (None: ``time``). Run once per board: ``builder.unload`` drops it
        after the build, so that its code is freed (README.md, "Memory")."""
        if clock is None:
            import time as clock
        import gc
        from array import array
        from machine import mem32
        cpu = CYCLES_PER_US
        if not 1 <= pixels_averaged <= PIXELS - 2:
            raise ValueError("invalid pixels averaged: %d" % pixels_averaged)
        if not _FLUSH_CYCLES // cpu + 1 <= exposure_us <= 1_000_000:
            raise ValueError("invalid exposure: %d us" % exposure_us)
        if not 26 <= adc_gpio <= 29:
            raise ValueError("invalid AO pin: GPIO %d is not an ADC input" % adc_gpio)
        if not 0 <= sm_id <= 7:
            raise ValueError("invalid state machine: %d" % sm_id)
        n = pixels_averaged
        self._n = n
        self.adc_gpio = adc_gpio
        self.exposure_us = exposure_us
        self.first_pixel = lo = (PIXELS - n) // 2
        self.frames = 0
        self.waits = 0                 # reads that found their frame unfinished and waited
        self.timeouts = 0              # frames that never completed (the DMA or the PIO is stuck)
        self._clock = clock
        self._buf = array("H", bytes(2 * n))
        self._words = array("I", (127, cpu * exposure_us - _FLUSH_CYCLES, lo - 1, n - 1, 127 - lo - n))
        self._pending = False
        # the ADC: FIFO on, DREQ at one sample; the start word selects the AO channel
        self._start_word = _CS_EN | _CS_START_ONCE | (adc_gpio - 26) << 12
        mem32[_ADC_CS] = _CS_EN | (adc_gpio - 26) << 12
        mem32[_ADC_FCS] = _FCS_EN | _FCS_DREQ_EN | _FCS_THRESH_1
        pio = sm_id >> 2
        sm = rp2.StateMachine(sm_id, FRAME, freq=PIO_FREQ_HZ, sideset_base=si)
        self._sm = sm
        # y := the start word, by two instructions run outside the program; encoded once here (the
        # port assembles a string at every exec, allocating), for this and for _restart, which also
        # drops what a stuck frame left in the TX FIFO with pull(noblock)
        self._load_y = (rp2.asm_pio_encode("pull()", 2), rp2.asm_pio_encode("mov(y, osr)", 2),
                        rp2.asm_pio_encode("pull(noblock)", 2))
        sm.put(self._start_word)
        sm.exec(self._load_y[0])
        sm.exec(self._load_y[1])
        gc.collect()  # the assembler's garbage, before the DMA channels (see builder.build)
        trig = rp2.DMA()
        trig.config(read=_PIO0_BASE + pio * _PIO_STRIDE + _RXF0 + 4 * (sm_id & 3), write=_ADC_CS, count=_FOREVER,
                    ctrl=trig.pack_ctrl(size=_DMA_SIZE_32, inc_read=False, inc_write=False,
                                        treq_sel=_DREQ_PIO0_RX0 + pio * _DREQ_PIO_STRIDE + (sm_id & 3)),
                    trigger=True)
        out = rp2.DMA()
        self._out_ctrl = out.pack_ctrl(size=_DMA_SIZE_16, inc_read=False, inc_write=True,
                                       treq_sel=_DREQ_ADC)
        out.config(read=_ADC_FIFO, write=self._buf, count=n, ctrl=self._out_ctrl)
        self._trig = trig
        self._out = out
        self._sm_active = sm.active
        sm.active(1)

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

"""Chip time for the firmware's Python work on the pin-level fakes (CPython only; never flashed).

The fakes run the firmware's Python in zero simulated time: a loop whose work makes each sample
last its step period *plus* the work looks perfect there. ``ChipCost`` charges that work to the
fake clock as the chip would spend it, so a schedule that slips shows here as it does on a chip.

The model (CPython's opcode trace of the firmware's own files, the only place a bytecode count is
available here; the unix port has no ``sys.settrace``):

* every bytecode the firmware runs costs ``US_PER_BYTECODE`` (its share of the interpreter's
  dispatch, attribute look-ups and Python calls: they are bytecodes here);
* every call from firmware code into the fakes (``machine``, ``rp2``, the clock: what is a C call
  into the port on the chip) costs ``US_PER_HW_CALL``;
* a firmware function that is native code on the board (the line sensor's viper sum, the link's
  viper byte loops, stood in for by their bytecode twins under CPython) costs ``NATIVE_US`` per
  call instead of its bytecodes; ``gc.collect()`` (the scanner's ``gc_collect``) ``GC_COLLECT_US``.

The debt is paid to the clock (``FakeClock.advance``) at the next call into the fakes, i.e. before
the firmware next looks at the hardware or the time, so the state machines, the DMA and the chip
models see the time pass as they would. IRQ handlers run by the fakes while the clock advances for
the debt are not charged (the tracer is off inside itself); those run from a firmware call into the
fakes are charged and paid with the next call.

Where the figures come from (all chip time, from one outside check of this firmware, commit
b136a58, on an emulated RP2040: MicroPython's rp2 port v1.28.0, RPI_PICO, 125 MHz, cycle-counted):

* ``TSL1401.read()`` with its frame ready: ~108 µs; ``Turntable.at_index()``: ~37 µs;
  ``gc.collect()`` with the firmware booted: ~3.1 ms.
* ``US_PER_BYTECODE`` and ``US_PER_HW_CALL``: this trace counts read() as 71 bytecodes, 3 calls
  into the fakes and the viper sum, at_index() as 23 bytecodes and 1 call (a pin read). The two
  calls have nearly the same mix (71/23 = 3.1 ≈ 3/1), so they fix the bytecode and the call only
  together: 23 b + h = 37 µs. The call's share is fitted to the third figure from that check, the
  previous per-sample loop's revolution: 9.92 s a revolution (4,907 step intervals longer than
  745 µs, 1.04 s lost in them). ``probe_rp2040_scan.py`` with that loop (``relative_loop.py``)
  gives 9.89 s (3,786 intervals; 1.00 s) at h = 0, 9.92 s (4,007; 1.02 s) at h = 5 and 9.93 s
  (4,553; 1.04 s) at h = 10, so h = 10 µs, which matches the intervals and the time lost best,
  and b = 27/23 = 1.17 µs (~150 Cortex-M0+ cycles per CPython-counted bytecode).
  read() then costs 71 × 1.17 + 3 × 10 + 4 = 117 µs against the 108 measured (+8 %: the model
  errs slow). The viper sum of 16 pixels: 4 µs (~30 Thumb instructions a pixel and the call, at
  125 MHz; not measured), the link's viper loops likewise estimated from their instruction counts.
* ``scale`` multiplies every cost: the same check measured the work 1.5 × slower at a 60 KiB heap
  (0.45 ms a sample against 0.29 ms), so tests run the loop at 2 × too.
"""

import sys

AT_INDEX_US = 37        # Turntable.at_index(), measured
AT_INDEX_BYTECODES = 23  # its bytecodes in this trace (and 1 call into the fakes)
LINE_READ_US = 108       # TSL1401.read() with its frame ready, measured (the check)
US_PER_HW_CALL = 10.0    # fitted to the previous loop's revolution (above)
US_PER_BYTECODE = (AT_INDEX_US - US_PER_HW_CALL) / AT_INDEX_BYTECODES  # 1.17
GC_COLLECT_US = 3100
# firmware functions that are native (viper) on the board, by name: µs per call
NATIVE_US = {"_sum16_ref": 4.0, "crc_update": 15.0, "cobs_encode": 5.0, "copy": 2.0}


class ChipCost:
    """Charges the firmware's work under CPython to ``clock`` (a ``fakehw.FakeClock``).

    ``fw``: the file name prefixes of the code charged as the firmware's (its directory, and any
    test file that stands in for firmware code); ``fakes``: the file names of the fake modules
    (``machine``, ``rp2``, ``fakehw``), whose functions a firmware call into is a hardware call. ``start()`` / ``stop()`` turn the charging on and off; the counts (``bytecodes``,
    ``hw_calls``, ``native_calls``, ``charged_us``) accumulate while it is on.
    """

    def __init__(self, clock, fw, fakes, us_per_hw_call=None, scale=1.0):
        self.clock = clock
        h = US_PER_HW_CALL if us_per_hw_call is None else us_per_hw_call
        # the bytecode's cost follows from at_index()'s figure and the call's
        self.us_per_hw_call = h * scale
        self.us_per_bytecode = (AT_INDEX_US - h) / AT_INDEX_BYTECODES * scale
        self.scale = scale
        self.fw = tuple(str(p) for p in fw)
        self.fakes = frozenset(str(p) for p in fakes)
        self.bytecodes = 0
        self.hw_calls = 0
        self.native_calls = 0
        self.charged_us = 0.0
        self._debt = 0.0
        self._paying = False
        self.on = False

    # -- the trace -----------------------------------------------------------------------------
    def _local(self, frame, event, arg):
        if event == "opcode":
            self.bytecodes += 1
            self._debt += self.us_per_bytecode
        return self._local

    def _call(self, frame, event, arg):
        if event != "call":
            return None
        code = frame.f_code
        fn = code.co_filename
        if fn.startswith(self.fw):
            name = code.co_name
            if name in NATIVE_US and (name == "_sum16_ref" or fn.endswith("wire_ref.py")):
                self.native_calls += 1
                self._debt += NATIVE_US[name] * self.scale
                return None
            if name == "gc_collect":
                self.native_calls += 1
                self._debt += GC_COLLECT_US * self.scale
                return None
            frame.f_trace_opcodes = True
            return self._local
        if fn in self.fakes:
            back = frame.f_back
            if back is not None and back.f_code.co_filename.startswith(self.fw):
                self.hw_calls += 1
                self._debt += self.us_per_hw_call
                self._pay(back)
        return None

    def _pay(self, caller):
        """Advance the clock by the whole µs owed, unless the fakes are on the stack (a handler
        they run must not advance the clock they are advancing)."""
        if self._paying:
            return
        f = caller
        fakes = self.fakes
        while f is not None:
            if f.f_code.co_filename in fakes:
                return
            f = f.f_back
        us = int(self._debt)
        if us <= 0:
            return
        self._debt -= us
        self.charged_us += us
        self._paying = True
        try:
            self.clock.advance(us)
        finally:
            self._paying = False

    # -- on and off ----------------------------------------------------------------------------
    def start(self):
        self.on = True
        sys.settrace(self._call)
        f = sys._getframe(1)
        while f is not None:  # the frames already running (the caller's): traced from here on
            if f.f_code.co_filename.startswith(self.fw):
                f.f_trace = self._local
                f.f_trace_opcodes = True
            f = f.f_back

    def stop(self):
        self.on = False
        sys.settrace(None)
        f = sys._getframe(1)
        while f is not None:
            f.f_trace = None
            f = f.f_back

    def cost_us(self, fn, *args):
        """(result, chip µs, bytecodes, calls into the fakes) of one call ``fn(*args)``."""
        b0, h0, c0, d0 = self.bytecodes, self.hw_calls, self.charged_us, self._debt
        self.start()
        try:
            r = fn(*args)
        finally:
            self.stop()
        return (r, self.charged_us - c0 + self._debt - d0, self.bytecodes - b0,
                self.hw_calls - h0)

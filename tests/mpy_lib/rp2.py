"""Fake of the rp2 port's ``rp2`` module for tests (never flashed): a PIO assembler and a
cycle-counting StateMachine simulator.

``asm_pio`` encodes instructions as the RP2040 datasheet (§3.4) lays them out, with the same
program-tuple shape and global-swapping trick as the real module, so a driver's PIO program is
assembled unchanged. ``StateMachine`` executes the words: JMP, PULL, MOV, SET, OUT (the rest raise),
side-set and delays, one cycle per instruction plus its delay; a ``jmp(x_dec, <itself>)`` loop is
fast-forwarded exactly. Rising and falling edges of the side-set pin are logged with their cycle number, so a test
reads the step pulse train the program would produce. Time only passes for the simulated machine
when the caller waits on it (``put`` into a full FIFO, ``tx_fifo()``, ``drain()``).
"""

from array import array

import machine


class PIO:
    IN_LOW = 0
    IN_HIGH = 1
    OUT_LOW = 2
    OUT_HIGH = 3
    SHIFT_LEFT = 0
    SHIFT_RIGHT = 1
    JOIN_NONE = 0
    JOIN_TX = 1
    JOIN_RX = 2


class PIOASMError(Exception):
    pass


_EXECCTRL = 3
_SHIFTCTRL = 4
_SIDESET_INIT = 7


class _Emit:
    def __init__(self, out_init=None, set_init=None, sideset_init=None, in_shiftdir=0,
                 out_shiftdir=0, autopush=False, autopull=False, push_thresh=32, pull_thresh=32,
                 fifo_join=0):
        if autopush or autopull:
            raise PIOASMError("fake PIO: autopush/autopull not simulated")
        self.labels = {}
        shiftctrl = fifo_join << 30 | out_shiftdir << 19 | in_shiftdir << 18
        self.prog = [array("H"), -1, -1, 0, shiftctrl, out_init, set_init, sideset_init]
        if sideset_init is None:
            self.side_bits = 0
        elif isinstance(sideset_init, int):
            self.side_bits = 1
        else:
            self.side_bits = len(sideset_init)
        self.wrap_used = False

    def start(self, pass_):
        if pass_ == 1:
            if not self.wrap_used:
                self.wrap()
            self.opt = self.side_bits and self.n_side != self.n
            if self.opt:
                self.prog[_EXECCTRL] |= 1 << 30
            self.delay_max = 31 >> (self.side_bits + (1 if self.opt else 0))
        self.pass_ = pass_
        self.n = 0
        self.n_side = 0

    def __getitem__(self, d):
        if self.pass_:
            if d > self.delay_max:
                raise PIOASMError("delay too large")
            self.prog[0][-1] |= d << 8
        return self

    def side(self, v):
        self.n_side += 1
        if self.pass_:
            if not self.side_bits:
                raise PIOASMError("no sideset")
            if v >= 1 << self.side_bits:
                raise PIOASMError("sideset too large")
            total = self.side_bits + (1 if self.opt else 0)
            self.prog[0][-1] |= (0x10 if self.opt else 0) << 8 | v << (13 - total)
        return self

    def wrap_target(self):
        self.prog[_EXECCTRL] |= self.n << 7

    def wrap(self):
        self.prog[_EXECCTRL] |= (self.n - 1) << 12
        self.wrap_used = True

    def label(self, name):
        if self.pass_ == 0:
            if name in self.labels:
                raise PIOASMError("duplicate label " + name)
            self.labels[name] = self.n

    def word(self, w, label=None):
        self.n += 1
        if self.pass_:
            if label is not None:
                if label not in self.labels:
                    raise PIOASMError("unknown label " + label)
                w |= self.labels[label]
            self.prog[0].append(w)
        return self

    def nop(self):
        return self.word(0xA042)                              # mov y, y

    def jmp(self, cond, label=None):
        if label is None:
            cond, label = 0, cond
        return self.word(cond << 5, label)

    def out(self, dest, n):
        return self.word(0x6000 | dest << 5 | (n & 31))

    def pull(self, a=0, b=0):
        v = a | b
        if not v & 1:
            v |= 0x20
        return self.word(0x8080 | (v & 0x60))

    def mov(self, dest, src):
        return self.word(0xA000 | dest << 5 | src)

    def set(self, dest, data):
        return self.word(0xE000 | dest << 5 | data)

    def push(self, a=0, b=0):
        v = a | b
        if not v & 1:
            v |= 0x20
        return self.word(0x8000 | (v & 0x60))

    def _unsupported(self, *a):
        raise PIOASMError("fake PIO: instruction not simulated")


_CONSTS = {
    "pins": 0, "x": 1, "y": 2, "null": 3, "pindirs": 4, "pc": 5, "status": 5, "isr": 6, "osr": 7,
    "invert": lambda s: s | 0x08, "reverse": lambda s: s | 0x10,
    "not_x": 1, "x_dec": 2, "not_y": 3, "y_dec": 4, "x_not_y": 5, "pin": 6, "not_osre": 7,
    "noblock": 0x01, "block": 0x21, "iffull": 0x40, "ifempty": 0x40,
}


_ASM_NAMES = ("wrap_target", "wrap", "label", "word", "nop", "jmp", "out", "pull", "mov", "set",
              "push")


def asm_pio_encode(instr, sideset_count=0, sideset_opt=False):
    """One instruction (a string, as ``StateMachine.exec`` takes it) as its 16-bit word."""
    emit = _Emit(sideset_init=None if not sideset_count else (0,) * sideset_count)
    emit.wrap_used = True
    emit.start(0)
    emit.opt = sideset_opt
    emit.delay_max = 31 >> (sideset_count + (1 if sideset_opt else 0))
    emit.pass_ = 1
    env = dict(_CONSTS)
    for name in _ASM_NAMES:
        env[name] = getattr(emit, name)
    eval(instr, env)
    return emit.prog[0][0]


def asm_pio(**kw):
    emit = _Emit(**kw)

    def dec(f):
        gl = f.__globals__
        saved = gl.copy()
        gl.clear()
        gl.update(_CONSTS)
        for name in _ASM_NAMES:
            gl[name] = getattr(emit, name)
        for name in ("wait", "in_", "irq"):
            gl[name] = emit._unsupported
        try:
            emit.start(0)
            f()
            emit.start(1)
            f()
        finally:
            gl.clear()
            gl.update(saved)
        return emit.prog

    return dec


_MASK32 = 0xFFFFFFFF

# -- the simulated chip's clock -------------------------------------------------------------------
# ``attach_clock(clock)`` (a fakehw.FakeClock) makes simulated time one: every active state machine
# runs as the clock advances, and a driver's busy-wait on a machine or a DMA channel (polling
# ``tx_fifo()``, ``DMA.active()``, a ``put`` into a full FIFO) advances the clock 1 µs per poll,
# about what one poll costs on the chip (a DMA channel: 8 µs, see DMA_POLL_US). Without a clock,
# machines run only while waited on.
_SIM = [None]          # the attached clock
LOG_SIZE = 16384       # edges logged per state machine (a heap measurement sets it small)
_SMS = []              # every StateMachine constructed
_DMAS = []             # every DMA channel claimed
_RUNNING = [0]         # machines executing (a handler run from inside one must not run them)


def attach_clock(clock):
    _SIM[0] = clock
    clock.listener = _catch_up
    for sm in _SMS:
        sm.cycles = clock.elapsed_us * sm.cyc_per_us


def _catch_up(elapsed_us):
    for sm in _SMS:
        if sm.running:
            sm._run(0, elapsed_us * sm.cyc_per_us)


def _spin(us=1):
    """One busy-wait poll: ``us`` µs pass (False when no clock is attached)."""
    clock = _SIM[0]
    if clock is None:
        return False
    clock.advance(us)
    return True


# a DMA channel is polled every 8 µs of simulated time: a frame-long wait is ~260 polls, not 2100
DMA_POLL_US = 8


# -- registers the drivers touch (RP2040 datasheet §4.9.6 ADC, §3.7 PIO, §2.5.7 DMA) --------------
ADC_CS = 0x4004C000
ADC_FCS = 0x4004C008
ADC_FIFO = 0x4004C00C
DREQ_ADC = 36
_PIO_BASES = (0x50200000, 0x50300000)


def _rxf_address(sm_id):
    return _PIO_BASES[sm_id >> 2] + 0x20 + 4 * (sm_id & 3)


def _dreq_rx(sm_id):
    return (4, 12)[sm_id >> 2] + (sm_id & 3)


class _Adc:
    """The converter behind ADC CS / FCS / FIFO: a write of START_ONCE to CS converts the selected
    channel (machine.ADCS[26 + AINSEL]'s device) at once; the result goes to the FIFO when FCS.EN,
    and on to a DMA channel reading the FIFO with TREQ = DREQ_ADC."""

    def __init__(self):
        self.fifo = array("H", [0] * 4)
        self.level = 0
        self.overflows = 0
        self.conversions = 0

    def write_cs(self, v):
        machine.mem32.regs[ADC_CS] = v & ~4
        if not v & 4 or not v & 1:
            return
        adc = machine.ADCS.get(26 + ((v >> 12) & 7))
        raw = 0 if adc is None else (adc.raw if adc.device is None else adc.device.adc_raw(adc))
        self.conversions += 1
        fcs = machine.mem32.regs.get(ADC_FCS, 0)
        if not fcs & 1:
            return
        if fcs & 8:
            for ch in _DMAS:
                if ch._active and ch.read == ADC_FIFO and ch.treq == DREQ_ADC:
                    ch._transfer(raw)
                    return
        if self.level < 4:
            self.fifo[self.level] = raw
            self.level += 1
        else:
            self.overflows += 1


ADC = _Adc()


def _bus_write(addr, v):
    if addr == ADC_CS:
        ADC.write_cs(v)
    else:
        machine.mem32.regs[addr] = v


class DMA:
    """A DMA channel: ``config``/``active``/``pack_ctrl`` as the rp2 port has them (CTRL laid out as
    the datasheet's CH_CTRL_TRIG). Paced channels move one word per event: a push into the RX FIFO
    their ``read`` names, a conversion for DREQ_ADC; the write side is an address or a buffer."""

    _next = [0]

    def __init__(self):
        self.channel = DMA._next[0]
        DMA._next[0] += 1
        self.read = 0
        self.write = 0
        self.count = 0
        self.ctrl = 0
        self.treq = 0x3F
        self._active = False
        self._index = 0
        self.transfers = 0
        _DMAS.append(self)

    def pack_ctrl(self, default=None, *, enable=True, high_pri=False, size=2, inc_read=True,
                  inc_write=True, ring_size=0, ring_sel=False, chain_to=None, treq_sel=0x3F,
                  irq_quiet=True, bswap=False, sniff_en=False):
        chain = self.channel if chain_to is None else chain_to
        return (int(enable) | int(high_pri) << 1 | size << 2 | int(inc_read) << 4
                | int(inc_write) << 5 | ring_size << 6 | int(ring_sel) << 10 | chain << 11
                | treq_sel << 15 | int(irq_quiet) << 21 | int(bswap) << 22 | int(sniff_en) << 23)

    def config(self, read=None, write=None, count=None, ctrl=None, trigger=False):
        if read is not None:
            self.read = read
        if write is not None:
            self.write = write
            self._index = 0
        if count is not None:
            self.count = count
        if ctrl is not None:
            self.ctrl = ctrl
            self.treq = (ctrl >> 15) & 0x3F
        if trigger:
            if self.treq == 0x3F:
                raise ValueError("fake DMA: unpaced transfers not simulated")
            self._active = bool(self.ctrl & 1) and self.count > 0

    def active(self, v=None):
        if v is not None:
            self._active = bool(v) and self.count > 0
            return None
        if self._active and not _spin(DMA_POLL_US):
            for sm in _SMS:              # no clock: run the machines until they wait on a word
                if sm.running:
                    sm._run(0)
        return self._active

    def _transfer(self, v):
        w = self.write
        if isinstance(w, int):
            _bus_write(w, v)
        else:
            w[self._index] = v
            self._index += 1
        self.transfers += 1
        self.count -= 1
        if self.count <= 0:
            self._active = False

    def close(self):
        self._active = False


class StateMachine:
    def __init__(self, id, prog=None, freq=125000000, *, sideset_base=None, set_base=None,
                 out_base=None, in_base=None, jmp_pin=None, log_size=None):
        self.id = id
        self.freq = freq
        self.cyc_per_us = freq // 1000000
        self.prog = prog[0]
        ex = prog[_EXECCTRL]
        self.wrap_bottom = (ex >> 7) & 31
        self.wrap_top = (ex >> 12) & 31
        self.side_opt = (ex >> 30) & 1
        init = prog[_SIDESET_INIT]
        bits = 0 if init is None else (1 if isinstance(init, int) else len(init))
        self.side_bits = bits
        self.side_total = bits + self.side_opt
        self.delay_mask = 31 >> self.side_total
        self.side_shift = 5 - self.side_total
        self.out_right = (prog[_SHIFTCTRL] >> 19) & 1
        self.depth = 8 if (prog[_SHIFTCTRL] >> 30) & 1 else 4
        # side-set pins: the base Pin and the next GPIOs (machine.Pin objects, made if missing)
        self.side_pins = []
        if sideset_base is not None:
            for k in range(bits):
                gpio = sideset_base.id + k
                pin = machine.PINS.get(gpio)
                self.side_pins.append(pin if pin is not None else machine.Pin(gpio, machine.Pin.OUT))
        self.sideset_pin = sideset_base
        self.set_pin = set_base
        self.fifo = array("I", [0] * 8)
        self.head = 0
        self.count = 0
        self.rx = array("I", [0] * 4)
        self.rx_count = 0
        self.rx_address = _rxf_address(id)
        self.rx_dreq = _dreq_rx(id)
        # cycle of each rising / falling edge, per side-set bit; rises/falls are bit 0's
        # (bit 0 logs log_size edges, the others 4096: the TSL1401's CLK log holds 15 frames)
        if log_size is None:
            log_size = LOG_SIZE
        sizes = [log_size if b == 0 else min(log_size, 4096) for b in range(max(bits, 1))]
        self.bit_rises = [array("I", bytes(4 * n)) for n in sizes]
        self.bit_falls = [array("I", bytes(4 * n)) for n in sizes]
        self.n_bit_rises = array("I", [0] * max(bits, 1))
        self.n_bit_falls = array("I", [0] * max(bits, 1))
        self.rises = self.bit_rises[0]
        self.falls = self.bit_falls[0]
        self.pushes = array("I", bytes(4 * min(log_size, 4096)))   # cycle of each push
        self.n_pushes = 0
        self.puts = 0
        self._polled_at = -1  # the clock's time of the last tx_fifo() poll
        self.stalls = 0
        self.running = False
        self.cycles = 0
        _SMS.append(self)
        self.restart()

    @property
    def n_rises(self):
        return self.n_bit_rises[0]

    @property
    def n_falls(self):
        return self.n_bit_falls[0]

    def restart(self):
        self.pc = 0
        self.x = 0
        self.y = 0
        self.osr = 0
        self.isr = 0
        if _SIM[0] is None:
            self.cycles = 0
        self.side_level = 0
        self.stalled = False

    def active(self, v=None):
        if v is None:
            return self.running
        if v and not self.running and _SIM[0] is not None:
            self.cycles = _SIM[0].elapsed_us * self.cyc_per_us
        self.running = bool(v)

    def exec(self, instr):
        """Execute one instruction outside the program: a string (assembled, as the real method
        does, allocating: counted in ``text_execs``) or an encoded word (as it takes too)."""
        if isinstance(instr, int):
            w = instr
        else:
            self.text_execs = getattr(self, "text_execs", 0) + 1
            w = asm_pio_encode(instr, self.side_bits, bool(self.side_opt))
        saved = (self.prog, self.pc, self.wrap_top, self.wrap_bottom, self.cycles)
        self.prog = array("H", [w])
        self.pc = self.wrap_top = self.wrap_bottom = 0
        try:
            self._run(0, self.cycles + 1)
        finally:
            self.prog, self.pc, self.wrap_top, self.wrap_bottom, self.cycles = saved

    def tx_fifo(self):
        """Level of the TX FIFO. With a clock: the level now, as the chip reads it; polled again
        with no time passed since (a busy-wait in zero-time Python), the machine runs to the
        moment it takes the next word (the other machines catch up to that time), so the wait
        ends. Without one: it runs to its next pull. From a handler a machine runs (a pin IRQ on
        its side-set pin), the level as it stands: a machine cannot run inside its own step."""
        if self.count and self.running and not _RUNNING[0]:
            clock = _SIM[0]
            if clock is None:
                self._run(1)
            else:
                if self._polled_at == clock.elapsed_us:
                    self._to_next_pull()
                self._polled_at = clock.elapsed_us
        return self.count

    def _to_next_pull(self):
        clock = _SIM[0]
        self._run(1, -1, True)
        t = (self.cycles + self.cyc_per_us - 1) // self.cyc_per_us
        clock.advance(t - clock.elapsed_us)

    def rx_fifo(self):
        return self.rx_count

    def get(self, buf=None, shift=0):
        while not self.rx_count:
            if not self.running or not _spin():
                raise OSError("fake PIO: RX FIFO empty and the machine cannot fill it")
        v = self.rx[0]
        for k in range(self.rx_count - 1):
            self.rx[k] = self.rx[k + 1]
        self.rx_count -= 1
        return v >> shift

    def put(self, value, shift=0):
        if isinstance(value, int):
            self._put1(value >> shift)
        else:
            for v in value:
                self._put1(v >> shift)

    def _put1(self, v):
        while self.count >= self.depth:
            if not self.running:
                raise OSError("fake PIO: TX FIFO full and the machine cannot take a word")
            if _SIM[0] is not None:
                self._to_next_pull()
            elif not self._run(1):
                raise OSError("fake PIO: TX FIFO full and the machine cannot take a word")
        self.fifo[(self.head + self.count) & 7] = v & _MASK32
        self.count += 1
        self.puts += 1

    def drain(self):
        """Run until the FIFO is empty and the machine waits on it again (end of the pulse train)."""
        if _SIM[0] is not None:
            while self.count or not self.stalled:
                _spin()
            return
        while self.count and self._run(1):
            pass
        self._run(0)

    def _set_side(self, v):
        if v == self.side_level:
            return
        old = self.side_level
        self.side_level = v
        for b in range(self.side_bits):
            m = 1 << b
            if (v ^ old) & m:
                on = 1 if v & m else 0
                if on:
                    n = self.n_bit_rises[b]
                    if n < len(self.bit_rises[b]):
                        self.bit_rises[b][n] = self.cycles & _MASK32
                    self.n_bit_rises[b] = n + 1
                else:
                    n = self.n_bit_falls[b]
                    if n < len(self.bit_falls[b]):
                        self.bit_falls[b][n] = self.cycles & _MASK32
                    self.n_bit_falls[b] = n + 1
                if b < len(self.side_pins):
                    self.side_pins[b].value(on)

    def _push(self, block):
        v = self.isr
        self.isr = 0
        if self.n_pushes < len(self.pushes):
            self.pushes[self.n_pushes] = self.cycles & _MASK32
        self.n_pushes += 1
        for ch in _DMAS:
            if ch._active and ch.read == self.rx_address and ch.treq == self.rx_dreq:
                ch._transfer(v)
                return True
        if self.rx_count < 4:
            self.rx[self.rx_count] = v
            self.rx_count += 1
            return True
        if block:
            raise ValueError("fake PIO: blocking push on a full RX FIFO not simulated")
        return True                                        # noblock: the word is dropped

    def _run(self, pulls_wanted, limit=-1, after=False):
        _RUNNING[0] += 1
        try:
            return self._execute(pulls_wanted, limit, after)
        finally:
            _RUNNING[0] -= 1

    def _execute(self, pulls_wanted, limit=-1, after=False):
        """Execute until ``pulls_wanted`` words were pulled (0: until the next stall; ``after``:
        return right after that pull, else just before the next one), or, with a ``limit`` (a
        cycle count: the clock's time), until the machine reaches it — a stall then passes the
        time until the limit. → False if it stalled."""
        pulled = 0
        prog = self.prog
        while limit < 0 or self.cycles < limit:
            w = prog[self.pc]
            field = (w >> 8) & 31
            if self.side_total and (not self.side_opt or field & 0x10):
                self._set_side((field >> self.side_shift) & ((1 << (self.side_total - self.side_opt)) - 1))
            delay = field & self.delay_mask
            op = w >> 13
            nxt = self.pc + 1 if self.pc != self.wrap_top else self.wrap_bottom
            if op == 0:                                          # JMP
                cond = (w >> 5) & 7
                addr = w & 31
                if cond == 2 and addr == self.pc:                # jmp(x_dec, here): fast-forward
                    per = 1 + delay
                    need = self.x + 1
                    if limit >= 0:
                        avail = (limit - self.cycles + per - 1) // per
                        if avail < need:
                            self.x -= avail
                            self.cycles += avail * per
                            continue
                    self.cycles += need * per
                    self.x = _MASK32
                    self.pc = nxt
                    continue
                take = (cond == 0 or (cond == 1 and self.x == 0) or (cond == 3 and self.y == 0)
                        or (cond == 5 and self.x != self.y) or (cond == 7 and False))
                if cond == 2:
                    take = self.x != 0
                    self.x = (self.x - 1) & _MASK32
                elif cond == 4:
                    take = self.y != 0
                    self.y = (self.y - 1) & _MASK32
                elif cond == 6:
                    raise ValueError("fake PIO: jmp pin not simulated")
                self.pc = addr if take else nxt
            elif op == 4 and w & 0x80:                           # PULL
                if self.count == 0:
                    if w & 0x20:
                        if not self.stalled:
                            self.stalls += 1
                        self.stalled = True
                        if limit >= 0:
                            self.cycles = limit                  # stalled until now
                        return False
                    self.osr = self.x
                else:
                    if pulled >= pulls_wanted > 0:
                        return True                              # stop just before the next pull
                    self.osr = self.fifo[self.head]
                    self.head = (self.head + 1) & 7
                    self.count -= 1
                    pulled += 1
                    self.stalled = False
                    if after and pulled >= pulls_wanted:
                        self.pc = nxt
                        self.cycles += 1 + delay
                        return True
                self.pc = nxt
            elif op == 4:                                        # PUSH
                self._push(w & 0x20)
                self.pc = nxt
            elif op == 5:                                        # MOV
                dest = (w >> 5) & 7
                src = w & 7
                v = 0                                            # pins/null/status read 0
                if src == 1:
                    v = self.x
                elif src == 2:
                    v = self.y
                elif src == 6:
                    v = self.isr
                elif src == 7:
                    v = self.osr
                if w & 0x08:
                    v = ~v & _MASK32
                if dest == 1:
                    self.x = v
                elif dest == 2:
                    self.y = v
                elif dest == 6:
                    self.isr = v
                elif dest == 7:
                    self.osr = v
                elif dest == 5:
                    nxt = v & 31
                elif dest != 3:
                    raise ValueError("fake PIO: mov destination not simulated")
                self.pc = nxt
            elif op == 7:                                        # SET
                dest = (w >> 5) & 7
                data = w & 31
                if dest == 1:
                    self.x = data
                elif dest == 2:
                    self.y = data
                elif dest == 0 and self.set_pin is not None:
                    self.set_pin.value(data & 1)
                self.pc = nxt
            elif op == 3:                                        # OUT
                dest = (w >> 5) & 7
                n = w & 31 or 32
                mask = (1 << n) - 1 if n < 32 else _MASK32
                if self.out_right:
                    v = self.osr & mask
                    self.osr = self.osr >> n if n < 32 else 0
                else:
                    v = (self.osr >> (32 - n)) & mask
                    self.osr = (self.osr << n) & _MASK32 if n < 32 else 0
                if dest == 1:
                    self.x = v
                elif dest == 2:
                    self.y = v
                elif dest == 5:
                    nxt = v & 31
                elif dest != 3:
                    raise ValueError("fake PIO: out destination not simulated")
                self.pc = nxt
            else:
                raise ValueError("fake PIO: instruction %04x not simulated" % w)
            self.cycles += 1 + delay
        return True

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

    def _unsupported(self, *a):
        raise PIOASMError("fake PIO: instruction not simulated")


_CONSTS = {
    "pins": 0, "x": 1, "y": 2, "null": 3, "pindirs": 4, "pc": 5, "status": 5, "isr": 6, "osr": 7,
    "invert": lambda s: s | 0x08, "reverse": lambda s: s | 0x10,
    "not_x": 1, "x_dec": 2, "not_y": 3, "y_dec": 4, "x_not_y": 5, "pin": 6, "not_osre": 7,
    "noblock": 0x01, "block": 0x21, "iffull": 0x40, "ifempty": 0x40,
}


def asm_pio(**kw):
    emit = _Emit(**kw)

    def dec(f):
        gl = f.__globals__
        saved = gl.copy()
        gl.clear()
        gl.update(_CONSTS)
        for name in ("wrap_target", "wrap", "label", "word", "nop", "jmp", "out", "pull", "mov", "set"):
            gl[name] = getattr(emit, name)
        for name in ("wait", "in_", "push", "irq"):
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


class StateMachine:
    def __init__(self, id, prog=None, freq=125000000, *, sideset_base=None, set_base=None,
                 out_base=None, in_base=None, jmp_pin=None, log_size=30000):
        self.id = id
        self.freq = freq
        self.prog = prog[0]
        ex = prog[_EXECCTRL]
        self.wrap_bottom = (ex >> 7) & 31
        self.wrap_top = (ex >> 12) & 31
        self.side_opt = (ex >> 30) & 1
        init = prog[_SIDESET_INIT]
        bits = 0 if init is None else (1 if isinstance(init, int) else len(init))
        self.side_total = bits + self.side_opt
        self.delay_mask = 31 >> self.side_total
        self.side_shift = 5 - self.side_total
        self.out_right = (prog[_SHIFTCTRL] >> 19) & 1
        self.depth = 8 if (prog[_SHIFTCTRL] >> 30) & 1 else 4
        self.sideset_pin = sideset_base
        self.set_pin = set_base
        self.fifo = array("I", [0] * 8)
        self.head = 0
        self.count = 0
        self.rises = array("I", [0] * log_size)   # cycle number of each side-set rising edge
        self.n_rises = 0
        self.falls = array("I", [0] * log_size)   # ... and of each falling edge
        self.n_falls = 0
        self.puts = 0
        self.stalls = 0
        self.running = False
        self.restart()

    def restart(self):
        self.pc = 0
        self.x = 0
        self.y = 0
        self.osr = 0
        self.cycles = 0
        self.side_level = 0
        self.stalled = False

    def active(self, v=None):
        if v is None:
            return self.running
        self.running = bool(v)

    def tx_fifo(self):
        """Level of the TX FIFO; polling it lets the machine run until it takes a word or stalls."""
        if self.count and self.running:
            self._run(1)
        return self.count

    def rx_fifo(self):
        return 0

    def put(self, value, shift=0):
        if isinstance(value, int):
            self._put1(value >> shift)
        else:
            for v in value:
                self._put1(v >> shift)

    def _put1(self, v):
        while self.count >= self.depth:
            if not self.running or not self._run(1):
                raise OSError("fake PIO: TX FIFO full and the machine cannot take a word")
        self.fifo[(self.head + self.count) & 7] = v & _MASK32
        self.count += 1
        self.puts += 1

    def drain(self):
        """Run until the FIFO is empty and the machine waits on it again (end of the pulse train)."""
        while self.count and self._run(1):
            pass
        self._run(0)

    def _set_side(self, v):
        if v != self.side_level:
            self.side_level = v
            if v:
                if self.n_rises < len(self.rises):
                    self.rises[self.n_rises] = self.cycles & _MASK32
                self.n_rises += 1
            else:
                if self.n_falls < len(self.falls):
                    self.falls[self.n_falls] = self.cycles & _MASK32
                self.n_falls += 1
            if self.sideset_pin is not None:
                self.sideset_pin.value(v)

    def _run(self, pulls_wanted):
        """Execute until ``pulls_wanted`` words were pulled (0: until the next stall); False if stalled."""
        pulled = 0
        prog = self.prog
        while True:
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
                    self.cycles += (self.x + 1) * (1 + delay)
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
                        self.stalled = True
                        self.stalls += 1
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
                self.pc = nxt
            elif op == 5:                                        # MOV
                dest = (w >> 5) & 7
                src = w & 7
                v = 0                                            # pins/null/status/isr read 0
                if src == 1:
                    v = self.x
                elif src == 2:
                    v = self.y
                elif src == 7:
                    v = self.osr
                if w & 0x08:
                    v = ~v & _MASK32
                if dest == 1:
                    self.x = v
                elif dest == 2:
                    self.y = v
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

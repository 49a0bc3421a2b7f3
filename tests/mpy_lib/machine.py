"""Pin-level fake of MicroPython's ``machine`` module, for tests only (never flashed).

Put on ``MICROPYPATH`` before the built-in, it shadows ``machine`` so board drivers run unchanged
under the unix port. A pin or ADC channel can have a ``device`` attached (a chip model from
``fakehw``): the device sees every level the driver writes (``pin_changed``) and answers level
reads (``level``), ``time_pulse_us`` and ADC reads, so a test drives the driver through its pins, as the real part would.
Nothing here allocates per call, so drivers can be checked under ``micropython.heap_lock()``.
"""


PINS = {}   # every Pin constructed, by GPIO number: a test finds the wire board.json names
ADCS = {}   # every ADC, by its pin's GPIO number


class Pin:
    IN = 0
    OUT = 1
    OPEN_DRAIN = 2
    PULL_UP = 1
    PULL_DOWN = 2
    # rp2 port values
    IRQ_FALLING = 4
    IRQ_RISING = 8

    def __init__(self, id, mode=-1, pull=-1, value=None):
        self.id = id
        self.device = None
        self.writes = 0
        self._handler = None
        self._trigger = 0
        self.hard = False
        self._level = 0
        self.init(mode, pull, value)
        PINS[id] = self

    def init(self, mode=-1, pull=-1, value=None):
        if mode != -1:
            self.mode = mode
        if pull != -1:
            self.pull = pull
            if pull == Pin.PULL_UP:
                self._level = 1
        if value is not None:
            self._level = 1 if value else 0

    def value(self, v=None):
        if v is None:
            return self._level if self.device is None else self.device.level(self)
        v = 1 if v else 0
        self.writes += 1
        if v != self._level:
            self._level = v
            if self.device is not None:
                self.device.pin_changed(self, v)

    def __call__(self, v=None):
        return self.value(v)

    def on(self):
        self.value(1)

    def off(self):
        self.value(0)

    def irq(self, handler=None, trigger=12, hard=False):
        self._handler = handler
        self._trigger = trigger
        self.hard = hard
        return self

    def drive(self, v):
        """Test side: the outside world sets an input pin's level (edges fire the IRQ handler)."""
        v = 1 if v else 0
        old = self._level
        self._level = v
        if self._handler is not None and v != old:
            if (v and self._trigger & Pin.IRQ_RISING) or (not v and self._trigger & Pin.IRQ_FALLING):
                self._handler(self)


class ADC:
    """12-bit converter; ``read_u16`` scales as the rp2 port does: ``raw << 4 | raw >> 8``."""

    def __init__(self, pin):
        self.pin = pin
        gpio = pin.id if isinstance(pin, Pin) else pin
        old = ADCS.get(gpio)            # a second ADC on the same pin sees the same input
        self.device = None if old is None else old.device
        self.raw = 0 if old is None else old.raw
        self.reads = 0
        ADCS[gpio] = self

    def read_u16(self):
        self.reads += 1
        raw = self.raw if self.device is None else self.device.adc_raw(self)
        return (raw << 4) | (raw >> 8)


class _Mem32:
    """``machine.mem32``: register writes land in ``regs``; ADC CS is the fake converter's (rp2)."""

    def __init__(self):
        self.regs = {}

    def __getitem__(self, addr):
        return self.regs.get(addr, 0)

    def __setitem__(self, addr, v):
        import rp2

        if addr == rp2.ADC_CS:
            rp2.ADC.write_cs(v)
        else:
            self.regs[addr] = v


mem32 = _Mem32()


def time_pulse_us(pin, pulse_level, timeout_us=1000000):
    """Delegates to the pin's device; a pin with nothing attached never sees a pulse start (-2)."""
    if pin.device is None:
        return -2
    return pin.device.pulse_us(pin, pulse_level, timeout_us)


def freq():
    return 125000000


# the rest of the built-in unix module's surface, so other firmware under test keeps working
def idle():
    pass


def unique_id():
    return b"\xfa\xce\x00\x00\x00\x00\x00\x01"


def reset():
    raise SystemExit("machine.reset()")


def soft_reset():
    raise SystemExit("machine.soft_reset()")


class WDT:
    """Watchdog that never bites: counts feeds (RP2040 maximum timeout 8388 ms)."""

    def __init__(self, id=0, timeout=5000):
        if not 1 <= timeout <= 8388:
            raise ValueError("invalid WDT timeout: %d ms" % timeout)
        self.timeout = timeout
        self.feeds = 0

    def feed(self):
        self.feeds += 1

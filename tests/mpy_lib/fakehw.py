"""Chip models for the ``machine`` fake: a simulated clock, HC-SR04, MaxBotix LV-EZ (PW) and TSL1401.

Test-only (never flashed). Each model attaches itself to the fake pins/ADC it is given and behaves
at pin level as the datasheet says, so the board drivers are exercised through their pins. Models
count protocol violations instead of raising, so a test asserts on them. No per-call allocation.
"""

_TICKS_PERIOD = 1 << 30  # the rp2 port's ticks wrap here (2**62 on the unix port)
_TICKS_MASK = _TICKS_PERIOD - 1
_TICKS_HALF = _TICKS_PERIOD >> 1


_EVENTS = 8


class FakeClock:
    """Simulated time with the board's 30-bit tick wrap; starts just before a wrap on purpose.

    ``elapsed_us`` counts from construction, unwrapped. ``at(delay_us, fn, arg)`` schedules a chip
    model's pin change: it runs when the clock passes that time (events in time order, state
    machines of an attached rp2 fake caught up to each event first). No allocation per call.
    """

    def __init__(self, start_us=_TICKS_PERIOD - 5000):
        from array import array

        self.now_us = start_us & _TICKS_MASK
        self.elapsed_us = 0
        self.slept_us = 0
        self.listener = None          # rp2.attach_clock: state machines run as time passes
        self._ev_t = array("i", [0] * _EVENTS)
        self._ev_fn = [None] * _EVENTS
        self._ev_arg = array("i", [0] * _EVENTS)

    def ticks_us(self):
        return self.now_us

    def ticks_diff(self, a, b):
        return ((a - b + _TICKS_HALF) & _TICKS_MASK) - _TICKS_HALF

    def ticks_add(self, a, b):
        return (a + b) & _TICKS_MASK

    def sleep_us(self, n):
        if n > 0:
            self.slept_us += n
            self.advance(n)

    def at(self, delay_us, fn, arg=0):
        for k in range(_EVENTS):
            if self._ev_fn[k] is None:
                self._ev_t[k] = self.elapsed_us + delay_us
                self._ev_fn[k] = fn
                self._ev_arg[k] = arg
                return
        raise OSError("fakehw: too many pending events")

    def _to(self, t):
        self.now_us = (self.now_us + t - self.elapsed_us) & _TICKS_MASK
        self.elapsed_us = t
        if self.listener is not None:
            self.listener(t)

    def advance(self, n):
        if n <= 0:
            return
        target = self.elapsed_us + n
        while True:
            k_next = -1
            for k in range(_EVENTS):
                if self._ev_fn[k] is not None and self._ev_t[k] <= target and \
                        (k_next < 0 or self._ev_t[k] < self._ev_t[k_next]):
                    k_next = k
            if k_next < 0:
                break
            t = self._ev_t[k_next]
            if t > self.elapsed_us:
                self._to(t)
            fn = self._ev_fn[k_next]
            self._ev_fn[k_next] = None
            fn(self._ev_arg[k_next])
        self._to(target)


# Scripted echo values besides a width in µs
NO_TARGET = -1   # the sensor's own "nothing in range" pulse (HC-SR04 ~38 ms, LV-EZ 37.5 ms)
DEAD = -2        # the echo line never rises (unpowered, unplugged)
STUCK_HIGH = -3  # the echo line never falls


class HCSR04:
    """HC-SR04: a trigger high >= 10 µs starts a burst; echo rises ~460 µs later for the round trip.

    The echo pin changes on the clock (``FakeClock.at``), so an IRQ-driven driver sees its edges as
    time passes. A trigger while the echo is still high is ignored, as the module does."""

    ECHO_DELAY_US = 460
    NO_TARGET_US = 38000

    def __init__(self, trig, echo, clock):
        self.trig, self.echo, self.clock = trig, echo, clock
        trig.device = self
        echo.device = self
        self.echo_us = 5800          # scripted: width in µs or NO_TARGET / DEAD / STUCK_HIGH
        self.triggers = 0
        self.short_triggers = 0
        self.ignored = 0             # triggers while the echo was high
        self.last_trigger_us = 0
        self.min_spacing_us = 1 << 29
        self._rise = 0
        self._last_fire = None
        self._echo_high = self._on_echo_high   # bound once: the clock holds them
        self._echo_low = self._on_echo_low

    def pin_changed(self, pin, v):
        if pin is not self.trig:
            return
        now = self.clock.ticks_us()
        if v:
            self._rise = now
            return
        width = self.clock.ticks_diff(now, self._rise)
        self.last_trigger_us = width
        if width < 10:
            self.short_triggers += 1
            return
        if self.echo._level:
            self.ignored += 1
            return
        if self._last_fire is not None:
            spacing = self.clock.ticks_diff(now, self._last_fire)
            if spacing < self.min_spacing_us:
                self.min_spacing_us = spacing
        self._last_fire = now
        self.triggers += 1
        w = self.echo_us
        if w == DEAD:
            return
        self.clock.at(self.ECHO_DELAY_US, self._echo_high)
        if w == NO_TARGET:
            w = self.NO_TARGET_US
        if w != STUCK_HIGH:
            self.clock.at(self.ECHO_DELAY_US + w, self._echo_low)

    def _on_echo_high(self, arg):
        self.echo.drive(1)

    def _on_echo_low(self, arg):
        self.echo.drive(0)

    def level(self, pin):
        return pin._level


class MaxBotixPW:
    """LV-EZ PW output: 147 µs per inch, one reading per 49 ms cycle.

    With an ``rx`` pin the sensor ranges once per RX pulse >= 20 µs (the pulse starts ~310 µs after);
    without one it free-runs and PW may already be high, mid-pulse, when the driver looks.
    """

    CYCLE_US = 49000
    START_US = 310     # thirteen 42 kHz waves before PW goes high
    NO_TARGET_US = 37500

    def __init__(self, pw, clock, rx=None):
        self.pw, self.clock, self.rx = pw, clock, rx
        pw.device = self
        if rx is not None:
            rx.device = self
        self.pw_us = 147 * 100      # scripted: 100 inches
        self.armed = False
        self.commands = 0
        self._rise = 0
        self._t0 = clock.ticks_us()

    def pin_changed(self, pin, v):
        if pin is not self.rx:
            return
        now = self.clock.ticks_us()
        if v:
            self._rise = now
        elif self.clock.ticks_diff(now, self._rise) >= 20:
            self.commands += 1
            self.armed = True
            self._t0 = now

    def level(self, pin):
        if pin is not self.pw or self.rx is not None or self.pw_us == DEAD:
            return pin._level
        if self.pw_us == STUCK_HIGH:
            return 1
        phase = self.clock.ticks_diff(self.clock.ticks_us(), self._t0) % self.CYCLE_US
        return 1 if self.START_US <= phase < self.START_US + self._width() else 0

    def _width(self):
        return self.NO_TARGET_US if self.pw_us == NO_TARGET else self.pw_us

    def pulse_us(self, pin, level, timeout_us):
        clock = self.clock
        if self.pw_us == DEAD or (self.rx is not None and not self.armed):
            clock.advance(timeout_us)
            return -2
        if self.pw_us == STUCK_HIGH:
            clock.advance(timeout_us)
            return -1
        width = self._width()
        if self.rx is not None:
            self.armed = False
            clock.advance(self.START_US)
            if width > timeout_us:
                clock.advance(timeout_us)
                return -1
            clock.advance(width)
            return width
        phase = clock.ticks_diff(clock.ticks_us(), self._t0) % self.CYCLE_US
        if self.START_US <= phase < self.START_US + width:
            rest = self.START_US + width - phase   # already high: time_pulse_us times from now
            clock.advance(rest)
            return rest
        wait = (self.START_US - phase) % self.CYCLE_US
        if wait > timeout_us:
            clock.advance(timeout_us)
            return -2
        clock.advance(wait)
        if width > timeout_us:
            clock.advance(timeout_us)
            return -1
        clock.advance(width)
        return width


class TSL1401:
    """TSL1401 line sensor: SI high at a CLK rising edge starts a readout; pixel k is on AO after the
    (k+1)-th rising edge; the 129th clock ends it. The first frame after power-up is junk."""

    PIXELS = 128

    def __init__(self, si, clk, adc, junk=4095):
        self.si, self.clk, self.adc = si, clk, adc
        si.device = self
        clk.device = self
        adc.device = self
        from array import array
        self.pixels = array("H", [2000] * 128)
        self.junk = junk
        self.frames = 0              # readouts started (SI clocked in)
        self.violations = 0          # SI clocked in before 129 clocks since the last SI
        self.floating_reads = 0      # ADC read while no pixel is on AO
        self.reads_per_pixel = array("H", [0] * 128)
        self._index = -1
        self._clocks = 129

    def pin_changed(self, pin, v):
        if pin is not self.clk or not v:
            return
        if self.si.value():
            if self.frames and self._clocks < 129:
                self.violations += 1
            self.frames += 1
            self._clocks = 1
            self._index = 0
            return
        self._clocks += 1
        if self._index >= 0:
            self._index += 1
            if self._index >= self.PIXELS:
                self._index = -1

    def level(self, pin):
        return pin._level

    def adc_raw(self, adc):
        i = self._index
        if i < 0:
            self.floating_reads += 1
            return 0
        self.reads_per_pixel[i] += 1
        return self.junk if self.frames == 1 else self.pixels[i]


class IndexMagnet:
    """A magnet on the turntable over a hall sensor: counts step pulses (rising edges of the step
    pin) and holds the index pin low while the mark, ``width`` motor steps wide starting at motor
    position ``at``, is over the sensor. ``position`` is where the motor really is."""

    def __init__(self, step, index, steps_per_rev, width=20, at=0, lose_every=0):
        self.index = index
        self.steps_per_rev = steps_per_rev
        self.width = width
        self.at = at
        self.lose_every = lose_every   # every n-th pulse moves nothing (a stalling motor)
        self.pulses = 0
        self.position = 0
        step.device = self
        self._update()

    def level(self, pin):
        return pin._level

    def pin_changed(self, pin, v):
        if not v:
            return
        self.pulses += 1
        if self.lose_every and self.pulses % self.lose_every == 0:
            return
        self.position += 1
        self._update()

    def _update(self):
        p = (self.position - self.at) % self.steps_per_rev
        self.index.drive(0 if p < self.width else 1)


class Poll:
    """``select.poll`` with MicroPython's ``ipoll`` (CPython has only ``poll``): a probe running the
    link service under CPython sets ``select.poll = fakehw.Poll``. A call into it is a call into
    the port, as on the board."""

    def __init__(self):
        import select

        self._p = getattr(select, "_cpython_poll", select.poll)()

    def register(self, stream, mask):
        self._p.register(stream, mask)

    def ipoll(self, timeout_ms=-1):
        return self._p.poll(timeout_ms)

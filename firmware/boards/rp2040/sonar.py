"""Ultrasonic rangers: HC-SR04 (echo timed in the background by a pin IRQ) and MaxBotix LV-EZ (PW).

Both implement the wiring interface's ``sonar``: ``fire(max_mm)`` starts a ping, ``echo_mm()`` gives
its range in mm (0 = no echo within max_mm, negative = the sensor never answered: a fault);
``ping_mm(max_mm)`` is the two in one; ``cycle_us(max_mm)`` is the shortest time between pings.
Neither fires before its cycle is over: a late echo of the previous ping would read as a near target.

HC-SR04: ``fire`` raises the trigger for 12 µs and returns; a hard IRQ on both edges of the echo
pin stamps the rise and the fall with ``ticks_us``, so the echo is timed while the table turns and
``echo_mm`` (called when the next ping is due) only converts the width, at the speed of sound the
board's settings give (``set_sound_speed``: board.json's air temperature; 343 m/s at 20 °C). The stamps are taken in the
handler, so both carry the same interrupt latency and the width does not (its jitter, a few µs on
the rp2 port, is under 1 mm). The cycle is board.json's ``sonar.cycle_us`` (default 60 ms, the
datasheet's advice), never shorter than the round trip to max_mm plus the 1 ms before the echo
rises. A sensor that holds its echo high for "nothing in range" (about 38 ms on many modules) past
the next trigger ignores that trigger: ``fire`` sees the echo still high, sends nothing and that
ping reads as no echo (counted in ``busy``).

The MaxBotix LV-EZ (PW output) is in ``maxbotix.py``, imported only by a board that has one.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x


FAULT = const(-1)

MAX_MM = const(10_000)
# HC-SR04 (datasheet): trigger high >= 10 µs, echo high for the round trip (its "µs / 58 = cm" is
# 344.8 m/s: the driver converts at the board's own speed of sound instead), measurement cycle
# >= 60 ms; echo rises ~0.5 ms after the trigger (8-cycle 40 kHz burst).
SOUND_C10_20C = const(3430)  # 343.0 m/s = 3430 tenths of a mm per ms
_HC_TRIGGER_US = const(12)
HC_CYCLE_US = const(60_000)
_HC_RISE_US = const(1_000)
_POLL_US = const(20)
# where the HC-SR04's ping stands (set by fire, advanced by the echo IRQ)
IDLE = const(0)
_ARMED = const(1)      # triggered, echo not risen yet
_RISEN = const(2)      # echo high
_DONE = const(3)       # echo fell: _width is its length
_BUSY = const(4)       # the previous echo was still high: this ping was not sent


def check_max_mm(max_mm):
    if not 0 < max_mm <= MAX_MM:
        raise ValueError("invalid max range: %d mm" % max_mm)


def wait_cycle(clock, t_last, cycle_us):
    # t_last is always past: a negative difference is the tick counter's wrap (2^30 µs on the
    # rp2 port, 17.9 min) after a long idle, which is a cycle long past, not one still to come
    since = clock.ticks_diff(clock.ticks_us(), t_last)
    if 0 <= since < cycle_us:
        clock.sleep_us(cycle_us - since)


class HCSR04:
    def __init__(self, trigger, echo, clock=None, cycle_us=None):
        """``trigger``: output Pin; ``echo``: input Pin (5 V output: divide it down to 3.3 V);
        ``clock``: the ticks (None: ``time``); ``cycle_us``: the shortest time between pings (None:
        the datasheet's 60 ms). Run once per board: ``builder.unload`` drops it after the build, so that its code is
        freed (README.md, "Memory")."""
        if clock is None:
            import time as clock
        if cycle_us is None:
            cycle_us = HC_CYCLE_US
        if not 0 < cycle_us <= 1_000_000:
            raise ValueError("invalid sonar cycle: %d us" % cycle_us)
        self._trig = trigger
        self._echo = echo
        self._echo_value = echo.value
        self._clock = clock
        self._ticks_us = clock.ticks_us
        self._min_cycle_us = cycle_us
        self._fired = False
        self._t_fire = 0
        self._limit_us = 0       # wait for the echo's fall this long after the trigger
        self._max_mm = MAX_MM
        self._c10 = SOUND_C10_20C  # the speed of sound, 0.1 mm/ms (set_sound_speed)
        self._state = IDLE
        self._t_rise = 0
        self._width = 0
        self.faults = 0
        self.busy = 0            # pings skipped: the echo of the last one was still high
        self.irqs = 0
        trigger.value(0)
        self._handler = self._on_edge     # bound once: taking a bound method allocates
        echo.irq(handler=self._handler, trigger=echo.IRQ_RISING | echo.IRQ_FALLING, hard=True)

    def _on_edge(self, pin):
        # hard IRQ: no allocation; stamp the edge the ping is waiting for
        self.irqs += 1
        t = self._ticks_us()
        if self._state == _ARMED:
            if pin.value():
                self._t_rise = t
                self._state = _RISEN
        elif self._state == _RISEN:
            if not pin.value():
                self._width = self._clock.ticks_diff(t, self._t_rise)
                self._state = _DONE

    def set_sound_speed(self, mm_per_s):
        """Convert echoes at ``mm_per_s`` (the scan sequencer passes the board's setting)."""
        if not 300_000 <= mm_per_s <= 400_000:
            raise ValueError("invalid speed of sound: %d mm/s" % mm_per_s)
        self._c10 = mm_per_s // 100

    def tof_us(self, max_mm):
        """Round trip to max_mm in µs: 2·max_mm / c (max_mm·20000 ≤ 2e8 and c in 0.1 mm/ms:
        small ints)."""
        c10 = self._c10
        return (max_mm * 20000 + c10 // 2) // c10

    def cycle_us(self, max_mm):
        check_max_mm(max_mm)
        t = self.tof_us(max_mm) + _HC_RISE_US
        return t if t > self._min_cycle_us else self._min_cycle_us

    def fire(self, max_mm):
        """Trigger a ping (after the cycle since the last one) and return at once."""
        check_max_mm(max_mm)
        clock = self._clock
        if self._fired:
            wait_cycle(clock, self._t_fire, self.cycle_us(max_mm))
        self._t_fire = clock.ticks_us()
        self._fired = True
        self._limit_us = self.tof_us(max_mm) + _HC_RISE_US
        self._max_mm = max_mm
        if self._echo_value():
            self.busy += 1
            self._state = _BUSY
            return
        self._state = _ARMED
        self._trig.value(1)
        clock.sleep_us(_HC_TRIGGER_US)
        self._trig.value(0)

    def echo_mm(self):
        """The last ping's range; waits for its echo only if it is still due."""
        clock = self._clock
        while self._state == _ARMED or self._state == _RISEN:
            waited = clock.ticks_diff(clock.ticks_us(), self._t_fire)
            if self._state == _ARMED and waited > _HC_RISE_US + _HC_TRIGGER_US:
                self._state = IDLE          # echo never rose: the sensor did not answer
                self.faults += 1
                return FAULT
            if waited > self._limit_us + _HC_TRIGGER_US:
                self._state = IDLE          # still high at the limit: nothing within max_mm
                return 0
            clock.sleep_us(_POLL_US)
        if self._state != _DONE:             # skipped (busy) or never fired
            self._state = IDLE
            return 0
        self._state = IDLE
        # half the round trip at c: width·c10/20000 mm, rounded (width ≤ 59 ms at 10 m, so
        # width·c10 < 2.2e8: a small int)
        mm = (self._width * self._c10 + 10000) // 20000
        return mm if mm <= self._max_mm else 0

    def ping_mm(self, max_mm):
        self.fire(max_mm)
        return self.echo_mm()

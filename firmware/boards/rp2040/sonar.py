"""Ultrasonic rangers read with ``machine.time_pulse_us``: HC-SR04 and MaxBotix LV-EZ (PW output).

Both implement the wiring interface's ``sonar``: ``ping_mm(max_mm)`` → mm, 0 = no echo within
max_mm, negative = the sensor never answered (a fault); ``cycle_us(max_mm)`` → the shortest time
between pings. Neither fires before its cycle is over: a late echo of the previous ping would read
as a near target.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x

import time
from machine import time_pulse_us

FAULT = const(-1)

_MAX_MM = const(10_000)
# HC-SR04 (datasheet): trigger high >= 10 µs, echo high for the round trip, µs / 58 = cm,
# measurement cycle >= 60 ms; echo rises ~0.5 ms after the trigger (8-cycle 40 kHz burst).
_HC_TRIGGER_US = const(12)
_HC_CYCLE_US = const(60_000)
_HC_RISE_US = const(1_000)
# LV-EZ (datasheet): PW = 147 µs per inch, one reading per 49 ms, 37.5 ms pulse when nothing is in
# range, 254 in (37338 µs) is the longest real report; RX high >= 20 µs commands one reading.
_EZ_CYCLE_US = const(49_000)
_EZ_TIMEOUT_US = const(50_000)      # covers the wait for the next cycle and the longest pulse
_EZ_NO_TARGET_US = const(37_338)
_EZ_RX_US = const(25)


def _check(max_mm):
    if not 0 < max_mm <= _MAX_MM:
        raise ValueError("invalid max range: %d mm" % max_mm)


def _wait_cycle(clock, t_last, cycle_us):
    wait = cycle_us - clock.ticks_diff(clock.ticks_us(), t_last)
    if wait > 0:
        clock.sleep_us(wait)


class HCSR04:
    def __init__(self, trigger, echo, clock=time):
        """``trigger``: output Pin; ``echo``: input Pin (5 V output: divide it down to 3.3 V)."""
        self._trig = trigger
        self._echo = echo
        self._clock = clock
        self._fired = False
        self._t_fire = 0
        self.faults = 0
        trigger.value(0)

    @staticmethod
    def tof_us(max_mm):
        """Round trip to max_mm: 58 µs per cm, 5.8 µs per mm."""
        return max_mm * 58 // 10

    def cycle_us(self, max_mm):
        _check(max_mm)
        t = self.tof_us(max_mm) + _HC_RISE_US
        return t if t > _HC_CYCLE_US else _HC_CYCLE_US

    def ping_mm(self, max_mm):
        _check(max_mm)
        clock = self._clock
        if self._fired:
            _wait_cycle(clock, self._t_fire, _HC_CYCLE_US)
        self._trig.value(1)
        clock.sleep_us(_HC_TRIGGER_US)
        self._trig.value(0)
        self._t_fire = clock.ticks_us()
        self._fired = True
        width = time_pulse_us(self._echo, 1, self.tof_us(max_mm) + _HC_RISE_US)
        if width == -2:          # echo never rose: the sensor did not answer
            self.faults += 1
            return FAULT
        if width < 0:            # still high at the timeout: nothing within max_mm
            return 0
        mm = (width * 10 + 29) // 58
        return mm if mm <= max_mm else 0


class MaxBotixPW:
    def __init__(self, pw, rx=None, clock=time):
        """``pw``: input Pin on the PW output; ``rx``: output Pin on RX to range on command (else the
        sensor free-runs and the driver times the next whole pulse)."""
        self._pw = pw
        self._rx = rx
        self._clock = clock
        self._fired = False
        self._t_fire = 0
        self.faults = 0
        if rx is not None:
            rx.value(0)          # held low, the sensor waits for a command

    def cycle_us(self, max_mm):
        _check(max_mm)
        return _EZ_CYCLE_US      # every reading is a whole cycle, whatever the range

    def ping_mm(self, max_mm):
        _check(max_mm)
        clock = self._clock
        if self._rx is not None:
            if self._fired:
                _wait_cycle(clock, self._t_fire, _EZ_CYCLE_US)
            self._rx.value(1)
            clock.sleep_us(_EZ_RX_US)
            self._rx.value(0)
            self._t_fire = clock.ticks_us()
            self._fired = True
        elif self._pw.value():
            # a reading is under way: time_pulse_us would time only its rest; let it pass
            time_pulse_us(self._pw, 1, _EZ_TIMEOUT_US)
        width = time_pulse_us(self._pw, 1, _EZ_TIMEOUT_US)
        if width < 0:            # no pulse in a whole cycle, or PW stuck high
            self.faults += 1
            return FAULT
        if width >= _EZ_NO_TARGET_US:
            return 0
        mm = (width * 254 + 735) // 1470     # 147 µs per 25.4 mm
        return mm if mm <= max_mm else 0

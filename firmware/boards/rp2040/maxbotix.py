"""MaxBotix LV-EZ ultrasonic ranger, PW output, read with ``machine.time_pulse_us``.

The wiring interface's ``sonar`` (see sonar.py): ``fire`` times the pulse there (its PW cycle is
49 ms whatever the range, so it paces the scan at 360 × 49 ms either way), ``echo_mm`` returns it.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731

import time
from machine import time_pulse_us

from boards.rp2040.sonar import FAULT, check_max_mm, wait_cycle

# LV-EZ (datasheet): PW = 147 µs per inch, one reading per 49 ms, 37.5 ms pulse when nothing is in
# range, 254 in (37338 µs) is the longest real report; RX high >= 20 µs commands one reading.
_EZ_CYCLE_US = const(49_000)
_EZ_TIMEOUT_US = const(50_000)      # covers the wait for the next cycle and the longest pulse
_EZ_NO_TARGET_US = const(37_338)
_EZ_RX_US = const(25)


class MaxBotixPW:
    def __init__(self, pw, rx=None, clock=time):
        """``pw``: input Pin on the PW output; ``rx``: output Pin on RX to range on command (else the
        sensor free-runs and the driver times the next whole pulse)."""
        self._pw = pw
        self._rx = rx
        self._clock = clock
        self._fired = False
        self._t_fire = 0
        self._last_mm = 0
        self.faults = 0
        if rx is not None:
            rx.value(0)          # held low, the sensor waits for a command

    def cycle_us(self, max_mm):
        check_max_mm(max_mm)
        return _EZ_CYCLE_US      # every reading is a whole cycle, whatever the range

    def fire(self, max_mm):
        """Range now (the pulse is timed here: up to 49 ms); ``echo_mm()`` gives the result."""
        self._last_mm = self.ping_mm(max_mm)

    def echo_mm(self):
        return self._last_mm

    def ping_mm(self, max_mm):
        check_max_mm(max_mm)
        clock = self._clock
        if self._rx is not None:
            if self._fired:
                wait_cycle(clock, self._t_fire, _EZ_CYCLE_US)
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

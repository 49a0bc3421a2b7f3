"""The scanner's turntable: sample steps (0.1°) turned into motor steps, plus the index mark.

Motor steps per turntable revolution are steps/rev × microsteps × gear (gear = num/den teeth, any
ratio). Each sample step moves floor of the running total, carried in an integer accumulator
(Bresenham), so the rounding never accumulates: after k samples the motor has made exactly
floor(k · steps · microsteps · num / (samples_per_rev · den)) steps — one revolution is exact
whenever that product is a whole number, and never drifts by more than one step when it is not.
"""

_MAX_PRODUCT = 1 << 30


class Turntable:
    """Implements the board wiring interface's ``turntable`` (docs/ARCHITECTURE.md)."""

    def __init__(self, stepper, index, *, steps_per_rev, microsteps, gear_num=1, gear_den=1,
                 samples_per_rev=3600):
        if not 0 < steps_per_rev <= 100_000:
            raise ValueError("invalid steps per revolution: %d" % steps_per_rev)
        if microsteps not in (1, 2, 4, 8, 16, 32, 64, 128, 256):
            raise ValueError("invalid microstepping: %d" % microsteps)
        if not 0 < gear_num <= 10_000 or not 0 < gear_den <= 10_000:
            raise ValueError("invalid gear ratio: %d:%d" % (gear_num, gear_den))
        if not 0 < samples_per_rev <= 36_000:
            raise ValueError("invalid samples per revolution: %d" % samples_per_rev)
        num = steps_per_rev * microsteps * gear_num
        den = samples_per_rev * gear_den
        if num >= _MAX_PRODUCT or den >= _MAX_PRODUCT:
            raise ValueError("gear ratio %d:%d too large for 31-bit steps" % (gear_num, gear_den))
        self._stepper = stepper
        self._index = index
        self._num = num
        self._den = den
        self._acc = 0
        self.samples_per_rev = samples_per_rev
        self.motor_steps_per_rev = num // gear_den
        # time of one sample step at the cruise rate: (num/den) motor steps of cruise_period_us
        per_step_us = stepper.cruise_period_us
        if num // den * per_step_us >= _MAX_PRODUCT or den * per_step_us >= _MAX_PRODUCT:
            raise ValueError("sample step of %d motor steps too slow to time" % (num // den))
        self.step_period_us = (num // den) * per_step_us + (num % den) * per_step_us // den

    def advance(self):
        """Start one sample step (the motion runs on; ``step_period_us`` later it is done)."""
        acc = self._acc + self._num
        n = acc // self._den
        self._acc = acc - n * self._den
        self._stepper.step(n)

    def at_index(self):
        """True when the index mark is under the sensor or passed it since the last call."""
        return self._index.at_index()

    def stop(self):
        """Ramp the motor down to rest (call at the end of a scan; optional)."""
        self._stepper.stop()

"""The scanner's turntable: sample steps (0.1°) turned into motor steps, plus the index mark.

Motor steps per turntable revolution are steps/rev × microsteps × gear (gear = num/den teeth, any
ratio). Each sample step moves floor of the running total, carried in an integer accumulator
(Bresenham), so the rounding never accumulates: after k samples the motor has made exactly
floor(k · steps · microsteps · num / (samples_per_rev · den)) steps — one revolution is exact
whenever that product is a whole number, and never drifts by more than one step when it is not.
"""

MAX_PRODUCT = 1 << 30  # num and den stay below it: small ints on the board


class Turntable:
    """Implements the board wiring interface's ``turntable`` (docs/ARCHITECTURE.md)."""

    def __init__(self, *args, **kw):
        """``Turntable(stepper, index, *, steps_per_rev, microsteps, gear_num=1, gear_den=1,
        samples_per_rev=3600)``: the set-up is ``builder.setup_turntable``."""
        from boards.rp2040 import builder

        builder.setup_turntable(self, *args, **kw)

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

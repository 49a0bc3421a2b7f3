"""The scanner's turntable: sample steps (0.1°) turned into motor steps, plus the index mark.

Motor steps per turntable revolution are steps/rev × microsteps × gear (gear = num/den teeth, any
ratio). Each sample step moves floor of the running total, carried in an integer accumulator
(Bresenham), so the rounding never accumulates: after k samples the motor has made exactly
floor(k · steps · microsteps · num / (samples_per_rev · den)) steps — one revolution is exact
whenever that product is a whole number, and never drifts by more than one step when it is not.

The motion trails the steps commanded (the stepper's queue, up to its backlog): ``index_lag()``
says by how many sample steps at the last index edge, from the motor steps really taken there (the
index latches them), so that the scan sequencer compares where the mark truly passed, not when it
looked.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731

MAX_PRODUCT = 1 << 30  # num and den stay below it: small ints on the board
_MASK = const(0x3FFFFFFF)  # the stepper's position counts wrap here


class Turntable:
    """Implements the board wiring interface's ``turntable`` (docs/ARCHITECTURE.md)."""

    def __init__(self, stepper, index, *, steps_per_rev, microsteps, gear_num=1, gear_den=1,
                 samples_per_rev=3600):
        """steps/rev × microsteps × gear_num/gear_den motor steps a revolution. Run once per board: ``builder.unload`` drops it after the build, so that its code is
        freed (README.md, "Memory")."""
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
        big = MAX_PRODUCT
        if num + den >= big:  # turntable.advance adds num to an accumulator below den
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
        if num // den * per_step_us >= big or den * per_step_us >= big:
            raise ValueError("sample step of %d motor steps too slow to time" % (num // den))
        self.step_period_us = (num // den) * per_step_us + (num % den) * per_step_us // den

    @property
    def stepper(self):
        """The motor's driver (``Stepper``): its steps queued, gaps, ramp, enable."""
        return self._stepper

    def advance(self):
        """Start one sample step (the motion runs on; ``step_period_us`` later it is done)."""
        acc = self._acc + self._num
        n = acc // self._den
        self._acc = acc - n * self._den
        self._stepper.step(n)

    def at_index(self):
        """True when the index mark is under the sensor or passed it since the last call."""
        return self._index.at_index()

    def index_lag(self):
        """Sample steps commanded since the one that brought the table to the index mark's last
        edge (0: the edge came with the last step; the queue's backlog makes it 1..3 at cruise).

        The steps queued past the edge, L = position - edge_position; after k sample steps the
        motor has floor(k·num/den) steps and the accumulator holds k·num mod den, so the step of
        the edge was reached at sample ceil((k·num - acc - L·den)/num) = k - floor((acc + L·den)/num).
        """
        index = self._index
        if index.edge_position < 0:
            return 0
        behind = (self._stepper.position - index.edge_position) & _MASK
        return (self._acc + behind * self._den) // self._num

    def stop(self):
        """Ramp the motor down to rest (call at the end of a scan; optional)."""
        self._stepper.stop()

"""Hall-effect index sensor (A3144 / AH3144-class, open collector, active low with a pull-up).

The magnet passes the sensor once per revolution. The interrupt handler only latches that it
happened and the steps the motor had really taken at that moment (``edge_position``: the counter's
``taken()``, not the steps queued ahead of it), so a mark narrower than one sample step is still
seen and the turntable can say how far the steps commanded since have run ahead of the mark
(``Turntable.index_lag``).
"""


class HallIndex:
    def __init__(self, pin, counter=None, *, active_level=0):
        """``pin``: constructed input Pin; ``counter``: object whose ``taken()`` is the motor's
        step count (the Stepper), or None. Run once per board: ``builder.unload`` drops it after the build, so that its code is
        freed (README.md, "Memory")."""
        if active_level not in (0, 1):
            raise ValueError("invalid index active level: %r" % (active_level,))
        self._pin = pin
        self._counter = counter
        self._active = active_level
        self.seen = False
        self.edge_position = -1
        self.edges = 0
        self._handler = self._on_edge     # bound once: taking a bound method allocates
        pin.irq(handler=self._handler, hard=True,
                trigger=pin.IRQ_FALLING if active_level == 0 else pin.IRQ_RISING)

    def _on_edge(self, pin):
        # hard IRQ: no allocation, no floats; just record
        self.seen = True
        self.edges += 1
        if self._counter is not None:
            self.edge_position = self._counter.taken()

    def at_index(self):
        hit = self.seen or self._pin.value() == self._active
        self.seen = False
        return hit

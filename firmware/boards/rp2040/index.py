"""Hall-effect index sensor (A3144 / AH3144-class, open collector, active low with a pull-up).

The magnet passes the sensor once per revolution. The interrupt handler only latches that it
happened and the steps the motor had really taken at that moment (``edge_position``: the counter's
``taken()``, not the steps queued ahead of it), so a mark narrower than one sample step is still
seen and the turntable can say how far the steps commanded since have run ahead of the mark
(``Turntable.index_lag``).
"""


class HallIndex:
    def __init__(self, *args, **kw):
        """``HallIndex(pin, counter=None, *, active_level=0)``: the set-up is
        ``builder.setup_index``."""
        from boards.rp2040 import builder

        builder.setup_index(self, *args, **kw)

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

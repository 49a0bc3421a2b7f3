"""Cases of the RP2040 stepper's ramp table (firmware/boards/rp2040/ramp.py) under the unix port:
tests/test_rp2040_ramp.py."""

import cases
from boards.rp2040 import ramp


def periods(settings):
    """The ramp table for each [PIO clock Hz, cruise steps/s, steps/s²]."""
    return [list(ramp.ramp_periods(f, v, a)) for f, v, a in settings]


if __name__ == "__main__":
    cases.main(globals())

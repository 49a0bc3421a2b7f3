"""Wiring of the RP2040 scanner board, built once at boot from ``board.json`` (``builder.py``).

Exports what docs/ARCHITECTURE.md's board wiring interface names: ``BOARD_KIND``, ``FW_CONFIG``,
``turntable``, ``line``, ``sonar``, ``clock`` (the ``time`` module), ``pose`` (None: a real board
cannot be moved by command). The builder and the ramp generator are unloaded after the build, and
the drivers' constructors dropped (``builder.unload``): their code would otherwise stay in the heap
for the board's lifetime. They are imported after the drivers'
modules, so that their code lies below the drivers' objects, and the build collects its garbage
before each part it makes (``builder.build``), so that the objects do not spread above it. A bad
board.json raises ``builder.BoardConfigError`` (here: while importing) naming the key and the value.
"""

import time

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731

# the drivers' code first, then the build's own (the ramp generator, the builder): the code the
# board keeps lies below the code it unloads
# (by names the modules intern anyway; ``turntable`` and ``sonar`` are rebound to the devices)
from boards.rp2040 import index, sonar, stepper, tsl1401, turntable, ramp  # noqa: E402,F401
import gc  # noqa: E402

gc.collect()  # the loader's temporaries, free before the builder loads (and after it is unloaded)
from boards.rp2040 import builder as _builder  # noqa: E402

BOARD_KIND = const(1)
turntable, line, sonar, FW_CONFIG = _builder.build(_builder.load_config())  # noqa: F811
_builder.unload()
_builder = index = stepper = tsl1401 = ramp = None  # noqa: F811 (overwritten first: see builder.forget)
del _builder, index, stepper, tsl1401, ramp
gc.collect()
del gc
clock = time
pose = None

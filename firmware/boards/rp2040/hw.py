"""Wiring of the RP2040 scanner board, built once at boot from ``board.json`` (``builder.py``).

Exports what docs/ARCHITECTURE.md's board wiring interface names: ``BOARD_KIND``, ``FW_CONFIG``,
``turntable``, ``line``, ``sonar``, ``clock`` (the ``time`` module), ``pose`` (None: a real board
cannot be moved by command). The builder and the ramp generator are unloaded after the build: their
code would otherwise stay in the heap for the board's lifetime. A bad board.json raises
``builder.BoardConfigError`` (here: while importing) naming the key and the value.
"""

import time

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731

from boards.rp2040 import builder as _builder

BOARD_KIND = const(1)
turntable, line, sonar, FW_CONFIG = _builder.build(_builder.load_config())
_builder.unload()
del _builder
clock = time
pose = None

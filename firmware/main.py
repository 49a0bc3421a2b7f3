"""The board's program: wire up this board's hardware and serve the link until told to stop.

A board runs ``main.py`` at boot. The board kind follows from the port MicroPython runs on: the unix
port is the virtual board, rp2 the RP2040 board. ``boards/<kind>/hw.py`` is the only module that
constructs hardware; this module only imports it.

``run()`` returns when the host sends REPL (the port is then MicroPython's REPL, so ``mpremote``
works) or when the stream closes. From the REPL, ``import main; main.run()`` serves again.

Ctrl-C: the firmware is a byte stream's program from its first line. Host frames are binary, and
any of their bytes (a sequence number, a CRC) may be 0x03, which MicroPython's USB console takes
for Ctrl-C while the interrupt character is on: one such byte during the boot would stop the board
at the REPL. So the first thing this file does, run as the board's program, is ``micropython.kbd_intr(-1)``, and a Ctrl-C that
came before that line (while MicroPython compiled this file) and is still pending is taken there
and dropped. The way to the REPL is the link's REPL command (PROTOCOL.md): the service acknowledges
it and returns, this file ends, and MicroPython's REPL reads 0x03 as a character again (``mpremote``
works). A boot that raises (a bad board.json) also ends at the REPL, with its traceback.

Memory: ``run()`` first reserves the scan's large buffers (``reserve``: the 3600-sample intensity
profile and the 1° range profile, 7.9 KB, then the edge detector's work arrays, 4 KB) while the
heap is still empty, before importing the link and the board's drivers, whose many small objects
would otherwise leave no contiguous block that size; the scanner and its detector take them
instead of allocating their own.
"""

try:  # first of all, when this file is the board's program: a 0x03 is a byte, not Ctrl-C
    try:
        import micropython
    except ImportError:  # CPython: the host reads BOARD_BY_PLATFORM from this module
        micropython = None
    if __name__ == "__main__" and micropython is not None:
        micropython.kbd_intr(-1)
    for _ in (0, 1):  # a pending-exception check: a Ctrl-C that came before the line above is
        pass          # raised here (MicroPython checks at jumps), and dropped below
except KeyboardInterrupt:
    if __name__ != "__main__":
        raise  # imported from the REPL: Ctrl-C is the user's
    import micropython

    micropython.kbd_intr(-1)

import sys  # noqa: E402

# the scan's large buffers, reserved once per boot (reserve())
_RESERVED = None

# sys.platform of MicroPython on each board kind (the unix port says "linux"); the host's flashing
# reads it too, to name the kind of a board at the REPL
BOARD_BY_PLATFORM = {"linux": "virtual", "rp2": "rp2040"}


def wiring(kind=None):
    """This board's wiring module (boards/<kind>/hw.py; kind None: the one of this port), imported
    once."""
    if kind is None:
        kind = BOARD_BY_PLATFORM.get(sys.platform)
    if kind == "virtual":
        from boards.virtual import hw
    elif kind == "rp2040":
        from boards.rp2040 import hw
    else:
        raise OSError("no board wiring for platform %s" % sys.platform)
    return hw


def settings(hw):
    """The board's settings, resolved once: config's defaults with ``hw.FW_CONFIG`` applied. The
    config module is unloaded after (nothing else reads it: its code need not stay in the heap)."""
    import config

    cfg = config.resolve(getattr(hw, "FW_CONFIG", None))
    sys.modules.pop("config", None)
    return cfg


def detector_factory(cfg):
    """A maker of edge detectors sized for the scan's buffers (the viper path as ``cfg`` says); the
    detector it makes takes the work arrays reserved at boot when they fit (the scanner holds one
    detector at a time)."""
    import edges

    viper = cfg.EDGE_VIPER

    def make(n_samples, n_ranges, max_features):
        spare = _RESERVED[2] if _RESERVED is not None else None
        return edges.EdgeDetector(n_samples, n_ranges, max_features, viper, spare)

    return make


def reserve(n_samples=3600, n_ranges=360):
    """The scan's large buffers, allocated once (a board's first call), after a collection, before
    anything else but the edge detector is imported: the profiles — array('H') of n_samples
    intensities and of n_ranges ranges — and the edge detector's work arrays for the default
    feature capacity (edges.work_arrays)."""
    global _RESERVED
    if _RESERVED is None:
        import gc
        from array import array

        gc.collect()
        profiles = (array("H", bytes(2 * n_samples)), array("H", bytes(2 * n_ranges)))
        gc.collect()  # the zero bytes the arrays were made from
        import edges

        _RESERVED = profiles + (edges.work_arrays(),)
        gc.collect()
    return _RESERVED


def make_service(hw, stream_in=None, stream_out=None):
    """The link service for the board ``hw`` on the given streams (None: stdin / stdout)."""
    import gc

    # a collection before each step, so that what the last one left (the wiring's build, the
    # loader's temporaries, config's unloaded code) is free before the next allocates: garbage is
    # freed only by a collection, and without one every long-lived object made after it lies
    # above it. The service's modules are imported one at a time for that (wire, then the
    # scanner, then the service, each of which imports the ones before).
    gc.collect()
    import wire  # noqa: F401

    gc.collect()
    import scanner  # noqa: F401

    gc.collect()
    import service

    gc.collect()
    cfg = settings(hw)
    gc.collect()
    return service.Service(hw, stream_in, stream_out, cfg, detector_factory(cfg), _RESERVED)


def boot(kind=None):
    """The board brought up in its boot order: the scan's buffers reserved, the board wired, the
    link service made (``kind``: see ``wiring``; the bench boots the RP2040 wiring this way on the
    pin-level fakes). Returns the service."""
    reserve()
    return make_service(wiring(kind))


def run():
    """Serve the link; returns service.EXIT_REPL or service.EXIT_EOF."""
    return boot().run()


if __name__ == "__main__":
    run()

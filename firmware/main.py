"""The board's program: wire up this board's hardware and serve the link until told to stop.

A board runs ``main.py`` at boot. The board kind follows from the port MicroPython runs on: the unix
port is the virtual board, rp2 the RP2040 board. ``boards/<kind>/hw.py`` is the only module that
constructs hardware; this module only imports it.

``run()`` returns when the host sends REPL (the port is then MicroPython's REPL, so ``mpremote``
works) or when the stream closes. From the REPL, ``import main; main.run()`` serves again.
"""

import sys

_BOARD_BY_PLATFORM = {"linux": "virtual", "rp2": "rp2040"}


def wiring():
    """This board's wiring module (boards/<kind>/hw.py), imported once."""
    kind = _BOARD_BY_PLATFORM.get(sys.platform)
    if kind == "virtual":
        from boards.virtual import hw
    elif kind == "rp2040":
        from boards.rp2040 import hw
    else:
        raise OSError("no board wiring for platform %s" % sys.platform)
    return hw


def detector_factory():
    """A maker of edge detectors sized for the scan's buffers, or None when edges.py is absent."""
    try:
        import edges
    except ImportError:
        return None
    import config

    viper = config.get("EDGE_VIPER")

    def make(n_samples, n_ranges, max_features):
        return edges.EdgeDetector(n_samples, n_ranges, max_features, viper)

    return make


def run():
    """Serve the link; returns service.EXIT_REPL or service.EXIT_EOF."""
    hw = wiring()
    import config

    overrides = getattr(hw, "FW_CONFIG", None)
    if overrides:
        config.apply(overrides)
    import service

    return service.Service(hw, make_detector=detector_factory()).run()


if __name__ == "__main__":
    run()

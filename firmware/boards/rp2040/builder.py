"""Builds the RP2040 board from ``board.json``: the one module that constructs Pin, ADC,
StateMachine and DMA objects. ``hw.py`` runs ``build(load_config())`` once at boot and then unloads
this module (and ``ramp``): their code is needed only to build. A bad board.json raises
``BoardConfigError`` naming the key and the value.

Each driver's constructor is its own ``__init__`` (in its file); ``unload`` drops them with this
module once the board is built (``forget``), so that their code — argument checks, register and
DMA set-up — is freed: a board that imports its modules into RAM keeps only what runs.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x

import gc
import json
import time
from machine import ADC, Pin
import rp2

from boards.rp2040.index import HallIndex
from boards.rp2040.stepper import STEP_PULSES, Stepper
from boards.rp2040.tsl1401 import TSL1401
from boards.rp2040.turntable import Turntable


class BoardConfigError(ValueError):
    pass


def config_path():
    """board.json beside this module (flashed with it); frozen modules have no __file__."""
    try:
        return __file__.rsplit("/", 1)[0] + "/board.json"
    except NameError:
        return "/boards/rp2040/board.json"


def forget(space, name):
    """Remove ``name`` from ``space`` (a dict, or an object's attributes), so that what it held can
    be freed. MicroPython's dict keeps a removed entry's value in its slot (py/map.c) until the
    slot is reused: a plain ``del`` would keep the object, and the code it holds, reachable. So the
    entry is overwritten first."""
    if isinstance(space, dict):
        if name in space:
            space[name] = None
            del space[name]
    elif hasattr(space, name):
        setattr(space, name, None)
        delattr(space, name)


def unload():
    """Forget this module and the ramp generator (the board is built), and the drivers'
    constructors (a board builds its parts once): their code can be freed."""
    import sys
    import boards.rp2040 as pkg
    from boards.rp2040 import sonar

    for cls in (Stepper, HallIndex, Turntable, TSL1401, sonar.HCSR04):
        forget(cls, "__init__")
    for name in ("builder", "ramp"):
        forget(sys.modules, "boards.rp2040." + name)
        forget(pkg, name)


def load_config(path=None):
    try:
        with open(path or config_path()) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise BoardConfigError("board.json unreadable: %s" % e)


def _get(cfg, section, key, lo=None, hi=None, default=None):
    try:
        v = cfg[section][key]
    except (KeyError, TypeError):
        if default is not None:
            return default
        raise BoardConfigError("board.json: %s.%s is missing" % (section, key))
    if lo is not None and (not isinstance(v, int) or not lo <= v <= hi):
        raise BoardConfigError("board.json: %s.%s = %r is not an integer in %d..%d"
                               % (section, key, v, lo, hi))
    return v


def _has(cfg, section, key):
    s = cfg.get(section)
    return isinstance(s, dict) and key in s


def _pin(cfg, name, mode, pull=None):
    gpio = _get(cfg, "pins", name, 0, 29)
    return Pin(gpio, mode) if pull is None else Pin(gpio, mode, pull)


def build(cfg, clock=time):
    """(turntable, line, sonar, fw_config) constructed from a parsed board.json."""
    if not isinstance(cfg, dict):
        raise BoardConfigError("board.json: not an object")
    gear = _get(cfg, "turntable", "gear")
    if not (isinstance(gear, list) and len(gear) == 2 and isinstance(gear[0], int)
            and isinstance(gear[1], int)):
        raise BoardConfigError("board.json: turntable.gear = %r is not [driven, driving] teeth" % (gear,))
    if _get(cfg, "line", "pio_sm", 0, 7, default=4) == _get(cfg, "turntable", "pio_sm", 0, 7):
        raise BoardConfigError("board.json: line.pio_sm and turntable.pio_sm are the same machine")
    # Each part is made by its set-up on an object made without __init__ (no argument tuple and
    # keyword dict passed on), after a collection: the garbage of the last part (the set-up's
    # temporaries) is freed first, so that this part's long-lived objects go into it rather than
    # above it. Garbage is freed only by a collection: without one, every long-lived object made
    # after a temporary lies above it, and the board's objects spread over the whole build.
    try:
        sm = rp2.StateMachine(_get(cfg, "turntable", "pio_sm", 0, 7), STEP_PULSES,
                              freq=_get(cfg, "turntable", "pio_freq_hz", 10_000, 10_000_000),
                              sideset_base=_pin(cfg, "step", Pin.OUT))
        gc.collect()
        stepper = Stepper(sm, _pin(cfg, "dir", Pin.OUT),
                      freq_hz=_get(cfg, "turntable", "pio_freq_hz", 10_000, 10_000_000),
                      rate_hz=_get(cfg, "turntable", "step_rate_hz", 1, 100_000),
                      accel=_get(cfg, "turntable", "accel_steps_per_s2", 1, 1_000_000),
                      forward_level=_get(cfg, "turntable", "forward_level", 0, 1, default=1),
                      enable_pin=_pin(cfg, "enable", Pin.OUT) if _has(cfg, "pins", "enable") else None,
                      clock=clock)
        gc.collect()
        index = HallIndex(_pin(cfg, "index", Pin.IN, Pin.PULL_UP), stepper,
                    active_level=_get(cfg, "index", "active_level", 0, 1))
        gc.collect()
        table = Turntable(stepper, index,
                        steps_per_rev=_get(cfg, "turntable", "steps_per_rev", 1, 100_000),
                        microsteps=_get(cfg, "turntable", "microsteps", 1, 256),
                        gear_num=gear[0], gear_den=gear[1],
                        samples_per_rev=_get(cfg, "turntable", "samples_per_rev", 1, 36_000))
        gc.collect()
        kind = _get(cfg, "sonar", "kind")
        if kind == "hcsr04":
            from boards.rp2040.sonar import HCSR04

            sonar = HCSR04(_pin(cfg, "sonar_trigger", Pin.OUT),
                         _pin(cfg, "sonar_echo", Pin.IN), clock=clock,
                         cycle_us=_get(cfg, "sonar", "cycle_us", 1, 1_000_000, default=60_000))
        elif kind == "maxbotix_pw":
            from boards.rp2040.maxbotix import MaxBotixPW

            rx = _pin(cfg, "sonar_rx", Pin.OUT) if _has(cfg, "pins", "sonar_rx") else None
            sonar = MaxBotixPW(_pin(cfg, "sonar_pw", Pin.IN), rx, clock=clock)
        else:
            raise BoardConfigError("board.json: sonar.kind = %r is not hcsr04 or maxbotix_pw" % (kind,))
        gc.collect()
        si = _get(cfg, "pins", "line_si", 0, 28)
        if _get(cfg, "pins", "line_clk", 0, 29) != si + 1:
            raise BoardConfigError("board.json: pins.line_clk = %r must be pins.line_si + 1 (the "
                                   "state machine drives SI and CLK as one side-set pair)"
                                   % (cfg["pins"]["line_clk"],))
        ao = _get(cfg, "pins", "line_ao", 26, 29)
        ADC(Pin(ao))             # the port sets the pin up as an analogue input
        line = TSL1401(_get(cfg, "line", "pio_sm", 0, 7, default=4), Pin(si, Pin.OUT), ao,
                      pixels_averaged=_get(cfg, "line", "pixels_averaged", 1, 126),
                      exposure_us=_get(cfg, "line", "exposure_us", 53, 1_000_000), clock=clock)
    except ValueError as e:
        if isinstance(e, BoardConfigError):
            raise
        raise BoardConfigError("board.json: %s" % e)
    fw_config = {
        "SONAR_MAX_MM": _get(cfg, "sonar", "max_mm", 1, 10_000),
        "SONAR_STEP_DDEG": _get(cfg, "sonar", "step_ddeg", 1, 3600),
        "AIR_TEMP_C": _get(cfg, "sonar", "air_temp_c", -40, 60, default=20),
    }
    return table, line, sonar, fw_config


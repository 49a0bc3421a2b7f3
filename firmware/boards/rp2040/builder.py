"""Builds the RP2040 board from ``board.json``: the one module that constructs Pin, ADC,
StateMachine and DMA objects. ``hw.py`` runs ``build(load_config())`` once at boot and then unloads
this module (and ``ramp``): their code is needed only to build. A bad board.json raises
``BoardConfigError`` naming the key and the value.

The drivers' constructors are here too (``setup_*``: each driver's ``__init__`` calls its own;
``build`` calls them directly), so that their code — argument checks, register and DMA set-up,
tables — is freed with this module once the board is built: a board that imports its modules into
RAM keeps only what runs.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x

import gc
import json
import time
from array import array
from machine import ADC, Pin, mem32
import rp2

from boards.rp2040 import index, stepper, tsl1401, turntable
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


def unload():
    """Forget this module and the ramp generator (the board is built): their code can be freed."""
    import sys
    import boards.rp2040 as pkg

    for name in ("builder", "ramp"):
        sys.modules.pop("boards.rp2040." + name, None)
        try:
            delattr(pkg, name)
        except AttributeError:
            pass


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
        stepper = object.__new__(Stepper)
        setup_stepper(stepper, sm, _pin(cfg, "dir", Pin.OUT),
                      freq_hz=_get(cfg, "turntable", "pio_freq_hz", 10_000, 10_000_000),
                      rate_hz=_get(cfg, "turntable", "step_rate_hz", 1, 100_000),
                      accel=_get(cfg, "turntable", "accel_steps_per_s2", 1, 1_000_000),
                      forward_level=_get(cfg, "turntable", "forward_level", 0, 1, default=1),
                      enable_pin=_pin(cfg, "enable", Pin.OUT) if _has(cfg, "pins", "enable") else None,
                      clock=clock)
        gc.collect()
        index = object.__new__(HallIndex)
        setup_index(index, _pin(cfg, "index", Pin.IN, Pin.PULL_UP), stepper,
                    active_level=_get(cfg, "index", "active_level", 0, 1))
        gc.collect()
        table = object.__new__(Turntable)
        setup_turntable(table, stepper, index,
                        steps_per_rev=_get(cfg, "turntable", "steps_per_rev", 1, 100_000),
                        microsteps=_get(cfg, "turntable", "microsteps", 1, 256),
                        gear_num=gear[0], gear_den=gear[1],
                        samples_per_rev=_get(cfg, "turntable", "samples_per_rev", 1, 36_000))
        gc.collect()
        kind = _get(cfg, "sonar", "kind")
        if kind == "hcsr04":
            from boards.rp2040.sonar import HCSR04

            sonar = object.__new__(HCSR04)
            setup_hcsr04(sonar, _pin(cfg, "sonar_trigger", Pin.OUT),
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
        line = object.__new__(TSL1401)
        setup_tsl1401(line, _get(cfg, "line", "pio_sm", 0, 7, default=4), Pin(si, Pin.OUT), ao,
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


# --- the drivers' constructors ------------------------------------------------------------------

def setup_stepper(self, sm, dir_pin, *, freq_hz, rate_hz, accel, forward_level=1, enable_pin=None,
                  clock=time):
    """``Stepper(...)``: ``sm`` runs STEP_PULSES with the step pin as side-set base."""
    from boards.rp2040 import ramp  # only while building: the board unloads it after

    self._ramp = ramp.ramp_periods(freq_hz, rate_hz, accel)   # checks the three values
    self._n_ramp = len(self._ramp)
    self.cruise_cycles = self._ramp[self._n_ramp - 1]
    self._khz = freq_hz // 1000
    self.freq_hz = freq_hz
    self._sm = sm
    self._enable = enable_pin
    self._clock = clock
    # cruise moves of k steps are one put of k ready words (k < CRUISE_MAX): views of one array
    # (no array and no list per k: their temporaries would leave holes among the board's objects)
    cw = (self.cruise_cycles - stepper.LOOP_OVERHEAD) >> 1
    words = array("I", bytes(4 * (stepper.CRUISE_MAX - 1)))
    for k in range(stepper.CRUISE_MAX - 1):
        words[k] = cw
    words = memoryview(words)
    self._cruise_words = tuple([words[:k] for k in range(stepper.CRUISE_MAX)])
    self._cruise_us = tuple(k * self.cruise_cycles // self._khz * 1000
                            + k * self.cruise_cycles % self._khz * 1000 // self._khz
                            for k in range(stepper.CRUISE_MAX))
    self._level = 0          # ramp index of the next step: 0 = from rest
    self._last_cycles = 0    # period of the last step queued
    self._t_end = clock.ticks_us()  # when the queued steps will be done (if nothing waits)
    self._t_put = self._t_end  # when the last words were queued
    self.position = 0        # steps queued, forward, masked to 30 bits
    self.gaps = 0            # moves that found the motor had run dry (it slowed or stopped)
    dir_pin.value(1 if forward_level else 0)
    if enable_pin is not None:
        enable_pin.value(0)  # A4988/TMC2209 EN is active low: hold torque from the start
    sm.active(1)


def setup_turntable(self, stepper, index, *, steps_per_rev, microsteps, gear_num=1, gear_den=1,
                    samples_per_rev=3600):
    """``Turntable(...)``: steps/rev × microsteps × gear_num/gear_den motor steps a revolution."""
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
    big = turntable.MAX_PRODUCT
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


def setup_index(self, pin, counter=None, *, active_level=0):
    """``HallIndex(...)``: ``pin``: constructed input Pin; ``counter``: object whose ``taken()``
    is the motor's step count (the Stepper), or None."""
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


def setup_hcsr04(self, trigger, echo, clock=time, cycle_us=None):
    """``HCSR04(...)``: ``trigger``: output Pin; ``echo``: input Pin (5 V output: divide it down to
    3.3 V); ``cycle_us``: the shortest time between pings (None: the datasheet's 60 ms)."""
    from boards.rp2040 import sonar

    if cycle_us is None:
        cycle_us = sonar.HC_CYCLE_US
    if not 0 < cycle_us <= 1_000_000:
        raise ValueError("invalid sonar cycle: %d us" % cycle_us)
    self._trig = trigger
    self._echo = echo
    self._echo_value = echo.value
    self._clock = clock
    self._ticks_us = clock.ticks_us
    self._min_cycle_us = cycle_us
    self._fired = False
    self._t_fire = 0
    self._limit_us = 0       # wait for the echo's fall this long after the trigger
    self._max_mm = sonar.MAX_MM
    self._c10 = sonar.SOUND_C10_20C  # the speed of sound, 0.1 mm/ms (set_sound_speed)
    self._state = sonar.IDLE
    self._t_rise = 0
    self._width = 0
    self.faults = 0
    self.busy = 0            # pings skipped: the echo of the last one was still high
    self.irqs = 0
    trigger.value(0)
    self._handler = self._on_edge     # bound once: taking a bound method allocates
    echo.irq(handler=self._handler, trigger=echo.IRQ_RISING | echo.IRQ_FALLING, hard=True)


# TSL1401 set-up: RP2040 datasheet §4.9.6 (ADC registers) and §2.5.3.1 (DREQ numbers), §3.7 (PIO
# registers)
ADC_CS = const(0x4004C000)
ADC_FCS = const(0x4004C008)
ADC_FIFO = const(0x4004C00C)
_CS_EN = const(1)
_CS_START_ONCE = const(1 << 2)
_FCS_EN = const(1)
_FCS_DREQ_EN = const(1 << 3)
_FCS_THRESH_1 = const(1 << 24)
DREQ_ADC = const(36)
_PIO_BASES = (0x50200000, 0x50300000)
_RXF0 = const(0x20)
_DREQ_PIO_RX0 = (4, 12)
_DMA_SIZE_16 = const(1)
_DMA_SIZE_32 = const(2)
_FOREVER = const(0x3FFFFFFF)  # transfers: the trigger channel runs for the board's lifetime
# cycles from the flush's SI edge to the readout's SI edge besides the exposure loop (see FRAME)
_FLUSH_CYCLES = const(262)


def setup_tsl1401(self, sm_id, si, adc_gpio, *, pixels_averaged=16, exposure_us=2000, clock=time):
    """``TSL1401(...)``: ``sm_id``: a free state machine (0..7); ``si``: the SI Pin, with CLK on the
    next GPIO (one side-set pair, which the state machine drives); ``adc_gpio``: AO's GPIO (26..29)."""
    cpu = tsl1401.CYCLES_PER_US
    if not 1 <= pixels_averaged <= tsl1401.PIXELS - 2:
        raise ValueError("invalid pixels averaged: %d" % pixels_averaged)
    if not _FLUSH_CYCLES // cpu + 1 <= exposure_us <= 1_000_000:
        raise ValueError("invalid exposure: %d us" % exposure_us)
    if not 26 <= adc_gpio <= 29:
        raise ValueError("invalid AO pin: GPIO %d is not an ADC input" % adc_gpio)
    if not 0 <= sm_id <= 7:
        raise ValueError("invalid state machine: %d" % sm_id)
    n = pixels_averaged
    self._n = n
    self.adc_gpio = adc_gpio
    self.exposure_us = exposure_us
    self.first_pixel = lo = (tsl1401.PIXELS - n) // 2
    self.frames = 0
    self.waits = 0                 # reads that found their frame unfinished and waited
    self.timeouts = 0              # frames that never completed (the DMA or the PIO is stuck)
    self._clock = clock
    self._buf = array("H", bytes(2 * n))
    self._words = array("I", (127, cpu * exposure_us - _FLUSH_CYCLES, lo - 1, n - 1, 127 - lo - n))
    self._pending = False
    # the ADC: FIFO on, DREQ at one sample; the start word selects the AO channel
    self._start_word = _CS_EN | _CS_START_ONCE | (adc_gpio - 26) << 12
    mem32[ADC_CS] = _CS_EN | (adc_gpio - 26) << 12
    mem32[ADC_FCS] = _FCS_EN | _FCS_DREQ_EN | _FCS_THRESH_1
    pio = sm_id >> 2
    sm = rp2.StateMachine(sm_id, tsl1401.FRAME, freq=tsl1401.PIO_FREQ_HZ, sideset_base=si)
    self._sm = sm
    # y := the start word, by two instructions run outside the program; encoded once here (the
    # port assembles a string at every exec, allocating), for this and for _restart, which also
    # drops what a stuck frame left in the TX FIFO with pull(noblock)
    self._load_y = (rp2.asm_pio_encode("pull()", 2), rp2.asm_pio_encode("mov(y, osr)", 2),
                    rp2.asm_pio_encode("pull(noblock)", 2))
    sm.put(self._start_word)
    sm.exec(self._load_y[0])
    sm.exec(self._load_y[1])
    gc.collect()  # the assembler's garbage, before the DMA channels (see build)
    trig = rp2.DMA()
    trig.config(read=_PIO_BASES[pio] + _RXF0 + 4 * (sm_id & 3), write=ADC_CS, count=_FOREVER,
                ctrl=trig.pack_ctrl(size=_DMA_SIZE_32, inc_read=False, inc_write=False,
                                    treq_sel=_DREQ_PIO_RX0[pio] + (sm_id & 3)),
                trigger=True)
    out = rp2.DMA()
    self._out_ctrl = out.pack_ctrl(size=_DMA_SIZE_16, inc_read=False, inc_write=True,
                                   treq_sel=DREQ_ADC)
    out.config(read=ADC_FIFO, write=self._buf, count=n, ctrl=self._out_ctrl)
    self._trig = trig
    self._out = out
    self._sm_active = sm.active
    sm.active(1)

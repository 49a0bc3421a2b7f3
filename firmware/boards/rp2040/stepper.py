"""Step/dir stepper driver (A4988, DRV8825, TMC2209 in step/dir mode) stepped by a PIO state machine.

Python never times a step: each word put into the state machine's TX FIFO becomes one step pulse of
exactly that length, so GC pauses and USB writes cannot jitter the motion (rp2 has only soft timers).
The words come from a ramp table computed once (``ramp.py``): a move starts from rest up the ramp,
cruises, and ``stop()`` runs the ramp down again. If the caller falls behind and the machine runs dry,
the motor has slowed or stopped; the next move resumes from the ramp level matching the real speed.
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x

import rp2

_POSITION_MASK = const(0x3FFFFFFF)   # a small int on the board: no big-int allocation, ever
LOOP_OVERHEAD = const(5)             # cycles per pulse besides the two delay loops (see below)


# One step per FIFO word n: high for n+2 cycles (mov, n+1 jmps), low for n+3 (mov, n+1 jmps, pull),
# so a period of p cycles is the word (p - 5) >> 1. Waiting on an empty FIFO holds the pin low.
@rp2.asm_pio(sideset_init=rp2.PIO.OUT_LOW, fifo_join=rp2.PIO.JOIN_TX)
def STEP_PULSES():
    pull(block).side(0)
    mov(x, osr).side(1)
    label("high")
    jmp(x_dec, "high").side(1)
    mov(x, osr).side(0)
    label("low")
    jmp(x_dec, "low").side(0)


_BACKLOG = const(4)                  # words left queued when the next move is put
CRUISE_MAX = const(9)                # cruise moves up to 8 steps are queued from ready arrays


class Stepper:
    """Steps a motor through ``sm`` (running STEP_PULSES with the step pin as side-set base).

    ``step(n)`` waits until at most ``_BACKLOG`` words of earlier moves are still queued, queues n
    more and returns at once: the motion overlaps the caller's work, the machine always has the next
    step in hand (a move of 3 steps and one of 4 alternate without the motor ever waiting), and a
    caller that asks faster than the motor moves is held back instead of piling up a backlog. The
    table's position therefore trails the steps queued by at most the backlog (4 motor steps).
    """

    def __init__(self, sm, dir_pin, *, freq_hz, rate_hz, accel, forward_level=1, enable_pin=None,
                 clock=None):
        """``sm`` runs STEP_PULSES with the step pin as side-set base; ``freq_hz`` its clock,
        ``rate_hz`` the cruise rate, ``accel`` steps/s² (ramp.py checks the three); ``clock`` the
        ticks (None: ``time``). Run once per board: ``builder.unload`` drops it after the build, so that its code is
        freed (README.md, "Memory")."""
        if clock is None:
            import time as clock
        from array import array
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
        cw = (self.cruise_cycles - LOOP_OVERHEAD) >> 1
        words = array("I", bytes(4 * (CRUISE_MAX - 1)))
        for k in range(CRUISE_MAX - 1):
            words[k] = cw
        words = memoryview(words)
        self._cruise_words = tuple([words[:k] for k in range(CRUISE_MAX)])
        self._cruise_us = tuple(k * self.cruise_cycles // self._khz * 1000
                                + k * self.cruise_cycles % self._khz * 1000 // self._khz
                                for k in range(CRUISE_MAX))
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

    def taken(self):
        """Steps the motor has taken (begun), masked like ``position``: the steps queued less the
        words still in the state machine's FIFO (a word is pulled as its pulse begins). Safe in a
        hard IRQ (no allocation): the index latches it at its edge."""
        return (self.position - self._sm.tx_fifo()) & _POSITION_MASK

    def running(self):
        """True while the step state machine runs (the self-test asks)."""
        return bool(self._sm.active())

    @property
    def ramp_steps(self):
        """Steps of the ramp from rest to cruise (a stop runs them down again)."""
        return self._n_ramp

    @property
    def cruise_period_us(self):
        return self.cruise_cycles * 1000 // self._khz

    def _handed_off(self, backlog):
        """Wait until at most ``backlog`` words are queued; if the machine ran dry meanwhile, match
        the ramp level to how fast the motor really is."""
        sm = self._sm
        while sm.tx_fifo() > backlog:
            pass
        clock = self._clock
        now = clock.ticks_us()
        if clock.ticks_diff(now, self._t_put) < 0:
            # the last put is always past: a negative difference is the tick counter's wrap
            # (2^30 µs on the rp2 port) after a long idle: the motor has long stopped
            if self._level:
                self.gaps += 1
            self._t_end = now
            self._level = 0
            return
        if self._level == 0:
            return
        idle_us = clock.ticks_diff(now, self._t_end)
        if idle_us <= 0:
            return               # still stepping: the next word follows without a gap
        self.gaps += 1
        if idle_us >= self._ramp[0] * 1000 // self._khz:
            self._level = 0      # stopped: start again from rest
            return
        actual = self._last_cycles + idle_us * self._khz // 1000
        level = self._level
        while level > 0 and self._ramp[level - 1] < actual:
            level -= 1
        self._level = level

    def step(self, n):
        """Queue n steps forward (see the class docstring for when it returns)."""
        if n <= 0:
            return
        self._handed_off(_BACKLOG)
        sm = self._sm
        p = self.cruise_cycles
        clock = self._clock
        if self._level >= self._n_ramp and n < CRUISE_MAX:   # cruising: one put, no loop
            sm.put(self._cruise_words[n])
            self.position = (self.position + n) & _POSITION_MASK
            now = clock.ticks_us()
            self._t_put = now
            if clock.ticks_diff(self._t_end, now) < 0:
                self._t_end = now
            self._t_end = clock.ticks_add(self._t_end, self._cruise_us[n])
            return
        total = 0
        for _ in range(n):
            level = self._level
            if level < self._n_ramp:
                p = self._ramp[level]
                self._level = level + 1
            sm.put((p - LOOP_OVERHEAD) >> 1)
            total += p
            self.position = (self.position + 1) & _POSITION_MASK
        now = clock.ticks_us()
        self._t_put = now
        if clock.ticks_diff(self._t_end, now) < 0:
            self._t_end = now    # the machine had nothing left: this move starts now
        self._t_end = clock.ticks_add(self._t_end, total // self._khz * 1000
                                      + total % self._khz * 1000 // self._khz)
        self._last_cycles = p

    def stop(self):
        """Decelerate to rest down the ramp (the motor runs on by the ramp's length); returns when
        the last step has been taken."""
        self._handed_off(0)
        sm = self._sm
        level = self._level - 1
        while level > 0:
            level -= 1
            sm.put((self._ramp[level] - LOOP_OVERHEAD) >> 1)
            self.position = (self.position + 1) & _POSITION_MASK
        while sm.tx_fifo():
            pass
        self._level = 0

    def enable(self, on=True):
        if self._enable is not None:
            self._enable.value(0 if on else 1)

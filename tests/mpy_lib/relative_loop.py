"""The scan sequencer's previous per-sample loop (a relative schedule), kept as the reference that
tests/test_rp2040_timing.py reproduces on the cost-modelled fakes (``chipcost.py``). Test-only.

It waits until ``step_period_us`` after the last step *began*, then reads the line, pings, polls
and sends progress, and only then starts the next step: each sample lasts the step period plus
that work, so the schedule slips by the work every sample, the stepper's queue runs dry, and the
motor ramps up again from a slow step each time. The lost-step check is the previous one too (the
index's rising edge counted in samples commanded, blind to the queue's lag). Otherwise the same
code as ``scanner.Scanner.acquire`` had (firmware commit b136a58), run on a ``Scanner``.
"""

import wire
from scanner import (ScanFault, _CYCLE_US, _DONE, _HOMED, _LOST_STEPS, _MAX_MM, _NO_PING,
                     _PINGS, _PINGS_NO_ECHO, _PROGRESS_EVERY, _SCAN_US, _SONAR_STEP, _SPR,
                     _TOF_LIMIT_MS, _K_STOP)


def acquire(self):
    """The revolution: every sample step reads the line sensor, every sonar step pings.

    Allocates nothing (tests run it under micropython.heap_lock()). Raises ScanFault.
    """
    b = self._bound
    advance = b[0]
    at_index = b[1]
    read_line = b[2]
    fire = b[3]
    echo = b[4]
    ticks_us = b[5]
    ticks_diff = b[6]
    sleep_us = b[7]
    progress = b[8]
    st = self.st
    stop_poll = self._keep[_K_STOP]
    intensity = self.intensity
    spr = st[_SPR]
    max_mm = st[_MAX_MM]
    step_us = self.hw.turntable.step_period_us
    cycle_us = st[_CYCLE_US]
    sonar_step = st[_SONAR_STEP]
    progress_every = st[_PROGRESS_EVERY]
    scan_id = self.scan_id
    cfg = self.cfg
    st[_PINGS] = 0
    st[_PINGS_NO_ECHO] = 0
    index_at = 0  # step count at which the index's rising edge came back (0: not yet)
    prev_index = at_index()
    t_start = ticks_us()
    t_step = t_start  # when the last step began (the table has been here since)
    t_ping = t_start
    in_flight = _NO_PING  # sample index of the ping whose echo is still to be fetched
    ping_due = 0  # sample steps until the next ping
    progress_due = progress_every
    if progress_every:
        # homed and turning: say so now, so the host's silence timer starts from here and not
        # from the SCAN command (the index search may have taken most of a revolution)
        progress(scan_id, wire.PHASE_TURNING, 0, spr)
    for i in range(spr):
        # the table must have finished the step that brought it to sample i
        wait = step_us - ticks_diff(ticks_us(), t_step)
        if i and wait > 0:
            sleep_us(wait)
        intensity[i] = read_line()
        if ping_due == 0:
            if in_flight != _NO_PING:
                self._store_range(echo(), in_flight)
                wait = cycle_us - ticks_diff(ticks_us(), t_ping)
                if wait > 0:
                    sleep_us(wait)
            t_ping = ticks_us()
            fire(max_mm)
            in_flight = i
            ping_due = sonar_step
        ping_due -= 1
        if stop_poll():
            st[_DONE] = i
            raise ScanFault(wire.ERR_STOPPED, i)
        if progress_every:
            progress_due -= 1
            if progress_due == 0:
                progress(scan_id, wire.PHASE_TURNING, i + 1, spr)
                progress_due = progress_every
        t_step = ticks_us()  # the step begins now; the next sample waits for its end
        advance()
        now_index = at_index()
        if now_index and not prev_index and index_at == 0:
            index_at = i + 1
        prev_index = now_index
    if in_flight != _NO_PING:
        self._store_range(echo(), in_flight)
    # the last step's motion, then look a little further for a late index
    wait = step_us - ticks_diff(ticks_us(), t_step)
    if wait > 0:
        sleep_us(wait)
    window = cfg.LOST_STEPS_WINDOW
    if index_at == 0:
        for extra in range(window):
            if extra:
                wait = step_us - ticks_diff(ticks_us(), t_step)
                if wait > 0:
                    sleep_us(wait)
            t_step = ticks_us()
            advance()
            now_index = at_index()
            if now_index and not prev_index:
                index_at = spr + extra + 1
                break
            prev_index = now_index
    t_end = ticks_us()
    st[_DONE] = spr
    st[_SCAN_US] = ticks_diff(t_end, t_start)
    # pings x round trip to max range, in ms (small int on a 32-bit board: at most 720 pings
    # (0.5 degree) x 382128 us (65535 mm) = 2.8e8 < 2**30)
    st[_TOF_LIMIT_MS] = st[_PINGS] * self.tof_us(max_mm) // 1000
    if index_at == 0:
        st[_HOMED] = 0
        raise ScanFault(wire.ERR_INDEX_NOT_FOUND, spr + window)
    lost = index_at - spr
    st[_LOST_STEPS] = lost
    if lost < 0:
        # the mark came early: the table is past it now; home again before the next scan
        st[_HOMED] = 0
    tolerance = cfg.LOST_STEPS_TOLERANCE
    if lost > tolerance or -lost > tolerance:
        raise ScanFault(wire.ERR_LOST_STEPS, lost)

"""The scan sequencer (paper 2.2): one revolution in sample steps, line sensor every step, sonar
every ``sonar_step`` steps, then edge detection and the feature stream.

A scan is ``prepare()`` (checks, buffers, homing; may allocate), ``acquire()`` (the per-step loop:
allocates nothing), ``process()`` (edge detection into the detector's preallocated records) and
``send_features()``
(FEATURES + SCAN_END). ``run()`` does all four and reports faults as ERROR packets.

Timing: the sequencer paces itself on the board's clock with deadlines, never with fixed sleeps: a
ping starts no sooner than ``sonar.cycle_us(max_mm)`` after the previous one started (echoes of the
last ping must die out), a sample is read no sooner than ``turntable.step_period_us`` after the
step that brought the table there began. Drivers that take their time themselves (the virtual
board's advance and ping move its clock) leave no wait; drivers that return at once (PIO) get it.
A ping is ``sonar.fire(max_mm)``; its range is fetched with ``sonar.echo_mm()`` when the next ping is
due (or after the last step), so a sonar that times its echo in the background (the RP2040's IRQ
driver) never holds the table up, and one that blocks in ``fire`` (the virtual board) takes its time
there. The time-of-flight limit reported beside the scan's duration is
pings x (2 x max range / speed of sound).

Index and lost steps: the table is homed once (the first scan searches for the index mark's rising
edge, up to INDEX_SEARCH_REVS revolutions; that search is not part of the scan's duration). Every
revolution starts on the mark and must see its rising edge again after exactly samples_per_rev
steps; the difference (positive: the motor lost steps, the mark came late) is ``lost_steps``.
"""

import time
from array import array

import wire

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731 - CPython stand-in

try:
    import gc

    _mem_alloc = gc.mem_alloc
    gc_collect = gc.collect
except (ImportError, AttributeError):  # CPython: no GC heap figure
    def _mem_alloc():
        return 0

    def gc_collect():
        return None

_U32 = const(0xFFFFFFFF)
_FEATURE_SIZE = const(18)  # wire.FEATURE_FMT
_RECORD_LEN = const(9)  # ints per feature in the detector's records (edges.RECORD_LEN)
_NO_PING = const(-1)  # no ping in flight


class ScanFault(Exception):
    """A scan ended early: ``code`` is an ERROR code (wire.ERR_*), ``detail`` its i32 detail."""

    def __init__(self, code, detail):
        super().__init__(code, detail)
        self.code = code
        self.detail = detail


def tof_us(max_mm, sound_mm_per_s):
    """Round-trip time of flight to ``max_mm`` in us at the speed of sound ``sound_mm_per_s``."""
    # round(2 * max_mm * 10**6 / s) in us by long division, so that every intermediate stays a
    # small int (< 2**30) on a 32-bit board for any u16 range and a speed of sound < 10**6 mm/s:
    # 2 * max_mm * 1000 <= 1.4e8 and the remainder times 1000 < 1e9 (10 m at 343 m/s: 58309 us).
    n = 2000 * max_mm
    q = n // sound_mm_per_s  # (no divmod: its tuple would allocate in the per-step loop)
    return q * 1000 + ((n - q * sound_mm_per_s) * 1000 + sound_mm_per_s // 2) // sound_mm_per_s


class Scanner:
    """Owns the scan buffers and the last scan's results (features and raw profiles)."""

    def __init__(self, hw, tx, stop_poll, cfg, make_detector, buffers=None):
        """``buffers``: (intensity, ranges) arrays reserved at boot (main.reserve), used when their
        sizes fit this board; the detector for the default sonar step is made here, at boot."""
        self.hw = hw
        self.cfg = cfg  # the board's settings (config.resolve): read here and nowhere else
        self.tx = tx
        # stop_poll() -> True when a STOP arrived (the service has already acknowledged it);
        # it handles any other command itself (BUSY / INFO). Called once per sample step.
        self.stop_poll = stop_poll
        tt = hw.turntable
        self.samples_per_rev = tt.samples_per_rev
        self.sonar_max_mm = cfg.SONAR_MAX_MM
        self.max_features = cfg.MAX_FEATURES
        spare = buffers[0] if buffers and len(buffers[0]) == self.samples_per_rev else None
        self.intensity = spare if spare is not None else array("H", bytes(2 * self.samples_per_rev))
        # the range profile and the detector are sized per sonar step (the default one now; another
        # step replaces them at its first scan)
        self.ranges = array("H")
        self._spare_ranges = buffers[1] if buffers else None
        # one FEATURES frame's records, packed from the detector's ints when sent (the detector
        # keeps the last scan's records: no second copy of the feature set)
        self._packed = bytearray(_FEATURE_SIZE * wire.FEATURES_PER_FRAME)
        # records per FEATURES frame of the first pass (the host's SCAN frame_records, 1..13)
        self.frame_records = wire.FEATURES_PER_FRAME
        self._record = array("i", bytes(4 * _RECORD_LEN))  # one record, for wire.pack_feature_into
        self.set_crc = wire.Crc32()
        # make_detector(n_samples, n_ranges, max_features) -> edges.EdgeDetector
        self.make_detector = make_detector
        self.detector = None
        self.homed = False
        # the scan in progress / the last one
        self.scan_id = 0
        self.has_scan = False
        self.scanning = False
        self.n_ranges = 0
        self.n_features = 0
        self.sonar_step = 0  # in sample steps
        self.range_step_cdeg = 0
        self.threshold_q8 = 0
        self.half_width = 0
        self.progress_every = 0  # in sample steps, 0 = none
        self.done = 0  # samples acquired
        if self.check(0, 0, 0, 0) == 0:  # the default scan's buffers now, while the heap is young
            try:
                self._allocate()
            except ScanFault:
                pass  # the first scan tries again (and reports it)
        # statistics of the last scan (SCAN_END)
        self.proc_us = 0
        self.heap_peak = 0
        self.scan_us = 0
        self.tof_limit_ms = 0
        self.lost_steps = 0
        self.pings = 0
        self.pings_no_echo = 0

    def tof_us(self, max_mm):
        """Round trip to ``max_mm`` at this board's speed of sound (SOUND_MM_PER_S)."""
        return tof_us(max_mm, self.cfg.SOUND_MM_PER_S)

    # -- parameters ----------------------------------------------------------------------------
    def check(self, sonar_step_ddeg, threshold_q8, half_width, progress_ddeg):
        """NAK code for SCAN parameters this board cannot use (0 = fine); stores them if fine."""
        spr = self.samples_per_rev
        cfg = self.cfg
        if sonar_step_ddeg == 0:
            sonar_step_ddeg = cfg.SONAR_STEP_DDEG
        if sonar_step_ddeg < cfg.SONAR_MIN_STEP_DDEG or sonar_step_ddeg > cfg.DDEG_PER_REV:
            return wire.NAK_BAD_FIELD
        # the sonar step must be a whole number of sample steps that divides the revolution
        if (sonar_step_ddeg * spr) % cfg.DDEG_PER_REV:
            return wire.NAK_BAD_FIELD
        step = sonar_step_ddeg * spr // cfg.DDEG_PER_REV
        if spr % step:
            return wire.NAK_BAD_FIELD
        if half_width:
            from edges import half_width_fits

            if not half_width_fits(half_width, spr):  # refused now, not failed after the turn
                return wire.NAK_BAD_FIELD
        if progress_ddeg:
            progress_ddeg = max(progress_ddeg, cfg.PROGRESS_MIN_DDEG)
            self.progress_every = max(1, progress_ddeg * spr // cfg.DDEG_PER_REV)
        else:
            self.progress_every = 0
        self.sonar_step = step
        self.n_ranges = spr // step
        self.range_step_cdeg = sonar_step_ddeg * 10
        self.threshold_q8 = threshold_q8 or cfg.EDGE_THRESHOLD_Q8
        self.half_width = half_width or cfg.LOWPASS_HALF_WIDTH
        return 0

    # -- the phases ----------------------------------------------------------------------------
    def prepare(self, scan_id):
        """Start a scan: forget the last one, size the buffers, home the table if needed."""
        self.scan_id = scan_id
        self.has_scan = False
        self.scanning = True
        self.n_features = 0
        self.done = 0
        self.lost_steps = 0
        self.pings = 0
        self.pings_no_echo = 0
        self.proc_us = 0
        # heap in use at the scan's peaks: collect once now (prepare may allocate), then sample
        # gc.mem_alloc() after each phase; acquire allocates nothing, process little
        gc_collect()
        self.heap_peak = _mem_alloc()
        if len(self.ranges) != self.n_ranges or self.detector is None \
                or self.detector.n_ranges != self.n_ranges:
            self._allocate()
        if not self.homed:
            self._home()
        # bound methods are objects: make them here, not in the per-step loop
        hw = self.hw
        tt = hw.turntable
        clock = hw.clock
        self._bound = (tt.advance, tt.at_index, hw.line.read, hw.sonar.fire, hw.sonar.echo_mm,
                       clock.ticks_us, clock.ticks_diff, clock.sleep_us, self.tx.progress)
        # pings never closer than the flight time to max range, whatever the driver claims: an
        # echo of the previous ping arriving late would read as a near object
        self._cycle_us = max(hw.sonar.cycle_us(self.sonar_max_mm), self.tof_us(self.sonar_max_mm))
        self.heap_peak = max(self.heap_peak, _mem_alloc())

    def _allocate(self):
        """Buffers for this sonar step: the range profile and a detector of matching size."""
        self.ranges = None
        self.detector = None
        gc_collect()
        try:
            spare = self._spare_ranges
            self.ranges = spare if spare is not None and len(spare) == self.n_ranges else \
                array("H", bytes(2 * self.n_ranges))
            self.detector = self.make_detector(self.samples_per_rev, self.n_ranges,
                                               self.max_features)
        except MemoryError:
            self.ranges = array("H")
            self.detector = None
            raise ScanFault(wire.ERR_INTERNAL, self.n_ranges)

    def _home(self):
        tt = self.hw.turntable
        clock = self.hw.clock
        step_us = tt.step_period_us
        limit = self.cfg.INDEX_SEARCH_REVS * self.samples_per_rev
        # leave the mark first (we may be inside it), then stop on its rising edge. Each step
        # waits for the last one's time, then advances and looks at the index right away — the
        # same order as the revolution's loop, so a driver whose table trails the steps queued
        # (the RP2040's PIO backlog) is seen at the mark at the same lag both times
        prev = tt.at_index()
        t_step = clock.ticks_us()
        for n in range(limit):
            wait = step_us - clock.ticks_diff(clock.ticks_us(), t_step)
            if n and wait > 0:  # a driver that returns at once (PIO): the step still takes its time
                clock.sleep_us(wait)
            t_step = clock.ticks_us()
            tt.advance()
            now = tt.at_index()
            if now and not prev:
                self.homed = True
                return
            prev = now
            if self.stop_poll():  # up to INDEX_SEARCH_REVS revolutions: STOP must not wait
                raise ScanFault(wire.ERR_STOPPED, 0)
        raise ScanFault(wire.ERR_INDEX_NOT_FOUND, limit)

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
        stop_poll = self.stop_poll
        intensity = self.intensity
        spr = self.samples_per_rev
        max_mm = self.sonar_max_mm
        step_us = self.hw.turntable.step_period_us
        cycle_us = self._cycle_us
        sonar_step = self.sonar_step
        progress_every = self.progress_every
        scan_id = self.scan_id
        cfg = self.cfg
        self.pings = 0
        self.pings_no_echo = 0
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
                self.done = i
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
        self.done = spr
        pings = self.pings
        self.scan_us = ticks_diff(t_end, t_start)
        # pings x round trip to max range, in ms (small int on a 32-bit board: at most 720 pings
        # (0.5 degree) x 382128 us (65535 mm) = 2.8e8 < 2**30)
        self.tof_limit_ms = pings * self.tof_us(max_mm) // 1000
        if index_at == 0:
            self.homed = False
            raise ScanFault(wire.ERR_INDEX_NOT_FOUND, spr + window)
        lost = index_at - spr
        self.lost_steps = lost
        if lost < 0:
            # the mark came early: the table is past it now; home again before the next scan
            self.homed = False
        tolerance = cfg.LOST_STEPS_TOLERANCE
        if lost > tolerance or -lost > tolerance:
            raise ScanFault(wire.ERR_LOST_STEPS, lost)

    def _store_range(self, r, i):
        """Keep the range of the ping fired at sample i (the next slot of the profile)."""
        if r < 0:
            self.done = i
            raise ScanFault(wire.ERR_SONAR_TIMEOUT, i)
        max_mm = self.sonar_max_mm
        if r == 0:
            self.pings_no_echo += 1
        elif r > max_mm:
            r = max_mm
        self.ranges[self.pings] = r
        self.pings += 1

    def process(self):
        """Edge detection on the acquired profiles; the set CRC over the packed records."""
        t0 = time.ticks_us()
        self.heap_peak = max(self.heap_peak, _mem_alloc())
        if self.progress_every:
            self.tx.progress(self.scan_id, wire.PHASE_PROCESSING, 0, 1)
        det = self.detector
        n = det.run(self.intensity, self.ranges, self.threshold_q8, self.half_width)
        self.heap_peak = max(self.heap_peak, _mem_alloc())
        # more edges than room: the detector kept the strongest max_features
        if det.overflow:
            self.tx.log(wire.LOG_WARNING, b"more edges than max_features: kept the strongest")
        self.n_features = n
        crc = self.set_crc
        crc.reset()
        i = 0
        while i < n:
            k = self._pack(i, n)
            crc.update(self._packed, 0, k * _FEATURE_SIZE)
            i += k
        # the board's processing time is CPU time (time.ticks_us), not the simulated clock
        self.proc_us = time.ticks_diff(time.ticks_us(), t0) & _U32
        if self.progress_every:
            self.tx.progress(self.scan_id, wire.PHASE_PROCESSING, 1, 1)
        self.scanning = False
        self.has_scan = True

    def _pack(self, first, end):
        """Pack records [first, first + up to 13) of the last scan into ``_packed``; → how many."""
        k = end - first
        if k > wire.FEATURES_PER_FRAME:
            k = wire.FEATURES_PER_FRAME
        rec = self.detector.records
        one = self._record
        out = self._packed
        for j in range(k):
            o = _RECORD_LEN * (first + j)
            for f in range(_RECORD_LEN):
                one[f] = rec[o + f]
            wire.pack_feature_into(out, _FEATURE_SIZE * j, one)
        return k

    def send_features(self, first, count):
        """FEATURES for indices [first, first+count) of the last scan, ``frame_records`` per
        frame, then SCAN_END."""
        end = first + count
        if end > self.n_features:
            end = self.n_features
        i = first
        while i < end:
            i += self.send_frame(i, end - i)
        self.send_end()

    def send_frame(self, first, k):
        """One FEATURES frame: records [first, first + k) (k cut to frame_records); → how many."""
        if k > self.frame_records:
            k = self.frame_records
        k = self._pack(first, first + k)
        self.tx.features(self.scan_id, first, self._packed, 0, k)
        return k

    def send_end(self):
        self.tx.scan_end(self.scan_id, self.n_features, self.set_crc, self.proc_us,
                         self.heap_peak & _U32, (self.scan_us // 1000) & _U32,
                         self.tof_limit_ms & _U32, self.lost_steps, self.pings_no_echo, self.pings)

    def send_raw(self, kind, first, count):
        """RAW frames for samples [first, first+count) of the last scan's profile ``kind``."""
        samples = self.intensity if kind == wire.RAW_INTENSITY else self.ranges
        end = first + count
        i = first
        while i < end:
            k = end - i
            if k > wire.RAW_PER_FRAME:
                k = wire.RAW_PER_FRAME
            self.tx.raw(self.scan_id, kind, i, samples, i, k)
            i += k

    def raw_length(self, kind):
        if kind == wire.RAW_INTENSITY:
            return self.samples_per_rev
        return self.n_ranges

    def run(self, scan_id):
        """A whole scan; faults become an ERROR packet (and the scan is not kept)."""
        try:
            self.prepare(scan_id)
            self.acquire()
            self.process()
        except ScanFault as fault:
            self.scanning = False
            self.has_scan = False
            # stopped or failed part-way: where the table stands relative to the index is not
            # known any more (a STOP leaves it mid-revolution); home again before the next scan
            self.homed = False
            self.tx.error(fault.code, scan_id, fault.detail)
            return fault.code
        self.send_features(0, self.n_features)
        return 0

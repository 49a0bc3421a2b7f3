"""The scan sequencer (paper 2.2): one revolution in sample steps, line sensor every step, sonar
every ``sonar_step`` steps, then edge detection and the feature stream.

A scan is ``prepare()`` (checks, buffers, homing; may allocate), ``acquire()`` (the per-step loop:
allocates nothing), ``process()`` (edge detection into the detector's preallocated records) and
``send_features()``
(FEATURES + SCAN_END). ``run()`` does all four and reports faults as ERROR packets.

Timing: the sequencer paces itself on the board's clock with deadlines, never with fixed sleeps: a
ping starts no sooner than ``sonar.cycle_us(max_mm)`` after the previous one started (echoes of the
last ping must die out), and sample i is due ``i * turntable.step_period_us`` after the revolution
began — an absolute schedule, so that the loop's own work (the read, the ping, the poll, the
progress) runs inside the step period instead of being added to it; the next step is queued right
after the read. Drivers that take their time themselves (the virtual
board's advance and ping move its clock) leave no wait; drivers that return at once (PIO) get it.
A ping is ``sonar.fire(max_mm)``; its range is fetched with ``sonar.echo_mm()`` when the next ping is
due (or after the last step), so a sonar that times its echo in the background (the RP2040's IRQ
driver) never holds the table up, and one that blocks in ``fire`` (the virtual board) takes its time
there. The time-of-flight limit reported beside the scan's duration is
pings x (2 x max range / speed of sound).

Index and lost steps: the table is homed once (the first scan searches for the index mark's rising
edge, up to INDEX_SEARCH_REVS revolutions; that search is not part of the scan's duration). Every
revolution starts on the mark and must see its rising edge again after exactly samples_per_rev
steps; the difference (positive: the motor lost steps, the mark came late) is ``lost_steps``. A
table that trails the steps commanded (the RP2040's queue) says by how much at each edge
(``turntable.index_lag()``), so both edges are counted where the table really met the mark.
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

# non-negative and within the u32 fields, and a small int on a 32-bit board (0xFFFFFFFF is not:
# each & with it would allocate there)
_U30 = const(0x3FFFFFFF)
_FEATURE_SIZE = const(18)  # wire.FEATURE_FMT
_RECORD_LEN = const(9)  # ints per feature in the detector's records (edges.RECORD_LEN)
_NO_PING = const(-1)  # no ping in flight

# The scanner's integer state: one array('i') (``Scanner.st``) at these indices, not an attribute
# each. MicroPython reallocates an instance's attribute table as it fills (to 2, 4, ... 29, 37
# entries), each step leaving the last table behind as a hole; made last in the boot, where little
# comes after to fill them. st[0:9] is the one record wire.pack_feature_into packs.
_SPR = const(9)  # samples per revolution (the turntable's)
_MAX_MM = const(10)  # the sonar's max range (settings)
_MAX_FEATURES = const(11)
_FRAME_RECORDS = const(12)  # records per FEATURES frame of the first pass (SCAN frame_records, 1..13)
_HOMED = const(13)
_N_RANGES = const(14)  # range samples of the scan (per sonar step)
_SONAR_STEP = const(15)  # in sample steps
_RANGE_STEP_CDEG = const(16)
_THRESHOLD = const(17)  # the scan's edge threshold, Q8
_HALF_WIDTH = const(18)  # the scan's low-pass half width
_PROGRESS_EVERY = const(19)  # in sample steps, 0 = none
_DONE = const(20)  # samples acquired
_CYCLE_US = const(21)  # the shortest time between pings
# statistics of the last scan, in SCAN_END's order
_PROC_US = const(22)
_HEAP_PEAK = const(23)
_SCAN_US = const(24)
_TOF_LIMIT_MS = const(25)
_LOST_STEPS = const(26)
_PINGS_NO_ECHO = const(27)
_PINGS = const(28)
_SCANNING = const(29)  # a scan is in progress
_HOME_LAG = const(30)  # sample steps the table trailed the steps commanded at the home edge
_ST_LEN = const(31)
# what Scanner._keep holds (set once)
_K_MAKE = const(0)  # make_detector
_K_SPARE = const(1)  # the range profile reserved at boot
_K_PACKED = const(2)  # one FEATURES frame's packed records
_K_CRC = const(3)  # the feature set's CRC
_K_STOP = const(4)  # stop_poll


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
        st = array("i", bytes(4 * _ST_LEN))
        self.st = st
        self.hw = hw
        self.cfg = cfg  # the board's settings (config.resolve): read here and nowhere else
        self.tx = tx
        spr = hw.turntable.samples_per_rev
        st[_SPR] = spr
        st[_MAX_MM] = cfg.SONAR_MAX_MM
        st[_MAX_FEATURES] = cfg.MAX_FEATURES
        st[_FRAME_RECORDS] = wire.FEATURES_PER_FRAME
        spare = buffers[0] if buffers and len(buffers[0]) == spr else None
        self.intensity = spare if spare is not None else array("H", bytes(2 * spr))
        # the range profile and the detector are sized per sonar step (the default one now; another
        # step replaces them at its first scan)
        self.ranges = array("H")
        self.detector = None
        # make_detector(n_samples, n_ranges, max_features) -> edges.EdgeDetector; the reserved
        # range profile; one FEATURES frame's records, packed from the detector's ints when sent
        # (the detector keeps the last scan's records: no second copy of the feature set); the
        # CRC of the feature set (SCAN_END); stop_poll() -> True when a STOP arrived (the service
        # has already acknowledged it; it handles any other command itself, BUSY / INFO), called
        # once per sample step
        self._keep = (make_detector, buffers[1] if buffers else None,
                      bytearray(_FEATURE_SIZE * wire.FEATURES_PER_FRAME), wire.Crc32(), stop_poll)
        # the scan in progress / the last one
        self.scan_id = 0
        self.has_scan = False
        self.n_features = 0
        self._bound = None
        set_speed = getattr(hw.sonar, "set_sound_speed", None)
        if set_speed is not None:  # a sonar that converts echo time itself takes the setting
            set_speed(cfg.SOUND_MM_PER_S)
        if self.check(0, 0, 0, 0) == 0:  # the default scan's buffers now, while the heap is young
            try:
                self._allocate()
            except ScanFault:
                pass  # the first scan tries again (and reports it)

    def figures(self):
        """The last scan's figures by name (SCAN_END's, and the samples acquired): for the host's
        tests and bench, which read them off a board's scanner."""
        st = self.st
        return {"proc_us": st[_PROC_US], "heap_peak": st[_HEAP_PEAK], "scan_us": st[_SCAN_US],
                "tof_limit_ms": st[_TOF_LIMIT_MS], "lost_steps": st[_LOST_STEPS],
                "pings_no_echo": st[_PINGS_NO_ECHO], "pings": st[_PINGS], "done": st[_DONE],
                "n_ranges": st[_N_RANGES], "max_features": st[_MAX_FEATURES]}

    def interrupted(self):
        """No scan runs any more (a fault or a bug ended it), and where the table stands relative
        to the index is not known (a STOP leaves it mid-revolution): home before the next scan."""
        st = self.st
        st[_SCANNING] = 0
        st[_HOMED] = 0

    def set_frame_records(self, k):
        """Records per FEATURES frame (the host's SCAN / RESEND frame_records; 0: the most)."""
        self.st[_FRAME_RECORDS] = k or wire.FEATURES_PER_FRAME

    def tof_us(self, max_mm):
        """Round trip to ``max_mm`` at this board's speed of sound (SOUND_MM_PER_S)."""
        return tof_us(max_mm, self.cfg.SOUND_MM_PER_S)

    # -- parameters ----------------------------------------------------------------------------
    def check(self, sonar_step_ddeg, threshold_q8, half_width, progress_ddeg):
        """NAK code for SCAN parameters this board cannot use (0 = fine); stores them if fine."""
        st = self.st
        spr = st[_SPR]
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
            st[_PROGRESS_EVERY] = max(1, progress_ddeg * spr // cfg.DDEG_PER_REV)
        else:
            st[_PROGRESS_EVERY] = 0
        st[_SONAR_STEP] = step
        st[_N_RANGES] = spr // step
        st[_RANGE_STEP_CDEG] = sonar_step_ddeg * 10
        st[_THRESHOLD] = threshold_q8 or cfg.EDGE_THRESHOLD_Q8
        st[_HALF_WIDTH] = half_width or cfg.LOWPASS_HALF_WIDTH
        return 0

    # -- the phases ----------------------------------------------------------------------------
    def prepare(self, scan_id):
        """Start a scan: forget the last one, size the buffers, home the table if needed."""
        st = self.st
        self.scan_id = scan_id
        self.has_scan = False
        self.n_features = 0
        for k in range(_DONE, _SCANNING):
            st[k] = 0
        st[_SCANNING] = 1
        # heap in use at the scan's peaks: collect once now (prepare may allocate), then sample
        # gc.mem_alloc() after each phase; acquire allocates nothing, process little
        gc_collect()
        st[_HEAP_PEAK] = _mem_alloc()
        n_ranges = st[_N_RANGES]
        if len(self.ranges) != n_ranges or self.detector is None \
                or self.detector.n_ranges != n_ranges:
            self._allocate()
        if not st[_HOMED]:
            self._home()
        # bound methods are objects: make them here, not in the per-step loop
        hw = self.hw
        tt = hw.turntable
        clock = hw.clock
        self._bound = (tt.advance, tt.at_index, hw.line.read, hw.sonar.fire, hw.sonar.echo_mm,
                       clock.ticks_us, clock.ticks_diff, clock.sleep_us, self.tx.progress,
                       getattr(tt, "index_lag", None))
        # pings never closer than the flight time to max range, whatever the driver claims: an
        # echo of the previous ping arriving late would read as a near object
        max_mm = st[_MAX_MM]
        st[_CYCLE_US] = max(hw.sonar.cycle_us(max_mm), self.tof_us(max_mm))
        st[_HEAP_PEAK] = max(st[_HEAP_PEAK], _mem_alloc())

    def _allocate(self):
        """Buffers for this sonar step: the range profile and a detector of matching size."""
        st = self.st
        n_ranges = st[_N_RANGES]
        self.ranges = None
        self.detector = None
        gc_collect()
        try:
            spare = self._keep[_K_SPARE]
            self.ranges = spare if spare is not None and len(spare) == n_ranges else \
                array("H", bytes(2 * n_ranges))
            self.detector = self._keep[_K_MAKE](st[_SPR], n_ranges, st[_MAX_FEATURES])
        except MemoryError:
            self.ranges = array("H")
            self.detector = None
            raise ScanFault(wire.ERR_INTERNAL, n_ranges)

    def _home(self):
        tt = self.hw.turntable
        clock = self.hw.clock
        step_us = tt.step_period_us
        limit = self.cfg.INDEX_SEARCH_REVS * self.st[_SPR]
        lag = getattr(tt, "index_lag", None)
        # leave the mark first (we may be inside it), then stop on its rising edge, on the same
        # schedule as the revolution's loop (a step every step_us, the work inside it); where the
        # table really was at the edge is the revolution's reference (index_lag: a driver whose
        # table trails the steps queued, the RP2040's PIO backlog, says by how much)
        prev = tt.at_index()
        t0 = clock.ticks_us()
        due = 0  # when this step is due, in µs from t0
        for n in range(limit):
            if n:
                due += step_us
                wait = due - clock.ticks_diff(clock.ticks_us(), t0)
                if wait > 0:  # a driver that returns at once (PIO): the step still takes its time
                    clock.sleep_us(wait)
            tt.advance()
            now = tt.at_index()
            if now and not prev:
                self.st[_HOMED] = 1
                self.st[_HOME_LAG] = lag() if lag is not None else 0
                return
            prev = now
            if self._keep[_K_STOP]():  # up to INDEX_SEARCH_REVS revolutions: STOP must not wait
                raise ScanFault(wire.ERR_STOPPED, 0)
        raise ScanFault(wire.ERR_INDEX_NOT_FOUND, limit)

    def acquire(self):
        """The revolution: every sample step reads the line sensor, every sonar step pings.

        Sample i is due ``i * step_period_us`` after the start (an absolute schedule): the line
        is read, the next step queued at once, then the ping, the STOP poll and the progress run
        while the table turns, and the wait for the next sample takes what is left. A loop that
        fell behind (the motor's ramp from rest, a slow ping) skips its waits until it is on time
        again; a stepper that queues its steps (the RP2040) holds it back in ``advance`` instead,
        so the motor's queue never runs dry. Allocates nothing (tests run it under
        micropython.heap_lock()). Raises ScanFault.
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
        lag = b[9]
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
        index_at = 0  # sample at which the index's rising edge came back (0: not yet)
        prev_index = at_index()
        t_start = ticks_us()
        due = 0  # when sample i is due, in µs from t_start (< 2**29: ticks_diff's range)
        t_ping = t_start
        in_flight = _NO_PING  # sample index of the ping whose echo is still to be fetched
        ping_due = 0  # sample steps until the next ping
        progress_due = progress_every
        if progress_every:
            # homed and turning: say so now, so the host's silence timer starts from here and not
            # from the SCAN command (the index search may have taken most of a revolution)
            progress(scan_id, wire.PHASE_TURNING, 0, spr)
        for i in range(spr):
            if i:
                # the table must have finished the step that brought it to sample i
                due += step_us
                wait = due - ticks_diff(ticks_us(), t_start)
                if wait > 0:
                    sleep_us(wait)
            intensity[i] = read_line()
            advance()  # queued now: the motion overlaps the rest of this sample's work
            now_index = at_index()
            if now_index and not prev_index and index_at == 0:
                index_at = i + 1 - (lag() if lag is not None else 0)
            prev_index = now_index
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
        if in_flight != _NO_PING:
            self._store_range(echo(), in_flight)
        # the last step's motion, then look a little further for a late index
        due += step_us
        wait = due - ticks_diff(ticks_us(), t_start)
        if wait > 0:
            sleep_us(wait)
        window = cfg.LOST_STEPS_WINDOW
        extra_steps = 0
        if index_at == 0:
            for extra in range(window):
                if extra:
                    due += step_us
                    wait = due - ticks_diff(ticks_us(), t_start)
                    if wait > 0:
                        sleep_us(wait)
                advance()
                extra_steps = extra + 1
                now_index = at_index()
                if now_index and not prev_index:
                    index_at = spr + extra + 1 - (lag() if lag is not None else 0)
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
        # where the mark passed, against where it passed at homing (the scan's sample 0 is the
        # step after the home edge was seen, home_lag steps past where the table met the mark)
        lost = index_at + st[_HOME_LAG] - spr
        st[_LOST_STEPS] = lost
        if lost or extra_steps:
            # the table does not stand where the next revolution's count begins (the mark came
            # early or late, or the window stepped past the revolution): home again first
            st[_HOMED] = 0
        tolerance = cfg.LOST_STEPS_TOLERANCE
        if lost > tolerance or -lost > tolerance:
            raise ScanFault(wire.ERR_LOST_STEPS, lost)

    def _store_range(self, r, i):
        """Keep the range of the ping fired at sample i (the next slot of the profile)."""
        st = self.st
        if r < 0:
            st[_DONE] = i
            raise ScanFault(wire.ERR_SONAR_TIMEOUT, i)
        max_mm = st[_MAX_MM]
        if r == 0:
            st[_PINGS_NO_ECHO] += 1
        elif r > max_mm:
            r = max_mm
        k = st[_PINGS]
        self.ranges[k] = r
        st[_PINGS] = k + 1

    def process(self):
        """Edge detection on the acquired profiles; the set CRC over the packed records."""
        t0 = time.ticks_us()
        st = self.st
        st[_HEAP_PEAK] = max(st[_HEAP_PEAK], _mem_alloc())
        if st[_PROGRESS_EVERY]:
            self.tx.progress(self.scan_id, wire.PHASE_PROCESSING, 0, 1)
        det = self.detector
        n = det.run(self.intensity, self.ranges, st[_THRESHOLD], st[_HALF_WIDTH])
        st[_HEAP_PEAK] = max(st[_HEAP_PEAK], _mem_alloc())
        # more edges than room: the detector kept the strongest max_features
        if det.overflow:
            self.tx.log(wire.LOG_WARNING, b"more edges than max_features: kept the strongest")
        self.n_features = n
        packed = self._keep[_K_PACKED]
        crc = self._keep[_K_CRC]
        crc.reset()
        i = 0
        while i < n:
            k = self._pack(i, n)
            crc.update(packed, 0, k * _FEATURE_SIZE)
            i += k
        # the board's processing time is CPU time (time.ticks_us), not the simulated clock
        st[_PROC_US] = time.ticks_diff(time.ticks_us(), t0) & _U30
        if st[_PROGRESS_EVERY]:
            self.tx.progress(self.scan_id, wire.PHASE_PROCESSING, 1, 1)
        st[_SCANNING] = 0
        self.has_scan = True

    def _pack(self, first, end):
        """Pack records [first, first + up to 13) of the last scan into ``_packed``; → how many."""
        k = end - first
        if k > wire.FEATURES_PER_FRAME:
            k = wire.FEATURES_PER_FRAME
        rec = self.detector.records
        one = self.st  # its first _RECORD_LEN ints
        out = self._keep[_K_PACKED]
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
        per_frame = self.st[_FRAME_RECORDS]
        if k > per_frame:
            k = per_frame
        k = self._pack(first, first + k)
        self.tx.features(self.scan_id, first, self._keep[_K_PACKED], 0, k)
        return k

    def send_end(self):
        st = self.st
        self.tx.scan_end(self.scan_id, self.n_features, self._keep[_K_CRC], st[_PROC_US],
                         st[_HEAP_PEAK] & _U30, (st[_SCAN_US] // 1000) & _U30,
                         st[_TOF_LIMIT_MS] & _U30, st[_LOST_STEPS], st[_PINGS_NO_ECHO], st[_PINGS])

    def send_info(self, board_kind, status=0, board_id=0):
        """INFO: the firmware, the board's geometry and this scanner's state (``status``: bits
        the service adds, e.g. scanning while it finishes the board's work before a scan), and
        the board's identity."""
        st = self.st
        cfg = self.cfg
        if st[_SCANNING]:
            status |= wire.STATUS_SCANNING
        if self.has_scan:
            status |= wire.STATUS_HAS_SCAN
        spr = st[_SPR]
        self.tx.info(cfg.FW_MAJOR, cfg.FW_MINOR, cfg.FW_PATCH, board_kind,
                     self.hw.turntable.motor_steps_per_rev, spr, 36000 // spr,
                     st[_RANGE_STEP_CDEG] or cfg.SONAR_STEP_DDEG * 10, st[_MAX_MM],
                     st[_MAX_FEATURES], status, self.scan_id if self.has_scan else 0, board_id)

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
        return self.st[_SPR if kind == wire.RAW_INTENSITY else _N_RANGES]

    def run(self, scan_id):
        """A whole scan; faults become an ERROR packet (and the scan is not kept)."""
        try:
            self.prepare(scan_id)
            self.acquire()
            self.process()
        except ScanFault as fault:
            self.has_scan = False
            self.interrupted()  # stopped or failed part-way
            self.tx.error(fault.code, scan_id, fault.detail)
            return fault.code
        self.send_features(0, self.n_features)
        return 0

"""The link's request policy and scan collector over a fake pipe (host/omnihoming/link/policy.py,
collect.py, transport.py): a scripted board with delays of seconds, on a clock of its own.

The fake board answers as firmware/service.py does (PROTOCOL.md "Answers"): INFO_REQ with INFO,
SCAN with ACK then PROGRESS, FEATURES and SCAN_END, a retry of SCAN or POSE_REQ (same seq)
without acting twice, NAK BUSY to anything but INFO_REQ and STOP while it scans, RESEND and
RAW_REQ of the scan it holds. What it sends is scheduled on the fake clock; the pipe hands the
session what is due and moves the clock on when the session waits. ``stall(a, b)`` makes the
board neither read nor send from a to b (a process the host gives no CPU), ``delay[type]`` makes
its answer to one command type late, ``restart(t)`` resets it. Fake time is what the session sees;
the tests take milliseconds of real time.
"""

import io

import pytest

from omnihoming.errors import DeviceError
from omnihoming.link import StreamDecoder, encode_frame
from omnihoming.link.collect import set_crc
from omnihoming.link.policy import MAX_TRY_S, NO_ANSWER_S, OtherBoard
from omnihoming.link.schema import FINGERPRINT, PROTO_VERSION
from omnihoming.link.session import Device
from omnihoming.link.transport import CAPTURE_MAGIC, TO_BOARD, TO_HOST, read_capture
from omnihoming.rig.faultline import Faults


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t


def feature(i):
    """Feature record i of the fake board's scans: valid PROTOCOL.md ranges, all distinct."""
    return {"theta_cdeg": (i * 1237) % 36000, "r_mm": 500 + 37 * i, "g_q8": 300 - 11 * i,
            "i_l_q8": -40 + i, "i_r_q8": 60 - i, "wc_ddeg": 100 + i, "wm_ddeg": i - 15,
            "wsl_ddeg": 30 + i, "wsr_ddeg": 40 + i}


def record(i):
    f = feature(i)
    return tuple(f[k] for k in ("theta_cdeg", "r_mm", "g_q8", "i_l_q8", "i_r_q8", "wc_ddeg",
                                "wm_ddeg", "wsl_ddeg", "wsr_ddeg"))


class FakeBoard:
    """A scripted board on the fake clock (see the module's docstring)."""

    def __init__(self, clock, n_features=30, board_id=0x1234567, latency_s=0.004, turn_s=2.0):
        self.clock = clock
        self.n = n_features
        self.board_id = board_id
        self.latency_s = latency_s
        self.turn_s = turn_s
        self.out = []  # (due, bytes)
        self.decoder = StreamDecoder()
        self.seq = 0
        self.stalls = []  # (from, to): neither reading nor sending
        self.delay = {}  # command type -> extra seconds before its answer
        self.gap_s = 0.0  # between the FEATURES frames of a scan's first pass
        self.raw_gap_s = 0.0  # between the RAW frames of one answer (a slow board builds each)
        self.silent = False  # answers nothing at all
        self.damage_next = 0  # the next frames it sends arrive damaged (a byte flipped)
        self.lose = None  # lose(type, fields) true: that frame never arrives (the line ate it)
        self.deaf = 0  # the next commands sent to it never arrive
        self.received = []  # (time read, command type)
        self.answered_t = 0.0  # commands are answered in order (a late answer holds up the next)
        self.scan_id = 0  # the scan held or running (0: none)
        self.scan_end_t = None  # when the running scan ends
        self.last_scan_seq = None
        self.last_type = None
        self.last_pose_seq = None
        self.poses_set = 0
        self.restart_t = None
        self.boot_s = 1.0
        self.new_id = None

    # -- time --------------------------------------------------------------------------------
    def _after_stalls(self, t):
        for a, b in sorted(self.stalls):
            if a <= t < b:
                t = b
        return t

    def stall(self, a, b):
        self.stalls.append((a, b))

    def restart(self, t, boot_s=1.0, new_id=None):
        """At ``t`` the board resets: what it would still send is lost, it forgets its scan, and
        for ``boot_s`` it reads nothing; then it is ``new_id`` (another board) if given."""
        self.restart_t, self.boot_s, self.new_id = t, boot_s, new_id

    def _send(self, t, type_name, **fields):
        t = self._after_stalls(t)
        if self.restart_t is not None and t >= self.restart_t and not self._restarted(t):
            return  # the old process never sends it
        frame = encode_frame(type_name, self.seq, **fields)
        if self.lose is not None and self.lose(type_name, fields):
            self.seq = (self.seq + 1) & 0xFFFF
            return
        if self.damage_next:
            self.damage_next -= 1
            frame = frame[:5] + bytes([frame[5] ^ 0x40]) + frame[6:]  # the CRC fails
        self.out.append((t, frame))
        self.seq = (self.seq + 1) & 0xFFFF

    def _restarted(self, t):
        return self.restart_t is not None and t >= self.restart_t + self.boot_s

    def _reset_now(self):
        self.out = [(d, b) for d, b in self.out if d < self.restart_t]
        self.scan_id = 0
        self.scan_end_t = None
        self.seq = 0
        if self.new_id is not None:
            self.board_id = self.new_id
        self.restart_t = None  # done
        self.last_type = None

    # -- the host's bytes ----------------------------------------------------------------------
    def feed(self, data, t):
        if self.silent:
            return
        t = self._after_stalls(t)
        if self.restart_t is not None and t >= self.restart_t:
            if t < self.restart_t + self.boot_s:
                return  # booting: the bytes die with the old process
            self._reset_now()
        for p in self.decoder.feed(data):
            if self.deaf:
                self.deaf -= 1
                continue
            self.received.append((t, p.type))
            self.answered_t = max(self.answered_t, t + self.latency_s + self.delay.get(p.type, 0.0))
            self._handle(p, self.answered_t)

    def scanning(self, t):
        return self.scan_end_t is not None and t < self.scan_end_t

    def _info(self, t):
        self._send(t, "INFO", proto_version=PROTO_VERSION, fingerprint=FINGERPRINT, fw_major=0,
                   fw_minor=1, fw_patch=0, board_kind=0, motor_steps_per_rev=14400,
                   samples_per_rev=3600, intensity_step_cdeg=10, range_step_cdeg=100,
                   sonar_max_mm=10000, max_features=256, max_frame=256,
                   status=(1 if self.scanning(t) else 0) | (2 if self.scan_id and not
                                                            self.scanning(t) else 0),
                   last_scan_id=self.scan_id if self.scan_id and not self.scanning(t) else 0,
                   board_id=self.board_id)

    def _handle(self, p, t):
        code, seq, f = p.code, p.seq, p.fields
        repeated = self.last_type == p.type
        self.last_type = p.type
        if p.type == "INFO_REQ":
            return self._info(t)
        if self.scanning(t) and p.type not in ("STOP",):
            return self._send(t, "NAK", acked_type=code, acked_seq=seq, code=4)  # BUSY
        if p.type == "SCAN":
            if repeated and seq == self.last_scan_seq and self.scan_id:
                return self._send(t, "ACK", acked_type=code, acked_seq=seq, value=self.scan_id)
            self.last_scan_seq = seq
            self.scan_id += 1
            self._send(t, "ACK", acked_type=code, acked_seq=seq, value=self.scan_id)
            k = f["frame_records"] or 13
            for j in range(1, 9):
                self._send(t + j * self.turn_s / 8, "PROGRESS", scan_id=self.scan_id, phase=0,
                           done=450 * j, total=3600)
            end = t + self.turn_s
            self._send(end, "PROGRESS", scan_id=self.scan_id, phase=1, done=1, total=1)
            for m, first in enumerate(range(0, self.n, k)):
                self._send(end + m * self.gap_s, "FEATURES", scan_id=self.scan_id, first=first,
                           records=[feature(i) for i in range(first, min(self.n, first + k))])
                end_t = end + m * self.gap_s
            self._send(end_t, "SCAN_END", **self._end())
            self.scan_end_t = end
        elif p.type == "STOP":
            self._send(t, "ACK", acked_type=code, acked_seq=seq, value=0)
        elif p.type == "RESEND":
            if not self.scan_id:
                return self._send(t, "NAK", acked_type=code, acked_seq=seq, code=5)
            self._send(t, "ACK", acked_type=code, acked_seq=seq, value=0)
            bits = f["bits"]
            for j in range(8 * len(bits)):
                i = f["first"] + j
                if bits[j >> 3] & (1 << (j & 7)) and i < self.n:
                    self._send(t, "FEATURES", scan_id=self.scan_id, first=i, records=[feature(i)])
            if f["flags"] & 1:
                self._send(t, "SCAN_END", **self._end())
        elif p.type == "RAW_REQ":
            if f["scan_id"] != self.scan_id or not self.scan_id:
                return self._send(t, "NAK", acked_type=code, acked_seq=seq, code=5)
            self._send(t, "ACK", acked_type=code, acked_seq=seq, value=0)
            for m, first in enumerate(range(f["first"], f["first"] + f["count"], 120)):
                n = min(120, f["first"] + f["count"] - first)
                self._send(t + (m + 1) * self.raw_gap_s, "RAW", scan_id=self.scan_id,
                           kind=f["kind"], first=first,
                           samples=[(first + j) % 4096 for j in range(n)])
            self.answered_t = max(self.answered_t, t + (m + 1) * self.raw_gap_s)
        elif p.type == "POSE_REQ":
            if not (repeated and seq == self.last_pose_seq) and f["op"]:
                self.poses_set += 1
            self.last_pose_seq = seq
            self._send(t, "POSE", x_mm=f["x_mm"], y_mm=f["y_mm"], heading_cdeg=f["heading_cdeg"],
                       flags=0)

    def _end(self):
        return {"scan_id": self.scan_id, "count": self.n,
                "set_crc": set_crc([record(i) for i in range(self.n)]), "proc_us": 1000,
                "heap_peak": 1, "scan_ms": 2000, "tof_limit_ms": 2000, "lost_steps": 0,
                "pings_no_echo": 0, "pings": 360}

    def sent_of(self, type_name):
        return sum(1 for _, t in self.received if t == type_name)


class FakePipe:
    """The session's pipe to a FakeBoard: due bytes now; a wait moves the fake clock on."""

    name = "fake"

    def __init__(self, board):
        self.board = board
        self.clock = board.clock

    def write(self, data):
        self.board.feed(bytes(data), self.clock.t)

    def read(self, wait_s):
        board = self.board
        now = self.clock.t
        if not any(d <= now for d, _ in board.out):
            later = [d for d, _ in board.out if d > now]
            nxt = min(later) if later else None
            self.clock.t = nxt if nxt is not None and nxt <= now + wait_s else now + wait_s
        now = self.clock.t
        ready = sorted((d, b) for d, b in board.out if d <= now)
        board.out = [(d, b) for d, b in board.out if d > now]
        return b"".join(b for _, b in ready)

    def break_input(self):
        pass

    def close(self):
        pass


@pytest.fixture
def fake():
    clock = FakeClock()
    board = FakeBoard(clock)
    return clock, board


def session(board, clock, **kw):
    kw.setdefault("progress", False)
    return Device(None, pipe=FakePipe(board), clock=clock, **kw)


def damaged_session(board, clock):
    """A session whose round trips have been timed (5 INFO exchanges, 4 ms each) and whose line
    then damaged one frame (a runt that fails its CRC) before a sixth INFO."""
    dev = session(board, clock)
    for _ in range(5):
        dev.handshake()
    board.out.append((clock.t, b"\x05\x01\x02\x03\x04\x00"))  # a frame the line damaged
    dev.handshake()
    return dev


def expected_records(n=30):
    return [record(i) for i in range(n)]


def test_the_fake_board_is_scanned_whole_on_a_quiet_line(fake):
    # the reference for the delay cases below: one SCAN, no retry, no repair
    clock, board = fake
    dev = session(board, clock)
    r = dev.scan()
    assert r["records"] == expected_records() and r["end"]["count"] == 30
    assert dev.repairs["retries"] == 0 and dev.repairs["resend_requests"] == 0
    assert board.sent_of("SCAN") == 1
    # a 2 s revolution and a few ms of answers: the scan's fake duration
    assert 2.0 <= clock.t < 2.5


def test_an_answer_two_seconds_late_is_taken_after_three_tries(fake):
    # the board takes 2 s to answer POSE_REQ (a loaded host, a board busy with its own work):
    # tries at 0, 0.5 and 1.5 s (waits 0.5, 1, 2 s: the clean line's doubling), one seq, the
    # first try's answer taken when it comes; the board placed the robot once
    clock, board = fake
    dev = session(board, clock)
    board.delay["POSE_REQ"] = 2.0
    t0 = clock.t
    pose, blocked = dev.pose(set_to=(2600, 2700, 90.0))
    assert pose == (2600, 2700, 90.0) and not blocked
    assert 2.0 <= clock.t - t0 < 2.1
    assert board.sent_of("POSE_REQ") == 3 and board.poses_set == 1


def test_an_answer_nine_seconds_late_still_counts_and_silence_past_the_limit_is_no_answer(fake):
    clock, board = fake
    dev = session(board, clock)
    board.delay["POSE_REQ"] = 9.0
    t0 = clock.t
    assert dev.pose(set_to=(1000, 1500)) == ((1000, 1500, 0.0), False)
    assert 9.0 <= clock.t - t0 < 9.1
    # the next POSE_REQ is not answered by a late answer to one of the six tries of that one
    # (POSE names no request): the session lets them pass first (sync)
    board.delay["POSE_REQ"] = 0.0
    assert dev.pose(set_to=(2000, 2500)) == ((2000, 2500, 0.0), False)
    # an answer later than NO_ANSWER_S: the board counts as silent, after that much silence
    board.delay["POSE_REQ"] = 30.0
    t0 = clock.t
    with pytest.raises(DeviceError, match="no answer to POSE_REQ.*nothing from the board for 1"):
        dev.pose()
    # the tries wait 0.5, 1, 2, 2, ... s: the last one that ends past NO_ANSWER_S ends it
    assert NO_ANSWER_S <= clock.t - t0 <= NO_ANSWER_S + MAX_TRY_S


def test_a_silent_board_is_no_answer_after_ten_seconds_however_fast_it_answered_before(fake):
    # round trips of 4 ms timed first (as on a pty), then the board goes silent: the patience is
    # not four of those round trips but NO_ANSWER_S
    clock, board = fake
    dev = session(board, clock)
    for _ in range(5):
        dev.handshake()
    assert dev._rtt < 0.01
    board.silent = True
    t0 = clock.t
    with pytest.raises(DeviceError, match="no answer to INFO_REQ"):
        dev.handshake()
    assert NO_ANSWER_S <= clock.t - t0 <= NO_ANSWER_S + MAX_TRY_S
    # and tried seven times in those 10 s (0.5 + 1 + 2 + 2 + 2 + 2 + 2), not 200 times
    assert dev.repairs["retries"] == 6


def test_a_five_second_stall_mid_scan_keeps_the_host_waiting(fake):
    # after the third PROGRESS the board neither reads nor sends for 5 s (its process without
    # CPU): the session's silence limit passes, its probe waits out the stall, and the scan is
    # taken whole; the board scanned once
    clock, board = fake
    dev = session(board, clock)
    t_scan = clock.t
    board.stall(t_scan + 0.8, t_scan + 5.8)
    r = dev.scan()
    assert r["records"] == expected_records()
    assert board.sent_of("SCAN") == 1 and r["scan_id"] == 1
    assert clock.t - t_scan >= 5.8


def test_a_nine_second_stall_before_the_scan_is_acknowledged_is_waited_out(fake):
    # the SCAN reaches a board that is stalled for 9 s: tries at 0, 0.5, 1.5, 3.5, 5.5, 7.5 s
    # (one seq: the board ACKs the first and the retries with the same scan id), one scan
    clock, board = fake
    dev = session(board, clock)
    board.stall(clock.t, clock.t + 9.0)
    r = dev.scan()
    assert r["records"] == expected_records() and r["scan_id"] == 1


def test_a_round_trip_twenty_times_slower_than_the_learned_one_is_no_failure(fake):
    # 4 ms round trips learned, then every answer takes 80 ms (20 times the learned one): each
    # command is answered by its first try on a clean line (a try waits 0.5 s whatever was
    # learned), the scan is whole and nothing is asked twice
    clock, board = fake
    dev = session(board, clock)
    for _ in range(5):
        dev.handshake()
    board.latency_s = 0.08
    r = dev.scan()
    dev.pose(set_to=(1000, 1000))
    raw = dev.raw(r["scan_id"], 1, 360)
    assert r["records"] == expected_records() and raw == [i % 4096 for i in range(360)]
    assert dev.repairs["retries"] == 0
    assert board.sent_of("SCAN") == 1 and board.sent_of("POSE_REQ") == 1


def test_a_round_trip_twenty_times_slower_on_a_damaged_line_is_retried_not_failed(fake):
    # once the line has damaged a frame the tries follow the learned round trip (4 x 4 ms, at
    # least 50 ms); answers then take 80 ms: POSE_REQ goes out again before its answer, the
    # late answer counts (one seq), and the board places the robot once
    clock, board = fake
    dev = damaged_session(board, clock)
    assert dev._line_damage() == 1
    board.latency_s = 0.08
    dev.pose(set_to=(1200, 800, 45.0))
    assert board.sent_of("POSE_REQ") >= 2 and board.poses_set == 1


def test_answers_lost_to_damage_are_asked_for_again_at_once_in_copies(fake):
    # the first six INFO answers arrive damaged (CRC): the damaged answer ends the first try at
    # once, and the second goes out in 8 copies: after one damaged frame of 39 bytes the line's
    # byte survival is estimated s = (0.5 / 2)**(1/39) = 0.965, an INFO_REQ (12 bytes) and its
    # INFO (40) arrive whole with s**52 = 0.157, and a 90 % chance needs 14 copies (0.843**14 <
    # 0.1), capped at 8. Copies 2-6 are answered damaged, the 7th whole: one retry, 9 INFO_REQs,
    # 24 ms of fake time (the 20 ms read slice that ended the first try, the 4 ms answer)
    clock, board = fake
    board.damage_next = 6
    dev = session(board, clock)
    assert dev.info["board_id"] == board.board_id
    assert board.sent_of("INFO_REQ") == 9 and dev.repairs["retries"] == 1
    assert clock.t < 0.03
    # (the six late answers let pass: they name no request) and then silence on that line: tries
    # every 0.5 s until the session's patience (20 s) is spent
    dev.sync()
    board.silent = True
    t0, tries0 = clock.t, dev.repairs["retries"]
    with pytest.raises(DeviceError, match="no answer to INFO_REQ: the link is bad"):
        dev.handshake()
    assert 20.0 <= clock.t - t0 <= 21.0
    assert dev.repairs["retries"] - tries0 >= 38  # 20 s / (0.5 s or four round trips)


def test_features_in_bursts_with_long_gaps_are_collected_whole(fake):
    # the first pass's FEATURES frames come 0.4 s apart (longer than the gap that ends a burst):
    # the session asks again for what has not come yet, and the scan is whole, with no failure
    clock, board = fake
    board.n = 60  # five frames
    board.gap_s = 0.4
    dev = session(board, clock)
    r = dev.scan()
    assert r["records"] == expected_records(60)
    assert r["end"]["set_crc"] == set_crc(r["records"])


def test_a_board_that_restarts_mid_scan_is_scanned_again(fake):
    # the board resets 1 s into the revolution (its scan forgotten, 1.5 s to boot): the probe
    # meets NO_SUCH_SCAN, the session checks it is the same board and scans again, once
    clock, board = fake
    dev = session(board, clock)
    t_reset = clock.t + 1.0
    board.restart(t_reset, boot_s=1.5)
    r = dev.scan()
    assert r["records"] == expected_records()
    assert dev.repairs["board_restarts"] == 1
    assert [t >= t_reset for t, what in board.received if what == "SCAN"] == [False, True]
    assert dev.info["board_id"] == board.board_id


def test_another_board_on_the_port_is_noticed_and_not_talked_to(fake):
    # the same "restart", but what answers afterwards is another board (a port re-used): the
    # session's INFO after the lost scan shows another board_id, and the scan is refused
    clock, board = fake
    dev = session(board, clock)
    first = dev.info["board_id"]
    t_reset = clock.t + 1.0
    board.restart(t_reset, boot_s=1.5, new_id=0x0BADCAFE)
    with pytest.raises(OtherBoard, match="another board answers now \\(board id 0badcafe; the "
                                         "session began with %08x\\)" % first):
        dev.scan()
    # no SCAN reached the other board: the scan before the reset was the only one
    assert [t >= t_reset for t, what in board.received if what == "SCAN"] == [False]


def test_a_scan_that_reports_progress_slowly_is_waited_for(fake):
    # an emulated board 20 times slower than real time: a 2 s revolution takes 40 s, a PROGRESS
    # every 5 s; the session probes in between (NAK BUSY: still scanning) and takes it whole
    clock, board = fake
    board.turn_s = 40.0
    dev = session(board, clock)
    t0 = clock.t
    r = dev.scan()
    assert r["records"] == expected_records() and clock.t - t0 >= 40.0


def test_the_capture_holds_both_directions_with_their_times(fake):
    # a session's capture: the host's frames (direction 0) and the board's (1), each record
    # timed on the session's clock; decoded again, they are the session's INFO_REQ and SCAN and
    # the board's INFO, ACK, PROGRESS, FEATURES and SCAN_END
    clock, board = fake
    out = io.BytesIO()
    dev = Device(None, pipe=FakePipe(board), clock=clock, progress=False, capture=out)
    r = dev.scan()
    dev.close()
    data = out.getvalue()
    assert data.startswith(CAPTURE_MAGIC)
    records = read_capture(data)
    times = [t for _, t, _ in records]
    assert times == sorted(times) and times[-1] >= 2_000_000  # µs: the 2 s revolution
    to_board = StreamDecoder().feed(b"".join(b for d, _, b in records if d == TO_BOARD))
    to_host = StreamDecoder().feed(b"".join(b for d, _, b in records if d == TO_HOST))
    assert [p.type for p in to_board] == ["INFO_REQ", "SCAN"]
    types = [p.type for p in to_host]
    assert types[:2] == ["INFO", "ACK"] and types[-1] == "SCAN_END"
    got = [tuple(rec.values()) for p in to_host if p.type == "FEATURES"
           for rec in p.fields["records"]]
    assert got == r["records"]


def test_a_board_still_booting_is_asked_every_half_second_until_it_answers(fake):
    # the session's first INFO_REQ reaches a board that boots for 3 s (the bytes die with the old
    # process): nothing has come back yet, so the tries stay 0.5 s apart (at 0, 0.5, ... 3.0 s)
    # instead of stretching to 1 and 2 s, and the first one after the boot is answered at once
    clock, board = fake
    board.restart(0.0, boot_s=3.0)
    dev = session(board, clock)
    assert dev.info["board_id"] == board.board_id
    assert dev.repairs["retries"] == 6 and 3.0 <= clock.t < 3.05
    assert [t for t, what in board.received] == [3.0]  # the seventh try, the first it read
    # then the line is known clean and the board alive: a late answer is waited for with the
    # clean line's doubling (0.5, 1, 2 s), as in test_an_answer_two_seconds_late_...
    board.delay["POSE_REQ"] = 2.0
    t0 = clock.t
    dev.pose(set_to=(1000, 1000))
    assert board.sent_of("POSE_REQ") == 3 and 2.0 <= clock.t - t0 < 2.1


def test_a_scan_whose_acks_are_lost_is_followed_from_its_progress(fake):
    # every ACK and NAK of the scan's start is lost (what a damaged line does to short frames
    # often): the scan's own PROGRESS shows the SCAN arrived, and the session follows that scan
    # at once instead of asking again until its patience (20 s) is spent; the board scanned once
    clock, board = fake
    dev = session(board, clock)
    board.lose = lambda type_name, fields: type_name in ("ACK", "NAK")
    t0 = clock.t
    r = dev.scan()
    assert r["records"] == expected_records() and r["scan_id"] == 1
    assert board.sent_of("SCAN") == 1 and dev.repairs["retries"] == 0
    assert clock.t - t0 < 2.5  # the 2 s revolution and its answers


def test_a_scan_whose_end_is_lost_is_asked_for_after_a_burst_not_a_silence(fake):
    # the processed PROGRESS and the first pass's SCAN_END are lost: the FEATURES show the scan
    # is processed, so the end is asked for (the probe, then RESEND) once their burst stops, not
    # after the 5 s silence that waits for a board still turning
    clock, board = fake
    dev = session(board, clock)
    lost = {"end": 0}

    def lose(type_name, fields):
        if type_name == "PROGRESS" and fields["phase"] == 1:
            return True
        if type_name == "SCAN_END" and not lost["end"]:
            lost["end"] = 1
            return True
        return False

    board.lose = lose
    t0 = clock.t
    r = dev.scan()
    assert r["records"] == expected_records() and lost["end"] == 1
    assert clock.t - t0 < 3.0  # 2 s of revolution, a burst's gap (0.25 s at most), the probe


def test_a_lost_scan_is_sent_again_in_copies_on_a_damaged_line(fake):
    # a line that has damaged one frame of eight (7 whole, 286 bytes: byte survival s =
    # (7.5 / 9)**(1/35.75) = 0.9949, a 31-byte command arrives with s**31 = 0.854, two copies give
    # 98 %): the first SCAN is lost; its retry 50 ms later (four 4 ms round trips, at least 50 ms)
    # goes out in two copies, the first starts the scan, the second meets BUSY for the same seq
    # (the scan it started runs), and the scan's ACK, ahead of that NAK, gives its id: one scan
    clock, board = fake
    dev = damaged_session(board, clock)
    assert dev.frame_plan()[2] == 2
    board.deaf = 1
    t0, tries0 = clock.t, dev.repairs["retries"]
    r = dev.scan()
    assert r["records"] == expected_records() and r["scan_id"] == 1
    assert [round(t - t0, 3) for t, what in board.received if what == "SCAN"] == [0.05, 0.05]
    assert dev.repairs["retries"] - tries0 == 1


def test_a_slow_boards_raw_profile_is_fetched_with_one_request(fake):
    # a board that builds each RAW frame in 0.6 s (an emulated board 20 times slower than real
    # time): the 3600 intensity samples come as 30 frames over 18 s on a clean line. A gap there
    # is a slow board, not a lost frame: one request, nothing asked twice (the session asked for
    # the missing samples again after every gap of two learned round trips: 191 requests, 130 s)
    clock, board = fake
    dev = session(board, clock)
    r = dev.scan()
    board.raw_gap_s = 0.6
    t0 = clock.t
    assert dev.raw(r["scan_id"], 0, 3600) == [i % 4096 for i in range(3600)]
    assert board.sent_of("RAW_REQ") == 1 and dev.repairs["retries"] == 0
    assert 18.0 <= clock.t - t0 < 18.1


class FaultyPipe(FakePipe):
    """A FakePipe behind the bench's fault model (rig/faultline.Faults, seeded): flip rate f and
    drop rate f/2 per byte, both directions."""

    def __init__(self, board, flip, seed):
        super().__init__(board)
        self.to_board = Faults(flip=flip, drop=flip / 2, seed=2 * seed)
        self.to_host = Faults(flip=flip, drop=flip / 2, seed=2 * seed + 1)

    def write(self, data):
        super().write(self.to_board.apply(bytes(data), 0.0))

    def read(self, wait_s):
        data = super().read(wait_s)
        return self.to_host.apply(data, 0.0) if data else data


def test_the_handshake_through_a_five_percent_line_asks_in_copies(monkeypatch):
    # 5 % of bytes flipped and 2.5 % dropped, both ways (the bench's 5 % line): a byte survives
    # with s = 0.925. An INFO_REQ (11 bytes after its leading delimiter) arrives with 0.925**11 =
    # 0.42 and its INFO (40 bytes) whole with 0.925**40 = 0.044: one copy per try succeeds with
    # 0.019, 54 tries on average (what the session did when a try sent one copy, and its tries
    # before the first damaged frame waited 1 and 2 s). Once the line has shown damage a try sends
    # 8 copies (1 - 0.981**8 = 0.14 a try: 7 tries), after about 1 / 0.42 = 2.4 tries before the
    # first damaged answer: about 9.5 tries, 8.5 retries a handshake. Over 20 seeded lines the
    # mean is bounded by 16 (the spread of the mean of 20 is about 1.5 tries), far from 54.
    monkeypatch.setattr("omnihoming.link.policy.os.urandom", lambda n: bytes(n))  # seq 0: seeded
    retries, seconds = [], []
    for seed in range(1, 21):
        clock = FakeClock()
        board = FakeBoard(clock)
        dev = Device(None, pipe=FaultyPipe(board, 0.05, seed), clock=clock, progress=False)
        assert dev.info["board_id"] == board.board_id
        retries.append(dev.repairs["retries"])
        seconds.append(clock.t)
    assert sum(retries) / len(retries) <= 16.0
    # tries 50 ms apart once damaged (four 4 ms round trips at least 50 ms), 0.5 s before
    assert sorted(seconds)[10] < 2.0

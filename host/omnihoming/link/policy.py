"""The request/retry policy of a link session: commands sent over a byte pipe, their answers
matched, retries paced, silence judged.

``Link(pipe, clock)`` is everything of a session but the scan collection (``link/collect.py``)
and the board's own commands (``link/session.py``): the stream decoder, sequence numbers,
``request`` (send, wait for the answer by type and seq, retry, fail clearly), ``sync``, the INFO
``handshake`` (version, fingerprint, the board's identity) and the line's damage estimate that
sizes frames and paces retries on a damaged line.

Timing (PROTOCOL.md "Answers", README "When the board does not answer"):

* A try waits ``ack_timeout_s`` (0.5 s) for its answer; on a clean line, once the board has
  answered in this session, each further try waits twice as long, up to ``MAX_TRY_S`` (2 s): a
  retry is cheap for the board (a retry of SCAN, POSE or RESEND is recognised by its seq and not
  acted on twice), but a busy board is not hurried. Before anything has come back the tries stay
  0.5 s apart. On a line that has damaged frames, tries follow the round trip learned from
  answers (four round trips, at least 50 ms), since there most silences are a lost frame, not a
  slow board, and a try sends copies (``copies``): an INFO_REQ or POSE_REQ as many as its long
  answer needs, since any copy's answer will do.
* A command fails as "no answer" only when the board has sent nothing at all for
  ``NO_ANSWER_S`` (10 s) since it was sent: learned round trips never shorten that. A board that
  keeps sending (a busy board's NAK BUSY, a scan's PROGRESS, answers to something else) is not
  silent; the command then fails when nothing answers it for ``repair_s`` (20 s).
* Every time comes from ``clock.now()`` and every wait is a ``pipe.read(wait_s)``: a test's pipe
  with its own clock runs minutes of board time in milliseconds.
"""

import os
import sys

from omnihoming.errors import DeviceError
from omnihoming.link.codec import encode_frame
from omnihoming.link.schema import (BOARD_KINDS, CRC_SIZE, FEATURE_SIZE, FEATURES_PER_FRAME,
                                    FINGERPRINT, HEADER_SIZE, MAX_COPIES, NAK_CODES, PAYLOADS,
                                    PROTO_VERSION, TYPE_CODES)
from omnihoming.link.stream import StreamDecoder
from omnihoming.link.transport import Capture, MonotonicClock

# A command's answer comes within milliseconds (a USB or pty board) to ~25 ms (a 258-byte frame at
# 115200 baud); the first try waits 0.5 s, which allows for a loaded host.
ACK_TIMEOUT_S = 0.5
#: The longest one try waits on a clean line before the command is sent again.
MAX_TRY_S = 2.0
#: Silence, from the command on, after which a board is taken for silent ("no answer"): longer
#: than a loaded host (load 8 on 2 cores) or an emulated board (20x slower than an RP2040) keeps
#: a working board from answering, short enough for a user waiting on a board that is gone.
NO_ANSWER_S = 10.0
#: ``retries`` None: the patience is NO_ANSWER_S; a number: that many tries of ``ack_timeout_s``
#: (a caller that wants a quick answer or none: a board still booting, a scan being stopped).
RETRIES = None
# Once answers have been timed on a damaged line, a try waits four round trips (at least 50 ms):
# there the session asks again quickly instead of waiting out 0.5 s each time.
_MIN_TRY_S = 0.05
# How long a command or a repair may go on with nothing new getting through before the session
# says the link is too bad (progress resets the clock).
PATIENCE_S = 20.0
# However much trickles through, opening the session and a scan on a damaged line end within this.
GIVE_UP_S = 60.0
# On-wire bytes of a FEATURES frame beyond its records (header 5, preamble 5, CRC 4, about 2 of
# COBS and delimiter), and of a RESEND beyond its bitmap (the same, its 8-byte head, the 0x00
# the host sends first): for sizing frames to the line.
_FEATURES_OVERHEAD = 16
_RESEND_OVERHEAD = 23
#: On-wire bytes of the answers that name no request (header, payload, CRC, COBS's code byte and
#: the delimiter): INFO 40, POSE 22. Any copy's answer answers the command, so on a damaged line
#: a try sends copies until one copy and its answer are likely to arrive whole (``copies``).
_ANSWER_BYTES = {name: HEADER_SIZE + PAYLOADS[name].sizeof() + CRC_SIZE + 2
                 for name in ("INFO", "POSE")}
#: The most copies of an INFO_REQ / POSE_REQ one try sends (each is answered; the RESEND cap).
_MAX_ASKS = 8


class AtRepl(DeviceError):
    """The board answers as MicroPython's REPL, not the link service (a flash interrupted, the
    REPL command, a firmware that stopped): ``homing flash`` restarts it."""


class BoardRestarted(DeviceError):
    """The board forgot a scan in progress: it was reset (or its process restarted)."""


class OtherBoard(DeviceError):
    """Another board answers on the session's port than the one the session began with (a port
    name re-used: a pty number, a USB device enumerated again)."""


class NakError(DeviceError):
    """The board refused a command: ``code`` is the NAK code, ``attempt`` the try that met it."""

    def __init__(self, message, code, attempt):
        super().__init__(message)
        self.code = code
        self.attempt = attempt


#: What MicroPython's REPL sends back when it is handed frames: its banner, its prompts (friendly,
#: paste mode, raw REPL) and the replies of a raw REPL.
_REPL_SIGNS = (b"\r\n>>> ", b"MicroPython ", b"paste mode; Ctrl-C to cancel", b"\r\n=== ",
               b"raw REPL; CTRL-B to exit", b"Type \"help()\" for more information")
_HEARD_TAIL_BYTES = 512


def at_repl(heard):
    """True when ``heard`` (the last bytes a port sent) is MicroPython's REPL talking."""
    return any(sign in heard for sign in _REPL_SIGNS)


def repl_message(port):
    return ("%s: the board is at MicroPython's REPL, not running the link service (an interrupted "
            "flash, or its firmware stopped); 'homing flash --port %s' restarts it" % (port, port))


def copies_for(p, cap):
    """How many copies of a frame that arrives with probability ``p`` give a 90 % chance that
    one does (1 .. cap)."""
    n = 1
    while n < cap and (1.0 - p) ** n > 0.1:
        n += 1
    return n


class Link:
    """Requests and answers over ``pipe`` (see the module's docstring); ``close()`` ends it."""

    def __init__(self, pipe, clock=MonotonicClock, silence_s=5.0, ack_timeout_s=None,
                 retries=None, repair_s=PATIENCE_S, give_up_s=GIVE_UP_S):
        self.pipe = pipe
        self.clock = clock
        self.port_name = pipe.name
        self.silence_s = silence_s
        self.ack_timeout_s = ACK_TIMEOUT_S if ack_timeout_s is None else ack_timeout_s
        self.retries = RETRIES if retries is None else retries
        # How long a command or a scan's repair may go on with nothing new getting through before
        # the session says the link is too bad; whatever gets through starts the clock again.
        self.repair_s = repair_s
        # However much trickles through, opening the session and its first scan (or any later
        # scan) on a damaged line end within give_up_s: complete, or with the same clear failure.
        self.give_up_s = give_up_s
        self._budget_from = clock.now()
        # What the session had to repair (reported by `homing scan --json` under "link").
        self.repairs = {"retries": 0, "resend_requests": 0, "resend_frames": 0, "raw_requests": 0,
                        "board_restarts": 0, "set_crc_mismatches": 0}
        self._valid_end = 0  # stream offset just past the last valid frame received
        self._first_rx = None  # when the first bytes after the last command arrived
        self._last_rx = None  # when bytes last arrived
        self._rtt = None  # smoothed round trip of answered commands (s); None until one is timed
        self._unanswered = 0  # requests in a row that got nothing back (see try_request)
        self._late_answers = False  # an INFO / POSE answered after retries: sync before the next
        # A session starts its sequence numbers anywhere: a new host must not look like the
        # previous one retrying (PROTOCOL.md "Answers", repeated SCAN).
        self.seq = int.from_bytes(os.urandom(2), "little")
        self.decoder = StreamDecoder()
        self.logs = []  # (level, text) of LOG packets received
        self.info = None
        self.board_id = None  # the identity of the board the session began with (INFO)
        self.bytes_in = 0
        self.heard = bytearray()  # the last bytes received, to recognise the REPL (at_repl)
        self.bytes_by_type = {}  # packet type -> bytes on the wire received (delimiters included)
        self._queue = []

    # -- the pipe ------------------------------------------------------------------------------
    def close(self):
        pipe, self.pipe = getattr(self, "pipe", None), None
        if pipe is not None:
            pipe.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def capture_to(self, out):
        """From now on write the link's bytes, both ways, to ``out`` (a binary file:
        ``transport.Capture``); the capture begins with an INFO exchange (the board's identity
        and state, checked again)."""
        self.pipe = Capture(self._pipe(), out, self.clock)
        self.info = self.handshake()

    def _pipe(self):
        if self.pipe is None:
            raise DeviceError("%s: the session is closed" % self.port_name)
        return self.pipe

    def _write(self, frame):
        # A leading delimiter ends whatever garbage the board may hold before our frame (line
        # noise, a half-sent frame of a killed host): the board then sees an empty frame, which it
        # ignores (PROTOCOL.md "Receiving"), instead of a damaged command.
        self._pipe().write(b"\x00" + frame)

    def write_raw(self, data):
        """Bytes as they are (no delimiter first): keystrokes for a REPL."""
        self._pipe().write(data)

    def send(self, type_name, **fields):
        """Send one command; returns its sequence number."""
        seq = self.next_seq()
        self._write(encode_frame(type_name, seq, **fields))
        return seq

    def next_seq(self):
        seq = self.seq
        self.seq = (seq + 1) & 0xFFFF
        return seq

    def _read(self, wait_s=0.05):
        """Packets from what the pipe has now (waiting up to ``wait_s`` for a first byte)."""
        data = self._pipe().read(wait_s)
        if not data:
            return []
        now = self.clock.now()
        if self._first_rx is None:
            self._first_rx = now  # times a round trip (see request)
        self._last_rx = now
        self.bytes_in += len(data)
        self.heard += data
        del self.heard[:-_HEARD_TAIL_BYTES]
        packets = self.decoder.feed(data)
        out = []
        for p in packets:
            if p.offset is not None:
                self._valid_end = max(self._valid_end, p.offset + p.size)
            self.bytes_by_type[p.type] = self.bytes_by_type.get(p.type, 0) + p.size
            if p.type == "LOG":
                self.logs.append((p.fields["level"], p.fields["text"]))
                if p.fields["level"] >= 2:
                    print("board: %s" % p.fields["text"], file=sys.stderr)
                continue
            if p.type == "INFO":
                self._check_identity(p.fields)
            out.append(p)
        return out

    def next_packet(self, timeout_s):
        """The next packet (LOG aside) within ``timeout_s`` of silence, else None."""
        if self._queue:
            return self._queue.pop(0)
        now = self.clock.now()
        deadline = now + timeout_s
        while True:
            packets = self._read(max(0.0, min(0.05, deadline - now)))
            if packets:
                self._queue.extend(packets[1:])
                return packets[0]
            now = self.clock.now()
            if now >= deadline:
                return None

    # -- what went wrong -----------------------------------------------------------------------
    def _mismatch(self):
        """A clear message when the board's frames were refused for version / fingerprint."""
        c = self.decoder.counters
        if c["version"] or c["fingerprint"]:
            why = self.decoder.last_error[1] if self.decoder.last_error else ""
            return ("%s speaks another link protocol build (this host: version %d, fingerprint "
                    "0x%02x; %s). Flash this host's firmware: homing flash --port %s."
                    % (self.port_name, PROTO_VERSION, FINGERPRINT, why, self.port_name))
        return None

    def silent(self, what, waited_s=None):
        """The error for a command nothing answered (its cause, as far as the bytes tell)."""
        msg = self._mismatch()
        if msg:
            return DeviceError(msg)
        if not self.decoder.counters["frames_ok"] and at_repl(self.heard):
            return AtRepl(repl_message(self.port_name))
        if self._damage_count():
            err = DeviceError("%s: no answer to %s: the link is bad, it damages the frames (%s); "
                              "check the cable, the port and the baud rate"
                              % (self.port_name, what, self._damage()))
            err.damaged = True
            return err
        if self.bytes_in and not self.decoder.counters["frames_ok"]:
            extra = " (it sent %d bytes but no valid frame: is it at the REPL or another program?)" \
                % self.bytes_in
        elif not self.bytes_in:
            # Nothing at all: a board that is off, hung or not running this firmware, or a line
            # that loses everything (the board never answers a command it received damaged).
            extra = ": the board is silent, or the link is bad (check the cable, the port and " \
                "the baud rate; is the board running this firmware?)"
        else:
            extra = ""
        if waited_s is not None:
            extra += " (nothing from the board for %.0f s)" % waited_s
        return DeviceError("%s: no answer to %s%s" % (self.port_name, what, extra))

    def _check_identity(self, fields):
        """INFO from another board than the session's (its ``board_id``): OtherBoard."""
        got = fields.get("board_id")
        if self.board_id is None or got is None or got == self.board_id:
            return
        raise OtherBoard("%s: another board answers now (board id %08x; the session began with "
                         "%08x): the port was given to another board; start again to use it"
                         % (self.port_name, got, self.board_id))

    # -- requests ------------------------------------------------------------------------------
    def patience_s(self, tries=None):
        """Silence after which a command counts as unanswered (see the module's docstring)."""
        tries = tries or self.retries
        return NO_ANSWER_S if tries is None else tries * self.ack_timeout_s

    def request(self, type_name, answer=("ACK",), tries=None, shows=None, **fields):
        """Send a command and wait for its answer (retried); returns the answer packet.

        ``answer`` names the packet types that answer it (ACK, or INFO / POSE); a NAK for this
        command raises NakError with its code. The tries share one seq, so a late answer to the
        first try is as good as the answer to the second. A try waits ``try_s(attempt)`` (REPL:
        ``ack_timeout_s``) and ends at once when as many damaged frames as it sent copies have
        arrived (most likely its answers, lost). The command fails when the board sends nothing at all for ``patience_s(tries)`` on
        a line that has damaged nothing (a silent board), or when nothing answers it for
        ``repair_s`` (a board busy with something else, a line that damages everything).

        ``shows``: a test of other packets that show the command arrived though its answer was
        lost (a PROGRESS of the scan a SCAN started); such a packet ends the tries as an answer
        would, and is returned, itself and what came before it queued for the caller.
        """
        clock = self.clock
        code = TYPE_CODES[type_name]
        if self._late_answers and ("INFO" in answer or "POSE" in answer):
            # the board answered every try of an earlier INFO_REQ / POSE_REQ, and those answers
            # name no request: let them pass first, or one would be taken for this one's
            self._late_answers = False
            self.sync()
        # Every try is the same frame, same seq: the board knows a repeated SCAN (or POSE_REQ,
        # RESEND) for a retransmission and does not act twice (PROTOCOL.md "Retransmissions").
        seq = self.next_seq()
        frame = encode_frame(type_name, seq, **fields)
        deferred = []  # data that overtook a lost ACK: handed to the caller's collection loop
        attempt = 0
        start = clock.now()
        quiet_s = self.patience_s(tries)
        careful = type_name == "REPL"  # a second REPL would reach the REPL as text: no haste
        answers = False  # more than one answer may come (copies, or tries): see below
        while True:
            if attempt:
                self.repairs["retries"] += 1
            damage0 = self._line_damage()
            # sized to the line as it is now: a handshake learns of the damage during its tries
            copies = self.copies(type_name, answer, len(frame) + 1, attempt)
            answers = answers or attempt > 0 or copies > 1
            for _ in range(copies):
                self._write(frame)
            sent = clock.now()
            deadline = sent + (self.ack_timeout_s if careful else self.try_s(attempt))
            self._first_rx = None
            while True:
                now = clock.now()
                p = self.next_packet(max(0.0, min(deadline - now, 0.02)))
                if p is None:
                    if clock.now() >= deadline:
                        break
                    if self._line_damage() - damage0 >= copies and not self._queue:
                        break  # damaged frames: most likely the answers, lost; ask again now
                    continue
                mine = p.type in ("ACK", "NAK") and p.fields["acked_type"] == code \
                    and p.fields["acked_seq"] == seq
                if p.type == "NAK" and mine:
                    name = NAK_CODES.get(p.fields["code"], str(p.fields["code"]))
                    raise NakError("%s: board refused %s: %s" % (self.port_name, type_name, name),
                                   p.fields["code"], attempt)
                if p.type in answer and (p.type != "ACK" or mine):
                    self._timed((self._first_rx or clock.now()) - sent)
                    self._queue[:0] = deferred
                    if answers and p.type in ("INFO", "POSE"):
                        self._late_answers = True  # the other copies' answers may follow
                    return p
                if shows is not None and shows(p):
                    self._queue[:0] = deferred + [p]  # (no round trip: not an answer's time)
                    return p
                if p.type in ("FEATURES", "SCAN_END", "RAW", "PROGRESS", "ERROR") \
                        and len(deferred) < 1024:
                    deferred.append(p)
                # anything else (a late frame of an earlier exchange) is dropped
            if self._first_rx is not None:
                self._timed(self._first_rx - sent)  # a damaged answer times the round trip too
            if not self.decoder.counters["frames_ok"] and at_repl(self.heard):
                self._queue[:0] = deferred  # MicroPython's REPL answers every try the same way
                raise self.silent(type_name)
            attempt += 1
            now = clock.now()
            heard = start if self._last_rx is None else max(start, self._last_rx)
            if (not self._line_damage() and now - heard >= quiet_s) \
                    or now - start > self.repair_s or self.over_budget():
                self._queue[:0] = deferred
                raise self.silent(type_name, now - heard if now - heard >= quiet_s else None)

    def _timed(self, rtt):
        """One round trip seen: the smoothed estimate follows it up fast, down slowly."""
        old = self._rtt
        self._rtt = rtt if old is None else (0.5 if rtt > old else 0.8) * old + \
            (0.5 if rtt > old else 0.2) * rtt

    def try_s(self, attempt=0):
        """How long try ``attempt`` (0 first) of a command waits for its answer before it is sent
        again: on a clean line ``ack_timeout_s``, doubling with each try up to MAX_TRY_S once the
        board has answered in this session; on a line that damages frames ``ack_timeout_s``, and
        once round trips have been timed four of them (at least 50 ms, at most
        ``ack_timeout_s``). An answer slower than that is not lost: every try has the same seq,
        and a late answer counts.

        Before anything has come back whole or damaged (a session's first INFO_REQ) the tries stay
        ``ack_timeout_s`` apart: a silence then tells a slow board from a lost request no better
        than later, and a damaged line loses a short command often (one of 12 bytes in about
        half its tries at 5 % of bytes flipped and 2.5 % dropped): stretched waits there cost
        seconds before the line shows its damage. The patience is NO_ANSWER_S all the same."""
        if not self._line_damage():
            if self.retries is not None or not self.decoder.counters["frames_ok"]:
                return self.ack_timeout_s  # counted tries, or no answer yet: even ones
            return max(self.ack_timeout_s, min(MAX_TRY_S, self.ack_timeout_s * 2 ** attempt))
        if self._rtt is None:  # damaged, nothing timed yet: most silences are a lost frame
            return self.ack_timeout_s
        return min(self.ack_timeout_s, max(_MIN_TRY_S, 4 * self._rtt))

    def copies(self, type_name, answer, frame_bytes, attempt=0):
        """How many copies of a command (``frame_bytes`` on the wire) try ``attempt`` sends: one on
        a line that has damaged nothing, and always one of REPL (a copy would reach the REPL as
        text) and of a SCAN's first try (its copy would meet BUSY from the scan the first copy
        started, which the first try takes for a scan nobody follows). On a damaged line an
        INFO_REQ or POSE_REQ goes out in as many copies (at most 8) as give a 90 % chance that
        one copy and its answer both arrive whole, since any copy's answer answers it (INFO, the
        longest answer, arrives whole with s**40 of byte survival s: 4 % at 5 % flipped and 2.5 %
        dropped); other commands, answered by a short ACK, in up to three: a SCAN's later tries
        too (there BUSY for its seq means the scan it started runs: it is followed)."""
        if type_name == "REPL" or not self._line_damage() or (type_name == "SCAN" and not attempt):
            return 1
        sizes = [_ANSWER_BYTES[a] for a in answer if a in _ANSWER_BYTES]
        if sizes:
            return copies_for(self.byte_survival() ** (frame_bytes + max(sizes)), _MAX_ASKS)
        return min(3, self.frame_plan()[2])

    def try_request(self, type_name, **fields):
        """``request`` that returns False when every try went unanswered on a damaged line; a
        board that sends nothing, not even damaged frames, through two requests in a row is
        silent: DeviceError. (On a line that damages 1.5 % of bytes a short command or its ACK is
        lost about one time in four: a run of losses through one request happens, through two
        practically never.)"""
        frames0, damage0 = self.decoder.counters["frames_ok"], self._damage_count()
        try:
            self.request(type_name, **fields)
            self._unanswered = 0
            return True
        except NakError:
            raise
        except DeviceError:
            if self.decoder.counters["frames_ok"] == frames0 and self._damage_count() == damage0:
                self._unanswered += 1
                if self._unanswered >= 2:
                    raise
            return False

    def over_budget(self):
        """True when a damaged line has used up the operation's give_up_s (see __init__)."""
        return bool(self._line_damage()) and self.clock.now() - self._budget_from > self.give_up_s

    def restart_budget(self):
        self._budget_from = self.clock.now()

    # -- the line ------------------------------------------------------------------------------
    def _line_damage(self):
        """Frames the line damaged (CRC, cut short, runts): a board that is there, behind a bad
        line. Text (a REPL, a boot error) runs into ``oversize`` instead and does not count."""
        c = self.decoder.counters
        return c.get("crc", 0) + c.get("truncated", 0) + c.get("runt", 0)

    def _damage_count(self):
        c = self.decoder.counters
        return sum(c.get(k, 0) for k in ("crc", "truncated", "oversize", "runt"))

    def _damage(self):
        c = self.decoder.counters
        return "frames refused: %d CRC, %d truncated, %d oversize, %d runt; %d bytes skipped" % (
            c.get("crc", 0), c.get("truncated", 0), c.get("oversize", 0), c.get("runt", 0),
            c.get("bytes_skipped", 0))

    def burst_s(self):
        """Silence that ends a burst of answer frames: they follow their ACK back to back (a
        13-record frame is 22 ms at 115200 baud, well under a millisecond on USB or a pty):
        0.25 s, or once round trips have been timed two of them, at least 60 ms. (Ending a burst
        early costs a RESEND of what did not come, never the scan.)"""
        if self._rtt is None:
            return min(0.25, self.ack_timeout_s)
        return min(0.25, self.ack_timeout_s, max(0.06, 2 * self._rtt))

    def byte_survival(self):
        """The fraction of bytes the line delivers intact, estimated from the frames received so
        far: a frame of L bytes arrives whole with s**L, so s = (whole / all frames)**(1 / L) at
        the mean frame length. 1.0 on a clean line (or before anything arrived)."""
        c = self.decoder.counters
        whole = c.get("frames_ok", 0)
        damaged = self._line_damage()
        if not damaged:
            return 1.0
        frames = whole + damaged
        mean_len = max(10.0, float(self.bytes_in) / frames)
        return ((whole + 0.5) / (frames + 1.0)) ** (1.0 / mean_len)

    def frame_plan(self):
        """``(frame_records, copies, command_copies)`` for this line: the most records per
        FEATURES frame that still arrives whole at least half the time (at least 1); how often
        the board sends each repair frame, and the host each RESEND, for a 90 % chance that one
        gets through (capped)."""
        s = self.byte_survival()
        k = FEATURES_PER_FRAME
        while k > 1 and s ** (_FEATURES_OVERHEAD + FEATURE_SIZE * k) < 0.5:
            k -= 1
        return (k, copies_for(s ** (_FEATURES_OVERHEAD + FEATURE_SIZE * k), MAX_COPIES),
                copies_for(s ** (_RESEND_OVERHEAD + 8), 8))

    def link_report(self):
        """What the session repaired, and what the decoder threw away, since the port was opened."""
        c = self.decoder.counters
        out = dict(self.repairs)
        out.update({k: c[k] for k in ("bytes_in", "bytes_skipped", "frames_ok", "crc", "truncated",
                                      "oversize", "runt", "seq_gaps", "seq_missing", "recovered")
                    if k in c})
        return out

    # -- the board -----------------------------------------------------------------------------
    def handshake(self):
        """INFO: checks protocol version and fingerprint; returns the INFO fields (a dict). The
        first INFO of a session fixes the board's identity (``board_id``); an INFO of another
        board later in the session raises OtherBoard.

        Twice the usual tries when they are counted: INFO is the longest answer a command gets
        (40 bytes on the wire), so a damaged line loses it most often, and every command begins
        with it.
        """
        p = self.request("INFO_REQ", answer=("INFO",),
                         tries=None if self.retries is None else 2 * self.retries)
        info = dict(p.fields)
        if info["proto_version"] != PROTO_VERSION or info["fingerprint"] != FINGERPRINT:
            raise DeviceError("%s runs link protocol version %d fingerprint 0x%02x; this host "
                              "speaks version %d fingerprint 0x%02x. Flash this host's firmware: "
                              "homing flash --port %s." % (self.port_name, info["proto_version"],
                                                          info["fingerprint"], PROTO_VERSION,
                                                          FINGERPRINT, self.port_name))
        info["board"] = BOARD_KINDS.get(info["board_kind"], "unknown(%d)" % info["board_kind"])
        info["firmware"] = "%d.%d.%d" % (info["fw_major"], info["fw_minor"], info["fw_patch"])
        if self.board_id is None:
            self.board_id = info.get("board_id")
        return info

    def sync(self):
        """Let everything still on its way from before pass: the answers to requests made before
        this one (an earlier session's, or tries already answered by a copy) are dropped.

        INFO and POSE name no request, so a late one is taken for the answer to the next INFO_REQ
        or POSE_REQ (its figures stale), and any late frame counts in the next scan's
        ``wire_bytes``. The board answers in order, so what precedes the answer to a request is
        older: the request is RAW_REQ of scan 0, which no board holds (ids start at 1), answered
        NAK NO_SUCH_SCAN (NAK BUSY while a scan runs); it changes nothing on the board.
        """
        self._late_answers = False  # (this is what lets them pass)
        try:
            self.request("RAW_REQ", scan_id=0, kind=0, first=0, count=1)
        except NakError:
            pass  # the answer: everything before it is gone
        self._queue.clear()

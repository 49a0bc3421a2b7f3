"""A session with a scanner board over a serial port (USB CDC, UART, or a virtual board's pty).

``Device(port)`` opens the port and does the INFO handshake, refusing a board whose protocol
version or schema fingerprint differs from this host's. Commands wait for their ACK (or the INFO /
POSE answer) with a timeout and are retried; a NAK raises ``DeviceError`` naming its code. ``scan()``
collects a whole scan: PROGRESS drives a progress bar on stderr, FEATURES are kept by index,
SCAN_END's count and set checksum are checked and whatever is missing or damaged is fetched again
with RESEND. ``raw()`` fetches the last scan's raw profiles. A board that stays silent longer than
``silence_s`` or whose port vanishes raises ``DeviceError``: the session never hangs.

The board answers INFO_REQ with INFO and POSE_REQ with POSE; every other command with ACK (SCAN's
carries the scan id) or NAK, then its data (firmware/service.py).
"""

import os
import struct
import sys
import time
import zlib

import serial

from omnihoming import progress
from omnihoming.errors import DeviceError
from omnihoming.link.codec import FEATURE_FIELDS, FEATURE_FORMAT, encode_frame, resend_fields
from omnihoming.link.schema import (BOARD_KINDS, ERROR_CODES, FEATURE_SIZE, FEATURES_PER_FRAME,
                                    FINGERPRINT, MAX_COPIES, MAX_RESEND_BITS, NAK_CODES,
                                    PROTO_VERSION, RAW_PER_FRAME, TYPE_CODES, Nak, Status)
from omnihoming.link.stream import StreamDecoder

_FEATURE_STRUCT = struct.Struct(FEATURE_FORMAT)
_RECORD_KEYS = FEATURE_FIELDS
# A command's answer comes within milliseconds (a USB or pty board) to ~25 ms (a 258-byte frame at
# 115200 baud); 0.5 s allows for a loaded host. Six tries: a line that loses one short frame in four
# still gets a command through (1 − 0.44⁶ ≈ 99 %), and a silent board is found in about 3 s.
ACK_TIMEOUT_S = 0.5
RETRIES = 6
# Once answers have been timed, a try waits four round trips (at least 50 ms): on a line that
# loses most short frames the session asks again quickly instead of waiting out 0.5 s each time.
_MIN_TRY_S = 0.05
# How long a command or a repair may go on with nothing new getting through before the session
# says the link is too bad (progress resets the clock).
_PATIENCE_S = 20.0
# On-wire bytes of a FEATURES frame beyond its records (header 5, preamble 5, CRC 4, about 2 of
# COBS and delimiter), and of a RESEND beyond its bitmap (the same, its 8-byte head, the 0x00
# the host sends first): for sizing frames to the line.
_GIVE_UP_S = 60.0
_FEATURES_OVERHEAD = 16
_RESEND_OVERHEAD = 23


class CannotOpen(DeviceError):
    """The port itself cannot be opened (absent, not a serial device, taken by another program)."""


class AtRepl(DeviceError):
    """The board answers as MicroPython's REPL, not the link service (a flash interrupted, the
    REPL command, a firmware that stopped): ``homing flash`` restarts it."""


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


class BoardRestarted(DeviceError):
    """The board forgot a scan in progress: it was reset (or its process restarted)."""


class NakError(DeviceError):
    """The board refused a command: ``code`` is the NAK code, ``attempt`` the try that met it."""

    def __init__(self, message, code, attempt):
        super().__init__(message)
        self.code = code
        self.attempt = attempt


def record_tuple(rec):
    """A FEATURES record (dict of PROTOCOL.md fields) as the edges module's integer tuple."""
    return tuple(int(rec[k]) for k in _RECORD_KEYS)


def set_crc(records):
    """CRC-32 of the feature records packed in index order (SCAN_END.set_crc)."""
    crc = 0
    for rec in records:
        crc = zlib.crc32(_FEATURE_STRUCT.pack(*rec), crc)
    return crc & 0xFFFFFFFF


def _copies(p, cap):
    """How many copies of a frame that arrives with probability ``p`` give a 90 % chance that
    one does (1 .. cap)."""
    n = 1
    while n < cap and (1.0 - p) ** n > 0.1:
        n += 1
    return n


def _runs(missing):
    """Sorted indices -> [(first, count)] contiguous runs."""
    out = []
    for i in missing:
        if out and out[-1][0] + out[-1][1] == i:
            out[-1] = (out[-1][0], out[-1][1] + 1)
        else:
            out.append((i, 1))
    return out


class Device:
    """One link session. Use as a context manager or call ``close()``."""

    def __init__(self, port, silence_s=5.0, ack_timeout_s=None, retries=None, progress=True,
                 repair_s=_PATIENCE_S, give_up_s=_GIVE_UP_S):
        self.port_name = port
        self.silence_s = silence_s
        self.ack_timeout_s = ACK_TIMEOUT_S if ack_timeout_s is None else ack_timeout_s
        self.retries = RETRIES if retries is None else retries
        self.progress = progress
        # How long a command or a scan's repair may go on with nothing new getting through before
        # the session says the link is too bad; whatever gets through starts the clock again.
        self.repair_s = repair_s
        # However much trickles through, opening the session and its first scan (or any later
        # scan) on a damaged line end within give_up_s: complete, or with the same clear failure.
        self.give_up_s = give_up_s
        self._budget_from = time.monotonic()
        # What the session had to repair (reported by `homing scan --json` under "link").
        self.repairs = {"retries": 0, "resend_requests": 0, "resend_frames": 0, "raw_requests": 0,
                        "board_restarts": 0, "set_crc_mismatches": 0}
        self._scanned = False
        self.busy = False  # the last repair round met NAK BUSY (the scan still runs)
        self._valid_end = 0  # stream offset just past the last valid frame received
        self._first_rx = None  # when the first bytes after the last command arrived
        self._rtt = None  # smoothed round trip of answered commands (s); None until one is timed
        self._unanswered = 0  # requests in a row that got nothing back (see _try_request)
        # A session starts its sequence numbers anywhere: a new host must not look like the
        # previous one retrying (PROTOCOL.md "Answers", repeated SCAN).
        self.seq = int.from_bytes(os.urandom(2), "little")
        self.decoder = StreamDecoder()
        self.logs = []  # (level, text) of LOG packets received
        self.info = None
        self.bytes_in = 0
        self.heard = bytearray()  # the last bytes received, to recognise the REPL (at_repl)
        self.bytes_by_type = {}  # packet type -> bytes on the wire received (delimiters included)
        self._queue = []
        try:
            self._ser = serial.Serial(port, baudrate=115200, timeout=0.05, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise CannotOpen("cannot open %s: %s" % (port, exc)) from None
        try:
            self._ser.reset_input_buffer()  # a boot banner or an old session's bytes
        except (serial.SerialException, OSError):
            pass
        try:
            self.info = self.handshake()
        except BaseException:
            self.close()  # no session: let go of the port (an exclusive lock) at once
            raise

    # -- transport ---------------------------------------------------------------------------
    def close(self):
        ser, self._ser = getattr(self, "_ser", None), None
        if ser is not None:
            try:
                ser.close()
            except Exception:  # closing a vanished port: nothing left to do
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _write(self, frame):
        try:
            # A leading delimiter ends whatever garbage the board may hold before our frame
            # (line noise, a half-sent frame of a killed host): the board then sees an empty frame,
            # which it ignores (PROTOCOL.md "Receiving"), instead of a damaged command.
            self._ser.write(b"\x00" + frame)
            self._ser.flush()
        except (serial.SerialException, OSError) as exc:
            raise DeviceError("%s: write failed, the board is gone (%s)" % (self.port_name, exc)) \
                from None

    def send(self, type_name, **fields):
        """Send one command; returns its sequence number."""
        seq = self.seq
        self.seq = (seq + 1) & 0xFFFF
        self._write(encode_frame(type_name, seq, **fields))
        return seq

    def _read(self):
        """Packets from what the port has now (waits up to the port timeout for a first byte)."""
        try:
            n = self._ser.in_waiting
            data = self._ser.read(n or 1)
        except (serial.SerialException, OSError, TypeError) as exc:
            raise DeviceError("%s: read failed, the board is gone (%s)" % (self.port_name, exc)) \
                from None
        if not data:
            return []
        if self._first_rx is None:
            self._first_rx = time.monotonic()  # times a round trip (see request)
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
            out.append(p)
        return out

    def next_packet(self, timeout_s):
        """The next packet (LOG aside) within ``timeout_s`` of silence, else None."""
        if self._queue:
            return self._queue.pop(0)
        deadline = time.monotonic() + timeout_s
        while True:
            packets = self._read()
            if packets:
                self._queue.extend(packets[1:])
                return packets[0]
            if time.monotonic() >= deadline:
                return None

    def _mismatch(self):
        """A clear message when the board's frames were refused for version / fingerprint."""
        c = self.decoder.counters
        if c["version"] or c["fingerprint"]:
            why = self.decoder.last_error[1] if self.decoder.last_error else ""
            return ("%s speaks another link protocol build (this host: version %d, fingerprint "
                    "0x%02x; %s). Flash this host's firmware: homing flash --port %s."
                    % (self.port_name, PROTO_VERSION, FINGERPRINT, why, self.port_name))
        return None

    def _silent(self, what):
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
        return DeviceError("%s: no answer to %s%s" % (self.port_name, what, extra))

    # -- requests ------------------------------------------------------------------------------
    def request(self, type_name, answer=("ACK",), tries=None, **fields):
        """Send a command and wait for its answer (retried); returns the answer packet.

        ``answer`` names the packet types that answer it (ACK, or INFO / POSE); a NAK for this
        command raises DeviceError with its code. The tries share one seq, so a late answer to the
        first try is as good as the answer to the second. A try waits ``_try_s()`` (REPL: the full
        ``ack_timeout_s``) and ends at once when a damaged frame arrives (most likely its answer,
        lost). The command fails when nothing at all comes back for ``tries`` × ``ack_timeout_s``
        on a line that has damaged nothing (a silent board), or when nothing answers it for
        ``repair_s`` (a line that damages everything).
        """
        code = TYPE_CODES[type_name]
        # Every try is the same frame, same seq: the board knows a repeated SCAN for a
        # retransmission (its ACK was lost) and does not scan twice (PROTOCOL.md "Answers").
        seq = self.seq
        self.seq = (seq + 1) & 0xFFFF
        frame = encode_frame(type_name, seq, **fields)
        # Commands that are safe to receive twice go out in a few copies per try on a damaged
        # line (the board answers each; a RESEND copy only with ACK). A SCAN copy would meet BUSY
        # from the scan its first copy started, and a REPL copy would reach the REPL as text.
        copies = 1 if type_name in ("SCAN", "REPL") else min(3, self.frame_plan()[2])
        deferred = []  # data that overtook a lost ACK: handed to the caller's collection loop
        attempt = 0
        start = time.monotonic()
        # no answer for as long as `tries` full waits would take: a silent board (or one that
        # speaks another build, or prints text) — unless the line is seen damaging frames
        quiet_s = (tries or self.retries) * self.ack_timeout_s
        careful = type_name == "REPL"  # a second REPL would reach the REPL as text: no haste
        while True:
            if attempt:
                self.repairs["retries"] += 1
            damage0 = self._line_damage()
            for _ in range(copies):
                self._write(frame)
            sent = time.monotonic()
            deadline = sent + (self.ack_timeout_s if careful else self._try_s())
            self._first_rx = None
            while True:
                now = time.monotonic()
                p = self.next_packet(max(0.0, min(deadline - now, 0.02)))
                if p is None:
                    if time.monotonic() >= deadline:
                        break
                    if self._line_damage() != damage0 and not self._queue:
                        break  # a damaged frame: most likely the answer, lost; ask again now
                    continue
                mine = p.type in ("ACK", "NAK") and p.fields["acked_type"] == code \
                    and p.fields["acked_seq"] == seq
                if p.type == "NAK" and mine:
                    name = NAK_CODES.get(p.fields["code"], str(p.fields["code"]))
                    raise NakError("%s: board refused %s: %s" % (self.port_name, type_name, name),
                                   p.fields["code"], attempt)
                if p.type in answer and (p.type != "ACK" or mine):
                    self._timed((self._first_rx or time.monotonic()) - sent)
                    self._queue[:0] = deferred
                    return p
                if p.type in ("FEATURES", "SCAN_END", "RAW", "PROGRESS", "ERROR") \
                        and len(deferred) < 1024:
                    deferred.append(p)
                # anything else (a late frame of an earlier exchange) is dropped
            if self._first_rx is not None:
                self._timed(self._first_rx - sent)  # a damaged answer times the round trip too
            if not self.decoder.counters["frames_ok"] and at_repl(self.heard):
                self._queue[:0] = deferred  # MicroPython's REPL answers every try the same way
                raise self._silent(type_name)
            attempt += 1
            now = time.monotonic()
            if (not self._line_damage() and now - start >= quiet_s) or now - start > self.repair_s \
                    or self._over_budget():
                self._queue[:0] = deferred
                raise self._silent(type_name)

    def _timed(self, rtt):
        """One round trip seen: the smoothed estimate follows it up fast, down slowly."""
        old = self._rtt
        self._rtt = rtt if old is None else (0.5 if rtt > old else 0.8) * old + \
            (0.5 if rtt > old else 0.2) * rtt

    def _try_s(self):
        """How long one try of a command waits for its answer before it is sent again: four
        round trips once they have been timed (at least 50 ms), ``ack_timeout_s`` before (a
        loaded host's first answer may be slow; a hurried second try would be answered twice).
        An answer slower than that is not lost: every try has the same seq, and a late answer
        counts."""
        if self._rtt is None:
            return self.ack_timeout_s
        return min(self.ack_timeout_s, max(_MIN_TRY_S, 4 * self._rtt))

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
        return (k, _copies(s ** (_FEATURES_OVERHEAD + FEATURE_SIZE * k), MAX_COPIES),
                _copies(s ** (_RESEND_OVERHEAD + 8), 8))

    def handshake(self):
        """INFO: checks protocol version and fingerprint; returns the INFO fields (a dict).

        Twice the usual tries: INFO is the longest answer a command gets (45 bytes on the wire),
        so a damaged line loses it most often, and every command begins with it.
        """
        p = self.request("INFO_REQ", answer=("INFO",), tries=2 * self.retries)
        info = dict(p.fields)
        if info["proto_version"] != PROTO_VERSION or info["fingerprint"] != FINGERPRINT:
            raise DeviceError("%s runs link protocol version %d fingerprint 0x%02x; this host "
                              "speaks version %d fingerprint 0x%02x. Flash this host's firmware: "
                              "homing flash --port %s." % (self.port_name, info["proto_version"],
                                                          info["fingerprint"], PROTO_VERSION,
                                                          FINGERPRINT, self.port_name))
        info["board"] = BOARD_KINDS.get(info["board_kind"], "unknown(%d)" % info["board_kind"])
        info["firmware"] = "%d.%d.%d" % (info["fw_major"], info["fw_minor"], info["fw_patch"])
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
        try:
            self.request("RAW_REQ", scan_id=0, kind=0, first=0, count=1)
        except NakError:
            pass  # the answer: everything before it is gone
        self._queue.clear()

    def pose(self, set_to=None, move=False):
        """The virtual robot's pose ``(x_mm, y_mm, heading_deg)`` and whether the board refused it.

        Returns ``((x_mm, y_mm, heading_deg), blocked)``. With ``set_to`` = ``(x_mm, y_mm[,
        heading_deg])`` the robot is placed there first (refused, ``blocked`` true and the pose
        unchanged, inside an obstacle or outside the room); with ``move`` it drives there straight
        from where it is and stops at the first wall or box it touches (``blocked``: it bumped).
        Heading: the world bearing of the scanner's index mark, degrees counter-clockwise.
        """
        op, x, y, h = 0, 0, 0, 0.0
        if set_to is not None:
            op = 2 if move else 1
            x, y = set_to[0], set_to[1]
            h = set_to[2] if len(set_to) > 2 else 0.0
        p = self.request("POSE_REQ", answer=("POSE",), op=op, x_mm=int(round(x)), y_mm=int(round(y)),
                         heading_cdeg=int(round(float(h) * 100.0)) % 36000)
        f = p.fields
        return (f["x_mm"], f["y_mm"], f["heading_cdeg"] / 100.0), bool(f["flags"] & 1)

    def stop(self):
        self.request("STOP")

    def _stop_after_interrupt(self):
        """Ctrl-C during a scan: tell the board to STOP (once, briefly) so it is ready for the next."""
        kept = self.retries, self.ack_timeout_s
        self.retries, self.ack_timeout_s = 2, 0.5  # the user is waiting: a second at most
        try:
            self.request("STOP")
            print("homing: scan stopped", file=sys.stderr)
        except DeviceError as exc:
            print("homing: could not stop the scan (%s)" % exc, file=sys.stderr)
        finally:
            self.retries, self.ack_timeout_s = kept

    def repl(self):
        """Hand the port back to MicroPython's REPL (mpremote works right after).

        REPL is confirmed before it is sent again: a REPL whose ACK was lost has already left the
        link service, and a second REPL frame would reach the REPL as typed text. So after a try
        without ACK the session asks first — a carriage return and a Ctrl-C, noise that the link
        service drops silently but that the REPL answers with its prompt: bytes back that make no
        frame mean the board is at the REPL.
        """
        code = TYPE_CODES["REPL"]
        seq = self.seq
        self.seq = (seq + 1) & 0xFFFF
        frame = encode_frame("REPL", seq)
        start = time.monotonic()
        while True:
            self._write(frame)
            deadline = time.monotonic() + self.ack_timeout_s
            while time.monotonic() < deadline:
                p = self.next_packet(0.02)
                if p is None or p.type not in ("ACK", "NAK") or p.fields["acked_type"] != code \
                        or p.fields["acked_seq"] != seq:
                    continue
                if p.type == "ACK":
                    return
                name = NAK_CODES.get(p.fields["code"], str(p.fields["code"]))
                raise NakError("%s: board refused REPL: %s" % (self.port_name, name),
                               p.fields["code"], 0)
            if self._at_repl(code, seq):
                return
            self.repairs["retries"] += 1
            limit = self.repair_s if self._line_damage() else self.retries * self.ack_timeout_s
            if time.monotonic() - start > limit:
                raise self._silent("REPL")

    def _at_repl(self, code, seq):
        """After a REPL without ACK: True if the board is at the REPL (see ``repl``)."""
        frames0, bytes0 = self.decoder.counters["frames_ok"], self.bytes_in
        try:
            self._ser.write(b"\r\x03")
            self._ser.flush()
        except (serial.SerialException, OSError) as exc:
            raise DeviceError("%s: write failed, the board is gone (%s)" % (self.port_name, exc)) \
                from None
        deadline = time.monotonic() + self.ack_timeout_s
        while time.monotonic() < deadline:
            p = self.next_packet(0.02)
            if p is not None and p.type == "ACK" and p.fields["acked_type"] == code \
                    and p.fields["acked_seq"] == seq:
                return True  # the ACK, late
        return self.bytes_in > bytes0 and self.decoder.counters["frames_ok"] == frames0

    # -- scan ----------------------------------------------------------------------------------
    def scan(self, sonar_step_ddeg=0, edge_threshold_q8=0, lowpass_half_width=0,
             progress_every_ddeg=450):
        """One scan: ``{"scan_id", "records": [tuple], "end": SCAN_END fields, "wire_bytes",
        "link"}`` — complete and checked, or DeviceError.

        PROGRESS every 45 degrees by default: 8 frames of 17 bytes, so that the progress bar does
        not cost more on the wire than the features themselves (~600 bytes for 28 features).
        On a damaged line the board is asked for FEATURES frames short enough to arrive
        (``frame_plan``), and whatever is still lost is fetched again, all of it in each RESEND;
        a board that restarted mid-scan is detected and scanned again once. ``link`` says what had
        to be repaired.
        """
        params = dict(flags=0, sonar_step_ddeg=sonar_step_ddeg,
                      edge_threshold_q8=edge_threshold_q8, lowpass_half_width=lowpass_half_width,
                      progress_every_ddeg=progress_every_ddeg)
        k = self.frame_plan()[0]
        if k < FEATURES_PER_FRAME:
            params["frame_records"] = k
        bytes0 = self.bytes_in
        if self._scanned:  # the first scan shares the budget with opening the session
            self._budget_from = time.monotonic()
        self._scanned = True
        for attempt in (0, 1):
            try:
                result = self._scan_once(params)
                break
            except BoardRestarted as exc:
                self.repairs["board_restarts"] += 1
                if attempt:
                    raise DeviceError("%s; it restarted again during the second try" % exc) from None
                print("homing: %s; scanning again" % exc, file=sys.stderr)
        result["wire_bytes"] = self.bytes_in - bytes0
        result["link"] = self.link_report()
        return result

    def link_report(self):
        """What the session repaired, and what the decoder threw away, since the port was opened."""
        c = self.decoder.counters
        out = dict(self.repairs)
        out.update({k: c[k] for k in ("bytes_in", "bytes_skipped", "frames_ok", "crc", "truncated",
                                      "oversize", "runt", "seq_gaps", "seq_missing", "recovered")
                    if k in c})
        return out

    def _start(self, params):
        """Send SCAN; the new scan's id, or None to follow a scan whose first ACK was lost."""
        try:
            return self.request("SCAN", **params).fields["value"]
        except NakError as exc:
            if exc.code != Nak.BUSY:
                raise
            if exc.attempt == 0:
                # a scan nobody follows (an earlier session ended mid-scan; the port is ours
                # alone): stop it and start this one
                self.request("STOP")
                return self.request("SCAN", **params).fields["value"]
            # PROTOCOL "Answers": a repeated SCAN whose first ACK was lost meets BUSY while
            # the first one runs; follow that scan (its id comes with its first packet)
            return None

    def _scan_once(self, params):
        scan_id = self._start(params)
        records = {}
        bar = None
        if self.progress:
            bar = progress.task("scan", total=100, unit="%")
        # without PROGRESS the board is silent for the whole revolution (21 s at 10 m in real
        # time): allow for that instead of calling it gone
        silence = self.silence_s if params["progress_every_ddeg"] else max(self.silence_s, 120.0)
        # a revolution takes at most a few tens of seconds of board time; a scan that has not
        # ended by this deadline is not going to
        deadline = time.monotonic() + silence + max(self.repair_s, 60.0)
        try:
            while True:
                try:
                    scan_id, end = self._collect(scan_id, records, bar, silence)
                except KeyboardInterrupt:
                    if bar is not None:  # cleared before the messages below, not under them
                        bar.close()
                        bar = None
                    self._stop_after_interrupt()
                    raise
                # on a damaged line the repair itself asks (and waits while the board is BUSY)
                if end is not None or (scan_id is not None and self._line_damage()):
                    break
                if not self._still_scanning(scan_id):
                    # it holds the finished scan: the probe's SCAN_END follows its ACK
                    scan_id, end = self._collect(scan_id, records, None, self.burst_s())
                    break
                if time.monotonic() > deadline:
                    raise DeviceError("%s: scan %s did not end within %.0f s (%s)"
                                      % (self.port_name, scan_id,
                                         silence + max(self.repair_s, 60.0),
                                         self._damage()))
            try:
                end = self._repair(scan_id, records, end)
            except KeyboardInterrupt:
                self._stop_after_interrupt()
                raise
        finally:
            if bar is not None:
                bar.close()
        return {"scan_id": scan_id, "records": [records[i] for i in range(end["count"])],
                "end": end}

    def _still_scanning(self, scan_id):
        """The board went quiet during a scan: True if it is still turning (or the line ate the
        answer), False if it holds the finished scan (its SCAN_END was lost); BoardRestarted if it
        no longer knows the scan; DeviceError if it is silent.

        The probe is a RESEND of SCAN_END alone (no bitmap): a short command with a short answer —
        ACK (the board has the scan; SCAN_END follows), NAK BUSY (still scanning) or NAK
        NO_SUCH_SCAN (it lost the scan: reset).
        """
        if scan_id is None:  # following a scan we never saw a packet of
            info = self.request("INFO_REQ", answer=("INFO",)).fields
            if info["status"] & Status.SCANNING:
                return True
            raise BoardRestarted("%s: the scan ended before its first packet reached the host"
                                 % self.port_name)
        try:
            return not self._try_request("RESEND", **resend_fields(scan_id, (), end=True))
        except NakError as exc:
            if exc.code == Nak.BUSY:
                return True
            if exc.code == Nak.NO_SUCH_SCAN:
                raise BoardRestarted("%s: the board restarted during scan %d (it no longer has it)"
                                     % (self.port_name, scan_id)) from None
            raise

    def _repair(self, scan_id, records, end):
        """RESEND whatever is missing until the set is whole and its checksum right; → SCAN_END.

        Pipelined: each round is one request naming every missing record (a bitmap) and SCAN_END
        if it is still unknown; the board answers with just those, in frames sized to the line and
        repeated as often as the line needs (``frame_plan``); the round ends when the answer's
        bytes stop. The set checksum is the final word: a whole set that fails it is fetched again.
        Whatever gets through resets the clock; ``repair_s`` with nothing new fails clearly.
        """
        last_progress = time.monotonic()
        quiet_rounds = 0
        limit = max(1, min(8 * MAX_RESEND_BITS, (self.info or {}).get("max_features") or 256))
        while True:
            if end is not None:
                missing = [i for i in range(end["count"]) if i not in records]
                if not missing:
                    if set_crc([records[i] for i in range(end["count"])]) == end["set_crc"]:
                        return end
                    # damaged beyond the frame CRC: fetch the whole set again
                    self.repairs["set_crc_mismatches"] += 1
                    records.clear()
                    missing = list(range(end["count"]))
            else:
                missing = [i for i in range(limit) if i not in records]
            if time.monotonic() - last_progress > self.repair_s or self._over_budget():
                raise DeviceError(
                    "%s: the link is too damaged: scan %d still lacks %s after %s (%d resend "
                    "requests; %s)" % (
                        self.port_name, scan_id,
                        "its end" if end is None else "%d of %d features" % (len(missing), end["count"]),
                        "%.0f s in all" % self.give_up_s if self._over_budget() else
                        "%.0f s with nothing new getting through" % self.repair_s,
                        self.repairs["resend_requests"], self._damage()))
            window = [i for i in missing if i < missing[0] + 8 * MAX_RESEND_BITS] if missing else []
            k, copies, command_copies = self.frame_plan()
            seq = self.seq
            self.seq = (seq + 1) & 0xFFFF
            frame = encode_frame("RESEND", seq, **resend_fields(
                scan_id, window, end=end is None, frame_records=k,
                copies=copies if copies > 1 else 0))
            self.repairs["resend_requests"] += 1
            bytes0 = self.bytes_in
            for _ in range(command_copies):
                self.repairs["resend_frames"] += 1
                self._write(frame)
            had = len(records)
            self.busy = False
            got = self._answer(scan_id, seq, records)
            if got is not None and end is None:
                end = got
                last_progress = time.monotonic()
            if len(records) > had or self.busy:  # something new, or the board still turning
                last_progress = time.monotonic()
            quiet_rounds = 0 if self.bytes_in != bytes0 else quiet_rounds + 1
            if quiet_rounds >= 2 * self.retries and not self._line_damage():
                raise self._silent("RESEND")

    def _answer(self, scan_id, seq, records):
        """Collect a RESEND's answer (FEATURES into ``records``) until its bytes stop; → SCAN_END
        fields or None. NAK of this RESEND: BUSY waits a moment (the scan still runs),
        NO_SUCH_SCAN raises BoardRestarted, any other raises DeviceError."""
        code = TYPE_CODES["RESEND"]
        end = None
        start = last = time.monotonic()
        seen = self.bytes_in
        while True:
            p = self.next_packet(0.01)
            now = time.monotonic()
            if self.bytes_in != seen:
                seen, last = self.bytes_in, now
            if p is None:
                # nothing yet: one try's wait; an answer under way: until its bytes stop
                if now - last > (self.burst_s() if last > start else self._try_s()):
                    return end
                continue
            f = p.fields
            if p.type == "NAK" and f["acked_type"] == code and f["acked_seq"] == seq:
                if f["code"] == Nak.BUSY:  # still turning: take its first pass meanwhile
                    busy_until = now + 0.5
                    while time.monotonic() < busy_until:
                        q = self.next_packet(0.05)
                        if q is not None and q.fields.get("scan_id") == scan_id:
                            if q.type == "FEATURES":
                                for j, rec in enumerate(q.fields["records"]):
                                    records[q.fields["first"] + j] = record_tuple(rec)
                            elif q.type == "SCAN_END":
                                end = dict(q.fields)
                    self.busy = True
                    return end
                if f["code"] == Nak.NO_SUCH_SCAN:
                    raise BoardRestarted("%s: the board restarted during scan %d (it no longer "
                                         "has it)" % (self.port_name, scan_id))
                name = NAK_CODES.get(f["code"], str(f["code"]))
                raise DeviceError("%s: board refused RESEND: %s" % (self.port_name, name))
            if p.type == "FEATURES" and f["scan_id"] == scan_id:
                for j, rec in enumerate(f["records"]):
                    records[f["first"] + j] = record_tuple(rec)
            elif p.type == "SCAN_END" and f["scan_id"] == scan_id:
                end = dict(f)
            elif p.type == "ERROR" and f["scan_id"] == scan_id:
                name = ERROR_CODES.get(f["code"], str(f["code"]))
                raise DeviceError("%s: scan %d failed: %s (detail %d)"
                                  % (self.port_name, scan_id, name, f["detail"]))

    def burst_s(self):
        """Silence that ends a burst of answer frames: they follow their ACK back to back (a
        13-record frame is 22 ms at 115200 baud, well under a millisecond on USB or a pty):
        0.25 s, or once round trips have been timed two of them, at least 60 ms."""
        if self._rtt is None:
            return min(0.25, self.ack_timeout_s)
        return min(0.25, self.ack_timeout_s, max(0.06, 2 * self._rtt))

    def _try_request(self, type_name, **fields):
        """``request`` that returns False when every try went unanswered on a damaged line; a
        board that sends nothing, not even damaged frames, through two requests in a row (twice
        ``retries`` tries) is silent: DeviceError. (On a line that damages 1.5 % of bytes a short
        command or its ACK is lost about one time in four: six losses in a row happen, twelve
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

    def _over_budget(self):
        """True when a damaged line has used up the operation's give_up_s (see __init__)."""
        return bool(self._line_damage()) and time.monotonic() - self._budget_from > self.give_up_s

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

    def _collect(self, scan_id, records, bar, silence=None):
        """FEATURES into ``records`` until SCAN_END or silence: → (scan_id, SCAN_END fields or
        None). ERROR for the scan raises DeviceError. ``scan_id`` None follows the first scan seen.
        """
        silence = self.silence_s if silence is None else silence
        while True:
            p = self._next_or_damage(silence)
            if p is None:
                return scan_id, None
            f = p.fields
            if scan_id is None and p.type in ("PROGRESS", "FEATURES", "SCAN_END"):
                scan_id = f["scan_id"]
            if p.type == "PROGRESS" and f["scan_id"] == scan_id:
                if bar is not None and f["total"]:
                    pct = 100 * f["done"] // f["total"] if f["phase"] == 0 else 100
                    bar.update(pct - bar.n)
                if f["phase"] == 1 and f["done"] >= f["total"]:
                    # processed: FEATURES and SCAN_END follow back to back; a lost SCAN_END is
                    # noticed after a burst's gap, not after the silence limit
                    silence = self.burst_s()
                else:
                    # processing on a slow board may take longer than turning: wait longer
                    silence = max(silence, self.silence_s * (4 if f["phase"] == 1 else 1))
            elif p.type == "FEATURES" and f["scan_id"] == scan_id:
                for k, rec in enumerate(f["records"]):
                    records[f["first"] + k] = record_tuple(rec)
                silence = min(silence, self.silence_s)
            elif p.type == "SCAN_END" and f["scan_id"] == scan_id:
                return scan_id, dict(f)
            elif p.type == "ERROR" and scan_id in (None, f["scan_id"]):
                name = ERROR_CODES.get(f["code"], str(f["code"]))
                raise DeviceError("%s: scan %d failed: %s (detail %d)"
                                  % (self.port_name, f["scan_id"], name, f["detail"]))

    def _next_or_damage(self, silence):
        """The next packet within ``silence``; None after it, or sooner — a burst's gap
        (``burst_s``) — when bytes that made no valid frame arrived after the last valid one and
        then the bytes stopped (what was lost is asked for again, or the board probed, instead of
        waiting out the silence)."""
        if self._queue:
            return self._queue.pop(0)
        start = last = time.monotonic()
        seen = self.bytes_in
        while True:
            p = self.next_packet(0.02)
            if p is not None:
                return p
            now = time.monotonic()
            if self.bytes_in != seen:
                seen, last = self.bytes_in, now
            if now - start >= silence:
                return None
            # bytes after the last valid frame, and then nothing: what they were is lost
            if self.decoder.counters["bytes_in"] > self._valid_end + 1 \
                    and now - last >= self.burst_s():
                return None

    def raw(self, scan_id, kind, count):
        """The last scan's raw profile ``kind`` (0 intensity, 1 range): ``count`` samples, fetched
        again in shorter requests while a damaged line keeps losing the long RAW frames."""
        samples = {}
        batch = count
        deadline = time.monotonic() + self.repair_s
        while True:
            missing = [i for i in range(count) if i not in samples]
            if not missing:
                return [samples[i] for i in range(count)]
            if time.monotonic() > deadline:
                raise DeviceError("%s: the link is too damaged: %d of %d raw samples still missing "
                                  "after %.0f s (%s)" % (self.port_name, len(missing), count,
                                                         self.repair_s, self._damage()))
            for first, n in _runs(missing):
                for f0 in range(first, first + n, batch):
                    k = min(batch, first + n - f0)
                    self.repairs["raw_requests"] += 1
                    if not self._try_request("RAW_REQ", scan_id=scan_id, kind=kind, first=f0,
                                             count=k):
                        continue
                    expect = set(range(f0, f0 + k, RAW_PER_FRAME))
                    while expect:
                        p = self.next_packet(self.burst_s())
                        if p is None:
                            break  # a lost RAW frame: asked again in the next round
                        f = p.fields
                        if p.type == "RAW" and f["scan_id"] == scan_id and f["kind"] == kind:
                            for j, v in enumerate(f["samples"]):
                                samples[f["first"] + j] = int(v)
                            expect.discard(f["first"])
            still = sum(1 for i in missing if i not in samples)
            if 2 * still > len(missing):
                batch = max(4, min(batch, RAW_PER_FRAME) // 2)


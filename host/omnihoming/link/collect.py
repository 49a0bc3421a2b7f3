"""The scan collector: one scan over a link session, complete and checked, and the raw profiles.

``ScanCollector(link, progress)`` works over a ``policy.Link``: it sends SCAN, follows PROGRESS
(a progress bar on stderr), keeps FEATURES by index, checks SCAN_END's count and set checksum and
fetches whatever is missing or damaged with RESEND (PROTOCOL.md "Completeness of a scan").

A scan is given up only when the board stops showing it is working: a PROGRESS, a FEATURES frame
or a NAK BUSY to the probe (a RESEND of SCAN_END alone) is a sign of life; NO_ANSWER_S of nothing
at all is a silent board; ``SCAN_STALL_S`` without a new PROGRESS or feature is a scan that no
longer advances. A board that restarted mid-scan is scanned again once (after an INFO that shows
it is the same board).
"""

import struct
import sys
import zlib

from omnihoming import progress
from omnihoming.errors import DeviceError
from omnihoming.link.codec import FEATURE_FIELDS, FEATURE_FORMAT, encode_frame, resend_fields
from omnihoming.link.policy import BoardRestarted, NakError
from omnihoming.link.schema import (ERROR_CODES, FEATURES_PER_FRAME, MAX_RESEND_BITS, NAK_CODES,
                                    RAW_PER_FRAME, TYPE_CODES, Nak, Status)

_FEATURE_STRUCT = struct.Struct(FEATURE_FORMAT)
#: A scan whose board shows no new PROGRESS or feature for this long (while it still answers that
#: it is busy) has stopped advancing: a revolution reports progress every 45 degrees, which is
#: ~3 s on an RP2040 at 10 m and under a minute on one emulated 20 times slower than real time.
SCAN_STALL_S = 120.0
#: The most a scan without PROGRESS (progress_every_ddeg 0) may take: the revolution is silent.
SILENT_SCAN_S = 600.0


def record_tuple(rec):
    """A FEATURES record (dict of PROTOCOL.md fields) as the edges module's integer tuple."""
    return tuple(int(rec[k]) for k in FEATURE_FIELDS)


def set_crc(records):
    """CRC-32 of the feature records packed in index order (SCAN_END.set_crc)."""
    crc = 0
    for rec in records:
        crc = zlib.crc32(_FEATURE_STRUCT.pack(*rec), crc)
    return crc & 0xFFFFFFFF


def runs(missing):
    """Sorted indices -> [(first, count)] contiguous runs."""
    out = []
    for i in missing:
        if out and out[-1][0] + out[-1][1] == i:
            out[-1] = (out[-1][0], out[-1][1] + 1)
        else:
            out.append((i, 1))
    return out


class ScanCollector:
    """Scans and raw profiles over ``link`` (a ``policy.Link``); ``stop_scan()`` is called when
    the user interrupts a scan (the session's STOP, briefly)."""

    def __init__(self, link, progress=True, stop_scan=None):
        self.link = link
        self.progress = progress
        self.stop_scan = stop_scan or (lambda: None)
        self.busy = False  # the last repair round met NAK BUSY (the scan still runs)
        self._scanned = False
        self._news = None  # when the scan last showed progress (PROGRESS, FEATURES)
        self._last_id = None  # the id of the scan this session started or followed last
        self._unknown = False  # a scan of this session whose id never came (it may still run)

    def _now(self):
        return self.link.clock.now()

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
        lk = self.link
        params = dict(flags=0, sonar_step_ddeg=sonar_step_ddeg,
                      edge_threshold_q8=edge_threshold_q8, lowpass_half_width=lowpass_half_width,
                      progress_every_ddeg=progress_every_ddeg)
        k = lk.frame_plan()[0]
        if k < FEATURES_PER_FRAME:
            params["frame_records"] = k
        bytes0 = lk.bytes_in
        if self._scanned:  # the first scan shares the budget with opening the session
            lk.restart_budget()
        self._scanned = True
        for attempt in (0, 1):
            try:
                result = self._scan_once(params)
                break
            except BoardRestarted as exc:
                lk.repairs["board_restarts"] += 1
                if attempt:
                    raise DeviceError("%s; it restarted again during the second try" % exc) from None
                print("homing: %s; scanning again" % exc, file=sys.stderr)
                lk.handshake()  # the same board (OtherBoard if not), and what it holds now
        result["wire_bytes"] = lk.bytes_in - bytes0
        result["link"] = lk.link_report()
        return result

    def _start(self, params):
        """Send SCAN; the new scan's id, or None to follow a scan whose first ACK was lost.

        A PROGRESS of a new scan answers SCAN as well as its ACK does (on a damaged line the ACK
        is often lost while the scan's PROGRESS gets through), where that scan can only be this
        SCAN's: the board was idle when the session began, or the scans since were this
        session's own (the last one's id is not taken for a new one)."""
        lk = self.link
        shows = None
        idle = not (lk.info or {}).get("status", 0) & Status.SCANNING
        if not self._unknown and (self._last_id is not None or idle):
            last = self._last_id
            shows = lambda p: p.type == "PROGRESS" and p.fields["scan_id"] != last  # noqa: E731
        try:
            p = lk.request("SCAN", shows=shows, **params)
            return p.fields["scan_id"] if p.type == "PROGRESS" else p.fields["value"]
        except NakError as exc:
            if exc.code != Nak.BUSY:
                raise
            if exc.attempt == 0:
                # a scan nobody follows (an earlier session ended mid-scan; the port is ours
                # alone): stop it and start this one
                lk.request("STOP")
                return lk.request("SCAN", **params).fields["value"]
            # PROTOCOL "Answers": a repeated SCAN whose first ACK was lost meets BUSY while
            # the first one runs; follow that scan (its id comes with its first packet)
            return None

    def _scan_once(self, params):
        lk = self.link
        scan_id = self._start(params)
        self._last_id, self._unknown = scan_id, scan_id is None
        records = {}
        bar = None
        if self.progress:
            bar = progress.task("scan", total=100, unit="%")  # "step 2: scan" inside go's steps
        # without PROGRESS the board is silent for the whole revolution (21 s at 10 m in real
        # time): allow for that instead of calling it gone
        reports = bool(params["progress_every_ddeg"])
        silence = lk.silence_s if reports else max(lk.silence_s, 120.0)
        self._news = start = self._now()
        try:
            while True:
                try:
                    scan_id, end = self._collect(scan_id, records, bar, silence)
                except KeyboardInterrupt:
                    if bar is not None:  # cleared before the messages below, not under them
                        bar.close()
                        bar = None
                    self.stop_scan()
                    raise
                # on a damaged line the repair itself asks (and waits while the board is BUSY)
                if end is not None or (scan_id is not None and lk._line_damage()):
                    break
                if not self._still_scanning(scan_id):
                    # it holds the finished scan: the probe's SCAN_END follows its ACK
                    scan_id, end = self._collect(scan_id, records, None, lk.burst_s())
                    break
                now = self._now()
                if (reports and now - self._news > SCAN_STALL_S) or now - start > SILENT_SCAN_S:
                    raise DeviceError(
                        "%s: scan %s stopped advancing: the board says it is busy, but nothing "
                        "new came for %.0f s (%s)" % (lk.port_name, scan_id, now - self._news,
                                                      lk._damage()))
            try:
                end = self._repair(scan_id, records, end)
            except KeyboardInterrupt:
                self.stop_scan()
                raise
        finally:
            if scan_id is not None:
                self._last_id, self._unknown = scan_id, False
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
        lk = self.link
        if scan_id is None:  # following a scan we never saw a packet of
            info = lk.request("INFO_REQ", answer=("INFO",)).fields
            if info["status"] & Status.SCANNING:
                return True
            raise BoardRestarted("%s: the scan ended before its first packet reached the host"
                                 % lk.port_name)
        try:
            return not lk.try_request("RESEND", **resend_fields(scan_id, (), end=True))
        except NakError as exc:
            if exc.code == Nak.BUSY:
                return True
            if exc.code == Nak.NO_SUCH_SCAN:
                raise BoardRestarted("%s: the board restarted during scan %d (it no longer has it)"
                                     % (lk.port_name, scan_id)) from None
            raise

    def _repair(self, scan_id, records, end):
        """RESEND whatever is missing until the set is whole and its checksum right; → SCAN_END.

        Pipelined: each round is one request naming every missing record (a bitmap) and SCAN_END
        if it is still unknown; the board answers with just those, in frames sized to the line and
        repeated as often as the line needs (``frame_plan``); the round ends when the answer's
        bytes stop. The set checksum is the final word: a whole set that fails it is fetched again.
        Whatever gets through resets the clock; ``repair_s`` with nothing new fails clearly, and
        NO_ANSWER_S with nothing at all from the board on a clean line is a silent board.
        """
        lk = self.link
        last_progress = last_heard = self._now()
        limit = max(1, min(8 * MAX_RESEND_BITS, (lk.info or {}).get("max_features") or 256))
        while True:
            if end is not None:
                missing = [i for i in range(end["count"]) if i not in records]
                if not missing:
                    if set_crc([records[i] for i in range(end["count"])]) == end["set_crc"]:
                        return end
                    # damaged beyond the frame CRC: fetch the whole set again
                    lk.repairs["set_crc_mismatches"] += 1
                    records.clear()
                    missing = list(range(end["count"]))
            else:
                missing = [i for i in range(limit) if i not in records]
            if self._now() - last_progress > lk.repair_s or lk.over_budget():
                raise DeviceError(
                    "%s: the link is too damaged: scan %d still lacks %s after %s (%d resend "
                    "requests; %s)" % (
                        lk.port_name, scan_id,
                        "its end" if end is None else "%d of %d features" % (len(missing), end["count"]),
                        "%.0f s in all" % lk.give_up_s if lk.over_budget() else
                        "%.0f s with nothing new getting through" % lk.repair_s,
                        lk.repairs["resend_requests"], lk._damage()))
            window = [i for i in missing if i < missing[0] + 8 * MAX_RESEND_BITS] if missing else []
            k, copies, command_copies = lk.frame_plan()
            seq = lk.next_seq()
            frame = encode_frame("RESEND", seq, **resend_fields(
                scan_id, window, end=end is None, frame_records=k,
                copies=copies if copies > 1 else 0))
            lk.repairs["resend_requests"] += 1
            bytes0 = lk.bytes_in
            for _ in range(command_copies):
                lk.repairs["resend_frames"] += 1
                lk._write(frame)
            had = len(records)
            self.busy = False
            got = self._answer(scan_id, seq, records)
            now = self._now()
            if got is not None and end is None:
                end = got
                last_progress = now
            if len(records) > had or self.busy:  # something new, or the board still turning
                last_progress = now
            if lk.bytes_in != bytes0:
                last_heard = now
            elif now - last_heard >= lk.patience_s() and not lk._line_damage():
                raise lk.silent("RESEND", now - last_heard)

    def _answer(self, scan_id, seq, records):
        """Collect a RESEND's answer (FEATURES into ``records``) until its bytes stop; → SCAN_END
        fields or None. NAK of this RESEND: BUSY waits a moment (the scan still runs),
        NO_SUCH_SCAN raises BoardRestarted, any other raises DeviceError."""
        lk = self.link
        code = TYPE_CODES["RESEND"]
        end = None
        start = last = self._now()
        seen = lk.bytes_in
        while True:
            p = lk.next_packet(0.01)
            now = self._now()
            if lk.bytes_in != seen:
                seen, last = lk.bytes_in, now
            if p is None:
                # nothing yet: one try's wait; an answer under way: until its bytes stop
                if now - last > (lk.burst_s() if last > start else lk.try_s()):
                    return end
                continue
            f = p.fields
            if p.type == "NAK" and f["acked_type"] == code and f["acked_seq"] == seq:
                if f["code"] == Nak.BUSY:  # still turning: take its first pass meanwhile
                    busy_until = now + 0.5
                    while self._now() < busy_until:
                        q = lk.next_packet(0.05)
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
                                         "has it)" % (lk.port_name, scan_id))
                name = NAK_CODES.get(f["code"], str(f["code"]))
                raise DeviceError("%s: board refused RESEND: %s" % (lk.port_name, name))
            if p.type == "FEATURES" and f["scan_id"] == scan_id:
                for j, rec in enumerate(f["records"]):
                    records[f["first"] + j] = record_tuple(rec)
            elif p.type == "SCAN_END" and f["scan_id"] == scan_id:
                end = dict(f)
            elif p.type == "ERROR" and f["scan_id"] == scan_id:
                name = ERROR_CODES.get(f["code"], str(f["code"]))
                raise DeviceError("%s: scan %d failed: %s (detail %d)"
                                  % (lk.port_name, scan_id, name, f["detail"]))

    def _collect(self, scan_id, records, bar, silence=None):
        """FEATURES into ``records`` until SCAN_END or silence: → (scan_id, SCAN_END fields or
        None). ERROR for the scan raises DeviceError. ``scan_id`` None follows the first scan seen.
        """
        lk = self.link
        silence = lk.silence_s if silence is None else silence
        while True:
            p = self._next_or_damage(silence)
            if p is None:
                return scan_id, None
            f = p.fields
            if scan_id is None and p.type in ("PROGRESS", "FEATURES", "SCAN_END"):
                scan_id = f["scan_id"]
            if p.type == "PROGRESS" and f["scan_id"] == scan_id:
                self._news = self._now()
                if bar is not None and f["total"]:
                    pct = 100 * f["done"] // f["total"] if f["phase"] == 0 else 100
                    bar.update(pct - bar.n)
                if f["phase"] == 1 and f["done"] >= f["total"]:
                    # processed: FEATURES and SCAN_END follow back to back; a lost SCAN_END is
                    # noticed after a burst's gap, not after the silence limit
                    silence = lk.burst_s()
                else:
                    # processing on a slow board may take longer than turning: wait longer
                    silence = max(silence, lk.silence_s * (4 if f["phase"] == 1 else 1))
            elif p.type == "FEATURES" and f["scan_id"] == scan_id:
                self._news = self._now()
                for k, rec in enumerate(f["records"]):
                    records[f["first"] + k] = record_tuple(rec)
                # the scan is processed (its first pass has begun, back to back, as after the
                # processed PROGRESS, which a damaged line may have lost): a burst's gap ends it
                silence = min(silence, lk.burst_s())
            elif p.type == "SCAN_END" and f["scan_id"] == scan_id:
                return scan_id, dict(f)
            elif p.type == "ERROR" and scan_id in (None, f["scan_id"]):
                name = ERROR_CODES.get(f["code"], str(f["code"]))
                raise DeviceError("%s: scan %d failed: %s (detail %d)"
                                  % (lk.port_name, f["scan_id"], name, f["detail"]))

    def _next_or_damage(self, silence):
        """The next packet within ``silence``; None after it, or sooner — a burst's gap
        (``burst_s``) — when bytes that made no valid frame arrived after the last valid one and
        then the bytes stopped (what was lost is asked for again, or the board probed, instead of
        waiting out the silence)."""
        lk = self.link
        if lk._queue:
            return lk._queue.pop(0)
        start = last = self._now()
        seen = lk.bytes_in
        while True:
            p = lk.next_packet(0.02)
            if p is not None:
                return p
            now = self._now()
            if lk.bytes_in != seen:
                seen, last = lk.bytes_in, now
            if now - start >= silence:
                return None
            # bytes after the last valid frame, and then nothing: what they were is lost
            if lk.decoder.counters["bytes_in"] > lk._valid_end + 1 \
                    and now - last >= lk.burst_s():
                return None

    def raw(self, scan_id, kind, count):
        """The last scan's raw profile ``kind`` (0 intensity, 1 range): ``count`` samples, fetched
        again in shorter requests while a damaged line keeps losing the long RAW frames. Fails
        when ``repair_s`` passes with no new sample getting through."""
        lk = self.link
        samples = {}
        batch = count
        last_new = self._now()
        # the wait for an answer's next RAW frame: on a damaged line a burst's gap (a frame that
        # has not come was most likely lost: asked again); on a clean line none is lost, a gap is
        # a slow board (one emulated 20 times slower builds a frame in a fraction of a second),
        # waited for as long as the silence before a scan is probed
        gap_s = lk.burst_s() if lk._line_damage() else max(lk.burst_s(), lk.silence_s)
        while True:
            missing = [i for i in range(count) if i not in samples]
            if not missing:
                return [samples[i] for i in range(count)]
            if self._now() - last_new > lk.repair_s:
                raise DeviceError("%s: the link is too damaged: %d of %d raw samples still missing "
                                  "after %.0f s with none new (%s)"
                                  % (lk.port_name, len(missing), count, lk.repair_s, lk._damage()))
            for first, n in runs(missing):
                for f0 in range(first, first + n, batch):
                    k = min(batch, first + n - f0)
                    lk.repairs["raw_requests"] += 1
                    if not lk.try_request("RAW_REQ", scan_id=scan_id, kind=kind, first=f0,
                                          count=k):
                        continue
                    expect = set(range(f0, f0 + k, RAW_PER_FRAME))
                    while expect:
                        p = lk.next_packet(gap_s)
                        if p is None:
                            break  # a lost RAW frame: asked again in the next round
                        f = p.fields
                        if p.type == "RAW" and f["scan_id"] == scan_id and f["kind"] == kind:
                            for j, v in enumerate(f["samples"]):
                                if f["first"] + j not in samples:
                                    last_new = self._now()
                                samples[f["first"] + j] = int(v)
                            expect.discard(f["first"])
            still = sum(1 for i in missing if i not in samples)
            if 2 * still > len(missing):
                batch = max(4, min(batch, RAW_PER_FRAME) // 2)

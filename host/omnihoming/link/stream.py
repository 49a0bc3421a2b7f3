"""The host's stream decoder: bytes in (any chunking), valid packets out, every bad byte counted.

Shaped like pyserial's ``serial/threaded`` Packetizer: it is fed what a read returned and never
opens a port. ``StreamDecoder.feed(data) -> [Packet]``; ``counters`` says what was thrown away.

Rules (PROTOCOL.md, "Receiving"):

* 0x00 ends a frame; bytes between delimiters are one candidate frame. A bad candidate costs that
  candidate only: its bytes and its delimiter are counted in ``bytes_skipped`` and its reason in
  the counter of that name (codec.REASONS).
* A bad candidate may still *end* in an intact frame (garbage, a noise burst or a truncated frame
  glued in front without a delimiter): the suffixes whose COBS code chain lands exactly on the
  delimiter and that begin with this build's version and fingerprint are tried, and a CRC-valid
  one is accepted (counted in ``recovered``; the bytes before it are skipped). A false accept needs a 32-bit CRC collision on one of at most 248 tries.
* The pending partial frame is bounded by MAX_ENCODED (258) bytes. When more arrive without a
  delimiter the run is counted once as ``oversize`` and only its last 258 bytes are kept (an
  intact frame can still end it) - memory stays bounded whatever the line delivers.
* Sequence numbers are tracked per direction (types < 0x80 host->board, >= 0x80 board->host):
  a jump forward counts one ``seq_gaps`` and adds the frames missed to ``seq_missing``; the same
  or an earlier number (a repeat, a reset) counts ``seq_repeats``. Packets are delivered either way.
"""

from omnihoming.link import cobs
from omnihoming.link.codec import REASONS, FrameError, frame_fault, parse_checked
from omnihoming.link.schema import CRC_SIZE, FINGERPRINT, HEADER_SIZE, MAX_ENCODED, PROTO_VERSION

_MIN_FRAME = HEADER_SIZE + CRC_SIZE


class StreamDecoder:
    """Incremental decoder of a link byte stream (either direction)."""

    def __init__(self, check_ranges=True):
        self._pending = b""
        self._pos0 = 0
        self._overflowed = False  # the pending bytes are the tail of an oversize run
        self._check_ranges = check_ranges
        self._last_seq = {}  # direction (0 host->board, 1 board->host) -> last seq seen
        self.last_error = None  # (reason, message) of the latest refused frame
        self.counters = dict.fromkeys(
            ("bytes_in", "bytes_skipped", "frames_ok") + REASONS
            + ("recovered", "seq_gaps", "seq_missing", "seq_repeats"), 0)

    def feed(self, data):
        """Decode what ``data`` completes; returns the valid packets in stream order."""
        out = []
        counters = self.counters
        self._pos0 = counters["bytes_in"] - len(self._pending)  # stream offset of data[0] below
        counters["bytes_in"] += len(data)
        if self._pending:
            data = self._pending + bytes(data)
            self._pending = b""
        else:
            data = bytes(data)
        start = 0
        find = data.find
        while True:
            z = find(b"\x00", start)
            if z < 0:
                break
            if z == start and not self._overflowed:
                counters["bytes_skipped"] += 1  # a lone delimiter (a sender's flush)
            else:
                self._candidate(data, start, z, out)
            start = z + 1
        rest = len(data) - start
        if rest > MAX_ENCODED:  # bounded: keep only the last MAX_ENCODED bytes of a long run
            if not self._overflowed:
                self._refuse("oversize", "more than %d bytes without a delimiter" % MAX_ENCODED)
                self._overflowed = True
            cut = len(data) - MAX_ENCODED
            counters["bytes_skipped"] += cut - start
            start = cut
        if start < len(data):
            self._pending = data[start:]
        return out

    def _refuse(self, reason, message):
        self.counters[reason] += 1
        self.last_error = (reason, message)

    def _candidate(self, data, start, end, out):
        """The bytes data[start:end] before a delimiter: accept, recover a frame from, or skip."""
        counters = self.counters
        overflowed = self._overflowed
        self._overflowed = False
        if not overflowed and end - start <= MAX_ENCODED:
            packet = self._parse(data[start:end], True)
            if packet is not None:
                self._accept(packet, start, end + 1 - start, out)
                return
            first = start + 1
        else:
            if not overflowed:
                self._refuse("oversize", "encoded frame of %d bytes" % (end - start))
            first = max(start, end - MAX_ENCODED)
        # The candidate is bad. An intact frame may still end it: garbage, a truncated frame or
        # a noise burst without a delimiter glued in front. Try the suffixes whose COBS block
        # chain lands exactly on the delimiter (one backward pass finds them).
        packet, at = self._recover(data, first, end)
        if packet is None:
            counters["bytes_skipped"] += end + 1 - start
            return
        counters["bytes_skipped"] += at - start
        counters["recovered"] += 1
        self._accept(packet, at, end + 1 - at, out)

    def _recover(self, data, first, end):
        n = end - first
        if n < _MIN_FRAME + 1:
            return None, end
        lands = bytearray(n + 1)  # lands[i - first]: the chain of code bytes from i reaches end
        lands[n] = 1
        for i in range(end - 1, first - 1, -1):
            j = i + data[i]
            if j <= end and lands[j - first]:
                lands[i - first] = 1
        for i in range(first, end - _MIN_FRAME):
            # cheap test first: a frame of ours starts with a code byte >= 3 and then the
            # version and fingerprint bytes (code 1 or 2 would decode a 0 into one of them)
            if (lands[i - first] and data[i] >= 3 and data[i + 1] == PROTO_VERSION
                    and data[i + 2] == FINGERPRINT):
                packet = self._parse(data[i:end], False)
                if packet is not None:
                    return packet, i
        return None, end

    def _accept(self, packet, at, n_wire, out):
        counters = self.counters
        counters["frames_ok"] += 1
        packet.size = n_wire
        packet.offset = self._pos0 + at
        direction = 1 if packet.code >= 0x80 else 0
        last = self._last_seq.get(direction)
        if last is not None:
            gap = (packet.seq - last - 1) & 0xFFFF
            if gap:
                if gap < 0x8000:
                    counters["seq_gaps"] += 1
                    counters["seq_missing"] += gap
                else:
                    counters["seq_repeats"] += 1
        self._last_seq[direction] = packet.seq
        out.append(packet)

    def _parse(self, enc, count):
        """One COBS candidate (no delimiter) -> Packet, or None (refusal counted if ``count``)."""
        try:
            raw = cobs.decode(enc)
        except cobs.CobsError as exc:
            if count:
                self._refuse("truncated", str(exc))
            return None
        fault = frame_fault(raw)
        if fault is not None:
            if count:
                self._refuse(fault, "CRC-32 mismatch" if fault == "crc"
                             else "decoded frame of %d bytes" % len(raw))
            return None
        try:
            return parse_checked(raw, self._check_ranges)
        except FrameError as exc:
            # CRC-valid: a whole frame of another build or a malformed one (counted even when
            # found as a suffix, since its CRC says it is a real frame)
            self._refuse(exc.reason, str(exc))
            return None

    def flush(self):
        """End of input: a pending partial frame is counted as truncated; returns []."""
        if self._pending:
            if not self._overflowed:
                self._refuse("truncated", "stream ended inside a frame")
            self.counters["bytes_skipped"] += len(self._pending)
            self._pending = b""
        self._overflowed = False
        return []

    @property
    def pending_bytes(self):
        return len(self._pending)


def decode_all(data, **kw):
    """Decode a whole capture: (packets, counters)."""
    dec = StreamDecoder(**kw)
    packets = dec.feed(data)
    dec.flush()
    return packets, dec.counters

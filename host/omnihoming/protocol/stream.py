"""The host's stream decoder: bytes in (any chunking), valid packets out, every bad byte counted.

Shaped like pyserial's ``serial/threaded`` Packetizer: it is fed what a read returned and never
opens a port. ``StreamDecoder.feed(data) -> [Packet]``; ``counters`` says what was thrown away.
``LinkProtocol`` wraps it as a ``serial.threaded.Protocol`` for a ``ReaderThread``.

Rules (PROTOCOL.md, "Receiving"):

* 0x00 ends a frame; bytes between delimiters are one candidate frame. A bad candidate costs that
  candidate only: its bytes and its delimiter are counted in ``bytes_skipped`` and its reason in
  the counter of that name (codec.REASONS).
* The pending partial frame is bounded by MAX_ENCODED (258) bytes. When more arrive without a
  delimiter the candidate is dropped as ``oversize`` (counted once) and everything up to the next
  0x00 is skipped - memory stays bounded whatever the line delivers.
* Sequence numbers are tracked per direction (types < 0x80 host->board, >= 0x80 board->host):
  a jump forward counts one ``seq_gaps`` and adds the frames missed to ``seq_missing``; the same
  or an earlier number (a repeat, a reset) counts ``seq_repeats``. Packets are delivered either way.
"""

import binascii
import struct

from omnihoming.protocol import cobs
from omnihoming.protocol.codec import PARSERS, REASONS, FrameError, Packet, check_ranges
from omnihoming.protocol.schema import (CRC_SIZE, FINGERPRINT, HEADER_SIZE, MAX_ENCODED, MAX_FRAME,
                                        PROTO_VERSION, TYPE_NAMES)

_HEADER = struct.Struct("<BBBH")
_CRC = struct.Struct("<I")
_MIN_FRAME = HEADER_SIZE + CRC_SIZE


class StreamDecoder:
    """Incremental decoder of a link byte stream (either direction)."""

    def __init__(self, check_ranges=True):
        self._pending = b""
        self._discarding = False
        self._check_ranges = check_ranges
        self._last_seq = {}  # direction (0 host->board, 1 board->host) -> last seq seen
        self.last_error = None  # (reason, message) of the latest refused frame
        self.counters = dict.fromkeys(
            ("bytes_in", "bytes_skipped", "frames_ok") + REASONS
            + ("seq_gaps", "seq_missing", "seq_repeats"), 0)

    def feed(self, data):
        """Decode what ``data`` completes; returns the valid packets in stream order."""
        out = []
        counters = self.counters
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
            if self._discarding:  # the tail of an oversize run
                self._discarding = False
                counters["bytes_skipped"] += z + 1 - start
            elif z == start:  # an empty frame (a lone delimiter, e.g. a sender's flush)
                counters["bytes_skipped"] += 1
            else:
                packet = self._frame(data, start, z)
                if packet is not None:
                    out.append(packet)
            start = z + 1
        rest = len(data) - start
        if rest:
            if self._discarding:
                counters["bytes_skipped"] += rest
            elif rest > MAX_ENCODED:
                self._refuse("oversize", "more than %d bytes without a delimiter" % MAX_ENCODED)
                counters["bytes_skipped"] += rest
                self._discarding = True
            else:
                self._pending = data[start:]
        return out

    def _refuse(self, reason, message):
        self.counters[reason] += 1
        self.last_error = (reason, message)

    def _frame(self, data, start, end):
        """The candidate data[start:end] (delimiter at end) -> Packet or None (counted)."""
        counters = self.counters
        n_wire = end + 1 - start
        if end - start > MAX_ENCODED:
            self._refuse("oversize", "encoded frame of %d bytes" % (end - start))
            counters["bytes_skipped"] += n_wire
            return None
        try:
            raw = cobs.decode(data[start:end])
        except cobs.CobsError as exc:
            self._refuse("truncated", str(exc))
            counters["bytes_skipped"] += n_wire
            return None
        n = len(raw)
        if n < _MIN_FRAME or n > MAX_FRAME:
            self._refuse("runt" if n < _MIN_FRAME else "oversize", "decoded frame of %d bytes" % n)
            counters["bytes_skipped"] += n_wire
            return None
        if binascii.crc32(raw[:-CRC_SIZE]) != _CRC.unpack_from(raw, n - CRC_SIZE)[0]:
            self._refuse("crc", "CRC-32 mismatch")
            counters["bytes_skipped"] += n_wire
            return None
        version, fingerprint, code, seq = _HEADER.unpack_from(raw)
        try:
            if version != PROTO_VERSION:
                raise FrameError("version", "protocol version %d, this host speaks %d"
                                 % (version, PROTO_VERSION))
            if fingerprint != FINGERPRINT:
                raise FrameError("fingerprint", "schema fingerprint 0x%02x, this host's is 0x%02x"
                                 % (fingerprint, FINGERPRINT))
            name = TYPE_NAMES.get(code)
            if name is None:
                raise FrameError("unknown_type", "unknown packet type 0x%02x" % code)
            fields = PARSERS[name](raw[HEADER_SIZE:-CRC_SIZE])
            if self._check_ranges:
                check_ranges(name, fields)
        except FrameError as exc:
            self._refuse(exc.reason, str(exc))
            counters["bytes_skipped"] += n_wire
            return None
        counters["frames_ok"] += 1
        direction = 1 if code >= 0x80 else 0
        last = self._last_seq.get(direction)
        if last is not None:
            gap = (seq - last - 1) & 0xFFFF
            if gap:
                if gap < 0x8000:
                    counters["seq_gaps"] += 1
                    counters["seq_missing"] += gap
                else:
                    counters["seq_repeats"] += 1
        self._last_seq[direction] = seq
        return Packet(name, seq, fields, n_wire)

    def flush(self):
        """End of input: a pending partial frame is counted as truncated; returns []."""
        if self._pending:
            self._refuse("truncated", "stream ended inside a frame")
            self.counters["bytes_skipped"] += len(self._pending)
            self._pending = b""
        self._discarding = False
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


try:  # the pyserial ReaderThread shape, for the device session
    import serial.threaded as _threaded
except ImportError:  # pragma: no cover - pyserial is a pinned dependency
    _threaded = None

if _threaded is not None:
    class LinkProtocol(_threaded.Protocol):
        """``serial.threaded.Protocol``: feeds received bytes to a StreamDecoder and calls
        ``handle_packet(packet)`` for each valid packet (override it or pass ``on_packet``)."""

        def __init__(self, on_packet=None):
            self.decoder = StreamDecoder()
            self.transport = None
            self._on_packet = on_packet

        def connection_made(self, transport):
            self.transport = transport

        def data_received(self, data):
            for packet in self.decoder.feed(data):
                self.handle_packet(packet)

        def handle_packet(self, packet):
            if self._on_packet is not None:
                self._on_packet(packet)

        def connection_lost(self, exc):
            self.transport = None
            self.decoder.flush()
            super().connection_lost(exc)

"""The board's end of the link: board->host frames out, host->board commands in, no allocation.

Spec: ``protocol/PROTOCOL.md``. On the wire every frame is ``COBS(header | payload | CRC-32) | 0x00``;
the header is ``version u8, fingerprint u8, type u8, seq u16`` (little-endian), the CRC-32 (zlib
polynomial, the value ``binascii.crc32`` gives) covers header and payload and is stored LE, last.

Sending (``Sender``)::

    tx = Sender(stream_writer(sys.stdout.buffer))   # or any write(buf, n) that writes buf[0:n]
    tx.ack(T_SCAN, rx.seq, scan_id)
    tx.features(scan_id, first, records, first * FEATURE_SIZE, count)   # records: packed bytearray

Each method packs the payload with ``struct.pack_into`` into a preallocated frame buffer, computes
the CRC, COBS-encodes into a second preallocated buffer and calls ``write(buf, n)`` once with the
whole frame including its 0x00 delimiter. Nothing is allocated per frame (checked under
``micropython.heap_lock()`` by tests/test_firmware_wire.py), with one exception: ``log()`` given a
``str`` encodes it (give it bytes on hot paths). ``tx.seq`` is the sequence number the next frame
carries.

The CRC is computed here in two 16-bit halves, bit by bit (no table: two 256-entry tables would
hold 1 KB of the board's heap for a loop that runs once per frame), not by ``binascii.crc32``:
on a 32-bit board a 32-bit result is a heap-allocated big int (small ints stop at 2**30), and
``binascii.crc32`` needs a slice (another allocation) to cover part of a buffer. The three byte
loops (CRC, COBS encode, copy) run as ``@micropython.viper`` code under MicroPython (values stay
below 2**16, so 32- and 64-bit viper ints agree); their plain-Python reference, run under CPython,
is ``wire_ref.py``, which a board never loads. Viper means the module must be cross-compiled with
``mpy-cross -march=...``.

Receiving (``Receiver``)::

    rx = Receiver()
    used = 0
    while used < n:                       # buf[0:n] just read from the port
        used += rx.feed(buf, used, n - used)
        if rx.status == 0:                # a valid command frame
            code, fields = rx.command()   # code 0 and a tuple of fields, or a NAK_* code and None
        elif rx.status > 0:               # CRC-valid but refused: answer NAK(rx.type, rx.seq, rx.status)
            ...

``feed`` decodes COBS byte by byte into a fixed 256-byte buffer and stops right after a frame that
the caller must act on (``status`` 0 or a NAK code); garbage, CRC failures, runts, oversize frames
and malformed COBS are counted (``rx.counts``, an ``array('i')`` in the order RX_COUNTS: frames_ok,
crc_errors, oversize, runts, cobs_errors, version_mismatch, fingerprint_mismatch, unknown_type) and
skipped silently - the receive path never
raises and never allocates. ``command()`` (rare; may allocate) range-checks every field.

Feature records (18 bytes) are packed by ``pack_feature_into(buf, off, rec)`` from
``(theta_cdeg, r_mm, g_q8, i_l_q8, i_r_q8, wc_ddeg, wm_ddeg, wsl_ddeg, wsr_ddeg)``.

The layouts are written here as literal ``struct`` formats and sizes, and ``FINGERPRINT`` as the
byte the host derives from its schema (the low byte of the CRC-32 of a canonical text of every
packet's fields, MAVLink CRC_EXTRA style): the one definition of the wire format is the host's
``link/schema.py``, and tests/test_firmware_wire.py checks each literal here against it. The board
carries no format table and builds no schema text: that code and its strings would stay in the
heap of a board that imports ``.mpy`` files into RAM.
"""

import struct
import sys
from array import array

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731 - CPython stand-in

_MPY = sys.implementation.name == "micropython"
if _MPY:
    import micropython

PROTO_VERSION = const(1)

# Sizes. A decoded frame is header + payload + CRC <= MAX_FRAME; COBS adds one code byte per
# started 254-byte block: ceil(256 / 254) = 2, so an encoded frame is <= 258 bytes + delimiter.
HEADER_SIZE = const(5)
_CRC_SIZE = const(4)
MAX_FRAME = const(256)
MAX_PAYLOAD = const(247)  # MAX_FRAME - HEADER_SIZE - _CRC_SIZE
_MAX_ENCODED = const(258)
_MIN_FRAME = const(9)  # header + empty payload + CRC
FEATURE_SIZE = const(18)
FEATURES_PER_FRAME = const(13)  # 5-byte FEATURES preamble + 13 * 18 = 239 <= 247
RAW_PER_FRAME = const(120)  # 6-byte RAW preamble + 120 * 2 = 246 <= 247
_MAX_LOG_TEXT = const(240)
_COUNT_MASK = const(0x3FFFFFFF)  # counters wrap at 2**30: small ints on a 32-bit board

# Packet types: 0x01-0x7F host -> board, 0x80-0xFF board -> host. Names with a leading underscore
# (here and below) are used only in this module: MicroPython inlines them and keeps no global.
T_INFO_REQ = const(0x01)
T_SCAN = const(0x02)
T_STOP = const(0x03)
T_RESEND = const(0x04)
T_RAW_REQ = const(0x05)
T_REPL = const(0x06)
T_POSE_REQ = const(0x07)
_T_INFO = const(0x80)
_T_ACK = const(0x81)
_T_NAK = const(0x82)
_T_PROGRESS = const(0x83)
_T_FEATURES = const(0x84)
_T_SCAN_END = const(0x85)
_T_RAW = const(0x86)
_T_ERROR = const(0x87)
_T_LOG = const(0x88)
_T_POSE = const(0x89)

NAK_BAD_LENGTH = const(1)
NAK_BAD_FIELD = const(2)
NAK_UNKNOWN_TYPE = const(3)
NAK_BUSY = const(4)
NAK_NO_SUCH_SCAN = const(5)
NAK_NOT_SUPPORTED = const(6)
NAK_BAD_VERSION = const(7)
NAK_BAD_FINGERPRINT = const(8)

ERR_SONAR_TIMEOUT = const(1)
ERR_INDEX_NOT_FOUND = const(2)
ERR_LOST_STEPS = const(3)
ERR_STOPPED = const(4)
ERR_INTERNAL = const(5)

_LOG_DEBUG = const(0)
_LOG_INFO = const(1)
LOG_WARNING = const(2)
LOG_ERROR = const(3)

STATUS_SCANNING = const(1)  # INFO.status bit 0
STATUS_HAS_SCAN = const(2)  # INFO.status bit 1

RAW_INTENSITY = const(0)
RAW_RANGE = const(1)
PHASE_TURNING = const(0)
PHASE_PROCESSING = const(1)
POSE_GET = const(0)
_POSE_SET = const(1)
POSE_MOVE = const(2)
POSE_BLOCKED = const(1)  # POSE.flags bit 0: the set was refused or the move stopped at an obstacle

# The payload layouts as literals (struct formats of each packet's fixed part, and their sizes):
# the host's construct schema (host/omnihoming/link/schema.py) is the one definition of the wire
# format; tests/test_firmware_wire.py checks every literal here against it, field by field, and
# FINGERPRINT against the fingerprint it derives. A board holds no table and builds no schema text.
FINGERPRINT = const(0x42)
_HEADER_FMT = const("<BBBH")  # version fingerprint type seq
_FEATURE_FMT = const("<HHhhhHhHH")  # PROTOCOL.md's feature record, FEATURE_SIZE bytes
_F_SCAN = const("<BHHBHB")
_N_SCAN = const(9)
_F_RESEND = const("<HHBBBB")  # then bits:u8[count]
RESEND_FIXED = const(8)  # RESEND's fixed part: its bitmap starts at HEADER_SIZE + RESEND_FIXED
_F_RAW_REQ = const("<HBHH")
_N_RAW_REQ = const(7)
_F_POSE_REQ = const("<BiiH")
_N_POSE_REQ = const(11)
_F_INFO = const("<BBBBBBIHHHHHHBHI")
_N_INFO = const(29)
_F_ACK = const("<BHH")
_N_ACK = const(5)
_F_NAK = const("<BHB")
_N_NAK = const(4)
_F_PROGRESS = const("<HBHH")
_N_PROGRESS = const(7)
_F_FEATURES = const("<HHB")  # then records:feature[count]
_N_FEATURES = const(5)
_N_SCAN_END = const(30)  # "<HHIIIIIhHH", packed in two parts:
# SCAN_END split after set_crc (its third field, a u32): the head packed with set_crc as one u32
# or as two u16 halves (a Crc32's, no big int), the tail after it.
_F_END_HEAD = const("<HHI")
_N_END_HEAD = const(8)
_F_END_HEAD_HALVES = const("<HHHH")
_F_END_TAIL = const("<IIIIhHH")
_F_RAW = const("<HBHB")  # then samples:u16[count]
_N_RAW = const(6)
_F_ERROR = const("<BHi")
_N_ERROR = const(7)
_F_LOG = const("<B")  # then text:utf8
_N_LOG = const(1)
_F_POSE = const("<iiHB")
_N_POSE = const(11)


# CRC-32: reflected polynomial 0xEDB88320 (in 16-bit halves: 0xEDB8, 0x8320), init and final xor
# 0xFFFFFFFF; a byte is xored into the low half, then eight shifts right, each xoring the
# polynomial in when the bit shifted out was 1.
if _MPY:
    # the three byte loops in viper (the same arithmetic as wire_ref's reference loops; every value
    # stays below 2**16, so 32- and 64-bit viper ints agree). tests/test_firmware_wire.py checks
    # them against the reference.
    @micropython.viper
    def _crc_update_v(state, buf, off: int, n: int):
        st = ptr16(state)
        b = ptr8(buf)
        lo = st[0]
        hi = st[1]
        i = off
        end = off + n
        while i < end:
            lo ^= b[i]
            k = 0
            while k < 8:
                if lo & 1:
                    lo = ((lo >> 1) | ((hi & 1) << 15)) ^ 0x8320
                    hi = (hi >> 1) ^ 0xEDB8
                else:
                    lo = (lo >> 1) | ((hi & 1) << 15)
                    hi = hi >> 1
                k += 1
            i += 1
        st[0] = lo
        st[1] = hi

    @micropython.viper
    def _cobs_encode_v(src, n: int, dst) -> int:
        s = ptr8(src)
        d = ptr8(dst)
        code_i = 0
        o = 1
        code = 1
        last = n - 1
        i = 0
        while i < n:
            b = s[i]
            if b:
                d[o] = b
                o += 1
                code += 1
                if code == 0xFF:
                    if i == last:
                        d[code_i] = 0xFF
                        return o
                    d[code_i] = code
                    code_i = o
                    o += 1
                    code = 1
            else:
                d[code_i] = code
                code_i = o
                o += 1
                code = 1
            i += 1
        d[code_i] = code
        return o

    @micropython.viper
    def _copy_v(dst, doff: int, src, soff: int, n: int):
        d = ptr8(dst)
        s = ptr8(src)
        i = 0
        while i < n:
            d[doff + i] = s[soff + i]
            i += 1

    _crc_update = _crc_update_v
    _cobs_encode = _cobs_encode_v
    _copy = _copy_v
else:  # CPython (the host): the reference loops, which a board never loads (wire_ref.py)
    if "." in __name__:  # imported as part of a package (the host imports the tree as one)
        from . import wire_ref as _ref
    else:  # the modules top-level, as on a board
        import wire_ref as _ref

    _crc_update = _ref.crc_update
    _cobs_encode = _ref.cobs_encode
    _copy = _ref.copy


class Crc32:
    """A running CRC-32 kept in two 16-bit halves (no big ints, no allocation), e.g. for
    SCAN_END's ``set_crc``: ``reset()``, ``update(buf, off, n)`` per record batch, then pass it.
    ``lo`` / ``hi``: the halves of the finished CRC's complement (``value()`` is the int)."""

    def __init__(self):
        self.state = array("H", (0xFFFF, 0xFFFF))

    def reset(self):
        st = self.state
        st[0] = 0xFFFF
        st[1] = 0xFFFF

    def update(self, buf, off, n):
        _crc_update(self.state, buf, off, n)

    @property
    def lo(self):
        return self.state[0]

    @property
    def hi(self):
        return self.state[1]

    def value(self):
        """The CRC as an int (a big int on a 32-bit board: call it outside hot loops)."""
        return ((self.state[1] ^ 0xFFFF) << 16) | (self.state[0] ^ 0xFFFF)


_COMMAND_TYPES = (T_INFO_REQ, T_SCAN, T_STOP, T_RESEND, T_RAW_REQ, T_REPL, T_POSE_REQ)


# RESEND limits: the bitmap covers 8 * count indices from ``first``; each answer frame is sent
# ``copies`` times (0 = once); flags bit 0 asks for SCAN_END after the records.
MAX_RESEND_BITS = const(32)  # bitmap bytes: 256 features per RESEND
MAX_COPIES = const(16)
RESEND_END = const(1)


def cobs_encode_into(src, n, dst):
    """COBS-encode src[0:n] into dst[0:k] (no delimiter); returns k.

    A block that reaches 254 data bytes at the very end of the input gets no extra trailing code
    byte (the shorter of the two encodings decoders accept; pinned by a vector).
    dst must hold n + n // 254 + 1 bytes.
    """
    return _cobs_encode(src, n, dst)


def pack_feature_into(buf, off, rec):
    """Pack one feature record (any indexable of 9 ints, PROTOCOL.md order) at buf[off:off+18]."""
    struct.pack_into(_FEATURE_FMT, buf, off, rec[0], rec[1], rec[2], rec[3], rec[4],
                     rec[5], rec[6], rec[7], rec[8])


def stream_writer(stream):
    """A ``write(buf, n)`` for Sender over a stream, looping over short writes.

    MicroPython streams take ``write(buf, off, n)`` (no allocation); CPython ones get a memoryview
    slice. A ``None`` return (non-blocking stream, no room) is retried.
    """
    if not _MPY:
        return _ref.stream_writer(stream)
    w = stream.write

    def write(buf, n):
        off = 0
        while off < n:
            k = w(buf, off, n - off)
            if k:
                off += k
    return write


class Sender:
    """Board -> host frames, built in preallocated buffers and written with ``write(buf, n)``.

    Every payload is packed with its type's literal format (``_F_*`` / ``_N_*`` above, checked
    against the host's schema by tests/test_firmware_wire.py).
    """

    def __init__(self, write):
        self._write = write
        self._raw = bytearray(MAX_FRAME)  # header | payload | CRC
        self._enc = bytearray(_MAX_ENCODED + 1)  # COBS | 0x00
        self._crc = Crc32()
        self.seq = 0  # the next frame's sequence number (u16, wraps)
        self.frames_sent = 0
        self.bytes_sent = 0
        self._last_n = 0  # the last frame's length on the wire (for again())

    def _send(self, ptype, n):
        """Finish and write the frame whose payload (n bytes) is already at raw[5:5+n]."""
        raw = self._raw
        struct.pack_into(_HEADER_FMT, raw, 0, PROTO_VERSION, FINGERPRINT, ptype, self.seq)
        self.seq = (self.seq + 1) & 0xFFFF
        m = HEADER_SIZE + n
        crc = self._crc
        crc.reset()
        crc.update(raw, 0, m)
        struct.pack_into("<HH", raw, m, crc.lo ^ 0xFFFF, crc.hi ^ 0xFFFF)
        enc = self._enc
        k = cobs_encode_into(raw, m + _CRC_SIZE, enc)
        enc[k] = 0
        self._last_n = k + 1
        self._write(enc, k + 1)
        # counters wrap at 2**30 so that they stay small ints (no big int) on a 32-bit board
        self.frames_sent = (self.frames_sent + 1) & _COUNT_MASK
        self.bytes_sent = (self.bytes_sent + k + 1) & _COUNT_MASK
        return k + 1

    def again(self):
        """Write the last frame once more, byte for byte: a copy (same seq), for a line that loses
        most frames (RESEND ``copies``)."""
        n = self._last_n
        if n:
            self._write(self._enc, n)
            self.bytes_sent = (self.bytes_sent + n) & _COUNT_MASK
        return n

    def info(self, fw_major, fw_minor, fw_patch, board_kind, motor_steps_per_rev, samples_per_rev,
             intensity_step_cdeg, range_step_cdeg, sonar_max_mm, max_features, status,
             last_scan_id, board_id):
        """INFO; proto_version, fingerprint and max_frame are this codec's own."""
        struct.pack_into(_F_INFO, self._raw, HEADER_SIZE, PROTO_VERSION, FINGERPRINT,
                         fw_major, fw_minor, fw_patch, board_kind, motor_steps_per_rev,
                         samples_per_rev, intensity_step_cdeg, range_step_cdeg, sonar_max_mm,
                         max_features, MAX_FRAME, status, last_scan_id, board_id)
        return self._send(_T_INFO, _N_INFO)

    def ack(self, acked_type, acked_seq, value=0):
        struct.pack_into(_F_ACK, self._raw, HEADER_SIZE, acked_type, acked_seq, value)
        return self._send(_T_ACK, _N_ACK)

    def nak(self, acked_type, acked_seq, code):
        struct.pack_into(_F_NAK, self._raw, HEADER_SIZE, acked_type, acked_seq, code)
        return self._send(_T_NAK, _N_NAK)

    def progress(self, scan_id, phase, done, total):
        struct.pack_into(_F_PROGRESS, self._raw, HEADER_SIZE, scan_id, phase, done, total)
        return self._send(_T_PROGRESS, _N_PROGRESS)

    def features(self, scan_id, first, records, offset, count):
        """FEATURES for indices [first, first+count): ``count`` packed 18-byte records taken from
        ``records`` starting at *byte* offset ``offset``; 1 <= count <= 13."""
        if count < 1 or count > FEATURES_PER_FRAME:
            raise ValueError("features per frame: %d" % count)
        raw = self._raw
        struct.pack_into(_F_FEATURES, raw, HEADER_SIZE, scan_id, first, count)
        o = HEADER_SIZE + _N_FEATURES
        n = count * FEATURE_SIZE
        _copy(raw, o, records, offset, n)
        return self._send(_T_FEATURES, _N_FEATURES + n)

    def scan_end(self, scan_id, count, set_crc, proc_us, heap_peak, scan_ms, tof_limit_ms,
                 lost_steps, pings_no_echo, pings):
        """SCAN_END; ``set_crc`` is a Crc32 (no big int) or an int."""
        raw = self._raw
        if isinstance(set_crc, Crc32):
            # the u32 as two u16 halves (LE: low half first), no big int
            struct.pack_into(_F_END_HEAD_HALVES, raw, HEADER_SIZE, scan_id, count,
                             set_crc.lo ^ 0xFFFF, set_crc.hi ^ 0xFFFF)
        else:
            struct.pack_into(_F_END_HEAD, raw, HEADER_SIZE, scan_id, count, set_crc & 0xFFFFFFFF)
        struct.pack_into(_F_END_TAIL, raw, HEADER_SIZE + _N_END_HEAD, proc_us, heap_peak, scan_ms,
                         tof_limit_ms, lost_steps, pings_no_echo, pings)
        return self._send(_T_SCAN_END, _N_SCAN_END)

    def raw(self, scan_id, kind, first, samples, offset, count):
        """RAW: ``count`` u16 samples (1..120) from ``samples`` (array/list of ints) at element
        ``offset``; ``first`` is the sample index of the first one in the scan."""
        if count < 1 or count > RAW_PER_FRAME:
            raise ValueError("raw samples per frame: %d" % count)
        raw = self._raw
        struct.pack_into(_F_RAW, raw, HEADER_SIZE, scan_id, kind, first, count)
        o = HEADER_SIZE + _N_RAW
        for i in range(count):
            struct.pack_into("<H", raw, o + 2 * i, samples[offset + i])
        return self._send(_T_RAW, _N_RAW + 2 * count)

    def error(self, code, scan_id, detail):
        struct.pack_into(_F_ERROR, self._raw, HEADER_SIZE, code, scan_id, detail)
        return self._send(_T_ERROR, _N_ERROR)

    def log(self, level, text):
        """LOG: UTF-8 text cut to 240 bytes at a character boundary. bytes: no allocation."""
        if isinstance(text, str):
            text = text.encode()
        n = len(text)
        if n > _MAX_LOG_TEXT:
            n = _MAX_LOG_TEXT
            while n > 0 and (text[n] & 0xC0) == 0x80:  # don't split a multi-byte character
                n -= 1
        raw = self._raw
        struct.pack_into(_F_LOG, raw, HEADER_SIZE, level)
        _copy(raw, HEADER_SIZE + _N_LOG, text, 0, n)
        return self._send(_T_LOG, _N_LOG + n)

    def pose(self, x_mm, y_mm, heading_cdeg, flags):
        struct.pack_into(_F_POSE, self._raw, HEADER_SIZE, x_mm, y_mm, heading_cdeg, flags)
        return self._send(_T_POSE, _N_POSE)


# Receiver.counts: frames received, by outcome, in this order (RX_COUNTS in the docstring)
_RX_FRAMES_OK = const(0)
_RX_CRC_ERRORS = const(1)
_RX_OVERSIZE = const(2)
_RX_RUNTS = const(3)
_RX_COBS_ERRORS = const(4)
_RX_VERSION_MISMATCH = const(5)
_RX_FINGERPRINT_MISMATCH = const(6)
_RX_UNKNOWN_TYPE = const(7)
_RX_N = const(8)


class Receiver:
    """Host -> board frames from a byte stream: COBS, length, CRC, version, fingerprint checked.

    After ``feed`` returns, ``status`` is -1 (no frame to act on yet), 0 (a valid command:
    ``type``, ``seq``, payload at ``buf[5:5+length]``) or a NAK code for a CRC-valid frame that
    must be refused (NAK_BAD_VERSION, NAK_BAD_FINGERPRINT, NAK_UNKNOWN_TYPE; ``type``/``seq`` set).
    """

    def __init__(self):
        self.buf = bytearray(MAX_FRAME)
        self._crc = Crc32()
        self.status = -1
        self.type = 0
        self.seq = 0
        self.length = 0
        self._k = 0  # decoded bytes so far
        self._left = 0  # data bytes still due in the current COBS block
        self._prev = 0xFF  # previous code byte; 0xFF: no implied zero before the next block
        self._started = False
        self._discard = False
        # counters (bad frames are skipped, never raised), RX_COUNTS order; each wraps at 2**30.
        # One array, not an attribute each: an instance's attribute table is reallocated as it
        # fills (2, 4, ... 17, 23 entries), leaving each smaller one behind as a hole
        self.counts = array("i", bytes(4 * _RX_N))

    def _count(self, k):
        c = self.counts
        c[k] = (c[k] + 1) & _COUNT_MASK

    def reset(self):
        """Drop any partial frame (the next byte starts a new one)."""
        self._k = 0
        self._left = 0
        self._prev = 0xFF
        self._started = False
        self._discard = False

    def feed(self, data, off, n):
        """Consume data[off:off+n] up to and including the first frame to act on; returns the
        number of bytes consumed (== n unless a frame ended earlier)."""
        self.status = -1
        buf = self.buf
        k = self._k
        left = self._left
        prev = self._prev
        i = off
        end = off + n
        while i < end:
            b = data[i]
            i += 1
            if b == 0:
                self._k = k
                self._left = left
                if self._finish():
                    return i - off
                k = 0
                left = 0
                prev = 0xFF
                continue
            self._started = True
            if self._discard:
                continue
            if left == 0:  # a code byte opens the next block
                if prev != 0xFF:
                    if k >= MAX_FRAME:
                        self._overflow()
                        continue
                    buf[k] = 0
                    k += 1
                prev = b
                left = b - 1
            else:
                if k >= MAX_FRAME:
                    self._overflow()
                    continue
                buf[k] = b
                k += 1
                left -= 1
        self._k = k
        self._left = left
        self._prev = prev
        return n

    def _overflow(self):
        self._count(_RX_OVERSIZE)
        self._discard = True

    def _finish(self):
        """A delimiter arrived: judge the frame in buf[0:_k]; True if the caller must act."""
        k = self._k
        started = self._started
        discard = self._discard
        left = self._left
        self.reset()
        if not started or discard:  # empty frame (0x00 0x00) or already counted as oversize
            return False
        if left:
            self._count(_RX_COBS_ERRORS)  # the last block promised more bytes than arrived
            return False
        if k < _MIN_FRAME:
            self._count(_RX_RUNTS)
            return False
        buf = self.buf
        m = k - _CRC_SIZE
        crc = self._crc
        crc.reset()
        crc.update(buf, 0, m)
        if ((crc.lo ^ 0xFFFF) != buf[m] | (buf[m + 1] << 8)
                or (crc.hi ^ 0xFFFF) != buf[m + 2] | (buf[m + 3] << 8)):
            self._count(_RX_CRC_ERRORS)
            return False
        self.type = buf[2]
        self.seq = buf[3] | (buf[4] << 8)
        self.length = k - _MIN_FRAME
        if buf[0] != PROTO_VERSION:
            self._count(_RX_VERSION_MISMATCH)
            self.status = NAK_BAD_VERSION
        elif buf[1] != FINGERPRINT:
            self._count(_RX_FINGERPRINT_MISMATCH)
            self.status = NAK_BAD_FINGERPRINT
        elif self.type not in _COMMAND_TYPES:
            self._count(_RX_UNKNOWN_TYPE)
            self.status = NAK_UNKNOWN_TYPE
        else:
            self._count(_RX_FRAMES_OK)
            self.status = 0
        return True

    def command(self):
        """Decode the valid frame just received: ``(0, fields)`` or ``(NAK_code, None)``."""
        return decode_command(self.type, self.buf, HEADER_SIZE, self.length)


def decode_command(ptype, buf, off, n):
    """Range-check and decode a command payload buf[off:off+n].

    Returns ``(0, fields)`` with fields a tuple in PROTOCOL.md order (``()`` for INFO_REQ, STOP,
    REPL; RESEND's bitmap stays in ``buf`` after the fixed part), or ``(NAK_*, None)``. Never
    raises on any input. Lengths and formats are the literals above (``_F_*``, ``_N_*``).
    """
    if ptype == T_INFO_REQ or ptype == T_STOP or ptype == T_REPL:
        return (0, ()) if n == 0 else (NAK_BAD_LENGTH, None)
    if ptype == T_SCAN:
        if n != _N_SCAN:
            return NAK_BAD_LENGTH, None
        f = struct.unpack_from(_F_SCAN, buf, off)
        if f[0] != 0 or f[1] > 3600 or f[4] > 3600 or f[5] > FEATURES_PER_FRAME:
            return NAK_BAD_FIELD, None
        return 0, f
    if ptype == T_RESEND:
        if n < RESEND_FIXED:
            return NAK_BAD_LENGTH, None
        f = struct.unpack_from(_F_RESEND, buf, off)  # scan_id first frame_records copies flags count
        if n != RESEND_FIXED + f[5]:
            return NAK_BAD_LENGTH, None
        if (f[2] > FEATURES_PER_FRAME or f[3] > MAX_COPIES or f[4] > RESEND_END
                or f[5] > MAX_RESEND_BITS or (f[5] == 0 and f[4] == 0)
                or f[1] + 8 * f[5] > 0x10000):
            return NAK_BAD_FIELD, None
        return 0, f
    if ptype == T_RAW_REQ:
        if n != _N_RAW_REQ:
            return NAK_BAD_LENGTH, None
        f = struct.unpack_from(_F_RAW_REQ, buf, off)
        if f[1] > RAW_RANGE or f[3] == 0 or f[2] + f[3] > 0x10000:
            return NAK_BAD_FIELD, None
        return 0, f
    if ptype == T_POSE_REQ:
        if n != _N_POSE_REQ:
            return NAK_BAD_LENGTH, None
        f = struct.unpack_from(_F_POSE_REQ, buf, off)
        if f[0] > POSE_MOVE or f[3] > 35999:
            return NAK_BAD_FIELD, None
        return 0, f
    return NAK_UNKNOWN_TYPE, None

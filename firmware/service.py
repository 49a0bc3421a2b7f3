"""The link service: the board's command loop over the USB/pty byte stream.

Every command frame gets an answer: INFO_REQ is answered by INFO and POSE_REQ by POSE (or a NAK);
every other command first gets ACK (SCAN's ACK carries the new scan id) or NAK with a code, then its
data: SCAN -> PROGRESS..., FEATURES..., SCAN_END (or ERROR); RESEND -> the FEATURES its bitmap
asks for (each frame ``copies`` times), and SCAN_END when asked;
RAW_REQ -> RAW...; REPL -> ACK, then the service returns (the caller drops to the REPL); STOP
while idle -> ACK. While a scan runs, STOP is acknowledged and ends it (ERROR STOPPED follows),
INFO_REQ is answered (status "scanning") and every other command gets NAK BUSY.

Frames that fail COBS/CRC are dropped by the receiver (counted); CRC-valid frames with the wrong
version, fingerprint, type, length or a field out of range get NAK. Nothing a host sends can raise
out of here or make the board run code (no exec).

stdin is read byte by byte after ``select.poll`` says a byte is there (``read(n)`` would block
until n arrive); Ctrl-C (0x03 is a byte like any other here) is disabled with
``micropython.kbd_intr(-1)`` while serving and restored on exit. Output is binary frames on
``sys.stdout.buffer`` only; ``log()`` sends text as LOG frames, never ``print()``.
"""

import select
import sys
from array import array

import wire
from scanner import Scanner

try:
    import micropython

    _kbd_intr = micropython.kbd_intr
    from micropython import const
except (ImportError, AttributeError):  # CPython
    def _kbd_intr(_c):
        pass

    const = lambda x: x  # noqa: E731

_POLL_IDLE_MS = 1000
_RESEND_BITS = wire.HEADER_SIZE + wire.RESEND_FIXED  # where RESEND's bitmap starts

# run() results
EXIT_REPL = 0  # the host asked for the REPL
EXIT_EOF = 1  # the stream closed (the host side is gone)

# The service's integer state: one array('i') (``Service.st``) at these indices, not an attribute
# each (an instance's attribute table is reallocated as it fills, leaving the smaller ones behind
# as holes: see scanner.py)
_NEXT_SCAN_ID = const(0)
# the last SCAN started: (seq, scan id). A SCAN repeated with the same seq right after it is the
# host retrying because the ACK was lost: ACK it again, do not scan twice.
_LAST_SCAN_SEQ = const(1)
_LAST_SCAN_ID = const(2)
_LAST_TYPE = const(3)
_LAST_RESEND_SEQ = const(4)  # a RESEND the host sent several copies of is answered once
_EOF = const(5)  # the stream is closed
_REPL = const(6)  # the host asked for the REPL
_IS_VIRTUAL = const(7)  # a board the host can move (POSE)
# the last POSE_REQ answered: its seq and whether it was blocked. A copy with the same seq right
# after it is the host retrying: answered with the pose as it is, not placed or moved again (each
# placement is a render: re-doing every copy kept a loaded board rendering for many seconds)
_LAST_POSE_SEQ = const(8)
_LAST_POSE_BLOCKED = const(9)
_WORKING = const(10)  # the board's own work (hw.work) may have more to do
_ST_LEN = const(11)


def board_id(hw):
    """The board's identity in INFO, < 2**30 (a small int on a 32-bit board): ``hw.BOARD_ID``
    where the wiring sets one (the virtual board: drawn by its launcher), else folded from the
    chip's unique id (``machine.unique_id()``: the RP2040's flash serial number), else 0."""
    given = getattr(hw, "BOARD_ID", None)
    if given is not None:
        return given & 0x3FFFFFFF
    try:
        import machine

        uid = machine.unique_id()
    except (ImportError, AttributeError, OSError):
        return 0
    h = 0
    for b in uid:
        h = (h * 31 + b) & 0x3FFFFFFF
    return h


class Service:
    """One link session over ``stream_in`` / ``stream_out`` with the board ``hw``."""

    def __init__(self, hw, stream_in, stream_out, cfg, make_detector, buffers=None):
        """``cfg``: the board's settings (config.resolve); ``make_detector``, ``buffers``: see
        Scanner."""
        st = array("i", bytes(4 * _ST_LEN))
        self.st = st
        self.hw = hw
        if stream_in is None:
            stream_in = sys.stdin.buffer
        if stream_out is None:
            stream_out = sys.stdout.buffer
        self._readinto = stream_in.readinto  # (holds the stream)
        self._byte = bytearray(1)
        poll = select.poll()
        poll.register(stream_in, select.POLLIN)
        self._ipoll = poll.ipoll  # (holds the poll object)
        for _ in self._ipoll(0):  # the first call allocates the result tuple; do it now
            break
        self.tx = wire.Sender(wire.stream_writer(stream_out))
        self.rx = wire.Receiver()
        self.scanner = Scanner(hw, self.tx, self._poll_during_scan, cfg, make_detector, buffers)
        st[_NEXT_SCAN_ID] = 1
        st[_LAST_SCAN_SEQ] = -1
        st[_LAST_TYPE] = -1
        st[_LAST_RESEND_SEQ] = -1
        st[_LAST_POSE_SEQ] = -1
        # the board's own work between commands (the virtual board's render after a pose change)
        self._work = getattr(hw, "work", None)  # (the boot's render is done: nothing pending)
        self.board_kind = getattr(hw, "BOARD_KIND", 0)
        self.board_id = board_id(hw)
        st[_IS_VIRTUAL] = self.board_kind == 0 and getattr(hw, "pose", None) is not None

    # -- input -----------------------------------------------------------------------------------
    def _read_byte(self, timeout_ms):
        """Feed at most one byte to the receiver; True when a frame is ready to act on. (Whether
        a byte came at all: ``_byte_came``.)"""
        for _ in self._ipoll(timeout_ms):
            if not self._readinto(self._byte, 1):
                self.st[_EOF] = 1  # poll says readable, nothing comes: the stream is closed
                return False
            self.rx.feed(self._byte, 0, 1)
            return self.rx.status >= 0
        return False

    def _byte_came(self, timeout_ms):
        """``_read_byte`` that says whether a byte came: 2 a frame is ready, 1 a byte was fed, 0
        none (the receiver's status is -1 after every byte it is fed, so a status it cannot have
        set tells). The per-step poll uses ``_read_byte`` itself: no extra work per step."""
        rx = self.rx
        rx.status = -2
        if self._read_byte(timeout_ms):
            return 2
        return 0 if rx.status == -2 else 1

    # -- answers -------------------------------------------------------------------------------
    def _poll_during_scan(self):
        """Called once per sample step by the scanner: True when STOP arrived (acknowledged)."""
        if not self._read_byte(0):
            return False
        return self._answer_during_scan()

    def _answer_during_scan(self):
        """Answer the frame the receiver holds while a scan runs; True when it was STOP."""
        rx = self.rx
        if rx.status > 0:
            self.tx.nak(rx.type, rx.seq, rx.status)
            return False
        t = rx.type
        if t == wire.T_STOP:
            if rx.length:
                self.tx.nak(t, rx.seq, wire.NAK_BAD_LENGTH)
                return False
            self.tx.ack(t, rx.seq, 0)
            return True
        if t == wire.T_INFO_REQ and rx.length == 0:
            self.scanner.send_info(self.board_kind, wire.STATUS_SCANNING, self.board_id)
            return False
        self.tx.nak(t, rx.seq, wire.NAK_BUSY)
        return False

    def _finish_work(self):
        """Before a scan reads the sensors: complete the board's own work (the render of a new
        pose), answering the host between slices as during the scan itself (INFO with status
        scanning, STOP, BUSY for the rest). True when STOP came."""
        work = self._work
        st = self.st
        if work is not None and st[_WORKING]:
            while work():
                while self._byte_came(0):  # every byte waiting, then the next slice
                    if self.rx.status >= 0 and self._answer_during_scan():
                        return True
        st[_WORKING] = 0
        return False

    def _handle(self):
        """Act on the frame the receiver holds (idle)."""
        rx = self.rx
        tx = self.tx
        t = rx.type
        seq = rx.seq
        if rx.status > 0:
            tx.nak(t, seq, rx.status)
            return
        code, f = rx.command()
        if code:
            tx.nak(t, seq, code)
            return
        sc = self.scanner
        st = self.st
        repeated = t == st[_LAST_TYPE] and t == wire.T_SCAN and seq == st[_LAST_SCAN_SEQ]
        repeated_type = st[_LAST_TYPE]
        st[_LAST_TYPE] = t
        if t == wire.T_INFO_REQ:
            self.scanner.send_info(self.board_kind, 0, self.board_id)
        elif t == wire.T_SCAN:
            if repeated and sc.has_scan and sc.scan_id == st[_LAST_SCAN_ID]:
                tx.ack(t, seq, st[_LAST_SCAN_ID])  # its data is the host's to RESEND
                return
            code = sc.check(f[1], f[2], f[3], f[4])
            if code:
                tx.nak(t, seq, code)
                return
            scan_id = st[_NEXT_SCAN_ID]
            st[_NEXT_SCAN_ID] = scan_id + 1 if scan_id < 0xFFFF else 1
            st[_LAST_SCAN_SEQ] = seq
            st[_LAST_SCAN_ID] = scan_id
            tx.ack(t, seq, scan_id)
            sc.set_frame_records(f[5])
            if self._finish_work():  # STOP while the board finished its own work first
                sc.has_scan = False
                sc.interrupted()
                tx.error(wire.ERR_STOPPED, scan_id, 0)
                return
            sc.run(scan_id)
        elif t == wire.T_STOP:
            tx.ack(t, seq, 0)  # nothing to stop; STOP is always acknowledged
        elif t == wire.T_RESEND:
            scan_id, first = f[0], f[1]
            if not sc.has_scan or scan_id != sc.scan_id:
                tx.nak(t, seq, wire.NAK_NO_SUCH_SCAN)
            elif first > sc.n_features:
                tx.nak(t, seq, wire.NAK_BAD_FIELD)
            else:
                tx.ack(t, seq, 0)
                if seq != st[_LAST_RESEND_SEQ]:  # not a copy of the RESEND just answered
                    st[_LAST_RESEND_SEQ] = seq
                    self._resend(f, rx.buf, _RESEND_BITS)
        elif t == wire.T_RAW_REQ:
            scan_id, kind, first, count = f
            if not sc.has_scan or scan_id != sc.scan_id:
                tx.nak(t, seq, wire.NAK_NO_SUCH_SCAN)
            elif first + count > sc.raw_length(kind):
                tx.nak(t, seq, wire.NAK_BAD_FIELD)
            else:
                tx.ack(t, seq, 0)
                sc.send_raw(kind, first, count)
        elif t == wire.T_REPL:
            tx.ack(t, seq, 0)
            st[_REPL] = 1
        elif t == wire.T_POSE_REQ:
            if not st[_IS_VIRTUAL]:
                tx.nak(t, seq, wire.NAK_NOT_SUPPORTED)
                return
            op, x_mm, y_mm, heading_cdeg = f
            pose = self.hw.pose
            blocked = False
            if t == repeated_type and seq == st[_LAST_POSE_SEQ]:
                blocked = st[_LAST_POSE_BLOCKED]  # a retry of the POSE_REQ just answered
            elif op != wire.POSE_GET:  # a set is refused, a move stops, where an obstacle is
                blocked = pose.set(x_mm, y_mm, heading_cdeg, op == wire.POSE_MOVE)
                st[_WORKING] = 1  # the new pose's render (hw.work)
            st[_LAST_POSE_SEQ] = seq
            st[_LAST_POSE_BLOCKED] = 1 if blocked else 0
            x_mm, y_mm, heading_cdeg = pose.get()
            tx.pose(int(x_mm), int(y_mm), int(heading_cdeg), wire.POSE_BLOCKED if blocked else 0)
        else:
            tx.nak(t, seq, wire.NAK_UNKNOWN_TYPE)

    def _resend(self, f, bits, off):
        """RESEND's answer: the records its bitmap (bits[off:off+count], bit j of byte b is index
        first + 8b + j) asks for, runs of consecutive ones in frames of up to ``frame_records``,
        each frame written ``copies`` times; then SCAN_END (as often) if flags asks for it."""
        sc = self.scanner
        tx = self.tx
        first, per_frame, copies, flags, count = f[1], f[2], f[3], f[4], f[5]
        per_frame = per_frame or wire.FEATURES_PER_FRAME
        sc.set_frame_records(per_frame)
        n = sc.n_features
        end = first + 8 * count
        if end > n:
            end = n
        i = first
        while i < end:
            j = i - first
            if not bits[off + (j >> 3)] & (1 << (j & 7)):
                i += 1
                continue
            k = 1  # the run of wanted indices from i
            while i + k < end and k < per_frame:
                j = i + k - first
                if not bits[off + (j >> 3)] & (1 << (j & 7)):
                    break
                k += 1
            k = sc.send_frame(i, k)
            for _ in range(1, copies):
                tx.again()
            i += k
        if flags & wire.RESEND_END:
            sc.send_end()
            for _ in range(1, copies):
                tx.again()

    def _internal(self, exc):
        """A bug must not kill the board: say so (ERROR INTERNAL and a LOG), serve on."""
        self.scanner.interrupted()  # it may have stopped mid-revolution
        try:
            self.tx.error(wire.ERR_INTERNAL, self.scanner.scan_id, 0)
            self.tx.log(wire.LOG_ERROR, "internal: %r" % (exc,))
        except Exception:
            pass

    def run(self):
        """Serve until the REPL command (EXIT_REPL) or the end of the stream (EXIT_EOF).

        Between commands the board does its own work (``hw.work``: the virtual board's render of
        a new pose) a slice at a time, whenever no byte is waiting, so a command is answered
        within a slice (a few ms) whatever the board computes."""
        _kbd_intr(-1)
        try:
            st = self.st
            work = self._work
            while not st[_REPL] and not st[_EOF]:
                busy = work is not None and st[_WORKING]
                came = self._byte_came(0 if busy else _POLL_IDLE_MS)
                if came == 2:
                    try:
                        self._handle()
                    except Exception as exc:
                        self._internal(exc)
                elif busy and not came and not st[_EOF]:
                    try:
                        st[_WORKING] = 1 if work() else 0
                    except Exception as exc:
                        st[_WORKING] = 0
                        self._internal(exc)
        finally:
            _kbd_intr(3)
        return EXIT_REPL if self.st[_REPL] else EXIT_EOF

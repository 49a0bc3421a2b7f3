"""The link's byte pipe: what the session writes to and reads from, and the clock it keeps time by.

A pipe has ``name`` (the port, for messages), ``write(data)``, ``read(wait_s)`` (the bytes that
arrived, waiting up to ``wait_s`` for the first one; ``b""`` when none came), ``break_input()`` (drop
what is already waiting: a boot banner, an old session's bytes) and ``close()``; a failed write or
read raises ``DeviceError`` ("the board is gone"). ``SerialPipe`` is pyserial's port (USB CDC, a
UART, a virtual board's pty); tests hand the session a pipe of their own with a clock of their own
(``clock.now()``), so that delays of seconds cost none.

``Capture`` wraps a pipe and writes every byte that passes, both directions, with its time, to a
capture file (``homing scan --capture FILE``); ``homing decode`` reads it. The format,
``omnicap/1``, is in protocol/PROTOCOL.md ("Captures").
"""

import select
import struct
import time

import serial

from omnihoming.errors import DeviceError

#: pyserial's read timeout where the port has no descriptor to wait on (not POSIX)
_FALLBACK_TIMEOUT_S = 0.02


class CannotOpen(DeviceError):
    """The port itself cannot be opened (absent, not a serial device, taken by another program)."""


class MonotonicClock:
    """Wall-clock seconds for the session's timing (``time.monotonic``)."""

    @staticmethod
    def now():
        return time.monotonic()


class SerialPipe:
    """A serial port through pyserial, held exclusively; reads wait on its descriptor."""

    def __init__(self, port, baudrate=115200):
        self.name = port
        try:
            self._ser = serial.Serial(port, baudrate=baudrate, timeout=0, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise CannotOpen("cannot open %s: %s" % (port, exc)) from None
        try:
            self._fd = self._ser.fileno()
        except (AttributeError, NotImplementedError, serial.SerialException, OSError):
            self._fd = None
            self._ser.timeout = _FALLBACK_TIMEOUT_S

    @property
    def is_open(self):
        return self._ser is not None

    def break_input(self):
        try:
            self._ser.reset_input_buffer()
        except (serial.SerialException, OSError):
            pass

    def write(self, data):
        try:
            self._ser.write(data)
            self._ser.flush()
        except (serial.SerialException, OSError, AttributeError) as exc:
            raise DeviceError("%s: write failed, the board is gone (%s)" % (self.name, exc)) \
                from None

    def read(self, wait_s):
        ser = self._ser
        try:
            n = ser.in_waiting
            if not n:
                if self._fd is None:
                    return ser.read(1)
                if not select.select([self._fd], [], [], max(0.0, wait_s))[0]:
                    return b""
                n = ser.in_waiting or 1
            return ser.read(n)
        except (serial.SerialException, OSError, TypeError, ValueError, AttributeError) as exc:
            raise DeviceError("%s: read failed, the board is gone (%s)" % (self.name, exc)) \
                from None

    def close(self):
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except Exception:  # closing a vanished port: nothing left to do
                pass


#: A capture file begins with these 10 bytes (PROTOCOL.md "Captures").
CAPTURE_MAGIC = b"omnicap/1\n"
#: One record's head: direction (0 host -> board, 1 board -> host), microseconds since the
#: capture began (u64), the number of bytes that follow (u32); little-endian.
CAPTURE_RECORD = struct.Struct("<BQI")
TO_BOARD = 0
TO_HOST = 1


class Capture:
    """A pipe that also writes what passes through it to ``out`` (a binary file), both ways."""

    def __init__(self, pipe, out, clock=MonotonicClock):
        self._pipe = pipe
        self._out = out
        self._clock = clock
        self._t0 = clock.now()
        self.name = pipe.name
        out.write(CAPTURE_MAGIC)

    def _record(self, direction, data):
        if data and self._out is not None:
            us = int(round((self._clock.now() - self._t0) * 1e6))
            self._out.write(CAPTURE_RECORD.pack(direction, max(0, us), len(data)) + bytes(data))
            self._out.flush()  # whole records on disk as they happen: a capture can be watched

    def break_input(self):
        self._pipe.break_input()

    def write(self, data):
        self._record(TO_BOARD, data)
        self._pipe.write(data)

    def read(self, wait_s):
        data = self._pipe.read(wait_s)
        self._record(TO_HOST, data)
        return data

    def close(self):
        try:
            self._pipe.close()
        finally:
            out, self._out = self._out, None
            if out is not None:
                out.flush()


def read_capture(data):
    """The records of an ``omnicap/1`` capture (bytes): ``[(direction, t_us, bytes)]``; a record
    cut short at the end (a capture stopped mid-write) is kept as far as it goes. ValueError when
    ``data`` is not a capture."""
    if not data.startswith(CAPTURE_MAGIC):
        raise ValueError("not an omnicap/1 capture")
    out = []
    i = len(CAPTURE_MAGIC)
    head = CAPTURE_RECORD.size
    while i + head <= len(data):
        direction, t_us, n = CAPTURE_RECORD.unpack_from(data, i)
        if direction not in (TO_BOARD, TO_HOST):
            raise ValueError("record at byte %d: direction %d is neither 0 nor 1" % (i, direction))
        i += head
        out.append((direction, t_us, data[i:i + n]))
        i += n
    return out

"""The one pty relay of the rig: bytes between two file descriptors, each way through a bounded
queue, on one thread.

The virtual board (``rig/virtual.py``: the user's pty on one side, the MicroPython process's pty on
the other) and the fault line (``rig/faultline.py``: our pty on one side, a board's device on the
other) are both a :class:`Relay` with their own hooks:

* ``fd(side)`` — the descriptor of ``HOST`` or ``BOARD`` now (None: that side is gone for the moment);
* ``received(side, data, now)`` — what of the bytes read from ``side`` goes to the other side;
* ``closed(side, now)`` — a read from ``side`` returned nothing (EOF, or EIO: no opener);
* ``hold_until(side)`` — nothing is written to ``side`` before this time (a stalled line);
* ``tick(now)`` — once per round, after reading and writing (restart a process, reopen a device).

Bytes queued towards a side that does not read are dropped beyond ``MAX_PENDING_BYTES`` (a USB CDC
with no host reading drops too; 64 KiB holds more than one whole scan's feature stream), and bytes
that cannot be delivered (nobody has the other side open) are lost, as on a real line.
"""

import os
import pty
import select
import threading
import time
import tty

HOST = "host"
BOARD = "board"
SIDES = (HOST, BOARD)
OTHER = {HOST: BOARD, BOARD: HOST}

MAX_PENDING_BYTES = 65536
_ROUND_S = 0.05  # the longest a round waits for something to happen


def open_pty():
    """A new pseudo-terminal pair, binary-clean: ``(master fd, slave fd, slave device path)``.

    The slave is raw (no echo, no CR/LF translation, no signals on 0x03); the master, which the
    relay reads and writes, does not block."""
    master, slave = pty.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return master, slave, os.ttyname(slave)


def open_raw(path):
    """Open a device path for relaying: read-write, not our controlling tty, non-blocking, raw."""
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        if os.isatty(fd):
            tty.setraw(fd)
    except OSError:
        pass
    return fd


def bounded_append(queue, data):
    """Append ``data`` to ``queue``, keeping only its last ``MAX_PENDING_BYTES``."""
    queue += data
    if len(queue) > MAX_PENDING_BYTES:
        del queue[:len(queue) - MAX_PENDING_BYTES]


class Relay:
    """The copying loop; subclasses say where the bytes come from and what happens to them."""

    thread_name = "relay"

    def __init__(self):
        self.to = {HOST: bytearray(), BOARD: bytearray()}  # bytes waiting to be written to a side
        self._relay_stopping = threading.Event()
        self._relay_thread = None

    # -- hooks ----------------------------------------------------------------------------------
    def fd(self, side):
        raise NotImplementedError

    def received(self, side, data, now):
        return data

    def closed(self, side, now):
        pass

    def hold_until(self, side):
        return 0.0

    def tick(self, now):
        pass

    # -- running --------------------------------------------------------------------------------
    def start_relay(self):
        self._relay_thread = threading.Thread(target=self._relay, name=self.thread_name, daemon=True)
        self._relay_thread.start()

    def stop_relay(self, timeout_s=2.0):
        self._relay_stopping.set()
        if self._relay_thread is not None:
            self._relay_thread.join(timeout=timeout_s)
            self._relay_thread = None

    # a relay is used as ``with Relay(...) as r:`` — start() and stop() are the subclass's
    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    @property
    def relay_stopping(self):
        return self._relay_stopping.is_set()

    def _relay(self):
        while not self._relay_stopping.is_set():
            now = time.monotonic()
            fds = {side: self.fd(side) for side in SIDES}
            sides = {fd: side for side, fd in fds.items() if fd is not None}
            wlist = [fds[s] for s in SIDES
                     if self.to[s] and fds[s] is not None and now >= self.hold_until(s)]
            holds = [self.hold_until(s) - now for s in SIDES
                     if self.to[s] and self.hold_until(s) > now]
            try:
                readable, writable, _ = select.select(list(sides), wlist, [], min([_ROUND_S] + holds))
            except (OSError, ValueError):
                break
            now = time.monotonic()
            for fd in readable:
                side = sides[fd]
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:  # EIO: the other end of that pty has no opener right now
                    data = b""
                if not data:
                    self.closed(side, now)
                    continue
                data = self.received(side, data, now)
                if data:
                    bounded_append(self.to[OTHER[side]], data)
            for fd in writable:
                queue = self.to[sides[fd]]
                try:
                    n = os.write(fd, queue)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    n = len(queue)  # nobody to deliver to: lost, as on a real line
                del queue[:n]
            self.tick(now)

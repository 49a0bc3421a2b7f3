"""A session with a scanner board over a serial port (USB CDC, UART, or a virtual board's pty).

``Device(port)`` opens the port (``transport.SerialPipe``; or the ``pipe`` given, with its own
``clock``) and does the INFO handshake, refusing a board whose protocol version or schema
fingerprint differs from this host's. It is three parts put together:

* the transport (``link/transport.py``): the byte pipe, and ``capture`` (a file that receives
  every byte both ways: ``homing scan --capture``);
* the request/retry policy (``link/policy.py``, ``Link``, which ``Device`` is): commands wait for
  their ACK (or the INFO / POSE answer) and are retried; a NAK raises ``NakError`` naming its code;
  a board silent for ``policy.NO_ANSWER_S`` is "no answer"; an INFO from another board than the
  one the session began with (its ``board_id``) raises ``OtherBoard``;
* the scan collector (``link/collect.py``): ``scan()`` collects a whole scan — PROGRESS drives a
  progress bar on stderr, FEATURES are kept by index, SCAN_END's count and set checksum are
  checked and whatever is missing or damaged is fetched again with RESEND; ``raw()`` fetches the
  last scan's raw profiles.

The board answers INFO_REQ with INFO and POSE_REQ with POSE; every other command with ACK (SCAN's
carries the scan id) or NAK, then its data (firmware/service.py).
"""

import sys

from omnihoming.errors import DeviceError
from omnihoming.link.codec import encode_frame
from omnihoming.link.collect import ScanCollector, record_tuple, runs, set_crc
from omnihoming.link.policy import (ACK_TIMEOUT_S, GIVE_UP_S, NO_ANSWER_S, PATIENCE_S, RETRIES,
                                    AtRepl, BoardRestarted, Link, NakError, OtherBoard, at_repl,
                                    repl_message)
from omnihoming.link.schema import NAK_CODES, TYPE_CODES
from omnihoming.link.transport import Capture, CannotOpen, MonotonicClock, SerialPipe

__all__ = ["Device", "CannotOpen", "AtRepl", "BoardRestarted", "NakError", "OtherBoard",
           "record_tuple", "set_crc", "at_repl", "repl_message", "ACK_TIMEOUT_S", "RETRIES",
           "NO_ANSWER_S"]

_runs = runs  # (the name the tests knew it by)


class Device(Link):
    """One link session. Use as a context manager or call ``close()``."""

    def __init__(self, port, silence_s=5.0, ack_timeout_s=None, retries=None, progress=True,
                 repair_s=PATIENCE_S, give_up_s=GIVE_UP_S, pipe=None, clock=MonotonicClock,
                 capture=None):
        """``port``: the device path (a ``SerialPipe`` is opened on it) unless ``pipe`` is given;
        ``capture``: a binary file that receives the link's bytes (``transport.Capture``)."""
        if pipe is None:
            pipe = SerialPipe(port)
        if capture is not None:
            pipe = Capture(pipe, capture, clock)
        Link.__init__(self, pipe, clock, silence_s=silence_s, ack_timeout_s=ack_timeout_s,
                      retries=retries, repair_s=repair_s, give_up_s=give_up_s)
        self.port_name = port if port is not None else pipe.name
        self.collector = ScanCollector(self, progress, self._stop_after_interrupt)
        pipe.break_input()  # a boot banner or an old session's bytes
        try:
            self.info = self.handshake()
        except BaseException:
            self.close()  # no session: let go of the port (an exclusive lock) at once
            raise

    @property
    def progress(self):
        return self.collector.progress

    @progress.setter
    def progress(self, value):
        self.collector.progress = value

    @property
    def busy(self):
        return self.collector.busy

    # -- the scan collector ------------------------------------------------------------------
    def scan(self, sonar_step_ddeg=0, edge_threshold_q8=0, lowpass_half_width=0,
             progress_every_ddeg=450):
        """One scan, complete and checked (``collect.ScanCollector.scan``)."""
        return self.collector.scan(sonar_step_ddeg, edge_threshold_q8, lowpass_half_width,
                                   progress_every_ddeg)

    def raw(self, scan_id, kind, count):
        """The last scan's raw profile ``kind`` (``collect.ScanCollector.raw``)."""
        return self.collector.raw(scan_id, kind, count)

    # -- the board's commands ----------------------------------------------------------------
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
        clock = self.clock
        code = TYPE_CODES["REPL"]
        seq = self.next_seq()
        frame = encode_frame("REPL", seq)
        start = clock.now()
        while True:
            self._write(frame)
            deadline = clock.now() + self.ack_timeout_s
            while clock.now() < deadline:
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
            limit = self.repair_s if self._line_damage() else self.patience_s()
            if clock.now() - start > limit:
                raise self.silent("REPL")

    def _at_repl(self, code, seq):
        """After a REPL without ACK: True if the board is at the REPL (see ``repl``)."""
        frames0, bytes0 = self.decoder.counters["frames_ok"], self.bytes_in
        self.write_raw(b"\r\x03")
        deadline = self.clock.now() + self.ack_timeout_s
        while self.clock.now() < deadline:
            p = self.next_packet(0.02)
            if p is not None and p.type == "ACK" and p.fields["acked_type"] == code \
                    and p.fields["acked_seq"] == seq:
                return True  # the ACK, late
        return self.bytes_in > bytes0 and self.decoder.counters["frames_ok"] == frames0

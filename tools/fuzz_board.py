"""The board under hostile input: the real firmware on the MicroPython unix port, fed garbage.

    .venv/bin/python tools/fuzz_board.py --inputs 100000          # the `make fuzz` campaign
    .venv/bin/python tools/fuzz_board.py --inputs 2000 --json     # bounded (the tests run this)
    .venv/bin/python tools/fuzz_board.py --port /dev/pts/N --inputs 20000   # a running board

By default it starts the link service (firmware/service.py with the virtual board's wiring) under
the unix port on pipes; with ``--port`` it writes into a board's device instead (``homing board``,
or a real board). Each *input* is one hostile write, drawn from a seeded generator:

* random bytes (0x03 included: Ctrl-C must not stop the board), runs of them with no delimiter
  longer than any frame (oversize), COBS-valid but over-long frames (oversize decoded);
* valid command frames with bit flips, truncated ones, ones glued to garbage without a delimiter;
* CRC-valid frames with mutated headers and payloads (wrong version, fingerprint, type, length,
  out-of-range fields) - these reach the command decoder, which random bytes never do;
* floods: up to 40 back-to-back valid commands (INFO_REQ, STOP, POSE get, RESEND, RAW_REQ);
* now and then (0.5 %) a valid SCAN with hostile input behind it, read while the table turns.

The REPL command is never sent intact (it rightly leaves the link service), nor a well-formed
POSE set or move (it would only move the virtual robot). Inputs go in batches; every batch ends with a
delimiter and an INFO_REQ probe. The expected answers come from the board's own receiver
(``firmware/wire.py`` under CPython) run over the same bytes: every frame it delivers must get
exactly one answer from the board (INFO_REQ -> INFO, POSE_REQ -> POSE or NAK, others ACK or NAK)
and a malformed one nothing but a NAK with the predicted code (or BUSY while a scan runs); no
other answers may appear, nor ERROR INTERNAL (an exception the service caught); the board's own
frames must all be intact; the process must stay up.
Exit status 0 when all that held, 1 otherwise (the first violation is printed).
"""

import argparse
import json
import os
import random
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

from omnihoming.link import StreamDecoder, encode_frame
from omnihoming.link.codec import raw_frame, resend_fields
from omnihoming.link.schema import FINGERPRINT, PROTO_VERSION, TYPE_CODES, Nak, Status
from omnihoming.rig.virtual import micropython_exe
from omnihoming.fw import wire

REPO = Path(__file__).resolve().parents[1]

#: The service the campaign feeds: the virtual board's, on the process's stdin/stdout.
SERVE = REPO / "tests" / "mpy_lib" / "serve_virtual.py"

_ANSWER_TYPES = ("ACK", "NAK", "INFO", "POSE")


class Generator:
    """Seeded hostile inputs; every CRC-valid frame it builds gets a fresh sequence number."""

    def __init__(self, seed):
        self.rng = random.Random(seed)
        self.seq = 0
        self.kinds = {}

    def _next_seq(self):
        s = self.seq
        self.seq = (s + 1) & 0xFFFF
        return s

    def good(self):
        """A valid, cheap command (one answer, little output)."""
        r = self.rng
        seq = self._next_seq()
        k = r.randrange(5)
        if k == 0:
            return encode_frame("INFO_REQ", seq)
        if k == 1:
            return encode_frame("STOP", seq)
        if k == 2:
            return encode_frame("POSE_REQ", seq, op=0, x_mm=0, y_mm=0, heading_cdeg=0)
        if k == 3:  # no scan is held by a fresh board: NAK NO_SUCH_SCAN, or a few features
            first = r.randrange(30)
            return encode_frame("RESEND", seq, **resend_fields(
                r.randrange(1, 4), range(first, first + r.randrange(1, 14)), end=True))
        return encode_frame("RAW_REQ", seq, scan_id=r.randrange(1, 4), kind=r.randrange(2),
                            first=r.randrange(3600), count=r.randrange(1, 5))

    def mutated(self):
        """A CRC-valid frame whose header or payload is wrong (or, rarely, right)."""
        r = self.rng
        seq = self._next_seq()
        version, fingerprint = PROTO_VERSION, FINGERPRINT
        k = r.randrange(8)
        ptype = r.randrange(1, 0x80)
        if k == 0:
            version = r.choice([0, 2, 255])
        elif k == 1:
            fingerprint = FINGERPRINT ^ r.randrange(1, 256)
        elif k == 2:
            ptype = r.randrange(0x08, 0x100)  # unknown, or a board->host type sent to the board
        else:
            ptype = r.randrange(1, 8)
        if ptype == TYPE_CODES["REPL"] and version == PROTO_VERSION and fingerprint == FINGERPRINT:
            ptype = TYPE_CODES["INFO_REQ"]  # an intact REPL would rightly end the service
        # payload: the right length with random fields, a wrong length, or random bytes
        lengths = {1: 0, 2: 8, 3: 0, 4: 6, 5: 7, 6: 0, 7: 11}
        n = lengths.get(ptype, r.randrange(0, 20))
        m = r.randrange(4)
        if m == 1:
            n = max(0, n + r.choice([-2, -1, 1, 2, 30]))
        elif m == 2:
            n = r.randrange(0, wire.MAX_PAYLOAD + 1)
        payload = bytes(r.randrange(256) for _ in range(n))
        if ptype == TYPE_CODES["POSE_REQ"] and n == 11 and payload[0] in (1, 2):
            payload = b"\x00" + payload[1:]  # a valid POSE set or move would only move the robot
        if ptype == TYPE_CODES["SCAN"] and n == 8 and r.random() < 0.5:
            # a SCAN that is right but for one field: most of them BAD_FIELD, very few run
            f = [0, r.choice([0, 5, 10, 20, 450, 3600, 3601, 7]), r.randrange(65536),
                 r.randrange(256), r.choice([0, 3600, 3601])]
            f[r.randrange(5)] = r.randrange(65536) & (0xFF if r.random() < 0.5 else 0xFFFF)
            payload = struct.pack("<BHHBH", f[0] & 0xFF, f[1], f[2], f[3] & 0xFF, f[4])
        return raw_frame(ptype, seq, payload, version, fingerprint)

    def one(self):
        """One hostile input (bytes) and its kind."""
        r = self.rng
        k = r.randrange(9)
        if r.random() < 0.005:
            # a scan, and hostile input while it runs (the per-step poll: STOP, INFO, BUSY)
            seq = self._next_seq()
            scan = encode_frame("SCAN", seq, flags=0, sonar_step_ddeg=0, edge_threshold_q8=0,
                                lowpass_half_width=0, progress_every_ddeg=r.choice([0, 450]))
            rest = bytearray()
            for _ in range(r.randrange(1, 6)):
                part = self.good() if r.random() < 0.5 else bytes(
                    r.randrange(256) for _ in range(r.randrange(1, 200)))
                rest += part + b"\x00"
            kind, data = "during_scan", scan + bytes(rest)
        elif k == 0:
            kind, data = "random", bytes(r.randrange(256) for _ in range(r.randrange(1, 300)))
        elif k == 1:
            f = bytearray(self.good())
            for _ in range(r.randrange(1, 4)):
                f[r.randrange(len(f))] ^= 1 << r.randrange(8)
            kind, data = "flipped", bytes(f)
        elif k == 2:
            f = self.good()
            kind, data = "truncated", f[:r.randrange(1, len(f))]
        elif k == 3:
            kind, data = "oversize", bytes(r.randrange(1, 256) for _ in range(r.randrange(259, 700)))
        elif k == 4:  # COBS-valid, CRC-valid, but longer than the board's 256-byte buffer
            seq = self._next_seq()
            payload = bytes(r.randrange(256) for _ in range(r.randrange(252, 400)))
            kind, data = "oversize_decoded", raw_frame(TYPE_CODES["INFO_REQ"], seq, payload)
        elif k in (5, 6):
            kind, data = "mutated", self.mutated()
        elif k == 7:
            kind, data = "flood", b"".join(self.good() for _ in range(r.randrange(2, 41)))
        else:
            junk = bytes(r.randrange(1, 256) for _ in range(r.randrange(1, 40)))
            kind, data = "glued", junk + self.good()
        self.kinds[kind] = self.kinds.get(kind, 0) + 1
        # most inputs are separated (independent writes); some run into the next one
        if r.random() < 0.8:
            data += b"\x00"
        return data


def expected_answers(stream):
    """The frames the board's receiver delivers from ``stream``: [(type, seq, nak_code)]

    ``nak_code`` 0: a valid command (its answer depends on the board's state), else the NAK the
    board must send. Runs firmware/wire.py under CPython: the same code the board runs.
    """
    rx = wire.Receiver()
    out = []
    used = 0
    n = len(stream)
    while used < n:
        used += rx.feed(stream, used, n - used)
        if rx.status == 0:
            code, _fields = rx.command()
            out.append((rx.type, rx.seq, code))
        elif rx.status > 0:
            out.append((rx.type, rx.seq, rx.status))
    return out


class ServiceProcess:
    """The link service under the unix port on pipes."""

    def __init__(self, heap=None):
        env = dict(os.environ, MICROPYPATH=":".join(["", str(REPO / "firmware"), ".frozen"]))
        self._rig = None
        if "OMNIHOMING_RIG" not in env:
            import tempfile

            fd, self._rig = tempfile.mkstemp(prefix="omnihoming-fuzz-rig-", suffix=".json")
            world = REPO / "firmware" / "boards" / "virtual" / "worlds" / "default.json"
            os.write(fd, json.dumps({"world": str(world), "seed": 1}).encode())
            os.close(fd)
            env["OMNIHOMING_RIG"] = self._rig
        cmd = [micropython_exe()] + (["-X", "heapsize=%s" % heap] if heap else []) + [str(SERVE)]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, env=env)
        self.fd_in = self.proc.stdin.fileno()
        self.fd_out = self.proc.stdout.fileno()

    def write(self, data):
        os.write(self.fd_in, data)

    def read(self):
        return os.read(self.fd_out, 65536)

    def alive(self):
        return self.proc.poll() is None

    def close(self):
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        err = self.proc.stderr.read().decode(errors="replace")
        self.proc.stdout.close()
        self.proc.stderr.close()
        if self._rig:
            os.unlink(self._rig)
        return self.proc.returncode, err


class PortTransport:
    """A board's device (pty or serial), opened raw."""

    def __init__(self, path):
        import tty

        self.fd_in = self.fd_out = os.open(path, os.O_RDWR | os.O_NOCTTY)
        if os.isatty(self.fd_in):
            tty.setraw(self.fd_in)

    def write(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self.fd_in, view)
            view = view[n:]

    def read(self):
        return os.read(self.fd_out, 65536)

    def alive(self):
        return True

    def close(self):
        os.close(self.fd_in)
        return None, ""


class Reader(threading.Thread):
    """Decodes everything the board sends, continuously (so its writes never block)."""

    def __init__(self, transport):
        super().__init__(daemon=True)
        self.t = transport
        self.decoder = StreamDecoder()
        self.packets = []
        self.raw_bytes = 0
        self.reboots = 0
        self._tail = b""
        self.lock = threading.Lock()
        self.done = False

    def run(self):
        import select

        while not self.done:
            r, _, _ = select.select([self.t.fd_out], [], [], 0.1)
            if not r:
                continue
            try:
                data = self.t.read()
            except OSError:
                return
            if not data:
                return
            with self.lock:
                self.raw_bytes += len(data)
                # the launcher's reset banner (board.py) between frames: the board restarted
                self.reboots += (self._tail + data).count(b"soft reboot")
                self._tail = data[-12:]
                self.packets.extend(self.decoder.feed(data))

    def answers(self):
        with self.lock:
            return [p for p in self.packets if p.type in _ANSWER_TYPES]


def check_batch(expect, packets, scanning_seen):
    """None if the board answered ``expect`` as it must, else a description of the violation."""
    by_key = {}
    infos = poses = 0
    for p in packets:
        if p.type == "INFO":
            infos += 1
        elif p.type == "POSE":
            poses += 1
        else:
            key = (p.fields["acked_type"], p.fields["acked_seq"])
            if key in by_key:
                return "two answers to type 0x%02x seq %d" % key
            by_key[key] = p
    want_infos = want_poses_max = 0
    for ptype, seq, code in expect:
        p = by_key.pop((ptype, seq), None)
        if code:
            if p is None or p.type != "NAK" or p.fields["code"] not in (code, Nak.BUSY):
                return "malformed frame type 0x%02x seq %d: expected NAK %d, got %r" % (
                    ptype, seq, code, p)
            if p.fields["code"] == Nak.BUSY and code != Nak.BUSY and not scanning_seen:
                return "NAK BUSY for type 0x%02x seq %d with no scan running" % (ptype, seq)
        elif ptype == TYPE_CODES["INFO_REQ"]:
            if p is not None:  # INFO_REQ is answered by INFO (or BUSY... never: INFO mid-scan too)
                return "INFO_REQ seq %d answered by %r" % (seq, p)
            want_infos += 1
        elif ptype == TYPE_CODES["POSE_REQ"]:
            if p is None:
                want_poses_max += 1
            elif p.type != "NAK":
                return "POSE_REQ seq %d answered by %r" % (seq, p)
        elif p is None:
            return "command type 0x%02x seq %d got no answer" % (ptype, seq)
    if by_key:
        return "answers to frames never sent intact: %r" % sorted(by_key)[:5]
    if infos != want_infos:
        return "%d INFO answers for %d INFO_REQ" % (infos, want_infos)
    if poses > want_poses_max:
        return "%d POSE answers for %d POSE_REQ" % (poses, want_poses_max)
    return None


_FENCE_SEQ = 0xFFFF  # before any input: the generator's sequence numbers start at 0


def fence(t, reader, timeout_s):
    """Send STOP with ``_FENCE_SEQ`` and drop everything the board sent up to its ACK; False when
    it did not come within ``timeout_s``.

    A port may still carry answers to an earlier opener's requests (``first_contact`` asks INFO
    again while a board boots: a slow boot answers each of them, after that session has closed).
    INFO and POSE name no request, so counted by arrival they would be taken for this campaign's;
    the board answers in order, so whatever comes before the ACK of this STOP is not ours.
    """
    t.write(b"\x00" + encode_frame("STOP", _FENCE_SEQ))
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and t.alive():
        with reader.lock:
            for i, p in enumerate(reader.packets):
                if p.type == "ACK" and p.fields["acked_type"] == TYPE_CODES["STOP"] \
                        and p.fields["acked_seq"] == _FENCE_SEQ:
                    del reader.packets[:i + 1]
                    return True
        time.sleep(0.002)
    return False


def campaign(inputs, seed=1, batch=100, port=None, heap=None, timeout_s=60.0, progress=False):
    """Run ``inputs`` hostile inputs; returns the report (``ok`` and the figures)."""
    gen = Generator(seed)
    t = PortTransport(port) if port else ServiceProcess(heap)
    reader = Reader(t)
    reader.start()
    report = {"inputs": 0, "bytes": 0, "frames_delivered": 0, "naks": 0, "answers": 0,
              "batches": 0, "ok": True, "violation": None}
    t0 = time.perf_counter()
    seen = seen_packets = 0
    answers = []
    try:
        done = 0
        if not fence(t, reader, timeout_s):
            report["ok"] = False
            report["violation"] = "the board did not acknowledge STOP within %.0f s" % timeout_s
            done = inputs
        while done < inputs:
            k = min(batch, inputs - done)
            data = b"".join(gen.one() for _ in range(k))
            probe_seq = gen._next_seq()
            data += b"\x00" + encode_frame("INFO_REQ", probe_seq)
            expect = expected_answers(data)
            t.write(data)
            done += k
            report["inputs"] = done
            report["bytes"] += len(data)
            report["frames_delivered"] += len(expect)
            want = len(expect)  # every delivered frame gets exactly one answer (POSE may NAK)
            deadline = time.monotonic() + timeout_s
            while True:
                answers = reader.answers()[seen:]
                if len(answers) >= want or time.monotonic() > deadline or not t.alive():
                    break
                time.sleep(0.002)
            time.sleep(0.01)  # anything extra the board would (wrongly) send
            with reader.lock:
                batch_packets = reader.packets[:]
            first_packet, seen_packets = seen_packets, len(batch_packets)
            answers = [p for p in batch_packets if p.type in _ANSWER_TYPES][seen:]
            seen += len(answers)
            scanning = any(p.type in ("PROGRESS", "SCAN_END", "ERROR") for p in batch_packets) or \
                any(p.type == "INFO" and p.fields["status"] & Status.SCANNING for p in answers)
            report["answers"] += len(answers)
            report["naks"] += sum(1 for p in answers if p.type == "NAK")
            report["batches"] += 1
            why = None
            if not t.alive():
                why = "the firmware process died"
            elif reader.reboots:
                why = "the board restarted"
            elif any(p.type == "ERROR" and p.fields["code"] == wire.ERR_INTERNAL
                     for p in batch_packets[first_packet:]):
                why = "the firmware hit an internal error (ERROR INTERNAL)"
            elif len(answers) < want:
                why = "the board went silent: %d of %d answers within %.0f s" % (
                    len(answers), want, timeout_s)
            else:
                why = check_batch(expect, answers, scanning)
            if why:
                report["ok"] = False
                report["violation"] = "batch %d: %s" % (report["batches"], why)
                break
            if progress and report["batches"] % 50 == 0:
                print("fuzz_board: %d inputs" % done, file=sys.stderr)
        c = reader.decoder.counters
        with reader.lock:
            types = {}
            for p in reader.packets:
                types[p.type] = types.get(p.type, 0) + 1
        report["board_packets"] = dict(sorted(types.items()))
        report["board_frames_bad"] = sum(c[k] for k in ("crc", "truncated", "runt", "oversize",
                                                          "length", "range", "unknown_type"))
        if report["ok"] and report["board_frames_bad"]:
            report["ok"] = False
            report["violation"] = "the board's own frames were damaged: %r" % c
        report["last_answer"] = answers[-1].type if report["batches"] and answers else None
        if report["ok"] and report["last_answer"] != "INFO":
            report["ok"] = False
            report["violation"] = "the last probe was not answered by INFO"
    finally:
        reader.done = True
        rc, err = t.close()
        reader.join(timeout=2)
    report["time_s"] = round(time.perf_counter() - t0, 2)
    report["inputs_per_s"] = round(report["inputs"] / report["time_s"]) if report["time_s"] else None
    report["kinds"] = dict(sorted(gen.kinds.items()))
    if rc not in (None, 0, 1):  # service.EXIT_REPL / EXIT_EOF are its only ways out
        report["ok"] = False
        report["violation"] = report["violation"] or "the service exited with %s: %s" % (
            rc, err[-500:])
    report["exit"] = rc
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inputs", "--runs", type=int, default=100_000,
                    help="hostile writes (default 1e5; --runs as for tools/fuzz_run.py)")
    ap.add_argument("--seed", type=int, default=1, help="generator seed (reproducible runs)")
    ap.add_argument("--batch", type=int, default=100, help="inputs between INFO probes")
    ap.add_argument("--port", metavar="DEV", help="write into this board's device instead of "
                    "starting the service on pipes")
    ap.add_argument("--heap", metavar="SIZE", help="unix-port heap for the service (e.g. 64K)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    report = campaign(args.inputs, seed=args.seed, batch=args.batch, port=args.port,
                      heap=args.heap, progress=not args.json)
    if args.port:
        report["port"] = args.port
    if args.json:
        print(json.dumps(report, sort_keys=True))
    else:
        print("fuzz_board: %d inputs (%d bytes, %d frames delivered, %d NAKs) in %.1f s: %s"
              % (report["inputs"], report["bytes"], report["frames_delivered"], report["naks"],
                 report["time_s"], "board alive, answers INFO" if report["ok"]
                 else "FAILED: %s" % report["violation"]))
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())

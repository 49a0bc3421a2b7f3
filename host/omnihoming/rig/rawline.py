"""Copying the firmware through MicroPython's raw REPL over a line that damages bytes.

``mpremote`` trusts the line: a flipped byte in one of its 600-byte ``f.write(b'...')`` commands
writes the wrong bytes or raises, and at 1 % flips hardly any of them arrives intact. Here every
exchange is short and checked, and nothing on the board changes unless the command that changes it
arrived exactly as sent:

* every command is one line of plain code sent as ``Ctrl-C | code | Ctrl-D`` (Ctrl-C clears
  whatever a damaged earlier command left on the raw REPL's line); its answer counts only when it
  comes back between the raw REPL's ``OK`` and ``0x04`` markers and says what was expected;
* commands that change the board carry a CRC-32 of what they change, and the helpers defined on
  the board (``_SETUP``) refuse anything whose CRC does not match; file data travels in hex, whose
  characters are no single bit flip away from the raw REPL's control bytes that matter (0x02
  leave it, 0x04 execute / soft reset);
* each file is written to ``NAME.new``, chunk by chunk in order (a chunk whose answer was lost is
  sent again: writing the same bytes at the same offset twice is harmless), and checked by its
  SHA-256; only when every file of the image is whole are they renamed into place in one command,
  which is safe to run twice — so a flash that fails part-way leaves the old files, each whole;
* finally every file's SHA-256 (by its final name) is read back until it matches the image.

Every step is retried while the line lets something through; ``deadline_s`` bounds the whole copy
and a failure says what was left. Used by ``flash`` when the link showed a damaged line, or when
mpremote failed.
"""

import binascii
import hashlib
import time
import zlib
from pathlib import Path

import serial

from omnihoming.errors import DeviceError

# Defined on the board once (one command, checked by its answer). Nothing sent contains a
# character that one bit flip turns into 0x02 (leave the raw REPL) or 0x04 (execute; on an empty
# line a soft reset): no 'B', 'D', '"' or '$' (0x01, from 'A' or '!', only restarts the raw REPL's
# line: the command fails and is sent again).
_SETUP = (
    "import os,binascii as ba,hashlib as hl\n"
    "def _h(n,c):\n"
    " if ba.crc32(n.encode())!=c:print('bad');return\n"
    " try:\n  f=open(n,'rb')\n except OSError:\n  print('s',c,'-');return\n"
    " h=hl.sha256()\n"
    " while 1:\n  b=f.read(512)\n  if not b:break\n  h.update(b)\n"
    " f.close();x=ba.hexlify(h.digest());print('s',c,x.decode(),ba.crc32(x))\n"
    "def _o(n,c):\n"
    " global _f\n if ba.crc32(n.encode())!=c:print('bad');return\n"
    " _f=open(n,'wb');print('open',c)\n"
    "def _w(o,x,c):\n"
    " d=ba.unhexlify(x)\n if ba.crc32(d,o)!=c:print('bad');return\n"
    " _f.seek(o);_f.write(d);print('ok',o)\n"
    "def _c(c):\n _f.close();print('closed',c)\n"
    "def _m(t,c):\n"
    " if ba.crc32(t.encode())!=c:print('bad');return\n"
    " for d in t.split(','):\n"
    "  try:\n   os.mkdir(d)\n  except OSError:\n   pass\n"
    " print('made',c)\n"
    "def _x(t,c):\n"
    " if ba.crc32(t.encode())!=c:print('bad');return\n"
    " k=0\n"
    " for n in t.split(','):\n"
    "  try:\n   os.remove(n);k+=1\n  except OSError:\n   pass\n"
    " print('removed',c,k)\n"
    "def _r(t,c):\n"
    " if ba.crc32(t.encode())!=c:print('bad');return\n"
    " for n in t.split(','):\n"
    "  try:\n   os.stat(n+'.new')\n  except OSError:\n   continue\n"
    "  try:\n   os.rename(n+'.new',n)\n  except OSError:\n"
    "   os.remove(n);os.rename(n+'.new',n)\n"
    " print('renamed',c)\n"
    "print('ready',7*6)\n"
)
_UNSAFE = frozenset(b"BD\"$")  # one bit from 0x02 (leave raw mode) or 0x04 (execute, soft reset)
_MIN_CHUNK, _MAX_CHUNK = 8, 256
# once the raw REPL said OK, a command may take this long in silence (a slow board compiling and
# running the helpers; the next exchange's Ctrl-C would stop it)
_RUNNING_S = 3.0
# Into the raw REPL from wherever the noise left the board: Ctrl-C twice clears the friendly
# REPL's line (so the carriage return runs nothing typed there), then Ctrl-A.
_ENTER = b"\x03\x03\r\x01"


def _crc(data, start=0):
    return zlib.crc32(data, start) & 0xFFFFFFFF


class RawLine:
    """The raw REPL of the board on ``port``, every exchange checked (see the module doc).

    ``enter`` gets there (calling ``hand_back()`` — the link's REPL command — when the board is
    found back in its link service); ``ask(code, want)`` runs one command until its answer
    satisfies ``want``.
    """

    def __init__(self, port, deadline_s, hand_back=None, say=lambda msg: None):
        self.port = port
        self.deadline = time.monotonic() + deadline_s
        self.hand_back = hand_back
        self.say = say
        self.exchanges = 0
        self.failed = 0  # exchanges without the answer wanted: unanswered + garbled
        self.unanswered = 0  # nothing whole came back (no OK ... 0x04 0x04): a late or busy board
        self.garbled = 0  # an answer came back whole but not as expected: what a damaged line does
        self._streak = 0  # damaged exchanges in a row
        self._ser = None

    def open(self):
        try:
            self._ser = serial.Serial(self.port, baudrate=115200, timeout=0.02, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise DeviceError("cannot open %s: %s" % (self.port, exc)) from None
        return self

    def close(self):
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except Exception:  # a vanished port: nothing left to do
                pass

    def tally(self):
        """What the exchanges met, in words: how many went unanswered and how many came back
        garbled. Only garbled answers are the line's damage; unanswered ones are a board that did
        not answer in time (busy, reset, or not at the raw REPL)."""
        return "%d exchanges, %d unanswered, %d garbled" % (self.exchanges, self.unanswered,
                                                             self.garbled)

    def _left(self, what):
        if time.monotonic() > self.deadline:
            if self.garbled:
                advice = "the line damaged %d answers: flash again on a better line" % self.garbled
            else:
                advice = ("no answer came back damaged: the line is clean, the board did not "
                          "answer (is it running its firmware rather than the REPL?)")
            raise DeviceError("%s: flashing through the raw REPL did not finish in time: %s (%s); "
                              "the board keeps its old files, each whole — %s"
                              % (self.port, what, self.tally(), advice))

    def _io(self, data, until, wait_s, running_s=None):
        """Write ``data``; what comes back until ``until`` is seen (or ``wait_s`` of quiet; once
        the raw REPL's ``OK`` has come, ``running_s``: the command runs, and the next exchange's
        Ctrl-C would stop it — on a slow board every retry of a command longer than ``wait_s``
        would be stopped alike)."""
        try:
            self._ser.reset_input_buffer()
            self._ser.write(data)
            self._ser.flush()
            out = bytearray()
            last = time.monotonic()
            quiet = wait_s
            while time.monotonic() - last < quiet:
                chunk = self._ser.read(self._ser.in_waiting or 1)
                if chunk:
                    out += chunk
                    last = time.monotonic()
                    if until in out:
                        break
                    if running_s is not None and b"OK" in out:
                        quiet = running_s
            return bytes(out)
        except (serial.SerialException, OSError) as exc:
            raise DeviceError("%s: the board is gone (%s)" % (self.port, exc)) from None

    def enter(self):
        """Into the raw REPL with the helpers defined (uploaded once, in checked pieces)."""
        tries = 0
        give_up = time.monotonic() + 60.0
        while True:
            self._left("could not reach the raw REPL")
            if time.monotonic() > give_up:
                raise DeviceError("%s: no raw REPL answered through the line within 60 s (%d "
                                  "exchanges)" % (self.port, self.exchanges))
            tries += 1
            if tries % 6 == 0 and self.hand_back is not None:
                # the board may be back in its link service (a soft reset typed by the noise)
                self.close()
                try:
                    self.hand_back()
                except DeviceError:
                    pass
                self.open()
            self._io(_ENTER, b"raw REPL; CTRL-B to exit\r\n>", 0.3)
            for _ in range(3):
                out = self._once(b"print('h' if '_h' in globals() else 'n')",
                                 lambda o: o.strip() in ("h", "n"))
                if out is not None:
                    if out.strip() == "n":
                        self._upload_setup()
                    return

    def _upload_setup(self):
        """The helpers' source into ``_s`` on the board in short pieces, then run once, whole and
        checked. Only CRC-guarded calls change ``_s``: ``_a`` (itself defined by a guarded exec)
        appends a piece only when its CRC, seeded with the length so far, matches, so a damaged
        command that still parses changes nothing."""
        src = _SETUP.encode()
        append = b"def _a(x,c):\n global _s\n t=ba.unhexlify(x)\n" \
                 b" if ba.crc32(t,len(_s))==c:_s+=t\n print(len(_s))\n"
        start = ("import binascii as ba;_s=b'';_d=ba.unhexlify('%s');exec(_d) if ba.crc32(_d)==%d"
                 " else print('bad');print('z',len(_s))"
                 % (binascii.hexlify(append).decode(), _crc(append))).encode()
        while self._once(start, lambda o: o.strip() == "z 0") is None:
            self._left("the helpers did not start")
        have = 0
        while have < len(src):
            self._left("the helpers did not arrive")
            piece = src[have:have + 24]
            cmd = "_a('%s',%d)" % (binascii.hexlify(piece).decode(), _crc(piece, have))
            out = self._once(cmd.encode(), lambda o: o.strip().isdigit())
            if out is None:
                continue
            got = int(out.strip())
            if got == have + len(piece):
                have = got
            elif got < have:  # the board holds less than this host thinks: from where it is
                have = 0 if got % 24 else got
                if not have:
                    while self._once(start, lambda o: o.strip() == "z 0") is None:
                        self._left("the helpers did not start")
        out = None
        while out is None:
            self._left("the helpers did not start")
            out = self._once(("exec(_s) if ba.crc32(_s)==%d else print('bad')" % _crc(src))
                             .encode(), lambda o: o.strip() in ("ready 42", "bad"))
        if out.strip() == "bad":  # only if a damaged answer was believed: again
            self._upload_setup()

    def ask(self, code, want, tries=None):
        """Run ``code`` until its output (text between OK and the first 0x04) satisfies ``want``;
        returns that output, or None after ``tries`` tries (None: until the deadline)."""
        data = code.encode()
        if _UNSAFE & set(data):
            raise ValueError("command would not survive a flipped bit: %r" % code[:60])
        k = 0
        while tries is None or k < tries:
            k += 1
            self._left("a command went unanswered")
            out = self._once(data, want)
            if out is not None:
                return out
            if self._streak and self._streak % 15 == 0:
                # no good answer for a long while: the board may have been reset by the noise
                # (back in its link service, or a REPL without the helpers)
                self.enter()
        return None

    def _once(self, data, want):
        """One exchange: the command's output if it satisfies ``want``, else None."""
        self.exchanges += 1
        back = self._io(b"\x03" + data + b"\x04", b"\x04>", 0.12, running_s=_RUNNING_S)
        at = back.find(b"OK")
        end = back.find(b"\x04", at + 2) if at >= 0 else -1
        if end >= 0 and back[end + 1:end + 2] == b"\x04":  # no traceback on stderr
            try:
                out = back[at + 2:end].decode()
            except UnicodeDecodeError:
                out = None
            if out is not None and want(out):
                self._streak = 0
                return out
            self.garbled += 1
        elif end >= 0:
            self.garbled += 1  # a traceback: the command arrived as something else
        else:
            self.unanswered += 1
        self.failed += 1
        self._streak += 1
        if self._streak % 5 == 0:  # the noise may have left the raw REPL: back into it
            self._io(_ENTER, b"raw REPL; CTRL-B to exit\r\n>", 0.3)
        return None

    # -- the board's files ------------------------------------------------------------------
    def sha256(self, name):
        """The board's SHA-256 of file ``name`` (hex), or '' when it has none. The answer names
        the file by its CRC, checked on the board too: a damaged name cannot answer for another
        file."""
        c = _crc(name.encode())
        head = "s %d " % c

        def whole(o):  # the digest comes with its own CRC: a damaged one is not believed
            o = o.strip()
            if not o.startswith(head):
                return False
            rest = o[len(head):].split(" ")
            return rest == ["-"] or (len(rest) == 2 and rest[1] == str(_crc(rest[0].encode())))
        out = self.ask("_h('%s',%d)" % (name, c), whole).strip()[len(head):]
        return "" if out == "-" else out.split(" ")[0]

    def same(self, name, digest):
        """True when the board's ``name`` has SHA-256 ``digest``."""
        return self.sha256(name) == digest

    def _checked(self, fn, text, answer):
        c = _crc(text.encode())
        self.ask("%s('%s',%d)" % (fn, text, c), lambda o: o.strip() == "%s %d" % (answer, c)
                 or o.strip().startswith("%s %d " % (answer, c)))

    def write(self, name, data):
        """Write ``data`` to ``name`` (in chunks, each checked), then check its SHA-256."""
        digest = hashlib.sha256(data).hexdigest()
        for _ in range(3):
            self._checked("_o", name, "open")
            chunk = 32
            off = 0
            while off < len(data):
                piece = data[off:off + chunk]
                cmd = "_w(%d,'%s',%d)" % (off, binascii.hexlify(piece).decode(), _crc(piece, off))
                if self.ask(cmd, lambda o, off=off: o.strip() == "ok %d" % off, tries=4) is None:
                    chunk = max(_MIN_CHUNK, chunk // 2)  # this line wants shorter commands
                    continue
                off += len(piece)
                chunk = min(_MAX_CHUNK, chunk * 2) if chunk < _MAX_CHUNK else chunk
            self.ask("_c(1)", lambda o: o.strip() == "closed 1")
            if self.same(name, digest):
                return
        raise DeviceError("%s: %s would not arrive whole through the damaged line" % (self.port, name))

    def make_dirs(self, dirs):
        if dirs:
            self._checked("_m", ",".join(dirs), "made")

    def remove(self, names):
        if names:
            self._checked("_x", ",".join(names), "removed")

    def rename_new(self, names):
        """Rename every ``NAME.new`` to ``NAME`` in one command (safe to run twice)."""
        if names:
            self._checked("_r", ",".join(names), "renamed")

    def reset(self, code):
        """Run the reset ``code`` (its answer never comes) until the raw REPL stops answering:
        a damaged reset leaves the board where it was, and would leave it at the REPL."""
        probe = b"print(7*6)"
        for _ in range(40):
            self._left("the board did not reset")
            self._io(b"\x03" + code.encode() + b"\x04", b"\x04>", 0.3)
            time.sleep(0.2)
            # still answering (a good answer, or text of any kind): not reset
            if not any(self._io(b"\x03" + probe + b"\x04", b"\x04>", 0.15) for _ in range(3)):
                return
        raise DeviceError("%s: the board did not take the reset through the raw REPL"
                          % self.port)


def copy_image(port, staging, files, say, deadline_s=300.0, hand_back=None):
    """Copy the image ``files`` (paths relative to ``staging``) to the board through its raw REPL,
    every exchange checked; → (updated, up_to_date). Raises DeviceError when the line does not let
    it finish by the deadline; the board's files are then the old ones or the new ones, each whole.
    """
    line = RawLine(port, deadline_s, hand_back=hand_back, say=say).open()
    try:
        line.enter()
        say("raw REPL reached; every exchange is checked")
        images = {str(p): (Path(staging) / p).read_bytes() for p in files}
        digests = {name: hashlib.sha256(data).hexdigest() for name, data in images.items()}
        dirs = sorted({str(p.parent) for p in files if str(p.parent) != "."},
                      key=lambda d: d.count("/"))
        line.make_dirs(dirs)
        line.remove([str(p.with_suffix(".py")) for p in files if p.suffix == ".mpy"])
        updated, up_to_date = [], []
        for name in sorted(images):
            if line.same(name, digests[name]):
                up_to_date.append(name)
                continue
            say("copying   %s (%d bytes) in checked chunks" % (name, len(images[name])))
            line.write(name + ".new", images[name])
            updated.append(name)
        line.rename_new(updated)
        for name in sorted(images):  # every file by its final name, until it matches
            if not line.same(name, digests[name]):
                raise DeviceError("verification failed for %s: the board's copy differs from the "
                                  "image" % name)
        say("checked: %s (each asked again)" % line.tally())
        return line, updated, up_to_date
    except BaseException:
        line.close()
        raise
